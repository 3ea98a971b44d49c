"""The paper's claims, checked against a campaign's per-realisation rows (MODEL.md S14).

Each claim is a pure function of the rows of ``metrics.csv`` (``CampaignResult.rows``: one
row per case, controller and realisation ``rep``), so a test can feed rows in which a
claim is false. The claims are the paper's, about the paper's pair (``PAPER_CONTROLLERS``:
INDI, NDI+NDO): only the rows of those two controllers are read, whatever other laws the
campaign ran, so adding a law changes no verdict. The checks of the claims the paper draws
in its conclusions and its discussion of inertia live in ``analysis.claim_checks``, the
parts' readings in ``analysis.claim_parts``.

Statistics. Both controllers of a realisation see the same wind and noise (common random
numbers), so a comparison of the two controllers in one case is paired: the differences
``d_r = m_A,r - m_B,r`` over the realisations ``r`` both completed, with mean, standard
error ``s.d.(d) / sqrt(n)``, ``t = mean / s.e.`` and ``n - 1`` degrees of freedom. Two
cases run on different streams, so a comparison across cases is unpaired: Welch's ``t``
with the Welch-Satterthwaite degrees of freedom; against the deterministic nominal case
(one realisation) a one-sample test of the other side against that value. A realisation
that diverged (or has a non-finite metric) drops out, from both sides of a pair; the
evidence counts it.

Verdicts. A difference claim has a direction and an effect: the relative difference of the
means in the claimed direction (positive when the numbers go the claimed way). It
``holds`` when the effect is at least the practical threshold and significant (``|t|`` at
least the two-sided Student-t critical value at ``confidence``; with a zero standard
error, e.g. one deterministic realisation, a non-zero difference is significant); it
``holds but negligible`` when significant in the claimed direction but smaller than the
threshold; it is ``reversed`` when significant the other way by at least the threshold;
otherwise it ``does not hold``. A reference near zero (at the zero floor, or so small that
the effect would pass ``max_relative_effect``) gives no relative effect: a significant
difference then decides by its sign. A claim that reads a bound (``comparable``, ``near
zero``, ``near nominal``, ``substantial``) holds when the confidence interval lies inside
the allowed region, is ``reversed`` when the interval lies wholly outside it, and does not
hold otherwise. A claim over several parts (cases, metrics) takes the weakest verdict of
its parts (reversed < does not hold < holds but negligible < holds) and the effect, ``t``,
ratio and difference (in the metric's unit) of its least favourable part (for a difference
claim the part with the smallest effect); a part it needs that the rows lack makes it
``not evaluated``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Mapping, Sequence

import numpy as np

from indindo.diagrams.controllers import PAPER_CONTROLLERS

from .claim_parts import (DEFAULT_THRESHOLDS, EQUIVALENCE_RELATIVE_TOLERANCE,  # noqa: F401
                          EQUIVALENCE_TOLERANCE, FAILS, HOLDS, NEGLIGIBLE, NOT_EVALUATED,
                          REVERSED, UNITS, VERDICT_CODES, VERDICTS, ClaimThresholds)
from .claim_parts import (STRENGTH as _STRENGTH, Part as _Part, bound_part as _bound_part,
                          comparable_part as _comparable_part,
                          difference_part as _difference_part, law_label as _label,
                          n_text as _n_text, ratio_text as _ratio_text, record as _record,
                          signed_text as _signed, stat_text as _stat_text, t_text as _t_text,
                          unit_of as _unit)
from .claim_checks import (DEGRADED_CASES, GAIN_CASES, energy_moderate as _energy_moderate,
                           inertia_gain_mechanism as _inertia_gain_mechanism,
                           inversion_gain as _inversion_gain,
                           largest_advantage as _largest_advantage,
                           matches_or_outperforms as _matches_or_outperforms,
                           moderate_discrepancy as _moderate_discrepancy)
from .claim_rows import Missing, Realisations, flag
from .format import general, measured, measured_relative, number, percent, scientific
from .statistics import (paired_difference, ratio,
                         unpaired_difference)

__all__ = ["CLAIMS", "CLAIM_KEYS", "ClaimResult", "ClaimThresholds", "DEFAULT_THRESHOLDS",
           "DEGRADED_CASES", "EQUIVALENCE_RELATIVE_TOLERANCE", "EQUIVALENCE_TOLERANCE",
           "FAILS", "GAIN_CASES", "HOLDS", "MISMATCH_CASES", "NEAR_NOMINAL_CASES", "NEGLIGIBLE",
           "NOT_EVALUATED", "NO_MISMATCH_CASES", "REVERSED", "ROW_KEYS", "UNITS", "VERDICTS",
           "VERDICT_CODES", "evaluate_claims"]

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
    reading : one sentence: how the numbers are read.
    verdict : one of ``VERDICTS``.
    effect : the deciding part's effect (relative, see ``reading``); NaN when not evaluated.
    t : the deciding part's t statistic; NaN when not applicable (inf: exact difference).
    evidence : the deciding numbers as text, per part.
    values : the deciding numbers by name (for the ablation table and tests).
    ratio : the deciding part's ratio of the two means (the claimed-worse side over the
        other, as ``evidence`` names them); NaN when the denominator is at the zero floor.
    difference : the deciding part's difference of the means, in ``unit``.
    unit : the unit of ``difference`` ("" for a dimensionless metric).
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
    ratio: float = math.nan
    difference: float = math.nan
    unit: str = ""



# ------------------------------------------------------------------- the readings
_Check = Callable[[Realisations, ClaimThresholds, dict, "float | None"], list[_Part]]


def _controller_claim(cases: Sequence[str], metric: str) -> _Check:
    """NDI+NDO's ``metric`` above INDI's in each case (paired, relative to INDI)."""
    def check(s, th, values, _duration):
        parts = []
        for case in cases:
            st = s.paired(case, metric)
            values[f"{case}.{NDO}.{metric}"] = st.mean_a
            values[f"{case}.{INDI}.{metric}"] = st.mean_b
            part = _difference_part(st, st.mean_b, th, lambda e, c=case, st=st: _stat_text(
                c, _label(NDO), _label(INDI), st, e), UNITS.get(metric, ""))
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
                c, _label(NDO), _label(INDI), st, e, "relative difference"),
                UNITS.get(metric, ""))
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
    text = (f"largest nominal RMS_dw over {dw.size} realisation(s) {measured(worst_dw)} "
            f"(tolerance {scientific(th.equivalence_tolerance, 0)}); largest relative difference "
            f"of the paired means of RMS_p, RMS_p_ss, E_w {measured_relative(rel)} (tolerance "
            f"{scientific(th.equivalence_relative_tolerance, 0)}){drop}")
    return [_Part(HOLDS if ok else FAILS, rel, math.nan, -rel, text,
                  difference=worst_dw, unit=UNITS["rms_dw"])]


def _largest_part(samples: dict[str, tuple[np.ndarray, int]], top: str, what: str,
                  th: ClaimThresholds, values: dict, exclude: Sequence[str] = (),
                  name: str = "") -> _Part:
    """``top``'s mean above the largest other case's (Welch, relative to the runner-up)."""
    if top not in samples:
        raise Missing(f"no {top} case")
    others = {c: v for c, v in samples.items() if c != top and c not in exclude}
    if not others:
        raise Missing(f"no case to compare {top} with")
    runner = max(others, key=lambda c: float(others[c][0].mean()))
    (x, dx), (y, dy) = samples[top], others[runner]
    st = unpaired_difference(x, y, dx + dy)
    values.update({f"{c}.{what}": float(v.mean()) for c, (v, _) in samples.items()})
    part = _difference_part(st, st.mean_b, th, lambda e: _stat_text(
        name or what, top, f"runner-up {runner}", st, e, "margin"), _unit(what))
    _record(values, f"{top}_vs_{runner}.{what}", st, part.effect)
    return part


def _largest_gap(metric: str, top: str):
    def check(s, th, values, _duration):
        samples = {}
        for case in s.cases():
            try:
                samples[case] = s.gaps(case, metric)
            except Missing:
                continue
        return [_largest_part(samples, top, f"gap_{metric}", th, values,
                              name=f"gap {metric}({_label(NDO)}) - {metric}({_label(INDI)})")]
    return check


def _extreme_wind_largest_dw(s, th, values, _duration):
    samples = {}
    for case in s.cases():
        try:
            samples[case] = s.finite(case, INDI, "rms_dw")
        except Missing:
            continue
    return [_largest_part(samples, "extreme_wind", "rms_dw", th, values, name="RMS_dw")]


def _ndo_peaks(metric: str, tops: Sequence[str] = ("light_model", "combined_stress")) -> _Check:
    """Each of ``tops`` above NDI+NDO's largest other case (Welch)."""
    def check(s, th, values, _duration):
        samples = {}
        for case in s.cases():
            try:
                samples[case] = s.finite(case, NDO, metric)
            except Missing:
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
                except Missing:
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
        st = unpaired_difference(x, y, dx + dy)
        values.update({f"light_model.{NDO}.{metric}": st.mean_a,
                       f"heavy_model.{NDO}.{metric}": st.mean_b})
        part = _difference_part(st, st.mean_b, th, lambda e: _stat_text(
            f"{_label(NDO)} {metric}", "light_model", "heavy_model", st, e), UNITS[metric])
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
            st = unpaired_difference(y, x, dx + dy)  # mismatch - no mismatch: > 0 is the claim
            values[f"{case}.{NDO}.{metric}"] = st.mean_b
            values[f"{lowest}.{NDO}.{metric}"] = st.mean_a
            part = _difference_part(st, st.mean_a, th, lambda e, c=case, st=st: _stat_text(
                f"{_label(NDO)} {metric}", f"smallest mismatch case {lowest}", c, st, e),
                UNITS[metric])
            _record(values, f"{lowest}_vs_{case}.{metric}", st, part.effect)
            parts.append(part)
        return parts
    return check


