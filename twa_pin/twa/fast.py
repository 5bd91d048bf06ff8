"""Fused per-point kernels of Algorithm 3.1 for the hot path (issue "Performance").

:func:`twa_pin.twa.follow.follow_path` spends most of its time in numpy's small-array overhead, not
in Pinocchio: a 6×6 ``np.linalg.solve`` or ``np.cross`` costs several times one
``pin.computeFrameJacobian``. This module does the same maths as the reference loop
(:func:`twa_pin.twa.point.solve_point_reference` with :mod:`twa_pin.twa.solvers`) with the algebra
fused, for the cases that dominate the use:

* ``twa`` with the spin-free task (3-D position + 2-D orientation, Table 3.6), ``n = 6``;
* ``rmrc`` (eq. 2.24) and ``augmented`` (eqs 2.76–2.79), ``n = 6``.

What is fused (``[v; ω]`` twists, base axes; ``u`` the unit tool axis):

* ``T t = [Δp; ω − u (uᵀ ω)]`` and ``(1 − T) J h = [0; u (uᵀ (J h)_ω)]`` (Table 3.6, spin-free
  row): no projector matrix, and both redundant parts of eq. (4.10) are multiples of the same
  ``J⁻¹ [0; u]``, so **one LU solve of J with two right-hand sides** ``[T t, (0; u)]`` gives
  ``Δθ = x₁ + (s_J + s_S) x₂`` with ``s = uᵀ J_ω h``;
* the tilt error and its norm with python floats (no ``np.cross``);
* the Jacobian, pose and singular values of the last posture of a point are those of the first
  posture of the next point (same ``q``): they are kept, so each iteration costs **one**
  Pinocchio pass, and the SVD (ω_ps) is taken once per point, or once per posture when a
  singularity weight ``k`` is non-zero.

Safeguards are those of the reference: an LU failure, a non-finite step or an amplification
``‖x‖/‖rhs‖ > 1/eps`` along a right-hand side (σ_min < eps) falls back to the reference step of
that iteration (:func:`twa_pin.twa.point.reference_step`, damped pseudo-inverse), and so does
the antiparallel tool axis of :func:`twa_pin.model.frames.tilt_vector`. The result equals the
reference loop's to rounding (``tests/test_fast.py``: joint trajectories to 1e-10).

Backends of the twa core: ``"numpy"`` (python floats, one Pinocchio pass and one LAPACK
``dgesv`` per iteration through numpy.linalg, always available) and ``"numba"`` (the same arithmetic
compiled, the optional ``fast`` extra: ``pip install numba``), chosen by :func:`choose_backend`:
numba for a run of at least :data:`NUMBA_BREAK_EVEN_POINTS` points (its start-up, the import and
the first cached call, about 0.6 s, costs what about 15 000 points cost more in numpy) and for
every run of a search of many runs (:func:`compiled_runs`: the adaptations, the start search),
numpy for a single short run — so a short ``solve`` does not wait for numba. The choice depends
on the call, never on what ran before in the process; ``TWA_PIN_NUMBA=1`` forces numba,
``TWA_PIN_NUMBA=0`` numpy.

Where a run's time went, and what removed it (issue 15, ``benchmarks/bench_kernel.py``):

* on the calibrated saddle (TCP 0.30 m off joint 6's axis) a point takes about 5 iterations,
  not 2: the redundant spin of every iteration (about 1e-3 rad, applied at every iteration as
  line 9 does) moves the TCP by a second-order ½ s² · 0.3 m ≈ 1e-7 m, the position tolerance,
  so the error stalls at the tolerance until the net redundant step shrinks. That count is
  the algorithm's (SPEC §2: stop at tolerance, the redundant term at every iteration); the
  kernel does not change it;
* with numba, the Pinocchio pass from Python and the dispatch of the compiled core cost more
  than the iteration's arithmetic: for arms that are a serial chain of six revolute joints the
  stretch core evaluates the chain itself (:func:`serial_chain`, in Pinocchio's order of
  operations, pinned to Pinocchio by ``tests/test_fast.py``), one compiled call per 256
  points; ``TWA_PIN_CHAIN=0`` keeps the Pinocchio pass per iteration;
* with a singularity weight, the latch of eq. (4.9) needs ω_ps at every posture: the SVD is
  skipped where Weyl's inequality (``|σᵢ(J) − σᵢ(J₀)| ≤ ‖J − J₀‖_F``, J₀ the last Jacobian whose
  singular values were taken) proves ω_ps < ω_o with the latch off, where the exact value
  would leave it off too; the record of a point still gets its exact singular values.

The kernel talks to the path follower through one typed object,
:class:`twa_pin.twa.point.FollowState` (settings, latch, virtual joint, budget), and covers the
registry entries whose ``fused`` names one of its cores (:data:`twa_pin.twa.solvers.FUSED_CORES`).

Blocks that stay repeated here, each pinned equal to its one home by ``tests/test_fast.py``:
the Weyl bound (python and numba), the tilt error, the stopping rule, the step scaling, h_J and
the amplification guard inside the two twa cores (python floats and numba: a call into the
shared function would cost more than the arithmetic it replaces), and the LU solve written out
in the numba core.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..model.kinematics import LWA
from .iteration import should_stop, step_scale
from .point import (
    FollowState,
    PointRecord,
    carries_secondary,
    record_columns,
    reference_step,
    solve_point_reference,
)
from .secondary import joint_limit_term
from .settings import check_kernel
from .solvers import augmented_step, guard_passes, pinv_apply
from .task_error import orientation_error, task_error, tilt_angle

BACKENDS = ("numpy", "numba")

# status codes of the cores
_STEP = 0  # a step was taken
_STOP = 1  # converged or at the iteration cap: no step
_FALLBACK = 2  # let the reference step do this iteration (damping, antiparallel axis)


def not_applicable(state: FollowState) -> str | None:
    """Why the fused kernel does not cover this run (``None``: it does)."""
    s, robot = state.settings, state.robot
    if robot.model.nq != 6 or robot.model.nv != 6:
        return f"the robot has nq={robot.model.nq}, nv={robot.model.nv} (the kernel needs 6)"
    if s.singularity_task != "thesis":
        return f"singularity_task {s.singularity_task!r} (only the thesis's latch is fused)"
    if state.clearance is not None:
        return "the clearance task is on (its distance queries run in the reference loop)"
    core = state.method.fused
    if core is None:
        return f"method {s.method!r} has no fused kernel"
    if core == "twa" and (state.task.rot_dim, state.task.trans_dim) != (2, 3):
        return f"task {s.task!r} is not the spin-free one (3-D position, 2-D orientation)"
    return None


#: Points of a run from which :func:`choose_backend` takes numba: its start-up (import and
#: first cached call, about 0.6 s CPU) over the per-point saving against numpy (about 40 µs a
#: point on the saddle weld, ``benchmarks/bench_kernel.py``).
NUMBA_BREAK_EVEN_POINTS = 15_000
_COMPILED_RUNS = [0]  # depth of the compiled_runs blocks being run


@contextmanager
def compiled_runs() -> Iterator[None]:
    """Within the block every fused run takes numba when available: for searches of many runs
    (their summed points pay numba's start-up, whatever each run's length). Also a decorator:
    ``@compiled_runs()``."""
    _COMPILED_RUNS[0] += 1
    try:
        yield
    finally:
        _COMPILED_RUNS[0] -= 1


def numba_available() -> bool:
    """Whether the numba backend can be used (installed and not disabled); numba is not
    imported to find out."""
    if os.environ.get("TWA_PIN_NUMBA", "1") == "0":
        return False
    import importlib.util

    return importlib.util.find_spec("numba") is not None


def choose_backend(n_points: int) -> str:
    """``"numba"`` or ``"numpy"`` for a run of ``n_points`` (module docstring): numba when it
    is available and ``TWA_PIN_NUMBA=1``, or the run has at least
    :data:`NUMBA_BREAK_EVEN_POINTS` points, or it is part of a :func:`compiled_runs` search;
    else numpy. The two give the same trajectory to rounding (``tests/test_fast.py``)."""
    if not numba_available():
        return "numpy"
    if (
        os.environ.get("TWA_PIN_NUMBA") == "1"
        or _COMPILED_RUNS[0] > 0
        or n_points >= NUMBA_BREAK_EVEN_POINTS
    ):
        return "numba"
    return "numpy"


def make_kernel(state: FollowState, backend: str | None = None):
    """The fused kernel for ``state``, or ``None`` (the reference loop applies).

    ``state.settings.kernel``: ``"reference"`` → ``None``; ``"auto"`` → the kernel where it
    applies, else ``None``; ``"fast"`` → the kernel, or :class:`InputError` saying why it does
    not apply.

    Args:
        backend: ``"numpy"``, ``"numba"`` or ``None`` (:func:`choose_backend`).
    """
    kernel = check_kernel(state.settings.kernel)
    if kernel == "reference":
        return None
    reason = not_applicable(state)
    if reason is not None:
        if kernel == "fast":
            raise InputError(f"kernel='fast' does not apply: {reason}")
        return None
    if backend is None:
        backend = choose_backend(len(state.path))
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r}; known: {', '.join(BACKENDS)}")
    return FastKernel(state, backend)


def point_solver(state: FollowState, backend: str | None = None):
    """``solve(i, q, w, k) -> PointRecord`` for ``state``: the fused kernel's where it applies
    (:func:`make_kernel`), else :func:`twa_pin.twa.point.solve_point_reference`."""
    kernel = make_kernel(state, backend)
    if kernel is not None:
        return kernel.solve_point
    return lambda i, q, w, k: solve_point_reference(state, i, q, w, k)


# --------------------------------------------------------------------------- twa cores
#
# Both cores have the same signature ``core(J, H, P, q, q_out, flags) -> status``:
#
# * ``J`` ``(6, 6)`` TCP Jacobian ``[v; ω]`` LWA, ``H`` ``(4, 4)`` TCP pose, ``q`` ``(6,)``;
# * ``P`` the parameter / accumulator vector laid out as below (one array, so that a call
#   passes few arguments: numba's dispatch costs per argument);
# * ``flags``: ``MUST_STOP`` (at the iteration cap), ``CAN_CONV`` (the tolerance may stop the
#   point), ``USE_HS`` (``P[HS]`` holds a non-zero h_S), ``ERROR_ONLY`` (stop decision only);
# * on ``_STEP`` the new posture is written to ``q_out`` and the three parts of eq. (4.10)
#   (scaled) are added to ``P[PARTS]``; ``P[EP]``, ``P[EO]`` always receive ‖Δp‖ [m] and the
#   tilt [rad] at ``q``.

TOL_POS, TOL_TILT, EPS, MAX_STEP = 0, 1, 2, 3
MID, W, PD, ED, HS = 4, 10, 16, 19, 22
EP, EO, PARTS = 28, 29, 30
P_SIZE = 33
MUST_STOP, CAN_CONV, USE_HS, ERROR_ONLY = 1, 2, 4, 8


def _solve6(a, b):
    """``np.linalg.solve(a, b)``, or ``None`` on a singular ``a``. numpy.linalg, not scipy's
    LAPACK wrappers (which skip numpy's checks, a third of a 6×6 call): importing scipy.linalg
    costs 0.2–0.4 s, the numpy backend's whole run on a 4000-point path."""
    try:
        return np.linalg.solve(a, b)
    except np.linalg.LinAlgError:
        return None


def _tilt_py(h, pd, ed):
    """The spin-free task error with python floats (:func:`twa_pin.model.frames.tilt_vector`):
    ``(dx, dy, dz, wx, wy, wz, ex, ey, ez, ‖Δp‖, ‖ω‖)`` from the pose ``h`` ``(4, 4)`` and the
    desired point ``pd`` / axis ``ed`` (3 floats each), or ``None`` for antiparallel axes."""
    r0, r1, r2 = h.tolist()[:3]
    ex, ey, ez = r0[2], r1[2], r2[2]
    dx, dy, dz = pd[0] - r0[3], pd[1] - r1[3], pd[2] - r2[3]
    fx, fy, fz = ed
    # tilt: rotation vector of the smallest rotation taking e onto e_d (tilt_vector)
    cx, cy, cz = ey * fz - ez * fy, ez * fx - ex * fz, ex * fy - ey * fx
    sn = math.sqrt(cx * cx + cy * cy + cz * cz)
    cs = ex * fx + ey * fy + ez * fz
    if sn < 1e-15:
        if cs <= 0:  # antiparallel axes: the reference's tilt_vector
            return None
        wx = wy = wz = 0.0
    else:
        f = math.atan2(sn, cs) / sn
        wx, wy, wz = cx * f, cy * f, cz * f
    ep = math.sqrt(dx * dx + dy * dy + dz * dz)
    eo = math.sqrt(wx * wx + wy * wy + wz * wz)
    return dx, dy, dz, wx, wy, wz, ex, ey, ez, ep, eo


def _step_py(j, err, ql, mid, w, hs, eps, max_step):
    """One fused twa step with python floats and one LAPACK ``dgesv`` for the two right-hand
    sides ``[T t, (0; u)]``: ``(q_new (6 floats), ‖x₁‖ s, |s_J| ‖x₂‖ s, |s_S| ‖x₂‖ s)`` with
    ``s`` the step scaling, or ``None`` (the reference step must do it: LU failure, non-finite
    or amplified step). ``hs``: the 6 floats of h_S or ``None``."""
    dx, dy, dz, wx, wy, wz, ex, ey, ez, ep, _ = err
    en = math.sqrt(ex * ex + ey * ey + ez * ez)
    ux, uy, uz = ex / en, ey / en, ez / en
    uw = ux * wx + uy * wy + uz * wz
    tx, ty, tz = wx - ux * uw, wy - uy * uw, wz - uz * uw  # M_ω ω = (1 − u uᵀ) ω
    # s = uᵀ J_ω h for h_J (and h_S): the redundant twists (1 − T) J h are s [0; u]
    # (written out for the six joints: a generator per sum costs more than its arithmetic;
    # the same left-to-right sums)
    (g0, g1, g2, g3, g4, g5), (h0, h1, h2, h3, h4, h5), (k0, k1, k2, k3, k4, k5) = j.tolist()[3:]
    a0, a1, a2 = (
        ux * g0 + uy * h0 + uz * k0,
        ux * g1 + uy * h1 + uz * k1,
        ux * g2 + uy * h2 + uz * k2,
    )
    a3, a4, a5 = (
        ux * g3 + uy * h3 + uz * k3,
        ux * g4 + uy * h4 + uz * k4,
        ux * g5 + uy * h5 + uz * k5,
    )
    q0, q1, q2, q3, q4, q5 = ql
    m0, m1, m2, m3, m4, m5 = mid
    w0, w1, w2, w3, w4, w5 = w
    sj = (
        a0 * (w0 * (m0 - q0))
        + a1 * (w1 * (m1 - q1))
        + a2 * (w2 * (m2 - q2))
        + a3 * (w3 * (m3 - q3))
        + a4 * (w4 * (m4 - q4))
        + a5 * (w5 * (m5 - q5))
    )
    ss = 0.0
    if hs is not None:
        e0, e1, e2, e3, e4, e5 = hs
        ss = a0 * e0 + a1 * e1 + a2 * e2 + a3 * e3 + a4 * e4 + a5 * e5
    rhs = np.array([[dx, 0.0], [dy, 0.0], [dz, 0.0], [tx, ux], [ty, uy], [tz, uz]])
    x = _solve6(j, rhs)
    if x is None:
        return None
    (b0, c0), (b1, c1), (b2, c2), (b3, c3), (b4, c4), (b5, c5) = x.tolist()
    n1 = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3 + b4 * b4 + b5 * b5)
    n2 = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2 + c3 * c3 + c4 * c4 + c5 * c5)
    # the reference's guard: finite, and ‖x‖/‖rhs‖ ≤ 1/eps on every live right-hand side
    if not (math.isfinite(n1) and math.isfinite(n2)):
        return None
    amp = 0.0
    nr1 = math.sqrt(ep * ep + tx * tx + ty * ty + tz * tz)
    if nr1 > 1e-300:
        amp = n1 / nr1
    for sv in (sj, ss):
        if abs(sv) * en > 1e-300:
            amp = max(amp, abs(sv) * n2 / (abs(sv) * en))
    if amp * eps > 1.0:
        return None
    c = sj + ss
    d0, d1, d2, d3, d4, d5 = (
        b0 + c * c0,
        b1 + c * c1,
        b2 + c * c2,
        b3 + c * c3,
        b4 + c * c4,
        b5 + c * c5,
    )
    big = max(abs(d0), abs(d1), abs(d2), abs(d3), abs(d4), abs(d5))
    s = max_step / big if big > max_step else 1.0
    q_new = [q0 + s * d0, q1 + s * d1, q2 + s * d2, q3 + s * d3, q4 + s * d4, q5 + s * d5]
    return q_new, s * n1, s * abs(sj) * n2, s * abs(ss) * n2


