"""docs/EXTENDING.md's recipes for a report section and a study, followed as written.

(The law recipe is followed by tests/test_registry.py and tests/test_registry_analyses.py.)
The study's sweep file is read from the page itself, so the page stays true.
"""

import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import xarray as xr

from indindo.analysis.report.build import WRITERS, run_writers
from indindo.analysis.report.context import ReportSection, SectionOutput, section
from indindo.analysis.studies.reductions import paired_ratio
from indindo.analysis.studies.sweep_file import design_points, parse_sweep

PAGE = Path(__file__).resolve().parents[1] / "docs" / "EXTENDING.md"


def _page_blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", PAGE.read_text(), flags=re.S)


# ------------------------------------------------------------------ a section of the report
def write_toy_section(ctx) -> SectionOutput:
    """A writer of the recipe's shape: numbers from the context, its lines, no file."""
    return section(["## Toy section\n", f"{len(ctx.cases)} cases."])


def test_a_writer_runs_through_run_writers_on_its_own():
    outputs, seconds = run_writers(SimpleNamespace(cases=("a", "b")),
                                   (ReportSection("toy", write_toy_section),))
    assert (outputs["toy"].lines, set(seconds)) == (("## Toy section\n", "2 cases."), {"toy"})


def test_every_report_section_is_one_entry_with_a_distinct_key():
    keys = [w.key for w in WRITERS]
    assert all(isinstance(w, ReportSection) for w in WRITERS) and len(set(keys)) == len(keys)


# ------------------------------------------------------------------ a study
def _study_spec():
    (text,) = _page_blocks("toml")
    return parse_sweep(text)


def test_the_pages_sweep_file_parses_to_its_two_points():
    spec = _study_spec()
    assert (spec.controllers, [p["bandwidth_factor"] for p in design_points(spec)]) == (
        ("indi", "ndi_ndo"), [0.5, 1.0])


def test_a_reduction_of_the_sweeps_layout_is_a_paired_ratio():
    # the Dataset of the page's sweep, built by hand: 2 points, 1 case, 2 laws, 2 reps
    spec = _study_spec()
    rms_p = np.array([[[[1.0, 3.0], [4.0, 4.0]]], [[[2.0, 2.0], [1.0, np.nan]]]])
    ds = xr.Dataset({"rms_p": (("point", "case", "controller", "rep"), rms_p)},
                    coords={"point": [0, 1], "case": list(spec.cases),
                            "controller": list(spec.controllers), "rep": [0, 1]})
    ratio = paired_ratio(ds, "rms_p", "ndi_ndo", spec.reference)
    # point 0: mean(4, 4) / mean(1, 3); point 1: only rep 0 has both, 1 / 2
    np.testing.assert_array_equal(ratio.values, [[2.0], [0.5]])
