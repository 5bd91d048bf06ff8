"""Compiled layer steps of the ladder search (:func:`twa_pin.planning.planner.ladder_search`).

The dynamic programme over a ladder (layers of rungs ``q (K_k, n)``, node costs, joint-step
bounds ``|Δq_i| ≤ dq_max[k, i]``) is, per layer,
``cost_b = pen_b + min_a (cost_a + edge(a, b))`` over the previous rungs ``a`` within the bounds.
This module does whole runs of layers in one compiled call (numba; no Python per layer), with
an index on the previous layer that exploits the ladder's structure:

* the two most selective joints ``ja``, ``jb`` (largest spread over step bound — on a Pieper
  arm joints 6 and 4: joint 6 follows ψ, joint 4 separates the wrist branches and their 2π
  copies) are chosen per layer;
* the previous layer's live rungs are bucketed in cells of width ``dq_max[ja]`` on ``ja`` and
  of width ``dq_max[jb] / 2`` on ``jb`` (a counting sort; one table of cell starts), stored
  as structure-of-arrays in check order;
* a rung ``b`` first tries two guesses — the previous rung of the same row (rows keep their
  ψ sample and branch from point to point) and the row after the previous rung's choice —
  which give a tight bound at once; then it visits the (two or three) cells its bound on
  ``ja`` overlaps and, in each, the contiguous run of ``jb`` cells its bound overlaps.
  Candidates whose cost alone, or plus their edge share on ``ja`` (then ``jb``), is above the
  best so far are skipped; the rest are tested joint by joint (early exit) and costed in the
  natural joint order.

The pruning is exact: the cells are widened by a relative 1e-9 before the exact test
``|q_b,i − q_a,i| ≤ dq_max_i`` (the same floating-point expression as the reference); a
partial edge is a sub-sum of non-negative terms, never above the full float sum; edge costs
are summed in the same order as :func:`twa_pin.planning.planner.ladder_search_reference` and
ties go to the lowest previous index, so the result equals the reference's bit for bit.
"""

from __future__ import annotations

import os

import numpy as np

_KERNEL = None


def numba_available() -> bool:
    """Whether numba can be used (installed, and ``TWA_PIN_NUMBA`` is not ``0``)."""
    if os.environ.get("TWA_PIN_NUMBA", "1") == "0":
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def kernel():
    """The compiled search (compiled once, cached on disk by numba)."""
    global _KERNEL, _cell_range
    if _KERNEL is None:
        import numba

        jit = numba.njit(cache=True, nogil=True)
        _cell_range = jit(_cell_range)
        _KERNEL = jit(_search_layers)
    return _KERNEL


def search_layers(prev_q, prev_cost, q, pen, offsets, bounds, w, squared):
    """Run the DP over the layers of ``q`` (compiled); see :func:`_search_layers`."""
    back = np.empty(len(q), dtype=np.int32)
    cost = np.empty(len(q))
    fail = kernel()(
        _c(prev_q, np.float64),
        _c(prev_cost, np.float64),
        _c(q, np.float64),
        _c(pen, np.float64),
        _c(offsets, np.int64),
        _c(bounds, np.float64),
        _c(w, np.float64),
        bool(squared),
        cost,
        back,
    )
    return cost, back, int(fail)


def _c(x, dtype):
    """C-contiguous, writable (one compiled signature: numba types read-only arrays apart)."""
    return np.require(x, dtype=dtype, requirements=["C", "W"])


