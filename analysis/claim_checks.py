"""Checks of the claims the paper draws in its conclusions and its discussion of inertia
(``analysis.claims`` lists them in ``CLAIMS``; MODEL.md S14.1, S20).

A check reads the paper pair's per-realisation rows (``claim_rows.Realisations``) with the
thresholds in force and returns its parts (``claim_parts.Part``); ``values`` collects the
deciding numbers by name. The statistics are those of ``analysis.claims``: paired within
a case (common random numbers), Welch across cases, one-sample against the deterministic
nominal run.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Mapping, Sequence

import numpy as np

from indindo.blocks.parameters import CASES
from indindo.diagrams.controllers import PAPER_CONTROLLERS

from .claim_parts import (UNITS, ClaimThresholds, Part, bound_part, difference_part, law_label,
                          n_text, not_below_part, record, signed_text, stat_text, t_text)
from .claim_rows import Missing, Realisations
from .format import measured, number, percent
from .statistics import paired_difference, ratio, unpaired_difference

__all__ = ["Check", "DEGRADED_CASES", "GAIN_CASES", "energy_moderate", "inversion_gain",
           "inertia_gain_mechanism", "largest_advantage", "matches_or_outperforms",
           "moderate_discrepancy"]

INDI, NDO = PAPER_CONTROLLERS
#: a claim's check: (rows, thresholds, values to fill, horizon T [s] or None) -> its parts
Check = Callable[[Realisations, ClaimThresholds, dict, "float | None"], list[Part]]


def matches_or_outperforms(metrics: Sequence[str]) -> Check:
    """In every case and metric NDI+NDO not better than INDI by the threshold (paired)."""
    def check(s, th, values, _duration):
        parts = []
        for case in s.cases():
            for metric in metrics:
                st = s.paired(case, metric)
                part = not_below_part(st, st.mean_b, th, lambda e, c=case, m=metric, st=st:
                                       stat_text(f"{c} {m}", law_label(NDO), law_label(INDI), st, e,
                                                  "relative difference"), UNITS[metric])
                record(values, f"{case}.{metric}", st, part.effect)
                parts.append(part)
        return parts
    return check


#: the cases of the paper's "mismatch and sensing degradation"
DEGRADED_CASES = ("light_model", "heavy_model", "bad_sensors", "combined_stress")


def largest_advantage(metrics: Sequence[str]) -> Check:
    """INDI's advantage, the per-realisation mean over ``metrics`` of log(NDI+NDO / INDI)
    (metrics at the zero floor left out), largest in a mismatch or sensing case: the top
    such case against the top other case (unpaired)."""
    def check(s, th, values, _duration):
        samples = {}
        for case in s.cases():
            logs = []
            for metric in metrics:
                ndo, indi, _ = s.pairs(case, metric)
                if min(ndo.min(), indi.min()) > th.zero_floor:
                    logs.append(np.log(ndo / indi))
            if logs:
                samples[case] = np.mean(logs, axis=0)
        inside = {c: v for c, v in samples.items() if c in DEGRADED_CASES}
        outside = {c: v for c, v in samples.items() if c not in DEGRADED_CASES}
        if not inside or not outside:
            raise Missing("no mismatch or sensing case, or no other case, to compare")
        top = max(inside, key=lambda c: float(inside[c].mean()))
        other = max(outside, key=lambda c: float(outside[c].mean()))
        values.update({f"{c}.mean_log_ratio": float(v.mean()) for c, v in samples.items()})
        st = unpaired_difference(inside[top], outside[other])
        part = difference_part(st, 1.0, th, lambda e: (
            f"mean log(NDI+NDO / INDI) over {', '.join(metrics)}: largest of the mismatch and "
            f"sensing cases {top} {measured(st.mean_a, exact_zero=False)} "
            f"(x{number(math.exp(st.mean_a), 3)}) "
            f"vs largest other {other} {measured(st.mean_b, exact_zero=False)} "
            f"(x{number(math.exp(st.mean_b), 3)}), "
            f"difference {signed_text(st.diff)}, {t_text(st)}, {n_text(st)}"))
        record(values, f"{top}_vs_{other}.mean_log_ratio", st, part.effect)
        return [dataclasses.replace(part, ratio=math.exp(st.diff), difference=st.diff,
                                    unit="log ratio")]
    return check


def energy_moderate(s, th, values, _duration):
    """In every case INDI's E_w at most the threshold above NDI+NDO's (paired)."""
    parts = []
    nominal = float(s.finite("nominal", INDI, "energy")[0].mean()) \
        if ("nominal", INDI) in s.rows else math.nan
    for case in s.cases():
        st = s.paired(case, "energy", a=NDO, b=INDI)  # NDO - INDI >= -threshold x INDI
        growth = ratio(st.mean_b, nominal, th.zero_floor)
        values[f"{case}.{INDI}.energy_over_nominal"] = growth
        part = not_below_part(st, st.mean_b, th, lambda e, c=case, st=st, g=growth: (
            stat_text(f"{c} E_w", law_label(NDO), law_label(INDI), st, e, "relative difference")
            + (f"; INDI's E_w x{number(g, 3)} its nominal" if math.isfinite(g) else "")),
            UNITS["energy"])
        record(values, f"{case}.energy", st, part.effect)
        parts.append(part)
    return parts


def moderate_discrepancy(cases: Sequence[str]) -> Check:
    """In each case INDI's RMS_dw / sqrt(E_w / T) below the substantial fraction."""
    def check(s, th, values, duration):
        if duration is None:
            raise Missing("the horizon T (duration) is needed for the RMS commanded wrench")
        parts = []
        frac = th.substantial_fraction
        for case in cases:
            dw, energy = s.series(case, INDI, "rms_dw"), s.series(case, INDI, "energy")
            ok = [r for r in dw if math.isfinite(dw[r])
                  and math.isfinite(energy.get(r, math.nan)) and energy[r] > 0]
            if not ok:
                raise Missing(f"no finite RMS_dw and E_w in case {case!r}")
            share = np.array([dw[r] / math.sqrt(energy[r] / duration) for r in ok])
            st = paired_difference(np.full(share.size, frac), share, len(dw) - len(ok))
            margin = st.diff / frac
            values[f"{case}.rms_dw_over_rms_w"] = float(share.mean())
            parts.append(bound_part(st, margin, margin, th, (
                f"{case}: RMS_dw / sqrt(E_w / T) of {law_label(INDI)} "
                f"{percent(float(share.mean()))}"
                f" (bound {percent(frac)}), {t_text(st)} against the bound, {n_text(st)}"),
                ratio=float(share.mean()) / frac, difference=float(share.mean()) - frac))
        return parts
    return check



