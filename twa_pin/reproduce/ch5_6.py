"""Reproduction of the thesis's chapters 5 and 6: ``docs/reproduce_ch5.md``,
``docs/reproduce_ch6.md`` and their figures ``docs/img/ch5_*.png``, ``docs/img/ch6_*.png``.

* chapter 5 — self-adaptation (Algorithm 4.1) on Examples 1–3 (§5.4): the rectangle with a
  tool ``e_t ⊥ e₆`` (eqs 5.5–5.7), the saddle weld with ``e_t ∥ e₆`` (Test IV, eqs 5.8–5.9)
  and the M-16 with a tool neither (Table 5.1, eqs 5.10–5.13); Figs 5.4–5.7, 5.10–5.12;
* chapter 6 — dynamic adaptation (eqs 6.1–6.14, Algorithm 6.1) on the 60° tool: Tests A, B,
  C (§6.3, Table 6.1); Figs 6.5–6.10.

Every table stands the project's numbers beside the thesis's with a sentence for every
difference (SPEC §4). The scenarios are read at run time (:func:`twa_pin.scenarios.
get_scenario`); nothing is tuned to match a number. The search runs on every
:data:`SEARCH_STRIDE`-th point of the path (both turns) to keep the regeneration to minutes;
the adapted weights are then evaluated on the full path.

Byte-stable: no time stamps or wall times in the pages, fixed number formats, PNGs from
:mod:`twa_pin.viz.plots` (deterministic). Check with
``twa-pin reproduce ch5 && twa-pin reproduce ch6 && git diff --exit-code docs/``.
Entry points: :func:`reproduce_ch5`, :func:`reproduce_ch6` (``out_dir`` → path written).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..adapt.dynamic import DynamicParams, Requirements, WeightsAdapter, dynamic_adapt
from ..adapt.iws import classify_tool_axis, iws_decoupled, tool_axis_angle
from ..adapt.lsm import LSMSettings
from ..adapt.self_adaptation import SelfAdaptation, self_adapt
from ..adapt.task import AdaptTask, subsample
from ..errors import UnreachablePoint
from ..files import atomic_write_text
from ..model.robot import load_robot
from ..scenarios import get_scenario, scenario_task
from ..twa.result import Result
from ..twa.settings import literal_line_9
from ..viz.plots import plot_indices, plot_joint_velocities, plot_joints, plot_sub_displacements

__all__ = [
    "SEARCH_STRIDE",
    "table_5_1_claims",
    "table_6_1_claims",
    "table_6_1_runs",
    "verdict",
    "iws_table",
    "parameters_table",
    "reproduce_ch5",
    "reproduce_ch6",
]

#: The search of chapter 5 runs on every SEARCH_STRIDE-th path point (both turns).
SEARCH_STRIDE = 5
#: LSM settings of the reproduction (TWA runs per joint at most).
SEARCH_LSM = LSMSettings(max_evals=40)
CH5_EXAMPLES = (
    ("Example 1", "m710_rectangle_perp"),
    ("Example 2 (Test IV)", "m710_saddle_weld"),
    ("Example 3", "m16_tilted_tool"),
)


# --------------------------------------------------------------------------- formatting


def _g(x, spec: str = ".3g") -> str:
    if x is None or not math.isfinite(float(x)):
        return "n/a"
    return format(float(x), spec)


def _vec(v, spec: str = ".4g") -> str:
    return "[" + ", ".join(format(float(x), spec) for x in v) + "]"


def _table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def _ordinal(j: int) -> str:
    return {1: "1st", 2: "2nd", 3: "3rd"}.get(j, f"{j}th")


def _out_of_limits(res: Result | None) -> str:
    if res is None or len(res) == 0:
        return "n/a"
    d = res.distance_to_limits().min(axis=0)
    bad = [i + 1 for i in np.flatnonzero(d < -1e-9)]
    return "none" if not bad else " and ".join(_ordinal(j) for j in bad)


def _img(name: str, title: str) -> str:
    return f"![{title}](img/{name})"


def _section(text: str, name: str) -> str:
    """A table wrapped in markers, so a test can find and compare it."""
    return f"<!-- table:{name} -->\n{text}\n<!-- /table:{name} -->"


class _Run:
    """A full-path evaluation that keeps the partial result of an unreachable point."""

    def __init__(self, label: str, task: AdaptTask, w, k, **extra):
        self.label = label
        self.stopped_at = None
        try:
            self.result = task.run(w, k, **extra)
        except UnreachablePoint as exc:
            self.result, self.stopped_at = exc.partial, exc.index

    @property
    def ok(self) -> bool:
        return self.stopped_at is None and self.result is not None

    def m(self, key: str):
        if self.result is None or len(self.result) == 0:
            return None
        return self.result.metrics()[key]

    def status(self) -> str:
        if self.result is None:
            return "unreachable at the first point"
        inside = "within limits" if self.result.within_limits() else "**out of limits**"
        if self.ok:
            return inside
        return f"unreachable at point {self.stopped_at} ({inside} before)"

    def span(self, j: int, deg: bool = False) -> str:
        if self.result is None or len(self.result) == 0:
            return "n/a"
        q = self.result.q[:, j - 1]
        f = math.degrees if deg else float
        spec = ".0f" if deg else ".3f"
        return f"{format(f(q.min()), spec)} to {format(f(q.max()), spec)}"


def _plot(results: list[_Run], kind: str, path: Path, title: str) -> None:
    items = [r for r in results if r.result is not None and len(r.result)]
    labels = [r.label for r in items]
    res = [r.result for r in items]
    if kind == "joints":
        plot_joints(res, path, labels=labels, title=title)
    elif kind == "indices":
        plot_indices(res, path, labels=labels, title=title)
    elif kind == "velocities":
        plot_joint_velocities(res, path, labels=labels, title=title)
    else:
        plot_sub_displacements(res, path, labels=labels, title=title)


# --------------------------------------------------------------------------- chapter 5


def iws_table() -> str:
    """IWS cases of the three examples (no TWA run: the case follows from the tool alone)."""
    rows = []
    for label, name in CH5_EXAMPLES:
        sc = get_scenario(name)
        robot = load_robot(sc.robot, tool=sc.tool)
        angle = tool_axis_angle(robot)
        case = classify_tool_axis(angle)
        rep = iws_decoupled(robot)
        thesis = {"perpendicular": "4th and 5th", "parallel": "6th and 4th"}.get(
            case, "4-5, 5-6 or 6-4 (three tests)"
        )
        pairs = ", ".join(f"({a}, {b})" for a, b in rep.pairs)
        rows.append(
            [label, sc.robot, _g(math.degrees(min(angle, math.pi - angle)), ".1f"), case,
             thesis, pairs]
        )  # fmt: skip
    head = ["example", "robot", "angle e_t, e6 [deg]", "case", "thesis tunes", "project tunes"]
    return _table(head, rows)


def _adapt(task_search: AdaptTask, joints=None) -> SelfAdaptation:
    return self_adapt(task_search, joints=joints, lsm=SEARCH_LSM, progress=False)


def _search_and_full(name: str):
    """The search task (every SEARCH_STRIDE-th point) and the full task (same q0)."""
    full, sc = scenario_task(name)
    full.ready()
    search = AdaptTask(
        full.robot, subsample(sc.path, SEARCH_STRIDE, sc.turns), full.q0, full.w0, full.k0,
        full.overrides,
    )  # fmt: skip
    return search, full, sc


def _example1(img: Path) -> tuple[str, dict]:
    search, full, sc = _search_and_full("m710_rectangle_perp")
    sa = _adapt(search)
    meta = sc.path.meta
    runs = [
        _Run("initial (eq 5.5)", full, full.w0, full.k0),
        _Run("self-adapted", full, sa.w, sa.k),
        _Run("thesis eqs 5.6-5.7", full, meta["thesis_adapted_weights"]["w"],
             meta["thesis_adapted_weights"]["k"]),
    ]  # fmt: skip
    _plot(runs[:2], "joints", img / "ch5_example1_joints.png",
          "Example 1 (Figs 5.4-5.5): initial vs self-adapted weights")  # fmt: skip
    th = meta["thesis_joint4_range_rad"]
    rows = [
        ["w", "[0.01 ×6]", _vec(full.w0), "eq 5.6: " + _vec(meta["thesis_adapted_weights"]["w"]),
         _vec(sa.w)],
        ["k", "[0.01 ×6]", _vec(full.k0), "eq 5.7: " + _vec(meta["thesis_adapted_weights"]["k"]),
         _vec(sa.k)],
        ["joint 4 range [rad]", f"{th['initial'][0]} to {th['initial'][1]}", runs[0].span(4),
         f"{th['adapted'][0]} to {th['adapted'][1]}", runs[1].span(4)],
        ["joint limits", "joint 4 out (±0.78)", runs[0].status(), "within", runs[1].status()],
        ["min ω_mom", "not printed", _g(runs[0].m("min_omega_mom"), ".4f"), "not printed",
         _g(runs[1].m("min_omega_mom"), ".4f")],
        ["max ω_ps (JTPEA)", "not printed", _g(runs[0].m("max_omega_ps"), ".3f"), "not printed",
         _g(runs[1].m("max_omega_ps"), ".3f")],
    ]  # fmt: skip
    table = _table(["", "thesis initial", "project initial", "thesis adapted",
                    "project adapted"], rows)  # fmt: skip
    notes = []
    if runs[0].result is not None and runs[0].result.within_limits():
        notes.append(
            "The thesis's initial run takes joint 4 from -1.047 to 1.05 rad, beyond its ±0.78 "
            "rad limits; on the reconstructed rectangle, tool and cell (not printed: "
            "`m710_rectangle_perp`) the initial weights already keep joint 4 inside, so JTPEA "
            "judges the runs by ω_ps (Fig. 5.1: far from the limits the singularity parameter "
            "decides), not by the joint-4 range the thesis reports."
        )
    notes.append(
        f"IWS picks joints {list(sa.joints)} (case {sa.iws.case}), as the thesis (4th and "
        f"5th). JTPEA max ω_ps {_g(sa.score0.ps, '.3f')} → {_g(sa.score.ps, '.3f')} on the "
        f"search path ({len(sa.trials)} TWA runs); the adapted values differ from eqs 5.6-5.7 "
        "because the task differs (a different path gives a different optimum)."
    )
    r3 = runs[2]
    notes.append(
        f"The thesis's own weights (eqs 5.6-5.7) on this task: {r3.status()}, joint 4 "
        f"{r3.span(4)} rad, max ω_ps {_g(r3.m('max_omega_ps'), '.3f')}."
    )
    return (
        "## Example 1: e_t ⊥ e6 (M-710iC/50, rectangle, eqs 5.5-5.7)\n\n"
        + _section(table, "example1") + "\n\n" + "\n\n".join(notes) + "\n\n"
        + _img("ch5_example1_joints.png", "Example 1 joints") + "\n",
        {"sa": sa, "runs": runs},
    )  # fmt: skip


def _ratio_verdict(ratio: float | None, target: float, larger_is_better: bool) -> str:
    """``holds`` if ``ratio`` reaches the thesis's ``target``, ``holds partly`` if it goes the
    thesis's way without reaching it, ``does not hold`` otherwise (or ``None``)."""
    if ratio is None or not math.isfinite(ratio):
        return "does not hold"
    if larger_is_better:
        return "holds" if ratio >= target else ("holds partly" if ratio > 1.0 else "does not hold")
    return "holds" if ratio <= target else ("holds partly" if ratio < 1.0 else "does not hold")


