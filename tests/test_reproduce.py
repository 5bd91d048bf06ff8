"""Tests of twa_pin.reproduce.ch3_4: the thesis's ch. 3-4 claims that hold in the reconstruction,
the ones that do not (asserted as such and documented in docs/reproduce_ch*.md), and that the
committed pages are up to date (cheap deterministic sections, the full pages take ~2 min)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from twa_pin.reproduce.ch3_4 import run_scenario, table_3_2, table_4_1
from twa_pin.scenarios import get_scenario
from twa_pin.twa.settings import redundant_step_default


@pytest.fixture(scope="module", autouse=True)
def _literal_line_9():
    """The pages' rule (h at every iteration, :func:`twa_pin.twa.settings.literal_line_9`):
    these tests check the reproduction's numbers, made under it."""
    with redundant_step_default("every"):
        yield


DOCS = Path(__file__).resolve().parent.parent / "docs"


@pytest.fixture(scope="module")
def t32():
    return table_3_2()


@pytest.fixture(scope="module")
def t41():
    return table_4_1()


def test_saddle_rmrc_winds_joint_6_past_its_limit_twa_stays_inside():
    sc = get_scenario("m710_saddle_weld")
    rmrc = run_scenario(sc, "rmrc", method="rmrc")
    twa = run_scenario(sc, "twa", method="twa", k=0.0)
    assert rmrc.complete and twa.complete
    q6 = rmrc.result.q[:, 5]
    # Fig. 3.9: joint 6 winds past its ±360 deg limit (the fitted seam runs clockwise: +)
    assert max(q6.max(), -q6.min()) > 2 * math.pi
    assert not rmrc.result.within_limits()
    assert twa.result.within_limits()  # Fig. 3.10
    # inside, but the calibrated Test I run grazes joint 2's limit (0.2 mrad margin): the
    # fit presses against Table 3.5's limits (docs/reproduce_calibrate.md)
    assert twa.result.distance_to_limits().min() > 0.0


def test_puma_20_iterations_twa_error_below_augmented_on_the_median(t32):
    _, v = t32
    aug, twa = v["augmented"], v["twa"]
    assert aug[2] == twa[2] == 285  # one whole turn solved by both
    # Table 3.2's ordering holds on the ordinary segments (medians) ...
    assert twa[3] < aug[3]
    assert twa[4] < aug[4]
    # ... but NOT for the means of eqs 3.20/3.23: a few segments near the stretched elbow
    # dominate them (documented in docs/reproduce_ch3.md)
    assert twa[0] > aug[0]


def test_singularity_term_raises_min_mom_and_lowers_max_cond_near_a_singularity():
    from twa_pin.reproduce.ch3_4 import TOOL_CELL_CH4

    sc = get_scenario("m710_tool60", tool_angle=math.radians(60.0), **TOOL_CELL_CH4)
    bare = run_scenario(sc, "k=0", method="twa", w=0.01, k=0.0).result
    eq49 = run_scenario(sc, "eq 4.9", method="twa", w=0.01, k=0.01).result
    assert np.max(bare.cond) > 100  # comes near a singularity without the term
    assert np.min(eq49.mom) > 2 * np.min(bare.mom)
    assert np.max(eq49.cond) < 0.5 * np.max(bare.cond)
    assert np.max(eq49.ps) < np.max(bare.ps)


#: Residuals of the stored Test I fit (docs/reproduce_calibrate.md): a change to the scenario,
#: the solver or the fit that moves them fails here (rerun `twa-pin reproduce calibrate`).
STORED_FIT_RESIDUALS = {
    "max_cond": -2.4237, "min_mom": 2.5843, "max_ps": -2.5044, "max_j4_deg_s": -2.3672,
    "max_j6_deg_s": -1.0541, "t_sing_1": -1.3443, "t_sing_2": -1.3443, "range_min": 0.918,
    "range_max": -1.0025,
}  # fmt: skip


def test_stored_fit_residuals_are_pinned():
    from twa_pin.reproduce.calibrate import evaluate, misfit, residuals, stored_params

    sc = get_scenario("m710_saddle_weld")
    assert sc.path.meta["tool_offset_m"] == stored_params().tool_offset
    numbers, res, status = evaluate(sc)
    assert status == "ok" and res.within_limits()
    got = residuals(numbers)
    assert got.keys() == STORED_FIT_RESIDUALS.keys()
    for key, want in STORED_FIT_RESIDUALS.items():
        assert got[key] == pytest.approx(want, abs=2e-3), key
    assert misfit(numbers) == pytest.approx(31.0018, abs=0.02)


def test_misfit_is_the_documented_sum():
    from twa_pin.reproduce.calibrate import FAILED, TEST_I_PRINTED, misfit

    printed = {p.key: p.value for p in TEST_I_PRINTED}
    assert misfit(printed) == 0.0
    off = dict(printed, max_cond=163.0 * math.e, t_sing_1=71.0, range_max=5.47)
    assert misfit(off) == pytest.approx(1.0 + 1.0 + 1.0)
    assert misfit(None) == FAILED


def test_tests_I_to_III_indices_differ_on_the_calibrated_saddle(t41):
    """The TCP off joint 6's axis lets the weights reach joints 1-5 and the indices."""
    _, runs = t41
    ref = runs["I"].result
    assert runs["I"].complete and runs["II"].complete and runs["II"].result.within_limits()
    assert runs["III"].stopped_at == 376  # Test III's weights lose the path (a prediction)
    for t in ("II", "III"):
        res = runs[t].result
        n = len(res)
        assert np.max(np.abs(res.q[:, :5] - ref.q[:n, :5])) > 1e-3
        assert abs(np.min(res.mom) - np.min(ref.mom[:n])) > 1e-4
        assert abs(np.max(res.cond) - np.max(ref.cond[:n])) > 1e-3


