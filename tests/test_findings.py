"""Findings (analysis.findings): each rule's sentences follow the numbers it is fed.

The inputs are summary rows built so that each answer is known; a test alters them (a gap
that vanishes, a case that diverges, a law that wins) and reads the sentence that follows.
"""

import dataclasses
import math

import pytest

from indindo.analysis.claims import FAILS, HOLDS, ClaimResult
from indindo.analysis.findings import (FINDING_KEYS, MECHANISM, Finding, FindingInputs, StudyPoints,
                                       accelerometer_bias_error, bad_sensor_finding,
                                       compute_findings, degrees, feasibility_finding,
                                       laws_finding, linear_orientation_ratio, mismatch_finding,
                                       nominal_finding, orientation_finding)
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS

PAPER_CASES = ("nominal", "light_model", "heavy_model", "bad_sensors", "extreme_wind",
               "combined_stress")
#: per case: (INDI, NDI+NDO) means of the metrics, then RMS_dw
MEANS = {
    "nominal": {"rms_p": (0.153, 0.153), "rms_R": (1e-14, 1e-14), "rms_p_ss": (0.0069, 0.0069),
                "rms_R_ss": (1.5e-14, 1.5e-14), "energy": (908.0, 908.0), "rms_dw": 5e-15},
    "light_model": {"rms_p": (0.1532, 0.1526), "rms_R": (0.0063, 0.0373),
                    "rms_p_ss": (0.00707, 0.00745), "rms_R_ss": (0.006, 0.036),
                    "energy": (656.0, 658.0), "rms_dw": 0.32},
    "heavy_model": {"rms_p": (0.1532, 0.1544), "rms_R": (0.0062, 0.0375),
                    "rms_p_ss": (0.00708, 0.00757), "rms_R_ss": (0.006, 0.037),
                    "energy": (1375.0, 1372.0), "rms_dw": 0.42},
    "bad_sensors": {"rms_p": (0.183, 0.183), "rms_R": (0.0067, 0.037),
                    "rms_p_ss": (0.0934, 0.0936), "rms_R_ss": (0.0062, 0.036),
                    "energy": (973.0, 974.0), "rms_dw": 0.34},
    "extreme_wind": {"rms_p": (0.153, 0.157), "rms_R": (0.054, 0.29),
                     "rms_p_ss": (0.0079, 0.022), "rms_R_ss": (0.038, 0.23),
                     "energy": (25180.0, 25230.0), "rms_dw": 13.1},
    "combined_stress": {"rms_p": (0.183, 0.1835), "rms_R": (0.0145, 0.085),
                        "rms_p_ss": (0.0934, 0.0942), "rms_R_ss": (0.0123, 0.073),
                        "energy": (2040.0, 2047.0), "rms_dw": 1.5},
}
LAWS = {"indi": ("INDI", ("accelerometer", "differentiated gyro", "applied wrench")),
        "ndi_ndo": ("NDI+NDO", ("accelerometer", "gyro", "differentiated gyro",
                                "true velocity or rate", "applied wrench")),
        "ndi_eso": ("NDI+ESO", ("true velocity or rate", "applied wrench"))}


def summary(means=MEANS, reps: int = 20, eso_factor: float | None = None) -> list[dict]:
    """Summary rows of the pair (and NDI+ESO at ``eso_factor`` times INDI when given)."""
    rows = []
    for case, m in means.items():
        n = 1 if case == "nominal" else reps
        for i, ctrl in enumerate(("indi", "ndi_ndo")):
            rows.append({"case": case, "controller": ctrl, "n_reps": n, "n_diverged": 0,
                         **{k: v[i] for k, v in m.items() if k != "rms_dw"},
                         "rms_dw": m["rms_dw"]})
        if eso_factor is not None:
            rows.append({"case": case, "controller": "ndi_eso", "n_reps": n, "n_diverged": 0,
                         **{k: v[0] * eso_factor for k, v in m.items() if k != "rms_dw"},
                         "rms_dw": m["rms_dw"]})
    return rows


