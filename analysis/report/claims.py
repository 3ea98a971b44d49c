"""The paper's claims in the report: their table, ``data/claims.csv`` and the verdict grid."""

from __future__ import annotations

import math
from typing import Mapping, Sequence

from ..claims import (DEFAULT_THRESHOLDS, HOLDS, NOT_EVALUATED, VERDICT_CODES, VERDICTS,
                      ClaimResult, ClaimThresholds, evaluate_claims)
from ..format import fixed, measured, measured_percent, number, scientific
from ..outputs import write_csv
from .context import ReportContext, SectionOutput, section

__all__ = ["CLAIMS_COLUMNS", "CLAIMS_ROW_COLUMNS", "claim_count_sentence", "claim_counts",
           "REALISATION_COUNTS", "difference_text", "ratio_text", "realisations_markdown",
           "verdicts_by_realisations",
           "claims_csv_rows", "claims_grid", "claims_markdown", "claims_rows", "effect_text",
           "reading_sentence", "t_cell", "verdict_cell", "write_claims"]

#: columns of ``claims_rows``
CLAIMS_ROW_COLUMNS = ("key", "statement", "source", "reading", "verdict", "verdict_code",
                      "effect", "ratio", "difference", "unit", "t", "evidence")
#: ``data/claims.csv``: the variant (``base`` or an ablation's key), then ``claims_rows``
CLAIMS_COLUMNS = ("variant", *CLAIMS_ROW_COLUMNS)


# ------------------------------------------------------------------ tables
def effect_text(effect: float) -> str:
    """A claim's relative effect as a signed percentage, as the claims table prints it
    (empty when not evaluated or when its reference is near zero)."""
    return "" if math.isnan(effect) else measured_percent(effect)


def ratio_text(result: ClaimResult) -> str:
    """The deciding ratio ``x1.23`` (empty when there is none, e.g. against rounding)."""
    return "" if math.isnan(result.ratio) else f"x{number(result.ratio, 3)}"


def difference_text(result: ClaimResult) -> str:
    """The deciding difference in the metric's unit, signed (empty when there is none)."""
    if math.isnan(result.difference):
        return ""
    return measured(result.difference, 3, signed=True) + (f" {result.unit}" if result.unit
                                                            else "")


def t_cell(t: float) -> str:
    """A claim's t statistic as the claims table prints it: ``exact`` for a zero standard
    error, empty when there is none."""
    if math.isnan(t):
        return ""
    return "exact" if math.isinf(t) else fixed(t, 2, signed=True)


def claims_markdown(results: Sequence[ClaimResult]) -> str:
    """The claims as a Markdown table: claim, paper, reading, verdict, effect, t, numbers."""
    def cell(text: str) -> str:
        return text.replace("|", "\\|")
    lines = ["| # | claim (paraphrased) | paper | reading | verdict | ratio | difference | "
             "effect | t | deciding numbers |", "|---|---|---|---|---|---|---|---|---|---|"]
    for i, r in enumerate(results, 1):
        mark = f"**{r.verdict}**" if r.verdict != NOT_EVALUATED else r.verdict
        lines.append(f"| {i} | {cell(r.statement)} (`{r.key}`) | {cell(r.source)} | "
                     f"{cell(r.reading)} | {mark} | {ratio_text(r)} | {difference_text(r)} | "
                     f"{effect_text(r.effect)} | "
                     f"{t_cell(r.t)} | {cell(r.evidence)} |")
    return "\n".join(lines)


def claims_rows(results: Sequence[ClaimResult]) -> list[dict]:
    """The claims as plain rows (``CLAIMS_ROW_COLUMNS``; effect and t as floats) for CSV."""
    return [{"key": r.key, "statement": r.statement, "source": r.source,
             "reading": r.reading, "verdict": r.verdict,
             "verdict_code": VERDICT_CODES[r.verdict], "effect": float(r.effect),
             "ratio": float(r.ratio), "difference": float(r.difference), "unit": r.unit,
             "t": float(r.t), "evidence": r.evidence} for r in results]


def verdict_cell(result: ClaimResult) -> str:
    """``verdict, ratio`` of one claim (else its difference in units; the verdict alone
    when it has neither)."""
    size = ratio_text(result) or difference_text(result)
    return result.verdict + (f", {size}" if size else "")


def claim_counts(claims: Sequence[ClaimResult]) -> dict[str, int]:
    """How many claims got each verdict (``VERDICTS`` order, zeros kept) and ``total``."""
    counts = {v: sum(r.verdict == v for r in claims) for v in VERDICTS}
    return {**counts, "total": len(claims)}


def claim_count_sentence(claims: Sequence[ClaimResult]) -> str:
    """``**7 of 20 checked claims of the paper hold** in this run; the other verdicts: ...``
    with every verdict other than ``holds`` that some claim got and its count."""
    n = claim_counts(claims)
    others = [f"{v} {n[v]}" for v in VERDICTS if v != HOLDS and n[v]]
    return (f"**{n[HOLDS]} of {n['total']} checked claims of the paper hold** in this run"
            + (f"; the other verdicts: {', '.join(others)}" if others else ""))


