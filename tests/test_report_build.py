"""The report end to end (the quick report through the command line) and its orchestration:
reproducible bytes, plain-number tables, text computed by the run, the writers in order."""

import csv
import os
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import matplotlib
import pandas as pd
import pytest

from indindo.analysis.campaign.cases import paper_cases
from indindo.analysis.campaign.run import TEXT_COLUMNS as CAMPAIGN_TEXT_COLUMNS
from indindo.analysis.campaign.run import run_campaign
from indindo.analysis.claims import CLAIM_KEYS, NOT_EVALUATED, VERDICTS, evaluate_claims
from indindo.analysis.cli import main
from indindo.analysis.format import measured, number
from indindo.analysis.report import build
from indindo.analysis.report.ablations import (REALISTIC_VARIANT, VARIANTS, write_ablations,
                                               write_realistic_vehicle)
from indindo.analysis.report.build import (QUICK_DURATION, QUICK_REPS, WRITERS, build_report,
                                           check_study_options, quick_settings, run_writers)
from indindo.analysis.report.claims import write_claims
from indindo.analysis.report.context import RUN_INFO, ReportContext, ReportSection, SectionOutput
from indindo.analysis.report.laws import LAW_METRICS, write_laws
from indindo.analysis.report.paper import write_summary
from indindo.analysis.report.studies import (write_study_mismatch, write_study_tradeoff,
                                             write_study_verdicts)
from indindo.analysis.studies.designs import preset
from indindo.blocks.parameters import DEFAULT_SETTINGS, PAPER_CASES
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS

matplotlib.use("Agg")


FIGURES = ("fig1_block_diagrams", "fig2_wind", "fig3_trajectories", "fig4_rms_full",
           "fig5_rms_steady", "fig6_wrench_difference", "fig7_energy",
           "history_extreme_wind_errors", "history_extreme_wind_wrench",
           "history_extreme_wind_disturbance", "laws_rms", "laws_wrench_difference",
           "laws_energy", "vehicle_demand")


#: the figures of the three studies (quick preset: the trade-off in combined_stress only)
STUDY_FIGURES = ("study_tradeoff_combined_stress", "study_tradeoff_front", "study_interaction",
                 "study_verdicts", "study_mismatch")


#: the studies' sections: writer key, heading
STUDY_SECTIONS = (("study_tradeoff", "## Robustness-bandwidth trade-off"),
                  ("study_verdicts", "## What decides each verdict"),
                  ("study_mismatch", "## Mass x inertia mismatch map"))


QUICK_ARGS = ["report", "--quick", "--no-sections", "--case", "extreme_wind"]


#: columns of the report's tables that hold text; every other column holds numbers
TEXT_COLUMNS = set(CAMPAIGN_TEXT_COLUMNS) | {"variant", "key", "verdict", "statement",
                                             "source", "evidence", "metric", "reading",
                                             "claim", "label", "unit", "law", "channel",
                                             "paper_verdict", "flyable_verdict", "cause",
                                             "option"}


#: the tables of the three studies
STUDY_TABLES = ["data/study_tradeoff.csv", "data/study_tradeoff_front.csv",
                "data/study_interaction.csv", "data/study_verdicts.csv",
                "data/study_mismatch.csv"]


