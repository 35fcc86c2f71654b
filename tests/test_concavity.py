"""Concavity (thesis ch. 5): the shortest-path field against analytic distances, and the 2-D
steps (Eq 5.1 boundary, ordering, Eq 5.2/5.3 step points, clusters, Eq 5.4 force balance)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay

from grasptool.geometry.clusters import euclidean_clusters
from grasptool.grasping.concavity import field as cf
from grasptool.grasping.concavity import grasps as cg
from grasptool.grasping.concavity import regions as cr

R_MAJOR, R_MINOR = 0.05, 0.015


@pytest.fixture(scope="module")
def torus_field():
    m = trimesh.creation.torus(major_radius=R_MAJOR, minor_radius=R_MINOR, major_sections=48, minor_sections=24)
    v, f = np.asarray(m.vertices), np.asarray(m.faces)
    return v, f, cf.concavity_field(v, f, hull_margin=0.002, hull_max_edge=0.015, sample_spacing=0.008)


def test_torus_inner_equator_is_the_distance_to_the_hull_plane(torus_field):
    # the inner equator (rho = R - r, z = 0) sees the hull's flat cap z = r straight up: the
    # free-space distance is exactly r
    v, _, field = torus_field
    rho = np.hypot(v[:, 0], v[:, 1])
    eq = np.abs(rho - (R_MAJOR - R_MINOR)) < 1e-9
    assert eq.sum() >= 24
    vals = field.vertex_values[eq]
    assert np.all(np.abs(vals - R_MINOR) <= 0.05 * R_MINOR)
    outer = np.abs(rho - (R_MAJOR + R_MINOR)) < 1e-9  # on the hull: not concave
    assert np.all(field.vertex_values[outer] < 1e-6)
    assert field.free.method == "tetgen"


def test_relaxation_beats_edge_paths_on_the_torus(torus_field):
    v, _, field = torus_field
    rho = np.hypot(v[:, 0], v[:, 1])
    eq = np.abs(rho - (R_MAJOR - R_MINOR)) < 1e-9
    err_fm = np.abs(field.vertex_values[eq] - R_MINOR).mean()
    err_dij = np.abs(field.dijkstra_values[eq] - R_MINOR).mean()
    assert err_fm < err_dij
    assert field.dijkstra_values[eq].min() >= R_MINOR - 1e-9  # edge paths never undercut


def _jar():
    """A jar with a narrow opening: the floor's shortest path to the hull bends round the lip."""
    Ro, H, Ri, t, lip, a = 0.04, 0.08, 0.032, 0.008, 0.01, 0.015
    prof = np.array([[0, 0], [Ro, 0], [Ro, H], [a, H], [a, H - lip], [Ri, H - lip], [Ri, t], [0, t]])
    m = trimesh.creation.revolve(prof, sections=48).subdivide()
    return m, (H, Ri, t, lip, a)


def test_bent_paths_match_the_analytic_geodesic():
    m, (H, Ri, t, lip, a) = _jar()
    v, f = np.asarray(m.vertices), np.asarray(m.faces)
    field = cf.concavity_field(v, f, hull_margin=0.002, hull_max_edge=0.015, sample_spacing=0.008)
    rho = np.hypot(v[:, 0], v[:, 1])
    floor = (np.abs(v[:, 2] - t) < 1e-9) & (rho > a + 0.003)
    assert floor.sum() > 20
    # straight to the lip's inner corner (a, H - lip), then straight up to the hull cap z = H
    exact = np.hypot(rho[floor] - a, t - (H - lip)) + lip
    rel = (field.vertex_values[floor] - exact) / exact
    assert np.abs(rel).max() < 0.05
    straight = H - t  # the straight-line bound a naive (visibility-free) distance would give
    assert field.vertex_values[floor].min() > straight


