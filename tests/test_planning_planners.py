"""The OMPL extension: all 23 planners on the smoke problem (paths checked by pybullet at dense
resampling), parameters by name, seeds, and the C++ checker against pybullet."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from grasptool.errors import InputError
from grasptool.planning.checker import make_checker
from grasptool.planning.planners import PLANNERS, plan_motion, planner_params
from grasptool.planning.pybullet_check import PybulletChecker
from grasptool.planning.scene import Scene, load_scene
from grasptool.robots.robot import load_robot, pose_to_matrix

ext = pytest.importorskip("grasptool.planning._ompl", reason="OMPL extension not built")

# Optimising planners run until the time limit: keep theirs short.
ANYTIME = {"RRTstar", "PRMstar", "LazyPRMstar", "LBTRRT", "SPARS", "SPARStwo", "PRM"}


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


@pytest.fixture(scope="module")
def smoke():
    return load_scene("smoke")


@pytest.fixture(scope="module")
def smoke_pybullet(ur5, smoke):
    chk = PybulletChecker(ur5, smoke, base=pose_to_matrix(smoke.problem("ur5").base))
    yield chk
    chk.close()


def test_extension_names_all_23_thesis_planners():
    assert tuple(ext.planner_names()) == PLANNERS
    assert len(PLANNERS) == 23


def test_all_planners_solve_smoke_or_say_why(ur5, smoke, smoke_pybullet, capsys):
    """Every planner runs; each either solves (and pybullet finds its path collision-free at
    0.01 rad resampling) or says why. A planner may fail honestly (e.g. its raw path clips an
    obstacle between OMPL's motion checks and fails dense re-validation), but most must solve."""
    problem = smoke.problem("ur5")
    rows, solved = [], 0
    for planner in PLANNERS:
        res = plan_motion(ur5, smoke, planner=planner, time_limit=0.3 if planner in ANYTIME else 1.0, seed=1)
        if res.solved:
            solved += 1
            assert res.stats["dense_valid"]
            np.testing.assert_allclose(res.path[0], problem.start.joints)
            np.testing.assert_allclose(res.path[-1], problem.goal.joints, atol=1e-6)
            ok, where = smoke_pybullet.path_valid(res.path, step=0.01)
            assert ok, f"{planner}: pybullet finds a collision at dense sample {where}"
        else:
            assert res.reason, f"{planner}: not solved and no reason given"
        rows.append(f"{planner:12s} {res.status:22s} solved={res.solved} {res.reason or ''}")
    with capsys.disabled():
        print("\n" + "\n".join(rows))
    assert solved >= 20, "\n".join(rows)


def test_parameters_are_set_by_name(ur5, smoke):
    res = plan_motion(ur5, smoke, planner="KPIECE", params={"range": 0.625, "goal_bias": 0.05, "border_fraction": 0.9},
                      time_limit=1.0, seed=0)
    assert float(res.stats["params"]["range"]) == pytest.approx(0.625)
    assert float(res.stats["params"]["border_fraction"]) == pytest.approx(0.9)
    res = plan_motion(ur5, smoke, planner="BFMT", params={"balanced": True, "num_samples": 500}, time_limit=1.0, seed=0)
    assert res.stats["params"]["balanced"] == "1" and res.stats["params"]["num_samples"] == "500"


def test_unknown_parameter_lists_the_valid_ones(ur5, smoke):
    with pytest.raises(InputError) as err:
        plan_motion(ur5, smoke, planner="RRTConnect", params={"rnage": 0.3}, time_limit=0.5, seed=0)
    msg = str(err.value)
    assert "rnage" in msg and "range" in msg and "intermediate_states" in msg


def test_bad_parameter_value_is_an_error(ur5, smoke):
    with pytest.raises(InputError, match="invalid value"):
        plan_motion(ur5, smoke, planner="RRT", params={"goal_bias": "lots"}, time_limit=0.5, seed=0)


def test_unknown_planner_is_an_input_error(ur5, smoke):
    with pytest.raises(InputError, match="RRTConnect"):
        plan_motion(ur5, smoke, planner="RRTConect", time_limit=0.5)


def test_planner_params_lists_ompl_defaults():
    p = planner_params("TRRT")
    assert {"range", "goal_bias", "temp_change_factor", "init_temperature", "frontier_threshold"} <= set(p)


@pytest.mark.parametrize("planner", ["RRTConnect", "KPIECE", "SBL"])
def test_same_seed_same_path(planner, ur5, smoke):
    a = plan_motion(ur5, smoke, planner=planner, time_limit=2.0, seed=7)
    b = plan_motion(ur5, smoke, planner=planner, time_limit=2.0, seed=7)
    c = plan_motion(ur5, smoke, planner=planner, time_limit=2.0, seed=8)
    assert a.solved and b.solved and c.solved
    np.testing.assert_array_equal(a.path, b.path)
    assert a.path.shape != c.path.shape or not np.array_equal(a.path, c.path)


def test_seed_repeats_across_processes():
    code = textwrap.dedent("""
        import json
        from grasptool.planning.planners import plan_motion
        from grasptool.planning.scene import load_scene
        from grasptool.robots.robot import load_robot
        r = plan_motion(load_robot("ur5"), load_scene("smoke"), planner="RRTConnect", time_limit=2, seed=3)
        print(json.dumps(r.path.tolist()))
    """)
    outs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
            for _ in range(2)]
    assert outs[0] == outs[1] and len(outs[0]) > 10


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_lazyprm_solves_the_smoke_scene(seed, ur5, smoke, smoke_pybullet):
    """LazyPRM with OMPL's default range (0.2 x the space's extent) finds a densely valid path,
    which pybullet accepts too."""
    res = plan_motion(ur5, smoke, planner="LazyPRM", time_limit=2.0, seed=seed)
    assert res.solved, res.reason
    assert float(res.stats["params"]["range"]) > 3.0
    ok, where = smoke_pybullet.path_valid(res.path, step=0.01)
    assert ok, f"pybullet finds a collision at dense sample {where}"