def _twa_core_py(j, h, prm, q, q_out, flags):
    """The twa core with python floats (:func:`_tilt_py` and :func:`_step_py`, the layout
    above)."""
    p = prm.tolist()
    err = _tilt_py(h, p[PD : PD + 3], p[ED : ED + 3])
    if err is None:
        return _FALLBACK
    ep, eo = err[9], err[10]
    prm[EP] = ep
    prm[EO] = eo
    if flags & MUST_STOP or (flags & CAN_CONV and ep <= p[TOL_POS] and eo <= p[TOL_TILT]):
        return _STOP
    if flags & ERROR_ONLY:
        return _STEP
    hs = p[HS : HS + 6] if flags & USE_HS else None
    st = _step_py(j, err, q.tolist(), p[MID : MID + 6], p[W : W + 6], hs, p[EPS], p[MAX_STEP])
    if st is None:
        return _FALLBACK
    q_out[:] = st[0]
    prm[PARTS] += st[1]
    prm[PARTS + 1] += st[2]
    prm[PARTS + 2] += st[3]
    return _STEP


_NUMBA_CORE = None


def _numba_core():
    """The numba-compiled twa core: the same arithmetic, the LU of J written out (partial
    pivoting, as LAPACK's gesv). Compiled on first use and cached on disk."""
    global _NUMBA_CORE
    if _NUMBA_CORE is not None:
        return _NUMBA_CORE
    import numba

    @numba.njit(cache=True)
    def core(j, h, p, q, q_out, flags):  # pragma: no cover - compiled
        ex, ey, ez = h[0, 2], h[1, 2], h[2, 2]
        dx, dy, dz = p[PD] - h[0, 3], p[PD + 1] - h[1, 3], p[PD + 2] - h[2, 3]
        fx, fy, fz = p[ED], p[ED + 1], p[ED + 2]
        cx, cy, cz = ey * fz - ez * fy, ez * fx - ex * fz, ex * fy - ey * fx
        sn = math.sqrt(cx * cx + cy * cy + cz * cz)
        cs = ex * fx + ey * fy + ez * fz
        if sn < 1e-15:
            if cs <= 0:
                return _FALLBACK
            wx = wy = wz = 0.0
        else:
            f = math.atan2(sn, cs) / sn
            wx, wy, wz = cx * f, cy * f, cz * f
        ep = math.sqrt(dx * dx + dy * dy + dz * dz)
        eo = math.sqrt(wx * wx + wy * wy + wz * wz)
        p[EP] = ep
        p[EO] = eo
        if flags & MUST_STOP or (flags & CAN_CONV and ep <= p[TOL_POS] and eo <= p[TOL_TILT]):
            return _STOP
        if flags & ERROR_ONLY:
            return _STEP
        en = math.sqrt(ex * ex + ey * ey + ez * ez)
        ux, uy, uz = ex / en, ey / en, ez / en
        uw = ux * wx + uy * wy + uz * wz
        sj = 0.0
        ss = 0.0
        for c in range(6):
            ju = ux * j[3, c] + uy * j[4, c] + uz * j[5, c]
            sj += ju * (p[W + c] * (p[MID + c] - q[c]))
            if flags & USE_HS:
                ss += ju * p[HS + c]
        a = np.empty((6, 6))
        for r in range(6):
            for c in range(6):
                a[r, c] = j[r, c]
        b = np.zeros((6, 2))
        b[0, 0], b[1, 0], b[2, 0] = dx, dy, dz
        b[3, 0], b[4, 0], b[5, 0] = wx - ux * uw, wy - uy * uw, wz - uz * uw
        b[3, 1], b[4, 1], b[5, 1] = ux, uy, uz
        nr1 = 0.0
        for r in range(6):
            nr1 += b[r, 0] * b[r, 0]
        nr1 = math.sqrt(nr1)
        for k in range(6):
            piv = k
            best = abs(a[k, k])
            for r in range(k + 1, 6):
                if abs(a[r, k]) > best:
                    best = abs(a[r, k])
                    piv = r
            if best == 0.0:
                return _FALLBACK
            if piv != k:
                for c in range(6):
                    a[k, c], a[piv, c] = a[piv, c], a[k, c]
                b[k, 0], b[piv, 0] = b[piv, 0], b[k, 0]
                b[k, 1], b[piv, 1] = b[piv, 1], b[k, 1]
            for r in range(k + 1, 6):
                m = a[r, k] / a[k, k]
                for c in range(k + 1, 6):
                    a[r, c] -= m * a[k, c]
                b[r, 0] -= m * b[k, 0]
                b[r, 1] -= m * b[k, 1]
        for r in range(5, -1, -1):
            for col in range(2):
                acc = b[r, col]
                for c in range(r + 1, 6):
                    acc -= a[r, c] * b[c, col]
                b[r, col] = acc / a[r, r]
        n1 = 0.0
        n2 = 0.0
        for r in range(6):
            n1 += b[r, 0] * b[r, 0]
            n2 += b[r, 1] * b[r, 1]
        n1 = math.sqrt(n1)
        n2 = math.sqrt(n2)
        if not (math.isfinite(n1) and math.isfinite(n2)):
            return _FALLBACK
        amp = 0.0
        if nr1 > 1e-300:
            amp = n1 / nr1
        if abs(sj) * en > 1e-300:
            amp = max(amp, abs(sj) * n2 / (abs(sj) * en))
        if abs(ss) * en > 1e-300:
            amp = max(amp, abs(ss) * n2 / (abs(ss) * en))
        if amp * p[EPS] > 1.0:
            return _FALLBACK
        cc = sj + ss
        big = 0.0
        for r in range(6):
            v = b[r, 0] + cc * b[r, 1]
            b[r, 0] = v
            big = max(big, abs(v))
        scale = p[MAX_STEP] / big if big > p[MAX_STEP] else 1.0
        for r in range(6):
            q_out[r] = q[r] + scale * b[r, 0]
        p[PARTS] += scale * n1
        p[PARTS + 1] += scale * abs(sj) * n2
        p[PARTS + 2] += scale * abs(ss) * n2
        return _STEP

    _NUMBA_CORE = core
    return core


