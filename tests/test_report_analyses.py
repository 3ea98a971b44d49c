"""The analyses' sections in the report: a missing or failing one is named, never fatal;
an included one has its headings demoted and its links rebased."""

import importlib
import sys
import textwrap

import matplotlib
import pytest

from indindo.analysis.report.analyses import SECTIONS, AnalysisSection, write_sections
from indindo.blocks.parameters import DEFAULT_SETTINGS

matplotlib.use("Agg")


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
    return {s["writer"]: s for s in write_sections(tmp_path, DEFAULT_SETTINGS, (
        AnalysisSection("fake_sections.good", "fake_sections.good", "Good", "good.md"),
        AnalysisSection("fake_sections.broken", "fake_sections.broken", "Broken", "broken.md"),
        AnalysisSection("fake_sections.absent", "fake_sections.absent", "Absent", "absent.md")))}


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


@pytest.mark.parametrize("entry", SECTIONS, ids=lambda e: e.filename)
def test_every_section_writer_has_a_write_section(entry):
    writer = importlib.import_module(entry.writer)
    assert callable(writer.write_section) and entry.filename.endswith(".md")


@pytest.mark.parametrize("entry", SECTIONS, ids=lambda e: e.filename)
def test_every_section_names_an_analysis_that_imports(entry):
    assert importlib.import_module(entry.analysis).__name__ == entry.analysis
