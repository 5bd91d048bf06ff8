"""Global planner over the free spin ψ: IK ladder + dynamic programming (beyond the thesis).

At every path point ``k`` the tool may spin by ψ about its axis ``e`` without changing the
task (SPEC §1). The planner samples ψ every ``psi_step`` and asks for the full TCP frame::

    R_d(k, ψ) = R_path(k) · Rz(ψ),     p_d(k)

(``R_path`` from :meth:`twa_pin.paths.toolpath.ToolPath.rotations`, z = e). Every IK solution of
every sample — all closed-form branches and their multi-turn copies for Pieper arms
(:mod:`twa_pin.model.ik`), numeric solutions otherwise — that lies within the joint limits is a
*rung* of layer ``k`` of a ladder graph. A path through the ladder takes one rung per layer;
its cost is::

    Σ_k  ‖q_{k+1} − q_k‖²_W  (or  max_i W_i |Δq_i|)   +   Σ_k  λ · ω(q_k)

with ω = ω_ps (eq. 4.6) or ω_cond (eq. 4.5) of the TCP Jacobian, subject to the joint-speed
limits ``|Δq_i| ≤ v_max_i · Δt_k``. The first rung is free (the planner picks its own start
posture, SPEC §5). :func:`ladder_search` finds the optimum exactly by dynamic programming,
keeping only node arrays and one back-pointer per node (memory ``O(points × rungs)``), and
doing the layer-to-layer minimum by numpy broadcasting over chunks of nearby rungs, each
against the previous rungs inside its bounding box grown by the step bounds (exact: the
others violate a speed limit). :func:`ladder_search_reference` is the plain per-edge version.

Arms without a closed form (UR5, Panda, any URDF) get their rungs from :func:`numeric_ik`,
seeded by the previous point's solutions of the same ψ sample: correct but much slower, and
it finds the branches its seeds lead to, not necessarily all.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..display import fmt, html_table, text_headline
from ..errors import InputError, UnreachablePoint
from ..model.ik import (
    analytic_ik_batch,
    multi_turn_copies,
    numeric_ik,
    pieper_geometry,
    singularity_indices_batch,
    supports_analytic_ik,
    tcp_jacobian_batch,
)
from ..model.kinematics import singularity_indices, tcp_kinematics
from ..model.robot import Robot
from ..paths.toolpath import ToolPath
from ..twa.result import Result
from ..twa.task_error import orientation_error

__all__ = [
    "GlobalPlan",
    "Ladder",
    "LadderSolution",
    "PlannerStats",
    "build_ladder",
    "ladder_search",
    "ladder_search_reference",
    "plan_global",
    "psi_samples",
    "refine_plan",
    "target_frames",
]

NORMS = ("squared", "max")
INDICES = ("ps", "cond")
NO_TRANSITION = "no rung reachable from the previous point within the speed limits"


# --------------------------------------------------------------------------- the ladder


@dataclass
class Ladder:
    """IK solutions of every ψ sample of every path point, one layer per point.

    Attributes:
        q: per layer, the rungs' joint coordinates, shape ``(K_k, n)`` [rad] / [m].
        psi: per layer, the ψ sample of each rung, shape ``(K_k,)`` [rad].
        penalty: per layer, the node cost ``λ · ω`` of each rung, shape ``(K_k,)``.
        index: per layer, ω_ps or ω_cond of each rung (before weighting), shape ``(K_k,)``.
        psi_grid: the ψ samples, shape ``(S,)`` [rad].
        ik_time: time spent on IK and indices [s].
    """

    q: list[np.ndarray]
    psi: list[np.ndarray]
    penalty: list[np.ndarray]
    index: list[np.ndarray]
    psi_grid: np.ndarray
    ik_time: float = 0.0

    def __len__(self) -> int:
        return len(self.q)

    @property
    def sizes(self) -> np.ndarray:
        """Rungs per layer, shape ``(N,)``."""
        return np.array([len(x) for x in self.q], dtype=int)


def psi_samples(psi_step: float) -> np.ndarray:
    """ψ samples ``0, step, 2·step, …`` below 2π, shape ``(S,)`` [rad]; ``step`` in [rad]."""
    if not (math.isfinite(psi_step) and 0 < psi_step <= 2 * math.pi):
        raise InputError(f"psi_step must be in (0, 2π] rad, got {psi_step}")
    count = max(1, int(round(2 * math.pi / psi_step)))
    return np.arange(count) * (2 * math.pi / count)


def target_frames(path: ToolPath, psi: ArrayLike) -> np.ndarray:
    """Target TCP poses ``[R_path(k)·Rz(ψ_s), p(k)]``, shape ``(N, S, 4, 4)``, base frame [m]."""
    psi = np.atleast_1d(np.asarray(psi, dtype=float))
    rot = path.rotations()  # (N, 3, 3)
    c, s = np.cos(psi), np.sin(psi)
    x = rot[:, None, :, 0] * c[None, :, None] + rot[:, None, :, 1] * s[None, :, None]
    y = rot[:, None, :, 1] * c[None, :, None] - rot[:, None, :, 0] * s[None, :, None]
    out = np.zeros((len(path), psi.size, 4, 4))
    out[..., :3, 0] = x
    out[..., :3, 1] = y
    out[..., :3, 2] = rot[:, None, :, 2]
    out[..., :3, 3] = path.p[:, None, :]
    out[..., 3, 3] = 1.0
    return out


def build_ladder(
    robot: Robot,
    path: ToolPath,
    *,
    psi_step: float = math.radians(5.0),
    singularity_weight: float = 1e-4,
    singularity_index: str = "ps",
    numeric_seeds: int = 4,
) -> Ladder:
    """IK of every ψ sample of every point, limits applied, node penalties computed.

    Args:
        robot: the robot with its tool.
        path: the tool path (base frame).
        psi_step: ψ sampling step [rad].
        singularity_weight: λ of the node cost ``λ · ω`` (0 skips the Jacobians).
        singularity_index: ``"ps"`` (ω_ps, eq. 4.6) or ``"cond"`` (ω_cond, eq. 4.5).
        numeric_seeds: random seeds per pose for arms without closed form.
    """
    if singularity_index not in INDICES:
        raise InputError(f"singularity_index {singularity_index!r}; known: {', '.join(INDICES)}")
    if not (math.isfinite(singularity_weight) and singularity_weight >= 0):
        raise InputError(f"singularity_weight must be >= 0, got {singularity_weight}")
    start = time.perf_counter()
    grid = psi_samples(psi_step)
    poses = target_frames(path, grid)
    if supports_analytic_ik(robot):
        q, layer, psi_idx, src = _ladder_analytic(robot, poses)
    else:
        q, layer, psi_idx = _ladder_numeric(robot, poses, numeric_seeds)
        src = np.arange(len(q))
    index = _node_index(robot, q, src, singularity_index, singularity_weight > 0)
    finite = np.isfinite(index)
    q, layer, psi_idx, index = q[finite], layer[finite], psi_idx[finite], index[finite]
    cuts = np.searchsorted(layer, np.arange(1, len(path)))
    split = [np.split(a, cuts) for a in (q, grid[psi_idx], index)]
    return Ladder(
        q=split[0],
        psi=split[1],
        penalty=[singularity_weight * x for x in split[2]],
        index=split[2],
        psi_grid=grid,
        ik_time=time.perf_counter() - start,
    )


def _ladder_analytic(robot: Robot, poses: np.ndarray):
    """All branches and multi-turn copies within limits; rows ordered by layer."""
    n_pts, n_psi = poses.shape[:2]
    sols = analytic_ik_batch(robot, poses.reshape(-1, 4, 4)).reshape(-1, robot.n)
    q, rows = multi_turn_copies(sols, robot.lower, robot.upper, robot.revolute)
    # multi_turn_copies drops NaN rows first: map back to the original row numbers
    # (rows come out in input order, so layers stay sorted)
    valid = np.flatnonzero(np.all(np.isfinite(sols), axis=1))
    src = valid[rows]
    pose = src // 8
    # the two wrist solutions (i5) of a perpendicular wrist share their singular values
    group = src // 2 if wrist_flip_symmetric(robot) else src
    return q, pose // n_psi, pose % n_psi, group


def wrist_flip_symmetric(robot: Robot) -> bool:
    """Whether the two wrist branches of a Pieper arm have Jacobians with equal singular
    values: axis 5 normal to axes 4 and 6 (twists ±90°), so it flips sign between them."""
    geo = pieper_geometry(robot)
    return bool(abs(geo.n4[2, 2]) < 1e-12 and abs(geo.n5[2, 2]) < 1e-12)


def _ladder_numeric(robot: Robot, poses: np.ndarray, n_random: int):
    """Numeric IK per sample, seeded by the previous point's solutions of the same sample."""
    n_pts, n_psi = poses.shape[:2]
    qs, layers, psis = [], [], []
    previous: list[np.ndarray] = [np.zeros((0, robot.n))] * n_psi
    for k in range(n_pts):
        for s in range(n_psi):
            seeds = np.vstack([previous[s], robot.mid[None]])
            extra = n_random if k == 0 or not previous[s].size else 0
            sol = numeric_ik(robot, poses[k, s], seeds, n_random=0, seed=k * n_psi + s).q
            if extra:
                more = numeric_ik(robot, poses[k, s], None, n_random=extra, seed=k * n_psi + s)
                sol = np.vstack([sol, more.q]) if sol.size else more.q
            previous[s] = sol
            qs.append(sol)
            layers.append(np.full(len(sol), k))
            psis.append(np.full(len(sol), s))
    return np.vstack(qs), np.concatenate(layers), np.concatenate(psis)


