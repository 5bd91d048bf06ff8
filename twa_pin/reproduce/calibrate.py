"""Calibration of what the thesis does not print for the M-710 saddle weld (SPEC §4).

The thesis fixes the part frame (eq 3.30), the radii 400/250 mm, the seam length 1829 mm
(L1654), the tool axis toward P and e_t ∥ e₆, the weights of Test I (eq 3.32, no singularity
term) and, through the near-singular instants 61 s and 194 s (eq 3.33), one turn of about 133 s.
It does **not** print the TCP's offset from joint 6's axis, the torch length along it, the
part's yaw about eq 3.30's z axis, where on the seam the weld starts and which way it runs, or the
start posture. :func:`calibrate` fits those on **Test I only**, against the numbers the thesis
prints for Test I (:data:`TEST_I_PRINTED`), by minimising :func:`misfit`:

    F = Σ_indices,speeds ln²(project / thesis) + Σ_instants (Δt / 10 s)² + Σ_range (Δ / 1 rad)²

Search (deterministic, about :data:`BUDGET_RUNS` TWA runs, a few minutes on one core):

1. coarse grid over lateral offset × torch length × yaw × direction (phase 0, closest-to-mid
   start) on a 10 mm sampling;
2. for the best :data:`KEEP` grid points, the start phase moved so that the turn-1 instant of
   max ω_ps lands on 61 s, then every closed-form start branch × 4 start spins;
3. Nelder–Mead (scipy, fixed iteration cap) over the continuous parameters (offset, length,
   yaw, phase, spin) of the best candidate on a 5 mm sampling.

The fitted values are stored as the defaults of :func:`twa_pin.scenarios.m710_saddle_weld`
(:data:`twa_pin.scenarios.SADDLE_FIT`); ``twa-pin reproduce calibrate`` reruns the search and
writes ``docs/reproduce_calibrate.md``; ``reproduce all`` uses the stored fit, not the search.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..errors import TwaPinError
from ..files import atomic_write_text
from ..scenarios import SADDLE_FIT, Scenario, get_scenario
from ..twa.follow import follow_path
from ..twa.result import Result
from ..twa.settings import literal_line_9

__all__ = [
    "BUDGET_RUNS",
    "Printed",
    "SaddleParams",
    "TEST_I_PRINTED",
    "Fit",
    "calibrate",
    "evaluate",
    "misfit",
    "reproduce_calibrate",
    "test_i_numbers",
]

#: Test I weights (eq 3.32): w = 0.01, no singularity term.
TEST_I = {"w": 0.01, "k": 0.0}


@dataclass(frozen=True)
class Printed:
    """One number the thesis prints for Test I and how its residual is measured.

    Attributes:
        key: name of the project's measurement (:func:`test_i_numbers`).
        value: the printed value.
        kind: ``"log"`` (residual ln(project / thesis)), ``"time"`` ((project − thesis) / 10 s)
            or ``"range"`` ((project − thesis) / 1 rad).
        where: thesis line / equation.
    """

    key: str
    value: float
    kind: str
    where: str


#: The numbers the thesis prints for Test I that enter the misfit. The text's ω_ps 156 (L1915)
#: and the table's J4/J6 74/57 deg/s are rounded copies of these and are shown, not fitted.
TEST_I_PRINTED = (
    Printed("max_cond", 163.0, "log", "eq 3.33, Table 4.1 (L1952)"),
    Printed("min_mom", 0.0066, "log", "eq 3.33, Table 4.1 (L1952)"),
    Printed("max_ps", 157.0, "log", "eq 3.33, Table 4.1 (156 at L1915)"),
    Printed("max_j4_deg_s", 74.5, "log", "L1682 (74 in Table 4.1)"),
    Printed("max_j6_deg_s", 56.9, "log", "L1682 (57 in Table 4.1)"),
    Printed("t_sing_1", 61.0, "time", "L1684, eq 3.33"),
    Printed("t_sing_2", 194.0, "time", "L1684, eq 3.33"),
    Printed("range_min", -5.3, "range", "Table 4.1 (L1952)"),
    Printed("range_max", 4.47, "range", "Table 4.1 (L1952)"),
)
#: Residual scales: 10 s for an instant, 1 rad for a range end (the issue's misfit).
SCALE = {"time": 10.0, "range": 1.0}
#: Misfit of a run that stops (unreachable point) or leaves the joint limits: Test I is printed
#: as within limits and complete.
FAILED = 1e3


@dataclass(frozen=True)
class SaddleParams:
    """The free parameters of the saddle weld (keyword arguments of ``m710_saddle_weld``).

    Attributes:
        tool_offset: TCP offset from joint 6's axis, along flange x [m].
        tool_length: TCP distance from the flange along the torch (∥ e₆) [m].
        yaw: part yaw about eq 3.30's z axis [rad].
        phase: start of the weld, fraction of the turn's arc length [0, 1).
        direction: +1 / −1, travel direction along the seam.
        start_branch: closed-form IK branch 0..7 of the start posture, or ``None``
            (closest-to-mid start).
        start_spin: spin of the start tool frame about e [rad].
    """

    tool_offset: float
    tool_length: float
    yaw: float
    phase: float
    direction: int
    start_branch: int | None
    start_spin: float

    def scenario(self, **extra) -> Scenario:
        """The saddle scenario with these parameters (``extra``: e.g. ``spacing``)."""
        return get_scenario("m710_saddle_weld", **asdict(self), **extra)


def test_i_numbers(res: Result, period: float) -> dict:
    """The project's values of the Test I numbers (keys of :data:`TEST_I_PRINTED`).

    Motion range: min and max over **all six joints** and both turns [rad] (the reading of
    Table 4.1's single "motion range" column); speeds: max |q̇| of joints 4 and 6 [deg/s];
    instants: time of max ω_ps in turn 1 ([0, period)) and turn 2 [s].
    """
    qd = np.degrees(np.abs(res.qd).max(axis=0))
    t = np.asarray(res.t)
    out = {
        "max_cond": float(np.max(res.cond)),
        "min_mom": float(np.min(res.mom)),
        "max_ps": float(np.max(res.ps)),
        "max_j4_deg_s": float(qd[3]),
        "max_j6_deg_s": float(qd[5]),
        "range_min": float(res.q.min()),
        "range_max": float(res.q.max()),
    }
    for turn in (1, 2):
        sel = (t >= (turn - 1) * period) & (t < turn * period + 1e-9)
        idx = np.flatnonzero(sel)
        out[f"t_sing_{turn}"] = float(t[idx[np.argmax(res.ps[idx])]]) if len(idx) else float("nan")
    return out


def residuals(numbers: dict) -> dict:
    """Residual of every printed number: ln ratio, Δt / 10 s or Δrange / 1 rad."""
    out = {}
    for p in TEST_I_PRINTED:
        v = numbers[p.key]
        if p.kind == "log":
            out[p.key] = math.log(max(v, 1e-300) / p.value) if math.isfinite(v) else math.inf
        else:
            out[p.key] = (v - p.value) / SCALE[p.kind]
    return out


def misfit(numbers: dict | None) -> float:
    """Σ residual² (:func:`residuals`); :data:`FAILED` for ``None`` (a failed run)."""
    if numbers is None:
        return FAILED
    r = residuals(numbers)
    total = sum(v * v for v in r.values())
    return total if math.isfinite(total) else FAILED


def evaluate(sc: Scenario) -> tuple[dict | None, Result | None, str]:
    """Run Test I (TWA, w = 0.01, k = 0, the scenario's q0) and measure it.

    Returns:
        ``(numbers, result, status)``; ``numbers`` is ``None`` when the run stops or leaves the
        limits (``status`` says which).
    """
    robot = sc.make_robot()
    try:
        res = follow_path(robot, sc.full_path(), sc.q0, method="twa", **TEST_I)
    except TwaPinError as exc:
        return None, None, f"failed: {type(exc).__name__}"
    if not res.within_limits():
        return None, res, "out of limits"
    return test_i_numbers(res, float(sc.path.meta["period_s"])), res, "ok"


def _score(params: SaddleParams, spacing: float) -> tuple[float, dict | None]:
    try:
        sc = params.scenario(spacing=spacing)
    except TwaPinError:  # the start branch does not reach the first point (or bad input)
        return FAILED, None
    numbers, _, _ = evaluate(sc)
    return misfit(numbers), numbers


# --------------------------------------------------------------------------- the search

#: Coarse grid (stage 1).
GRID_OFFSET = (0.0, 0.05, 0.1, 0.15, 0.2, 0.3)
GRID_LENGTH = (0.1, 0.2, 0.3, 0.45)
GRID_YAW_DEG = tuple(range(0, 360, 15))
GRID_DIRECTION = (1, -1)
#: Bounds of stage 3 [m]: a real torch — the TCP at most 0.4 m off joint 6's axis and 0.1 to
#: 0.5 m from the flange along it (without the lower bound the refinement drives the length to
#: 0, a TCP in the flange plane).
BOUND_OFFSET = (0.0, 0.4)
BOUND_LENGTH = (0.1, 0.5)
#: Start spins of stage 2 [rad].
GRID_SPIN = tuple(k * math.pi / 2 for k in range(4))
#: Grid points kept for stage 2.
KEEP = 6
#: Samplings [m] of stages 1 and 2, and of stage 3 (the scenario's default, 1 mm, so the
#: refined misfit is the stored one).
COARSE_SPACING = 0.01
FINE_SPACING = 0.001
#: Nelder–Mead evaluation cap of stage 3.
NM_EVALS = 240
#: Upper bound on TWA runs of the whole search.
BUDGET_RUNS = (
    len(GRID_OFFSET) * len(GRID_LENGTH) * len(GRID_YAW_DEG) * len(GRID_DIRECTION)
    + KEEP * (1 + 2 * 8 * len(GRID_SPIN))
    + NM_EVALS
)


@dataclass
class Fit:
    """Outcome of :func:`calibrate`.

    Attributes:
        params: the fitted parameters.
        misfit: F of the fit on the stored sampling (the scenario's default 1 mm).
        numbers: the project's Test I numbers at the fit.
        stages: ``[(stage name, runs, best F)]``.
        runs: TWA runs made.
        seconds: wall time of the search [s] (printed, not written to a page).
    """

    params: SaddleParams
    misfit: float
    numbers: dict
    stages: list
    runs: int
    seconds: float


@literal_line_9
def calibrate(progress: Callable[[str], None] | None = None) -> Fit:
    """Fit :class:`SaddleParams` to Test I's printed numbers (module docstring).

    Deterministic: fixed grids, a fixed Nelder–Mead start simplex and cap.
    """
    from scipy.optimize import minimize

    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    runs = 0
    stages = []
    # stage 1: coarse grid
    grid = []
    for off in GRID_OFFSET:
        for length in GRID_LENGTH:
            for yaw in GRID_YAW_DEG:
                for d in GRID_DIRECTION:
                    p = SaddleParams(off, length, math.radians(yaw), 0.0, d, None, 0.0)
                    f, num = _score(p, COARSE_SPACING)
                    runs += 1
                    grid.append((f, p, num))
        say(f"calibrate: stage 1, offset {off} m done ({runs} runs)")
    grid.sort(key=lambda g: g[0])
    stages.append(("1 coarse grid", runs, grid[0][0]))
    # stage 2: phase to put the turn-1 instant on 61 s, then start branches x spins
    cands = list(grid[:KEEP])
    n1 = runs
    for _f, p, num in grid[:KEEP]:
        phases = [p.phase]
        if num is not None:
            shift = (num["t_sing_1"] - 61.0) / 133.0
            phases.append(float(np.mod(p.phase + p.direction * shift, 1.0)))
        for phase in phases:
            options = [(b, s) for b in range(8) for s in GRID_SPIN]
            if phase != p.phase:
                options.insert(0, (None, 0.0))
            for b, spin in options:
                q = SaddleParams(p.tool_offset, p.tool_length, p.yaw, phase, p.direction, b, spin)
                fq, nq = _score(q, COARSE_SPACING)
                runs += 1
                cands.append((fq, q, nq))
    cands.sort(key=lambda g: g[0])
    stages.append(("2 phase + start posture", runs - n1, cands[0][0]))
    say(f"calibrate: stage 2 best F = {cands[0][0]:.4g} ({runs} runs)")
    # stage 3: Nelder-Mead on the continuous parameters
    best = cands[0][1]
    x0 = np.array([best.tool_offset, best.tool_length, best.yaw, best.phase, best.start_spin])
    step = np.array([0.02, 0.03, math.radians(5.0), 0.01, 0.3])
    simplex = np.vstack([x0] + [x0 + np.diag(step)[i] for i in range(5)])
    n2 = runs
    memo: dict[tuple, float] = {}

    def unpack(x):
        return SaddleParams(
            float(x[0]), float(x[1]), float(x[2]), float(np.mod(x[3], 1.0)), best.direction,
            best.start_branch, float(x[4]),
        )  # fmt: skip

    def objective(x):
        nonlocal runs
        key = tuple(np.round(x, 12))
        if key not in memo:
            if x[1] <= 0.0:
                memo[key] = FAILED
            else:
                memo[key] = _score(unpack(x), FINE_SPACING)[0]
                runs += 1
        return memo[key]

    bounds = [BOUND_OFFSET, BOUND_LENGTH, (None, None), (None, None), (None, None)]
    opt = minimize(
        objective, x0, method="Nelder-Mead", bounds=bounds,
        options={"initial_simplex": simplex, "maxfev": NM_EVALS, "xatol": 1e-4, "fatol": 1e-4},
    )  # fmt: skip
    fitted = unpack(opt.x)
    stages.append(("3 Nelder-Mead", runs - n2, float(opt.fun)))
    say(f"calibrate: stage 3 best F = {opt.fun:.4g} ({runs} runs)")
    numbers, _, _ = evaluate(fitted.scenario())
    return Fit(fitted, misfit(numbers), numbers or {}, stages, runs, time.perf_counter() - t0)


def stored_params() -> SaddleParams:
    """The fit stored in :data:`twa_pin.scenarios.SADDLE_FIT`."""
    return SaddleParams(**SADDLE_FIT)


@literal_line_9
def reproduce_calibrate(out_dir: str | Path = "docs", progress=None) -> Path:
    """Run :func:`calibrate` and write ``reproduce_calibrate.md`` (progress lines on stdout
    unless ``progress`` is given); prints the fitted values to store in ``SADDLE_FIT``."""
    fit = calibrate(progress or (lambda msg: print(msg, flush=True)))
    page = calibrate_page(fit)
    path = Path(out_dir) / "reproduce_calibrate.md"
    atomic_write_text(path, page)
    print(
        f"calibrate: {fit.runs} runs in {fit.seconds:.0f} s; store these in SADDLE_FIT: "
        f"{asdict(fit.params)}",
        flush=True,
    )
    return path


def _fmt(v: float) -> str:
    return "n/a" if v is None or not math.isfinite(v) else format(v, ".4g")


def residual_table(numbers: dict | None) -> str:
    """Markdown table: every printed Test I number, the project's value, its residual and its
    share of the misfit (``numbers`` from :func:`test_i_numbers`; ``None``: a failed run)."""
    head = "| number | thesis | where | project | residual | residual² |\n|---|---|---|---|---|---|"
    if numbers is None:
        return head + "\n| (the run failed) | | | | | |"
    r = residuals(numbers)
    unit = {"log": "ln ratio", "time": "Δt / 10 s", "range": "Δ / 1 rad"}
    rows = [
        f"| {p.key} | {p.value:g} | {p.where} | {_fmt(numbers[p.key])} | "
        f"{r[p.key]:+.3f} ({unit[p.kind]}) | {r[p.key] ** 2:.3f} |"
        for p in TEST_I_PRINTED
    ]
    rows.append(f"| **misfit F** | | | | | **{misfit(numbers):.3f}** |")
    return "\n".join([head, *rows])


def params_table(params: SaddleParams) -> str:
    """Markdown table of the fitted parameters with units."""
    rows = [
        ("tool_offset", f"{params.tool_offset:.4f} m", "TCP off joint 6's axis (flange x)"),
        ("tool_length", f"{params.tool_length:.4f} m", "TCP along the torch (∥ e₆)"),
        ("yaw", f"{math.degrees(params.yaw):.2f}°", "part yaw about eq 3.30's z"),
        ("phase", f"{params.phase:.4f}", "start, fraction of the turn's arc length"),
        ("direction", f"{params.direction:+d}", "+1: φ growing"),
        ("start_branch", str(params.start_branch), "closed-form IK branch of q0"),
        ("start_spin", f"{params.start_spin:.4f} rad", "q0's tool spin about e"),
    ]
    return "| parameter | fitted | meaning |\n|---|---|---|\n" + "\n".join(
        f"| {a} | {b} | {c} |" for a, b, c in rows
    )


MISFIT_TEXT = """\
**The misfit** (stated before any result; the issue's definition): for the Test I run (TWA,
w = 0.01 for every joint, no singularity term, eq 3.32; two turns; the scenario's own 1 mm
sampling),

    F = Σ ln²(project / thesis)   over max ω_cond 163, min ω_mom 0.0066, max ω_ps 157,
                                   max J4 speed 74.5 deg/s, max J6 speed 56.9 deg/s
      + Σ ((t − t_thesis) / 10 s)² over the instants of max ω_ps in turn 1 (61 s) and turn 2
                                   (194 s)
      + Σ ((q − q_thesis) / 1 rad)² over the motion range's ends −5.3 and 4.47 rad

A run that stops at an unreachable point or leaves a joint limit scores F = 1000 (the thesis's
Test I is complete and within limits). The printed errors (0.0013 rad, 0.0024 mm) are solver
tolerance artefacts and stay out of the fit.

**Readings of the thesis's own inconsistencies.**
- ω_ps: Table 4.1 and eq 3.33 print 157, the text at L1915 says "from 156 to 43"; 157 is
  fitted (√(163 / 0.0066) = 157.2 confirms it).
- J4 / J6 speeds: the text's 74.5 / 56.9 deg/s are fitted; Table 4.1's 74 / 57 are their
  roundings.
- Test IV's baseline min ω_mom 0.02954 (§5.4.2, L2157) is Test II's run (eq 4.13 weights) whose
  Table 4.1 entry is 0.03: the same number to two digits, not a conflict; neither is fitted
  (Test II and IV are predictions).
- "Motion range" (Table 4.1's one column per test): read as the minimum and maximum over
  **all six joints** and both turns. The text's "motion range of the sixth joint is only 33 %
  of Test II" (L1935) does not fit it (Test III / II spans 5.69 / 8.77 = 65 %), and Test IV's
  joint 6 span −0.9707 … 0.1864 rad = "21 % of the one obtained without the self-adaptation"
  implies a 5.5 rad joint-6 span for Test II, not Table 4.1's 8.77 rad. No single reading
  reconciles the three; the all-joint one is the only one the table's single column admits.
"""


def calibrate_page(fit: Fit) -> str:
    """The markdown of ``docs/reproduce_calibrate.md`` (no wall times: byte-stable)."""
    stages = "\n".join(f"| {name} | {n} | {f:.3f} |" for name, n, f in fit.stages)
    fixed = (
        "eq 3.30's part frame (1150, 200, −200) mm with identity rotation; radii 400 / 250 mm; "
        "the seam length 1829 mm (inclination 52.833°); the tool axis toward P; e_t ∥ e₆ "
        "(the torch's z stays −flange z: only the TCP moves off the axis); one turn of 133 s "
        "(61 s and 194 s one turn apart); Table 3.5 as printed; w = 0.01, k = 0 (Test I)."
    )
    grid = (
        f"lateral offset {list(GRID_OFFSET)} m × length along the torch {list(GRID_LENGTH)} m "
        f"× yaw 0°…345° in 15° steps × direction ±1, phase 0, closest-to-mid start, "
        f"{COARSE_SPACING * 1000:g} mm sampling"
    )
    return (
        "\n".join(
            [
                "# Calibration of the M-710 saddle weld on Test I",
                "",
                "Generated by `twa-pin reproduce calibrate` (`twa_pin/reproduce/calibrate.py`); do "
                "not edit by hand. The fitted values are stored as the defaults of "
                "`m710_saddle_weld` (`twa_pin.scenarios.SADDLE_FIT`); `twa-pin reproduce all` and "
                "the tests use the stored fit, not this search (SPEC §4: calibration, not tuning).",
                "",
                "**Held fixed (printed by the thesis):** " + fixed,
                "",
                "**Free (not printed):** the TCP's offset from joint 6's axis (lateral, along "
                "flange x, and along the axis), the part's yaw about eq 3.30's z axis, the start "
                "phase and travel direction along the seam, the start posture (closed-form IK "
                "branch and tool spin at the first point, or the solver's closest-to-mid start).",
                "",
                MISFIT_TEXT,
                "## Search (deterministic)",
                "",
                f"1. Coarse grid: {grid}.",
                f"2. The best {KEEP} grid points: the phase kept and the phase moved so that turn "
                "1's max-ω_ps instant lands on 61 s; at each, every IK branch 0–7 × start spins "
                f"{[round(x, 3) for x in GRID_SPIN]} rad (and the closest-to-mid start at the "
                "moved phase).",
                f"3. Nelder–Mead (scipy) over offset, length, yaw, phase, spin from the best "
                f"candidate, at most {NM_EVALS} runs, on the scenario's 1 mm sampling; offset in "
                f"{list(BOUND_OFFSET)} m and length in {list(BOUND_LENGTH)} m (a real torch: "
                "without the lower bound the refinement drives the length to 0, a TCP in the "
                "flange plane).",
                "",
                f"Budget: at most {BUDGET_RUNS} TWA runs (two turns each), about 2–5 minutes on "
                "one core.",
                "",
                "| stage | runs | best F |",
                "|---|---|---|",
                stages,
                "",
                "## Fitted values",
                "",
                params_table(fit.params),
                "",
                "## Residual of every printed number (Test I, the fit)",
                "",
                residual_table(fit.numbers or None),
                "",
                verdict_text(fit.numbers or None),
            ]
        ).rstrip()
        + "\n"
    )


def verdict_text(numbers: dict | None) -> str:
    """What the residuals say, in one paragraph."""
    if numbers is None:
        return "The fitted geometry does not complete Test I within the limits."
    r = residuals(numbers)
    worst = max(r, key=lambda k: abs(r[k]))
    near = numbers["max_cond"] > 50.0
    return (
        "**What the fit reaches.** "
        + (
            "The fit comes near a singularity, as the thesis's Test I does. "
            if near
            else "The fit does **not** come near a singularity: its Test I run's max ω_cond is "
            f"{numbers['max_cond']:.3g} and min ω_mom {numbers['min_mom']:.3g} (thesis 163 / "
            "0.0066), and the index and J4 residuals dominate F. The geometries seen to "
            "approach a singularity while this search was built (ω_ps in "
            "the hundreds at part yaws 330°–30°, the arm stretched toward the far side of the "
            "saddle) leave a limit of joint 2, 3 or 5 or lose a point, and score F = 1000. "
        )
        + f"The largest residual is {worst} ({r[worst]:+.2f}). The tests of chapters 4–5 "
        "are predictions on this fit, residuals and all."
    )
