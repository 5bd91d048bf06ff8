"""Continuous refinement of a global plan's spin ψ: banded Gauss–Newton (beyond the thesis).

The global planner (:func:`twa_pin.planning.planner.plan_global`) picks one IK rung per path
point on a ψ grid (5° by default). Its ψ therefore moves in grid steps, and — the grid being
attached to the path's tangent frame ``R_path`` — a plan that keeps ψ constant turns the tool
with the tangent: on a closed weld joint 6 winds by 2π per turn. This module keeps the plan's
**branch sequence** (which closed-form IK solution, which 2π copy) and optimises the spin
``ψ = (ψ_0 … ψ_{N−1})`` continuously.

Posture of point ``i`` at spin ψ_i (the task is met exactly, position and tool axis)::

    q_i(ψ_i) = IK_b_i( [R_path(i)·Rz(ψ_i), p(i)] )            (b_i: the plan's branch)

and its derivative, from the TCP Jacobian ``J`` (rows ``[v; ω]``, ``LOCAL_WORLD_ALIGNED`` at
the TCP, base axes)::

    g_i = dq_i/dψ_i = J(q_i)⁻¹ [0; e_i]   [rad/rad]           (e_i: tool axis, base frame)

(spinning the target frame about its own z axis is the TCP twist ``v = 0, ω = e``).

Objective (time integrals, units rad²/s; ``Δt_i = t_{i+1} − t_i`` [s], ``τ_i`` the point's
share of the time, half of each adjacent ``Δt``)::

    E(ψ) = ½ Σ_i Σ_j c_j (q_{i+1,j} − q_{i,j})² / Δt_i                  joint speed²
         + Σ_i τ_i · ½ Σ_j w_j (q_{i,j} − θ̄_j)²                        eq. (3.31) potential
         + μ Σ_i τ_i Σ_j φ(d_{i,j} / r_j)                                limit barrier
         + ν Σ_i τ_i ½ (ω_ps(q_i) − ω_o)₊²                               singularity

with ``c`` the joint-speed weights, ``w`` [1/s²] the weights of the thesis's joint-limit term
(``h_J = diag(w)(θ̄ − θ)`` is minus the gradient of the second line, eq. 3.31), θ̄ the
mid-range, ``d`` the distance to the nearer limit, ``r`` the joint's range and
``φ(x) = (m − x)²/x`` for ``x < m`` (else 0): zero and flat at ``x = m``, infinite at a limit,
and ω_ps the singularity parameter of eq. (4.6) with the thesis's threshold ω_o = 5 (§4.3.1):
without it the squared-speed optimum on the saddle slides toward the wrist singularity
(ω_ps up to 28, twice TWA's peak).

**Step.** Gauss–Newton on ψ with the chain rule ``∂E/∂ψ_i = g_iᵀ ∂E/∂q_i``. The speed term
couples only neighbours, so its Gauss–Newton Hessian is **tridiagonal**::

    H_ii     = Σ_j g_ij² [ c_j (1/Δt_{i−1} + 1/Δt_i) + τ_i (w_j + μ φ''_ij / r_j²) ]
    H_i,i+1  = −Σ_j c_j g_ij g_{i+1,j} / Δt_i

plus, for the singularity term, ``ν τ_i (dω_ps/dψ_i)²`` on the diagonal (``dω_ps/dψ`` by a
central difference along ``g``), and ``(H + λ I) δ = −∇E`` is solved in O(N)
(:func:`scipy.linalg.solveh_banded`). A gradient step — even scaled by the diagonal —
moves each ψ_i by its local gradient only; the banded solve moves a whole stretch of the path
together (the long-wavelength mode that unwinds joint 6 over many turns). On the saddle at
1 cm spacing the banded step converges in 20 iterations; the same loop with the diagonal
alone is still 34% higher in ``E`` after 200, joint 6 still wound (range 9.8 rad vs 5.0).

**Line search.** Every ψ_i moves at most ``max_step`` per iteration; a refused trial raises the
Levenberg λ fourfold (a shorter, more gradient-like step), an accepted one lowers it threefold;
a trial is accepted when ``E`` decreases. Every trial posture is recomputed by IK on the
point's branch (2π copy nearest the linear prediction ``q_i + g_i δ_i``); a point keeps its
previous ψ for that trial if its IK fails, if it leaves the prediction by more than
``branch_tol`` (a wrist flip or another branch change), or if its distance to the limits would
fall below ``floor = keep_fraction · (the plan's smallest distance to the limits)``. A trial is
refused as a whole if it raises the largest ratio of a joint step to its speed-limit step bound
above ``max(1, the current ratio)``, or (``keep_peak_speed``) the largest joint speed above the
plan's. Where the plan switches branch between two points (a joint step above ``branch_tol``
and a change of closed-form branch: a reconfiguration the speed bounds allowed), both points
are held: the jump stays the plan's. Every accepted posture is thus within the limits, on its
branch, and the plan's clearance to the limits is kept to ``keep_fraction`` of its value.

**Ends and seams.** Both ends are free (the spin may relax at the start and at the end)
unless ``fix_first`` is set (the user gave ``q0``: then ψ_0 is held). A closed path (its last
point equal to its first, or several turns back to back) is refined as the open sequence of
points it is: the robot runs it once, from its first point to its last, so nothing couples
the last posture to the first and the winding can relax turn after turn.

**Arms.** Six-joint arms with a closed-form IK (:func:`twa_pin.model.ik.supports_analytic_ik`)
use it (vectorised over the path); other six-joint arms use a Newton corrector on the full
TCP pose started at the linear prediction (per point, slower). Arms with ``n ≠ 6`` are not
refined (:class:`RefineStats` ``reason`` says so).
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import InputError
from ..model.ik import (
    analytic_ik_batch,
    singularity_indices_batch,
    supports_analytic_ik,
    tcp_jacobian_batch,
)
from ..model.kinematics import singularity_indices, tcp_kinematics
from ..model.robot import Robot
from ..paths.toolpath import ToolPath
from ..twa.secondary import DEFAULT_OMEGA_O

__all__ = [
    "RefineStats",
    "RefinedSpin",
    "refine_spin",
    "spin_derivative",
    "spin_objective",
]

TWO_PI = 2.0 * math.pi


class RefineStats(NamedTuple):
    """What :func:`refine_spin` did.

    Attributes:
        iterations: Gauss–Newton iterations run.
        objective_start: ``E`` of the input plan [rad²/s].
        objective_end: ``E`` of the refined plan [rad²/s].
        history: ``E`` after each accepted iteration, starting with ``objective_start``.
        held_points: point-trials that kept their ψ (branch, IK or limit-floor check), summed
            over accepted trials.
        time: wall time [s].
        reason: why it stopped (``"converged"``, ``"max_iter"``, ``"no decrease"``, or why it
            did not run).
    """

    iterations: int
    objective_start: float
    objective_end: float
    history: list
    held_points: int
    time: float
    reason: str


class RefinedSpin(NamedTuple):
    """Output of :func:`refine_spin`.

    Attributes:
        q: refined joint positions, shape ``(N, n)`` [rad].
        psi: refined spin about the tool axis, relative to ``R_path``, shape ``(N,)`` [rad]
            (continuous, not wrapped).
        stats: :class:`RefineStats`.
    """

    q: np.ndarray
    psi: np.ndarray
    stats: RefineStats


# --------------------------------------------------------------------------- kinematics


def _frames(rot: np.ndarray, p: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Target TCP poses ``[R_path(i)·Rz(ψ_i), p(i)]``, shape ``(N, 4, 4)``, base frame [m]."""
    c, s = np.cos(psi)[:, None], np.sin(psi)[:, None]
    out = np.zeros((len(psi), 4, 4))
    out[:, :3, 0] = rot[:, :, 0] * c + rot[:, :, 1] * s
    out[:, :3, 1] = rot[:, :, 1] * c - rot[:, :, 0] * s
    out[:, :3, 2] = rot[:, :, 2]
    out[:, :3, 3] = p
    out[:, 3, 3] = 1.0
    return out