def test_convex_solid_has_no_concavity():
    m = trimesh.creation.box(extents=(0.1, 0.06, 0.04))
    v, f = np.asarray(m.vertices), np.asarray(m.faces)
    field = cf.concavity_field(v, f, hull_margin=0.002, hull_max_edge=0.02, sample_spacing=0.01)
    assert field.vertex_values.max() < 1e-6


def test_delaunay_fallback_agrees_on_the_torus(torus_field):
    v, f, ref = torus_field
    field = cf.concavity_field(v, f, hull_margin=0.002, hull_max_edge=0.015, free_space="delaunay",
                               sample_spacing=0.008)
    assert field.free.method == "delaunay"
    rho = np.hypot(v[:, 0], v[:, 1])
    eq = np.abs(rho - (R_MAJOR - R_MINOR)) < 1e-9
    assert np.all(np.abs(field.vertex_values[eq] - R_MINOR) <= 0.05 * R_MINOR)


def test_eikonal_update_is_exact_for_a_planar_front():
    rng = np.random.default_rng(3)
    pts = rng.uniform(0, 1, (600, 3))
    tets = Delaunay(pts).simplices.astype(np.int64)
    fixed = pts[:, 2] < 0.1
    dij = cf.dijkstra_from(pts, tets, fixed)  # from the slab's nodes, each at its own height
    init = dij + 0.1
    T, sweeps = cf.eikonal_distance(pts, tets, fixed, pts[:, 2], init)
    inner = ~fixed
    err = np.abs(T[inner] - pts[inner, 2])
    err_edges = np.abs(dij[inner] + 0.1 - pts[inner, 2])
    # a plane front: far below the edge-path error of Dijkstra on the same tetrahedra
    assert np.median(err) < 1e-3
    assert np.median(err) < 0.1 * np.median(err_edges)
    assert 1 <= sweeps < 300


def test_values_at_interpolates_on_the_closest_triangle():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    f = np.array([[0, 1, 2], [0, 1, 3]])
    vals = np.array([0.0, 1.0, 2.0, 3.0])
    p = np.array([[0.25, 0.25, 0.001]])  # over the first triangle: 0.25 * 1 + 0.25 * 2
    out, n = cf.values_at(p, v, f, vals, with_normals=True)
    assert out[0] == pytest.approx(0.75, abs=1e-3)
    assert abs(n[0, 2]) == pytest.approx(1.0)


# --------------------------------------------------------------------------- 2-D steps


@settings(max_examples=60, deadline=None)
@given(r=st.floats(0.1, 2.0), ang=st.floats(0, 2 * np.pi))
def test_circle_hit_lies_on_the_circle_and_the_boundary(r, ang):
    # a straight boundary from the centre outwards crosses every circle exactly once
    d = np.array([np.cos(ang), np.sin(ang)])
    chain = np.outer(np.linspace(0, 3, 31), d) + 0.01 * np.outer(np.sin(np.arange(31)), [-d[1], d[0]])
    p, n = cr.circle_hit(chain[0], chain, r)
    assert p is not None
    assert np.linalg.norm(p - chain[0]) == pytest.approx(r, rel=1e-9, abs=1e-12)
    a, b = chain[n], chain[n + 1]
    cross = (b - a)[0] * (p - a)[1] - (b - a)[1] * (p - a)[0]
    assert abs(cross) < 1e-9 and np.dot(p - a, b - p) >= -1e-12


def test_circle_hit_handles_a_level_segment():
    # Eq 5.3 as printed divides by y_n - y_{n+1}; a horizontal segment must still work
    chain = np.array([[0.0, 0.0], [0.5, 0.0], [1.5, 0.0]])
    p, n = cr.circle_hit(chain[0], chain, 1.0)
    assert n == 1 and np.allclose(p, [1.0, 0.0])


