"""Claims table (analysis.claims): verdicts follow the summary numbers, including false claims."""

import copy
import math

import pytest

from indindo.analysis.claims import (CLAIM_KEYS, EQUIVALENCE_TOLERANCE, FAILS, HOLDS, NOT_EVALUATED,
                             claims_markdown, evaluate_claims)
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS

CASES = ("nominal", "light_model", "heavy_model", "bad_sensors", "extreme_wind",
         "combined_stress")


def _row(case, ctrl, rms_p, rms_R, energy, rms_dw, reps=20, std=0.0):
    row = {"case": case, "controller": ctrl, "rms_p": rms_p, "rms_R": rms_R,
           "rms_p_ss": rms_p / 10, "rms_R_ss": rms_R * 0.9, "energy": energy,
           "rms_dw": rms_dw, "n_reps": 1 if case == "nominal" else reps, "n_diverged": 0}
    row.update({f"{k}_std": std for k in ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy",
                                          "rms_dw")})
    return row


def paper_like_summary() -> list[dict]:
    """A summary in which every claim of the paper is true."""
    # case: (INDI rms_p, NDO rms_p, INDI rms_R, NDO rms_R, INDI energy, NDO energy, rms_dw)
    table = {
        "nominal": (0.15, 0.15, 1e-14, 1e-14, 900.0, 900.0, 5e-15),
        "light_model": (0.15, 0.16, 0.006, 0.050, 650.0, 655.0, 0.3),
        "heavy_model": (0.15, 0.155, 0.006, 0.040, 1370.0, 1372.0, 0.4),
        "bad_sensors": (0.18, 0.18, 0.006, 0.010, 970.0, 971.0, 0.3),
        "extreme_wind": (0.15, 0.15, 0.05, 0.020, 25000.0, 30000.0, 13.0),
        "combined_stress": (0.18, 0.25, 0.014, 0.080, 2040.0, 2050.0, 1.5),
    }
    rows = []
    for case, (pi, pn, ri, rn, ei, en, dw) in table.items():
        rows.append(_row(case, "indi", pi, ri, ei, dw))
        rows.append(_row(case, "ndi_ndo", pn, rn, en, dw))
    return rows


def _set(rows, case, ctrl, **values):
    rows = copy.deepcopy(rows)
    for r in rows:
        if r["case"] == case and r["controller"] == ctrl:
            r.update(values)
    return rows


def _verdicts(rows) -> dict[str, str]:
    return {r.key: r.verdict for r in evaluate_claims(rows)}


def test_one_result_per_claim_in_order():
    assert [r.key for r in evaluate_claims(paper_like_summary())] == list(CLAIM_KEYS)


def test_paper_like_summary_makes_every_claim_hold():
    assert set(_verdicts(paper_like_summary()).values()) == {HOLDS}


def test_nominal_gap_above_tolerance_breaks_equivalence():
    rows = paper_like_summary()
    for ctrl in ("indi", "ndi_ndo"):
        rows = _set(rows, "nominal", ctrl, rms_dw=EQUIVALENCE_TOLERANCE * 10)
    assert _verdicts(rows)["nominal_equivalence"] == FAILS


def test_better_ndo_position_with_light_model_is_reported_false():
    rows = _set(paper_like_summary(), "light_model", "ndi_ndo", rms_p=0.14)
    assert _verdicts(rows)["position_worse_mismatch"] == FAILS


def test_largest_position_gap_elsewhere_is_reported_false():
    rows = _set(paper_like_summary(), "extreme_wind", "ndi_ndo", rms_p=0.5)
    assert _verdicts(rows)["largest_position_gap_combined"] == FAILS


def test_heavy_worse_than_light_is_reported_false():
    rows = _set(paper_like_summary(), "heavy_model", "ndi_ndo", rms_R=0.06)
    assert _verdicts(rows)["orientation_light_worse_than_heavy"] == FAILS