def _nearest_copy(q: np.ndarray, ref: np.ndarray, revolute: np.ndarray) -> np.ndarray:
    """``q`` with each revolute joint moved by a multiple of 2π to be nearest ``ref``."""
    out = q.copy()
    shift = TWO_PI * np.round((ref - q) / TWO_PI)
    out[..., revolute] += shift[..., revolute]
    return out


def spin_derivative(robot: Robot, q: ArrayLike) -> np.ndarray:
    """``g = dq/dψ = J⁻¹ [0; e]``, the joint rates that spin the tool about its own axis.

    Args:
        robot: a six-joint robot.
        q: postures, shape ``(N, 6)`` [rad].

    Returns:
        ``(N, 6)`` [rad/rad]; ``J`` is the TCP Jacobian in ``LOCAL_WORLD_ALIGNED`` (rows
        ``[v; ω]``), ``e`` the TCP z axis in the base frame (SPEC §5). Rows at an exactly
        singular posture are NaN.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if robot.dh is not None:
        poses, jac = tcp_jacobian_batch(robot, q)
        axes = poses[:, :3, 2]
    else:
        jac = np.empty((len(q), 6, robot.n))
        axes = np.empty((len(q), 3))
        for i, qi in enumerate(q):
            pose, jac[i] = tcp_kinematics(robot, qi)
            axes[i] = pose.rotation[:, 2]
    rhs = np.zeros((len(q), 6))
    rhs[:, 3:] = axes
    out = np.full((len(q), robot.n), np.nan)
    ok = np.abs(np.linalg.det(jac)) > 1e-14
    out[ok] = np.linalg.solve(jac[ok], rhs[ok][..., None])[..., 0]
    return out


class _Branches:
    """IK of every point on its fixed branch (closed form where the arm has one)."""

    def __init__(self, robot: Robot, path: ToolPath, q: np.ndarray, psi: np.ndarray):
        self.robot = robot
        self.rot = path.rotations()
        self.p = path.p
        self.analytic = supports_analytic_ik(robot)
        self.labels = None
        if self.analytic:
            sols = analytic_ik_batch(robot, _frames(self.rot, self.p, psi))  # (N, 8, 6)
            d = sols - q[:, None, :]
            rev = robot.revolute
            d[..., rev] = np.remainder(d[..., rev] + math.pi, TWO_PI) - math.pi
            err = np.where(np.isnan(d), np.inf, np.abs(d)).max(axis=2)  # NaN branch: inf
            self.labels = np.argmin(err, axis=1)
            if np.any(err[np.arange(len(q)), self.labels] > 1e-6):
                self.analytic = False  # the plan is not a closed-form rung: follow it numerically

    def solve(self, psi: np.ndarray, pred: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Postures of points ``rows`` at spins ``psi (R,)``, nearest copy to ``pred (R, n)``;
        rows that fail are NaN."""
        if self.analytic:
            sols = analytic_ik_batch(self.robot, _frames(self.rot[rows], self.p[rows], psi))
            q = sols[np.arange(len(rows)), self.labels[rows]]
            return _nearest_copy(q, pred, self.robot.revolute)
        poses = _frames(self.rot[rows], self.p[rows], psi)
        return np.array([_newton(self.robot, T, q) for T, q in zip(poses, pred, strict=True)])