#: every table a report with ablations writes
TABLES = ["data/metrics.csv", "data/summary.csv", "data/claims.csv", "data/ablations.csv",
          "data/claims_by_realisations.csv", "data/margins.csv"] + [
    f"data/flyable/{name}.csv" for name in ("metrics", "summary", "claims", "causes",
                                            "equivalence")] + [
    f"data/ablation_{v.key}/{name}.csv" for v in VARIANTS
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
    section = section.split("### Verdicts by number of realisations", 1)[0]
    rows = [line for line in section.splitlines() if re.match(r"\| \d+ \|", line)]
    assert len(rows) == len(CLAIM_KEYS) and \
        all(sum(f"| **{v}** |" in r for v in VERDICTS) + (f"| {NOT_EVALUATED} |" in r) == 1
            for r in rows)


def test_claims_by_realisations_reach_fifty_in_the_quick_report(quick):
    rows = _csv(quick / "data" / "claims_by_realisations.csv")
    assert sorted({int(r["realisations"]) for r in rows}) == [5, 10, 20, 50] and \
        len(rows) == 4 * len(CLAIM_KEYS)


def test_the_quick_report_checks_the_further_realisations_bit_for_bit(quick):
    md = (quick / "report.md").read_text()
    assert f"its first {QUICK_REPS} equal the base's bit for bit" in md


def test_ablations_cover_each_variant_and_claim(quick):
    rows = _csv(quick / "data" / "claims.csv")
    variants = {v.key for v in VARIANTS}
    assert {r["variant"] for r in rows} == variants | {"base"} and \
        len(rows) == len(CLAIM_KEYS) * (len(variants) + 1)


def test_summary_reports_the_number_of_realisations(quick):
    reps = {r["case"]: int(r["n_reps"]) for r in _csv(quick / "data" / "summary.csv")}
    assert reps["nominal"] == 1 and reps["combined_stress"] == QUICK_REPS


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
    assert differ == [RUN_INFO]


def test_output_folder_appears_only_in_run_info(quick):
    holders = [k for k, data in _files(quick).items() if str(quick).encode() in data]
    assert holders == [RUN_INFO]


def test_wall_times_are_only_in_run_info(quick):
    # a table row giving a wall time in seconds, e.g. "| wall time: figures | 14.5 s |"
    timed = re.compile(rb"wall time[^|\n]*\| *[0-9.]+ s *\|")
    holders = [k for k, data in _files(quick).items() if timed.search(data)]
    assert holders == [RUN_INFO]


def test_report_links_the_run_information(quick):
    assert f"]({RUN_INFO})" in (quick / "report.md").read_text()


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


def test_claim_numbers_in_the_text_follow_the_claims_table(quick):
    md = (quick / "report.md").read_text()
    n = CLAIM_KEYS.index("orientation_ndo_lower_without_mismatch") + 1
    assert f"Claim {n} reads the paper" in md


# ------------------------------------------------------------ the seeds actually used
def test_run_table_gives_the_seed_when_every_case_used_it(quick):
    assert "| seed | 0 |" in (quick / "report.md").read_text()


def test_quick_settings_keep_a_steady_state_window():
    s = quick_settings(DEFAULT_SETTINGS)
    assert s.duration == QUICK_DURATION and 0 < s.steady_state_start < s.duration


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
    columns = LAW_METRICS + ("rms_dw_vs_indi",)
    wrong = []
    for row in _law_rows((quick / "report.md").read_text()):
        s = summary[(row[0], by_key[row[1]])]
        shown = [cell.split(" ± ")[0] for cell in row[4:]]
        if shown != [measured(float(s[c])) for c in columns]:
            wrong.append((row[0], row[1]))
    assert wrong == []


def test_claims_of_the_five_law_report_are_those_of_a_two_law_campaign(quick):
    # common random numbers: the pair's numbers do not depend on the other laws run
    pair = run_campaign(paper_cases(), quick_settings(DEFAULT_SETTINGS),
                                 controllers=PAPER_CONTROLLERS, reps=QUICK_REPS)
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


def test_unknown_law_is_an_error_naming_it(tmp_path):
    with pytest.raises(ValueError, match="laws: unknown controller 'pid'"):
        build_report(paper_cases(), DEFAULT_SETTINGS, tmp_path,
                            laws=("indi", "pid"))


# ------------------------------------------------------------ the realistic-vehicle ablation
def test_realistic_vehicle_ablation_runs_every_registered_law(quick):
    rows = _csv(quick / "data" / f"ablation_{REALISTIC_VARIANT}" / "summary.csv")
    assert {r["controller"] for r in rows} == set(registry.keys())


def test_claims_grid_has_the_realistic_vehicle_column(quick):
    md = (quick / "report.md").read_text()
    grid = md.split("## Ablations", 1)[1].split("Deciding numbers", 1)[0]
    header = next(line for line in grid.splitlines() if line.startswith("| # | claim |"))
    assert f"| {REALISTIC_VARIANT} |" in header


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
             if row[2:4] != [number(float(summary[(row[0], by_label[row[1]])][c]))
                             for c in columns]]
    assert wrong == []


def test_realistic_table_of_the_quick_report_is_the_ablation_summary(quick):
    by_label = {e.label: e.key for e in registry.entries()}
    real = {(r["case"], r["controller"]): r for r in
            _csv(quick / "data" / f"ablation_{REALISTIC_VARIANT}" / "summary.csv")}
    wrong = []
    for row in _section_rows((quick / "report.md").read_text(),
                             "### Every law under the realistic vehicle"):
        s = real[(row[0], by_label[row[1]])]
        if [row[4], row[6], row[11]] != [s["n_diverged"], number(float(s["rms_p"])),
                                         number(float(s["frac_at_limit"]))]:
            wrong.append(row[:2])
    assert wrong == []


def _writer(key, lines):
    return ReportSection(key, lambda ctx: SectionOutput(tuple(lines)))


