"""The table of tested C-shapes: one row per (normal, angle) candidate, typed columns.

`cshape.plan` returns it as `features["cshapes"]` (drawn by `grasptool cshape --log`, listed by
`--include-rejected`); `cshape.evaluate_normal` returns the rows of one normal.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from grasptool.grasping.cshape.geometry import CShape
from grasptool.grasping.cshape.screen import REASONS, Frames

# the steps 7-8 columns, NaN where a candidate did not get that far (rejected by the screen)
GEOMETRY_COLUMNS = ("width", "sigma", "variance", "variance_sum", "k_theta", "k_xi", "enclosed", "side_points",
                    "contact_width", "extent", "round", "circle_residual", "steep")


@dataclass
class CandidateTable:
    """Every tested C-shape: where it is, why it failed (`reason` indexes `reasons`, 0 = ok),
    and for those that reached steps 7-8 their measures. `grasps` maps a row to its emitted
    grasp (rows that pass every test). Columns can also be read by name, `table["zc"]`."""

    shape: CShape
    normal_index: np.ndarray  # (C,) into the down-sampled normals
    delta: np.ndarray  # (C,) angle of the C axis about the normal (rad)
    reason: np.ndarray  # (C,) int
    zc: np.ndarray  # (C,) centre height above the normal's point
    centre: np.ndarray  # (C, 3)
    x: np.ndarray  # (C, 3) C axis
    y: np.ndarray  # (C, 3) closing direction
    z: np.ndarray  # (C, 3) the normal (approach = -z)
    coll_visible: np.ndarray  # (C,) object points in the C or its approach corridor
    coll_unseen: np.ndarray  # (C,) manmade points in it
    width: np.ndarray
    sigma: np.ndarray
    variance: np.ndarray
    variance_sum: np.ndarray
    k_theta: np.ndarray
    k_xi: np.ndarray
    enclosed: np.ndarray
    side_points: np.ndarray
    contact_width: np.ndarray
    extent: np.ndarray
    round: np.ndarray  # 1.0 / 0.0 where measured
    circle_residual: np.ndarray
    steep: np.ndarray
    position: np.ndarray  # (C, 3) the emitted grasp's position where measured
    # per normal (M = C / K): its point, the normal and the C frames
    points: np.ndarray
    normals: np.ndarray
    frames: Frames
    grasps: dict = field(default_factory=dict)  # row -> Grasp
    reasons: tuple = REASONS

    def __len__(self) -> int:
        return len(self.reason)

    def __getitem__(self, name: str):
        return getattr(self, name)

    def __contains__(self, name: str) -> bool:
        return name in {f.name for f in fields(self)}

    @staticmethod
    def allocate(shape: CShape, angles: np.ndarray, points: np.ndarray, normals: np.ndarray, frames: Frames,
                 normal_index: np.ndarray) -> "CandidateTable":
        """The rows of the C-shapes about `normals` (M, 3) at `points`, one per angle, in that
        order, before any test: reason 0, measures NaN."""
        M, K = len(normals), len(angles)
        nan = {name: np.full(M * K, np.nan) for name in GEOMETRY_COLUMNS}
        return CandidateTable(
            shape, np.repeat(np.asarray(normal_index, int), K), np.tile(angles, M), np.zeros(M * K, int),
            np.full(M * K, np.nan), np.full((M * K, 3), np.nan), frames.x.reshape(-1, 3), frames.y.reshape(-1, 3),
            np.repeat(normals, K, axis=0), np.zeros(M * K, int), np.zeros(M * K, int),
            position=np.full((M * K, 3), np.nan), points=points, normals=normals, frames=frames, **nan)

    def head(self, m: int) -> "CandidateTable":
        """The rows of the first m normals."""
        K = len(self) // max(len(self.normals), 1)
        cols = {f.name: getattr(self, f.name)[: m * K] for f in fields(CandidateTable) if f.name in _ROW_COLUMNS}
        fr = Frames(self.frames.a[:m], self.frames.b[:m], self.frames.x[:m], self.frames.y[:m])
        return CandidateTable(self.shape, points=self.points[:m], normals=self.normals[:m], frames=fr,
                              grasps={r: g for r, g in self.grasps.items() if r < m * K}, **cols)

    def counts(self) -> dict[str, int]:
        """Candidates per reason name (ok included)."""
        return {name: int((self.reason == i).sum()) for i, name in enumerate(self.reasons)}

    def grasp_metrics(self, row: int, rank: int, point_index: int) -> dict:
        """The metrics an emitted grasp carries (docs/cshape.md), from its row; `rank` is its
        normal's place in the search order, `point_index` the normal's point in the cloud."""
        return {
            "sigma": float(self.sigma[row]), "variance": float(self.variance[row]),
            "variance_sum": float(self.variance_sum[row]), "delta": float(self.delta[row]),
            "delta_deg": float(np.degrees(self.delta[row])), "normal_index": int(self.normal_index[row]),
            "normal_rank": int(rank), "point_index": int(point_index), "zc": float(self.zc[row]),
            "k_theta": float(self.k_theta[row]), "k_xi": float(self.k_xi[row]),
            "enclosed_points": int(self.enclosed[row]), "side_points": int(self.side_points[row]),
            "extent": float(self.extent[row]), "contact_width": float(self.contact_width[row]),
            "round": bool(self.round[row]), "circle_residual": float(self.circle_residual[row]),
            "collisions_visible": int(self.coll_visible[row]), "collisions_unseen": int(self.coll_unseen[row]),
        }

    def rejected_rows(self) -> dict:
        """`extra.tested_candidates` of `--include-rejected`: every row's normal, angle, reason, zc."""
        return {"fields": ["normal_index", "delta_deg", "reason", "zc"],
                "rows": [[int(i), round(float(np.degrees(d)), 6), self.reasons[int(r)], round(float(z), 6)]
                         for i, d, r, z in zip(self.normal_index, self.delta, self.reason, self.zc)]}


_ROW_COLUMNS = {f.name for f in fields(CandidateTable)} - {"shape", "points", "normals", "frames", "grasps", "reasons"}
