"""The studies' reductions: pure functions of a sweep's Dataset (MODEL.md S17).

A sweep's ``xarray.Dataset`` has dimensions ``point``, ``case``, ``controller``, ``rep``,
one coordinate per factor along ``point``, the metrics as variables and the claims'
``claim_verdict``, ``claim_effect`` and ``claim_t`` per point and claim, so tests feed
these functions Datasets built by hand. The noise-induced variance of study 1 comes from
the frequency analysis (``analysis.frequency``: H2 gains of the noise paths), the linear
stability of study 3 from ``analysis.linear``.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from scipy.linalg import LinAlgWarning

from indindo.blocks.parameters import FILTERS, SensorQuality, Settings
from indindo.diagrams import registry

from ..format import general
from ..frequency import h2_squared, noise_paths
from .designs import (BANDWIDTH, CENTER_OF_PRESSURE, CUTOFF, INDI, INERTIA, MASS, NDO,
                      InteractionSize, TradeoffSize)

__all__ = ["EFFECT_VAR", "FULL_HORIZON", "MISMATCH_METRICS", "T_VAR", "TRADEOFF_COLUMNS",
           "VERDICT_VAR", "ZERO_RELATIVE", "InteractionMaps", "MismatchMaps", "TradeoffTables",
           "VerdictTable", "claim_where", "grid_map", "horizon_metric", "interaction_maps",
           "linear_stability", "mismatch_maps", "noise_gains", "noise_h2",
           "product_share",
           "noise_induced_variance", "oat_labels", "paired_difference", "paired_ratio",
           "pareto_front", "rep_mean", "sign_changes", "sign_summary", "tradeoff_map",
           "tradeoff_tables", "verdict_table"]

#: variables of the claims in a sweep Dataset (dimensions point, claim)
VERDICT_VAR, EFFECT_VAR, T_VAR = "claim_verdict", "claim_effect", "claim_t"
#: a relative INDI - NDI+NDO difference at most this is rounding (the nominal point)
ZERO_RELATIVE = 1e-9


def _metric(ds, name: str):
    if name not in ds.data_vars:
        raise ValueError(f"the sweep Dataset has no variable {name!r} "
                         f"(variables: {', '.join(map(str, ds.data_vars))})")
    return ds[name]


def paired_ratio(ds, metric: str, law: str, reference: str = INDI):
    """Per (point, case): mean over realisations of ``law``'s ``metric`` over the
    reference's, on the realisations where both are finite (paired).

    Returns an ``xarray.DataArray`` with dimensions (point, case); NaN where no
    realisation has both.
    """
    m = _metric(ds, metric)
    a, b = m.sel(controller=law), m.sel(controller=reference)
    both = np.isfinite(a) & np.isfinite(b)
    return a.where(both).mean("rep") / b.where(both).mean("rep")


def paired_difference(ds, metric: str, first: str, second: str):
    """Per (point, case): the paired mean of ``metric(first) - metric(second)`` over the
    realisations where both are finite, its standard error and t.

    Returns ``(mean, stderr, t)``, each an ``xarray.DataArray`` (point, case); with one
    realisation the standard error is 0 and ``t`` is +-inf (or NaN for a zero mean).
    """
    m = _metric(ds, metric)
    d = m.sel(controller=first) - m.sel(controller=second)
    n = np.isfinite(d).sum("rep")
    mean = d.mean("rep")
    sd = d.std("rep", ddof=1) if int(ds.sizes.get("rep", 1)) > 1 else 0.0 * mean
    se = (sd / np.sqrt(n)).where(n > 1, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = mean / se
    return mean, se, t


def rep_mean(ds, metric: str, controller: str):
    """Per (point, case): the mean of ``metric`` over the finite realisations."""
    return _metric(ds, metric).sel(controller=controller).mean("rep")


def grid_map(x: Sequence[float], y: Sequence[float], values: Sequence[float]
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points ``(x_i, y_i, v_i)`` as a map: ``(xs, ys, Z)`` with ``Z[j, i]`` the value at
    ``(xs[i], ys[j])`` (sorted unique levels; NaN where no point lies).

    Raises
    ------
    ValueError
        Arrays of different lengths, or two points at the same ``(x, y)``.
    """
    x, y, v = (np.asarray(a, dtype=float) for a in (x, y, values))
    if not x.shape == y.shape == v.shape or x.ndim != 1:
        raise ValueError(f"x, y and values must be 1-D of one length, got shapes "
                         f"{x.shape}, {y.shape}, {v.shape}")
    xs, ys = np.unique(x), np.unique(y)
    z = np.full((ys.size, xs.size), np.nan)
    seen = np.zeros(z.shape, dtype=bool)
    for xi, yi, vi in zip(x, y, v):
        i, j = int(np.searchsorted(xs, xi)), int(np.searchsorted(ys, yi))
        if seen[j, i]:
            raise ValueError(f"two points at x = {float(xi)!r}, y = {float(yi)!r}")
        seen[j, i] = True
        z[j, i] = vi
    return xs, ys, z


