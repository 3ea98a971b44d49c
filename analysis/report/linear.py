"""The linear analysis' section of the report (``analysis.linear``): hover modes, stability
under mass and inertia mismatch, disturbance to tracking error, and what it means for
choosing a controller. Every number and verdict comes from the summary."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

from indindo.blocks.parameters import DEFAULT_SETTINGS, Settings
from indindo.diagrams import registry
from indindo.diagrams.loops import CONTROLLERS

from ..format import general, number
from ..frequency import ESTIMATORS
from ..linear import CLUSTER_RADIUS, FREQUENCIES, summary
from ..outputs import write_markdown

__all__ = ["law_label", "section_text", "write_section"]


def _fmt(x: float, digits: int = 3) -> str:
    """``format.number`` at the section's three significant digits."""
    return number(x, digits)


def _pct(v: float | None, digits: int = 3) -> str:
    """A variation as a percentage of ``digits`` significant digits (``none found``: no
    boundary)."""
    return "none found" if v is None else f"{number(100 * v, digits)} %"


def law_label(s: dict, key: str) -> str:
    """The law's label as the summary recorded it (registry label otherwise)."""
    return s.get("labels", {}).get(key) or registry.get(key).label


def _laws(s: dict) -> list[str]:
    """The laws of the summary's modes, in order."""
    return s.get("controllers") or list(CONTROLLERS)


