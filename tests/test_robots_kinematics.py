"""Robot models: forward kinematics against the published DH formula, URDFs matching their
generator, C++ and numpy kinematics agreeing, IK reaching poses, sphere coverage."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grasptool.robots import dh_urdf
from grasptool.robots.robot import load_robot, matrix_to_pose, pose_to_matrix
from grasptool.robots.spheres import box_spheres, cylinder_spheres

UR5_D = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823]
UR5_A = [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0]
UR5_ALPHA = [math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0]


def dh_fk(q, d=UR5_D, a=UR5_A, alpha=UR5_ALPHA):
    """Standard DH, written out independently of the package: prod Rz(q) Tz(d) Tx(a) Rx(alpha)."""
    t = np.eye(4)
    for qi, di, ai, al in zip(q, d, a, alpha):
        ct, st_, ca, sa = math.cos(qi), math.sin(qi), math.cos(al), math.sin(al)
        t = t @ np.array([[ct, -st_ * ca, st_ * sa, ai * ct],
                          [st_, ct * ca, -ct * sa, ai * st_],
                          [0, sa, ca, di],
                          [0, 0, 0, 1]])
    return t


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


def test_ur5_zero_pose_flange_matches_published_values(ur5):
    # At q = 0 the UR5 flange sits at (a2 + a3, -(d4 + d6), d1 - d5) in the base frame.
    flange = ur5.forward(np.zeros(6))[ur5.model.link_index("tool0")]
    np.testing.assert_allclose(flange[:3, 3], [-0.81725, -0.19145, -0.005491], atol=1e-6)
    np.testing.assert_allclose(flange[:3, 3], dh_fk(np.zeros(6))[:3, 3], atol=1e-9)


def test_ur5_fk_matches_dh_formula_at_random_angles(ur5):
    rng = np.random.default_rng(3)
    tool0 = ur5.model.link_index("tool0")
    for q in rng.uniform(-math.pi, math.pi, size=(50, 6)):
        np.testing.assert_allclose(ur5.forward(q)[tool0], dh_fk(q), atol=1e-9)


def test_ur5_fk_at_known_angles(ur5):
    # q = (0, -pi/2, 0, -pi/2, 0, 0): arm straight up, flange at height d1 - a2 - a3 + d5.
    q = np.array([0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0, 0.0])
    p = ur5.forward(q)[ur5.model.link_index("tool0")][:3, 3]
    np.testing.assert_allclose(p, [0.0, -(0.10915 + 0.0823), 0.089159 + 0.425 + 0.39225 + 0.09465], atol=1e-6)


@pytest.mark.parametrize("name", ["ur5", "lwr4", "jaco"])
def test_committed_urdf_is_the_generator_output(name):
    text = (dh_urdf.URDF_DIR / f"{name}.urdf").read_text()
    assert text == dh_urdf.build_urdf(dh_urdf.ARMS[name])


@pytest.mark.parametrize("name", ["lwr4", "jaco"])
def test_urdf_fk_matches_dh_table(name):
    arm = dh_urdf.ARMS[name]
    robot = load_robot(name)
    rng = np.random.default_rng(5)
    tool0 = robot.model.link_index("tool0")
    for q in rng.uniform(robot.lower, robot.upper, size=(20, robot.dof)):
        d = [x[2] for x in arm.dh]
        a = [x[0] for x in arm.dh]
        al = [x[1] for x in arm.dh]
        np.testing.assert_allclose(robot.forward(q)[tool0], dh_fk(q, d, a, al), atol=1e-9)


@pytest.mark.parametrize("name", ["ur5", "lwr4", "jaco"])
def test_cpp_fk_matches_numpy_fk(name):
    from grasptool.planning.checker import make_checker

    robot = load_robot(name)
    base = pose_to_matrix([0.1, -0.2, 0.3, 0, 0, 0.3826834, 0.9238795])
    chk = make_checker(robot, base=base)
    rng = np.random.default_rng(0)
    for q in rng.uniform(robot.lower, robot.upper, size=(20, robot.dof)):
        np.testing.assert_allclose(chk.forward(q), robot.forward(q, base), atol=1e-9)


def test_ur5_joint_limits_are_pi(ur5):
    np.testing.assert_allclose(ur5.lower, -math.pi, atol=1e-8)
    np.testing.assert_allclose(ur5.upper, math.pi, atol=1e-8)


@pytest.mark.parametrize("name", ["ur5", "lwr4", "jaco"])
def test_ik_reaches_reachable_poses(name):
    robot = load_robot(name)
    rng = np.random.default_rng(11)
    for k in range(3):
        q = rng.uniform(robot.lower * 0.8, robot.upper * 0.8)
        target = robot.tool_pose(q)
        res = robot.ik(target, seed=k, max_solutions=1)
        assert len(res.solutions) == 1
        got = robot.tool_pose(res.solutions[0])
        assert np.linalg.norm(got[:3, 3] - target[:3, 3]) < 1e-4
        assert np.linalg.norm(got[:3, :3] - target[:3, :3]) < 3e-3
        assert np.all(res.solutions[0] >= robot.lower) and np.all(res.solutions[0] <= robot.upper)


def test_ik_is_seeded(ur5):
    target = ur5.tool_pose(np.array([0.3, -1.2, 1.4, -1.5, -1.2, 0.4]))
    a = ur5.ik(target, seed=4, reference=np.zeros(6) + 2.0, max_solutions=3)
    b = ur5.ik(target, seed=4, reference=np.zeros(6) + 2.0, max_solutions=3)
    np.testing.assert_array_equal(a.solutions, b.solutions)


def test_pose_round_trip():
    pose = [0.1, 0.2, 0.3, 0.0, 0.0, 0.3826834, 0.9238795]
    np.testing.assert_allclose(matrix_to_pose(pose_to_matrix(pose)), pose, atol=1e-6)


@settings(max_examples=30, deadline=None)
@given(r=st.floats(0.01, 0.1), length=st.floats(0.005, 0.6), seed=st.integers(0, 1000))
def test_cylinder_spheres_cover_the_cylinder(r, length, seed):
    centers, radii = cylinder_spheres(r, length)
    rng = np.random.default_rng(seed)
    n = 2000
    rad = r * np.sqrt(rng.random(n))
    th = rng.random(n) * 2 * np.pi
    pts = np.column_stack([rad * np.cos(th), rad * np.sin(th), (rng.random(n) - 0.5) * length])
    d = np.linalg.norm(pts[:, None] - centers[None], axis=2) - radii[None]
    assert (d.min(axis=1) <= 1e-9).all()
    # and not wildly larger than the cylinder
    assert radii.max() <= r * math.sqrt(1.25) + 1e-12 or length < r


@settings(max_examples=30, deadline=None)
@given(size=st.tuples(st.floats(0.01, 0.3), st.floats(0.01, 0.3), st.floats(0.01, 0.3)), seed=st.integers(0, 1000))
def test_box_spheres_cover_the_box(size, seed):
    centers, radii = box_spheres(size)
    rng = np.random.default_rng(seed)
    pts = (rng.random((2000, 3)) - 0.5) * np.array(size)
    d = np.linalg.norm(pts[:, None] - centers[None], axis=2) - radii[None]
    assert (d.min(axis=1) <= 1e-9).all()
