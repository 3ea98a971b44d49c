"""Claims table (analysis.claims): paired / Welch statistics and verdicts on per-realisation
rows built so that the answer is known, false claims included."""

import copy
import math

import numpy as np
import pytest
from scipy import stats

from indindo.analysis.claims import (CLAIM_KEYS, EQUIVALENCE_TOLERANCE, FAILS, HOLDS, NEGLIGIBLE,
                                     NOT_EVALUATED, REVERSED, VERDICT_CODES, VERDICTS,
                                     ClaimThresholds, evaluate_claims)
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS

CASES = ("nominal", "light_model", "heavy_model", "bad_sensors", "extreme_wind",
         "combined_stress")
METRICS = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy")
REPS = 20
DURATION = 10.0
#: the claims added to the original eleven
NEW_KEYS = CLAIM_KEYS[11:]

# Means per case: (INDI, NDI+NDO) per metric, then RMS_dw. Built so that every claim of the
# paper holds with margin: e.g. NDO's RMS_p moves off nominal by +0.01 m with the light and
# -0.01 m with the heavy model (mirror) while NDO's light RMS_R is 8.7 % above heavy's and
# INDI's is the same in both (the raised inversion gain amplifies NDO's alone);
# INDI's light and heavy RMS_p_ss stay at nominal while NDO's combined-stress bar is 24 %
# above the tallest other one.
MEANS = {
    "nominal": {"rms_p": (0.15, 0.15), "rms_R": (1e-14, 1e-14), "rms_p_ss": (0.0100, 0.0100),
                "rms_R_ss": (1e-14, 1e-14), "energy": (900.0, 900.0), "rms_dw": 5e-15},
    "light_model": {"rms_p": (0.15, 0.16), "rms_R": (0.006, 0.050),
                    "rms_p_ss": (0.0100, 0.0110), "rms_R_ss": (0.008, 0.048),
                    "energy": (650.0, 655.0), "rms_dw": 0.3},
    "heavy_model": {"rms_p": (0.13, 0.14), "rms_R": (0.006, 0.046),
                    "rms_p_ss": (0.0100, 0.0111), "rms_R_ss": (0.005, 0.044),
                    "energy": (1370.0, 1372.0), "rms_dw": 0.4},
    "bad_sensors": {"rms_p": (0.18, 0.18), "rms_R": (0.006, 0.010),
                    "rms_p_ss": (0.0200, 0.0201), "rms_R_ss": (0.001, 0.009),
                    "energy": (970.0, 971.0), "rms_dw": 0.3},
    "extreme_wind": {"rms_p": (0.15, 0.15), "rms_R": (0.010, 0.020),
                     "rms_p_ss": (0.0100, 0.0100), "rms_R_ss": (0.002, 0.018),
                     "energy": (25000.0, 30000.0), "rms_dw": 13.0},
    "combined_stress": {"rms_p": (0.18, 0.25), "rms_R": (0.014, 0.080),
                        "rms_p_ss": (0.0200, 0.0250), "rms_R_ss": (0.005, 0.072),
                        "energy": (2040.0, 2050.0), "rms_dw": 1.0},
}
#: relative spread over the realisations: common to both controllers (the shared wind and
#: noise) and each controller's own
COMMON, OWN = 0.01, 0.001


def paper_like_rows(reps: int = REPS, seed: int = 0) -> list[dict]:
    """Per-realisation rows (nominal: one deterministic realisation) where every claim holds."""
    rng = np.random.default_rng(seed)
    rows = []
    for case, means in MEANS.items():
        n = 1 if case == "nominal" else reps
        common = rng.normal(0.0, COMMON, n) if n > 1 else np.zeros(1)
        for i, ctrl in enumerate(PAPER_CONTROLLERS):
            own = {m: rng.normal(0.0, OWN, n) if n > 1 else np.zeros(1) for m in METRICS}
            for r in range(n):
                row = {"case": case, "controller": ctrl, "rep": r, "diverged": False}
                for m in METRICS:
                    row[m] = means[m][i] * (1.0 + common[r] + own[m][r])
                row["rms_dw"] = means["rms_dw"] * (1.0 + common[r])
                rows.append(row)
    return rows


def _series(rows, case, ctrl, metric):
    return np.array([r[metric] for r in sorted(rows, key=lambda r: r["rep"])
                     if r["case"] == case and r["controller"] == ctrl])


