"""One path point of Algorithm 3.1, the reference implementation: the state carried along the
path (:class:`FollowState`), the record kept of a point (:class:`PointRecord`), one line-9
displacement (:func:`reference_step`) and the iteration over one point
(:func:`solve_point_reference`).

:func:`twa_pin.twa.follow.follow_path` drives these along a path; the fused kernel
(:mod:`twa_pin.twa.fast`) receives the same :class:`FollowState` and falls back to
:func:`reference_step` for the iterations it does not fuse.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..model.kinematics import indices_from_sigma, tcp_kinematics
from ..model.robot import Robot
from ..paths.toolpath import ToolPath
from .clearance import clearance_term
from .iteration import iteration_budget, should_stop, step_scale
from .projectors import TaskType, get_task, task_projector
from .secondary import SingularityLatch, joint_limit_term, self_motion_gradient
from .settings import Settings
from .solvers import Method, StepInput, get_method
from .task_error import orientation_error, task_error, tilt_angle

__all__ = [
    "FollowState",
    "PointRecord",
    "PointRecords",
    "record_columns",
    "carries_secondary",
    "reference_step",
    "rot_z",
    "solve_point_reference",
]


@dataclass
class PointRecord:
    """What is kept of one path point.

    Attributes:
        q: ``(n,)`` posture reached [rad].
        iterations: line-9 steps taken.
        pos_error: ``‖p_d − p‖`` at ``q`` [m].
        tilt: angle between the tool axis and ``e_d`` [rad].
        orient: eq. (3.22) orientation error (dimensionless).
        sigma: ``(6,)`` singular values of the TCP Jacobian at ``q``.
        parts: ``(3,)`` summed norms of the task, joint-limit and singularity parts (eq. 4.10).
        tcp: ``(3,)`` TCP position, base frame [m].
        axis: ``(3,)`` tool axis, base frame.
        damped: a damped pseudo-inverse was used.
        sing_active: the singularity term acted.
    """

    q: np.ndarray
    iterations: int
    pos_error: float
    tilt: float
    orient: float
    sigma: np.ndarray
    parts: np.ndarray
    tcp: np.ndarray
    axis: np.ndarray
    damped: bool
    sing_active: bool


def record_columns(n: int, n_sigma: int) -> dict[str, slice]:
    """Column slices of :attr:`PointRecords.table` for ``n`` joints and ``n_sigma`` singular
    values: ``q``, ``iterations``, ``pos_error``, ``tilt``, ``orient``, ``sigma``, ``parts``,
    ``tcp``, ``axis``, ``damped``, ``sing_active`` in that order (the fused kernel writes rows
    of this layout, :mod:`twa_pin.twa.fast`)."""
    widths = [
        ("q", n),
        ("iterations", 1),
        ("pos_error", 1),
        ("tilt", 1),
        ("orient", 1),
        ("sigma", n_sigma),
        ("parts", 3),
        ("tcp", 3),
        ("axis", 3),
        ("damped", 1),
        ("sing_active", 1),
    ]
    cols, at = {}, 0
    for name, width in widths:
        cols[name] = slice(at, at + width)
        at += width
    return cols


class PointRecords:
    """The records of a whole path in one float table (one row per point), filled point by
    point: what :class:`PointRecord` holds, without one Python object per point (27 floats,
    216 bytes a point for a 6-joint robot).

    Attributes:
        table: ``(N, columns)`` float array, layout :func:`record_columns`.
        q: ``(N, n)`` postures [rad]; ``iterations`` ``(N,)``; ``pos_error`` [m], ``tilt``
            [rad], ``orient`` ``(N,)``; ``sigma`` ``(N, n_sigma)``; ``parts`` ``(N, 3)``
            [rad]; ``tcp`` [m], ``axis`` ``(N, 3)``; ``damped``, ``sing_active`` ``(N,)``
            (1.0 / 0.0): views into ``table``.
    """

    def __init__(self, n_points: int, n: int, n_sigma: int = 6):
        self.columns = record_columns(n, n_sigma)
        width = max(sl.stop for sl in self.columns.values())
        self.table = np.zeros((n_points, width))
        for name, sl in self.columns.items():
            view = self.table[:, sl]
            setattr(self, name, view[:, 0] if sl.stop - sl.start == 1 and name != "q" else view)

    def store(self, i: int, rec: PointRecord) -> None:
        """Row ``i`` from one :class:`PointRecord`."""
        self.q[i] = rec.q
        self.iterations[i] = rec.iterations
        self.pos_error[i] = rec.pos_error
        self.tilt[i] = rec.tilt
        self.orient[i] = rec.orient
        self.sigma[i] = rec.sigma
        self.parts[i] = rec.parts
        self.tcp[i] = rec.tcp
        self.axis[i] = rec.axis
        self.damped[i] = rec.damped
        self.sing_active[i] = rec.sing_active

    def record(self, i: int) -> PointRecord:
        """Row ``i`` as a :class:`PointRecord`."""
        return PointRecord(
            q=self.q[i].copy(),
            iterations=int(self.iterations[i]),
            pos_error=float(self.pos_error[i]),
            tilt=float(self.tilt[i]),
            orient=float(self.orient[i]),
            sigma=self.sigma[i].copy(),
            parts=self.parts[i].copy(),
            tcp=self.tcp[i].copy(),
            axis=self.axis[i].copy(),
            damped=bool(self.damped[i]),
            sing_active=bool(self.sing_active[i]),
        )


def rot_z(angle: float) -> np.ndarray:
    """``Rz(angle)``, ``(3, 3)``."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass
