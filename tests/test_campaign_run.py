"""The campaign: realisations, common random numbers, every set of controllers, tables, manifest."""

import csv
import json
import math
import os
from dataclasses import replace

import numpy as np
import pytest

from indindo.analysis import outputs
from indindo.analysis.campaign.cases import CampaignCase, paper_cases
from indindo.analysis.campaign.run import (METRIC_COLUMNS, SUMMARY_COLUMNS, campaign_manifest,
                                           metric_columns, run_campaign, summarise, summary_columns,
                                           write_tables)
from indindo.analysis.outputs import csv_text
from indindo.blocks.dryden import DrydenTurbulence
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES, Case, WindModel
from indindo.diagrams.fast import simulate_fast
from indindo.diagrams.metrics import APPLIED_WRENCH_METRICS, VEHICLE_METRICS


SHORT = replace(DEFAULT_SETTINGS, duration=0.03)


@pytest.fixture(scope="module")
def small_campaign():
    return run_campaign(paper_cases(["nominal", "bad_sensors"]), SHORT, reps=3, seed=0)


def test_rows_per_case_controller_and_rep(small_campaign):
    assert len(small_campaign.rows) == 2 * (1 + 3)


def test_rms_dw_is_the_same_on_both_rows_of_a_pair(small_campaign):
    rows = [r for r in small_campaign.rows if r["case"] == "bad_sensors" and r["rep"] == 1]
    assert rows[0]["rms_dw"] == rows[1]["rms_dw"]


def test_summary_is_the_mean_over_reps(small_campaign):
    vals = [r["rms_R"] for r in small_campaign.rows
            if r["case"] == "bad_sensors" and r["controller"] == "indi"]
    mean = small_campaign.summary_for("bad_sensors", "indi")["rms_R"]
    assert mean == pytest.approx(sum(vals) / 3, rel=1e-12)


def test_case_index_follows_table_iv_when_running_a_subset():
    alone = run_campaign(paper_cases(["bad_sensors"]), SHORT, reps=1, seed=0)
    full = run_campaign(paper_cases(["nominal", "light_model", "bad_sensors"]), SHORT, reps=1)
    assert alone.summary_for("bad_sensors", "ndi_ndo") == full.summary_for("bad_sensors",
                                                                            "ndi_ndo")


def test_case_seed_overrides_campaign_seed():
    own = Case("own", sensor=CASES["bad_sensors"].sensor, seed=9)
    a = run_campaign([CampaignCase(own, 0)], SHORT, reps=1, seed=0)
    b = run_campaign([CampaignCase(replace(own, seed=None), 0)], SHORT, reps=1, seed=9)
    assert a.rows == b.rows


def test_control_engine_gives_the_same_metrics(small_campaign):
    ctrl = run_campaign(paper_cases(["nominal", "bad_sensors"]), replace(SHORT, duration=0.01),
                        reps=1, engine="control")
    fast = run_campaign(paper_cases(["nominal", "bad_sensors"]), replace(SHORT, duration=0.01),
                        reps=1, engine="fast")
    for a, b in zip(ctrl.rows, fast.rows):
        assert a["energy"] == pytest.approx(b["energy"], rel=1e-9)


def test_summary_counts_diverged_runs():
    rows = [dict(case="c", controller="indi", rep=r, rms_p=v, rms_R=v, rms_p_ss=v, rms_R_ss=v,
                 energy=v, rms_dw=v, diverged=d)
            for r, (v, d) in enumerate([(1.0, ""), (math.nan, "0.2"), (3.0, "")])]
    s = summarise(rows)[0]
    assert (s["n_diverged"], s["rms_p"]) == (1, 2.0)


S14_VALUES = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", "rms_dw")


def test_metrics_csv_has_the_s14_reference_rotor_loss_and_divergence_columns(small_campaign,
                                                                              tmp_path):
    metrics_path, _ = write_tables(small_campaign, tmp_path)
    with metrics_path.open() as fh:
        assert tuple(next(csv.reader(fh))) == (
            ("case", "controller", "rep") + S14_VALUES + ("rms_dw_vs_indi",)
            + VEHICLE_METRICS + APPLIED_WRENCH_METRICS
            + ("off_track_time", "diverged", "diverged_at", "lost")
        ) == METRIC_COLUMNS