def _set_series(rows, case, ctrl, metric, values):
    """A copy of ``rows`` with ``metric`` of (case, ctrl) replaced rep by rep."""
    rows = copy.deepcopy(rows)
    for r in rows:
        if r["case"] == case and r["controller"] == ctrl:
            r[metric] = float(values[r["rep"]])
    return rows


def _scale(rows, case, ctrl, metric, factor):
    return _set_series(rows, case, ctrl, metric, _series(rows, case, ctrl, metric) * factor)


def _results(rows, **kw):
    return {r.key: r for r in evaluate_claims(rows, duration=DURATION, **kw)}


def _verdicts(rows, **kw) -> dict[str, str]:
    return {k: r.verdict for k, r in _results(rows, **kw).items()}


# ------------------------------------------------------------------- the list
def test_one_result_per_claim_in_order():
    assert [r.key for r in evaluate_claims(paper_like_rows())] == list(CLAIM_KEYS)


def test_the_original_eleven_keys_come_first():
    assert CLAIM_KEYS[:11] == (
        "nominal_equivalence", "position_worse_mismatch", "position_worse_mismatch_ss",
        "largest_position_gap_combined", "orientation_indi_lower", "orientation_indi_lower_ss",
        "orientation_light_worse_than_heavy", "orientation_ndo_lower_without_mismatch",
        "extreme_wind_largest_dw", "extreme_wind_ndo_energy", "all_stable")


def test_paper_like_rows_make_every_claim_hold():
    assert set(_verdicts(paper_like_rows()).values()) == {HOLDS}


def test_every_claim_states_its_reading_and_source():
    assert all(r.reading and r.source and r.statement for r in evaluate_claims(paper_like_rows()))


def test_verdict_codes_number_the_verdicts_in_order():
    assert [VERDICT_CODES[v] for v in VERDICTS] == list(range(len(VERDICTS)))


# ------------------------------------------------------------------- the statistics
def test_paired_t_equals_scipy_ttest_rel():
    rows = paper_like_rows()
    r = _results(rows)["position_worse_mismatch"]
    expected = stats.ttest_rel(_series(rows, "light_model", "ndi_ndo", "rms_p"),
                               _series(rows, "light_model", "indi", "rms_p")).statistic
    assert r.values["light_model.rms_p.t"] == pytest.approx(expected, rel=1e-12, abs=0)


def test_unpaired_t_across_cases_equals_scipy_welch():
    rows = paper_like_rows()
    r = _results(rows)["orientation_light_worse_than_heavy"]
    expected = stats.ttest_ind(_series(rows, "light_model", "ndi_ndo", "rms_R"),
                               _series(rows, "heavy_model", "ndi_ndo", "rms_R"),
                               equal_var=False).statistic
    assert r.t == pytest.approx(expected, rel=1e-12, abs=0)


def test_effect_is_the_relative_difference_of_the_means():
    rows = paper_like_rows()
    r = _results(rows)["extreme_wind_ndo_energy"]
    ndo = _series(rows, "extreme_wind", "ndi_ndo", "energy").mean()
    indi = _series(rows, "extreme_wind", "indi", "energy").mean()
    assert r.effect == pytest.approx((ndo - indi) / indi, rel=1e-12, abs=0)


def test_small_significant_effect_is_negligible():
    rows = paper_like_rows()
    indi = _series(rows, "extreme_wind", "indi", "energy")
    rows = _set_series(rows, "extreme_wind", "ndi_ndo", "energy", indi * 1.01)  # +1 % < 5 %
    assert _verdicts(rows)["extreme_wind_ndo_energy"] == NEGLIGIBLE


def test_significant_opposite_effect_is_reversed():
    rows = paper_like_rows()
    indi = _series(rows, "light_model", "indi", "rms_p")
    rows = _set_series(rows, "light_model", "ndi_ndo", "rms_p", indi * 0.9)
    assert _verdicts(rows)["position_worse_mismatch"] == REVERSED


def test_small_opposite_effect_does_not_hold():
    rows = paper_like_rows()
    indi = _series(rows, "light_model", "indi", "rms_p")
    rows = _set_series(rows, "light_model", "ndi_ndo", "rms_p", indi * 0.99)
    assert _verdicts(rows)["position_worse_mismatch"] == FAILS


