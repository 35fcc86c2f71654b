"""Planes: the one plane type (unit normal and offset, n·p + offset = 0), its least-squares fit
and the seeded RANSAC fit that finds the largest plane of a cloud.

The table of segmentation (thesis 3.2.2 step 1) and the main plane of pca's camera move
(thesis 3.2.3) are both this fit; they differ only in their parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Plane:
    """The plane n·p + offset = 0 with a unit normal n; the normal's side is positive.

    Parameters
    ----------
    normal : (3,) array
        Unit normal.
    offset : float
        Offset d of n·p + d = 0 (m): minus the distance of the plane from the origin along n.
    """

    normal: np.ndarray
    offset: float

    @classmethod
    def through(cls, point: np.ndarray, normal: np.ndarray) -> Plane:
        """The plane through `point` with the direction of `normal` (normalised here)."""
        n = np.asarray(normal, float)
        n = n / np.linalg.norm(n)
        return cls(n, -float(n @ np.asarray(point, float)))

    @classmethod
    def from_coefficients(cls, abcd) -> Plane:
        """The plane a·x + b·y + c·z + d = 0 of four coefficients, scaled to a unit normal.

        Raises ValueError when (a, b, c) is zero."""
        p = np.asarray(abcd, float).reshape(4)
        norm = float(np.linalg.norm(p[:3]))
        if not norm > 0:
            raise ValueError("plane coefficients: the normal (a, b, c) is zero")
        return cls(p[:3] / norm, float(p[3]) / norm)

    def coefficients(self) -> np.ndarray:
        """[a, b, c, d] with (a, b, c) the unit normal."""
        return np.r_[self.normal, self.offset]

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Distance of each point (N, 3) from the plane (m), positive on the normal's side."""
        return points @ self.normal + self.offset

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Unsigned distance of each point (N, 3) from the plane (m)."""
        return np.abs(self.signed_distance(points))

    def project(self, points: np.ndarray) -> np.ndarray:
        """The foot of each point (N, 3) on the plane."""
        return points - self.signed_distance(points)[:, None] * self.normal

    def facing(self, point: np.ndarray) -> Plane:
        """This plane with its normal turned, if need be, so that `point` is on its positive side
        (a point on the plane keeps the normal)."""
        if float(np.dot(np.asarray(point, float), self.normal) + self.offset) < 0:
            return Plane(-self.normal, -self.offset)
        return self

    def transformed(self, pose: np.ndarray) -> Plane:
        """The plane moved by the rigid 4x4 transform `pose` (points p -> R p + t)."""
        n = pose[:3, :3] @ self.normal
        return Plane(n, float(self.offset - n @ pose[:3, 3]))


@dataclass(frozen=True)
class PlaneFit:
    """A plane fitted to a cloud and the points it was fitted to.

    Parameters
    ----------
    plane : Plane
        The least-squares plane of the inliers, its normal towards the fit's `towards` point.
    inliers : (K,) int array
        Indices into the fitted points of the plane's inliers (the points the least-squares
        refit used).
    centroid : (3,) array
        Mean of the inliers, a point on the plane.
    """

    plane: Plane
    inliers: np.ndarray
    centroid: np.ndarray


def fit_plane_lstsq(points: np.ndarray, towards: np.ndarray | None = None) -> tuple[Plane, np.ndarray]:
    """Least-squares plane of three or more points (total least squares: the normal is the
    direction of least spread, from the SVD of the centred points).

    Parameters
    ----------
    points : (N, 3) array, N >= 3
    towards : (3,) array, optional
        A point the normal should face (a sensor's viewpoint); without it the SVD's sign stays.

    Returns
    -------
    plane : Plane
    centroid : (3,) array
        Mean of the points (on the plane).
    """
    centroid = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centroid, full_matrices=False)
    normal = vt[2]
    if towards is not None and np.dot(towards - centroid, normal) < 0:
        normal = -normal
    return Plane(normal, -float(normal @ centroid)), centroid


def fit_plane_ransac(points: np.ndarray, threshold: float, iterations: int, rng: np.random.Generator,
                     *, score_points: int = 4000, towards: np.ndarray | None = None,
                     normal_hint=None, max_tilt_deg: float = 90.0,
                     miss_probability: float | None = 1e-3) -> PlaneFit | None:
    """Largest plane by RANSAC, refined by least squares on its inliers.

    All hypotheses (planes through 3 random points) are drawn up front and scored in vectorised
    batches on a fixed random subset of the points: the inlier ratio is what matters, and the
    result is deterministic for a seed (unlike a multi-threaded implementation). The first
    hypothesis with the most inliers wins.

    Parameters
    ----------
    points : (N, 3) array
    threshold : float
        Inlier distance to the plane (m), inclusive.
    iterations : int
        Hypotheses drawn.
    rng : numpy Generator
        Draws the hypotheses, then the scoring subset.
    score_points : int
        Size of the scoring subset (all points when there are no more).
    towards : (3,) array, optional
        The fitted normal faces this point (the sensor: the normal is the table's up).
    normal_hint : (3,) array, optional
        Expected normal: hypotheses tilted more than `max_tilt_deg` from it (either sign) are
        dropped.
    max_tilt_deg : float
    miss_probability : float or None
        Stop scoring once enough hypotheses were tried that the chance of never having drawn
        three inliers of the best plane so far is below this (adaptive RANSAC; 1e-3 is 99.9 %
        confidence); None scores every hypothesis.

    Returns
    -------
    PlaneFit or None
        None with fewer than 3 points, no valid hypothesis or fewer than 3 inliers.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> pts = np.c_[rng.uniform(-1, 1, (500, 2)), np.zeros(500)]
    >>> fit = fit_plane_ransac(pts, 0.01, 50, rng, towards=np.array([0, 0, 1.0]))
    >>> np.round(fit.plane.normal, 6).tolist(), len(fit.inliers)
    ([0.0, 0.0, 1.0], 500)
    """
    n = len(points)
    if n < 3:
        return None
    samples = rng.integers(0, n, size=(iterations, 3))  # repeated indices give a zero normal: dropped
    a, b, c = points[samples[:, 0]], points[samples[:, 1]], points[samples[:, 2]]
    normals = np.cross(b - a, c - a)
    norm = np.linalg.norm(normals, axis=1)
    valid = norm > 1e-12
    normals[valid] /= norm[valid, None]
    if normal_hint is not None:
        hint = np.asarray(normal_hint, float)
        hint = hint / np.linalg.norm(hint)
        valid &= np.abs(normals @ hint) >= np.cos(np.radians(max_tilt_deg))
    if not valid.any():
        return None
    normals, a = normals[valid], a[valid]
    offsets = -np.einsum("ij,ij->i", normals, a)
    score_pts = points if n <= score_points else points[rng.choice(n, score_points, replace=False)]
    best = _best_hypothesis(score_pts, normals, offsets, threshold, miss_probability)
    inliers = np.flatnonzero(np.abs(points @ normals[best] + offsets[best]) <= threshold)
    if len(inliers) < 3:
        return None
    plane, centroid = fit_plane_lstsq(points[inliers], towards)
    return PlaneFit(plane, inliers, centroid)


def _best_hypothesis(score_pts: np.ndarray, normals: np.ndarray, offsets: np.ndarray,
                     threshold: float, miss_probability: float | None, batch: int = 64) -> int:
    """Index of the first hypothesis with the most points of `score_pts` within `threshold`."""
    m = len(score_pts)
    best_count, best = -1, 0
    needed = len(normals)
    for start in range(0, len(normals), batch):
        if start >= needed:
            break
        nb = normals[start:start + batch]
        # element-wise rather than a matrix product: a (m,3)x(3,64) product is too small to
        # gain from BLAS and pays for its threads on a busy machine
        dist = np.abs(score_pts[:, 0:1] * nb[:, 0] + score_pts[:, 1:2] * nb[:, 1]
                      + score_pts[:, 2:3] * nb[:, 2] + offsets[start:start + batch])
        counts = (dist <= threshold).sum(axis=0)
        i = int(np.argmax(counts))
        if counts[i] > best_count:
            best_count, best = int(counts[i]), start + i
            if miss_probability is not None:
                # hypotheses needed to draw 3 inliers but with `miss_probability`
                w3 = (best_count / m) ** 3
                needed = len(normals) if w3 <= 0 else (
                    0 if w3 >= 1 else int(np.ceil(np.log(miss_probability) / np.log1p(-w3))))
    return best
