"""Ablations: the base campaign with one modelling choice changed at a time.

The variants (``VARIANTS``) run the paper's figures' controllers on the same cases, seed
and realisations as the base; ``realistic_vehicle`` runs every law of the comparison too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, Mapping, Sequence

from indindo.blocks.parameters import ObserverGains, Settings
from indindo.blocks.vehicle import REALISTIC_VEHICLE
from indindo.diagrams import registry, vehicle_options

from ..campaign.cases import CampaignCase
from ..campaign.run import CampaignResult, run_campaign, write_tables
from ..format import ABSOLUTE_FLOOR, measured, number
from ..outputs import write_csv
from ..progress import Progress
from .claims import claims_grid, claims_markdown
from .context import METRIC_NAMES, ReportContext, SectionOutput, section

__all__ = ["ABLATION_COLUMNS", "REALISTIC_METRICS", "REALISTIC_VARIANT", "VARIANTS", "Variant",
           "ablation_markdown", "ablation_rows", "realistic_markdown", "realistic_rows",
           "run_ablations", "write_ablations", "write_realistic_vehicle"]

ABLATION_COLUMNS = ("variant", "case", "controller", "metric", "base", "value", "ratio")
#: metrics of the laws under the realistic vehicle beside the base
REALISTIC_METRICS = ("rms_p", "rms_R", "energy", "frac_at_limit")
#: the ablation that runs every law of the comparison
REALISTIC_VARIANT = "realistic_vehicle"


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
            f"realistic vehicle: {vehicle_options.describe_vehicle(REALISTIC_VEHICLE)} "
            f"(MODEL.md S16)",
            lambda s: s.with_vehicle(REALISTIC_VEHICLE), every_law=True),
)


def run_ablations(cases: Sequence[CampaignCase], settings: Settings, *,
                  controllers: Sequence[str], laws: Sequence[str], reference: str,
                  reps: int | None, seed: int, engine: str,
                  progress: Callable[[str], Progress | None] = lambda label: None,
                  limits: Mapping[str, object] | None = None,
                  variants: Sequence[Variant] = VARIANTS,
                  ) -> tuple[dict[str, CampaignResult], dict[str, str]]:
    """One campaign per variant whose settings differ from the base.

    Parameters
    ----------
    cases, settings, reps, seed, engine : those of the base campaign.
    controllers : the paper's figures' controllers (every variant runs them).
    laws : the controllers a variant with ``every_law`` runs too.
    reference : the reference of the variants' ``rms_dw_vs_*``.
    progress : a progress bar for a label (or None).
    limits : ``max_memory`` / ``max_lane_steps`` (``run_campaign``).
    variants : the variants to run, in this order.

    Returns
    -------
    (campaigns by variant key, reason by key of every variant not run).
    """
    results: dict[str, CampaignResult] = {}
    skipped: dict[str, str] = {}
    for v in variants:
        s_v = v.apply(settings)
        if s_v == settings:
            skipped[v.key] = "identical to the base settings"
            continue
        ctrl_v = tuple(dict.fromkeys((*controllers, *laws))) if v.every_law else controllers
        results[v.key] = run_campaign(cases, s_v, controllers=ctrl_v, reference=reference,
                                      reps=reps, seed=seed, engine=engine,
                                      progress=progress(f"report: ablation {v.key}"),
                                      **dict(limits or {}))
    return results, skipped


# ------------------------------------------------------------------ numbers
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
                # no ratio of a value at rounding level: its digits are the CPU kind's
                ratio = (f" (×{number(v / b, 3)})" if min(abs(v), abs(b)) >= ABSOLUTE_FLOOR
                         and math.isfinite(v / b) else "")
                cells.append(measured(v) + ratio)
            out.append(f"| {s['case']} | {s['controller']} | {measured(float(s[m]))} | "
                       + " | ".join(cells) + " |")
        out.append("")
    legend = "; ".join(f"`{k}`: {labels[k]}" for k in keys)
    return f"Variants: {legend}.\n\n" + "\n".join(out)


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
            cells += [measured(r[f"{m}_base"]), measured(r[m])]
        cells.append(measured(r["frac_at_limit"]))
        L.append("| " + " | ".join(cells) + " |")
    return "\n".join(L)


# ------------------------------------------------------------------ the sections
def write_ablations(ctx: ReportContext) -> SectionOutput:
    """The verdict grid, the deciding numbers per variant and how each metric moves;
    ``data/ablations.csv`` and the tables of every variant."""
    L = ["## Ablations: one modelling choice changed at a time\n"]
    if not ctx.variants:
        L.append("Not run (" + ("; ".join(f"{k}: {v}" for k, v in ctx.skipped.items())
                                 or "--no-ablations") + ").\n")
        return section(L)
    files = [write_csv(ctx.data / "ablations.csv", ablation_rows(ctx.base, ctx.variants),
                       ABLATION_COLUMNS)]
    for k, r in ctx.variants.items():
        files += write_tables(r, ctx.data / f"ablation_{k}")
    L.append("The same campaign (cases, seed, realisations) with one setting changed "
             "from the base. Verdict and effect of every claim (effect: the relative difference "
             "in the claimed direction, as in the claims table):\n")
    for k in ctx.variants:
        L.append(f"- `{k}`: {ctx.labels[k]}")
    L.append("")
    L.append(claims_grid(ctx.claims, ctx.variant_claims))
    L.append("\nDeciding numbers per variant:\n")
    for k, res in ctx.variant_claims.items():
        L.append(f"<details><summary><code>{k}</code></summary>\n")
        L.append(claims_markdown(res))
        L.append("\n</details>\n")
    L.append("### How each metric moves\n")
    L.append(f"Value under each variant and its ratio to the base. File: "
             f"[ablations.csv]({ctx.rel(files[0])}); per-variant "
             "`metrics.csv` / `summary.csv` in `data/ablation_*`.\n")
    L.append(ablation_markdown(ctx.base, ctx.variants, ctx.labels))
    return section(L, files)


def write_realistic_vehicle(ctx: ReportContext) -> SectionOutput:
    """Every law under the realistic vehicle beside the base (nothing when not run)."""
    if REALISTIC_VARIANT not in ctx.variants:
        return section([])
    real = ctx.variants[REALISTIC_VARIANT]
    L = ["### Every law under the realistic vehicle\n",
         f"`{REALISTIC_VARIANT}` ran every law of the comparison ("
         + ", ".join(f"`{k}`" for k in real.controllers) + ") on the same wind "
         "and noise as the base. Means over the runs that completed; a run that "
         "left the 100 m box counts as diverged (saturation alone does not); the "
         "fraction of steps with a rotor on a bound is that of the realistic "
         "runs (the base has no bounds). Files: "
         f"`data/ablation_{REALISTIC_VARIANT}/`.\n",
         realistic_markdown(realistic_rows(ctx.base.summary, real.summary, real.controllers)),
         ""]
    return section(L)
