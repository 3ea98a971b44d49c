"""The paper's claims, checked against a campaign summary (MODEL.md S14 rows).

Each claim is a pure function of the summary rows (the mean, standard deviation and
number of realisations per case and controller), so a test can feed a summary in which
a claim is false. The claims are the paper's, about the paper's pair
(``PAPER_CONTROLLERS``: INDI, NDI+NDO): only the rows of those two controllers are read,
whatever other laws the campaign ran, so adding a law changes no verdict. The statements
are paraphrases of the paper's results; a claim's verdict is ``holds``, ``does not
hold``, or ``not evaluated`` when a case it needs is missing from the summary or its
numbers are not finite (e.g. a diverged case).

Where the paper compares two means, the evidence also gives the difference in units of
its (unpaired) standard error over the realisations, ``s.e. = sqrt(s1^2/n1 + s2^2/n2)``;
the runs use common random numbers, so the paired uncertainty is smaller still and this
figure is conservative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS

HOLDS, FAILS, NOT_EVALUATED = "holds", "does not hold", "not evaluated"
VERDICTS = (HOLDS, FAILS, NOT_EVALUATED)

#: Nominal equivalence: RMS_dw below this counts as "machine precision". The two laws
#: agree to rounding (~1e-14 over 1e5 steps); 1e-10 leaves four decades for rounding
#: growth and is still ten decades below the smallest non-nominal RMS_dw (~0.3).
EQUIVALENCE_TOLERANCE = 1e-10
#: ... and the tracking metrics and energy of the two controllers agree to this relative
#: difference (rounding in sums over 1e5 steps stays near 1e-15).
EQUIVALENCE_RELATIVE_TOLERANCE = 1e-9

MISMATCH_CASES = ("light_model", "heavy_model", "combined_stress")
NO_MISMATCH_CASES = ("nominal", "bad_sensors", "extreme_wind")
#: the paper's pair: INDI, and NDI+NDO (the paper's "worse" side in most claims)
INDI, NDO = PAPER_CONTROLLERS


@dataclass(frozen=True)
class ClaimResult:
    """One claim with its verdict and the numbers that decide it.

    Attributes
    ----------
    key : short identifier (stable across runs, used in tables and tests).
    statement : the claim, paraphrased from the paper.
    source : where the paper makes it (section / figure).
    verdict : ``holds``, ``does not hold`` or ``not evaluated``.
    evidence : the deciding numbers as text.
    values : the deciding numbers by name (for the ablation table and tests).
    """

    key: str
    statement: str
    source: str
    verdict: str
    evidence: str
    values: dict[str, float] = field(default_factory=dict)


class _Missing(LookupError):
    """A case, controller or metric a claim needs is not in the summary."""


class _Summary:
    """Look-up of the paper pair's summary rows by (case, controller)."""

    def __init__(self, rows: Sequence[dict]):
        self.rows = {(r["case"], r["controller"]): r for r in rows
                     if r["controller"] in PAPER_CONTROLLERS}

    def cases(self) -> list[str]:
        seen: list[str] = []
        for case, _ in self.rows:
            if case not in seen:
                seen.append(case)
        return seen

    def get(self, case: str, controller: str, metric: str) -> float:
        row = self.rows.get((case, controller))
        if row is None or metric not in row:
            raise _Missing(f"no {metric} for case {case!r}, controller {controller!r}")
        value = float(row[metric])
        if not math.isfinite(value):
            raise _Missing(f"{metric} of case {case!r}, controller {controller!r} is {value}")
        return value

    def stderr(self, case: str, controller: str, metric: str) -> float:
        """Standard error of the mean over realisations (0 for a single realisation)."""
        row = self.rows.get((case, controller), {})
        n = int(row.get("n_reps", 1) or 1) - int(row.get("n_diverged", 0) or 0)
        std = float(row.get(f"{metric}_std", 0.0) or 0.0)
        return std / math.sqrt(n) if n > 1 and math.isfinite(std) else 0.0


def _label(controller: str) -> str:
    return registry.get(controller).label


def _num(x: float) -> str:
    return f"{x:.4g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.3e}"


def _separation(s: _Summary, a: tuple[str, str], b: tuple[str, str], metric: str,
                diff: float) -> str:
    """`` (k s.e.)`` for a difference of two means, empty when both are single runs."""
    se = math.hypot(s.stderr(*a, metric), s.stderr(*b, metric))
    return f" ({diff / se:+.1f} s.e.)" if se > 0 else ""


