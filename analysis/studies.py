"""Three sweep studies: their definitions, sizes and reductions (MODEL.md S17).

1. **Robustness-bandwidth trade-off** (``TradeoffSize``): the observer-based laws
   (``ndi_ndo``, ``ndi_mbo``, ``ndi_eso``) against INDI over the observer bandwidth factor
   ``k = lambda / (2 pi f_c)`` times the filter cut-off scale ``s`` (both INDI cut-offs,
   translational and rotational, multiplied by ``s`` together; the observer follows them
   through ``k``), in the cases with wind and mismatch. Per grid point: each law's paired
   ratio to INDI of RMS_R and RMS_p_ss, its RMS_dw against INDI, the noise-induced
   variance of its estimate computed from the frequency analysis (not simulated), and the
   trade-off front of tracking error against that variance and the energy.
2. **What decides each verdict** (``VerdictSize``): a one-at-a-time sweep around the
   defaults (observer bandwidth, centre of pressure, wind correlation time, noisy state
   feedback, synchronisation, each realistic-vehicle option alone) on the six paper cases
   with the paper's pair; per point every claim's verdict and effect.
3. **Mass x inertia mismatch map** (``MismatchSize``): a grid of mass and inertia
   variation on a deterministic case (no wind, ideal sensors) of INDI - NDI+NDO in RMS_p
   and RMS_R, with the linear stability boundary of ``analysis.linear`` beside it.

A study's sizes are a frozen dataclass with a ``"report"`` preset (sized for the report on
a two-core machine), a ``"cluster"`` preset and a ``"quick"`` one (tiny grids on the quick
horizon, for ``indindo report --quick`` and the tests); its sweep is TOML text for
``analysis.sweep_file.parse_sweep``. The reductions are pure functions of the sweep's
``xarray.Dataset`` (dimensions ``point``, ``case``, ``controller``, ``rep``; one coordinate
per factor along ``point``; the metrics as variables; the claims' ``claim_verdict``,
``claim_effect`` and ``claim_t`` per point and claim), so tests feed them Datasets built by hand.
The prose and figures are in ``analysis.studies_report``.
"""

from __future__ import annotations

import contextlib
import json
import math
import time
import warnings
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from scipy.linalg import LinAlgWarning

from indindo.blocks.parameters import (CASES, FILTERS, OBSERVER, PAPER_CASES, SensorQuality,
                                       Settings, is_integer, is_real)
from indindo.diagrams import registry

from .frequency import LAW_ESTIMATORS, NOISE_SIGNALS, h2_squared, noise_paths

INDI = "indi"
NDO = "ndi_ndo"
#: the laws with a disturbance observer (study 1)
OBSERVER_LAWS = ("ndi_ndo", "ndi_mbo", "ndi_eso")
#: the default observer bandwidth in units of 2 pi f_c: lambda_F / (2 pi f_c,t) (S6, S9);
#: the torque channel has the same ratio (60 rad/s against 60 Hz)
DEFAULT_BANDWIDTH_FACTOR = (OBSERVER.force_bandwidth
                            / (2 * math.pi * FILTERS.translational_cutoff_hz))
#: the realistic-vehicle options of study 2, each switched on alone: sweep path and level
VEHICLE_OPTIONS = {
    "rotor_limits": ("vehicle.rotor_limits", True),
    "rotor_dynamics": ("vehicle.rotor_dynamics", True),
    "specific_force": ("vehicle.specific_force", True),
    "imu_latency": ("vehicle.latency.imu_samples", 1),
    "command_latency": ("vehicle.latency.command_samples", 1),
}
#: factor names (coordinates along ``point``) of the three studies
BANDWIDTH, CUTOFF = "bandwidth_factor", "cutoff_scale"
MASS, INERTIA = "mass_variation", "inertia_variation"
#: variables of the claims in a sweep Dataset (dimensions point, claim)
VERDICT_VAR, EFFECT_VAR, T_VAR = "claim_verdict", "claim_effect", "claim_t"
#: a relative INDI - NDI+NDO difference at most this is rounding (the nominal point)
ZERO_RELATIVE = 1e-9
PRESETS = ("report", "cluster", "quick")
#: [s] the horizon of the quick presets (that of ``indindo report --quick``)
QUICK_DURATION = 0.5