def _newton(robot: Robot, target: np.ndarray, q: np.ndarray, iters: int = 30) -> np.ndarray:
    """Full-pose Newton corrector from ``q``: error ``[p_d − p; R·log3(Rᵀ R_d)]`` in base axes
    (``[v; ω]``, the ``LOCAL_WORLD_ALIGNED`` Jacobian's frame); NaN if not converged."""
    q = q.copy()
    for _ in range(iters):
        pose, jac = tcp_kinematics(robot, q)
        err = np.empty(6)
        err[:3] = target[:3, 3] - pose.translation
        err[3:] = pose.rotation @ pin.log3(pose.rotation.T @ target[:3, :3])
        if np.max(np.abs(err)) < 1e-11:
            return q
        try:
            q = q + np.linalg.solve(jac, err)
        except np.linalg.LinAlgError:
            break
    return np.full_like(q, np.nan)


# --------------------------------------------------------------------------- objective


class _Weights(NamedTuple):
    c: np.ndarray  # joint-speed weights (n,)
    w: np.ndarray  # eq. 3.31 weights (n,) [1/s²]
    mid: np.ndarray  # θ̄ (n,) [rad]
    mu: float  # barrier weight [rad²/s²]
    margin: float  # barrier margin, fraction of the range
    lower: np.ndarray
    upper: np.ndarray
    span: np.ndarray  # ranges (n,), inf where unbounded
    dt: np.ndarray  # (N-1,) [s]
    tau: np.ndarray  # (N,) [s]
    nu: float = 0.0  # singularity weight [rad²/s²]
    omega_o: float = DEFAULT_OMEGA_O  # ω_ps threshold


