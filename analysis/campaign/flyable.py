"""The flyable case set: the paper's six cases made flyable by a real vehicle (MODEL.md S22).

The paper's cases ask more than a vehicle with rotor limits can give: its Lissajous starts
with a velocity step and sits at the edge of the lateral-force envelope, and its extreme
wind drags with several times the weight. The flyable set keeps each case's mass and
inertia mismatch and its sensors, flies the realistic vehicle with every law reading the
state estimated from a pose sensor and the IMU (``FLYABLE_VEHICLE``), and changes two
things, both computed from the vehicle's rotor box with the closed-form demand of
``blocks.paths.demanded_inputs`` (level attitude, mean drag):

- each case's wind is scaled, mean by ``s`` and covariance by ``s^2`` (``s <= 1``, the
  largest for which hovering in the mean wind, with ``gust_sigmas`` standard deviations of
  its gusts on every rotor, uses at most ``wind_fraction`` of the rotor-input headroom the
  windless hover leaves): ``wind_scale``, ``gust_spread``;
- one reference for every case: the paper's Lissajous flown ``k`` times slower, ``k`` the
  largest speed factor (at most ``max_speed_factor``) whose demand stays within
  ``reference_fraction`` of ``u_max`` in every scaled case's mean wind
  (``blocks.paths.largest_speed_factor``); the vehicle starts on the reference at
  ``t = 0`` (its position and velocity).

``flyable_set`` gives the cases, the settings and the numbers the choice rests on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from indindo.blocks import paths
from indindo.blocks.parameters import PAPER_CASES, Case, Settings, WindModel
from indindo.blocks.validators import finite, instance_of, positive, show
from indindo.blocks.estimation import StateEstimation
from indindo.blocks.vehicle import REALISTIC_VEHICLE, VehicleOptions

from .cases import CampaignCase

__all__ = ["FLYABLE_VEHICLE", "FlyableDesign", "FlyableSet", "DEFAULT_WIND_FRACTION",
           "DEFAULT_REFERENCE_FRACTION", "DEFAULT_GUST_SIGMAS", "FLYABLE_SUFFIX", "wind_scale",
           "gust_spread", "scaled_wind", "flyable_set"]

#: hovering in a case's mean wind may use this fraction of the rotor-input headroom the
#: windless hover leaves: the rest is left for the reference, the gusts and the tracking
DEFAULT_WIND_FRACTION = 0.5
#: the reference's peak demand in the scaled mean wind may reach this fraction of ``u_max``
DEFAULT_REFERENCE_FRACTION = paths.DEFAULT_FRACTION
#: the gusts a hover must also hold within that share: this many standard deviations of
#: the wind's stationary law (its covariance), on each rotor's input
DEFAULT_GUST_SIGMAS = 3.0
#: appended to a case's and a wind's name in the flyable set
FLYABLE_SUFFIX = "_flyable"
#: the flyable set's vehicle: the realistic vehicle (S16) with every law on the same
#: sensors, the state estimated from a pose sensor and the IMU (S19.5, the defaults)
FLYABLE_VEHICLE = replace(REALISTIC_VEHICLE, state_estimation=StateEstimation())


@dataclass(frozen=True)
class FlyableDesign:
    """How the flyable set is made from the paper's cases (MODEL.md S22).

    Bounds: ``0 < wind_fraction < reference_fraction <= 1``; ``gust_sigmas >= 0`` finite
    (0: the mean wind alone); ``max_speed_factor > 0`` finite; ``vehicle`` a
    ``VehicleOptions`` with rotor limits (the box the fractions refer to).
    """

    wind_fraction: float = DEFAULT_WIND_FRACTION
    reference_fraction: float = DEFAULT_REFERENCE_FRACTION
    gust_sigmas: float = DEFAULT_GUST_SIGMAS
    max_speed_factor: float = 1.0        # never faster than the paper's Lissajous
    vehicle: VehicleOptions = field(default_factory=lambda: FLYABLE_VEHICLE)

    def __post_init__(self):
        w = "FlyableDesign"
        wf = float(finite(w, "wind_fraction", self.wind_fraction))
        rf = float(finite(w, "reference_fraction", self.reference_fraction))
        if not 0.0 < rf <= 1.0:
            raise ValueError(f"{w}.reference_fraction must be in (0, 1], "
                             f"got {show(self.reference_fraction)}")
        if not 0.0 < wf < rf:
            raise ValueError(f"{w}.wind_fraction must be in (0, reference_fraction = {rf!r}), "
                             f"got {show(self.wind_fraction)}")
        if not float(finite(w, "gust_sigmas", self.gust_sigmas)) >= 0.0:
            raise ValueError(f"{w}.gust_sigmas must be >= 0, got {show(self.gust_sigmas)}")
        positive(w, "max_speed_factor", self.max_speed_factor)
        instance_of(w, "vehicle", self.vehicle, VehicleOptions)
        if self.vehicle.rotor_limits is None:
            raise ValueError(f"{w}.vehicle must have rotor limits (the box the fractions "
                             f"refer to), got rotor_limits=None")


@dataclass(frozen=True)
class FlyableSet:
    """The flyable cases and what they rest on.

    ``cases`` the flyable cases (stream indices as the paper's rows); ``settings`` the
    vehicle, the slowed reference and the start on it; ``speed_factor`` ``k``;
    ``wind_scales`` ``s`` per paper case; ``limiting_case`` the case whose demand sets
    ``k`` (None when ``max_speed_factor`` does); ``peak_demand`` per flyable case the
    largest demanded rotor input over ``u_max`` along the reference in its mean wind.
    """

    cases: tuple[CampaignCase, ...]
    settings: Settings
    design: FlyableDesign
    speed_factor: float
    wind_scales: dict[str, float]
    limiting_case: str | None
    peak_demand: dict[str, float]


def _hover_inputs(platform, case: Case, options, position, scale: float) -> np.ndarray:
    conditions = paths.FlightConditions.from_case(platform, replace(
        case, wind=scaled_wind(case.wind, scale)), options)
    _, u = paths.demanded_inputs(paths.Hover(position=position), platform, conditions)
    return u[0]


def gust_spread(case: Case, settings: Settings, position=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Per rotor, the standard deviation of its hover input under the case's wind
    covariance ``Sigma``: ``b_i = sqrt(g_i Sigma g_i^T)``, ``g_i`` the row of ``du_i /
    dv_wind`` (the demand is affine in the wind velocity, so ``g`` is exact: the inputs at a
    unit wind along each axis less those without wind). A Dryden wind's turbulence, which
    ``scaled_wind`` keeps, is not counted (its covariance is zero)."""
    platform, options = settings.platform, settings.options
    sigma = np.asarray(case.wind.covariance, dtype=float)
    if case.wind.drag == 0.0 or not sigma.any():
        return np.zeros(platform.n_rotors)
    calm = replace(case.wind, mean=(0.0, 0.0, 0.0))
    base = _hover_inputs(platform, replace(case, wind=calm), options, position, 1.0)
    g = np.column_stack([
        _hover_inputs(platform, replace(case, wind=replace(calm, mean=tuple(e))), options,
                      position, 1.0) - base for e in np.eye(3)])
    return np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", g, sigma, g), 0.0))


def wind_scale(case: Case, settings: Settings, fraction: float = DEFAULT_WIND_FRACTION,
               position=(0.0, 0.0, 0.0),
               reference_fraction: float = DEFAULT_REFERENCE_FRACTION,
               gust_sigmas: float = 0.0) -> float:
    """The largest ``s`` in ``[0, 1]`` for which hovering in ``s`` times the case's mean wind
    uses at most ``fraction`` of the headroom the windless hover leaves (MODEL.md S22,
    eq. F1).

    The headroom is taken on the rotor inputs ``u = F^-1 w`` at level attitude: from the
    windless hover's largest input ``max u(0)`` up to ``reference_fraction u_max`` (the
    bound the reference is held to), and from its smallest ``min u(0)`` down to the idle
    input ``u_min`` (``-reference_fraction u_max`` for reversible rotors). The demanded
    input is affine in ``s`` (the drag is linear in the mean wind), so ``s`` is the first
    bound crossing, in closed form. With ``gust_sigmas`` ``g > 0`` each input also holds
    ``g`` standard deviations of the gusts (``gust_spread``: ``b`` at ``s = 1``, ``s b`` at
    ``s``, the covariance scaling by ``s^2``): ``u_i(s) = u_i(0) + s (du_i +- g b_i)``
    (MODEL.md S22.1, F1).

    Raises
    ------
    ValueError
        When the windless hover is itself outside that box.
    """
    limits = settings.vehicle.rotor_limits
    platform = settings.platform
    u_max = limits.upper(platform)
    floor = -reference_fraction * u_max if limits.reversible else float(limits.u_min)
    u0 = _hover_inputs(platform, case, settings.options, position, 0.0)
    u1 = _hover_inputs(platform, case, settings.options, position, 1.0)
    top = reference_fraction * u_max
    if u0.max() > top or u0.min() < floor:
        raise ValueError(f"wind_scale: hovering without wind in case {case.name!r} demands "
                         f"{float(u0.max() / u_max)!r} of u_max, above the reference_fraction "
                         f"{reference_fraction!r}")
    high = u0.max() + fraction * (top - u0.max())
    low = u0.min() - fraction * (u0.min() - floor)
    s, du = 1.0, u1 - u0
    spread = gust_sigmas * gust_spread(case, settings, position) if gust_sigmas else 0.0 * du
    for u, d, b in zip(u0, du, spread):
        up, down = d + b, d - b
        if up > 0.0 and u + up > high:
            s = min(s, (high - u) / up)
        if down < 0.0 and u + down < low:
            s = min(s, (low - u) / down)
    return float(s)


def scaled_wind(wind: WindModel, scale: float) -> WindModel:
    """``wind`` with its mean times ``scale`` and its covariance times ``scale^2`` (a Dryden
    wind's turbulence is kept; a scale of 1 returns ``wind`` itself)."""
    if scale == 1.0:
        return wind
    mean = tuple(float(scale * m) for m in wind.mean)
    cov = tuple(tuple(float(scale * scale * c) for c in row) for row in wind.covariance)
    return replace(wind, name=wind.name + FLYABLE_SUFFIX, mean=mean, covariance=cov)


def _slowed(reference, k: float):
    """The Lissajous ``reference`` flown ``k`` times faster, as a ``Lissajous`` (its
    frequencies times ``k``: bitwise ``blocks.paths.ScaledLissajous``)."""
    return replace(reference, frequency_x=reference.frequency_x * k,
                   frequency_y=reference.frequency_y * k)


def flyable_set(settings: Settings, design: FlyableDesign | None = None,
                cases: Sequence[Case] = PAPER_CASES) -> FlyableSet:
    """The flyable version of ``cases`` on ``design.vehicle`` (MODEL.md S22).

    ``settings`` gives the platform, the paper's reference and everything else; its
    vehicle is replaced by ``design.vehicle``, its reference by the slowed Lissajous, and
    it starts on that reference (``start = "on_path"``: its position and velocity at
    ``t = 0``).
    """
    design = FlyableDesign() if design is None else design
    base = replace(settings, vehicle=design.vehicle)
    path = paths.ScaledLissajous(settings.reference)
    start = tuple(float(v) for v in paths.evaluate(path, 0.0)[:3])
    scales, flyable = {}, []
    for i, case in enumerate(cases):
        s = wind_scale(case, base, design.wind_fraction, start, design.reference_fraction,
                       design.gust_sigmas)
        scales[case.name] = s
        flyable.append(CampaignCase(replace(case, name=case.name + FLYABLE_SUFFIX,
                                            wind=scaled_wind(case.wind, s)), i))
    k, limiting = float(design.max_speed_factor), None
    limits = design.vehicle.rotor_limits
    for c in flyable:
        conditions = paths.FlightConditions.from_case(base.platform, c.case, base.options)
        k_case = paths.largest_speed_factor(path, base.platform, limits, conditions,
                                            fraction=design.reference_fraction)
        if k_case < k:
            k, limiting = k_case, c.case.name
    if not math.isfinite(k):
        raise ValueError(f"flyable_set: the speed factor is not finite ({k!r})")
    slowed = paths.ScaledLissajous(settings.reference, k)
    peak = {}
    for c in flyable:
        conditions = paths.FlightConditions.from_case(base.platform, c.case, base.options)
        _, u = paths.demanded_inputs(slowed, base.platform, conditions)
        peak[c.case.name] = float(u.max() / limits.upper(base.platform))
    # on the reference at t = 0, its velocity included: no velocity step to clip
    fly_settings = replace(base, reference=_slowed(settings.reference, k),
                           initial_position=start, start="on_path")
    return FlyableSet(tuple(flyable), fly_settings, design, k, scales, limiting, peak)