def test_writers_run_in_order_and_keep_their_lines():
    outputs, _ = run_writers(None, [_writer("b", ["2"]), _writer("a", ["1", "3"])])
    assert [line for o in outputs.values() for line in o.lines] == ["2", "1", "3"]


def test_a_writer_that_returns_no_section_output_is_an_error_naming_it():
    bad = ReportSection("bad", lambda ctx: ["a line"])
    with pytest.raises(TypeError, match="writer 'bad' returned list"):
        run_writers(None, [bad])


def test_two_writers_with_one_key_are_an_error():
    with pytest.raises(ValueError, match="writers: keys must be distinct"):
        run_writers(None, [_writer("a", []), _writer("a", [])])


def test_the_registered_writers_have_distinct_keys():
    keys = [w.key for w in WRITERS]
    assert len(set(keys)) == len(keys)


@pytest.fixture(scope="module")
def small_context(tmp_path_factory):
    """A report context on a tiny campaign (two cases, 0.04 s, one realisation), no
    ablations, no laws compared, no other analyses."""
    settings = replace(DEFAULT_SETTINGS, duration=0.04, steady_state_start=0.02)
    cases = tuple(paper_cases(["nominal", "bad_sensors"]))
    base = run_campaign(cases, settings, controllers=PAPER_CONTROLLERS, reps=1)
    return ReportContext(
        out=tmp_path_factory.mktemp("writers"), cases=cases, settings=settings,
        controllers=PAPER_CONTROLLERS, laws=(), reference="indi", reps=1, seed=0,
        engine="fast", history_case="bad_sensors", command="indindo report", base=base,
        variants={}, skipped={}, labels={v.key: v.label for v in VARIANTS},
        claims=tuple(evaluate_claims(base.rows, duration=settings.duration)), variant_claims={})


def test_the_table_writers_name_every_file_they_write(small_context):
    named = [f for w in (write_summary, write_claims)
             for f in w(small_context).files]
    written = [p for p in small_context.out.rglob("*") if p.is_file()]
    assert sorted(named) == sorted(written)


def test_ablations_not_run_say_so(small_context):
    assert write_ablations(small_context).lines[-1] == "Not run (--no-ablations).\n"


@pytest.mark.parametrize("write", [write_laws, write_realistic_vehicle,
                                   write_study_tradeoff, write_study_verdicts,
                                   write_study_mismatch], ids=lambda w: w.__name__)
def test_a_section_with_nothing_to_show_writes_no_line(small_context, write):
    assert write(small_context).lines == ()


# ------------------------------------------------------------ the sweep studies
def test_the_study_sections_come_after_the_laws_and_before_the_analyses():
    keys = [w.key for w in WRITERS]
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
    info = (quick / RUN_INFO).read_text()
    assert re.search(rf"\| wall time: {re.escape(item)} \| [0-9.]+ s \|", info)


def test_quick_report_runs_the_quick_mismatch_grid(quick):
    # n x n points under the light breeze, its realisations, two controllers
    size = preset("mismatch", "quick")
    runs = size.n * size.n * size.reps * 2
    assert f"| runs of study `mismatch` | {runs} |" in (quick / "report.md").read_text()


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
    writers = (WRITERS[0], *(w for w in WRITERS if w.key.startswith("study_")))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(build, "WRITERS", writers)
        mp.setattr(build, "run_report_studies", lambda *a, **k: pytest.fail("studies ran"))
        build_report(paper_cases(["nominal"]), settings, out, laws=(),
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
    assert "wall time: study `" not in (no_studies / RUN_INFO).read_text()


def test_the_quick_preset_runs_in_this_process_unless_told_otherwise():
    assert [check_study_options("quick"),
            check_study_options("quick", workers=2),
            check_study_options("report"),
            check_study_options("none")] == [("quick", 0), ("quick", 2),
                                                    ("report", None), (None, None)]


def test_report_opens_with_the_findings_after_the_title(quick):
    lines = (quick / "report.md").read_text().splitlines()
    assert lines[0].startswith("# ") and lines[2] == "## Findings"


def test_every_finding_links_an_anchor_of_a_heading_of_the_report(quick):
    import re

    from indindo.analysis.report.findings import anchor

    md = (quick / "report.md").read_text()
    anchors = {anchor(h.lstrip("#").strip()) for h in re.findall(r"^#+ .*$", md, flags=re.M)}
    findings = md.split("## Findings", 1)[1].split("\n## ", 1)[0]
    links = re.findall(r"\]\((#[^)]+)\)", findings)
    assert links and set(links) <= anchors
