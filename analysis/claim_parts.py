"""One part of a claim (``analysis.claims``): the verdicts, the thresholds they are read
with, the three readings of a part (a difference, ``comparable``, a bound) and the text of
its numbers.

A part's effect is relative to its reference unless the reference is near zero (at the
zero floor, or so small that the effect would pass ``max_relative_effect``): then it has
no relative effect and a significant difference decides by its sign. Beside the effect a
part keeps the ratio of its two means and their difference in the metric's unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Callable

from indindo.diagrams import registry

from .format import (ABSOLUTE_FLOOR, RELATIVE_FLOOR, below_floor, fixed, measured,
                     measured_difference, measured_percent, number, scientific)
from .statistics import Difference, ratio, relative_difference, student_t_critical

__all__ = ["ClaimThresholds", "DEFAULT_THRESHOLDS", "EQUIVALENCE_RELATIVE_TOLERANCE",
           "EQUIVALENCE_TOLERANCE", "FAILS", "HOLDS", "NEGLIGIBLE", "NOT_EVALUATED", "Part",
           "REVERSED", "STRENGTH", "UNITS", "VERDICTS", "VERDICT_CODES", "bound_part",
           "comparable_part", "difference_part", "law_label", "n_text", "not_below_part",
           "ratio_text", "record", "relative_effect", "signed_text", "stat_text", "t_text",
           "unit_of"]

HOLDS = "holds"
NEGLIGIBLE = "holds but negligible"
FAILS = "does not hold"
REVERSED = "reversed"
NOT_EVALUATED = "not evaluated"
VERDICTS = (HOLDS, NEGLIGIBLE, FAILS, REVERSED, NOT_EVALUATED)
#: verdict -> small integer (for arrays of verdicts)
VERDICT_CODES = {v: i for i, v in enumerate(VERDICTS)}
#: strength of a part's verdict: a multi-part claim takes its weakest part
STRENGTH = {REVERSED: 0, FAILS: 1, NEGLIGIBLE: 2, HOLDS: 3}

#: Nominal equivalence: RMS_dw below this counts as "machine precision". The two laws
#: agree to rounding (~1e-14 over 1e5 steps); 1e-10 leaves four decades for rounding
#: growth and is still ten decades below the smallest non-nominal RMS_dw (~0.3).
EQUIVALENCE_TOLERANCE = 1e-10
#: ... and the tracking metrics and energy of the two controllers agree to this relative
#: difference (rounding in sums over 1e5 steps stays near 1e-15).
EQUIVALENCE_RELATIVE_TOLERANCE = 1e-9




@dataclass(frozen=True)
class ClaimThresholds:
    """The numbers the verdicts are read with.

    Attributes
    ----------
    practical_threshold : smallest relative effect that matters (a difference claim
        holds from it; ``comparable`` means a relative difference below it).
    confidence : two-sided confidence level of the significance tests and intervals.
    equivalence_tolerance : nominal RMS_dw at most this [N, N m] is rounding.
    equivalence_relative_tolerance : nominal tracking metrics and energy of the two
        controllers agree to this relative difference.
    near_zero_fraction : INDI's steady-state orientation error is ``near zero`` in a case
        when it is at most this fraction of NDI+NDO's in the same case.
    near_zero_degrees : INDI's steady-state orientation error is ``near zero`` in a case
        when its RMS_R_ss is below ``sin`` of this angle [deg] (the absolute bound decides;
        the ratio to NDI+NDO's is shown beside it).
    zero_floor : a mean at most this (in the metric's unit) is zero to rounding.
    max_relative_effect : a relative effect larger than this (in magnitude) means the
        reference is near zero against the difference: the effect is then not relative
        (NaN) and the sign of a significant difference alone decides.
    substantial_fraction : the wrench difference is ``substantial`` when RMS_dw is at least
        this fraction of the RMS commanded wrench ``sqrt(E_w / T)`` (INDI's).
    """

    practical_threshold: float = 0.05
    confidence: float = 0.95
    equivalence_tolerance: float = EQUIVALENCE_TOLERANCE
    equivalence_relative_tolerance: float = EQUIVALENCE_RELATIVE_TOLERANCE
    near_zero_fraction: float = 0.2
    near_zero_degrees: float = 1.0
    zero_floor: float = 1e-10
    substantial_fraction: float = 0.1
    max_relative_effect: float = 100.0

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if (isinstance(value, bool) or not isinstance(value, (int, float))
                    or not math.isfinite(value)):
                raise ValueError(f"{f.name} must be a finite number, got {value!r}")
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"confidence must be in (0, 1), got {self.confidence!r}")
        for name in ("practical_threshold", "near_zero_fraction", "substantial_fraction",
                     "max_relative_effect"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("equivalence_tolerance", "equivalence_relative_tolerance", "zero_floor"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if not 0.0 < self.near_zero_degrees < 90.0:
            raise ValueError(f"near_zero_degrees must be in (0, 90), "
                             f"got {self.near_zero_degrees!r}")

    @property
    def near_zero_bound(self) -> float:
        """The near-zero bound on RMS_R_ss in the metric's unit: ``sin(near_zero_degrees)``."""
        return math.sin(math.radians(self.near_zero_degrees))

    def critical_t(self, dof: float) -> float:
        """Two-sided Student-t critical value at ``confidence`` with ``dof`` degrees."""
        return student_t_critical(self.confidence, dof)


DEFAULT_THRESHOLDS = ClaimThresholds()

# ------------------------------------------------------------------- the parts
@dataclass(frozen=True)
class Part:
    """One part of a claim (a case, a metric): verdict, effect, t and text."""

    verdict: str
    effect: float
    t: float
    score: float   # lower = less favourable; the claim reports its lowest-scoring part
    text: str
    ratio: float = math.nan
    difference: float = math.nan
    unit: str = ""


#: the unit of each metric's difference
UNITS = {"rms_p": "m", "rms_p_ss": "m", "rms_R": "", "rms_R_ss": "", "energy": "N^2 s",
         "rms_dw": "N, N m"}


def unit_of(what: str) -> str:
    """The unit of a metric named in ``what`` (``gap_rms_p``, ``ndi_ndo.rms_R_ss``)."""
    for m in sorted(UNITS, key=len, reverse=True):
        if what.endswith(m):
            return UNITS[m]
    return ""


def relative_effect(diff: float, ref: float, th: ClaimThresholds) -> float:
    """``diff / |ref|``, or NaN when ``ref`` is near zero: at the zero floor, or so small
    against ``diff`` that the effect would pass ``max_relative_effect``."""
    if abs(ref) <= th.zero_floor or abs(diff) > th.max_relative_effect * abs(ref):
        return math.nan
    return relative_difference(diff, ref)


def law_label(controller: str) -> str:
    return registry.get(controller).label


def signed_text(x: float) -> str:
    """A difference in the evidence: signed, three decimals and an exponent."""
    return measured(x, 4, signed=True)


def t_text(st: Difference) -> str:
    t = st.t
    if math.isnan(t):
        return "t n/a (exact, no difference)"
    if math.isinf(t):
        return "t = exact (zero s.e.)"
    return f"t = {fixed(t, 2, signed=True)}"


def n_text(st: Difference) -> str:
    drop = f", {st.dropped} realisation(s) dropped (diverged or not finite)" if st.dropped else ""
    if st.kind == "paired":
        return f"n = {st.n_a}{drop}"
    if st.kind == "one-sample":
        return (f"n = {max(st.n_a, st.n_b)} against the single realisation, {fixed(st.dof, 0)} "
                f"dof{drop}")
    return f"n = {st.n_a} and {st.n_b}, {fixed(st.dof, 1)} dof{drop}"


def within_rounding(st: Difference) -> bool:
    """Whether the difference of ``st`` is rounding: at most ``ABSOLUTE_FLOOR`` or a
    relative ``RELATIVE_FLOOR`` of the larger mean (``analysis.format``), where two CPU
    kinds give different digits (and a zero on one is a t of some size on another)."""
    scale = max(abs(st.mean_a), abs(st.mean_b))
    return bool(abs(st.diff) <= max(ABSOLUTE_FLOOR, RELATIVE_FLOOR * scale))


def stat_text(label: str, name_a: str, name_b: str, st: Difference, effect: float,
               what: str = "effect") -> str:
    if math.isfinite(st.diff) and within_rounding(st):
        return (f"{label}: {name_a} {measured(st.mean_a)} vs {name_b} {measured(st.mean_b)}, "
                f"equal within rounding (difference at most {scientific(ABSOLUTE_FLOOR, 0)} "
                f"or a relative {scientific(RELATIVE_FLOOR, 0)}), {n_text(st)}")
    kind = {"paired": "paired difference", "one-sample": "one-sample difference"}.get(
        st.kind, "Welch (unpaired) difference")
    what_rel = what if what.startswith("relative") else "relative " + what
    rel = (f"{what} {measured_percent(effect)}" if math.isfinite(effect) else
           f"ratio {ratio_text(st.mean_a, st.mean_b)}, no {what_rel}: reference near zero")
    scale = max(abs(st.mean_a), abs(st.mean_b))
    return (f"{label}: {name_a} {measured(st.mean_a)} vs {name_b} {measured(st.mean_b)}, "
            f"{kind} {measured_difference(st.diff, scale)} ({rel}), {t_text(st)}, "
            f"{n_text(st)}")


def ratio_text(a: float, b: float) -> str:
    """``a / b`` as ``x1.23``; ``n/a`` when ``b`` is rounding (below ``ABSOLUTE_FLOOR``): no
    ratio to a near-zero denominator."""
    if abs(a) < ABSOLUTE_FLOOR and abs(b) < ABSOLUTE_FLOOR:
        return f"n/a (both {below_floor(ABSOLUTE_FLOOR)}, rounding)"
    if abs(b) < ABSOLUTE_FLOOR:
        return f"n/a (reference {below_floor(ABSOLUTE_FLOOR)}, rounding)"
    r = ratio(a, b)
    return "n/a" if math.isnan(r) else f"x{number(r, 3)}"


def record(values: dict, prefix: str, st: Difference, effect: float) -> None:
    values.update({f"{prefix}.mean_a": st.mean_a, f"{prefix}.mean_b": st.mean_b,
                   f"{prefix}.diff": st.diff, f"{prefix}.se": st.se, f"{prefix}.t": st.t,
                   f"{prefix}.n": float(min(st.n_a, st.n_b)),
                   f"{prefix}.dropped": float(st.dropped), f"{prefix}.effect": effect})


def difference_part(st: Difference, ref: float, th: ClaimThresholds, text: Callable[[float], str],
                     unit: str = "") -> Part:
    """``st.diff`` > 0 is the claimed direction; the effect is relative to ``ref`` (NaN for
    a reference near zero: then a significant difference decides by its sign)."""
    effect = relative_effect(st.diff, ref, th)
    significant = st.significant(th.confidence)
    numbers = dict(ratio=ratio(st.mean_a, st.mean_b, th.zero_floor), difference=st.diff,
                   unit=unit)
    if math.isnan(effect):
        numbers["ratio"] = math.nan  # no ratio to a reference near zero either
        verdict = (HOLDS if significant and st.diff > 0 else
                   REVERSED if significant and st.diff < 0 else FAILS)
        score = math.copysign(math.inf, st.diff) if significant else 0.0
        return Part(verdict, effect, st.t, score, text(effect), **numbers)
    if significant and effect >= th.practical_threshold:
        verdict = HOLDS
    elif significant and effect > 0:
        verdict = NEGLIGIBLE
    elif significant and effect <= -th.practical_threshold:
        verdict = REVERSED
    else:
        verdict = FAILS
    return Part(verdict, effect, st.t, effect, text(effect), **numbers)


def comparable_part(st: Difference, ref: float, th: ClaimThresholds, text: Callable[[float], str],
                     unit: str = "") -> Part:
    """``comparable``: the interval of the relative difference inside +- the threshold (a
    reference near zero: comparable only when both sides are at the zero floor)."""
    tol = th.practical_threshold
    effect = relative_effect(st.diff, ref, th)
    numbers = dict(ratio=ratio(st.mean_a, st.mean_b, th.zero_floor), difference=st.diff,
                   unit=unit)
    if math.isnan(effect):
        zero = abs(st.mean_a) <= th.zero_floor and abs(st.mean_b) <= th.zero_floor
        return Part(HOLDS if zero else FAILS, effect, st.t, 0.0 if zero else -math.inf,
                     text(effect), **numbers)
    half = relative_difference(st.half_width(th.confidence), ref) if st.se > 0 else 0.0
    lo, hi = effect - half, effect + half
    if -tol < lo and hi < tol:
        verdict = HOLDS
    elif lo >= tol or hi <= -tol:
        verdict = REVERSED
    else:
        verdict = FAILS
    return Part(verdict, effect, st.t, -abs(effect) / tol, text(effect), **numbers)


def not_below_part(st: Difference, ref: float, th: ClaimThresholds, text: Callable[[float], str],
                   unit: str = "") -> Part:
    """``matches or is worse``: the interval of ``st.diff`` relative to ``ref`` lies above
    minus the threshold (the other side is not better by the threshold); reversed when it
    lies wholly below it. A reference near zero: the sign of a significant difference."""
    tol = th.practical_threshold
    effect = relative_effect(st.diff, ref, th)
    numbers = dict(ratio=ratio(st.mean_a, st.mean_b, th.zero_floor), difference=st.diff,
                   unit=unit)
    if math.isnan(effect):
        numbers["ratio"] = math.nan
        significant = st.significant(th.confidence)
        verdict = (HOLDS if st.diff >= 0 or (abs(st.mean_a) <= th.zero_floor
                                             and abs(st.mean_b) <= th.zero_floor)
                   else REVERSED if significant else FAILS)
        return Part(verdict, effect, st.t, 0.0 if verdict == HOLDS else -math.inf,
                    text(effect), **numbers)
    half = relative_difference(st.half_width(th.confidence), ref) if st.se > 0 else 0.0
    lo, hi = effect - half, effect + half
    verdict = HOLDS if lo > -tol else REVERSED if hi <= -tol else FAILS
    return Part(verdict, effect, st.t, effect / tol, text(effect), **numbers)


def bound_part(st: Difference, effect: float, score: float, th: ClaimThresholds, text: str,
                ratio: float = math.nan, difference: float = math.nan, unit: str = ""
                ) -> Part:
    """A bound that holds when ``st.diff`` > 0 (significantly), reversed when < 0."""
    significant = st.significant(th.confidence)
    verdict = (HOLDS if significant and st.diff > 0 else
               REVERSED if significant and st.diff < 0 else FAILS)
    return Part(verdict, effect, st.t, score, text, ratio, difference, unit)
