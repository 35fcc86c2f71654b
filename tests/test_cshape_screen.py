"""The C-shape screen (steps 5-6) and the gripper-box check against their literal forms: the
collision counts of the band r1 < |y| <= r2 equal Eq 6.1 + corridor over every slab point, the
values do not depend on how many normals are screened together, and the batched box check is
`Box.contains` / `lowest_on_approach` grasp by grasp."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from grasptool.corpus.objects import make
from grasptool.grasping import cshape as C
from grasptool.grasping.cshape.config import CShapeConfig
from grasptool.grasping.cshape.geometry import CShape, in_approach_path, inside_cshape
from grasptool.grasping.cshape.screen import frames, screen_normals
from grasptool.grasp_types import Grasp, load_gripper, lowest_on_approach
from test_cshape_scenes import shot

FETCH = load_gripper("lacquey_fetch")
CS = CShape.from_gripper(FETCH)
ANGLES = np.arange(12) * np.radians(15.0)


def literal_screen(c, obstacles, n_visible, p, n, x, y):
    """zc and collision counts of one normal as Eq 6.9 and Eq 6.1 + corridor say, over every
    slab point of every angle (no band, no pairs)."""
    q = obstacles - p
    zc, vis, uns = [], [], []
    for xk, yk in zip(x, y):
        X, Y, Z = q @ xk, q @ yk, q @ n
        slab = np.abs(X) <= c.w / 2
        inner = slab & (np.abs(Y) <= c.r1)
        z0 = max(-c.r1, float(np.max(Z[inner] - np.sqrt(np.maximum(c.r1**2 - Y[inner] ** 2, 0.0)), initial=-np.inf)))
        hit = slab & (inside_cshape(Y, Z, X, c, z0) | in_approach_path(Y, Z, X, c, z0))
        zc.append(z0)
        vis.append(int(hit[:n_visible].sum()))
        uns.append(int(hit[n_visible:].sum()))
    return np.array(zc), np.array(vis), np.array(uns)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), spread=st.floats(0.02, 0.15), m=st.integers(1, 6))
def test_band_counts_equal_the_literal_test_and_grouping_changes_nothing(seed, spread, m):
    rng = np.random.default_rng(seed)
    obstacles = rng.normal(scale=spread, size=(400, 3))
    n_visible = 250
    p = obstacles[rng.choice(len(obstacles), m, replace=False)]
    n = rng.normal(size=(m, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    fr = frames(n, rng.normal(size=(m, 3)), ANGLES)
    cos, sin = np.cos(ANGLES), np.sin(ANGLES)
    together = screen_normals(CS, obstacles, n_visible, cos, sin, p, n, fr.a, fr.b)
    for i in range(m):
        alone = screen_normals(CS, obstacles, n_visible, cos, sin, p[i:i + 1], n[i:i + 1], fr.a[i:i + 1], fr.b[i:i + 1])
        for name in ("zc", "coll_visible", "coll_unseen", "reason"):
            assert np.array_equal(getattr(together, name)[i], getattr(alone, name)[0]), name
        zc, vis, uns = literal_screen(CS, obstacles, n_visible, p[i], n[i], fr.x[i], fr.y[i])
        assert np.allclose(together.zc[i], zc, rtol=0, atol=1e-12)
        assert list(together.coll_visible[i]) == list(vis) and list(together.coll_unseen[i]) == list(uns)


def test_box_check_is_box_contains_and_lowest_on_approach_per_grasp():
    cloud, _ = shot(make("golden_cylinder"), yaw=20.0)
    cfg = CShapeConfig(mode="best", check_gripper_boxes=False, all_candidates=True,
                       table={"mode": "plane", "plane": (0.0, 0.0, 1.0, 0.0)})
    setup, _, _ = C.prepare(cloud, FETCH, cfg, {}, {})
    grasps = C.plan(cloud, FETCH, cfg).grasps
    rng = np.random.default_rng(1)
    # the planned grasps, and the same poses pushed into the object and down to the table
    moved = [Grasp(g.position + rng.normal(scale=0.02, size=3), g.quaternion, g.width, g.score) for g in grasps]
    every = grasps + moved
    assert len(every) > 20
    got = C._boxes_blocked(every, setup)
    plane = np.r_[setup.table.normal, setup.table.offset]
    want = []
    for g in every:
        boxes = g.gripper_boxes(FETCH)
        hit = any(b.contains(setup.obstacles).any() for b in boxes)
        low = lowest_on_approach(boxes, g.approach, plane, cfg.approach_distance) < cfg.table.clearance
        want.append(hit or low)
    assert list(got) == want
    assert 0 < sum(want) < len(want)  # both outcomes are compared
