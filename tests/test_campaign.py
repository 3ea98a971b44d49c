"""Campaign: realisations, common random numbers, tables, CLI."""

import csv
import math
from dataclasses import replace

import pytest

from indindo.analysis.campaign import (METRIC_COLUMNS, CampaignCase, paper_cases, realisations,
                               run_campaign, summarise, write_tables)
from indindo.analysis.cli import main
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, Case

SHORT = replace(DEFAULT_SETTINGS, duration=0.03)


@pytest.fixture(scope="module")
def small_campaign():
    return run_campaign(paper_cases(["nominal", "bad_sensors"]), SHORT, reps=3, seed=0)


def test_deterministic_case_runs_once_whatever_reps_says():
    assert realisations(CASES["nominal"], 20) == 1


def test_stochastic_case_runs_reps_realisations():
    assert realisations(CASES["bad_sensors"], 5) == 5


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


def test_metrics_csv_has_the_s14_columns(small_campaign, tmp_path):
    metrics_path, _ = write_tables(small_campaign, tmp_path)
    with metrics_path.open() as fh:
        assert tuple(next(csv.reader(fh))) == METRIC_COLUMNS


def test_unknown_case_name_is_rejected():
    with pytest.raises(ValueError, match="windy"):
        paper_cases(["windy"])


def test_cli_writes_both_tables(tmp_path, capsys):
    code = main(["campaign", "--cases", "nominal", "--duration", "0.01", "--out", str(tmp_path)])
    written = all((tmp_path / name).is_file() for name in ("summary.csv", "metrics.csv"))
    assert code == 0 and written


def test_cli_reports_bad_input_without_traceback(tmp_path, capsys):
    code = main(["campaign", "--cases", "nominal", "--reps", "0", "--out", str(tmp_path)])
    assert code == 2 and "reps" in capsys.readouterr().err


def test_cli_runs_a_scenario_file(tmp_path):
    scenarios = tmp_path / "cases.toml"
    scenarios.write_text('[[case]]\nname = "gusty"\nwind = "strong_gusty"\n'
                         'sensor = "high_quality"\nreps = 2\n')
    code = main(["campaign", "--scenarios", str(scenarios), "--duration", "0.01",
                 "--out", str(tmp_path)])
    with (tmp_path / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert code == 0 and [(r["case"], r["rep"]) for r in rows] == [
        ("gusty", "0"), ("gusty", "0"), ("gusty", "1"), ("gusty", "1")]


def test_cli_names_the_bad_key_of_a_scenario_file(tmp_path, capsys):
    scenarios = tmp_path / "cases.toml"
    scenarios.write_text('[[case]]\nname = "x"\ntfinal = 3\n')
    code = main(["campaign", "--scenarios", str(scenarios), "--out", str(tmp_path)])
    assert code == 2 and "'tfinal'" in capsys.readouterr().err