def _distance(q: np.ndarray, wt: _Weights) -> np.ndarray:
    """Signed distance to the nearer limit, ``(…, n)`` [rad] (> 0 inside)."""
    return np.minimum(q - wt.lower, wt.upper - q)


def _point_terms(q: np.ndarray, wt: _Weights):
    """Per-point energy ``(N,)`` (before τ), gradient and diagonal curvature ``(N, n)``."""
    dev = q - wt.mid
    energy = 0.5 * np.sum(wt.w * dev**2, axis=1)
    grad = wt.w * dev
    curv = np.broadcast_to(wt.w, q.shape).copy()
    if wt.mu > 0:
        finite = np.isfinite(wt.span)
        span = np.where(finite, wt.span, 1.0)
        x = _distance(q, wt) / span
        m = wt.margin
        near = finite & (x < m)
        xs = np.where(near, np.maximum(x, 1e-300), m)
        phi = np.where(near, (m - xs) ** 2 / xs, 0.0)
        dphi = np.where(near, 1.0 - m * m / xs**2, 0.0)  # dφ/dx
        ddphi = np.where(near, 2.0 * m * m / xs**3, 0.0)
        side = np.where(q - wt.lower < wt.upper - q, 1.0, -1.0)  # dd/dq
        energy = energy + wt.mu * np.sum(np.where(x <= 0, np.inf, phi), axis=1)
        grad = grad + wt.mu * dphi * side / span
        curv = curv + wt.mu * ddphi / span**2
    return energy, grad, curv


