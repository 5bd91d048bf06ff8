"""Continuous ψ refinement of the global plan (#15): derivatives against differences, the
banded solve against a dense one, and the quality criteria on small milling and saddle cases."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from twa_pin.errors import InputError, UnreachablePoint
from twa_pin.model.ik import analytic_ik_batch
from twa_pin.planning import refine as refine_mod
from twa_pin.planning.planner import plan_global, refine_plan, step_bounds
from twa_pin.planning.refine import (
    refine_spin,
    spin_derivative,
    spin_objective,
)
from twa_pin.scenarios import get_scenario
from twa_pin.twa.follow import follow_path
from twa_pin.twa.posture import initial_posture

PSI_STEP = math.radians(10.0)


def _case(name, **kw):
    sc = get_scenario(name, **kw)
    robot = sc.make_robot()
    path = sc.full_path()
    q0 = sc.q0 if sc.q0 is not None else initial_posture(robot, path)
    try:
        twa = follow_path(robot, path, q0, method="twa", **sc.follow_options())
    except UnreachablePoint as exc:
        twa = exc.partial
    plan = plan_global(robot, path, psi_step=PSI_STEP, refine=False)
    return robot, path, twa, plan


@pytest.fixture(scope="module")
def milling():
    """One turn of the M-16iB sphere milling, 15 samples per edge (61 points)."""
    return _case("m16_sphere_milling", turns=1, samples_per_edge=15)


@pytest.fixture(scope="module")
def saddle():
    """The M-710iC/50 saddle weld, two turns at 1 cm spacing (367 points)."""
    return _case("m710_saddle_weld", spacing=0.01)


def _j6_range(q):
    return float(np.ptp(q[:, 5]))


def _branch_q(robot, path, psi, label, near):
    """The posture of closed-form branch ``label`` at spin ``psi`` for every point."""
    poses = refine_mod._frames(path.rotations(), path.p, psi)
    q = analytic_ik_batch(robot, poses)[np.arange(len(psi)), label]
    return refine_mod._nearest_copy(q, near, robot.revolute)


def test_spin_derivative_is_the_derivative_of_the_branch(milling):
    robot, path, _, plan = milling
    q, psi = plan.result.q, plan.psi
    labels = refine_mod._Branches(robot, path, q, psi).labels
    h = 1e-6
    fd = (
        _branch_q(robot, path, psi + h, labels, q) - _branch_q(robot, path, psi - h, labels, q)
    ) / (2 * h)
    g = spin_derivative(robot, q)
    np.testing.assert_allclose(g, fd, atol=1e-5 * (1 + np.abs(g).max()))


def test_gradient_matches_a_difference_of_the_objective(milling):
    robot, path, _, plan = milling
    q, psi = plan.result.q, plan.psi
    wt = refine_mod._weights(robot, path, None, 1e-3, 1e-3, 0.05)._replace(nu=1e-3)
    problem = refine_mod._Problem(robot, wt)
    labels = refine_mod._Branches(robot, path, q, psi).labels
    _, ps = problem.energy(q)
    grad, _, _ = problem.derivatives(q, spin_derivative(robot, q), ps)
    h = 1e-6
    for i in (0, 7, 30, len(psi) - 1):
        step = np.zeros_like(psi)
        step[i] = h
        e_plus = problem.energy(_branch_q(robot, path, psi + step, labels, q))[0]
        e_minus = problem.energy(_branch_q(robot, path, psi - step, labels, q))[0]
        assert grad[i] == pytest.approx((e_plus - e_minus) / (2 * h), rel=1e-4, abs=1e-8)


def test_banded_step_equals_the_dense_solve():
    rng = np.random.default_rng(3)
    n = 9
    off = rng.normal(size=n - 1)
    diag = np.abs(off).sum() + rng.uniform(1, 2, n)  # diagonally dominant: SPD
    grad = rng.normal(size=n)
    movable = np.ones(n, dtype=bool)
    movable[0] = False
    h = np.diag(diag + 0.1) + np.diag(off, 1) + np.diag(off, -1)
    keep = np.flatnonzero(movable)
    dense = np.zeros(n)
    dense[keep] = -np.linalg.solve(h[np.ix_(keep, keep)], grad[keep])
    np.testing.assert_allclose(refine_mod._banded_step(diag, off, grad, 0.1, movable), dense)


def test_criterion_a_milling_within_limits_where_twa_is_not(milling):
    robot, path, twa, plan = milling
    ref = refine_plan(robot, path, plan)
    info = ref.stats.extra["refine"]
    assert not twa.within_limits()
    assert plan.result.within_limits()
    assert ref.result.within_limits()
    d_plan = plan.result.metrics()["min_distance_to_limits"]
    assert ref.result.metrics()["min_distance_to_limits"] >= 0.8 * d_plan
    assert info["iterations"] > 0 and info["objective_end"] < info["objective_start"]
    m = ref.result.metrics()
    assert m["max_position_error"] < 1e-9 and m["max_tilt_error"] < 1e-9  # the task is kept


def test_criterion_b_saddle_not_worse_than_twa(saddle):
    robot, path, _, plan = saddle
    sc = get_scenario("m710_saddle_weld", spacing=0.01)
    # TWA's h acts once per point: at 1 cm (a tenth of the scenario's 1 mm points) w x 10 keeps
    # the scenario's gain per metre of seam; with and without the singularity term
    w10 = 10 * np.asarray(sc.w, dtype=float)
    twa = follow_path(robot, path, sc.q0, method="twa", w=w10, k=sc.k)
    twa_k0 = follow_path(robot, path, sc.q0, method="twa", w=w10)
    ref = refine_plan(robot, path, plan)
    m_ref = ref.result.metrics()
    assert m_ref["within_limits"]
    for base in (twa, twa_k0):
        assert m_ref["max_joint_speed"] <= 1.1 * base.metrics()["max_joint_speed"]
        assert _j6_range(ref.result.q) <= 1.1 * _j6_range(base.q)
    # the grid plan winds joint 6; the refinement unwinds it
    assert _j6_range(plan.result.q) > 2 * _j6_range(ref.result.q)


def test_objective_decreases_and_steps_stay_within_bounds(saddle):
    robot, path, _, plan = saddle
    bounds = step_bounds(robot, path, None)
    out = refine_spin(robot, path, plan.result.q, plan.psi, step_bounds=bounds)
    hist = np.array(out.stats.history)
    assert len(hist) == out.stats.iterations + 1 > 2
    assert np.all(np.diff(hist) < 0)
    assert out.stats.objective_end == pytest.approx(spin_objective(robot, path, out.q))
    assert np.all(np.abs(np.diff(out.q, axis=0)) <= bounds + 1e-12)
    d0 = np.minimum(plan.result.q - robot.lower, robot.upper - plan.result.q).min()
    d = np.minimum(out.q - robot.lower, robot.upper - out.q).min()
    assert d >= 0.9 * d0  # keep_fraction's floor
    peak = np.abs(np.diff(out.q, axis=0)) / np.diff(path.t)[:, None]
    peak0 = np.abs(np.diff(plan.result.q, axis=0)) / np.diff(path.t)[:, None]
    assert peak.max() <= peak0.max() * (1 + 1e-9)


def test_plan_global_refines_by_default(milling):
    robot, path, _, plan = milling
    default = plan_global(robot, path, psi_step=PSI_STEP)
    assert default.stats.extra["refine"]["iterations"] > 0
    assert default.result.params["refine"]["reason"] in ("converged", "max_iter", "no decrease")
    # the grid plan's ψ sits on the grid, the refined one leaves it
    on_grid = np.abs(np.remainder(plan.psi / PSI_STEP + 0.5, 1.0) - 0.5) < 1e-9
    assert np.all(on_grid)
    assert not np.all(np.abs(np.remainder(default.psi / PSI_STEP + 0.5, 1.0) - 0.5) < 1e-9)
    assert "refine" not in plan.stats.extra


def test_fix_first_holds_the_start(milling):
    robot, path, _, plan = milling
    out = refine_spin(robot, path, plan.result.q, plan.psi, fix_first=True)
    assert out.stats.iterations > 0
    assert out.psi[0] == plan.psi[0]
    np.testing.assert_array_equal(out.q[0], plan.result.q[0])
    assert np.max(np.abs(out.psi - plan.psi)) > 1e-3


def test_numeric_corrector_follows_the_same_branch(milling, monkeypatch):
    robot, path, _, plan = milling
    analytic = refine_spin(robot, path, plan.result.q, plan.psi, max_iter=3)
    monkeypatch.setattr(refine_mod, "supports_analytic_ik", lambda robot: False)
    numeric = refine_spin(robot, path, plan.result.q, plan.psi, max_iter=3)
    assert numeric.stats.iterations == analytic.stats.iterations == 3
    np.testing.assert_allclose(numeric.q, analytic.q, atol=1e-8)


def test_bad_inputs(milling):
    robot, path, _, plan = milling
    with pytest.raises(InputError, match="do not fit"):
        refine_spin(robot, path, plan.result.q[:-1], plan.psi)
    with pytest.raises(InputError, match="keep_fraction"):
        refine_spin(robot, path, plan.result.q, plan.psi, keep_fraction=2.0)
    with pytest.raises(InputError, match="singularity_weight"):
        refine_spin(robot, path, plan.result.q, plan.psi, singularity_weight=-1.0)


def test_solve_global_refines_unless_told_not_to(tmp_path):
    import twa_pin
    from twa_pin import cli
    from twa_pin.twa.output import read_joints_csv

    weld = Path(__file__).resolve().parents[1] / "docs" / "examples" / "weld.csv"
    tool = "0 0 0.15 0 0 0"
    base = ["solve", "--robot", "fanuc_m16ib", "--tool", tool, "--path", str(weld),
            "--method", "global", "--no-plots"]  # fmt: skip
    assert cli.main([*base, "--out", str(tmp_path / "refined")]) == 0
    assert cli.main([*base, "--out", str(tmp_path / "grid"), "--no-refine"]) == 0
    _, refined = read_joints_csv(tmp_path / "refined" / "joints.csv")
    _, grid = read_joints_csv(tmp_path / "grid" / "joints.csv")
    robot = twa_pin.load_robot("fanuc_m16ib", tool=tool)
    path = twa_pin.load_path(str(weld))
    assert spin_objective(robot, path, refined) < 0.9 * spin_objective(robot, path, grid)
    for run in ("refined", "grid"):
        assert json.loads((tmp_path / run / "metrics.json").read_text())["within_limits"]


def test_a_branch_switch_is_held():
    """Without speed limits the grid plan of the small two-turn milling flips the wrist
    twice; both sides of each flip keep the plan's posture."""
    sc = get_scenario("m16_sphere_milling", samples_per_edge=15)
    robot, path = sc.make_robot(), sc.full_path()
    plan = plan_global(robot, path, psi_step=PSI_STEP, v_max=np.inf, refine=False)
    q = plan.result.q
    jumps = np.flatnonzero(np.abs(np.diff(q, axis=0)).max(axis=1) > 0.5)
    assert len(jumps) >= 1
    out = refine_spin(robot, path, q, plan.psi)
    assert out.stats.iterations > 0 and out.stats.objective_end < out.stats.objective_start
    for k in jumps:
        np.testing.assert_array_equal(out.q[k : k + 2], q[k : k + 2])
    assert np.all((out.q >= robot.lower) & (out.q <= robot.upper))
