"""The paper's claims in the report: their table, ``data/claims.csv``, the verdict grid and
the verdicts at 5, 10, 20 and 50 realisations (``data/claims_by_realisations.csv``; the
realisations beyond the base campaign's come from a campaign of the paper's pair,
``run_more_realisations``)."""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from indindo.diagrams.controllers import PAPER_CONTROLLERS
from indindo.diagrams.metrics import METRICS

from ..campaign.cases import CampaignCase
from ..campaign.run import CampaignResult, run_campaign
from ..claims import (DEFAULT_THRESHOLDS, HOLDS, NOT_EVALUATED, VERDICT_CODES, VERDICTS,
                      ClaimResult, ClaimThresholds, evaluate_claims)
from ..format import fixed, measured, measured_percent, number, scientific
from ..outputs import write_csv
from ..progress import Progress
from .context import RealisationRows, ReportContext, SectionOutput, section

__all__ = ["CLAIMS_COLUMNS", "CLAIMS_ROW_COLUMNS", "CLAIM_COLUMNS", "REALISATION_COLUMNS",
           "REALISATION_COUNTS", "RealisationRows", "claim_count_sentence", "claim_counts",
           "compare_rows", "difference_text", "inertia_variations", "ratio_text",
           "realisations_csv_rows", "realisations_markdown", "realisations_sentence",
           "run_more_realisations", "stochastic_reps", "verdicts_by_realisations",
           "claims_csv_rows", "claims_grid",
           "claims_markdown", "claims_rows", "effect_text", "reading_sentence", "t_cell",
           "verdict_cell", "write_claims"]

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
#: the numbers of realisations per stochastic case the claims are re-read at
REALISATION_COUNTS = (5, 10, 20, 50)
#: the values of a row the claims read: a campaign of more realisations must give the
#: base's realisations these values bit for bit
CLAIM_COLUMNS = ("diverged", *METRICS, "rms_dw")
#: ``data/claims_by_realisations.csv``
REALISATION_COLUMNS = ("realisations", "key", "verdict", "verdict_code", "effect", "ratio",
                       "difference", "unit", "t")


def _bits(x) -> bytes:
    return np.float64(float(x)).tobytes()


def compare_rows(base_rows: Sequence[dict], rows: Sequence[dict],
                 columns: Sequence[str] = CLAIM_COLUMNS) -> tuple[int, int]:
    """How many values of ``columns`` of the paper pair's ``base_rows`` were compared with
    the row of the same (case, controller, rep) in ``rows``, and how many differ bit for
    bit (a row ``rows`` lacks counts all its values as differing)."""
    ident = {(r["case"], r["controller"], int(float(r["rep"]))): r for r in rows}
    checked = differing = 0
    for r in base_rows:
        if r["controller"] not in PAPER_CONTROLLERS:
            continue
        other = ident.get((r["case"], r["controller"], int(float(r["rep"]))))
        for c in columns:
            if c not in r:
                continue
            checked += 1
            differing += other is None or c not in other or _bits(r[c]) != _bits(other[c])
    return checked, differing


def stochastic_reps(result: CampaignResult) -> int:
    """The smallest number of realisations of a stochastic case in ``result`` (0: none)."""
    reps = [result.case_reps.get(c.name, 0) for c in result.cases if not c.is_deterministic]
    return min(reps, default=0)


def run_more_realisations(cases: Sequence[CampaignCase], base: CampaignResult, *,
                          counts: Sequence[int] = REALISATION_COUNTS,
                          progress: Progress | None = None,
                          limits: Mapping | None = None) -> RealisationRows | None:
    """The paper pair at ``max(counts)`` realisations per stochastic case, on the base's
    cases, settings, seed and engine (None when the base reaches that number, has no
    stochastic case or ran on the slow control engine, where 50 realisations would take
    hours), checked against the base's realisations.

    With common random numbers (MODEL.md S11: realisation r of a case is seeded by the
    seed, the case's stream index and r) the base's realisations come out again bit for
    bit; the verdicts beyond the base read the base's rows and this campaign's further
    realisations (``RealisationRows.rows``).
    """
    base_reps = stochastic_reps(base)
    most = max(counts, default=0)
    if base_reps == 0 or most <= base_reps or base.engine != "fast":
        return None
    pair = tuple(PAPER_CONTROLLERS)
    campaign = run_campaign(cases, base.settings, controllers=pair, reference=pair[0],
                            reps=most, seed=base.seed, engine=base.engine, progress=progress,
                            **dict(limits or {}))
    checked, differing = compare_rows(base.rows, campaign.rows)
    return RealisationRows(campaign, base_reps, checked, differing)


def inertia_variations(cases: Sequence[CampaignCase]) -> dict[str, float]:
    """The inertia variation ``dJ`` of each case run, by name (``evaluate_claims``)."""
    return {cc.case.name: cc.case.inertia_variation for cc in cases}


