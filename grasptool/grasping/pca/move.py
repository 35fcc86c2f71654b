"""The exceptional case of chapter 3 (thesis 3.2.3): no grasp at this viewpoint, so move the camera.

The main plane of the partial cloud (largest RANSAC plane) decides the move. If its width W_m
across the principal axis is below the grasp range G_r, the camera turns to look at the plane
face-on (β = π/2 − α); otherwise it turns to look along the plane (β = α), where α is the angle
between the viewing ray and the plane. The camera position turns about the object's centroid
by the rotation of Eq 3.6 (axis-angle; scipy's Rotation builds the same matrix).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from grasptool.geometry.planes import PlaneFit, fit_plane_ransac


def main_plane(points: np.ndarray, viewpoint: np.ndarray, tol: float, iterations: int,
               seed: int, max_score_points: int = 1000) -> PlaneFit | None:
    """Largest plane by RANSAC (seeded: the same cloud gives the same plane; every hypothesis
    scored), refined by least squares on its inliers, its normal towards the camera."""
    return fit_plane_ransac(points, tol, iterations, np.random.default_rng(seed),
                            score_points=max_score_points, towards=viewpoint, miss_probability=None)


def camera_move(points: np.ndarray, viewpoint: np.ndarray, centroid: np.ndarray, y_axis: np.ndarray,
                grasp_range: float, tol: float, iterations: int, seed: int) -> dict | None:
    """The viewpoint move of 3.2.3 as a JSON-ready dict, or None without a usable main plane."""
    fit = main_plane(points, viewpoint, tol, iterations, seed)
    if fit is None:
        return None
    n = fit.plane.normal
    to_obj = centroid - viewpoint
    dist = float(np.linalg.norm(to_obj))
    d = to_obj / dist  # viewing direction, camera -> object
    alpha = float(np.arcsin(np.clip(abs(np.dot(d, n)), 0.0, 1.0)))
    # Width of the plane across the principal axis: the closing direction after the move.
    across = np.cross(n, y_axis)
    if np.linalg.norm(across) < 1e-9:  # principal axis along the normal: any in-plane axis
        across = np.cross(n, np.eye(3)[int(np.argmin(np.abs(n)))])
    across /= np.linalg.norm(across)
    w_m = float(np.ptp(points[fit.inliers] @ across))
    if w_m < grasp_range:
        case, beta = "perpendicular", float(np.pi / 2 - alpha)
        target = -n  # look at the plane face-on
    else:
        case, beta = "tangent", alpha
        target = d - np.dot(d, n) * n  # look along the plane
        if np.linalg.norm(target) < 1e-9:
            target = across
        target = target / np.linalg.norm(target)
    axis = np.cross(d, target)
    if np.linalg.norm(axis) < 1e-9:  # already there (β ≈ 0) or exactly opposite
        axis = y_axis - np.dot(y_axis, d) * d
        if np.linalg.norm(axis) < 1e-9:
            axis = across
    axis = axis / np.linalg.norm(axis)
    rot = Rotation.from_rotvec(axis * beta)  # Eq 3.6
    new_vp = centroid + rot.apply(viewpoint - centroid)
    return {
        "case": case,
        "alpha": alpha,
        "beta": beta,
        "axis": axis.tolist(),
        "pivot": centroid.tolist(),
        "from": viewpoint.tolist(),
        "to": new_vp.tolist(),
        "view_direction": rot.apply(d).tolist(),
        "main_plane": {
            "point": fit.centroid.tolist(),
            "normal": n.tolist(),
            "width": w_m,
            "inliers": len(fit.inliers),
        },
        "grasp_range": float(grasp_range),
    }
