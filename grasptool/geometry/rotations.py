"""Rotation matrices and unit quaternions (x, y, z, w) of grasps, converted as scipy's `Rotation`
converts them, with numpy alone.

Why not `scipy.spatial.transform.Rotation`: importing it loads all of scipy.spatial (with
scipy.sparse, scipy.linalg and scipy.special), about half a second of a one-cloud call. These
two conversions are all a grasp needs; they follow scipy's algorithms operation for operation
(Shepperd's method after an SVD orthogonalisation of non-orthogonal input; the matrix of the
normalised quaternion), so the values are scipy's to the last bit. The sign of a quaternion is
left as the method gives it (scipy's `as_quat()`); callers that serialise grasps make w >= 0.
"""

from __future__ import annotations

import numpy as np

__all__ = ["matrix_to_quat", "quat_to_matrix"]


def _norm(q: np.ndarray) -> np.ndarray:
    """Norms of (N, 4) quaternions, summed in scipy's order."""
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.sqrt(x * x + y * y + z * z + w * w)


def matrix_to_quat(matrix) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of each rotation matrix (scipy's `from_matrix().as_quat()`).

    Parameters
    ----------
    matrix : (3, 3) or (N, 3, 3) array_like
        Rotation matrices. One that is not orthogonal (Gram matrix off the identity by more than
        1e-12) is replaced by the nearest rotation (U Vᵀ of its SVD) first.

    Returns
    -------
    (4,) or (N, 4) ndarray

    Raises
    ------
    ValueError
        If a determinant is not positive (a reflection or a degenerate frame).
    """
    m = np.array(matrix, dtype=float)
    single = m.shape == (3, 3)
    if single:
        m = m[None]
    if m.ndim != 3 or m.shape[1:] != (3, 3):
        raise ValueError(f"expected a (3, 3) or (N, 3, 3) matrix, got shape {m.shape}")
    dets = np.linalg.det(m)
    if np.any(dets <= 0):
        ind = int(np.flatnonzero(dets <= 0)[0])
        raise ValueError(f"non-positive determinant (left-handed or null frame) in rotation matrix {ind}: {m[ind]}")
    gram = m @ np.transpose(m, (0, 2, 1))
    bad = np.flatnonzero(~np.all(np.isclose(gram, np.eye(3), atol=1e-12), axis=(1, 2)))
    if len(bad):
        u, _, vt = np.linalg.svd(m[bad])
        m[bad] = u @ vt
    trace = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    # Shepperd: the largest of the diagonal and the trace picks the best-conditioned formula
    choice = np.argmax(np.stack([m[:, 0, 0], m[:, 1, 1], m[:, 2, 2], trace], axis=1), axis=1)
    q = np.empty((len(m), 4))
    for i in range(3):
        rows = choice == i
        j, k = (i + 1) % 3, (i + 2) % 3
        r = m[rows]
        q[rows, i] = 1 - trace[rows] + 2 * r[:, i, i]
        q[rows, j] = r[:, j, i] + r[:, i, j]
        q[rows, k] = r[:, k, i] + r[:, i, k]
        q[rows, 3] = r[:, k, j] - r[:, j, k]
    rows = choice == 3
    r = m[rows]
    q[rows, 0] = r[:, 2, 1] - r[:, 1, 2]
    q[rows, 1] = r[:, 0, 2] - r[:, 2, 0]
    q[rows, 2] = r[:, 1, 0] - r[:, 0, 1]
    q[rows, 3] = 1 + trace[rows]
    q = q / _norm(q)[:, None]
    return q[0] if single else q


def quat_to_matrix(quat) -> np.ndarray:
    """Rotation matrix of each quaternion (x, y, z, w), normalised first (scipy's
    `from_quat().as_matrix()`).

    Parameters
    ----------
    quat : (4,) or (N, 4) array_like

    Returns
    -------
    (3, 3) or (N, 3, 3) ndarray

    Raises
    ------
    ValueError
        If a quaternion has zero norm.
    """
    q = np.array(quat, dtype=float)
    single = q.ndim == 1
    q = q.reshape(1, -1) if single else q
    if q.ndim != 2 or q.shape[1] != 4:
        raise ValueError(f"expected a (4,) or (N, 4) quaternion, got shape {np.shape(quat)}")
    norm = _norm(q)
    if np.any(norm == 0):
        raise ValueError("found a quaternion of zero norm")
    q = q / norm[:, None]
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    m = np.empty((len(q), 3, 3))
    m[:, 0, 0] = x2 - y2 - z2 + w2
    m[:, 1, 0] = 2 * (xy + zw)
    m[:, 2, 0] = 2 * (xz - yw)
    m[:, 0, 1] = 2 * (xy - zw)
    m[:, 1, 1] = -x2 + y2 - z2 + w2
    m[:, 2, 1] = 2 * (yz + xw)
    m[:, 0, 2] = 2 * (xz + yw)
    m[:, 1, 2] = 2 * (yz - xw)
    m[:, 2, 2] = -x2 - y2 + z2 + w2
    return m[0] if single else m
