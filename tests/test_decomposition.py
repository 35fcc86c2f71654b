"""Convex decomposition for the dynamics: its parts stay close to the true surface, the fidelity
measure itself is right on a case with a known answer, and the cache tells methods apart."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from shapely.geometry import Polygon

from grasptool.errors import InputError
from grasptool.sim.objects import (collision_mesh, decompose, decomposition_fidelity, decomposition_key,
                                   read_parts_obj, winding_number, write_parts_obj)
from grasptool.sim.protocol import Decomposition, load_object_physics

PHYSICS = load_object_physics()
# A grasp planned on the true mesh should not meet a part more than this outside it in pybullet.
OUTWARD_TOLERANCE = 0.003  # m


def u_shape() -> trimesh.Trimesh:
    """A U, 120 x 120 mm with a 40 mm wide, 80 mm deep gap, 40 mm thick: one closed surface."""
    outline = Polygon([(-0.06, 0), (0.06, 0), (0.06, 0.12), (0.02, 0.12), (0.02, 0.04),
                       (-0.02, 0.04), (-0.02, 0.12), (-0.06, 0.12)])
    return trimesh.creation.extrude_polygon(outline, 0.04)


@pytest.fixture
def u_path(tmp_path):
    path = tmp_path / "u.obj"
    u_shape().export(path)
    return path


def test_fidelity_of_the_convex_hull_is_the_filled_gap(tmp_path):
    # the hull closes the gap: its surface there is up to half the gap width (20 mm) from the arms,
    # and it adds the 40 x 80 mm gap to the 11 200 mm^2 U section
    u = u_shape()
    hull = tmp_path / "hull.obj"
    write_parts_obj(hull, [(u.convex_hull.vertices, u.convex_hull.faces)])
    f = decomposition_fidelity(u, hull)
    assert f.n_parts == 1
    assert 0.019 < f.outward_max <= 0.0201
    assert f.volume_ratio == pytest.approx(14400 / 11200, rel=0.02)
    assert f.volume_outside == pytest.approx(3200 / 11200, rel=0.05)
    assert f.volume_missed < 0.002


def test_winding_number_tells_inside_on_an_open_mesh():
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.05)
    holed = trimesh.Trimesh(sphere.vertices, sphere.faces[10:], process=False)  # a hole: not watertight
    assert not holed.is_watertight
    w = winding_number(holed, np.array([[0, 0, 0], [0.01, -0.02, 0.03], [0.2, 0, 0], [0, 0.06, 0]], float))
    assert w[0] > 0.8 and w[1] > 0.8
    assert abs(w[2]) < 0.2 and abs(w[3]) < 0.2


@pytest.mark.parametrize("params", [
    Decomposition(method="coacd"),
    Decomposition(method="vhacd", resolution=100000),  # coarse for speed; the configured one is finer
], ids=["coacd", "vhacd-1e5"])
def test_parts_stay_close_to_the_surface_of_a_u(tmp_path, u_path, params):
    out = tmp_path / "parts.obj"
    decompose(u_path, out, params)
    f = decomposition_fidelity(u_shape(), out)
    assert f.n_parts >= 2  # the gap stays open
    assert f.outward_max < OUTWARD_TOLERANCE, f
    assert f.volume_missed < 0.02, f


def test_configured_decomposition_keeps_the_spray_bottle_within_tolerance(repo_root, tmp_path):
    # V-HACD (1e6 voxels) put a hull 9.8 mm outside this corpus bottle; CoACD at 0.03, 2.7 mm
    mesh = trimesh.load(repo_root / "clouds/meshes/spray_bottle.obj", force="mesh")
    out = tmp_path / "parts.obj"
    decompose(repo_root / "clouds/meshes/spray_bottle.obj", out, PHYSICS.decomposition)
    f = decomposition_fidelity(mesh, out)
    assert f.outward_max < OUTWARD_TOLERANCE, f
    assert f.volume_missed < 0.01, f


def test_coacd_is_deterministic(tmp_path, u_path):
    a, b = tmp_path / "a.obj", tmp_path / "b.obj"
    decompose(u_path, a, Decomposition(method="coacd"))
    decompose(u_path, b, Decomposition(method="coacd"))
    assert a.read_bytes() == b.read_bytes()


def test_cache_key_names_the_method_and_its_parameters(u_path):
    keys = {decomposition_key(d) for d in (
        Decomposition(method="vhacd"), Decomposition(method="vhacd", resolution=100000),
        Decomposition(method="vhacd", concavity=0.01), Decomposition(method="coacd"),
        Decomposition(method="coacd", threshold=0.05),
        Decomposition(method="coacd", seed=1), Decomposition(method="coacd", max_convex_hull=64),
        Decomposition(method="coacd", max_ch_vertex=32))}
    assert len(keys) == 8
    # the caps are named only when set: parts cached before they existed keep their files
    assert decomposition_key(Decomposition(method="coacd", max_convex_hull=-1)) == \
        decomposition_key(Decomposition(method="coacd"))
    # a parameter of the other method does not change the key (no needless recomputation)
    assert decomposition_key(Decomposition(method="coacd", resolution=100000)) == \
        decomposition_key(Decomposition(method="coacd"))
    files = set()
    for d in (Decomposition(method="coacd"), Decomposition(method="coacd", threshold=0.1)):
        cm = collision_mesh(u_path, PHYSICS.model_copy(update={"decomposition": d}))
        assert not cm.convex and cm.n_parts >= 2
        assert decomposition_key(d) in cm.collision_file.name
        files.add(cm.collision_file)
    assert len(files) == 2 and all(f.exists() for f in files)


def test_part_count_is_the_one_pybullet_loads(u_path):
    import pybullet

    cm = collision_mesh(u_path, PHYSICS)
    c = pybullet.connect(pybullet.DIRECT)
    try:
        shape = pybullet.createCollisionShape(pybullet.GEOM_MESH, fileName=str(cm.collision_file), physicsClientId=c)
        body = pybullet.createMultiBody(0, shape, physicsClientId=c)
        assert cm.n_parts == len(pybullet.getCollisionShapeData(body, -1, physicsClientId=c)) >= 2
    finally:
        pybullet.disconnect(c)


def test_obj_parts_with_negative_indices(tmp_path):
    path = tmp_path / "two.obj"
    path.write_text("o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"
                    "o b\nv 5 0 0\nv 6 0 0\nv 5 1 0\nv 5 0 1\nf -4 -3 -2\nf -4 -2 -1\n")
    a, b = read_parts_obj(path)
    assert len(a) == 3 and a[:, 0].max() == 1
    assert len(b) == 4 and b[:, 0].min() == 5


def test_missing_coacd_is_a_clear_input_error(monkeypatch, tmp_path, u_path):
    import sys

    monkeypatch.setitem(sys.modules, "coacd", None)  # `import coacd` then raises ImportError
    with pytest.raises(InputError, match="pip install coacd"):
        decompose(u_path, tmp_path / "parts.obj", Decomposition(method="coacd"))
