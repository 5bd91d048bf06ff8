"""Start posture of TWA (thesis §7.3): seed, one-turn and global starts, ranking, CLI hook."""

from __future__ import annotations

import argparse
import math

import numpy as np
import pytest

from twa_pin.cli.common import add_start_option, resolve_start
from twa_pin.errors import InputError
from twa_pin.model.kinematics import tcp_pose
from twa_pin.model.robot import load_robot
from twa_pin.paths.toolpath import ToolPath
from twa_pin.planning.start_posture import (
    STARTS,
    StartCandidate,
    compare_start_postures,
    first_return,
    rank_key,
    start_posture,
)
from twa_pin.scenarios import get_scenario


@pytest.fixture(scope="module")
def tilted():
    """The M-16iB with its tilted tool on the planar ellipse this scenario was before the
    Table 5.1 fit (issue 12), two turns, about 100 points: a sphere of 100 m radius (flat to
    0.1 mm over the pass) whose pole leans 20° toward the robot, semi-axes 0.15 × 0.1 m
    centred at (1.1, 0, 0.3) m, the tool axis nearly constant — an easy task for testing
    the start posture."""
    tilt, big = math.radians(20.0), 100.0
    centre = (1.1 + big * math.sin(tilt), 0.0, 0.3 - big * math.cos(tilt))
    sc = get_scenario(
        "m16_tilted_tool", spacing=0.02, tilt=tilt, centre=centre, radius=big,
        semi_angles=(math.atan(0.15 / big), math.atan(0.1 / big)),
    )  # fmt: skip
    return load_robot(sc.robot, tool=sc.tool), sc.full_path(), sc


@pytest.fixture(scope="module")
def comparison(tilted):
    robot, path, _ = tilted
    return compare_start_postures(robot, path, robot.mid)  # mid-range as the given q0


def _reaches(robot, q, path, tol=1e-5):
    pose = tcp_pose(robot, q)
    tilt = math.acos(min(1.0, float(pose.rotation[:, 2] @ path.e[0])))
    return np.linalg.norm(pose.translation - path.p[0]) < tol and tilt < tol


def test_first_return_finds_the_end_of_the_first_turn(tilted):
    robot, path, sc = tilted
    stop = first_return(path)
    assert stop == len(sc.path) - 1
    one = first_return(sc.path)
    assert one == len(sc.path) - 1
    t = np.arange(5.0)
    open_path = ToolPath(t, np.c_[t, t * 0, t * 0], np.tile([0, 0, 1.0], (5, 1)))
    assert first_return(open_path) is None


def test_every_candidate_starts_on_the_first_point(tilted, comparison):
    robot, path, _ = tilted
    names = [c.name for c in comparison.candidates]
    assert names == ["seed", "turn", "global", "given"]
    for c in comparison.candidates:
        assert c.q0 is not None, c.note
        assert robot.within_limits(c.q0)
        assert c.result is not None and len(c.result) == len(path)
        # the TWA trajectory from every start reaches every point (its first one too)
        assert np.max(c.result.pos_error) < 1e-6
        assert _reaches(robot, c.result.q[0], path)


def test_seed_and_turn_postures_reach_the_first_pose(tilted, comparison):
    robot, path, _ = tilted
    assert _reaches(robot, comparison.get("seed").q0, path)
    # the one-turn posture is the seed run at the end of turn one: the same point
    assert _reaches(robot, comparison.get("turn").q0, path, tol=1e-6)


def test_best_is_first_by_the_ranking_rule(comparison):
    good = [
        c.metrics["min_distance_to_limits"] for c in comparison.candidates if c.metrics
        and c.metrics["within_limits"]
    ]  # fmt: skip
    best_d = max(good)
    keys = {c.name: rank_key(c, best_d) for c in comparison.candidates}
    assert min(keys, key=keys.get) == comparison.best
    assert np.array_equal(comparison.best_q0, comparison.get(comparison.best).q0)
    table = comparison.markdown()
    assert f"**{comparison.best}**" in table and table.count("\n") == 1 + 4


def _cand(name, **m):
    base = {
        "complete": True,
        "points": 10,
        "within_limits": True,
        "min_distance_to_limits": 0.5,
        "min_omega_mom": 0.1,
        "max_joint_speed": 1.0,
    }
    return StartCandidate(name, np.zeros(6), None, {**base, **m}, "", 0.0)


