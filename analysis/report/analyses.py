"""The analyses' sections (``write_section`` of each writer), included in the report.

Each entry of ``SECTIONS`` names an analysis (``analysis.symbolic``, ``analysis.frequency``,
``analysis.linear``) and the report module that writes its section (``report.equivalence``,
``report.frequency``, ``report.linear``), which writes its own Markdown under
``OUT/analyses``; the report demotes its headings and rebases its links. A section whose
writer cannot be imported (say, its analysis's package is missing) or fails is named in
the report, never fatal.
"""

from __future__ import annotations

import importlib
import inspect
import re
import time
import traceback
from pathlib import Path
from dataclasses import dataclass
from typing import Sequence

from indindo.blocks.parameters import Settings

from ..progress import Progress
from .context import ReportContext, SectionOutput, section

__all__ = ["SECTIONS", "AnalysisSection", "write_analyses", "write_sections"]


@dataclass(frozen=True)
class AnalysisSection:
    """An analysis in the report: the module that computes it, the module whose
    ``write_section(out_dir, ...)`` writes its section, the section's title and file."""

    analysis: str
    writer: str
    title: str
    filename: str


#: the analyses included in the report, in report order
SECTIONS: tuple[AnalysisSection, ...] = (
    AnalysisSection("indindo.analysis.symbolic", "indindo.analysis.report.equivalence",
                    "Nominal equivalence, symbolic", "equivalence.md"),
    AnalysisSection("indindo.analysis.frequency", "indindo.analysis.report.frequency",
                    "Observer vs filter in the frequency domain", "frequency.md"),
    AnalysisSection("indindo.analysis.linear", "indindo.analysis.report.linear",
                    "Closed-loop linearisation", "linear.md"),
)


def _include(md: str, prefix: str) -> str:
    """Demote headings one level and prefix relative links, for inclusion in report.md."""
    md = re.sub(r"^(#+)", lambda m: "#" + m.group(1), md, flags=re.M)

    def link(m: re.Match) -> str:
        target = m.group(2)
        if re.match(r"^([a-z]+:|/|#)", target):
            return m.group(0)
        return f"{m.group(1)}({prefix}/{target})"
    return re.sub(r"(!?\[[^\]]*\])\(([^)\s]+)\)", link, md)


def write_sections(out: Path, settings: Settings,
                   sections: Sequence[AnalysisSection] = SECTIONS) -> list[dict]:
    """Run the ``write_section`` of each section's writer that can be imported; never raise.

    Returns one dict per section: ``module`` (the analysis), ``writer``, ``title``,
    ``status`` ("included" | "missing" | "failed"), ``path``, ``text``, ``detail``,
    ``seconds``.
    """
    out_dir = out / "analyses"
    results = []
    for s in sections:
        t0 = time.perf_counter()
        filename = s.filename
        entry = {"module": s.analysis, "writer": s.writer, "title": s.title, "path": None,
                 "text": "", "detail": ""}
        try:
            mod = importlib.import_module(s.writer)
        except ImportError as exc:
            entry.update(status="missing", detail=f"module not available ({exc})")
        else:
            fn = getattr(mod, "write_section", None)
            if fn is None:
                entry.update(status="missing", detail="module has no write_section(out_dir)")
            else:
                try:
                    accepted = inspect.signature(fn).parameters
                    kwargs = {"settings": settings} if "settings" in accepted else {}
                    if "progress" in accepted:
                        kwargs["progress"] = Progress(f"report: {filename.removesuffix('.md')}")
                    path = Path(fn(out_dir, **kwargs))
                    entry.update(status="included", path=path,
                                 text=_include(path.read_text(), "analyses"))
                except Exception as exc:  # another module's bug must not sink the report
                    entry.update(status="failed", detail=f"{type(exc).__name__}: {exc}")
                    traceback.print_exc()
        entry["seconds"] = time.perf_counter() - t0
        results.append(entry)
    return results


def write_analyses(ctx: ReportContext) -> SectionOutput:
    """The section of every other module's analysis (run before, ``ctx.analyses``)."""
    L = ["## Analyses of the other modules\n"]
    files = []
    for s in ctx.analyses:
        L.append(f"### {s['title']}\n")
        if s["status"] == "included":
            files.append(s["path"])
            L.append(f"From `{s['writer']}.write_section` "
                     f"([{s['path'].name}]({ctx.rel(s['path'])})).\n")
            L.append(s["text"])
            L.append("")
        else:
            L.append(f"Not included: `{s['writer']}` {s['status']}: {s['detail']}.\n")
    return section(L, files)
