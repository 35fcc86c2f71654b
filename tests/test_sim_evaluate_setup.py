"""What the evaluation sets up before a trial (resting pose, table plane, objects that fit the
gripper) and the grasp-side rules the trials showed were needed (approach clear of the table,
ranking by the weight's lever, room in the open gripper, geared fingers)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from grasptool.corpus.objects import make
from grasptool.grasping.cshape import gravity_arm, plan
from grasptool.grasping.cshape.config import CShapeConfig
from grasptool.grasp_types import Grasp, load_gripper
from grasptool.sim.evaluate import (PoseJob, algorithm_config, algorithm_module, fits_gripper, render_pose,
                                    trial_scene)
from grasptool.sim.execute import SimObject, execute_grasps
from grasptool.sim.protocol import load_object_physics, load_protocol
from grasptool.sim.rest import rest_pose
from test_cshape_scenes import shot

FETCH = load_gripper("lacquey_fetch")
PHYSICS = load_object_physics()
TABLE = {"mode": "plane", "plane": (0.0, 0.0, 1.0, 0.0)}


def _export(tmp_path, name, mesh):
    path = tmp_path / f"{name}.obj"
    mesh.export(path)
    return path


# ---- resting pose --------------------------------------------------------------------------

def test_a_standing_box_stays_where_it_was_put(tmp_path):
    box = trimesh.creation.box([0.05, 0.05, 0.10])
    path = _export(tmp_path, "box", box)
    pose = np.eye(4)
    pose[:3, 3] = [0.1, -0.05, 0.05]  # bottom face on the table
    rest = rest_pose(path, 1.0, pose, 0.0, PHYSICS)
    assert np.linalg.norm(rest[:3, 3] - pose[:3, 3]) < 2e-3
    assert Rotation.from_matrix(rest[:3, :3] @ pose[:3, :3].T).magnitude() < 0.02


def test_a_box_balanced_past_its_edge_topples_onto_a_face(tmp_path):
    box = trimesh.creation.box([0.04, 0.04, 0.12])
    path = _export(tmp_path, "tall", box)
    tilt = Rotation.from_euler("y", 25, degrees=True)  # the centre is outside the bottom edge
    pose = np.eye(4)
    pose[:3, :3] = tilt.as_matrix()
    corners = tilt.apply(box.vertices)
    pose[2, 3] = -corners[:, 2].min()
    rest = rest_pose(path, 1.0, pose, 0.0, PHYSICS)
    up = rest[:3, :3] @ np.array([0, 0, 1.0])
    assert abs(up[2]) < 0.05  # lying on a long face: its long axis is horizontal
    lowest = (trimesh.transform_points(box.vertices, rest))[:, 2].min()
    assert lowest == pytest.approx(0.0, abs=3e-3)  # on the table, not in it


# ---- table plane and configs handed to the algorithms -----------------------------------------

def test_the_evaluation_finds_the_table_and_hands_it_on(repo_root):
    sidecar = repo_root / "clouds" / "golden_sphere_table.gt.json"
    job = PoseJob(sidecar, "golden_sphere", 0, 0, ("cshape",), "lacquey_fetch", 1)
    r = render_pose(job)
    plane, table = r.table_plane, r.table
    assert plane is not None
    assert np.allclose(plane[:3], [0, 0, 1], atol=0.02) and abs(plane[3] + table.top_z) < 3e-3
    # one scene context, the same argument for every algorithm: the table and the world's up
    scene = trial_scene(r.cloud, plane)
    assert scene.frame == "world" and scene.sources["table"] == "segment"
    assert np.allclose(scene.table, plane) and np.allclose(scene.up, [0, 0, 1])
    assert scene.height(np.array([[0.0, 0.0, table.top_z]]))[0] == pytest.approx(0.0, abs=3e-3)
    best = algorithm_config("cshape-best", algorithm_module("cshape-best"))
    assert (best.mode, best.rank) == ("best", "gravity-sigma")
    # each algorithm takes the table from the scene into its own settings
    from grasptool.grasping.cshape import with_scene

    told = with_scene(best, scene)
    assert told.table.mode == "plane" and np.allclose(told.table.plane, plane)
    assert trial_scene(r.cloud, None) is None


# ---- objects that fit the gripper ---------------------------------------------------------------

@pytest.mark.parametrize("name, fits", [("golden_box", True), ("water_bottle", True), ("mug", True),
                                        ("plate", False), ("book", False), ("oatmeal_box", False),
                                        ("torus", False)])
def test_fits_gripper_on_corpus_objects(name, fits):
    mesh = make(name)
    pose = np.eye(4)
    pose[2, 3] = -mesh.bounds[0, 2]
    assert fits_gripper(mesh, pose, 0.0, FETCH) is fits


def test_fits_gripper_depends_on_the_opening():
    box = trimesh.creation.box([0.09, 0.09, 0.10])
    pose = np.eye(4)
    pose[2, 3] = 0.05
    assert fits_gripper(box, pose, 0.0, FETCH)  # 115 mm hand
    assert not fits_gripper(box, pose, 0.0, load_gripper("franka_hand"))  # 80 mm hand


# ---- the open gripper clears the table on the way in ----------------------------------------

@settings(max_examples=60, deadline=None)
@given(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(0.0, 0.3), st.floats(0.0, 0.2))
def test_lowest_on_approach_bounds_every_pose_on_the_way(ax, ay, az, z, distance):
    approach = np.array([ax, ay, az])
    if np.linalg.norm(approach) < 1e-3:
        approach = np.array([0.0, 0.0, -1.0])
    closing = np.cross(approach, [0.3, 0.5, 0.7])
    if np.linalg.norm(closing) < 1e-6:
        closing = np.cross(approach, [1.0, 0, 0])
    g = Grasp.from_axes([0.0, 0.0, z], closing, approach, 0.05, 1.0)
    plane = [0.0, 0.0, 1.0, 0.0]
    low = g.lowest_on_approach(FETCH, plane, distance)
    heights = []
    for s in np.linspace(0.0, distance, 11):
        moved = Grasp(g.position - g.approach * s, g.quaternion, g.width, 1.0)
        heights.append(min(b.corners()[:, 2].min() for b in moved.gripper_boxes(FETCH)))
    assert low <= min(heights) + 1e-9
    assert low == pytest.approx(min(heights), abs=1e-9)  # the ends of the straight path bound it


def test_cshape_approach_from_below_the_table_is_rejected():
    # a sphere seen from a low camera: grasps from below would bring the palm through the table
    result, _, _ = _cshape(make("golden_sphere"), rank="sigma", approach_distance=0.10)
    for g in result.grasps:
        assert g.lowest_on_approach(FETCH, [0, 0, 1, 0], 0.10) >= 0.0


# ---- ranking by the weight's lever; room in the open gripper --------------------------------

def _cshape(mesh, **cfg):
    cloud, posed = shot(mesh, table=True)
    return plan(cloud, FETCH, CShapeConfig(mode="best", top_k=50, table=TABLE, **cfg)), posed, cloud


def test_gravity_rank_puts_the_grasp_nearest_the_centre_first():
    result, posed, _ = _cshape(make("water_bottle"), rank="gravity")
    arms = [g.metrics["gravity_arm"] for g in result.grasps]
    assert len(arms) >= 2 and arms == sorted(arms)
    by_sigma, _, _ = _cshape(make("water_bottle"), rank="sigma")
    # the same candidates, another order: the sigma-first grasp is not nearer the centre
    assert {round(g.metrics["sigma"], 9) for g in by_sigma.grasps} >= {round(g.metrics["sigma"], 9)
                                                                          for g in result.grasps[:1]}
    centre = np.vstack([result.features["cloud"], result.features["unseen"]]).mean(axis=0)
    assert gravity_arm(result.grasps[0], centre) <= gravity_arm(by_sigma.grasps[0], centre) + 0.01


def test_gravity_arm_is_the_distance_to_the_closing_line():
    g = Grasp.from_axes([0.0, 0.0, 0.1], [1, 0, 0], [0, 0, -1], 0.05, 1.0)
    assert gravity_arm(g, [0.3, 0.0, 0.1]) == pytest.approx(0.0)  # on the line
    assert gravity_arm(g, [0.3, 0.02, 0.04]) == pytest.approx(np.hypot(0.02, 0.06))


@pytest.mark.parametrize("size", [0.105, 0.111])
def test_objects_filling_the_opening_are_too_wide(size):
    # boxes nearly as wide as the 115 mm opening: some C-shapes enclose them with less than
    # width_margin to spare (seeded scans, so the counts are fixed)
    result, _, _ = _cshape(trimesh.creation.box([size, size, 0.10]), rank="sigma")
    assert result.extra["rejected"]["too_wide"] >= 1
    for g in result.grasps:
        assert g.metrics["extent"] + CShapeConfig().width_margin <= FETCH.max_opening + 1e-9


# ---- geared fingers ---------------------------------------------------------------------------

def test_off_centre_grasp_of_a_standing_cylinder_is_centred_by_the_geared_fingers(tmp_path, monkeypatch):
    """Grasp line 20 mm off the axis, near the top of a standing cylinder: one finger arrives
    before the other. Geared fingers centre and hold it; ungeared ones (each finger on its own
    torque) push it out of the hand."""
    cyl = trimesh.creation.cylinder(radius=0.03, height=0.15, sections=48)
    cyl.apply_translation([0, 0, 0.075])
    obj = SimObject(mesh=_export(tmp_path, "cyl", cyl), name="cyl")
    g = Grasp.from_axes([0.0, 0.02, 0.135], [0, 1, 0], [1, 0, 0], 0.064, 1.0)
    protocol = load_protocol(overrides={"hold_time": 2.0, "shake_cycles": 1})
    (t,) = execute_grasps([g], obj, FETCH, protocol, PHYSICS).trials
    assert t.success, t
    assert t.slip_distance < 0.05
    from grasptool.sim.execute import GraspSimulator

    monkeypatch.setattr(GraspSimulator, "_couple_fingers", lambda self: None)
    (loose,) = execute_grasps([g], obj, FETCH, protocol, PHYSICS).trials
    assert not loose.success


def test_revolute_fingertips_close_at_the_grasp_origin(tmp_path, monkeypatch):
    """A 12 mm square rod grasped across at its axis: the under-actuated fingers'
    tips swing 1.5 cm back as they close that far, so the executor brings the hand in by that
    much and the tips meet the rod; placed with the open tips at the origin, they miss."""
    plank = trimesh.creation.box([0.012, 0.012, 0.12])  # a square rod: nothing to touch behind its axis
    plank.apply_translation([0, 0, 0.06])
    obj = SimObject(mesh=_export(tmp_path, "plank", plank), name="plank")
    g = Grasp.from_axes([0.0, 0.0, 0.09], [1, 0, 0], [0, 1, 0], 0.016, 1.0)  # from the side, along y
    protocol = load_protocol(overrides={"hold_time": 1.0, "shake_cycles": 0})
    (t,) = execute_grasps([g], obj, FETCH, protocol, PHYSICS).trials
    assert t.reason != "missed" and t.contact_count >= 2, t  # (a fingertip pinch of a rod may still slip)
    from grasptool.sim.execute import GraspSimulator

    monkeypatch.setattr(GraspSimulator, "_fingertips_at_origin", lambda self, grasp: grasp)
    (shallow,) = execute_grasps([g], obj, FETCH, protocol, PHYSICS).trials
    assert shallow.reason == "missed", shallow


def test_boundary_with_the_table_plane_keeps_the_gripper_above_it(repo_root):
    """Corpus telephone, evaluation pose 0: without the table, boundary's grasps put a finger
    under the handset (closing almost vertical, 1 cm above the table); with it, none is left
    that would go below the table on the way in."""
    sidecar = repo_root / "clouds" / "telephone_handset_table.gt.json"
    job = PoseJob(sidecar, "telephone_handset", 0, 0, ("boundary",), "lacquey_fetch", 1)
    r = render_pose(job)
    cloud, plane = r.cloud, r.table_plane
    mod = algorithm_module("boundary")
    blind = mod.plan(cloud, FETCH, mod.load_config())
    assert any(g.lowest_on_approach(FETCH, plane, 0.10) < 0 for g in blind.grasps)
    told = mod.plan(cloud, FETCH, algorithm_config("boundary", mod), scene=trial_scene(cloud, plane))
    assert told.extra["below_table"] > 0
    assert all(g.lowest_on_approach(FETCH, plane, 0.10) >= 0 for g in told.grasps)


def test_execution_noise_is_drawn_per_pose_and_repeats(tmp_path, monkeypatch):
    """evaluate's positioning error: pose k of an object gets its own offsets (not one offset
    shared by every pose's first grasp), and the same ones on every run."""
    from grasptool.sim.evaluate import noise_seed
    from grasptool.sim.execute import GraspSimulator

    g = Grasp.from_axes([0, 0, 0.05], [1, 0, 0], [0, 0, -1], 0.05, 1.0)

    def offset(seed: int) -> np.ndarray:
        sim = GraspSimulator.__new__(GraspSimulator)  # only the protocol is needed to draw the noise
        sim.protocol = load_protocol(None, {"position_noise": 0.005, "rotation_noise": 0.035, "seed": seed})
        return sim._perturb(g, 0).position - g.position

    seeds = [noise_seed(0, "mug", k) for k in range(5)] + [noise_seed(0, "vase", 0), noise_seed(1, "mug", 0)]
    assert len(set(seeds)) == len(seeds)
    assert seeds == [noise_seed(0, "mug", k) for k in range(5)] + [noise_seed(0, "vase", 0), noise_seed(1, "mug", 0)]
    offsets = np.array([offset(s) for s in seeds])
    assert np.all(np.linalg.norm(offsets, axis=1) > 0)
    assert len({tuple(np.round(o, 9)) for o in offsets}) == len(seeds)
    np.testing.assert_array_equal(offset(seeds[0]), offsets[0])