def _near_zero_part(s, th, values, case: str, metric: str) -> _Part:
    """INDI's ``metric`` below the absolute near-zero bound ``sin(near_zero_degrees)``
    (one-sample t of its realisations against the bound; the bound decides), with the
    ratio to NDI+NDO's beside it."""
    ndo, indi, dropped = s.pairs(case, metric)
    bound = th.near_zero_bound
    mean = float(indi.mean())
    r = ratio(mean, float(ndo.mean()), th.zero_floor)
    values[f"{case}.{INDI}.{metric}"] = mean
    values[f"{case}.{NDO}.{metric}"] = float(ndo.mean())
    values[f"{case}.{metric}.ratio"] = r
    values[f"{case}.{metric}.degrees"] = math.degrees(math.asin(min(mean, 1.0)))
    st = paired_difference(np.full(indi.size, bound), indi, dropped)  # bound - INDI > 0
    deg = math.degrees(math.asin(min(mean, 1.0)))
    margin = (bound - mean) / bound  # > 0: below the bound, the claimed side
    return _bound_part(st, margin, margin, th,
                       f"{case}: {_label(INDI)} {measured(mean)} ({measured(deg, 3)} deg) "
                       f"against the "
                       f"bound sin({general(th.near_zero_degrees)} deg) = {number(bound)}, "
                       f"bound - {_label(INDI)} {_signed(st.diff)}, {_t_text(st)}, "
                       f"{_n_text(st)}; ratio to {_label(NDO)} "
                       f"{_ratio_text(mean, float(ndo.mean()))} (shown, not deciding)",
                       ratio=r, difference=mean - bound, unit=UNITS.get(metric, ""))


