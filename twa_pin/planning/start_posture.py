"""Choosing the start posture of TWA (thesis §7.3 future work; SPEC §5).

The thesis notes (§3.3) that a trajectory started from an arbitrary posture only settles after
one turn of a closed path. Three ways to start, each scored by the TWA trajectory it leads to:

* ``seed`` — the 5-DOF IK seed search of :func:`twa_pin.twa.posture.initial_posture` (the first
  point reached, inside the limits, closest to mid-range);
* ``turn`` — the posture reached after **one full turn** from the ``seed`` start (the first
  later index where the path comes back to its first point, :func:`first_return`), wrapped by
  2π into the limits where that helps; only for closed paths;
* ``global`` — the start of the global plan (:func:`twa_pin.planning.planner.plan_global`) over the
  first turn, subsampled to at most ``global_points`` points, ψ every ``global_psi_step``.

``given`` (when a ``q0`` is passed, e.g. a scenario's) is scored as well, as a reference.

Ranking rule (:func:`rank_key`, best first):

1. a run that reaches every path point beats one that stops (more points reached first);
2. a trajectory within the joint limits beats one that leaves them;
3. a larger **minimum distance to the limits** [rad] wins, but candidates within
   ``tie_distance`` (0.02 rad ≈ 1.1°) of the best distance tie;
4. among ties, the larger **minimum ω_mom** wins (ω_mom within 1 % tie);
5. then the lower **maximum joint speed** [rad/s]; then the order ``seed``, ``turn``,
   ``global``, ``given`` (cheapest first).

Cost (``score_on="path"``): ``seed`` is one multi-seed IK and one TWA run; ``turn`` one more
TWA run (it reuses the
``seed`` run); ``global`` an IK ladder of ``global_points × 2π/global_psi_step`` poses — cheap
with the closed-form IK of Pieper arms (about a second), slow with numeric IK (UR5, Panda, any
URDF), so ``"best"`` includes it only where :func:`twa_pin.model.ik.supports_analytic_ik` holds
(``include_global="auto"``). ``twa-pin solve`` (:func:`best_start_run`) scores on the first
turn only, finishes the winner's run instead of starting it again, and abandons a candidate
as soon as it cannot win (``prune``: its distance to the limits so far is already below the
best complete, within-limits candidate's minus the tie distance — a minimum only falls as the
run goes on, so rule 3 is already lost; the best is the one full scoring picks): at most one
run of the path more than the winner's own (three first turns + the rest of one), plus the
global plan, which on the saddle weld is two thirds of the search.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError, TwaPinError, UnreachablePoint
from ..model.robot import Robot, wrap_to_limits
from ..paths.toolpath import ToolPath
from ..twa.result import Result
from .choices import STARTS

__all__ = [
    "STARTS",
    "StartCandidate",
    "StartComparison",
    "best_start_posture",
    "compare_start_postures",
    "first_return",
    "best_start_run",
    "rank_key",
    "score_stop",
    "start_posture",
    "start_posture_run",
]

#: Candidates closer than this in minimum distance to the limits tie [rad].
TIE_DISTANCE = 0.02
#: Relative tolerance under which two minimum ω_mom tie.
TIE_MOM = 0.01
_ORDER = ("seed", "turn", "global", "given")


class StartCandidate(NamedTuple):
    """One start posture and the TWA trajectory it leads to.

    Attributes:
        name: ``seed``, ``turn``, ``global`` or ``given``.
        q0: the start posture, shape ``(n,)`` [rad], or ``None`` if not available.
        result: the TWA result from ``q0`` (partial if a point was not reached), or ``None``.
        metrics: :meth:`Result.metrics` of ``result`` (``{}`` when there is none).
        note: why a candidate is missing or incomplete, else ``""``.
        wall_time: time to find ``q0`` and run TWA from it [s].
        run: the :class:`twa_pin.twa.follow.FollowRun` that scored it (it can be finished
            to the end of the path without starting again), or ``None``.
    """

    name: str
    q0: np.ndarray | None
    result: Result | None
    metrics: dict
    note: str
    wall_time: float
    run: object = None


@dataclass
class StartComparison:
    """Output of :func:`compare_start_postures`.

    Attributes:
        candidates: every candidate, in the order ``seed``, ``turn``, ``global``, ``given``.
        best: name of the best candidate by :func:`rank_key`.
        total_points: path points.
    """

    candidates: list[StartCandidate]
    best: str
    total_points: int
    extra: dict = field(default_factory=dict)

    def get(self, name: str) -> StartCandidate:
        """The candidate called ``name``."""
        for c in self.candidates:
            if c.name == name:
                return c
        raise InputError(f"no start candidate {name!r}; have {[c.name for c in self.candidates]}")

    @property
    def best_q0(self) -> np.ndarray:
        """Start posture of the best candidate, shape ``(n,)`` [rad]."""
        return self.get(self.best).q0

    def rows(self) -> list[dict]:
        """One JSON-ready row per candidate (no wall time: deterministic)."""
        out = []
        for c in self.candidates:
            m = c.metrics
            out.append(
                {
                    "start": c.name,
                    "best": c.name == self.best,
                    "points": m.get("points", 0),
                    "within_limits": m.get("within_limits"),
                    "min_distance_to_limits": m.get("min_distance_to_limits"),
                    "min_omega_mom": m.get("min_omega_mom"),
                    "max_joint_speed": m.get("max_joint_speed"),
                    "q0": None if c.q0 is None else [float(v) for v in c.q0],
                    "note": c.note,
                }
            )
        return out

    def markdown(self, *, wall_time: bool = False) -> str:
        """The comparison as a markdown table (``wall_time`` adds a non-deterministic column)."""

        def fmt(v, spec):
            return "–" if v is None else format(v, spec)

        head = "| start | points | within limits | min dist. to limits [rad] | min ω_mom | "
        head += "max joint speed [deg/s] | q0 [deg] |"
        sep = "|---|---|---|---|---|---|---|"
        if wall_time:
            head += " wall time [s] |"
            sep += "---|"
        lines = [head, sep]
        for c, r in zip(self.candidates, self.rows(), strict=True):
            name = f"**{c.name}**" if r["best"] else c.name
            within = {True: "yes", False: "NO", None: "–"}[r["within_limits"]]
            speed = r["max_joint_speed"]
            q0 = "–" if c.q0 is None else " ".join(f"{v:.0f}" for v in np.degrees(c.q0))
            pts = f"{r['points']}/{self.total_points}"
            row = (
                f"| {name} | {pts} | {within} | {fmt(r['min_distance_to_limits'], '.3f')} | "
                f"{fmt(r['min_omega_mom'], '.4g')} | "
                f"{fmt(None if speed is None else math.degrees(speed), '.1f')} | {q0} |"
            )
            if c.note:
                row = row[:-1] + f"{' ' if q0 else ''}({c.note}) |"
            if wall_time:
                row += f" {c.wall_time:.2f} |"
            lines.append(row)
        return "\n".join(lines)


# --------------------------------------------------------------------------- helpers


def first_return(path: ToolPath, tol: float = 1e-6) -> int | None:
    """Index of the first point after the start where the path is back at its first point
    (position within ``tol`` [m], tool axis within ``tol`` [rad]), i.e. the end of the first
    turn of a closed path; ``None`` for an open path."""
    if len(path) < 3:
        return None
    dp = np.linalg.norm(path.p[2:] - path.p[0], axis=1)
    de = np.linalg.norm(path.e[2:] - path.e[0], axis=1)
    hits = np.flatnonzero((dp <= tol) & (de <= tol))
    return int(hits[0]) + 2 if hits.size else None


def _sub_path(path: ToolPath, stop: int, max_points: int) -> ToolPath:
    """Points ``0..stop`` (inclusive) of ``path``, every k-th so at most ``max_points`` (the
    last kept)."""
    idx = np.arange(stop + 1)
    stride = max(1, math.ceil(len(idx) / max(2, int(max_points))))
    idx = idx[::stride]
    if idx[-1] != stop:
        idx = np.append(idx, stop)
    x_ref = None if path.x_ref is None else path.x_ref[idx]
    return ToolPath(path.t[idx], path.p[idx], path.e[idx], x_ref, path.name, dict(path.meta))


def rank_key(candidate: StartCandidate, best_distance: float | None = None) -> tuple:
    """Sort key of the ranking rule (module docstring): smaller is better.

    Args:
        candidate: a :class:`StartCandidate`.
        best_distance: the best minimum distance to the limits among the candidates that
            reach every point and stay within the limits [rad]; candidates within
            :data:`TIE_DISTANCE` of it tie on distance.
    """
    m = candidate.metrics
    if not m:
        return (1, 0, 1, 0.0, 0.0, 0.0, _ORDER.index(candidate.name))
    complete = bool(m["complete"])
    within = bool(m["within_limits"])
    dist = m["min_distance_to_limits"]
    dist = -math.inf if dist is None else float(dist)
    if best_distance is not None and complete and within and dist >= best_distance - TIE_DISTANCE:
        dist_key = -best_distance  # a tie with the best distance
    else:
        dist_key = -dist
    mom = m["min_omega_mom"] or 0.0
    mom_key = -round(math.log(max(mom, 1e-300)) / math.log1p(TIE_MOM))
    speed = m["max_joint_speed"]
    return (
        0 if complete else 1,
        -int(m["points"]),
        0 if within else 1,
        dist_key,
        mom_key,
        math.inf if speed is None else float(speed),
        _ORDER.index(candidate.name),
    )


def pick_best(candidates: list[StartCandidate], note: str = "") -> str:
    good = [
        float(c.metrics["min_distance_to_limits"])
        for c in candidates
        if c.metrics and c.metrics["complete"] and c.metrics["within_limits"]
    ]
    best_d = max(good) if good else None
    usable = [c for c in candidates if c.q0 is not None]
    if not usable:
        raise UnreachablePoint(
            0,
            math.inf,
            "no start posture reaches the first path point" + (f": {note}" if note else ""),
        )
    return min(usable, key=lambda c: rank_key(c, best_d)).name


def _run(robot, path, q0, overrides, stop: int | None = None):
    """``(result or None, note, run)``: TWA from ``q0`` over points ``0 .. stop-1``
    (``None``: the whole path), as a resumable :class:`~twa_pin.twa.follow.FollowRun`."""
    from ..twa.follow import FollowRun

    run = FollowRun(robot, path, q0, **overrides).advance(stop)
    if run.stopped is not None:
        return run.stopped.partial, f"stopped at point {run.stopped.index}", run
    return run.result(), "", run


#: Points a candidate is advanced by between two checks of :func:`_run_pruned`.
PRUNE_CHUNK = 128


def _run_pruned(robot, path, q0, overrides, stop, bound: float):
    """:func:`_run`, abandoned as soon as the trajectory's distance to the limits so far is
    below ``bound`` [rad] (the best complete, within-limits candidate's minus
    :data:`TIE_DISTANCE`): the minimum distance can only fall as the run goes on, so such a
    candidate loses on rule 3 whatever follows. ``(result, note, run, pruned)``."""
    from ..twa.follow import FollowRun

    run = FollowRun(robot, path, q0, **overrides)
    end = len(path) if stop is None else min(int(stop), len(path))
    lo, hi = robot.lower, robot.upper
    while run.done < end and run.stopped is None:
        a = run.done
        run.advance(min(a + PRUNE_CHUNK, end))
        q = run.records.q[a : run.done]
        if len(q) and min(float(np.min(q - lo)), float(np.min(hi - q))) < bound:
            res = run.result()
            return res, f"not scored past point {run.done}: already behind on distance", run, True
    if run.stopped is not None:
        return run.stopped.partial, f"stopped at point {run.stopped.index}", run, False
    return run.result(), "", run, False


def _candidate(
    name, robot, path, q0, overrides, t0, note="", stop=None, bound=None
) -> StartCandidate:
    """One scored candidate; with ``bound`` (a distance to the limits [rad]) its run is
    abandoned once it cannot win (:func:`_run_pruned`) and its metrics say ``complete:
    False``."""
    if bound is None:
        res, why, run = _run(robot, path, q0, overrides, stop)
        pruned = False
    else:
        res, why, run, pruned = _run_pruned(robot, path, q0, overrides, stop, bound)
    metrics = res.metrics() if res is not None and len(res) else {}
    if pruned:
        metrics["complete"] = False
    return StartCandidate(
        name,
        np.asarray(q0, dtype=float).copy(),
        res,
        metrics,
        "; ".join(x for x in (note, why) if x),
        time.perf_counter() - t0,
        run,
    )


def _prune_bound(cands: list[StartCandidate], prune: bool) -> float | None:
    """The distance [rad] below which a later candidate cannot win: the best complete,
    within-limits candidate's minimum distance minus :data:`TIE_DISTANCE` (``None``: none
    such yet, or ``prune`` off)."""
    if not prune:
        return None
    good = [
        float(c.metrics["min_distance_to_limits"])
        for c in cands
        if c.metrics and c.metrics["complete"] and c.metrics["within_limits"]
    ]
    return max(good) - TIE_DISTANCE if good else None


#: Values of ``score_on`` of :func:`compare_start_postures`.
SCORE_ON = ("path", "first_turn")


def score_stop(path: ToolPath, score_on: str) -> int | None:
    """Points the candidates are scored on: ``None`` (the whole path) for ``"path"`` or an
    open path; the first turn, points ``0 .. first_return(path)``, for ``"first_turn"``."""
    if score_on not in SCORE_ON:
        raise InputError(f"unknown score_on {score_on!r}; known: {', '.join(SCORE_ON)}")
    stop = first_return(path) if score_on == "first_turn" else None
    return None if stop is None else stop + 1


def _missing(name: str, note: str, t0: float) -> StartCandidate:
    return StartCandidate(name, None, None, {}, note, time.perf_counter() - t0)


def global_start(
    robot: Robot,
    path: ToolPath,
    *,
    global_points: int = 200,
    global_psi_step: float = math.radians(10.0),
    v_max: ArrayLike | None = None,
) -> np.ndarray:
    """Start posture of the global plan over the first turn (or the whole open path),
    subsampled to at most ``global_points`` points; shape ``(n,)`` [rad]. The grid plan's
    (``refine=False``): the start search only needs a start, and TWA then spins it itself.

    Raises:
        UnreachablePoint: the planner finds no trajectory within limits.
    """
    from .planner import plan_global

    stop = first_return(path)
    sub = _sub_path(path, len(path) - 1 if stop is None else stop, global_points)
    try:
        plan = plan_global(robot, sub, psi_step=global_psi_step, v_max=v_max, refine=False)
    except ValueError as exc:  # planner.py: a ladder whose first layer is empty
        raise UnreachablePoint(
            0, math.inf, f"the global planner finds no IK solution within limits ({exc})"
        ) from exc
    return plan.result.q[0].copy()


def _include_global(robot: Robot, include_global) -> bool:
    if include_global == "auto":
        from ..model.ik import supports_analytic_ik

        return supports_analytic_ik(robot)
    return bool(include_global)


# --------------------------------------------------------------------------- public API


def compare_start_postures(
    robot: Robot,
    path: ToolPath,
    q0: ArrayLike | None = None,
    *,
    include_global: bool | str = True,
    global_points: int = 200,
    global_psi_step: float = math.radians(10.0),
    score_on: str = "path",
    prune: bool = False,
    progress=None,
    **follow_overrides,
) -> StartComparison:
    """Score the ``seed``, ``turn`` and ``global`` starts (and ``given`` = ``q0``) by the TWA
    trajectory each leads to; the ranking rule is in the module docstring.

    ``score_on="first_turn"`` scores every candidate on the first turn of a closed path only
    (:func:`score_stop`; the thesis's §3.3: a trajectory settles within one turn), which is
    what ``twa-pin solve`` uses: each candidate's :class:`StartCandidate.run` can then be
    finished, so the winner is not run again from its start.

    Args:
        robot: the robot with its tool.
        path: the tool path (base frame); ``turn`` needs it closed (:func:`first_return`).
        q0: an optional given start posture ``(n,)`` [rad], scored as ``given``.
        include_global: ``True``, ``False`` or ``"auto"`` (only with closed-form IK).
        global_points: most path points the global plan of the ``global`` start uses.
        global_psi_step: its ψ step [rad].
        score_on: ``"path"`` (the whole path) or ``"first_turn"``.
        prune: abandon a candidate's run as soon as it cannot be the best (its distance to
            the limits so far already below the best complete, within-limits candidate's
            minus :data:`TIE_DISTANCE`, rule 3; :func:`_run_pruned`). The best is the same as
            without; the abandoned candidates' rows say ``complete: False`` and how far they
            were scored. ``twa-pin solve`` prunes; the reproduced tables do not.
        progress: optional callback ``(stage: str)`` called as each step starts
            (``"seed IK"``, ``"seed run"``, ``"turn run"``, ``"global plan"`` …), for a bar.
        **follow_overrides: :class:`twa_pin.twa.follow.Settings` fields for every TWA run
            (``w``, ``q_ref``, ``k`` …; ``method`` defaults to ``"twa"``).

    Returns:
        A :class:`StartComparison` (``.markdown()``, ``.best``, ``.best_q0``); its
        ``total_points`` is the number of points scored.
    """
    from ..twa.posture import initial_posture
    from ..twa.settings import Settings

    overrides = {"method": "twa", **follow_overrides}
    settings = Settings().with_overrides(**overrides)
    stop_at = score_stop(path, score_on)
    cands: list[StartCandidate] = []

    def stage(text: str) -> None:
        if progress is not None:
            progress(text)

    t0 = time.perf_counter()
    stage("seed IK")
    try:
        q_seed = initial_posture(robot, path, settings)
    except UnreachablePoint as exc:
        q_seed = None
        cands.append(_missing("seed", f"IK: {exc}", t0))
    if q_seed is not None:
        stage("seed run")
        cands.append(_candidate("seed", robot, path, q_seed, overrides, t0, stop=stop_at))
    # turn: the posture of the seed run at the end of the first turn
    t0 = time.perf_counter()
    stop = first_return(path)
    seed_res = cands[0].result
    if stop is None:
        cands.append(_missing("turn", "open path", t0))
    elif seed_res is None or len(seed_res) <= stop:
        cands.append(_missing("turn", "the seed run stops before one turn", t0))
    else:
        q_turn = wrap_to_limits(robot, seed_res.q[stop])
        bound = _prune_bound(cands, prune)
        stage("turn run")
        cands.append(
            _candidate("turn", robot, path, q_turn, overrides, t0, stop=stop_at, bound=bound)
        )
    if _include_global(robot, include_global):
        t0 = time.perf_counter()
        stage("global plan")
        try:
            q_glob = global_start(
                robot, path, global_points=global_points, global_psi_step=global_psi_step
            )
        except TwaPinError as exc:
            cands.append(_missing("global", f"planner: {str(exc)[:80]}", t0))
        else:
            bound = _prune_bound(cands, prune)
            stage("global run")
            cands.append(
                _candidate("global", robot, path, q_glob, overrides, t0, stop=stop_at, bound=bound)
            )
    else:
        cands.append(_missing("global", "not run (numeric IK: slow)", time.perf_counter()))
    if q0 is not None:
        t0 = time.perf_counter()
        q_given = robot.check_q(q0, "q0")
        bound = _prune_bound(cands, prune)
        stage("given run")
        cands.append(
            _candidate("given", robot, path, q_given, overrides, t0, stop=stop_at, bound=bound)
        )
    scored = len(path) if stop_at is None else stop_at
    best = pick_best(cands, robot.reach_note(path.p[0]))
    return StartComparison(cands, best, scored, {"scored_points": scored})


def best_start_posture(
    robot: Robot,
    path: ToolPath,
    q0: ArrayLike | None = None,
    *,
    include_global: bool | str = "auto",
    **follow_overrides,
) -> np.ndarray:
    """The best of the ``seed``, ``turn`` (and ``global``) starts — and of ``q0`` when one is
    given — shape ``(n,)`` [rad].

    ``include_global="auto"`` runs the global plan only with closed-form IK (cheap enough to
    be a default, module docstring). Other arguments as :func:`compare_start_postures`.
    """
    return best_start_run(robot, path, q0, include_global=include_global, **follow_overrides)[0]


def best_start_run(
    robot: Robot,
    path: ToolPath,
    q0: ArrayLike | None = None,
    *,
    include_global: bool | str = "auto",
    progress=None,
    point_progress=None,
    **follow_overrides,
):
    """:func:`best_start_posture` and the winner's run over the whole path:
    ``(q0 (n,) [rad], FollowRun)``. The candidates are scored on the first turn
    (``score_on="first_turn"``) and the winner's run is finished from there, so the search
    costs about one run of the path more than the winner's own run (plus the global plan).
    ``progress(stage)`` is :func:`compare_start_postures`'s; ``point_progress(i, N)`` is
    called as the winner's run is finished (:meth:`~twa_pin.twa.follow.FollowRun.advance`)."""
    comp = compare_start_postures(
        robot,
        path,
        q0,
        include_global=include_global,
        score_on="first_turn",
        prune=True,
        progress=progress,
        **follow_overrides,
    )
    best = comp.get(comp.best)
    run = best.run
    if run is not None:
        if progress is not None:
            progress(f"finishing the {best.name} run")
        run.advance(progress=point_progress)
    return best.q0, run


