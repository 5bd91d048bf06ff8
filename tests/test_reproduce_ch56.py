"""The committed chapter 5-6 pages are regenerated deterministically; this cheap check
regenerates the two small tables that need no TWA run and compares them with the committed
sections. The full check is ``twa-pin reproduce ch5 && twa-pin reproduce ch6 &&
git diff --exit-code docs/`` (minutes, not run here)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from twa_pin.reproduce.ch5_6 import iws_table, parameters_table
from twa_pin.twa.settings import redundant_step_default


@pytest.fixture(scope="module", autouse=True)
def _literal_line_9():
    """The pages' rule (h at every iteration, :func:`twa_pin.twa.settings.literal_line_9`):
    these tests check the reproduction's numbers, made under it."""
    with redundant_step_default("every"):
        yield


DOCS = Path(__file__).resolve().parents[1] / "docs"


def _section(page: str, name: str) -> str:
    text = (DOCS / page).read_text(encoding="utf-8")
    m = re.search(rf"<!-- table:{name} -->\n(.*?)\n<!-- /table:{name} -->", text, re.S)
    assert m, f"{page} has no table {name}"
    return m.group(1)


@pytest.mark.parametrize(
    ("page", "name", "make"),
    [("reproduce_ch5.md", "iws", iws_table), ("reproduce_ch6.md", "params", parameters_table)],
)
def test_committed_table_is_current(page, name, make):
    if not (DOCS / page).is_file():
        pytest.skip(f"docs/{page} not generated yet")
    assert _section(page, name) == make()


# ------------------------------------------------------------------ stored fits and verdicts


@pytest.fixture(scope="module")
def table_5_1_runs():
    from twa_pin.reproduce.ch5_6 import _Run
    from twa_pin.scenarios import scenario_task

    task, sc = scenario_task("m16_tilted_tool")
    task.ready()
    tw = sc.path.meta["thesis_weights"]
    initial = _Run("initial", task, task.w0, task.k0)
    t1 = _Run("Test 1", task, tw["test1"]["w"], tw["test1"]["k"])
    t2 = _Run("Test 2", task, tw["test2"]["w"], tw["test2"]["k"])
    return initial, t1, t2


def test_table_5_1_stored_fit_breaks_joints_4_and_5_like_the_thesis(table_5_1_runs):
    from twa_pin.reproduce.fit_ch3_5_6 import ch5_numbers, ch5_residuals

    initial, _, _ = table_5_1_runs
    numbers = ch5_numbers(initial.result, not initial.ok)
    assert numbers["out"] == (4, 5)  # L2206: the 4th and 5th joints out of their limits
    res = ch5_residuals(numbers)
    assert res["out_of_limit_joints"] == 0
    assert -0.6 < res["min_mom"] < -0.2  # min ω_mom ≈ 0.13 against the printed 0.197


def test_table_5_1_verdicts_of_the_predicted_runs(table_5_1_runs):
    from twa_pin.reproduce.ch5_6 import table_5_1_claims

    verdicts = [row[-1] for row in table_5_1_claims(*table_5_1_runs)]
    # Test 1's weights bring every joint inside but lower min ω_mom; Test 2's leave J4/J5
    # out and its min ω_mom just below the initial; Test 2 has the higher min ω_mom of the
    # two but the larger wrist motion (see docs/reproduce_ch5.md)
    assert verdicts == ["holds partly", "does not hold", "holds partly"]


def test_verdict_words():
    from twa_pin.reproduce.ch5_6 import verdict

    assert verdict([True, True]) == "holds"
    assert verdict([True, False]) == "holds partly"
    assert verdict([False]) == "does not hold"
    assert verdict([]) == "does not hold"


def test_negative_k_of_eq_6_8_reaches_twa_when_unfloored():
    import math

    import numpy as np

    from twa_pin.adapt.dynamic import DynamicParams, WeightsAdapter
    from twa_pin.errors import UnreachablePoint
    from twa_pin.scenarios import scenario_task

    task, _ = scenario_task("m710_tool60", stride=40, turns=1)
    task.ready()
    n = len(task.path)
    neg = WeightsAdapter(task.robot, n, DynamicParams(k_floor=-math.inf), 0.0, -0.5)
    try:
        res = task.run(task.w0, task.k0, weights_fn=neg)
    except UnreachablePoint as exc:  # a negative k may well lose the path: what ran counts
        res = exc.partial
    assert len(res) > 5
    assert np.min(res.kweights[:, 3:]) < 0  # eq 6.8 with c_sing = -0.5 < -m/s
    clamped = WeightsAdapter(task.robot, n, DynamicParams(), 0.0, -0.5)
    res0 = task.run(task.w0, task.k0, weights_fn=clamped)
    assert np.min(res0.kweights) == 0.0