# --------------------------------------------------------------------------- the point core
#
# With numba, one compiled call per Pinocchio pass does the whole iteration of a point: the
# task error and the stop rule, ω_ps from the singular values of J (one-sided Jacobi,
# :func:`_jacobi_sv_py` is its Python twin), the θ_Ts latch of eq. (4.9) and h_S, the step of
# the twa core above (called, not copied), and on the last iteration the point's record row
# (layout :func:`twa_pin.twa.point.record_columns`). The Python loop
# (:meth:`FastKernel.advance_twa`) only calls Pinocchio between two calls. Extra slots of
# ``P`` (after the layout of the twa core):

K, OMEGA_O, CAP, CAN_CONV_P, FAIL_POS, FAIL_TILT = 33, 39, 40, 41, 42, 43
IT, SIG_VALID, SIG, LATCH_ON, TS, SING_ANY = 44, 45, 46, 52, 53, 59
LATCH0, TS0 = 60, 61  # the latch at the start of the point (to redo it on a fallback)
VWARM, VCOUNT = 67, 103  # right singular vectors of the last SVD (warm start), calls since reset
CUR_I, STOP_AT = 104, 105  # the point being solved; the end of the stretch (exclusive)
# the last Jacobian whose singular values were computed, and those values (Weyl's bound below)
SIG0, J0, KEEP = 106, 112, 148
EVERY = 149  # 1: h at every iteration (redundant_step "every"), 0: at the first only
P2_SIZE = 150
#: The warm start is reset to the identity every this many SVDs (rounding drift of V).
V_RESET = 256
_NO_W = [0.0] * 6  # h_J's weights of a task-only correction (carries_secondary)
_STOP_FAIL = 3  # the point stops the run (UnreachablePoint, a non-finite posture)

_COLS = record_columns(6, 6)
C_Q, C_IT, C_EP, C_TILT, C_OR = 0, 6, 7, 8, 9
C_SIG, C_PARTS, C_TCP, C_AXIS, C_DAMPED, C_SING = 10, 16, 19, 22, 25, 26
assert (_COLS["sigma"].start, _COLS["sing_active"].start) == (C_SIG, C_SING)  # noqa: S101


def _jacobi_sv_py(j: np.ndarray) -> np.ndarray:
    """Singular values of a ``(6, 6)`` matrix, largest first, by one-sided (Hestenes) Jacobi
    rotations of its columns: the Python twin of the compiled copy in the point core, pinned
    to ``np.linalg.svd`` by ``tests/test_fast.py``. Accurate to rounding relative to σ_max
    (and to σ_min itself, unlike the eigenvalues of JᵀJ)."""
    a = np.array(j, dtype=float)
    n = a.shape[1]
    for _ in range(60):
        rotated = False
        for p in range(n - 1):
            for q in range(p + 1, n):
                alpha = float(a[:, p] @ a[:, p])
                beta = float(a[:, q] @ a[:, q])
                gamma = float(a[:, p] @ a[:, q])
                if gamma == 0.0 or abs(gamma) <= 1e-16 * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                sn = c * t
                x, y = a[:, p].copy(), a[:, q].copy()
                a[:, p], a[:, q] = c * x - sn * y, sn * x + c * y
        if not rotated:
            break
    return np.sort(np.sqrt(np.sum(a * a, axis=0)))[::-1]