def _node_index(
    robot: Robot, q: np.ndarray, src: np.ndarray, which: str, needed: bool
) -> np.ndarray:
    """ω_ps or ω_cond of every row of ``q`` (zeros when not needed), shape ``(M,)``.

    ``src (M,)`` groups rows that are 2π copies of one IK solution (non-decreasing): they
    share their Jacobian, which is computed once per group.
    """
    if not needed or not len(q):
        return np.zeros(len(q))
    if robot.dh is not None:
        first = np.flatnonzero(np.r_[True, src[1:] != src[:-1]])
        inverse = np.cumsum(np.r_[False, src[1:] != src[:-1]])
        _, jac = tcp_jacobian_batch(robot, q[first])
        _, cond, ps = singularity_indices_batch(jac)
        return (ps if which == "ps" else cond)[inverse.reshape(-1)]
    out = np.empty(len(q))
    for i, qi in enumerate(q):
        idx = singularity_indices(tcp_kinematics(robot, qi)[1])
        out[i] = idx.ps if which == "ps" else idx.cond
    return out


# --------------------------------------------------------------------------- search


class LadderSolution(NamedTuple):
    """The optimal path through a ladder.

    Attributes:
        index: chosen rung of each layer, shape ``(N,)`` (ints).
        cost: total cost of the path (edges + node penalties).
        feasible_layers: number of layers reached with a finite cost (``N`` on success).
    """

    index: np.ndarray
    cost: float
    feasible_layers: int