def test_order_boundary_walks_a_shuffled_circle():
    t = np.linspace(0, 2 * np.pi, 80, endpoint=False)
    xy = np.column_stack([np.cos(t), np.sin(t)])
    rng = np.random.default_rng(0)
    shuffled = xy[rng.permutation(len(xy))]
    order = cr.order_boundary(shuffled)
    walk = shuffled[order]
    assert walk[0, 0] == pytest.approx(-1.0)  # starts at x_min
    steps = np.linalg.norm(np.diff(walk, axis=0), axis=1)
    assert steps.max() < 3 * (2 * np.pi / 80)
    assert sorted(order.tolist()) == list(range(len(xy)))


def test_step_points_are_one_step_apart():
    chain = np.column_stack([np.linspace(0, 1, 201), np.zeros(201)])
    steps = cr.step_points(chain, 0.1, None)
    assert len(steps) == 10
    assert np.allclose(np.diff(steps[:, 0]), 0.1)
    # the thesis's stop rule: no step once the rest of the boundary is within the hand's width
    assert len(cr.step_points(chain, 0.1, 0.45)) == 7  # 0 .. 0.6: from 0.6 the rest is within 0.45


def test_boundary_rule_keeps_the_shared_outline_only():
    # concavity hull: a square; enlarged hull: the same square extended to the right, so only
    # its left, top and bottom sides are object outline (Eq 5.1), the right side is a cut
    sq = np.array([[x, y] for x in np.linspace(0, 1, 11) for y in (0.0, 1.0)]
                  + [[x, y] for y in np.linspace(0.1, 0.9, 9) for x in (0.0, 1.0)])
    enlarged = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)
    on = cr.boundary_points(sq, enlarged, 0.02)
    right = (sq[:, 0] == 1.0) & (sq[:, 1] > 0) & (sq[:, 1] < 1)
    assert not on[right].any()
    assert on[~right].all()


def test_clusters_split_the_faces_of_a_thin_wall_by_normals():
    rng = np.random.default_rng(1)
    a = np.column_stack([rng.uniform(0, 0.05, 400), rng.uniform(0, 0.05, 400), np.zeros(400)])
    b = a.copy()
    b[:, 2] = 0.004  # 4 mm apart: closer than the 8 mm tolerance
    pts = np.vstack([a, b])
    nrm = np.vstack([np.tile([0, 0, -1.0], (400, 1)), np.tile([0, 0, 1.0], (400, 1))])
    assert len(euclidean_clusters(pts, 0.008, 10)) == 1
    split = euclidean_clusters(pts, 0.008, 10, normals=nrm, min_normal_dot=0.3)
    assert sorted(len(c) for c in split) == [400, 400]
    vox = euclidean_clusters(pts, 0.008, 10, normals=nrm, min_normal_dot=0.3, voxel=0.0025)
    assert sorted(len(c) for c in vox) == [400, 400]


def test_salient_regions_are_relative_to_their_own_pocket():
    rng = np.random.default_rng(2)
    deep = rng.uniform(0, 0.03, (300, 3))
    shallow = rng.uniform(0, 0.03, (300, 3)) + [0.2, 0, 0]
    pts = np.vstack([deep, shallow])
    vals = np.concatenate([0.08 * rng.uniform(0.2, 1, 300), 0.015 * rng.uniform(0.2, 1, 300)])
    regions = cr.salient_regions(pts, vals, 0.008, 0.5, 0.01, 20)
    assert len(regions) == 2  # a global 50 % cut would have dropped the shallow pocket
    assert all(vals[idx].min() >= thr for idx, thr in regions)


def test_force_balance_of_parallel_and_tilted_sides():
    y = np.linspace(-0.01, 0.01, 40)
    par = np.vstack([np.column_stack([np.full(40, -0.02), y]), np.column_stack([np.full(40, 0.02), y])])
    fit = cg.force_balance_sides(par, 0.002)
    assert fit.beta == pytest.approx(0.0, abs=1e-9)
    tilt = np.radians(10)
    right = np.column_stack([0.02 + np.tan(tilt) * y, y])
    fit2 = cg.force_balance_sides(np.vstack([par[:40], right]), 0.002)
    assert np.degrees(fit2.beta) == pytest.approx(10.0, abs=0.5)