class FollowState:
    """What Algorithm 3.1 carries from point to point along one path.

    Attributes:
        robot: the robot (its Pinocchio ``data`` is the work space of the kinematics).
        path: the tool path, base frame.
        settings: the run's checked :class:`Settings`.
        method: the registry entry of ``settings.method``.
        task: the Table 3.6 task of ``settings.task``.
        spin_free: the 5-D task error is used (a spin-free method whose task leaves the spin
            free); otherwise the full pose against :meth:`ToolPath.rotations`.
        rotations: ``(N, 3, 3)`` desired frames, or ``None`` when spin-free.
        mid: ``(n,)`` reference posture θ̄ of the joint-limit term [rad].
        latch: the θ_Ts latch of eq. (4.9).
        theta_v: virtual joint angle about the tool axis [rad] (virtual-joint methods).
        first_point_from_seed: the first point is solved to tolerance from a seed.
        clearance: the workcell's clearance task (:class:`twa_pin.twa.clearance.ClearanceTask`,
            #16), whose displacement along the spin joins h_J; ``None``: off.
    """

    robot: Robot
    path: ToolPath
    settings: Settings
    method: Method = field(init=False)
    task: TaskType = field(init=False)
    spin_free: bool = field(init=False)
    rotations: np.ndarray | None = field(init=False)
    mid: np.ndarray = field(init=False)
    latch: SingularityLatch = field(init=False)
    theta_v: float = 0.0
    first_point_from_seed: bool = True
    clearance: object | None = None

    def __post_init__(self):
        s = self.settings
        self.method = get_method(s.method)
        self.task = get_task(s.task)
        # a spin-free method whose task leaves the spin free (rot_dim 0 or 2) uses the tilt
        # error; a 1-D or 3-D orientation task needs the full desired frame like the baselines
        self.spin_free = self.method.spin_free and self.task.rot_dim in (0, 2)
        self.rotations = None if self.spin_free else self.path.rotations()
        robot = self.robot
        self.mid = robot.mid if s.q_ref is None else robot.check_q(s.q_ref, "q_ref")
        self.latch = SingularityLatch(s.omega_o)

    def desired_rotation(self, i: int) -> np.ndarray | None:
        """Full desired frame of point ``i`` for the full-pose methods, else ``None``.

        With the virtual joint the virtual end-effector is ``Q Rz(θ_v)``, so the actual tool
        must reach ``R_d Rz(−θ_v)``."""
        if self.rotations is None:
            return None
        r = self.rotations[i]
        return r @ rot_z(-self.theta_v) if self.method.virtual_joint else r

    def budget(self, i: int) -> tuple[int | None, int]:
        """``(fixed, cap)`` of point ``i`` (:func:`twa_pin.twa.iteration.iteration_budget`)."""
        s = self.settings
        return iteration_budget(i, s.fixed_iterations, s.max_iter, self.first_point_from_seed)


