"""Every registered law on the cases: what each law reads, its metrics, the lowest per case.

The laws run in the base campaign beside the paper's pair, on the same wind and noise;
the claims read the paper's pair only.
"""

from __future__ import annotations

import math
from typing import Sequence

from indindo.blocks.parameters import Case, Settings
from indindo.diagrams import registry

from ..claims import EQUIVALENCE_RELATIVE_TOLERANCE, EQUIVALENCE_TOLERANCE
from ..format import measured, number, scientific
from .context import (METRIC_NAMES, ReportContext, SectionOutput, count_word, img,
                             save_figure, section)
from .paper import summary_csv_path

__all__ = ["LAW_METRICS", "LAW_RANKED", "exposure", "exposure_sentence", "laws_markdown",
           "laws_summary", "lowest_laws", "worst_sensor", "write_laws", "write_laws_figures"]

#: the metrics of the comparison of every law (then RMS_dw against the reference)
LAW_METRICS = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy")
#: metrics whose lowest value per case the comparison names
LAW_RANKED = ("rms_p", "rms_R")


# ------------------------------------------------------------------ numbers
def worst_sensor(cases: Sequence[Case]):
    """The noisiest IMU among the cases (largest var_a + var_g, then largest biases)."""
    return max((c.sensor for c in cases),
               key=lambda q: (q.var_acc + q.var_gyro, abs(q.bias_acc) + abs(q.bias_gyro)))


def exposure(reads: str, settings: Settings, cases: Sequence[Case]) -> tuple[bool, str]:
    """What reading ``reads`` (an entry of ``registry.READS``) exposes a law to.

    Returns ``(sensor_error, phrase)``: whether IMU bias or noise reaches the law through
    this signal, and the phrase saying what. The differentiated gyro's noise is that of
    the noisiest IMU among ``cases`` (MODEL.md S5) at the sample time of ``settings``.
    """
    if reads == "accelerometer":
        return True, "the accelerometer's bias b_a and noise var_a"
    if reads == "gyro":
        return True, "the gyro's bias b_g and noise var_g"
    if reads == "differentiated gyro":
        sigma = math.sqrt(2.0 * worst_sensor(cases).var_gyro) / settings.sample_time
        return True, ("the gyro's noise amplified by the backward difference (standard "
                      f"deviation sqrt(2 var_g) / Ts = {number(sigma)} rad/s^2 before any "
                      "filter), while a constant gyro bias cancels in the difference")
    if reads == "true velocity or rate":
        if settings.options.noisy_state_feedback:
            return True, ("the gyro's bias and noise through the fed-back rate "
                          "(noisy_state_feedback = true; the velocity stays true)")
        return False, "the true velocity and rate (noisy_state_feedback = false)"
    if reads == "applied wrench":
        return False, "the applied wrench F u_k-1 (known exactly in this model)"
    raise ValueError(f"reads must be one of {registry.READS}, got {reads!r}")


def exposure_sentence(label: str, reads: Sequence[str], settings: Settings,
                      cases: Sequence[Case]) -> str:
    """One sentence: which sensor errors reach the law ``label`` through what it reads."""
    parts = [exposure(r, settings, cases) for r in reads]
    seen = [text for err, text in parts if err]
    exact = [text for err, text in parts if not err]
    clean = (" and ".join(exact) + (" carry" if len(exact) > 1 else " carries")
             + " no sensor error") if exact else ""
    if not seen:
        return (f"No IMU bias or noise reaches {label} through what it reads: "
                + clean + ".")
    return f"{label} sees " + "; ".join(seen) + (f"; {clean}" if clean else "") + "."


def lowest_laws(rows: Sequence[dict], metric: str) -> tuple[list[str], float]:
    """Keys of the rows with the lowest finite ``metric`` and that value (NaN and no key
    when none is finite). Rows within the claims' equivalence tolerances of the lowest
    (relative, or absolute for values at rounding level) tie with it."""
    finite = [(float(r[metric]), r["controller"]) for r in rows
              if math.isfinite(float(r.get(metric, math.nan)))]
    if not finite:
        return [], math.nan
    low = min(v for v, _ in finite)
    tol = max(EQUIVALENCE_RELATIVE_TOLERANCE * abs(low), EQUIVALENCE_TOLERANCE)
    return [k for v, k in finite if v - low <= tol], low