def claims_test_iv(runs: list[_Run]) -> tuple[str, dict[str, str]]:
    """Test IV's claims (§5.4.2) for the thesis's weights and for the project's self-adaptation,
    each against the initial run (eq 4.13 weights = Test II). ``runs``: initial, Test III,
    Test IV thesis weights, self-adapted.

    Returns:
        ``(markdown table, {claim: verdict})``.
    """
    init, t3 = runs[0], runs[1]

    def span6(r: _Run) -> float | None:
        return None if r.result is None or not r.ok else float(np.ptp(r.result.q[:, 5]))

    def ratio(a, b):
        return None if a is None or b is None or b == 0 else a / b

    rows, out = [], {}
    for r, who in ((runs[2], "eqs 5.8-5.9"), (runs[3], "self-adapted")):
        mom = ratio(r.m("min_omega_mom") if r.ok else None, init.m("min_omega_mom"))
        rng = ratio(span6(r), span6(init))
        vs3 = ratio(span6(r), span6(t3))
        items = [
            (f"min ω_mom +247 % (×3.47) over the initial run, {who}", mom, 3.4789, True),
            (f"joint 6 span 21 % of the initial run's, {who}", rng, 0.215, False),
            (f"joint 6 span smaller than Test III's, {who}", vs3, 1.0, False),
        ]
        for text, x, target, up in items:
            v = _ratio_verdict(x, target, up)
            shown = "n/a" if x is None else f"×{x:.3f}"
            if not r.ok:
                v = "does not hold"
            elif "Test III" in text and not t3.ok:
                # Test III's weights do not finish the path: a run that does is better
                v, shown = "holds", f"Test III stops at point {t3.stopped_at}"
            out[text] = v
            rows.append([text, shown, f"**{v}**"])
    return _table(["claim (L2157-2163)", "project ratio", "verdict"], rows), out


