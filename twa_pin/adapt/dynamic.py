"""Dynamic adaptation of the weights along the path, thesis chapter 6 (L2239–L2409).

At every path point the weights ``w`` and ``k`` of TWA's secondary task are recomputed from
three inputs (§6.2.3.1, L2280):

* ``δ`` (eq. 6.1, L2255, SPEC §2): ``δ_i = min(θ_i − θ_i^min, θ_i^max − θ_i) / (θ_i^max −
  θ_i^min)`` — the distance to the **nearer** limit over the range, ``δ_i ≥ 0`` inside the
  limits (0.5 at mid-range);
* ``β`` (eq. 6.2, L2288): ``β_i = arccos |e_iᵀ e_t|`` in ``[0, π/2]``, the angle between joint
  axis ``e_i`` and the tool axis ``e_t``;
* ``ω_mom`` (eq. 4.4) at the current posture (SI units, see :mod:`twa_pin.model.kinematics`).

For the adapted joints (joints 4–6 of a 6R arm, L2298), with ``r_i = β_i / β_th``:

* eq. 6.9:  ``a_i = q (2 − r_i²) / (2 δ_i)``
* eq. 6.10: ``b_i = m (1 − r_i²) / exp(2 ω_mom)``
* eq. 6.11: ``f_i = l (1 − r_i²) / exp(2 δ_i)``
* eq. 6.12: ``g_i = s (1 − r_i²) / exp(2 ω_mom)``

when ``β_i ≤ β_th``; otherwise ``a_i = b_i = 0.01`` (L2350) and ``f_i = g_i = 0``. The other
joints keep ``a_i = b_i = 0.01``, ``f_i = g_i = 0`` (L2341, L2352). Then (eqs 6.7–6.8)

    w = a + c_joint f,        k = b + c_sing g,

with the damping scalars ``c_joint``, ``c_sing`` 0 by default (eqs 6.13–6.14). Eq. 6.4: when
a joint among the first three is the one nearest its limits, ``δ_min = min_i δ_i`` (eq. 6.5)
replaces ``δ_i`` in eqs 6.9 and 6.11.

Coefficients (:class:`DynamicParams`): ``q = 0.01`` rad, ``m = 0.25`` (L2350), ``l = s = 1``
(L2361); ``β_th`` is not printed: the default 75° is above 60° so that the 60° tool of §6.3
adapts joints 4–6 (SPEC §2; at exactly ``β_i = β_th`` the factor ``1 − r_i²`` is 0).

Beyond the thesis, so the weights stay finite and admissible (``follow_path`` accepts only
weights ``≥ 0``): ``δ`` is floored at ``delta_floor`` in eqs 6.9/6.11 (at or past a limit eq.
6.9 is infinite or negative), and ``w``, ``k`` are floored at ``w_floor``, ``k_floor``. The
floor matters for Test C: with ``m = 0.25``, ``s = 1`` and ``c_sing = −0.5`` eq. 6.8 gives
``k_i = −0.25 (1 − r_i²)/exp(2ω_mom) < 0``; by default it is clipped to 0, i.e. ``c_sing ≤
−0.25`` switches the singularity term of the adapted joints off; ``k_floor = -inf`` keeps the
negative ``k`` of eq. 6.8 as printed.

Algorithm 6.1 (L2399–L2409, :func:`dynamic_adapt`): run TWA with ``c_joint = c_sing = 0``;
if the trajectory meets the requirements (:class:`Requirements`) stop; else find the
**critical instant** (the worst point of the first failing requirement), change ``c_joint``
or ``c_sing`` on the adaptation window ``[t − t1, t + t2]`` around it (10–20 % of the path,
L2396) by the principles of L2391–L2393 — increase ``c_joint`` to shrink the joint motion
(limits), increase ``c_sing`` to move away from singularity, reduce ``c_sing`` (then
``c_joint``) to lower the joint velocities — and run again.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ..display import fmt, html_table, text_headline
from ..errors import InputError, UnreachablePoint
from ..model.kinematics import indices_from_sigma, tcp_kinematics
from ..model.robot import Robot
from ..twa.fast import compiled_runs
from ..twa.result import Result
from .task import AdaptTask

__all__ = [
    "DEFAULT_BETA_TH",
    "DynamicAdaptation",
    "DynamicParams",
    "Requirements",
    "Round",
    "WeightsAdapter",
    "adapting_functions",
    "beta_angles",
    "delta_distances",
    "dynamic_adapt",
    "dynamic_weights",
]

#: Default threshold angle β_th [rad] (not printed; SPEC §2: > 60° for the §6.3 tool).
DEFAULT_BETA_TH = math.radians(75.0)


@dataclass(frozen=True)
class DynamicParams:
    """Coefficients of eqs 6.7–6.12.

    Attributes:
        q: eq. 6.9 coefficient [rad] (0.01, L2350).
        m: eq. 6.10 coefficient [1] (0.25, L2350).
        l: eq. 6.11 coefficient [1] (1, L2361).
        s: eq. 6.12 coefficient [1] (1, L2361).
        beta_th: threshold angle β_th [rad] (:data:`DEFAULT_BETA_TH`, SPEC §2).
        default: value of ``a_i``, ``b_i`` for joints not adapted (0.01, L2341, L2350).
        adapt_joints: 1-based joints adapted by eqs 6.9–6.12; ``None``: the last three
            (joints 4–6 of a 6R arm, L2298).
        delta_min_rule: apply eq. 6.4 (``δ_min`` when one of the other joints is nearest
            its limits).
        delta_floor: smallest ``δ`` used in eqs 6.9 / 6.11 (beyond the thesis, keeps
            ``a`` finite and positive at or past a limit).
        w_floor: smallest ``w_i`` (beyond the thesis).
        k_floor: smallest ``k_i`` (beyond the thesis; eq. 6.8 with ``c_sing < −m/s`` is
            negative); ``-inf``: no floor, eq. 6.8 as printed (a negative ``k_i`` pushes the
            posture away from the latched θ_Ts of eq. 4.9).
    """

    q: float = 0.01
    m: float = 0.25
    l: float = 1.0
    s: float = 1.0
    beta_th: float = DEFAULT_BETA_TH
    default: float = 0.01
    adapt_joints: tuple[int, ...] | None = None
    delta_min_rule: bool = True
    delta_floor: float = 1e-3
    w_floor: float = 1e-6
    k_floor: float = 0.0

    def check(self) -> DynamicParams:
        """Validate; :class:`InputError` names the bad coefficient."""
        for name in ("q", "m", "l", "s", "default", "delta_floor"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"dynamic adaptation: {name} must be > 0, got {v!r}")
        if not 0 < self.beta_th <= math.pi / 2 + 1e-12:
            raise InputError(f"beta_th must be in (0, pi/2] rad, got {self.beta_th}")
        if not self.w_floor >= 0 or math.isnan(self.k_floor) or self.k_floor == math.inf:
            raise InputError("w_floor must be >= 0 and k_floor a number or -inf")
        return self

    def joints(self, n: int) -> np.ndarray:
        """Boolean mask ``(n,)`` of the adapted joints."""
        mask = np.zeros(n, dtype=bool)
        if self.adapt_joints is None:
            mask[max(0, n - 3) :] = True
        else:
            for j in self.adapt_joints:
                if not 1 <= int(j) <= n:
                    raise InputError(f"adapt_joints: joint {j} is not in 1..{n}")
                mask[int(j) - 1] = True
        return mask


def delta_distances(q: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> np.ndarray:
    """``δ`` of eq. 6.1 (SPEC §2): distance to the nearer limit over the range, ``(n,)``;
    ``≥ 0`` inside the limits, 0.5 at mid-range, negative outside."""
    q, lo, hi = (np.asarray(x, dtype=float) for x in (q, lower, upper))
    span = np.where(hi > lo, hi - lo, np.inf)
    return np.minimum(q - lo, hi - q) / span


def beta_angles(axes: ArrayLike, e_t: ArrayLike) -> np.ndarray:
    """``β_i = arccos |e_iᵀ e_t|`` of eq. 6.2, in ``[0, π/2]`` [rad], ``(n,)``.

    Args:
        axes: joint axes ``e_i`` in the base frame, shape ``(n, 3)`` (any length: normalised;
            a zero row — a prismatic joint — gives π/2).
        e_t: tool axis, shape ``(3,)``.
    """
    axes = np.atleast_2d(np.asarray(axes, dtype=float))
    e = np.asarray(e_t, dtype=float)
    e = e / np.linalg.norm(e)
    norms = np.linalg.norm(axes, axis=1)
    cos = np.where(norms > 0, np.abs(axes @ e) / np.where(norms > 0, norms, 1.0), 0.0)
    return np.arccos(np.clip(cos, 0.0, 1.0))


def adapting_functions(
    delta: ArrayLike, beta: ArrayLike, mom: float, params: DynamicParams | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``a, b, f, g`` of eqs 6.9–6.12 (with the defaults of L2341/L2350/L2352), each ``(n,)``.

    Args:
        delta: ``δ`` of eq. 6.1, ``(n,)``.
        beta: ``β`` of eq. 6.2, ``(n,)`` [rad].
        mom: ``ω_mom`` at the current posture.
        params: :class:`DynamicParams`.
    """
    p = (params or DynamicParams()).check()
    delta = np.asarray(delta, dtype=float)
    beta = np.asarray(beta, dtype=float)
    n = delta.size
    mask = p.joints(n)
    d_used = delta.copy()
    if p.delta_min_rule and n and not np.any(mask[np.argmin(delta)]):
        d_used[mask] = float(np.min(delta))  # eq. 6.4–6.5
    d_used = np.maximum(d_used, p.delta_floor)
    active = mask & (beta <= p.beta_th)
    r2 = (beta / p.beta_th) ** 2
    e_mom = math.exp(2.0 * float(mom)) if math.isfinite(mom) else math.inf
    a = np.full(n, p.default)
    b = np.full(n, p.default)
    f = np.zeros(n)
    g = np.zeros(n)
    a[active] = p.q * (2.0 - r2[active]) / (2.0 * d_used[active])
    b[active] = p.m * (1.0 - r2[active]) / e_mom
    f[active] = p.l * (1.0 - r2[active]) / np.exp(2.0 * d_used[active])
    g[active] = p.s * (1.0 - r2[active]) / e_mom
    return a, b, f, g