def _check_ladder(q_layers, penalties, dq_max, weights):
    if len(q_layers) == 0:
        raise InputError("the ladder has no layer")
    if len(penalties) != len(q_layers):
        raise InputError(f"{len(penalties)} penalty arrays for {len(q_layers)} layers")
    n = np.asarray(q_layers[0]).reshape(len(q_layers[0]), -1).shape[1]
    bound = np.broadcast_to(
        np.asarray(np.inf if dq_max is None else dq_max, dtype=float), (len(q_layers) - 1, n)
    )
    w = np.broadcast_to(np.asarray(1.0 if weights is None else weights, dtype=float), (n,))
    if np.any(bound < 0) or np.any(w < 0):
        raise InputError("dq_max and weights must be >= 0")
    return n, bound, w


def _unreachable(k: int, why: str) -> UnreachablePoint:
    return UnreachablePoint(k, math.inf, f"path point {k}: {why}")


def ladder_search(
    q_layers: list[np.ndarray],
    penalties: list[np.ndarray],
    dq_max: ArrayLike | None = None,
    *,
    weights: ArrayLike | None = None,
    norm: str = "squared",
    chunk: int = 16,
) -> LadderSolution:
    """Exact dynamic programming over a ladder graph, vectorised (see the module docstring).

    Edge cost between rungs ``a`` (layer k) and ``b`` (layer k+1) with ``Δ = q_b − q_a``:
    ``Σ_i w_i Δ_i²`` (``norm="squared"``) or ``max_i w_i |Δ_i|`` (``"max"``); the edge exists
    only if ``|Δ_i| ≤ dq_max[k, i]`` for every joint. Node cost: ``penalties[k][b]``. The
    first layer is free.

    Args:
        q_layers: per layer, rungs ``(K_k, n)`` [rad] / [m].
        penalties: per layer, node costs ``(K_k,)`` (``inf`` forbids a rung).
        dq_max: joint-step bounds, shape ``(n,)`` or ``(N−1, n)`` [rad]; ``None``: no bound.
        weights: joint weights ``w``, shape ``(n,)`` (default ones).
        norm: ``"squared"`` or ``"max"``.
        chunk: rungs of layer k+1 handled per broadcast (memory ``chunk × window × 8`` bytes).

    Returns:
        :class:`LadderSolution`.

    Raises:
        UnreachablePoint: a layer without rungs, or without any rung reachable from the
            previous layer within the speed limits (``index`` = that layer).
    """
    if norm not in NORMS:
        raise InputError(f"norm {norm!r}; known: {', '.join(NORMS)}")
    n, bound, w = _check_ladder(q_layers, penalties, dq_max, weights)
    cost = np.asarray(penalties[0], dtype=float).copy()
    backs: list[np.ndarray] = []
    for k in range(len(q_layers)):
        if len(q_layers[k]) == 0 or not np.any(np.isfinite(penalties[k])):
            raise _unreachable(k, "no IK solution within the joint limits at any ψ sample")
        if k == 0:
            continue
        step, back = _layer_step(
            np.asarray(q_layers[k - 1], float),
            cost,
            np.asarray(q_layers[k], float),
            bound[k - 1],
            w,
            norm,
            chunk,
        )
        cost = step + np.asarray(penalties[k], dtype=float)
        if not np.any(np.isfinite(cost)):
            raise _unreachable(
                k, "no rung reachable from the previous point within the speed limits"
            )
        backs.append(back)
    return LadderSolution(_backtrack(cost, backs), float(np.min(cost)), len(q_layers))


