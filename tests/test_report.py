"""``indindo report`` (analysis.report): a quick run writes every file and a verdict per claim."""

import csv
import re
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import matplotlib
import pytest

from indindo.analysis import report
from indindo.analysis.claims import CLAIM_KEYS, FAILS, HOLDS
from indindo.analysis.cli import main
from indindo.blocks.parameters import DEFAULT_SETTINGS

matplotlib.use("Agg")
FIGURES = ("fig1_block_diagrams", "fig2_wind", "fig3_trajectories", "fig4_rms_full",
           "fig5_rms_steady", "fig6_wrench_difference", "fig7_energy",
           "history_extreme_wind_errors", "history_extreme_wind_wrench",
           "history_extreme_wind_disturbance")


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> Path:
    """One quick report through the CLI (ablations on, other analyses off)."""
    out = tmp_path_factory.mktemp("report")
    code = main(["report", "--quick", "--no-sections", "--case", "extreme_wind",
                 "--out", str(out)])
    assert code == 0
    return out


def _csv(path: Path) -> list[dict]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("name", FIGURES)
def test_every_figure_is_written_as_png(quick, name):
    assert (quick / "figures" / f"{name}.png").stat().st_size > 0


def test_every_link_of_report_md_resolves(quick):
    md = (quick / "report.md").read_text()
    targets = [t for t in re.findall(r"\]\(([^)#\s]+)\)", md) if "://" not in t]
    missing = [t for t in targets if not (quick / t).exists()]
    assert targets and missing == []


def test_report_embeds_every_figure(quick):
    md = (quick / "report.md").read_text()
    assert all(f"figures/{name}.png" in md for name in FIGURES)


def test_claims_csv_has_a_verdict_per_claim(quick):
    base = [r for r in _csv(quick / "data" / "claims.csv") if r["variant"] == "base"]
    assert [r["key"] for r in base] == list(CLAIM_KEYS) and \
        all(r["verdict"] in (HOLDS, FAILS) for r in base)


def test_claims_table_in_report_has_a_verdict_per_claim(quick):
    md = (quick / "report.md").read_text()
    section = md.split("## Claims", 1)[1].split("## Ablations", 1)[0]
    rows = [line for line in section.splitlines() if re.match(r"\| \d+ \|", line)]
    assert len(rows) == len(CLAIM_KEYS) and \
        all("**holds**" in r or "**does not hold**" in r for r in rows)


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
