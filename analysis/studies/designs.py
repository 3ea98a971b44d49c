"""The sweep studies' definitions: their sizes, presets and sweep files (MODEL.md S17).

1. **Robustness-bandwidth trade-off** (``TradeoffSize``): the observer-based laws
   (every registered law with ``observer_bandwidth``: ``ndi_ndo``, ``ndi_mbo``,
   ``ndi_eso`` and any law registered so) against INDI over the observer bandwidth factor
   ``k = lambda / (2 pi f_c)`` times the filter cut-off scale ``s`` (both INDI cut-offs,
   translational and rotational, multiplied by ``s`` together; the observer follows them
   through ``k``), in the cases with wind and mismatch. Per grid point: each law's paired
   ratio to INDI of RMS_R and RMS_p_ss, its RMS_dw against INDI, the noise-induced
   variance of its estimate computed from the frequency analysis (not simulated), and the
   trade-off front of tracking error against that variance and the energy.
2. **What decides each verdict** (``VerdictSize``): a one-at-a-time sweep around the
   defaults (observer bandwidth, centre of pressure, wind correlation time, noisy state
   feedback, synchronisation, each realistic-vehicle option alone) on the six paper cases
   with the paper's pair, at the base campaign's realisations (so its base point is the
   base campaign); per point every claim's verdict and effect.
3. **Mass x inertia mismatch map** (``MismatchSize``): a grid of mass and inertia
   variation under the light breeze and high-quality sensors of ``light_model`` (its
   mismatch replaced by the grid's) of INDI - NDI+NDO in the steady-state RMS_p_ss and
   RMS_R_ss, with the linear stability of ``analysis.linear`` beside it.
4. **Bandwidth x centre-of-pressure map** (``InteractionSize``): a grid of the observer
   bandwidth factor and the drag torque lever ``r_cp`` (multiples of its default) in the
   orientation claims' cases, every observer-based law's paired RMS_R_ss ratio to INDI.

A study's sizes are a frozen dataclass with a ``"report"`` preset (sized for the report on
a two-core machine), a ``"cluster"`` preset and a ``"quick"`` one (tiny grids on the quick
horizon, for ``indindo report --quick`` and the tests); its sweep is TOML text for
``studies.sweep_file.parse_sweep``. The reductions are in ``studies.reductions``, the runs
in ``studies.run``, the prose and figures in ``analysis.report.studies``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from indindo.blocks.parameters import (CASES, FILTERS, OBSERVER, PAPER_CASES, Settings,
                                       is_integer, is_real)
from indindo.diagrams import registry
from indindo.diagrams import vehicle_options as vehicle_registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS

__all__ = ["BANDWIDTH", "CENTER_OF_PRESSURE", "CP_SCALE", "CUTOFF", "DEFAULT_BANDWIDTH_FACTOR",
           "INDI", "INERTIA", "INTERACTION_PRESETS", "MASS", "MISMATCH_PRESETS", "NDO",
           "OBSERVER_LAWS", "PRESETS", "QUICK_DURATION", "STUDIES", "TRADEOFF_PRESETS",
           "VEHICLE_OPTIONS",
           "VERDICT_PRESETS", "InteractionSize", "MismatchSize", "TradeoffSize", "VerdictSize",
           "interaction_sweep_text", "mismatch_sweep_text", "paper_reps", "preset",
           "tradeoff_sweep_text", "verdict_sweep_text"]

#: the paper's pair (studies 2 and 3, the reference of study 1)
INDI, NDO = PAPER_CONTROLLERS
#: the laws with a disturbance observer when the module was imported (study 1 reads
#: ``registry.observer_laws()`` when a size is made, so a law registered later joins it)
OBSERVER_LAWS = registry.observer_laws()
#: the default observer bandwidth in units of 2 pi f_c: lambda_F / (2 pi f_c,t) (S6, S9);
#: the torque channel has the same ratio (60 rad/s against 60 Hz)
DEFAULT_BANDWIDTH_FACTOR = (OBSERVER.force_bandwidth
                            / (2 * math.pi * FILTERS.translational_cutoff_hz))
#: the realistic-vehicle options of study 2 when the module was imported, each switched on
#: alone: factor name -> (sweep path, level) (``diagrams.vehicle_options``; a size reads the
#: registry when it is made, so an option registered later joins it)
VEHICLE_OPTIONS = {name: (f.path, f.level)
                   for name, f in vehicle_registry.study_factors().items()}
#: factor names (coordinates along ``point``) of the studies
BANDWIDTH, CUTOFF = "bandwidth_factor", "cutoff_scale"
MASS, INERTIA = "mass_variation", "inertia_variation"
#: the centre-of-pressure factor of the verdict and interaction sweeps (a 3-vector level)
CENTER_OF_PRESSURE = "center_of_pressure"
#: the interaction map's r_cp coordinate: multiples of the default r_cp
CP_SCALE = "cp_scale"
PRESETS = ("report", "cluster", "quick")
#: the studies, in the order they run and appear in the report
STUDIES = ("tradeoff", "interaction", "verdicts", "mismatch")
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
    laws : observer-based laws compared with ``reference`` (default: every registered law
        with an observer bandwidth, ``registry.observer_laws()``, when the size is made).
    reference : the law they are compared with.
    front_metric : the tracking error of the trade-off front.
    """

    bandwidth_factors: tuple[float, ...]
    cutoff_scales: tuple[float, ...]
    cases: tuple[str, ...] = ("extreme_wind", "combined_stress")
    reps: int = 3
    duration: float = 10.0
    seed: int = 0
    laws: tuple[str, ...] | None = None
    reference: str = INDI
    front_metric: str = "rms_R"

    def __post_init__(self):
        if self.laws is None:
            object.__setattr__(self, "laws", tuple(k for k in registry.observer_laws()
                                                   if k != self.reference))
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


