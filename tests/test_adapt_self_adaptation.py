"""Algorithm 4.1 end to end on shortened thesis tasks (every 20th point, one turn)."""

from __future__ import annotations

import numpy as np
import pytest

from twa_pin.adapt.lsm import LSMSettings
from twa_pin.adapt.self_adaptation import self_adapt
from twa_pin.scenarios import scenario_task
from twa_pin.twa.settings import redundant_step_default

FAST = LSMSettings(max_evals=20)


@pytest.mark.parametrize("scenario", ["m710_rectangle_perp", "m16_tilted_tool", "m710_tool60"])
def test_adapted_weights_beat_the_initial_ones(scenario):
    task, _ = scenario_task(scenario, stride=20, turns=1)
    sa = self_adapt(task, lsm=FAST, progress=False)
    assert sa.improved, sa.trials_csv()
    assert sa.score < sa.score0
    assert sa.trials[0].stage == "initial" and sa.trials[0].number == 0
    assert sum(t.best for t in sa.trials) >= 2
    assert sa.result is not None and len(sa.result) == len(task.path)
    # on the stride-20 subsample the run applies 20·w (the full path's gain per metre)
    scale = task.weight_scale()
    assert scale == 20.0
    assert np.allclose(sa.result.weights[0], scale * sa.w)
    assert np.allclose(sa.result.kweights[0], scale * sa.k)
    changed = {i + 1 for i in np.flatnonzero(~np.isclose(sa.w, sa.w0) | ~np.isclose(sa.k, sa.k0))}
    assert changed <= set(sa.joints)


def test_saddle_weld_weights_reach_the_indices_on_the_calibrated_tcp():
    """Test IV (§5.4.2) on the calibrated saddle (TCP 0.3 m off joint 6's axis, e_t ∥ e6):
    IWS picks joints 6 and 4, and JTPEA finds better weights (lower max ω_ps), which is only
    possible because the spin now moves the wrist. The thesis's own Test IV weights shrink joint
    6's span, as it says, but on this short task (every 20th point, one turn) they lower min
    ω_mom instead of raising it by 247 % (docs/reproduce_ch5.md has the full-path verdicts).
    Under the pages' rule (h at every iteration), as docs/reproduce_ch5.md."""
    with redundant_step_default("every"):
        _saddle_weld_test_iv()


def _saddle_weld_test_iv():
    task, sc = scenario_task("m710_saddle_weld", stride=20, turns=1)
    sa = self_adapt(task, lsm=LSMSettings(max_evals=8), progress=False)
    assert sa.iws.case == "parallel" and set(sa.joints) == {4, 6}
    assert sa.improved and sa.score.ps < sa.score0.ps
    test4 = sc.path.meta["test_IV_weights"]
    r4 = task.run(test4["w"], test4["k"])
    r0 = sa.initial
    rng = r4.metrics()["joint_range"][5], r0.metrics()["joint_range"][5]
    assert rng[0] < 0.5 * rng[1]
    assert np.min(r4.mom) < np.min(r0.mom)  # the +247 % does not hold here


def test_interrupt_keeps_the_best_so_far(monkeypatch):
    task, _ = scenario_task("m16_tilted_tool", stride=20, turns=1)
    task.ready()
    real = task.run
    calls = {"n": 0}

    def run(w, k, **kw):
        calls["n"] += 1
        if calls["n"] == 6:
            raise KeyboardInterrupt
        return real(w, k, **kw)

    monkeypatch.setattr(task, "run", run)
    sa = self_adapt(task, lsm=FAST, progress=False)
    assert sa.interrupted and "interrupted" in sa.message
    assert len(sa.trials) == 5
    best = [t for t in sa.trials if t.best][-1]
    assert np.allclose(sa.w, best.w) and sa.result is not None
    assert sa.trials_csv().count("\n") == 6  # header + five trials


def test_subsample_weights_keep_the_full_paths_gain_per_metre():
    """Under h once per point a stride-s subsample applies s·w; under h at every iteration
    (the pages' rule) the weights as given; a weights_fn's weights as it returns them."""
    from twa_pin.adapt.task import subsample

    task, sc = scenario_task("m710_rectangle_perp", stride=4, turns=1)
    assert task.path.meta["stride"] == 4
    assert subsample(task.path, 3).meta["stride"] == 12  # composed
    assert task.weight_scale() == 4.0
    assert task.weight_scale({"weights_fn": lambda *a: a[3:]}) == 1.0
    with redundant_step_default("every"):
        assert task.weight_scale() == 1.0
    r = task.run(task.w0, task.k0)
    assert np.allclose(r.weights[0], 4.0 * task.w0)