def test_noisy_difference_is_not_significant_and_does_not_hold():
    rows = paper_like_rows()
    indi = _series(rows, "extreme_wind", "indi", "energy")
    # +10 % on average, +-50 % from one realisation to the next: t ~ 0.9
    swing = np.where(np.arange(REPS) % 2 == 0, 0.5, -0.5)
    rows = _set_series(rows, "extreme_wind", "ndi_ndo", "energy", indi * (1.10 + swing))
    assert _verdicts(rows)["extreme_wind_ndo_energy"] == FAILS


def test_pairing_makes_a_difference_hidden_by_the_shared_spread_significant():
    rows = paper_like_rows()
    rng = np.random.default_rng(1)
    common = 1.0 + rng.normal(0.0, 0.3, REPS)   # the shared wind: 30 % spread
    indi = 25000.0 * common
    ndo = indi * 1.10 * (1.0 + rng.normal(0.0, 0.001, REPS))  # +10 %, tiny own spread
    rows = _set_series(rows, "extreme_wind", "indi", "energy", indi)
    rows = _set_series(rows, "extreme_wind", "ndi_ndo", "energy", ndo)
    # the construction: the same numbers read unpaired are not significant
    assert stats.ttest_ind(ndo, indi, equal_var=False).pvalue > 0.05
    assert _verdicts(rows)["extreme_wind_ndo_energy"] == HOLDS


def _diverge(rows, case, ctrl, rep):
    rows = copy.deepcopy(rows)
    for r in rows:
        if (r["case"], r["controller"], r["rep"]) == (case, ctrl, rep):
            r.update({m: math.nan for m in METRICS + ("rms_dw",)}, diverged=True)
    return rows


def test_diverged_realisation_drops_out_of_both_sides_of_the_pair():
    rows = _diverge(paper_like_rows(), "light_model", "ndi_ndo", 3)
    keep = np.arange(REPS) != 3
    expected = stats.ttest_rel(_series(rows, "light_model", "ndi_ndo", "rms_p")[keep],
                               _series(rows, "light_model", "indi", "rms_p")[keep]).statistic
    r = _results(rows)["position_worse_mismatch"]
    assert r.values["light_model.rms_p.t"] == pytest.approx(expected, rel=1e-12, abs=0)


def test_evidence_counts_the_dropped_realisations():
    rows = _diverge(paper_like_rows(), "light_model", "ndi_ndo", 3)
    r = _results(rows)["position_worse_mismatch"]
    assert "n = 19, 1 realisation(s) dropped" in r.evidence


def test_a_diverged_run_breaks_stability():
    rows = _diverge(paper_like_rows(), "bad_sensors", "indi", 0)
    assert _verdicts(rows)["all_stable"] == FAILS


def test_deterministic_single_realisation_decides_by_the_sign():
    r = _results(paper_like_rows(reps=1))["position_worse_mismatch"]
    assert (r.verdict, r.t) == (HOLDS, math.inf)


def test_deterministic_zero_difference_does_not_hold():
    rows = paper_like_rows(reps=1)
    rows = _set_series(rows, "light_model", "ndi_ndo", "rms_p",
                       _series(rows, "light_model", "indi", "rms_p"))
    assert _verdicts(rows)["position_worse_mismatch"] == FAILS


def test_weakest_part_decides_and_reports_the_smallest_effect():
    rows = paper_like_rows()
    indi = _series(rows, "heavy_model", "indi", "rms_p")
    rows = _set_series(rows, "heavy_model", "ndi_ndo", "rms_p", indi * 1.02)  # heavy: +2 %
    r = _results(rows)["position_worse_mismatch"]
    assert (r.verdict, r.effect) == (NEGLIGIBLE, r.values["heavy_model.rms_p.effect"])


def test_practical_threshold_is_a_parameter():
    # light and heavy: NDI+NDO ~ +6.7 % above INDI; a 10 % threshold makes it negligible
    assert _verdicts(paper_like_rows(), practical_threshold=0.10)[
        "position_worse_mismatch"] == NEGLIGIBLE


def test_thresholds_object_gives_the_same_as_keywords():
    a = _results(paper_like_rows(), practical_threshold=0.10, confidence=0.99)
    b = _results(paper_like_rows(),
                 thresholds=ClaimThresholds(practical_threshold=0.10, confidence=0.99))
    assert [(r.verdict, r.evidence) for r in a.values()] == [
        (r.verdict, r.evidence) for r in b.values()]