def _tradeoff_presets() -> dict[str, TradeoffSize]:
    """The trade-off presets, made now: their laws are the observer laws registered now."""
    return {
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


TRADEOFF_PRESETS = _tradeoff_presets()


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
    vehicle_options : names of the registered vehicle options' study factors
        (``diagrams.vehicle_options.study_factors``), each switched on alone (default: all).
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
    vehicle_options: tuple[str, ...] = field(
        default_factory=lambda: tuple(vehicle_registry.study_factors()))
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
        known = vehicle_registry.study_factors()
        if not isinstance(opts, tuple) or len(set(opts)) != len(opts) or any(
                o not in known for o in opts):
            raise ValueError(f"VerdictSize.vehicle_options must be distinct keys of "
                             f"{', '.join(known)}, got {opts!r}")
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


def paper_reps() -> int:
    """The realisations the paper's stochastic cases run by default (their own ``reps``,
    those of the base campaign)."""
    reps = {c.reps for c in PAPER_CASES if not c.is_deterministic}
    if len(reps) != 1:  # pragma: no cover (the presets share one)
        raise ValueError(f"the paper cases have several realisation counts {sorted(reps)}")
    return int(reps.pop())


VERDICT_PRESETS = {
    # 15 points, 6 cases, 2 laws, at the base campaign's realisations (20 per stochastic
    # case, the same seed): the base point is the base campaign's pair, so its verdicts are
    # the claims table's and a change at another point is the factor's. 3030 lane runs of
    # 10 s
    "report": VerdictSize(bandwidth_scales=(0.5, 2.0), reps=paper_reps()),
    "cluster": VerdictSize(bandwidth_scales=(0.125, 0.25, 0.5, 2.0, 4.0, 8.0),
                           cp_scales=(0.0, 0.5, 2.0, 4.0), tau_scales=(0.25, 0.5, 2.0, 4.0),
                           reps=paper_reps()),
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
             f"controllers = {_strings((INDI, NDO))}", f'reference = "{INDI}"',
             f"duration = {_level(size.duration)}", 'design = "one_at_a_time"', ""]

    def factor(path: str, name: str, levels: str) -> None:
        lines.extend(["[[factor]]", f'path = "{path}"', f'name = "{name}"',
                      f"levels = [{levels}]", ""])

    if bw:
        factor("observer.bandwidth_factor", BANDWIDTH, ", ".join(_level(k) for k in bw))
    if size.cp_scales:
        factor("options.center_of_pressure", CENTER_OF_PRESSURE,
               ", ".join("[" + ", ".join(_level(s * c) for c in cp) + "]"
                         for s in size.cp_scales))
    if size.tau_scales:
        factor("case.wind_correlation_time", "wind_correlation_time",
               ", ".join(_level(s * tau) for s in size.tau_scales))
    if size.noisy_state_feedback:
        factor("options.noisy_state_feedback", "noisy_state_feedback", "true")
    if size.no_synchronisation:
        factor("options.synchronize", "synchronize", "false")
    factors = vehicle_registry.study_factors()
    for key in size.vehicle_options:
        factor(factors[key].path, key, factors[key].toml_level)
    return "\n".join(lines)


# --------------------------------------------------------------------------- study 3
@dataclass(frozen=True)
class MismatchSize:
    """Sizes of the mismatch map.

    Attributes
    ----------
    n : points per axis (mass and inertia variation).
    low, high : range of both variations (``-1 < low < high <= 10``).
    case : the paper case whose wind and sensor are kept (its mismatch is the factor). The
        default ``light_model`` carries the light breeze, which tilts the vehicle; without
        wind (``nominal``) the attitude stays level and RMS_R is rounding noise.
    reps : realisations (a deterministic case runs one).
    duration : horizon T [s].
    seed : campaign seed.
    """

    n: int = 11
    low: float = -0.5
    high: float = 0.5
    case: str = "light_model"
    reps: int = 3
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
    # 11 x 11 points under the light breeze, 3 realisations, 2 laws: 726 lane runs of 10 s
    "report": MismatchSize(n=11),
    "cluster": MismatchSize(n=21, reps=paper_reps()),
    # 3 x 3 points, 2 realisations: 36 lane runs of the quick horizon
    "quick": MismatchSize(n=3, reps=2, duration=QUICK_DURATION),
}


