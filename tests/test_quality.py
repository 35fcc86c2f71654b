"""Force balance and the independent ground-truth checks of grasptool.grasping.quality."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from grasptool.grasping.quality import MUS, MeshChecker, antipodal, force_balance, line_slope
from grasptool.grasp_types import Grasp, load_gripper

FETCH = load_gripper("lacquey_fetch")


@pytest.fixture(scope="module")
def box_checker():
    # 6 x 8 x 12 cm box standing on the table (z = 0)
    mesh = trimesh.creation.box((0.06, 0.08, 0.12))
    mesh.apply_translation((0, 0, 0.06))
    return MeshChecker(mesh, table_plane=[0, 0, 1, 0])


def test_force_balance_and_slope():
    x = np.linspace(-0.01, 0.01, 7)
    assert line_slope(np.column_stack([x, 0.5 * x + 1])) == pytest.approx(0.5)
    assert line_slope(np.column_stack([np.zeros(4), np.arange(4.0)])) == 0.0  # a vertical column
    assert force_balance(0.0, 0.0) == 0.0
    assert force_balance(1.0, -1.0) == pytest.approx(np.pi / 2)


def top_grasp(z=0.10, closing=(1.0, 0.0, 0.0), width=0.064):
    # from above, fingers across the 6 cm side
    return Grasp.from_axes([0, 0, z], closing, [0, 0, -1], width, 1.0)


def test_free_grasp_is_free(box_checker):
    col = box_checker.collision(top_grasp(), FETCH)
    assert col.free, col


def test_palm_in_the_box_collides(box_checker):
    col = box_checker.collision(top_grasp(z=0.02), FETCH)  # palm at z 0.02 + 0.09 .. : in the box
    assert not col.free and col.by_box["palm"] > 0


def test_finger_through_the_box_collides(box_checker):
    # closing along the 8 cm side from the front face: the open fingers (11.5 cm apart) clear
    # it, but along the 6 cm side with the grasp shifted sideways one finger cuts the box
    g = Grasp.from_axes([0.05, 0, 0.10], [1, 0, 0], [0, 0, -1], 0.064, 1.0)
    col = box_checker.collision(g, FETCH)
    assert not col.free and col.surface_hits > 0


def test_below_table(box_checker):
    g = Grasp.from_axes([0.0, 0.0, 0.02], [0, 1, 0], [1, 0, 0], 0.05, 1.0)  # side grasp 2 cm up
    col = box_checker.collision(g, FETCH)
    assert col.below_table > 0 and not col.free


def test_box_swallowed_whole_counts():
    big = trimesh.creation.box((0.5, 0.5, 0.5))
    col = MeshChecker(big, spacing=0.01).collision(top_grasp(z=0.0), FETCH)
    assert col.inside_hits > 0 and not col.free


def test_antipodal_across_faces(box_checker):
    a = box_checker.antipodal(top_grasp(z=0.10))
    assert all(a.ok[mu] for mu in MUS)
    assert np.allclose(a.angles, 0, atol=1e-6)
    assert a.contact_distance == pytest.approx(0.06, abs=1e-5)


def test_antipodal_tilted_line_needs_friction(box_checker):
    # the closing line tilted 30 deg in the horizontal plane: the normals are 30 deg off
    c = np.array([np.cos(np.radians(30)), np.sin(np.radians(30)), 0])
    a = box_checker.antipodal(top_grasp(z=0.06, closing=c, width=0.1))
    assert np.allclose(np.degrees(a.angles), 30, atol=1e-3)
    assert a.ok == {0.2: False, 0.4: False, 0.6: True, 0.8: True}  # tan 30 = 0.577


def test_antipodal_misses_and_too_narrow(box_checker):
    miss = box_checker.antipodal(top_grasp(z=0.30))
    assert miss.contacts is None and not any(miss.ok.values()) and "misses" in miss.reason
    narrow = box_checker.antipodal(top_grasp(z=0.06, width=0.03))
    assert narrow.contacts is None and "inside" in narrow.reason
    # the same grasp judged with the fingers open to the gripper's opening finds the faces
    assert antipodal(top_grasp(z=0.06, width=0.03), box_checker, opening=FETCH.max_opening).ok[0.2]