def _indi_near_zero(metric: str) -> _Check:
    def check(s, th, values, _duration):
        return [_near_zero_part(s, th, values, case, metric) for case in s.cases()]
    return check


#: the cases the paper states INDI's near-nominal steady state for
NEAR_NOMINAL_CASES = ("light_model", "heavy_model")


def _indi_near_nominal(s, th, values, _duration):
    """INDI's steady-state errors with the light and the heavy model comparable to its
    nominal ones: a one-sample test against the deterministic nominal value."""
    parts = []
    for metric in ("rms_p_ss", "rms_R_ss"):
        y, dy = s.finite("nominal", INDI, metric)
        for case in NEAR_NOMINAL_CASES:
            if float(y.mean()) <= th.zero_floor:
                # nominal at rounding: "near nominal" is "near zero"
                parts.append(_near_zero_part(s, th, values, case, metric))
                continue
            x, dx = s.finite(case, INDI, metric)
            st = unpaired_difference(x, y, dx + dy)
            part = _comparable_part(st, st.mean_b, th, lambda e, c=case, st=st: _stat_text(
                f"{_label(INDI)} {metric}", c, "nominal", st, e, "relative difference"),
                UNITS[metric])
            _record(values, f"{case}_vs_nominal.{INDI}.{metric}", st, part.effect)
            parts.append(part)
    return parts