_POINT_CORE = None


def _point_core():
    """The compiled point core (above); compiled on first use and cached on disk."""
    global _POINT_CORE, _TWA_CORE_NB, _JACOBI_SV, _JACOBI_SV_WARM, _SV_KEEP, _CANNOT_FIRE
    if _POINT_CORE is not None:
        return _POINT_CORE
    import numba

    # the compiled functions the point core calls are module globals (numba caches a function
    # that calls a global dispatcher; one captured in a closure is recompiled in every process)
    _TWA_CORE_NB = _numba_core()

    @numba.njit(cache=True)
    def jacobi_sv_warm(j, out, p):  # pragma: no cover - compiled
        # the same rotations on A = J V, V the right singular vectors of the previous
        # posture's J (nearly those of this one): A's columns are almost orthogonal, one or
        # two sweeps instead of six to eight. V is accumulated (V ← V R) for the next call
        # and reset to the identity every V_RESET calls.
        v = p[VWARM : VWARM + 36].reshape(6, 6)
        if p[VCOUNT] <= 0.0 or p[VCOUNT] >= V_RESET:
            for r in range(6):
                for c in range(6):
                    v[r, c] = 1.0 if r == c else 0.0
            p[VCOUNT] = 0.0
        p[VCOUNT] += 1.0
        a = np.empty((6, 6))
        for r in range(6):
            for c in range(6):
                acc = 0.0
                for k in range(6):
                    acc += j[r, k] * v[k, c]
                a[r, c] = acc
        for _sweep in range(60):
            rotated = False
            for pp in range(5):
                for q in range(pp + 1, 6):
                    alpha = 0.0
                    beta = 0.0
                    gamma = 0.0
                    for r in range(6):
                        alpha += a[r, pp] * a[r, pp]
                        beta += a[r, q] * a[r, q]
                        gamma += a[r, pp] * a[r, q]
                    if gamma == 0.0 or abs(gamma) <= 1e-16 * math.sqrt(alpha * beta):
                        continue
                    rotated = True
                    zeta = (beta - alpha) / (2.0 * gamma)
                    t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                    c = 1.0 / math.sqrt(1.0 + t * t)
                    sn = c * t
                    for r in range(6):
                        x = a[r, pp]
                        y = a[r, q]
                        a[r, pp] = c * x - sn * y
                        a[r, q] = sn * x + c * y
                        x = v[r, pp]
                        y = v[r, q]
                        v[r, pp] = c * x - sn * y
                        v[r, q] = sn * x + c * y
            if not rotated:
                break
        for c in range(6):
            acc = 0.0
            for r in range(6):
                acc += a[r, c] * a[r, c]
            out[c] = math.sqrt(acc)
        for c in range(1, 6):  # insertion sort, largest first
            val = out[c]
            r = c - 1
            while r >= 0 and out[r] < val:
                out[r + 1] = out[r]
                r -= 1
            out[r + 1] = val

    _JACOBI_SV_WARM = jacobi_sv_warm

    @numba.njit(cache=True)
    def sv_keep(j, p):  # pragma: no cover - compiled
        # the singular values of J into P[SIG], J and them kept for latch_cannot_fire
        _JACOBI_SV_WARM(j, p[SIG : SIG + 6], p)
        p[SIG_VALID] = 1.0
        for c in range(6):
            p[SIG0 + c] = p[SIG + c]
        for r in range(6):
            for c in range(6):
                p[J0 + 6 * r + c] = j[r, c]
        p[KEEP] = 1.0

    _SV_KEEP = sv_keep

    @numba.njit(cache=True)
    def latch_cannot_fire(j, p):  # pragma: no cover - compiled
        # Weyl: |σᵢ(J) − σᵢ(J₀)| ≤ ‖J − J₀‖₂ ≤ ‖J − J₀‖_F = d, so with σᵢ⁰ − d > 0
        # ω_ps² = σ₁ / (σ₆ Πσᵢ) ≤ (σ₁⁰ + d) / ((σ₆⁰ − d) Π(σᵢ⁰ − d)); below ω_o the latch is
        # off whatever the exact value (d has a margin of 1e-12 σ₁⁰ for the rounding of σ⁰)
        if p[KEEP] == 0.0:
            return False
        d = 0.0
        for r in range(6):
            for c in range(6):
                x = j[r, c] - p[J0 + 6 * r + c]
                d += x * x
        d = math.sqrt(d) + 1e-12 * p[SIG0]
        lo = p[SIG0 + 5] - d
        if not lo > 0.0:
            return False
        prod = 1.0
        for c in range(6):
            prod *= p[SIG0 + c] - d
        return ((p[SIG0] + d) / lo) / prod < p[OMEGA_O] * p[OMEGA_O] * (1.0 - 1e-9)

    _CANNOT_FIRE = latch_cannot_fire

    @numba.njit(cache=True)
    def jacobi_sv(j, out):  # pragma: no cover - compiled
        # no previous posture: the warm sweep started from V = identity is plain one-sided
        # Jacobi on J (the same rotations, the same singular values)
        _JACOBI_SV_WARM(j, out, np.zeros(P2_SIZE))

    _JACOBI_SV = jacobi_sv

    @numba.njit(cache=True)
    def point_core(j, h, q, q_out, p, wp, kp, pd, ed, table):  # pragma: no cover - compiled
        # one call per Pinocchio pass; when a point stops, the next one (same posture, same
        # J and H) is started in the same call, so a point costs (steps) calls, not steps + 1
        while True:
            i = int(p[CUR_I])
            for c in range(6):
                p[W + c] = wp[i, c]
            for c in range(3):
                p[PD + c] = pd[i, c]
                p[ED + c] = ed[i, c]
            it = p[IT]
            secondary = it == 0.0 or p[EVERY] > 0.0  # carries_secondary
            if not secondary:
                for c in range(6):
                    p[W + c] = 0.0
            if it == 0.0:
                p[LATCH0] = p[LATCH_ON]
                for c in range(6):
                    p[TS0 + c] = p[TS + c]
            flags = 0
            if it >= p[CAP]:
                flags |= MUST_STOP
            if p[CAN_CONV_P] > 0.0 and it >= 1:
                flags |= CAN_CONV
            status = _TWA_CORE_NB(j, h, p, q, q_out, flags | ERROR_ONLY)
            if status == _FALLBACK:
                return _FALLBACK
            if status == _STOP:
                if p[SIG_VALID] == 0.0:
                    _SV_KEEP(j, p)
                ep = p[EP]
                eo = p[EO]
                for c in range(6):
                    table[i, C_Q + c] = q[c]
                    table[i, C_SIG + c] = p[SIG + c]
                table[i, C_IT] = it
                table[i, C_EP] = ep
                table[i, C_TILT] = eo
                table[i, C_OR] = math.sin(min(eo, math.pi / 2))
                for c in range(3):
                    table[i, C_PARTS + c] = p[PARTS + c]
                    table[i, C_TCP + c] = h[c, 3]
                    table[i, C_AXIS + c] = h[c, 2]
                table[i, C_DAMPED] = 0.0
                table[i, C_SING] = p[SING_ANY]
                p[IT] = 0.0
                p[PARTS] = 0.0
                p[PARTS + 1] = 0.0
                p[PARTS + 2] = 0.0
                p[SING_ANY] = 0.0
                finite = True
                for c in range(6):
                    if not math.isfinite(q[c]):
                        finite = False
                off = ep > p[FAIL_POS] or eo > p[FAIL_TILT]
                if (off and p[CAN_CONV_P] > 0.0) or not finite:
                    return _STOP_FAIL
                if i + 1 >= p[STOP_AT]:
                    p[CUR_I] = i + 1
                    return _STOP
                p[CUR_I] = i + 1
                continue
            flags = 0
            use_k = False
            for c in range(6):
                if kp[i, c] != 0.0 and secondary:
                    use_k = True
            if use_k and p[SIG_VALID] == 0.0 and p[LATCH_ON] == 0.0 and _CANNOT_FIRE(j, p):
                use_k = False  # ω_ps < ω_o for certain: the latch stays off, h_S = 0
            if use_k:
                if p[SIG_VALID] == 0.0:
                    _SV_KEEP(j, p)
                s0 = p[SIG]
                s5 = p[SIG + 5]
                mom = 1.0
                for c in range(6):
                    mom *= p[SIG + c]
                ps = math.inf
                if s5 > 0.0 and mom > 0.0:
                    ps = math.sqrt((s0 / s5) / mom)
                if ps >= p[OMEGA_O]:  # the latch (SingularityLatch.update)
                    if p[LATCH_ON] == 0.0:
                        p[LATCH_ON] = 1.0
                        for c in range(6):
                            p[TS + c] = q[c]
                else:
                    p[LATCH_ON] = 0.0
                if p[LATCH_ON] > 0.0:  # SingularityLatch.term
                    g = min(ps, 1e6)
                    for c in range(6):
                        p[HS + c] = kp[i, c] * g * (p[TS + c] - q[c])
                    flags = USE_HS
            status = _TWA_CORE_NB(j, h, p, q, q_out, flags)
            if status == _STEP:
                p[IT] = it + 1.0
                p[SIG_VALID] = 0.0
                if p[LATCH_ON] > 0.0:
                    p[SING_ANY] = 1.0
            return status

    _POINT_CORE = point_core
    return point_core