def test_lazyprm_with_table_62_range_builds_no_roadmap(ur5, smoke):
    """Table 6.2's range of 0.3125 rad joins a milestone only to milestones that close: in the
    6-D joint box of the UR5 (+-pi) thousands of milestones stay almost all isolated, so start
    and goal never share a component, nothing is checked and nothing is found."""
    res = plan_motion(ur5, smoke, planner="LazyPRM", params={"range": 0.3125}, time_limit=0.5, seed=1)
    progress = {k.rsplit(" ", 1)[0]: float(v) for k, v in res.stats["progress"].items()}
    assert not res.solved
    assert progress["milestone count"] > 1000
    assert progress["edge count"] < 0.01 * progress["milestone count"]
    assert res.stats["checks_solve"] <= 5  # start and goal only: no roadmap path was ever checked


def test_path_length_objective_keeps_lazyprm_improving_to_the_limit(ur5, smoke):
    """With MoveIt's path-length objective (cost threshold 0, never met) LazyPRM keeps building
    and re-searching its roadmap until the limit and returns its best path; without it, it stops
    at the first one."""
    first = plan_motion(ur5, smoke, planner="LazyPRM", time_limit=1.0, seed=1)
    best = plan_motion(ur5, smoke, planner="LazyPRM", time_limit=1.0, seed=1, objective="path_length")
    assert first.solved and best.solved
    assert first.stats["solve_time"] < 0.5
    assert best.stats["solve_time"] >= 0.95
    assert best.stats["raw_length"] <= first.stats["raw_length"] + 1e-9
    with pytest.raises(InputError, match="objective"):
        plan_motion(ur5, smoke, planner="LazyPRM", time_limit=0.1, seed=1, objective="clearance")


def test_invalid_start_is_reported(ur5, smoke):
    res = plan_motion(ur5, smoke, planner="RRTConnect", start=np.array([0.0, -1.2, 1.5, -1.9, -1.5708, 0.0]),
                      time_limit=0.5, seed=0)  # gripper inside the box
    assert not res.solved and "start" in res.reason