def with_mean(rows, case, ctrl, metric, value):
    rows = [dict(r) for r in rows]
    for r in rows:
        if r["case"] == case and r["controller"] == ctrl:
            r[metric] = value
    return rows


def inputs(**kw) -> FindingInputs:
    base = dict(summary=summary(), claims=(), settings=DEFAULT_SETTINGS,
                cases=tuple(CASES[c] for c in PAPER_CASES))
    base.update(kw)
    return FindingInputs(**base)


def _claim(key, verdict, **values):
    return ClaimResult(key, "", "", verdict, "", dict(values))


# ------------------------------------------------------------------ every rule
def test_compute_findings_gives_one_finding_per_rule_in_order():
    assert [f.key for f in compute_findings(inputs())] == list(FINDING_KEYS)


def test_every_finding_is_a_finding_with_text():
    assert all(isinstance(f, Finding) and f.text for f in compute_findings(inputs()))


def test_bad_inputs_are_an_error_naming_them():
    with pytest.raises(ValueError, match="inputs"):
        compute_findings({"summary": []})


# ------------------------------------------------------------------ 1 nominal
def test_nominal_equivalence_quotes_the_nominal_rms_dw():
    f = nominal_finding(inputs())
    assert "RMS_dw < 1e-10" in f.text and f.values["nominal.rms_dw"] == 5e-15


def test_nominal_equivalence_that_fails_says_so():
    rows = with_mean(summary(), "nominal", "indi", "rms_dw", 0.25)
    assert "do not command the same wrench" in nominal_finding(inputs(summary=rows)).text


def test_an_ablation_that_breaks_equivalence_is_named_with_its_rms_dw():
    variant = with_mean(summary(), "nominal", "indi", "rms_dw", 0.2365)
    f = nominal_finding(inputs(variants={"no_sync": variant, "noisy_feedback": summary()}))
    assert "break it: `no_sync` (RMS_dw 0.236)" in f.text
    assert "survives `noisy_feedback`" in f.text


def test_a_study_point_that_breaks_equivalence_is_named():
    st = StudyPoints(("base", "rotor_dynamics=on"), {"base": {}, "rotor_dynamics=on": {}},
                     {"base": {}, "rotor_dynamics=on": {("nominal", "indi", "rms_dw"): 0.01}})
    assert "rotor_dynamics=on (RMS_dw 0.01)" in nominal_finding(inputs(study=st)).text


def test_what_would_change_it_names_the_points_that_flip_the_claim():
    st = StudyPoints(("base", "synchronize=off"),
                     {"base": {"nominal_equivalence": HOLDS},
                      "synchronize=off": {"nominal_equivalence": FAILS}}, {})
    f = nominal_finding(inputs(study=st, claims=(_claim("nominal_equivalence", HOLDS),)))
    assert "changes at synchronize=off (does not hold)" in f.changes


# ------------------------------------------------------------------ 2 orientation
def test_linear_prediction_is_two_pi_f_c_over_lambda():
    s = DEFAULT_SETTINGS
    assert linear_orientation_ratio(s) == pytest.approx(
        2 * math.pi * s.filters.rotational_cutoff_hz / s.observer.torque_bandwidth,
        rel=1e-15)


def test_orientation_gap_is_the_geometric_mean_of_the_mismatch_cases():
    f = orientation_finding(inputs())
    expected = (0.036 / 0.006 * 0.037 / 0.006 * 0.073 / 0.0123) ** (1 / 3)
    assert f.values["default.ratio"] == pytest.approx(expected, rel=1e-12)


def test_orientation_gap_that_vanishes_reads_x1():
    rows = summary()
    for case in ("light_model", "heavy_model", "combined_stress"):
        rows = with_mean(rows, case, "ndi_ndo", "rms_R_ss", MEANS[case]["rms_R_ss"][0])
    f = orientation_finding(inputs(summary=rows))
    assert "is x1 INDI's" in f.text


