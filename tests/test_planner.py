"""Global planner: exact DP vs brute force, fast vs reference, a closed path on the M-710."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from twa_pin.errors import InputError, UnreachablePoint
from twa_pin.model.kinematics import tcp_pose
from twa_pin.model.robot import load_robot
from twa_pin.paths.toolpath import ToolPath
from twa_pin.planning.planner import (
    build_ladder,
    ladder_search,
    ladder_search_reference,
    plan_global,
    psi_samples,
    target_frames,
)

# M-710iC/50 table: the flange z axis points into the wrist (α6 = 180°), so the tool turns it
# round: TCP 0.2 m out of the wrist, tool z pointing away from it.
M710_TOOL = np.diag([1.0, -1.0, -1.0, 1.0])
M710_TOOL[2, 3] = -0.2


def tilted_circle(n=48, centre=(1.2, 0.0, 0.0), radius=0.2, tilt=30.0, period=40.0):
    """A closed circle in a horizontal plane, tool axis tilted ``tilt`` [deg] inward."""
    s = np.linspace(0.0, 2 * np.pi, n)
    radial = np.stack([np.cos(s), np.sin(s), 0 * s], axis=1)
    p = np.asarray(centre) + radius * radial
    e = (
        -math.cos(math.radians(tilt)) * np.array([0, 0, 1.0])
        - math.sin(math.radians(tilt)) * radial
    )
    return ToolPath(np.linspace(0.0, period, n), p, e, name="tilted circle")


def random_ladder(rng, layers=4, n=2, max_rungs=4, spread=1.0):
    q = [rng.uniform(-spread, spread, (rng.integers(1, max_rungs + 1), n)) for _ in range(layers)]
    pen = [rng.uniform(0, 0.3, len(x)) for x in q]
    return q, pen


def brute_force(q, pen, bound, w, norm):
    best = (math.inf, None)
    for combo in itertools.product(*[range(len(x)) for x in q]):
        cost = sum(pen[k][i] for k, i in enumerate(combo))
        for k in range(len(q) - 1):
            d = np.abs(q[k + 1][combo[k + 1]] - q[k][combo[k]])
            if np.any(d > bound):
                cost = math.inf
                break
            cost += float(np.sum(w * d * d)) if norm == "squared" else float(np.max(w * d))
        if cost < best[0]:
            best = (cost, combo)
    return best


@pytest.mark.parametrize("norm", ["squared", "max"])
def test_dp_is_optimal_on_random_ladders(norm, rng):
    checked = 0
    for _ in range(60):
        q, pen = random_ladder(rng, layers=int(rng.integers(2, 6)), n=int(rng.integers(1, 4)))
        n = q[0].shape[1]
        bound = np.full(n, 1.2)
        w = rng.uniform(0.5, 2.0, n)
        cost, combo = brute_force(q, pen, bound, w, norm)
        if combo is None:
            with pytest.raises(UnreachablePoint):
                ladder_search(q, pen, bound, weights=w, norm=norm, chunk=2)
            continue
        for solver in (ladder_search, ladder_search_reference):
            kwargs = {"chunk": 2} if solver is ladder_search else {}
            sol = solver(q, pen, bound, weights=w, norm=norm, **kwargs)
            assert sol.cost == pytest.approx(cost, abs=1e-12)
            # the returned path has that cost (ties may pick another combo)
            again = sum(pen[k][i] for k, i in enumerate(sol.index))
            for k in range(len(q) - 1):
                d = np.abs(q[k + 1][sol.index[k + 1]] - q[k][sol.index[k]])
                assert np.all(d <= bound)
                again += np.sum(w * d * d) if norm == "squared" else np.max(w * d)
            assert again == pytest.approx(cost, abs=1e-12)
        checked += 1
    assert checked > 20


def test_fast_and_reference_agree_on_bigger_ladders(rng):
    for _ in range(5):
        q, pen = random_ladder(rng, layers=8, n=6, max_rungs=40, spread=2.0)
        bound = np.full((7, 6), 2.5)
        fast = ladder_search(q, pen, bound, chunk=7)
        ref = ladder_search_reference(q, pen, bound)
        assert fast.cost == pytest.approx(ref.cost, rel=1e-12)
        nobound = ladder_search(q, pen, None)
        assert nobound.cost <= fast.cost + 1e-12


def test_unreachable_layers_are_reported():
    q = [np.zeros((2, 1)), np.zeros((0, 1)), np.zeros((1, 1))]
    pen = [np.zeros(2), np.zeros(0), np.zeros(1)]
    with pytest.raises(UnreachablePoint) as info:
        ladder_search(q, pen)
    assert info.value.index == 1
    q = [np.zeros((1, 1)), np.zeros((1, 1)), np.ones((1, 1))]
    pen = [np.zeros(1)] * 3
    for solver in (ladder_search, ladder_search_reference):
        with pytest.raises(UnreachablePoint) as info:
            solver(q, pen, [0.5])
        assert info.value.index == 2
    with pytest.raises(InputError):
        ladder_search(q, pen, norm="l1")


def test_target_frames_spin_about_the_tool_axis():
    path = tilted_circle(n=5)
    psi = psi_samples(math.radians(90))
    np.testing.assert_allclose(psi, [0, np.pi / 2, np.pi, 3 * np.pi / 2])
    frames = target_frames(path, psi)
    rot = path.rotations()
    assert frames.shape == (5, 4, 4, 4)
    np.testing.assert_allclose(frames[:, :, :3, 2], np.repeat(path.e[:, None], 4, axis=1))
    np.testing.assert_allclose(frames[:, 1, :3, 0], rot[:, :, 1], atol=1e-12)


@pytest.fixture(scope="module")
def m710():
    return load_robot("fanuc_m710ic50", tool=M710_TOOL)


def test_fast_and_reference_agree_on_a_real_ladder(m710):
    path = tilted_circle(n=6)
    ladder = build_ladder(m710, path, psi_step=math.radians(30))
    bound = np.diff(path.t)[:, None] * np.full(6, 1.0)
    fast = ladder_search(ladder.q, ladder.penalty, bound)
    ref = ladder_search_reference(ladder.q, ladder.penalty, bound)
    assert fast.cost == pytest.approx(ref.cost, rel=1e-12)
    np.testing.assert_array_equal(fast.index, ref.index)


def test_planner_on_a_closed_path(m710):
    path = tilted_circle(n=48)
    v_max = np.radians([60.0, 60.0, 60.0, 90.0, 90.0, 120.0])
    plan = plan_global(m710, path, psi_step=math.radians(10), v_max=v_max)
    res = plan.result
    assert res.method == "global"
    assert len(res) == len(path)
    assert res.within_limits()
    assert plan.stats.feasible_layers == len(path)
    assert plan.stats.nodes >= len(path)
    # every posture reaches its pose (position, axis and the chosen spin)
    for k, q in enumerate(res.q):
        desired = target_frames(
            path.__class__(
                path.t[k : k + 1], path.p[k : k + 1], path.e[k : k + 1], path.tangents()[k : k + 1]
            ),
            [plan.psi[k]],
        )[0, 0]
        assert np.abs(tcp_pose(m710, q).homogeneous - desired).max() < 1e-9
    assert res.pos_error.max() < 1e-9
    assert res.tilt_error.max() < 1e-9
    # joint-speed limits from the path timing
    dq = np.abs(np.diff(res.q, axis=0))
    assert np.all(dq <= np.diff(path.t)[:, None] * v_max[None, :] + 1e-12)
    metrics = res.metrics()
    assert metrics["complete"] and metrics["within_limits"]


def test_planner_reports_the_unreachable_point(m710):
    path = tilted_circle(n=6)
    p = path.p.copy()
    p[3] = [4.0, 0.0, 0.0]  # far out of reach
    bad = ToolPath(path.t, p, path.e)
    with pytest.raises(UnreachablePoint) as info:
        plan_global(m710, bad, psi_step=math.radians(30))
    assert info.value.index == 3


def test_tight_speed_limit_is_reported(m710):
    path = tilted_circle(n=6, period=0.05)
    with pytest.raises(UnreachablePoint):
        plan_global(m710, path, psi_step=math.radians(30), v_max=1e-3)


def test_planner_numeric_ik_on_ur5():
    robot = load_robot("ur5", tool=[0, 0, 0.1, 0, 0, 0])
    s = np.linspace(0.0, 0.3, 3)
    p = np.stack([0.4 + 0.0 * s, 0.1 * np.cos(s), 0.3 + 0.0 * s], axis=1)
    e = np.tile([0.0, 0.0, -1.0], (3, 1))
    path = ToolPath(np.linspace(0.0, 1.0, 3), p, e)
    plan = plan_global(robot, path, psi_step=math.radians(90), v_max=np.inf)
    assert plan.result.pos_error.max() < 1e-9
    assert plan.result.tilt_error.max() < 1e-9
    assert plan.result.within_limits()


def test_first_point_out_of_reach_is_unreachable_point():
    from twa_pin.errors import UnreachablePoint
    from twa_pin.model.robot import load_robot
    from twa_pin.paths.toolpath import ToolPath

    robot = load_robot("fanuc_m16ib")
    far = ToolPath(
        np.linspace(0, 1, 4), np.tile([5.0, 0, 0.3], (4, 1)), np.tile([0, 0, -1.0], (4, 1))
    )
    with pytest.raises(UnreachablePoint) as info:
        plan_global(robot, far)
    assert info.value.index == 0 and "no IK solution" in str(info.value)


def structured_ladder(rng, layers=30, families=5, samples=24, n=6):
    """A ladder shaped like the ψ ladder: families of rungs that move smoothly with the
    layer and with a spin sample (joint 6 follows it), some rungs forbidden."""
    base = rng.uniform(-3.0, 3.0, (families, n))
    drift = rng.uniform(-0.05, 0.05, (families, n))
    psi = np.linspace(0.0, 2 * np.pi, samples, endpoint=False)
    q, pen = [], []
    for k in range(layers):
        rows = base[:, None, :] + k * drift[:, None, :] + 0.02 * rng.standard_normal((1, 1, n))
        rows = np.repeat(rows, samples, axis=1)
        rows[:, :, 5] += psi[None, :]
        rows[:, :, 3] += 0.1 * np.sin(psi + k / 7)[None, :]
        rows = rows.reshape(-1, n)
        keep = rng.random(len(rows)) > 0.1
        q.append(rows[keep])
        p = rng.uniform(0.0, 0.01, keep.sum())
        p[rng.random(keep.sum()) < 0.05] = np.inf
        pen.append(p)
    return q, pen


@pytest.mark.parametrize("norm", ["squared", "max"])
def test_backends_equal_the_reference_bit_for_bit(norm, rng):
    pytest.importorskip("numba")
    for trial in range(4):
        q, pen = structured_ladder(rng)
        n = q[0].shape[1]
        bound = rng.uniform(0.2, 0.6, (len(q) - 1, n))
        bound[:, int(rng.integers(0, 5))] = np.inf if trial == 3 else 0.4
        w = rng.uniform(0.5, 2.0, n)
        ref = ladder_search_reference(q, pen, bound, weights=w, norm=norm)
        fast = ladder_search(q, pen, bound, weights=w, norm=norm, backend="numba")
        assert fast.cost == ref.cost  # same sums in the same order: bit for bit
        np.testing.assert_array_equal(fast.index, ref.index)
        slow = ladder_search(q, pen, bound, weights=w, norm=norm, backend="numpy", chunk=5)
        assert slow.cost == pytest.approx(ref.cost, rel=1e-12)


def test_numba_backend_on_unbounded_and_one_bound_ladders(rng):
    pytest.importorskip("numba")
    for bound in (None, np.array([0.5, np.inf, np.inf]), np.array([np.inf, 0.0, 0.7])):
        q, pen = random_ladder(rng, layers=6, n=3, max_rungs=30, spread=1.0)
        if bound is not None and bound[1] == 0.0:
            for x in q:
                x[:, 1] = 0.25  # a zero bound: only equal values connect
        try:
            ref = ladder_search_reference(q, pen, bound)
        except UnreachablePoint as exc:
            with pytest.raises(UnreachablePoint) as info:
                ladder_search(q, pen, bound, backend="numba")
            assert info.value.index == exc.index
            continue
        fast = ladder_search(q, pen, bound, backend="numba")
        assert fast.cost == ref.cost
        np.testing.assert_array_equal(fast.index, ref.index)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_streamed_search_equals_one_call(backend, rng):
    if backend == "numba":
        pytest.importorskip("numba")
    from twa_pin.planning.planner import LadderDP

    q, pen = structured_ladder(rng, layers=25)
    bound = np.full((24, 6), 0.4)
    whole = ladder_search(q, pen, bound, backend=backend)
    dp = LadderDP(6, np.ones(6), "squared", backend=backend)
    for lo, hi in ((0, 1), (1, 9), (9, 10), (10, 25)):
        sizes = [len(x) for x in q[lo:hi]]
        dp.feed(
            np.vstack(q[lo:hi]),
            np.concatenate(pen[lo:hi]),
            np.r_[0, np.cumsum(sizes)],
            bound[max(lo - 1, 0) : hi - 1],
        )
    index, cost = dp.finish()
    assert cost == whole.cost
    np.testing.assert_array_equal(index, whole.index)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_backends_report_the_same_unreachable_layer(backend):
    if backend == "numba":
        pytest.importorskip("numba")
    q = [np.zeros((2, 1)), np.zeros((2, 1)), np.ones((1, 1)), np.zeros((0, 1))]
    pen = [np.zeros(2), np.zeros(2), np.zeros(1), np.zeros(0)]
    with pytest.raises(UnreachablePoint) as info:
        ladder_search(q, pen, [0.5], backend=backend)
    assert info.value.index == 2 and "speed limits" in str(info.value)
    pen[2] = np.array([np.inf])
    with pytest.raises(UnreachablePoint) as info:
        ladder_search(q, pen, [2.0], backend=backend)
    assert info.value.index == 2 and "no IK solution" in str(info.value)
    with pytest.raises(InputError):
        ladder_search(q, pen, backend="fortran")


def test_streamed_plan_equals_the_whole_ladder_plan(m710, monkeypatch):
    from twa_pin.planning import planner

    path = tilted_circle(n=40)
    v_max = np.radians([60.0, 60.0, 60.0, 90.0, 90.0, 120.0])
    bounds = planner.step_bounds(m710, path, v_max)
    args = (m710, path, bounds, math.radians(10), None, "squared", 1e-4, "ps", 16)
    whole = planner._plan_whole(*args, None)
    monkeypatch.setattr(planner, "PIECE_POSES", 36 * 7)  # pieces of 7 points
    streamed = planner._plan_streamed(*args)
    np.testing.assert_array_equal(streamed[0], whole[0])  # q: the same bits
    np.testing.assert_array_equal(streamed[1], whole[1])  # ψ
    assert streamed[2] == whole[2]  # cost
    np.testing.assert_array_equal(streamed[3], whole[3])  # rungs per point
    plan = plan_global(m710, path, psi_step=math.radians(10), v_max=v_max, refine=False)
    np.testing.assert_array_equal(plan.result.q, whole[0])
    assert plan.stats.nodes == int(whole[3].sum())
