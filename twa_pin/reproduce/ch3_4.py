"""Reproduction of the thesis's chapters 3 and 4: tables and joint plots, thesis beside project.

:func:`reproduce_ch3` writes ``docs/reproduce_ch3.md`` (Tables 3.2 and 3.4, Figs 3.2–3.4,
3.6, 3.9, 3.10) and :func:`reproduce_ch4` writes ``docs/reproduce_ch4.md`` (Table 4.1 and the
comparison of the thesis's singularity term, eq. 4.9, with the self-motion gradients), with
their PNGs under ``docs/img/ch3_*.png`` / ``docs/img/ch4_*.png``.

Regeneration is byte-stable: every number in the markdown is computed by a deterministic solver
run and printed with a fixed format; no time stamps; figures through
:func:`twa_pin.viz.plots.save_figure`. Wall times vary by machine, so Table 3.4's timing ratios are
**not** written into the markdown: :func:`table_3_4_timing` measures them and
``twa-pin reproduce ch3 --timing`` prints them (SPEC §4: numbers beside the thesis's, with a
sentence for every difference).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import UnreachablePoint
from ..files import atomic_write_text
from ..model.robot import Robot
from ..scenarios import Scenario, get_scenario
from ..twa.follow import follow_path
from ..twa.result import Result
from ..twa.settings import literal_line_9
from ..viz.plots import plot_indices, plot_joints, save_figure

__all__ = [
    "Run",
    "run_scenario",
    "reproduce_ch3",
    "reproduce_ch4",
    "table_3_2",
    "table_3_4_iterations",
    "table_3_4_timing",
    "table_4_1",
    "singularity_comparison",
]

#: Tool angles of the singularity-term comparison [deg] (m710_tool60(tool_angle=...)).
TOOL_ANGLES_DEG = (30.0, 37.5, 45.0, 52.5, 60.0)
#: The 60° tool's cell of the singularity-term comparison: the reconstruction as it was
#: before issue 12's fit of §6.3 (``TOOL60_FIT``), kept so that this beyond-the-thesis
#: comparison does not move with the chapter-6 calibration.
TOOL_CELL_CH4 = {
    "yaw": 1.5 * math.pi,
    "phase": 0.0,
    "reverse": False,
    "tool_body": 0.15,
    "tool_tip": 0.1,
    "q0": None,
}
#: Gain of the self-motion gradient variants in the comparison (same for the three).
GRADIENT_GAIN = 0.2


@dataclass
class Run:
    """One solver run: its result (``partial`` if a point was unreachable) and a label.

    Attributes:
        label: what was run.
        result: the result, or what was solved before the unreachable point (may be ``None``).
        stopped_at: index of the unreachable point, ``None`` if the whole path was solved.
    """

    label: str
    result: Result | None
    stopped_at: int | None = None

    @property
    def complete(self) -> bool:
        return self.stopped_at is None


def _robot(sc: Scenario) -> Robot:
    """The scenario's robot with its tool and joint-limit overrides (e.g. the PUMA's
    ``limits="centred"``)."""
    return sc.make_robot()


def run_scenario(sc: Scenario, label: str, path=None, q0="scenario", **overrides) -> Run:
    """Follow ``sc.full_path()`` (or ``path``) with the scenario's robot, tool, q0, w, q_ref.

    ``overrides`` go to :func:`twa_pin.twa.follow.follow_path`; an unreachable point does not
    raise: the partial result is kept and ``stopped_at`` says where it stopped.
    """
    robot = _robot(sc)
    kw = {}
    if sc.w is not None:
        kw["w"] = sc.w
    q_ref = getattr(sc, "q_ref", None)
    if q_ref is not None:
        kw["q_ref"] = q_ref
    kw.update(overrides)
    start = sc.q0 if isinstance(q0, str) else q0
    try:
        res = follow_path(robot, sc.full_path() if path is None else path, start, **kw)
        return Run(label, res)
    except UnreachablePoint as exc:
        return Run(label, exc.partial, exc.index)


# --------------------------------------------------------------------------- formatting


def _g(x: float | None, spec: str = ".3g") -> str:
    if x is None or not math.isfinite(float(x)):
        return "n/a"
    return format(float(x), spec)


def _md_table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _status(run: Run) -> str:
    if run.result is None:
        return "unreachable at the first point"
    inside = "within limits" if run.result.within_limits() else "**outside limits**"
    if run.complete:
        return inside
    return f"stopped at point {run.stopped_at} (unreachable), {inside} until then"


def _save_joints(run: Run, path: Path, title: str) -> str:
    if run.result is None or len(run.result) == 0:
        return ""
    fig = plot_joints(run.result, labels=[run.label], title=title)
    save_figure(fig, path)
    return f"![{title}](img/{path.name})"


def _limits_note(res: Result) -> str:
    d = res.distance_to_limits()
    worst = int(np.argmin(d.min(axis=0)))
    return f"min distance to limits {_g(d.min(), '.3f')} rad (joint {worst + 1})"


# --------------------------------------------------------------------------- chapter 3

THESIS_TABLE_3_2 = {"augmented": (2.4742e-6, 2.2511e-5), "twa": (9.4712e-8, 9.2936e-6)}
THESIS_TABLE_3_4 = {
    "augmented": {"A": 7.2546, "B": 1.3748, "A_acc": 8.0307, "iters": 4809},
    "twa": {"A": 5.6308, "B": 0.3950, "A_acc": 6.0448, "iters": 4787},
}


def table_3_2(iterations: int = 20, sc: Scenario | None = None) -> tuple[str, dict]:
    """Table 3.2: mean errors eqs 3.19–3.23 at a fixed iteration count per segment (PUMA).

    One turn of the PUMA circle, ``fixed_iterations`` per segment, augmented and TWA. If a
    method stops at an unreachable point, the means are over the segments both methods
    solved (segment 0, the approach from the start posture, is excluded: it is solved to
    tolerance).

    Args:
        iterations: iterations per segment (20 in the thesis).
        sc: the PUMA scenario; default ``puma_circle(**PUMA_TABLE_3_2_START)``, the start
            posture and limit reading found by :func:`twa_pin.reproduce.fit_ch3_5_6.
            fit_ch3_puma`.

    Returns:
        ``(markdown, values)`` with ``values[method] = (ē_p, ē_o, segments, median e_p,
        median e_o, segments with e_p > 1e-6 m)`` and ``values["runs"]`` the two runs.
    """
    if sc is None:
        from ..scenarios import PUMA_TABLE_3_2_START

        sc = get_scenario("puma_circle", **PUMA_TABLE_3_2_START)
    runs = {
        # line 9 at every one of the fixed iterations: Table 3.2 measures exactly that
        m: run_scenario(
            sc, m, path=sc.path, method=m, fixed_iterations=iterations, redundant_step="every"
        )
        for m in ("augmented", "twa")
    }
    n = min(len(r.result) if r.result is not None else 0 for r in runs.values())
    values = {}
    rows = []
    for m, run in runs.items():
        res = run.result
        ep = float(np.mean(res.pos_error[1:n])) if n > 1 else float("nan")
        eo = float(np.mean(res.orient_error[1:n])) if n > 1 else float("nan")
        mp = float(np.median(res.pos_error[1:n])) if n > 1 else float("nan")
        mo = float(np.median(res.orient_error[1:n])) if n > 1 else float("nan")
        big = int(np.sum(res.pos_error[1:n] > 1e-6))
        values[m] = (ep, eo, n - 1, mp, mo, big)
        tp, to = THESIS_TABLE_3_2[m]
        rows.append(
            [m, f"{tp:.4e}", _g(ep, ".2e"), f"{to:.4e}", _g(eo, ".2e"), _g(mp, ".2e"),
             _g(mo, ".2e"), str(big)]
        )  # fmt: skip
    head = [
        "method", "thesis ē_p [m]", "project ē_p [m]", "thesis ē_o [rad]", "project ē_o [rad]",
        "project median e_p [m]", "project median e_o [rad]", "segments e_p > 1e-6 m",
    ]  # fmt: skip
    stops = "; ".join(f"{m}: {_status(r)}" for m, r in runs.items())
    start = "θ₀ of eq 3.18" if np.allclose(sc.q0, sc.q_ref) else _vec3(sc.q0)
    md = _md_table(head, rows) + (
        f"\n\nMeans over segments 1..{n - 1} of one turn ({len(sc.path) - 1} segments), "
        f"{iterations} iterations per segment, w = eq 3.10's W, reference posture θ₀ (eq 3.17), "
        f"limits '{sc.path.meta['limits']}', start posture {start}. Runs: {stops}."
    )
    values["runs"] = runs
    return md, values


def _vec3(v) -> str:
    return "[" + ", ".join(format(float(x), ".3f") for x in v) + "] rad"


def table_3_4_iterations() -> tuple[str, dict]:
    """Table 3.4 (b), deterministic part: total iterations to reach p_e < 1e-3 m, o_e < 1e-2
    rad at every point of two turns of the M-16iB path, augmented vs TWA."""
    sc = get_scenario("m16_sphere_milling")
    out = {}
    for m in ("augmented", "twa"):
        run = run_scenario(sc, m, method=m, tol_pos=1e-3, tol_tilt=1e-2)
        res = run.result
        out[m] = (int(np.sum(res.iterations)) if res is not None else 0, len(res or []), run)
    return _md_iterations(out), out


def _md_iterations(out: dict) -> str:
    rows = []
    for m, (iters, points, run) in out.items():
        rows.append([m, str(THESIS_TABLE_3_4[m]["iters"]), str(iters), str(points), _status(run)])
    return _md_table(["method", "thesis iterations", "project iterations", "points", "run"], rows)


def table_3_4_timing(repeats: int = 3) -> dict:
    """Table 3.4 (a) as ratios augmented / TWA, measured now on this machine (not committed).

    * ``whole``: time of one whole iteration (lines 3–11), from :func:`follow_path` with one
      fixed iteration per point over two turns of the M-16iB path, started on the converged
      first posture; best of ``repeats``.
    * ``line9``: time of line 9 alone (:func:`twa_pin.twa.solvers.twa_step` vs
      :func:`~twa_pin.twa.solvers.augmented_step`) on the same Jacobians, errors and ``h``.

    Returns:
        ``{"whole": ratio, "line9": ratio, "thesis_whole": 7.2546/5.6308, "thesis_line9":
        1.3748/0.3950}``.
    """
    from ..model.kinematics import tcp_kinematics
    from ..twa.projectors import get_task, task_projector
    from ..twa.secondary import joint_limit_term
    from ..twa.solvers import augmented_step, twa_step
    from ..twa.task_error import task_error

    sc = get_scenario("m16_sphere_milling")
    robot = _robot(sc)
    ref = run_scenario(sc, "twa", method="twa").result
    whole = {}
    for m in ("augmented", "twa"):
        q_start = run_scenario(sc, m, path=sc.path, method=m).result.q[0]
        best = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            run = run_scenario(sc, m, q0=q_start, method=m, fixed_iterations=1)
            wall = time.perf_counter() - t0
            if run.result is not None and len(run.result) > 10:
                best = min(best, wall / max(1, int(run.result.iterations.sum())))
        whole[m] = best
    task = get_task("spin_free")
    samples = []
    for q, p_d, e_d in zip(ref.q[::5], ref.path.p[::5], ref.path.e[::5], strict=False):
        pose, jac = tcp_kinematics(robot, q)
        t, _, _ = task_error(pose, p_d, e_d, None)
        e = pose.rotation[:, 2].copy()
        h = joint_limit_term(q, robot.mid, np.asarray(sc.w))
        samples.append((jac.copy(), t, e, h, task_projector(task, e)))
    zero = np.zeros(robot.n)
    line9 = {}
    for m in ("augmented", "twa"):
        best = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            for jac, t, e, h, proj in samples:
                if m == "twa":
                    twa_step(jac, t, proj, h, zero)
                else:
                    augmented_step(jac, t, e, h, zero)
            best = min(best, (time.perf_counter() - t0) / len(samples))
        line9[m] = best
    return {
        "whole": whole["augmented"] / whole["twa"],
        "line9": line9["augmented"] / line9["twa"],
        "thesis_whole": THESIS_TABLE_3_4["augmented"]["A"] / THESIS_TABLE_3_4["twa"]["A"],
        "thesis_line9": THESIS_TABLE_3_4["augmented"]["B"] / THESIS_TABLE_3_4["twa"]["B"],
    }


def _ch3_figures(img: Path) -> tuple[list[str], dict]:
    """Figs 3.2–3.4 (PUMA), 3.6 a–c (M-16iB), 3.9–3.10 (M-710): run, plot, describe."""
    lines: list[str] = []
    runs: dict[str, Run] = {}
    specs = [
        ("puma_circle", {}, "Fig. 3.2", "rmrc", "ch3_fig3_2_puma_rmrc.png"),
        ("puma_circle", {}, "Fig. 3.3", "augmented", "ch3_fig3_3_puma_augmented.png"),
        ("puma_circle", {}, "Fig. 3.4", "twa", "ch3_fig3_4_puma_twa.png"),
        ("puma_centred", {"limits": "centred"}, "Fig. 3.2", "rmrc", None),
        ("puma_centred", {"limits": "centred"}, "Fig. 3.3", "augmented", None),
        ("puma_centred", {"limits": "centred"}, "Fig. 3.4", "twa", None),
        ("m16_sphere_milling", {}, "Fig. 3.6(a)", "rmrc", "ch3_fig3_6a_m16_rmrc.png"),
        ("m16_sphere_milling", {}, "Fig. 3.6(b)", "augmented", "ch3_fig3_6b_m16_augmented.png"),
        ("m16_sphere_milling", {}, "Fig. 3.6(c)", "twa", "ch3_fig3_6c_m16_twa.png"),
        ("m710_saddle_weld", {}, "Fig. 3.9", "rmrc", "ch3_fig3_9_m710_rmrc.png"),
        ("m710_saddle_weld", {}, "Fig. 3.10", "twa", "ch3_fig3_10_m710_twa_test1.png"),
    ]
    for key_name, params, fig, method, fname in specs:
        name = "puma_circle" if key_name.startswith("puma") else key_name
        sc = get_scenario(name, **params)
        kw = {"k": 0.0} if method == "twa" else {}
        run = run_scenario(sc, f"{method} ({name})", method=method, **kw)
        runs[f"{key_name}/{method}"] = run
        if fname is None:
            continue
        img_md = _save_joints(run, img / fname, f"{fig}: {name}, {method}, two turns")
        res = run.result
        note = _status(run)
        if res is not None and len(res):
            qd = np.degrees(np.abs(res.qd).max(axis=0))
            note += (
                f"; {_limits_note(res)}; joint ranges [rad] "
                + ", ".join(
                    f"J{j + 1} {_g(res.q[:, j].min(), '.2f')}..{_g(res.q[:, j].max(), '.2f')}"
                    for j in range(res.q.shape[1])
                )
                + f"; max joint speed {_g(qd.max(), '.1f')} deg/s (J{int(np.argmax(qd)) + 1})"
            )
        lines.append(f"**{fig}** — {name}, {method}: {note}.\n\n{img_md}\n")
    return lines, runs


#: Figure claims of chapter 3: (run key, figure, thesis's words, what it says about the
#: limits: "inside", "outside" (some joint) or the set of joints it names as leaving them).
FIG_CLAIMS = (
    ("puma_circle/rmrc", "3.2 PUMA rmrc", "first turn fine, second turn exceeds the limits",
     "outside"),
    ("puma_circle/augmented", "3.3 PUMA augmented", "within limits, fast joints at every turn",
     "inside"),
    ("puma_circle/twa", "3.4 PUMA TWA", "within limits; turns repeat after the first", "inside"),
    ("puma_centred/rmrc", "3.2 PUMA rmrc, limits centred on θ0", "(as 3.2)", "outside"),
    ("puma_centred/augmented", "3.3 PUMA augmented, limits centred on θ0", "(as 3.3)",
     "inside"),
    ("puma_centred/twa", "3.4 PUMA TWA, limits centred on θ0", "(as 3.4)", "inside"),
    ("m16_sphere_milling/rmrc", "3.6a M-16iB rmrc", "cannot perform the path", "outside"),
    ("m16_sphere_milling/augmented", "3.6b M-16iB augmented",
     "joint 4 leaves its limit from 30 s (L1628)", frozenset({4})),
    ("m16_sphere_milling/twa", "3.6c M-16iB TWA", "within limits", "inside"),
    ("m710_saddle_weld/rmrc", "3.9 M-710 rmrc", "joint 6 leaves its limit", frozenset({6})),
    ("m710_saddle_weld/twa", "3.10 M-710 TWA (Test I)", "within limits", "inside"),
)  # fmt: skip


def _out_joints(run: Run) -> set[int]:
    res = run.result
    if res is None or len(res) == 0:
        return set()
    d = res.distance_to_limits().min(axis=0)
    return {j + 1 for j in range(len(d)) if d[j] < 0}


def _short(run: Run) -> str:
    res = run.result
    if res is None:
        return "unreachable"
    out = sorted(_out_joints(run))
    s = "within limits" if not out else "outside limits (" + ", ".join(f"J{j}" for j in out) + ")"
    if not run.complete:
        s += f", stops at point {run.stopped_at}"
    return s


def claim_verdict(run: Run, expected) -> str:
    """``yes`` / ``partly`` / ``**no**``: does the run show what the thesis says about the
    limits? ``expected`` is ``"inside"``, ``"outside"`` or the set of joints it names; with a
    set, ``partly`` when those joints leave their limits and others too (or only some do)."""
    out = _out_joints(run)
    inside = run.complete and run.result is not None and not out
    if expected == "inside":
        return "yes" if inside else "**no**"
    if expected == "outside":
        return "yes" if not inside else "**no**"
    if out == set(expected):
        return "yes"
    return "partly" if out & set(expected) else "**no**"


def _claims(runs: dict[str, Run]) -> str:
    rows = [
        [fig, thesis, _short(runs[key]), claim_verdict(runs[key], exp)]
        for key, fig, thesis, exp in FIG_CLAIMS
        if key in runs
    ]
    return _md_table(["figure", "thesis", "project", "same?"], rows) + "\n"


def _puma_search_text(v32: dict) -> str:
    """The paragraph on the start-posture search for a Table 3.2 run within the limits."""
    from .fit_ch3_5_6 import PUMA_SEARCH_OUTCOME as o

    runs = v32["runs"]
    counts = "; ".join(
        f"limits '{lim}': TWA within the limits from {c['twa_within']} of {c['starts']} "
        f"starts (best margin {c['best_twa_margin']:.2f} rad), augmented from "
        f"{c['augmented_within']}"
        for lim, c in o["readings"].items()
    )
    return (
        "**A Table 3.2 run within the limits?** The thesis's Table 3.2 runs are meant to stay "
        "inside the limits. A documented search (`python -m twa_pin.reproduce.fit_ch3_5_6 "
        f"ch3`, `fit_ch3_puma`) tried {o['starts']} start postures — θ₀ and the distinct "
        "closed-form IK postures of the first point (12 spins of the tool about e, 8 "
        "branches) — under both readings of the limits (the published PUMA 560 ranges, and "
        "the same widths centred on θ₀, 'the mean-joint position', L1471), each as Table "
        f"3.2's one-turn run at 20 iterations per segment: {counts}. **No start keeps TWA "
        "within the limits under either reading**, so Table 3.2 above stays on θ₀ with the "
        "PUMA 560 ranges (SPEC) and its runs are: "
        + "; ".join(f"{m}: {_short(r)}" for m, r in runs.items())
        + "."
    )


def puma_flange_sensitivity() -> tuple[str, dict[tuple[str, str, str], Run]]:
    """RMRC, augmented and TWA on the PUMA circle with e = tool z and e = flange z, both
    limit readings, two turns (converged mode).

    Returns:
        ``(markdown table, {(axis, limits, method): Run})``.
    """
    runs = {}
    rows = []
    for axis in ("tool", "flange"):
        for limits in ("puma560", "centred"):
            sc = get_scenario("puma_circle", axis=axis, limits=limits)
            cells = []
            for m in ("rmrc", "augmented", "twa"):
                kw = {"k": 0.0} if m == "twa" else {}
                run = run_scenario(sc, m, method=m, **kw)
                runs[(axis, limits, m)] = run
                cells.append(_short(run))
            rows.append([f"{axis} z", limits, *cells])
    head = ["free axis e", "limits", "rmrc", "augmented", "TWA"]
    return _md_table(head, rows), runs


def _m16_fit_text(aug: Run) -> str:
    """The M-16iB placement fit: search space, fitted values and the residuals (Fig. 3.6b)."""
    from ..scenarios import SPHERE_MILLING_FIT
    from .fit_ch3_5_6 import CH3_M16_GRID, _first_out

    res = aug.result
    t4 = _first_out(res, 4) if res is not None and len(res) else None
    out = sorted(_out_joints(aug))
    mis = float(len(set(out) ^ {4})) + (((t4 - 30.0) / 10.0) ** 2 if t4 is not None else 0.0)
    c = SPHERE_MILLING_FIT["centre"]
    polar = SPHERE_MILLING_FIT["corners"][0][0]
    n = 1
    for v in CH3_M16_GRID.values():
        n *= len(v)
    return (
        "**M-16iB placement, fitted on Fig. 3.6(b) only.** The CATIA path is not printed. "
        "`python -m twa_pin.reproduce.fit_ch3_5_6 ch3m16` (`fit_ch3_m16`) ran the augmented "
        f"method on {n} placements — sphere centre x ∈ {list(CH3_M16_GRID['centre_x'])}, y ∈ "
        f"{list(CH3_M16_GRID['centre_y'])}, z ∈ {list(CH3_M16_GRID['centre_z'])} m, corner "
        f"polar angle ∈ {list(CH3_M16_GRID['polar'])} rad (azimuths 45°, 135°, 225°, 315°; "
        "radius 0.2 m, T = 50 s, sine profile, W of eq 3.28 and θ̄ = θ₀ = 0 fixed) — scored "
        "by 1 per joint whose in/out status differs from 'joint 4 out, the others in' plus "
        "(Δt / 10 s)² between the instant joint 4 first leaves its limit and the thesis's "
        f"30 s (L1628). Stored (`SPHERE_MILLING_FIT`): centre {list(c)} m, corners at polar "
        f"{polar:g} rad. Residuals: joints out {', '.join(f'J{j}' for j in out) or 'none'} "
        f"(thesis J4), joint 4 out from {_g(t4, '.1f')} s (thesis 30 s); misfit "
        f"{_g(mis, '.3f')}. Figs 3.6(a) and 3.6(c) are predictions on this placement."
    )


def _differences(runs: dict[str, Run]) -> str:
    """The sentence(s) under the figure claims: every claim not reproduced, and why."""
    off = [
        f"{fig} (thesis: {thesis}; project: {_short(runs[key])})"
        for key, fig, thesis, exp in FIG_CLAIMS
        if key in runs and claim_verdict(runs[key], exp) != "yes"
    ]
    text = (
        "Where the project differs: "
        + ("; ".join(off) if off else "nowhere")
        + ". The PUMA limits are not in the thesis: the published PUMA 560 ranges (SPEC) and, "
        "beside them, the same widths centred on θ₀ of eq 3.18, the thesis's 'mean-joint "
        "position' (L1471); h pulls toward θ₀ (eq 3.17) under both. On the reconstructed "
        "circle TWA's zero-spin task step takes the PUMA's elbow through the stretched "
        "posture (J2/J3), under either reading. The M-16iB path is a reconstruction of a "
        "CATIA path that is not printed: its placement was fitted on Fig. 3.6(b) alone "
        "(`SPHERE_MILLING_FIT`, `python -m twa_pin.reproduce.fit_ch3_5_6 ch3m16`) and every "
        "method starts from the posture that reaches the first point nearest θ₀ = 0 (q = 0 "
        "itself is exactly singular, σ_min 4e-18); Figs 3.6(a) and 3.6(c) are predictions. "
        "The M-710 rows use the saddle weld as `m710_saddle_weld` has it."
    )
    return text + "\n"


CH3_INTRO = """\
# Chapter 3 reproduced: TWA against RMRC and the augmented method

