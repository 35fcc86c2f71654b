"""Principal axes and oriented boxes of point sets.

`pca_frame` is the centroid and principal axes of the thesis's Eq 3.1 / 3.2 (the PCA algorithm,
the boundary algorithm's main plane, feature frames); `box_in_axes` is the box of a cloud whose
faces are normal to given axes; `pca_box` is the moment-of-inertia box (PCL's
MomentOfInertiaEstimation, thesis 5.2.3): the PCA axes ordered by the cloud's extent along them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PCAFrame:
    centroid: np.ndarray  # (3,)
    eigenvalues: np.ndarray  # (3,) descending
    axes: np.ndarray  # (3,3) columns = eigenvectors, matching eigenvalues (right-handed)


@dataclass(frozen=True)
class OrientedBox:
    center: np.ndarray  # (3,)
    rotation: np.ndarray  # (3,3) columns = box axes, sorted by extent, largest first
    extents: np.ndarray  # (3,) full side lengths, descending


def pca_frame(points: np.ndarray) -> PCAFrame:
    """Centroid (Eq 3.1) and principal axes of the covariance (Eq 3.2), largest first.

    Parameters
    ----------
    points : (N, 3) array, m.

    Returns
    -------
    PCAFrame
        Centroid, eigenvalues (descending, m^2) and axes (columns): each axis's largest-magnitude
        component made positive (so the frame does not depend on the solver's signs), then the
        third flipped if needed for a right-handed frame.
    """
    pts = np.asarray(points, float)
    c = pts.mean(axis=0)
    d = pts - c
    cov = d.T @ d / max(len(pts) - 1, 1)
    w, v = np.linalg.eigh(cov)
    order = np.argsort(w)[::-1]
    w, v = w[order], v[:, order]
    # Deterministic signs: each axis points so its largest-magnitude component is positive.
    flip = np.sign(v[np.argmax(np.abs(v), axis=0), np.arange(3)])
    v = v * np.where(flip == 0, 1, flip)
    if np.linalg.det(v) < 0:
        v[:, 2] = -v[:, 2]
    return PCAFrame(c, w, v)


def box_in_axes(points: np.ndarray, origin: np.ndarray, axes: np.ndarray) -> OrientedBox:
    """The smallest box of `points` with faces normal to the columns of `axes`.

    Parameters
    ----------
    points : (N, 3) array, m.
    origin : (3,) array
        Any point; the local coordinates are taken from it (the centroid, for a PCA frame).
    axes : (3, 3) array
        Orthonormal columns, kept in their order (not sorted by extent).

    Returns
    -------
    OrientedBox
        Centred on the middle of the extents; `extents` = max - min along each axis.
    """
    local = (np.asarray(points, float) - origin) @ axes
    lo, hi = local.min(axis=0), local.max(axis=0)
    return OrientedBox(origin + axes @ ((lo + hi) / 2), axes, hi - lo)


def pca_box(points: np.ndarray) -> OrientedBox:
    """Moment-of-inertia box (thesis 5.2.3, PCL's MomentOfInertiaEstimation): the PCA axes,
    ordered by the cloud's extent along them (largest first; equal extents keep the PCA order),
    right-handed (the third axis flipped if needed), centred on the extents' middle.

    Examples
    --------
    >>> corners = np.array(np.meshgrid([0, 0.05], [0, 0.2], [0, 0.1])).reshape(3, -1).T  # a 5 x 20 x 10 cm box
    >>> np.round(pca_box(corners).extents, 3).tolist()
    [0.2, 0.1, 0.05]
    """
    f = pca_frame(points)
    box = box_in_axes(points, f.centroid, f.axes)
    order = np.argsort(-box.extents, kind="stable")
    axes = f.axes[:, order]
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    return OrientedBox(box.center, axes, box.extents[order])