def pareto_front(objectives) -> np.ndarray:
    """Mask of the non-dominated rows of ``objectives`` (n, k), every column minimised.

    Row ``a`` dominates ``b`` when it is no worse in every column and better in one. A
    row with a non-finite entry is never on the front (and dominates nothing); equal
    rows do not dominate each other.
    """
    f = np.asarray(objectives, dtype=float)
    if f.ndim != 2:
        raise ValueError(f"objectives must be a 2-D array (points x objectives), "
                         f"got shape {f.shape}")
    ok = np.all(np.isfinite(f), axis=1)
    front = ok.copy()
    for i in np.flatnonzero(ok):
        others = f[ok]
        dominated = np.all(others <= f[i], axis=1) & np.any(others < f[i], axis=1)
        front[i] = not dominated.any()
    return front


def sign_changes(x: Sequence[float], values: Sequence[float], *, zero: float = 0.0
                 ) -> list[float]:
    """Where ``values`` (sampled at increasing ``x``) changes sign, by linear interpolation.

    Entries with ``|value| <= zero`` count as zero: a run of zeros between a negative and
    a positive entry is one change, placed at the middle of the run; zeros at an end, or
    between entries of one sign, are no change. NaNs split nothing: they are skipped.
    """
    x, v = np.asarray(x, dtype=float), np.asarray(values, dtype=float)
    keep = np.isfinite(v)
    x, v = x[keep], v[keep]
    sign = np.where(np.abs(v) <= zero, 0, np.sign(v)).astype(int)
    out: list[float] = []
    last = None  # index of the last non-zero entry
    for i in range(v.size):
        if sign[i] == 0:
            continue
        if last is not None and sign[i] != sign[last]:
            if i == last + 1:
                out.append(float(x[last] - v[last] * (x[i] - x[last]) / (v[i] - v[last])))
            else:  # zeros between: the middle of the zero run
                out.append(float(0.5 * (x[last + 1] + x[i - 1])))
        last = i
    return out


# ------------------------------------------------------------------ study 1 reductions
def noise_h2(settings: Settings) -> dict[str, list[float]]:
    """H2^2 of every law's noise paths per axis (``frequency.noise_paths``, keyed
    ``"<estimator>_<channel>"``), per unit variance of the signal each reads; computed
    from the transfer functions (discrete Lyapunov equation), not simulated."""
    with warnings.catch_warnings():
        # the ESO's measurement model has a near-singular Lyapunov system at Ts = 1e-4 s;
        # scipy warns, its solution still matches the simulated gains (frequency tests)
        warnings.simplefilter("ignore", category=LinAlgWarning)
        return {key: [h2_squared(tf) for tf in tfs]
                for key, tfs in noise_paths(settings).items()}


def noise_induced_variance(settings: Settings, controller: str, sensor: SensorQuality, *,
                           h2: dict[str, list[float]] | None = None) -> float:
    """Stationary variance of ``controller``'s disturbance estimate from white sensor noise.

    Sum over the three force and the three torque axes of the H2^2 gain of each noise
    path (``noise_h2``, or ``h2`` when given) times the variance of the signal it reads
    (``Estimator.noise_signals`` of its registry entry): the accelerometer ``var_acc``, the
    gyro ``var_gyro``; the velocity is always the true one (0), the rate the gyro only with
    ``noisy_state_feedback``. Units: N^2 and (N m)^2 summed, as RMS_dw sums N and N m.
    A law without an estimator model (``ndi``) gives 0.
    """
    est = registry.estimators((controller,)).get(controller)
    if est is None:
        return 0.0
    var = {"accelerometer": sensor.var_acc, "gyro": sensor.var_gyro, "velocity": 0.0,
           "rate": sensor.var_gyro if settings.options.noisy_state_feedback else 0.0}
    gains = noise_h2(settings) if h2 is None else h2
    total = 0.0
    for channel, signal in zip(registry.CHANNELS, est.noise_signals):
        if var[signal] > 0:
            total += var[signal] * sum(gains[f"{est.key}_{channel}"])
    return float(total)


