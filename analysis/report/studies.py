"""The sweep studies in the report (MODEL.md S17): their prose, tables and figures.

``build_report`` runs the studies once (``studies.run.run_studies`` on one Dask client, or
in this process for the quick preset) and keeps their results in ``ReportContext.studies``;
each writer here (``write_study_tradeoff``, which also writes the bandwidth x r_cp
interaction section, ``write_study_verdicts``, ``write_study_mismatch``) hands its
study's result to its section writer, which writes
the study's figures (``figures/study_*.png``, ``report.study_figures``) and plain-number
CSV tables (``data/study_*.csv``) and returns its Markdown lines; every file a study
section writes is linked from its text. Every number and verdict in the text is computed
from the result; nothing is typed in. With the studies off (``--studies none``) the
writers return no line.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from indindo.blocks.parameters import CASES
from indindo.diagrams import registry

from ..claims import DEFAULT_THRESHOLDS, VERDICTS
from ..format import fixed, general, measured, percent, scientific
from ..outputs import atomic_savefig, atomic_write, csv_text
from ..studies.designs import (BANDWIDTH, CP_SCALE, CUTOFF, DEFAULT_BANDWIDTH_FACTOR,
                               STUDIES, InteractionSize, MismatchSize, TradeoffSize, VerdictSize)
from ..studies.reductions import (TRADEOFF_COLUMNS, ZERO_RELATIVE, InteractionMaps,
                                  MismatchMaps, TradeoffTables, VerdictTable, claim_where,
                                  product_share, sign_summary)
from ..studies.run import StudyResult
from .context import ReportContext, SectionOutput, section
from .study_figures import METRIC_TEXT

if TYPE_CHECKING:  # matplotlib is imported by the figure module, when a study is drawn
    from matplotlib.figure import Figure

__all__ = ["MISMATCH_FLOOR", "NO_GAP", "PRODUCT_SHARE", "VERDICT_SYMBOLS", "base_agreement",
           "base_agreement_sentence", "claim_sentence", "interaction_facts",
           "interaction_markdown", "linked_files", "study_runs", "study_wall_times",
           "verdict_factors", "verdict_markdown", "write_interaction_section",
           "write_mismatch_section",
           "write_study_mismatch", "write_study_sections", "write_study_tradeoff",
           "write_study_verdicts", "write_tradeoff_section", "write_verdict_section"]

DPI = 120
#: a verdict's symbol in the table (order of VERDICTS)
VERDICT_SYMBOLS = {"holds": "✔", "holds but negligible": "≈", "does not hold": "✘",
                   "reversed": "⇄", "not evaluated": "–"}
#: inertia rows whose sign changes are listed one by one (more: counted)
MAX_ROWS_LISTED = 4
#: an absolute INDI - NDI+NDO difference at most this (in the metric's unit) is rounding
#: (the claims' equivalence tolerance: a map without wind has RMS_R near 1e-14)
MISMATCH_FLOOR = DEFAULT_THRESHOLDS.equivalence_tolerance
#: a ratio within this factor of 1 (either way) is no gap (the linear section's tolerance)
NO_GAP = 1.1
#: the share of a log-ratio map's squared norm in its first singular value from which the
#: map reads as a bandwidth term times an r_cp term
PRODUCT_SHARE = 0.95


def _label(key: str) -> str:
    return registry.get(key).label


def _fmt(x: float, digits: int = 3) -> str:
    """``format.measured`` at the studies' three significant digits (rounding-level values
    print as ``< 1e-10``, the same on every CPU kind)."""
    return measured(x, digits)


def _pct(x: float) -> str:
    """A signed percentage with one decimal."""
    return percent(x, 1, tiny=False)


def _join(items: Sequence[str]) -> str:
    items = list(items)
    if not items:
        return "none"
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _save(fig: Figure, out: Path, name: str) -> str:
    """PNG of a study figure under ``out/figures``; its link, relative to ``out``."""
    path = atomic_savefig(fig, Path(out) / "figures" / f"{name}.png", dpi=DPI)
    fig.clear()
    return path.relative_to(out).as_posix()


def _table(out: Path, name: str, rows: Sequence[dict], columns: Sequence[str]) -> str:
    path = atomic_write(Path(out) / "data" / f"{name}.csv", csv_text(rows, columns))
    return path.relative_to(out).as_posix()


def study_runs(result: StudyResult) -> int:
    """The runs (lanes) of a study's sweep: realisations of every (point, case) times the
    controllers."""
    ds = result.dataset
    return int(np.sum(ds["n_realisations"].values)) * int(ds.sizes["controller"])


def _size_line(result: StudyResult) -> str:
    ds = result.dataset
    runs = study_runs(result)
    return (f"Sweep size: {ds.sizes['point']} points, {ds.sizes['case']} case(s), "
            f"{ds.sizes['controller']} controllers, {runs} runs of "
            f"T = {_fmt(result.size.duration)} s.")


# ====================================================================== study 1






def _law_sentences(tables: TradeoffTables, case: str, law: str) -> str:
    rows = [r for r in tables.rows if r["case"] == case and r["controller"] == law]
    ref = _label(tables.reference)
    parts = []
    for col, name in (("ratio_rms_R", "RMS_R"), ("ratio_rms_p_ss", "RMS_p_ss")):
        vals = np.array([r[col] for r in rows])
        ok = np.isfinite(vals)
        if not ok.any():
            parts.append(f"{name}: not available")
            continue
        best = rows[int(np.nanargmin(vals))]
        worst = rows[int(np.nanargmax(vals))]
        below = int(np.sum(vals[ok] < 1.0))
        parts.append(f"{name} / {ref} from {_fmt(best[col])} (k = {_fmt(best[BANDWIDTH])}, "
                     f"s = {_fmt(best[CUTOFF])}) to {_fmt(worst[col])} (k = "
                     f"{_fmt(worst[BANDWIDTH])}, s = {_fmt(worst[CUTOFF])}), below 1 at "
                     f"{below} of {int(ok.sum())} points")
    default = [r for r in rows if math.isclose(r[BANDWIDTH], DEFAULT_BANDWIDTH_FACTOR,
                                               rel_tol=1e-9) and r[CUTOFF] == 1.0]
    if default:
        d = default[0]
        parts.append(f"at the default (k = {_fmt(DEFAULT_BANDWIDTH_FACTOR)}, s = 1) "
                     f"{_fmt(d['ratio_rms_R'])} and {_fmt(d['ratio_rms_p_ss'])}")
    div = sum(r["n_diverged"] for r in rows)
    if div:
        parts.append(f"{div} diverged runs")
    return f"- {_label(law)}, {case}: " + "; ".join(parts) + "."


def write_tradeoff_section(result: StudyResult, out: Path | str) -> list[str]:
    """The robustness-bandwidth section: maps per case, the front, the tables.

    Writes ``figures/study_tradeoff_<case>.png``, ``figures/study_tradeoff_front.png``,
    ``data/study_tradeoff.csv`` (every law and grid point) and
    ``data/study_tradeoff_front.csv``; returns the Markdown lines.
    """
    from .study_figures import tradeoff_front_figure, tradeoff_map_figure

    out = Path(out)
    t: TradeoffTables = result.tables
    size: TradeoffSize = result.size
    ref = _label(t.reference)
    lines = ["## Robustness-bandwidth trade-off", "",
             f"The observer-based laws ({_join([_label(x) for x in t.laws])}) against {ref} "
             f"over the observer bandwidth factor k = λ / (2π f_c) (levels "
             f"{', '.join(_fmt(k) for k in t.bandwidth_factors)}; the default observer is "
             f"k = {_fmt(DEFAULT_BANDWIDTH_FACTOR)}, the matched one k = 1) and the filter "
             f"cut-off scale s (both cut-offs times s, levels "
             f"{', '.join(_fmt(x) for x in t.cutoff_scales)}; s = 1 is 30 Hz and 60 Hz), "
             f"in {_join(t.cases)}, {size.reps} realisations each, paired over "
             f"realisations (common random numbers). Ratios are the law's mean over "
             f"{ref}'s on the realisations both completed; RMS_dw is against {ref}. The "
             f"noise-induced variance of each estimate is computed from the frequency "
             f"analysis (H2 gains of the noise paths times the case's sensor variances for "
             f"the signals the law reads: the momentum and extended-state observers read "
             f"the true velocity and rate here, so their variance is 0), not simulated.",
             "", _size_line(result), ""]
    for case in t.cases:
        path = _save(tradeoff_map_figure(t, case), out, f"study_tradeoff_{case}")
        lines += [f"![trade-off maps, {case}]({path})", ""]
        lines += [_law_sentences(t, case, law) for law in t.laws] + [""]
    path = _save(tradeoff_front_figure(t), out, "study_tradeoff_front")
    lines += [f"Trade-off front: the grid points (every law, and {ref} once per cut-off, "
              f"since it does not read the observer bandwidth) not dominated in "
              f"{METRIC_TEXT[t.front_metric]}, noise-induced variance and energy together.",
              "", f"![trade-off front]({path})", ""]
    for case in t.cases:
        front = [r for r in t.front if r["case"] == case]
        total = sum(1 for r in t.rows if r["case"] == case)
        counts = {law: sum(1 for r in front if r["controller"] == law)
                  for law in (t.reference,) + t.laws}
        members = _join([f"{_label(k)} {n}" for k, n in counts.items() if n])
        lines.append(f"- {case}: {len(front)} of {total} points on the front ({members}).")
    rows_path = _table(out, "study_tradeoff", t.rows, TRADEOFF_COLUMNS)
    front_path = _table(out, "study_tradeoff_front", t.front, TRADEOFF_COLUMNS)
    lines += ["", f"Tables: [{rows_path}]({rows_path}), [{front_path}]({front_path}).", ""]
    return lines


# ====================================================================== study 4
def interaction_markdown(maps: InteractionMaps, case: str, law: str) -> str:
    """The ratio map of one case and law as a table: r_cp scales (rows) x bandwidth factors."""
    z = maps.ratio[(case, law)]
    lines = ["| r_cp scale, k: | " + " | ".join(_fmt(k) for k in maps.bandwidth_factors)
             + " |", "|---|" + "---|" * maps.bandwidth_factors.size]
    for j, c in enumerate(maps.cp_scales):
        lines.append(f"| {_fmt(c)} | " + " | ".join(_fmt(v) for v in z[j]) + " |")
    return "\n".join(lines)


def interaction_facts(maps: InteractionMaps, case: str, law: str) -> dict:
    """What the section says of one ratio map: its range, the r_cp = 0 row's range, the
    default and matched points, and the share of the log-ratio map a product explains."""
    z = maps.ratio[(case, law)]
    k, cp = maps.bandwidth_factors, maps.cp_scales

    def at(kk: float, cc: float) -> float:
        i = np.flatnonzero(np.isclose(k, kk, rtol=1e-9))
        j = np.flatnonzero(np.isclose(cp, cc, rtol=1e-9, atol=1e-12))
        return float(z[j[0], i[0]]) if i.size and j.size else math.nan

    zero = z[np.isclose(cp, 0.0, atol=1e-12)]
    log = np.log(np.where(z > 0, z, np.nan))
    return {"min": float(np.nanmin(z)) if np.isfinite(z).any() else math.nan,
            "max": float(np.nanmax(z)) if np.isfinite(z).any() else math.nan,
            "zero_row": (float(np.nanmin(zero)), float(np.nanmax(zero)))
            if zero.size and np.isfinite(zero).any() else None,
            "default": at(DEFAULT_BANDWIDTH_FACTOR, 1.0), "matched": at(1.0, 1.0),
            "share": product_share(log) if log.shape[0] > 1 and log.shape[1] > 1
            else math.nan}


def _interaction_sentence(maps: InteractionMaps, case: str, law: str) -> str:
    f = interaction_facts(maps, case, law)
    ref = _label(maps.reference)
    name = METRIC_TEXT[maps.metric]
    if not math.isfinite(f["min"]):
        return f"- {_label(law)}, {case}: no finite {name} ratio on the grid."
    parts = [f"{name} / {ref} from {_fmt(f['min'])} to {_fmt(f['max'])}"]
    if math.isfinite(f["default"]):
        parts.append(f"at the default (k = {_fmt(DEFAULT_BANDWIDTH_FACTOR)}, r_cp at its "
                     f"default) {_fmt(f['default'])}")
    if math.isfinite(f["matched"]):
        parts.append(f"matched (k = 1) {_fmt(f['matched'])}")
    none = None
    if f["zero_row"] is not None:
        lo, hi = f["zero_row"]
        none = lo >= 1 / NO_GAP and hi <= NO_GAP
        parts.append(f"at r_cp = 0 from {_fmt(lo)} to {_fmt(hi)} over every bandwidth ("
                     + ("no gap: within a factor " if none else "a gap remains: beyond a "
                        "factor ") + f"{_fmt(NO_GAP)} of 1)")
    share = f["share"]
    if math.isfinite(share):
        rank_one = share >= PRODUCT_SHARE
        verdict = ("the gap is the product of the two factors" if rank_one and none else
                   "close to a product, but with a gap at r_cp = 0 it is not the product of "
                   "the two factors alone" if rank_one and none is False else
                   "close to a product (no r_cp = 0 level to check)" if rank_one else
                   "the gap is not a product of the two factors")
        parts.append(f"a bandwidth term times an r_cp term explains {fixed(100 * share, 1)} % "
                     f"of the log ratio map (first singular value's share of its squared "
                     f"norm; " + ("at least" if rank_one else "below")
                     + f" {fixed(100 * PRODUCT_SHARE, 0)} %): "
                     + verdict)
    return f"- {_label(law)}, {case}: " + "; ".join(parts) + "."


def write_interaction_section(result: StudyResult, out: Path | str) -> list[str]:
    """The observer bandwidth x centre-of-pressure section: heat maps, a table per case
    and law, one computed sentence each. Writes ``figures/study_interaction.png`` and
    ``data/study_interaction.csv``."""
    from .study_figures import interaction_figure

    out = Path(out)
    maps: InteractionMaps = result.tables
    size: InteractionSize = result.size
    ref = _label(maps.reference)
    name = METRIC_TEXT[maps.metric]
    lines = ["## Observer bandwidth x centre of pressure", "",
             f"Where the orientation gap comes from: the observer-based laws "
             f"({_join([_label(x) for x in maps.laws])}) against {ref} over the observer "
             f"bandwidth factor k = λ / (2π f_c) (levels "
             f"{', '.join(_fmt(k) for k in maps.bandwidth_factors)}; default "
             f"k = {_fmt(DEFAULT_BANDWIDTH_FACTOR)}, matched k = 1) times the drag torque's "
             f"lever r_cp (multiples {', '.join(_fmt(c) for c in maps.cp_scales)} of its "
             f"default; 0 puts the drag force through the centre of mass), in "
             f"{_join(list(maps.cases))}, {size.reps} realisations each. Each cell is the "
             f"paired ratio of the law's mean {name} over {ref}'s (common random numbers).",
             "", _size_line(result), ""]
    path = _save(interaction_figure(maps), out, "study_interaction")
    lines += [f"![bandwidth x r_cp ratio maps]({path})", ""]
    rows = []
    for case in maps.cases:
        for law in maps.laws:
            lines += [f"{_label(law)} / {ref}, {name}, {case}:", "",
                      interaction_markdown(maps, case, law), "",
                      _interaction_sentence(maps, case, law), ""]
            z = maps.ratio[(case, law)]
            for j, c in enumerate(maps.cp_scales):
                for i, k in enumerate(maps.bandwidth_factors):
                    rows.append({"case": case, "controller": law, BANDWIDTH: float(k),
                                 CP_SCALE: float(c), f"ratio_{maps.metric}": float(z[j, i]),
                                 f"{maps.metric}_{maps.reference}":
                                     float(maps.reference_mean[case][j, i])})
    csv = _table(out, "study_interaction", rows, list(rows[0]) if rows else [])
    lines += [f"Table: [{csv}]({csv}).", ""]
    return lines


# ====================================================================== study 2
def verdict_markdown(table: VerdictTable) -> str:
    """The claims x points table: verdict symbol and effect per cell, points as P0..Pn."""
    head = "| claim | " + " | ".join(f"P{j}" for j in range(len(table.labels))) + " |"
    lines = [head, "|---|" + "---|" * len(table.labels)]
    for i, claim in enumerate(table.claims):
        cells = []
        for j in range(len(table.labels)):
            verdict = VERDICTS[int(table.codes[i, j])]
            eff = table.effects[i, j]
            cells.append(VERDICT_SYMBOLS[verdict] + ("" if not math.isfinite(eff)
                                                     else " " + percent(eff, 0, tiny=False,
                                                                        unit="%")))
        lines.append(f"| `{claim}` | " + " | ".join(cells) + " |")
    return "\n".join(lines)




def claim_sentence(table: VerdictTable, claim: str) -> str:
    """Where a claim holds, is negligible, fails, flips (computed from the table)."""
    w = claim_where(table, claim)
    parts = [f"`{claim}`: {w['base'] or 'no base point'} at the base"]
    for verdict, text in (("holds", "holds at"), ("holds but negligible", "negligible at"),
                          ("does not hold", "does not hold at"), ("reversed", "reversed at"),
                          ("not evaluated", "not evaluated at")):
        where = [lab for lab in w["by_verdict"][verdict] if lab != "base"]
        if where and verdict != w["base"]:
            parts.append(f"{text} {_join(where)}")
    parts.append("no factor changes its verdict" if not w["flips"] else
                 f"{len(w['flips'])} of {len(table.labels) - 1} points change it")
    return "- " + "; ".join(parts) + "."


def verdict_factors(size: VerdictSize) -> list[str]:
    """The factors of the verdict sweep as the section names them (those with levels)."""
    out = []
    if size.bandwidth_scales or size.matched:
        levels = ([f"times {', '.join(_fmt(x) for x in size.bandwidth_scales)} of its default"]
                  if size.bandwidth_scales else []) + (
                     ["matched to the cut-offs"] if size.matched else [])
        out.append(f"the observer bandwidth ({_join(levels)})")
    if size.cp_scales:
        out.append(f"the centre of pressure r_cp (times "
                   f"{', '.join(_fmt(x) for x in size.cp_scales)})")
    if size.tau_scales:
        out.append(f"the wind correlation time tau_w (times "
                   f"{', '.join(_fmt(x) for x in size.tau_scales)})")
    if size.noisy_state_feedback:
        out.append("noisy state feedback on")
    if size.no_synchronisation:
        out.append("INDI's synchronisation off")
    if size.vehicle_options:
        out.append(f"the realistic-vehicle options one by one "
                   f"({_join(list(size.vehicle_options))})")
    return out


def write_verdict_section(result: StudyResult, out: Path | str) -> list[str]:
    """The what-decides-each-verdict section: table, heat map, one sentence per claim.

    Writes ``figures/study_verdicts.png`` and ``data/study_verdicts.csv``.
    """
    from .study_figures import verdict_figure

    out = Path(out)
    table: VerdictTable = result.tables
    size: VerdictSize = result.size
    lines = ["## What decides each verdict", "",
             f"One factor at a time around the defaults, on {_join(list(size.cases))} with "
             f"the paper's pair, {size.reps} realisations per stochastic case: "
             + _join(verdict_factors(size))
             + ". Symbols: " + ", ".join(f"{VERDICT_SYMBOLS[v]} {v}" for v in VERDICTS)
             + "; the number is the claim's effect (relative, in the claimed direction).",
             "", _size_line(result), "",
             "Points: " + "; ".join(f"P{j} {lab}" for j, lab in enumerate(table.labels)) + ".",
             "", verdict_markdown(table), ""]
    path = _save(verdict_figure(table), out, "study_verdicts")
    lines += [f"![verdicts of every claim at every point]({path})", ""]
    lines += [claim_sentence(table, c) for c in table.claims]
    n_fixed = sum(1 for c in table.claims if not claim_where(table, c)["flips"])
    lines += ["", f"{n_fixed} of {len(table.claims)} claims keep their base verdict at every "
                  f"point."]
    rows = [{"claim": c, "point": j, "label": lab,
             "verdict": VERDICTS[int(table.codes[i, j])],
             "verdict_code": int(table.codes[i, j]), "effect": float(table.effects[i, j]),
             "t": float(table.t[i, j])}
            for i, c in enumerate(table.claims) for j, lab in enumerate(table.labels)]
    csv = _table(out, "study_verdicts", rows, ("claim", "point", "label", "verdict",
                                                "verdict_code", "effect", "t"))
    lines += ["", f"Table: [{csv}]({csv}).", ""]
    return lines


# ====================================================================== study 3


def _changes(values) -> str:
    if values is None:
        return "not on the grid"
    return "none" if not values else _join([_pct(v) for v in values])


def write_mismatch_section(result: StudyResult, out: Path | str) -> list[str]:
    """The mass x inertia mismatch section. Writes ``figures/study_mismatch.png`` and
    ``data/study_mismatch.csv``."""
    from .study_figures import mismatch_figure

    out = Path(out)
    maps: MismatchMaps = result.tables
    size: MismatchSize = result.size
    linear = result.extra.get("linear")
    n = f"{maps.dm.size} x {maps.dJ.size}"
    lines = ["## Mass x inertia mismatch map", "",
             f"INDI - NDI+NDO over mass and inertia variation from "
             f"{percent(size.low, 0, tiny=False)} to {percent(size.high, 0, tiny=False)} "
             f"({n} grid"
             + ("; the cluster preset takes 21 x 21" if maps.dm.size < 21 else "")
             + f"), on the wind and sensors of {size.case}"
             + (" (no wind, ideal sensors: deterministic, one realisation)"
                if CASES[size.case].is_deterministic else f", {size.reps} realisations")
             + " paired over common random numbers (the mismatch of the case is replaced by "
             "the grid's; the wind tilts the vehicle, so the attitude error is more than "
             "rounding), on the steady-state metrics (the start-up transient is the same "
             "reference step at every point). Relative differences at most "
             f"{scientific(ZERO_RELATIVE, 0)}, and absolute ones at most the floor "
             f"{scientific(MISMATCH_FLOOR, 0)} (in the metric's unit), count as zero "
             "(rounding).", "", _size_line(result), ""]
    path = _save(mismatch_figure(maps, linear), out, "study_mismatch")
    lines += [f"![mismatch map]({path})", ""]
    floored = _floored(maps)
    for metric in maps.relative:
        rel = floored.relative[metric]
        if np.all(rel[np.isfinite(rel)] == 0):
            lines.append(f"- {METRIC_TEXT[metric]}: every difference INDI - NDI+NDO is at most "
                         f"the floor {scientific(MISMATCH_FLOOR, 0)}: "
                         "no effect above rounding on this grid.")
            continue
        s = sign_summary(floored, metric)
        k = int(np.nanargmax(np.abs(rel)))
        j, i = np.unravel_index(k, rel.shape)
        lines.append(
            f"- {METRIC_TEXT[metric]}: INDI lower at {s['negative']}, NDI+NDO lower at "
            f"{s['positive']}, equal at {s['zero']} of {rel.size} points; largest relative "
            f"difference {_pct(float(rel[j, i]))} at dm = "
            f"{percent(maps.dm[i], 0, tiny=False)}, dJ = "
            f"{percent(maps.dJ[j], 0, tiny=False)}. Sign changes along the mass axis (dJ = 0): "
            f"{_changes(s['along_mass'])}; along the inertia axis (dm = 0): "
            f"{_changes(s['along_inertia'])}; along dm = dJ: "
            f"{_changes(s['along_diagonal'])}.")
        practical = DEFAULT_THRESHOLDS.practical_threshold
        n_large = int(np.sum(np.abs(rel[np.isfinite(rel)]) >= practical))
        lines.append(f"  At {n_large} of {rel.size} points the difference reaches the claims' "
                     f"practical threshold ({general(100 * practical)} %).")
        rows_with = {dj: c for dj, c in s["rows"].items() if c}
        if 0 < len(rows_with) <= MAX_ROWS_LISTED:
            lines.append("  Per inertia row, the mass variations of a sign change: "
                         + "; ".join(f"dJ = {percent(dj, 0, tiny=False)}: {_changes(c)}"
                                     for dj, c in rows_with.items()) + ".")
        elif rows_with:
            lines.append(f"  {len(rows_with)} of {len(s['rows'])} inertia rows change sign "
                         f"along the mass axis (each point's difference: the table).")
    if linear is not None:
        lines += [""] + _linear_lines(linear, maps.dm, maps.dJ)
    rows = []
    rho = (linear or {}).get("rho", {})
    for j, dj in enumerate(maps.dJ):
        for i, dmv in enumerate(maps.dm):
            row = {"mass_variation": float(dmv), "inertia_variation": float(dj)}
            for m in maps.maps:
                row[f"{m}_indi"] = float(maps.indi[m][j, i])
                row[f"{m}_ndi_ndo"] = float(maps.ndo[m][j, i])
                row[f"{m}_difference"] = float(maps.maps[m][j, i])
                row[f"{m}_relative"] = float(maps.relative[m][j, i])
            for c, r in rho.items():
                row[f"rho_{c}"] = float(r[j, i])
            for c, r in (linear or {}).get("rho_inner", {}).items():
                row[f"rho_inner_{c}"] = float(r[j, i])
            rows.append(row)
    csv = _table(out, "study_mismatch", rows, list(rows[0]) if rows else [])
    lines += ["", f"Table: [{csv}]({csv}).", ""]
    return lines


def _linear_lines(linear: dict, dm: np.ndarray, dJ: np.ndarray) -> list[str]:
    """The linear stability bullets: the full spectral radius (the outer loop's slowest
    root), the inner loop's with the outer-loop roots removed, the boundaries."""
    lines = []
    s_slow, z_slow = linear.get("outer_slowest", (math.nan, math.nan))
    for ctrl, rho in linear["rho"].items():
        b = linear["boundary"].get(ctrl, {})
        inside = bool(np.nanmax(rho) >= 1.0)
        pinned = bool(np.nanmax(np.abs(rho - z_slow)) <= 1e-6)
        text = (f"- Linear stability, {_label(ctrl)}: spectral radius of the linearised hover "
                f"step from {fixed(np.nanmin(rho), 6)} to {fixed(np.nanmax(rho), 6)} on the grid"
                + (f", the outer attitude loop's slowest root (s = {_fmt(s_slow)} rad/s, "
                   f"|z| = {fixed(z_slow, 6)}), which no mismatch moves" if pinned else "")
                + " (" + ("the boundary rho = 1 crosses the grid, drawn in the figure"
                          if inside else "stable everywhere on it, so no boundary is drawn")
                + ")")
        inner = linear.get("rho_inner", {}).get(ctrl)
        if inner is not None:
            j, i = np.unravel_index(int(np.nanargmax(inner)), inner.shape)
            text += (f". With the outer loop's roots removed, the inner (inversion and "
                     f"estimation) loop's spectral radius goes from {fixed(np.nanmin(inner), 6)} "
                     f"to {fixed(np.nanmax(inner), 6)} (largest at dm = "
                     f"{percent(dm[i], 0, tiny=False)}, dJ = {percent(dJ[j], 0, tiny=False)})")
        lines.append(text + "; boundary along the mass " + _changes_one(b.get("mass"))
                     + ", the inertia " + _changes_one(b.get("inertia")) + ", both "
                     + _changes_one(b.get("both")) + ".")
    return lines