def singularity_term(
    state: FollowState, jac, e, q, k, sigma: Callable[[], np.ndarray]
) -> np.ndarray:
    """``h_S`` at ``q`` ``(n,)`` [rad]: eq. (4.9) through the latch, or the self-motion
    gradient of :func:`twa_pin.twa.secondary.self_motion_gradient`; zeros when ``k = 0``
    (``k`` may be negative: chapter 6's unfloored Test C)."""
    s, robot = state.settings, state.robot
    if not np.any(k != 0):
        return np.zeros(robot.n)
    if s.singularity_task == "thesis":
        ps = indices_from_sigma(sigma()).ps
        if state.latch.update(q, ps):
            return state.latch.term(q, ps, k)
        return np.zeros(robot.n)
    u, slope = self_motion_gradient(
        lambda x: tcp_kinematics(robot, x)[1], q, jac, e, s.singularity_task
    )
    tcp_kinematics(robot, q)  # restore robot.data at q
    return slope * (k * u)


def carries_secondary(settings, it: int) -> bool:
    """Whether iteration ``it`` of a point carries the secondary term ``h``
    (:attr:`twa_pin.twa.settings.Settings.redundant_step`): the first one, or every one."""
    return it == 0 or settings.redundant_step == "every"


def reference_step(
    state: FollowState,
    jac,
    t,
    e,
    q,
    w,
    k,
    sigma: Callable[[], np.ndarray],
    secondary: bool = True,
) -> tuple[np.ndarray, np.ndarray, bool]:
    """One line-9 displacement of the registry's method, scaled to ``max_step``.

    Args:
        jac: ``(6, n)`` TCP Jacobian ``[v; ω]`` at ``q``; ``t`` ``(6,)`` task twist error;
            ``e`` ``(3,)`` tool axis; ``w``, ``k`` ``(n,)`` weights; ``sigma()`` the singular
            values of ``jac`` (called only when needed).
        secondary: ``False`` for a task-only correction (``h = 0``: no h_J, no clearance
            term, no h_S and no latch update; :func:`carries_secondary`).

    Returns:
        ``(dq (n,) over the real joints, parts (3,), damped)``; a virtual joint's share is
        added to ``state.theta_v``.
    """
    s = state.settings
    if secondary:
        h_j = joint_limit_term(q, state.mid, w)
        if state.clearance is not None:  # the clearance task along the spin, with the h_J part
            h_j = h_j + clearance_term(state.clearance, q, jac, e)[0]
        h_s = singularity_term(state, jac, e, q, k, sigma)
    else:
        h_j = h_s = np.zeros(state.robot.n)
    proj = task_projector(state.task, e)
    st = state.method.step(StepInput(jac, t, e, proj, h_j, h_s, s.damping))
    scale = step_scale(st.dq, s.max_step)
    dq = st.dq
    if state.method.virtual_joint:
        state.theta_v += scale * dq[-1]
        dq = dq[:-1]
    return scale * dq, st.parts * scale, st.damped


def solve_point_reference(
    state: FollowState, i: int, q: np.ndarray, w: np.ndarray, k: np.ndarray
) -> PointRecord:
    """Iterate Algorithm 3.1 on point ``i`` from ``q`` (the reference loop)."""
    s, robot = state.settings, state.robot
    p_d, e_d = state.path.p[i], state.path.e[i]
    parts_sum = np.zeros(3)
    damped_any = sing_any = False
    fixed, cap = state.budget(i)
    grad_task = s.singularity_task != "thesis" and bool(np.any(k != 0))
    it = 0
    while True:
        pose, jac = tcp_kinematics(robot, q)
        t, ep, eo = task_error(pose, p_d, e_d, state.desired_rotation(i))
        if should_stop(it, cap, fixed, ep, eo, s.tol_pos, s.tol_tilt):
            break
        e = pose.rotation[:, 2].copy()
        dq, parts, damped = reference_step(
            state,
            jac,
            t,
            e,
            q,
            w,
            k,
            lambda jac=jac: np.linalg.svd(jac, compute_uv=False),
            carries_secondary(s, it),
        )
        q = q + dq
        parts_sum += parts
        damped_any |= damped
        sing_any |= state.latch.active or grad_task
        it += 1
    axis = pose.rotation[:, 2].copy()
    tilt = tilt_angle(axis, e_d)
    return PointRecord(
        q=q,
        iterations=it,
        pos_error=ep,
        tilt=tilt,
        orient=orientation_error(pose.rotation, state.desired_rotation(i), tilt),
        sigma=np.linalg.svd(jac, compute_uv=False),
        parts=parts_sum,
        tcp=pose.translation.copy(),
        axis=axis,
        damped=damped_any,
        sing_active=sing_any,
    )