def _example2(img: Path) -> tuple[str, dict]:
    search, full, sc = _search_and_full("m710_saddle_weld")
    sa = _adapt(search)
    meta = sc.path.meta
    t3, t4 = meta["test_III_weights"], meta["test_IV_weights"]
    runs = [
        _Run("initial (eq 4.13)", full, full.w0, full.k0),
        _Run("Test III weights (eqs 4.15-4.16)", full, t3["w"], t3["k"]),
        _Run("Test IV thesis weights (eqs 5.8-5.9)", full, t4["w"], t4["k"]),
        _Run("self-adapted (project)", full, sa.w, sa.k),
    ]
    _plot(runs, "joints", img / "ch5_example2_joints.png",
          "Example 2 / Test IV (Fig. 5.6): saddle weld joints")  # fmt: skip
    _plot(runs, "indices", img / "ch5_example2_indices.png",
          "Example 2 / Test IV (Fig. 5.7): singularity indices")  # fmt: skip
    rows = [
        ["w6, k6", "0.01, 0.01", "0.03, 0.05", "0.0483, 0.0256",
         f"{_g(sa.w[5], '.4g')}, {_g(sa.k[5], '.4g')}"],
        ["joint 6 range [rad] (thesis: initial = Test II)", "-4.6 to 4.17 (Table 4.1, II)",
         "-1.52 to 4.17 (Table 4.1)", "-0.9707 to 0.1864", ""],
        ["joint 6 range [rad] (project)", runs[0].span(6), runs[1].span(6), runs[2].span(6),
         runs[3].span(6)],
        ["min ω_mom thesis", "0.02954 (Fig. 5.7a)", "0.076", "0.07323", ""],
        ["min ω_mom project", *(_g(r.m("min_omega_mom"), ".4f") for r in runs)],
        ["max ω_ps project", *(_g(r.m("max_omega_ps"), ".3f") for r in runs)],
        ["joint limits project", *(r.status() for r in runs)],
    ]  # fmt: skip
    table = _table(["", "initial", "Test III", "Test IV (thesis weights)",
                    "self-adapted (project)"], rows)  # fmt: skip
    claims, _ = claims_test_iv(runs)
    notes = [
        "The saddle is the calibrated one of chapter 4 (TCP off joint 6's axis, yaw, phase, "
        "direction and start fitted on Test I only, [reproduce_calibrate.md]"
        "(reproduce_calibrate.md)); every column here is a prediction.",
        f"IWS: case {sa.iws.case}, joints {list(sa.joints)} (the thesis: the 6th). JTPEA "
        f"max ω_ps {_g(sa.score0.ps, '.3f')} → {_g(sa.score.ps, '.3f')} on the search path "
        f"(every {SEARCH_STRIDE}th point, {len(sa.trials)} TWA runs; "
        + ("better weights found" if sa.improved else "no better weights found")
        + ").",
        "The thesis's +247 % compares Test IV with the Fig. 5.7a baseline 0.02954, the run "
        "with eq 4.13's weights, whose Table 4.1 entry (Test II) reads 0.03: the same number "
        "to two digits. Its 21 % is the joint-6 span of Test IV (1.157 rad) over the "
        "baseline's, which implies a baseline span of about 5.5 rad, not Table 4.1's 8.77 rad "
        "for Test II (see the readings on reproduce_calibrate.md).",
    ]
    return (
        "## Example 2: e_t ∥ e6 (M-710iC/50 saddle weld, Test IV, eqs 5.8-5.9)\n\n"
        + _section(table, "example2") + "\n\n" + _section(claims, "example2_claims")
        + "\n\n" + "\n\n".join(notes) + "\n\n"
        + _img("ch5_example2_joints.png", "Example 2 joints") + "\n\n"
        + _img("ch5_example2_indices.png", "Example 2 indices") + "\n",
        {"sa": sa, "runs": runs},
    )  # fmt: skip