def dynamic_weights(
    delta: ArrayLike,
    beta: ArrayLike,
    mom: float,
    c_joint: float = 0.0,
    c_sing: float = 0.0,
    params: DynamicParams | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``w = a + c_joint f`` and ``k = b + c_sing g`` (eqs 6.7–6.8), floored (see module doc);
    each ``(n,)``."""
    p = (params or DynamicParams()).check()
    a, b, f, g = adapting_functions(delta, beta, mom, p)
    w = np.maximum(a + float(c_joint) * f, p.w_floor)
    k = np.maximum(b + float(c_sing) * g, p.k_floor)
    return w, k


class WeightsAdapter:
    """The ``weights_fn`` of :func:`twa_pin.twa.follow.follow_path` that evaluates eqs 6.1–6.12
    at every path point (from the posture at the start of the point).

    Attributes:
        robot: the robot (its TCP frame is the tool; ``robot.data`` is overwritten).
        params: :class:`DynamicParams`.
        c_joint: ``c_joint`` per path point ``(N,)``.
        c_sing: ``c_sing`` per path point ``(N,)``.
        records: per point evaluated, ``(i, δ, β, ω_mom, a, b, f, g)``.
    """

    def __init__(
        self,
        robot: Robot,
        n_points: int,
        params: DynamicParams | None = None,
        c_joint: ArrayLike | float = 0.0,
        c_sing: ArrayLike | float = 0.0,
    ):
        self.robot = robot
        self.params = (params or DynamicParams()).check()
        self.c_joint = np.broadcast_to(np.asarray(c_joint, dtype=float), (n_points,)).copy()
        self.c_sing = np.broadcast_to(np.asarray(c_sing, dtype=float), (n_points,)).copy()
        self.records: list[tuple] = []

    def inputs(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """``(δ, β, ω_mom)`` at posture ``q`` (eqs 6.1, 6.2, 4.4)."""
        pose, jac = tcp_kinematics(self.robot, q)
        e_t = pose.rotation[:, 2]
        axes = jac[3:, :].T.copy()  # angular columns = joint axes (revolute), base frame
        beta = beta_angles(axes, e_t)
        mom = indices_from_sigma(np.linalg.svd(jac, compute_uv=False)).mom
        return delta_distances(q, self.robot.lower, self.robot.upper), beta, float(mom)

    def __call__(self, i: int, q, ps, w_i, k_i):
        delta, beta, mom = self.inputs(np.asarray(q, dtype=float))
        a, b, f, g = adapting_functions(delta, beta, mom, self.params)
        p = self.params
        w = np.maximum(a + self.c_joint[i] * f, p.w_floor)
        k = np.maximum(b + self.c_sing[i] * g, p.k_floor)
        self.records.append((i, delta, beta, mom, a, b, f, g))
        return w, k

    def beta_profile(self) -> np.ndarray:
        """β along the run, ``(N, n)`` [rad]."""
        return np.array([r[2] for r in self.records])


@dataclass(frozen=True)
class Requirements:
    """What a trajectory must meet to end Algorithm 6.1 (the thesis's "task requirements",
    not quantified: defaults chosen here and documented).

    Attributes:
        within_limits: every joint inside its limits.
        max_ps: largest admissible ω_ps (``None``: not checked); default 20 ≈ Test III's
            20.2 (Table 4.1).
        max_speed: largest admissible joint speed [rad/s] (``None``: not checked); default
            45 deg/s, between Test C's 27 deg/s (accepted) and Test B's 74–102 deg/s
            (refused, L2431).
    """

    within_limits: bool = True
    max_ps: float | None = 20.0
    max_speed: float | None = math.radians(45.0)


@dataclass
class Round:
    """One TWA run of Algorithm 6.1.

    Attributes:
        number: 0 for the run with ``c_joint = c_sing = 0`` (Test B).
        problem: the failing requirement found on this run (``None``: all met): ``"limits"``,
            ``"singularity"`` or ``"speed"``.
        critical_index: the critical instant (point index) or ``None``.
        critical_time: its time [s] or ``None``.
        window: ``(i1, i2)`` point indices of the adaptation window applied *after* this run.
        change: ``{"c_joint": Δ, "c_sing": Δ}`` applied on the window after this run.
        metrics: ``Result.metrics()`` of the run (or of the part solved).
        complete: whether the whole path was solved.
    """

    number: int
    problem: str | None
    critical_index: int | None
    critical_time: float | None
    window: tuple[int, int] | None
    change: dict
    metrics: dict
    complete: bool = True


@dataclass
class DynamicAdaptation:
    """Outcome of :func:`dynamic_adapt`.

    Attributes:
        result: the chosen trajectory (the first meeting the requirements, else the best).
        c_joint: ``c_joint`` profile of that run, ``(N,)``.
        c_sing: ``c_sing`` profile of that run, ``(N,)``.
        rounds: every run, in order.
        chosen: index of the chosen round.
        met: whether the chosen run meets the requirements.
        params: the coefficients used.
        requirements: the requirements.
        interrupted: stopped by ``KeyboardInterrupt`` (best so far kept).
        message: one line on how it ended.
        initial: the run with ``c_joint = c_sing = 0`` (Test B), if completed.
    """

    result: Result | None
    c_joint: np.ndarray
    c_sing: np.ndarray
    rounds: list[Round] = field(default_factory=list)
    chosen: int = 0
    met: bool = False
    params: DynamicParams = field(default_factory=DynamicParams)
    requirements: Requirements = field(default_factory=Requirements)
    interrupted: bool = False
    message: str = ""
    initial: Result | None = None

    def __repr__(self) -> str:
        return text_headline(
            "DynamicAdaptation",
            "(Algorithm 6.1)",
            [
                ("met", fmt(self.met)),
                ("rounds", str(len(self.rounds))),
                ("chosen", str(self.chosen)),
                ("message", self.message or "—"),
            ],
        )

    def _repr_html_(self) -> str:
        """Every round of Algorithm 6.1 (problem found, window, indices), then the chosen
        trajectory's headline table."""
        rows = []
        for r in self.rounds:
            m = r.metrics
            rows.append(
                (
                    str(r.number) + (" ✔" if r.number == self.chosen else ""),
                    r.problem or "none",
                    fmt(r.critical_time),
                    "—" if r.window is None else f"{r.window[0]}–{r.window[1]}",
                    fmt(m.get("within_limits")),
                    fmt(m.get("min_omega_mom")),
                    fmt(m.get("max_omega_ps")),
                    fmt(m.get("max_joint_speed")),
                )
            )
        head = [
            "round",
            "problem",
            "critical t [s]",
            "window (points)",
            "within limits",
            "min ω_mom",
            "max ω_ps",
            "max joint speed [rad/s]",
        ]
        caption = f"twa_pin DynamicAdaptation (Algorithm 6.1): {self.message}"
        out = html_table(rows, header=head, caption=caption)
        return out + (self.result._repr_html_() if self.result is not None else "")

    def profile_csv(self) -> str:
        """The weight profile of the chosen run as CSV: ``t, w1..wn, k1..kn, c_joint, c_sing``."""
        r = self.result
        if r is None:
            return ""
        n = r.q.shape[1]
        head = ["t"] + [f"w{i + 1}" for i in range(n)] + [f"k{i + 1}" for i in range(n)]
        rows = [",".join(head + ["c_joint", "c_sing"])]
        for i in range(len(r)):
            vals = [r.t[i], *r.weights[i], *r.kweights[i], self.c_joint[i], self.c_sing[i]]
            rows.append(",".join(repr(float(v)) for v in vals))
        return "\n".join(rows) + "\n"

    def as_dict(self) -> dict:
        """JSON-ready summary."""
        p = asdict(self.params)
        p["beta_th_deg"] = math.degrees(self.params.beta_th)
        req = asdict(self.requirements)
        return {
            "mode": "dynamic",
            "met": self.met,
            "chosen_round": self.chosen,
            "params": p,
            "requirements": req,
            "rounds": [
                {
                    "number": r.number,
                    "problem": r.problem,
                    "critical_index": r.critical_index,
                    "critical_time": r.critical_time,
                    "window": None if r.window is None else list(r.window),
                    "change": r.change,
                    "complete": r.complete,
                    "within_limits": r.metrics.get("within_limits"),
                    "max_omega_ps": r.metrics.get("max_omega_ps"),
                    "min_omega_mom": r.metrics.get("min_omega_mom"),
                    "max_joint_speed": r.metrics.get("max_joint_speed"),
                }
                for r in self.rounds
            ],
            "interrupted": self.interrupted,
            "message": self.message,
        }


def _problem(result: Result, req: Requirements, complete: bool) -> tuple[str | None, int | None]:
    """The first failing requirement of a run and its critical instant (point index)."""
    if not complete:
        return "limits", max(0, len(result) - 1)
    if req.within_limits:
        d = result.distance_to_limits()  # > 0 inside
        if np.min(d) < 0:
            return "limits", int(np.argmin(np.min(d, axis=1)))
    if req.max_ps is not None:
        ps = np.where(np.isfinite(result.ps), result.ps, 1e12)
        if np.max(ps) > req.max_ps:
            return "singularity", int(np.argmax(ps))
    if req.max_speed is not None and len(result) > 1:
        qd = np.abs(result.qd)
        if np.max(qd) > req.max_speed:
            return "speed", int(np.argmax(np.max(qd, axis=1)))
    return None, None


def _badness(result: Result | None, req: Requirements, complete: bool) -> tuple:
    """Sort key of a run: incomplete last, then out-of-limit depth, then the excess of ω_ps
    and of the speed over their bounds (relative)."""
    if result is None or len(result) == 0:
        return (2, 0.0, 0.0)
    if not complete:
        return (1, -len(result), 0.0)
    out = max(0.0, -float(np.min(result.distance_to_limits())))
    ex = 0.0
    if req.max_ps is not None:
        ex += max(0.0, float(np.max(result.ps)) / req.max_ps - 1.0)
    if req.max_speed is not None and len(result) > 1:
        ex += max(0.0, float(np.max(np.abs(result.qd))) / req.max_speed - 1.0)
    return (0, out, ex)


@compiled_runs()
def dynamic_adapt(
    task: AdaptTask,
    *,
    params: DynamicParams | None = None,
    requirements: Requirements | None = None,
    window: float = 0.2,
    step_joint: float = 0.05,
    step_sing: float = 0.25,
    c_joint: ArrayLike | float = 0.0,
    c_sing: ArrayLike | float = 0.0,
    max_rounds: int = 6,
    progress: bool = False,
) -> DynamicAdaptation:
    """Algorithm 6.1: dynamic adaptation of ``w`` and ``k`` along ``task.path``.

    Args:
        task: the task (robot, path, start posture; ``w0``/``k0`` are not used: eqs 6.7–6.8
            give the weights at every point).
        params: :class:`DynamicParams` (coefficients of eqs 6.9–6.12, β_th).
        requirements: :class:`Requirements` that end the adaptation.
        window: adaptation window ``t2 + t1`` as a share of the path duration, centred on the
            critical instant (L2396: 10–20 % of the total time).
        step_joint: change of ``c_joint`` per adaptation (``+`` for limits, ``−`` for speed
            once ``c_sing`` no longer lowers ``k``).
        step_sing: change of ``c_sing`` per adaptation (``+`` for singularity, ``−`` for
            speed; Test C reached ``c_sing = −0.5`` "after several times of adaption").
        c_joint: starting ``c_joint`` (scalar or ``(N,)``; default 0, eq. 6.13).
        c_sing: starting ``c_sing`` (scalar or ``(N,)``; default 0, eq. 6.14).
        max_rounds: most TWA runs (including the first).
        progress: a tqdm bar of the runs on stderr (only when it is a terminal).

    Returns:
        A :class:`DynamicAdaptation`; on ``KeyboardInterrupt``, the best run so far, marked
        ``interrupted``.
    """
    p = (params or DynamicParams()).check()
    req = requirements or Requirements()
    if not 0.0 < window <= 1.0:
        raise InputError(f"window must be a share of the path in (0, 1], got {window}")
    task.ready()
    path = task.path
    n_pts = len(path)
    cj = np.broadcast_to(np.asarray(c_joint, dtype=float), (n_pts,)).copy()
    cs = np.broadcast_to(np.asarray(c_sing, dtype=float), (n_pts,)).copy()
    rounds: list[Round] = []
    runs: list[tuple[Result | None, bool, np.ndarray, np.ndarray]] = []
    interrupted = False
    message = ""
    # below this c_sing no longer lowers k (the floor at 0); without a floor it always does
    kmin = {"c_sing": -p.m / p.s if p.k_floor >= 0 else -math.inf}
    import sys

    from tqdm import tqdm

    shown = bool(progress) and hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
    bar = tqdm(total=int(max_rounds), desc="dynamic adaptation", unit="run", disable=not shown)
    try:
        for number in range(int(max_rounds)):
            adapter = WeightsAdapter(task.robot, n_pts, p, cj, cs)
            try:
                res = task.run(task.w0, task.k0, weights_fn=adapter)
                complete = True
            except UnreachablePoint as exc:
                res, complete = exc.partial, False
            runs.append((res, complete, cj.copy(), cs.copy()))
            bar.update()
            metrics = res.metrics() if res is not None and len(res) else {}
            problem, idx = (
                _problem(res, req, complete) if res is not None and len(res) else ("limits", 0)
            )
            rnd = Round(number, problem, idx, None if idx is None else float(path.t[idx]),
                        None, {}, metrics, complete)  # fmt: skip
            rounds.append(rnd)
            if problem is None:
                message = f"requirements met after {number + 1} runs"
                break
            if number + 1 >= max_rounds:
                message = f"requirements not met after {max_rounds} runs ({problem})"
                break
            t_c = path.t[idx]
            half = 0.5 * window * path.duration
            i1 = int(np.searchsorted(path.t, t_c - half, side="left"))
            i2 = int(np.searchsorted(path.t, t_c + half, side="right")) - 1
            sl = slice(i1, i2 + 1)
            change = {"c_joint": 0.0, "c_sing": 0.0}
            if problem == "limits":
                change["c_joint"] = step_joint
            elif problem == "singularity":
                change["c_sing"] = step_sing
            elif float(np.min(cs[sl])) > kmin["c_sing"]:
                change["c_sing"] = -step_sing
            else:
                change["c_joint"] = -step_joint
            cj[sl] += change["c_joint"]
            cs[sl] += change["c_sing"]
            rnd.window, rnd.change = (i1, i2), change
    except KeyboardInterrupt:
        interrupted = True
        message = f"interrupted after {len(runs)} completed runs: the best run so far is kept"
    finally:
        bar.close()
    if not runs:
        return DynamicAdaptation(None, cj, cs, rounds, 0, False, p, req, interrupted,
                                 message or "interrupted before the first run")  # fmt: skip
    met = [i for i, r in enumerate(rounds) if r.problem is None]
    if met:
        chosen = met[0]
    else:
        chosen = min(range(len(runs)), key=lambda i: (_badness(runs[i][0], req, runs[i][1]), i))
    res, complete, cj_c, cs_c = runs[chosen]
    return DynamicAdaptation(
        result=res,
        c_joint=cj_c,
        c_sing=cs_c,
        rounds=rounds,
        chosen=chosen,
        met=bool(met),
        params=p,
        requirements=req,
        interrupted=interrupted,
        message=message,
        initial=runs[0][0] if runs[0][1] else None,
    )
