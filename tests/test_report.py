"""``indindo report`` (analysis.report): a quick run writes every file and a verdict per claim."""

import argparse
import csv
import math
import os
import re
import subprocess
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
import pytest

from indindo.analysis import report
from indindo.analysis.campaign.cases import paper_cases
from indindo.analysis.campaign.run import TEXT_COLUMNS as CAMPAIGN_TEXT_COLUMNS
from indindo.analysis.campaign.run import run_campaign
from indindo.analysis.studies.designs import preset
from indindo.analysis.claims import (CLAIM_KEYS, HOLDS, NEGLIGIBLE, NOT_EVALUATED, REVERSED,
                                     VERDICTS, ClaimResult, evaluate_claims)
from indindo.analysis.cli import main
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS

matplotlib.use("Agg")
FIGURES = ("fig1_block_diagrams", "fig2_wind", "fig3_trajectories", "fig4_rms_full",
           "fig5_rms_steady", "fig6_wrench_difference", "fig7_energy",
           "history_extreme_wind_errors", "history_extreme_wind_wrench",
           "history_extreme_wind_disturbance", "laws_rms", "laws_wrench_difference",
           "laws_energy", "vehicle_demand")
#: the figures of the three studies (quick preset: the trade-off in combined_stress only)
STUDY_FIGURES = ("study_tradeoff_combined_stress", "study_tradeoff_front", "study_verdicts",
                 "study_mismatch")
#: the studies' sections: writer key, heading
STUDY_SECTIONS = (("study_tradeoff", "## Robustness-bandwidth trade-off"),
                  ("study_verdicts", "## What decides each verdict"),
                  ("study_mismatch", "## Mass x inertia mismatch map"))


QUICK_ARGS = ["report", "--quick", "--no-sections", "--case", "extreme_wind"]
#: columns of the report's tables that hold text; every other column holds numbers
TEXT_COLUMNS = set(CAMPAIGN_TEXT_COLUMNS) | {"variant", "key", "verdict", "statement",
                                             "source", "evidence", "metric", "reading",
                                             "claim", "label"}
#: the tables of the three studies
STUDY_TABLES = ["data/study_tradeoff.csv", "data/study_tradeoff_front.csv",
                "data/study_verdicts.csv", "data/study_mismatch.csv"]
#: every table a report with ablations writes
TABLES = ["data/metrics.csv", "data/summary.csv", "data/claims.csv", "data/ablations.csv"] + [
    f"data/ablation_{v.key}/{name}.csv" for v in report.VARIANTS
    for name in ("metrics", "summary")] + STUDY_TABLES


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> Path:
    """One quick report through the CLI (ablations on, other analyses off)."""
    out = tmp_path_factory.mktemp("report")
    code = main(QUICK_ARGS + ["--out", str(out)])
    assert code == 0
    return out


def _csv(path: Path) -> list[dict]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("name", FIGURES + STUDY_FIGURES)
def test_every_figure_is_written_as_png(quick, name):
    assert (quick / "figures" / f"{name}.png").stat().st_size > 0


def test_every_link_of_report_md_resolves(quick):
    md = (quick / "report.md").read_text()
    targets = [t for t in re.findall(r"\]\(([^)#\s]+)\)", md) if "://" not in t]
    missing = [t for t in targets if not (quick / t).exists()]
    assert targets and missing == []


def test_report_embeds_every_figure(quick):
    md = (quick / "report.md").read_text()
    assert all(f"figures/{name}.png" in md for name in FIGURES + STUDY_FIGURES)


def test_claims_csv_has_a_verdict_per_claim(quick):
    base = [r for r in _csv(quick / "data" / "claims.csv") if r["variant"] == "base"]
    assert [r["key"] for r in base] == list(CLAIM_KEYS) and \
        all(r["verdict"] in VERDICTS for r in base)


def test_claims_table_in_report_has_a_verdict_per_claim(quick):
    md = (quick / "report.md").read_text()
    section = md.split("## Claims", 1)[1].split("## Ablations", 1)[0]
    rows = [line for line in section.splitlines() if re.match(r"\| \d+ \|", line)]
    assert len(rows) == len(CLAIM_KEYS) and \
        all(sum(f"| **{v}** |" in r for v in VERDICTS) + (f"| {NOT_EVALUATED} |" in r) == 1
            for r in rows)


def test_ablations_cover_each_variant_and_claim(quick):
    rows = _csv(quick / "data" / "claims.csv")
    variants = {v.key for v in report.VARIANTS}
    assert {r["variant"] for r in rows} == variants | {"base"} and \
        len(rows) == len(CLAIM_KEYS) * (len(variants) + 1)


def test_summary_reports_the_number_of_realisations(quick):
    reps = {r["case"]: int(r["n_reps"]) for r in _csv(quick / "data" / "summary.csv")}
    assert reps["nominal"] == 1 and reps["combined_stress"] == report.QUICK_REPS


def test_quick_horizon_is_marked_as_an_override(quick):
    md = (quick / "report.md").read_text()
    assert re.search(r"\| `duration` \| `0\.5` \| `10\.0` \| \*\*override\*\* \|", md)


