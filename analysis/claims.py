"""The paper's claims, checked against a campaign's per-realisation rows (MODEL.md S14).

Each claim is a pure function of the rows of ``metrics.csv`` (``CampaignResult.rows``:
one row per case, controller and realisation ``rep``), so a test can feed rows in which
a claim is false. The claims are the paper's, about the paper's pair
(``PAPER_CONTROLLERS``: INDI, NDI+NDO): only the rows of those two controllers are read,
whatever other laws the campaign ran, so adding a law changes no verdict.

Statistics. Both controllers of a realisation see the same wind and noise (common random
numbers), so a comparison of the two controllers in one case is paired: the differences
``d_r = m_A,r - m_B,r`` over the realisations ``r`` both completed, with mean, standard
error ``s.d.(d) / sqrt(n)``, ``t = mean / s.e.`` and ``n - 1`` degrees of freedom. Two
cases run on different streams, so a comparison across cases is unpaired: Welch's
``t`` with the Welch-Satterthwaite degrees of freedom. A realisation that diverged (or
has a non-finite metric) drops out, from both sides of a pair; the evidence counts it.

Verdicts. A difference claim has a direction and an effect: the relative difference of
the means in the claimed direction (positive when the numbers go the claimed way). It
``holds`` when the effect is at least the practical threshold and significant (``|t|``
at least the two-sided Student-t critical value at ``confidence``; with a zero standard
error, e.g. one deterministic realisation, a non-zero difference is significant); it
``holds but negligible`` when significant in the claimed direction but smaller than the
threshold; it is ``reversed`` when significant the other way by at least the threshold;
otherwise it ``does not hold``. A claim that reads a bound (``comparable``, ``near zero``,
``near nominal``, ``substantial``) holds when the confidence interval lies inside the
allowed region, is ``reversed`` when the interval lies wholly outside it, and does not
hold otherwise. A claim over several parts (cases, metrics) takes the weakest verdict of
its parts (reversed < does not hold < holds but negligible < holds) and the effect and
``t`` of its least favourable part (for a difference claim the part with the smallest
effect); a part it needs that the rows lack makes it ``not evaluated``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Callable, Sequence

import numpy as np

from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS

from .format import fixed, general, number, percent, scientific
from .statistics import (Difference, paired_difference, relative_difference, student_t_critical,
                         welch_difference)

__all__ = ["CLAIMS", "CLAIM_KEYS", "DEFAULT_THRESHOLDS", "EQUIVALENCE_RELATIVE_TOLERANCE",
           "EQUIVALENCE_TOLERANCE", "FAILS", "HOLDS", "MISMATCH_CASES", "NEGLIGIBLE",
           "NOT_EVALUATED", "NO_MISMATCH_CASES", "REVERSED", "ROW_KEYS", "VERDICTS",
           "VERDICT_CODES", "ClaimResult", "ClaimThresholds", "evaluate_claims"]

HOLDS = "holds"
NEGLIGIBLE = "holds but negligible"
FAILS = "does not hold"
REVERSED = "reversed"
NOT_EVALUATED = "not evaluated"
VERDICTS = (HOLDS, NEGLIGIBLE, FAILS, REVERSED, NOT_EVALUATED)
#: verdict -> small integer (for arrays of verdicts)
VERDICT_CODES = {v: i for i, v in enumerate(VERDICTS)}
#: strength of a part's verdict: a multi-part claim takes its weakest part
_STRENGTH = {REVERSED: 0, FAILS: 1, NEGLIGIBLE: 2, HOLDS: 3}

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
    zero_floor : a mean at most this (in the metric's unit) is zero to rounding.
    substantial_fraction : the wrench difference is ``substantial`` when RMS_dw is at least
        this fraction of the RMS commanded wrench ``sqrt(E_w / T)`` (INDI's).
    """

    practical_threshold: float = 0.05
    confidence: float = 0.95
    equivalence_tolerance: float = EQUIVALENCE_TOLERANCE
    equivalence_relative_tolerance: float = EQUIVALENCE_RELATIVE_TOLERANCE
    near_zero_fraction: float = 0.2
    zero_floor: float = 1e-10
    substantial_fraction: float = 0.1

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if (isinstance(value, bool) or not isinstance(value, (int, float))
                    or not math.isfinite(value)):
                raise ValueError(f"{f.name} must be a finite number, got {value!r}")
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"confidence must be in (0, 1), got {self.confidence!r}")
        for name in ("practical_threshold", "near_zero_fraction", "substantial_fraction"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("equivalence_tolerance", "equivalence_relative_tolerance", "zero_floor"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")

    def critical_t(self, dof: float) -> float:
        """Two-sided Student-t critical value at ``confidence`` with ``dof`` degrees."""
        return student_t_critical(self.confidence, dof)


DEFAULT_THRESHOLDS = ClaimThresholds()


@dataclass(frozen=True)
class ClaimResult:
    """One claim with its verdict and the numbers that decide it.

    Attributes
    ----------
    key : short identifier (stable across runs, used in tables and tests).
    statement : the claim, paraphrased from the paper.
    source : where the paper makes it (section / figure).
    reading : one sentence: how the numbers are read.
    verdict : one of ``VERDICTS``.
    effect : the deciding part's effect (relative, see ``reading``); NaN when not evaluated.
    t : the deciding part's t statistic; NaN when not applicable (inf: exact difference).
    evidence : the deciding numbers as text, per part.
    values : the deciding numbers by name (for the ablation table and tests).
    """

    key: str
    statement: str
    source: str
    verdict: str
    evidence: str
    values: dict[str, float] = field(default_factory=dict)
    reading: str = ""
    effect: float = math.nan
    t: float = math.nan


class _Missing(LookupError):
    """A case, controller or metric a claim needs is not in the rows."""


# ------------------------------------------------------------------- the rows
def _flag(value) -> bool:
    if isinstance(value, str):
        return value.strip().lower() in ("1", "true", "1.0")
    return bool(value) and not (isinstance(value, float) and math.isnan(value))


class _Realisations:
    """The paper pair's per-realisation rows by (case, controller) and ``rep``."""

    def __init__(self, rows: Sequence[dict]):
        self.rows: dict[tuple[str, str], dict[int, dict]] = {}
        for row in rows:
            if row["controller"] in PAPER_CONTROLLERS:
                rep = int(float(row["rep"]))
                self.rows.setdefault((row["case"], row["controller"]), {})[rep] = row

    def cases(self) -> list[str]:
        seen: list[str] = []
        for case, _ in self.rows:
            if case not in seen:
                seen.append(case)
        return seen

    def value(self, row: dict, metric: str) -> float:
        if _flag(row.get("diverged", False)):
            return math.nan
        try:
            return float(row[metric])
        except (TypeError, ValueError):
            return math.nan

    def series(self, case: str, controller: str, metric: str) -> dict[int, float]:
        """rep -> value (NaN for a diverged realisation or a non-finite value)."""
        reps = self.rows.get((case, controller))
        if not reps:
            raise _Missing(f"no rows for case {case!r}, controller {controller!r}")
        if not any(metric in r for r in reps.values()):
            raise _Missing(f"no {metric} for case {case!r}, controller {controller!r}")
        return {rep: self.value(r, metric) for rep, r in sorted(reps.items())}

    def finite(self, case: str, controller: str, metric: str) -> tuple[np.ndarray, int]:
        """The finite values over the realisations and how many were left out."""
        s = self.series(case, controller, metric)
        v = np.array([x for x in s.values() if math.isfinite(x)])
        if v.size == 0:
            raise _Missing(f"{metric} of case {case!r}, controller {controller!r} is not "
                           f"finite in any realisation")
        return v, len(s) - v.size

    def pairs(self, case: str, metric: str, a: str = NDO, b: str = INDI
              ) -> tuple[np.ndarray, np.ndarray, int]:
        """Values of ``a`` and ``b`` over the realisations both completed, paired by rep."""
        sa, sb = self.series(case, a, metric), self.series(case, b, metric)
        reps = sorted(set(sa) | set(sb))
        both = [r for r in reps if math.isfinite(sa.get(r, math.nan))
                and math.isfinite(sb.get(r, math.nan))]
        if not both:
            raise _Missing(f"no realisation of case {case!r} with a finite {metric} for "
                           f"both {a!r} and {b!r}")
        return (np.array([sa[r] for r in both]), np.array([sb[r] for r in both]),
                len(reps) - len(both))

    def paired(self, case: str, metric: str, a: str = NDO, b: str = INDI) -> Difference:
        return paired_difference(*self.pairs(case, metric, a, b))

    def gaps(self, case: str, metric: str) -> tuple[np.ndarray, int]:
        """Per-realisation paired gaps m_NDO - m_INDI of a case."""
        a, b, dropped = self.pairs(case, metric)
        return a - b, dropped


# ------------------------------------------------------------------- the parts
@dataclass(frozen=True)
class _Part:
    """One part of a claim (a case, a metric): verdict, effect, t and text."""

    verdict: str
    effect: float
    t: float
    score: float   # lower = less favourable; the claim reports its lowest-scoring part
    text: str


def _label(controller: str) -> str:
    return registry.get(controller).label


def _signed(x: float) -> str:
    """A difference in the evidence: signed, three decimals and an exponent."""
    return scientific(x, 3, signed=True)


def _t_text(st: Difference) -> str:
    t = st.t
    if math.isnan(t):
        return "t n/a (exact, no difference)"
    if math.isinf(t):
        return "t = exact (zero s.e.)"
    return f"t = {fixed(t, 2, signed=True)}"


def _n_text(st: Difference) -> str:
    drop = f", {st.dropped} realisation(s) dropped (diverged or not finite)" if st.dropped else ""
    if st.kind == "paired":
        return f"n = {st.n_a}{drop}"
    return f"n = {st.n_a} and {st.n_b}, {fixed(st.dof, 1)} dof{drop}"


def _stat_text(label: str, name_a: str, name_b: str, st: Difference, effect: float,
               what: str = "effect") -> str:
    kind = "paired difference" if st.kind == "paired" else "Welch (unpaired) difference"
    return (f"{label}: {name_a} {number(st.mean_a)} vs {name_b} {number(st.mean_b)}, {kind} "
            f"{_signed(st.diff)} ({what} {percent(effect)}), {_t_text(st)}, {_n_text(st)}")


def _record(values: dict, prefix: str, st: Difference, effect: float) -> None:
    values.update({f"{prefix}.mean_a": st.mean_a, f"{prefix}.mean_b": st.mean_b,
                   f"{prefix}.diff": st.diff, f"{prefix}.se": st.se, f"{prefix}.t": st.t,
                   f"{prefix}.n": float(min(st.n_a, st.n_b)),
                   f"{prefix}.dropped": float(st.dropped), f"{prefix}.effect": effect})


def _difference_part(st: Difference, ref: float, th: ClaimThresholds, text: Callable[[float], str]
                     ) -> _Part:
    """``st.diff`` > 0 is the claimed direction; the effect is relative to ``ref``."""
    effect = relative_difference(st.diff, ref)
    significant = st.significant(th.confidence)
    if significant and effect >= th.practical_threshold:
        verdict = HOLDS
    elif significant and effect > 0:
        verdict = NEGLIGIBLE
    elif significant and effect <= -th.practical_threshold:
        verdict = REVERSED
    else:
        verdict = FAILS
    return _Part(verdict, effect, st.t, effect, text(effect))


def _comparable_part(st: Difference, ref: float, th: ClaimThresholds, text: Callable[[float], str]
                     ) -> _Part:
    """``comparable``: the interval of the relative difference inside +- the threshold."""
    tol = th.practical_threshold
    effect = relative_difference(st.diff, ref)
    half = relative_difference(st.half_width(th.confidence), ref) if st.se > 0 else 0.0
    lo, hi = effect - half, effect + half
    if -tol < lo and hi < tol:
        verdict = HOLDS
    elif lo >= tol or hi <= -tol:
        verdict = REVERSED
    else:
        verdict = FAILS
    return _Part(verdict, effect, st.t, -abs(effect) / tol, text(effect))


def _bound_part(st: Difference, effect: float, score: float, th: ClaimThresholds, text: str
                ) -> _Part:
    """A bound that holds when ``st.diff`` > 0 (significantly), reversed when < 0."""
    significant = st.significant(th.confidence)
    verdict = (HOLDS if significant and st.diff > 0 else
               REVERSED if significant and st.diff < 0 else FAILS)
    return _Part(verdict, effect, st.t, score, text)


# ------------------------------------------------------------------- the readings
_Check = Callable[[_Realisations, ClaimThresholds, dict, "float | None"], list[_Part]]


def _controller_claim(cases: Sequence[str], metric: str) -> _Check:
    """NDI+NDO's ``metric`` above INDI's in each case (paired, relative to INDI)."""
    def check(s, th, values, _duration):
        parts = []
        for case in cases:
            st = s.paired(case, metric)
            values[f"{case}.{NDO}.{metric}"] = st.mean_a
            values[f"{case}.{INDI}.{metric}"] = st.mean_b
            part = _difference_part(st, st.mean_b, th, lambda e, c=case, st=st: _stat_text(
                c, _label(NDO), _label(INDI), st, e))
            _record(values, f"{case}.{metric}", st, part.effect)
            parts.append(part)
        return parts
    return check


def _comparable_claim(cases: Sequence[str], metric: str) -> _Check:
    """The two controllers' ``metric`` comparable in each case (paired, relative to INDI)."""
    def check(s, th, values, _duration):
        parts = []
        for case in cases:
            st = s.paired(case, metric)
            part = _comparable_part(st, st.mean_b, th, lambda e, c=case, st=st: _stat_text(
                c, _label(NDO), _label(INDI), st, e, "relative difference"))
            _record(values, f"{case}.{metric}", st, part.effect)
            parts.append(part)
        return parts
    return check


def _nominal_equivalence(s, th, values, _duration):
    dw, dropped = s.finite("nominal", INDI, "rms_dw")
    worst_dw = float(dw.max())
    values["nominal.rms_dw"] = worst_dw
    rel = 0.0
    for metric in ("rms_p", "rms_p_ss", "energy"):
        st = s.paired("nominal", metric)
        rel = max(rel, abs(st.diff) / max(abs(st.mean_a), abs(st.mean_b), 1e-300))
    values["nominal.max_rel_diff"] = rel
    ok = worst_dw <= th.equivalence_tolerance and rel <= th.equivalence_relative_tolerance
    drop = f", {dropped} realisation(s) dropped" if dropped else ""
    text = (f"largest nominal RMS_dw over {dw.size} realisation(s) {scientific(worst_dw, 3)} "
            f"(tolerance {scientific(th.equivalence_tolerance, 0)}); largest relative difference "
            f"of the paired means of RMS_p, RMS_p_ss, E_w {scientific(rel, 1)} (tolerance "
            f"{scientific(th.equivalence_relative_tolerance, 0)}){drop}")
    return [_Part(HOLDS if ok else FAILS, rel, math.nan, -rel, text)]


def _largest_part(samples: dict[str, tuple[np.ndarray, int]], top: str, what: str,
                  th: ClaimThresholds, values: dict, exclude: Sequence[str] = (),
                  name: str = "") -> _Part:
    """``top``'s mean above the largest other case's (Welch, relative to the runner-up)."""
    if top not in samples:
        raise _Missing(f"no {top} case")
    others = {c: v for c, v in samples.items() if c != top and c not in exclude}
    if not others:
        raise _Missing(f"no case to compare {top} with")
    runner = max(others, key=lambda c: float(others[c][0].mean()))
    (x, dx), (y, dy) = samples[top], others[runner]
    st = welch_difference(x, y, dx + dy)
    values.update({f"{c}.{what}": float(v.mean()) for c, (v, _) in samples.items()})
    _record(values, f"{top}_vs_{runner}.{what}", st, relative_difference(st.diff, st.mean_b))
    return _difference_part(st, st.mean_b, th, lambda e: _stat_text(
        name or what, top, f"runner-up {runner}", st, e, "margin"))


def _largest_gap(metric: str, top: str):
    def check(s, th, values, _duration):
        samples = {}
        for case in s.cases():
            try:
                samples[case] = s.gaps(case, metric)
            except _Missing:
                continue
        return [_largest_part(samples, top, f"gap_{metric}", th, values,
                              name=f"gap {metric}({_label(NDO)}) - {metric}({_label(INDI)})")]
    return check


def _extreme_wind_largest_dw(s, th, values, _duration):
    samples = {}
    for case in s.cases():
        try:
            samples[case] = s.finite(case, INDI, "rms_dw")
        except _Missing:
            continue
    return [_largest_part(samples, "extreme_wind", "rms_dw", th, values, name="RMS_dw")]


def _ndo_peaks(metric: str, tops: Sequence[str] = ("light_model", "combined_stress")) -> _Check:
    """Each of ``tops`` above NDI+NDO's largest other case (Welch)."""
    def check(s, th, values, _duration):
        samples = {}
        for case in s.cases():
            try:
                samples[case] = s.finite(case, NDO, metric)
            except _Missing:
                continue
        return [_largest_part(samples, top, f"{NDO}.{metric}", th, values,
                              exclude=[t for t in tops if t != top],
                              name=f"{_label(NDO)} {metric}") for top in tops]
    return check


def _largest_bar(metric: str, top: str) -> _Check:
    """``top``'s tallest bar of the pair above the tallest bar of every other case (Welch)."""
    def check(s, th, values, _duration):
        samples, names = {}, {}
        for case in s.cases():
            best = None
            for ctrl in PAPER_CONTROLLERS:
                try:
                    v = s.finite(case, ctrl, metric)
                except _Missing:
                    continue
                if best is None or v[0].mean() > best[0].mean():
                    best, names[case] = v, ctrl
            if best is not None:
                samples[case] = best
        part = _largest_part(samples, top, f"tallest.{metric}", th, values,
                             name=f"tallest bar of the pair, {metric}")
        values.update({f"{c}.tallest_is_{k}": 1.0 for c, k in names.items()})
        return [part]
    return check


def _light_worse_than_heavy(metric: str) -> _Check:
    def check(s, th, values, _duration):
        (x, dx), (y, dy) = s.finite("light_model", NDO, metric), s.finite("heavy_model", NDO,
                                                                          metric)
        st = welch_difference(x, y, dx + dy)
        values.update({f"light_model.{NDO}.{metric}": st.mean_a,
                       f"heavy_model.{NDO}.{metric}": st.mean_b})
        part = _difference_part(st, st.mean_b, th, lambda e: _stat_text(
            f"{_label(NDO)} {metric}", "light_model", "heavy_model", st, e))
        _record(values, f"light_vs_heavy.{metric}", st, part.effect)
        return [part]
    return check


def _ndo_lower_without_mismatch(metric: str) -> _Check:
    """Each no-mismatch case below the smallest mismatch case (Welch, relative to it)."""
    def check(s, th, values, _duration):
        with_ = {c: s.finite(c, NDO, metric) for c in MISMATCH_CASES}
        lowest = min(with_, key=lambda c: float(with_[c][0].mean()))
        parts = []
        for case in NO_MISMATCH_CASES:
            x, dx = s.finite(case, NDO, metric)
            y, dy = with_[lowest]
            st = welch_difference(y, x, dx + dy)  # mismatch - no mismatch: > 0 is the claim
            values[f"{case}.{NDO}.{metric}"] = st.mean_b
            values[f"{lowest}.{NDO}.{metric}"] = st.mean_a
            part = _difference_part(st, st.mean_a, th, lambda e, c=case, st=st: _stat_text(
                f"{_label(NDO)} {metric}", f"smallest mismatch case {lowest}", c, st, e))
            _record(values, f"{lowest}_vs_{case}.{metric}", st, part.effect)
            parts.append(part)
        return parts
    return check


def _near_zero_part(s, th, values, case: str, metric: str) -> _Part:
    """INDI's ``metric`` at most ``near_zero_fraction`` of NDI+NDO's (paired)."""
    ndo, indi, dropped = s.pairs(case, metric)
    frac = th.near_zero_fraction
    ratio = relative_difference(float(indi.mean()), float(ndo.mean()))
    values[f"{case}.{INDI}.{metric}"] = float(indi.mean())
    values[f"{case}.{NDO}.{metric}"] = float(ndo.mean())
    values[f"{case}.{metric}.ratio"] = ratio
    if float(indi.mean()) <= th.zero_floor:
        return _Part(HOLDS, 0.0, math.nan, 0.0,
                     f"{case}: {_label(INDI)} {number(float(indi.mean()))} at most the zero floor "
                     f"{scientific(th.zero_floor, 0)} (zero to rounding), n = {indi.size}")
    st = paired_difference(frac * ndo, indi, dropped)
    return _bound_part(st, ratio, -ratio / frac, th,
                       f"{case}: {_label(INDI)} {number(float(indi.mean()))} vs {_label(NDO)} "
                       f"{number(float(ndo.mean()))} (ratio {percent(ratio)}, bound "
                       f"{percent(frac)}); paired {_label(NDO)} x {general(frac)} - "
                       f"{_label(INDI)} {_signed(st.diff)}, {_t_text(st)}, {_n_text(st)}")


def _indi_near_zero(metric: str) -> _Check:
    def check(s, th, values, _duration):
        return [_near_zero_part(s, th, values, case, metric) for case in s.cases()]
    return check


def _indi_near_nominal(s, th, values, _duration):
    """INDI's steady-state errors per case comparable to its nominal ones (Welch)."""
    parts = []
    others = [c for c in s.cases() if c != "nominal"]
    if not others:
        raise _Missing("no case besides nominal")
    for metric in ("rms_p_ss", "rms_R_ss"):
        y, dy = s.finite("nominal", INDI, metric)
        for case in others:
            if float(y.mean()) <= th.zero_floor:
                # nominal at rounding: "near nominal" is "near zero"
                parts.append(_near_zero_part(s, th, values, case, metric))
                continue
            x, dx = s.finite(case, INDI, metric)
            st = welch_difference(x, y, dx + dy)
            part = _comparable_part(st, st.mean_b, th, lambda e, c=case, st=st: _stat_text(
                f"{_label(INDI)} {metric}", c, "nominal", st, e, "relative difference"))
            _record(values, f"{case}_vs_nominal.{INDI}.{metric}", st, part.effect)
            parts.append(part)
    return parts


def _mirror(s, th, values, _duration):
    """The NDI+NDO - INDI gaps of light and heavy of comparable magnitude (Welch)."""
    parts = []
    for metric in ("rms_p", "rms_R"):
        (gl, dl), (gh, dh) = s.gaps("light_model", metric), s.gaps("heavy_model", metric)
        # compare magnitudes: each gap with the sign of its mean
        xl, xh = gl * (1 if gl.mean() >= 0 else -1), gh * (1 if gh.mean() >= 0 else -1)
        st = welch_difference(xl, xh, dl + dh)
        ref = max(st.mean_a, st.mean_b)
        values.update({f"light_model.gap_{metric}": float(gl.mean()),
                       f"heavy_model.gap_{metric}": float(gh.mean())})
        part = _comparable_part(st, ref, th, lambda e, m=metric, st=st, gl=gl, gh=gh: (
            f"{m}: gap light {_signed(float(gl.mean()))}, heavy {_signed(float(gh.mean()))}; "
            f"Welch (unpaired) difference of magnitudes {_signed(st.diff)} (relative to the larger "
            f"{percent(e)}), {_t_text(st)}, {_n_text(st)}"))
        _record(values, f"mirror.{metric}", st, part.effect)
        parts.append(part)
    return parts


def _wrench_vs_tracking(case: str = "extreme_wind") -> _Check:
    """RMS_dw a substantial fraction of the RMS wrench, RMS_p comparable (paired)."""
    def check(s, th, values, duration):
        if duration is None:
            raise _Missing("the horizon T (duration) is needed for the RMS commanded wrench")
        dw = s.series(case, INDI, "rms_dw")
        energy = s.series(case, INDI, "energy")
        reps = sorted(dw)
        ok = [r for r in reps if math.isfinite(dw[r]) and math.isfinite(energy.get(r, math.nan))
              and energy[r] > 0]
        if not ok:
            raise _Missing(f"no finite RMS_dw and E_w in case {case!r}")
        ratio = np.array([dw[r] / math.sqrt(energy[r] / duration) for r in ok])
        frac = th.substantial_fraction
        st = paired_difference(ratio, np.full(ratio.size, frac), len(reps) - len(ok))
        values[f"{case}.rms_dw_over_rms_w"] = st.mean_a
        _record(values, f"{case}.rms_dw_over_rms_w", st, st.mean_a)
        score = -frac / st.mean_a if st.mean_a > 0 else -math.inf  # -1 at the bound
        wrench = _bound_part(st, st.mean_a, score, th, (
            f"{case}: RMS_dw / sqrt(E_w / T) of {_label(INDI)} {percent(st.mean_a)} (bound "
            f"{percent(frac)}), {_t_text(st)} against the bound, {_n_text(st)}"))
        tracking = _comparable_claim((case,), "rms_p")(s, th, values, duration)
        return [wrench] + tracking
    return check


def _all_stable(s, th, values, _duration):
    runs = [r for reps in s.rows.values() for r in reps.values()]
    if not runs:
        raise _Missing("no rows of the paper's pair")
    bad = sorted({f"{c}/{k}" for (c, k), reps in s.rows.items()
                  if any(_flag(r.get("diverged", False)) for r in reps.values())})
    n_div = sum(_flag(r.get("diverged", False)) for r in runs)
    values.update({"n_runs": float(len(runs)), "n_diverged": float(n_div)})
    text = f"{n_div} of {len(runs)} runs diverged" + (f" ({', '.join(bad)})" if bad else "")
    return [_Part(HOLDS if n_div == 0 else FAILS, n_div / len(runs), math.nan,
                  -n_div / len(runs), text)]


_PAIRED_WORSE = ("paired mean of {m}(NDI+NDO) - {m}(INDI) over the realisations of each of "
                 "{cases}, relative to INDI's mean; the smallest effect decides")
_WELCH = "Welch (unpaired: the cases run on different streams)"

#: (key, paraphrased statement, where in the paper, reading, check)
CLAIMS: tuple[tuple[str, str, str, str, _Check], ...] = (
    ("nominal_equivalence",
     "Without mismatch, wind or noise the two laws command the same wrench up to rounding.",
     "Sec. II, Sec. V-D, Fig. 6",
     "largest nominal RMS_dw at most the equivalence tolerance and the paired means of RMS_p, "
     "RMS_p_ss and E_w within the relative tolerance; effect: that largest relative "
     "difference", _nominal_equivalence),
    ("position_worse_mismatch",
     "With the light and the heavy model, NDI+NDO tracks position worse than INDI "
     "(full horizon).", "Sec. V-B, Fig. 4",
     _PAIRED_WORSE.format(m="RMS_p", cases="light and heavy"),
     _controller_claim(("light_model", "heavy_model"), "rms_p")),
    ("position_worse_mismatch_ss",
     "With the light and the heavy model, NDI+NDO keeps a larger steady-state position error.",
     "Sec. V-C, Fig. 5", _PAIRED_WORSE.format(m="RMS_p_ss", cases="light and heavy"),
     _controller_claim(("light_model", "heavy_model"), "rms_p_ss")),
    ("largest_position_gap_combined",
     "The position gap between the controllers is largest in combined stress.",
     "Sec. V-B, Fig. 4",
     "per-realisation paired gap RMS_p(NDI+NDO) - RMS_p(INDI); combined stress's mean gap "
     f"against the largest other case's, {_WELCH}; effect: the margin relative to the "
     "runner-up", _largest_gap("rms_p", "combined_stress")),
    ("orientation_indi_lower",
     "INDI has the lower orientation error with the light model, the heavy model and "
     "under combined stress (full horizon).", "Sec. V-B, Fig. 4",
     _PAIRED_WORSE.format(m="RMS_R", cases="light, heavy and combined stress"),
     _controller_claim(MISMATCH_CASES, "rms_R")),
    ("orientation_indi_lower_ss",
     "The same holds at steady state.", "Sec. V-C, Fig. 5",
     _PAIRED_WORSE.format(m="RMS_R_ss", cases="light, heavy and combined stress"),
     _controller_claim(MISMATCH_CASES, "rms_R_ss")),
    ("orientation_light_worse_than_heavy",
     "For NDI+NDO the light model degrades orientation more than the heavy model.",
     "Sec. V-B, Fig. 4",
     f"NDI+NDO's mean RMS_R in light minus heavy, {_WELCH}, relative to heavy",
     _light_worse_than_heavy("rms_R")),
    ("orientation_ndo_lower_without_mismatch",
     "Without model mismatch (nominal, bad sensors, extreme wind) the orientation error of "
     "NDI+NDO stays below its values in the mismatch cases.", "Sec. V-B, Fig. 4",
     "NDI+NDO's mean RMS_R of the smallest mismatch case minus that of each no-mismatch "
     f"case, {_WELCH}, relative to the mismatch case; the smallest effect decides",
     _ndo_lower_without_mismatch("rms_R")),
    ("extreme_wind_largest_dw",
     "The wrench difference between the controllers is largest in extreme wind.",
     "Sec. V-D, Fig. 6",
     f"mean RMS_dw of extreme wind against the largest other case's, {_WELCH}; effect: the "
     "margin relative to the runner-up", _extreme_wind_largest_dw),
    ("extreme_wind_ndo_energy",
     "In extreme wind NDI+NDO spends more wrench energy than INDI.", "Sec. V-E, Fig. 7",
     _PAIRED_WORSE.format(m="E_w", cases="extreme wind"),
     _controller_claim(("extreme_wind",), "energy")),
    ("all_stable", "Both controllers stay stable in every run.", "Sec. V-F",
     "no realisation of either controller diverged; effect: the fraction that did",
     _all_stable),
    ("comparable_position_bad_sensors_wind",
     "With bad sensors and in extreme wind the two laws track position comparably "
     "(full horizon).", "Sec. V-A, V-B, Fig. 3, 4",
     "paired relative difference of RMS_p (NDI+NDO - INDI, relative to INDI) in bad sensors "
     "and extreme wind: comparable when its confidence interval lies within +- the practical "
     "threshold; the largest difference decides",
     _comparable_claim(("bad_sensors", "extreme_wind"), "rms_p")),
    ("comparable_position_bad_sensors_wind_ss",
     "With bad sensors and in extreme wind both laws show a similar steady-state position "
     "error.", "Sec. V-C, Fig. 5",
     "as the full-horizon reading, on RMS_p_ss",
     _comparable_claim(("bad_sensors", "extreme_wind"), "rms_p_ss")),
    ("ndo_orientation_peaks_light_combined",
     "NDI+NDO's orientation error peaks with the light model and under combined stress "
     "(its two largest cases, full horizon).", "Sec. V-B, Fig. 4",
     "NDI+NDO's mean RMS_R of light and of combined stress each against the largest of the "
     f"other cases, {_WELCH}; effect: the margin relative to that runner-up",
     _ndo_peaks("rms_R")),
    ("ndo_orientation_peaks_light_combined_ss",
     "The same two cases give NDI+NDO's largest steady-state orientation errors.",
     "Sec. V-C, Fig. 5", "as the full-horizon reading, on RMS_R_ss", _ndo_peaks("rms_R_ss")),
    ("indi_orientation_ss_near_zero",
     "INDI's steady-state orientation error stays near zero in every case.",
     "Sec. V-C, Fig. 5",
     "near zero: in each case INDI's mean RMS_R_ss at most the near-zero fraction of "
     "NDI+NDO's (paired test of fraction x NDI+NDO - INDI), or at most the zero floor; "
     "effect: the ratio INDI / NDI+NDO", _indi_near_zero("rms_R_ss")),
    ("orientation_light_worse_than_heavy_ss",
     "At steady state too, NDI+NDO's orientation error is larger with the light model than "
     "with the heavy model.", "Sec. V-C, Fig. 5",
     f"NDI+NDO's mean RMS_R_ss in light minus heavy, {_WELCH}, relative to heavy",
     _light_worse_than_heavy("rms_R_ss")),
    ("orientation_ndo_lower_without_mismatch_ss",
     "At steady state too, NDI+NDO's orientation error without model mismatch stays below "
     "its values in the mismatch cases.", "Sec. V-C, Fig. 5",
     "as the full-horizon reading, on RMS_R_ss", _ndo_lower_without_mismatch("rms_R_ss")),
    ("largest_position_ss_combined",
     "The largest steady-state position error occurs under combined stress.",
     "Sec. V-C, Fig. 5",
     "the taller of the two controllers' mean RMS_p_ss in combined stress against the tallest "
     f"of every other case, {_WELCH}; effect: the margin relative to that runner-up",
     _largest_bar("rms_p_ss", "combined_stress")),
    ("indi_near_nominal_ss",
     "Once converged, INDI stays near its nominal performance.", "Sec. V-C, Sec. V-F",
     "near nominal: in each non-nominal case INDI's mean RMS_p_ss and RMS_R_ss comparable to "
     f"its nominal value ({_WELCH}, relative to nominal); a nominal value at the zero floor "
     "makes the part the near-zero reading", _indi_near_nominal),
    ("light_heavy_mirror",
     "The light and the heavy model affect NDI+NDO in a mirrored way.", "Sec. V-A, Fig. 3",
     "mirrored: the magnitudes of the paired gaps NDI+NDO - INDI of light and heavy (RMS_p, "
     f"RMS_R) comparable, relative to the larger, {_WELCH}", _mirror),
    ("wrench_differs_tracking_comparable",
     "The two laws can command substantially different wrenches while tracking comparably "
     "(extreme wind).", "Sec. V-D, Sec. V-F",
     "in extreme wind, INDI's per-realisation RMS_dw / sqrt(E_w / T) at least the substantial "
     "fraction (one-sample t against it) and RMS_p comparable (paired)",
     _wrench_vs_tracking()),
)
CLAIM_KEYS = tuple(c[0] for c in CLAIMS)
#: the per-realisation columns every row must carry
ROW_KEYS = ("case", "controller", "rep")


def _thresholds(thresholds: ClaimThresholds, practical_threshold, confidence) -> ClaimThresholds:
    if not isinstance(thresholds, ClaimThresholds):
        raise ValueError(f"thresholds must be a ClaimThresholds, got {thresholds!r}")
    changes = {k: v for k, v in (("practical_threshold", practical_threshold),
                                 ("confidence", confidence)) if v is not None}
    return replace(thresholds, **changes) if changes else thresholds


def evaluate_claims(rows: Sequence[dict], *, practical_threshold: float | None = None,
                    confidence: float | None = None,
                    thresholds: ClaimThresholds = DEFAULT_THRESHOLDS,
                    duration: float | None = None) -> list[ClaimResult]:
    """Check every claim of ``CLAIMS`` against per-realisation rows.

    Parameters
    ----------
    rows : one row per case, controller and realisation, with keys ``case``,
        ``controller``, ``rep``, the S14 metrics and ``diverged`` (``CampaignResult.rows``
        or ``metrics.csv``); rows of controllers outside ``PAPER_CONTROLLERS`` are ignored.
    practical_threshold, confidence : override the fields of ``thresholds`` of that name
        (None: keep them; defaults 0.05 and 0.95).
    thresholds : every number the verdicts are read with (``ClaimThresholds``).
    duration : the campaign horizon T [s]; the RMS commanded wrench ``sqrt(E_w / T)`` of
        ``wrench_differs_tracking_comparable`` needs it (None: that claim is not evaluated).

    Returns
    -------
    One ``ClaimResult`` per claim, in the order of ``CLAIMS``.

    Raises
    ------
    ValueError
        A threshold out of range, a non-positive duration, or a row without ``case``,
        ``controller`` or ``rep`` (e.g. a summary row).
    """
    th = _thresholds(thresholds, practical_threshold, confidence)
    if duration is not None and (isinstance(duration, bool)
                                 or not isinstance(duration, (int, float))
                                 or not (math.isfinite(duration) and duration > 0)):
        raise ValueError(f"duration must be a finite number > 0, got {duration!r}")
    seen = set()
    for i, row in enumerate(rows):
        missing = [k for k in ROW_KEYS if k not in row]
        if missing:
            raise ValueError(f"rows[{i}] has no {missing[0]!r} (per-realisation rows expected, "
                             f"e.g. CampaignResult.rows, not the summary)")
        ident = (row["case"], row["controller"], str(row["rep"]))
        if ident in seen:
            raise ValueError(f"rows[{i}]: (case, controller, rep) {ident!r} appears twice")
        seen.add(ident)
    s = _Realisations(rows)
    out = []
    for key, statement, source, reading, check in CLAIMS:
        values: dict[str, float] = {}
        try:
            parts = check(s, th, values, duration)
        except _Missing as exc:
            out.append(ClaimResult(key, statement, source, NOT_EVALUATED,
                                   f"not evaluated: {exc}", values, reading))
            continue
        verdict = min((p.verdict for p in parts), key=_STRENGTH.__getitem__)
        deciding = min(parts, key=lambda p: p.score)
        evidence = "; ".join(p.text for p in parts)
        out.append(ClaimResult(key, statement, source, verdict, evidence, values, reading,
                               float(deciding.effect), float(deciding.t)))
    return out
