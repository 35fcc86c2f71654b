"""geometry.rotations (hypothesis): the quaternion <-> matrix conversions give scipy's Rotation
values bit for bit — on random rotations, rotations near the branch points of Shepperd's method
(half turns, the identity, equal diagonal entries), slightly non-orthogonal matrices (the SVD
path), unnormalised quaternions — and refuse what scipy refuses."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from grasptool.geometry.rotations import matrix_to_quat, quat_to_matrix

seeds = st.integers(0, 2**32 - 1)
finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
quats = st.tuples(finite, finite, finite, finite).filter(lambda q: np.linalg.norm(q) > 1e-6).map(np.array)


def _special() -> np.ndarray:
    """Matrices where Shepperd's choice ties or flips: identity, half turns, axis permutations,
    and the grasp frames of axis-aligned closings and approaches."""
    out = [np.eye(3)]
    for axis in np.eye(3):
        out.append(Rotation.from_rotvec(np.pi * axis).as_matrix())
    out += [Rotation.from_rotvec(np.pi * np.array([1.0, 1.0, 0.0]) / np.sqrt(2)).as_matrix(),
            Rotation.from_rotvec(np.pi * np.ones(3) / np.sqrt(3)).as_matrix(),
            np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]]), np.array([[0.0, 1, 0], [0, 0, 1], [1, 0, 0]])]
    for x in np.vstack([np.eye(3), -np.eye(3)]):
        for z in np.vstack([np.eye(3), -np.eye(3)]):
            if abs(x @ z) < 0.5:
                out.append(np.column_stack([x, np.cross(z, x), z]))
    return np.array(out)


@settings(max_examples=200, deadline=None)
@given(seed=seeds, n=st.integers(1, 30), noise=st.sampled_from([0.0, 1e-14, 1e-9, 1e-3]))
def test_matrix_to_quat_is_scipys(seed, n, noise):
    rng = np.random.default_rng(seed)
    m = Rotation.random(n, random_state=rng).as_matrix() + noise * rng.normal(size=(n, 3, 3))
    m = m[np.linalg.det(m) > 0]
    assert np.array_equal(matrix_to_quat(m), Rotation.from_matrix(m).as_quat())
    assert np.array_equal(matrix_to_quat(m[0]), Rotation.from_matrix(m[0]).as_quat())


def test_matrix_to_quat_at_the_branch_points_is_scipys():
    m = _special()
    assert np.array_equal(matrix_to_quat(m), Rotation.from_matrix(m).as_quat())
    for one in m:
        assert np.array_equal(matrix_to_quat(one), Rotation.from_matrix(one).as_quat())


@settings(max_examples=200, deadline=None)
@given(q=st.lists(quats, min_size=1, max_size=20))
def test_quat_to_matrix_is_scipys(q):
    q = np.array(q)
    assert np.array_equal(quat_to_matrix(q), Rotation.from_quat(q).as_matrix())
    assert np.array_equal(quat_to_matrix(q[0]), Rotation.from_quat(q[0]).as_matrix())


@settings(max_examples=100, deadline=None)
@given(seed=seeds)
def test_the_round_trip_is_the_rotation(seed):
    r = Rotation.random(10, random_state=np.random.default_rng(seed)).as_matrix()
    back = quat_to_matrix(matrix_to_quat(r))
    assert np.allclose(back, r, atol=1e-12)
    assert np.allclose(np.linalg.norm(matrix_to_quat(r), axis=1), 1.0, atol=1e-15)


def test_what_scipy_refuses_is_refused():
    with pytest.raises(ValueError, match="determinant"):
        matrix_to_quat(np.diag([1.0, 1.0, -1.0]))  # a reflection
    with pytest.raises(ValueError, match="determinant"):
        matrix_to_quat(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="zero norm"):
        quat_to_matrix(np.zeros(4))
    with pytest.raises(ValueError):
        matrix_to_quat(np.eye(4))
    with pytest.raises(ValueError):
        quat_to_matrix(np.ones(3))
