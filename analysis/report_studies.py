"""The three sweep studies in the report (MODEL.md S17): one writer per study.

``build_report`` runs the studies once (``analysis.studies.run_studies`` on one Dask client,
or in this process for the quick preset) and keeps their results in
``ReportContext.studies``; each writer here hands its study's result to the section writer
of ``analysis.studies_report`` and returns its lines with the files it wrote (every file a
study section writes is linked from its text). With the studies off (``--studies none``)
the writers return no line.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Callable

from . import studies_report as R
from .report_context import ReportContext, SectionOutput, section

#: a Markdown link or image target that is a file of the report (no URL, no anchor)
_LINK = re.compile(r"\]\(([^)#\s]+)\)")


def linked_files(out: Path, lines: list[str]) -> list[Path]:
    """The files under ``out`` that ``lines`` link, in order of first mention."""
    targets = [t for line in lines for t in _LINK.findall(line) if "://" not in t]
    return [Path(out) / t for t in dict.fromkeys(targets)]


def _study_section(ctx: ReportContext, key: str,
                   write: Callable[[object, Path], list[str]]) -> SectionOutput:
    if key not in ctx.studies:
        return section([])
    lines = write(ctx.studies[key], ctx.out)
    return section(lines, linked_files(ctx.out, lines))


def write_study_tradeoff(ctx: ReportContext) -> SectionOutput:
    """The robustness-bandwidth trade-off (``studies_report.write_tradeoff_section``)."""
    return _study_section(ctx, "tradeoff", R.write_tradeoff_section)


def write_study_verdicts(ctx: ReportContext) -> SectionOutput:
    """What decides each verdict (``studies_report.write_verdict_section``)."""
    return _study_section(ctx, "verdicts", R.write_verdict_section)


def write_study_mismatch(ctx: ReportContext) -> SectionOutput:
    """The mass x inertia mismatch map (``studies_report.write_mismatch_section``)."""
    return _study_section(ctx, "mismatch", R.write_mismatch_section)
