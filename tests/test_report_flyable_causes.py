"""Why flyable pairs miss a goal, and what keeps the paper's pair apart
(analysis.report.flyable_causes, MODEL.md S22.3)."""

from dataclasses import replace

import pytest

from indindo.analysis.campaign.flyable import flyable_set
from indindo.analysis.report import flyable_causes as fc
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, SensorQuality, WindModel

SHORT = replace(DEFAULT_SETTINGS, duration=0.2, steady_state_start=0.1)


@pytest.fixture(scope="module")
def fly():
    return flyable_set(SHORT)


def _cause(key):
    return next(c for c in fc.CAUSES if c.key == key)


def test_removing_the_sensors_makes_them_ideal():
    assert _cause("ideal_sensors").removed(CASES["combined_stress"]).sensor == SensorQuality()


def test_removing_the_wind_leaves_no_wind():
    assert _cause("no_wind").removed(CASES["extreme_wind"]).wind == WindModel()


def test_removing_the_mismatch_keeps_the_wind_and_the_sensors():
    case = CASES["combined_stress"]
    out = _cause("no_mismatch").removed(case)
    assert (out.mass_variation, out.inertia_variation, out.wind, out.sensor) == (
        0.0, 0.0, case.wind, case.sensor)


def test_the_nominal_case_has_no_cause_to_remove():
    assert not any(c.present(CASES["nominal"]) for c in fc.CAUSES)


@pytest.fixture(scope="module")
def variants(fly):
    return fc.cause_campaign(fly, ["combined_stress_flyable"], ("indi", "ndi_ndo"), "indi",
                             reps=1, seed=3)


def test_the_variant_campaign_has_one_case_per_present_cause(variants):
    assert sorted({r["case"] for r in variants.summary}) == [
        "combined_stress_flyable__ideal_sensors", "combined_stress_flyable__no_mismatch",
        "combined_stress_flyable__no_wind"]


def test_a_campaign_of_cases_without_causes_is_none(fly):
    assert fc.cause_campaign(fly, ["nominal_flyable"], ("indi",), "indi", reps=1) is None


def test_cause_rows_read_the_flyable_and_each_variants_figures(variants):
    summary = [{"case": "combined_stress_flyable", "controller": "indi", "n_reps": 4,
                "n_lost": 1, "frac_at_limit": 0.5}]
    row = fc.cause_rows(summary, variants, [("combined_stress_flyable", "indi")])[0]
    assert (row["frac_at_limit"], row["lost"], sorted(row["without"])) == (
        0.5, 0.25, ["ideal_sensors", "no_mismatch", "no_wind"])


def _row(at_limit, without):
    return {"case": "c", "controller": "indi", "frac_at_limit": at_limit, "lost": 0.0,
            "without": {k: {"frac_at_limit": v, "lost": 0.0} for k, v in without.items()}}


def test_cause_lines_count_the_pairs_a_removal_brings_under_the_goal():
    rows = [_row(0.3, {"no_wind": 0.01, "ideal_sensors": 0.2}),
            _row(0.2, {"no_wind": 0.1, "ideal_sensors": 0.01})]
    text = "\n".join(fc.cause_lines(rows, 0.05, 3))
    assert "with ideal sensors 1 of 2; with no wind 1 of 2." in text


def test_cause_lines_mark_an_absent_cause():
    text = "\n".join(fc.cause_lines([_row(0.3, {"no_wind": 0.01})], 0.05, 3))
    assert "| c | INDI | 30 % | - | 1 % | - |" in text


def test_equivalence_lines_name_the_options_above_rounding():
    rows = [{"option": "none", "rms_dw": 0.0, "diverged": False},
            {"option": "latency", "rms_dw": 1e-15, "diverged": False},
            {"option": "rotor dynamics", "rms_dw": 0.01, "diverged": False},
            {"option": "all", "rms_dw": 0.02, "diverged": False}]
    assert fc.equivalence_lines(rows, ("indi", "ndi_ndo"), 1e-9)[-1] == (
        "Above rounding (1e-09 N) alone: rotor dynamics.")


@pytest.fixture(scope="module")
def equivalence(fly):
    return fc.equivalence_by_option(fly, ("indi", "ndi_ndo"), seed=3)


def test_the_paper_model_keeps_the_pair_equal_to_rounding(equivalence):
    assert equivalence[0]["rms_dw"] <= 1e-9


def test_matched_latency_alone_keeps_the_pair_equal_to_rounding(equivalence):
    assert next(r for r in equivalence if r["option"] == "latency")["rms_dw"] <= 1e-9


def test_every_option_of_the_flyable_vehicle_is_a_row(fly, equivalence):
    from indindo.diagrams import vehicle_options

    on = [e.label for e in vehicle_options.entries() if e.is_on(fly.settings.vehicle)]
    assert [r["option"] for r in equivalence][1:-1] == on
