"""The eikonal relaxation's faster form (the solver holds only the entries of free targets, and
entries that cannot lower their target's time are skipped) against the straightforward one it
replaced (every entry of every tetrahedron, every entry touching a changed node recomputed):
the same times bit for bit and the same number of sweeps."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull, Delaunay

from grasptool.grasping.concavity import field as cf


def _reference(nodes, tets, fixed, fixed_values, initial, lower=None, max_sweeps=300, tol=1e-9, skipped=None):
    """The relaxation as it was: all 4M entries, no bound. With `skipped` (a list), also records
    per sweep how many entries the faster form skips and whether any of them would have lowered
    its target's time."""
    T = np.where(fixed, fixed_values, initial).astype(float)
    lower = np.full(len(nodes), -np.inf) if lower is None else np.where(fixed, -np.inf, lower)
    solver = cf._LocalSolver(nodes, tets)
    free_entry = ~fixed[solver.t]
    changed = np.ones(len(nodes), bool)
    sweeps = 0
    for sweeps in range(1, max_sweeps + 1):
        active = np.flatnonzero(free_entry & (changed[solver.a] | changed[solver.b] | changed[solver.c]))
        if active.size == 0:
            sweeps -= 1
            break
        cand = solver.update(T, active)
        if skipped is not None:
            gone = np.setdiff1d(active, cf._may_improve(solver, T, active))
            lowers = cand[np.searchsorted(active, gone)] < T[solver.t[gone]]
            skipped.append((len(gone), int(lowers.sum())))
        new = T.copy()
        np.minimum.at(new, solver.t[active], cand)
        new = np.maximum(new, lower)
        changed = new < T - tol
        T = new
        if not changed.any():
            break
    return T, sweeps


def _torus_problem():
    m = trimesh.creation.torus(major_radius=0.05, minor_radius=0.015, major_sections=48, minor_sections=24)
    v, f = np.asarray(m.vertices), np.asarray(m.faces)
    field = cf.concavity_field(v, f, hull_margin=0.002, hull_max_edge=0.015, sample_spacing=0.008)
    nodes, tets = field.free.nodes, field.free.tets
    hull = ConvexHull(v)
    phi = cf.hull_signed_distance(nodes, hull.equations, hull)
    fixed = phi <= 1e-6 * float(np.ptp(v, axis=0).max())
    return nodes, tets, fixed, np.minimum(phi, 0.0), cf.dijkstra_from(nodes, tets, fixed), phi


def _slab_problem(seed):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 1, (600, 3))
    tets = Delaunay(pts).simplices.astype(np.int64)
    fixed = pts[:, 2] < 0.1
    return pts, tets, fixed, pts[:, 2], cf.dijkstra_from(pts, tets, fixed) + 0.1, None


@pytest.mark.parametrize("problem", ["torus", "slab-3", "slab-11"])
def test_fast_relaxation_is_the_reference_bit_for_bit(problem):
    args = _torus_problem() if problem == "torus" else _slab_problem(int(problem.split("-")[1]))
    skipped: list = []
    T_ref, sweeps_ref = _reference(*args, skipped=skipped)
    T, sweeps = cf.eikonal_distance(*args, max_sweeps=300)
    assert sweeps == sweeps_ref
    assert T.tobytes() == T_ref.tobytes()
    # the bound is used (else this compares the reference with itself) and never wrongly
    assert sum(n for n, _ in skipped) > 0
    assert all(bad == 0 for _, bad in skipped)


def test_solver_on_a_subset_computes_those_entries_as_among_all():
    nodes, tets = _slab_problem(5)[:2]
    full = cf._LocalSolver(nodes, tets)
    some = np.flatnonzero(np.arange(4 * len(tets)) % 3 == 1)
    part = cf._LocalSolver(nodes, tets, some)
    for name in ("t", "a", "b", "c", "h", "w1", "w2", "i11", "i12", "i22", "beta1", "beta2", "face_ok", "bound_ok"):
        assert getattr(part, name).tobytes() == getattr(full, name)[some].tobytes(), name
    T = np.random.default_rng(0).uniform(0, 1, len(nodes))
    k = np.arange(0, len(some), 2)
    assert part.update(T, k).tobytes() == full.update(T, some[k]).tobytes()