def _backtrack(cost: np.ndarray, backs: list[np.ndarray]) -> np.ndarray:
    idx = np.empty(len(backs) + 1, dtype=int)
    idx[-1] = int(np.argmin(cost))
    for k in range(len(backs) - 1, -1, -1):
        idx[k] = backs[k][idx[k + 1]]
    return idx


def _layer_step(prev_q, prev_cost, next_q, bound, w, norm, chunk):
    """Best predecessor of every rung of the next layer: ``(cost (K,), back (K,))``.

    The next layer's rungs are cut into chunks of nearby postures (grid order, see
    :func:`_grid_order`); a chunk can only be reached from the previous rungs inside its
    bounding box grown by the step bounds (tested on the most selective joints), and only
    those enter the broadcast. The pruning is exact: every other edge violates a bound. All
    chunks of a layer go through one ``(chunks, chunk, window)`` broadcast, the window padded
    to the largest candidate set.
    """
    alive = np.flatnonzero(np.isfinite(prev_cost))
    prev_q, prev_cost = prev_q[alive], prev_cost[alive]
    k_next = len(next_q)
    best = np.full(k_next, np.inf)
    back = np.full(k_next, -1, dtype=np.int64)
    finite_bound = np.isfinite(bound)
    if not np.any(finite_bound):
        for start in range(0, k_next, chunk):
            rows = np.arange(start, min(start + chunk, k_next))
            total = _edge_costs(next_q[rows][None], prev_q[None], prev_cost[None], bound, w, norm)
            _keep_best(total[0], rows, np.arange(len(prev_q)), alive, best, back)
        return best, back
    order = _grid_order(next_q, bound)
    n_chunks = -(-k_next // chunk)
    rows = np.resize(order, n_chunks * chunk).reshape(n_chunks, chunk)  # repeats pad the tail
    q_chunks = next_q[rows]  # (C, B, n)
    sel = _selective_joints(prev_q, bound)
    lo = q_chunks[:, :, sel].min(axis=1) - bound[sel]
    hi = q_chunks[:, :, sel].max(axis=1) + bound[sel]
    pq = prev_q[None, :, sel]
    mask = np.all((pq >= lo[:, None, :]) & (pq <= hi[:, None, :]), axis=2)  # (C, K_prev)
    counts = mask.sum(axis=1)
    width = int(counts.max()) if counts.size else 0
    if width == 0:
        return best, back
    cand = np.argsort(~mask, axis=1, kind="stable")[:, :width]  # candidates first
    pad = np.arange(width)[None, :] >= counts[:, None]
    c_win = np.where(pad, np.inf, prev_cost[cand])
    total = _edge_costs(q_chunks, prev_q[cand], c_win, bound, w, norm)  # (C, B, W)
    arg = np.argmin(total, axis=2)
    val = np.take_along_axis(total, arg[..., None], axis=2)[..., 0]
    ok = np.isfinite(val)
    src = np.take_along_axis(cand, arg, axis=1)
    best[rows[ok]] = val[ok]
    back[rows[ok]] = alive[src[ok]]
    return best, back


def _keep_best(total, rows, cand, alive, best, back):
    arg = np.argmin(total, axis=1)
    val = total[np.arange(len(rows)), arg]
    ok = np.isfinite(val)
    best[rows[ok]] = val[ok]
    back[rows[ok]] = alive[cand[arg[ok]]]


def _selective_joints(prev_q: np.ndarray, bound: np.ndarray, count: int = 3) -> np.ndarray:
    """The ``count`` joints with the largest spread over step bound (finite bounds only)."""
    spread = np.ptp(prev_q, axis=0) if len(prev_q) else np.zeros(len(bound))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(bound), spread / np.maximum(bound, 1e-300), -1.0)
    return np.argsort(-ratio, kind="stable")[:count]


