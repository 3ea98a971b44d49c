"""The findings at the top of the report: ``analysis.findings`` over the report's results.

``finding_inputs`` gathers what the rules read from the ``ReportContext`` (the summaries,
the claims, the ablations, the feasibility table, the laws and the verdict study's
points); ``write_findings`` prints each finding with its evidence, linked to the section
of the report whose table shows it, and what would change it. The section goes right
after the report's title (``report.build``).
"""

from __future__ import annotations

import math
import re

from indindo.diagrams import registry

from ..findings import Finding, FindingInputs, StudyPoints, compute_findings
from .context import ReportContext, SectionOutput, section
from .vehicle import vehicle_summary

__all__ = ["FINDINGS_HEADING", "SECTION_HEADINGS", "anchor", "finding_inputs",
           "findings_lines", "study_points", "write_findings"]

FINDINGS_HEADING = "## Findings"
#: the heading of each section a finding links to, by the key ``analysis.findings`` uses
SECTION_HEADINGS = {
    "summary": "Summary table (MODEL.md S14)",
    "claims": "Claims",
    "vehicle": "Could a real vehicle fly these cases?",
    "ablations": "Ablations: one modelling choice changed at a time",
    "laws": "Every registered law on the cases",
    "study_tradeoff": "Robustness-bandwidth trade-off",
    "study_verdicts": "What decides each verdict",
    "study_mismatch": "Mass x inertia mismatch map",
    "study_interaction": "Observer bandwidth x centre of pressure",
}


def anchor(heading: str) -> str:
    """The link anchor a Markdown renderer (GitHub's rule) gives a heading: lower case,
    punctuation other than ``-`` and ``_`` dropped, spaces as ``-``."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return "#" + text.replace(" ", "-")


def study_points(result) -> StudyPoints | None:
    """The verdict study's verdicts and per-point means as the findings read them."""
    if result is None:
        return None
    from ..claims import VERDICTS
    from ..studies.reductions import rep_mean

    table, ds = result.tables, result.dataset
    verdicts = {lab: {c: VERDICTS[int(table.codes[i, j])] for i, c in enumerate(table.claims)}
                for j, lab in enumerate(table.labels)}
    means: dict[str, dict] = {lab: {} for lab in table.labels}
    cases = [str(c) for c in ds["case"].values]
    controllers = [str(c) for c in ds["controller"].values]
    for metric in ("rms_R_ss", "rms_R", "rms_dw", "rms_p_ss"):
        if metric not in ds:
            continue
        for ctrl in controllers:
            values = rep_mean(ds, metric, ctrl).values  # (point, case)
            for j, lab in enumerate(table.labels):
                for i, case in enumerate(cases):
                    means[lab][(case, ctrl, metric)] = float(values[j, i])
    return StudyPoints(tuple(table.labels), verdicts, means,
                       int(getattr(result.size, "reps", 0)))


def _mismatch(result) -> dict[str, tuple[float, int]]:
    """Per metric of the mass x inertia map: the largest |relative difference| and the
    number of points with a finite one."""
    if result is None:
        return {}
    import numpy as np

    from .studies import MISMATCH_FLOOR

    out = {}
    for m, rel in result.tables.relative.items():
        diff = np.abs(np.asarray(result.tables.maps[m], dtype=float))
        rel = np.where(diff <= MISMATCH_FLOOR, 0.0, np.abs(np.asarray(rel, dtype=float)))
        ok = np.isfinite(rel)
        out[m] = (float(rel[ok].max()) if ok.any() else math.nan, int(ok.sum()))
    return out


def finding_inputs(ctx: ReportContext) -> FindingInputs:
    """What the findings' rules read, from the report's context."""
    vs = vehicle_summary(ctx.base.summary, ctx.controllers, ctx.settings.platform,
                         paper_model=ctx.settings.vehicle.is_paper_model)
    laws = {k: (registry.get(k).label, tuple(registry.get(k).reads)) for k in ctx.laws}
    return FindingInputs(
        summary=ctx.base.summary, claims=ctx.claims, settings=ctx.settings,
        cases=tuple(cc.case for cc in ctx.cases),
        variants={k: r.summary for k, r in ctx.variants.items()},
        variant_labels=dict(ctx.labels), variant_claims=dict(ctx.variant_claims),
        laws=laws, vehicle=vs, study=study_points(ctx.studies.get("verdicts")),
        mismatch=_mismatch(ctx.studies.get("mismatch")),
        tradeoff=tuple(ctx.studies["tradeoff"].tables.rows) if "tradeoff" in ctx.studies
        else ())


def findings_lines(findings: list[Finding], headings: dict[str, str] = SECTION_HEADINGS
                   ) -> list[str]:
    """The findings as a numbered Markdown list: title, text, evidence links, changes."""
    L = []
    for i, f in enumerate(findings, 1):
        seen, links = set(), []
        for e in f.evidence:
            target = anchor(headings[e.section]) if e.section in headings else ""
            links.append(f"[{e.what}]({target})" if target else e.what)
            seen.add(e.section)
        evidence = "; ".join(links) if links else "none"
        title = f.title if f.title.endswith(("?", ".")) else f.title + "."
        L.append(f"{i}. **{title}** {f.text} *Evidence:* {evidence}. "
                 f"*What would change it:* {f.changes}")
    return L


def write_findings(ctx: ReportContext) -> SectionOutput:
    """``## Findings``: every finding of ``analysis.findings`` on this run's results."""
    findings = compute_findings(finding_inputs(ctx))
    L = [f"{FINDINGS_HEADING}\n",
         "Each finding is computed by a rule of `analysis.findings` from this run's "
         "results; its evidence links the table it rests on.\n",
         *findings_lines(findings), ""]
    return section(L)