# ------------------------------------------------------------------- each claim can fail
def _nominal_apart(rows):
    rows = copy.deepcopy(rows)
    for r in rows:
        if r["case"] == "nominal":
            r["rms_dw"] = EQUIVALENCE_TOLERANCE * 10
    return rows


def _peak_heavy(rows):
    return _scale(rows, "heavy_model", "ndi_ndo", "rms_R", 2.0)


FAILING = {
    "nominal_equivalence": _nominal_apart,
    "largest_position_gap_combined": lambda r: _scale(r, "extreme_wind", "ndi_ndo", "rms_p", 3),
    "orientation_light_worse_than_heavy": _peak_heavy,
    "orientation_ndo_lower_without_mismatch":
        lambda r: _scale(r, "extreme_wind", "ndi_ndo", "rms_R", 15.0),
    "extreme_wind_largest_dw": lambda r: _scale(_scale(r, "combined_stress", "indi", "rms_dw", 20),
                                                "combined_stress", "ndi_ndo", "rms_dw", 20),
    "comparable_position_bad_sensors_wind":
        lambda r: _scale(r, "bad_sensors", "ndi_ndo", "rms_p", 1.2),
    "comparable_position_bad_sensors_wind_ss":
        lambda r: _scale(r, "extreme_wind", "ndi_ndo", "rms_p_ss", 2.0),
    "ndo_orientation_peaks_light_combined": _peak_heavy,
    "ndo_orientation_peaks_light_combined_ss":
        lambda r: _scale(r, "extreme_wind", "ndi_ndo", "rms_R_ss", 5.0),
    "indi_orientation_ss_near_zero":
        lambda r: _scale(r, "bad_sensors", "indi", "rms_R_ss", 20.0),
    "orientation_light_worse_than_heavy_ss":
        lambda r: _scale(r, "heavy_model", "ndi_ndo", "rms_R_ss", 1.2),
    "orientation_ndo_lower_without_mismatch_ss":
        lambda r: _scale(r, "bad_sensors", "ndi_ndo", "rms_R_ss", 10.0),
    "largest_position_ss_combined": lambda r: _scale(r, "bad_sensors", "ndi_ndo", "rms_p_ss", 2),
    "indi_near_nominal_ss": lambda r: _scale(r, "light_model", "indi", "rms_p_ss", 2.0),
    "bad_sensors_degrade_similarly": lambda r: _scale(r, "bad_sensors", "ndi_ndo", "rms_p", 1.2),
    "light_heavy_mirror": lambda r: _scale(r, "heavy_model", "ndi_ndo", "rms_p", 1.5),
    "indi_matches_or_outperforms": lambda r: _scale(r, "light_model", "ndi_ndo", "rms_p", 0.8),
    "indi_largest_advantage_degraded":
        lambda r: _scale(r, "extreme_wind", "ndi_ndo", "rms_R", 100.0),
    "indi_energy_moderate": lambda r: _scale(r, "heavy_model", "indi", "energy", 1.2),
    "moderate_wrench_discrepancy": lambda r: _scale(r, "light_model", "indi", "rms_dw", 5.0),
    "indi_orientation_low": lambda r: _scale(r, "extreme_wind", "indi", "rms_R", 3.0),
    "underestimated_inertia_mechanism": _peak_heavy,
    "wrench_differs_tracking_comparable":
        lambda r: _scale(_scale(r, "extreme_wind", "indi", "rms_dw", 0.1),
                         "extreme_wind", "ndi_ndo", "rms_dw", 0.1),
}


def test_every_new_claim_has_a_failing_case():
    assert set(NEW_KEYS) <= set(FAILING)


@pytest.mark.parametrize("key", sorted(FAILING))
def test_claim_is_reported_false_when_the_numbers_say_so(key):
    assert _verdicts(FAILING[key](paper_like_rows()))[key] in (FAILS, REVERSED)


def test_mirror_is_a_sign_flip_of_the_deviation_from_nominal():
    rows = paper_like_rows()
    nominal = _series(rows, "nominal", "ndi_ndo", "rms_p")[0]
    light = _series(rows, "light_model", "ndi_ndo", "rms_p")
    # heavy deviates as far as light, the other way: mirrored
    assert _verdicts(_set_series(rows, "heavy_model", "ndi_ndo", "rms_p",
                                 2 * nominal - light))["light_heavy_mirror"] == HOLDS