def _grid_order(q: np.ndarray, bound: np.ndarray) -> np.ndarray:
    """Row order that keeps nearby postures together: lexicographic in cells of ``2·bound``.

    Joints without a finite bound are ignored; the joint with the most cells varies fastest
    (by value, not by cell), so consecutive rows form tight bounding boxes.
    """
    finite = np.flatnonzero(np.isfinite(bound) & (bound > 0))
    if not finite.size or not len(q):
        return np.arange(len(q))
    cells = np.floor(q[:, finite] / (2 * bound[finite]))
    spread = np.ptp(cells, axis=0)
    fastest = int(np.argmax(spread))
    keys = [q[:, finite[fastest]]]
    keys += [cells[:, j] for j in np.argsort(spread) if j != fastest]
    return np.lexsort(keys)


def _edge_costs(q_chunks, p_win, c_win, bound, w, norm) -> np.ndarray:
    """``c_a + edge(a, b)`` for chunks ``(C, B, n)`` of rungs ``b`` and windows ``(C, W, n)``
    of rungs ``a`` with costs ``c_win (C, W)``: shape ``(C, B, W)``.

    Infeasible edges (a joint step above its bound) are ``inf``.
    """
    shape = (q_chunks.shape[0], q_chunks.shape[1], p_win.shape[1])
    edge = np.zeros(shape)
    bad = np.zeros(shape, dtype=bool)
    d = np.empty(shape)
    for i in range(q_chunks.shape[2]):
        np.subtract(q_chunks[:, :, i, None], p_win[:, None, :, i], out=d)
        np.abs(d, out=d)
        if np.isfinite(bound[i]):
            bad |= d > bound[i]
        if norm == "squared":
            d *= d
            d *= w[i]
            edge += d
        else:
            d *= w[i]
            np.maximum(edge, d, out=edge)
    edge += c_win[:, None, :]
    edge[bad] = np.inf
    return edge


def ladder_search_reference(
    q_layers: list[np.ndarray],
    penalties: list[np.ndarray],
    dq_max: ArrayLike | None = None,
    *,
    weights: ArrayLike | None = None,
    norm: str = "squared",
) -> LadderSolution:
    """Plain reference of :func:`ladder_search`: per-layer edge lists built edge by edge.

    Descartes-style: for every pair of rungs of consecutive layers, test the speed limits
    joint by joint and append ``(a, b, cost)`` to the layer's edge list; then relax the edges
    in order. Slow (pure Python, ``O(Σ K_k K_{k+1} n)``): for tests and benchmarks.
    """
    if norm not in NORMS:
        raise InputError(f"norm {norm!r}; known: {', '.join(NORMS)}")
    n, bound, w = _check_ladder(q_layers, penalties, dq_max, weights)
    layers = [np.asarray(x, dtype=float).tolist() for x in q_layers]
    pens = [np.asarray(x, dtype=float).tolist() for x in penalties]
    cost = list(pens[0])
    backs = []
    for k in range(len(layers)):
        if not layers[k] or not any(math.isfinite(v) for v in pens[k]):
            raise _unreachable(k, "no IK solution within the joint limits at any ψ sample")
        if k == 0:
            continue
        edges = _edge_list(layers[k - 1], layers[k], bound[k - 1].tolist(), w.tolist(), norm, n)
        new = [math.inf] * len(layers[k])
        back = [-1] * len(layers[k])
        for a, b, c in edges:
            total = cost[a] + c
            if total < new[b]:
                new[b], back[b] = total, a
        cost = [c + p for c, p in zip(new, pens[k], strict=True)]
        if not any(math.isfinite(c) for c in cost):
            raise _unreachable(
                k, "no rung reachable from the previous point within the speed limits"
            )
        backs.append(np.array(back))
    cost_arr = np.array(cost)
    return LadderSolution(_backtrack(cost_arr, backs), float(np.min(cost_arr)), len(layers))