def _join(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _modes_text(s: dict) -> str:
    """The sentences on the slowest modes: outer loop, laws compared, fast engine."""
    f, ol, m0 = _fmt, s["outer_loop"], s["modes"]
    laws = _laws(s)
    n = ol["n_roots"]
    matched = all(ol[c]["n_matched"] == n for c in laws)
    diff = max(ol[c]["max_difference_rad_s"] for c in laws)
    if matched:
        first = (f"The slowest modes are the outer loop's: all {n} roots of s^2 + K_v s + K_p "
                 f"and s^2 + K_Omega s + K_R (per axis, S7) are modes of every loop, to "
                 f"{f(diff)} rad/s.")
    else:
        counts = ", ".join(f"{ol[c]['n_matched']} for {law_label(s, c)}" for c in laws)
        first = (f"Not all {n} roots of the outer loop alone (s^2 + K_v s + K_p and "
                 f"s^2 + K_Omega s + K_R per axis, S7) are modes of the loops: {counts} match "
                 f"within a relative {f(s['tolerances']['outer_loop_rtol'])} (largest "
                 f"distance {f(diff)} rad/s); the inner loop moves the others.")
    others, bare = [], []
    for c in laws:
        if ol[c]["slowest_other_rad_s"] is None:
            bare.append(law_label(s, c))
            continue
        k = ol[c]["n_outer_faster_than_other"]  # outer-loop roots faster than this mode
        where = ("faster than every outer-loop root" if k == 0
                 else "slower than every outer-loop root" if k == n
                 else f"slower than {k} of the outer-loop roots")
        others.append(f"{f(ol[c]['slowest_other_rad_s'])} rad/s for {law_label(s, c)} ({where})")
    second = ("The slowest mode the estimators add is at " + _join(others) + "." if others
              else "")
    if bare:
        second += (f" {_join(bare)} {'has' if len(bare) == 1 else 'have'} no mode besides the "
                   "outer loop's and the one-step modes.")
    d = ol["max_slowest_difference_between_controllers_rad_s"]
    k = ol["n_slowest_compared"]
    indi_slowest = m0[f"{CONTROLLERS[0]}_dm+0.0"]["slowest"][:k]
    same = d <= s["tolerances"]["outer_loop_rtol"] * min(
        abs(complex(m["real_rad_s"], m["imag_rad_s"])) for m in indi_slowest)
    third = (f"The {k} slowest modes of every law {'agree' if same else 'differ'} with INDI's "
             f"(largest difference {f(d)} rad/s).")
    dif = [e["max_slow_mode_difference_vs_fast_jacobian_rad_s"] for e in m0.values()
           if "max_slow_mode_difference_vs_fast_jacobian_rad_s" in e]
    difA = [e["max_matrix_difference_vs_fast_jacobian"] for e in m0.values()
            if "max_matrix_difference_vs_fast_jacobian" in e]
    fourth = (f"The modes slower than {f(s['slow_mode_limit_rad_s'])} rad/s agree with those "
              f"of a central-difference Jacobian of the fast engine's step to {f(max(dif))} "
              f"rad/s (largest matrix entry difference {f(max(difA))}; poles closer than "
              f"{f(s.get('cluster_radius', CLUSTER_RADIUS))} in z, such as the ESO's triple "
              "pole, are compared by their mean: a perturbation splits a k-fold pole by its "
              "k-th root).")
    return " ".join(x for x in (first, second, third, fourth) if x)


def _boundary_lines(s: dict) -> list[str]:
    """One bullet per controller: where it loses stability, and the time-domain checks."""
    f, sm, lo = _fmt, s["stability_map"], s["boundary_search"][0]
    lines = []
    for ctrl in CONTROLLERS:
        bb = s["boundaries"][ctrl]
        where = ("stable on the whole map; below it, it loses stability" if sm[f"{ctrl}_all_stable"]
                 else "unstable somewhere on the map; below it, it loses stability")
        lines.append(
            f"- {law_label(s, ctrl)} is {where} for mass variation below {_pct(bb['mass'])} "
            f"(closed form {_pct(bb['mass_closed_form'])}), inertia below {_pct(bb['inertia'])} "
            f"(closed form {_pct(bb['inertia_closed_form'])}), both together below "
            f"{_pct(bb['both'])} (searched down to {_pct(lo, 4)}).")
    if "boundary_checks" in s:
        lines.append("")
        for ctrl, c in s["boundary_checks"].items():
            def change(g):
                return (f"grows by a factor {f(g)}" if g > 1.0 else f"shrinks to {f(g)} of itself")
            confirmed = c["unstable_side_growth"] > 1.0 and c["stable_side_growth"] < 1.0
            lines.append(
                f"- Time simulation over {c['steps']} steps, {law_label(s, ctrl)}: a small "
                f"perturbation {change(c['unstable_side_growth'])} at "
                f"dm = {f(100 * c['unstable_side_variation'])} % and "
                f"{change(c['stable_side_growth'])} at "
                f"dm = {f(100 * c['stable_side_variation'])} %: the boundary "
                f"{'is confirmed' if confirmed else 'is not confirmed'}.")
    return lines


def _worse(ratio: float, tol: float) -> str:
    """NDI+NDO's error over INDI's as a verdict."""
    if ratio > 1.0 + tol:
        return "worse"
    if ratio < 1.0 - tol:
        return "better"
    return "as well"


def _disturbance_text(s: dict) -> str:
    """The ratio of the two controllers' disturbance gains, explained by the bandwidths."""
    f, r, e = _fmt, s["disturbance_ratio"], s["estimators"]
    tol = s["tolerances"]["ratio_tol"]
    bw_ratio = e["filter_over_observer"]
    near = all(abs(r[k] / bw_ratio[k] - 1.0) <= tol for k in ("force", "torque"))
    return (f"At {f(r['frequency_rad_s'])} rad/s a force disturbance leaves {f(r['force'])} "
            f"times the position error with NDI+NDO as with INDI, a torque disturbance "
            f"{f(r['torque'])} times the attitude error. At low frequency the residual of a "
            "first-order estimator is about omega over its bandwidth, so these ratios should "
            f"be close to the ratio of INDI's to the observer's bandwidth, {f(bw_ratio['force'])} "
            f"(force) and {f(bw_ratio['torque'])} (torque): "
            + ("they are, within a relative "
               f"{f(tol)}." if near else "they are not; the outer loop shapes the response."))


def _ratios_text(s: dict) -> str:
    """Every law's nominal disturbance gain relative to INDI's, at both frequencies."""
    ratios = {c: r for c, r in s.get("disturbance_ratios", {}).items() if c != CONTROLLERS[1]}
    if not ratios:
        return ""
    f = _fmt
    parts = []
    for kind, err in (("force", "position"), ("torque", "attitude")):
        cells = [law_label(s, c) + " "
                 + " and ".join(f(r[f"{kind}_at_{w:g}_rad_s"]) for w in FREQUENCIES)
                 for c, r in ratios.items()]
        parts.append(f"a {kind} disturbance leaves {_join(cells)} times INDI's {err} error")
    ws = " and ".join(general(w) for w in FREQUENCIES)
    return (f"The other laws, nominal, at {ws} rad/s: " + "; ".join(parts) + ". Without an "
            "observer the outer loop alone rejects the disturbance; a first-order observer "
            "(NDO, MBO) leaves a residual of about omega over its bandwidth, the ESO, which "
            "follows a ramp without error, one of second order in that ratio.")


def _conclusion(s: dict) -> str:
    """The closing paragraph; each verdict follows from the numbers in ``s``."""
    f, sm, tol = _fmt, s["stability_map"], s["tolerances"]
    lo, hi = s["mismatch_range"]
    unstable = [law_label(s, c) for c in CONTROLLERS if not sm[f"{c}_all_stable"]]
    found = [(v, c, d) for c in CONTROLLERS for d in ("mass", "inertia", "both")
             if (v := s["boundaries"][c][d]) is not None]
    if unstable:
        stability = (f"{' and '.join(unstable)} {'loses' if len(unstable) == 1 else 'lose'} "
                     f"stability inside the mismatch range [{f(lo)}, {f(hi)}] (smallest "
                     "1 - spectral radius "
                     + ", ".join(f"{f(sm[f'{c}_min_one_minus_spectral_radius'])} for "
                                 f"{law_label(s, c)}" for c in CONTROLLERS)
                     + "), so the campaign's mismatch results include a loss of stability, "
                       "not only of performance.")
    elif not found:
        stability = (f"Neither loop loses stability from mass or inertia mismatch at hover: "
                     f"none on the map [{f(lo)}, {f(hi)}] and no boundary down to "
                     f"{_pct(s['boundary_search'][0], 4)}, so the mismatch results of the "
                     "campaign are a matter of performance, not of stability margins.")
    else:
        v, c, d = max(found)
        what = {"mass": "mass", "inertia": "inertia", "both": "mass and inertia"}[d]
        if v <= tol["vanishing_variation"]:
            tail = (f"which needs an almost vanishing true {what}, so the mismatch results of "
                    "the campaign are a matter of performance, not of stability margins.")
        else:
            tail = ("not far beyond the map, so a larger mismatch than the campaign's can "
                    "cost stability.")
        stability = (f"Neither loop loses stability from mass or inertia mismatch at hover "
                     f"on the map [{f(lo)}, {f(hi)}]; the nearest boundary is "
                     f"{law_label(s, c)}'s at {_pct(v)} ({what} variation), {tail}")
    r, e = s["disturbance_ratio"], s["estimators"]
    verdicts = {_worse(r[k], tol["ratio_tol"]) for k in ("force", "torque")}
    bw, hz = e["bandwidths_rad_s"], e["cutoffs_hz"]
    lam_f = bw[f"{ESTIMATORS[1]}_force"]  # the NDO's
    read_as_rad = math.isclose(lam_f, hz["translational"], rel_tol=1e-9)
    note = (f" (lambda_F = {f(lam_f)} rad/s has the number of the cut-off "
            f"f_c = {f(hz['translational'])} Hz)" if read_as_rad else "")
    if verdicts == {"as well"}:
        bandwidth = (f"The two reject slow disturbances equally well (ratios {f(r['force'])} "
                     f"and {f(r['torque'])} at {f(r['frequency_rad_s'])} rad/s), so the "
                     "campaign's tracking RMS should not separate them through this mechanism.")
    elif len(verdicts) == 1:
        word = verdicts.pop()
        bandwidth = (
            f"The difference that matters is the bandwidth: the observer is "
            f"{f(e['filter_over_observer']['force'])} times "
            f"{'slower' if e['filter_over_observer']['force'] > 1 else 'faster'} than "
            f"INDI's filter on the force channel{note}, and NDI+NDO rejects slow "
            f"disturbances and model errors {word} (ratios {f(r['force'])} and "
            f"{f(r['torque'])} at {f(r['frequency_rad_s'])} rad/s). While tracking, a mass "
            "or inertia error acts as such a disturbance (the model error times the "
            "commanded acceleration, at the trajectory frequencies), so this is the "
            "mechanism to look for in the campaign's tracking RMS.")
    else:
        bandwidth = (f"The two channels disagree: NDI+NDO's error is {f(r['force'])} times "
                     f"INDI's for a force and {f(r['torque'])} times for a torque disturbance "
                     f"at {f(r['frequency_rad_s'])} rad/s, so neither rejects slow "
                     "disturbances better on both.")
    mo = s["matched_observer"]
    closes = all(abs(mo[k] - 1.0) <= tol["ratio_tol"] for k in ("force", "torque"))
    matched = (f"An observer matched to the filter (lambda = 2 pi f_c: "
               f"{f(mo['force_bandwidth_rad_s'])} and {f(mo['torque_bandwidth_rad_s'])} rad/s) "
               f"{'closes' if closes else 'does not close'} the gap: the ratios become "
               f"{f(mo['force'])} and {f(mo['torque'])}; the frequency section compares the "
               "noise each estimator then passes.")
    return " ".join(("**What it means for choosing a controller.**", stability, bandwidth,
                     matched))


def section_text(s: dict) -> str:
    """The Markdown of the linear section; every number and verdict comes from ``s``."""
    f = _fmt
    lines = ["## Closed-loop linearisation about hover", ""]
    lo, hi = s["mismatch_range"]
    m0 = s["modes"]
    lines += [
        "Every loop is linearised with python-control about hover (reference held at a "
        "point) at the exact equilibrium (one update step moves it by at most "
        f"{f(max(v['equilibrium_residual'] for v in m0.values()))}). Discrete eigenvalues "
        "map to continuous ones by s = ln(z)/Ts; one-step modes (z = 0: the directions off "
        "the rotation group, the held inputs, delayed copies of states) are counted apart.",
        "",
        "| loop | dm = dJ | 1 - spectral radius | z = 0 modes "
        "| slowest modes s [rad/s] (damping) |",
        "|---|---|---|---|---|",
    ]
    for key, e in m0.items():
        ctrl, dv = key.split("_dm")
        slow = ", ".join(
            f"{f(m['real_rad_s'])}" + (f" +- {f(m['imag_rad_s'])}j" if m["imag_rad_s"] > 0 else "")
            + f" ({f(m['damping'])})" for m in e["slowest"][:4])
        lines.append(f"| {law_label(s, ctrl)} | {f(float(dv))} | "
                     f"{f(e['one_minus_spectral_radius'])} | {e['n_zero_modes']} | {slow} |")
    lines += ["", _modes_text(s)]
    off = [(k, e["equilibrium_offset_z_m"]) for k, e in m0.items()
           if abs(e.get("equilibrium_offset_z_m", 0.0)) > 1e-6]
    if off:
        lines += ["", "Equilibria off the reference point (a law that does not estimate the "
                  "disturbance holds a mass error with a position error): "
                  + "; ".join(f"{law_label(s, k.split('_dm')[0])} at dm = dJ = "
                              f"{f(float(k.split('_dm')[1]))}: e_p,z = {f(v)} m" for k, v in off)
                  + "."]
    lines += ["", "### Stability under mass and inertia mismatch", "",
              "The map and its boundaries cover the paper's pair."]
    sm = s["stability_map"]
    for ctrl in CONTROLLERS:
        verdict = "stable everywhere" if sm[f"{ctrl}_all_stable"] else "unstable somewhere"
        inner = (f" With the outer loop's roots removed (each paired with its nearest mode), "
                 f"1 - the inner (inversion and estimation) loop's spectral radius goes from "
                 f"{f(sm[f'{ctrl}_inner_one_minus_spectral_radius_min'])} to "
                 f"{f(sm[f'{ctrl}_inner_one_minus_spectral_radius_max'])}: that is where the "
                 "mismatch shows; the full radius is the outer attitude loop's slowest root, "
                 "which no mismatch moves."
                 if f"{ctrl}_inner_one_minus_spectral_radius_min" in sm else "")
        lines.append(f"- {law_label(s, ctrl)}: smallest 1 - spectral radius over dm, dJ in "
                     f"[{f(lo)}, {f(hi)}]: {f(sm[f'{ctrl}_min_one_minus_spectral_radius'])} "
                     f"({verdict}).{inner}")
    lines += [""] + _boundary_lines(s)
    lines += ["", "### Disturbance to tracking error", "",
              "| loop | dm = dJ | force to e_p at 1 rad/s [m/N] | at 2 rad/s | "
              "torque to e_R at 1 rad/s [1/(N m)] | at 2 rad/s |",
              "|---|---|---|---|---|---|"]
    sim = s.get("disturbance_response_simulated", {})
    for key, e in s["disturbance_response"].items():
        ctrl, dv = key.split("_dm")
        cells = []
        for kind in ("force", "torque"):
            for w in FREQUENCIES:
                k = f"{kind}_x_gain_at_{w:g}_rad_s"
                cell = f(e[k])
                if key in sim:
                    cell += f" (sim {f(sim[key][k])})"
                cells.append(cell)
        lines.append(f"| {law_label(s, ctrl)} | {f(float(dv))} | " + " | ".join(cells) + " |")
    lines += ["", _disturbance_text(s)]
    others = _ratios_text(s)
    if others:
        lines += ["", others]
    lines += ["", _conclusion(s), ""]
    return "\n".join(lines)


def write_section(out_dir: Path, s: dict | None = None, *,
                  settings: Settings = DEFAULT_SETTINGS,
                  progress: Callable[[int, int], None] | None = None) -> Path:
    """Write ``out_dir/linear.md`` (computing the summary unless given); return its path.

    ``progress(done, total)`` follows the summary's computation (e.g. ``Progress("linear")``).
    """
    s = summary(settings, progress=progress) if s is None else s
    return write_markdown(out_dir, "linear", section_text(s))