def noise_gains(controller: str, h2: dict[str, list[float]]) -> dict[str, float]:
    """H2^2 of ``controller``'s force and torque noise paths on the x axis (``h2`` of
    ``noise_h2``), per unit variance of the signal each reads (as
    ``frequency.law_summary``'s ``noise_variance_gain_x``); NaN without an estimator."""
    est = registry.estimators((controller,)).get(controller)
    if est is None:
        return {ch: math.nan for ch in registry.CHANNELS}
    return {ch: float(h2[f"{est.key}_{ch}"][0]) for ch in registry.CHANNELS}


@dataclass
class TradeoffTables:
    """What the trade-off section shows, per grid point (one row each).

    ``rows``: one dict per (case, law, point) with the factors, the paired ratios to the
    reference of RMS_R and RMS_p_ss, RMS_dw against the reference, the means of the
    tracking metrics and energy, the noise gains and the noise-induced variance.
    ``front``: the rows (law or reference) of the trade-off front per case.
    """

    rows: list[dict]
    front: list[dict]
    cases: tuple[str, ...]
    laws: tuple[str, ...]
    reference: str
    bandwidth_factors: tuple[float, ...]
    cutoff_scales: tuple[float, ...]
    front_metric: str


TRADEOFF_COLUMNS = ("case", "controller", BANDWIDTH, CUTOFF, "cutoff_translational_hz",
                    "cutoff_rotational_hz", "ratio_rms_R", "ratio_rms_p_ss", "rms_dw_vs_ref",
                    "rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", "n_diverged",
                    "noise_gain_force", "noise_gain_torque", "noise_variance", "on_front")