@pytest.mark.parametrize("name", ["ur5", "lwr4", "jaco"])
def test_cpp_checker_agrees_with_pybullet_away_from_contact(name, capsys):
    """Random states whose pybullet signed distance is more than 2 cm from zero: the sphere model
    must give the same verdict. Within 2 cm the spheres (which cover the cylinders) may report
    a collision pybullet does not; the reverse (spheres free, pybullet in contact) never."""
    robot = load_robot(name)
    scene = Scene.model_validate({"name": "agree", "obstacles": [
        {"name": "table", "type": "box", "size": [1.2, 1.2, 0.04], "pose": [0.5, 0, -0.03, 0, 0, 0, 1]},
        {"name": "post", "type": "cylinder", "radius": 0.05, "length": 0.6, "pose": [0.4, 0.2, 0.3, 0, 0, 0, 1]},
        {"name": "ball", "type": "sphere", "radius": 0.08, "pose": [0.3, -0.3, 0.4, 0, 0, 0, 1]},
        {"name": "wall", "type": "box", "size": [0.05, 0.8, 0.8], "pose": [-0.5, 0, 0.4, 0, 0.1986693, 0, 0.9800666]}]})
    chk = make_checker(robot, scene)
    pb = PybulletChecker(robot, scene)
    rng = np.random.default_rng(2)
    qs = rng.uniform(robot.lower, robot.upper, size=(600, robot.dof))
    ours = chk.check_many(qs)
    d = np.array([min(pb.distances(q, margin=0.1)) for q in qs])
    pb.close()
    theirs = d > 0
    far = np.abs(d) > 0.02
    agree_free = float(np.mean(ours[far & theirs]))
    agree_hit = float(np.mean(~ours[far & ~theirs]))
    agree_all = float(np.mean(ours == theirs))
    with capsys.disabled():
        print(f"\n{name} checker agreement >2 cm from contact: free {agree_free:.4f} ({(far & theirs).sum()} states), "
              f"colliding {agree_hit:.4f} ({(far & ~theirs).sum()}); all 600 states {agree_all:.4f}")
    assert (far & theirs).sum() > 40 and (far & ~theirs).sum() > 40, "too few clear-cut states"
    assert agree_free >= 0.98 and agree_hit == 1.0
    assert not np.any(ours & ~theirs), "spheres said free where pybullet finds contact"


AGREE_SCENE = {"name": "agree", "obstacles": [
    {"name": "table", "type": "box", "size": [1.2, 1.2, 0.04], "pose": [0.5, 0, -0.03, 0, 0, 0, 1]},
    {"name": "post", "type": "cylinder", "radius": 0.05, "length": 0.6, "pose": [0.4, 0.2, 0.3, 0, 0, 0, 1]},
    {"name": "tilted post", "type": "cylinder", "radius": 0.04, "length": 0.5,
     "pose": [-0.3, 0.3, 0.35, 0.2588190, 0, 0, 0.9659258]},
    {"name": "ball", "type": "sphere", "radius": 0.08, "pose": [0.3, -0.3, 0.4, 0, 0, 0, 1]},
    {"name": "wall", "type": "box", "size": [0.05, 0.8, 0.8], "pose": [-0.5, 0, 0.4, 0, 0.1986693, 0, 0.9800666]}]}


def boundary_states(chk, lo, hi, n, rng, steps=40):
    """States within ~1e-12 rad of the free/contact boundary (both sides), found by bisecting
    segments between a free and a colliding random state with the brute-force verdict."""
    qs = rng.uniform(lo, hi, size=(20 * n, len(lo)))
    free = qs[chk.classify_many(qs, broad_phase=False) == 0]
    hit = qs[chk.classify_many(qs, broad_phase=False) & 6 > 0]
    k = min(n, len(free), len(hit))
    a, b = free[:k].copy(), hit[:k].copy()
    for _ in range(steps):
        m = (a + b) / 2
        ok = chk.classify_many(m, broad_phase=False) == 0
        a[ok], b[~ok] = m[ok], m[~ok]
    return np.vstack([a, b])


@pytest.mark.parametrize("name", ["ur5", "lwr4", "jaco"])
@pytest.mark.parametrize("padding", [0.0, 0.03])
def test_broad_phase_gives_the_brute_force_verdict(name, padding):
    """The planners' checker skips spheres whose link or group bound misses an obstacle or the
    other link; that must never change a verdict, on random states and on states at the
    boundary of contact (where a wrongly tight bound would show first)."""
    robot = load_robot(name)
    chk = make_checker(robot, Scene.model_validate(AGREE_SCENE), padding=padding)
    assert chk.num_groups < chk.num_spheres
    rng = np.random.default_rng(11)
    lo, hi = robot.lower * 1.05, robot.upper * 1.05  # some states outside the limits as well
    qs = np.vstack([rng.uniform(lo, hi, size=(20000, robot.dof)), boundary_states(chk, lo, hi, 300, rng)])
    brute = chk.classify_many(qs, broad_phase=False)
    broad = chk.classify_many(qs)
    assert set(np.unique(brute)) == {0, 1, 2, 4}, "every verdict should occur"
    mismatch = np.flatnonzero(broad != brute)
    assert len(mismatch) == 0, f"{len(mismatch)} verdicts differ, e.g. state {qs[mismatch[0]].tolist()}"
    np.testing.assert_array_equal(chk.check_many(qs), brute == 0)