def test_mirror_with_the_same_sign_twice_is_reversed():
    rows = paper_like_rows()
    light = _series(rows, "light_model", "ndi_ndo", "rms_p")
    rows = _set_series(rows, "heavy_model", "ndi_ndo", "rms_p", light)
    assert _verdicts(rows)["light_heavy_mirror"] == REVERSED


def test_mirror_effect_is_the_smaller_deviation_over_the_larger():
    r = _results(paper_like_rows())["light_heavy_mirror"]
    dl, dh = r.values["light_model.deviation_rms_p"], r.values["heavy_model.deviation_rms_p"]
    assert r.effect == pytest.approx(min(abs(dl), abs(dh)) / max(abs(dl), abs(dh)),
                                     rel=1e-12, abs=0)


def test_near_nominal_compares_with_nominal_by_a_one_sample_test():
    rows = paper_like_rows()
    r = _results(rows)["indi_near_nominal_ss"]
    x = _series(rows, "light_model", "indi", "rms_p_ss")
    y = _series(rows, "nominal", "indi", "rms_p_ss")[0]
    expected = stats.ttest_1samp(x, y).statistic
    assert r.values["light_model_vs_nominal.indi.rms_p_ss.t"] == pytest.approx(
        expected, rel=1e-9, abs=0)


def test_near_nominal_reads_the_light_and_heavy_cases_only():
    rows = _scale(paper_like_rows(), "bad_sensors", "indi", "rms_p_ss", 10.0)
    assert _verdicts(rows)["indi_near_nominal_ss"] == HOLDS


def test_near_zero_absolute_bound_decides_over_the_ratio():
    rows = paper_like_rows()
    # INDI's bad-sensor RMS_R_ss at 2 deg: 22 % of NDI+NDO's once NDO's is scaled too,
    # so the ratio alone would pass it, but it is above the 1 deg bound
    rows = _scale(_scale(rows, "bad_sensors", "indi", "rms_R_ss", 35.0), "bad_sensors",
                  "ndi_ndo", "rms_R_ss", 50.0)
    assert _verdicts(rows)["indi_orientation_ss_near_zero"] == REVERSED


def test_near_zero_bound_is_a_parameter_in_degrees():
    rows = _scale(paper_like_rows(), "bad_sensors", "indi", "rms_R_ss", 20.0)  # ~1.15 deg
    th = ClaimThresholds(near_zero_degrees=2.0)
    assert _verdicts(rows, thresholds=th)["indi_orientation_ss_near_zero"] == HOLDS


def test_no_relative_effect_against_a_near_zero_reference():
    rows = paper_like_rows()
    # the runner-up's gap near zero against combined stress's: no percentage of it
    rows = _set_series(rows, "light_model", "ndi_ndo", "rms_p",
                       _series(rows, "light_model", "indi", "rms_p") + 1e-9)
    rows = _set_series(rows, "heavy_model", "ndi_ndo", "rms_p",
                       _series(rows, "heavy_model", "indi", "rms_p") + 1e-9)
    rows = _set_series(rows, "extreme_wind", "ndi_ndo", "rms_p",
                       _series(rows, "extreme_wind", "indi", "rms_p") + 1e-9)
    rows = _set_series(rows, "bad_sensors", "ndi_ndo", "rms_p",
                       _series(rows, "bad_sensors", "indi", "rms_p") + 1e-9)
    rows = _set_series(rows, "nominal", "ndi_ndo", "rms_p",
                       _series(rows, "nominal", "indi", "rms_p") + 1e-9)
    r = _results(rows)["largest_position_gap_combined"]
    assert math.isnan(r.effect) and r.verdict == HOLDS


def test_claim_reports_the_ratio_and_the_difference_in_units():
    rows = paper_like_rows()
    r = _results(rows)["position_worse_mismatch_ss"]
    case = "light_model" if r.evidence.index("light") < r.evidence.index("heavy") else None
    ndo = {c: _series(rows, c, "ndi_ndo", "rms_p_ss").mean() for c in ("light_model",
                                                                      "heavy_model")}
    indi = {c: _series(rows, c, "indi", "rms_p_ss").mean() for c in ndo}
    assert case and r.unit == "m"
    assert any(r.ratio == pytest.approx(ndo[c] / indi[c], rel=1e-12, abs=0)
               and r.difference == pytest.approx(ndo[c] - indi[c], rel=1e-9, abs=0)
               for c in ndo)


