"""Fits of what the thesis does not print, for chapters 3, 5 (Table 5.1) and 6 (SPEC §4).

Each ``fit_*`` function is a small deterministic search (a grid, then a local refinement)
over the parameters the text leaves open, scored by a **misfit** against the numbers it does
print for *one* run; the other runs of the chapter are then *predicted* by
:mod:`twa_pin.reproduce.ch5_6` / :mod:`twa_pin.reproduce.ch3_4` with the fit held fixed. The
values found are stored as scenario defaults (:data:`twa_pin.scenarios.TOOL60_FIT`,
:data:`twa_pin.scenarios.TILTED_TOOL_FIT`, :data:`twa_pin.scenarios.SPHERE_MILLING_FIT`);
tests and ``twa-pin reproduce`` use the stored values, never the search.

Misfit (as issue 12 asks): the sum over the printed numbers of ``log(project / thesis)²``
for speeds and indices, ``(Δangle / 1 rad)²`` for joint angles and motion ranges and
``(Δt / 10 s)²`` for instants; a printed "out of limits" that the run does not show costs
1 per joint (and so does a joint out that the thesis says is inside).

Rerun: ``python -m twa_pin.reproduce.fit_ch3_5_6 ch3|ch3m16|ch5|ch6`` (or ``twa-pin
reproduce fit-ch3|fit-ch3m16|fit-ch5|fit-ch6``); each prints the best candidates and the
values to store in :mod:`twa_pin.scenarios`. Budgets (in each docstring) are a few minutes
on one core.
"""

from __future__ import annotations

import itertools
import math
import sys
from dataclasses import dataclass, field

import numpy as np

from ..adapt.dynamic import DynamicParams, WeightsAdapter
from ..adapt.task import AdaptTask, subsample
from ..errors import TwaPinError, UnreachablePoint
from ..scenarios import get_scenario
from ..twa.result import Result
from ..twa.settings import literal_line_9

__all__ = [
    "CH5_THESIS",
    "CH6_PREDICTED",
    "CH6_THESIS",
    "PUMA_SEARCH_OUTCOME",
    "Candidate",
    "ch6_misfit",
    "ch5_residuals",
    "ch6_numbers",
    "ch6_residuals",
    "evaluate_ch5",
    "evaluate_ch6",
    "fit_ch3_m16",
    "fit_ch3_puma",
    "fit_ch5",
    "fit_ch6",
    "main",
]

#: Printed numbers of §6.3 the ch. 6 fit uses (L2421–L2431): Test A max |J5|, |J6| [deg]
#: (out of limits); Test B max J4, J6 speeds [deg/s] and the instant of the high speeds [s].
#: Test B's 97°/130° and everything of Test C are left out: they are predicted.
CH6_THESIS = {
    "A_J5_deg": 134.0,
    "A_J6_deg": 417.0,
    "B_v4_deg_s": 102.0,
    "B_v6_deg_s": 74.0,
    "B_t_s": 84.0,
}
#: Printed numbers of §6.3 that are predicted, not fitted: Test B max |J5|, |J6| [deg] (within
#: limits), Test C max J4, J6 speeds [deg/s].
CH6_PREDICTED = {"B_J5_deg": 97.0, "B_J6_deg": 130.0, "C_v4_deg_s": 27.0, "C_v6_deg_s": 13.0}


@dataclass
class Candidate:
    """One point of a search: its parameters, misfit and the numbers it produced."""

    params: dict
    misfit: float
    numbers: dict = field(default_factory=dict)


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


# --------------------------------------------------------------------------- chapter 6