def verdict(parts: list[bool]) -> str:
    """``holds`` when every part of a claim holds, ``holds partly`` when some do, else
    ``does not hold``."""
    if parts and all(parts):
        return "holds"
    return "holds partly" if any(parts) else "does not hold"


def _range_sum(run: _Run, joints=(4, 5, 6)) -> float | None:
    """Sum of the motion ranges of ``joints`` (1-based) [rad]."""
    if run.result is None or len(run.result) == 0:
        return None
    q = run.result.q[:, [j - 1 for j in joints]]
    return float(np.sum(q.max(axis=0) - q.min(axis=0)))


def table_5_1_claims(
    initial: _Run, test1: _Run, test2: _Run, test3_sa=None, project: list[_Run] | None = None
) -> list[list[str]]:
    """Table 5.1's claims, each with its verdict from the predicted runs (printed weights).

    Args:
        initial, test1, test2: runs with eq 5.5's and the printed weights (eqs 5.10-5.13).
        test3_sa: ``(run, SelfAdaptation)`` of the project's search on joints (6, 4).
        project: the project's self-adapted runs on (4, 5), (5, 6), (6, 4), for the last row.

    Rows: ``[claim, thesis, project numbers, verdict]``.
    """

    def inside(r: _Run) -> bool:
        return r.ok and r.result.within_limits()

    m0, m1, m2 = (r.m("min_omega_mom") or 0.0 for r in (initial, test1, test2))
    r1, r2 = _range_sum(test1), _range_sum(test2)
    rows = [
        ["Test 1 (eqs 5.10-5.11) beats the initial weights",
         "no joint out; min(MOM) 0.197 → 0.3098",
         f"{_out_of_limits(test1.result)} out; min ω_mom {_g(m0, '.4f')} → {_g(m1, '.4f')}",
         verdict([inside(test1), m1 > m0])],
        ["Test 2 (eqs 5.12-5.13) beats the initial weights",
         "no joint out; min(MOM) 0.197 → 0.4075",
         f"{_out_of_limits(test2.result)} out; min ω_mom {_g(m0, '.4f')} → {_g(m2, '.4f')}",
         verdict([inside(test2), m2 > m0])],
        ["Test 2 beats Test 1: higher manipulability, smaller joint motion range",
         "0.4075 > 0.3098; smaller range (Fig. 5.11)",
         f"min ω_mom {_g(m2, '.4f')} vs {_g(m1, '.4f')}; J4-J6 ranges summed "
         f"{_g(r2, '.2f')} vs {_g(r1, '.2f')} rad",
         verdict([m2 > m1, r1 is not None and r2 is not None and r2 < r1])],
    ]  # fmt: skip
    if test3_sa is not None:
        run3, _ = test3_sa
        rows.append(
            [
                "Test 3 (tuning the 6th and 4th weights) reaches no solution",
                "no solution",
                f"project's search on (6, 4): {run3.status()}",
                verdict([not inside(run3)]),
            ]  # fmt: skip
        )
    if project is not None:
        p1, p2, p3 = project
        q1, q2 = (r.m("min_omega_mom") or 0.0 for r in (p1, p2))
        rows.append(
            [
                "Algorithm 4.1 run by the project: (4, 5) and (5, 6) succeed, (5, 6) best, "
                "(6, 4) fails",
                "Test 1, Test 2 succeed; Test 2 best; Test 3 no solution",
                f"(4, 5): {p1.status()}, {_g(q1, '.4f')}; (5, 6): {p2.status()}, "
                f"{_g(q2, '.4f')}; (6, 4): {p3.status()}",
                verdict([inside(p1) and q1 > m0, inside(p2) and q2 > m0, q2 > q1, not inside(p3)]),
            ]  # fmt: skip
        )
    return rows