@pytest.fixture(scope="module")
def ch6_runs():
    from twa_pin.reproduce.ch5_6 import table_6_1_runs

    return table_6_1_runs()


def test_ch6_stored_fit_residuals(ch6_runs):
    """The stored TOOL60_FIT reproduces its fit (python -m twa_pin.reproduce.fit_ch3_5_6 ch6):
    Test A out of limits, Test B's high speeds near the printed instant."""
    from twa_pin.reproduce.fit_ch3_5_6 import ch6_misfit, ch6_numbers

    _, _, _, (run_a, run_b, _, _), t_c = ch6_runs
    assert run_a.ok and run_b.ok
    num = ch6_numbers(run_a.result, run_b.result)
    assert not num["A_in"]  # Test A leaves the limits (thesis: J5 134°, J6 417°)
    assert 150 < num["A_J5_deg"] < 165 and 265 < num["A_J6_deg"] < 290
    assert 180 < num["B_v4_deg_s"] < 250 and 300 < num["B_v6_deg_s"] < 380
    assert abs(num["B_t_s"] - 74.0) < 2.0 and t_c == pytest.approx(num["B_t_s"])
    assert 9.0 < ch6_misfit(num) < 11.0


def test_ch6_verdicts_of_the_predicted_runs(ch6_runs):
    from twa_pin.reproduce.ch5_6 import table_6_1_claims

    _, _, _, (run_a, run_b, run_c0, run_cn), _ = ch6_runs
    verdicts = [row[-1] for row in table_6_1_claims(run_a, run_b, [run_c0, run_cn])]
    # Test B holds (inside, J5/J6 reduced); Test C fails under both readings of k
    assert verdicts == ["holds"] + ["does not hold"] * 4


def test_committed_ch6_claims_are_current(ch6_runs):
    from twa_pin.reproduce.ch5_6 import _table, table_6_1_claims

    _, _, _, (run_a, run_b, run_c0, run_cn), _ = ch6_runs
    rows = table_6_1_claims(run_a, run_b, [run_c0, run_cn])
    table = _table(["claim", "thesis", "project (predicted)", "verdict"], rows)
    assert _section("reproduce_ch6.md", "table_6_1_claims") == table


def test_fit_command_refuses_an_unknown_fit(capsys):
    from twa_pin.cli import main as cli_main
    from twa_pin.reproduce.fit_ch3_5_6 import main

    assert main(["ch9"]) == 2
    assert "usage" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:  # argparse: not a choice
        cli_main(["reproduce", "fit-ch9"])
    assert exc.value.code == 2


#: Test IV's verdicts with the thesis's weights (eqs 5.8-5.9) on the calibrated saddle.
TEST_IV_PRINTED_VERDICTS = {
    "min ω_mom +247 % (×3.47) over the initial run, eqs 5.8-5.9": "does not hold",
    "joint 6 span 21 % of the initial run's, eqs 5.8-5.9": "holds partly",
    "joint 6 span smaller than Test III's, eqs 5.8-5.9": "holds",
}


def test_test_iv_verdicts_with_the_printed_weights_are_pinned():
    """Predictions on the stored Test I fit: the initial run (eq 4.13), Test III's and Test
    IV's printed weights on the full path; the self-adapted column is on the page only."""
    from twa_pin.reproduce.ch5_6 import _Run, claims_test_iv
    from twa_pin.scenarios import scenario_task

    task, sc = scenario_task("m710_saddle_weld")
    t3, t4 = sc.path.meta["test_III_weights"], sc.path.meta["test_IV_weights"]
    runs = [
        _Run("initial", task, task.w0, task.k0),
        _Run("III", task, t3["w"], t3["k"]),
        _Run("IV", task, t4["w"], t4["k"]),
    ]
    table, verdicts = claims_test_iv([*runs, runs[2]])
    for claim, want in TEST_IV_PRINTED_VERDICTS.items():
        assert verdicts[claim] == want, claim
    committed = _section("reproduce_ch5.md", "example2_claims")
    for line in table.splitlines():
        if "eqs 5.8-5.9" in line:
            assert line in committed