def ch6_numbers(res_a: Result | None, res_b: Result | None) -> dict:
    """The §6.3 quantities of a Test A and a Test B run (``None``: not solved to the end)."""
    out: dict = {}
    if res_a is not None:
        a = np.degrees(np.abs(res_a.q).max(axis=0))
        out.update(A_J5_deg=float(a[4]), A_J6_deg=float(a[5]), A_in=res_a.within_limits())
    if res_b is not None:
        b = np.degrees(np.abs(res_b.q).max(axis=0))
        qd = np.abs(res_b.qd)
        v = np.degrees(qd.max(axis=0))
        out.update(
            B_J5_deg=float(b[4]),
            B_J6_deg=float(b[5]),
            B_v4_deg_s=float(v[3]),
            B_v6_deg_s=float(v[5]),
            B_t_s=float(res_b.t[int(np.argmax(qd.max(axis=1)))]),
            B_in=res_b.within_limits(),
        )
    return out


def ch6_residuals(numbers: dict) -> dict:
    """Residual of every printed §6.3 number (see the module doc for the weighting)."""
    res = {}
    for key, th in CH6_THESIS.items():
        if key not in numbers:
            res[key] = math.inf
        elif key.endswith("_deg"):
            res[key] = math.radians(numbers[key] - th)
        elif key.endswith("_deg_s"):
            res[key] = math.log(max(numbers[key], 1e-9) / th)
        else:
            res[key] = (numbers[key] - th) / 10.0
    if "A_in" in numbers:
        res["A_out_of_limits"] = 0.0 if not numbers["A_in"] else 1.0
    return res


def ch6_misfit(numbers: dict) -> float:
    """Sum of squared residuals (:func:`ch6_residuals`); ``inf`` if a run did not finish."""
    return float(sum(r * r for r in ch6_residuals(numbers).values()))


def _ch6_runs(params: dict, stride: int, q0=None):
    sc = get_scenario("m710_tool60", q0=q0, **params)
    robot = sc.make_robot()
    path = subsample(sc.path, stride, sc.turns)
    task = AdaptTask(robot, path, sc.q0 if q0 is None else q0, 0.01, 0.01, {})
    try:
        task.ready()
    except TwaPinError:
        return task, None, None
    try:
        res_a = task.run(task.w0, task.k0)
    except UnreachablePoint:
        res_a = None
    try:
        adapter = WeightsAdapter(robot, len(path), DynamicParams())
        res_b = task.run(task.w0, task.k0, weights_fn=adapter)
    except UnreachablePoint:
        res_b = None
    return task, res_a, res_b


def evaluate_ch6(params: dict, stride: int = 1, q0=None) -> Candidate:
    """Test A and Test B on the cell ``params`` (``m710_tool60`` keywords)."""
    task, res_a, res_b = _ch6_runs(params, stride, q0)
    numbers = ch6_numbers(res_a, res_b)
    cand = Candidate(dict(params), ch6_misfit(numbers), numbers)
    cand.params["q0"] = None if task.q0 is None else [float(x) for x in task.q0]
    return cand


#: Search space of :func:`fit_ch6` (the grid; refinement in phase and start posture follows).
CH6_GRID = {
    "yaw_deg": tuple(range(0, 360, 30)),
    "tool": ((0.15, 0.1), (0.2, 0.15), (0.3, 0.1)),
    "reverse": (False, True),
    "phase_deg": (0.0, 180.0),
}