def test_near_zero_ratio_is_indi_over_ndo():
    rows = paper_like_rows()
    r = _results(rows)["indi_orientation_ss_near_zero"]
    ratio = (_series(rows, "bad_sensors", "indi", "rms_R_ss").mean()
             / _series(rows, "bad_sensors", "ndi_ndo", "rms_R_ss").mean())
    assert r.values["bad_sensors.rms_R_ss.ratio"] == pytest.approx(ratio, rel=1e-12, abs=0)


def test_wrench_scale_is_the_rms_commanded_wrench():
    rows = paper_like_rows()
    r = _results(rows)["wrench_differs_tracking_comparable"]
    dw = _series(rows, "extreme_wind", "indi", "rms_dw")
    energy = _series(rows, "extreme_wind", "indi", "energy")
    assert r.values["extreme_wind.rms_dw_over_rms_w"] == pytest.approx(
        np.mean(dw / np.sqrt(energy / DURATION)), rel=1e-12, abs=0)


# ------------------------------------------------------------------- not evaluated
def test_missing_case_gives_not_evaluated():
    rows = [r for r in paper_like_rows() if r["case"] != "extreme_wind"]
    assert _verdicts(rows)["extreme_wind_ndo_energy"] == NOT_EVALUATED


def test_not_evaluated_has_no_effect():
    rows = [r for r in paper_like_rows() if r["case"] != "extreme_wind"]
    assert math.isnan(_results(rows)["extreme_wind_ndo_energy"].effect)


def test_all_realisations_diverged_gives_not_evaluated():
    rows = paper_like_rows()
    for rep in range(REPS):
        rows = _diverge(rows, "heavy_model", "ndi_ndo", rep)
    assert _verdicts(rows)["orientation_indi_lower"] == NOT_EVALUATED


def test_wrench_claim_needs_the_horizon():
    r = next(r for r in evaluate_claims(paper_like_rows())
             if r.key == "wrench_differs_tracking_comparable")
    assert r.verdict == NOT_EVALUATED


# ------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw, name", [({"practical_threshold": 0.0}, "practical_threshold"),
                                      ({"confidence": 1.0}, "confidence"),
                                      ({"duration": -1.0}, "duration"),
                                      ({"thresholds": 0.05}, "thresholds")])
def test_bad_parameter_is_named(kw, name):
    with pytest.raises(ValueError, match=name):
        evaluate_claims(paper_like_rows(), **kw)


def test_summary_rows_are_refused():
    with pytest.raises(ValueError, match="'rep'"):
        evaluate_claims([{"case": "nominal", "controller": "indi", "n_reps": 1}])


def test_duplicate_realisation_is_refused():
    rows = paper_like_rows()
    with pytest.raises(ValueError, match="appears twice"):
        evaluate_claims(rows + [dict(rows[0])])


def test_threshold_out_of_range_is_named():
    with pytest.raises(ValueError, match="near_zero_fraction"):
        ClaimThresholds(near_zero_fraction=-0.1)


# ------------------------------------------------------------------- the paper's pair only
def five_law_rows() -> list[dict]:
    """The paper-like rows plus three laws whose numbers would change every claim that read
    them: huge errors and energy, NaN wrench difference, a diverged run."""
    rows = paper_like_rows()
    extra = []
    for r in rows:
        if r["controller"] == "indi":
            for ctrl in ("ndi", "ndi_mbo", "ndi_eso"):
                extra.append({**r, "controller": ctrl, "rms_p": 9.0, "rms_R": 9.0,
                              "rms_p_ss": 9.0, "rms_R_ss": 9.0, "energy": 1e9,
                              "rms_dw": math.nan, "diverged": r["rep"] == 1})
    return rows + extra


def test_other_laws_change_no_verdict():
    assert _verdicts(five_law_rows()) == _verdicts(paper_like_rows())


def test_other_laws_change_no_deciding_number():
    five = [(r.key, r.evidence, r.values) for r in _results(five_law_rows()).values()]
    two = [(r.key, r.evidence, r.values) for r in _results(paper_like_rows()).values()]
    assert five == two


