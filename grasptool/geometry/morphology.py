"""Binary morphology of small 2-D images (occupancy images of a cloud seen from its viewpoint),
with numpy alone and scipy.ndimage's results.

Why not `scipy.ndimage`: importing it loads scipy.special and scipy's array-API layer, a quarter
to half a second of a one-cloud call that uses one closing and one erosion of a ~100 x 100
image. These are the same operations: an odd-sized structuring element centred on the pixel,
one iteration, everything outside the image counted as empty (scipy's `border_value=0`, so a
closing also erodes pixels at the image's edge).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CROSS", "SQUARE", "binary_closing", "binary_dilation", "binary_erosion"]

SQUARE = np.ones((3, 3), bool)  # 8-connected neighbourhood
CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], bool)  # 4-connected (generate_binary_structure(2, 1))


def _offsets(structure) -> tuple[np.ndarray, tuple[int, int]]:
    s = np.asarray(structure, bool)
    if s.ndim != 2 or s.shape[0] % 2 == 0 or s.shape[1] % 2 == 0:
        raise ValueError(f"the structuring element must be a 2-D array of odd sides, got shape {s.shape}")
    c = (s.shape[0] // 2, s.shape[1] // 2)
    return np.argwhere(s) - c, c


def _shifted(img: np.ndarray, structure, reflect: bool):
    """The image shifted by each offset of `structure` (negated if `reflect`), as views of one
    zero-padded copy: pixels off the image read as unset."""
    offsets, (ci, cj) = _offsets(structure)
    h, w = img.shape
    padded = np.zeros((h + 2 * ci, w + 2 * cj), bool)
    padded[ci:ci + h, cj:cj + w] = img
    for di, dj in (-offsets if reflect else offsets):
        yield padded[ci + di:ci + di + h, cj + dj:cj + dj + w]


def binary_erosion(image, structure=CROSS) -> np.ndarray:
    """Pixels whose every neighbour under `structure` (centred on the pixel) is set; pixels off
    the image count as unset (scipy.ndimage.binary_erosion, border_value=0).

    Parameters
    ----------
    image : (H, W) array_like of bool
    structure : (h, w) array_like of bool, odd h and w

    Returns
    -------
    (H, W) bool ndarray
    """
    img = np.asarray(image, bool)
    out = np.ones_like(img)
    for view in _shifted(img, structure, reflect=False):
        out &= view
    return out


def binary_dilation(image, structure=CROSS) -> np.ndarray:
    """Pixels with a set pixel under the reflected `structure` (scipy.ndimage.binary_dilation).

    Parameters
    ----------
    image : (H, W) array_like of bool
    structure : (h, w) array_like of bool, odd h and w

    Returns
    -------
    (H, W) bool ndarray
    """
    img = np.asarray(image, bool)
    out = np.zeros_like(img)
    # reflected: a set pixel spreads to where the structure reaches
    for view in _shifted(img, structure, reflect=True):
        out |= view
    return out


def binary_closing(image, structure=CROSS) -> np.ndarray:
    """Dilation, then erosion, by `structure` (scipy.ndimage.binary_closing, one iteration,
    border_value=0: set pixels at the image's edge are eroded).

    Parameters
    ----------
    image : (H, W) array_like of bool
    structure : (h, w) array_like of bool, odd h and w

    Returns
    -------
    (H, W) bool ndarray
    """
    return binary_erosion(binary_dilation(image, structure), structure)