def _floored(maps: MismatchMaps) -> MismatchMaps:
    """The maps with every difference at most ``MISMATCH_FLOOR`` in magnitude set to 0."""
    rel = {m: np.where(np.abs(maps.maps[m]) <= MISMATCH_FLOOR, 0.0, r)
           for m, r in maps.relative.items()}
    return dataclasses.replace(maps, relative=rel)


def _changes_one(v) -> str:
    return "not found in the search range" if v is None else f"at {_pct(v)}"


def write_study_sections(results: dict, out: Path | str) -> list[str]:
    """The studies' sections (``run_studies``'s result) in report order. The text holds
    no wall time (the report keeps those in its run information: ``study_wall_times``)."""
    lines = write_tradeoff_section(results["tradeoff"], out)
    if "interaction" in results:
        lines += write_interaction_section(results["interaction"], out)
    lines += write_verdict_section(results["verdicts"], out)
    lines += write_mismatch_section(results["mismatch"], out)
    return lines


def study_wall_times(results: dict) -> dict[str, float]:
    """Wall time [s] of each study and of all of them (``run_studies``'s result)."""
    out = {f"study_{k}": float(results[k].wall_time) for k in STUDIES if k in results}
    if "wall_time" in results:
        out["studies"] = float(results["wall_time"])
    return out


