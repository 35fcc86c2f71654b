"""The compiled loops of the C-shape search (grasptool/grasping/cshape/_kernels.c) compute what
their numpy forms compute, bit for bit: the screen (steps 5-6: centre heights, collision counts,
reasons), the enclosed points and the measures of steps 7-8 (sides, depth, circle sums), and so
the whole ranked search."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grasptool.grasping import cshape as C
from grasptool.grasping.cshape import contacts, screen
from grasptool.grasping.cshape.config import CShapeConfig
from grasptool.grasping.cshape.geometry import CShape
from grasptool.grasp_types import load_gripper
from grasptool.io.clouds import read_cloud

FETCH = load_gripper("lacquey_fetch")
CS = CShape.from_gripper(FETCH)
ANGLES = np.arange(12) * np.radians(15.0)
# bundled single-object clouds: a small and a large one, round and boxy, and a table scene
CLOUDS = ["mug_notable", "electric_drill_notable", "oatmeal_box_notable", "spray_bottle_table"]


def test_the_compiled_loops_are_built():
    """setup.py builds them with the package; without them the search silently runs ~2x slower."""
    assert screen.compiled_screen(), "grasptool.grasping.cshape._kernels is not built (pip install -e .)"


needs_kernels = pytest.mark.skipif(not screen.compiled_screen(), reason="compiled loops not built")


def _screens_agree(obstacles, n_visible, p, n, a, b, cos, sin):
    fast = screen.screen_normals(CS, obstacles, n_visible, cos, sin, p, n, a, b)
    slow = screen.screen_normals_numpy(CS, obstacles, n_visible, cos, sin, p, n, a, b)
    for name in ("zc", "coll_visible", "coll_unseen", "reason"):
        got, want = np.asarray(getattr(fast, name)), np.asarray(getattr(slow, name))
        assert got.shape == want.shape and np.array_equal(got.view(np.int64) if got.dtype == float else got,
                                                          want.view(np.int64) if want.dtype == float else want), name
    return slow


@needs_kernels
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 100_000), spread=st.floats(0.01, 0.2), count=st.integers(2, 600), m=st.integers(1, 5))
def test_screen_is_the_numpy_screen_bit_for_bit_on_random_clouds(seed, spread, count, m):
    rng = np.random.default_rng(seed)
    obstacles = rng.normal(scale=spread, size=(count, 3)) + rng.normal(size=3)
    p = obstacles[rng.choice(count, m)]
    n = rng.normal(size=(m, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    fr = screen.frames(n, rng.normal(size=(m, 3)), ANGLES)
    _screens_agree(obstacles, int(rng.integers(0, count + 1)), p, n, fr.a, fr.b, np.cos(ANGLES), np.sin(ANGLES))


def _setup(name):
    cfg = CShapeConfig(mode="best")
    setup, (sel, nrm, axes), _ = C.prepare(read_cloud(f"clouds/{name}.pcd"), FETCH, cfg, {}, {})
    return setup, setup.points[sel], nrm, C.frames(nrm, axes, setup.angles)


def _bits(a):
    a = np.asarray(a)
    return a.view(np.int64) if a.dtype == float else a


def _same(a, b, where=""):
    """Every field of two (nested) result dataclasses equal bit for bit."""
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if dataclasses.is_dataclass(x):
            _same(x, y, f"{where}{f.name}.")
        else:
            assert np.asarray(x).shape == np.asarray(y).shape and np.array_equal(_bits(x), _bits(y)), where + f.name


@needs_kernels
@pytest.mark.parametrize("name", CLOUDS)
def test_screen_enclosed_points_and_measures_are_numpy_bit_for_bit_on_bundled_clouds(name, monkeypatch):
    setup, p, n, fr = _setup(name)
    s = _screens_agree(setup.obstacles, setup.n_visible, p, n, fr.a, fr.b, setup.cos, setup.sin)
    assert {0, screen.R["collision"]} <= set(np.unique(s.reason))  # both outcomes are compared
    compared = 0
    for m in range(len(p)):  # every screened C-shape, passing or not: more than steps 7-8 see
        args = (CS, setup.geometry, p[m], n[m], fr.a[m], fr.b[m], setup.angles, s.zc[m])
        fast, slow = contacts.enclosed_points(*args), contacts.enclosed_points_numpy(*args)
        _same(fast, slow)
        measured = contacts.measure_contacts(CS, setup.cfg, FETCH, fast)
        with monkeypatch.context() as numpy_only:
            numpy_only.setattr(contacts, "_compiled", None)
            _same(measured, contacts.measure_contacts(CS, setup.cfg, FETCH, slow))
        compared += int(slow.mask.sum())
    assert compared > 1000


@needs_kernels
@pytest.mark.parametrize("name,rank", [("mug_notable", "sigma"), ("spray_bottle_table", "gravity-sigma")])
def test_ranked_search_with_the_compiled_loops_is_the_numpy_search(name, rank, monkeypatch):
    cloud = read_cloud(f"clouds/{name}.pcd")
    cfg = CShapeConfig(mode="best", rank=rank, all_candidates=True)
    fast = C.plan(cloud, FETCH, cfg)
    monkeypatch.setattr(screen, "_compiled", None)
    monkeypatch.setattr(contacts, "_compiled", None)
    assert not screen.compiled_screen()
    slow = C.plan(cloud, FETCH, cfg)
    assert len(fast.grasps) == len(slow.grasps) > 0 and fast.extra == slow.extra
    for g, h in zip(fast.grasps, slow.grasps):
        assert np.array_equal(g.position, h.position) and np.array_equal(g.quaternion, h.quaternion)
        assert g.width == h.width and g.score == h.score and g.metrics == h.metrics
    a, b = fast.features["cshapes"], slow.features["cshapes"]
    for col in ("reason", "zc", "coll_visible", "coll_unseen", "sigma", "variance", "position"):
        assert np.array_equal(a[col], b[col], equal_nan=col not in ("reason", "coll_visible", "coll_unseen")), col