def _example3(img: Path) -> tuple[str, dict]:
    from .fit_ch3_5_6 import CH5_THESIS, ch5_numbers, ch5_residuals

    search, full, sc = _search_and_full("m16_tilted_tool")
    meta = sc.path.meta
    tests = {"Test 1": (4, 5), "Test 2": (5, 6), "Test 3": (6, 4)}
    adapted = {name: _adapt(search, joints=pair) for name, pair in tests.items()}
    tw = meta["thesis_weights"]
    initial = _Run("initial (eq 5.5)", full, full.w0, full.k0)
    thesis_runs = [_Run(f"Test {i + 1}: thesis weights (eqs {eq})", full, tw[n]["w"], tw[n]["k"])
                   for i, (n, eq) in enumerate((("test1", "5.10-5.11"),
                                                ("test2", "5.12-5.13")))]  # fmt: skip
    project = [_Run(f"{n} {tests[n]}: project self-adapted", full, a.w, a.k)
               for n, a in adapted.items()]  # fmt: skip
    runs = [initial, *thesis_runs, *project]
    _plot([initial, *thesis_runs], "joints", img / "ch5_example3_joints.png",
          "Example 3 (Figs 5.10a, 5.11): joints, thesis weights")  # fmt: skip
    _plot([initial, *thesis_runs], "indices", img / "ch5_example3_indices.png",
          "Example 3 (Figs 5.10b, 5.12): manipulability and indices")  # fmt: skip
    t51 = meta["thesis_table_5_1"]
    th_mom = [t51["min_mom"]["initial"], t51["min_mom"]["test1"], t51["min_mom"]["test2"],
              t51["min_mom"]["test1"], t51["min_mom"]["test2"], None]  # fmt: skip
    th_out = [t51["out_of_limit"]["initial"], t51["out_of_limit"]["test1"],
              t51["out_of_limit"]["test2"], t51["out_of_limit"]["test1"],
              t51["out_of_limit"]["test2"], "no solution"]  # fmt: skip
    rows = []
    for i, r in enumerate(runs):
        a = list(adapted.values())[i - 3] if i >= 3 else None
        rows.append([
            r.label, _g(th_mom[i], ".4g") if th_mom[i] else "n/a", _g(r.m("min_omega_mom"), ".4f"),
            th_out[i], _out_of_limits(r.result) if r.ok else r.status(),
            _g(r.m("max_omega_ps"), ".3f"),
            "" if a is None else f"w {_vec(a.w[3:])}, k {_vec(a.k[3:])}",
        ])  # fmt: skip
    table = _table(["run", "thesis min(MOM)", "project min ω_mom", "thesis out-of-limit",
                    "project out-of-limit", "project max ω_ps", "project w4-6, k4-6"],
                   rows)  # fmt: skip
    fit_num = ch5_numbers(initial.result, not initial.ok)
    res = ch5_residuals(fit_num)
    fit_rows = [
        ["joints out of their limits (initial)", "4th and 5th (L2206)",
         _out_of_limits(initial.result), _g(res["out_of_limit_joints"], ".0f")],
        ["min ω_mom (initial)", _g(CH5_THESIS["min_mom"], ".3f"), _g(fit_num["min_mom"], ".4f"),
         _g(res["min_mom"], "+.3f")],
    ]  # fmt: skip
    fit_table = _table(["printed number", "thesis", "project (fit)", "residual"], fit_rows)
    claims = table_5_1_claims(initial, *thesis_runs, (project[2], adapted["Test 3"]), project)
    claims_table = _table(["claim", "thesis", "project (predicted)", "verdict"], claims)
    notes = [
        "**Protocol.** The part and path of Figs 5.8-5.9 are not printed. The cell "
        "(`m16_tilted_tool`: a convex sphere, its pole tilted toward the robot, a closed "
        "milling pass around the pole along which the tool axis swings, as in the thesis's "
        "milling) was **fitted** on the initial run only — the printed 'joints 4 and 5 out "
        "of limit' and min(MOM) 0.197 — by `python -m twa_pin.reproduce.fit_ch3_5_6 ch5` "
        "(a grid of 270 cells: pole tilt 0-80°, three swings of the tool axis, six sphere "
        "centres, three radii; about a minute on one core). Misfit: 1 per joint whose "
        "in/out status differs from the thesis's plus log(min ω_mom / 0.197)². Then the "
        "printed weights of Tests 1 and 2 (eqs 5.10-5.13) are run on that cell "
        "**without further tuning**: a prediction.",
        "Fit residuals (initial run):\n\n" + _section(fit_table, "table_5_1_fit"),
        "Claims, judged on the predicted runs:\n\n" + _section(claims_table, "table_5_1_claims"),
        "The project's own self-adaptation (Algorithm 4.1 on the three pairs, last three "
        "rows of the first table, last row of the claims) runs on the same fitted cell; its "
        "weights differ from the thesis's because the path does.",
        "min ω_mom is in SI units with the TCP Jacobian (SPEC §2); the thesis does not state "
        "its units, so its values are compared as printed (the fit reads them as SI).",
    ]
    return (
        "## Example 3: neither ∥ nor ⊥ (M-16iB, Table 5.1, eqs 5.10-5.13)\n\n"
        + _section(table, "table_5_1") + "\n\n" + "\n\n".join(notes) + "\n\n"
        + _img("ch5_example3_joints.png", "Example 3 joints") + "\n\n"
        + _img("ch5_example3_indices.png", "Example 3 indices") + "\n",
        {"adapted": adapted, "runs": runs, "claims": claims},
    )  # fmt: skip


@literal_line_9
def reproduce_ch5(out_dir: str | Path = "docs") -> Path:
    """Write ``reproduce_ch5.md`` and ``img/ch5_*.png`` into ``out_dir``; returns the page."""
    out = Path(out_dir)
    img = out / "img"
    img.mkdir(parents=True, exist_ok=True)
    parts = [
        "# Chapter 5 reproduced: self-adaptation of the weights\n",
        "Generated by `twa-pin reproduce ch5` (`twa_pin/reproduce/ch5_6.py`); regenerate and "
        "check with `twa-pin reproduce ch5 && git diff --exit-code docs/`. Algorithm 4.1 "
        "(IWS → LSM → JTPEA, `twa_pin/adapt/`) runs on every "
        f"{SEARCH_STRIDE}th point of the two-turn path (at most {SEARCH_LSM.max_evals} TWA "
        "runs per tuned joint); the adapted weights are then evaluated on the full path. "
        "Scenarios are the reconstructions of `twa_pin/scenarios.py` (SPEC §3), read at run "
        'time and not tuned to match any number. "Reproduced" means the same ordering '
        "between methods and tests (SPEC §4).\n",
        "## IWS (§5.3.2)\n\n" + _section(iws_table(), "iws") + "\n",
    ]
    for fn in (_example1, _example2, _example3):
        text, _ = fn(img)
        parts.append(text)
    page = out / "reproduce_ch5.md"
    atomic_write_text(page, "\n".join(parts))
    return page


