"""The analyses of the other modules (``write_section`` of each), included in the report.

Each module of ``SECTIONS`` that exists writes its own Markdown and figures under
``OUT/analyses``; the report demotes its headings and rebases its links. A module that is
missing or fails is named in the report, never fatal.
"""

from __future__ import annotations

import importlib
import inspect
import re
import time
import traceback
from pathlib import Path
from typing import Sequence

from indindo.blocks.parameters import Settings

from ..progress import Progress
from .context import ReportContext, SectionOutput, section

#: (module, title, file it writes) of the other analyses included when present
SECTIONS: tuple[tuple[str, str, str], ...] = (
    ("indindo.analysis.symbolic", "Nominal equivalence, symbolic", "equivalence.md"),
    ("indindo.analysis.frequency", "Observer vs filter in the frequency domain",
     "frequency.md"),
    ("indindo.analysis.linear", "Closed-loop linearisation", "linear.md"),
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
                   sections: Sequence[tuple[str, str, str]] = SECTIONS) -> list[dict]:
    """Run ``write_section`` of each analysis module that exists; never raise.

    Returns one dict per section: ``module, title, status ("included" | "missing" |
    "failed"), path, text, detail, seconds``.
    """
    out_dir = out / "analyses"
    results = []
    for module, title, filename in sections:
        t0 = time.perf_counter()
        entry = {"module": module, "title": title, "path": None, "text": "", "detail": ""}
        try:
            mod = importlib.import_module(module)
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
            L.append(f"From `{s['module']}.write_section` "
                     f"([{s['path'].name}]({ctx.rel(s['path'])})).\n")
            L.append(s["text"])
            L.append("")
        else:
            L.append(f"Not included: `{s['module']}` {s['status']}: {s['detail']}.\n")
    return section(L, files)