def test_stability_counts_the_runs_of_the_pair_only():
    r = _results(five_law_rows())["all_stable"]
    # 1 nominal + 5 x 20 stochastic realisations, per controller of the pair
    assert (r.values["n_runs"], r.values["n_diverged"]) == (2.0 * (1 + 5 * REPS), 0.0)


def test_evidence_names_the_pair_by_its_registry_labels():
    r = _results(paper_like_rows())["position_worse_mismatch"]
    labels = [registry.get(k).label for k in PAPER_CONTROLLERS]
    assert r.evidence.startswith(f"light_model: {labels[1]} ")


# ------------------------------------------------------------------- a real campaign
def test_every_claim_gets_a_verdict_on_a_tiny_campaign():
    from dataclasses import replace

    from indindo.analysis.campaign.cases import paper_cases
    from indindo.analysis.campaign.run import run_campaign
    from indindo.blocks.parameters import DEFAULT_SETTINGS

    settings = replace(DEFAULT_SETTINGS, duration=0.05, steady_state_start=0.02)
    result = run_campaign(paper_cases(), settings, reps=2)
    verdicts = [r.verdict for r in evaluate_claims(result.rows, duration=settings.duration)]
    assert len(verdicts) == len(CLAIM_KEYS) and set(verdicts) <= set(VERDICTS)


# ------------------------------------------------------------ the inertia mechanism
MECHANISM = "underestimated_inertia_mechanism"


def test_the_light_model_is_the_case_whose_inversion_gain_is_raised():
    from indindo.analysis.claim_checks import inversion_gain
    # the vehicle's J = J_n (1 - 0.2), the laws invert J_n: J_n / J = 1 / 0.8
    assert (inversion_gain("light_model"), inversion_gain("heavy_model")) == \
        pytest.approx((1.25, 1 / 1.2), rel=1e-15)


def test_mechanism_holds_when_ndo_alone_degrades_more_with_the_raised_gain():
    assert _verdicts(paper_like_rows())[MECHANISM] == HOLDS


def test_mechanism_does_not_hold_when_the_light_and_heavy_errors_are_equal():
    rows = paper_like_rows()
    heavy = _series(rows, "heavy_model", "ndi_ndo", "rms_R")
    light = _set_series(rows, "light_model", "ndi_ndo", "rms_R", heavy)
    assert _verdicts(light)[MECHANISM] == FAILS


def test_mechanism_fails_when_indi_grows_by_the_same_factor():
    # NDI+NDO still 8.7 % worse with the light model, but so is INDI: not NDI+NDO's own
    rows = _scale(paper_like_rows(), "light_model", "indi", "rms_R", 0.050 / 0.046)
    result = _results(rows)[MECHANISM]
    assert result.verdict in (FAILS, NEGLIGIBLE) and \
        result.values["light_model_vs_heavy_model.ndi_ndo.rms_R.effect"] > 0.05


def test_mechanism_reads_the_ndo_ratio_against_the_gain_ratio():
    values = _results(paper_like_rows())[MECHANISM].values
    assert (values["light_model_over_heavy_model.ndi_ndo.rms_R"],
            values["inversion_gain_ratio"]) == pytest.approx((0.050 / 0.046, 1.5), rel=0.02)


def test_mechanism_is_reversed_when_the_lowered_gain_degrades_more():
    assert _verdicts(_peak_heavy(paper_like_rows()))[MECHANISM] == REVERSED


def test_no_ratio_is_printed_against_a_reference_at_rounding():
    from indindo.analysis.claim_parts import ratio_text
    assert ratio_text(0.0373, 1.4e-14) == "n/a (reference < 1e-10, rounding)"


def test_mechanism_reads_the_gains_of_the_inertia_the_cases_ran_with():
    # an override that swaps the mismatch: heavy_model now has the raised gain
    swapped = {"light_model": 0.2, "heavy_model": -0.2}
    assert _verdicts(paper_like_rows(), inertia_variations=swapped)[MECHANISM] == REVERSED


def test_mechanism_is_not_evaluated_when_both_cases_have_the_same_inertia():
    same = {"light_model": 0.05, "heavy_model": 0.05}
    assert _verdicts(paper_like_rows(), inertia_variations=same)[MECHANISM] == NOT_EVALUATED