def tradeoff_tables(ds, size: TradeoffSize, point_settings: Sequence[Settings],
                    sensors: dict[str, SensorQuality]) -> TradeoffTables:
    """Reduce the trade-off sweep.

    Parameters
    ----------
    ds : the joined sweep Dataset with coordinates ``bandwidth_factor`` and
        ``cutoff_translational_hz`` along ``point``.
    size : the study's sizes (laws, reference, front metric).
    point_settings : the Settings of each point (for the computed noise gains).
    sensors : the sensor quality of each case.
    """
    ref = size.reference
    ref_col = f"rms_dw_vs_{ref}"
    k = np.asarray(ds[BANDWIDTH].values, dtype=float)
    f_t = np.asarray(ds["cutoff_translational_hz"].values, dtype=float)
    f_r = np.asarray(ds["cutoff_rotational_hz"].values, dtype=float)
    scale = f_t / FILTERS.translational_cutoff_hz
    if len(point_settings) != ds.sizes["point"]:
        raise ValueError(f"point_settings: expected {ds.sizes['point']} settings, "
                         f"got {len(point_settings)}")
    cases = tuple(str(c) for c in ds["case"].values)
    laws = tuple(size.laws)
    h2 = [noise_h2(s) for s in point_settings]
    gains = {(c, p): noise_gains(c, h2[p]) for p in range(len(point_settings))
             for c in laws + (ref,)}
    variance = {(case, c, p): noise_induced_variance(s, c, sensors[case], h2=h2[p])
                for case in cases for p, s in enumerate(point_settings) for c in laws + (ref,)}
    diverged = _metric(ds, "diverged").astype(float).fillna(0.0)
    rows = []
    first_k = float(np.min(k))
    for case in cases:
        for c in (ref,) + laws:
            ratios = {m: (paired_ratio(ds, m, c, ref).sel(case=case).values if c != ref
                          else np.ones(k.size)) for m in ("rms_R", "rms_p_ss")}
            means = {m: rep_mean(ds, m, c).sel(case=case).values
                     for m in ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", ref_col)}
            n_div = diverged.sel(controller=c, case=case).sum("rep").values
            for p in range(k.size):
                if c == ref and k[p] != first_k:
                    continue  # the reference does not read the observer bandwidth
                rows.append({
                    "case": case, "controller": c,
                    BANDWIDTH: float(k[p]) if c != ref else math.nan,
                    CUTOFF: float(np.round(scale[p], 12)),
                    "cutoff_translational_hz": float(f_t[p]),
                    "cutoff_rotational_hz": float(f_r[p]),
                    "ratio_rms_R": float(ratios["rms_R"][p]),
                    "ratio_rms_p_ss": float(ratios["rms_p_ss"][p]),
                    "rms_dw_vs_ref": float(means[ref_col][p]),
                    **{m: float(means[m][p]) for m in ("rms_p", "rms_R", "rms_p_ss",
                                                       "rms_R_ss", "energy")},
                    "n_diverged": int(n_div[p]),
                    "noise_gain_force": gains[(c, p)]["force"],
                    "noise_gain_torque": gains[(c, p)]["torque"],
                    "noise_variance": variance[(case, c, p)],
                })
    front = []
    for case in cases:
        mine = [r for r in rows if r["case"] == case]
        mask = pareto_front([[r[size.front_metric], r["noise_variance"], r["energy"]]
                             for r in mine])
        for r, on in zip(mine, mask):
            r["on_front"] = bool(on)
            if on:
                front.append(r)
    return TradeoffTables(rows, front, cases, laws, ref, tuple(sorted(set(k.tolist()))),
                          tuple(sorted(set(np.round(scale, 12).tolist()))), size.front_metric)


def tradeoff_map(tables: TradeoffTables, case: str, law: str, column: str
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``grid_map`` of one column for one case and law: x the bandwidth factor, y the
    cut-off scale."""
    rows = [r for r in tables.rows if r["case"] == case and r["controller"] == law]
    if not rows:
        raise ValueError(f"no rows for case {case!r}, law {law!r}")
    return grid_map([r[BANDWIDTH] for r in rows], [r[CUTOFF] for r in rows],
                    [r[column] for r in rows])


# ------------------------------------------------------------------ study 2 reductions
def oat_labels(points: Sequence[dict]) -> list[str]:
    """A label per one-at-a-time point: ``base`` for the first (every factor at its
    default), else ``<factor>=<level>`` of the one factor that differs from the first."""
    if not points:
        return []
    base = points[0]
    out = ["base"]
    for p in points[1:]:
        changed = [(k, v) for k, v in p.items() if v != base.get(k)]
        if len(changed) != 1:
            raise ValueError(f"a one-at-a-time point changes one factor from the base "
                             f"{base!r}, got {p!r}")
        k, v = changed[0]
        out.append(f"{k}={_level_text(v)}")
    return out


def _level_text(v) -> str:
    if isinstance(v, bool):
        return "on" if v else "off"
    if isinstance(v, tuple):
        return "(" + ", ".join(general(x, 4) for x in v) + ")"
    if isinstance(v, float):
        return general(v, 4)
    return str(v)


@dataclass
class VerdictTable:
    """Verdicts and effects of every claim at every point.

    ``codes[i, j]`` is claim ``claims[i]``'s ``claims.VERDICT_CODES`` code at point
    ``labels[j]``; ``effects`` and ``t`` alike (NaN when not evaluated).
    """

    claims: tuple[str, ...]
    labels: tuple[str, ...]
    codes: np.ndarray
    effects: np.ndarray
    t: np.ndarray

    def verdict(self, claim: str, label: str) -> str:
        from ..claims import VERDICTS
        return VERDICTS[int(self.codes[self.claims.index(claim), self.labels.index(label)])]


def verdict_table(ds, labels: Sequence[str]) -> VerdictTable:
    """The claims' verdict codes, effects and t of a sweep Dataset, claims x points.

    ``labels``: one per point, in the Dataset's point order (``oat_labels`` of the spec's
    ``design_points``).
    """
    for name in (VERDICT_VAR, EFFECT_VAR, T_VAR):
        _metric(ds, name)
    if len(labels) != ds.sizes["point"]:
        raise ValueError(f"labels: expected {ds.sizes['point']} labels, got {len(labels)}")
    claims = tuple(str(c) for c in ds["claim"].values)
    get = {n: np.asarray(ds[n].transpose("claim", "point").values) for n in
           (VERDICT_VAR, EFFECT_VAR, T_VAR)}
    return VerdictTable(claims, tuple(labels), get[VERDICT_VAR].astype(int),
                        get[EFFECT_VAR].astype(float), get[T_VAR].astype(float))


def claim_where(table: VerdictTable, claim: str) -> dict[str, Any]:
    """Where a claim holds, is negligible, does not hold, is reversed or not evaluated.

    Returns ``{"base": verdict at the base point, "by_verdict": {verdict: [labels]},
    "flips": [labels whose verdict differs from the base's]}``.
    """
    from ..claims import VERDICTS
    i = table.claims.index(claim)
    verdicts = [VERDICTS[int(c)] for c in table.codes[i]]
    by = {v: [lab for lab, w in zip(table.labels, verdicts) if w == v] for v in VERDICTS}
    base = verdicts[table.labels.index("base")] if "base" in table.labels else None
    flips = [lab for lab, w in zip(table.labels, verdicts) if base is not None and w != base]
    return {"base": base, "by_verdict": by, "flips": flips}


# ------------------------------------------------------------------ study 3 reductions
@dataclass
class MismatchMaps:
    """INDI - NDI+NDO over the mismatch grid: ``maps[metric]`` is ``Z[j, i]`` at
    ``(dm[i], dJ[j])``; ``relative[metric]`` the same divided by NDI+NDO's value."""

    dm: np.ndarray
    dJ: np.ndarray
    maps: dict[str, np.ndarray]
    relative: dict[str, np.ndarray]
    indi: dict[str, np.ndarray]
    ndo: dict[str, np.ndarray]


#: the mismatch map's metrics: steady state (the start-up transient is the same
#: reference step for every mismatch and would dilute the mismatch's effect)
MISMATCH_METRICS = ("rms_p_ss", "rms_R_ss")
#: a steady-state metric's full-horizon counterpart (a horizon that ends before the
#: steady-state window, as the quick one, has no steady-state value)
FULL_HORIZON = {"rms_p_ss": "rms_p", "rms_R_ss": "rms_R"}


def horizon_metric(metric: str, duration: float, steady_state_start: float) -> str:
    """``metric``, or its full-horizon counterpart when the horizon ``duration`` ends at or
    before the steady-state window's start."""
    return metric if duration > steady_state_start else FULL_HORIZON.get(metric, metric)


def mismatch_maps(ds, case: str, metrics: Sequence[str] = MISMATCH_METRICS) -> MismatchMaps:
    """Mean over realisations of INDI - NDI+NDO per grid point of the mismatch sweep."""
    dm = np.asarray(ds[MASS].values, dtype=float)
    dJ = np.asarray(ds[INERTIA].values, dtype=float)
    maps, rel, a_maps, b_maps = {}, {}, {}, {}
    for m in metrics:
        diff, _se, _t = paired_difference(ds, m, INDI, NDO)
        a = rep_mean(ds, m, INDI).sel(case=case).values
        b = rep_mean(ds, m, NDO).sel(case=case).values
        xs, ys, z = grid_map(dm, dJ, diff.sel(case=case).values)
        maps[m] = z
        rel[m] = grid_map(dm, dJ, diff.sel(case=case).values / b)[2]
        a_maps[m], b_maps[m] = grid_map(dm, dJ, a)[2], grid_map(dm, dJ, b)[2]
    return MismatchMaps(xs, ys, maps, rel, a_maps, b_maps)


def sign_summary(maps: MismatchMaps, metric: str, *, zero: float = ZERO_RELATIVE) -> dict:
    """Where INDI - NDI+NDO changes sign (relative differences at most ``zero`` are 0).

    Counts of negative (INDI lower), zero and positive grid points; the changes along
    the mass axis at dJ = 0, along the inertia axis at dm = 0 and along the diagonal
    dm = dJ (when those lines are on the grid); and per inertia row the mass variations
    where the sign changes.
    """
    rel = maps.relative[metric]
    sign = np.where(np.abs(rel) <= zero, 0, np.sign(rel))
    out: dict = {"negative": int(np.sum(sign < 0)), "zero": int(np.sum(sign == 0)),
                 "positive": int(np.sum(sign > 0)), "nan": int(np.sum(~np.isfinite(rel)))}
    i0 = np.flatnonzero(np.isclose(maps.dm, 0.0, atol=1e-12))
    j0 = np.flatnonzero(np.isclose(maps.dJ, 0.0, atol=1e-12))
    out["along_mass"] = (sign_changes(maps.dm, rel[j0[0]], zero=zero) if j0.size else None)
    out["along_inertia"] = (sign_changes(maps.dJ, rel[:, i0[0]], zero=zero)
                            if i0.size else None)
    if maps.dm.size == maps.dJ.size and np.allclose(maps.dm, maps.dJ):
        out["along_diagonal"] = sign_changes(maps.dm, np.diag(rel), zero=zero)
    else:
        out["along_diagonal"] = None
    out["rows"] = {float(dj): sign_changes(maps.dm, rel[j], zero=zero)
                   for j, dj in enumerate(maps.dJ)}
    return out


def linear_stability(settings: Settings, dm: np.ndarray, dJ: np.ndarray,
                     controllers: Sequence[str] = (INDI, NDO), *,
                     boundaries: bool = True) -> dict:
    """Spectral radius of the linearised hover loop (``analysis.linear``) on the grid.

    Returns ``{"rho": {ctrl: Z[j, i] at (dm[i], dJ[j])}, "rho_inner": {ctrl: Z}, "boundary":
    {ctrl: {direction: variation or None}}, "outer_slowest": (s [rad/s], |z|)}``. ``rho`` is
    the full radius (the outer attitude loop's slowest root, ``outer_slowest``, wherever
    the loop is stable), ``rho_inner`` the inner loop's with the outer-loop roots removed
    (``linear.inner_spectral_radius``; the same Jacobians). The boundaries
    (``linear.stability_boundary`` along the mass, the inertia and both) are searched from
    the nominal down to a true mass or inertia of 1e-4 of the nominal, the grid's range included.
    """
    from ..linear import hover_settings, outer_loop_roots, stability_boundary, stability_map

    hs = hover_settings(settings)
    rho = {c: stability_map(c, hs, np.asarray(dm), np.asarray(dJ)) for c in controllers}
    inner = {c: stability_map(c, hs, np.asarray(dm), np.asarray(dJ), inner=True)
             for c in controllers}
    slow = complex(outer_loop_roots(hs)[0])
    bounds: dict = {}
    if boundaries:
        for c in controllers:
            bounds[c] = {d: stability_boundary(c, hs, d, tol=1e-4)
                         for d in ("mass", "inertia", "both")}
    return {"rho": rho, "rho_inner": inner, "boundary": bounds,
            "outer_slowest": (slow.real, float(abs(np.exp(slow * hs.sample_time))))}


# ------------------------------------------------------------------ study 4 reductions
@dataclass
class InteractionMaps:
    """Paired ratio law / reference of the orientation error over bandwidth x r_cp.

    ``ratio[(case, law)]`` is ``Z[j, i]`` at ``(bandwidth_factors[i], cp_scales[j])``;
    ``reference_mean[case]`` the reference's mean error on the same grid (it does not read
    the observer bandwidth, so its rows are constant across ``i`` but for rounding).
    """

    bandwidth_factors: np.ndarray
    cp_scales: np.ndarray
    cases: tuple[str, ...]
    laws: tuple[str, ...]
    reference: str
    metric: str
    ratio: dict
    reference_mean: dict


def _vector(level) -> np.ndarray:
    """A vector level as the Dataset keeps it (a JSON array's text, or a sequence)."""
    if isinstance(level, str):
        level = json.loads(level)
    return np.asarray(level, dtype=float)


def interaction_maps(ds, size: InteractionSize, metric: str | None = None) -> InteractionMaps:
    """Reduce the interaction sweep: per case and observer law, ``paired_ratio`` of
    ``metric`` (default ``size.metric``) to the reference, as a ``grid_map`` over the
    bandwidth factor (x) and the r_cp scale (y, the level's norm over the default's)."""
    from indindo.blocks.parameters import DEFAULT_SETTINGS

    metric = size.metric if metric is None else metric
    k = np.asarray(ds[BANDWIDTH].values, dtype=float)
    cp0 = float(np.linalg.norm(DEFAULT_SETTINGS.options.center_of_pressure))
    cp = np.round(np.array([float(np.linalg.norm(_vector(v))) / cp0
                            for v in ds[CENTER_OF_PRESSURE].values]), 12)
    cases = tuple(str(c) for c in ds["case"].values)
    ratio, ref = {}, {}
    xs = ys = np.array([])
    for case in cases:
        for law in size.laws:
            xs, ys, ratio[(case, law)] = grid_map(
                k, cp, paired_ratio(ds, metric, law, size.reference).sel(case=case).values)
        ref[case] = grid_map(k, cp, rep_mean(ds, metric, size.reference).sel(case=case).values)[2]
    return InteractionMaps(xs, ys, cases, tuple(size.laws), size.reference, metric, ratio, ref)


def product_share(log_ratio: np.ndarray) -> float:
    """How much of a log-ratio map ``L[j, i]`` a product ``a_j b_i`` explains.

    The share of ``sum L^2`` in the first singular value of ``L`` (1: ``L`` is exactly a
    bandwidth term times an r_cp term; NaN with a non-finite entry or ``L = 0``).
    """
    L = np.asarray(log_ratio, dtype=float)
    if L.size == 0 or not np.all(np.isfinite(L)):
        return math.nan
    sv = np.linalg.svd(L, compute_uv=False)
    total = float(np.sum(sv ** 2))
    return float(sv[0] ** 2 / total) if total > 0 else math.nan