def test_energy_is_written_as_a_plain_number_at_full_precision(small_campaign, tmp_path):
    metrics_path, _ = write_tables(small_campaign, tmp_path)
    with metrics_path.open() as fh:
        cells = [float(r["energy"]) for r in csv.DictReader(fh)]
    assert cells == [r["energy"] for r in small_campaign.rows]  # exact round trip


def test_case_seeds_are_the_seeds_actually_used():
    own = Case("own", sensor=CASES["bad_sensors"].sensor, seed=9)
    res = run_campaign([CampaignCase(own, 0), CampaignCase(CASES["nominal"], 1)], SHORT,
                       reps=1, seed=4)
    assert res.case_seeds == {"own": 9, "nominal": 4}


def test_case_reps_are_the_realisations_run(small_campaign):
    assert small_campaign.case_reps == {"nominal": 1, "bad_sensors": 3}


# ---------------------------------------------------------------- manifest, interruption
def test_manifest_is_written_last_and_complete(small_campaign, tmp_path):
    write_tables(small_campaign, tmp_path, manifest=campaign_manifest(small_campaign))
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert (manifest["complete"], manifest["n_steps"], manifest["case_seeds"],
            manifest["reps_per_case"]) == (True, 300, {"nominal": 0, "bad_sensors": 0},
                                           {"nominal": 1, "bad_sensors": 3})


def test_manifest_records_the_cpu_kind_and_the_blas(small_campaign):
    from indindo.analysis.outputs import machine_kind

    assert campaign_manifest(small_campaign)["machine"] == machine_kind()


def test_manifest_holds_the_settings_in_force(small_campaign):
    manifest = campaign_manifest(small_campaign)
    assert (manifest["settings"]["duration"], manifest["settings"]["sample_time"]) == (0.03, 1e-4)


def test_manifest_names_the_versions_it_ran_with(small_campaign):
    versions = campaign_manifest(small_campaign)["versions"]
    assert sorted(versions) == ["control", "indindo", "numba", "numpy", "python", "scipy"]


def test_manifest_is_strict_json(small_campaign):
    # NaN is not JSON: a missing number is null
    text = json.dumps(campaign_manifest(small_campaign), allow_nan=False)
    assert json.loads(text)["engine"] == "fast"


def test_tables_without_a_manifest_remove_a_stale_one(small_campaign, tmp_path):
    (tmp_path / "manifest.json").write_text('{"complete": true}')
    write_tables(small_campaign, tmp_path)
    assert not (tmp_path / "manifest.json").exists()


@pytest.fixture
def finished_run(small_campaign, tmp_path):
    """A folder holding a complete earlier run."""
    write_tables(small_campaign, tmp_path, manifest=campaign_manifest(small_campaign))
    return tmp_path


def _interrupt_while_writing_the_summary(monkeypatch):
    render = outputs.csv_text

    def interrupted(rows, columns):
        if columns == SUMMARY_COLUMNS:  # metrics.csv has been produced
            raise KeyboardInterrupt
        return render(rows, columns)

    monkeypatch.setattr(outputs, "csv_text", interrupted)