def test_orientation_at_zero_r_cp_is_read_from_the_study_point():
    lab = "center_of_pressure=(0, 0, 0)"
    means = {(c, k, "rms_R_ss"): 2e-3 for c in ("light_model", "heavy_model",
                                                 "combined_stress") for k in ("indi", "ndi_ndo")}
    st = StudyPoints(("base", lab), {"base": {}, lab: {}}, {"base": {}, lab: means})
    f = orientation_finding(inputs(study=st))
    assert f.values["r_cp0.ratio"] == 1.0 and "at r_cp = 0" in f.text


def test_orientation_without_mismatch_cases_is_not_evaluated():
    rows = [r for r in summary() if r["case"] not in ("light_model", "heavy_model",
                                                      "combined_stress")]
    assert orientation_finding(inputs(summary=rows)).text.startswith("Not evaluated")


# ------------------------------------------------------------------ 3 mismatch
def test_mismatch_names_the_metric_that_moves():
    f = mismatch_finding(inputs())
    assert "E_w INDI x0.477" in f.text


def test_mismatch_leaves_out_a_metric_that_stays():
    assert "RMS_R_ss (within" in mismatch_finding(inputs()).text


def test_mismatch_with_a_diverged_case_has_no_ratio_for_it():
    rows = [dict(r) for r in summary()]
    for r in rows:
        if r["case"] == "heavy_model":
            r["n_diverged"] = r["n_reps"]
    f = mismatch_finding(inputs(summary=rows))
    assert math.isnan(f.values["indi.energy.light_over_heavy"])


def test_mismatch_quotes_the_map_when_it_ran():
    f = mismatch_finding(inputs(mismatch={"rms_p": (0.017, 121)}))
    assert "121 points" in f.text and "RMS_p 1.7 %" in f.text


def _mechanism(verdict: str, ndo: float, indi: float) -> ClaimResult:
    return ClaimResult(MECHANISM, "", "", verdict, "", {
        "light_model_over_heavy_model.ndi_ndo.rms_R": ndo,
        "light_model_over_heavy_model.indi.rms_R": indi})


def test_mismatch_reads_the_inertia_mechanism_with_the_gains_of_the_cases():
    f = mismatch_finding(inputs(claims=(_mechanism(FAILS, 0.995, 1.0),)))
    assert ("J_n / J x1.25 against x0.833 in heavy_model, which would amplify one torque error "
            "x1.5) does not hold: NDI+NDO's RMS_R light_model / heavy_model x0.995, INDI's x1."
            in f.text)


def test_mismatch_follows_the_mechanism_claim_when_it_holds():
    f = mismatch_finding(inputs(claims=(_mechanism(HOLDS, 1.4, 1.0),)))
    assert ") holds: NDI+NDO's RMS_R light_model / heavy_model x1.4" in f.text


def test_mismatch_without_the_mechanism_claim_says_nothing_of_it():
    assert "mechanism" not in mismatch_finding(inputs()).text


def test_mismatch_names_the_mechanism_claim_among_what_would_change_it():
    f = mismatch_finding(inputs(claims=(_mechanism(FAILS, 0.995, 1.0),)))
    assert f.changes.startswith(f"`{MECHANISM}`")


# ------------------------------------------------------------------ 4 law-independent
def test_closed_form_of_the_accelerometer_bias_error():
    s, case = DEFAULT_SETTINGS, CASES["bad_sensors"]
    expected = case.sensor.bias_acc * math.sqrt(sum(1 / k ** 2 for k in s.gains.position))
    assert accelerometer_bias_error(s, case) == pytest.approx(expected, rel=1e-14)


def test_bad_sensor_excess_is_over_nominal_in_quadrature():
    f = bad_sensor_finding(inputs(laws=LAWS))
    assert f.values["indi.bad_sensors.excess"] == pytest.approx(
        math.sqrt(0.0934 ** 2 - 0.0069 ** 2), rel=1e-12)


def test_law_that_does_not_read_the_accelerometer_is_named_so():
    f = bad_sensor_finding(inputs(summary=summary(eso_factor=1.0), laws=LAWS))
    assert "NDI+ESO, which does not read it" in f.text