# --------------------------------------------------------------------------- chapter 6


def parameters_table(params: DynamicParams | None = None) -> str:
    """The coefficients of eqs 6.9–6.12 beside the thesis's."""
    p = params or DynamicParams()
    rows = [
        ["q (eq 6.9)", "0.01 rad (L2350)", _g(p.q)],
        ["m (eq 6.10)", "0.25 (L2350)", _g(p.m)],
        ["l (eq 6.11)", "1 (L2361)", _g(p.l)],
        ["s (eq 6.12)", "1 (L2361)", _g(p.s)],
        ["β_th", "not printed", f"{_g(math.degrees(p.beta_th), '.0f')} deg (SPEC §2: > 60°)"],
        ["default a_i, b_i", "0.01 (L2341, L2350)", _g(p.default)],
        ["δ floor in eqs 6.9/6.11", "none", _g(p.delta_floor)],
        ["k floor", "none (k < 0 possible)", f"{_g(p.k_floor)} (Test C also without)"],
    ]
    return _table(["coefficient", "thesis", "project"], rows)


def _speed(run: _Run, j: int) -> str:
    v = run.m("max_joint_speed_per_joint")
    return "n/a" if v is None else _g(math.degrees(v[j - 1]), ".0f")


def _maxdeg(run: _Run, j: int) -> str:
    if run.result is None or len(run.result) == 0:
        return "n/a"
    q = run.result.q[:, j - 1]
    return _g(math.degrees(float(np.max(np.abs(q)))), ".0f")


#: Test C's window in the thesis: c_sing = −0.5 "during the period from instants 54 to 114"
#: around the critical instant 84 (L2435), i.e. ±30 s.
TEST_C_HALF_WINDOW = 30.0


def _run_c(task: AdaptTask, params: DynamicParams, c_sing: np.ndarray, label: str) -> _Run:
    adapter = WeightsAdapter(task.robot, len(task.path), params, 0.0, c_sing)
    return _Run(label, task, task.w0, task.k0, weights_fn=adapter)


def _max_abs_deg(run: _Run, j: int) -> float | None:
    if run.result is None or len(run.result) == 0:
        return None
    return math.degrees(float(np.max(np.abs(run.result.q[:, j - 1]))))


def _speed_deg(run: _Run, j: int) -> float | None:
    v = run.m("max_joint_speed_per_joint")
    return None if v is None else math.degrees(v[j - 1])


def table_6_1_claims(run_a: _Run, run_b: _Run, runs_c: list[_Run]) -> list[list[str]]:
    """§6.3's claims with their verdicts from the predicted runs.

    Rows: ``[claim, thesis, project numbers, verdict]``; one Test C row per reading of
    ``k`` (clamped at 0, negative as eq. 6.8 prints it).
    """

    def inside(r: _Run) -> bool:
        return r.ok and r.result.within_limits()

    a5, a6, b5, b6 = (_max_abs_deg(r, j) or math.nan for r, j in
                      ((run_a, 5), (run_a, 6), (run_b, 5), (run_b, 6)))  # fmt: skip
    rows = [
        ["Test B: every joint within its limits, J5/J6 reduced", "97°/130° (from 134°/417°)",
         f"{run_b.status()}; {_g(b5, '.0f')}°/{_g(b6, '.0f')}° (from {_g(a5, '.0f')}°/"
         f"{_g(a6, '.0f')}°)", verdict([inside(run_b), b5 < a5, b6 < a6])],
    ]  # fmt: skip
    v4b, v6b = _speed_deg(run_b, 4), _speed_deg(run_b, 6)
    mom_b = run_b.m("min_omega_mom")
    for rc in runs_c:
        v4c, v6c = _speed_deg(rc, 4), _speed_deg(rc, 6)
        mom_c = rc.m("min_omega_mom")
        lower = [
            rc.ok and v4c is not None and v4b is not None and v4c < v4b,
            rc.ok and v6c is not None and v6b is not None and v6c < v6b,
            inside(rc),
        ]
        rows.append([
            f"{rc.label}: J4/J6 speeds fall, joints within limits", "102 → 27, 74 → 13 deg/s",
            f"{rc.status()}; J4 {_g(v4b, '.0f')} → {_g(v4c, '.0f')}, J6 {_g(v6b, '.0f')} → "
            f"{_g(v6c, '.0f')} deg/s", verdict(lower),
        ])  # fmt: skip
        slightly = (
            rc.ok and mom_c is not None and mom_b is not None and 0.5 * mom_b <= mom_c < mom_b
        )
        rows.append([
            f"{rc.label}: ω_mom slightly decreased", "slightly lower than Test B",
            f"min ω_mom {_g(mom_b, '.4f')} → {_g(mom_c, '.4f')}",
            verdict([bool(slightly)]),
        ])  # fmt: skip
    return rows