# ====================================================================== the writers
#: a Markdown link or image target that is a file of the report (no URL, no anchor)
_LINK = re.compile(r"\]\(([^)#\s]+)\)")


def linked_files(out: Path, lines: list[str]) -> list[Path]:
    """The files under ``out`` that ``lines`` link, in order of first mention."""
    targets = [t for line in lines for t in _LINK.findall(line) if "://" not in t]
    return [Path(out) / t for t in dict.fromkeys(targets)]


def _study_section(ctx: ReportContext, key: str,
                   write: Callable[[object, Path], list[str]]) -> SectionOutput:
    if key not in ctx.studies:
        return section([])
    lines = write(ctx.studies[key], ctx.out)
    return section(lines, linked_files(ctx.out, lines))


def write_study_tradeoff(ctx: ReportContext) -> SectionOutput:
    """The robustness-bandwidth trade-off (``write_tradeoff_section``), then the observer
    bandwidth x centre-of-pressure map (``write_interaction_section``) when it ran."""
    out = _study_section(ctx, "tradeoff", write_tradeoff_section)
    more = _study_section(ctx, "interaction", write_interaction_section)
    return section([*out.lines, *more.lines], [*out.files, *more.files])


def base_agreement(table: VerdictTable, claims) -> tuple[int, int, list[str]]:
    """How many claims the verdict study's base point decides as the claims table does:
    (agreeing, compared, text of each that differs)."""
    if "base" not in table.labels:
        return 0, 0, []
    agree, differ = 0, []
    for r in claims:
        if r.key not in table.claims:
            continue
        v = table.verdict(r.key, "base")
        if v == r.verdict:
            agree += 1
        else:
            differ.append(f"`{r.key}` ({v} at the base point, {r.verdict} in the table)")
    return agree, agree + len(differ), differ