def verdicts_by_realisations(rows: Sequence[dict], counts: Sequence[int] = REALISATION_COUNTS,
                             duration: float | None = None,
                             inertia: Mapping[str, float] | None = None
                             ) -> dict[int, list[ClaimResult]]:
    """The claims on the first ``n`` realisations of every case, for each ``n`` of ``counts``
    the rows reach (with common random numbers realisation r sees the same wind and noise
    whatever the number run, so these are the campaigns of n realisations); ``inertia``:
    each case's inertia variation (``evaluate_claims``' ``inertia_variations``)."""
    reps = [int(float(r["rep"])) for r in rows]
    most = max(reps, default=-1) + 1
    out = {}
    for n in counts:
        if n <= most:
            out[n] = evaluate_claims([r for r, k in zip(rows, reps) if k < n],
                                     duration=duration, inertia_variations=inertia)
    return out


def realisations_markdown(by_n: Mapping[int, Sequence[ClaimResult]], base_n: int | None = None
                          ) -> tuple[str, str]:
    """The verdict (and deciding ratio) of every claim at each number of realisations, a
    verdict other than at ``base_n`` (default the smallest number) marked ``(changed)``,
    and the sentence that counts the claims whose verdict does not change and names the
    others with their verdicts."""
    ns = sorted(by_n)
    if not ns:
        return "", "No number of realisations to compare."
    ref = base_n if base_n in by_n else ns[0]
    lines = ["| # | claim | " + " | ".join(f"n = {n}" for n in ns) + " |",
             "|---|---|" + "---|" * len(ns)]
    steady, changed = 0, []
    for i, r in enumerate(by_n[ref]):
        cells = [verdict_cell(by_n[n][i]) + (" (changed)" if by_n[n][i].verdict != r.verdict
                                             else "") for n in ns]
        lines.append(f"| {i + 1} | `{r.key}` | " + " | ".join(cells) + " |")
        if len({by_n[n][i].verdict for n in ns}) == 1:
            steady += 1
        else:
            changed.append(f"`{r.key}` (" + ", ".join(f"{by_n[n][i].verdict} at {n}"
                                                      for n in ns) + ")")
    text = (f"{steady} of {len(by_n[ref])} claims keep their verdict at "
            + ", ".join(str(n) for n in ns) + " realisations per stochastic case"
            + (f"; the verdict changes with the number for {'; '.join(changed)}." if changed
               else "."))
    return "\n".join(lines), text


def realisations_csv_rows(by_n: Mapping[int, Sequence[ClaimResult]]) -> list[dict]:
    """One row per (number of realisations, claim) in ``REALISATION_COLUMNS``."""
    return [{"realisations": n, **{k: row[k] for k in REALISATION_COLUMNS[1:]}}
            for n in sorted(by_n) for row in claims_rows(by_n[n])]


def realisations_sentence(more: RealisationRows | None, ns: Sequence[int]) -> str:
    """Where the realisations come from: the base campaign's, and those of the pair's
    campaign at more realisations with the result of its bitwise check."""
    head = ("The claims re-read on the first n realisations of every stochastic case, n = "
            + ", ".join(str(n) for n in ns) + " (realisation r sees the same wind and noise "
            "whatever the number run)")
    if more is None:
        return head + ": every one from the base campaign."
    last = more.campaign.case_reps and max(more.campaign.case_reps.values())
    check = (f"its first {more.base_reps} equal the base's bit for bit ({more.checked} values "
             "of the pair's rows compared)" if more.differing == 0 else
             f"its first {more.base_reps} differ from the base's in {more.differing} of "
             f"{more.checked} values of the pair's rows, so the columns above "
             f"{more.base_reps} join two campaigns that do not agree")
    return (head + f": realisations 0 to {more.base_reps - 1} are the base campaign's, "
            f"{more.base_reps} to {last - 1} come from a campaign of the paper's pair at "
            f"{last} realisations on the same cases, settings and seed; {check}.")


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
    more = ctx.more_realisations
    rows = ctx.base.rows if more is None else more.rows(ctx.base.rows)
    by_n = verdicts_by_realisations(rows, duration=ctx.settings.duration,
                                    inertia=inertia_variations(ctx.cases))
    files = [claims_csv]
    if len(by_n) > 1:
        base_n = stochastic_reps(ctx.base)
        ref = base_n if base_n in by_n else min(by_n)  # as realisations_markdown marks
        table, sentence = realisations_markdown(by_n, base_n)
        by_n_csv = write_csv(ctx.data / "claims_by_realisations.csv",
                             realisations_csv_rows(by_n), REALISATION_COLUMNS)
        files.append(by_n_csv)
        marked = (f"the base's {base_n} realisations" if ref == base_n else
                  f"{ref} realisations")
        fast_only = ("" if more is not None or ctx.base.engine == "fast" else
                     " The numbers above the base's are not read: the report runs further "
                     "realisations on the fast engine only.")
        L += ["### Verdicts by number of realisations\n",
              realisations_sentence(more, sorted(by_n)) + " " + sentence
              + f" A verdict other than at {marked} is marked (changed)." + fast_only
              + f" File: [claims_by_realisations.csv]({ctx.rel(by_n_csv)}).\n",
              table, ""]
    return section(L, files)