def _interrupt_between_the_renames(monkeypatch):
    calls = []

    def replace_once(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise KeyboardInterrupt
        os.rename(src, dst)

    monkeypatch.setattr(outputs.os, "replace", replace_once)


@pytest.mark.parametrize("interrupt", [_interrupt_while_writing_the_summary,
                                       _interrupt_between_the_renames])
def test_an_interrupted_write_leaves_no_complete_manifest(interrupt, finished_run,
                                                          small_campaign, monkeypatch):
    interrupt(monkeypatch)
    with pytest.raises(KeyboardInterrupt):
        write_tables(small_campaign, finished_run, manifest=campaign_manifest(small_campaign))
    assert not (finished_run / "manifest.json").exists()


@pytest.mark.parametrize("interrupt", [_interrupt_while_writing_the_summary,
                                       _interrupt_between_the_renames])
def test_an_interrupted_write_leaves_no_temporary_file(interrupt, finished_run,
                                                       small_campaign, monkeypatch):
    interrupt(monkeypatch)
    with pytest.raises(KeyboardInterrupt):
        write_tables(small_campaign, finished_run, manifest=campaign_manifest(small_campaign))
    assert sorted(p.name for p in finished_run.iterdir()) == ["metrics.csv", "summary.csv"]


def test_an_interrupted_write_never_shortens_a_table(finished_run, small_campaign, monkeypatch):
    before = (finished_run / "metrics.csv").read_text()
    _interrupt_while_writing_the_summary(monkeypatch)
    with pytest.raises(KeyboardInterrupt):
        write_tables(small_campaign, finished_run)
    assert (finished_run / "metrics.csv").read_text() == before


# ---------------------------------------------------------------- steady state, limits
def test_a_horizon_before_t_ss_is_noted(small_campaign):
    assert len(small_campaign.notes) == 1 and "t_ss = 2.5 s" in small_campaign.notes[0]


# ---------------------------------------------------------------- any set of controllers
FIVE = ("indi", "ndi_ndo", "ndi", "ndi_mbo", "ndi_eso")


TINY = replace(DEFAULT_SETTINGS, duration=0.05)


TINY_CASES = ("nominal", "bad_sensors")


@pytest.fixture(scope="module")
def five_laws():
    return run_campaign(paper_cases(list(TINY_CASES)), TINY, controllers=FIVE, reps=2, seed=0)


@pytest.fixture(scope="module")
def paper_pair():
    return run_campaign(paper_cases(list(TINY_CASES)), TINY, reps=2, seed=0)


def test_one_row_per_case_controller_and_rep_in_run_order(five_laws):
    expected = [(case, ctrl, r) for case, n in (("nominal", 1), ("bad_sensors", 2))
                for r in range(n) for ctrl in FIVE]
    assert [(r["case"], r["controller"], r["rep"]) for r in five_laws.rows] == expected


def test_summary_rows_are_cases_in_run_order_then_controllers_in_given_order(five_laws):
    assert [(s["case"], s["controller"]) for s in five_laws.summary] == [
        (case, ctrl) for case in TINY_CASES for ctrl in FIVE]


def test_the_result_names_its_controllers_and_reference(five_laws):
    assert (five_laws.controllers, five_laws.reference) == (FIVE, "indi")


def test_rms_dw_is_the_paper_pairs_on_both_of_its_rows(five_laws):
    rows = [r for r in five_laws.rows if r["case"] == "bad_sensors" and r["rep"] == 1
            and r["controller"] in ("indi", "ndi_ndo")]
    assert rows[0]["rms_dw"] == rows[1]["rms_dw"] and math.isfinite(rows[0]["rms_dw"])


def test_rms_dw_is_nan_on_the_other_controllers_rows(five_laws):
    others = [r["rms_dw"] for r in five_laws.rows if r["controller"] not in ("indi", "ndi_ndo")]
    assert len(others) == 9 and all(math.isnan(v) for v in others)


def test_rms_dw_is_nan_when_the_paper_pair_is_not_both_in_the_run():
    res = run_campaign(paper_cases(["bad_sensors"]), TINY, controllers=("indi", "ndi"), reps=1)
    assert all(math.isnan(r["rms_dw"]) for r in res.rows)


def test_the_reference_against_itself_is_zero(five_laws):
    assert [r["rms_dw_vs_indi"] for r in five_laws.rows if r["controller"] == "indi"] == [
        0.0, 0.0, 0.0]


@pytest.mark.parametrize("controller", FIVE[1:])
def test_rms_dw_vs_indi_is_the_rms_of_the_recorded_wrench_difference(five_laws, controller):
    # independent: two recorded runs of the same realisation, numpy's RMS of w_X - w_indi
    index = [c.name for c in PAPER_CASES].index("bad_sensors")
    w = {c: simulate_fast(c, CASES["bad_sensors"], TINY, seed=0, case_index=index, rep=1)["w"]
         for c in ("indi", controller)}
    expected = np.sqrt(np.mean(np.sum((w[controller] - w["indi"]) ** 2, axis=1)))
    row = next(r for r in five_laws.rows if (r["case"], r["rep"], r["controller"])
               == ("bad_sensors", 1, controller))
    assert row["rms_dw_vs_indi"] == pytest.approx(expected, rel=1e-12, abs=0)


def test_the_paper_pairs_rows_are_the_same_in_a_five_law_run(five_laws, paper_pair):
    # common random numbers: the other lanes change nothing, to the last bit
    pair = [r for r in five_laws.rows if r["controller"] in ("indi", "ndi_ndo")]
    assert csv_text(pair, METRIC_COLUMNS) == csv_text(paper_pair.rows, METRIC_COLUMNS)


def test_the_paper_pairs_summary_is_the_same_in_a_five_law_run(five_laws, paper_pair):
    pair = [s for s in five_laws.summary if s["controller"] in ("indi", "ndi_ndo")]
    assert csv_text(pair, summary_columns()) == csv_text(paper_pair.summary, summary_columns())


def test_another_reference_names_its_column_and_keeps_the_paper_rms_dw(five_laws):
    res = run_campaign(paper_cases(list(TINY_CASES)), TINY, controllers=FIVE,
                       reference="ndi", reps=2, seed=0)
    assert ([r["rms_dw"] for r in res.rows if r["controller"] == "ndi_ndo"]
            == [r["rms_dw"] for r in five_laws.rows if r["controller"] == "ndi_ndo"])


def test_another_reference_is_zero_on_its_own_rows():
    res = run_campaign(paper_cases(["bad_sensors"]), TINY, controllers=("indi", "ndi"),
                       reference="ndi", reps=2)
    assert [r["rms_dw_vs_ndi"] for r in res.rows if r["controller"] == "ndi"] == [0.0, 0.0]


def test_the_difference_is_symmetric_between_reference_and_other(five_laws):
    # |w_a - w_b|^2 is exactly |w_b - w_a|^2: ndi_eso vs ndi equals ndi vs ndi_eso, bitwise
    a = run_campaign(paper_cases(["bad_sensors"]), TINY, controllers=("ndi", "ndi_eso"),
                     reference="ndi", reps=2)
    b = run_campaign(paper_cases(["bad_sensors"]), TINY, controllers=("ndi", "ndi_eso"),
                     reference="ndi_eso", reps=2)
    assert ([r["rms_dw_vs_ndi"] for r in a.rows if r["controller"] == "ndi_eso"]
            == [r["rms_dw_vs_ndi_eso"] for r in b.rows if r["controller"] == "ndi"])


def test_tables_carry_the_reference_column(tmp_path):
    res = run_campaign(paper_cases(["nominal"]), SHORT, controllers=("ndi", "indi"),
                       reference="ndi")
    metrics_path, summary_path = write_tables(res, tmp_path)
    with metrics_path.open() as fh, summary_path.open() as gh:
        heads = (tuple(next(csv.reader(fh))), tuple(next(csv.reader(gh))))
    assert heads == (metric_columns("ndi"), summary_columns("ndi"))


def test_summary_has_the_mean_and_std_of_the_reference_column(five_laws):
    vals = [r["rms_dw_vs_indi"] for r in five_laws.rows
            if r["case"] == "bad_sensors" and r["controller"] == "ndi_mbo"]
    s = five_laws.summary_for("bad_sensors", "ndi_mbo")
    assert (s["rms_dw_vs_indi"], s["rms_dw_vs_indi_std"]) == pytest.approx(
        (np.mean(vals), np.std(vals, ddof=1)), rel=1e-12)


def test_the_manifest_records_controllers_and_reference(five_laws):
    manifest = campaign_manifest(five_laws)
    assert (manifest["controllers"], manifest["reference"]) == (list(FIVE), "indi")


def test_the_control_engine_gives_the_same_differences_for_every_law():
    settings = replace(DEFAULT_SETTINGS, duration=0.01)
    args = (paper_cases(["bad_sensors"]), settings)
    ctrl = run_campaign(*args, controllers=FIVE, reps=1, engine="control")
    fast = run_campaign(*args, controllers=FIVE, reps=1, engine="fast")
    cols = ("rms_dw", "rms_dw_vs_indi")
    assert np.allclose([[r[c] for c in cols] for r in ctrl.rows],
                       [[r[c] for c in cols] for r in fast.rows], rtol=1e-9, atol=0,
                       equal_nan=True)


# ---------------------------------------------------------------- the rotor-input columns
REALISTIC_SHORT = replace(SHORT, duration=0.01, steady_state_start=0.005).with_vehicle(
    "realistic")


@pytest.fixture(scope="module")
def realistic_pair():
    """The realistic vehicle, both engines, 0.01 s: (control, fast) campaign results."""
    cases = paper_cases(["nominal", "extreme_wind"])
    return tuple(run_campaign(cases, REALISTIC_SHORT, reps=1, engine=e)
                 for e in ("control", "fast"))


def test_control_engine_gives_the_same_rotor_input_columns(realistic_pair):
    ctrl, fast = realistic_pair
    a = np.array([[row[k] for k in VEHICLE_METRICS] for row in ctrl.rows])
    b = np.array([[row[k] for k in VEHICLE_METRICS] for row in fast.rows])
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=0.0)


