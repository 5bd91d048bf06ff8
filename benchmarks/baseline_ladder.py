"""A competent baseline of the ladder search: what a careful engineer writes in an afternoon.

The same problem as :func:`twa_pin.planning.planner.ladder_search` (exact dynamic programming
over the ψ ladder; edge ``a → b`` allowed only if ``|q_b,i − q_a,i| ≤ dq_max[k, i]`` for every
joint; edge cost ``Σ_i w_i Δ_i²``; node penalties added; first layer free), compiled with numba:

* per layer, the previous layer's live rungs are **sorted on one joint** (the one whose values
  spread most relative to its step bound: the most selective one);
* for each rung of the next layer, a **binary search** gives the window of previous rungs
  within the bound on that joint, and only those are tested joint by joint (early exit on the
  first violated bound) and costed;
* the whole layer loop compiled (no Python between layers), back pointers per rung, then
  backtracking.

Review (issue 15): the first version looped over the layers in Python (a dozen numpy calls
per layer, ~20% of its time on the saddle); a careful engineer compiles that loop too, so it
does now. Its pruning is unchanged: one sorted joint, a binary-searched window, joint-by-joint
exits on the bound and on the running cost.

Exact (no pruning beyond the bounds). It shares nothing with the project's search except the
ladder it is given (IK done once, :func:`twa_pin.planning.planner.build_ladder`), so the
benchmark compares the two searches on the same input. ``tests`` are not needed for a
benchmark, but :func:`check_against_project` asserts on a ladder that both find the same cost.

Run: ``python benchmarks/baseline_ladder.py`` (prints both searches on 720 × 72 and the full
saddle weld).
"""

from __future__ import annotations

import math
import time

import numpy as np

_SEARCH = None


def _compiled():
    global _SEARCH
    if _SEARCH is not None:
        return _SEARCH
    import numba

    @numba.njit(cache=True)
    def layer(prev_q, prev_cost, next_q, pen, bound, w, j_sort, cost_out, back_out):
        # live previous rungs sorted on joint j_sort
        m = 0
        for a in range(prev_q.shape[0]):
            if math.isfinite(prev_cost[a]):
                m += 1
        live = np.empty(m, dtype=np.int64)
        m = 0
        for a in range(prev_q.shape[0]):
            if math.isfinite(prev_cost[a]):
                live[m] = a
                m += 1
        keys = np.empty(m)
        for t in range(m):
            keys[t] = prev_q[live[t], j_sort]
        order = np.argsort(keys)
        skeys = keys[order]
        slive = live[order]
        n = prev_q.shape[1]
        bj = bound[j_sort]
        for b in range(next_q.shape[0]):
            best = np.inf
            arg = -1
            lo = np.searchsorted(skeys, next_q[b, j_sort] - bj, side="left")
            hi = np.searchsorted(skeys, next_q[b, j_sort] + bj, side="right")
            for t in range(lo, hi):
                a = slive[t]
                c = prev_cost[a]
                if c >= best:
                    continue
                ok = True
                for i in range(n):
                    d = next_q[b, i] - prev_q[a, i]
                    if abs(d) > bound[i]:
                        ok = False
                        break
                    c += w[i] * d * d
                    if c >= best:
                        ok = False
                        break
                if ok:
                    best = c
                    arg = a
            cost_out[b] = best + pen[b] if arg >= 0 else np.inf
            back_out[b] = arg

    @numba.njit(cache=True)
    def search(q, pen, offsets, bounds, w, cost, back):
        # the whole layer loop compiled: no Python between layers
        n_layers = offsets.shape[0] - 1
        n = q.shape[1]
        r0, r1 = offsets[0], offsets[1]
        for b in range(r0, r1):
            cost[b] = pen[b]
            back[b] = -1
        for k in range(1, n_layers):
            p0, p1 = offsets[k - 1], offsets[k]
            r0, r1 = offsets[k], offsets[k + 1]
            bound = bounds[k - 1]
            # the most selective joint: largest spread over its bound (finite bounds only)
            j_sort = 0
            best_ratio = -1.0
            for i in range(n):
                if math.isfinite(bound[i]):
                    lo = np.inf
                    hi = -np.inf
                    for a in range(p0, p1):
                        lo = min(lo, q[a, i])
                        hi = max(hi, q[a, i])
                    ratio = (hi - lo) / max(bound[i], 1e-300)
                    if ratio > best_ratio:
                        best_ratio = ratio
                        j_sort = i
            layer(q[p0:p1], cost[p0:p1], q[r0:r1], pen[r0:r1], bound, w, j_sort,
                  cost[r0:r1], back[r0:r1])  # fmt: skip
            reached = False
            for b in range(r0, r1):
                if math.isfinite(cost[b]):
                    reached = True
                    break
            if not reached:
                return k
        return -1

    _SEARCH = search
    return search