def table_6_1_runs():
    """Tests A, B and C (both readings of k) on the stored ``m710_tool60`` cell.

    Test C: ``c_sing = −0.5`` on ±:data:`TEST_C_HALF_WINDOW` s (the thesis's 54–114 s)
    around Test B's critical instant, its point of the fastest joint (Algorithm 6.1's speed
    rule); ``c_joint = 0``.

    Returns:
        ``(task, scenario, params, (A, B, C clamped, C negative), t_critical [s])``.
    """
    task, sc = scenario_task("m710_tool60")
    task.ready()
    n_pts = len(task.path)
    params = DynamicParams()
    run_a = _Run("Test A (initial weights)", task, task.w0, task.k0)
    ad_b = WeightsAdapter(task.robot, n_pts, params)
    run_b = _Run("Test B (c_joint = c_sing = 0)", task, task.w0, task.k0, weights_fn=ad_b)
    crit = 0
    if run_b.result is not None and len(run_b.result) > 1:
        crit = int(np.argmax(np.max(np.abs(run_b.result.qd), axis=1)))
    half = TEST_C_HALF_WINDOW
    t_c = float(task.path.t[crit])
    window = (task.path.t >= t_c - half) & (task.path.t <= t_c + half)
    c_sing = np.where(window, -0.5, 0.0)
    run_c0 = _run_c(task, params, c_sing, "Test C, k clamped at 0")
    neg = DynamicParams(k_floor=-math.inf)
    run_cn = _run_c(task, neg, c_sing, "Test C, k < 0 allowed (eq 6.8 as printed)")
    return task, sc, params, (run_a, run_b, run_c0, run_cn), t_c