def test_position_and_energy_do_not_depend_on_the_law():
    text = bad_sensor_finding(inputs()).text
    assert "for RMS_p (" in text and "E_w (" in text


def test_a_position_gap_that_grows_moves_rms_p_out():
    rows = with_mean(summary(), "extreme_wind", "ndi_ndo", "rms_p", 0.2)
    text = bad_sensor_finding(inputs(summary=rows)).text
    assert "not for RMS_p (up to x1.31, extreme_wind)" in text


def test_hover_share_of_the_energy_is_the_hover_thrust_squared_times_t():
    f = bad_sensor_finding(inputs())
    p = DEFAULT_SETTINGS.platform
    share = (p.mass * p.gravity) ** 2 * DEFAULT_SETTINGS.duration / 908.0
    assert f.values["hover_share.max"] == pytest.approx(share, rel=1e-12)


# ------------------------------------------------------------------ 5 feasibility
def _vehicle(verdicts):
    rows = [{"case": c, "controller": "indi", "verdict": v, "runs_beyond": 1 if v == "beyond"
             else 0, "runs_done": 1, "force_peak_ratio": 2.0, "torque_peak_ratio": 0.5}
            for c, v in verdicts.items()]
    return {"capability": {"thrust_to_weight": 2.5, "thrust_max": 22.9}, "rows": rows}


def test_no_case_flyable_says_so():
    f = feasibility_finding(inputs(vehicle=_vehicle({"nominal": "beyond", "light_model":
                                                     "beyond"})))
    assert f.text.startswith("No case could be flown") and "2 of 2 runs" in f.text


def test_a_flyable_case_is_named():
    f = feasibility_finding(inputs(vehicle=_vehicle({"nominal": "within", "light_model":
                                                     "beyond"})))
    assert "Within the rotor limits (thrust-to-weight 2.5): nominal;" in f.text


def test_realistic_divergences_are_counted():
    rows = [dict(r, n_diverged=r["n_reps"]) if r["case"] == "extreme_wind" else r
            for r in summary()]
    f = feasibility_finding(inputs(vehicle=_vehicle({"nominal": "beyond"}),
                                   variants={"realistic_vehicle": rows}))
    assert "40 of 202 runs diverged" in f.text


# ------------------------------------------------------------------ 6 laws
def test_winner_that_reads_true_velocity_is_named_as_such():
    f = laws_finding(inputs(summary=summary(eso_factor=0.5), laws=LAWS))
    assert "NDI+ESO in 6 of 6" in f.text and "read the true velocity and rate" in f.text


def test_winner_without_true_velocity_gets_no_such_remark():
    f = laws_finding(inputs(summary=summary(eso_factor=2.0), laws={
        k: v for k, v in LAWS.items() if k != "ndi_ndo"} | {"ndi_ndo": ("NDI+NDO", ())}))
    assert "true velocity" not in f.text


def test_fewer_than_two_laws_is_not_evaluated():
    assert laws_finding(inputs(laws={"indi": LAWS["indi"]})).text.startswith("Not evaluated")


# ------------------------------------------------------------------ helpers
def test_degrees_of_a_single_axis_error():
    assert degrees(math.sin(math.radians(2.0))) == pytest.approx(2.0, rel=1e-12)


def test_inputs_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        inputs().summary = []


def test_what_changes_the_best_law_is_read_from_the_tradeoff_rows():
    rows = [{"controller": "ndi_eso", "ratio_rms_R": r} for r in (0.03, 0.5, 2.5)]
    f = laws_finding(inputs(summary=summary(eso_factor=0.5), laws=LAWS, tradeoff=rows))
    assert "NDI+ESO x0.03 to x2.5, below INDI at 2 of 3" in f.changes


def test_without_the_tradeoff_study_nothing_says_what_changes_the_best_law():
    f = laws_finding(inputs(summary=summary(eso_factor=0.5), laws=LAWS))
    assert f.changes.startswith("No trade-off study ran")
