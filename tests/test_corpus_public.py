"""The importer of pybullet_data's random_urdfs: split rule, held-out guard, URDF scale, parts made
closed and convex, the sidecar, and the simulation's use of the parts."""

import json

import numpy as np
import pytest
import trimesh

from grasptool.corpus import public
from grasptool.errors import InputError
from grasptool.io.meshes import load_mesh, load_sidecar, read_obj_groups
from grasptool.sim.evaluate import corpus_sidecars
from grasptool.sim.objects import own_convex_parts, union_of_parts


def test_split_rule_is_by_number_and_held_out_objects_are_refused(tmp_path):
    assert [public.split_of(n) for n in (0, 1, 2, 99, 498, 499)] == ["train", "test", "train", "test", "train", "test"]
    for n in (500, 731, 999, -1):
        with pytest.raises(InputError, match="held out"):
            public.split_of(n)
        with pytest.raises(InputError, match="held out"):
            public.urdf_path(n, root=tmp_path)  # refused before any path of it is built
    assert public.main(["--first", "498", "--count", "3", "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()


def _write_urdf(folder, scale):
    urdf = folder / "x.urdf"
    urdf.write_text(f"""<robot name="x"><link name="l">
      <visual><geometry><mesh filename="v.obj" scale="9 9 9"/></geometry></visual>
      <collision><geometry><mesh filename="x.obj" scale="{scale}"/></geometry></collision>
    </link></robot>""")
    return urdf


def test_urdf_mesh_takes_the_collision_mesh_and_its_scale(tmp_path):
    m = public.urdf_mesh(_write_urdf(tmp_path, "0.015 0.015 0.015"))
    assert m.path == tmp_path / "x.obj"
    np.testing.assert_allclose(m.scale, [0.015] * 3)
    with pytest.raises(InputError, match="three positive"):
        public.urdf_mesh(_write_urdf(tmp_path, "0.015 -1 0.015"))


def _obj_two_groups(path):
    """A closed unit cube, then an open non-convex group (an L of two unit squares, no volume
    closed): the second must come out as a closed convex hull."""
    cube = trimesh.creation.box((1, 1, 1))
    lines = ["o cube"] + [f"v {x} {y} {z}" for x, y, z in cube.vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in cube.faces]
    n = len(cube.vertices)
    sheet = [(3, 0, 0), (4, 0, 0), (4, 1, 0), (3, 1, 0), (3, 1, 1), (4, 1, 1), (3, 0, 2)]
    lines += ["o open_l"] + [f"v {x} {y} {z}" for x, y, z in sheet]
    lines += [f"f {n + 1} {n + 2} {n + 3} {n + 4}", f"f {n + 4} {n + 3} {n + 6} {n + 5}", f"f {n + 1} {n + 4} {n + 7}"]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_parts_become_closed_convex_hulls_and_a_uniform_scale_stays_the_sidecars(tmp_path):
    obj = _obj_two_groups(tmp_path / "x.obj")
    groups = read_obj_groups(obj)
    assert [len(v) for v, _ in groups] == [8, 7]  # each group numbered on its own, the quad fanned
    got = public.convex_parts(obj, np.array([0.02, 0.02, 0.02]))
    assert got.mesh_scale == 0.02 and got.replaced == 1
    assert all(p.is_watertight and p.is_convex for p in got.parts)
    np.testing.assert_allclose(got.parts[0].extents, [1, 1, 1])  # file units: the scale is the sidecar's
    stretched = public.convex_parts(obj, np.array([0.01, 0.02, 0.03]))
    assert stretched.mesh_scale == 1.0  # a non-uniform scale is applied to the vertices
    np.testing.assert_allclose(stretched.parts[0].extents, [0.01, 0.02, 0.03])


def test_import_of_object_000_writes_scaled_mesh_cloud_and_sidecar(tmp_path):
    from grasptool.config import load_model
    from grasptool.corpus.build import DEFAULT_CONFIG, CorpusConfig
    from grasptool.sim.objects import collision_mesh
    from grasptool.sim.protocol import load_object_physics

    cfg = load_model(CorpusConfig, DEFAULT_CONFIG, {})
    row = public.import_object(0, tmp_path, cfg)
    assert row["split"] == "train" and row["object"] == "random_urdf_000"
    side = tmp_path / "train" / "random_urdf_000_table.gt.json"
    gt = load_sidecar(side)
    meta = gt.data["corpus"]
    assert meta["split"] == "train" and meta["source"]["number"] == 0 and meta["source"]["licence"] == "zlib"
    assert gt.objects[0]["mesh_scale"] == pytest.approx(0.015)
    assert gt.objects[0]["watertight"] is True
    assert gt.table["n_points"] == 0 and gt.table["size"] == [0.4, 0.3]  # table described, its points not kept
    assert (gt.labels == 1).all() and gt.labels.size == row["n_points"] > 100

    # the mesh at the sidecar's scale has the source's size: raw OBJ vertices times the URDF scale
    src = public.urdf_mesh(public.urdf_path(0))
    raw = np.vstack([v for v, _ in read_obj_groups(src.path)])
    mesh = load_mesh(gt.mesh_path(0), 0.015)
    np.testing.assert_allclose(mesh.extents, np.ptp(raw, axis=0) * 0.015, atol=1e-5)
    assert 0.02 < mesh.extents.min() < mesh.extents.max() < 0.2  # centimetre-sized blobs

    # the simulation takes the written parts as the object's convex decomposition, and the
    # union of the overlapping parts (not their summed volumes) for the mass properties
    parts = own_convex_parts(gt.mesh_path(0), 0.015)
    assert parts is not None and len(parts) == row["parts"] >= 2
    union = union_of_parts(parts)
    assert union.is_watertight and union.volume < sum(p.volume for p in parts)
    m = collision_mesh(gt.mesh_path(0), load_object_physics(), 0.015)
    assert m.n_parts == len(parts) and m.collision_file.name.endswith("_own_parts.obj")
    np.testing.assert_allclose(m.center_mass, union.center_mass, atol=1e-9)

    # a bundled-style single-group mesh is not mistaken for a parts file
    single = tmp_path / "one.obj"
    trimesh.creation.annulus(0.02, 0.04, 0.03).export(single)
    assert own_convex_parts(single) is None


def test_a_folder_with_its_own_sidecars_is_its_corpus_without_its_subfolders(tmp_path):
    from grasptool.config import load_model
    from grasptool.corpus.build import DEFAULT_CONFIG, CorpusConfig

    cfg = load_model(CorpusConfig, DEFAULT_CONFIG, {})
    public.import_object(1, tmp_path / "top", cfg)  # -> top/test/
    public.import_object(2, tmp_path / "top" / "test" / "nested", cfg)  # -> top/test/nested/train/
    names = [json.loads(p.read_text())["objects"][0]["name"] for p in corpus_sidecars(tmp_path / "top" / "test")]
    assert names == ["random_urdf_001"]
    # a folder without sidecars of its own is searched below (here: both)
    names = sorted(json.loads(p.read_text())["objects"][0]["name"] for p in corpus_sidecars(tmp_path / "top"))
    assert names == ["random_urdf_001", "random_urdf_002"]
