"""Path following: Algorithm 3.1 over a sampled tool path, for every method of the registry
(:mod:`twa_pin.twa.solvers`).

At each path point ``k`` (desired TCP position ``p_d`` and tool axis ``e_d``):

1. ``{p, Q} ⇐ DKP(θ)`` and ``J`` (one Pinocchio call,
   :func:`twa_pin.model.kinematics.tcp_kinematics`);
2. the task twist error ``t = [Δp; ω_err]`` (``[v; ω]``, base axes). For the spin-free methods
   ``ω_err`` is the **tilt**: the rotation vector of the smallest rotation taking ``e`` onto
   ``e_d`` (SPEC §2: ``vect(QᵀQ_d)`` of a frame whose spin has drifted past 180° flips sign and
   makes the iteration diverge). The full-pose methods (``rmrc``, ``gpm``, ``augmented``,
   ``householder``) use ``log3(Q_d Qᵀ)`` against the path's full frame
   (:meth:`twa_pin.paths.toolpath.ToolPath.rotations`);
3. line 9: ``Δθ`` of the chosen method; ``θ ⇐ θ + Δθ``.

Stopping rule (SPEC §2): per point, iterate until the task error is below ``tol_pos`` [m]
and ``tol_tilt`` [rad] — at least one step is taken so the redundant term acts at every point
— or until ``max_iter``. With ``fixed_iterations`` set, exactly that many steps per point
(Table 3.2's mode). The secondary term ``h`` rides on the **first** iteration of a point; the
others are task-only corrections (``redundant_step="first"``, the default): the self-motion of
a point is then one rate step, not one per correction — with ``"every"`` (line 9 read
literally, Table 3.2) a point that needs many corrections moves the spin that many times, which
is where the 500–700 deg/s joint-6 jumps of the saddle weld came from (docs/conventions.md).
The start posture ``q0`` is a seed: the first point is
always solved to tolerance (up to ``FIRST_POINT_MAX_ITER`` iterations). A point still off by
more than ``fail_pos`` / ``fail_tilt`` after ``max_iter`` is unreachable:
:class:`twa_pin.errors.UnreachablePoint` is raised with the result up to that point.

Where the rules live: the task error and eq. (3.22) in :mod:`.task_error`, the budget, stop
rule and step scaling in :mod:`.iteration`, one point of the loop in :mod:`.point`, its fused
form in :mod:`.fast`, the settings in :mod:`.settings`.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable
from dataclasses import fields

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError, Interrupted, UnreachablePoint
from ..model.kinematics import indices_from_sigma, indices_from_sigma_rows, tcp_kinematics
from ..model.robot import Robot
from ..paths.toolpath import ToolPath
from .fast import point_solver
from .point import FollowState, PointRecord, PointRecords
from .posture import initial_posture
from .result import Result
from .secondary import as_weights
from .settings import Settings

__all__ = ["FollowRun", "WeightsFn", "follow_path"]

#: ``weights_fn(i, q, ps, w, k) -> (w, k)``: per-point weights (dynamic adaptation, ch. 6).
WeightsFn = Callable[[int, np.ndarray, float, np.ndarray, np.ndarray], tuple]


def _weights_per_point(value, n_points: int, n: int, what: str) -> np.ndarray:
    """Weights as ``(N, n)``: a scalar / ``(n,)`` vector is repeated along the path as a
    read-only broadcast view (no memory per point)."""
    arr = np.asarray(0.0 if value is None else value, dtype=float)
    if arr.ndim == 2:
        if arr.shape != (n_points, n):
            raise InputError(f"{what} profile has shape {arr.shape}, expected ({n_points}, {n})")
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise InputError(f"{what} profile must be finite and >= 0")
        return arr
    return np.broadcast_to(as_weights(arr, n, what), (n_points, n))


class FollowRun:
    """Algorithm 3.1 along one path, resumable: :meth:`advance` solves the next points,
    :meth:`result` assembles the points solved so far. ``follow_path(...)`` is
    ``FollowRun(...).advance().result()``; the start-posture search
    (:mod:`twa_pin.planning.start_posture`) scores candidates on the first turn and then
    finishes the winner's run instead of starting it again. A run advanced in several pieces
    equals a run advanced at once (same state carried: posture, latch, virtual joint).

    Args: as :func:`follow_path`.

    Attributes:
        done: points solved so far.
        stopped: the :class:`UnreachablePoint` that stopped the run, else ``None``.
        wall_time: time spent in :meth:`advance` [s].
    """

    def __init__(
        self,
        robot: Robot,
        path: ToolPath,
        q0: ArrayLike | None = None,
        settings: Settings | None = None,
        *,
        weights_fn: WeightsFn | None = None,
        clearance=None,
        **overrides,
    ):
        s = (settings or Settings()).with_overrides(**overrides)
        self.robot, self.path, self.settings, self.weights_fn = robot, path, s, weights_fn
        n, n_points = robot.n, len(path)
        self._w_prof = _weights_per_point(s.w, n_points, n, "w")
        self._k_prof = _weights_per_point(s.k, n_points, n, "k")
        self.q = initial_posture(robot, path, s) if q0 is None else robot.check_q(q0, "q0")
        if clearance is not None:
            clearance = clearance.check()
        self.state = FollowState(robot, path, s, clearance=clearance)
        self._solve = point_solver(self.state)
        self.records = PointRecords(n_points, n, min(6, n))
        # the weights used: the profiles themselves unless weights_fn adapts them
        self.w_used = self._w_prof if weights_fn is None else np.empty((n_points, n))
        self.k_used = self._k_prof if weights_fn is None else np.empty((n_points, n))
        self.done = 0
        self.wall_time = 0.0
        self.stopped: UnreachablePoint | None = None

    def advance(
        self, stop: int | None = None, progress: Callable[[int, int], None] | None = None
    ) -> FollowRun:
        """Solve points ``done .. stop-1`` (``None``: to the end); a point that stops the run
        sets :attr:`stopped` and ends the call. Returns ``self``."""
        n_points = len(self.path)
        stop = n_points if stop is None else min(int(stop), n_points)
        s, recs, robot, q = self.settings, self.records, self.robot, self.q
        w_prof, k_prof, solve_point, weights_fn = (
            self._w_prof,
            self._k_prof,
            self._solve,
            self.weights_fn,
        )
        start = time.perf_counter()
        kernel = getattr(solve_point, "__self__", None)
        stretch = weights_fn is None and getattr(kernel, "advances", False)
        i = self.done
        while i < stop and self.stopped is None:
            if stretch and i > 0:
                # the compiled point core solves whole stretches (records written in place)
                i, q, why = kernel.advance_twa(i, stop, q, w_prof, k_prof, recs.table, progress)
                self.done = i
                if why == "fail":
                    self.wall_time += time.perf_counter() - start
                    partial = self.result() if i else None
                    self.stopped = _unreachable(self.path, i, recs.record(i), partial)
                    break
                if why is None:
                    if progress is not None:
                        progress(i, n_points)
                    continue
            w_i, k_i = w_prof[i], k_prof[i]
            if weights_fn is not None:
                w_i, k_i = _adapted_weights(robot, q, i, w_i, k_i, weights_fn)
                self.w_used[i], self.k_used[i] = w_i, k_i
            rec = solve_point(i, q, w_i, k_i)
            if _stops_the_run(rec, i, s):
                self.wall_time += time.perf_counter() - start
                partial = self.result() if i else None
                self.stopped = _unreachable(self.path, i, rec, partial)
                break
            recs.store(i, rec)
            q = rec.q
            i += 1
            self.done = i
            if progress is not None:
                progress(i, n_points)
        else:
            self.wall_time += time.perf_counter() - start
        self.q = q
        return self

    def finish(self, progress: Callable[[int, int], None] | None = None) -> Result:
        """Advance to the end and return the whole :class:`Result`.

        Raises:
            UnreachablePoint: the point that stopped the run (``partial``: the points before).
            Interrupted: Ctrl-C or SIGTERM; its ``partial`` holds the points solved so far
                (``complete: False``), or ``None``.
        """
        try:
            self.advance(progress=progress)
        except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: keep what was solved
            partial = None
            if self.done:
                partial = self.result().truncated(self.done)
                partial.events.append(f"interrupted at point {self.done}")
            raise Interrupted(getattr(exc, "signum", signal.SIGINT), partial) from None
        if self.stopped is not None:
            raise self.stopped
        return self.result()

    def result(self) -> Result:
        """The :class:`Result` of the points solved so far (``complete`` is left ``True``:
        :meth:`Result.truncated` marks a cut)."""
        return _assemble(
            self.robot,
            self.path,
            self.settings,
            self.records,
            self.done,
            self.w_used,
            self.k_used,
            self.wall_time,
        )


def follow_path(
    robot: Robot,
    path: ToolPath,
    q0: ArrayLike | None = None,
    settings: Settings | None = None,
    *,
    weights_fn: WeightsFn | None = None,
    progress: Callable[[int, int], None] | None = None,
    clearance=None,
    **overrides,
) -> Result:
    """Follow ``path`` with Algorithm 3.1 and return the joint trajectory.

    Args:
        robot: the robot (its ``tcp`` frame is the tool).
        path: the tool path in the robot base frame.
        q0: start posture ``(n,)``; ``None`` → :func:`twa_pin.twa.posture.initial_posture`.
        settings: :class:`Settings`; keyword ``overrides`` replace its fields
            (``follow_path(robot, path, method="rmrc", w=0.02)``). ``w`` and ``k`` may also be
            ``(N, n)`` profiles along the path.
        weights_fn: optional per-point weight update ``(i, q, ps, w_i, k_i) -> (w, k)``
            (chapter 6's dynamic adaptation); ``ps`` is ω_ps at the start of point ``i``.
            Its ``k`` may be negative (eq. 6.8 with ``c_sing < −m/s``, Test C unfloored).
        progress: optional callback ``(i, N)`` after each point.
        clearance: optional :class:`twa_pin.twa.clearance.ClearanceTask` (#16): its
            displacement along the spin is added to ``h_J`` at every iteration; the fused
            kernel is bypassed while it is on (``kernel="fast"`` is refused).

    Returns:
        A :class:`twa_pin.twa.result.Result`.

    Raises:
        UnreachablePoint: a point left off by more than ``fail_pos``/``fail_tilt``; its
            ``partial`` attribute holds the result up to that point.
        Interrupted: Ctrl-C or SIGTERM; its ``partial`` holds the points solved before it
            (``complete: False``), or ``None``.
        InputError: bad settings, weights or ``q0``.

    Example:
        >>> from twa_pin.model.robot import load_robot
        >>> from twa_pin.scenarios import get_scenario
        >>> sc = get_scenario("m710_saddle_weld")  # one turn: sc.path
        >>> result = follow_path(sc.make_robot(), sc.path, sc.q0, method="twa", w=sc.w)
        >>> len(result) == len(sc.path), bool(result.pos_error.max() < 1e-6)
        (True, True)
    """
    run = FollowRun(
        robot, path, q0, settings, weights_fn=weights_fn, clearance=clearance, **overrides
    )
    return run.finish(progress)


def _adapted_weights(robot, q, i, w_i, k_i, weights_fn: WeightsFn):
    """``weights_fn``'s ``(w, k)`` of point ``i`` given ω_ps at ``q`` (chapter 6)."""
    n = robot.n
    _, jac = tcp_kinematics(robot, q)
    ps = indices_from_sigma(np.linalg.svd(jac, compute_uv=False)).ps
    new = weights_fn(i, q, ps, w_i, k_i)
    # k may be negative (eq. 6.8 with c_sing < −m/s, chapter 6's Test C without a floor)
    return tuple(
        as_weights(x, n, name, signed=name == "k") for x, name in zip(new, "wk", strict=True)
    )


def _stops_the_run(rec: PointRecord, i: int, s: Settings) -> bool:
    """A point left off by more than ``fail_pos``/``fail_tilt`` stops the run; in the
    fixed-iteration mode the residual error is the measurement (Table 3.2), so only the first
    point or a non-finite posture stops it (points left off are counted in the events)."""
    off = rec.pos_error > s.fail_pos or rec.tilt > s.fail_tilt
    return (off and (s.fixed_iterations is None or i == 0)) or not np.all(np.isfinite(rec.q))


def _unreachable(path: ToolPath, i: int, rec: PointRecord, partial) -> UnreachablePoint:
    """The :class:`UnreachablePoint` of point ``i``, carrying the result up to it."""
    if partial is not None:
        partial = partial.truncated(i)
        partial.events.append(f"stopped at point {i}: unreachable")
    ps = indices_from_sigma(rec.sigma).ps
    why = f" near a singularity (ω_ps = {ps:.3g})" if ps > 1e3 else ""
    return UnreachablePoint(
        i,
        rec.pos_error,
        f"path point {i} (t={path.t[i]:.6g} s, p={np.round(path.p[i], 6).tolist()} m) "
        f"is not reached{why}: {rec.pos_error:.3g} m and {rec.tilt:.3g} rad away after "
        f"{rec.iterations} iterations",
        partial,
    )


def _events(recs: PointRecords, m: int, s: Settings) -> list[str]:
    """What the run should tell its user: damped steps, points above tolerance at
    ``max_iter``, points left off in the fixed-iteration mode."""
    events = []
    damped = recs.damped[:m].astype(bool)
    if damped.any():
        first = int(np.flatnonzero(damped)[0])
        events.append(
            f"damped steps near a singularity at {int(damped.sum())} points (first: {first})"
        )
    ep, tilt = recs.pos_error[:m], recs.tilt[:m]
    if s.fixed_iterations is None:
        not_conv = np.flatnonzero((ep > s.tol_pos) | (tilt > s.tol_tilt))
        if not_conv.size:
            events.append(
                f"{not_conv.size} points stopped at max_iter={s.max_iter} above tolerance "
                f"(first: {int(not_conv[0])})"
            )
    else:
        far = np.flatnonzero((ep > s.fail_pos) | (tilt > s.fail_tilt))
        if far.size:
            events.append(
                f"{far.size} points off by more than fail_pos/fail_tilt after "
                f"{s.fixed_iterations} fixed iterations (first: {int(far[0])})"
            )
    return events


def _assemble(robot, path, s: Settings, recs: PointRecords, m, w_used, k_used, wall) -> Result:
    """The first ``m`` rows of the records as a :class:`Result`: its per-point arrays are
    views into the records' table and the weight profiles (no second copy per point)."""
    mom, cond, ps = indices_from_sigma_rows(recs.sigma[:m])
    events = _events(recs, m, s)
    params = {f.name: getattr(s, f.name) for f in fields(s) if f.name not in ("w", "k", "q_ref")}
    params["damping"] = tuple(s.damping)
    params["q_ref"] = None if s.q_ref is None else np.asarray(s.q_ref, dtype=float).tolist()
    params["w"] = np.asarray(w_used[0]).tolist() if m else None
    params["k"] = np.asarray(k_used[0]).tolist() if m else None
    return Result(
        robot=robot.name,
        method=s.method,
        path=path,
        t=path.t[:m].copy(),
        q=recs.q[:m],
        iterations=recs.iterations[:m].astype(int),
        pos_error=recs.pos_error[:m],
        tilt_error=recs.tilt[:m],
        orient_error=recs.orient[:m],
        mom=mom,
        cond=cond,
        ps=ps,
        sub_norms=recs.parts[:m],
        tcp=recs.tcp[:m],
        axis=recs.axis[:m],
        lower=robot.lower.copy(),
        upper=robot.upper.copy(),
        wall_time=wall,
        damped=recs.damped[:m].astype(bool),
        singular_active=recs.sing_active[:m].astype(bool),
        weights=w_used[:m],
        kweights=k_used[:m],
        params=params,
        events=events,
        complete=True,
        robot_ref=robot,
    )