def fit_ch6(stride: int = 3, top: int = 3, phases: int = 12) -> list[Candidate]:
    """Fit the 60° tool's cell to §6.3's printed Test A and Test B numbers.

    Search (budget: 144 Test A/B pairs on every ``stride``-th point, then 36·``top`` and
    the start postures on the full path; about five minutes on one core):

    1. grid :data:`CH6_GRID`: part yaw every 30° about eq 3.30's z (the frame's translation
       is printed and kept), three torch geometries (body, tip) [m], both travel directions,
       start at φ = 0 or half a turn; the 60° angle, the saddle (radii, 1829 mm, 133 s per
       turn) and w = k = 0.01 (eq 5.5) are fixed;
    2. for the ``top`` best, on the full path: the start phase every 360°/``phases`` and
       the yaw ±15°;
    3. for the best of those: every start posture ``initial_posture`` finds inside the
       limits (14 seeds), on the full path.

    Returns:
        The final candidates, best first (each with its full-path numbers).
    """
    grid = list(
        itertools.product(
            CH6_GRID["yaw_deg"], CH6_GRID["tool"], CH6_GRID["reverse"], CH6_GRID["phase_deg"]
        )
    )
    _say(f"fit ch6: grid of {len(grid)} cells, stride {stride}")
    found = []
    for yaw, (body, tip), rev, ph in grid:
        params = {"yaw": math.radians(yaw), "tool_body": body, "tool_tip": tip,
                  "reverse": rev, "phase": math.radians(ph)}  # fmt: skip
        found.append(evaluate_ch6(params, stride))
    found.sort(key=lambda c: c.misfit)
    for c in found[:top]:
        _say(f"  grid best {c.misfit:.3f} {c.params}")
    refined = []
    for c in found[:top]:
        for dyaw, k in itertools.product((-15.0, 0.0, 15.0), range(phases)):
            params = {**c.params, "phase": 2 * math.pi * k / phases,
                      "yaw": c.params["yaw"] + math.radians(dyaw)}  # fmt: skip
            params.pop("q0", None)
            refined.append(evaluate_ch6(params, 1))
    refined.sort(key=lambda c: c.misfit)
    best = dict(refined[0].params)
    best.pop("q0", None)
    _say(f"  refined best {refined[0].misfit:.3f} {best} {refined[0].numbers}")
    from ..twa.posture import initial_posture

    sc = get_scenario("m710_tool60", q0=None, **best)
    robot = sc.make_robot()
    _, cands = initial_posture(robot, sc.full_path(), return_all=True)
    starts = []
    for q, inside, _ in cands:
        if inside and not any(np.allclose(q, s, atol=1e-3) for s in starts):
            starts.append(q)
    final = [evaluate_ch6(best, 1, None)]
    final += [evaluate_ch6(best, 1, q) for q in starts]
    final.sort(key=lambda c: c.misfit)
    return final


# --------------------------------------------------------------------------- chapter 3


def run_scenario(sc, label: str, path=None, **overrides):
    """:func:`twa_pin.reproduce.ch3_4.run_scenario`'s run (kept here so that this module does
    not import the page module that imports it): follow ``sc.full_path()`` (or ``path``)
    from ``sc.q0`` with the scenario's robot, limits, ``w`` and ``q_ref``; returns an object
    with ``result``, ``complete`` (partial result kept at an unreachable point)."""
    from types import SimpleNamespace

    from ..twa.follow import follow_path

    kw = sc.follow_options()
    kw.pop("k", None)
    kw.update(overrides)
    try:
        res = follow_path(sc.make_robot(), sc.full_path() if path is None else path, sc.q0, **kw)
        return SimpleNamespace(label=label, result=res, complete=True, stopped_at=None)
    except UnreachablePoint as exc:
        return SimpleNamespace(label=label, result=exc.partial, complete=False,
                               stopped_at=exc.index)  # fmt: skip


def _first_out(res: Result, joint: int) -> float | None:
    """Time [s] at which joint ``joint`` (1-based) first leaves its limits, or ``None``."""
    d = res.distance_to_limits()[:, joint - 1]
    idx = np.flatnonzero(d < -1e-9)
    return None if idx.size == 0 else float(res.t[idx[0]])


def puma_starts(spins: int = 12) -> list[np.ndarray]:
    """Start postures of the PUMA search: θ₀ (eq 3.18) and every distinct closed-form IK
    posture (:func:`twa_pin.model.ik.analytic_ik_batch`, 8 branches) of the first point of
    the circle with the tool spun about ``e`` by ``360°/spins`` steps, wrapped into the
    PUMA 560 limits where a 2π shift does it (postures 0.01 rad apart count once)."""
    from ..model.ik import analytic_ik_batch
    from ..model.robot import wrap_to_limits

    sc = get_scenario("puma_circle")
    robot = sc.make_robot()
    r0 = sc.path.rotations()[0]
    poses = []
    for k in range(spins):
        a = 2 * math.pi * k / spins
        c, s_ = math.cos(a), math.sin(a)
        spin = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
        pose = np.eye(4)
        pose[:3, :3] = r0 @ spin
        pose[:3, 3] = sc.path.p[0]
        poses.append(pose)
    sols = analytic_ik_batch(robot, np.array(poses)).reshape(-1, 6)
    starts = [np.asarray(sc.q0, dtype=float)]
    for q in sols:
        if not np.all(np.isfinite(q)):
            continue
        q = wrap_to_limits(robot, q)
        if not any(np.allclose(q, s, atol=1e-2) for s in starts):
            starts.append(np.asarray(q, dtype=float))
    return starts