def _search_layers(prev_q, prev_cost, q, pen, offsets, bounds, w, squared, cost, back):
    """DP over layers ``l = 0 … L−1`` of ``q``, starting from a previous layer.

    Args:
        prev_q: the layer before the first one, ``(K0, n)``; ``prev_cost (K0,)`` its costs.
        q: the rungs of ``L`` layers stacked, ``(M, n)``; layer ``l`` is rows
            ``offsets[l]:offsets[l+1]``; ``pen (M,)`` their node costs.
        bounds: step bounds into each layer, ``(L, n)`` (``inf``: none).
        w: joint weights ``(n,)``; ``squared``: ``Σ w d²`` else ``max w |d|``.
        cost: out, ``(M,)``, the DP cost of every rung (``inf``: unreachable).
        back: out, ``(M,)`` int32, best previous rung (row of the previous layer), ``-1``.

    Returns:
        ``-1``, or the first layer ``l`` none of whose rungs is reachable (then the outputs
        beyond it are not filled).
    """
    n = q.shape[1]
    n_layers = offsets.shape[0] - 1
    p_q = prev_q
    p_c = prev_cost
    # buffers for the largest layer, allocated once
    big = prev_q.shape[0]
    for lay in range(n_layers):
        big = max(big, offsets[lay + 1] - offsets[lay])
    live_buf = np.empty(big, dtype=np.int64)
    key = np.empty(big, dtype=np.int64)
    start = np.empty(4 * big + 130, dtype=np.int64)
    fill = np.empty(4 * big + 130, dtype=np.int64)
    s_q = np.empty((n, big))
    s_c = np.empty(big)
    s_id = np.empty(big, dtype=np.int64)
    ratio = np.empty(n)
    lo_j = np.empty(n)
    hi_j = np.empty(n)
    order = np.empty(n, dtype=np.int64)
    b_ord = np.empty(n)
    w_ord = np.empty(n)
    for lay in range(n_layers):
        r0 = offsets[lay]
        r1 = offsets[lay + 1]
        bound = bounds[lay]
        # live previous rungs
        m_all = p_q.shape[0]
        # check order: finite bounds by spread / bound (descending), then the others
        for i in range(n):
            lo_j[i] = np.inf
            hi_j[i] = -np.inf
        m = 0
        for a in range(m_all):
            if p_c[a] < np.inf:
                live_buf[m] = a
                m += 1
                for i in range(n):
                    v = p_q[a, i]
                    lo_j[i] = min(lo_j[i], v)
                    hi_j[i] = max(hi_j[i], v)
        live = live_buf[:m]
        n_fin = 0
        for i in range(n):
            ratio[i] = -1.0
            if bound[i] < np.inf:
                n_fin += 1
                ratio[i] = (hi_j[i] - lo_j[i]) / max(bound[i], 1e-300) if m else 0.0
        for i in range(n):  # stable insertion sort of the joints, largest ratio first
            order[i] = i
            u = i
            while u > 0 and ratio[order[u - 1]] < ratio[order[u]]:
                order[u - 1], order[u] = order[u], order[u - 1]
                u -= 1
        ja = order[0]
        jb = order[1] if n > 1 else order[0]
        use_a = n_fin >= 1
        use_b = n_fin >= 2 and n > 1
        # a grid of cells: width dq_max on ja, dq_max / SUB_B on jb (capped in number)
        if use_a and m > 0:
            w_a = max(bound[ja] / SUB_A, (hi_j[ja] - lo_j[ja]) / (2.0 * m + 1.0), 1e-300)
            n_a = int((hi_j[ja] - lo_j[ja]) * (1.0 / w_a)) + 1
        else:
            w_a = np.inf
            n_a = 1
        cap_b = max(1, (2 * m + 64) // n_a)
        if use_b and m > 0:
            w_b = max(bound[jb] / SUB_B, (hi_j[jb] - lo_j[jb]) / cap_b, 1e-300)
            n_b = int((hi_j[jb] - lo_j[jb]) * (1.0 / w_b)) + 1
        else:
            w_b = np.inf
            n_b = 1
        base_a = lo_j[ja] if use_a else 0.0
        base_b = lo_j[jb] if use_b else 0.0
        inv_a = 1.0 / w_a
        inv_b = 1.0 / w_b
        for t in range(m):
            a = live[t]
            ka = int((p_q[a, ja] - base_a) * inv_a) if use_a else 0
            kb = int((p_q[a, jb] - base_b) * inv_b) if use_b else 0
            key[t] = ka * n_b + kb
        for c in range(n_a * n_b + 1):
            start[c] = 0
        for t in range(m):
            start[key[t] + 1] += 1
        for c in range(n_a * n_b):
            start[c + 1] += start[c]
        for c in range(n_a * n_b):
            fill[c] = start[c]
        for t in range(m):
            dst = fill[key[t]]
            fill[key[t]] += 1
            a = live[t]
            for i in range(n):
                s_q[i, dst] = p_q[a, order[i]]
            s_c[dst] = p_c[a]
            s_id[dst] = a
        for i in range(n):
            b_ord[i] = bound[order[i]]
            w_ord[i] = w[order[i]]
        for b in range(r0, r1):
            best = np.inf
            arg = -1
            if pen[b] < np.inf and m > 0:
                x0 = q[b, ja]
                x1 = q[b, jb]
                # a first guess, the rung of the same row (the ladder's rows keep their
                # ψ sample and branch from point to point): a bound for the cost test below
                # (and the row after the previous rung's choice: rows shift together where a
                # multi-turn copy enters or leaves the limits)
                for guess in range(2):
                    if guess == 0:
                        g = b - r0
                    else:
                        if b == r0 or back[b - 1] < 0 or back[b - 1] + 1 == b - r0:
                            break
                        g = back[b - 1] + 1
                    if g >= m_all or not (p_c[g] < np.inf):
                        continue
                    e = 0.0
                    bad = False
                    for i in range(n):
                        d = abs(q[b, i] - p_q[g, i])
                        if d > bound[i]:
                            bad = True
                            break
                        if squared:
                            e = e + w[i] * d * d
                        else:
                            e = max(e, w[i] * d)
                    if not bad:
                        tot = p_c[g] + e
                        if tot < best or (tot == best and g < arg):
                            best = tot
                            arg = g
                c_lo, c_hi = 0, 0
                d_lo, d_hi = 0, 0
                if use_a:
                    c_lo, c_hi = _cell_range(x0, bound[ja], base_a, inv_a, n_a)
                if use_b:
                    d_lo, d_hi = _cell_range(x1, bound[jb], base_b, inv_b, n_b)
                for c in range(c_lo, c_hi + 1):
                    t0 = start[c * n_b + d_lo]
                    t1 = start[c * n_b + d_hi + 1]
                    for t in range(t0, t1):
                        ca = s_c[t]
                        if ca > best:
                            continue  # the cost so far alone is no better
                        # the most selective joint alone: over its bound, or its share of the
                        # edge already no better (exact: a float sum of terms >= 0 is no less
                        # than any one of them, and rounding is monotone)
                        d = abs(x0 - s_q[0, t])
                        if d > b_ord[0]:
                            continue
                        if ca + (w_ord[0] * d * d if squared else w_ord[0] * d) > best:
                            continue
                        part = w_ord[0] * d * d if squared else w_ord[0] * d
                        if n > 1:  # and with the second one (a sub-sum of the edge)
                            d = abs(x1 - s_q[1, t])
                            if d > b_ord[1]:
                                continue
                            if squared:
                                part = part + w_ord[1] * d * d
                            else:
                                part = max(part, w_ord[1] * d)
                            if ca + part > best:
                                continue
                        ok = True
                        for i in range(2, n):
                            if abs(q[b, order[i]] - s_q[i, t]) > b_ord[i]:
                                ok = False
                                break
                        if not ok:
                            continue
                        a = s_id[t]
                        e = 0.0  # the reference's sum: natural joint order
                        if squared:
                            for i in range(n):
                                d = abs(q[b, i] - p_q[a, i])
                                e = e + w[i] * d * d
                        else:
                            for i in range(n):
                                d = abs(q[b, i] - p_q[a, i])
                                e = max(e, w[i] * d)
                        tot = ca + e
                        if tot < best or (tot == best and a < arg):
                            best = tot
                            arg = a
            cost[b] = best + pen[b] if arg >= 0 else np.inf
            back[b] = arg
        any_ok = False
        for b in range(r0, r1):
            if cost[b] < np.inf:
                any_ok = True
                break
        if not any_ok:
            return lay
        p_q = q[r0:r1]
        p_c = cost[r0:r1]
    return -1


SUB_A = 1.0  # cells per step bound on the most selective joint
SUB_B = 2.0  # cells per step bound on the second joint (finer: fewer candidates, bigger table)


def _cell_range(x, bound, base, inv_width, count):
    """Cells ``lo … hi`` (``hi < lo``: none) holding every value within ``bound`` of ``x``,
    widened by a relative 1e-9 (cells of a value ``v``: ``int((v − base) · inv_width)``, which is
    monotone in ``v`` under rounding, so the range is a superset)."""
    margin = bound * (1.0 + 1e-9) + 1e-12 * (abs(x) + 1.0)
    f_lo = (x - margin - base) * inv_width
    f_hi = (x + margin - base) * inv_width
    lo = 0 if f_lo < 0.0 else (count if f_lo >= count else int(f_lo))
    hi = -1 if f_hi < 0.0 else (count - 1 if f_hi >= count else int(f_hi))
    return lo, hi
