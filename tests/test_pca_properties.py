"""pca: the result moves with the scene (hypothesis): a rigid transform of cloud and viewpoint
together transforms the grasps and leaves every metric unchanged."""

from __future__ import annotations

import numpy as np
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from grasptool.cloud import Cloud
from grasptool.grasping.pca import load_config, plan
from grasptool.grasp_types import load_gripper

CFG = load_config()
GRIPPER = load_gripper("pr2")


def _object_view():
    # An irregular, non-symmetric object: a frustum with a bulge, seen from one side.
    cyl = trimesh.creation.cylinder(radius=1.0, height=0.2, sections=64)
    v = cyl.vertices.copy()
    r = 0.028 - 0.06 * v[:, 2] + 0.004 * np.cos(v[:, 2] * 30.0)
    v[:, :2] *= r[:, None]
    v[:, 0] *= 1.15  # elliptic section
    mesh = trimesh.Trimesh(v, cyl.faces)
    vp = np.array([0.45, 0.12, 0.25])
    pts, face = trimesh.sample.sample_surface(mesh, 16000, seed=7)
    keep = np.einsum("ij,ij->i", mesh.face_normals[face], vp - pts) > 0
    return pts[keep], vp


POINTS, VIEWPOINT = _object_view()
BASE = plan(Cloud(points=POINTS, viewpoint=VIEWPOINT), GRIPPER, CFG, all_candidates=True)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(quat=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.2),
       shift=st.lists(st.floats(-2, 2), min_size=3, max_size=3))
def test_rigid_transform_of_cloud_and_viewpoint_moves_the_grasps(quat, shift):
    rot = Rotation.from_quat(quat)
    t = np.array(shift)
    moved = Cloud(points=rot.apply(POINTS) + t, viewpoint=rot.apply(VIEWPOINT) + t)
    res = plan(moved, GRIPPER, CFG, all_candidates=True)
    assert res.status == BASE.status == "ok"
    assert len(res.grasps) == len(BASE.grasps)
    for a, b in zip(BASE.grasps, res.grasps):
        np.testing.assert_allclose(rot.apply(a.position) + t, b.position, atol=1e-6)
        # the closing axis may flip with the principal axis' sign: the same parallel-jaw grasp
        assert abs(rot.apply(a.closing) @ b.closing) > 1 - 1e-9
        assert rot.apply(a.approach) @ b.approach > 1 - 1e-9
        assert abs(a.width - b.width) < 1e-6
        for key in ("xoy_angle", "xoz_dz", "zone"):
            assert abs(a.metrics[key] - b.metrics[key]) < 1e-6


HAND, HEAD = np.array([0.45, 0.12, 0.25]), np.array([-0.1, 0.5, 0.6])


def _two_view_cloud():
    cyl = trimesh.creation.cylinder(radius=1.0, height=0.2, sections=64)
    v = cyl.vertices.copy()
    v[:, :2] *= (0.028 - 0.05 * v[:, 2])[:, None]
    v[:, 1] *= 0.85
    mesh = trimesh.Trimesh(v, cyl.faces)
    parts = []
    for k, vp in enumerate((HAND, HEAD)):
        pts, face = trimesh.sample.sample_surface(mesh, 9000, seed=11 + k)
        parts.append(pts[np.einsum("ij,ij->i", mesh.face_normals[face], vp - pts) > 0])
    return np.vstack(parts)


BIG = _two_view_cloud()
BASE_TWO = plan(Cloud(points=BIG), GRIPPER, CFG, viewpoints=np.stack([HAND, HEAD]))


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(quat=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.2),
       shift=st.lists(st.floats(-2, 2), min_size=3, max_size=3))
def test_two_camera_result_moves_with_the_scene(quat, shift):
    rot, t = Rotation.from_quat(quat), np.array(shift)
    res = plan(Cloud(points=rot.apply(BIG) + t), GRIPPER, CFG,
               viewpoints=np.stack([rot.apply(HAND) + t, rot.apply(HEAD) + t]))
    assert res.status == BASE_TWO.status == "ok"
    assert res.extra["n_viewpoints"] == BASE_TWO.extra["n_viewpoints"]
    a, b = BASE_TWO.grasps[0], res.grasps[0]
    assert a.metrics["viewpoint"] == b.metrics["viewpoint"]
    np.testing.assert_allclose(rot.apply(a.position) + t, b.position, atol=1e-6)
    assert abs(rot.apply(a.closing) @ b.closing) > 1 - 1e-9
    assert abs(a.metrics["xoz_dz"] - b.metrics["xoz_dz"]) < 1e-9
