"""The section "On a vehicle that could fly" (analysis.report.flyable, MODEL.md S22)."""

from dataclasses import replace

import pytest

from indindo.analysis.claims import ClaimResult
from indindo.analysis.report.context import ReportContext
from indindo.analysis.report.flyable import (AT_LIMIT_GOAL, limit_rows, paper_named,
                                             run_flyable, verdict_changes, flyable_lines)
from indindo.blocks.parameters import DEFAULT_SETTINGS


def _claim(key, verdict):
    return ClaimResult(key=key, statement="s", source="src", verdict=verdict, evidence="e")


@pytest.fixture(scope="module")
def outcome(tmp_path_factory):
    ctx = ReportContext(out=tmp_path_factory.mktemp("fly"), cases=(),
                        settings=replace(DEFAULT_SETTINGS, duration=0.3, steady_state_start=0.1),
                        controllers=("indi", "ndi_ndo"), laws=("ndi",), reference="indi",
                        reps=None, seed=3, engine="fast", history_case="nominal", command="",
                        base=None, variants={}, skipped={}, labels={}, claims=(),
                        variant_claims={}, progress=False)
    return run_flyable(ctx, reps=2)


def test_paper_named_strips_the_flyable_suffix():
    assert paper_named([{"case": "light_model_flyable", "x": 1}]) == [
        {"case": "light_model", "x": 1}]


def test_verdict_changes_pairs_by_key():
    paper = [_claim("a", "holds"), _claim("b", "does not hold")]
    assert verdict_changes(paper, [_claim("b", "holds"), _claim("a", "holds")]) == [
        ("a", "holds", "holds"), ("b", "does not hold", "holds")]


def test_limit_rows_flag_a_run_at_the_goal_as_missing_it():
    rows = limit_rows([{"case": "c", "controller": "indi", "n_reps": 2, "n_diverged": 0,
                        "frac_at_limit": AT_LIMIT_GOAL}])
    assert rows[0]["meets_goal"] is False


def test_flyable_campaign_runs_every_compared_law(outcome):
    assert outcome.result.controllers == ("indi", "ndi_ndo", "ndi")


def test_flyable_campaign_flies_the_slowed_reference(outcome):
    assert outcome.result.settings.reference == outcome.flyable.settings.reference


def test_claims_are_read_on_the_flyable_rows(outcome):
    assert len(outcome.claims) > 0


def test_section_counts_the_claims_that_keep_their_verdict(outcome):
    paper = [replace(c, verdict="holds") for c in outcome.claims]
    kept = sum(c.verdict == "holds" for c in outcome.claims)
    text = "\n".join(flyable_lines(outcome, paper))
    assert f"{kept} of {len(paper)} claims keep their verdict" in text


def test_section_says_the_laws_that_read_the_state_read_the_estimate(outcome):
    assert "NDI read the velocity and the rate: here the estimate and the gyro" in "\n".join(
        flyable_lines(outcome, outcome.claims))


def test_section_names_the_state_estimation_of_the_flyable_vehicle(outcome):
    assert "reading the state estimated from a 100 Hz pose sensor" in "\n".join(
        flyable_lines(outcome, outcome.claims))