def mismatch_sweep_text(size: MismatchSize) -> str:
    """The grid sweep file of the mismatch map (the paper's pair)."""
    levels = ", ".join(_level(v) for v in size.variations)
    return "\n".join([
        "[sweep]", f'cases = ["{size.case}"]', f"reps = {size.reps}", f"seed = {size.seed}",
        f"controllers = {_strings((INDI, NDO))}", f'reference = "{INDI}"',
        f"duration = {_level(size.duration)}", 'design = "grid"', "",
        "[[factor]]", 'path = "case.inertia_variation"', f'name = "{INERTIA}"',
        f"levels = [{levels}]", "",
        "[[factor]]", 'path = "case.mass_variation"', f'name = "{MASS}"',
        f"levels = [{levels}]", ""])


# --------------------------------------------------------------------------- study 4
@dataclass(frozen=True)
class InteractionSize:
    """Sizes of the observer bandwidth x centre-of-pressure map.

    Attributes
    ----------
    bandwidth_factors : observer bandwidth ``k = lambda / (2 pi f_c)`` levels (both
        channels; the default observer is ``DEFAULT_BANDWIDTH_FACTOR``, the matched one 1).
    cp_scales : the centre of pressure ``r_cp`` (the drag torque's lever) as multiples of
        its default (0, 0, 0.02) m; 0 puts the drag force through the centre of mass.
    cases : paper cases (default: the orientation claims' cases with mismatch and wind).
    reps : realisations per stochastic case.
    duration : horizon T [s].
    seed : campaign seed.
    laws : observer-based laws compared with ``reference`` (default: every registered law
        with an observer bandwidth, ``registry.observer_laws()``, when the size is made).
    reference : the law they are compared with.
    metric : the orientation error whose paired ratio is mapped.
    """

    bandwidth_factors: tuple[float, ...]
    cp_scales: tuple[float, ...] = (0.0, 0.5, 1.0, 2.0)
    cases: tuple[str, ...] = ("light_model", "combined_stress")
    reps: int = 3
    duration: float = 10.0
    seed: int = 0
    laws: tuple[str, ...] | None = None
    reference: str = INDI
    metric: str = "rms_R_ss"

    def __post_init__(self):
        if self.laws is None:
            object.__setattr__(self, "laws", tuple(k for k in registry.observer_laws()
                                                   if k != self.reference))
        _reals(self, "bandwidth_factors", positive=True)
        _reals(self, "cp_scales", nonnegative=True)
        _cases(self, "cases")
        _count(self, "reps")
        _positive(self, "duration")
        _seed(self)
        if not (isinstance(self.laws, tuple) and self.laws):
            raise ValueError(f"InteractionSize.laws must be a non-empty tuple of controller "
                             f"keys, got {self.laws!r}")
        for key in self.laws + (self.reference,):
            registry.get(key)
        if self.reference in self.laws or len(set(self.laws)) != len(self.laws):
            raise ValueError(f"InteractionSize.laws must be distinct and exclude the "
                             f"reference {self.reference!r}, got {self.laws!r}")
        unread = [k for k in self.laws if k not in registry.observer_laws()]
        if unread:
            raise ValueError(f"InteractionSize.laws must read the observer bandwidth "
                             f"(registry.observer_laws()), got {', '.join(unread)}")
        if self.metric not in ("rms_R", "rms_R_ss"):
            raise ValueError(f"InteractionSize.metric must be rms_R or rms_R_ss, "
                             f"got {self.metric!r}")

    @property
    def n_points(self) -> int:
        return len(self.bandwidth_factors) * len(self.cp_scales)


