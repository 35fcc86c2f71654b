"""geometry.morphology (hypothesis): erosion, dilation and closing equal scipy.ndimage's on
random images (sparse, dense, set pixels on the edge) with random odd structuring elements,
asymmetric ones included, and the two the C-shape search uses."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from grasptool.geometry.morphology import CROSS, SQUARE, binary_closing, binary_dilation, binary_erosion

seeds = st.integers(0, 2**32 - 1)


@st.composite
def images(draw):
    rng = np.random.default_rng(draw(seeds))
    h, w = draw(st.integers(1, 40)), draw(st.integers(1, 40))
    return rng.random((h, w)) < draw(st.sampled_from([0.05, 0.3, 0.7, 0.95]))


@st.composite
def structures(draw):
    rng = np.random.default_rng(draw(seeds))
    h, w = draw(st.sampled_from([1, 3, 5])), draw(st.sampled_from([1, 3, 5]))
    s = rng.random((h, w)) < draw(st.sampled_from([0.3, 0.7, 1.0]))
    return s


@settings(max_examples=200, deadline=None)
@given(image=images(), structure=st.one_of(structures(), st.just(SQUARE), st.just(CROSS)))
def test_the_operations_are_scipys(image, structure):
    if not structure.any():  # scipy gives an empty structure its own meaning: not used here
        structure[structure.shape[0] // 2, structure.shape[1] // 2] = True
    assert np.array_equal(binary_erosion(image, structure), ndimage.binary_erosion(image, structure))
    assert np.array_equal(binary_dilation(image, structure), ndimage.binary_dilation(image, structure))
    assert np.array_equal(binary_closing(image, structure), ndimage.binary_closing(image, structure))


def test_the_cshape_structures_are_scipys():
    assert np.array_equal(CROSS, ndimage.generate_binary_structure(2, 1))
    assert np.array_equal(SQUARE, ndimage.generate_binary_structure(2, 2))


def test_closing_fills_a_one_pixel_gap_and_erodes_the_edge():
    img = np.zeros((7, 7), bool)
    img[1:6, 1:6] = True
    img[3, 3] = False  # a sampling gap
    assert binary_closing(img, SQUARE)[3, 3]
    full = np.ones((4, 4), bool)  # outside counts as empty: the edge goes
    assert not binary_closing(full, SQUARE)[0].any()


def test_even_or_non_2d_structures_are_refused():
    with pytest.raises(ValueError):
        binary_erosion(np.ones((3, 3), bool), np.ones((2, 2), bool))
    with pytest.raises(ValueError):
        binary_dilation(np.ones((3, 3), bool), np.ones(3, bool))
