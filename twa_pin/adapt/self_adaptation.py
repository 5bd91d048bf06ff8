"""Weights self-adaptation, thesis §5.3 and Algorithm 4.1 (L2024–L2042), end to end.

1. run TWA with the initial weights ``w_ini``, ``k_ini`` (eq. 5.5: all 0.01);
2. IWS (:mod:`.iws`) → the most sensitive joints (two of them);
3. for each sensitive joint in turn (the most sensitive first, L2089: "firstly the 6th
   elements of w and k are tuned, secondly the 4th elements … applying the optimized value
   of the 6th"), LSM (:mod:`.lsm`) over that joint's ``(w_i, k_i)``: every LSM point is one
   TWA run scored by JTPEA (:mod:`.jtpea`, Fig. 5.1); better → go on along the same
   direction with the same step, worse → change direction or step (Algorithm 4.1, step 6);
4. stop when the improvement stays below the tolerance three times in a row (step 7);
   ``rounds > 1`` repeats step 3 ("this adapting process could even be repeated", L2089).

Every trial (weights, JTPEA score, metrics) is logged in :attr:`SelfAdaptation.trials`. A
``KeyboardInterrupt`` during the search ends it: the best weights found so far and every
completed trial are kept, and :attr:`SelfAdaptation.interrupted` says so.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..display import fmt, html_table, text_headline
from ..errors import UnreachablePoint
from ..twa.fast import compiled_runs
from ..twa.result import Result
from .iws import IWSReport, iws
from .jtpea import K_SWITCH, NEAR_LIMIT, Score, evaluate
from .lsm import LSMSettings, lsm_weights
from .task import AdaptTask

__all__ = ["SelfAdaptation", "Trial", "self_adapt", "trial_metrics"]


def trial_metrics(result: Result | None) -> dict:
    """The few metrics logged per trial (SI units; ``None`` for a run that produced nothing)."""
    if result is None or len(result) == 0:
        return {
            "points": 0,
            "within_limits": None,
            "min_distance_to_limits": None,
            "min_omega_mom": None,
            "max_omega_cond": None,
            "max_omega_ps": None,
            "max_joint_speed": None,
        }
    m = result.metrics()
    return {
        key: m[key]
        for key in (
            "points",
            "within_limits",
            "min_distance_to_limits",
            "min_omega_mom",
            "max_omega_cond",
            "max_omega_ps",
            "max_joint_speed",
        )
    }


@dataclass
class Trial:
    """One TWA run of the search.

    Attributes:
        number: 0 for the initial weights, then 1, 2, … in order.
        stage: ``"initial"`` or ``"lsm"``.
        joint: the joint being tuned (1-based), ``None`` for the initial run.
        direction: LSM direction ``d1``/``d2``/``d3`` (``start`` for an LSM's first point).
        step: LSM step length at that point.
        w: joint-limit weights ``(n,)``.
        k: singularity weights ``(n,)``.
        score: JTPEA :class:`~twa_pin.adapt.jtpea.Score`.
        metrics: :func:`trial_metrics` of the run.
        best: whether this trial became the best so far.
        error: the unreachable-point message, if the run stopped early.
        wall_time: time of the run [s].
    """

    number: int
    stage: str
    joint: int | None
    direction: str
    step: float
    w: np.ndarray
    k: np.ndarray
    score: Score
    metrics: dict
    best: bool = False
    error: str | None = None
    wall_time: float = 0.0


@dataclass
class SelfAdaptation:
    """Outcome of :func:`self_adapt`.

    Attributes:
        w: adapted joint-limit weights ``(n,)`` (the best trial's).
        k: adapted singularity weights ``(n,)``.
        w0: initial ``w``.
        k0: initial ``k``.
        score: JTPEA score of the best trial.
        score0: JTPEA score of the initial weights.
        result: TWA result with ``w``, ``k`` (``None`` if no trial completed a point).
        initial: TWA result with ``w0``, ``k0``.
        iws: the :class:`~twa_pin.adapt.iws.IWSReport` of the initial trajectory.
        joints: the joints tuned, 1-based, in order.
        trials: every trial, in order.
        interrupted: the search was stopped by ``KeyboardInterrupt``.
        message: one line on how the search ended.
    """

    w: np.ndarray
    k: np.ndarray
    w0: np.ndarray
    k0: np.ndarray
    score: Score
    score0: Score
    result: Result | None
    initial: Result | None
    iws: IWSReport | None
    joints: tuple[int, ...]
    trials: list[Trial] = field(default_factory=list)
    interrupted: bool = False
    message: str = ""

    @property
    def improved(self) -> bool:
        """Whether the adapted weights beat the initial ones (Fig. 5.1 rule)."""
        return self.score.better_than(self.score0)

    def _rows(self) -> list[tuple[str, str]]:
        def vec(v) -> str:
            return "[" + ", ".join(fmt(x, 3) for x in np.asarray(v).reshape(-1)) + "]"

        return [
            ("joints tuned", ", ".join(map(str, self.joints)) or "—"),
            ("w (initial → adapted)", f"{vec(self.w0)} → {vec(self.w)}"),
            ("k (initial → adapted)", f"{vec(self.k0)} → {vec(self.k)}"),
            ("JTPEA d [rad] (initial → adapted)", f"{fmt(self.score0.d)} → {fmt(self.score.d)}"),
            ("JTPEA max ω_ps (initial → adapted)", f"{fmt(self.score0.ps)} → {fmt(self.score.ps)}"),
            ("improved", fmt(self.improved)),
            ("trials", str(len(self.trials))),
            ("message", self.message or "—"),
        ]

    def __repr__(self) -> str:
        rows = self._rows()
        return text_headline("SelfAdaptation", "(Algorithm 4.1)", [rows[0], *rows[3:7]])

    def _repr_html_(self) -> str:
        """The search's outcome, then the adapted trajectory's headline table."""
        out = html_table(self._rows(), caption="twa_pin SelfAdaptation (Algorithm 4.1)")
        return out + (self.result._repr_html_() if self.result is not None else "")

    def trials_csv(self) -> str:
        """The trial log as CSV text (one row per trial; weights as ``w1..wn``, ``k1..kn``)."""
        n = len(self.w)
        head = (
            ["trial", "stage", "joint", "direction", "step"]
            + [f"w{i + 1}" for i in range(n)]
            + [f"k{i + 1}" for i in range(n)]
            + ["d", "ps", "progress", "criterion", "key", "best"]
            + ["within_limits", "min_omega_mom", "max_omega_cond", "max_omega_ps"]
            + ["max_joint_speed", "wall_time", "error"]
        )
        rows = [",".join(head)]
        for t in self.trials:
            m = t.metrics
            vals = (
                [str(t.number), t.stage, "" if t.joint is None else str(t.joint), t.direction]
                + [_fmt(t.step)]
                + [_fmt(v) for v in t.w]
                + [_fmt(v) for v in t.k]
                + [_fmt(t.score.d), _fmt(t.score.ps), _fmt(t.score.progress)]
                + [t.score.criterion(), _fmt(t.score.key), str(int(t.best))]
                + ["" if m["within_limits"] is None else str(int(m["within_limits"]))]
                + [_fmt(m[x]) for x in ("min_omega_mom", "max_omega_cond", "max_omega_ps")]
                + [_fmt(m["max_joint_speed"]), _fmt(t.wall_time)]
                + ['"' + (t.error or "").replace('"', "'") + '"']
            )
            rows.append(",".join(vals))
        return "\n".join(rows) + "\n"

    def as_dict(self) -> dict:
        """JSON-ready summary (the adapted weights and how they were found)."""
        return {
            "mode": "self",
            "w": [float(v) for v in self.w],
            "k": [float(v) for v in self.k],
            "initial_w": [float(v) for v in self.w0],
            "initial_k": [float(v) for v in self.k0],
            "joints_tuned": list(self.joints),
            "iws": None if self.iws is None else self.iws.as_dict(),
            "score": self.score.as_dict(),
            "initial_score": self.score0.as_dict(),
            "improved": self.improved,
            "trials": len(self.trials),
            "interrupted": self.interrupted,
            "message": self.message,
        }


def _fmt(v) -> str:
    if v is None:
        return ""
    v = float(v)
    return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")


def _bar(total: int, progress: bool):
    """A tqdm bar on stderr, disabled when ``progress`` is false or stderr is not a TTY."""
    from tqdm import tqdm

    enabled = bool(progress) and hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
    return tqdm(total=total, desc="self-adaptation", unit="trial", disable=not enabled)


@compiled_runs()
def self_adapt(
    task: AdaptTask,
    *,
    joints: Sequence[int] | None = None,
    rounds: int = 1,
    lsm: LSMSettings | None = None,
    near: float = NEAR_LIMIT,
    k_switch: float = K_SWITCH,
    progress: bool = True,
) -> SelfAdaptation:
    """Algorithm 4.1: adapt the weights of ``task`` by IWS + LSM + JTPEA.

    Args:
        task: the :class:`~twa_pin.adapt.task.AdaptTask` (robot, path, start posture,
            initial weights ``w0``/``k0``).
        joints: the joints to tune, 1-based, in order; ``None``: IWS's two most sensitive.
        rounds: how many times the joints are tuned in turn.
        lsm: :class:`~twa_pin.adapt.lsm.LSMSettings` (``max_evals`` is per joint and round).
        near: JTPEA's "very close to a limit" threshold [rad].
        k_switch: JTPEA's constant ``k`` (0.5, L2078).
        progress: show a tqdm bar (only when stderr is a terminal).

    Returns:
        A :class:`SelfAdaptation`; on ``KeyboardInterrupt`` the best so far, marked
        ``interrupted``.
    """
    lsm = (lsm or LSMSettings()).check()
    task.ready()
    n_points = len(task.path)
    trials: list[Trial] = []
    cache: dict[tuple, Score] = {}
    state: dict = {"best": None, "result": None, "joint": None, "stage": "initial"}
    current = {"dir": "start", "step": 0.0}

    def run(w: np.ndarray, k: np.ndarray) -> Score:
        key = tuple(np.round(np.concatenate([w, k]), 12))
        if key in cache:
            return cache[key]
        t0 = time.perf_counter()
        error = None
        try:
            res = task.run(w, k)
        except UnreachablePoint as exc:
            res, error = exc.partial, str(exc)
        score = evaluate(res, total_points=n_points, near=near, k=k_switch) if res else None
        if score is None:
            score = Score(math.inf, math.inf, 0.0, near, k_switch)
        best = state["best"] is None or score.better_than(state["best"].score)
        trial = Trial(
            number=len(trials),
            stage=state["stage"],
            joint=state["joint"],
            direction=current["dir"],
            step=current["step"],
            w=w.copy(),
            k=k.copy(),
            score=score,
            metrics=trial_metrics(res),
            best=best,
            error=error,
            wall_time=time.perf_counter() - t0,
        )
        trials.append(trial)
        if best:
            state["best"], state["result"] = trial, res
        if state["stage"] == "initial":
            state["initial"] = res
        cache[key] = score
        bar.update(1)
        bar.set_postfix(best=f"{state['best'].score.key:.4g}")
        return score

    def where(direction: str, step: float) -> None:
        current["dir"], current["step"] = direction, float(step)

    w, k = task.w0.copy(), task.k0.copy()
    message = ""
    n_joints = 2 if joints is None else len(joints)
    bar = _bar(1 + rounds * n_joints * lsm.max_evals, progress)
    report: IWSReport | None = None
    interrupted = False
    tuned: tuple[int, ...] = tuple(int(j) for j in joints) if joints is not None else ()
    try:
        score0 = run(w, k)
        initial = state.get("initial")
        traj = initial.q if initial is not None and len(initial) else task.q0[None, :]
        report = iws(task.robot, traj)
        if joints is None:
            tuned = tuple(report.joints)
        state["stage"] = "lsm"
        for _ in range(int(rounds)):
            for j in tuned:
                state["joint"] = j
                lsm_weights(run, w, k, j, lsm, before_eval=where)
                best = state["best"]
                w, k = best.w.copy(), best.k.copy()
        message = f"self-adaptation ended after {len(trials)} trials"
    except KeyboardInterrupt:
        interrupted = True
        message = (
            f"interrupted after {len(trials)} completed trials: the best weights found so far "
            "are kept"
        )
    finally:
        bar.close()
    if not trials:
        nan = Score(math.inf, math.inf, 0.0, near, k_switch)
        return SelfAdaptation(
            task.w0, task.k0, task.w0, task.k0, nan, nan, None, None, report, tuned, trials,
            interrupted, message or "interrupted before the first trial",
        )  # fmt: skip
    best = state["best"]
    score0 = trials[0].score
    return SelfAdaptation(
        w=best.w.copy(),
        k=best.k.copy(),
        w0=task.w0.copy(),
        k0=task.k0.copy(),
        score=best.score,
        score0=score0,
        result=state["result"],
        initial=state.get("initial"),
        iws=report,
        joints=tuned,
        trials=trials,
        interrupted=interrupted,
        message=message,
    )