def laws_summary(summary: Sequence[dict], laws: Sequence[str], cases: Sequence[Case],
                 settings: Settings, reference: str) -> dict:
    """Everything the comparison of every law prints, computed from the campaign summary.

    Parameters
    ----------
    summary : the base campaign's summary rows (they may hold more controllers).
    laws : registry keys compared, in this order.
    cases : the cases run (their IMUs give the numbers of the exposure sentences).
    settings : the base settings (sample time, ``noisy_state_feedback``).
    reference : the campaign's reference controller (``rms_dw_vs_<reference>``).

    Returns
    -------
    dict with ``reference``, ``laws`` (key, label, reads, exposure per law), ``rows``
    (per case and law: the metrics, their standard deviations, realisations, divergences)
    and ``lowest`` (per case and ranked metric: the lowest law(s) and value).
    """
    dw = f"rms_dw_vs_{reference}"
    keep = set(laws)
    metrics = LAW_METRICS + (dw,)
    rows = [{"case": r["case"], "controller": r["controller"], "n_reps": int(r["n_reps"]),
             "n_diverged": int(r["n_diverged"]),
             **{m: float(r.get(m, math.nan)) for m in metrics},
             **{f"{m}_std": float(r.get(f"{m}_std", math.nan)) for m in metrics}}
            for r in summary if r["controller"] in keep]
    order = {k: i for i, k in enumerate(laws)}
    case_order = list(dict.fromkeys(r["case"] for r in rows))
    rows.sort(key=lambda r: (case_order.index(r["case"]), order[r["controller"]]))
    lowest = {}
    for case in case_order:
        of_case = [r for r in rows if r["case"] == case]
        lowest[case] = {m: dict(zip(("keys", "value"), lowest_laws(of_case, m)))
                        for m in LAW_RANKED}
    entries = []
    for key in laws:
        e = registry.get(key)
        entries.append({"key": key, "label": e.label, "reads": list(e.reads),
                        "exposure": exposure_sentence(e.label, e.reads, settings, cases)})
    q = worst_sensor(cases)
    imu = {"name": q.name, "bias_acc": q.bias_acc, "var_acc": q.var_acc,
           "bias_gyro": q.bias_gyro, "var_gyro": q.var_gyro}
    return {"reference": reference, "reference_label": registry.get(reference).label,
            "laws": entries, "rows": rows, "lowest": lowest, "imu": imu,
            "relative_tolerance": EQUIVALENCE_RELATIVE_TOLERANCE,
            "absolute_tolerance": EQUIVALENCE_TOLERANCE}


def _cell(row: dict, metric: str) -> str:
    """``mean ± std`` (no spread for a single realisation)."""
    std = row[f"{metric}_std"]
    return measured(row[metric]) + (f" ± {measured(std, 2)}" if row["n_reps"] > 1 else "")