def base_agreement_sentence(table: VerdictTable, claims, reps: int, reps_table: str) -> str:
    """The sentence that says whether the base point reproduces the claims table."""
    agree, n, differ = base_agreement(table, claims)
    if n == 0:
        return "The study has no base point to set against the claims table."
    text = (f"The base point ({reps} realisations per stochastic case) gives the claims "
            f"table's verdict ({reps_table}) on {agree} of {n} claims")
    if not differ:
        return text + ": a change of verdict at a point is the factor's."
    return (text + "; it differs on " + _join(differ) + ". For those claims a change at a "
            "point mixes the factor's effect with the smaller number of realisations.")


def write_study_verdicts(ctx: ReportContext) -> SectionOutput:
    """What decides each verdict (``write_verdict_section``), and whether its base point
    reproduces the claims table."""
    out = _study_section(ctx, "verdicts", write_verdict_section)
    if "verdicts" not in ctx.studies:
        return out
    result = ctx.studies["verdicts"]
    reps_table = (f"{ctx.reps} realisations" if ctx.reps is not None
                  else "each case's own realisations")
    sentence = base_agreement_sentence(result.tables, ctx.claims, result.size.reps, reps_table)
    return section([*out.lines, sentence, ""], out.files)


def write_study_mismatch(ctx: ReportContext) -> SectionOutput:
    """The mass x inertia mismatch map (``write_mismatch_section``)."""
    return _study_section(ctx, "mismatch", write_mismatch_section)