def test_the_rotor_input_columns_have_a_mean_in_the_summary(realistic_pair):
    _, fast = realistic_pair
    s = fast.summary_for("nominal", "indi")
    row = next(r for r in fast.rows if r["case"] == "nominal" and r["controller"] == "indi")
    # one realisation: the mean is the row's value
    assert [s[k] for k in VEHICLE_METRICS] == [row[k] for k in VEHICLE_METRICS]


def test_the_summary_has_the_standard_deviation_of_the_rotor_input_columns(small_campaign):
    values = [r["force_peak"] for r in small_campaign.rows
              if r["case"] == "bad_sensors" and r["controller"] == "indi"]
    s = small_campaign.summary_for("bad_sensors", "indi")
    assert s["force_peak_std"] == pytest.approx(np.std(values, ddof=1), rel=1e-12)


def test_without_limits_no_input_is_at_a_limit(small_campaign):
    assert all(math.isnan(r["frac_at_limit"]) for r in small_campaign.rows)


def test_manifest_holds_the_vehicle_options(realistic_pair):
    vehicle = campaign_manifest(realistic_pair[1])["settings"]["vehicle"]
    assert (vehicle["rotor_limits"]["thrust_to_weight"], vehicle["rotor_dynamics"]["feedback"],
            vehicle["specific_force"], vehicle["latency"]) == (
        2.5, "measured", True,
        {"imu_samples": 1, "command_samples": 1, "wrench_feedback": "matched"})


