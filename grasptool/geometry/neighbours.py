"""Nearest-neighbour search over a fixed set of points: the one KD-tree of the one-cloud path.

`KDTree(points)` answers the two queries the grasp algorithms ask, with scipy's `cKDTree`
conventions so that a call site reads the same:

- `query(x, k, distance_upper_bound)`: the k nearest points of each query point, nearest first
  (normals by local PCA, the nearest cloud point of a voxel centre);
- `query_ball_point(x, r)`: every point within distance r, as sorted index lists (the obstacles
  near a gripper box).

Why not scipy's cKDTree: importing `scipy.spatial` loads scipy.sparse, scipy.linalg and
scipy.special with it, about half a second of a one-cloud call whose work takes tens of
milliseconds. pykdtree (a C k-NN search) imports in about a millisecond and returns the same
distances (computed in the same order, bit for bit). Where several points lie at exactly the
same distance from a query, the two libraries may order them, or choose among them at the k-th
place, differently; nothing else differs. The radius query is a k-NN query bounded by the radius,
its k doubled for the query points that had more neighbours inside than it returned.

pykdtree runs each query on a team of OpenMP threads. The queries of one cloud take a few
milliseconds, less than a team costs to wake and to spin down: on 2 cores at a load of 8, a
one-cloud call took 0.1 s more CPU and 0.3 s more wall time (medians) with the default team than
with one thread. So the copy of libgomp that pykdtree's wheel carries is set to one thread,
unless OMP_NUM_THREADS says otherwise; the queries are then single-threaded, as cKDTree's were.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import numpy as np
import pykdtree
from pykdtree.kdtree import KDTree as _PyKDTree

__all__ = ["KDTree"]

_FIRST_BALL_K = 32  # neighbours asked for first in a radius query (doubled where too few)


@functools.lru_cache(maxsize=1)
def _one_openmp_thread() -> None:
    """Set the OpenMP runtime bundled with pykdtree's wheel to one thread (see the module
    docstring); nothing to do for a pykdtree built against the system's OpenMP or for a user
    who set OMP_NUM_THREADS."""
    if os.environ.get("OMP_NUM_THREADS"):
        return
    import ctypes

    for lib in sorted((Path(pykdtree.__file__).parent.parent / "pykdtree.libs").glob("libgomp*")):
        try:
            ctypes.CDLL(str(lib)).omp_set_num_threads(1)
        except (OSError, AttributeError):
            pass


class KDTree:
    """A KD-tree over `points` (n, d) with cKDTree's `query` and `query_ball_point`.

    Parameters
    ----------
    points : (n, d) array_like
        The points searched (copied as float64). n may be 0: every query then finds nothing.
    leafsize : int
        Points per leaf (cKDTree's default, 16).
    """

    def __init__(self, points, leafsize: int = 16) -> None:
        data = np.ascontiguousarray(points, dtype=np.float64)
        if data.ndim != 2:
            raise ValueError(f"points must be an (n, d) array, got shape {data.shape}")
        self.data = data
        self.n, self.m = data.shape
        _one_openmp_thread()
        self._tree = _PyKDTree(data, leafsize=leafsize) if self.n else None

    def __len__(self) -> int:
        return self.n

    def _queries(self, x) -> tuple[np.ndarray, bool]:
        q = np.ascontiguousarray(x, dtype=np.float64)
        single = q.ndim == 1
        q = q.reshape(1, -1) if single else q
        if q.ndim != 2 or q.shape[1] != self.m:
            raise ValueError(f"query points must have {self.m} coordinates, got shape {np.shape(x)}")
        return q, single

    def _knn(self, q: np.ndarray, k: int, bound: float, squared: bool) -> tuple[np.ndarray, np.ndarray]:
        """(len(q), k) distances and indices; missing neighbours are (inf, n)."""
        dist = np.full((len(q), k), np.inf)
        idx = np.full((len(q), k), self.n, dtype=np.intp)
        kk = min(k, self.n)
        if kk and len(q):
            d, i = self._tree.query(q, k=kk, distance_upper_bound=None if np.isinf(bound) else bound,
                                    sqr_dists=squared)
            dist[:, :kk] = d.reshape(len(q), kk)
            idx[:, :kk] = i.reshape(len(q), kk)
            idx[:, :kk][~np.isfinite(dist[:, :kk])] = self.n  # pykdtree's "none" index, as an intp
        return dist, idx

    def query(self, x, k: int = 1, distance_upper_bound: float = np.inf):
        """The `k` nearest points of each query point, nearest first.

        Parameters
        ----------
        x : (d,) or (m, d) array_like
            Query point(s).
        k : int
            Neighbours per query point.
        distance_upper_bound : float
            Only neighbours strictly closer than this are returned.

        Returns
        -------
        distances, indices : arrays
            Shape (m, k), or (m,) for k = 1, or without the m axis for a single point, as
            cKDTree returns them. Missing neighbours (fewer than k points, or none within the
            bound) have distance inf and index n.
        """
        k = int(k)
        if k < 1:
            raise ValueError(f"k must be at least 1, got {k}")
        q, single = self._queries(x)
        dist, idx = self._knn(q, k, float(distance_upper_bound), squared=False)
        if k == 1:
            dist, idx = dist[:, 0], idx[:, 0]
        if single:
            return (dist[0], idx[0]) if k > 1 else (float(dist[0]), int(idx[0]))
        return dist, idx

    def query_ball_point(self, x, r: float):
        """The indices of all points within distance `r` (inclusive) of each query point.

        Parameters
        ----------
        x : (d,) or (m, d) array_like
            Query point(s).
        r : float
            Radius.

        Returns
        -------
        list
            For one point, the sorted list of indices; for m points, a list of m such lists.
        """
        q, single = self._queries(x)
        r = float(r)
        out: list[list[int]] = [[] for _ in range(len(q))]
        if self.n and len(q) and r >= 0:
            r2 = r * r
            # bound just above r: the search is strict, the ball inclusive; the exact test is
            # the squared distance against r², as cKDTree makes it
            bound = max(r * (1 + 1e-9), 1e-150)
            todo = np.arange(len(q))
            k = min(_FIRST_BALL_K, self.n)
            while len(todo):
                d2, idx = self._knn(q[todo], k, bound, squared=True)
                inside = d2 <= r2
                full = inside[:, -1] & (k < self.n)  # the k-th is still inside: there may be more
                for row in np.flatnonzero(~full):
                    out[todo[row]] = sorted(idx[row, inside[row]].tolist())
                todo = todo[full]
                k = min(2 * k, self.n)
        return out[0] if single else out
