"""Linear Search Method (LSM) in a 2-D convex space, thesis §5.3.4 (L2083–L2098), Fig. 5.2.

One weight pair ``x = (w_i, k_i)`` of one joint is tuned at a time (L2089). The search runs
along three directions (L2096):

* ``d1 = (1, 1)``: ``w_i`` and ``k_i`` together, same step — always and only the first;
* ``d2 = (0, 1)``: ``k_i`` only;
* ``d3 = (1, 0)``: ``w_i`` only;

in the order ``d1, d2, d3, d2, d3, …`` (L2092). Along a direction the point moves step by
step while the performance improves; the first worse point ends the line (L2091: point
``m + 1`` worse than ``m``). If the first step is already worse the opposite sense is tried
(the thesis draws only one sense; weights may need to decrease). The initial step of a new
direction is the **mean of the current** ``w(i)`` **and** ``k(i)`` (L2098); around the best
point the search is refined with the step **cut by 60 %** (× 0.4), while the step stays above
``min_step_fraction`` of the initial one (L2098: "until the step length is shorter than a
preset tolerance"). The search stops when the improvement of a whole direction is below ``tol``
three times in a row (Algorithm 4.1, step 7, L2039–L2042), or after ``max_evals``
evaluations. Weights stay ``>= lower`` (a step that would cross it stops on it).

:func:`line_search_2d` is generic over an objective ``f(x) -> value`` where ``value`` is a
float (lower is better) or any object with ``a < b`` meaning "a is better" and
``a.gain_over(b)`` (e.g. :class:`twa_pin.adapt.jtpea.Score`); :func:`lsm_weights` is the TWA
wrapper (one joint's ``(w_i, k_i)``, the others fixed).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError

__all__ = [
    "DIRECTIONS",
    "LSMResult",
    "LSMSettings",
    "direction_sequence",
    "gain",
    "line_search_2d",
    "lsm_weights",
]

#: The three search directions of L2096, in ``(w, k)`` coordinates.
DIRECTIONS = {
    "d1": np.array([1.0, 1.0]),
    "d2": np.array([0.0, 1.0]),
    "d3": np.array([1.0, 0.0]),
}


def gain(new: Any, old: Any) -> float:
    """Improvement of ``new`` over ``old`` (positive: better): ``old − new`` for numbers,
    ``new.gain_over(old)`` for JTPEA scores."""
    if hasattr(new, "gain_over"):
        return float(new.gain_over(old))
    return float(old) - float(new)


def direction_sequence():
    """``d1, d2, d3, d2, d3, …`` (L2092), as ``(name, vector)`` pairs, without end."""
    yield "d1", DIRECTIONS["d1"]
    while True:
        yield "d2", DIRECTIONS["d2"]
        yield "d3", DIRECTIONS["d3"]


@dataclass
class LSMSettings:
    """Settings of the linear search.

    Attributes:
        shrink: factor of the step at each refinement (L2098: "reduced 60 %" → 0.4).
        min_step_fraction: refinements stop when the step falls below this share of the
            direction's initial step (the thesis's "preset tolerance" on the step length).
        tol: improvement below which a direction counts as small (Algorithm 4.1's Tol), in
            the objective's units (for JTPEA: ω_ps [1] or the limit distance [rad]).
        patience: consecutive small directions that end the search (3, L2039).
        max_evals: cap on objective evaluations (new points; the cache is free).
        max_steps: cap on steps along one line.
        lower: smallest allowed weight (each coordinate).
        fallback_step: initial step when the mean of the current ``(w, k)`` is 0.
    """

    shrink: float = 0.4
    min_step_fraction: float = 0.05
    tol: float = 1e-3
    patience: int = 3
    max_evals: int = 60
    max_steps: int = 25
    lower: float = 0.0
    fallback_step: float = 0.01

    def check(self) -> LSMSettings:
        """Validate; :class:`InputError` names the bad field."""
        if not 0.0 < self.shrink < 1.0:
            raise InputError(f"shrink must be in (0, 1), got {self.shrink}")
        if not 0.0 < self.min_step_fraction < 1.0:
            raise InputError(f"min_step_fraction must be in (0, 1), got {self.min_step_fraction}")
        for name in ("patience", "max_evals", "max_steps"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise InputError(f"{name} must be an integer >= 1, got {v!r}")
        if self.tol < 0 or self.fallback_step <= 0:
            raise InputError("tol must be >= 0 and fallback_step > 0")
        return self


@dataclass
class LSMResult:
    """Outcome of :func:`line_search_2d`.

    Attributes:
        x: best point ``(2,)``.
        value: objective at ``x``.
        x0: start point ``(2,)``.
        value0: objective at ``x0``.
        evals: objective evaluations (distinct points).
        history: one ``(direction, step, x, value, better)`` tuple per evaluation, in order.
        stopped: why the search ended: ``"converged"``, ``"max_evals"``.
    """

    x: np.ndarray
    value: Any
    x0: np.ndarray
    value0: Any
    evals: int
    history: list = field(default_factory=list)
    stopped: str = "converged"


class _Budget(Exception):
    """Raised inside the search when ``max_evals`` is used up."""


def line_search_2d(
    f: Callable[[np.ndarray], Any],
    x0: ArrayLike,
    settings: LSMSettings | None = None,
    *,
    on_eval: Callable[[str, float, np.ndarray, Any, bool], None] | None = None,
    before_eval: Callable[[str, float], None] | None = None,
) -> LSMResult:
    """Minimise ``f`` over 2-D ``x ≥ lower`` by the direct search of §5.3.4 (see module doc).

    Args:
        f: objective; ``f(x)`` with ``x`` of shape ``(2,)`` = ``(w_i, k_i)``.
        x0: start point ``(2,)`` (the current weights).
        settings: :class:`LSMSettings`.
        on_eval: called after every new evaluation with ``(direction, step, x, value,
            better_than_best)`` (progress bars, trial logs).
        before_eval: called before every new evaluation with ``(direction, step)``
            (``direction`` is ``"start"`` for ``x0``), so an objective can log where it is.

    Returns:
        An :class:`LSMResult`. A ``KeyboardInterrupt`` raised by ``f`` propagates; callers
        that log every evaluation (``on_eval``) keep what was found before it.
    """
    s = (settings or LSMSettings()).check()
    x0 = np.asarray(x0, dtype=float).reshape(-1)
    if x0.shape != (2,) or not np.all(np.isfinite(x0)):
        raise InputError(f"x0 must be 2 finite numbers, got {x0.tolist()}")
    x0 = np.maximum(x0, s.lower)
    cache: dict[tuple, Any] = {}
    history: list = []
    state = {"dir": "start", "step": 0.0}

    def key(x):
        return tuple(np.round(x, 12))

    def ev(x):
        kx = key(x)
        if kx in cache:
            return cache[kx]
        if len(cache) >= s.max_evals:
            raise _Budget
        if before_eval is not None:
            before_eval(state["dir"], state["step"])
        v = f(x.copy())
        cache[kx] = v
        better = best["x"] is None or v < best["v"]
        history.append((state["dir"], state["step"], x.copy(), v, bool(better)))
        if better:
            best["x"], best["v"] = x.copy(), v
        if on_eval is not None:
            on_eval(state["dir"], state["step"], x.copy(), v, bool(better))
        return v

    best: dict[str, Any] = {"x": None, "v": None}
    v0 = ev(x0)

    def line(x, fx, d, step):
        """Move along ±d with ``step`` while improving; returns the best (x, fx)."""
        for sign in (1.0, -1.0):
            cur_x, cur_f, moved = x, fx, False
            for _ in range(s.max_steps):
                y = np.maximum(cur_x + sign * step * d, s.lower)  # clipped onto the domain
                if np.allclose(y, cur_x, rtol=0.0, atol=1e-15):
                    break
                fy = ev(y)
                if fy < cur_f:
                    cur_x, cur_f, moved = y, fy, True
                else:
                    break
            if moved:
                return cur_x, cur_f
        return x, fx

    x, fx = x0, v0
    small = 0
    stopped = "converged"
    try:
        for name, d in direction_sequence():
            start_f = fx
            step0 = float(np.mean(x))
            step0 = step0 if step0 > 0 else s.fallback_step
            step = step0
            state["dir"], state["step"] = name, step
            x, fx = line(x, fx, d, step)
            while True:
                step *= s.shrink
                if step < s.min_step_fraction * step0:
                    break
                state["step"] = step
                x, fx = line(x, fx, d, step)
            small = small + 1 if gain(fx, start_f) < s.tol else 0
            if small >= s.patience:
                break
    except _Budget:
        stopped = "max_evals"
    return LSMResult(best["x"], best["v"], x0, v0, len(cache), history, stopped)


def lsm_weights(
    f_weights: Callable[[np.ndarray, np.ndarray], Any],
    w: ArrayLike,
    k: ArrayLike,
    joint: int,
    settings: LSMSettings | None = None,
    *,
    on_eval: Callable | None = None,
    before_eval: Callable | None = None,
) -> tuple[np.ndarray, np.ndarray, LSMResult]:
    """LSM on one joint's ``(w_i, k_i)`` with the other weights fixed (the TWA wrapper).

    Args:
        f_weights: objective of the full weight vectors, ``f(w, k) -> value`` (e.g. TWA then
            JTPEA, :func:`twa_pin.adapt.self_adaptation.twa_objective`).
        w: current joint-limit weights ``(n,)``.
        k: current singularity weights ``(n,)``.
        joint: the joint to tune, **1-based**.
        settings: :class:`LSMSettings`.
        on_eval: passed to :func:`line_search_2d`.
        before_eval: passed to :func:`line_search_2d`.

    Returns:
        ``(w, k, lsm_result)`` with the tuned weights.
    """
    w = np.array(w, dtype=float)
    k = np.array(k, dtype=float)
    i = int(joint) - 1
    if not 0 <= i < w.size:
        raise InputError(f"joint {joint} is not in 1..{w.size}")

    def f(x):
        ww, kk = w.copy(), k.copy()
        ww[i], kk[i] = x
        return f_weights(ww, kk)

    res = line_search_2d(f, [w[i], k[i]], settings, on_eval=on_eval, before_eval=before_eval)
    w[i], k[i] = res.x
    return w, k, res
