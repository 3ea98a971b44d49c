"""Could a real vehicle fly the cases? The demanded wrench against a rotor-limited platform."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from indindo.blocks.allocation import allocation_inverse, allocation_matrix
from indindo.blocks.parameters import Platform
from indindo.blocks.vehicle import RotorLimits
from indindo.diagrams import registry

from ..format import measured, number
from .context import ReportContext, SectionOutput, img, save_figure, section

__all__ = ["VEHICLE_COLUMNS", "vehicle_capability", "vehicle_markdown", "vehicle_summary",
           "verdict_text", "write_vehicle"]

#: per-run columns of the realistic-vehicle metrics the section on a real vehicle reads
VEHICLE_COLUMNS = ("force_peak", "force_ss", "torque_peak", "torque_ss",
                   "frac_negative_thrust", "frac_beyond_limits", "u_peak_over_max",
                   "asked_beyond_limits")


# ------------------------------------------------------------------ numbers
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


def verdict_text(row: dict) -> str:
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
    torques = ", ".join(f"{axes[a]} up to {number(cap['torque_pos'][a])} positive and "
                        f"{number(cap['torque_neg'][a])} negative" for a in range(3))
    model = ("the paper's model: unlimited, signed rotor inputs" if vs["paper_model"] else
             "the vehicle options in force (see the settings above)")
    L = [f"The base campaign runs {model}. Its commanded wrench is set against a "
         "version of the platform whose rotors give a "
         f"thrust-to-weight ratio of {number(cap['thrust_to_weight'])} (an assumption, "
         f"MODEL.md S16): unidirectional rotors, {number(cap['u_min'])} <= u_i <= u_max = "
         f"{number(cap['u_max'])} (rad/s)^2. All rotors at u_max give "
         f"{number(cap['thrust_max'])} N along body z (the hover thrust m_n g is "
         f"{number(cap['hover_thrust'])} N). Holding the hover force and no torque about the "
         f"other two axes, the rotors can give a torque [N m] about body {torques}; the "
         f"smallest, {number(cap['torque_min'])} N m, is the torque-capability line below "
         "(closed forms in `analysis.report.vehicle.vehicle_capability`).\n",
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
                 + " | ".join(measured(c) for c in cells) + f" | {verdict_text(r)} |")
    return "\n".join(L)


# ------------------------------------------------------------------ the section
def write_vehicle(ctx: ReportContext) -> SectionOutput:
    """The section "Could a real vehicle fly these cases?": table and demand figure."""
    from .figures import fig_vehicle_demand

    vs = vehicle_summary(ctx.base.summary, ctx.controllers, ctx.settings.platform,
                         paper_model=ctx.settings.vehicle.is_paper_model)
    figure = save_figure(fig_vehicle_demand(ctx.base.summary, ctx.case_names, vs["capability"],
                                            controllers=ctx.controllers),
                         ctx.figures / "vehicle_demand")
    L = ["## Could a real vehicle fly these cases?\n",
         vehicle_markdown(vs), "",
         img(ctx.out, figure, "demanded wrench vs capability"),
         "\nBars: peak (light) and steady-state mean (hatched) of the demanded |F_b| and "
         "|tau_b|, mean over realisations, log scale; lines: the capability above. The "
         "axes start three decades below the capability line; a smaller demand (the "
         "table gives it) falls below the axis.\n"]
    return section(L, [figure])