# ------------------------------------------------------------------- inertia and gain
#: the cases of the paper's discussion of inertia: the same breeze and sensors, the
#: mismatch's sign flipped
GAIN_CASES = ("light_model", "heavy_model")


def inversion_gain(case: str, inertia_variations: Mapping[str, float] | None = None
                   ) -> float:
    """The rotational inversion gain ``J_n / J = 1 / (1 + dJ)`` of a case, its ``dJ`` from
    ``inertia_variations`` (default: the paper's cases, ``CASES``).

    Both laws invert the nominal inertia ``J_n`` while the vehicle's is ``J = J_n (1 + dJ)``
    (MODEL.md S3, S11): a torque error ``e`` (what the inversion or the observer gets
    wrong) turns into the angular acceleration error ``J^-1 e``, ``J_n / J`` times that of
    the nominal vehicle. Above one when the vehicle's inertia is below the nominal one.
    """
    variations = {c: k.inertia_variation for c, k in CASES.items()} \
        if inertia_variations is None else inertia_variations
    return 1.0 / (1.0 + variations[case])


def _deg(x: float) -> str:
    """An RMS of ``e_R`` as the tilt of a single-axis error, ``asin(x)`` in degrees."""
    return measured(math.degrees(math.asin(min(max(x, 0.0), 1.0))), 3) + " deg"