def test_connection_tables_of_both_loops_are_written(quick):
    names = sorted(p.name for p in (quick / "diagrams").iterdir())
    assert names == ["connection_table_indi.txt", "connection_table_ndi_ndo.txt",
                     "connections_indi.md", "connections_ndi_ndo.md"]


def test_quick_report_is_under_the_size_budget(quick):
    size = sum(p.stat().st_size for p in quick.rglob("*") if p.is_file())
    assert size < 5e6


# ------------------------------------------------------------ reproducible bytes
def _files(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_rerun_in_another_process_gives_the_same_bytes(quick, tmp_path):
    # another interpreter with another string-hash seed: no set / dict order, timestamp,
    # random id or path may reach a file; only run_info.md may differ
    env = dict(os.environ, PYTHONHASHSEED="1" if os.environ.get("PYTHONHASHSEED") != "1"
               else "2", MPLBACKEND="Agg")
    out = tmp_path / "again"
    subprocess.run([sys.executable, "-m", "indindo.analysis.cli", *QUICK_ARGS, "--out", str(out)],
                   check=True, env=env, capture_output=True, timeout=600)
    first, second = _files(quick), _files(out)
    differ = sorted(k for k in first.keys() | second.keys() if first.get(k) != second.get(k))
    assert differ == [report.RUN_INFO]


def test_output_folder_appears_only_in_run_info(quick):
    holders = [k for k, data in _files(quick).items() if str(quick).encode() in data]
    assert holders == [report.RUN_INFO]


def test_wall_times_are_only_in_run_info(quick):
    # a table row giving a wall time in seconds, e.g. "| wall time: figures | 14.5 s |"
    timed = re.compile(rb"wall time[^|\n]*\| *[0-9.]+ s *\|")
    holders = [k for k, data in _files(quick).items() if timed.search(data)]
    assert holders == [report.RUN_INFO]


def test_report_links_the_run_information(quick):
    assert f"]({report.RUN_INFO})" in (quick / "report.md").read_text()


# ------------------------------------------------------------ plain-number tables
def test_the_checked_tables_are_all_the_report_writes(quick):
    assert sorted(p.relative_to(quick).as_posix() for p in quick.rglob("*.csv")) == \
        sorted(TABLES)


@pytest.mark.parametrize("table", TABLES)
def test_every_value_cell_parses_as_a_float(quick, table):
    with (quick / table).open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    bad = []
    for row in rows:
        for column, cell in row.items():
            if column in TEXT_COLUMNS:
                continue
            try:
                float(cell)
            except ValueError:
                bad.append((column, cell))
    assert rows and bad == []


@pytest.mark.parametrize("table", TABLES)
def test_value_columns_load_with_numeric_dtypes_in_pandas(quick, table):
    df = pd.read_csv(quick / table)
    values = [c for c in df.columns if c not in TEXT_COLUMNS]
    assert [c for c in values if not pd.api.types.is_numeric_dtype(df[c])] == []


def test_ablation_table_has_value_columns(quick):
    # the numeric checks above must see numbers in the report's own table
    assert {"base", "value", "ratio"} <= set(pd.read_csv(quick / "data/ablations.csv").columns)


# ------------------------------------------------------------ text computed by the run
def test_connection_table_warning_is_quoted_from_python_control(quick):
    warning = (quick / "diagrams/connection_table_indi.txt").read_text().splitlines()[0]
    assert warning.split(":", 1)[1].strip() in (quick / "report.md").read_text()


def test_report_names_no_spec_file(quick):
    md = (quick / "report.md").read_text()
    assert re.search(r"SPEC|\.\./shared|issue", md) is None


def test_settings_table_names_the_model_defaults(quick):
    md = (quick / "report.md").read_text()
    assert "| setting | in force | model default | status |" in md


def test_nominal_wrench_difference_is_placed_against_the_threshold():
    text = report._nominal_dw_sentence(2e-10, 1)
    assert "above the threshold 1e-10" in text


def test_claim_numbers_in_the_text_follow_the_claims_table(quick):
    md = (quick / "report.md").read_text()
    n = CLAIM_KEYS.index("orientation_ndo_lower_without_mismatch") + 1
    assert f"Claim {n} reads the paper" in md


# ------------------------------------------------------------ the seeds actually used
def test_run_table_gives_the_seed_when_every_case_used_it(quick):
    assert "| seed | 0 |" in (quick / "report.md").read_text()


def test_seed_rows_give_the_campaign_seed_and_a_cases_own():
    rows = report.seed_rows(3, {"nominal": 3, "extreme_wind": 7})
    assert rows == [("campaign seed (`--seed`)", 3),
                    ("seed of case `extreme_wind` (the case's own)", 7)]


def test_seed_rows_give_one_row_when_no_case_has_its_own():
    assert report.seed_rows(3, {"nominal": 3, "extreme_wind": 3}) == [("seed", 3)]


def test_command_line_leaves_out_the_output_folder():
    args = argparse.Namespace(command="report", cases=None, seed=0, quick=True,
                              out=Path("/abs/where"), _module="x")
    assert report.command_line(args) == "indindo report --seed 0 --quick"


def test_command_line_shows_no_absolute_path():
    args = argparse.Namespace(scenarios=Path("/elsewhere/cases.toml"))
    assert report.command_line(args) == "indindo report --scenarios cases.toml"


def _folder_with_an_old_file(tmp_path) -> float:
    """A figure of an earlier run (mtime 1e9 s) and one of this run (2e9 s); the run start."""
    (tmp_path / "figures").mkdir()
    for name, data, mtime in (("fig9_energy.png", b"x", 1e9),
                              ("fig7_energy.png", b"y" * 2048, 2e9)):
        (tmp_path / "figures" / name).write_bytes(data)
        os.utime(tmp_path / "figures" / name, (mtime, mtime))
    return 1.5e9


def test_file_list_leaves_out_an_earlier_runs_file(tmp_path):
    since = _folder_with_an_old_file(tmp_path)
    assert [line for line in report.files_markdown(tmp_path, since) if "fig" in line] == \
        ["- [figures/fig7_energy.png](figures/fig7_energy.png) (2 kB)"]


def test_file_list_counts_an_earlier_runs_file(tmp_path):
    since = _folder_with_an_old_file(tmp_path)
    assert report.files_markdown(tmp_path, since)[-1].startswith("\n1 other file(s)")


def test_unknown_history_case_is_an_error(tmp_path, capsys):
    code = main(["report", "--quick", "--case", "no_such_case", "--out", str(tmp_path)])
    assert code == 2 and "no_such_case" in capsys.readouterr().err


# ------------------------------------------------------------ other analyses
@pytest.fixture
def fake_modules(tmp_path, monkeypatch):
    pkg = tmp_path / "fake_sections"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "good.py").write_text(textwrap.dedent("""
        from pathlib import Path
        def write_section(out_dir, settings=None):
            out_dir = Path(out_dir); out_dir.mkdir(parents=True, exist_ok=True)
            (out_dir / "good.md").write_text("## Good\\n![plot](good.png) [web](https://x.org)\\n")
            return out_dir / "good.md"
    """))
    (pkg / "broken.py").write_text("def write_section(out_dir):\n    raise RuntimeError('boom')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    yield
    for name in [m for m in sys.modules if m.startswith("fake_sections")]:
        del sys.modules[name]


def _sections(tmp_path):
    return {s["module"]: s for s in report.write_sections(tmp_path, DEFAULT_SETTINGS, (
        ("fake_sections.good", "Good", "good.md"),
        ("fake_sections.broken", "Broken", "broken.md"),
        ("fake_sections.absent", "Absent", "absent.md")))}


def test_missing_analysis_module_is_reported_not_raised(tmp_path, fake_modules):
    assert _sections(tmp_path)["fake_sections.absent"]["status"] == "missing"


def test_failing_analysis_module_is_reported_with_its_error(tmp_path, fake_modules):
    s = _sections(tmp_path)["fake_sections.broken"]
    assert s["status"] == "failed" and "RuntimeError: boom" in s["detail"]


def test_included_section_has_relative_links_rebased(tmp_path, fake_modules):
    text = _sections(tmp_path)["fake_sections.good"]["text"]
    assert "![plot](analyses/good.png)" in text and "(https://x.org)" in text


def test_included_section_headings_are_demoted(tmp_path, fake_modules):
    assert _sections(tmp_path)["fake_sections.good"]["text"].startswith("### Good")


def test_quick_settings_keep_a_steady_state_window():
    s = report.quick_settings(DEFAULT_SETTINGS)
    assert s.duration == report.QUICK_DURATION and 0 < s.steady_state_start < s.duration


def test_settings_rows_mark_only_changed_values_as_overrides():
    rows = report.settings_rows(replace(DEFAULT_SETTINGS, sample_time=2e-4))
    assert [r[0] for r in rows if r[3] != "default"] == ["sample_time"]


# ------------------------------------------------------------ every law compared
def _laws_section(md: str) -> str:
    return md.split("## Every registered law on the cases", 1)[1].split("\n## ", 1)[0]


def _law_rows(md: str) -> list[list[str]]:
    """Cells of the metrics table of the comparison (case, law, reps, diverged, values)."""
    table = _laws_section(md).split("### Metrics per case and law", 1)[1].split("###", 1)[0]
    rows = [line.strip("|").split("|") for line in table.splitlines()
            if line.startswith("| ") and not line.startswith("| case")]
    return [[c.strip() for c in row] for row in rows]


def test_quick_report_compares_every_registered_law(quick):
    laws = {row[1] for row in _law_rows((quick / "report.md").read_text())}
    assert laws == {e.label for e in registry.entries()}


def test_laws_section_states_what_each_law_reads(quick):
    section = _laws_section((quick / "report.md").read_text())
    missing = [e.key for e in registry.entries()
               if f"| {e.label} | `{e.key}` | {', '.join(e.reads)} |" not in section]
    assert missing == []


def test_laws_table_means_are_those_of_summary_csv(quick):
    by_key = {e.label: e.key for e in registry.entries()}
    summary = {(r["case"], r["controller"]): r for r in _csv(quick / "data" / "summary.csv")}
    columns = report.LAW_METRICS + ("rms_dw_vs_indi",)
    wrong = []
    for row in _law_rows((quick / "report.md").read_text()):
        s = summary[(row[0], by_key[row[1]])]
        shown = [cell.split(" ± ")[0] for cell in row[4:]]
        if shown != [report._fmt(float(s[c])) for c in columns]:
            wrong.append((row[0], row[1]))
    assert wrong == []


def test_claims_of_the_five_law_report_are_those_of_a_two_law_campaign(quick):
    # common random numbers: the pair's numbers do not depend on the other laws run
    pair = run_campaign(paper_cases(), report.quick_settings(DEFAULT_SETTINGS),
                                 controllers=PAPER_CONTROLLERS, reps=report.QUICK_REPS)
    two = [(r.key, r.verdict, r.evidence)
           for r in evaluate_claims(pair.rows, duration=pair.settings.duration)]
    five = [(r["key"], r["verdict"], r["evidence"])
            for r in _csv(quick / "data" / "claims.csv") if r["variant"] == "base"]
    assert five == two


def test_ablations_run_the_paper_pair_only(quick):
    rows = _csv(quick / "data" / "ablation_no_sync" / "summary.csv")
    assert {r["controller"] for r in rows} == set(PAPER_CONTROLLERS)


def test_paper_summary_table_shows_the_paper_pair_only(quick):
    md = (quick / "data" / "summary.md").read_text()
    shown = {line.split("|")[2].strip() for line in md.splitlines()[2:] if line.strip()}
    assert shown == set(PAPER_CONTROLLERS)


#: the five built-in laws over the six cases; each value says (case k, law j)
FIVE = ("indi", "ndi_ndo", "ndi", "ndi_mbo", "ndi_eso")


@pytest.fixture(scope="module")
def five_law_summary():
    rows = []
    for k, case in enumerate(PAPER_CASES):
        for j, ctrl in enumerate(FIVE):
            row = {"case": case.name, "controller": ctrl, "n_reps": 1 + k, "n_diverged": 0}
            for m in report.LAW_METRICS + ("rms_dw", "rms_dw_vs_indi"):
                row[m] = 0.0 if m == "rms_dw_vs_indi" and ctrl == "indi" else \
                    (1.0 + k) * 10.0 ** (-j) + 0.123
                row[f"{m}_std"] = 0.0457 * (j + 1)
            rows.append(row)
    return rows


@pytest.fixture(scope="module")
def five_laws(five_law_summary):
    return report.laws_summary(five_law_summary, FIVE, list(PAPER_CASES), DEFAULT_SETTINGS,
                               "indi")


def test_every_number_in_the_laws_section_is_computed(five_laws, printed_numbers,
                                                      summary_values):
    allowed = {report._fmt(v, d) for v in summary_values(five_laws) for d in (2, 4)}
    allowed |= {f"{v:.0e}" for v in summary_values(five_laws)}  # the tolerances
    # the differentiated gyro's noise, sqrt(2 var_g) / Ts, of the noisiest IMU (low_quality)
    allowed.add(report._fmt(math.sqrt(2 * 0.005) / DEFAULT_SETTINGS.sample_time))
    allowed |= {"1", "2"}  # u_k-1, N^2 s, sqrt(2 var_g) in the text
    text = report.laws_markdown(five_laws)
    assert [t for t in printed_numbers(text) if t not in allowed] == []


def test_laws_table_has_a_row_per_case_and_law_in_order(five_laws):
    rows = _law_rows("## Every registered law on the cases\n" + report.laws_markdown(five_laws))
    labels = [registry.get(k).label for k in FIVE]
    assert [(r[0], r[1]) for r in rows] == [(c.name, lbl) for c in PAPER_CASES for lbl in labels]


def test_laws_table_cells_are_summary_mean_and_std(five_laws, five_law_summary):
    rows = _law_rows("## Every registered law on the cases\n" + report.laws_markdown(five_laws))
    s = five_law_summary[-1]  # combined_stress, ndi_eso: 6 realisations, so a spread
    assert rows[-1][4] == f"{report._fmt(s['rms_p'])} ± {report._fmt(s['rms_p_std'], 2)}"


def test_lowest_law_per_case_is_the_smallest_mean(five_laws):
    # the values fall with the law's index: NDI+ESO (j = 4) is lowest in every case
    assert {c: v["rms_p"]["keys"] for c, v in five_laws["lowest"].items()} == \
        {c.name: ["ndi_eso"] for c in PAPER_CASES}


def test_laws_within_rounding_of_the_lowest_tie_with_it():
    rows = [{"controller": "indi", "rms_R": 1.2e-15}, {"controller": "ndi", "rms_R": 1.1e-15},
            {"controller": "ndi_eso", "rms_R": 0.3}]
    assert report._lowest(rows, "rms_R") == (["indi", "ndi"], 1.1e-15)


def test_a_law_that_reads_the_accelerometer_sees_its_bias_and_noise():
    text = report.exposure_sentence("X", ("accelerometer",), DEFAULT_SETTINGS,
                                    [CASES["bad_sensors"]])
    assert text == "X sees the accelerometer's bias b_a and noise var_a."


def test_a_law_on_the_true_state_sees_no_imu_error():
    text = report.exposure_sentence("X", ("true velocity or rate", "applied wrench"),
                                    DEFAULT_SETTINGS, [CASES["bad_sensors"]])
    assert text.startswith("No IMU bias or noise reaches X")


def test_the_fed_back_rate_is_the_gyro_with_noisy_state_feedback():
    noisy = DEFAULT_SETTINGS.with_options(noisy_state_feedback=True)
    sensor_error, _ = report.exposure("true velocity or rate", noisy, [CASES["bad_sensors"]])
    assert sensor_error


def test_differentiated_gyro_noise_is_sqrt_2_var_over_ts():
    _, text = report.exposure("differentiated gyro", DEFAULT_SETTINGS, [CASES["bad_sensors"]])
    q = CASES["bad_sensors"].sensor
    assert f"= {report._fmt(math.sqrt(2 * q.var_gyro) / DEFAULT_SETTINGS.sample_time)} rad/s^2" \
        in text


def test_unknown_law_is_an_error_naming_it(tmp_path):
    with pytest.raises(ValueError, match="laws: unknown controller 'pid'"):
        report.build_report(paper_cases(), DEFAULT_SETTINGS, tmp_path,
                            laws=("indi", "pid"))


def test_unknown_law_on_the_command_line_is_an_error(tmp_path, capsys):
    code = main(["report", "--quick", "--laws", "indi,pid", "--out", str(tmp_path)])
    assert code == 2 and "--laws: unknown controller 'pid'" in capsys.readouterr().err


# ------------------------------------------------------------ could a real vehicle fly
def _vehicle_row(case, ctrl, k, j, *, n_reps=3, n_diverged=0):
    """A summary row with the realistic-vehicle columns; the values say (case k, law j)."""
    row = {"case": case, "controller": ctrl, "n_reps": n_reps, "n_diverged": n_diverged}
    for i, c in enumerate(report.VEHICLE_COLUMNS):
        row[c] = (1.0 + k) * (2.0 + j) * 0.137 * (i + 1)
    row["asked_beyond_limits"] = (k % 2) * 2.0 / 3.0  # two of three runs in odd cases
    return row


@pytest.fixture(scope="module")
def vehicle_summary():
    rows = [_vehicle_row(c.name, ctrl, k, j) for k, c in enumerate(PAPER_CASES)
            for j, ctrl in enumerate(PAPER_CONTROLLERS)]
    return report.vehicle_summary(rows, PAPER_CONTROLLERS, DEFAULT_SETTINGS.platform)


def test_every_number_in_the_vehicle_section_is_computed(vehicle_summary, printed_numbers,
                                                         summary_values):
    allowed = {report._fmt(v, d) for v in summary_values(vehicle_summary) for d in (2, 4)}
    allowed |= {str(int(v)) for v in summary_values(vehicle_summary)
                if math.isfinite(v) and v == int(v)}
    allowed |= {"2", "16", "-1"}  # (rad/s)^2, MODEL.md S16, F^-1
    text = report.vehicle_markdown(vehicle_summary)
    assert [t for t in printed_numbers(text) if t not in allowed] == []


def test_vehicle_table_cells_are_the_summary_means(vehicle_summary):
    text = report.vehicle_markdown(vehicle_summary)
    r = vehicle_summary["rows"][0]
    assert f"| nominal | INDI | {report._fmt(r['force_peak'])} | {report._fmt(r['force_ss'])} |" \
        in text


def test_vehicle_verdict_counts_the_runs_that_asked_beyond_the_limits(vehicle_summary):
    # light_model (k = 1): asked_beyond_limits = 2/3 of three runs
    row = vehicle_summary["rows"][2]
    assert (row["case"], report._verdict_text(row)) == \
        ("light_model", "no: beyond the limits in 2 of 3 run(s)")


def test_a_case_whose_runs_all_diverged_is_reported_as_diverged():
    row = _vehicle_row("nominal", "indi", 0, 0, n_reps=2, n_diverged=2)
    vs = report.vehicle_summary([row], ("indi",), DEFAULT_SETTINGS.platform)
    assert "| diverged (2 of 2 runs) |" in report.vehicle_markdown(vs)


def test_a_summary_without_the_vehicle_columns_says_not_measured():
    row = {"case": "nominal", "controller": "indi", "n_reps": 1, "n_diverged": 0}
    vs = report.vehicle_summary([row], ("indi",), DEFAULT_SETTINGS.platform)
    assert vs["rows"][0]["verdict"] == "not measured"


def test_largest_thrust_is_thrust_to_weight_times_weight():
    p = DEFAULT_SETTINGS.platform
    cap = report.vehicle_capability(p)
    assert cap["thrust_max"] == pytest.approx(2.5 * p.mass * p.gravity, rel=1e-12)


def _linprog_torque(axis: int, sign: float) -> float:
    """Largest sign * tau_axis over the box holding the hover force, no other torque."""
    import numpy as np
    from scipy.optimize import linprog

    from indindo.blocks.allocation import allocation_matrix
    from indindo.blocks.vehicle import RotorLimits
    p = DEFAULT_SETTINGS.platform
    F = allocation_matrix(p)
    low, up = RotorLimits().bounds(p)
    res = linprog(-sign * F[3 + axis], A_eq=np.delete(F, 3 + axis, axis=0),
                  b_eq=np.delete(p.hover_wrench, 3 + axis), bounds=list(zip(low, up)),
                  method="highs")
    assert res.status == 0
    return float(sign * F[3 + axis] @ res.x)


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_torque_capability_at_hover_matches_a_linear_program(axis, sign):
    cap = report.vehicle_capability(DEFAULT_SETTINGS.platform)
    closed = cap["torque_pos" if sign > 0 else "torque_neg"][axis]
    assert closed == pytest.approx(_linprog_torque(axis, sign), rel=1e-7)


# ------------------------------------------------------------ the realistic-vehicle ablation
def test_realistic_vehicle_ablation_runs_every_registered_law(quick):
    rows = _csv(quick / "data" / f"ablation_{report.REALISTIC_VARIANT}" / "summary.csv")
    assert {r["controller"] for r in rows} == set(registry.keys())


def test_claims_grid_has_the_realistic_vehicle_column(quick):
    md = (quick / "report.md").read_text()
    grid = md.split("## Ablations", 1)[1].split("Deciding numbers", 1)[0]
    header = next(line for line in grid.splitlines() if line.startswith("| # | claim |"))
    assert f"| {report.REALISTIC_VARIANT} |" in header


def test_realistic_table_has_a_row_per_case_and_law(quick):
    md = (quick / "report.md").read_text()
    section = md.split("### Every law under the realistic vehicle", 1)[1].split("\n## ", 1)[0]
    rows = [line.split("|")[1:3] for line in section.splitlines()
            if line.startswith("| ") and not line.startswith("| case")]
    shown = {(c.strip(), lbl.strip()) for c, lbl in rows}
    assert shown == {(c.name, e.label) for c in PAPER_CASES for e in registry.entries()}


def test_quick_report_has_the_real_vehicle_section(quick):
    md = (quick / "report.md").read_text()
    section = md.split("## Could a real vehicle fly these cases?", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines()
            if line.startswith("| ") and not line.startswith("| case")]
    assert len(rows) == len(PAPER_CASES) * len(PAPER_CONTROLLERS)


def test_a_diverged_realistic_run_is_shown_as_diverged():
    base = [{"case": "nominal", "controller": "indi", "n_reps": 2, "n_diverged": 0,
             "rms_p": 0.1, "rms_R": 0.2, "energy": 3.0, "frac_at_limit": math.nan}]
    real = [{"case": "nominal", "controller": "indi", "n_reps": 2, "n_diverged": 2,
             "rms_p": math.nan, "rms_R": math.nan, "energy": math.nan,
             "frac_at_limit": math.nan}]
    table = report.realistic_markdown(report.realistic_rows(base, real, ("indi",)))
    assert "| nominal | INDI | 2 | 0 | 2 | 0.1 | nan | 0.2 | nan | 3 | nan | nan |" in table


def _section_rows(md: str, heading: str) -> list[list[str]]:
    """Cells of the table rows (not the header) of the section under ``heading``."""
    section = md.split(heading, 1)[1].split("\n## ", 1)[0].split("\n### ", 1)[0]
    return [[c.strip() for c in line.strip("|").split("|")] for line in section.splitlines()
            if line.startswith("| ") and not line.startswith("| case")]


def test_vehicle_table_of_the_quick_report_is_summary_csv(quick):
    by_label = {e.label: e.key for e in registry.entries()}
    summary = {(r["case"], r["controller"]): r for r in _csv(quick / "data" / "summary.csv")}
    columns = ("force_peak", "force_ss")
    wrong = [row[:2] for row in _section_rows((quick / "report.md").read_text(),
                                              "## Could a real vehicle fly these cases?")
             if row[2:4] != [report._fmt(float(summary[(row[0], by_label[row[1]])][c]))
                             for c in columns]]
    assert wrong == []


def test_realistic_table_of_the_quick_report_is_the_ablation_summary(quick):
    by_label = {e.label: e.key for e in registry.entries()}
    real = {(r["case"], r["controller"]): r for r in
            _csv(quick / "data" / f"ablation_{report.REALISTIC_VARIANT}" / "summary.csv")}
    wrong = []
    for row in _section_rows((quick / "report.md").read_text(),
                             "### Every law under the realistic vehicle"):
        s = real[(row[0], by_label[row[1]])]
        if [row[4], row[6], row[11]] != [s["n_diverged"], report._fmt(float(s["rms_p"])),
                                         report._fmt(float(s["frac_at_limit"]))]:
            wrong.append(row[:2])
    assert wrong == []


def test_every_number_in_the_realistic_table_is_computed(printed_numbers, summary_values):
    base, real = [], []
    for k, case in enumerate(PAPER_CASES):
        for j, ctrl in enumerate(FIVE):
            values = {m: (1.0 + k) * 0.173 * (j + 2) for m in report.REALISTIC_METRICS}
            base.append({"case": case.name, "controller": ctrl, "n_reps": 3, "n_diverged": 0,
                         **values, "frac_at_limit": math.nan})
            real.append({"case": case.name, "controller": ctrl, "n_reps": 3,
                         "n_diverged": k % 2, **{m: 1.7 * v for m, v in values.items()}})
    rows = report.realistic_rows(base, real, FIVE)
    allowed = {report._fmt(v) for v in summary_values(rows)}
    allowed |= {str(int(v)) for v in summary_values(rows) if math.isfinite(v) and v == int(v)}
    allowed.add("2")  # N^2 s
    text = report.realistic_markdown(rows)
    assert [t for t in printed_numbers(text) if t not in allowed] == []


# ------------------------------------------------------------ the section writers
def test_disturbance_rms_of_a_constant_error_is_its_norm():
    t = np.linspace(0.0, 1.0, 11)
    d_true = np.tile([1.0, 2.0, 3.0, 0.5, 0.25, 0.0], (11, 1))
    d_hat = d_true + np.array([3.0, 4.0, 0.0, 0.0, 0.0, 12.0])
    d = report.disturbance_rms(d_hat, d_true, t, 0.5)
    assert (d["force_err"], d["torque_err"]) == pytest.approx((5.0, 12.0), rel=1e-12)


def test_disturbance_rms_reads_only_the_steady_state_window():
    # the error is 1 before t_ss and 2 after it: the RMS over t >= t_ss is 2
    t = np.linspace(0.0, 1.0, 11)
    err = np.where(t[:, None] >= 0.5, 2.0, 1.0) * np.array([1.0, 0, 0, 0, 0, 0])
    d = report.disturbance_rms(err, np.zeros((11, 6)), t, 0.5)
    assert d["force_err"] == pytest.approx(2.0, rel=1e-12)


def test_disturbance_rms_without_a_window_reads_the_whole_horizon():
    t = np.linspace(0.0, 1.0, 11)
    assert report.disturbance_rms(np.zeros((11, 6)), np.zeros((11, 6)), t, 2.0)["window"] == \
        "whole horizon"


def _writer(key, lines):
    return report.ReportSection(key, lambda ctx: report.SectionOutput(tuple(lines)))


def test_writers_run_in_order_and_keep_their_lines():
    outputs, _ = report.run_writers(None, [_writer("b", ["2"]), _writer("a", ["1", "3"])])
    assert [line for o in outputs.values() for line in o.lines] == ["2", "1", "3"]


def test_a_writer_that_returns_no_section_output_is_an_error_naming_it():
    bad = report.ReportSection("bad", lambda ctx: ["a line"])
    with pytest.raises(TypeError, match="writer 'bad' returned list"):
        report.run_writers(None, [bad])


def test_two_writers_with_one_key_are_an_error():
    with pytest.raises(ValueError, match="writers: keys must be distinct"):
        report.run_writers(None, [_writer("a", []), _writer("a", [])])


def test_the_registered_writers_have_distinct_keys():
    keys = [w.key for w in report.WRITERS]
    assert len(set(keys)) == len(keys)


@pytest.fixture(scope="module")
def small_context(tmp_path_factory):
    """A report context on a tiny campaign (two cases, 0.04 s, one realisation), no
    ablations, no laws compared, no other analyses."""
    settings = replace(DEFAULT_SETTINGS, duration=0.04, steady_state_start=0.02)
    cases = tuple(paper_cases(["nominal", "bad_sensors"]))
    base = run_campaign(cases, settings, controllers=PAPER_CONTROLLERS, reps=1)
    return report.ReportContext(
        out=tmp_path_factory.mktemp("writers"), cases=cases, settings=settings,
        controllers=PAPER_CONTROLLERS, laws=(), reference="indi", reps=1, seed=0,
        engine="fast", history_case="bad_sensors", command="indindo report", base=base,
        variants={}, skipped={}, labels={v.key: v.label for v in report.VARIANTS},
        claims=tuple(evaluate_claims(base.rows, duration=settings.duration)), variant_claims={})


def test_the_table_writers_name_every_file_they_write(small_context):
    named = [f for w in (report.write_summary, report.write_claims)
             for f in w(small_context).files]
    written = [p for p in small_context.out.rglob("*") if p.is_file()]
    assert sorted(named) == sorted(written)


def test_ablations_not_run_say_so(small_context):
    assert report.write_ablations(small_context).lines[-1] == "Not run (--no-ablations).\n"


@pytest.mark.parametrize("name", ["write_laws", "write_realistic_vehicle", "write_study_tradeoff",
                                  "write_study_verdicts", "write_study_mismatch"])
def test_a_section_with_nothing_to_show_writes_no_line(small_context, name):
    assert getattr(report, name)(small_context).lines == ()


# ------------------------------------------------------------ the verdicts in the report
def _claim(key: str, verdict: str, effect: float) -> ClaimResult:
    return ClaimResult(key, "a statement", "Sec. V", verdict, "numbers", effect=effect)


def test_claims_grid_gives_each_verdict_with_its_effect_and_marks_a_change():
    grid = report.claims_grid([_claim("k", HOLDS, 0.12)],
                              {"v": [_claim("k", REVERSED, -0.3)]})
    assert grid.splitlines()[-1] == "| 1 | `k` | holds, +12.00 % | reversed, -30.00 % (changed) |"


def test_a_claim_not_evaluated_shows_no_effect_in_the_grid():
    grid = report.claims_grid([_claim("k", NOT_EVALUATED, math.nan)], {})
    assert grid.splitlines()[-1] == "| 1 | `k` | not evaluated |  |"


def test_claim_count_names_every_other_verdict_with_its_count():
    claims = [_claim("a", HOLDS, 0.1), _claim("b", REVERSED, -0.1),
              _claim("c", HOLDS, 0.2), _claim("d", NEGLIGIBLE, 0.01)]
    assert report.claim_count_sentence(claims) == (
        "**2 of 4 checked claims of the paper hold** in this run; "
        "the other verdicts: holds but negligible 1, reversed 1")


def test_claims_csv_rows_give_the_verdict_code_and_effect_as_numbers():
    row = report.claims_csv_rows([_claim("k", REVERSED, -0.3)], {})[0]
    assert (row["variant"], row["verdict_code"], row["effect"]) == \
        ("base", VERDICTS.index(REVERSED), -0.3)


# ------------------------------------------------------------ the sweep studies
def test_the_study_sections_come_after_the_laws_and_before_the_analyses():
    keys = [w.key for w in report.WRITERS]
    assert keys[keys.index("laws") + 1:keys.index("analyses")] == \
        [key for key, _ in STUDY_SECTIONS]


def test_quick_report_has_the_study_sections_in_order(quick):
    md = (quick / "report.md").read_text()
    headings = ["## Every registered law", *(h for _, h in STUDY_SECTIONS), "## Files"]
    at = [md.find("\n" + h) for h in headings]
    assert -1 not in at and at == sorted(at)


@pytest.mark.parametrize("item", [f"study `{k}`" for k in ("tradeoff", "verdicts", "mismatch")]
                         + [f"report section `{k}`" for k, _ in STUDY_SECTIONS])
def test_run_info_gives_the_wall_time_of_each_study(quick, item):
    info = (quick / report.RUN_INFO).read_text()
    assert re.search(rf"\| wall time: {re.escape(item)} \| [0-9.]+ s \|", info)


def test_quick_report_runs_the_quick_mismatch_grid(quick):
    # n x n points, one deterministic realisation, two controllers
    n = preset("mismatch", "quick").n
    assert f"| runs of study `mismatch` | {n * n * 2} |" in (quick / "report.md").read_text()


def test_quick_report_lists_every_study_file(quick):
    md = (quick / "report.md").read_text()
    files = md.split("## Files", 1)[1]
    wanted = STUDY_TABLES + [f"figures/{f}.png" for f in STUDY_FIGURES]
    assert [f for f in wanted if f"- [{f}]({f})" not in files] == []


@pytest.fixture(scope="module")
def no_studies(tmp_path_factory) -> Path:
    """A report of a tiny campaign with ``studies="none"``, only the opening and the
    study sections written (the other writers are not what is checked)."""
    out = tmp_path_factory.mktemp("no_studies")
    settings = replace(DEFAULT_SETTINGS, duration=0.04, steady_state_start=0.02)
    writers = (report.WRITERS[0], *(w for w in report.WRITERS if w.key.startswith("study_")))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(report, "WRITERS", writers)
        mp.setattr(report, "run_report_studies", lambda *a, **k: pytest.fail("studies ran"))
        report.build_report(paper_cases(["nominal"]), settings, out, laws=(),
                            ablations=False, sections=(), progress=False, studies="none")
    return out


def test_no_studies_write_no_study_file(no_studies):
    assert sorted(p.name for p in no_studies.rglob("study_*")) == []


def test_no_studies_write_no_study_section(no_studies):
    md = (no_studies / "report.md").read_text()
    assert [h for _, h in STUDY_SECTIONS if h in md] == []


def test_no_studies_say_so_in_the_run_table(no_studies):
    assert "| sweep studies (MODEL.md S17) | not run |" in (no_studies / "report.md").read_text()


def test_no_studies_give_no_study_wall_time(no_studies):
    assert "wall time: study `" not in (no_studies / report.RUN_INFO).read_text()


@pytest.mark.parametrize("options, named", [
    (["--studies", "all"], "--studies"),
    (["--workers", "two"], "--workers"),
    (["--workers", "-1"], "--workers"),
    (["--workers", "0", "--scheduler", "tcp://127.0.0.1:1"], "--workers"),
    (["--sweep-dir", "{out}/sweeps"], "--sweep-dir"),
])
def test_a_bad_study_option_is_one_line_naming_it_before_any_run(options, named, tmp_path,
                                                                 monkeypatch, capsys):
    ran = []
    monkeypatch.setattr(report, "run_campaign", lambda *a, **k: ran.append(a))
    argv = [o.format(out=tmp_path) for o in options]
    code = main(["report", "--quick", *argv, "--out", str(tmp_path)])
    err = capsys.readouterr().err.splitlines()
    assert (code, ran, len(err), named in err[0]) == (2, [], 1, True)


def test_command_line_leaves_out_where_the_studies_ran():
    args = argparse.Namespace(quick=True, scheduler="tcp://host:8786", workers="2",
                              sweep_dir=Path("sweeps"))
    assert (report.command_line(args), report.execution_line(args)) == (
        "indindo report --quick", "--scheduler tcp://host:8786 --workers 2 --sweep-dir sweeps")


def test_the_quick_preset_runs_in_this_process_unless_told_otherwise():
    assert [report.check_study_options("quick"),
            report.check_study_options("quick", workers=2),
            report.check_study_options("report"),
            report.check_study_options("none")] == [("quick", 0), ("quick", 2),
                                                    ("report", None), (None, None)]
