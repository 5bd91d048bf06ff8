"""The redundancy map: what every spin ψ about the tool axis offers, point by point.

For every path point ``k`` and ψ sample ``s`` the target frame is ``R_path(k) · Rz(ψ_s)``
(as in :mod:`twa_pin.planning.planner`); every IK solution within the joint limits is examined
and the map keeps, over path index × ψ:

* ``feasible`` — some branch (or multi-turn copy) lies within the limits;
* ``limit_distance`` — the best, over those branches, of the smallest joint distance to a
  limit ``min_i min(q_i − θmin_i, θmax_i − q_i)`` [rad];
* ``ps`` — ω_ps (eq. 4.6) of that best branch;
* ``mom`` — ω_mom (eq. 4.4) of that best branch.

:func:`twa_pin.viz.plots.plot_redundancy_map` draws one field and, over it, the ψ followed by
trajectories (:func:`trajectory_psi`: the spin of the reached TCP x axis about ``e`` relative
to the path's reference frame, ``ψ = atan2(x·y_ref, x·x_ref)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model.kinematics import tcp_pose
from ..model.robot import Robot
from ..paths.toolpath import ToolPath
from ..twa.result import Result
from .choices import MAP_FIELDS
from .planner import ladder_pieces, psi_samples, release_heap

__all__ = ["FIELDS", "RedundancyMap", "redundancy_map", "trajectory_psi"]

FIELDS = MAP_FIELDS  # the names live in .choices (the parser reads them, numpy-free)


@dataclass
class RedundancyMap:
    """Fields over path index × ψ sample (``N`` points, ``S`` samples).

    Attributes:
        robot: the robot (with its tool) the map was computed for.
        path: the tool path (base frame).
        psi: ψ samples, shape ``(S,)`` [rad].
        feasible: shape ``(N, S)``, bool: some IK branch within limits.
        limit_distance: shape ``(N, S)`` [rad]: best smallest distance to a joint limit; NaN
            where infeasible.
        ps: shape ``(N, S)``: ω_ps of the branch of ``limit_distance``; NaN where infeasible.
        mom: shape ``(N, S)``: ω_mom of that branch (SI, TCP Jacobian); NaN where infeasible.
    """

    robot: Robot
    path: ToolPath
    psi: np.ndarray
    feasible: np.ndarray
    limit_distance: np.ndarray
    ps: np.ndarray
    mom: np.ndarray | None = None

    def field(self, name: str) -> np.ndarray:
        """One field by name (``feasible``, ``limit_distance``, ``ps``, ``mom``), ``(N, S)``."""
        if name not in FIELDS:
            raise InputError(f"unknown field {name!r}; known: {', '.join(FIELDS)}")
        return getattr(self, name)


def redundancy_map(
    robot: Robot, path: ToolPath, psi_step: float = math.radians(5.0)
) -> RedundancyMap:
    """The redundancy map of ``path`` for ``robot`` (module docstring).

    Args:
        robot: the robot with its tool.
        path: the tool path in the base frame.
        psi_step: ψ sampling step [rad].
    """
    grid = psi_samples(psi_step)
    n_pts, n_psi = len(path), len(grid)
    step = 2 * math.pi / n_psi
    best = np.full((n_pts, n_psi), -np.inf)
    ps = np.full((n_pts, n_psi), np.nan)
    mom = np.full((n_pts, n_psi), np.nan)
    # piece by piece (a few thousand target frames each): memory stays O(points × ψ)
    for piece in ladder_pieces(robot, path, psi_step=psi_step, singularity_index="ps"):
        q, layer, index = piece.q, piece.layer, piece.index
        if not len(q):
            continue
        dist = np.min(np.minimum(q - robot.lower, robot.upper - q), axis=1)
        col = np.rint(grid[piece.psi_index] / step).astype(int) % n_psi
        order = np.lexsort((dist, col, layer))  # per point and column, the best comes last
        key = layer[order] * n_psi + col[order]
        pick = order[np.r_[key[1:] != key[:-1], True]]
        best[layer[pick], col[pick]] = dist[pick]
        ps[layer[pick], col[pick]] = index[pick]
        mom[layer[pick], col[pick]] = _mom(robot, q[pick])
    release_heap()  # the pieces' freed temporaries
    feasible = np.isfinite(best)
    best[~feasible] = np.nan
    return RedundancyMap(robot, path, grid, feasible, best, ps, mom)


def _mom(robot: Robot, q: np.ndarray) -> np.ndarray:
    """ω_mom (eq 4.4) of postures ``(M, n)``: batched DH Jacobians where the robot has a DH
    table, else Pinocchio one by one."""
    from ..model.ik import singularity_indices_batch, tcp_jacobian_batch

    if getattr(robot, "dh", None) is not None:
        return singularity_indices_batch(tcp_jacobian_batch(robot, q)[1])[0]
    from ..model.kinematics import tcp_kinematics

    jac = np.array([tcp_kinematics(robot, qi)[1] for qi in q])
    return singularity_indices_batch(jac)[0]


def trajectory_psi(robot: Robot, result: Result) -> np.ndarray:
    """ψ of every posture of ``result``: spin of its TCP x axis about the path's tool axis.

    ``ψ_k = atan2(x_k · y_ref,k, x_k · x_ref,k)`` with ``[x_ref, y_ref, e]`` the reference frame
    of :meth:`ToolPath.rotations`, wrapped to ``[0, 2π)``, shape ``(N,)`` [rad].
    """
    rot = result.path.rotations()
    out = np.empty(len(result))
    for k, q in enumerate(result.q):
        x = tcp_pose(robot, q).rotation[:, 0]
        out[k] = math.atan2(float(x @ rot[k][:, 1]), float(x @ rot[k][:, 0]))
    return np.mod(out, 2 * math.pi)