def test_rank_key_orders_limits_then_distance_then_mom_then_speed():
    inside = _cand("seed")
    outside = _cand("turn", within_limits=False, min_distance_to_limits=0.9)
    assert rank_key(inside, 0.5) < rank_key(outside, 0.5)
    far = _cand("turn", min_distance_to_limits=0.6)
    assert rank_key(far, 0.6) < rank_key(inside, 0.6)  # 0.1 rad apart: not a tie
    tie_better_mom = _cand("global", min_distance_to_limits=0.49, min_omega_mom=0.2)
    assert rank_key(tie_better_mom, 0.5) < rank_key(inside, 0.5)
    slower = _cand("turn", max_joint_speed=0.5)
    assert rank_key(slower, 0.5) < rank_key(inside, 0.5)
    stopped = _cand("seed", complete=False, points=3)
    assert rank_key(inside, 0.5) < rank_key(stopped, 0.5)
    missing = StartCandidate("global", None, None, {}, "not run", 0.0)
    assert rank_key(stopped, 0.5) < rank_key(missing, 0.5)


def test_start_posture_strategies_and_cli_hook(tilted):
    robot, path, sc = tilted
    one = sc.path
    q_seed = start_posture(robot, one, "seed")
    q_turn = start_posture(robot, one, "turn")
    for q in (q_seed, q_turn):
        assert robot.within_limits(q) and _reaches(robot, q, one, tol=1e-6)
    with pytest.raises(InputError):
        start_posture(robot, one, "nope")
    parser = argparse.ArgumentParser()
    add_start_option(parser)
    assert parser.parse_args([]).start is None
    assert parser.parse_args(["--start", "turn"]).start == "turn"
    assert set(STARTS) == {"seed", "turn", "global", "best"}
    given = np.full(robot.n, 0.1)
    # a given q0 wins unless --start is given
    assert resolve_start(parser.parse_args([]), robot, one, given, {}) is given
    q = resolve_start(parser.parse_args(["--start", "seed"]), robot, one, given, {})
    assert np.allclose(q, q_seed)
    q_best = resolve_start(parser.parse_args([]), robot, one, None, {"method": "twa"})
    assert _reaches(robot, q_best, one, tol=1e-6)


def test_global_start_out_of_reach_is_an_unreachable_point(tilted):
    from twa_pin.errors import UnreachablePoint

    robot, _, _ = tilted
    t = np.arange(4.0)
    far = ToolPath(t, np.c_[10 + 0.01 * t, t * 0, t * 0], np.tile([0, 0, -1.0], (4, 1)))
    with pytest.raises(UnreachablePoint):
        start_posture(robot, far, "global")


def test_best_start_run_finishes_the_winner_exactly(tilted):
    """solve's search scores the first turn and finishes the winner's run: that run equals a
    fresh follow_path from the chosen posture over the whole path."""
    from twa_pin.planning.start_posture import best_start_run, score_stop
    from twa_pin.twa.follow import follow_path

    robot, path, sc = tilted
    stop = score_stop(path, "first_turn")
    assert stop is None or stop < len(path)
    q0, run = best_start_run(robot, path, None, include_global=False, method="twa")
    assert run.done == len(path) and run.stopped is None
    res = run.result()
    fresh = follow_path(robot, path, q0, method="twa")
    np.testing.assert_array_equal(res.q, fresh.q)
    np.testing.assert_array_equal(res.iterations, fresh.iterations)
    comp = compare_start_postures(robot, path, include_global=False, score_on="first_turn")
    assert comp.total_points == (len(path) if stop is None else stop)
    with pytest.raises(InputError):
        score_stop(path, "nope")


def test_pruning_keeps_the_best_and_marks_the_abandoned(tilted):
    """solve's search abandons a candidate once its distance to the limits so far is below
    the best complete, within-limits candidate's minus the tie distance (rule 3 can only get
    worse): the best is the one full scoring picks, and an abandoned candidate's row says
    complete: False, fewer points, and why."""
    from twa_pin.planning import start_posture as sp

    sc = get_scenario("m710_rectangle_perp")  # its global start leaves the limits early
    robot, path, opts = sc.make_robot(), sc.full_path(), sc.follow_options()
    full = compare_start_postures(robot, path, score_on="first_turn", **opts)
    pruned = compare_start_postures(robot, path, score_on="first_turn", prune=True, **opts)
    assert pruned.best == full.best
    assert any("already behind" in c.note for c in pruned.candidates)
    for a, b in zip(full.candidates, pruned.candidates, strict=True):
        assert a.name == b.name
        if "already behind" in b.note:
            best_d = full.get(full.best).metrics["min_distance_to_limits"]
            assert b.metrics["complete"] is False
            assert len(b.result) < len(a.result)
            assert a.metrics["min_distance_to_limits"] < best_d - sp.TIE_DISTANCE
        else:
            np.testing.assert_array_equal(a.result.q, b.result.q)
    # a hand-made bound above every distance abandons the run after its first chunk
    robot, path, _ = tilted
    seed = sp.start_posture(robot, path, "seed")
    res, note, run, cut = sp._run_pruned(robot, path, seed, {"method": "twa"}, None, 10.0)
    assert cut and run.done == min(sp.PRUNE_CHUNK, len(path)) and "already behind" in note
