"""The cshape log draws each rejected candidate in its reason's colour: `REASON_COLORS` (the
command) must name exactly the reasons of `grasping.cshape.REASONS` (the algorithm), so that a
reason added to, renamed in or dropped from the algorithm fails here instead of turning grey."""

from __future__ import annotations

import numpy as np

from grasptool.commands.cshape import REASON_COLORS
from grasptool.grasping.cshape import REASONS


def test_every_cshape_reason_has_a_colour_and_no_colour_is_left_over():
    assert set(REASON_COLORS) == set(REASONS)
    assert len(REASONS) == len(set(REASONS))


def test_the_colours_are_distinct_rgba():
    rgba = np.array([REASON_COLORS[r] for r in REASONS])
    assert rgba.shape == (len(REASONS), 4)
    assert np.all((rgba >= 0) & (rgba <= 1))
    assert len({tuple(c) for c in rgba}) == len(REASONS)  # one reason, one colour