def inertia_gain_mechanism(metric: str = "rms_R") -> Check:
    """The paper's mechanism for the inertia mismatch: where the gain ``J_n / J`` is raised
    (``GAIN_CASES``' case of the larger ``inversion_gain``), NDI+NDO's ``metric`` (1) grows
    above its deterministic nominal value (one-sample), (2) exceeds the lowered-gain case's
    (Welch, relative to it; the gain ratio beside it) and (3) grows beyond INDI's, which
    inverts the same ``J_n``: the per-realisation paired ``log(NDI+NDO / INDI)`` larger in
    the raised-gain case (Welch; effect: the difference of the log ratios)."""
    def check(s, th, values, _duration):
        missing = [c for c in GAIN_CASES if c not in s.inertia_variations]
        if missing:
            raise Missing(f"no inertia variation for case {missing[0]!r}")
        gain = {c: inversion_gain(c, s.inertia_variations) for c in GAIN_CASES}
        raised, lowered = sorted(GAIN_CASES, key=gain.__getitem__, reverse=True)
        g_up, g_down = gain[raised], gain[lowered]
        if g_up == g_down:
            raise Missing(f"{raised} and {lowered} have the same inertia: no gain to compare")
        values.update({f"{raised}.inversion_gain": g_up, f"{lowered}.inversion_gain": g_down,
                       "inversion_gain_ratio": g_up / g_down})
        unit, ndo = UNITS.get(metric, ""), law_label(NDO)
        (x, dx), (y, dy) = s.finite(raised, NDO, metric), s.finite("nominal", NDO, metric)
        st = unpaired_difference(x, y, dx + dy)
        grows = difference_part(st, st.mean_b, th, lambda e: stat_text(
            f"{ndo} {metric}", raised, "nominal", st, e), unit)
        record(values, f"{raised}_vs_nominal.{NDO}.{metric}", st, grows.effect)
        (z, dz) = s.finite(lowered, NDO, metric)
        st = unpaired_difference(x, z, dx + dz)
        indi_up, indi_down = (float(s.finite(c, INDI, metric)[0].mean()) for c in (raised,
                                                                                     lowered))
        values.update({f"{raised}_over_{lowered}.{NDO}.{metric}": ratio(st.mean_a, st.mean_b),
                       f"{raised}_over_{lowered}.{INDI}.{metric}": ratio(indi_up, indi_down)})
        amplified = difference_part(st, st.mean_b, th, lambda e: (
            stat_text(f"{ndo} {metric} (gain x{number(g_up, 3)} against x{number(g_down, 3)})",
                      raised, lowered, st, e)
            + f", {_deg(st.mean_a)} vs {_deg(st.mean_b)}; gain ratio x{number(g_up / g_down, 3)}"
            f" (one torque error amplified by the gain), {law_label(INDI)}'s ratio "
            f"x{number(ratio(indi_up, indi_down), 3)}"), unit)
        record(values, f"{raised}_vs_{lowered}.{NDO}.{metric}", st, amplified.effect)
        logs, dropped = {}, 0
        for case in (raised, lowered):
            a, b, drop = s.pairs(case, metric)
            if min(a.min(), b.min()) <= th.zero_floor:
                raise Missing(f"{metric} of case {case!r} is at the zero floor")
            logs[case], dropped = np.log(a / b), dropped + drop
        st = unpaired_difference(logs[raised], logs[lowered], dropped)
        own = difference_part(st, 1.0, th, lambda e: (
            f"log({ndo} / {law_label(INDI)}) of {metric}, paired per realisation: {raised} "
            f"{measured(st.mean_a, exact_zero=False)} (x{number(math.exp(st.mean_a), 3)}) vs "
            f"{lowered} {measured(st.mean_b, exact_zero=False)} "
            f"(x{number(math.exp(st.mean_b), 3)}), difference {signed_text(st.diff)}, "
            f"{t_text(st)}, {n_text(st)}"))
        record(values, f"{raised}_vs_{lowered}.log_ratio.{metric}", st, own.effect)
        return [grows, amplified, dataclasses.replace(own, ratio=math.exp(st.diff),
                                                      difference=st.diff, unit="log ratio")]
    return check