def test_ndo_orientation_without_mismatch_above_mismatch_cases_is_false():
    rows = _set(paper_like_summary(), "extreme_wind", "ndi_ndo", rms_R=0.3)
    assert _verdicts(rows)["orientation_ndo_lower_without_mismatch"] == FAILS


def test_largest_wrench_difference_elsewhere_is_reported_false():
    rows = paper_like_summary()
    for ctrl in ("indi", "ndi_ndo"):
        rows = _set(rows, "combined_stress", ctrl, rms_dw=20.0)
    assert _verdicts(rows)["extreme_wind_largest_dw"] == FAILS


def test_a_diverged_run_breaks_stability():
    rows = _set(paper_like_summary(), "bad_sensors", "indi", n_diverged=1)
    assert _verdicts(rows)["all_stable"] == FAILS


def test_missing_case_gives_not_evaluated():
    rows = [r for r in paper_like_summary() if r["case"] != "extreme_wind"]
    v = _verdicts(rows)
    assert v["extreme_wind_ndo_energy"] == NOT_EVALUATED


def test_nan_metric_gives_not_evaluated():
    rows = _set(paper_like_summary(), "heavy_model", "ndi_ndo", rms_R=math.nan)
    assert _verdicts(rows)["orientation_indi_lower"] == NOT_EVALUATED


def test_evidence_carries_the_deciding_numbers():
    rows = _set(paper_like_summary(), "extreme_wind", "indi", energy=31234.5)
    r = next(r for r in evaluate_claims(rows) if r.key == "extreme_wind_ndo_energy")
    assert r.verdict == FAILS
    assert "3.123e+04" in r.evidence
    assert r.values["extreme_wind.indi.energy"] == pytest.approx(31234.5, rel=0, abs=0)


def test_standard_error_appears_when_realisations_spread():
    rows = paper_like_summary()
    rows = _set(rows, "heavy_model", "ndi_ndo", rms_p_std=0.01)
    r = next(r for r in evaluate_claims(rows) if r.key == "position_worse_mismatch")
    # (0.155 - 0.15) / (0.01 / sqrt(20)) = 2.2 standard errors
    assert "+2.2 s.e." in r.evidence


def test_markdown_has_one_row_per_claim_with_its_verdict():
    md = claims_markdown(evaluate_claims(paper_like_summary())).splitlines()
    assert len(md) == 2 + len(CLAIM_KEYS)
    assert all("**holds**" in line for line in md[2:])


# ------------------------------------------------------------ the paper's pair only
def five_law_summary() -> list[dict]:
    """The paper-like summary plus three laws whose numbers would change every claim
    that read them: huge errors, energy and wrench difference, and a diverged run."""
    rows = paper_like_summary()
    for case in CASES:
        for ctrl in ("ndi", "ndi_mbo", "ndi_eso"):
            rows.append(_row(case, ctrl, rms_p=9.0, rms_R=9.0, energy=1e9, rms_dw=math.nan))
    return _set(rows, "extreme_wind", "ndi", n_diverged=1)


def test_other_laws_change_no_verdict():
    assert _verdicts(five_law_summary()) == _verdicts(paper_like_summary())


def test_other_laws_change_no_deciding_number():
    five = [(r.key, r.evidence, r.values) for r in evaluate_claims(five_law_summary())]
    two = [(r.key, r.evidence, r.values) for r in evaluate_claims(paper_like_summary())]
    assert five == two


def test_stability_counts_the_runs_of_the_pair_only():
    r = next(r for r in evaluate_claims(five_law_summary()) if r.key == "all_stable")
    # 1 nominal + 5 x 20 stochastic realisations, per controller of the pair
    assert r.values == {"n_runs": 2.0 * (1 + 5 * 20), "n_diverged": 0.0}


def test_evidence_names_the_pair_by_its_registry_labels():
    r = next(r for r in evaluate_claims(paper_like_summary())
             if r.key == "largest_position_gap_combined")
    labels = [registry.get(k).label for k in PAPER_CONTROLLERS]
    assert r.evidence.startswith(f"RMS_p({labels[1]}) - RMS_p({labels[0]})")