def _compare_controllers(s: _Summary, cases: Sequence[str], metric: str, worse: str,
                         values: dict) -> tuple[bool, list[str]]:
    """For each case: is ``worse``'s metric above the other controller's of the pair?"""
    (better,) = (c for c in PAPER_CONTROLLERS if c != worse)
    ok, parts = True, []
    for case in cases:
        hi, lo = s.get(case, worse, metric), s.get(case, better, metric)
        values[f"{case}.{worse}.{metric}"] = hi
        values[f"{case}.{better}.{metric}"] = lo
        ok &= hi > lo
        rel = (hi - lo) / lo * 100 if lo else math.inf
        se = math.hypot(s.stderr(case, worse, metric), s.stderr(case, better, metric))
        sep = f", {(hi - lo) / se:+.1f} s.e." if se > 0 else ""
        parts.append(f"{case}: {_label(worse)} {_num(hi)} vs "
                     f"{_label(better)} {_num(lo)} ({rel:+.2f} %{sep})")
    return ok, parts


# ------------------------------------------------------------------- the claims
def _nominal_equivalence(s: _Summary, values: dict) -> tuple[bool, str]:
    dw = s.get("nominal", INDI, "rms_dw")
    values["nominal.rms_dw"] = dw
    rel = 0.0
    for metric in ("rms_p", "rms_p_ss", "energy"):
        a, b = s.get("nominal", INDI, metric), s.get("nominal", NDO, metric)
        rel = max(rel, abs(a - b) / max(abs(a), abs(b), 1e-300))
    values["nominal.max_rel_diff"] = rel
    ok = dw <= EQUIVALENCE_TOLERANCE and rel <= EQUIVALENCE_RELATIVE_TOLERANCE
    return ok, (f"nominal RMS_dw = {dw:.3e} (threshold {EQUIVALENCE_TOLERANCE:.0e}); largest "
                f"relative difference of RMS_p, RMS_p_ss, E_w between the controllers "
                f"{rel:.1e} (threshold {EQUIVALENCE_RELATIVE_TOLERANCE:.0e})")


def _controller_claim(cases: Sequence[str], metric: str, worse: str):
    def check(s: _Summary, values: dict) -> tuple[bool, str]:
        ok, parts = _compare_controllers(s, cases, metric, worse, values)
        return ok, "; ".join(parts)
    return check


def _largest_position_gap(s: _Summary, values: dict) -> tuple[bool, str]:
    gaps = {c: s.get(c, NDO, "rms_p") - s.get(c, INDI, "rms_p") for c in s.cases()}
    if "combined_stress" not in gaps:
        raise _Missing("no combined_stress case")
    top = max(gaps, key=gaps.get)
    values.update({f"{c}.gap_rms_p": g for c, g in gaps.items()})
    runner = max((c for c in gaps if c != "combined_stress"), key=gaps.get, default=None)
    text = (f"RMS_p({_label(NDO)}) - RMS_p({_label(INDI)}): "
            f"combined_stress {gaps['combined_stress']:+.3e} m"
            + (f", largest other case {runner} {gaps[runner]:+.3e} m" if runner else ""))
    return top == "combined_stress", text


def _light_worse_than_heavy(s: _Summary, values: dict) -> tuple[bool, str]:
    light, heavy = s.get("light_model", NDO, "rms_R"), s.get("heavy_model", NDO, "rms_R")
    values.update({f"light_model.{NDO}.rms_R": light, f"heavy_model.{NDO}.rms_R": heavy})
    sep = _separation(s, ("light_model", NDO), ("heavy_model", NDO), "rms_R", light - heavy)
    return light > heavy, (f"{_label(NDO)} RMS_R: light_model {_num(light)} vs heavy_model "
                           f"{_num(heavy)} (difference {light - heavy:+.3e}{sep})")


def _ndo_lower_without_mismatch(s: _Summary, values: dict) -> tuple[bool, str]:
    without = {c: s.get(c, NDO, "rms_R") for c in NO_MISMATCH_CASES}
    with_ = {c: s.get(c, NDO, "rms_R") for c in MISMATCH_CASES}
    values.update({f"{c}.{NDO}.rms_R": v for c, v in {**without, **with_}.items()})
    hi = max(without, key=without.get)
    lo = min(with_, key=with_.get)
    return without[hi] < with_[lo], (
        f"largest {_label(NDO)} RMS_R without mismatch: {hi} {_num(without[hi])}; "
        f"smallest with "
        f"mismatch: {lo} {_num(with_[lo])}")


def _extreme_wind_largest_dw(s: _Summary, values: dict) -> tuple[bool, str]:
    dw = {c: s.get(c, INDI, "rms_dw") for c in s.cases()}
    if "extreme_wind" not in dw:
        raise _Missing("no extreme_wind case")
    values.update({f"{c}.rms_dw": v for c, v in dw.items()})
    runner = max((c for c in dw if c != "extreme_wind"), key=dw.get, default=None)
    top = max(dw, key=dw.get)
    return top == "extreme_wind", (
        f"RMS_dw: extreme_wind {_num(dw['extreme_wind'])}"
        + (f", largest other case {runner} {_num(dw[runner])}" if runner else ""))