def _edge_list(prev, nxt, bound, w, norm, n):
    edges = []
    for a, qa in enumerate(prev):
        for b, qb in enumerate(nxt):
            c = 0.0
            for i in range(n):
                d = abs(qb[i] - qa[i])
                if d > bound[i]:
                    break
                c = c + w[i] * d * d if norm == "squared" else max(c, w[i] * d)
            else:
                edges.append((a, b, c))
    return edges


# --------------------------------------------------------------------------- planner


@dataclass
class PlannerStats:
    """What the global planner did.

    Attributes:
        points: path points (layers).
        psi_samples: ψ samples per point.
        nodes: rungs in the ladder (IK solutions within limits, all layers).
        max_nodes_per_layer: the largest layer.
        feasible_layers: layers with at least one rung.
        ik_time: IK, limits and node indices [s].
        search_time: dynamic programming [s].
        total_time: both, plus building the result [s].
        cost: optimal total cost.
    """

    points: int
    psi_samples: int
    nodes: int
    max_nodes_per_layer: int
    feasible_layers: int
    ik_time: float
    search_time: float
    total_time: float
    cost: float
    extra: dict = field(default_factory=dict)


class GlobalPlan(NamedTuple):
    """Output of :func:`plan_global`.

    Attributes:
        result: the trajectory (``method="global"``).
        stats: :class:`PlannerStats`.
        psi: ψ of the chosen rung at each point, shape ``(N,)`` [rad].
    """

    result: Result
    stats: PlannerStats
    psi: np.ndarray

    def _stats_rows(self) -> list[tuple[str, str]]:
        st = self.stats
        return [
            ("ψ samples", str(st.psi_samples)),
            ("rungs", str(st.nodes)),
            ("max rungs per point", str(st.max_nodes_per_layer)),
            ("cost", fmt(st.cost)),
            ("IK time [s]", fmt(st.ik_time, 3)),
            ("search time [s]", fmt(st.search_time, 3)),
        ]

    def __repr__(self) -> str:
        return text_headline("GlobalPlan", repr(self.result), self._stats_rows()[:2])

    def _repr_html_(self) -> str:
        """The planner's numbers, then the trajectory's headline table."""
        return html_table(self._stats_rows(), caption="twa_pin GlobalPlan") + (
            self.result._repr_html_()
        )


def step_bounds(robot: Robot, path: ToolPath, v_max: ArrayLike | None) -> np.ndarray:
    """Joint-step bounds ``v_max_i · Δt_k``, shape ``(N−1, n)`` [rad].

    ``v_max``: joint speeds [rad/s], scalar or ``(n,)``; ``None``: the model's velocity
    limits (``robot.model.velocityLimit``); ``inf``: no bound.
    """
    v = np.asarray(robot.model.velocityLimit if v_max is None else v_max, dtype=float)
    v = np.broadcast_to(v, (robot.n,))
    if np.any(~(v > 0)):
        raise InputError(f"v_max must be > 0 [rad/s], got {v.tolist()}")
    return np.diff(path.t)[:, None] * v[None, :]