def _interaction_presets() -> dict[str, InteractionSize]:
    """The interaction presets, made now: their laws are the observer laws registered now."""
    return {
        # 5 x 4 points, 2 cases, 3 realisations, every observer law and INDI
        "report": InteractionSize(
            bandwidth_factors=_default_bandwidths((0.5, 1.0, 2.0, 4.0), True)),
        "cluster": InteractionSize(
            bandwidth_factors=_default_bandwidths((0.25, 0.5, 1.0, 2.0, 4.0), True),
            cp_scales=(0.0, 0.25, 0.5, 1.0, 2.0, 4.0), reps=paper_reps()),
        # 2 x 2 points (the default and the matched observer; r_cp 0 and the default), 1
        # case, 2 realisations, NDI+NDO alone: 16 lane runs of the quick horizon
        "quick": InteractionSize(bandwidth_factors=_default_bandwidths((1.0,), True),
                                 cp_scales=(0.0, 1.0), cases=("combined_stress",), reps=2,
                                 duration=QUICK_DURATION, laws=(NDO,)),
    }


INTERACTION_PRESETS = _interaction_presets()


def interaction_sweep_text(size: InteractionSize) -> str:
    """The grid sweep file of the interaction map: the observer bandwidth factor times the
    centre of pressure (each level ``s r_cp`` of the default ``r_cp``)."""
    cp = np.asarray(Settings().options.center_of_pressure, dtype=float)
    cps = ", ".join("[" + ", ".join(_level(s * c) for c in cp) + "]" for s in size.cp_scales)
    return "\n".join([
        "[sweep]", f"cases = {_strings(size.cases)}", f"reps = {size.reps}",
        f"seed = {size.seed}", f"controllers = {_strings((size.reference,) + size.laws)}",
        f'reference = "{size.reference}"', f"duration = {_level(size.duration)}",
        'design = "grid"', "",
        "[[factor]]", 'path = "options.center_of_pressure"', f'name = "{CENTER_OF_PRESSURE}"',
        f"levels = [{cps}]", "",
        "[[factor]]", 'path = "observer.bandwidth_factor"', f'name = "{BANDWIDTH}"',
        f"levels = [{', '.join(_level(k) for k in size.bandwidth_factors)}]", ""])


# --------------------------------------------------------------------------- presets
def preset(kind: str, name: str):
    """The ``name`` preset (``"report"``, ``"cluster"`` or ``"quick"``) of study ``kind``
    (one of ``STUDIES``: ``"tradeoff"``, ``"interaction"``, ``"verdicts"``, ``"mismatch"``)."""
    table = {"tradeoff": _tradeoff_presets(), "interaction": _interaction_presets(),
             "verdicts": VERDICT_PRESETS, "mismatch": MISMATCH_PRESETS}
    if kind not in table:
        raise ValueError(f"study must be one of {', '.join(STUDIES)}, got {kind!r}")
    if name not in table[kind]:
        raise ValueError(f"preset must be one of {', '.join(PRESETS)}, got {name!r}")
    return table[kind][name]