def _all_stable(s: _Summary, values: dict) -> tuple[bool, str]:
    if not s.rows:
        raise _Missing("empty summary")
    n_runs = sum(int(r.get("n_reps", 0)) for r in s.rows.values())
    n_div = sum(int(r.get("n_diverged", 0)) for r in s.rows.values())
    bad = sorted({f"{c}/{k}" for (c, k), r in s.rows.items() if int(r.get("n_diverged", 0))})
    values.update({"n_runs": float(n_runs), "n_diverged": float(n_div)})
    return n_div == 0, (f"{n_div} of {n_runs} runs diverged"
                        + (f" ({', '.join(bad)})" if bad else ""))


#: (key, paraphrased statement, where in the paper, check)
CLAIMS: tuple[tuple[str, str, str, Callable[[_Summary, dict], tuple[bool, str]]], ...] = (
    ("nominal_equivalence",
     "Without mismatch, wind or noise the two laws command the same wrench up to rounding.",
     "Sec. II, Sec. V-D, Fig. 6", _nominal_equivalence),
    ("position_worse_mismatch",
     "With the light and the heavy model, NDI+NDO tracks position worse than INDI "
     "(full horizon).", "Sec. V-B, Fig. 4", _controller_claim(
         ("light_model", "heavy_model"), "rms_p", NDO)),
    ("position_worse_mismatch_ss",
     "With the light and the heavy model, NDI+NDO keeps a larger steady-state position error.",
     "Sec. V-C, Fig. 5", _controller_claim(("light_model", "heavy_model"), "rms_p_ss", NDO)),
    ("largest_position_gap_combined",
     "The position gap between the controllers is largest in combined stress.",
     "Sec. V-B, Fig. 4", _largest_position_gap),
    ("orientation_indi_lower",
     "INDI has the lower orientation error with the light model, the heavy model and "
     "under combined stress (full horizon).", "Sec. V-B, Fig. 4", _controller_claim(
         MISMATCH_CASES, "rms_R", NDO)),
    ("orientation_indi_lower_ss",
     "The same holds at steady state.", "Sec. V-C, Fig. 5",
     _controller_claim(MISMATCH_CASES, "rms_R_ss", NDO)),
    ("orientation_light_worse_than_heavy",
     "For NDI+NDO the light model degrades orientation more than the heavy model.",
     "Sec. V-B, Fig. 4", _light_worse_than_heavy),
    ("orientation_ndo_lower_without_mismatch",
     "Without model mismatch (nominal, bad sensors, extreme wind) the orientation error of "
     "NDI+NDO stays below its values in the mismatch cases.", "Sec. V-B, Fig. 4",
     _ndo_lower_without_mismatch),
    ("extreme_wind_largest_dw",
     "The wrench difference between the controllers is largest in extreme wind.",
     "Sec. V-D, Fig. 6", _extreme_wind_largest_dw),
    ("extreme_wind_ndo_energy",
     "In extreme wind NDI+NDO spends more wrench energy than INDI.", "Sec. V-E, Fig. 7",
     _controller_claim(("extreme_wind",), "energy", NDO)),
    ("all_stable", "Both controllers stay stable in every run.", "Sec. V-F", _all_stable),
)
CLAIM_KEYS = tuple(c[0] for c in CLAIMS)


def evaluate_claims(summary: Sequence[dict]) -> list[ClaimResult]:
    """Check every claim of ``CLAIMS`` against summary rows.

    Parameters
    ----------
    summary : rows with keys ``case``, ``controller``, the S14 metrics, their ``*_std``,
        ``n_reps`` and ``n_diverged`` (``CampaignResult.summary`` or ``summary.csv``);
        rows of controllers outside ``PAPER_CONTROLLERS`` are ignored.

    Returns
    -------
    One ``ClaimResult`` per claim, in the order of ``CLAIMS``.
    """
    s = _Summary(summary)
    out = []
    for key, statement, source, check in CLAIMS:
        values: dict[str, float] = {}
        try:
            ok, evidence = check(s, values)
            verdict = HOLDS if ok else FAILS
        except _Missing as exc:
            verdict, evidence = NOT_EVALUATED, f"not evaluated: {exc}"
        out.append(ClaimResult(key, statement, source, verdict, evidence, values))
    return out


def claims_markdown(results: Sequence[ClaimResult]) -> str:
    """The claims as a Markdown table (claim, paper, verdict, deciding numbers)."""
    lines = ["| # | claim (paraphrased) | paper | verdict | deciding numbers |",
             "|---|---|---|---|---|"]
    for i, r in enumerate(results, 1):
        mark = {HOLDS: "**holds**", FAILS: "**does not hold**"}.get(r.verdict, r.verdict)
        lines.append(f"| {i} | {r.statement} (`{r.key}`) | {r.source} | {mark} | "
                     f"{r.evidence} |")
    return "\n".join(lines)