# ------------------------------------------------------------------ tables
def claims_grid(base: Sequence[ClaimResult],
                variants: Mapping[str, Sequence[ClaimResult]]) -> str:
    """Verdict and effect of every claim under the base settings and each ablation; a
    verdict that differs from the base's is marked ``(changed)``."""
    keys = list(variants)
    lines = ["| # | claim | base | " + " | ".join(keys) + " |",
             "|---|---|---|" + "---|" * len(keys)]
    for i, b in enumerate(base):
        cells = []
        for k in keys:
            v = variants[k][i]
            cells.append(verdict_cell(v) + (" (changed)" if v.verdict != b.verdict else ""))
        lines.append(f"| {i + 1} | `{b.key}` | {verdict_cell(b)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def claims_csv_rows(base: Sequence[ClaimResult],
                    variants: Mapping[str, Sequence[ClaimResult]]) -> list[dict]:
    """One row per (variant, claim), the base first, in ``CLAIMS_COLUMNS`` (plain numbers:
    ``verdict_code``, ``effect``, ``t``)."""
    return [{"variant": name, **row}
            for name, results in {"base": base, **variants}.items()
            for row in claims_rows(results)]


def reading_sentence(thresholds: ClaimThresholds = DEFAULT_THRESHOLDS) -> str:
    """How the verdicts are read, with the thresholds in force."""
    return ("Each claim shows the deciding ratio of the two means and their difference "
            "in the metric's unit; the effect is the relative difference of the means in the "
            "claimed direction, left empty when its reference is near zero (at the zero "
            f"floor {scientific(thresholds.zero_floor, 0)}, or smaller than the difference "
            f"over {number(thresholds.max_relative_effect)}), where a significant difference "
            "decides by its sign. A comparison with the deterministic nominal case (one "
            "realisation) is a one-sample test against its value. "
            "A claim holds when its effect is at least the practical threshold "
            f"{number(100 * thresholds.practical_threshold)} % and significant at "
            f"{number(100 * thresholds.confidence)} % confidence (two-sided Student t); it holds "
            "but is negligible when significant in the claimed direction but smaller; it is "
            "reversed when significant the other way by at least the threshold; otherwise "
            "it does not hold. A claim read as a bound (comparable, near zero, near "
            "nominal, substantial) holds when the confidence interval lies inside the "
            "bound and is reversed when it lies wholly outside. A claim over several cases "
            "or metrics takes the weakest verdict of its parts and the effect and t of the "
            "least favourable one.")


# ------------------------------------------------------------------ realisations
#: the numbers of realisations the claims are re-read at (the first n of the base's)
REALISATION_COUNTS = (5, 10, 20)


def verdicts_by_realisations(rows: Sequence[dict], counts: Sequence[int] = REALISATION_COUNTS,
                             duration: float | None = None) -> dict[int, list[ClaimResult]]:
    """The claims on the first ``n`` realisations of every case, for each ``n`` of ``counts``
    the rows reach (with common random numbers realisation r sees the same wind and noise
    whatever the number run, so these are the campaigns of n realisations)."""
    reps = [int(float(r["rep"])) for r in rows]
    most = max(reps, default=-1) + 1
    out = {}
    for n in counts:
        if n <= most:
            out[n] = evaluate_claims([r for r, k in zip(rows, reps) if k < n],
                                     duration=duration)
    return out


def realisations_markdown(by_n: Mapping[int, Sequence[ClaimResult]]) -> tuple[str, str]:
    """The verdict of every claim at each number of realisations, and the sentence that
    counts the claims whose verdict does not change."""
    ns = sorted(by_n)
    if not ns:
        return "", "No number of realisations to compare."
    first = by_n[ns[0]]
    lines = ["| # | claim | " + " | ".join(f"n = {n}" for n in ns) + " |",
             "|---|---|" + "---|" * len(ns)]
    steady = 0
    for i, r in enumerate(first):
        verdicts = [by_n[n][i].verdict for n in ns]
        steady += len(set(verdicts)) == 1
        lines.append(f"| {i + 1} | `{r.key}` | " + " | ".join(verdicts) + " |")
    changed = [f"`{r.key}`" for i, r in enumerate(first)
               if len({by_n[n][i].verdict for n in ns}) > 1]
    text = (f"{steady} of {len(first)} claims keep their verdict at "
            + ", ".join(str(n) for n in ns) + " realisations per stochastic case"
            + (f"; the verdict changes with the number for {', '.join(changed)}." if changed
               else "."))
    return "\n".join(lines), text


# ------------------------------------------------------------------ the section
def write_claims(ctx: ReportContext) -> SectionOutput:
    """``data/claims.csv`` (base and every ablation) and the claims table of the base."""
    claims_csv = write_csv(ctx.data / "claims.csv",
                           claims_csv_rows(ctx.claims, ctx.variant_claims), CLAIMS_COLUMNS)
    own = ctx.claim_number.get("orientation_ndo_lower_without_mismatch")
    L = ["## Claims\n",
         "Each claim is a paraphrase of a result stated in the paper, checked by "
         "`analysis.claims` against the runs' per-realisation metrics (`metrics.csv`). Both "
         "controllers of a realisation see the same wind and noise, so a comparison of the "
         "two in one case is paired over the realisations; a comparison across cases "
         "(other streams) is Welch's unpaired one; 't' is the deciding t statistic. "
         + reading_sentence() + " "
         + (f"Claim {own} reads the paper as comparing NDI+NDO with itself across cases "
            "(see the claim's reading). " if own else "")
         + f"File: [claims.csv]({ctx.rel(claims_csv)}).\n",
         claims_markdown(ctx.claims), ""]
    by_n = verdicts_by_realisations(ctx.base.rows, duration=ctx.settings.duration)
    if len(by_n) > 1:
        table, sentence = realisations_markdown(by_n)
        L += ["### Verdicts by number of realisations\n",
              "The claims re-read on the first n realisations of every case of the base "
              "campaign (realisation r sees the same wind and noise whatever the number run): "
              + sentence + " A number of realisations above the base's needs a campaign of "
              "its own (`--reps`).\n", table, ""]
    return section(L, [claims_csv])