@literal_line_9
def reproduce_ch6(out_dir: str | Path = "docs") -> Path:
    """Write ``reproduce_ch6.md`` and ``img/ch6_*.png`` into ``out_dir``; returns the page."""
    from .fit_ch3_5_6 import CH6_THESIS, ch6_numbers, ch6_residuals

    out = Path(out_dir)
    img = out / "img"
    img.mkdir(parents=True, exist_ok=True)
    task, sc, params, (run_a, run_b, run_c0, run_cn), t_c = table_6_1_runs()
    n_pts = len(task.path)
    half = TEST_C_HALF_WINDOW
    da = dynamic_adapt(task, params=params, requirements=Requirements(), max_rounds=6)
    run_d = _Run.__new__(_Run)
    run_d.label, run_d.result, run_d.stopped_at = "Algorithm 6.1 (automatic)", da.result, None
    runs = [run_a, run_b, run_c0, run_cn, run_d]
    for name, kind, items, title in (
        ("ch6_testA_joints.png", "joints", [run_a], "Test A (Fig. 6.5)"),
        ("ch6_testB_joints.png", "joints", [run_b], "Test B (Fig. 6.6)"),
        ("ch6_testB_velocities.png", "velocities", [run_b], "Test B (Fig. 6.7)"),
        ("ch6_testC_joints.png", "joints", [run_c0, run_cn], "Test C (Fig. 6.8)"),
        ("ch6_testC_velocities.png", "velocities", [run_c0, run_cn], "Test C (Fig. 6.9)"),
        ("ch6_testC_sub_displacements.png", "sub", [run_cn], "Test C, k < 0 (Fig. 6.10)"),
        ("ch6_all_indices.png", "indices", runs, "Tests A-C: singularity indices"),
    ):
        _plot(items, kind, img / name, title)
    thesis = {
        "A": ["134", "417", "n/a", "n/a", "not printed", "out (J5 > 120, J6 > 360)"],
        "B": ["97", "130", "102", "74", "not printed", "within"],
        "C0": ["n/a", "n/a", "27", "13", "slightly lower than B", "within"],
        "Cn": ["n/a", "n/a", "27", "13", "slightly lower than B", "within"],
        "D": ["", "", "", "", "", ""],
    }
    rows = []
    for key, r in zip(("A", "B", "C0", "Cn", "D"), runs, strict=True):
        th = thesis[key]
        rows.append([
            r.label, th[0], _maxdeg(r, 5), th[1], _maxdeg(r, 6), th[2], _speed(r, 4), th[3],
            _speed(r, 6), th[4], _g(r.m("min_omega_mom"), ".4f"), th[5], r.status(),
        ])  # fmt: skip
    head = ["test", "thesis max abs J5 [deg]", "project", "thesis max abs J6 [deg]", "project",
            "thesis max J4 speed [deg/s]", "project", "thesis max J6 speed [deg/s]", "project",
            "thesis ω_mom", "project min ω_mom", "thesis limits", "project limits"]  # fmt: skip
    table = _table(head, rows)
    numbers = ch6_numbers(run_a.result if run_a.ok else None, run_b.result if run_b.ok else None)
    resid = ch6_residuals(numbers)
    labels = {
        "A_J5_deg": ("Test A max abs J5 [deg]", "134 (L2423)"),
        "A_J6_deg": ("Test A max abs J6 [deg]", "417 (L2423)"),
        "B_v4_deg_s": ("Test B max J4 speed [deg/s]", "102 (L2431)"),
        "B_v6_deg_s": ("Test B max J6 speed [deg/s]", "74 (L2431)"),
        "B_t_s": ("Test B instant of the high speeds [s]", "84 (L2431)"),
    }
    fit_rows = [
        [labels[k][0], labels[k][1], _g(numbers.get(k), ".1f"), _g(resid[k], "+.3f")]
        for k in CH6_THESIS
    ]
    fit_rows.append(["Test A out of limits", "yes (J5 > 120, J6 > 360)",
                     "yes" if not numbers.get("A_in", True) else "no",
                     _g(resid.get("A_out_of_limits"), ".0f")])  # fmt: skip
    fit_table = _table(["printed number", "thesis", "project (fit)", "residual"], fit_rows)
    misfit = sum(r * r for r in resid.values())
    claims = table_6_1_claims(run_a, run_b, [run_c0, run_cn])
    claims_table = _table(["claim", "thesis", "project (predicted)", "verdict"], claims)
    meta = sc.path.meta
    q0_text = _vec(task.q0, ".3f")
    notes = [
        "**Protocol.** The thesis prints neither the 60° torch, nor where the saddle sits, "
        "nor where and in which direction the weld starts, nor the start posture. These were "
        "**fitted** on Test A and Test B only by `python -m twa_pin.reproduce.fit_ch3_5_6 "
        "ch6` (`fit_ch6`): a grid of 144 cells (part yaw every 30° about the z axis of eq "
        "3.30's frame, whose translation is printed and kept; three torch geometries; both "
        "travel directions; start at φ = 0 or half a turn) on every 3rd point, then for the "
        "3 best the start phase every 30° and the yaw ±15° on the full path (108 cells), then "
        "every start posture the 14-seed IK finds inside the limits; about five minutes on "
        "one core. Fixed: the 60° angle, the saddle of §3.5 (radii 400/250 mm, 1829 mm, 133 "
        "s per turn, axis toward P), two turns, w = k = 0.01 (eq 5.5), the coefficients "
        "below. Misfit: Σ log(project/thesis)² over the speeds, (Δangle / 1 rad)² over the "
        "joint angles, (Δt / 10 s)² over the instant, +1 if Test A stays inside its limits. "
        "Test B's 97°/130° and all of Test C are **predicted** with the fit held fixed.",
        f"Fitted cell (`TOOL60_FIT` in `twa_pin/scenarios.py`): yaw "
        f"{_g(math.degrees(meta['yaw_rad']), '.0f')}°, start phase "
        f"{_g(math.degrees(meta['start_phase_rad']), '.0f')}° of the turn, "
        f"{'reversed' if meta['reverse'] else 'forward'} travel, torch body "
        f"{_g(meta['tool_body_m'])} m and tip {_g(meta['tool_tip_m'])} m, start posture "
        f"{q0_text} rad. Misfit {_g(misfit, '.3f')}; residual of every printed number:\n\n"
        + _section(fit_table, "table_6_1_fit"),
        "Claims, judged on the predicted runs:\n\n" + _section(claims_table, "table_6_1_claims"),
        "**Test C, two readings of k.** With m = 0.25 and s = 1, c_sing = -0.5 makes eq 6.8 "
        "negative, k_i = -0.25 (1 - r_i²)/exp(2ω_mom); the thesis does not say whether it "
        "clamps it. 'k clamped at 0' switches the singularity term of joints 4-6 off on the "
        "window (`DynamicParams.k_floor = 0`, the project's default); 'k < 0 allowed' keeps "
        "eq 6.8 as printed (`k_floor = -inf`): the term then pushes the posture away from the "
        f"latched θ_Ts. Window: c_sing = -0.5 on t = {_g(t_c, '.1f')} ± {_g(half, '.0f')} s "
        "(the thesis: 54-114 s around its critical instant 84 s), the critical instant being "
        "Test B's point of the fastest joint, as Algorithm 6.1's speed rule picks it.",
        "**Critical instant, page and `rounds.json`.** Before this fit the page said 116.6 s "
        "where `twa-pin adapt --scenario m710_tool60 --mode dynamic` wrote 382.57 s to "
        "`rounds.json`: 382.57 s = 116.57 s + 266 s, the same posture one two-turn period "
        "later, because the command repeated the scenario's already two-turn path once more "
        "(four turns, 532 s). The page was right. The command now runs the scenario's "
        f"{sc.turns} turns ({_g(task.path.duration, '.0f')} s) and its rounds report the "
        "instants of the Algorithm 6.1 line below.",
        f"Algorithm 6.1 (automatic, requirements: within limits, ω_ps ≤ "
        f"{_g(da.requirements.max_ps)}, speed ≤ "
        f"{_g(math.degrees(da.requirements.max_speed), '.0f')} deg/s): {da.message}; "
        f"chosen run {da.chosen} of {len(da.rounds)} ("
        + ", ".join(
            f"run {r.number}: {r.problem or 'ok'}"
            + (f" at t = {_g(r.critical_time, '.1f')} s, Δ{_changes(r.change)}" if r.change else "")
            for r in da.rounds
        )
        + ").",
    ]
    page = out / "reproduce_ch6.md"
    text = "\n".join(
        [
            "# Chapter 6 reproduced: dynamic adaptation of the weights\n",
            "Generated by `twa-pin reproduce ch6` (`twa_pin/reproduce/ch5_6.py`); regenerate "
            "and check with `twa-pin reproduce ch6 && git diff --exit-code docs/`. Task: the "
            "M-710iC/50 with the 60° torch on the saddle weld, two turns, full path "
            f"({n_pts} points; `m710_tool60` with its fitted cell, read at run time). Weights "
            "at every point by eqs 6.1-6.12 (`twa_pin/adapt/dynamic.py`), passed to TWA "
            "through `follow_path(weights_fn=...)`. Table 6.1's numbers are not printed in "
            "the thesis text; its sentences give the values quoted below.\n",
            "## Coefficients (eqs 6.9-6.12)\n\n" + _section(parameters_table(params), "params")
            + "\n",
            "## Table 6.1: Tests A, B, C\n\n" + _section(table, "table_6_1") + "\n",
            "\n\n".join(notes) + "\n",
            "\n\n".join(
                _img(n, n[:-4])
                for n in (
                    "ch6_testA_joints.png", "ch6_testB_joints.png", "ch6_testB_velocities.png",
                    "ch6_testC_joints.png", "ch6_testC_velocities.png",
                    "ch6_testC_sub_displacements.png", "ch6_all_indices.png",
                )
            ) + "\n",
        ]
    )  # fmt: skip
    atomic_write_text(page, text)
    return page


def _changes(change: dict) -> str:
    return ", ".join(f"{k} {v:+.2f}" for k, v in change.items() if v)