Generated by `twa-pin reproduce ch3` (`twa_pin/reproduce/ch3_4.py`); do not edit by hand.
Scenarios: `twa_pin/scenarios.py` (each `description` says what was reconstructed and why);
reading of the thesis: `SPEC.md`. Every table puts the thesis's numbers beside ours; the
thesis's absolute numbers depend on details it does not print (tool lengths, CATIA path,
start postures, sampling), so what is compared is the **ordering** between methods (SPEC §4).
Two turns per figure, converged mode (tolerance 1e-7 m / 1e-7 rad, at most 50 iterations per
point) unless said otherwise; w as the scenario gives it (PUMA: eq 3.10's W with reference
posture θ₀, eq 3.17; M-16iB: eq 3.28; M-710: 0.01, eq 3.32).
"""


@literal_line_9
def reproduce_ch3(out_dir: str | Path = "docs", progress: Callable[[str], None] | None = None):
    """Write ``reproduce_ch3.md`` and its ``img/ch3_*.png`` into ``out_dir``.

    Returns:
        The markdown path.
    """
    say = progress or (lambda _msg: None)
    out = Path(out_dir)
    img = out / "img"
    img.mkdir(parents=True, exist_ok=True)
    say("ch3: Table 3.2 (PUMA, 20 fixed iterations)")
    t32, v32 = table_3_2()
    say("ch3: Table 3.4 iterations (M-16iB)")
    t34, _ = table_3_4_iterations()
    say("ch3: figures 3.2-3.10")
    fig_lines, runs = _ch3_figures(img)
    say("ch3: PUMA flange-z sensitivity")
    flange_table, _ = puma_flange_sensitivity()
    aug, twa = v32["augmented"], v32["twa"]
    order = "holds" if twa[0] < aug[0] and twa[1] < aug[1] else "does **not** hold"
    order_med = "holds" if twa[3] < aug[3] and twa[4] < aug[4] else "does **not** hold"
    parts = [
        CH3_INTRO,
        "## Table 3.2 — errors at 20 iterations per segment (PUMA 500 circle)\n",
        t32,
        "",
        f"The thesis's claim, TWA's position and orientation errors below the augmented "
        f"method's at equal iterations, {order} for the means of eqs 3.20/3.23 (ē_p ratio "
        f"augmented/TWA {_g(aug[0] / twa[0], '.2g')}, thesis 26; ē_o ratio "
        f"{_g(aug[1] / twa[1], '.2g')}, thesis 2.4) and {order_med} for the medians. The means "
        "are dominated by the few segments where 20 iterations are not enough (last column): "
        "with the eq 3.14 tool (0.5 m, tilted 30°) the circle of eq 3.15 is at the edge of the "
        "PUMA's reach and both methods pass near the stretched elbow (TWA around t = 134 s, "
        "where its zero-spin step flips the elbow, augmented around t = 193 s); the thesis "
        "does not discuss this. On the ordinary segments (median) our errors are far below the "
        "thesis's because each segment starts from the previous one's end and 1 s of path "
        "moves the tool 2 mm, so 20 Newton-like iterations leave only the drift of the "
        "redundant term; the thesis's sampling is not printed. ē_o is eq 3.22: for TWA the "
        "tool-axis tilt (sine), for the augmented method vect(QᵀQ_d) projected normal to e.",
        "",
        _puma_search_text(v32),
        "",
        "## Table 3.4 — computation time and iterations (M-16iB sphere milling)\n",
        "Thesis (seconds, whole run): Period A (lines 3–11, one iteration per point) augmented "
        "7.2546, TWA 5.6308 (ratio 1.29); Period B (line 9 alone) augmented 1.3748, TWA 0.3950 "
        "(ratio 3.48); to p_e < 0.001, o_e < 0.01: augmented 8.0307 s / 4809 iterations, TWA "
        "6.0448 s / 4787 iterations.\n",
        "What we measure: (a) the ratio augmented/TWA of the time of one whole iteration "
        "(`follow_path` with one fixed iteration per point, two turns, started on the "
        "converged first posture) and of line 9 alone (`twa_step` vs `augmented_step` on the "
        "same Jacobians, errors and h). These are wall-time ratios that vary by machine and "
        "load, so they are **not** written here (the page must regenerate byte for byte): "
        "`twa-pin reproduce ch3 --timing` measures and prints them. In our implementation "
        "both line-9 steps are one LU/normal-equation solve of a 6×6 or 6×7 system with three "
        "right-hand sides, so the line-9 ratio is well below the thesis's 3.5 (which came from "
        "a pseudo-inverse of the non-square augmented Jacobian versus an inverse). The "
        "whole-iteration ratio mostly measures implementation, not method: TWA runs through the "
        "fused per-point kernel (`twa_pin.twa.fast`) and the augmented method through the "
        "reference loop, so it comes out larger than the thesis's 1.3. (b) total "
        "iterations to p_e < 0.001 m and o_e < 0.01 rad at every point (at least one iteration "
        "per point, as line 9 is applied at every point):\n",
        t34,
        "",
        "As in the thesis the two counts are close (the thesis: 4809 vs 4787): both methods "
        "reach a loose tolerance in about one iteration per point once on the path. Our counts "
        "are smaller because the reconstructed path has 401 points over two turns; the "
        "thesis's CATIA path has about 4800 (its counts are about one per point too).",
        "",
        "## Figures 3.2–3.4, 3.6, 3.9, 3.10 — joint trajectories, two turns\n",
        _claims(runs),
        _m16_fit_text(runs["m16_sphere_milling/augmented"]),
        "",
        _differences(runs),
        "",
        "### Sensitivity: the PUMA's free axis read as the flange z (eq 3.16 as printed)\n",
        "SPEC §2 takes e as the z axis of the **tool** frame (the headline above). Eq 3.16 "
        "prints e = Q₁…Q₆ k, the flange z, although the eq 3.14 tool is tilted 30°; "
        "`puma_circle(axis='flange')` spins about the flange z through the same TCP (desired "
        "e = Q Rx(−π/6) k). Two turns, converged mode:\n",
        flange_table,
        "",
        *fig_lines,
    ]
    path = out / "reproduce_ch3.md"
    path.write_text("\n".join(parts).rstrip() + "\n", encoding="utf-8")
    return path


# --------------------------------------------------------------------------- chapter 4

THESIS_TABLE_4_1 = {
    "I": ("-5.3 ~ 4.47", 163, 0.0066, 157, 57, 74, 0.0013, 0.0024),
    "II": ("-4.6 ~ 4.17", 56, 0.03, 43.2, 56, 22, 0.0013, 0.0024),
    "III": ("-1.52 ~ 4.17", 31, 0.076, 20.2, 37, 26, 0.00077, 0.0024),
}
TESTS = {
    "I": {"w": 0.01, "k": 0.0},
    "II": {"w": 0.01, "k": 0.01},
    "III": {"w": [0.01] * 5 + [0.03], "k": [0.01] * 5 + [0.05]},
}


THESIS_INSTANTS = {"I": "61, 194", "II": "64, 197", "III": "61, 194"}


def _instants(res: Result, period: float) -> str:
    """Instants of max ω_ps in turn 1 and turn 2 [s] (the thesis's 'closest to singularity')."""
    from .calibrate import test_i_numbers

    n = test_i_numbers(res, period)
    return ", ".join(_g(n[k], ".0f") for k in ("t_sing_1", "t_sing_2"))


def _t41_row(test: str, run: Run, period: float = 133.0) -> list[str]:
    res = run.result
    if res is None or not len(res):
        return [test, "project", "unreachable"] + [""] * 9
    qd = np.degrees(np.abs(res.qd).max(axis=0))
    return [
        test,
        "project" + ("" if run.complete else f" (stops at {run.stopped_at})"),
        f"{res.q.min():.2f} ~ {res.q.max():.2f}",
        _instants(res, period),
        _g(np.max(res.cond), ".3g"),
        _g(np.min(res.mom), ".3g"),
        _g(np.max(res.ps), ".3g"),
        _g(qd[5], ".3g"),
        _g(qd[3], ".3g"),
        _g(np.max(res.tilt_error), ".1e"),
        _g(1000 * np.max(res.pos_error), ".1e"),
        "yes" if res.within_limits() else "**no**",
    ]


def table_4_1(sc: Scenario | None = None) -> tuple[str, dict[str, Run]]:
    """Table 4.1: Tests I–III on the saddle weld (the calibrated default unless ``sc``), with
    the instants of max ω_ps per turn beside the thesis's (L1684, L1907, L1935)."""
    sc = sc or get_scenario("m710_saddle_weld")
    runs = {t: run_scenario(sc, f"Test {t}", method="twa", **kw) for t, kw in TESTS.items()}
    head = [
        "test", "source", "motion range [rad]", "instants [s]", "max ω_cond", "min ω_mom",
        "max ω_ps", "max J6 [deg/s]", "max J4 [deg/s]", "orient. err [rad]", "pos. err [mm]",
        "in limits",
    ]  # fmt: skip
    rows = []
    period = float(sc.path.meta.get("period_s", 133.0))
    for t, run in runs.items():
        th = THESIS_TABLE_4_1[t]
        rows.append([t, "thesis", th[0], THESIS_INSTANTS[t], *(str(v) for v in th[1:]), "yes"])
        rows.append(_t41_row(t, run, period))
    return _md_table(head, rows), runs


def _better(a: Result, b: Result) -> dict[str, bool]:
    """Whether run ``b`` beats run ``a`` on the thesis's chapter-4 measures."""
    qa, qb = np.abs(a.qd).max(axis=0), np.abs(b.qd).max(axis=0)
    return {
        "max ω_cond lower": float(np.max(b.cond)) < float(np.max(a.cond)),
        "min ω_mom higher": float(np.min(b.mom)) > float(np.min(a.mom)),
        "max ω_ps lower": float(np.max(b.ps)) < float(np.max(a.ps)),
        "max J4 speed lower": float(qb[3]) < float(qa[3]),
        "joint 6 span smaller": float(np.ptp(b.q[:, 5])) < float(np.ptp(a.q[:, 5])),
    }


def verdict(checks: dict[str, bool]) -> str:
    """``holds`` (every check true), ``holds partly`` (some) or ``does not hold`` (none)."""
    n = sum(checks.values())
    return "holds" if n == len(checks) else ("does not hold" if n == 0 else "holds partly")


def ch4_claims(runs: dict[str, Run]) -> tuple[str, dict[str, str]]:
    """The chapter-4 claims on the predicted Tests II and III, each with its verdict.

    Returns:
        ``(markdown table, {claim: verdict})``.
    """
    claims = {
        "II beats I (L1915: ω_cond 163 → 56, ω_mom 0.0066 → 0.03, ω_ps 157 → 43, J4 74.5 → 22 "
        "deg/s; 'motion range smaller')": ("I", "II"),
        "III beats II (L1935: indices 'enhanced almost 100 %', J6 range 33 % of II)": (
            "II",
            "III",
        ),
    }
    rows, out = [], {}
    for text, (a, b) in claims.items():
        ra, rb = runs[a].result, runs[b].result
        if ra is None or rb is None or not (runs[a].complete and runs[b].complete):
            stop = [
                f"Test {t} stops at point {runs[t].stopped_at} (unreachable)"
                for t in (a, b)
                if not runs[t].complete
            ]
            rows.append([text, "; ".join(stop), "**does not hold**"])
            out[f"{b} beats {a}"] = "does not hold"
            continue
        checks = _better(ra, rb)
        v = verdict(checks)
        out[f"{b} beats {a}"] = v
        detail = "; ".join(f"{k}: {'yes' if ok else 'no'}" for k, ok in checks.items())
        rows.append([text, detail, f"**{v}**"])
    return _md_table(["claim", "by the numbers (project)", "verdict"], rows), out


def singularity_comparison(
    angles_deg=TOOL_ANGLES_DEG, gain: float = GRADIENT_GAIN, **scenario_params
) -> tuple[str, dict]:
    """Eq 4.9 against the self-motion gradients on the M-710 saddle with tilted tools.

    For each tool angle (``m710_tool60(tool_angle=...)``) and variant — no singularity term
    (k = 0), eq 4.9 (k = 0.01, ω_o = 5), ``grad_log_mom`` / ``grad_log_cond`` /
    ``grad_log_ps`` (k = ``gain``) — two turns of TWA with w = 0.01.

    Returns:
        ``(markdown, {(angle, variant): Run})``.
    """
    variants = {
        "k = 0": {"k": 0.0},
        "eq 4.9, k = 0.01": {"k": 0.01},
        "grad_log_mom": {"k": gain, "singularity_task": "grad_log_mom"},
        "grad_log_cond": {"k": gain, "singularity_task": "grad_log_cond"},
        "grad_log_ps": {"k": gain, "singularity_task": "grad_log_ps"},
    }
    runs = {}
    rows = []
    for a in angles_deg:
        params = {**TOOL_CELL_CH4, **scenario_params}
        sc = get_scenario("m710_tool60", tool_angle=math.radians(a), **params)
        for name, kw in variants.items():
            run = run_scenario(sc, name, method="twa", w=0.01, **kw)
            runs[(a, name)] = run
            res = run.result
            if res is None or not len(res):
                rows.append([f"{a:g}", name, "", "", "", "", "", "diverged at point 0"])
                continue
            qd = np.degrees(np.abs(res.qd).max(axis=0))
            rows.append(
                [
                    f"{a:g}",
                    name,
                    _g(np.min(res.mom), ".3f"),
                    _g(np.max(res.cond), ".3g"),
                    _g(np.max(res.ps), ".3g"),
                    _g(max(qd[3], qd[5]), ".0f"),
                    "yes" if res.within_limits() else "**no**",
                    "no" if run.complete else f"**yes** (point {run.stopped_at})",
                ]
            )
    head = [
        "tool angle [deg]", "singularity term", "min ω_mom", "max ω_cond", "max ω_ps",
        "max J4/J6 speed [deg/s]", "within limits", "diverged",
    ]  # fmt: skip
    return _md_table(head, rows), runs


CH4_INTRO = """\
# Chapter 4 reproduced: joint-limit and singularity avoidance

Generated by `twa-pin reproduce ch4` (`twa_pin/reproduce/ch3_4.py`); do not edit by hand.
Scenario `m710_saddle_weld` (Fanuc M-710iC/50, Table 3.5 as printed, e_t ∥ e₆) with its
**calibrated** defaults: the TCP's offset from joint 6's axis, the torch length, the part yaw,
the start phase and direction and the start posture, which the thesis does not print, were
fitted on **Test I only** (`twa-pin reproduce calibrate`, search and misfit on
[reproduce_calibrate.md](reproduce_calibrate.md)) and are held fixed here; Tests II and III are
**predictions** with the printed weights: Test I w = 0.01, no singularity term (eq 3.32); Test
II w = k = 0.01, eq 4.9 with ω_o = 5 (eq 4.13); Test III eqs 4.15–4.16. Two turns of TWA.
Indices from the SVD of the TCP Jacobian in SI units (ω_mom and ω_ps depend on the length unit
and the TCP, SPEC §2). Errors are the maxima along the path. Instants: time of max ω_ps in turn
1 and turn 2.
"""


@literal_line_9
def reproduce_ch4(out_dir: str | Path = "docs", progress: Callable[[str], None] | None = None):
    """Write ``reproduce_ch4.md`` and its ``img/ch4_*.png`` into ``out_dir``.

    Returns:
        The markdown path.
    """
    from .calibrate import params_table, residual_table, stored_params, test_i_numbers

    say = progress or (lambda _msg: None)
    out = Path(out_dir)
    img = out / "img"
    img.mkdir(parents=True, exist_ok=True)
    say("ch4: Table 4.1 (calibrated saddle)")
    sc = get_scenario("m710_saddle_weld")
    t41, runs = table_4_1(sc)
    claims, _ = ch4_claims(runs)
    say("ch4: eq 4.9 vs self-motion gradients (tilted tools)")
    tsc, sruns = singularity_comparison()
    res = [runs[t].result for t in TESTS]
    labels = [f"Test {t}" for t in TESTS]
    save_figure(
        plot_joints(res, labels=labels, title="Tests I-III: saddle weld, TWA, two turns"),
        img / "ch4_tests_joints.png",
    )
    save_figure(
        plot_indices(res, labels=labels, title="Tests I-III: indices (calibrated TCP)"),
        img / "ch4_tests_indices.png",
    )
    a60 = max(TOOL_ANGLES_DEG)
    v60 = [sruns[(a60, v)] for v in ("k = 0", "eq 4.9, k = 0.01", "grad_log_mom")]
    save_figure(
        plot_indices(
            [r.result for r in v60],
            labels=[r.label for r in v60],
            log=True,
            title=f"Saddle weld, tool at {a60:g} deg from e6: singularity terms",
        ),
        img / "ch4_tool60_indices.png",
    )
    i_res = runs["I"].result
    numbers = (
        test_i_numbers(i_res, float(sc.path.meta["period_s"]))
        if runs["I"].complete and i_res.within_limits()
        else None
    )
    same = all(
        np.allclose(runs["I"].result.q[:, :5], runs[t].result.q[:, :5], atol=1e-9)
        for t in ("II", "III")
        if runs[t].result is not None and len(runs[t].result) == len(i_res)
    )
    latched = int(np.sum(runs["II"].result.ps >= 5.0)) if runs["II"].result is not None else 0
    k0, k49 = sruns[(a60, "k = 0")].result, sruns[(a60, "eq 4.9, k = 0.01")].result
    done = [r.result for r in runs.values() if r.result is not None and len(r.result)]
    max_tilt = max(float(np.max(r.tilt_error)) for r in done)
    max_pos = 1000 * max(float(np.max(r.pos_error)) for r in done)
    parts = [
        CH4_INTRO,
        "## The stored Test I fit\n",
        params_table(stored_params()),
        "",
        "Residual of every number the thesis prints for Test I (misfit defined on "
        "[reproduce_calibrate.md](reproduce_calibrate.md)):\n",
        residual_table(numbers),
        "",
        "## Table 4.1 — Tests I–III\n",
        t41,
        "",
        "## The chapter-4 claims, on the predictions\n",
        claims,
        "",
        "**Reading.** With the TCP off joint 6's axis the spin about e moves the wrist too, so "
        "the weights reach joints 1–5 and the indices: joints 1–5 of Tests I–III are "
        + ("the same (the weights act on joint 6 only)" if same else "**not** the same")
        + f". Test II's run has {latched} path points with ω_ps ≥ ω_o = 5, where eq 4.9's "
        "term acts. The thesis's Test I comes as close to a singularity as ω_cond 163, ω_mom "
        "0.0066, ω_ps 157 (eq 3.33; √(163 / 0.0066) ≈ 157, so its three indices are "
        "consistent with SI units at a near-singular posture); the calibrated reconstruction's "
        "nearest approach is printed in the residual table, and the claims are judged by the "
        "project's own numbers, not by matching the thesis's. The largest errors of the "
        f"project's runs are {_g(max_tilt, '.1e')} rad and {_g(max_pos, '.1e')} mm (the "
        "tolerance is 1e-7; more where eq 4.9's latch pulls hard), the thesis's about 1e-3 rad "
        "and 0.0024 mm (its stopping rule).",
        "",
        "![Tests I-III joints](img/ch4_tests_joints.png)\n",
        "![Tests I-III indices](img/ch4_tests_indices.png)\n",
        "## Beyond the thesis: eq 4.9 against the self-motion gradients (tilted tools)\n",
        "Where the spin does move the wrist — the saddle weld with a bent torch whose axis is "
        "30°–60° from e₆ (`m710_tool60(tool_angle=...)`, §6.3's tool) — the singularity "
        "term matters. Variants: none (k = 0), the thesis's eq 4.9 (k = 0.01, θ_Ts latch, "
        f"ω_o = 5), and the self-motion gradient of log ω_mom / log ω_cond / log ω_ps (k = "
        f"{GRADIENT_GAIN}, applied at every iteration along J⁺[0; e], "
        "`twa_pin.twa.secondary.self_motion_gradient`). TWA, w = 0.01, two turns.\n",
        tsc,
        "",
        f"At {a60:g}° eq 4.9 takes min ω_mom from {_g(np.min(k0.mom), '.3f')} to "
        f"{_g(np.min(k49.mom), '.3f')} and max ω_cond from {_g(np.max(k0.cond), '.3g')} to "
        f"{_g(np.max(k49.cond), '.3g')} (max ω_ps {_g(np.max(k0.ps), '.3g')} → "
        f"{_g(np.max(k49.ps), '.3g')}). The gradients keep ω_cond lower at most angles, but a "
        "gain that large makes the spin fast on joints 4 and 6 and can push a joint out of its "
        "limits or stall the iteration; eq 4.9 is not monotone in the angle either. Neither is "
        "a free lunch: the gain has to be tuned per task, which is what chapters 5–6 are about.",
        "",
        "![tool at 60 deg: indices](img/ch4_tool60_indices.png)",
    ]
    path = out / "reproduce_ch4.md"
    atomic_write_text(path, "\n".join(parts).rstrip() + "\n")
    return path