def test_manifest_holds_the_paper_model_as_options_off(small_campaign):
    vehicle = campaign_manifest(small_campaign)["settings"]["vehicle"]
    assert (vehicle["rotor_limits"], vehicle["rotor_dynamics"]) == (None, None)


def test_manifest_holds_a_dryden_turbulence_as_strict_json():
    wind = WindModel("gusty", drag=0.2, process="dryden",
                     turbulence=DrydenTurbulence(intensity="moderate"))
    result = run_campaign([CampaignCase(Case("dryden", wind=wind, reps=1), 0)],
                          replace(SHORT, duration=0.002), reps=1)
    manifest = json.loads(json.dumps(campaign_manifest(result), allow_nan=False))
    assert manifest["cases"][0]["wind"]["turbulence"] == {
        "altitude": DrydenTurbulence().altitude, "intensity": "moderate",
        "wind_speed_20ft": None, "airspeed": None, "airspeed_floor": 1.0,
        "direction_deg": 0.0, "add_mean_wind": True}


def test_summary_of_rows_without_rotor_input_columns_keeps_the_s14_ones():
    rows = [dict(case="c", controller="indi", rep=0, rms_p=1.0, rms_R=1.0, rms_p_ss=1.0,
                 rms_R_ss=1.0, energy=1.0, rms_dw=1.0, rms_dw_vs_indi=0.0, diverged=False)]
    assert "force_peak" not in summarise(rows)[0]


def test_a_run_off_the_track_for_the_stated_time_is_lost():
    from indindo.analysis.campaign.run import is_lost

    assert is_lost({"off_track_time": 1.0, "diverged": False}, lost_after=1.0)


def test_a_diverged_run_is_not_counted_as_lost():
    from indindo.analysis.campaign.run import is_lost

    assert not is_lost({"off_track_time": 5.0, "diverged": True}, lost_after=1.0)


def test_lost_reads_the_flag_of_a_table_read_back():
    from indindo.analysis.campaign.run import is_lost

    assert is_lost({"off_track_time": "2.0", "diverged": "False"}, lost_after=1.0)


def test_a_bad_lost_after_is_refused_before_any_work():
    from indindo.analysis.campaign.cases import paper_cases
    from indindo.analysis.campaign.run import run_campaign

    with pytest.raises(ValueError, match=r"lost_after must be .* got -1"):
        run_campaign(paper_cases(["nominal"]), lost_after=-1)
