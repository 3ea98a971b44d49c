"""The paper's claims in the report: their table, ``data/claims.csv`` and the verdict grid."""

from __future__ import annotations

from typing import Mapping, Sequence

from .campaign import write_csv
from .claims import ClaimResult, claims_markdown
from .report_context import ReportContext, SectionOutput, section

CLAIMS_COLUMNS = ("variant", "key", "verdict", "statement", "source", "evidence")


# ------------------------------------------------------------------ tables
def claims_grid(base: Sequence[ClaimResult],
                variants: Mapping[str, Sequence[ClaimResult]]) -> str:
    """Verdict of every claim under the base settings and each ablation."""
    keys = list(variants)
    lines = ["| # | claim | base | " + " | ".join(keys) + " |",
             "|---|---|---|" + "---|" * len(keys)]
    for i, b in enumerate(base):
        cells = []
        for k in keys:
            v = variants[k][i]
            cells.append(v.verdict + (" (changed)" if v.verdict != b.verdict else ""))
        lines.append(f"| {i + 1} | `{b.key}` | {b.verdict} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def claims_csv_rows(base: Sequence[ClaimResult],
                    variants: Mapping[str, Sequence[ClaimResult]]) -> list[dict]:
    """One row per (variant, claim), the base first, in ``CLAIMS_COLUMNS``."""
    rows = []
    for name, results in {"base": base, **variants}.items():
        for r in results:
            rows.append({"variant": name, "key": r.key, "verdict": r.verdict,
                         "statement": r.statement, "source": r.source, "evidence": r.evidence})
    return rows


# ------------------------------------------------------------------ the section
def write_claims(ctx: ReportContext) -> SectionOutput:
    """``data/claims.csv`` (base and every ablation) and the claims table of the base."""
    claims_csv = write_csv(ctx.data / "claims.csv",
                           claims_csv_rows(ctx.claims, ctx.variant_claims), CLAIMS_COLUMNS)
    own = ctx.claim_number.get("orientation_ndo_lower_without_mismatch")
    L = ["## Claims\n",
         "Each claim is a paraphrase of a result stated in the paper, checked by "
         "`analysis.claims` against the summary above. Where two means are compared, "
         "'s.e.' is the difference in units of its unpaired standard error over "
         "realisations (conservative: both controllers see the same wind and noise). "
         + (f"Claim {own} reads the paper as comparing NDI+NDO with itself across cases "
            "(see the claim's wording). " if own else "")
         + f"File: [claims.csv]({ctx.rel(claims_csv)}).\n",
         claims_markdown(ctx.claims), ""]
    return section(L, [claims_csv])
