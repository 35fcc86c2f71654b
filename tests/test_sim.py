"""pybullet execution of grasps on trimesh shapes: verdicts, determinism, both gripper kinds."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from grasptool.grasp_types import Grasp, load_gripper
from grasptool.sim.execute import REASONS, GraspSimulator, SimObject, execute_grasps
from grasptool.sim.gripper_urdf import gripper_model
from grasptool.sim.objects import collision_mesh, read_parts_obj
from grasptool.sim.protocol import load_object_physics, load_protocol

# a short hold keeps the suite fast; the default protocol (30 s) is measured in bench/bench_sim.py
PROTOCOL = load_protocol(overrides={"hold_time": 2.0, "shake_cycles": 1})
PHYSICS = load_object_physics()
DOWN = [0.0, 0.0, -1.0]


def _mesh(tmp_path, name, mesh):
    mesh = mesh.copy()
    mesh.apply_translation([0, 0, -mesh.bounds[0][2]])  # stand on z = 0
    path = tmp_path / f"{name}.obj"
    mesh.export(path)
    return SimObject(mesh=path, name=name)


@pytest.fixture(scope="module")
def shapes(tmp_path_factory):
    d = tmp_path_factory.mktemp("shapes")
    return {
        "box": _mesh(d, "box", trimesh.creation.box([0.05, 0.05, 0.10])),
        "sphere": _mesh(d, "sphere", trimesh.creation.icosphere(subdivisions=3, radius=0.05)),
        "cylinder": _mesh(d, "cylinder", trimesh.creation.cylinder(radius=0.035, height=0.15, sections=48)),
        "ring": _mesh(d, "ring", trimesh.creation.annulus(r_min=0.025, r_max=0.045, height=0.06)),
    }


def test_known_good_box_grasp_holds(shapes):
    g = Grasp.from_axes([0, 0, 0.07], [1, 0, 0], DOWN, 0.05, 1.0)
    (t,) = execute_grasps([g], shapes["box"], load_gripper("robotiq_2f85"), PROTOCOL, PHYSICS).trials
    assert t.success and t.reason is None and t.phase == "end"
    assert t.contact_count >= 2
    assert t.object_lift == pytest.approx(PROTOCOL.lift_height, abs=0.03)
    assert t.slip_distance < 0.02  # a firm grasp: the box barely moves in the hand
    assert t.grip_opening == pytest.approx(0.05, abs=0.005)  # the jaws stopped on the 5 cm box
    assert t.time_held > PROTOCOL.hold_time


def test_grasp_beside_the_object_misses(shapes):
    grip = load_gripper("robotiq_2f85")
    # 3 cm of air between the box's side and the nearest finger edge
    y = 0.025 + 0.03 + grip.finger_width / 2
    g = Grasp.from_axes([0, y, 0.07], [1, 0, 0], DOWN, 0.05, 1.0)
    (t,) = execute_grasps([g], shapes["box"], grip, PROTOCOL, PHYSICS).trials
    assert not t.success and t.reason == "missed"


def test_sphere_wider_than_the_opening_fails(shapes):
    grip = load_gripper("pr2")  # 9 cm opening, 10 cm sphere
    g = Grasp.from_axes([0, 0, 0.05], [1, 0, 0], DOWN, 0.10, 1.0)
    (t,) = execute_grasps([g], shapes["sphere"], grip, PROTOCOL, PHYSICS).trials
    assert not t.success
    assert t.reason == "collision_on_approach"


def test_pregrasp_inside_the_table_is_a_collision(shapes):
    # approaching from below: the pre-grasp pose is under the table top
    g = Grasp.from_axes([0, 0, 0.05], [1, 0, 0], [0, 0, 1.0], 0.05, 1.0)
    (t,) = execute_grasps([g], shapes["box"], load_gripper("robotiq_2f85"), PROTOCOL, PHYSICS).trials
    assert t.reason == "collision_on_approach"


def test_same_seed_same_result(shapes):
    noisy = PROTOCOL.model_copy(update={"position_noise": 0.01, "rotation_noise": 0.1, "seed": 3})
    grasps = [Grasp.from_axes([0, 0, 0.07], [1, 0, 0], DOWN, 0.05, 1.0),
              Grasp.from_axes([0, 0.0, 0.06], [0, 1, 0], [1, 0, -1.0], 0.05, 0.5)]
    grip = load_gripper("franka_hand")
    a = execute_grasps(grasps, shapes["box"], grip, noisy, PHYSICS).trials
    b = execute_grasps(grasps, shapes["box"], grip, noisy, PHYSICS).trials
    strip = lambda t: {k: v for k, v in t.to_json().items() if k != "wall_time"}  # noqa: E731
    assert [strip(t) for t in a] == [strip(t) for t in b]
    c = execute_grasps(grasps, shapes["box"], grip, noisy.model_copy(update={"seed": 4}), PHYSICS).trials
    assert [strip(t) for t in c] != [strip(t) for t in a]  # the seed does change the noise


def test_underactuated_gripper_holds_a_cylinder(shapes):
    grip = load_gripper("lacquey_fetch")
    model = gripper_model(grip)
    assert model.kind == "underactuated" and len(model.left) == len(model.right) == 2
    side = Grasp.from_axes([0.02, 0, 0.075], [0, 1, 0], [1, 0, 0], 0.07, 1.0)  # from the side
    top = Grasp.from_axes([0, 0, 0.12], [1, 0, 0], DOWN, 0.07, 1.0)  # from above, tips 3 cm down
    for t in execute_grasps([side, top], shapes["cylinder"], grip, PROTOCOL, PHYSICS).trials:
        assert t.success, t


def test_underactuated_distal_phalanges_curl_after_the_proximal_touch(tmp_path):
    # an upside-down cup: its rim meets the proximal phalanges first, then the distal ones wrap
    m = trimesh.creation.cylinder(radius=0.054, height=0.08, sections=48)
    v = m.vertices.copy()
    v[v[:, 2] < 0, :2] *= 0.5
    cup = _mesh(tmp_path, "cup", trimesh.Trimesh(v, m.faces))
    grip = load_gripper("lacquey_fetch")
    model = gripper_model(grip)
    with GraspSimulator(cup, grip, PROTOCOL, PHYSICS) as sim:
        t = sim.run(Grasp.from_axes([0, 0, 0.01], [1, 0, 0], DOWN, 0.1, 1.0))
        distal = [sim.p.getJointState(sim.grip, j)[0] for j in model.distal]
    assert t.success, t
    assert max(distal) > 0.3


def test_failure_reasons_are_the_documented_ones(shapes):
    grasps = [Grasp.from_axes([0, y, 0.07], [1, 0, 0], DOWN, 0.05, 1.0) for y in (0.0, 0.08)]
    s = execute_grasps(grasps, shapes["box"], load_gripper("pr2"), PROTOCOL, PHYSICS)
    assert all(t.reason is None or t.reason in REASONS for t in s.trials)
    assert s.trials_per_second > 0


def test_nonconvex_mesh_is_decomposed_cached_and_its_part_and_vertex_caps_reach_coacd(shapes):
    import pybullet

    def physics(**caps):
        return PHYSICS.model_copy(update={"decomposition": PHYSICS.decomposition.model_copy(
            update={"method": "coacd", "max_convex_hull": -1, "max_ch_vertex": None, **caps})})

    cm = collision_mesh(shapes["ring"].mesh, physics())  # CoACD without caps
    assert not cm.convex and cm.n_parts > 4
    from grasptool.cache import cache_root

    assert cm.collision_file.parent == cache_root() / "meshes"  # the user's cache, not beside the mesh
    mtime = cm.collision_file.stat().st_mtime_ns
    again = collision_mesh(shapes["ring"].mesh, physics())
    assert again.collision_file == cm.collision_file and again.collision_file.stat().st_mtime_ns == mtime
    # CoACD's part cap (max_convex_hull) merges the ring's parts down to 4, cached under its own name
    capped = collision_mesh(shapes["ring"].mesh, physics(max_convex_hull=4))
    assert capped.n_parts == 4 and len(read_parts_obj(capped.collision_file)) == 4
    assert capped.collision_file != cm.collision_file and "_h4" in capped.collision_file.name
    # and its vertex limit (max_ch_vertex) decimates every part to at most 8 hull vertices
    few = collision_mesh(shapes["ring"].mesh, physics(max_ch_vertex=8))
    assert "_v8" in few.collision_file.name and few.collision_file != cm.collision_file
    assert max(len(v) for v in read_parts_obj(few.collision_file)) <= 8 < max(
        len(v) for v in read_parts_obj(cm.collision_file))
    # with 4 parts as with many, the hole stays open (a convex hull would fill it) and the wall stays solid
    c = pybullet.connect(pybullet.DIRECT)
    try:
        probe = pybullet.createMultiBody(0, pybullet.createCollisionShape(
            pybullet.GEOM_SPHERE, radius=0.002, physicsClientId=c), physicsClientId=c)
        for m in (cm, capped):
            ring = pybullet.createMultiBody(0, pybullet.createCollisionShape(
                pybullet.GEOM_MESH, fileName=str(m.collision_file), physicsClientId=c), physicsClientId=c)

            def gap(x, ring=ring):
                pybullet.resetBasePositionAndOrientation(probe, [x, 0, 0.03], [0, 0, 0, 1], physicsClientId=c)
                return min(p[8] for p in pybullet.getClosestPoints(ring, probe, 0.1, physicsClientId=c))

            assert gap(0.0) > 0.005
            assert gap(0.035) < 0
            pybullet.removeBody(ring, physicsClientId=c)
    finally:
        pybullet.disconnect(c)


def test_mass_properties_follow_the_config(shapes):
    cm = collision_mesh(shapes["box"].mesh, PHYSICS)
    assert cm.convex and cm.n_parts == 1
    assert cm.mass == pytest.approx(PHYSICS.mass)
    np.testing.assert_allclose(cm.center_mass, [0, 0, 0.05], atol=1e-6)
    by_density = collision_mesh(shapes["box"].mesh, PHYSICS.model_copy(update={"mass": None, "density": 1000.0}))
    assert by_density.mass == pytest.approx(1000.0 * 0.05 * 0.05 * 0.10)