#: Outcome of :func:`fit_ch3_puma` with its defaults (``python -m
#: twa_pin.reproduce.fit_ch3_5_6 ch3`` prints these counts): per limit reading, the number of
#: starts whose one-turn Table 3.2 run stays within the limits, and TWA's best margin [rad].
PUMA_SEARCH_OUTCOME = {
    "starts": 49,
    "readings": {
        "puma560": {"starts": 49, "twa_within": 0, "augmented_within": 0,
                    "best_twa_margin": -1.203},
        "centred": {"starts": 49, "twa_within": 0, "augmented_within": 12,
                    "best_twa_margin": -1.777},
    },
}  # fmt: skip


def fit_ch3_puma(iterations: int = 20, spins: int = 12) -> list[Candidate]:
    """Search a start posture for Table 3.2 whose run stays within the limits.

    Search (budget: 2 limit readings × (1 + the distinct IK postures of :func:`puma_starts`,
    48 with the default 12 spins) one-turn TWA and augmented runs at ``iterations`` fixed
    iterations per segment, about two minutes): for each reading of the limits
    (``puma560``, ``centred``) and each start, Table 3.2's TWA run (eq 3.10's W,
    reference θ₀) and the augmented run. Misfit: ``-min distance to the limits`` [rad] of
    the TWA run (larger margin first), ``+10`` if TWA leaves them, ``+5`` if the augmented
    run does; a candidate qualifies when both stay within the limits.

    Returns:
        Every candidate, best first; ``numbers`` holds each run's limit status.
    """
    starts = puma_starts(spins)
    _say(f"fit ch3 PUMA: {len(starts)} start postures x 2 limit readings")
    out = []
    for limits in ("puma560", "centred"):
        for q in starts:
            sc = get_scenario("puma_circle", limits=limits, q0=q)
            numbers = {"limits": limits}
            for m in ("twa", "augmented"):
                run = run_scenario(
                    sc,
                    m,
                    path=sc.path,
                    method=m,
                    fixed_iterations=iterations,
                    redundant_step="every",  # Table 3.2's literal line 9, as table_3_2
                )
                res = run.result
                ok = run.complete and res is not None and res.within_limits()
                numbers[f"{m}_within"] = bool(ok)
                numbers[f"{m}_margin"] = (
                    float(res.distance_to_limits().min()) if res is not None else -math.inf
                )
            misfit = -numbers["twa_margin"] + (0.0 if numbers["twa_within"] else 10.0)
            misfit += 0.0 if numbers["augmented_within"] else 5.0
            out.append(Candidate({"limits": limits, "q0": [float(x) for x in q]}, misfit,
                                 numbers))  # fmt: skip
    out.sort(key=lambda c: c.misfit)
    return out


#: Search space of :func:`fit_ch3_m16` (sphere centre [m], corner polar angle [rad]).
CH3_M16_GRID = {
    "centre_x": (0.9, 1.0, 1.1, 1.2),
    "centre_y": (0.0, 0.2),
    "centre_z": (-0.1, 0.1, 0.3),
    "polar": (0.6, 0.8, 1.0, 1.2),
}


