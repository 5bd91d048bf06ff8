"""LSM of §5.3.4 on known convex 2-D functions, and its TWA wrapper's bookkeeping."""

from __future__ import annotations

import numpy as np
import pytest

from twa_pin.adapt.lsm import (
    DIRECTIONS,
    LSMSettings,
    direction_sequence,
    gain,
    line_search_2d,
    lsm_weights,
)
from twa_pin.errors import InputError


@pytest.mark.parametrize(
    ("f", "x_min"),
    [
        (lambda x: (x[0] - 0.3) ** 2 + 2 * (x[1] - 0.7) ** 2, (0.3, 0.7)),
        (
            lambda x: (
                (x[0] - 0.03) ** 2 + 3 * (x[1] - 0.05) ** 2 + 0.5 * (x[0] - 0.03) * (x[1] - 0.05)
            ),
            (0.03, 0.05),
        ),
        (lambda x: abs(x[0] - 0.02) + abs(x[1] - 0.08), (0.02, 0.08)),
    ],
)
def test_finds_the_minimum_of_convex_functions(f, x_min):
    res = line_search_2d(f, [0.01, 0.01], LSMSettings(tol=1e-10, max_evals=400))
    scale = max(x_min)
    assert np.allclose(res.x, x_min, atol=0.03 * scale)
    assert res.value <= res.value0
    assert res.evals == len(res.history)


def test_weights_stay_above_the_lower_bound():
    f = lambda x: (x[0] + 1) ** 2 + (x[1] - 0.5) ** 2  # noqa: E731
    res = line_search_2d(f, [0.2, 0.2], LSMSettings(tol=1e-10, max_evals=400))
    assert res.x[0] >= 0.0
    assert res.x[0] == pytest.approx(0.0, abs=0.02)
    assert res.x[1] == pytest.approx(0.5, abs=0.05)


def test_direction_order_and_first_step():
    seq = direction_sequence()
    names = [next(seq)[0] for _ in range(5)]
    assert names == ["d1", "d2", "d3", "d2", "d3"]
    assert np.array_equal(DIRECTIONS["d1"], [1.0, 1.0])
    res = line_search_2d(lambda x: (x[0] - 1) ** 2 + (x[1] - 1) ** 2, [0.02, 0.04])
    first = [h for h in res.history if h[0] == "d1"][0]
    assert first[1] == pytest.approx(0.03)  # mean of the current w(i), k(i) (L2098)
    assert np.allclose(first[2], [0.05, 0.07])


def test_budget_and_settings():
    res = line_search_2d(lambda x: -x[0] - x[1], [0.1, 0.1], LSMSettings(max_evals=7))
    assert res.evals == 7 and res.stopped == "max_evals"
    with pytest.raises(InputError):
        LSMSettings(shrink=1.5).check()
    with pytest.raises(InputError):
        line_search_2d(lambda x: 0.0, [1.0])
    assert gain(1.0, 3.0) == 2.0


def test_lsm_weights_tunes_one_joint_only():
    calls = []

    def f(w, k):
        calls.append((w.copy(), k.copy()))
        return (w[5] - 0.05) ** 2 + (k[5] - 0.02) ** 2

    w, k, res = lsm_weights(f, np.full(6, 0.01), np.full(6, 0.01), 6, LSMSettings(tol=1e-12))
    assert np.allclose(w[:5], 0.01) and np.allclose(k[:5], 0.01)
    assert w[5] == pytest.approx(0.05, abs=0.003) and k[5] == pytest.approx(0.02, abs=0.003)
    assert all(np.allclose(c[0][:5], 0.01) for c in calls)
    with pytest.raises(InputError):
        lsm_weights(f, np.full(6, 0.01), np.full(6, 0.01), 7)
