"""Why a flyable run sits at a rotor limit or is lost, and which vehicle option breaks the
nominal equivalence (MODEL.md S22.3).

Two computed readings beside the flyable campaign of ``report.flyable``:

- ``cause_campaign``: the flyable cases that miss a goal (a rotor at a limit in at least
  ``AT_LIMIT_GOAL`` of the steps, or a lost run) flown again with one cause removed at a
  time (``CAUSES``: the sensors made ideal, the wind removed, the model mismatch removed),
  the same laws, seed and stream indices, so every variant meets the draws of its case
  (common random numbers); ``cause_rows`` pairs each missing case and law with its figures
  in each variant, ``cause_lines`` prints them and counts which removal alone brings a pair
  under the goal.
- ``equivalence_by_option``: the flyable nominal case (no wind, no noise, no mismatch) with
  each vehicle option of the flyable vehicle alone, then all of them, ``RMS_dw`` of the
  second law against the first (the paper's pair): what keeps the two from agreeing to
  rounding on the flyable vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, Mapping, Sequence

from indindo.blocks.parameters import Case, SensorQuality, WindModel
from indindo.blocks.vehicle import VehicleOptions
from indindo.diagrams import registry, vehicle_options

from ..campaign.cases import CampaignCase
from ..campaign.flyable import FlyableSet
from ..campaign.run import CampaignResult, run_campaign
from ..format import measured, scientific

__all__ = ["CAUSES", "CAUSE_REPS", "Cause", "cause_campaign", "cause_rows", "cause_lines",
           "equivalence_by_option", "equivalence_lines"]

#: realisations per stochastic case of the runs with a cause removed
CAUSE_REPS = 3


@dataclass(frozen=True)
class Cause:
    """A cause of a flyable case that can be removed: ``key`` (a case-name suffix), ``label``
    (as the tables print it), ``present(case)`` and ``removed(case)``."""

    key: str
    label: str
    present: Callable[[Case], bool]
    removed: Callable[[Case], Case]


def _has_mismatch(case: Case) -> bool:
    return case.mass_variation != 0.0 or case.inertia_variation != 0.0


#: the causes, in the tables' order
CAUSES: tuple[Cause, ...] = (
    Cause("ideal_sensors", "ideal sensors", lambda c: c.sensor != SensorQuality(),
          lambda c: replace(c, sensor=SensorQuality())),
    Cause("no_wind", "no wind", lambda c: c.wind != WindModel(),
          lambda c: replace(c, wind=WindModel())),
    Cause("no_mismatch", "no mismatch", _has_mismatch,
          lambda c: replace(c, mass_variation=0.0, inertia_variation=0.0)),
)


def _variant_name(case: str, cause: Cause) -> str:
    return f"{case}__{cause.key}"


def cause_campaign(fly: FlyableSet, case_names: Sequence[str], controllers: Sequence[str],
                   reference: str, *, reps: int = CAUSE_REPS, seed: int = 0,
                   engine: str = "fast", progress=None,
                   limits: Mapping | None = None) -> CampaignResult | None:
    """The cases ``case_names`` of ``fly`` with each present cause removed, one campaign
    (case ``<name>__<cause key>``, the stream index of ``<name>``); None when no case has a
    cause to remove."""
    variants = []
    for cc in fly.cases:
        if cc.case.name not in case_names:
            continue
        for cause in CAUSES:
            if cause.present(cc.case):
                variants.append(CampaignCase(replace(cause.removed(cc.case),
                                                     name=_variant_name(cc.case.name, cause)),
                                             cc.index))
    if not variants:
        return None
    return run_campaign(variants, fly.settings, controllers=controllers, reference=reference,
                        reps=reps, seed=seed, engine=engine, progress=progress,
                        **dict(limits or {}))


def cause_rows(summary: Sequence[dict], variants: CampaignResult | None,
               pairs: Sequence[tuple[str, str]]) -> list[dict]:
    """Per (case, law) of ``pairs``: its ``frac_at_limit`` and lost share in the flyable
    campaign (``summary``) and, per cause, in the variant without it (absent: the case has
    no such cause). Shares are fractions of the realisations."""
    def figures(row):
        return {"frac_at_limit": float(row.get("frac_at_limit", math.nan)),
                "lost": int(row.get("n_lost", 0)) / max(int(row["n_reps"]), 1)}

    base = {(r["case"], r["controller"]): r for r in summary}
    var = {} if variants is None else {(r["case"], r["controller"]): r
                                       for r in variants.summary}
    out = []
    for case, law in pairs:
        row = {"case": case, "controller": law, **figures(base[(case, law)]), "without": {}}
        for cause in CAUSES:
            hit = var.get((_variant_name(case, cause), law))
            if hit is not None:
                row["without"][cause.key] = figures(hit)
        out.append(row)
    return out


def _percent(x: float) -> str:
    return measured(100.0 * x, 3) + " %" if math.isfinite(x) else "n/a"


def _cell(fig: Mapping | None) -> str:
    if fig is None:
        return "-"
    lost = f", {_percent(fig['lost'])} lost" if fig["lost"] else ""
    return _percent(fig["frac_at_limit"]) + lost


def cause_lines(rows: Sequence[dict], goal: float, reps: int) -> list[str]:
    """The table of ``cause_rows`` and, per cause, how many pairs its removal alone brings
    under ``goal`` with no run lost."""
    if not rows:
        return []
    L = [f"Where the steps at a limit and the lost runs come from: each case that misses a "
         f"goal flown again with one cause removed at a time, the same laws and draws, "
         f"{reps} realisations per stochastic case (MODEL.md S22.3). A cell is the share of "
         f"steps with a rotor at a limit (and of runs lost); - where the case has no such "
         f"cause.\n",
         "| case | law | flyable | " + " | ".join(f"{c.label}" for c in CAUSES) + " |",
         "|---|---|---|" + "---|" * len(CAUSES)]
    for r in rows:
        L.append(f"| {r['case']} | {registry.get(r['controller']).label} | {_cell(r)} | "
                 + " | ".join(_cell(r["without"].get(c.key)) for c in CAUSES) + " |")

    def meets(fig):
        return fig is not None and fig["frac_at_limit"] < goal and fig["lost"] == 0

    counts = []
    for c in CAUSES:
        n_with = sum(c.key in r["without"] for r in rows)
        if n_with:
            n_ok = sum(meets(r["without"].get(c.key)) for r in rows)
            counts.append(f"with {c.label} {n_ok} of {n_with}")
    L.append("")
    L.append(f"Pairs that meet both goals (a limit in fewer than {_percent(goal)} of the "
             f"steps, no run lost) once one cause is removed: " + "; ".join(counts) + ".")
    return L


def equivalence_by_option(fly: FlyableSet, controllers: Sequence[str], *, seed: int = 0,
                          engine: str = "fast", limits: Mapping | None = None) -> list[dict]:
    """``RMS_dw`` of ``controllers[1]`` against ``controllers[0]`` in the flyable nominal
    case (no wind, no noise, no mismatch: one deterministic run) on the paper's model, with
    each vehicle option of the flyable vehicle alone, and with all of them."""
    first, other = controllers[0], controllers[1]
    nominal = next(cc for cc in fly.cases if not any(c.present(cc.case) for c in CAUSES))
    vehicle = fly.settings.vehicle
    variants = {"none (the paper's model)": VehicleOptions()}
    for e in vehicle_options.entries():
        if e.is_on(vehicle):
            variants[e.label] = e.write(VehicleOptions(), e.read(vehicle))
    variants["all of them (the flyable vehicle)"] = vehicle
    out = []
    for label, v in variants.items():
        res = run_campaign([nominal], replace(fly.settings, vehicle=v),
                           controllers=(first, other), reference=first, seed=seed,
                           engine=engine, **dict(limits or {}))
        row = next(r for r in res.rows if r["controller"] == other)
        out.append({"option": label, "rms_dw": float(row[f"rms_dw_vs_{first}"]),
                    "diverged": bool(row["diverged"])})
    return out


def equivalence_lines(rows: Sequence[dict], controllers: Sequence[str],
                      rounding: float) -> list[str]:
    """The table of ``equivalence_by_option`` and the options that keep the pair apart
    (``RMS_dw`` above ``rounding``)."""
    a, b = (registry.get(k).label for k in controllers[:2])
    apart = [r["option"] for r in rows[1:-1] if not r["rms_dw"] <= rounding]
    L = [f"What keeps {a} and {b} apart in the nominal case on this vehicle: RMS_dw of "
         f"{b} against {a} in the flyable nominal case with each vehicle option alone.\n",
         f"| vehicle options | RMS_dw {b} vs {a} [N] |", "|---|---|"]
    L += [f"| {r['option']} | {measured(r['rms_dw'], 3)}"
          + (" (diverged)" if r["diverged"] else "") + " |" for r in rows]
    L.append("")
    L.append(f"Above rounding ({scientific(rounding, 0)} N) alone: "
             + (", ".join(apart) if apart else "none") + ".")
    return L