def evaluate_ch3_m16(params: dict) -> Candidate:
    """The augmented run of Fig. 3.6(b) on ``m16_sphere_milling(**params)``: misfit ``1`` per
    joint whose in/out status differs from 'joint 4 out, the others in' plus ``(Δt / 10 s)²``
    between the first instant J4 is out and the thesis's 30 s (L1628)."""
    sc = get_scenario("m16_sphere_milling", **params)
    run = run_scenario(sc, "augmented", method="augmented")
    res = run.result
    if res is None or len(res) == 0 or not run.complete:
        return Candidate(dict(params), math.inf, {"complete": False})
    d = res.distance_to_limits().min(axis=0)
    out = {int(j) + 1 for j in np.flatnonzero(d < -1e-9)}
    t4 = _first_out(res, 4)
    misfit = float(len(out ^ {4})) + (((t4 - 30.0) / 10.0) ** 2 if t4 is not None else 0.0)
    return Candidate(dict(params), misfit, {"out": sorted(out), "t_J4_out_s": t4})


def fit_ch3_m16() -> list[Candidate]:
    """Fit the M-16iB sphere placement on Fig. 3.6(b) (augmented: joint 4 leaves its limit
    from about 30 s, L1628); Figs 3.6(a) and 3.6(c) are then predicted.

    Search (budget: 96 two-turn augmented runs, about a minute): the grid
    :data:`CH3_M16_GRID` — sphere centre and the polar angle of the four corners (azimuths
    45°, 135°, 225°, 315°); radius 0.2 m, T = 50 s, the sine speed profile, W of eq 3.28,
    θ̄ = θ₀ = 0 fixed; the start posture is ``initial_posture``'s (the first point reached
    nearest θ₀ = 0, off the singular q = 0).
    """
    grid = list(
        itertools.product(
            CH3_M16_GRID["centre_x"], CH3_M16_GRID["centre_y"], CH3_M16_GRID["centre_z"],
            CH3_M16_GRID["polar"],
        )
    )  # fmt: skip
    _say(f"fit ch3 M-16iB: grid of {len(grid)} placements")
    found = []
    for x, y, z, polar in grid:
        corners = tuple((polar, math.radians(a)) for a in (45.0, 135.0, 225.0, 315.0))
        found.append(evaluate_ch3_m16({"centre": (x, y, z), "corners": corners}))
    found.sort(key=lambda c: c.misfit)
    return found


# --------------------------------------------------------------------------- Table 5.1

#: Printed numbers of Table 5.1's initial run (L2206): the joints out of their limits and
#: min ω_mom (units not stated; read as SI with the TCP Jacobian, SPEC §2).
CH5_THESIS = {"out": (4, 5), "min_mom": 0.197}

#: Search space of :func:`fit_ch5`.
CH5_GRID = {
    "tilt_deg": (0.0, 20.0, 40.0, 60.0, 80.0),
    "semi_angles": ((0.5, 0.3), (0.7, 0.4), (0.9, 0.5)),
    "centre_xz": ((0.9, 0.0), (0.9, 0.2), (0.9, 0.4), (1.1, 0.0), (1.1, 0.2), (1.1, 0.4)),
    "radius": (0.2, 0.3, 0.4),
}


def ch5_numbers(res: Result | None, stopped: bool = False) -> dict:
    """Out-of-limit joints (1-based) and min ω_mom of one run."""
    if res is None or len(res) == 0:
        return {"complete": False}
    d = res.distance_to_limits().min(axis=0)
    return {
        "complete": not stopped,
        "out": tuple(int(j) + 1 for j in np.flatnonzero(d < -1e-9)),
        "min_mom": float(np.min(res.mom)),
    }


def ch5_residuals(numbers: dict) -> dict:
    """Residuals of Table 5.1's initial column: 1 per joint whose in/out status differs from
    the thesis's (4th and 5th out, the others in), ``log(min ω_mom / 0.197)``."""
    if not numbers.get("complete"):
        return {"complete": math.inf}
    out = set(numbers["out"])
    want = set(CH5_THESIS["out"])
    return {
        "out_of_limit_joints": float(len(out ^ want)),
        "min_mom": math.log(max(numbers["min_mom"], 1e-12) / CH5_THESIS["min_mom"]),
    }