def plan_global(
    robot: Robot,
    path: ToolPath,
    *,
    psi_step: float = math.radians(5.0),
    v_max: ArrayLike | None = None,
    weights: ArrayLike | None = None,
    norm: str = "squared",
    singularity_weight: float = 1e-4,
    singularity_index: str = "ps",
    chunk: int = 16,
    clearance=None,
    refine: bool = True,
    refine_options: dict | None = None,
) -> GlobalPlan:
    """Globally optimal joint trajectory over the sampled spin ψ (module docstring), then
    refined by a continuous step on ψ (#15, :mod:`twa_pin.planning.refine`).

    Args:
        robot: the robot with its tool (``robot.tool``).
        path: the tool path in the base frame; its time stamps give the step bounds.
        psi_step: ψ sampling step [rad] (default 5°).
        v_max: joint-speed limits [rad/s], scalar or ``(n,)``; ``None``: the model's
            velocity limits; ``np.inf``: none.
        weights: joint weights of the motion cost, ``(n,)``.
        norm: motion cost ``"squared"`` (``Σ w_i Δq_i²`` [rad²]) or ``"max"``
            (``max w_i |Δq_i|`` [rad]).
        singularity_weight: λ of the node cost ``λ · ω``.
        singularity_index: ``"ps"`` (ω_ps, eq. 4.6) or ``"cond"`` (ω_cond, eq. 4.5).
        chunk: rungs per broadcast in :func:`ladder_search`.
        clearance: optional :class:`twa_pin.twa.clearance.ClearanceTask` (#16): rungs in
            collision (distance ≤ 0) are pruned and rungs closer than its margin pay
            ``weight · ½ (margin − d)²`` in the node cost (:func:`clearance_penalties`).
        refine: refine the grid plan's ψ continuously, its branch sequence fixed
            (:func:`refine_plan`: banded Gauss–Newton on joint
            speed² plus a joint-limit term, within the limits and the speed bounds). ``False``:
            the grid plan itself. Skipped with ``clearance`` (the refinement does not see the
            workcell): ``stats.extra["refine"]`` says so.
        refine_options: keyword arguments of :func:`twa_pin.planning.refine.refine_spin`.

    Returns:
        :class:`GlobalPlan`.

    Raises:
        UnreachablePoint: a point with no IK solution within limits at any ψ, or no transition
            within the speed limits (``index`` names the point).
    """
    start = time.perf_counter()
    bounds = step_bounds(robot, path, v_max)
    ladder = build_ladder(
        robot,
        path,
        psi_step=psi_step,
        singularity_weight=singularity_weight,
        singularity_index=singularity_index,
    )
    for k, layer in enumerate(ladder.q):
        if len(layer) == 0:
            raise _unreachable(k, "no IK solution within the joint limits at any spin ψ")
    extra = {}
    if clearance is not None:  # #16: collision pruning and the clearance penalty
        extra = clearance_penalties(robot, ladder, clearance.check())
        for k, pen in enumerate(ladder.penalty):
            if not np.any(np.isfinite(pen)):
                raise _unreachable(k, "every rung at every spin ψ is in collision")
    t_search = time.perf_counter()
    sol = ladder_search(ladder.q, ladder.penalty, bounds, weights=weights, norm=norm, chunk=chunk)
    search_time = time.perf_counter() - t_search
    q = np.array([ladder.q[k][i] for k, i in enumerate(sol.index)])
    psi = np.array([ladder.psi[k][i] for k, i in enumerate(sol.index)])
    params = {
        "psi_step": psi_step,
        "v_max": np.broadcast_to(bounds[0] / max(np.diff(path.t)[0], 1e-300), (robot.n,)).tolist()
        if len(path) > 1
        else None,
        "norm": norm,
        "singularity_weight": singularity_weight,
        "singularity_index": singularity_index,
    }
    result = trajectory_result(robot, path, q, psi, method="global", params=params)
    total = time.perf_counter() - start
    result.wall_time = total
    sizes = ladder.sizes
    stats = PlannerStats(
        points=len(path),
        psi_samples=len(ladder.psi_grid),
        nodes=int(sizes.sum()),
        max_nodes_per_layer=int(sizes.max()),
        feasible_layers=int(np.sum(sizes > 0)),
        ik_time=ladder.ik_time,
        search_time=search_time,
        total_time=total,
        cost=sol.cost,
        extra=extra,
    )
    result.params["stats"] = stats.__dict__.copy()
    plan = GlobalPlan(result, stats, psi)
    if refine and clearance is not None:
        stats.extra["refine"] = {"reason": "not refined: a clearance task (workcell unseen)"}
    elif refine:
        plan = refine_plan(robot, path, plan, step_bounds=bounds, **(refine_options or {}))
    return plan


def refine_plan(
    robot: Robot, path: ToolPath, plan: GlobalPlan, *, step_bounds=None, **options
) -> GlobalPlan:
    """:func:`twa_pin.planning.refine.refine_spin` applied to a :class:`GlobalPlan` (#15).

    Args:
        robot, path: those of the plan.
        plan: the unrefined :class:`GlobalPlan` (``plan_global(..., refine=False)``).
        step_bounds: joint-step bounds ``(N−1, n)`` [rad]; ``None``: from the plan's recorded
            ``v_max`` (none if it recorded none).
        **options: keyword arguments of :func:`twa_pin.planning.refine.refine_spin`.

    Returns:
        A new ``GlobalPlan``: the refined trajectory (same ``method``), its ψ, and the
        plan's stats with ``extra["refine"]`` (iterations, objective before/after [rad²/s],
        why it stopped, time [s]) and ``total_time`` including the refinement.
    """
    from .refine import refine_spin

    if step_bounds is None:
        v_max = plan.result.params.get("v_max")
        if v_max is not None and len(path) > 1:
            step_bounds = np.diff(path.t)[:, None] * np.asarray(v_max, dtype=float)[None, :]
    ref = refine_spin(robot, path, plan.result.q, plan.psi, step_bounds=step_bounds, **options)
    st = ref.stats
    info = {
        "iterations": st.iterations,
        "objective_start": st.objective_start,
        "objective_end": st.objective_end,
        "held_points": st.held_points,
        "reason": st.reason,
        "time": st.time,
    }
    params = {k: v for k, v in plan.result.params.items() if k != "stats"}
    params["refine"] = info
    if st.iterations == 0:  # nothing moved: the plan's trajectory, its record extended
        result = dataclasses.replace(plan.result, params=params)
    else:
        result = trajectory_result(
            robot, path, ref.q, ref.psi, method=plan.result.method, params=params
        )
    stats = dataclasses.replace(plan.stats)
    stats.extra = {**plan.stats.extra, "refine": info}
    stats.total_time = plan.stats.total_time + st.time
    result.wall_time = stats.total_time
    result.params["stats"] = stats.__dict__.copy()
    return GlobalPlan(result, stats, ref.psi)


