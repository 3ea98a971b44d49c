"""``indindo report``: one command reproduces the paper's figures and checks its claims.

It runs the campaign once (six cases x realisations) with the paper's controllers
(``--controllers``, default the paper's pair) and every law compared (``--laws``, default
every registered controller) on the same wind and noise, the campaign once per ablation
(one modelling choice changed at a time, the paper's controllers only), the analyses of
the other modules that exist (``analysis.symbolic``, ``analysis.frequency``,
``analysis.linear``), and writes a self-contained Markdown report::

    OUT/report.md            links everything below
    OUT/data/                metrics.csv, summary.csv (S14), summary.md, claims.csv,
                             ablations.csv, ablation_claims.csv
    OUT/figures/             fig1 ... fig7 (the paper's numbers), the time histories and
                             laws_* (every law compared) (PNG, some SVG)
    OUT/diagrams/            connection tables of both loops
    OUT/analyses/            the sections written by the other analysis modules
    OUT/run_info.md          wall times, git commit, output folder: the only file that
                             varies between two runs of the same code, settings and seed

Every number in the report is computed by this run. The paper's claims are checked on
the paper's pair only (``analysis.claims``); with common random numbers its numbers are
those of a campaign of the pair alone. ``--quick`` (0.5 s horizon, two realisations)
exists for tests.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import inspect
import math
import platform
import re
import shlex
import subprocess
import time
import traceback
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from indindo.blocks.allocation import allocation_inverse, allocation_matrix
from indindo.blocks.exogenous import exogenous_sequences
from indindo.blocks.parameters import (DEFAULT_SETTINGS, WIND_MODELS, Case, ObserverGains,
                                       Platform, Settings)
from indindo.blocks.vehicle import RotorLimits
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS
from indindo.diagrams.loops import make_loop

from .campaign import (DEFAULT_REFERENCE, CampaignCase, CampaignResult, Progress,
                       add_campaign_arguments, add_limit_arguments, cases_and_settings,
                       controllers_from_args, limits_from_args, run_campaign, write_csv,
                       write_tables)
from .claims import (EQUIVALENCE_RELATIVE_TOLERANCE, EQUIVALENCE_TOLERANCE, HOLDS,
                     NOT_EVALUATED, ClaimResult, claims_markdown, evaluate_claims)
from .outputs import atomic_savefig, atomic_write

DPI = 120            # keeps the committed report small (figures ~50-300 kB each)
RECORD_EVERY = 10    # recorded trajectories keep every 10th step (1 ms)
QUICK_DURATION = 0.5     # [s] horizon of --quick
QUICK_REPS = 2
DEFAULT_HISTORY_CASE = "combined_stress"
RUN_INFO = "run_info.md"  # the one file with what varies between runs (wall times, commit)
MODEL_REFERENCE = "docs/MODEL.md"
CLAIMS_COLUMNS = ("variant", "key", "verdict", "statement", "source", "evidence")
ABLATION_COLUMNS = ("variant", "case", "controller", "metric", "base", "value", "ratio")
METRIC_NAMES = {"rms_p": "RMS_p [m]", "rms_R": "RMS_R", "rms_p_ss": "RMS_p_ss [m]",
                "rms_R_ss": "RMS_R_ss", "energy": "E_w [N^2 s]", "rms_dw": "RMS_dw"}
#: the metrics of the comparison of every law (then RMS_dw against the reference)
LAW_METRICS = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy")
#: metrics whose lowest value per case the comparison names
LAW_RANKED = ("rms_p", "rms_R")
#: per-run columns of the realistic-vehicle metrics the section on a real vehicle reads
VEHICLE_COLUMNS = ("force_peak", "force_ss", "torque_peak", "torque_ss",
                   "frac_negative_thrust", "frac_beyond_limits", "u_peak_over_max",
                   "asked_beyond_limits")
#: metrics of the laws under the realistic vehicle beside the base
REALISTIC_METRICS = ("rms_p", "rms_R", "energy", "frac_at_limit")
#: the ablation that runs every law of the comparison
REALISTIC_VARIANT = "realistic_vehicle"
LINE_STYLE_NAMES = {"-": "solid", "--": "dashed", "-.": "dash-dotted", ":": "dotted"}


@dataclass(frozen=True)
class Variant:
    """An ablation: the base settings with one modelling choice changed.

    ``every_law``: run every law of the comparison too (else the paper's figures'
    controllers only).
    """

    key: str
    label: str
    apply: Callable[[Settings], Settings]
    every_law: bool = False


VARIANTS: tuple[Variant, ...] = (
    Variant("no_sync", "synchronize = false (INDI uses w_f = w_k-1, MODEL.md S8)",
            lambda s: s.with_options(synchronize=False)),
    Variant("observer_matched",
            "observer matched to the filters, lambda = 2 pi f_c (MODEL.md S9)",
            lambda s: replace(s, observer=ObserverGains.matched_to(s.filters))),
    Variant("noisy_feedback",
            "noisy_state_feedback = true (gyro in MODEL.md S7 and the model terms, S5)",
            lambda s: s.with_options(noisy_state_feedback=True)),
    Variant(REALISTIC_VARIANT,
            "realistic vehicle: rotor limits at thrust-to-weight 2.5, rotor lag with measured "
            "speed, specific-force accelerometer, one sample of IMU and command latency "
            "(MODEL.md S16)",
            lambda s: s.with_vehicle("realistic"), every_law=True),
)

#: (module, title, file it writes) of the other analyses included when present
SECTIONS: tuple[tuple[str, str, str], ...] = (
    ("indindo.analysis.symbolic", "Nominal equivalence, symbolic", "equivalence.md"),
    ("indindo.analysis.frequency", "Observer vs filter in the frequency domain",
     "frequency.md"),
    ("indindo.analysis.linear", "Closed-loop linearisation", "linear.md"),
)


# ------------------------------------------------------------------ helpers
def _fmt(x: float, digits: int = 4) -> str:
    if not isinstance(x, (int, float)) or isinstance(x, bool):
        return str(x)
    if not math.isfinite(x):
        return "nan"
    if x == 0:
        return "0"
    return f"{x:.{digits}g}" if 1e-3 <= abs(x) < 1e5 else f"{x:.{digits - 1}e}"


def _flatten(obj, prefix: str = "") -> dict[str, object]:
    """Dataclass fields as ``{"options.synchronize": True, ...}``."""
    out: dict[str, object] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


def settings_rows(settings: Settings) -> list[tuple[str, str, str, str]]:
    """(parameter, value in force, model default, "default" | "override") per setting."""
    now, ref = _flatten(settings), _flatten(DEFAULT_SETTINGS)
    return [(k, repr(v), repr(ref.get(k)), "default" if v == ref.get(k) else "**override**")
            for k, v in now.items()]


def _versions() -> dict[str, str]:
    """Versions of Python and the libraries the results depend on."""
    import control
    import matplotlib
    import numba
    out = {"python": platform.python_version(), "control": control.__version__,
           "numpy": np.__version__, "numba": numba.__version__,
           "matplotlib": matplotlib.__version__}
    try:
        from importlib.metadata import version
        out["indindo"] = version("indindo")
    except Exception:  # not installed as a package: the report still runs
        out["indindo"] = "unknown"
    return out


def _git_commit() -> str:
    """Short commit of the code at run time ("unknown" outside a git checkout)."""
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, timeout=10, cwd=Path(__file__).parent)
        return rev.stdout.strip() or "unknown"
    except Exception:
        return "unknown"


def _save(fig, path: Path, *, svg: bool = False) -> list[Path]:
    """PNG (and optionally SVG) of a figure, reproducible bytes; the figure is released."""
    paths = [atomic_savefig(fig, path.with_suffix(".png"), dpi=DPI)]
    if svg:
        paths.append(atomic_savefig(fig, path.with_suffix(".svg")))
    fig.clear()
    return paths


# ------------------------------------------------------------------ tables
def _rows_of(summary: Sequence[dict], controllers: Sequence[str] | None) -> list[dict]:
    """The summary rows of ``controllers`` (all rows for None), in the summary's order."""
    return [r for r in summary if controllers is None or r["controller"] in controllers]