# --------------------------------------------------------------------------- checks
def _where(obj) -> str:
    return type(obj).__name__


def _reals(obj, name: str, *, positive: bool = False, nonnegative: bool = False,
           low: float | None = None, high: float | None = None,
           empty: bool = False) -> tuple[float, ...]:
    value = getattr(obj, name)
    ok = isinstance(value, tuple) and (empty or len(value) > 0) and all(
        is_real(v) and math.isfinite(v) for v in value)
    if ok and positive:
        ok = all(v > 0 for v in value)
    if ok and nonnegative:
        ok = all(v >= 0 for v in value)
    if ok and low is not None:
        ok = all(v > low for v in value)
    if ok and high is not None:
        ok = all(v <= high for v in value)
    if ok:
        ok = len(set(value)) == len(value)
    if not ok:
        bound = (" > 0" if positive else " >= 0" if nonnegative else
                 f" in ({low:g}, {high:g}]" if low is not None else "")
        raise ValueError(f"{_where(obj)}.{name} must be a {'' if empty else 'non-empty '}"
                         f"tuple of distinct finite real numbers{bound}, got {value!r}")
    return tuple(float(v) for v in value)


def _count(obj, name: str, low: int = 1) -> int:
    value = getattr(obj, name)
    if not is_integer(value) or value < low:
        raise ValueError(f"{_where(obj)}.{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def _positive(obj, name: str) -> float:
    value = getattr(obj, name)
    if not is_real(value) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{_where(obj)}.{name} must be a positive finite number, got {value!r}")
    return float(value)


def _cases(obj, name: str) -> tuple[str, ...]:
    value = getattr(obj, name)
    if not (isinstance(value, tuple) and value and all(isinstance(c, str) for c in value)
            and len(set(value)) == len(value)):
        raise ValueError(f"{_where(obj)}.{name} must be a non-empty tuple of distinct case "
                         f"names, got {value!r}")
    for c in value:
        if c not in CASES:
            raise ValueError(f"{_where(obj)}.{name}: unknown case {c!r} "
                             f"(known: {', '.join(CASES)})")
    return value


def _seed(obj) -> None:
    if not is_integer(obj.seed) or obj.seed < 0:
        raise ValueError(f"{_where(obj)}.seed must be an integer >= 0, got {obj.seed!r}")


def _strings(items: Sequence[str]) -> str:
    """A TOML array of strings."""
    return json.dumps(list(items))


def _level(x: float) -> str:
    """A level as TOML writes it (shortest repr that reads back the same float)."""
    return repr(float(x))


# --------------------------------------------------------------------------- study 1
@dataclass(frozen=True)
class TradeoffSize:
    """Sizes of the robustness-bandwidth study.

    Attributes
    ----------
    bandwidth_factors : observer bandwidth ``k = lambda / (2 pi f_c)`` levels (both
        channels; the default model is ``DEFAULT_BANDWIDTH_FACTOR`` = 1/(2 pi), matched 1).
    cutoff_scales : factors on both INDI filter cut-offs (30 Hz, 60 Hz by default).
    cases : paper cases (default: the two with wind and mismatch or extreme wind).
    reps : realisations per case.
    duration : horizon T [s].
    seed : campaign seed.
    laws : observer-based laws compared with ``reference``.
    reference : the law they are compared with.
    front_metric : the tracking error of the trade-off front.
    """

    bandwidth_factors: tuple[float, ...]
    cutoff_scales: tuple[float, ...]
    cases: tuple[str, ...] = ("extreme_wind", "combined_stress")
    reps: int = 3
    duration: float = 10.0
    seed: int = 0
    laws: tuple[str, ...] = OBSERVER_LAWS
    reference: str = INDI
    front_metric: str = "rms_R"

    def __post_init__(self):
        _reals(self, "bandwidth_factors", positive=True)
        _reals(self, "cutoff_scales", positive=True)
        _cases(self, "cases")
        _count(self, "reps")
        _positive(self, "duration")
        _seed(self)
        if not (isinstance(self.laws, tuple) and self.laws):
            raise ValueError(f"TradeoffSize.laws must be a non-empty tuple of controller keys, "
                             f"got {self.laws!r}")
        for key in self.laws + (self.reference,):
            registry.get(key)
        if self.reference in self.laws or len(set(self.laws)) != len(self.laws):
            raise ValueError(f"TradeoffSize.laws must be distinct and exclude the reference "
                             f"{self.reference!r}, got {self.laws!r}")
        if self.front_metric not in ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss"):
            raise ValueError(f"TradeoffSize.front_metric must be one of rms_p, rms_R, "
                             f"rms_p_ss, rms_R_ss, got {self.front_metric!r}")
        for s in self.cutoff_scales:  # the cut-offs must stay below Nyquist
            Settings(filters=replace(FILTERS,
                                     translational_cutoff_hz=s * FILTERS.translational_cutoff_hz,
                                     rotational_cutoff_hz=s * FILTERS.rotational_cutoff_hz))

    @property
    def n_points(self) -> int:
        return len(self.bandwidth_factors) * len(self.cutoff_scales)


def _default_bandwidths(multipliers: Sequence[float], matched: bool) -> tuple[float, ...]:
    levels = {DEFAULT_BANDWIDTH_FACTOR * m for m in multipliers}
    if matched:
        levels.add(1.0)
    return tuple(sorted(levels))


TRADEOFF_PRESETS = {
    # 5 x 3 points, 2 cases, 3 realisations, 4 laws: 360 lane runs of 10 s
    "report": TradeoffSize(bandwidth_factors=_default_bandwidths((0.5, 1.0, 2.0, 4.0), True),
                           cutoff_scales=(0.5, 1.0, 2.0)),
    # 11 x 7 points, 20 realisations: 12320 lane runs
    "cluster": TradeoffSize(
        bandwidth_factors=tuple(float(x) for x in np.geomspace(0.02, 2.0, 11)),
        cutoff_scales=(0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 4.0), reps=20),
    # 2 x 2 points (the default and the matched observer), 1 case, 2 realisations, NDI+NDO
    # alone against INDI (one row of maps: the figures cost more than the runs): 16 lane
    # runs of the quick horizon, to cover the section end to end in tests
    "quick": TradeoffSize(bandwidth_factors=_default_bandwidths((1.0,), True),
                          cutoff_scales=(1.0, 2.0), cases=("combined_stress",), reps=2,
                          duration=QUICK_DURATION, laws=(NDO,)),
}


def tradeoff_sweep_text(size: TradeoffSize, cutoff_scale: float) -> str:
    """The sweep file of one cut-off scale: a grid over the bandwidth factor.

    The sweep's factors are single settings, and a grid over both cut-offs would be
    their product; so each cut-off scale is one sweep with both cut-offs as single-level
    factors, and ``run_tradeoff`` joins the sweeps along ``point``.
    """
    f_t = cutoff_scale * FILTERS.translational_cutoff_hz
    f_r = cutoff_scale * FILTERS.rotational_cutoff_hz
    return "\n".join([
        "[sweep]",
        f"cases = {_strings(size.cases)}",
        f"reps = {size.reps}",
        f"seed = {size.seed}",
        f"controllers = {_strings((size.reference,) + size.laws)}",
        f'reference = "{size.reference}"',
        f"duration = {_level(size.duration)}",
        'design = "grid"',
        "",
        "[[factor]]",
        'path = "filters.translational_cutoff_hz"',
        'name = "cutoff_translational_hz"',
        f"levels = [{_level(f_t)}]",
        "",
        "[[factor]]",
        'path = "filters.rotational_cutoff_hz"',
        'name = "cutoff_rotational_hz"',
        f"levels = [{_level(f_r)}]",
        "",
        "[[factor]]",
        'path = "observer.bandwidth_factor"',
        f'name = "{BANDWIDTH}"',
        f"levels = [{', '.join(_level(k) for k in size.bandwidth_factors)}]",
        "",
    ])


# --------------------------------------------------------------------------- study 2
@dataclass(frozen=True)
class VerdictSize:
    """Sizes of the verdict study (one factor at a time around the defaults).

    Attributes
    ----------
    bandwidth_scales : observer bandwidth as multiples of its default (30, 60 rad/s).
    matched : also the matched observer, ``lambda = 2 pi f_c`` (bandwidth factor 1).
    cp_scales : centre of pressure ``r_cp`` as multiples of its default (0, 0, 0.02) m.
    tau_scales : wind correlation time ``tau_w`` as multiples of the paper winds' 0.5 s.
    noisy_state_feedback : a point with noisy state feedback on.
    no_synchronisation : a point with INDI's synchronisation off.
    vehicle_options : keys of ``VEHICLE_OPTIONS``, each switched on alone.
    cases : paper cases (default all six: every claim needs some of them).
    reps : realisations per stochastic case.
    duration : horizon T [s].
    seed : campaign seed.
    """

    bandwidth_scales: tuple[float, ...] = (0.25, 0.5, 2.0, 4.0)
    matched: bool = True
    cp_scales: tuple[float, ...] = (0.0, 2.0)
    tau_scales: tuple[float, ...] = (0.5, 2.0)
    noisy_state_feedback: bool = True
    no_synchronisation: bool = True
    vehicle_options: tuple[str, ...] = tuple(VEHICLE_OPTIONS)
    cases: tuple[str, ...] = tuple(c.name for c in PAPER_CASES)
    reps: int = 4
    duration: float = 10.0
    seed: int = 0

    def __post_init__(self):
        # a factor with no level is left out of the sweep (the quick preset has two)
        _reals(self, "bandwidth_scales", positive=True, empty=True)
        _reals(self, "cp_scales", nonnegative=True, empty=True)
        _reals(self, "tau_scales", positive=True, empty=True)
        for name in ("matched", "noisy_state_feedback", "no_synchronisation"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"VerdictSize.{name} must be True or False, "
                                 f"got {getattr(self, name)!r}")
        opts = self.vehicle_options
        if not isinstance(opts, tuple) or len(set(opts)) != len(opts) or any(
                o not in VEHICLE_OPTIONS for o in opts):
            raise ValueError(f"VerdictSize.vehicle_options must be distinct keys of "
                             f"{', '.join(VEHICLE_OPTIONS)}, got {opts!r}")
        if self.n_factors == 0:
            raise ValueError("VerdictSize: give at least one factor (bandwidth_scales, "
                             "matched, cp_scales, tau_scales, noisy_state_feedback, "
                             "no_synchronisation or vehicle_options), got none")
        _cases(self, "cases")
        _count(self, "reps", 2)  # the paired claims need a standard error
        _positive(self, "duration")
        _seed(self)

    @property
    def n_factors(self) -> int:
        """Factors of the one-at-a-time sweep (a factor with no level is left out)."""
        return (bool(self.bandwidth_scales or self.matched) + bool(self.cp_scales)
                + bool(self.tau_scales) + self.noisy_state_feedback + self.no_synchronisation
                + len(self.vehicle_options))


VERDICT_PRESETS = {
    # 17 points, 6 cases (16 realisations: 3 per stochastic case), 2 laws: 544 lane runs of
    # 10 s (with 4 per case, 714 runs, the three studies took about 220 s of two cores)
    "report": VerdictSize(reps=3),
    "cluster": VerdictSize(bandwidth_scales=(0.125, 0.25, 0.5, 2.0, 4.0, 8.0),
                           cp_scales=(0.0, 0.5, 2.0, 4.0), tau_scales=(0.25, 0.5, 2.0, 4.0),
                           reps=20),
    # 2 factors of one level (3 points), 6 cases (11 realisations), 2 laws: 66 lane runs
    # of the quick horizon
    "quick": VerdictSize(bandwidth_scales=(2.0,), matched=False, cp_scales=(0.0,),
                         tau_scales=(), noisy_state_feedback=False, no_synchronisation=False,
                         vehicle_options=(), reps=2, duration=QUICK_DURATION),
}


def _paper_tau() -> float:
    """The correlation time shared by the paper's winds (0.5 s)."""
    taus = {c.wind.correlation_time for c in PAPER_CASES}
    if len(taus) != 1:  # pragma: no cover (the presets share one)
        raise ValueError(f"the paper cases' winds have several correlation times {sorted(taus)}")
    return float(taus.pop())


def verdict_sweep_text(size: VerdictSize) -> str:
    """The one-at-a-time sweep file of the verdict study (the paper's pair)."""
    cp = np.asarray(Settings().options.center_of_pressure, dtype=float)
    tau = _paper_tau()
    bw = sorted({DEFAULT_BANDWIDTH_FACTOR * m for m in size.bandwidth_scales}
                | ({1.0} if size.matched else set()))
    lines = ["[sweep]",
             f"cases = {_strings(size.cases)}",
             f"reps = {size.reps}", f"seed = {size.seed}",
             'controllers = ["indi", "ndi_ndo"]', 'reference = "indi"',
             f"duration = {_level(size.duration)}", 'design = "one_at_a_time"', ""]

    def factor(path: str, name: str, levels: str) -> None:
        lines.extend(["[[factor]]", f'path = "{path}"', f'name = "{name}"',
                      f"levels = [{levels}]", ""])

    if bw:
        factor("observer.bandwidth_factor", BANDWIDTH, ", ".join(_level(k) for k in bw))
    if size.cp_scales:
        factor("options.center_of_pressure", "center_of_pressure",
               ", ".join("[" + ", ".join(_level(s * c) for c in cp) + "]"
                         for s in size.cp_scales))
    if size.tau_scales:
        factor("case.wind_correlation_time", "wind_correlation_time",
               ", ".join(_level(s * tau) for s in size.tau_scales))
    if size.noisy_state_feedback:
        factor("options.noisy_state_feedback", "noisy_state_feedback", "true")
    if size.no_synchronisation:
        factor("options.synchronize", "synchronize", "false")
    for key in size.vehicle_options:
        path, level = VEHICLE_OPTIONS[key]
        factor(path, key, "true" if level is True else str(level))
    return "\n".join(lines)


# --------------------------------------------------------------------------- study 3
@dataclass(frozen=True)
class MismatchSize:
    """Sizes of the mismatch map.

    Attributes
    ----------
    n : points per axis (mass and inertia variation).
    low, high : range of both variations (``-1 < low < high <= 10``).
    case : the paper case whose wind and sensor are kept (its mismatch is the factor);
        ``nominal`` (no wind, ideal sensors) makes the map deterministic.
    reps : realisations (a deterministic case runs one).
    duration : horizon T [s].
    seed : campaign seed.
    """

    n: int = 11
    low: float = -0.5
    high: float = 0.5
    case: str = "nominal"
    reps: int = 1
    duration: float = 10.0
    seed: int = 0

    def __post_init__(self):
        _count(self, "n", 2)
        for name in ("low", "high"):
            v = getattr(self, name)
            if not is_real(v) or not math.isfinite(v) or not -1.0 < v <= 10.0:
                raise ValueError(f"MismatchSize.{name} must be a finite number in (-1, 10], "
                                 f"got {v!r}")
        if not self.high > self.low:
            raise ValueError(f"MismatchSize.high must be above low = {self.low!r}, "
                             f"got {self.high!r}")
        if self.case not in CASES:
            raise ValueError(f"MismatchSize.case: unknown case {self.case!r} "
                             f"(known: {', '.join(CASES)})")
        _count(self, "reps")
        _positive(self, "duration")
        _seed(self)

    @property
    def variations(self) -> np.ndarray:
        """The levels of both axes, rounded to 12 digits (0 exactly when it is a level)."""
        return np.round(np.linspace(self.low, self.high, self.n), 12)


MISMATCH_PRESETS = {
    # 11 x 11 points, one deterministic realisation, 2 laws: 242 lane runs of 10 s
    "report": MismatchSize(n=11),
    "cluster": MismatchSize(n=21),
    # 3 x 3 points: 18 lane runs of the quick horizon
    "quick": MismatchSize(n=3, duration=QUICK_DURATION),
}


def mismatch_sweep_text(size: MismatchSize) -> str:
    """The grid sweep file of the mismatch map (the paper's pair)."""
    levels = ", ".join(_level(v) for v in size.variations)
    return "\n".join([
        "[sweep]", f'cases = ["{size.case}"]', f"reps = {size.reps}", f"seed = {size.seed}",
        'controllers = ["indi", "ndi_ndo"]', 'reference = "indi"',
        f"duration = {_level(size.duration)}", 'design = "grid"', "",
        "[[factor]]", 'path = "case.inertia_variation"', f'name = "{INERTIA}"',
        f"levels = [{levels}]", "",
        "[[factor]]", 'path = "case.mass_variation"', f'name = "{MASS}"',
        f"levels = [{levels}]", ""])


# --------------------------------------------------------------------------- presets
def preset(kind: str, name: str):
    """The ``name`` preset (``"report"``, ``"cluster"`` or ``"quick"``) of study ``kind``
    (``"tradeoff"``, ``"verdicts"``, ``"mismatch"``)."""
    table = {"tradeoff": TRADEOFF_PRESETS, "verdicts": VERDICT_PRESETS,
             "mismatch": MISMATCH_PRESETS}
    if kind not in table:
        raise ValueError(f"study must be one of {', '.join(table)}, got {kind!r}")
    if name not in table[kind]:
        raise ValueError(f"preset must be one of {', '.join(PRESETS)}, got {name!r}")
    return table[kind][name]


_preset = preset  # run_studies' argument ``preset`` hides the function


# ====================================================================== reductions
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
    (``frequency.NOISE_SIGNALS``): the accelerometer ``var_acc``, the gyro ``var_gyro``;
    the velocity is always the true one (0), the rate the gyro only with
    ``noisy_state_feedback``. Units: N^2 and (N m)^2 summed, as RMS_dw sums N and N m.
    A law without an estimator (``ndi``) gives 0.
    """
    est = LAW_ESTIMATORS.get(controller)
    if est is None:
        registry.get(controller)
        return 0.0
    var = {"accelerometer": sensor.var_acc, "gyro": sensor.var_gyro, "velocity": 0.0,
           "rate": sensor.var_gyro if settings.options.noisy_state_feedback else 0.0}
    gains = noise_h2(settings) if h2 is None else h2
    total = 0.0
    for channel, signal in zip(("force", "torque"), NOISE_SIGNALS[est]):
        if var[signal] > 0:
            total += var[signal] * sum(gains[f"{est}_{channel}"])
    return float(total)


def noise_gains(controller: str, h2: dict[str, list[float]]) -> dict[str, float]:
    """H2^2 of ``controller``'s force and torque noise paths on the x axis (``h2`` of
    ``noise_h2``), per unit variance of the signal each reads (as
    ``frequency.law_summary``'s ``noise_variance_gain_x``); NaN without an estimator."""
    est = LAW_ESTIMATORS.get(controller)
    if est is None:
        return {"force": math.nan, "torque": math.nan}
    return {ch: float(h2[f"{est}_{ch}"][0]) for ch in ("force", "torque")}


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
        return "(" + ", ".join(f"{x:.4g}" for x in v) + ")"
    if isinstance(v, float):
        return f"{v:.4g}"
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
        from .claims import VERDICTS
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
    from .claims import VERDICTS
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


MISMATCH_METRICS = ("rms_p", "rms_R")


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

    Returns ``{"rho": {ctrl: Z[j, i] at (dm[i], dJ[j])}, "boundary": {ctrl: {direction:
    variation or None}}}``; the boundaries (``linear.stability_boundary`` along the mass,
    the inertia and both) are searched below the grid, where the closed form puts them.
    """
    from .linear import hover_settings, stability_boundary, stability_map

    hs = hover_settings(settings)
    rho = {c: stability_map(c, hs, np.asarray(dm), np.asarray(dJ)) for c in controllers}
    bounds: dict = {}
    if boundaries:
        for c in controllers:
            bounds[c] = {d: stability_boundary(c, hs, d, tol=1e-4)
                         for d in ("mass", "inertia", "both")}
    return {"rho": rho, "boundary": bounds}


# ====================================================================== running
@dataclass
class StudyResult:
    """One study's Dataset, spec(s), sizes, tables and wall time."""

    name: str
    size: Any
    dataset: Any
    specs: list
    tables: Any
    wall_time: float
    extra: dict


def _run(spec, out: Path | None, client, progress: bool):
    from .sweep import run_sweep
    return run_sweep(spec, out, client=client, progress=progress)


def run_tradeoff(size: TradeoffSize, out: Path | None = None, *, client=None,
                 progress: bool = True, runner: Callable | None = None) -> StudyResult:
    """Run the trade-off sweeps (one per cut-off scale), join them, reduce them."""
    import xarray as xr

    from .sweep_file import design_points, parse_sweep, point_settings

    run = runner or _run
    t0 = time.perf_counter()
    specs, parts, settings = [], [], []
    for s in size.cutoff_scales:
        spec = parse_sweep(tradeoff_sweep_text(size, s))
        specs.append(spec)
        sub = None if out is None else Path(out) / f"tradeoff_cutoff_{s:g}"
        ds = run(spec, sub, client, progress)
        parts.append(ds.drop_dims("task", errors="ignore"))
        settings.extend(point_settings(spec, p)[0] for p in design_points(spec))
    ds = xr.concat(parts, dim="point")
    ds = ds.assign_coords(point=np.arange(ds.sizes["point"]))
    sensors = {c: CASES[c].sensor for c in size.cases}
    tables = tradeoff_tables(ds, size, settings, sensors)
    return StudyResult("tradeoff", size, ds, specs, tables, time.perf_counter() - t0, {})


def run_verdicts(size: VerdictSize, out: Path | None = None, *, client=None,
                 progress: bool = True, runner: Callable | None = None) -> StudyResult:
    """Run the one-at-a-time verdict sweep and tabulate its verdicts."""
    from .sweep_file import design_points, parse_sweep

    run = runner or _run
    t0 = time.perf_counter()
    spec = parse_sweep(verdict_sweep_text(size))
    ds = run(spec, None if out is None else Path(out) / "verdicts", client, progress)
    labels = oat_labels(design_points(spec))
    table = verdict_table(ds, labels)
    return StudyResult("verdicts", size, ds, [spec], table, time.perf_counter() - t0, {})


def run_mismatch(size: MismatchSize, out: Path | None = None, *, client=None,
                 progress: bool = True, runner: Callable | None = None,
                 linear: bool = True) -> StudyResult:
    """Run the mismatch grid, reduce it, and compute the linear stability on its grid."""
    from .sweep_file import parse_sweep

    run = runner or _run
    t0 = time.perf_counter()
    spec = parse_sweep(mismatch_sweep_text(size))
    ds = run(spec, None if out is None else Path(out) / "mismatch", client, progress)
    maps = mismatch_maps(ds, size.case)
    t1 = time.perf_counter()
    extra = {"sweep_time": t1 - t0}
    if linear:
        extra["linear"] = linear_stability(spec.base_settings, maps.dm, maps.dJ)
    extra["linear_time"] = time.perf_counter() - t1
    return StudyResult("mismatch", size, ds, [spec], maps, time.perf_counter() - t0, extra)


def run_studies(out: Path | str | None = None, *, client=None, preset: str = "report",
                progress: bool = True, sizes: dict | None = None,
                workers: int | None = None) -> dict[str, StudyResult]:
    """Run the three studies on one Dask client and return what their writers need.

    Parameters
    ----------
    out : directory for the sweeps' Zarr stores (None: kept in memory only).
    client : a ``dask.distributed.Client`` shared by the sweeps (None: a LocalCluster of
        ``workers`` processes, started once here and closed after).
    preset : ``"report"``, ``"cluster"`` or ``"quick"`` (sizes of every study).
    progress : progress with ETA on stderr.
    sizes : per study (``"tradeoff"``, ``"verdicts"``, ``"mismatch"``) a size replacing the
        preset's (tests, custom runs).
    workers : with a client, how many of its workers to use (default all); without one,
        the LocalCluster's worker processes (default one per core), 0 running the tasks in
        this process without a cluster (no start-up: the cheapest for tiny sweeps). The
        results do not depend on it.

    Returns
    -------
    ``{"tradeoff": StudyResult, "verdicts": ..., "mismatch": ..., "wall_time": seconds}``.
    """
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {', '.join(PRESETS)}, got {preset!r}")
    if workers is not None and (isinstance(workers, bool) or not is_integer(workers)
                                or workers < 0):
        raise ValueError(f"workers must be an integer >= 0, got {workers!r}")
    if workers == 0 and client is not None:
        raise ValueError("workers: 0 runs the tasks in this process, without a cluster; "
                         "give no client with it, got 0")
    chosen = {k: _preset(k, preset) for k in ("tradeoff", "verdicts", "mismatch")}
    kinds = {"tradeoff": TradeoffSize, "verdicts": VerdictSize, "mismatch": MismatchSize}
    for key, value in (sizes or {}).items():
        if key not in kinds:
            raise ValueError(f"sizes: unknown study {key!r} (known: {', '.join(kinds)})")
        if not isinstance(value, kinds[key]):
            raise ValueError(f"sizes[{key!r}] must be a {kinds[key].__name__}, got {value!r}")
        chosen[key] = value
    out = None if out is None else Path(out)
    t0 = time.perf_counter()
    with contextlib.ExitStack() as stack:
        from .sweep import run_sweep, sweep_client
        if client is None and workers != 0:
            client = stack.enter_context(sweep_client(workers=workers))
            workers = None  # every worker of the cluster started for these sweeps

        def runner(spec, sub, client, progress):
            return run_sweep(spec, sub, client=client, workers=workers, progress=progress)

        results = {
            "tradeoff": run_tradeoff(chosen["tradeoff"], out, client=client,
                                     progress=progress, runner=runner),
            "verdicts": run_verdicts(chosen["verdicts"], out, client=client,
                                     progress=progress, runner=runner),
            "mismatch": run_mismatch(chosen["mismatch"], out, client=client,
                                     progress=progress, runner=runner),
        }
    results["wall_time"] = time.perf_counter() - t0
    return results


def sizes_of(size) -> dict:
    """A size dataclass as plain data (for the section's parameter lines)."""
    return {f.name: getattr(size, f.name) for f in fields(size)}