def _degrade_similarly(case: str, metrics: Sequence[str]) -> _Check:
    """Both laws' degradation from their nominal values in ``case`` comparable: the paired
    difference of (NDI+NDO - its nominal) and (INDI - its nominal), relative to INDI's."""
    def check(s, th, values, _duration):
        parts = []
        for metric in metrics:
            ndo, indi, dropped = s.pairs(case, metric)
            n_ndo = float(s.finite("nominal", NDO, metric)[0].mean())
            n_indi = float(s.finite("nominal", INDI, metric)[0].mean())
            st = paired_difference(ndo - n_ndo, indi - n_indi, dropped)
            part = _comparable_part(st, st.mean_b, th, lambda e, m=metric, st=st: _stat_text(
                f"{case} - nominal, {m}", _label(NDO), _label(INDI), st, e,
                "relative difference"), UNITS[metric])
            _record(values, f"{case}_degradation.{metric}", st, part.effect)
            parts.append(part)
        return parts
    return check


def _mirror(s, th, values, _duration):
    """A sign flip: NDI+NDO's RMS_p moves off its nominal value one way with the light and
    the other way with the heavy model (each significant, against the nominal value)."""
    y, dy = s.finite("nominal", NDO, "rms_p")
    (xl, dl), (xh, dh) = s.finite("light_model", NDO, "rms_p"), s.finite("heavy_model", NDO,
                                                                          "rms_p")
    sl, sh = unpaired_difference(xl, y, dl + dy), unpaired_difference(xh, y, dh + dy)
    ml, mh = sl.diff, sh.diff
    values.update({"light_model.deviation_rms_p": ml, "heavy_model.deviation_rms_p": mh,
                   "light_model.deviation_rms_p.t": sl.t, "heavy_model.deviation_rms_p.t": sh.t})
    both = sl.significant(th.confidence) and sh.significant(th.confidence)
    larger = max(abs(ml), abs(mh))
    # +1: a perfect mirror, -1: the same deviation twice; the sign says whether they flip
    effect = (-math.copysign(1.0, ml * mh) * min(abs(ml), abs(mh)) / larger
              if larger > 0 else math.nan)
    verdict = HOLDS if both and ml * mh < 0 else REVERSED if both and ml * mh > 0 else FAILS
    values["mirror.rms_p.effect"] = effect
    weaker = sl if abs(sl.t) <= abs(sh.t) else sh
    text = (f"{_label(NDO)} RMS_p minus its nominal {number(float(y.mean()))} m: light "
            f"{_signed(ml)} m ({_t_text(sl)}), heavy {_signed(mh)} m ({_t_text(sh)}), "
            f"{_n_text(sl)}; " + ("opposite signs" if ml * mh < 0 else "the same sign")
            + (f", smaller over larger magnitude {number(abs(effect), 3)}"
               if math.isfinite(effect) else ""))
    return [_Part(verdict, effect, weaker.t, effect, text, math.nan, ml - mh, "m")]