def start_posture(
    robot: Robot,
    path: ToolPath,
    start: str = "best",
    q0: ArrayLike | None = None,
    **follow_overrides,
) -> np.ndarray:
    """The start posture of one strategy of :data:`STARTS`, shape ``(n,)`` [rad].

    ``seed`` and ``global`` compute only their own candidate; ``turn`` needs the seed run
    (and falls back to ``seed`` on an open path, which has no turn); ``best`` is
    :func:`best_start_posture` (with ``q0``, if given, as one more candidate).

    Raises:
        InputError: unknown ``start``.
        UnreachablePoint: no posture reaches the first point, or the planner fails.
    """

    return start_posture_run(robot, path, start, q0, **follow_overrides)[0]


def start_posture_run(
    robot: Robot,
    path: ToolPath,
    start: str = "best",
    q0: ArrayLike | None = None,
    progress=None,
    point_progress=None,
    **follow_overrides,
):
    """:func:`start_posture` and, for ``best``, the winner's run over the whole path (a
    :class:`~twa_pin.twa.follow.FollowRun`, advanced to the end or to the point that stopped
    it) so the caller need not run it again: ``(q0 (n,) [rad], run or None)``."""
    from ..twa.posture import initial_posture
    from ..twa.settings import Settings

    if start not in STARTS:
        raise InputError(f"unknown start {start!r}; known: {', '.join(STARTS)}")
    overrides = {"method": "twa", **follow_overrides}
    if start == "best":
        return best_start_run(
            robot, path, q0, progress=progress, point_progress=point_progress, **overrides
        )
    if start == "global":
        return global_start(robot, path), None
    settings = Settings().with_overrides(**overrides)
    q_seed = initial_posture(robot, path, settings)
    stop = first_return(path)
    if start == "seed" or stop is None:
        return q_seed, None
    res, _, _ = _run(robot, path, q_seed, overrides, stop + 1)  # the first turn only
    if res is None or len(res) <= stop:
        return q_seed, None
    return wrap_to_limits(robot, res.q[stop]), None


# --------------------------------------------------------------------------- CLI