def test_stage_breakdown_accounts_for_the_whole_call(ur5):
    """stats['stages'] splits one plan into setup, planning, simplification and the dense final
    check: the parts fit inside the whole call and their checks add up to every check made."""
    res = plan_motion(ur5, load_scene("thesis_b2"), planner="RRTConnect", params={"range": 0.3125}, time_limit=3.0,
                      seed=1)
    assert res.solved and res.stats["simplified"] and res.stats["dense_valid"]
    st = res.stats["stages"]
    assert {"setup", "solve", "reduce_vertices", "shortcut", "final_check", "call"} <= set(st)
    # setup_space is a part of setup (the state space and its projection), not a stage of its own
    parts = {k: v for k, v in st.items() if k not in ("call", "setup_space")}
    assert st["setup_space"]["seconds"] <= st["setup"]["seconds"]
    assert 0 < sum(v["seconds"] for v in parts.values()) <= st["call"]["seconds"]
    assert sum(v["checks"] for v in parts.values()) == st["call"]["checks"] == res.stats["checks_total"]
    assert st["setup"]["checks"] + st["solve"]["checks"] == res.stats["checks_solve"]  # goal checks in setup
    assert res.stats["length"] <= res.stats["raw_length"] and len(res.path) <= res.stats["raw_states"]


def test_orientation_constraint_rejects_tilted_tool(ur5, smoke):
    from grasptool.planning.scene import Constraint

    base = pose_to_matrix(smoke.problem("ur5").base)
    q = np.array(smoke.problem("ur5").start.joints)
    z = ur5.tool_pose(q, base)[:3, 2]
    c = Constraint(link="tcp", axis=[0, 0, 1], direction=z.tolist(), tolerance=0.1)
    chk = make_checker(ur5, smoke, base=base, constraint=c)
    assert chk.classify(q) == 0
    tilted = q.copy()
    tilted[4] += 0.3
    assert chk.classify(tilted) == 8
    pb = PybulletChecker(ur5, smoke, base=base, constraint=c)
    assert pb.constraint_ok(q) and not pb.constraint_ok(tilted)
    pb.close()


def test_package_imports_without_the_extension(tmp_path):
    """Non-planning commands keep working when the extension is missing; planning says why."""
    code = textwrap.dedent("""
        import sys, importlib.abc
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path, target=None):
                if name == "grasptool.planning._ompl":
                    raise ImportError("blocked for the test")
        sys.meta_path.insert(0, Block())
        import grasptool.cli
        from grasptool.planning.checker import extension
        from grasptool.errors import InputError
        try:
            extension()
        except InputError as e:
            print("OK", "libompl-dev" in str(e))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "OK True", out.stderr
    blocked = subprocess.run([sys.executable, "-c", code.replace("import grasptool.cli", "import grasptool.cli\nsys.argv=['grasptool','--help']\nimport grasptool.cli as c\ntry:\n    c.main()\nexcept SystemExit as e:\n    print('EXIT', e.code)")],
                             capture_output=True, text=True)
    assert "EXIT 0" in blocked.stdout, blocked.stderr


def test_a_crash_inside_the_extension_is_isolated():
    import faulthandler

    from grasptool.planning.planners import PlannerCrashed, run_isolated

    def crash():
        faulthandler.disable()  # keep pytest's handler from printing the child's stack
        ext._abort()

    with pytest.raises(PlannerCrashed, match="exit code -6"):
        run_isolated(crash)
    assert run_isolated(lambda x: x + 1, 41) == 42
    with pytest.raises(InputError, match="unknown planner"):
        run_isolated(lambda: plan_motion(load_robot("ur5"), load_scene("smoke"), planner="Nope"))