def laws_markdown(ls: dict) -> str:
    """The tables and sentences of the comparison of every law (``laws_summary``)."""
    labels = {e["key"]: e["label"] for e in ls["laws"]}
    ref = ls["reference_label"]
    dw = f"rms_dw_vs_{ls['reference']}"
    imu = ls["imu"]
    L = ["### Signals each law reads\n",
         "Beyond the state feedback of the shared outer loop (MODEL.md S7), each law reads "
         "the signals below; they decide what sensor bias and noise reach its wrench, so "
         "the comparison reads them beside the numbers. The noisiest IMU of the cases run "
         f"is `{imu['name']}` (MODEL.md S5): b_a = {number(imu['bias_acc'])} m/s^2, "
         f"var_a = {number(imu['var_acc'])} (m/s^2)^2, b_g = {number(imu['bias_gyro'])} rad/s, "
         f"var_g = {number(imu['var_gyro'])} (rad/s)^2.\n",
         "| law | key | reads | what that exposes it to |", "|---|---|---|---|"]
    for e in ls["laws"]:
        L.append(f"| {e['label']} | `{e['key']}` | {', '.join(e['reads'])} | "
                 f"{e['exposure']} |")
    L.append("")
    L.append("### Metrics per case and law\n")
    L.append("Mean ± standard deviation over realisations (the same wind and noise for "
             f"every law of a realisation); RMS_dw vs {ref} is RMS(w_law - w_{ref}) of a "
             f"realisation (0 for {ref} itself).\n")
    L.append("| case | law | realisations | diverged | "
             + " | ".join(METRIC_NAMES[m] for m in LAW_METRICS) + f" | RMS_dw vs {ref} |")
    L.append("|" + "---|" * (5 + len(LAW_METRICS)))
    for r in ls["rows"]:
        L.append(f"| {r['case']} | {labels[r['controller']]} | {r['n_reps']} | "
                 f"{r['n_diverged']} | "
                 + " | ".join(_cell(r, m) for m in LAW_METRICS + (dw,)) + " |")
    L.append("")
    L.append("### Lowest tracking error per case\n")
    L.append(f"Laws within a relative {scientific(ls['relative_tolerance'], 0)} (or an "
             f"absolute {scientific(ls['absolute_tolerance'], 0)}, for values at rounding "
             "level) of the lowest mean are named together.\n")
    for case, best in ls["lowest"].items():
        parts = []
        for m in LAW_RANKED:
            keys, value = best[m]["keys"], best[m]["value"]
            who = ", ".join(labels[k] for k in keys) if keys else "none (no finite value)"
            parts.append(f"{METRIC_NAMES[m]} {who} ({measured(value)})")
        L.append(f"- {case}: lowest " + "; lowest ".join(parts))
    return "\n".join(L)


# ------------------------------------------------------------------ figures
def write_laws_figures(ctx: ReportContext) -> dict[str, list]:
    """``laws_rms``, ``laws_dw`` (when a law differs from the reference) and
    ``laws_energy``: their paths by key."""
    from . import figures as fg

    summary, names, laws = ctx.base.summary, ctx.case_names, ctx.laws
    info = {"laws_rms": save_figure(fg.fig_rms_bars(summary, names, controllers=laws),
                                    ctx.figures / "laws_rms")}
    if any(k != ctx.reference for k in laws):
        info["laws_dw"] = save_figure(fg.fig_wrench_difference_vs(summary, names, laws,
                                                                  ctx.reference),
                                      ctx.figures / "laws_wrench_difference")
    info["laws_energy"] = save_figure(fg.fig_energy(summary, names, controllers=laws),
                                      ctx.figures / "laws_energy")
    return info


# ------------------------------------------------------------------ the section
def write_laws(ctx: ReportContext) -> SectionOutput:
    """The comparison of every law (nothing when no law is compared)."""
    laws = ctx.laws
    if not laws:
        return section([])
    ls = laws_summary(ctx.base.summary, laws, [cc.case for cc in ctx.cases], ctx.settings,
                      ctx.reference)
    info = write_laws_figures(ctx)
    L = ["## Every registered law on the cases\n",
         f"{count_word(len(laws)).capitalize()} law{'s' if len(laws) > 1 else ''} "
         "of the registry ("
         + ", ".join(f"{registry.get(k).label} `{k}`" for k in laws)
         + ") ran in the base campaign on the same wind and noise as the paper's "
         "controllers; the claims above read the paper's pair only. Files: the "
         "rows of every law are in "
         f"[summary.csv]({ctx.rel(summary_csv_path(ctx))}).\n",
         laws_markdown(ls), "", "### Figures\n"]
    for key, alt in (("laws_rms", "RMS per law"),
                     ("laws_dw", f"wrench difference to {ls['reference_label']}"),
                     ("laws_energy", "wrench energy per law")):
        if key in info:
            L.append(img(ctx.out, info[key], alt))
            L.append("")
    L.append("Bars: mean over realisations; error bars: one standard deviation; the "
             "wrench difference and the energy on a log scale.\n")
    return section(L, list(info.values()))
