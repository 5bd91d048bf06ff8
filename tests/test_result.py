"""twa.result: the block-wise joint speeds behind Result.metrics (issue 15: no (N, n) copies)."""

from __future__ import annotations

import numpy as np
import pytest

from twa_pin.scenarios import get_scenario
from twa_pin.twa.follow import follow_path


@pytest.fixture(scope="module")
def result():
    sc = get_scenario("m710_saddle_weld")  # one turn, 1830 points
    return follow_path(sc.make_robot(), sc.path, sc.q0, **sc.follow_options())


@pytest.mark.parametrize("rows", [1, 2, 3, 7, 64, 10_000])
def test_qd_blocks_equal_the_whole_gradient(result, rows):
    """Blocks of any size, a lone last point included, are np.gradient of the whole path."""
    blocks = list(result.qd_blocks(rows))
    assert [s for s, _ in blocks] == list(range(0, len(result), rows))
    np.testing.assert_array_equal(np.concatenate([b for _, b in blocks]), result.qd)


def test_metrics_speeds_and_distances_match_the_whole_arrays(result):
    m = result.metrics(speed_limit=0.5)
    qd = np.abs(result.qd)
    assert m["max_joint_speed"] == float(qd.max())
    assert m["max_joint_speed_per_joint"] == qd.max(axis=0).tolist()
    assert m["min_distance_to_limits"] == float(result.distance_to_limits().min())
    assert m["within_speed_limits"] == bool(np.all(qd <= 0.5 + 1e-12))
    assert result.metrics(speed_limit=10.0)["within_speed_limits"] is True