def evaluate_ch5(params: dict, spacing: float | None = None) -> Candidate:
    """The initial run (w = k = 0.01, eq 5.5) of ``m16_tilted_tool(**params)``."""
    kw = dict(params)
    if spacing is not None:
        kw["spacing"] = spacing
    sc = get_scenario("m16_tilted_tool", **kw)
    robot = sc.make_robot()
    task = AdaptTask(robot, sc.full_path(), None, 0.01, 0.01, {})
    res, stopped = None, False
    try:
        task.ready()
        res = task.run(task.w0, task.k0)
    except UnreachablePoint as exc:
        res, stopped = exc.partial, True
    except TwaPinError:
        stopped = True
    numbers = ch5_numbers(res, stopped)
    misfit = float(sum(r * r for r in ch5_residuals(numbers).values()))
    return Candidate(dict(params), misfit, numbers)


def fit_ch5(search_spacing: float = 0.01, top: int = 5) -> list[Candidate]:
    """Fit the Table 5.1 cell (``m16_tilted_tool``) to its initial run (L2206).

    Search (budget: 270 initial runs on a coarse path, every ``search_spacing`` m, then
    ``top`` on the default 2 mm spacing; about a minute on one core): the grid
    :data:`CH5_GRID` — pole tilt toward the robot, swing of the tool axis, sphere centre
    (x, z; y = 0, in front of the robot) and radius, yaw 0; the tool (eq 3.26), the weights
    (eq 5.5), the speed (20 mm/s) and two turns fixed. The start posture is
    ``initial_posture``'s (not searched). Scored by :func:`ch5_residuals`.

    Returns:
        The ``top`` grid best re-evaluated on the default spacing, best first.
    """
    grid = list(
        itertools.product(
            CH5_GRID["tilt_deg"], CH5_GRID["semi_angles"], CH5_GRID["centre_xz"],
            CH5_GRID["radius"],
        )
    )  # fmt: skip
    _say(f"fit ch5: grid of {len(grid)} cells, spacing {search_spacing} m")
    found = []
    for tilt, sa, (cx, cz), radius in grid:
        params = {"tilt": math.radians(tilt), "semi_angles": sa, "centre": (cx, 0.0, cz),
                  "radius": radius}  # fmt: skip
        found.append(evaluate_ch5(params, search_spacing))
    found.sort(key=lambda c: c.misfit)
    for c in found[:top]:
        _say(f"  grid best {c.misfit:.4f} {c.params} {c.numbers}")
    final = [evaluate_ch5(c.params) for c in found[:top]]
    final.sort(key=lambda c: c.misfit)
    return final


# --------------------------------------------------------------------------- command line


@literal_line_9
def main(argv: list[str] | None = None) -> int:
    """``python -m twa_pin.reproduce.fit_ch3_5_6 ch3|ch3m16|ch5|ch6``: run one fit, print it;
    returns the exit status (2 for a bad argument)."""
    args = sys.argv[1:] if argv is None else argv
    fits = {"ch3": fit_ch3_puma, "ch3m16": fit_ch3_m16, "ch5": fit_ch5, "ch6": fit_ch6}
    if len(args) != 1 or args[0] not in fits:
        print(f"usage: python -m twa_pin.reproduce.fit_ch3_5_6 {'|'.join(fits)}", file=sys.stderr)
        return 2
    result = fits[args[0]]()
    if result and "twa_within" in result[0].numbers:
        for limits in ("puma560", "centred"):
            sub = [c for c in result if c.params["limits"] == limits]
            print(
                f"limits {limits}: {len(sub)} starts, TWA within "
                f"{sum(c.numbers['twa_within'] for c in sub)}, augmented within "
                f"{sum(c.numbers['augmented_within'] for c in sub)}, best TWA margin "
                f"{max(c.numbers['twa_margin'] for c in sub):.3f} rad"
            )
    for c in result[:5]:
        print(f"misfit {c.misfit:.4f}")
        print(f"  params {c.params}")
        print("  numbers " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                        for k, v in c.numbers.items()))  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
