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

Backends of the twa core: ``"numpy"`` (pure python floats + numpy/LAPACK, always available) and
``"numba"`` (the same arithmetic compiled, the optional ``fast`` extra: ``pip install numba``),
chosen by :func:`make_kernel`; ``TWA_PIN_NUMBA=0`` forces the numpy one.

The kernel talks to the path follower through one typed object,
:class:`twa_pin.twa.point.FollowState` (settings, latch, virtual joint, budget), and covers the
registry entries whose ``fused`` names one of its cores (:data:`twa_pin.twa.solvers.FUSED_CORES`).

Blocks that stay repeated here, each pinned equal to its one home by ``tests/test_fast.py``:
the tilt error, the stopping rule, the step scaling, h_J and the amplification guard inside the
two twa cores (python floats and numba: a call into the shared function would cost more than
the arithmetic it replaces), and the LU solve written out in the numba core.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..model.kinematics import LWA, indices_from_sigma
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


def numba_available() -> bool:
    """Whether the numba backend can be used (installed and not disabled)."""
    if os.environ.get("TWA_PIN_NUMBA", "1") == "0":
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def make_kernel(state: FollowState, backend: str | None = None):
    """The fused kernel for ``state``, or ``None`` (the reference loop applies).

    ``state.settings.kernel``: ``"reference"`` → ``None``; ``"auto"`` → the kernel where it
    applies, else ``None``; ``"fast"`` → the kernel, or :class:`InputError` saying why it does
    not apply.

    Args:
        backend: ``"numpy"``, ``"numba"`` or ``None`` (numba when installed).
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
        backend = "numba" if numba_available() else "numpy"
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


def _twa_core_py(j, h, prm, q, q_out, flags):
    """The twa core with python floats and one ``np.linalg.solve`` (see the layout above)."""
    p = prm.tolist()
    r0, r1, r2 = h.tolist()[:3]
    ex, ey, ez = r0[2], r1[2], r2[2]
    dx, dy, dz = p[PD] - r0[3], p[PD + 1] - r1[3], p[PD + 2] - r2[3]
    fx, fy, fz = p[ED], p[ED + 1], p[ED + 2]
    # tilt: rotation vector of the smallest rotation taking e onto e_d (tilt_vector)
    cx, cy, cz = ey * fz - ez * fy, ez * fx - ex * fz, ex * fy - ey * fx
    sn = math.sqrt(cx * cx + cy * cy + cz * cz)
    cs = ex * fx + ey * fy + ez * fz
    if sn < 1e-15:
        if cs <= 0:  # antiparallel axes: the reference's tilt_vector
            return _FALLBACK
        wx = wy = wz = 0.0
    else:
        f = math.atan2(sn, cs) / sn
        wx, wy, wz = cx * f, cy * f, cz * f
    ep = math.sqrt(dx * dx + dy * dy + dz * dz)
    eo = math.sqrt(wx * wx + wy * wy + wz * wz)
    prm[EP] = ep
    prm[EO] = eo
    if flags & MUST_STOP or (flags & CAN_CONV and ep <= p[TOL_POS] and eo <= p[TOL_TILT]):
        return _STOP
    if flags & ERROR_ONLY:
        return _STEP
    en = math.sqrt(ex * ex + ey * ey + ez * ez)
    ux, uy, uz = ex / en, ey / en, ez / en
    uw = ux * wx + uy * wy + uz * wz
    tx, ty, tz = wx - ux * uw, wy - uy * uw, wz - uz * uw  # M_ω ω = (1 − u uᵀ) ω
    # s = uᵀ J_ω h for h_J (and h_S): the redundant twists (1 − T) J h are s [0; u]
    jw = (ux * j[3] + uy * j[4] + uz * j[5]).tolist()
    ql = q.tolist()
    mid, w = p[MID : MID + 6], p[W : W + 6]
    sj = sum(a * (wi * (m - qi)) for a, wi, m, qi in zip(jw, w, mid, ql, strict=True))
    ss = sum(a * b for a, b in zip(jw, p[HS : HS + 6], strict=True)) if flags & USE_HS else 0.0
    rhs = np.array([[dx, 0.0], [dy, 0.0], [dz, 0.0], [tx, ux], [ty, uy], [tz, uz]])
    try:
        x = np.linalg.solve(j, rhs)
    except np.linalg.LinAlgError:
        return _FALLBACK
    x1, x2 = x.T.tolist()
    n1 = math.sqrt(sum(v * v for v in x1))
    n2 = math.sqrt(sum(v * v for v in x2))
    # the reference's guard: finite, and ‖x‖/‖rhs‖ ≤ 1/eps on every live right-hand side
    if not (math.isfinite(n1) and math.isfinite(n2)):
        return _FALLBACK
    amp = 0.0
    nr1 = math.sqrt(ep * ep + tx * tx + ty * ty + tz * tz)
    if nr1 > 1e-300:
        amp = n1 / nr1
    for sv in (sj, ss):
        if abs(sv) * en > 1e-300:
            amp = max(amp, abs(sv) * n2 / (abs(sv) * en))
    if amp * p[EPS] > 1.0:
        return _FALLBACK
    c = sj + ss
    dq = [a + c * b for a, b in zip(x1, x2, strict=True)]
    big = max(abs(v) for v in dq)
    scale = p[MAX_STEP] / big if big > p[MAX_STEP] else 1.0
    q_out[:] = [qi + scale * v for qi, v in zip(ql, dq, strict=True)]
    prm[PARTS] += scale * n1
    prm[PARTS + 1] += scale * abs(sj) * n2
    prm[PARTS + 2] += scale * abs(ss) * n2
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
EVERY = 106  # 1: h at every iteration (redundant_step "every"), 0: at the first only
P2_SIZE = 107
#: The warm start is reset to the identity every this many SVDs (rounding drift of V).
V_RESET = 256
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
    global _POINT_CORE, _TWA_CORE_NB, _JACOBI_SV, _JACOBI_SV_WARM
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
                    _JACOBI_SV_WARM(j, p[SIG : SIG + 6], p)
                    p[SIG_VALID] = 1.0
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
            if use_k:
                if p[SIG_VALID] == 0.0:
                    _JACOBI_SV_WARM(j, p[SIG : SIG + 6], p)
                    p[SIG_VALID] = 1.0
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


def compiled_jacobi_sv():
    """The compiled ``jacobi_sv(j (6, 6), out (6,))`` of the point core (for the tests)."""
    _point_core()
    return _JACOBI_SV


def compiled_jacobi_sv_warm():
    """The compiled ``jacobi_sv_warm(j (6, 6), out (6,), p (P2_SIZE,))`` the point core uses:
    warm-started from the right singular vectors kept in ``p`` (for the tests)."""
    _point_core()
    return _JACOBI_SV_WARM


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
        self.solve_point = {
            "twa": self._solve_twa,
            "rmrc": self._solve_full,
            "augmented": self._solve_full,
        }[state.method.fused]
        self._core = _numba_core() if backend == "numba" else _twa_core_py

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
        """Singular values of the cached Jacobian (one SVD per posture)."""
        if self._sigma is None:
            self._sigma = np.linalg.svd(self._kin[0], compute_uv=False)
        return self._sigma

    # ------------------------------------------------------------------ twa, whole stretches

    @property
    def advances(self) -> bool:
        """Whether :meth:`advance_twa` applies (the numba backend of the twa core)."""
        return self.backend == "numba" and self.state.method.fused == "twa"

    def advance_twa(self, i, stop, q, w_prof, k_prof, table, progress=None):
        """Points ``i .. stop-1`` (``i ≥ 1``) with the compiled point core: one compiled call
        per Pinocchio pass, the records written into ``table`` (rows of
        :func:`twa_pin.twa.point.record_columns`) and ``progress(i, N)`` every 256 points.

        Returns:
            ``(i, q, why)``: the next point to solve, the posture there, and ``None`` (reached
            ``stop``), ``"fail"`` (point ``i`` stops the run; its row holds its record) or
            ``"fallback"`` (point ``i`` needs a reference iteration: the caller solves it with
            :attr:`solve_point`; the latch and the kinematics are restored to its start).
        """
        state, s = self.state, self.state.settings
        core = _point_core()
        if self._prm2 is None:  # kept across calls: a run advanced in pieces equals one run
            self._prm2 = np.zeros(P2_SIZE)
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
        cfj, ufp = pin.computeFrameJacobian, pin.updateFramePlacement
        model, data, frame = self.model, self.data, self.frame
        pd, ed, n_points = self.pd, self.ed, len(state.path)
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

    # ------------------------------------------------------------------ twa

    def _singularity_term(self, q, k):
        """The reference's h_S at ``q`` (latch update included) or ``None`` when zero."""
        latch = self.state.latch
        ps = indices_from_sigma(self.sigma()).ps
        if latch.update(q, ps):
            return latch.term(q, ps, k)
        return None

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