def clearance_penalties(robot: Robot, ladder: Ladder, clearance) -> dict:
    """Add the workcell's clearance to the ladder's node costs, in place (#16).

    For every rung, the pair distances ``d_p`` [m] of the workcell
    (:meth:`twa_pin.workcell.cell.Workcell.distances`, computed once per posture modulo 2π:
    multi-turn copies share their geometry); ``min d_p ≤ 0`` → ``inf`` (pruned), else
    ``+ weight · Σ_p ½ (margin − d_p)²₊`` (:func:`twa_pin.twa.clearance.clearance_penalty`,
    the TWA task's objective; ``weight`` in cost units per m²).

    Returns:
        ``{"clearance_pruned": rungs pruned, "clearance_penalised": rungs penalised,
        "clearance_time": seconds}`` for :attr:`PlannerStats.extra`.
    """
    start = time.perf_counter()
    cell = clearance.cell
    sizes = [len(x) for x in ladder.q]
    if not sum(sizes):
        return {"clearance_pruned": 0, "clearance_penalised": 0, "clearance_time": 0.0}
    q_all = np.vstack(ladder.q)
    wrapped = q_all.copy()
    rev = robot.revolute
    wrapped[:, rev] = np.mod(wrapped[:, rev] + math.pi, 2 * math.pi)
    _, first, inverse = np.unique(
        np.round(wrapped, 9), axis=0, return_index=True, return_inverse=True
    )
    from ..twa.clearance import clearance_penalty

    d_u, p_u = np.empty(len(first)), np.empty(len(first))
    for j, i in enumerate(first):
        dist = cell.distances(q_all[i])
        d_u[j] = dist.min() if dist.size else np.inf
        p_u[j] = clearance.weight * clearance_penalty(dist, clearance.margin)
    inverse = np.asarray(inverse).reshape(-1)
    d, pen = d_u[inverse], p_u[inverse]
    pen[d <= 0] = np.inf
    offsets = np.cumsum([0] + sizes)
    for k in range(len(sizes)):
        ladder.penalty[k] = ladder.penalty[k] + pen[offsets[k] : offsets[k + 1]]
    return {
        "clearance_pruned": int(np.sum(d <= 0)),
        "clearance_penalised": int(np.sum((d > 0) & (d < clearance.margin))),
        "clearance_time": time.perf_counter() - start,
    }


def trajectory_result(
    robot: Robot,
    path: ToolPath,
    q: np.ndarray,
    psi: np.ndarray | None = None,
    *,
    method: str = "global",
    params: dict | None = None,
) -> Result:
    """A :class:`Result` for joint positions ``q (N, n)`` along ``path``, with every metric.

    ``psi`` (``(N,)`` [rad]), when given, defines the desired full frame
    ``R_path·Rz(ψ)`` for the orientation error of eq. (3.22); otherwise the reached spin is
    taken as desired (the error is then the tilt only).
    """
    from ..twa.evaluate import evaluate_trajectory

    result = evaluate_trajectory(robot, path, q, method, params=params)
    if psi is not None:
        rot = path.rotations()
        orient = np.zeros(len(path))
        for k in range(len(path)):
            desired = rot[k] @ pin.exp3(np.array([0.0, 0.0, psi[k]]))
            orient[k] = orientation_error(_tcp_rotation(robot, result.q[k]), desired, 0.0)
        result.orient_error = orient
    return result


def _tcp_rotation(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Rotation of the TCP frame in the base frame at ``q``, ``(3, 3)``."""
    return np.array(tcp_kinematics(robot, q)[0].rotation)
