"""How the weight loads a pinch (grasptool/grasping/pinch_statics.py)."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.spatial.transform import Rotation

from grasptool.grasping.pinch_statics import pinch_levers

UP = [0.0, 0.0, 1.0]


def _levers(centre, closing, up=UP, position=(0.0, 0.0, 0.0)):
    return pinch_levers(position, closing, centre, up)


def test_centre_between_the_fingers_is_only_a_force_across_a_horizontal_line():
    n = _levers([0.0, 0.0, 0.0], [1, 0, 0])
    assert n["spin_lever"] == pytest.approx(0.0) and n["tilt_lever"] == pytest.approx(0.0)
    assert n["across_load"] == pytest.approx(1.0)
    # nearer one finger: a tilt the friction couple carries, no turn
    off = _levers([0.01, 0.0, 0.0], [1, 0, 0])
    assert off["spin_lever"] == pytest.approx(0.0) and off["tilt_lever"] == pytest.approx(0.01)


def test_centre_hanging_below_the_closing_line_is_no_torque_but_beside_it_turns_the_object():
    below = _levers([0.0, 0.0, -0.05], [1, 0, 0])
    beside = _levers([0.0, 0.02, -0.05], [1, 0, 0])
    assert below["spin_lever"] == pytest.approx(0.0) and below["tilt_lever"] == pytest.approx(0.0)
    assert beside["spin_lever"] == pytest.approx(0.02) and beside["tilt_lever"] == pytest.approx(0.0)


def test_a_vertical_pinch_does_not_turn_the_object_but_tilts_it():
    n = _levers([0.10, 0.0, 0.0], [0, 0, 1])  # the end of a bar, pinched top and bottom
    assert n["spin_lever"] == pytest.approx(0.0)
    assert n["tilt_lever"] == pytest.approx(0.10)
    assert n["across_load"] == pytest.approx(0.0)  # the weight pushes along the closing line


vec = st.lists(st.floats(-0.2, 0.2), min_size=3, max_size=3)


@settings(max_examples=60, deadline=None)
@given(centre=vec, closing=vec.filter(lambda v: np.linalg.norm(v) > 1e-2), position=vec,
       rot=st.integers(0, 2**31 - 1))
def test_the_levers_do_not_depend_on_the_frame_or_the_closing_sign(centre, closing, position, rot):
    R = Rotation.random(random_state=rot).as_matrix()
    a = _levers(centre, closing, UP, position)
    b = _levers(R @ centre, -(R @ closing), R @ UP, R @ position)
    for key in ("spin_lever", "tilt_lever", "across_load"):
        assert b[key] == pytest.approx(a[key], abs=1e-9)
    # the two levers split the weight's whole moment arm (its horizontal offset)
    lever = np.asarray(centre) - np.asarray(position)
    assert np.hypot(a["spin_lever"], a["tilt_lever"]) == pytest.approx(np.linalg.norm(lever[:2]), abs=1e-9)
