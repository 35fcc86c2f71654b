"""The object meshes and the bundled corpus under clouds/ (with its ground-truth sidecars)."""

from __future__ import annotations

import numpy as np
import open3d as o3d
import pytest

from grasptool.config import load_model
from grasptool.corpus import build as corpus_build
from grasptool.corpus.objects import OBJECTS, make
from grasptool.io.clouds import read_cloud
from grasptool.io.meshes import load_mesh, load_sidecar


@pytest.fixture(scope="module")
def corpus_cfg():
    return load_model(corpus_build.CorpusConfig, corpus_build.DEFAULT_CONFIG)


@pytest.fixture(scope="module")
def clouds_dir(repo_root):
    return repo_root / "clouds"


def _distance(mesh, points):
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
                        o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))
    return scene.compute_distance(o3d.core.Tensor(np.asarray(points, np.float32))).numpy()


@pytest.mark.parametrize("name", list(OBJECTS))
def test_every_object_is_one_closed_surface_at_a_real_size(name):
    m = make(name)
    assert m.is_watertight and m.volume > 0
    assert len(m.split(only_watertight=False)) == 1
    lo, hi = m.bounds
    assert np.isclose(lo[2], 0.0) and np.allclose((lo[:2] + hi[:2]) / 2, 0.0, atol=1e-9)
    assert 0.02 < max(m.extents) < 0.4  # hand-held objects, 2 to 40 cm


def test_golden_shapes_have_their_stated_geometry():
    cyl, box, sph, plate = (make(n) for n in ("golden_cylinder", "golden_box", "golden_sphere", "golden_plate"))
    assert np.allclose(cyl.extents, [0.06, 0.06, 0.15], atol=1e-6)
    assert cyl.volume == pytest.approx(np.pi * 0.03**2 * 0.15, rel=0.01)
    assert np.allclose(box.extents, [0.06, 0.08, 0.12]) and box.volume == pytest.approx(0.06 * 0.08 * 0.12)
    assert sph.volume == pytest.approx(4 / 3 * np.pi * 0.035**3, rel=0.01)
    assert np.allclose(plate.extents, [0.15, 0.10, 0.004])


def test_objects_with_handles_and_concavities_have_them():
    mug = make("mug")
    assert mug.extents[0] > 0.1  # the handle sticks out beside the 8 cm cup
    assert make("torus").euler_number == 0  # a hole through it
    assert make("mug").euler_number == 0  # handle loop
    u = make("u_part")
    assert u.volume == pytest.approx((0.12 * 0.12 - 0.07 * 0.095) * 0.04)  # 12 cm square less the 7 x 9.5 cm gap


def test_committed_corpus_is_complete_and_consistent(clouds_dir, corpus_cfg):
    readme = (clouds_dir / "README.md").read_text()
    total = 0
    for name in corpus_cfg.objects:
        mesh = load_mesh(clouds_dir / "meshes" / f"{name}.obj")
        assert mesh.is_watertight
        for variant in corpus_build.VARIANTS:
            path = clouds_dir / f"{name}_{variant}.pcd"
            assert f"| {path.name} |" in readme
            cloud, gt = read_cloud(path), load_sidecar(path)
            total += path.stat().st_size + (clouds_dir / f"{name}_{variant}.gt.json").stat().st_size
            assert len(cloud) == gt.n_points and gt.object_name == name and cloud.frame == gt.frame == "world"
            assert np.allclose(cloud.viewpoint, gt.viewpoints[0], atol=1e-6)
            assert gt.mesh_path() == (clouds_dir / "meshes" / f"{name}.obj").resolve()
            obj = cloud.points[gt.object_mask()]
            assert len(obj) > 300
            assert np.median(_distance(gt.mesh(), obj)) < 0.003  # noisy points on the posed mesh
            if variant == "table":
                assert gt.table is not None and gt.table_mask.sum() > 1000
                assert np.percentile(np.abs(cloud.points[gt.table_mask, 2]), 99) < 0.01
            else:
                assert gt.table is None and gt.object_mask().all()
            assert len(gt.cameras) == (2 if variant == "twocam" else 1)
    total += sum(p.stat().st_size for p in (clouds_dir / "meshes").glob("*.obj"))
    assert total < 5.5e6  # the committed corpus stays small


def test_build_is_deterministic_and_matches_the_committed_files(tmp_path, clouds_dir, corpus_cfg):
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        assert corpus_build.main(["--out", str(out), "--only", "golden_box", "mug"]) == 0
    for f in sorted(a.glob("*.*")):
        assert f.read_bytes() == (b / f.name).read_bytes(), f.name
    assert (a / "README.md").exists() and (a / "meshes" / "mug.obj").exists()
    assert corpus_build.main(["--out", str(a), "--only", "golden_box"]) == 0
    assert "| mug_twocam.pcd |" in (a / "README.md").read_text()  # a partial rebuild keeps the full list
    # The committed clouds come from this code and config (regenerate with `make clouds`).
    for f in sorted(a.glob("*.pcd")):
        new, old = read_cloud(f), read_cloud(clouds_dir / f.name)
        assert len(new) == len(old) and np.allclose(new.points, old.points, atol=1e-5), f.name
        assert np.array_equal(load_sidecar(f).labels, load_sidecar(clouds_dir / f.name).labels)


def test_build_quick_subset_and_bad_names(tmp_path, capsys, corpus_cfg):
    assert corpus_build.main(["--out", str(tmp_path), "--quick", "--resolution", "vga"]) == 0
    names = sorted(p.name.rsplit("_", 1)[0] for p in tmp_path.glob("*_notable.pcd"))
    assert names == sorted(corpus_cfg.quick_objects)
    gt = load_sidecar(tmp_path / "mug_table.pcd")
    assert gt.cameras[0]["intrinsics"]["width"] == 640
    assert corpus_build.main(["--out", str(tmp_path), "--only", "no_such_thing"]) == 2
    assert "no_such_thing" in capsys.readouterr().err