def _wrench_vs_tracking(case: str = "extreme_wind") -> _Check:
    """RMS_dw a substantial fraction of the RMS wrench, RMS_p comparable (paired)."""
    def check(s, th, values, duration):
        if duration is None:
            raise Missing("the horizon T (duration) is needed for the RMS commanded wrench")
        dw = s.series(case, INDI, "rms_dw")
        energy = s.series(case, INDI, "energy")
        reps = sorted(dw)
        ok = [r for r in reps if math.isfinite(dw[r]) and math.isfinite(energy.get(r, math.nan))
              and energy[r] > 0]
        if not ok:
            raise Missing(f"no finite RMS_dw and E_w in case {case!r}")
        share = np.array([dw[r] / math.sqrt(energy[r] / duration) for r in ok])
        frac = th.substantial_fraction
        st = paired_difference(share, np.full(share.size, frac), len(reps) - len(ok))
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
        raise Missing("no rows of the paper's pair")
    bad = sorted({f"{c}/{k}" for (c, k), reps in s.rows.items()
                  if any(flag(r.get("diverged", False)) for r in reps.values())})
    n_div = sum(flag(r.get("diverged", False)) for r in runs)
    values.update({"n_runs": float(len(runs)), "n_diverged": float(n_div)})
    text = f"{n_div} of {len(runs)} runs diverged" + (f" ({', '.join(bad)})" if bad else "")
    return [_Part(HOLDS if n_div == 0 else FAILS, n_div / len(runs), math.nan,
                  -n_div / len(runs), text)]


_PAIRED_WORSE = ("paired mean of {m}(NDI+NDO) - {m}(INDI) over the realisations of each of "
                 "{cases}, relative to INDI's mean; the smallest effect decides")