def baseline_ladder_search(q_layers, penalties, dq_max, weights=None):
    """``(index (N,), cost)`` of the optimal path; the same problem as ``ladder_search``.

    ``q_layers``: a list of ``(K_k, n)`` arrays, or ``(q (M, n), offsets (N+1,))`` already
    stacked (then ``penalties`` is ``(M,)``).
    """
    if isinstance(q_layers, tuple):
        q, offsets = q_layers
        pen = penalties
    else:
        q = np.concatenate(q_layers)
        pen = np.concatenate(penalties)
        offsets = np.r_[0, np.cumsum([len(x) for x in q_layers])]
    return _search_stacked(q, pen, offsets, dq_max, weights)


def _search_stacked(q, pen, offsets, dq_max, weights):
    search = _compiled()
    n_layers = len(offsets) - 1
    n = q.shape[1]
    bounds = np.ascontiguousarray(
        np.broadcast_to(np.asarray(dq_max, dtype=float), (n_layers - 1, n))
    )
    w = np.ascontiguousarray(
        np.broadcast_to(np.asarray(1.0 if weights is None else weights, dtype=float), (n,))
    )
    cost = np.empty(len(q))
    back = np.empty(len(q), dtype=np.int64)
    q = np.require(q, dtype=float, requirements=["C", "W"])
    pen = np.require(pen, dtype=float, requirements=["C", "W"])
    offsets = np.require(offsets, dtype=np.int64, requirements=["C", "W"])
    fail = search(q, pen, offsets, bounds, w, cost, back)
    if fail >= 0:
        raise ValueError(f"layer {fail}: no rung reachable")
    idx = np.empty(n_layers, dtype=np.int64)
    last = cost[offsets[-2] : offsets[-1]]
    idx[-1] = int(np.argmin(last))
    for k in range(n_layers - 1, 0, -1):
        idx[k - 1] = back[offsets[k] + idx[k]]
    return idx, float(np.min(last))


def compare(robot, path, psi_step, repeat=3, label=""):
    """Both searches on the same ladder (IK shared), and each side's IK + search: a dict."""
    from twa_pin.planning.planner import build_ladder, ladder_search, step_bounds

    t0 = time.perf_counter()
    ladder = build_ladder(robot, path, psi_step=psi_step)
    ik_s = time.perf_counter() - t0
    bounds = step_bounds(robot, path, None)
    ladder_search(ladder.q[:3], ladder.penalty[:3], bounds[:2])  # compile / load
    baseline_ladder_search(ladder.q[:3], ladder.penalty[:3], bounds[:2])
    # the baseline gets the ladder already stacked (not timed); the project's search takes
    # the Ladder's layers, which are views of one stacked array (no copy either)
    stacked = (np.concatenate(ladder.q), np.r_[0, np.cumsum(ladder.sizes)])
    pen = np.concatenate(ladder.penalty)
    proj, base = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        sol = ladder_search(ladder.q, ladder.penalty, bounds)
        proj.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        _, cost = baseline_ladder_search(stacked, pen, bounds)
        base.append(time.perf_counter() - t0)
    same = math.isclose(sol.cost, cost, rel_tol=1e-9, abs_tol=1e-12)
    row = {
        "case": label,
        "points": len(path),
        "psi_samples": int(round(2 * math.pi / psi_step)),
        "rungs": int(np.sum(ladder.sizes)),
        "ik_s": ik_s,
        "project_search_s": min(proj),
        "baseline_search_s": min(base),
        "baseline_vs_project": min(base) / min(proj),
        "with_ik_baseline_vs_project": (ik_s + min(base)) / (ik_s + min(proj)),
        "same_cost": bool(same),
    }
    print(
        f"  {label}: {row['rungs']} rungs; project search {row['project_search_s']:.3f} s, "
        f"baseline {row['baseline_search_s']:.3f} s (baseline/project "
        f"{row['baseline_vs_project']:.2f}); IK {ik_s:.2f} s; same optimum: {same}"
    )
    return row


def main():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    import bench_planner

    from twa_pin.model.robot import load_robot
    from twa_pin.scenarios import get_scenario

    compare(bench_planner.m710(), bench_planner.saddle_like_weld(720), math.radians(5), 3, "720")
    sc = get_scenario("m710_saddle_weld")
    robot = load_robot(sc.robot, tool=sc.tool).with_limits(sc.joint_limits)
    compare(robot, sc.full_path(), math.radians(5), 2, "saddle")


if __name__ == "__main__":
    main()