#: The chapter-4 verdicts on the calibrated saddle (docs/reproduce_ch4.md): Test II improves
#: the three indices but not the J4 speed nor joint 6's span; Test III's weights stop the run.
CH4_VERDICTS = {"II beats I": "holds partly", "III beats II": "does not hold"}


def test_ch4_claim_verdicts_are_pinned(t41):
    from twa_pin.reproduce.ch3_4 import ch4_claims

    _, verdicts = ch4_claims(t41[1])
    assert verdicts == CH4_VERDICTS


def test_committed_ch3_table_3_2_is_up_to_date(t32):
    page = (DOCS / "reproduce_ch3.md").read_text(encoding="utf-8")
    assert t32[0] in page


def test_committed_ch4_table_4_1_is_up_to_date(t41):
    page = (DOCS / "reproduce_ch4.md").read_text(encoding="utf-8")
    assert t41[0] in page


def test_committed_pages_reference_existing_figures():
    for name in ("reproduce_ch3.md", "reproduce_ch4.md"):
        page = (DOCS / name).read_text(encoding="utf-8")
        refs = [p.split(")")[0] for p in page.split("](img/")[1:]]
        assert refs, name
        for ref in refs:
            assert (DOCS / "img" / ref).is_file(), ref


# ------------------------------------------------------------------ chapter 3 fits and verdicts


@pytest.fixture(scope="module")
def m16_runs():
    sc = get_scenario("m16_sphere_milling")
    return {
        m: run_scenario(sc, m, method=m, **({"k": 0.0} if m == "twa" else {}))
        for m in ("rmrc", "augmented", "twa")
    }


def test_m16_stored_placement_reproduces_fig_3_6b(m16_runs):
    """SPHERE_MILLING_FIT (fit_ch3_m16): the augmented method's joint 4, and only it, leaves
    its limit, first near 30 s (L1628)."""
    from twa_pin.reproduce.ch3_4 import claim_verdict
    from twa_pin.reproduce.fit_ch3_5_6 import _first_out

    aug = m16_runs["augmented"]
    assert aug.complete
    assert claim_verdict(aug, frozenset({4})) == "yes"
    assert abs(_first_out(aug.result, 4) - 30.0) < 5.0
    # the start is off the singular q = 0 and reaches the first point
    q0 = aug.result.q[0]
    assert np.linalg.norm(q0) > 0.1


def test_m16_predicted_figures_3_6a_and_c(m16_runs):
    from twa_pin.reproduce.ch3_4 import claim_verdict

    assert claim_verdict(m16_runs["rmrc"], "outside") == "yes"  # Fig. 3.6(a) holds
    assert claim_verdict(m16_runs["twa"], "inside") == "**no**"  # Fig. 3.6(c) does not


def test_claim_verdict_names_the_joint():
    """Fig. 3.6(b)'s verdict compares the joint the thesis names, not just 'outside'."""
    from twa_pin.reproduce.ch3_4 import Run, claim_verdict

    sc = get_scenario("m710_saddle_weld")
    rmrc = run_scenario(sc, "rmrc", method="rmrc")
    assert claim_verdict(rmrc, frozenset({6})) == "yes"  # Fig. 3.9: joint 6
    assert claim_verdict(rmrc, frozenset({4})) == "**no**"
    assert claim_verdict(Run("x", rmrc.result), frozenset({4, 6})) == "partly"


@pytest.mark.parametrize("limits", ["puma560", "centred"])
def test_puma_table_3_2_search_finds_no_twa_run_within_limits(limits):
    """A coarse slice of fit_ch3_puma: θ0 and three other IK starts, both readings; TWA's
    one-turn Table 3.2 run leaves the limits from each (as the full search reports)."""
    from twa_pin.reproduce.fit_ch3_5_6 import PUMA_SEARCH_OUTCOME, puma_starts

    starts = puma_starts()
    assert len(starts) >= 20 and PUMA_SEARCH_OUTCOME["starts"] == len(starts)
    assert PUMA_SEARCH_OUTCOME["readings"][limits]["twa_within"] == 0
    for q in starts[:: len(starts) // 3][:4]:
        sc = get_scenario("puma_circle", limits=limits, q0=q)
        run = run_scenario(sc, "twa", path=sc.path, method="twa", fixed_iterations=20)
        assert run.result is not None and not run.result.within_limits()


def test_calibrate_is_a_reproduce_choice_but_not_part_of_all():
    from twa_pin.cli.app import build_parser
    from twa_pin.cli.reproduce import CHAPTERS, _chapter_function
    from twa_pin.reproduce.calibrate import reproduce_calibrate

    args = build_parser().parse_args(["reproduce", "calibrate"])
    assert args.chapter == "calibrate"
    assert "calibrate" not in CHAPTERS
    assert _chapter_function("calibrate") is reproduce_calibrate


def test_committed_calibration_page_lists_the_stored_fit():
    from twa_pin.reproduce.calibrate import MISFIT_TEXT, params_table, stored_params

    page = (DOCS / "reproduce_calibrate.md").read_text(encoding="utf-8")
    assert params_table(stored_params()) in page
    assert page.index(MISFIT_TEXT.splitlines()[0]) < page.index("## Fitted values")


def test_calibration_scores_every_start_branch_without_raising():
    """Stage 2 tries all eight IK branches; one that misses the first point scores FAILED."""
    from twa_pin.reproduce.calibrate import FAILED, SaddleParams, _score

    scores = [_score(SaddleParams(0.0, 0.1, 0.0, 0.0, 1, b, 0.0), 0.02)[0] for b in range(8)]
    assert FAILED in scores  # at least one branch cannot start there
    assert all(s == FAILED or 0.0 <= s < FAILED for s in scores)