_TWA_CORE_NB = None
_JACOBI_SV = None
_JACOBI_SV_WARM = None
_SV_KEEP = None
_CANNOT_FIRE = None


def compiled_jacobi_sv():
    """The compiled ``jacobi_sv(j (6, 6), out (6,))`` of the point core (for the tests)."""
    _point_core()
    return _JACOBI_SV


def compiled_jacobi_sv_warm():
    """The compiled ``jacobi_sv_warm(j (6, 6), out (6,), p (P2_SIZE,))`` the point core uses:
    warm-started from the right singular vectors kept in ``p`` (for the tests)."""
    _point_core()
    return _JACOBI_SV_WARM


# --------------------------------------------------------------------------- the compiled chain
#
# Per iteration, the Pinocchio pass called from Python (``computeFrameJacobian`` +
# ``updateFramePlacement``) and the dispatch of the compiled point core with its ten
# arguments cost more than the iteration's arithmetic (issue 15: 1.0 + 0.5 + 1.7 µs against a
# floor of 0.9 µs). For the robots whose kinematic tree is a serial chain of six revolute joints
# (about their own x, y or z axis, or unaligned), as every DH-table arm of the catalogue, the
# stretch core below
# evaluates the same kinematics inside the compiled loop from the numbers of the Pinocchio model
# (``jointPlacements``, the joint axes and the TCP frame's placement; :func:`serial_chain`), in
# Pinocchio's order of operations (``oMi = oMi[parent] · (jointPlacement · exp(q S))``, the
# world Jacobian ``[p × ω; ω]`` shifted to the TCP, ``LOCAL_WORLD_ALIGNED``), so a whole stretch
# of points is one compiled call. ``tests/test_fast.py`` pins it to Pinocchio on random
# postures; any other model keeps the Pinocchio pass per iteration.

_AXIS_CODES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}
EVALS = P2_SIZE  # the stretch core's count of kinematics evaluations
P3_SIZE = P2_SIZE + 1


def serial_chain(robot) -> np.ndarray | None:
    """The ``(7, 16)`` description of ``robot``'s kinematics the stretch core evaluates, or
    ``None`` when the model is not a serial chain of six revolute joints (x, y, z or unaligned
    axis) with the TCP frame on one of them.

    Rows 0–5 (joint ``j + 1``): ``jointPlacement`` rotation (row-major, 9) and translation (3)
    [m] in the parent joint's frame, the axis code (0: x, 1: y, 2: z, 3: the unit axis in
    columns 13–15, ``JointModelRevoluteUnaligned``). Row 6: the TCP
    frame's placement in its parent joint's frame (9 + 3) and that joint's index (1–6).
    """
    model = robot.model
    if model.njoints != 7 or model.nq != 6 or model.nv != 6:
        return None
    rows = np.zeros((7, 16))
    for j in range(1, 7):
        short = model.joints[j].shortname()
        code = _AXIS_CODES.get(short)
        if short == "JointModelRevoluteUnaligned":
            code = 3
            rows[j - 1, 13:16] = np.asarray(model.joints[j].extract().axis, dtype=float)
        if code is None or model.parents[j] != j - 1:
            return None
        if model.idx_qs[j] != j - 1 or model.idx_vs[j] != j - 1:
            return None
        pl = model.jointPlacements[j]
        rows[j - 1, :9] = np.asarray(pl.rotation).ravel()
        rows[j - 1, 9:12] = np.asarray(pl.translation)
        rows[j - 1, 12] = code
    frame = model.frames[robot.tcp_frame]
    parent = int(frame.parentJoint)
    if not 1 <= parent <= 6:
        return None
    rows[6, :9] = np.asarray(frame.placement.rotation).ravel()
    rows[6, 9:12] = np.asarray(frame.placement.translation)
    rows[6, 12] = parent
    return rows


_CHAIN_KIN = None
_STRETCH_CORE = None


def _chain_kin():
    """The compiled ``chain_kin(chain (7, 16), q (6,), j (6, 6), h (4, 4))``: the TCP Jacobian
    ``[v; ω]`` LOCAL_WORLD_ALIGNED into ``j`` and the TCP pose into ``h`` (base frame, [m])."""
    global _CHAIN_KIN
    if _CHAIN_KIN is not None:
        return _CHAIN_KIN
    import numba

    @numba.njit(cache=True)
    def chain_kin(c, q, j, h):  # pragma: no cover - compiled
        r00, r01, r02 = 1.0, 0.0, 0.0
        r10, r11, r12 = 0.0, 1.0, 0.0
        r20, r21, r22 = 0.0, 0.0, 1.0
        px, py, pz = 0.0, 0.0, 0.0
        top = int(c[6, 12])
        fr00 = fr01 = fr02 = fr10 = fr11 = fr12 = fr20 = fr21 = fr22 = 0.0
        fpx = fpy = fpz = 0.0
        for k in range(6):
            cq = math.cos(q[k])
            sq = math.sin(q[k])
            code = int(c[k, 12])
            # liR = R_placement · R_joint(q_k), row by row
            l00, l01, l02 = c[k, 0], c[k, 1], c[k, 2]
            l10, l11, l12 = c[k, 3], c[k, 4], c[k, 5]
            l20, l21, l22 = c[k, 6], c[k, 7], c[k, 8]
            if code == 2:
                l00, l01 = l00 * cq + l01 * sq, l01 * cq - l00 * sq
                l10, l11 = l10 * cq + l11 * sq, l11 * cq - l10 * sq
                l20, l21 = l20 * cq + l21 * sq, l21 * cq - l20 * sq
            elif code == 0:
                l01, l02 = l01 * cq + l02 * sq, l02 * cq - l01 * sq
                l11, l12 = l11 * cq + l12 * sq, l12 * cq - l11 * sq
                l21, l22 = l21 * cq + l22 * sq, l22 * cq - l21 * sq
            elif code == 1:
                l00, l02 = l00 * cq - l02 * sq, l02 * cq + l00 * sq
                l10, l12 = l10 * cq - l12 * sq, l12 * cq + l10 * sq
                l20, l22 = l20 * cq - l22 * sq, l22 * cq + l20 * sq
            else:  # about the unit axis a: R = cos I + sin [a]x + (1 − cos) a aᵀ (Rodrigues)
                ux, uy, uz = c[k, 13], c[k, 14], c[k, 15]
                c1 = 1.0 - cq
                m00, m11, m22 = c1 * ux * ux + cq, c1 * uy * uy + cq, c1 * uz * uz + cq
                t01, t02, t12 = c1 * ux * uy, c1 * ux * uz, c1 * uy * uz
                m01, m10 = t01 - sq * uz, t01 + sq * uz
                m02, m20 = t02 + sq * uy, t02 - sq * uy
                m12, m21 = t12 - sq * ux, t12 + sq * ux
                l00, l01, l02 = (
                    l00 * m00 + l01 * m10 + l02 * m20,
                    l00 * m01 + l01 * m11 + l02 * m21,
                    l00 * m02 + l01 * m12 + l02 * m22,
                )
                l10, l11, l12 = (
                    l10 * m00 + l11 * m10 + l12 * m20,
                    l10 * m01 + l11 * m11 + l12 * m21,
                    l10 * m02 + l11 * m12 + l12 * m22,
                )
                l20, l21, l22 = (
                    l20 * m00 + l21 * m10 + l22 * m20,
                    l20 * m01 + l21 * m11 + l22 * m21,
                    l20 * m02 + l21 * m12 + l22 * m22,
                )
            tx, ty, tz = c[k, 9], c[k, 10], c[k, 11]
            # oMi = oMi[parent] · liMi
            npx = px + (r00 * tx + r01 * ty + r02 * tz)
            npy = py + (r10 * tx + r11 * ty + r12 * tz)
            npz = pz + (r20 * tx + r21 * ty + r22 * tz)
            n00 = r00 * l00 + r01 * l10 + r02 * l20
            n01 = r00 * l01 + r01 * l11 + r02 * l21
            n02 = r00 * l02 + r01 * l12 + r02 * l22
            n10 = r10 * l00 + r11 * l10 + r12 * l20
            n11 = r10 * l01 + r11 * l11 + r12 * l21
            n12 = r10 * l02 + r11 * l12 + r12 * l22
            n20 = r20 * l00 + r21 * l10 + r22 * l20
            n21 = r20 * l01 + r21 * l11 + r22 * l21
            n22 = r20 * l02 + r21 * l12 + r22 * l22
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = (
                n00,
                n01,
                n02,
                n10,
                n11,
                n12,
                n20,
                n21,
                n22,
            )
            px, py, pz = npx, npy, npz
            if code == 2:
                ax, ay, az = r02, r12, r22
            elif code == 0:
                ax, ay, az = r00, r10, r20
            elif code == 1:
                ax, ay, az = r01, r11, r21
            else:
                ux, uy, uz = c[k, 13], c[k, 14], c[k, 15]
                ax = r00 * ux + r01 * uy + r02 * uz
                ay = r10 * ux + r11 * uy + r12 * uz
                az = r20 * ux + r21 * uy + r22 * uz
            if k < top:  # the world column [o × ω; ω] (shifted to the TCP below)
                j[0, k] = py * az - pz * ay
                j[1, k] = pz * ax - px * az
                j[2, k] = px * ay - py * ax
                j[3, k], j[4, k], j[5, k] = ax, ay, az
            else:
                for r in range(6):
                    j[r, k] = 0.0
            if k + 1 == top:  # the TCP frame: oMf = oMi[parent] · placement
                f00, f01, f02 = c[6, 0], c[6, 1], c[6, 2]
                f10, f11, f12 = c[6, 3], c[6, 4], c[6, 5]
                f20, f21, f22 = c[6, 6], c[6, 7], c[6, 8]
                tx, ty, tz = c[6, 9], c[6, 10], c[6, 11]
                fpx = px + (r00 * tx + r01 * ty + r02 * tz)
                fpy = py + (r10 * tx + r11 * ty + r12 * tz)
                fpz = pz + (r20 * tx + r21 * ty + r22 * tz)
                fr00 = r00 * f00 + r01 * f10 + r02 * f20
                fr01 = r00 * f01 + r01 * f11 + r02 * f21
                fr02 = r00 * f02 + r01 * f12 + r02 * f22
                fr10 = r10 * f00 + r11 * f10 + r12 * f20
                fr11 = r10 * f01 + r11 * f11 + r12 * f21
                fr12 = r10 * f02 + r11 * f12 + r12 * f22
                fr20 = r20 * f00 + r21 * f10 + r22 * f20
                fr21 = r20 * f01 + r21 * f11 + r22 * f21
                fr22 = r20 * f02 + r21 * f12 + r22 * f22
        for k in range(top):  # LOCAL_WORLD_ALIGNED: v − p_f × ω
            ax, ay, az = j[3, k], j[4, k], j[5, k]
            j[0, k] -= fpy * az - fpz * ay
            j[1, k] -= fpz * ax - fpx * az
            j[2, k] -= fpx * ay - fpy * ax
        h[0, 0], h[0, 1], h[0, 2], h[0, 3] = fr00, fr01, fr02, fpx
        h[1, 0], h[1, 1], h[1, 2], h[1, 3] = fr10, fr11, fr12, fpy
        h[2, 0], h[2, 1], h[2, 2], h[2, 3] = fr20, fr21, fr22, fpz
        h[3, 0], h[3, 1], h[3, 2], h[3, 3] = 0.0, 0.0, 0.0, 1.0

    _CHAIN_KIN = chain_kin
    return chain_kin