_WELCH = ("Welch (unpaired: the cases run on different streams; against the deterministic "
          "nominal case, one realisation, a one-sample test against its value)")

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
     "near zero, in every case the paper runs: INDI's RMS_R_ss below the absolute bound "
     "sin(near_zero_degrees), 1 deg by default (one-sample t of its realisations against the "
     "bound); the absolute bound decides, the ratio INDI / NDI+NDO is shown beside it; "
     "effect: the margin (bound - INDI's mean) relative to the bound", _indi_near_zero("rms_R_ss")),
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
     "Once converged, INDI stays near its nominal performance with the light and the heavy "
     "model.", "Sec. V-C, Sec. V-F",
     "near nominal, within the paper's scope (the two mismatch cases, not bad sensors): in "
     "light and heavy INDI's RMS_p_ss and RMS_R_ss comparable to its nominal value, a "
     "one-sample test of the case's realisations against the single deterministic nominal "
     "run, relative to nominal; a nominal value at the zero floor makes the part the "
     "near-zero reading (absolute bound)", _indi_near_nominal),
    ("bad_sensors_degrade_similarly",
     "With bad sensors both controllers degrade similarly.", "Sec. V-C, Sec. V-F",
     "similar degradation: in bad sensors, the paired difference of each law's RMS_p and "
     "RMS_p_ss minus its own nominal value (NDI+NDO's degradation minus INDI's), relative to "
     "INDI's degradation, comparable (interval within +- the practical threshold)",
     _degrade_similarly("bad_sensors", ("rms_p", "rms_p_ss"))),
    ("light_heavy_mirror",
     "The light and the heavy model affect NDI+NDO in a mirrored way.", "Sec. V-A, Fig. 3",
     "mirrored is a sign flip: NDI+NDO's RMS_p (the positions of Fig. 3) minus its nominal "
     "value, in light and in heavy, each significant (one-sample test against the "
     "deterministic nominal run) and of opposite signs; reversed when both are significant "
     "with the same sign (RMS_R's nominal value is zero, so it cannot flip); effect: the "
     "smaller deviation over the larger, positive for opposite signs", _mirror),
    ("wrench_differs_tracking_comparable",
     "The two laws can command substantially different wrenches while tracking comparably "
     "(extreme wind).", "Sec. V-D, Sec. V-F",
     "in extreme wind, INDI's per-realisation RMS_dw / sqrt(E_w / T) at least the substantial "
     "fraction (one-sample t against it) and RMS_p comparable (paired)",
     _wrench_vs_tracking()),
    ("indi_matches_or_outperforms",
     "INDI matches or outperforms NDI+NDO in every case.", "conclusions",
     "matches or outperforms: in every case and each of RMS_p, RMS_R, RMS_p_ss and RMS_R_ss, "
     "the paired relative difference NDI+NDO - INDI (relative to INDI) has its interval "
     "above minus the practical threshold (NDI+NDO never better by the threshold)",
     _matches_or_outperforms(("rms_p", "rms_R", "rms_p_ss", "rms_R_ss"))),
    ("indi_largest_advantage_degraded",
     "INDI's largest advantages come under model mismatch and sensing degradation.",
     "conclusions",
     "advantage: per realisation the mean over RMS_p, RMS_R, RMS_p_ss and RMS_R_ss of "
     "log(NDI+NDO / INDI) (metrics at the zero floor left out); the largest of light, heavy, "
     f"bad sensors and combined stress against the largest other case, {_WELCH}; effect: "
     "their difference of log ratios", _largest_advantage(("rms_p", "rms_R", "rms_p_ss",
                                                          "rms_R_ss"))),
    ("indi_energy_moderate",
     "INDI's control energy grows only moderately across the cases.", "Sec. V-E, Fig. 7",
     "moderately, read against the other law (the task itself sets how E_w grows with the "
     "case): in every case INDI's E_w at most the practical threshold above NDI+NDO's "
     "(paired, the interval of NDI+NDO - INDI relative to INDI above minus the threshold); "
     "the growth over INDI's nominal E_w is shown", _energy_moderate),
    ("moderate_wrench_discrepancy",
     "The wrench discrepancy between the laws stays moderate with the light and heavy "
     "models, bad sensors and combined stress.", "Sec. V-D, Fig. 6",
     "moderate: in each of those cases INDI's per-realisation RMS_dw / sqrt(E_w / T) below the "
     "substantial fraction (one-sample t against it; the bound of "
     "`wrench_differs_tracking_comparable`)",
     _moderate_discrepancy(("light_model", "heavy_model", "bad_sensors", "combined_stress"))),
    ("indi_orientation_low",
     "INDI's orientation error stays low in every case (full horizon).", "Sec. V-B, Fig. 4",
     "low: as the near-zero reading, on the full-horizon RMS_R: below sin(near_zero_degrees) "
     "in every case (one-sample t against the bound; the bound decides, the ratio to "
     "NDI+NDO is shown)", _indi_near_zero("rms_R")),
    ("underestimated_inertia_mechanism",
     "With the light model the inertia error raises the inversion's gain, and the larger "
     "gain magnifies the errors of the rotational disturbance estimate, so NDI+NDO's "
     "orientation error grows more than with the heavy model (the paper's explanation for "
     "an underestimated inertia).", "Sec. V-B, Fig. 4",
     "the paper's underestimated inertia is its light model; in its own definition the "
     "vehicle's inertia is J = J_n (1 + dJ) while both laws invert J_n, so there the laws' "
     "J_n lies above the vehicle's and the rotational inversion gain J_n / J is "
     f"x{number(_inversion_gain(GAIN_CASES[0]), 3)} (heavy: "
     f"x{number(_inversion_gain(GAIN_CASES[1]), 3)}); the reading follows that gain: "
     "NDI+NDO's RMS_R in the raised-gain case above its deterministic nominal value "
     "(one-sample), above the lowered-gain case's (Welch, relative to it; the gain ratio "
     "shown) and amplified beyond INDI's, which inverts the same J_n (the per-realisation "
     f"paired log(NDI+NDO / INDI) larger with the raised gain, {_WELCH}; effect: the "
     "difference of log ratios); the weakest part decides", _inertia_gain_mechanism("rms_R")),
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
                    duration: float | None = None,
                    inertia_variations: Mapping[str, float] | None = None
                    ) -> list[ClaimResult]:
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
    inertia_variations : the inertia variation ``dJ`` of each case run, by name (a
        scenario's or an override's; default and for a case not named: the paper's,
        ``CASES``); ``underestimated_inertia_mechanism`` reads its inversion gains from it.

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
    s = Realisations(rows, inertia_variations)
    out = []
    for key, statement, source, reading, check in CLAIMS:
        values: dict[str, float] = {}
        try:
            parts = check(s, th, values, duration)
        except Missing as exc:
            out.append(ClaimResult(key, statement, source, NOT_EVALUATED,
                                   f"not evaluated: {exc}", values, reading))
            continue
        verdict = min((p.verdict for p in parts), key=_STRENGTH.__getitem__)
        deciding = min(parts, key=lambda p: p.score)
        evidence = "; ".join(p.text for p in parts)
        out.append(ClaimResult(key, statement, source, verdict, evidence, values, reading,
                               float(deciding.effect), float(deciding.t),
                               float(deciding.ratio), float(deciding.difference),
                               deciding.unit))
    return out