def summary_markdown(summary: Sequence[dict], controllers: Sequence[str] | None = None) -> str:
    """The S14 summary as Markdown: mean +- standard deviation over realisations.

    ``controllers`` keeps the rows of those controllers only (default: every row).
    """
    cols = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", "rms_dw")
    head = "| case | controller | realisations | diverged | " + " | ".join(
        METRIC_NAMES[c] for c in cols) + " |"
    lines = [head, "|" + "---|" * (4 + len(cols))]
    for s in _rows_of(summary, controllers):
        cells = []
        for c in cols:
            std = s.get(f"{c}_std", 0.0)
            cells.append(_fmt(s[c]) + (f" ± {_fmt(std, 2)}" if s["n_reps"] > 1 else ""))
        lines.append(f"| {s['case']} | {s['controller']} | {s['n_reps']} | {s['n_diverged']} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines)


def _shared_rows(base: CampaignResult, variants: dict[str, CampaignResult]) -> list[dict]:
    """Base summary rows of the (case, controller) pairs every variant also ran."""
    keys = [{(r["case"], r["controller"]) for r in v.summary} for v in variants.values()]
    return [s for s in base.summary if all((s["case"], s["controller"]) in k for k in keys)]


def ablation_rows(base: CampaignResult, variants: dict[str, CampaignResult]) -> list[dict]:
    """Long table: one row per (variant, case, controller, metric) with base and ratio.

    The base campaign may hold more controllers than the variants; only the controllers
    the variants ran are compared.
    """
    rows = []
    shared = _shared_rows(base, variants)
    for key, res in variants.items():
        for s in shared:
            v = res.summary_for(s["case"], s["controller"])
            for m in METRIC_NAMES:
                b, x = float(s[m]), float(v[m])
                rows.append({"variant": key, "case": s["case"], "controller": s["controller"],
                             "metric": m, "base": b, "value": x,
                             "ratio": x / b if b else math.nan})
    return rows


def ablation_markdown(base: CampaignResult, variants: dict[str, CampaignResult],
                      labels: dict[str, str]) -> str:
    """Per metric: base value and each variant's value (ratio to base) per case/controller."""
    out = []
    keys = list(variants)
    for m, name in METRIC_NAMES.items():
        out.append(f"#### {name}\n")
        out.append("| case | controller | base | " + " | ".join(keys) + " |")
        out.append("|---|---|---|" + "---|" * len(keys))
        for s in _shared_rows(base, variants):
            cells = []
            for k in keys:
                v = float(variants[k].summary_for(s["case"], s["controller"])[m])
                b = float(s[m])
                ratio = f" (×{_fmt(v / b, 3)})" if b and math.isfinite(v / b) else ""
                cells.append(_fmt(v) + ratio)
            out.append(f"| {s['case']} | {s['controller']} | {_fmt(float(s[m]))} | "
                       + " | ".join(cells) + " |")
        out.append("")
    legend = "; ".join(f"`{k}`: {labels[k]}" for k in keys)
    return f"Variants: {legend}.\n\n" + "\n".join(out)


def claims_grid(base: list[ClaimResult], variants: dict[str, list[ClaimResult]]) -> str:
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


def claims_csv_rows(base: list[ClaimResult], variants: dict[str, list[ClaimResult]]) -> list[dict]:
    rows = []
    for name, results in {"base": base, **variants}.items():
        for r in results:
            rows.append({"variant": name, "key": r.key, "verdict": r.verdict,
                         "statement": r.statement, "source": r.source, "evidence": r.evidence})
    return rows


# ------------------------------------------------------------------ every law compared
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
                      f"deviation sqrt(2 var_g) / Ts = {_fmt(sigma)} rad/s^2 before any "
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


def _lowest(rows: Sequence[dict], metric: str) -> tuple[list[str], float]:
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
        lowest[case] = {m: dict(zip(("keys", "value"), _lowest(of_case, m)))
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
    return _fmt(row[metric]) + (f" ± {_fmt(std, 2)}" if row["n_reps"] > 1 else "")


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
         f"is `{imu['name']}` (MODEL.md S5): b_a = {_fmt(imu['bias_acc'])} m/s^2, "
         f"var_a = {_fmt(imu['var_acc'])} (m/s^2)^2, b_g = {_fmt(imu['bias_gyro'])} rad/s, "
         f"var_g = {_fmt(imu['var_gyro'])} (rad/s)^2.\n",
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
    L.append(f"Laws within a relative {ls['relative_tolerance']:.0e} (or an absolute "
             f"{ls['absolute_tolerance']:.0e}, for values at rounding level) of the lowest "
             "mean are named together.\n")
    for case, best in ls["lowest"].items():
        parts = []
        for m in LAW_RANKED:
            keys, value = best[m]["keys"], best[m]["value"]
            who = ", ".join(labels[k] for k in keys) if keys else "none (no finite value)"
            parts.append(f"{METRIC_NAMES[m]} {who} ({_fmt(value)})")
        L.append(f"- {case}: lowest " + "; lowest ".join(parts))
    return "\n".join(L)


# ------------------------------------------------------------------ a real vehicle
def vehicle_capability(platform: Platform, limits: RotorLimits | None = None) -> dict:
    """What a vehicle with rotor limits ``limits`` can produce (MODEL.md S16).

    Closed forms on the box ``lower <= u <= upper`` of ``limits.bounds(platform)``
    (default ``RotorLimits()``: thrust-to-weight 2.5, unidirectional, idle 0):

    - ``thrust_max``: the largest force along body z, ``sum_i max(F_zi lower, F_zi upper)``
      (a linear function is largest at a vertex of the box, chosen row entry by row entry);
      ``TW m_n g`` for the default box;
    - ``torque_pos`` / ``torque_neg``: per body axis ``a``, the largest torque of either sign
      the rotors give while they hold the hover force ``m_n g e3`` and no torque about the
      other two axes. Those five equalities leave the line ``u = F^-1 (w_hover + t e_3+a)``,
      so ``t`` runs over the interval where every ``u_i`` stays in its bounds;
    - ``torque_min``: the smallest of those six: every torque of at most this norm about a
      body axis can be held at hover.

    Returns a dict of floats (per-axis values as 3-lists; NaN torques when the hover input
    ``F^-1 w_hover`` is itself outside the box).
    """
    limits = RotorLimits() if limits is None else limits
    F = allocation_matrix(platform)
    low, up = limits.bounds(platform)
    thrust_max = float(np.sum(np.maximum(F[2] * low, F[2] * up)))
    f_inv = allocation_inverse(F)
    u_hover = f_inv @ platform.hover_wrench
    pos, neg = [], []
    hover_inside = bool(np.all(u_hover >= low) and np.all(u_hover <= up))
    for axis in range(3):
        col = f_inv[:, 3 + axis]
        moves = np.abs(col) > 0
        to_up = (up - u_hover)[moves] / col[moves]     # t at which u_i reaches its upper bound
        to_low = (low - u_hover)[moves] / col[moves]   # ... its lower bound
        t_hi = float(np.min(np.maximum(to_up, to_low))) if hover_inside else math.nan
        t_lo = float(np.max(np.minimum(to_up, to_low))) if hover_inside else math.nan
        pos.append(t_hi)
        neg.append(-t_lo)
    return {"thrust_to_weight": float(limits.thrust_to_weight),
            "u_max": float(up[0]), "u_min": float(low[0]),
            "hover_thrust": float(platform.mass * platform.gravity),
            "thrust_max": thrust_max, "torque_pos": pos, "torque_neg": neg,
            "torque_min": float(min(pos + neg))}


def _runs_beyond(row: dict) -> tuple[int, int]:
    """(runs that asked beyond the limits, runs that completed) of a summary row."""
    done = int(row["n_reps"]) - int(row["n_diverged"])
    asked = float(row.get("asked_beyond_limits", math.nan))
    return (int(round(asked * done)) if math.isfinite(asked) else -1), done


def vehicle_summary(summary: Sequence[dict], controllers: Sequence[str],
                    platform: Platform, *, paper_model: bool = True) -> dict:
    """Everything the section "Could a real vehicle fly these cases?" prints.

    Parameters
    ----------
    summary : base campaign summary rows (paper model); the columns of ``VEHICLE_COLUMNS``
        are read when present (NaN when absent).
    controllers : the controllers shown, in this order.
    platform : the nominal platform (the capability of its thrust-to-weight-2.5 version).
    paper_model : whether the base campaign ran the paper's model (every vehicle option
        off); the text says which model the demanded wrench comes from.

    Returns
    -------
    dict with ``capability`` (``vehicle_capability``) and ``rows``: per case and
    controller the columns, their ratios to the capability, and the verdict
    (``"within"``, ``"beyond"``, ``"diverged"`` or ``"not measured"``) with the counts
    of runs behind it.
    """
    cap = vehicle_capability(platform)
    keep = set(controllers)
    order = {k: i for i, k in enumerate(controllers)}
    rows = []
    for r in summary:
        if r["controller"] not in keep:
            continue
        row = {"case": r["case"], "controller": r["controller"], "n_reps": int(r["n_reps"]),
               "n_diverged": int(r["n_diverged"]),
               **{c: float(r.get(c, math.nan)) for c in VEHICLE_COLUMNS}}
        row["force_peak_ratio"] = row["force_peak"] / cap["thrust_max"]
        row["force_ss_ratio"] = row["force_ss"] / cap["thrust_max"]
        row["torque_peak_ratio"] = row["torque_peak"] / cap["torque_min"]
        beyond, done = _runs_beyond(row)
        row["runs_beyond"], row["runs_done"] = beyond, done
        if done == 0:
            row["verdict"] = "diverged"
        elif beyond < 0:
            row["verdict"] = "not measured"
        else:
            row["verdict"] = "beyond" if beyond > 0 else "within"
        rows.append(row)
    cases = list(dict.fromkeys(r["case"] for r in rows))
    rows.sort(key=lambda r: (cases.index(r["case"]), order[r["controller"]]))
    return {"capability": cap, "rows": rows, "paper_model": paper_model}


def _verdict_text(row: dict) -> str:
    done, n = row["runs_done"], row["n_reps"]
    if row["verdict"] == "diverged":
        return f"diverged ({row['n_diverged']} of {n} runs)"
    if row["verdict"] == "not measured":
        return "not measured"
    extra = f"; {row['n_diverged']} of {n} runs diverged" if row["n_diverged"] else ""
    if row["verdict"] == "within":
        return f"yes: within the limits in all {done} run(s){extra}"
    return f"no: beyond the limits in {row['runs_beyond']} of {done} run(s){extra}"


def vehicle_markdown(vs: dict) -> str:
    """The section "Could a real vehicle fly these cases?" (``vehicle_summary``)."""
    cap = vs["capability"]
    axes = "xyz"
    torques = ", ".join(f"{axes[a]} up to {_fmt(cap['torque_pos'][a])} positive and "
                        f"{_fmt(cap['torque_neg'][a])} negative" for a in range(3))
    model = ("the paper's model: unlimited, signed rotor inputs" if vs["paper_model"] else
             "the vehicle options in force (see the settings above)")
    L = [f"The base campaign runs {model}. Its commanded wrench is set against a "
         "version of the platform whose rotors give a "
         f"thrust-to-weight ratio of {_fmt(cap['thrust_to_weight'])} (an assumption, "
         f"MODEL.md S16): unidirectional rotors, {_fmt(cap['u_min'])} <= u_i <= u_max = "
         f"{_fmt(cap['u_max'])} (rad/s)^2. All rotors at u_max give "
         f"{_fmt(cap['thrust_max'])} N along body z (the hover thrust m_n g is "
         f"{_fmt(cap['hover_thrust'])} N). Holding the hover force and no torque about the "
         f"other two axes, the rotors can give a torque [N m] about body {torques}; the "
         f"smallest, {_fmt(cap['torque_min'])} N m, is the torque-capability line below "
         "(closed forms in `analysis.report.vehicle_capability`).\n",
         "Per run: the peak and the steady-state mean (t >= t_ss) of |F_b| and |tau_b| of "
         "the commanded wrench; the fraction of steps at which u = F^-1 w has a negative "
         "component (a rotor asked for negative thrust); the fraction of steps at which u "
         "leaves the box; the peak |u_i| / u_max; whether the run ever left the box. Means "
         "over the runs that completed; the verdict counts runs.\n",
         "| case | controller | F peak [N] | F ss [N] | F peak / F max | F ss / F max | "
         "tau peak [N m] | tau ss [N m] | tau peak / tau max | negative thrust (steps) | "
         "beyond limits (steps) | peak u / u_max | could fly? |",
         "|" + "---|" * 13]
    for r in vs["rows"]:
        cells = [r["force_peak"], r["force_ss"], r["force_peak_ratio"], r["force_ss_ratio"],
                 r["torque_peak"], r["torque_ss"], r["torque_peak_ratio"],
                 r["frac_negative_thrust"], r["frac_beyond_limits"], r["u_peak_over_max"]]
        L.append(f"| {r['case']} | {registry.get(r['controller']).label} | "
                 + " | ".join(_fmt(c) for c in cells) + f" | {_verdict_text(r)} |")
    return "\n".join(L)


def realistic_rows(base: Sequence[dict], realistic: Sequence[dict],
                   laws: Sequence[str]) -> list[dict]:
    """Per case and law: the metrics of ``REALISTIC_METRICS`` under the base and the
    realistic vehicle, and the divergences of both (pairs the realistic run lacks: NaN)."""
    real = {(r["case"], r["controller"]): r for r in realistic}
    rows = []
    order = {k: i for i, k in enumerate(laws)}
    for b in base:
        if b["controller"] not in order:
            continue
        v = real.get((b["case"], b["controller"]), {})
        row = {"case": b["case"], "controller": b["controller"], "n_reps": int(b["n_reps"]),
               "n_diverged_base": int(b["n_diverged"]),
               "n_diverged": int(v.get("n_diverged", b["n_reps"]))}
        for m in REALISTIC_METRICS:
            row[f"{m}_base"] = float(b.get(m, math.nan))
            row[m] = float(v.get(m, math.nan))
        rows.append(row)
    cases = list(dict.fromkeys(r["case"] for r in rows))
    rows.sort(key=lambda r: (cases.index(r["case"]), order[r["controller"]]))
    return rows


def realistic_markdown(rows: Sequence[dict]) -> str:
    """Table of the laws under the realistic vehicle beside the base (``realistic_rows``)."""
    names = {"rms_p": "RMS_p [m]", "rms_R": "RMS_R", "energy": "E_w [N^2 s]"}
    head = ["case", "law", "runs", "diverged base", "diverged realistic"]
    for m in ("rms_p", "rms_R", "energy"):
        head += [f"{names[m]} base", f"{names[m]} realistic"]
    head.append("rotor at a limit (steps)")
    L = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["case"], registry.get(r["controller"]).label, str(r["n_reps"]),
                 str(r["n_diverged_base"]), str(r["n_diverged"])]
        for m in ("rms_p", "rms_R", "energy"):
            cells += [_fmt(r[f"{m}_base"]), _fmt(r[m])]
        cells.append(_fmt(r["frac_at_limit"]))
        L.append("| " + " | ".join(cells) + " |")
    return "\n".join(L)


# ------------------------------------------------------------------ sections
def _include(md: str, prefix: str) -> str:
    """Demote headings one level and prefix relative links, for inclusion in report.md."""
    md = re.sub(r"^(#+)", lambda m: "#" + m.group(1), md, flags=re.M)

    def link(m: re.Match) -> str:
        target = m.group(2)
        if re.match(r"^([a-z]+:|/|#)", target):
            return m.group(0)
        return f"{m.group(1)}({prefix}/{target})"
    return re.sub(r"(!?\[[^\]]*\])\(([^)\s]+)\)", link, md)


def write_sections(out: Path, settings: Settings,
                   sections: Sequence[tuple[str, str, str]] = SECTIONS) -> list[dict]:
    """Run ``write_section`` of each analysis module that exists; never raise.

    Returns one dict per section: ``module, title, status ("included" | "missing" |
    "failed"), path, text, detail, seconds``.
    """
    out_dir = out / "analyses"
    results = []
    for module, title, filename in sections:
        t0 = time.perf_counter()
        entry = {"module": module, "title": title, "path": None, "text": "", "detail": ""}
        try:
            mod = importlib.import_module(module)
        except ImportError as exc:
            entry.update(status="missing", detail=f"module not available ({exc})")
        else:
            fn = getattr(mod, "write_section", None)
            if fn is None:
                entry.update(status="missing", detail="module has no write_section(out_dir)")
            else:
                try:
                    accepted = inspect.signature(fn).parameters
                    kwargs = {"settings": settings} if "settings" in accepted else {}
                    if "progress" in accepted:
                        kwargs["progress"] = Progress(f"report: {filename.removesuffix('.md')}")
                    path = Path(fn(out_dir, **kwargs))
                    entry.update(status="included", path=path,
                                 text=_include(path.read_text(), "analyses"))
                except Exception as exc:  # another module's bug must not sink the report
                    entry.update(status="failed", detail=f"{type(exc).__name__}: {exc}")
                    traceback.print_exc()
        entry["seconds"] = time.perf_counter() - t0
        results.append(entry)
    return results


# ------------------------------------------------------------------ figures
def write_figures(out: Path, base: CampaignResult, cases: Sequence[CampaignCase],
                  settings: Settings, history_case: str, seed: int, *,
                  controllers: Sequence[str] = PAPER_CONTROLLERS,
                  laws: Sequence[str] = (),
                  reference: str = DEFAULT_REFERENCE) -> dict[str, object]:
    """All figures of the report; returns their paths and computed caption numbers.

    ``seed`` is the campaign seed (the wind figure's streams); the time histories use the
    seed the campaign actually used for their case (``base.case_seeds``). The paper's
    figures show ``controllers``; the ``laws_*`` figures compare ``laws`` (none when
    empty), the wrench difference against ``reference``.
    """
    from . import diagram_figure as dg
    from . import figures as fg

    fig_dir = out / "figures"
    names = [cc.case.name for cc in cases]
    info: dict[str, object] = {}
    nominal = next((cc.case for cc in cases if cc.case.name == "nominal"), cases[0].case)
    loops = {registry.get(k).label: make_loop(k, settings, nominal) for k in controllers}
    stems = {registry.get(k).label: k for k in controllers}
    info["fig1"] = _save(dg.fig_block_diagrams(loops), fig_dir / "fig1_block_diagrams", svg=True)
    diag_dir = out / "diagrams"
    info["connections"] = {}
    for title, loop in loops.items():
        stem = stems[title]
        table = dg.connection_table_text(loop)
        txt = atomic_write(diag_dir / f"connection_table_{stem}.txt", table)
        rows = dg.connection_rows(loop)
        md = atomic_write(
            diag_dir / f"connections_{stem}.md",
            f"# Connections of `{loop.name}` (from `connect_map` / `input_map`)\n\n"
            "| source block | destination block | signals (source -> destination) |\n"
            "|---|---|---|\n" + "\n".join(f"| {a} | {b} | {c} |" for a, b, c in rows) + "\n")
        warnings = [line.split(":", 1)[1].strip() for line in table.splitlines()
                    if line.startswith(dg.WARNING_PREFIX)]
        info["connections"][title] = (txt, md, len(rows), len(dg.connections(loop)), warnings)
    info["fig2"] = _save(fg.fig_wind_scenarios(WIND_MODELS, settings, seed=seed),
                         fig_dir / "fig2_wind")
    info["fig3"] = _save(fg.fig_trajectories(base.runs, names, controllers=controllers),
                         fig_dir / "fig3_trajectories")
    info["fig4"] = _save(fg.fig_rms_bars(base.summary, names, controllers=controllers),
                         fig_dir / "fig4_rms_full", svg=True)
    info["fig5"] = _save(fg.fig_rms_bars(base.summary, names, steady_state=True,
                                         controllers=controllers),
                         fig_dir / "fig5_rms_steady", svg=True)
    info["fig6"] = _save(fg.fig_wrench_difference(base.summary, names),
                         fig_dir / "fig6_wrench_difference", svg=True)
    info["fig7"] = _save(fg.fig_energy(base.summary, names, controllers=controllers),
                         fig_dir / "fig7_energy", svg=True)
    if laws:
        info["laws_rms"] = _save(fg.fig_rms_bars(base.summary, names, controllers=laws),
                                 fig_dir / "laws_rms")
        if any(k != reference for k in laws):
            info["laws_dw"] = _save(fg.fig_wrench_difference_vs(base.summary, names, laws,
                                                                reference),
                                    fig_dir / "laws_wrench_difference")
        info["laws_energy"] = _save(fg.fig_energy(base.summary, names, controllers=laws),
                                    fig_dir / "laws_energy")

    # time histories of the chosen case, realisation 0
    cc = next(c for c in cases if c.case.name == history_case)
    runs = {ctrl: base.runs[(history_case, ctrl)] for ctrl in controllers
            if (history_case, ctrl) in base.runs}
    info["hist_errors"] = _save(fg.fig_error_histories(runs, history_case),
                                fig_dir / f"history_{history_case}_errors")
    info["hist_wrench"] = _save(fg.fig_wrench_histories(runs, history_case),
                                fig_dir / f"history_{history_case}_wrench")
    if fg.NDO in runs:
        case_seed = base.case_seeds.get(history_case, seed)
        v_wind, _, _ = exogenous_sequences(cc.case.wind, cc.case.sensor, settings.sample_time,
                                           settings.n_steps, seed=case_seed,
                                           case_index=cc.index, rep=0)
        run = runs[fg.NDO]
        d_true = fg.true_disturbance(run, cc.case, settings, v_wind)
        err = run["d_hat"] - d_true
        k_ss = run.t >= settings.steady_state_start
        win = k_ss if k_ss.any() else np.ones_like(k_ss)
        info["dist_rms"] = {
            "force_err": float(np.sqrt(np.mean(np.sum(err[win, :3] ** 2, axis=1)))),
            "force_true": float(np.sqrt(np.mean(np.sum(d_true[win, :3] ** 2, axis=1)))),
            "torque_err": float(np.sqrt(np.mean(np.sum(err[win, 3:] ** 2, axis=1)))),
            "torque_true": float(np.sqrt(np.mean(np.sum(d_true[win, 3:] ** 2, axis=1)))),
            "window": "t >= t_ss" if k_ss.any() else "whole horizon"}
        info["hist_dist"] = _save(fg.fig_disturbance_estimate(run, d_true, history_case),
                                  fig_dir / f"history_{history_case}_disturbance")
    return info


# ------------------------------------------------------------------ the report
def _img(out: Path, paths: Sequence[Path], alt: str) -> str:
    rel = [p.relative_to(out).as_posix() for p in paths]
    extra = " ".join(f"[{Path(r).suffix[1:].upper()}]({r})" for r in rel[1:])
    return f"![{alt}]({rel[0]})" + (f"\n\n{extra}" if extra else "")


def _keys(name: str, keys: Sequence[str]) -> tuple[str, ...]:
    """Registered, distinct keys (else a one-line ValueError naming ``name``)."""
    keys = tuple(keys)
    try:
        chosen = registry.parse_controllers(",".join(keys))
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None
    if chosen != keys:  # a key with a comma or spaces in it
        raise ValueError(f"{name}: must be registered keys, got {keys!r}")
    return chosen


def build_report(cases: Sequence[CampaignCase], settings: Settings, out: Path, *,
                 controllers: Sequence[str] = PAPER_CONTROLLERS,
                 laws: Sequence[str] | None = None, reference: str = DEFAULT_REFERENCE,
                 reps: int | None = None, seed: int = 0, engine: str = "fast",
                 history_case: str | None = None, ablations: bool = True,
                 sections: Sequence[tuple[str, str, str]] = SECTIONS,
                 command: str = "indindo report", progress: bool = True,
                 limits: dict | None = None) -> Path:
    """Run the campaign, the ablations and the analyses; write ``out/report.md``.

    Everything that varies between two runs of the same code, settings and seed (wall
    times, the git commit, the output folder) goes to ``out/run_info.md`` only; every
    other file depends on nothing else, so a rerun rewrites it byte for byte.

    Parameters
    ----------
    cases : the cases with their stream indices (``paper_cases()``).
    settings : base model settings (model defaults or the user's overrides).
    out : output folder.
    controllers : the controllers of the paper's figures, tables and ablations (default
        the paper's pair); the claims read the paper's pair whatever is chosen.
    laws : the controllers of the comparison of every law (default every registered
        one; empty: no comparison). The base campaign runs ``controllers``, ``laws`` and
        ``reference`` together on the same wind and noise, once.
    reference : the controller every law's wrench is compared with (``rms_dw_vs_*``).
    reps : realisations per stochastic case (default: each case's, 20).
    seed : campaign seed (a case's own ``seed`` wins; the report names those cases).
    engine : "fast" or "control".
    history_case : case of the time histories (default combined_stress, else the last).
    ablations : also run one campaign per ``VARIANTS`` entry.
    sections : analysis modules to include (module, title, file name).
    command : the command that made the run, printed in the report (without ``--out``,
        which is in ``run_info.md``).
    progress : show progress bars on stderr.
    limits : ``max_memory`` / ``max_lane_steps`` for every campaign (``run_campaign``).

    Returns
    -------
    Path of ``report.md``.
    """
    t_start = time.perf_counter()
    # files older than this are an earlier run's (one second of slack for coarse mtimes)
    t_files = time.time() - 1.0
    out = Path(out)
    controllers = _keys("controllers", controllers)
    laws = registry.keys() if laws is None else (_keys("laws", laws) if len(laws) else ())
    registry.get(reference)
    # one campaign for all: the pair's numbers equal those of a run of the pair alone
    # (common random numbers), and the ablations run the paper's controllers only
    run_controllers = tuple(dict.fromkeys((*controllers, *laws, reference)))
    ablation_reference = reference if reference in controllers else controllers[0]
    names = [cc.case.name for cc in cases]
    if history_case is None:
        history_case = DEFAULT_HISTORY_CASE if DEFAULT_HISTORY_CASE in names else names[-1]
    if history_case not in names:
        raise ValueError(f"--case: {history_case!r} is not among the cases run: {names}")
    if not settings.steady_state_start < settings.duration:
        raise ValueError(f"the horizon (duration = {settings.duration!r} s) must exceed "
                         f"steady_state_start = {settings.steady_state_start!r} s")
    out.mkdir(parents=True, exist_ok=True)

    def bar(label):
        return Progress(label) if progress else None

    limits = dict(limits or {})
    base = run_campaign(cases, settings, controllers=run_controllers, reference=reference,
                        reps=reps, seed=seed, engine=engine, record=True,
                        record_every=RECORD_EVERY, progress=bar("report: campaign"), **limits)
    variants: dict[str, CampaignResult] = {}
    skipped: dict[str, str] = {}
    if ablations:
        for v in VARIANTS:
            s_v = v.apply(settings)
            if s_v == settings:
                skipped[v.key] = "identical to the base settings"
                continue
            ctrl_v = tuple(dict.fromkeys((*controllers, *laws))) if v.every_law \
                else controllers
            variants[v.key] = run_campaign(cases, s_v, controllers=ctrl_v,
                                           reference=ablation_reference, reps=reps, seed=seed,
                                           engine=engine,
                                           progress=bar(f"report: ablation {v.key}"),
                                           **limits)
    labels = {v.key: v.label for v in VARIANTS}

    data = out / "data"
    metrics_csv, summary_csv = write_tables(base, data)
    atomic_write(data / "summary.md", summary_markdown(base.summary, controllers) + "\n")
    claims = evaluate_claims(base.summary)
    var_claims = {k: evaluate_claims(r.summary) for k, r in variants.items()}
    claims_csv = write_csv(data / "claims.csv", claims_csv_rows(claims, var_claims),
                           CLAIMS_COLUMNS)
    abl_csv = None
    if variants:
        abl_csv = write_csv(data / "ablations.csv", ablation_rows(base, variants),
                            ABLATION_COLUMNS)
        for k, r in variants.items():
            write_tables(r, data / f"ablation_{k}")

    t_fig = time.perf_counter()
    info = write_figures(out, base, cases, settings, history_case, seed,
                         controllers=controllers, laws=laws, reference=reference)
    ls = laws_summary(base.summary, laws, [cc.case for cc in cases], settings, reference)
    vs = vehicle_summary(base.summary, controllers, settings.platform,
                         paper_model=settings.vehicle.is_paper_model)
    from .figures import fig_vehicle_demand
    info["vehicle"] = _save(fig_vehicle_demand(base.summary, names, vs["capability"],
                                               controllers=controllers),
                            out / "figures" / "vehicle_demand")
    t_fig = time.perf_counter() - t_fig
    secs = write_sections(out, settings, sections)

    n_steps = settings.n_steps
    claim_number = {r.key: i for i, r in enumerate(claims, 1)}
    L: list[str] = []
    L.append("# INDI vs NDI+NDO on a tilted hexarotor: reproduction report\n")
    L.append(f"Generated by `{command}`. Everything below, numbers and figures, is computed "
             "by that run; nothing is typed in by hand.\n")
    n_hold = sum(r.verdict == HOLDS for r in claims)
    n_open = sum(r.verdict == NOT_EVALUATED for r in claims)
    L.append(f"**{n_hold} of {len(claims)} checked claims of the paper hold** in this run"
             + (f" ({n_open} not evaluated)" if n_open else "")
             + " ([claims table](#claims)).\n")

    L.append("## Run\n")
    L.append("| item | value |\n|---|---|")
    run_items = seed_rows(seed, base.case_seeds)
    run_items += [
        ("engine", engine), ("horizon T", f"{_fmt(settings.duration)} s"),
        ("sampling period Ts", f"{_fmt(settings.sample_time)} s"), ("steps per run", n_steps),
        ("steady-state window", f"t >= {_fmt(settings.steady_state_start)} s"),
        ("realisations per stochastic case",
         reps if reps is not None else
         ", ".join(str(r) for r in sorted({cc.case.reps for cc in cases})) + " (the cases' own)"),
        ("controllers of the paper's figures and ablations",
         ", ".join(f"`{k}`" for k in controllers)),
        ("laws compared", ", ".join(f"`{k}`" for k in laws) or "none"),
        ("runs in the base campaign", base.n_lanes),
    ]
    for k, r in variants.items():
        run_items.append((f"runs of ablation `{k}`", r.n_lanes))
    for k, why in skipped.items():
        run_items.append((f"ablation `{k}`", f"skipped: {why}"))
    for s in secs:
        run_items.append((f"section `{s['module']}`", s["status"]))
    run_items += [(f"version: {k}", v) for k, v in _versions().items()]
    run_items.append(("wall times, git commit, output folder",
                      f"[{RUN_INFO}]({RUN_INFO}) (the one file that varies between runs)"))
    L += [f"| {k} | {v} |" for k, v in run_items]
    L.append("")

    L.append("## Modelling choices in force\n")
    overrides = [r for r in settings_rows(settings) if r[3] != "default"]
    L.append((f"All settings are the model defaults ({MODEL_REFERENCE})." if not overrides else
              f"{len(overrides)} setting(s) differ from the model defaults ({MODEL_REFERENCE}), "
              "marked **override**.")
             + " Cases (paper Table IV, MODEL.md S11):\n")
    L.append("| case | stream index | dm | dJ | wind | sensor | realisations run |")
    L.append("|---|---|---|---|---|---|---|")
    reps_run = {s["case"]: s["n_reps"] for s in base.summary}
    for cc in cases:
        c = cc.case
        L.append(f"| {c.name} | {cc.index} | {c.mass_variation:+g} | {c.inertia_variation:+g} | "
                 f"{c.wind.name} | {c.sensor.name} | {reps_run.get(c.name, 0)} |")
    L.append("\n<details><summary>All settings (value in force, model default)</summary>\n")
    L.append("| setting | in force | model default | status |\n|---|---|---|---|")
    L += [f"| `{a}` | `{b}` | `{c}` | {d} |" for a, b, c, d in settings_rows(settings)]
    L.append("\n</details>\n")

    L.append(f"## Fig. 1: the {_count_word(len(controllers))} loop"
             f"{'s' if len(controllers) > 1 else ''}, drawn from the `ct.interconnect` "
             "systems\n")
    L.append(_img(out, info["fig1"], "block diagrams"))
    L.append("\nBoxes are the blocks of `loop.syslist` (name, inputs / outputs / states); "
             "arrows are the non-zero entries of the loops' interconnection matrices, grouped "
             "per block pair and vector signal; green arrows are the exogenous inputs. "
             "The layout is computed from the graph (forward path on top, feedback path "
             "below).\n")
    for title, (txt, md, n_edges, n_conn, warned) in info["connections"].items():
        L.append(f"- {title}: [block-level connections]({md.relative_to(out).as_posix()}) "
                 f"({n_edges} arrows, {n_conn} scalar connections); "
                 f"[`ct.connection_table`]({txt.relative_to(out).as_posix()}) output"
                 + (" (python-control builds it from signal names; for this explicitly "
                    f"connected loop it warns: \"{warned[0]}\")." if warned else "."))
    L.append("")

    L.append("## Fig. 2: wind scenarios\n")
    L.append(_img(out, info["fig2"], "wind scenarios"))
    L.append(f"\nOne realisation of each wind process over the horizon ({n_steps} steps, "
             "decimated for plotting): blue points are sampled wind velocities, the red "
             f"vector is the mean. Samples come from the campaign's own generator (MODEL.md "
             f"S4), seed {seed}.\n")

    L.append("## Fig. 3: 3-D trajectories\n")
    L.append(_img(out, info["fig3"], "trajectories"))
    L.append("\nRealisation 0 of each case; " + _curve_legend(controllers)
             + ", reference black.\n")

    L.append("## Figs. 4 and 5: RMS tracking errors\n")
    L.append(_img(out, info["fig4"], "full-horizon RMS"))
    L.append("")
    L.append(_img(out, info["fig5"], "steady-state RMS"))
    L.append("\nBars: mean over realisations; error bars: one standard deviation over "
             "realisations (none for a deterministic case). Fig. 4 over the full horizon, "
             f"Fig. 5 over t >= {_fmt(settings.steady_state_start)} s.\n")

    L.append("## Fig. 6: RMS wrench difference\n")
    L.append(_img(out, info["fig6"], "wrench difference"))
    nom = next((s for s in base.summary if s["case"] == "nominal"), None)
    if nom is not None:
        L.append("\nLog scale. " + _nominal_dw_sentence(float(nom["rms_dw"]),
                                                         claim_number.get("nominal_equivalence"))
                 + "\n")

    L.append("## Fig. 7: wrench energy\n")
    L.append(_img(out, info["fig7"], "wrench energy"))
    L.append("\nE_w = Ts sum_k |w_k|^2 of the commanded wrench, mean over realisations, "
             "log scale.\n")

    L.append(f"## Time histories: {history_case}\n")
    L.append(_img(out, info["hist_errors"], "errors"))
    L.append("")
    L.append(_img(out, info["hist_wrench"], "wrench"))
    L.append("")
    if "hist_dist" in info:
        d = info["dist_rms"]
        L.append(_img(out, info["hist_dist"], "disturbance estimate"))
        L.append("\nWhat is compared: the NDO estimate d_hat (red) against the lumped "
                 "disturbance its residual would measure with perfect sensors (black), computed "
                 "from the recorded state, the applied wrench and the realisation's wind: the "
                 "drag force -D (v - v_wind) and its moment about the centre of pressure, "
                 "scaled by the nominal-to-true mass and inertia ratios, plus the mismatch "
                 "terms (m_n/m - 1) R F_b and (J_n J^-1 - I) tau_b (formula in "
                 "`analysis.figures.true_disturbance`). Sensor bias and noise are not part of "
                 "the black curve, so they show up as estimation error. Over the "
                 f"{d['window']} window the RMS estimation error is "
                 f"{_fmt(d['force_err'])} N for the force (RMS of the true force disturbance "
                 f"{_fmt(d['force_true'])} N) and {_fmt(d['torque_err'])} N m for the torque "
                 f"(true {_fmt(d['torque_true'])} N m).\n")

    L.append("## Summary table (MODEL.md S14)\n")
    L.append(f"Mean ± standard deviation over realisations. Files: "
             f"[summary.csv]({summary_csv.relative_to(out).as_posix()}), "
             f"[metrics.csv]({metrics_csv.relative_to(out).as_posix()}) (one row per run).\n")
    L.append(summary_markdown(base.summary, controllers))
    L.append("")

    L.append("## Claims\n")
    own = claim_number.get("orientation_ndo_lower_without_mismatch")
    L.append("Each claim is a paraphrase of a result stated in the paper, checked by "
             "`analysis.claims` against the summary above. Where two means are compared, "
             "'s.e.' is the difference in units of its unpaired standard error over "
             "realisations (conservative: both controllers see the same wind and noise). "
             + (f"Claim {own} reads the paper as comparing NDI+NDO with itself across cases "
                "(see the claim's wording). " if own else "")
             + f"File: [claims.csv]({claims_csv.relative_to(out).as_posix()}).\n")
    L.append(claims_markdown(claims))
    L.append("")

    L.append("## Could a real vehicle fly these cases?\n")
    L.append(vehicle_markdown(vs))
    L.append("")
    L.append(_img(out, info["vehicle"], "demanded wrench vs capability"))
    L.append("\nBars: peak (light) and steady-state mean (hatched) of the demanded |F_b| and "
             "|tau_b|, mean over realisations, log scale; lines: the capability above. The "
             "axes start three decades below the capability line; a smaller demand (the "
             "table gives it) falls below the axis.\n")

    L.append("## Ablations: one modelling choice changed at a time\n")
    if variants:
        L.append("The same campaign (cases, seed, realisations) with one setting changed "
                 "from the base. Verdicts of every claim:\n")
        for k in variants:
            L.append(f"- `{k}`: {labels[k]}")
        L.append("")
        L.append(claims_grid(claims, var_claims))
        L.append("\nDeciding numbers per variant:\n")
        for k, res in var_claims.items():
            L.append(f"<details><summary><code>{k}</code></summary>\n")
            L.append(claims_markdown(res))
            L.append("\n</details>\n")
        L.append("### How each metric moves\n")
        L.append(f"Value under each variant and its ratio to the base. File: "
                 f"[ablations.csv]({abl_csv.relative_to(out).as_posix()}); per-variant "
                 "`metrics.csv` / `summary.csv` in `data/ablation_*`.\n")
        L.append(ablation_markdown(base, variants, labels))
        if REALISTIC_VARIANT in variants:
            real = variants[REALISTIC_VARIANT]
            L.append("### Every law under the realistic vehicle\n")
            L.append(f"`{REALISTIC_VARIANT}` ran every law of the comparison ("
                     + ", ".join(f"`{k}`" for k in real.controllers) + ") on the same wind "
                     "and noise as the base. Means over the runs that completed; a run that "
                     "left the 100 m box counts as diverged (saturation alone does not); the "
                     "fraction of steps with a rotor on a bound is that of the realistic "
                     "runs (the base has no bounds). Files: "
                     f"`data/ablation_{REALISTIC_VARIANT}/`.\n")
            L.append(realistic_markdown(realistic_rows(base.summary, real.summary,
                                                       real.controllers)))
            L.append("")
    else:
        L.append("Not run (" + ("; ".join(f"{k}: {v}" for k, v in skipped.items())
                                 or "--no-ablations") + ").\n")

    if laws:
        L.append("## Every registered law on the cases\n")
        L.append(f"{_count_word(len(laws)).capitalize()} law{'s' if len(laws) > 1 else ''} "
                 "of the registry ("
                 + ", ".join(f"{registry.get(k).label} `{k}`" for k in laws)
                 + ") ran in the base campaign on the same wind and noise as the paper's "
                 "controllers; the claims above read the paper's pair only. Files: the "
                 "rows of every law are in "
                 f"[summary.csv]({summary_csv.relative_to(out).as_posix()}).\n")
        L.append(laws_markdown(ls))
        L.append("")
        L.append("### Figures\n")
        for key, alt in (("laws_rms", "RMS per law"),
                         ("laws_dw", f"wrench difference to {ls['reference_label']}"),
                         ("laws_energy", "wrench energy per law")):
            if key in info:
                L.append(_img(out, info[key], alt))
                L.append("")
        L.append("Bars: mean over realisations; error bars: one standard deviation; the "
                 "wrench difference and the energy on a log scale.\n")

    L.append("## Analyses of the other modules\n")
    for s in secs:
        if s["status"] == "included":
            L.append(f"### {s['title']}\n")
            L.append(f"From `{s['module']}.write_section` "
                     f"([{s['path'].name}]({s['path'].relative_to(out).as_posix()})).\n")
            L.append(s["text"])
            L.append("")
        else:
            L.append(f"### {s['title']}\n")
            L.append(f"Not included: `{s['module']}` {s['status']}: {s['detail']}.\n")

    # the run information is written before the file list, so that the list names it
    wall = {"base campaign": base.wall_time}
    wall.update({f"ablation `{k}`": r.wall_time for k, r in variants.items()})
    wall["figures"] = t_fig
    wall.update({f"section `{s['module']}`": s["seconds"] for s in secs})
    wall["total, this report"] = time.perf_counter() - t_start
    atomic_write(out / RUN_INFO, run_info_markdown(command, out, _git_commit(), wall))

    L.append("## Files\n")
    L += files_markdown(out, since=t_files)
    return atomic_write(out / "report.md", "\n".join(L) + "\n")


_COUNT_WORDS = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine")


def _count_word(n: int) -> str:
    """``2`` -> ``two`` (digits from ten on)."""
    return _COUNT_WORDS[n] if 0 <= n < len(_COUNT_WORDS) else str(n)


def _curve_legend(controllers: Sequence[str]) -> str:
    """``INDI blue (solid), NDI+NDO red (dashed)``: the colours and styles of Fig. 3."""
    from .figures import LINE_STYLES

    parts = []
    for j, k in enumerate(controllers):
        e = registry.get(k)
        style = LINE_STYLES[min(j, len(LINE_STYLES) - 1)]
        parts.append(f"{e.label} {e.colour.removeprefix('tab:')} ({LINE_STYLE_NAMES[style]})")
    return ", ".join(parts)


def files_markdown(out: Path, since: float) -> list[str]:
    """The list of files of ``out`` written since ``since`` (``time.time()``), with sizes.

    A file an earlier run left in the folder (e.g. a figure since renamed) is counted,
    not listed as part of this report; ``report.md`` itself and hidden files are skipped.
    """
    files = [p for p in sorted(out.rglob("*"))
             if p.is_file() and p.name != "report.md" and not p.name.startswith(".")]
    lines, n_stale = [], 0
    for p in files:
        if p.stat().st_mtime < since:
            n_stale += 1
            continue
        rel = p.relative_to(out).as_posix()
        size = "varies between runs" if rel == RUN_INFO else f"{p.stat().st_size / 1024:.0f} kB"
        lines.append(f"- [{rel}]({rel}) ({size})")
    if n_stale:
        lines.append(f"\n{n_stale} other file(s) in this folder were not written by this run "
                     "and are not part of this report.")
    return lines


def seed_rows(seed: int, case_seeds: dict[str, int]) -> list[tuple[str, object]]:
    """Rows of the run table for the seeds actually used.

    One row when every case ran on the campaign seed; else the campaign seed and one
    row per case whose own seed (from its scenario file) won.
    """
    own = {name: s for name, s in case_seeds.items() if s != seed}
    rows: list[tuple[str, object]] = [("campaign seed (`--seed`)" if own else "seed", seed)]
    return rows + [(f"seed of case `{name}` (the case's own)", s) for name, s in own.items()]


def _nominal_dw_sentence(rms_dw: float, claim: int | None) -> str:
    """The nominal RMS_dw and which side of the equivalence threshold it lies."""
    if not math.isfinite(rms_dw):
        return f"Nominal value: RMS_dw = {_fmt(rms_dw)} (the nominal runs did not complete)."
    side = "below" if rms_dw <= EQUIVALENCE_TOLERANCE else "above"
    return (f"Nominal value: RMS_dw = {rms_dw:.3e}, {side} the threshold "
            f"{EQUIVALENCE_TOLERANCE:.0e} of rounding-level agreement"
            + (f" (claim {claim})." if claim else "."))


def run_info_markdown(command: str, out: Path, commit: str, wall: dict[str, float]) -> str:
    """``run_info.md``: what varies between two runs of the same code, settings and seed.

    Parameters
    ----------
    command : the command of the run (without ``--out``).
    out : the output folder, as given.
    commit : git commit of the code at run time.
    wall : wall time [s] per stage.
    """
    lines = ["# Run information (varies between runs)\n",
             "Wall times, the git commit and the output folder of the run that wrote this "
             "folder. No other file of the folder holds a time, a date, a host name or an "
             "absolute path.\n",
             "| item | value |", "|---|---|",
             f"| command | `{command} --out {shlex.quote(str(out))}` |",
             f"| git commit (at run time) | {commit} |"]
    lines += [f"| wall time: {k} | {v:.1f} s |" for k, v in wall.items()]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ CLI
def configure(parser: argparse.ArgumentParser) -> None:
    """Options of ``indindo report``."""
    add_campaign_arguments(parser)
    add_limit_arguments(parser)
    parser.add_argument("--out", type=Path, default=Path("out/report"),
                        help="output folder (default out/report; make report writes reports/)")
    parser.add_argument("--quick", action="store_true",
                        help=f"{QUICK_DURATION} s horizon and {QUICK_REPS} realisations "
                             "(for tests)")
    parser.add_argument("--case", default=None,
                        help=f"case of the time histories (default {DEFAULT_HISTORY_CASE})")
    parser.add_argument("--no-ablations", action="store_true",
                        help=f"skip the {len(VARIANTS)} ablation campaigns")
    parser.add_argument("--no-sections", action="store_true",
                        help="skip the analyses of the other modules")
    parser.add_argument("--laws", default=None,
                        help="comma-separated controllers of the comparison of every law "
                             "(default: every registered one, `indindo controllers`)")


def quick_settings(settings: Settings) -> Settings:
    """The ``--quick`` horizon; t_ss scales with it so the steady-state window exists."""
    scale = QUICK_DURATION / settings.duration
    return replace(settings, duration=QUICK_DURATION,
                   steady_state_start=settings.steady_state_start * scale)


def _shown(value: object) -> str:
    """An option value as the report prints it: a path relative, never absolute."""
    if isinstance(value, Path) and value.is_absolute():
        try:
            return value.relative_to(Path.cwd()).as_posix()
        except ValueError:
            return value.name
    return str(value)


def command_line(args: argparse.Namespace, command: str = "report") -> str:
    """The options in force as one command line, ``--out`` left out.

    Built from the parsed options (not ``sys.argv``), so the report reads the same
    whether it was started from a shell or through ``main([...])``.
    """
    parts = ["indindo", command]
    for name, value in vars(args).items():
        if name.startswith("_") or name in ("command", "out") or value is None or value is False:
            continue
        parts.append("--" + name.replace("_", "-"))
        if value is not True:
            parts.append(shlex.quote(_shown(value)))
    return " ".join(parts)


def run(args: argparse.Namespace) -> int:
    controllers, reference = controllers_from_args(args)
    laws = None
    if args.laws is not None:
        try:
            laws = registry.parse_controllers(args.laws)
        except ValueError as exc:
            raise ValueError(f"--laws: {exc}") from None
    cases, settings = cases_and_settings(args)
    reps = args.reps
    if args.quick:
        settings = quick_settings(settings)
        reps = QUICK_REPS if reps is None else reps
    path = build_report(cases, settings, args.out, controllers=controllers, laws=laws,
                        reference=reference, reps=reps, seed=args.seed,
                        engine=args.engine, history_case=args.case,
                        ablations=not args.no_ablations,
                        sections=() if args.no_sections else SECTIONS,
                        command=command_line(args), limits=limits_from_args(args))
    size = sum(p.stat().st_size for p in Path(args.out).rglob("*") if p.is_file())
    print(f"wrote {path} ({size / 1e6:.2f} MB in {args.out})")
    return 0