def _stretch_core():
    """The compiled ``stretch(chain, j, h, q, q_pt, out, p, wp, kp, pd, ed, table) -> status``:
    the point core called until it stops (``_STOP`` at ``P[STOP_AT]``, ``_STOP_FAIL``,
    ``_FALLBACK``), the kinematics of every new posture from :func:`_chain_kin`. ``j``, ``h``
    hold the kinematics at ``q`` on entry and on return; ``q`` is updated in place, ``q_pt``
    receives the posture at the start of the point being solved; ``P[EVALS]`` counts the
    kinematics evaluations."""
    global _STRETCH_CORE
    if _STRETCH_CORE is not None:
        return _STRETCH_CORE
    import numba

    _point_core()
    _chain_kin()

    @numba.njit(cache=True)
    def stretch(c, j, h, q, q_pt, out, p, wp, kp, pd, ed, table):  # pragma: no cover
        evals = 0
        while True:
            i = p[CUR_I]
            status = _POINT_CORE(j, h, q, out, p, wp, kp, pd, ed, table)
            if p[CUR_I] != i:  # a new point starts at q
                for r in range(6):
                    q_pt[r] = q[r]
            if status == _STEP:
                for r in range(6):
                    q[r] = out[r]
                _CHAIN_KIN(c, q, j, h)
                evals += 1
            else:
                p[EVALS] += evals
                return status

    _STRETCH_CORE = stretch
    return stretch


def compiled_chain_kin():
    """The compiled ``chain_kin(chain, q, j, h)`` of the stretch core (for the tests)."""
    return _chain_kin()


def compiled_latch_cannot_fire():
    """The compiled ``latch_cannot_fire(j (6, 6), p (P2_SIZE,)) -> bool`` of the point core:
    Weyl's bound from the Jacobian and singular values kept in ``p[J0]``, ``p[SIG0]`` (for the
    tests)."""
    _point_core()
    return _CANNOT_FIRE


# --------------------------------------------------------------------------- the kernel


