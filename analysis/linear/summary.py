"""Every number of the linear section (see the package's docstring)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from indindo.blocks.parameters import DEFAULT_SETTINGS, ObserverGains, Settings
from indindo.diagrams import registry
from indindo.diagrams.loops import CONTROLLERS

from ..frequency import ESTIMATORS, estimator_poles
from .hover import (equilibrium_residual, fast_jacobian, hover_case, hover_equilibrium,
                    hover_settings, linearize_loop)
from .modes import (CLUSTER_RADIUS, OUTER_LOOP_RTOL, Modes, estimator_bandwidths,
                    match_outer_loop, mode_difference, modes, outer_loop_roots)
from .responses import (disturbance_channel, gain_at, perturbation_growth,
                        simulated_amplitude)
from .stability import (BOUNDARY_SEARCH, DIRECTIONS, MISMATCH_RANGE, boundary_search_steps,
                        discrete_boundary_closed_form, stability_boundary, stability_map)

__all__ = ["CHECK_STEPS", "FREQUENCIES", "MISMATCHES", "RATIO_TOL", "SLOW_MODE_LIMIT",
           "VANISHING", "linear_laws", "summary"]

FREQUENCIES = (1.0, 2.0)        # trajectory frequencies a_x, a_y [rad/s]
MISMATCHES = (-0.2, 0.0, 0.2)   # dm = dJ of the disturbance responses
CHECK_STEPS = 100               # steps of the time-simulation check of a boundary
SLOW_MODE_LIMIT = 100.0         # [rad/s] modes slower than this are compared across engines
RATIO_TOL = 0.1                 # ratios within 10 % of a reference count as equal
VANISHING = -0.9                # a boundary below this needs a true mass/inertia < 10 % of m_n


# ------------------------------------------------------------------ summary
def _modes_entry(m: Modes, n_slow: int = 6) -> dict:
    return {"spectral_radius": m.spectral_radius,
            "one_minus_spectral_radius": 1.0 - m.spectral_radius, "n_modes": int(m.z.size),
            "n_zero_modes": m.n_zero, "slowest": m.slowest(n_slow),
            "fastest_rad_s": float(m.s.real.min())}


class _Work:
    """Work done across the summary's stages, reported as ``progress(done, total)``.

    Units are roughly one stability-map point (one fast Jacobian and its eigenvalues), so
    the ETA holds across stages of different cost.
    """

    def __init__(self, progress: Callable[[int, int], None] | None, total: int):
        self.progress, self.total, self.done = progress, int(total), 0

    def __call__(self, units: int = 1) -> None:
        self.done += int(units)
        if self.progress is not None:
            self.progress(min(self.done, self.total), self.total)


# cost of a stage in map points (measured: a map point ~0.1 s, a linearisation ~1 s,
# a simulated disturbance response 1-3 s)
_COST_MODES, _COST_CHECK, _COST_SIM, _COST_MATCHED = 10, 2, 60, 10


def _ratio(a: float, b: float) -> float:
    return a / b if b != 0 else math.inf


def linear_laws(controllers: Sequence[str] | None = None) -> list[str]:
    """The laws of ``summary``'s modes and disturbance gains: the paper's pair
    (``CONTROLLERS``) first, then every other registered law (or of ``controllers``)."""
    laws = list(registry.keys() if controllers is None else controllers)
    for c in laws:
        registry.get(c)
    return list(CONTROLLERS) + [c for c in laws if c not in CONTROLLERS]


def summary(settings: Settings = DEFAULT_SETTINGS, *, grid: int = 22,
            simulate: bool = True, boundary_tol: float = 1e-6,
            progress: Callable[[int, int], None] | None = None,
            controllers: Sequence[str] | None = None) -> dict:
    """Every number of the linear section, computed (JSON-ready).

    Hover modes and disturbance-to-error gains cover every law of ``controllers``; the
    stability map, its boundaries and the time-simulation checks cover the paper's pair
    (``diagrams.loops.CONTROLLERS``, always included).

    Parameters
    ----------
    settings : model settings (the reference is held at hover).
    grid : points per axis of the stability map.
    simulate : also run the time-simulation checks (boundaries, disturbance gains).
    boundary_tol : bisection tolerance of the stability boundaries.
    progress : ``progress(done, total)`` callback (e.g. ``analysis.progress.Progress``).
    controllers : registry keys (default: every registered law).
    """
    laws = linear_laws(controllers)
    law_indi, law_ndo = CONTROLLERS  # the paper's pair, and their estimators
    est_indi, est_ndo = ESTIMATORS
    if int(grid) != grid or grid < 2:
        raise ValueError(f"grid must be an integer >= 2, got {grid!r}")
    if not (math.isfinite(boundary_tol) and boundary_tol > 0):
        raise ValueError(f"boundary_tol must be positive and finite, got {boundary_tol!r}")
    grid = int(grid)
    n_c, n_m, n_l = len(CONTROLLERS), len(MISMATCHES), len(laws)
    work = _Work(progress, n_l * n_m * _COST_MODES + n_c * grid * grid
                 + 3 * n_c * boundary_search_steps(boundary_tol) + _COST_MATCHED
                 + (n_c * _COST_CHECK + n_c * n_m * _COST_SIM if simulate else 0))
    hs = hover_settings(settings)
    Ts = hs.sample_time
    out: dict = {"sample_time_s": Ts, "mismatch_range": list(MISMATCH_RANGE),
                 "mismatches": list(MISMATCHES), "frequencies_rad_s": list(FREQUENCIES),
                 "boundary_search": list(BOUNDARY_SEARCH),
                 "slow_mode_limit_rad_s": SLOW_MODE_LIMIT, "controllers": laws,
                 "labels": {c: registry.get(c).label for c in laws},
                 "cluster_radius": CLUSTER_RADIUS,
                 "tolerances": {"outer_loop_rtol": OUTER_LOOP_RTOL, "ratio_tol": RATIO_TOL,
                                "vanishing_variation": VANISHING}}
    # modes and equilibrium residuals, nominal and +-20 %
    roots = outer_loop_roots(hs)
    out["outer_loop"] = {"roots_real_rad_s": [float(r.real) for r in roots],
                         "roots_imag_rad_s": [float(r.imag) for r in roots],
                         "n_roots": int(roots.size)}
    lin_models: dict = {}
    out["modes"] = {}
    for ctrl in laws:
        for dv in MISMATCHES:
            case = hover_case(dv, dv)
            x = hover_equilibrium(ctrl, hs, case)
            lin = linearize_loop(ctrl, hs, case, x=x)
            lin_models[(ctrl, dv)] = lin
            m = modes(lin.A, Ts)
            entry = _modes_entry(m)
            entry["equilibrium_residual"] = equilibrium_residual(ctrl, hs, case, x)
            entry["equilibrium_offset_z_m"] = float(x[2] - hs.reference.altitude)
            if dv == 0.0:
                A_fast = fast_jacobian(ctrl, hs, case, x)
                mf = modes(A_fast, Ts)
                # in z, then in rad/s (|dz| / Ts near z = 1)
                entry["max_slow_mode_difference_vs_fast_jacobian_rad_s"] = mode_difference(
                    m, mf, limit_rad_s=SLOW_MODE_LIMIT) / Ts
                entry["max_matrix_difference_vs_fast_jacobian"] = float(
                    np.max(np.abs(A_fast - lin.A)))
                out["outer_loop"][ctrl] = match_outer_loop(m, roots)
            out["modes"][f"{ctrl}_dm{dv:+.1f}"] = entry
            work(_COST_MODES)
    # the slowest modes of every law side by side with INDI's (nominal)
    slowest = {c: out["modes"][f"{c}_dm+0.0"]["slowest"] for c in laws}
    n_cmp = min(len(v) for v in slowest.values())
    out["outer_loop"]["n_slowest_compared"] = n_cmp
    out["outer_loop"]["max_slowest_difference_between_controllers_rad_s"] = float(max(
        abs(complex(a["real_rad_s"], a["imag_rad_s"]) - complex(b["real_rad_s"], b["imag_rad_s"]))
        for c in laws for a, b in zip(slowest[laws[0]][:n_cmp], slowest[c][:n_cmp])))
    # stability map over the range, then boundaries beyond it
    dms = np.linspace(*MISMATCH_RANGE, grid)
    maps = {ctrl: stability_map(ctrl, hs, dms, dms, row_done=lambda: work(grid))
            for ctrl in CONTROLLERS}
    # the same Jacobians' modes with the outer loop's roots removed (its slowest root is
    # the full radius everywhere)
    inner = {ctrl: stability_map(ctrl, hs, dms, dms, inner=True) for ctrl in CONTROLLERS}
    out["stability_map"] = {
        "variations": [float(v) for v in dms],
        **{f"{ctrl}_max_spectral_radius": float(maps[ctrl].max()) for ctrl in CONTROLLERS},
        **{f"{ctrl}_all_stable": bool(maps[ctrl].max() < 1.0) for ctrl in CONTROLLERS},
        **{f"{ctrl}_min_one_minus_spectral_radius": float(1.0 - maps[ctrl].max())
           for ctrl in CONTROLLERS},
        **{f"{ctrl}_inner_spectral_radius_{k}": float(getattr(inner[ctrl], k)())
           for ctrl in CONTROLLERS for k in ("min", "max")},
        **{f"{ctrl}_inner_one_minus_spectral_radius_{k}": float(getattr(1.0 - inner[ctrl], k)())
           for ctrl in CONTROLLERS for k in ("min", "max")},
    }
    poles = estimator_poles(hs)
    bounds = {}
    for ctrl in CONTROLLERS:
        est = registry.get(ctrl).estimator.key
        bounds[ctrl] = {}
        for direction in DIRECTIONS:
            bounds[ctrl][direction] = stability_boundary(ctrl, hs, direction, tol=boundary_tol)
            work(boundary_search_steps(boundary_tol))
        bounds[ctrl]["mass_closed_form"] = discrete_boundary_closed_form(poles[f"{est}_force"])
        bounds[ctrl]["inertia_closed_form"] = discrete_boundary_closed_form(
            poles[f"{est}_torque"])
    out["boundaries"] = bounds
    if simulate:
        checks = {}
        for ctrl in CONTROLLERS:
            b = bounds[ctrl]["mass"]
            if b is not None:
                # either side by 10 % of the remaining mass ratio 1 + b
                inside, outside = b + 0.1 * (1 + b), b - 0.1 * (1 + b)
                checks[ctrl] = {
                    "stable_side_variation": inside, "unstable_side_variation": outside,
                    "stable_side_growth": perturbation_growth(
                        ctrl, hs, hover_case(inside, 0.0), CHECK_STEPS),
                    "unstable_side_growth": perturbation_growth(
                        ctrl, hs, hover_case(outside, 0.0), CHECK_STEPS),
                    "steps": CHECK_STEPS,
                }
            work(_COST_CHECK)
        out["boundary_checks"] = checks
    # disturbance-to-error responses
    resp = {}
    for ctrl in laws:
        for dv in MISMATCHES:
            lin = lin_models[(ctrl, dv)]
            entry = {}
            for kind in ("force", "torque"):
                ch = disturbance_channel(lin, kind, 0)
                for w in FREQUENCIES:
                    entry[f"{kind}_x_gain_at_{w:g}_rad_s"] = gain_at(ch, w)
            resp[f"{ctrl}_dm{dv:+.1f}"] = entry
    out["disturbance_response"] = resp
    w0 = FREQUENCIES[0]
    ndo, indi = resp[f"{law_ndo}_dm+0.0"], resp[f"{law_indi}_dm+0.0"]
    bw = estimator_bandwidths(hs)
    out["estimators"] = {
        "bandwidths_rad_s": bw,
        "cutoffs_hz": {"translational": float(hs.filters.translational_cutoff_hz),
                       "rotational": float(hs.filters.rotational_cutoff_hz)},
        "filter_over_observer": {k: _ratio(bw[f"{est_indi}_{k}"], bw[f"{est_ndo}_{k}"])
                                 for k in ("force", "torque")},
        "observer_over_filter": {k: _ratio(bw[f"{est_ndo}_{k}"], bw[f"{est_indi}_{k}"])
                                 for k in ("force", "torque")},
    }
    out["disturbance_ratio"] = {  # NDI+NDO's error over INDI's, nominal, at FREQUENCIES[0]
        "frequency_rad_s": w0,
        **{k: _ratio(ndo[f"{k}_x_gain_at_{w0:g}_rad_s"], indi[f"{k}_x_gain_at_{w0:g}_rad_s"])
           for k in ("force", "torque")}}
    # every other law's error over INDI's, nominal, at both frequencies
    out["disturbance_ratios"] = {
        c: {f"{k}_at_{w:g}_rad_s": _ratio(resp[f"{c}_dm+0.0"][f"{k}_x_gain_at_{w:g}_rad_s"],
                                         indi[f"{k}_x_gain_at_{w:g}_rad_s"])
            for k in ("force", "torque") for w in FREQUENCIES}
        for c in laws if c != law_indi}
    # the same ratio with an observer matched to INDI's filters (lambda = 2 pi f_c)
    hm = replace(hs, observer=ObserverGains.matched_to(hs.filters))
    lin_m = linearize_loop(law_ndo, hm, hover_case())
    out["matched_observer"] = {
        "force_bandwidth_rad_s": float(hm.observer.force_bandwidth),
        "torque_bandwidth_rad_s": float(hm.observer.torque_bandwidth),
        **{k: _ratio(gain_at(disturbance_channel(lin_m, k, 0), w0),
                     indi[f"{k}_x_gain_at_{w0:g}_rad_s"]) for k in ("force", "torque")}}
    work(_COST_MATCHED)
    if simulate:
        sims = {}
        for ctrl in CONTROLLERS:
            for dv in MISMATCHES:
                case = hover_case(dv, dv)
                entry = {}
                for w in FREQUENCIES:
                    entry[f"force_x_gain_at_{w:g}_rad_s"] = simulated_amplitude(
                        ctrl, hs, case, "force", 0, w, 1.0, settle_s=6.0)
                    entry[f"torque_x_gain_at_{w:g}_rad_s"] = simulated_amplitude(
                        ctrl, hs, case, "torque", 0, w, 1e-3, settle_s=40.0)
                sims[f"{ctrl}_dm{dv:+.1f}"] = entry
                work(_COST_SIM)
        out["disturbance_response_simulated"] = sims
    out["_maps"] = {ctrl: maps[ctrl].tolist() for ctrl in CONTROLLERS}
    out["_inner_maps"] = {ctrl: inner[ctrl].tolist() for ctrl in CONTROLLERS}
    return out
