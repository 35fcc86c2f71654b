"""The support plane for the C-shape search: given, found by RANSAC, or assumed below the object.

The algorithm normally gets a segmented object cloud (no table points); the table may still be
there (an unsegmented scan) or be known from segmentation. No grasp may put the C-shape or the
gripper's boxes through it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasptool.geometry.planes import Plane, fit_plane_ransac
from grasptool.grasping.cshape.config import TableConfig


@dataclass(frozen=True)
class SupportPlane(Plane):
    """The plane the object stands on, as the C-shape search uses it: a `geometry.Plane` (its
    normal towards the object's side) and where it came from."""

    source: str = "config"  # "config" | "ransac" | "support"
    removed: int = 0  # table points taken out of the object cloud

    def height(self, points: np.ndarray) -> np.ndarray:
        """Signed height of each point above the table (m)."""
        return self.signed_distance(np.asarray(points))

    def as_list(self) -> list[float]:
        return [float(v) for v in self.normal] + [float(self.offset)]


def find_table(points: np.ndarray, viewpoint: np.ndarray, frame: str, cfg: TableConfig,
               rng: np.random.Generator) -> tuple[SupportPlane | None, np.ndarray]:
    """Returns the table (or None) and the mask of points that belong to the object.

    - mode "plane": cfg.plane [a, b, c, d] (a·x + b·y + c·z + d = 0), oriented towards the object.
    - mode "auto": a RANSAC plane within max_tilt_deg of `up` holding at least
      min_inlier_fraction of the points, with (almost) everything else above it, is the table
      and its points are dropped; a flat face of the object fails the "everything above" test.
      Without such a plane, and when `support_fallback` is set, the cloud is in a world frame
      (not "camera") and `up` is given, the object is taken to stand on a plane normal to `up`
      through its lowest point. Otherwise there is no table.
    - mode "none": no table."""
    keep = np.ones(len(points), bool)
    if cfg.mode == "none":
        return None, keep
    if cfg.mode == "plane":
        if cfg.plane is None:
            from grasptool.errors import ConfigError

            raise ConfigError("table.mode is 'plane' but table.plane is not set")
        n = np.asarray(cfg.plane[:3], float)
        norm = np.linalg.norm(n)
        if norm < 1e-12:
            from grasptool.errors import ConfigError

            raise ConfigError("table.plane: the normal (a, b, c) is zero")
        n, d = n / norm, float(cfg.plane[3]) / norm
        if np.median(points @ n + d) < 0:
            n, d = -n, -d
        return SupportPlane(n, d, "config"), keep
    up = None if cfg.up is None else np.asarray(cfg.up, float) / np.linalg.norm(cfg.up)
    # segmentation's table fit (perception/segment.py), with this config's threshold and tilt
    fit = fit_plane_ransac(points, cfg.ransac_threshold, cfg.ransac_iterations, rng, towards=viewpoint,
                           normal_hint=up, max_tilt_deg=cfg.max_tilt_deg) if len(points) >= 50 else None
    plane = None if fit is None else fit.plane
    if plane is not None:
        h = plane.signed_distance(points)
        inl = np.abs(h) <= cfg.ransac_threshold
        rest = h[~inl]
        if inl.mean() >= cfg.min_inlier_fraction and len(rest) >= 20 and np.mean(rest > 0) >= 0.95:
            keep = h > cfg.ransac_threshold
            return SupportPlane(plane.normal, plane.offset, "ransac", int((~keep).sum())), keep
    if cfg.support_fallback and up is not None and frame != "camera":
        return SupportPlane(up, -float(np.min(points @ up)), "support"), keep
    return None, keep