def singularity_parameter_batch(robot: Robot, q: ArrayLike) -> np.ndarray:
    """ω_ps (eq. 4.6) of the TCP Jacobian at each posture ``q (N, n)``, shape ``(N,)``
    (capped at 1e6, so that an exactly singular posture stays finite)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if robot.dh is not None:
        ps = singularity_indices_batch(tcp_jacobian_batch(robot, q)[1])[2]
    else:
        ps = np.array([singularity_indices(tcp_kinematics(robot, qi)[1]).ps for qi in q])
    return np.minimum(np.nan_to_num(ps, nan=1e6, posinf=1e6), 1e6)


def _singular_energy(ps: np.ndarray, wt: _Weights) -> np.ndarray:
    """``½ (ω_ps − ω_o)₊²`` per point, shape ``(N,)``."""
    return 0.5 * np.maximum(ps - wt.omega_o, 0.0) ** 2


def _objective(q: np.ndarray, wt: _Weights, ps: np.ndarray | None = None) -> float:
    """``E`` [rad²/s]; ``ps (N,)``: ω_ps at ``q``, needed when ``wt.nu > 0``."""
    dq = np.diff(q, axis=0)
    speed = 0.5 * np.sum(wt.c * dq**2 / wt.dt[:, None])
    energy, _, _ = _point_terms(q, wt)
    if wt.nu > 0:
        energy = energy + wt.nu * _singular_energy(ps, wt)
    return float(speed + np.sum(wt.tau * energy))


def _gradient_hessian(q: np.ndarray, g: np.ndarray, wt: _Weights):
    """``∇E (N,)`` and the tridiagonal Gauss–Newton Hessian as ``(diag (N,), off (N−1,))``."""
    vel = wt.c * np.diff(q, axis=0) / wt.dt[:, None]  # (N-1, n): ∂E_speed/∂q_{i+1}
    gq = np.zeros_like(q)
    gq[1:] += vel
    gq[:-1] -= vel
    _, pgrad, pcurv = _point_terms(q, wt)
    gq += wt.tau[:, None] * pgrad
    grad = np.sum(g * gq, axis=1)
    inv = wt.c[None, :] / wt.dt[:, None]  # (N-1, n)
    cq = wt.tau[:, None] * pcurv
    cq[1:] += inv
    cq[:-1] += inv
    diag = np.sum(g**2 * cq, axis=1)
    off = -np.sum(g[:-1] * g[1:] * inv, axis=1)
    return grad, diag, off


def spin_objective(
    robot: Robot,
    path: ToolPath,
    q: ArrayLike,
    *,
    speed_weights: ArrayLike | None = None,
    limit_weights: ArrayLike | float = 1e-3,
    barrier_weight: float = 1e-3,
    barrier_margin: float = 0.05,
    singularity_weight: float = 1e-3,
    omega_o: float = DEFAULT_OMEGA_O,
) -> float:
    """The refinement's objective ``E`` (module docstring) of a joint trajectory [rad²/s].

    Args: as :func:`refine_spin`; ``q`` shape ``(N, n)`` [rad].
    """
    q = np.asarray(q, dtype=float)
    wt = _weights(robot, path, speed_weights, limit_weights, barrier_weight, barrier_margin)
    wt = wt._replace(nu=_nonneg(singularity_weight, "singularity_weight"), omega_o=omega_o)
    return _Problem(robot, wt).energy(q)[0]


def _nonneg(value: float, what: str) -> float:
    value = float(value)
    if not value >= 0:
        raise InputError(f"{what} must be >= 0, got {value}")
    return value


class _Problem:
    """``E``, its gradient and Hessian on ψ, for one robot and one set of weights."""

    def __init__(self, robot: Robot, wt: _Weights):
        self.robot, self.wt = robot, wt

    def ps(self, q: np.ndarray) -> np.ndarray | None:
        return singularity_parameter_batch(self.robot, q) if self.wt.nu > 0 else None

    def energy(self, q: np.ndarray) -> tuple[float, np.ndarray | None]:
        """``(E [rad²/s], ω_ps (N,) or None)``."""
        ps = self.ps(q)
        return _objective(q, self.wt, ps), ps

    def derivatives(self, q: np.ndarray, g: np.ndarray, ps: np.ndarray | None, h: float = 1e-5):
        """``∇E (N,)`` and the Hessian's ``(diag (N,), off (N−1,))``.

        The singularity term's ``dω_ps/dψ`` is a central difference along ``g`` (step ``h``
        [rad], postures ``q ± h g``, no IK); its Gauss–Newton curvature is
        ``ν τ (dω_ps/dψ)²`` where ``ω_ps > ω_o``.
        """
        grad, diag, off = _gradient_hessian(q, g, self.wt)
        if ps is not None:
            wt = self.wt
            dps = (self.ps(q + h * g) - self.ps(q - h * g)) / (2 * h)
            active = ps > wt.omega_o
            dps = np.where(active & np.isfinite(dps), dps, 0.0)
            grad = grad + wt.nu * wt.tau * (ps - wt.omega_o) * dps
            diag = diag + wt.nu * wt.tau * dps**2
        return grad, diag, off


def _weights(robot, path, speed_weights, limit_weights, barrier_weight, barrier_margin):
    n = robot.n
    c = np.broadcast_to(np.asarray(1.0 if speed_weights is None else speed_weights, float), (n,))
    w = np.broadcast_to(np.asarray(limit_weights, dtype=float), (n,))
    if np.any(~(c >= 0)) or np.any(~(w >= 0)) or not barrier_weight >= 0:
        raise InputError("speed_weights, limit_weights and barrier_weight must be >= 0")
    if not 0 < barrier_margin <= 0.5:
        raise InputError(
            f"barrier_margin must be in (0, 0.5] (fraction of a range), got {barrier_margin}"
        )
    dt = np.diff(path.t)
    if np.any(~(dt > 0)):
        raise InputError("the path's time stamps must increase strictly to refine a plan")
    tau = np.zeros(len(path))
    tau[1:] += 0.5 * dt
    tau[:-1] += 0.5 * dt
    lower, upper = robot.lower.astype(float), robot.upper.astype(float)
    span = upper - lower
    mid = np.where(np.isfinite(span), 0.5 * (lower + upper), 0.0)
    return _Weights(
        c, w, mid, float(barrier_weight), float(barrier_margin), lower, upper, span, dt, tau
    )


# --------------------------------------------------------------------------- refinement


def refine_spin(
    robot: Robot,
    path: ToolPath,
    q: ArrayLike,
    psi: ArrayLike,
    *,
    step_bounds: ArrayLike | None = None,
    fix_first: bool = False,
    speed_weights: ArrayLike | None = None,
    limit_weights: ArrayLike | float = 1e-3,
    barrier_weight: float = 1e-3,
    barrier_margin: float = 0.05,
    singularity_weight: float = 1e-3,
    omega_o: float = DEFAULT_OMEGA_O,
    keep_fraction: float = 0.9,
    keep_peak_speed: bool = True,
    max_iter: int = 60,
    tol: float = 1e-6,
    max_step: float = 0.5,
    branch_tol: float = 0.5,
) -> RefinedSpin:
    """Refine a plan's spin ψ continuously, its branch sequence fixed (module docstring).

    Args:
        robot: the robot with its tool (six joints).
        path: the tool path (base frame), ``N`` points, strictly increasing time stamps [s].
        q: the plan's postures, shape ``(N, 6)`` [rad], each an IK solution of
            ``[R_path·Rz(ψ), p]``.
        psi: the plan's spins, shape ``(N,)`` [rad].
        step_bounds: joint-step bounds ``(N−1, n)`` [rad] (:func:`planner.step_bounds`) that
            no accepted trial may exceed by more than the plan does; ``None``: no check.
        fix_first: hold ψ_0 (the user gave the start posture).
        speed_weights: ``c``, weights of the joint-speed term, ``(n,)`` (default ones).
        limit_weights: ``w`` of the eq. (3.31) potential [1/s²], scalar or ``(n,)``.
        barrier_weight: μ of the limit barrier [rad²/s²] (0: none).
        barrier_margin: ``m``, where the barrier starts, as a fraction of each joint's range.
        singularity_weight: ν of the term ``ν Σ τ_i ½ (ω_ps,i − ω_o)₊²`` [rad²/s²] (ω_ps of
            eq. 4.6, in the SI units of the TCP Jacobian; 0: none).
        omega_o: the threshold ω_o of ω_ps above which that term acts (§4.3.1, default 5).
        keep_fraction: no point may come closer to the limits than this fraction of the
            plan's smallest distance to them (when that distance is positive).
        keep_peak_speed: refuse every trial whose largest joint speed (any joint, any step,
            ``|Δq|/Δt``) exceeds the plan's: the squared-speed objective spreads motion but may
            trade many small speeds for one spike (near a wrist singularity, where ``g`` is
            large).
        max_iter: Gauss–Newton iterations at most.
        tol: stop when an iteration lowers ``E`` by less than ``tol · E``.
        max_step: largest change of any ψ_i in one iteration [rad] (trust region).
        branch_tol: largest joint deviation from the linear prediction ``q + g·Δψ`` a trial
            point may show and still count as on its branch [rad].

    Returns:
        :class:`RefinedSpin`; ``stats.reason`` says why it stopped, or why it did not run
        (then ``q`` and ``psi`` are the input's).

    Raises:
        InputError: shapes, weights or time stamps that do not fit.
    """
    start = time.perf_counter()
    q = np.array(q, dtype=float)
    psi = np.array(psi, dtype=float).reshape(-1)
    n_pts = len(path)
    if q.shape != (n_pts, robot.n) or psi.shape != (n_pts,):
        raise InputError(
            f"q {q.shape} and psi {psi.shape} do not fit a path of {n_pts} points "
            f"and {robot.n} joints"
        )
    if not 0 <= keep_fraction <= 1:
        raise InputError(f"keep_fraction must be in [0, 1], got {keep_fraction}")
    wt = _weights(robot, path, speed_weights, limit_weights, barrier_weight, barrier_margin)
    wt = wt._replace(nu=_nonneg(singularity_weight, "singularity_weight"), omega_o=omega_o)
    problem = _Problem(robot, wt)
    e0, ps = problem.energy(q) if n_pts > 1 else (0.0, None)

    def done(reason, it=0, hist=None, held=0):
        stats = RefineStats(
            it,
            e0,
            problem.energy(q)[0] if n_pts > 1 else 0.0,
            hist or [e0],
            held,
            time.perf_counter() - start,
            reason,
        )
        return RefinedSpin(q, psi, stats)

    if robot.n != 6:
        return done(f"not refined: {robot.n} joints (the spin is a 1-D family for 6 only)")
    if n_pts < 2:
        return done("not refined: fewer than 2 points")
    if not np.isfinite(e0):
        return done("not refined: the plan touches a joint limit (the barrier is infinite)")
    bounds = None if step_bounds is None else np.asarray(step_bounds, dtype=float)
    branches = _Branches(robot, path, q, psi)
    # a branch switch (the plan reconfigures between two points, a joint step above
    # branch_tol): both sides are held, the jump stays the plan's
    jump = np.max(np.abs(np.diff(q, axis=0)), axis=1) > branch_tol
    if branches.labels is not None:
        jump &= branches.labels[1:] != branches.labels[:-1]
    held = np.zeros(n_pts, dtype=bool)
    held[:-1] |= jump
    held[1:] |= jump
    dist0 = float(_distance(q, wt).min())
    floor = keep_fraction * dist0 if dist0 > 0 else dist0

    def speed_ratio(qq):
        """Largest joint step over its bound, and the largest joint speed [rad/s]."""
        steps = np.abs(np.diff(qq, axis=0))
        peak = float(np.max(steps / wt.dt[:, None]))
        if bounds is None:
            return 0.0, peak
        with np.errstate(divide="ignore", invalid="ignore"):
            r = steps / bounds
        return float(np.nanmax(np.where(np.isfinite(r), r, 0.0))), peak

    energy, history, held_total, lam = e0, [e0], 0, None
    ratio, peak0 = speed_ratio(q)
    peak_cap = peak0 if keep_peak_speed else math.inf
    reason, it = "max_iter", 0
    for it in range(1, max_iter + 1):  # noqa: B007
        g = spin_derivative(robot, q)
        bad = ~np.all(np.isfinite(g), axis=1)
        g[bad] = 0.0
        grad, diag, off = problem.derivatives(q, g, ps)
        d_now = _distance(q, wt).min(axis=1)
        movable = ~bad & ~held
        if fix_first:
            movable[0] = False
        grad[~movable] = 0.0
        if lam is None:
            lam = 1e-6 * max(float(np.mean(diag)), 1e-12)
        accepted = False
        for _ in range(12):
            delta = _banded_step(diag, off, grad, lam, movable)
            big = np.max(np.abs(delta))
            if big > max_step:
                delta *= max_step / big
            trial_psi = psi + delta
            pred = q + g * delta[:, None]
            rows = np.flatnonzero(movable & (delta != 0))
            trial_q = q.copy()
            if rows.size:
                trial_q[rows] = branches.solve(trial_psi[rows], pred[rows], rows)
            dev = np.max(np.abs(trial_q - pred), axis=1)
            dmin = _distance(trial_q, wt).min(axis=1)
            hold = (delta != 0) & ~(np.isfinite(dev) & (dev <= branch_tol))
            hold |= ~np.all(np.isfinite(trial_q), axis=1)
            hold |= dmin < np.minimum(floor, d_now)
            trial_q[hold] = q[hold]
            trial_psi[hold] = psi[hold]
            new_energy, new_ps = problem.energy(trial_q)
            new_ratio, new_peak = speed_ratio(trial_q)
            if (
                new_energy < energy
                and new_ratio <= max(1.0, ratio) + 1e-12
                and new_peak <= peak_cap * (1 + 1e-12)
            ):
                accepted = True
                break
            lam *= 4.0
        if not accepted:
            reason = "no decrease"
            it -= 1
            break
        held_total += int(np.sum(hold & movable))
        drop = energy - new_energy
        q, psi, energy, ratio, ps = trial_q, trial_psi, new_energy, new_ratio, new_ps
        history.append(energy)
        lam = max(lam / 3.0, 1e-15)
        if drop < tol * abs(energy):
            reason = "converged"
            break
    return done(reason, it, history, held_total)


def _banded_step(diag, off, grad, lam, movable):
    """``δ = −(H + λ I)⁻¹ ∇E`` for the tridiagonal ``H``; held points get ``δ = 0``."""
    from scipy.linalg import solveh_banded

    d = diag + lam
    o = off.copy()
    fixed = ~movable
    d[fixed] = 1.0
    o[fixed[:-1] | fixed[1:]] = 0.0
    ab = np.zeros((2, len(d)))
    ab[0, 1:] = o
    ab[1] = d
    delta = -solveh_banded(ab, grad, lower=False, check_finite=False)
    delta[fixed] = 0.0
    return delta