class FastKernel:
    """Fused per-point solver for one :class:`twa_pin.twa.point.FollowState` (it shares the
    state's latch, virtual joint, settings and budget).

    Attributes:
        backend: ``"numpy"`` or ``"numba"`` (the twa core; rmrc/augmented are numpy).
        evaluations: Pinocchio passes so far (one per iteration, plus one per fresh start).
    """

    def __init__(self, state: FollowState, backend: str = "numpy"):
        self.state = state
        self.backend = backend
        robot, s, path = state.robot, state.settings, state.path
        self.model, self.data, self.frame = robot.model, robot.data, robot.tcp_frame
        # the path's own arrays (no copy when they are contiguous floats, as ToolPath's are)
        self.pd = np.ascontiguousarray(path.p, dtype=float)
        self.ed = np.ascontiguousarray(path.e, dtype=float)
        self.mid = np.asarray(state.mid, dtype=float)
        self.prm = np.zeros(P_SIZE)
        self.prm[[TOL_POS, TOL_TILT, EPS, MAX_STEP]] = [
            s.tol_pos,
            s.tol_tilt,
            s.damping.eps,
            s.max_step,
        ]
        self.prm[MID : MID + 6] = self.mid
        self._bufs = (np.empty(6), np.empty(6))
        self._key = None  # q.tolist() of the cached posture
        self._kin = None  # (J, H) there
        self._sigma = None  # its singular values, once computed
        self._zeros = np.zeros(6)
        self._prm2 = None  # the point core's parameters and state (advance_twa)
        self.evaluations = 0
        self._j0, self._s0 = None, None  # the last Jacobian whose SVD was taken, its values
        self._consts = (s.tol_pos, s.tol_tilt, s.damping.eps, s.max_step)
        self._mid_list = self.mid.tolist()
        self.solve_point = {
            "twa": self._solve_twa if backend == "numba" else self._solve_twa_py,
            "rmrc": self._solve_full,
            "augmented": self._solve_full,
        }[state.method.fused]
        self._core = _numba_core() if backend == "numba" else _twa_core_py
        # the compiled chain of the stretch core (numba, serial revolute chains); TWA_PIN_CHAIN=0
        # keeps the Pinocchio pass per iteration (the benchmark's comparison row)
        self._chain = None
        if backend == "numba" and os.environ.get("TWA_PIN_CHAIN", "1") != "0":
            self._chain = serial_chain(robot)

    # ------------------------------------------------------------------ kinematics cache

    def kinematics(self, q: np.ndarray):
        """``(J, H)`` at ``q``: TCP Jacobian ``(6, 6)`` ``[v; ω]`` LWA and pose ``(4, 4)``.

        One ``computeFrameJacobian`` pass unless ``q`` equals the last posture (the last
        posture of a point is the first of the next)."""
        key = q.tolist()
        if key != self._key:
            jac = pin.computeFrameJacobian(self.model, self.data, q, self.frame, LWA)
            hom = pin.updateFramePlacement(self.model, self.data, self.frame).homogeneous
            self._key, self._kin, self._sigma = key, (jac, hom), None
            self.evaluations += 1
        return self._kin

    def sigma(self) -> np.ndarray:
        """Singular values of the cached Jacobian (one SVD per posture, ``np.linalg.svd``); the
        Jacobian and its values are kept for :meth:`_cannot_fire`."""
        if self._sigma is None:
            jac = self._kin[0]
            self._sigma = np.linalg.svd(jac, compute_uv=False)
            self._j0, self._s0 = jac, self._sigma.tolist()
        return self._sigma

    def _cannot_fire(self) -> bool:
        """Whether ω_ps < ω_o is certain at the cached Jacobian without its SVD: Weyl's bound
        from the last Jacobian whose singular values were taken (the point core's
        ``latch_cannot_fire``, same margins)."""
        s0 = self._s0
        if s0 is None:
            return False
        diff = (self._kin[0] - self._j0).ravel()
        d = math.sqrt(float(diff @ diff)) + 1e-12 * s0[0]
        lo = s0[5] - d
        if not lo > 0.0:
            return False
        prod = 1.0
        for v in s0:
            prod *= v - d
        omega_o = self.state.settings.omega_o
        return ((s0[0] + d) / lo) / prod < omega_o * omega_o * (1.0 - 1e-9)

    # ------------------------------------------------------------------ twa, whole stretches

    @property
    def advances(self) -> bool:
        """Whether :meth:`advance_twa` applies (the numba backend of the twa core)."""
        return self.backend == "numba" and self.state.method.fused == "twa"

    def advance_twa(self, i, stop, q, w_prof, k_prof, table, progress=None):
        """Points ``i .. stop-1`` (``i ≥ 1``) with the compiled point core: with the compiled
        chain (:func:`serial_chain`) up to 256 points per compiled call (:meth:`_advance_chain`;
        ``robot.data`` is then not updated), else one compiled call per Pinocchio pass; the
        records written into ``table`` (rows of :func:`twa_pin.twa.point.record_columns`) and
        ``progress(i, N)`` every 256 points.

        Returns:
            ``(i, q, why)``: the next point to solve, the posture there, and ``None`` (reached
            ``stop``), ``"fail"`` (point ``i`` stops the run; its row holds its record) or
            ``"fallback"`` (point ``i`` needs a reference iteration: the caller solves it with
            :attr:`solve_point`; the latch and the kinematics are restored to its start).
        """
        state, s = self.state, self.state.settings
        core = _point_core()
        if self._prm2 is None:  # kept across calls: a run advanced in pieces equals one run
            self._prm2 = np.zeros(P3_SIZE)
        prm = self._prm2
        prm[:P_SIZE] = self.prm
        prm[IT] = prm[SING_ANY] = prm[SIG_VALID] = prm[LATCH_ON] = 0.0
        fixed = s.fixed_iterations
        prm[OMEGA_O] = s.omega_o
        prm[EVERY] = 1.0 if s.redundant_step == "every" else 0.0
        prm[CAP] = fixed if fixed is not None else s.max_iter
        prm[CAN_CONV_P] = 1.0 if fixed is None else 0.0
        prm[FAIL_POS], prm[FAIL_TILT] = s.fail_pos, s.fail_tilt
        prm[PARTS : PARTS + 3] = 0.0
        latch = state.latch
        if latch.theta_ts is not None:
            prm[LATCH_ON] = 1.0
            prm[TS : TS + 6] = latch.theta_ts
        jac, hom = self.kinematics(q)
        if self._sigma is not None:
            prm[SIG : SIG + 6] = self._sigma
            prm[SIG_VALID] = 1.0
        pd, ed, n_points = self.pd, self.ed, len(state.path)
        if self._chain is not None:
            return self._advance_chain(i, stop, q, jac, hom, w_prof, k_prof, table, progress)
        cfj, ufp = pin.computeFrameJacobian, pin.updateFramePlacement
        model, data, frame = self.model, self.data, self.frame
        q_pt, jac_pt, hom_pt = q, jac, hom
        why, evaluations = None, 0
        prm[CUR_I], prm[STOP_AT] = i, stop
        every = 256
        while i < stop:
            out = np.empty(6)
            status = core(jac, hom, q, out, prm, w_prof, k_prof, pd, ed, table)
            now = int(prm[CUR_I])
            if now != i:  # points finished inside the call: ``now`` starts at (q, J, H)
                q_pt, jac_pt, hom_pt = q, jac, hom
                if progress is not None and now // every != i // every:
                    progress(now, n_points)
                i = now
            if status == _STEP:
                q = out
                jac = cfj(model, data, q, frame, LWA)
                hom = ufp(model, data, frame).homogeneous
                evaluations += 1
            elif status != _STOP:
                why = "fail" if status == _STOP_FAIL else "fallback"
                break
        self.evaluations += evaluations
        if why == "fallback":  # back to the start of point i
            q, jac, hom = q_pt, jac_pt, hom_pt
            prm[LATCH_ON] = prm[LATCH0]
            prm[TS : TS + 6] = prm[TS0 : TS0 + 6]
            prm[SIG_VALID] = 0.0
        latch.theta_ts = prm[TS : TS + 6].copy() if prm[LATCH_ON] > 0.0 else None
        self._key, self._kin = q.tolist(), (jac, hom)
        self._sigma = prm[SIG : SIG + 6].copy() if prm[SIG_VALID] > 0.0 else None
        return i, q, why

    def _advance_chain(self, i, stop, q, jac, hom, w_prof, k_prof, table, progress):
        """:meth:`advance_twa` with the compiled chain: the stretch core solves up to 256
        points per call (the progress callback between calls), no Python per iteration."""
        state, prm = self.state, self._prm2
        stretch = _stretch_core()
        n_points = len(state.path)
        j, h = np.array(jac, dtype=float), np.array(hom, dtype=float)
        q, q_pt, out = np.array(q, dtype=float), np.array(q, dtype=float), np.empty(6)
        prm[EVALS] = 0.0
        prm[CUR_I] = i
        why, every = None, 256
        while i < stop:
            prm[STOP_AT] = min(stop, (i // every + 1) * every)
            status = stretch(self._chain, j, h, q, q_pt, out, prm, w_prof, k_prof,
                             self.pd, self.ed, table)  # fmt: skip
            i = int(prm[CUR_I])
            if status != _STOP:
                why = "fail" if status == _STOP_FAIL else "fallback"
                break
            if progress is not None and i < stop:
                progress(i, n_points)
        self.evaluations += int(prm[EVALS])
        state.latch.theta_ts = None
        if why == "fallback":  # back to the start of point i, Pinocchio's kinematics there
            q = q_pt
            prm[LATCH_ON] = prm[LATCH0]
            prm[TS : TS + 6] = prm[TS0 : TS0 + 6]
            prm[SIG_VALID] = 0.0
            self._key = None
            self.kinematics(q)
        else:
            self._key, self._kin = q.tolist(), (j, h)
        if prm[LATCH_ON] > 0.0:
            state.latch.theta_ts = prm[TS : TS + 6].copy()
        self._sigma = prm[SIG : SIG + 6].copy() if prm[SIG_VALID] > 0.0 else None
        return i, q, why

    # ------------------------------------------------------------------ twa

    def _singularity_term(self, q, k):
        """The reference's h_S at ``q`` (latch update included) or ``None`` when zero. With
        the latch off and ω_ps < ω_o certain (:meth:`_cannot_fire`) the latch stays off
        without an SVD."""
        latch = self.state.latch
        if latch.theta_ts is None and self._sigma is None and self._cannot_fire():
            return None
        s = self.sigma().tolist()
        mom = 1.0
        for v in s:
            mom *= v
        ps = math.inf if s[-1] <= 0.0 or mom <= 0.0 else math.sqrt((s[0] / s[-1]) / mom)
        if latch.update(q, ps):
            return latch.term(q, ps, k)
        return None

    def _solve_twa_py(self, i, q, w, k):
        """The numpy backend's point: :func:`_tilt_py` once per posture, the stop rule, the
        latch (:meth:`_singularity_term`) and :func:`_step_py`, python floats between the
        Pinocchio pass and LAPACK; a reference iteration where the core hands over."""
        state = self.state
        prm, latch = self.prm, state.latch
        pd, ed = self.pd[i].tolist(), self.ed[i].tolist()
        wl = w.tolist()
        use_k = any(v != 0.0 for v in k.tolist())
        fixed, cap = state.budget(i)
        tol_pos, tol_tilt, eps, max_step = self._consts
        mid = self._mid_list
        pt = pj = psg = 0.0
        damped_any = sing_any = False
        it = 0
        while True:
            jac, hom = self.kinematics(q)
            err = _tilt_py(hom, pd, ed)
            st = None
            if err is not None:
                ep, eo = err[9], err[10]
                if it >= cap or (fixed is None and it >= 1 and ep <= tol_pos and eo <= tol_tilt):
                    break
                secondary = carries_secondary(state.settings, it)
                hs = self._singularity_term(q, k) if use_k and secondary else None
                st = _step_py(jac, err, q.tolist(), mid, wl if secondary else _NO_W,
                              None if hs is None else hs.tolist(), eps, max_step)  # fmt: skip
            if st is None:  # the reference iteration (damped step, antiparallel axis)
                q, parts, damped = self._reference_iteration(i, q, w, k, it, cap, fixed)
                if parts is None:
                    ep, eo = prm[EP], prm[EO]
                    break
                pt, pj, psg = pt + parts[0], pj + parts[1], psg + parts[2]
                damped_any |= damped
            else:
                q = np.array(st[0])
                pt, pj, psg = pt + st[1], pj + st[2], psg + st[3]
            sing_any |= latch.active
            it += 1
        return self._record(i, q, it, ep, eo, None, (pt, pj, psg), damped_any, sing_any)

    def _flags(self, it: int, cap: int, fixed: int | None) -> int:
        """The core's stop flags for iteration ``it`` (the stop rule of
        :func:`twa_pin.twa.iteration.should_stop`, split into its cap and tolerance parts)."""
        return (MUST_STOP if it >= cap else 0) | (CAN_CONV if fixed is None and it >= 1 else 0)

    def _solve_twa(self, i, q, w, k):
        state = self.state
        prm, core = self.prm, self._core
        prm[W : W + 6] = w
        prm[PD:ED] = self.pd[i]
        prm[ED:HS] = self.ed[i]
        prm[PARTS : PARTS + 3] = 0.0
        use_k = any(v != 0.0 for v in k.tolist())
        fixed, cap = state.budget(i)
        buf_a, buf_b = self._bufs
        out = buf_a
        extra = None  # parts of reference iterations
        damped_any = sing_any = False
        it = 0
        while True:
            jac, hom = self.kinematics(q)
            flags = self._flags(it, cap, fixed)
            secondary = carries_secondary(state.settings, it)
            if it == 1 and not secondary:  # task-only corrections from here on
                prm[W : W + 6] = 0.0
            if use_k and secondary and not flags & MUST_STOP:
                # the reference updates the latch only when it takes a step: ask the core for
                # the stop decision first
                if core(jac, hom, prm, q, out, flags | ERROR_ONLY) == _STOP:
                    break
                hs = self._singularity_term(q, k)
                flags = 0
                if hs is not None:
                    prm[HS : HS + 6] = hs
                    flags = USE_HS
            status = core(jac, hom, prm, q, out, flags)
            if status == _STOP:
                break
            if status == _STEP:
                q = out
                out = buf_b if out is buf_a else buf_a
            else:  # the reference iteration (damped step, antiparallel axis)
                q, parts, damped = self._reference_iteration(i, q, w, k, it, cap, fixed)
                if parts is None:
                    break
                extra = parts if extra is None else extra + parts
                damped_any |= damped
            sing_any |= state.latch.active
            it += 1
        ep, eo, pt, pj, psg = prm[EP:].tolist()
        if q is buf_a or q is buf_b:
            q = q.copy()
        parts = (pt, pj, psg) if extra is None else (pt + extra[0], pj + extra[1], psg + extra[2])
        return self._record(i, q, it, ep, eo, None, parts, damped_any, sing_any)

    def _reference_iteration(self, i, q, w, k, it, cap, fixed):
        """One iteration exactly as the reference loop does it (rare: damping, antiparallel
        axis). Returns ``(q, parts or None when the point stops, damped)``; the errors at
        ``q`` go to ``P[EP]``, ``P[EO]``."""
        state, s = self.state, self.state.settings
        jac, hom = self._kin
        pose = pin.SE3(hom)
        t, ep, eo = task_error(pose, state.path.p[i], state.path.e[i], state.desired_rotation(i))
        self.prm[EP], self.prm[EO] = ep, eo
        if should_stop(it, cap, fixed, ep, eo, s.tol_pos, s.tol_tilt):
            return q, None, False
        e = pose.rotation[:, 2].copy()
        dq, parts, damped = reference_step(
            state, jac, t, e, q, w, k, self.sigma, carries_secondary(s, it)
        )
        return q + dq, parts, damped

    # ------------------------------------------------------------------ rmrc, augmented

    def _solve_full(self, i, q, w, k):
        """rmrc / augmented: full-pose error ``[Δp; log3(R_d Rᵀ)]``, fused step."""
        state, s = self.state, self.state.settings
        p_d = state.path.p[i]
        virtual = state.method.virtual_joint
        use_k = bool(np.any(k != 0))
        fixed, cap = state.budget(i)
        parts_sum = np.zeros(3)
        damped_any = sing_any = False
        it = 0
        t = np.empty(6)
        while True:
            jac, hom = self.kinematics(q)
            rot = hom[:3, :3]
            r_d = state.desired_rotation(i)
            t[:3] = p_d - hom[:3, 3]
            t[3:] = pin.log3(r_d @ rot.T)
            ep = math.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
            eo = math.sqrt(t[3] * t[3] + t[4] * t[4] + t[5] * t[5])
            if should_stop(it, cap, fixed, ep, eo, s.tol_pos, s.tol_tilt):
                break
            e = hom[:3, 2].copy()
            if virtual and carries_secondary(s, it):
                dq, parts, damped = self._augmented_step(jac, t, e, q, w, k, use_k)
            elif virtual:  # a task-only correction
                dq, parts, damped = self._augmented_step(jac, t, e, q, 0.0 * w, k, False)
            else:
                dq, parts, damped = self._rmrc_step(jac, t)
            q = q + dq
            parts_sum += parts
            damped_any |= damped
            sing_any |= state.latch.active
            it += 1
        r_d = state.desired_rotation(i)
        return self._record(i, q, it, ep, eo, r_d, parts_sum, damped_any, sing_any)

    def _scaled(self, dq, parts, damped):
        """The reference's scaling (:func:`twa_pin.twa.iteration.step_scale`) and virtual joint."""
        scale = step_scale(dq, self.state.settings.max_step)
        if self.state.method.virtual_joint:
            self.state.theta_v += scale * dq[-1]
            dq = dq[:-1]
        return scale * dq, parts * scale, damped

    def _rmrc_step(self, jac, t):
        """``Δθ = J⁻¹ t`` (eq. 2.24), one LU solve, the reference's guard and fallback."""
        damping = self.state.settings.damping
        try:
            x = np.linalg.solve(jac, t)
            if guard_passes(x, t, damping.eps):
                return self._scaled(x, np.array([math.sqrt(float(x @ x)), 0.0, 0.0]), False)
        except np.linalg.LinAlgError:
            pass
        dq, damped = pinv_apply(jac, t, damping)
        return self._scaled(dq, np.array([np.linalg.norm(dq), 0.0, 0.0]), damped)

    def _augmented_step(self, jac, t, e, q, w, k, use_k):
        """Eqs (2.76)–(2.79) with ``J_v J_vᵀ = J Jᵀ + diag(0, e eᵀ)`` and ``J_v h_v = J h``:
        one solve of the 6×6 ``J_v J_vᵀ`` for ``[t, J h_J (, J h_S)]``."""
        damping = self.state.settings.damping
        h_j = joint_limit_term(q, self.mid, w)
        h_s = self._singularity_term(q, k) if use_k else None
        a = jac @ jac.T
        a[3:, 3:] += np.outer(e, e)
        cols = [t, jac @ h_j] if h_s is None else [t, jac @ h_j, jac @ h_s]
        rhs = np.array(cols).T
        ok = False
        try:
            y = np.linalg.solve(a, rhs)
            x = np.empty((7, rhs.shape[1]))
            x[:6] = jac.T @ y
            x[6] = e @ y[3:]
            ok = guard_passes(x, rhs, damping.eps)
        except np.linalg.LinAlgError:
            pass
        if not ok:
            st = augmented_step(jac, t, e, h_j, self._zeros if h_s is None else h_s, damping)
            return self._scaled(st.dq, st.parts, st.damped)
        hv = np.zeros(7)
        hv[:6] = h_j
        pj = hv - x[:, 1]
        dq = x[:, 0] + pj
        parts = [math.sqrt(float(x[:, 0] @ x[:, 0])), math.sqrt(float(pj @ pj)), 0.0]
        if h_s is not None:
            hv[:6] = h_s
            psg = hv - x[:, 2]
            dq += psg
            parts[2] = math.sqrt(float(psg @ psg))
        return self._scaled(dq, np.array(parts), False)

    # ------------------------------------------------------------------ the record

    def _record(self, i, q, it, ep, eo, r_d, parts, damped, sing):
        _, hom = self._kin
        axis = hom[:3, 2].copy()
        tilt = eo if r_d is None else tilt_angle(axis, self.state.path.e[i])
        return PointRecord(
            q=q,
            iterations=it,
            pos_error=ep,
            tilt=tilt,
            orient=orientation_error(hom[:3, :3], r_d, tilt),
            sigma=self.sigma(),
            parts=np.array(parts, dtype=float),
            tcp=hom[:3, 3].copy(),
            axis=axis,
            damped=damped,
            sing_active=sing,
        )
