"""Parameters of the model as frozen dataclasses, with the paper's values as presets.

Every default of the model (docs/MODEL.md) is a field here, with its section number
in the comment; the platform (``blocks.airframe``), the realistic-vehicle options
(``blocks.vehicle``) and the Dryden turbulence (``blocks.dryden``) have their own modules
and are gathered here. Each dataclass validates itself on construction with the checks
of ``blocks.validators``: a bad value raises a one-line ``ValueError`` naming the
parameter and the value, and nothing else escapes (a string, a boolean, a table or an
integer too large for a float where a number is expected are bad values too).

Bounds
------
Real numbers are finite; vectors are exactly 3 real numbers and matrices 3x3 (booleans
are not numbers). ``Case.mass_variation`` and ``Case.inertia_variation`` lie in
``(-1, MAX_VARIATION]``; ``Case.reps`` is an integer in ``[1, MAX_REPS]``; ``Case.seed``
an integer in ``[0, SEED_LIMIT)``. A wind with a non-zero mean or covariance needs
``drag > 0``. ``Settings.duration`` covers at least one sample.

Presets
-------
``PLATFORM`` (Table I), ``GAINS`` (Sec. IV-B), ``FILTERS`` / ``OBSERVER`` (S6, S9),
``WIND_MODELS`` (Table II), ``SENSOR_QUALITIES`` (Table III), ``PAPER_CASES``
(Table IV), ``OBSERVER_MATCHED`` (observer bandwidth equal to the filter cut-off),
``DEFAULT_SETTINGS`` (the paper's model) and ``REALISTIC_SETTINGS`` (the same on the
realistic vehicle, ``blocks.vehicle.REALISTIC_VEHICLE``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from .airframe import Platform
from .dryden import DrydenTurbulence
from .estimation import estimator_constants
from .validators import (Mat3, Vec3, as_mat3, as_vec3, finite, instance_of, integer,
                         is_integer, is_psd, is_real, nonnegative, one_of, positive, show)
from .vehicle import REALISTIC_VEHICLE, VehicleOptions

__all__ = [
    # the parameters of the model
    "Platform", "TrackingGains", "Lissajous", "FilterSettings", "ObserverGains", "WindModel",
    "SensorQuality", "Case", "ModelOptions", "Settings",
    # presets
    "PLATFORM", "GAINS", "FILTERS", "OBSERVER", "OBSERVER_MATCHED", "WIND_MODELS",
    "SENSOR_QUALITIES", "PAPER_CASES", "CASES", "DEFAULT_SETTINGS", "REALISTIC_SETTINGS",
    # bounds and choices
    "MAX_VARIATION", "MAX_REPS", "SEED_LIMIT", "WIND_PROCESSES", "VEHICLE_PRESETS",
    "START_OPTIONS",
    # the checks the layers above share (from blocks.validators)
    "is_real", "is_integer", "is_psd", "as_vec3", "as_mat3",
]

#: Largest relative mass or inertia variation of a case (S11): ``m = m_n (1 + dm)``.
MAX_VARIATION = 10.0
#: Largest number of realisations of one case (S11).
MAX_REPS = 100_000
#: Case seeds are integers in ``[0, SEED_LIMIT)`` (S11): they fit a signed 64-bit integer.
SEED_LIMIT = 2 ** 63


# --------------------------------------------------------------- S7 outer loop
@dataclass(frozen=True)
class TrackingGains:
    """Diagonal outer-loop gains (paper Sec. IV-B, MODEL.md S7)."""

    position: Vec3 = (15.5, 35.0, 16.7)      # K_p [1/s^2]
    velocity: Vec3 = (9.5, 38.0, 13.5)       # K_v [1/s]
    attitude: Vec3 = (3.2, 3.5, 6.6)         # K_R [1/s^2]
    angular_rate: Vec3 = (14.0, 15.0, 26.0)  # K_Omega [1/s]

    def __post_init__(self):
        for name in ("position", "velocity", "attitude", "angular_rate"):
            positive("TrackingGains", name, getattr(self, name), (3,))


@dataclass(frozen=True)
class Lissajous:
    """Planar Lissajous reference (paper Sec. IV-A, MODEL.md S7); R_r = I, Omega_r = 0."""

    #: its key in the reference registry (``blocks.references``)
    reference_key: ClassVar[str] = "lissajous"

    amplitude_x: float = 1.0           # A_x [m]
    amplitude_y: float = 0.7           # A_y [m]
    frequency_x: float = 1.0           # a_x [rad/s]
    frequency_y: float = 2.0           # a_y [rad/s]
    phase_x: float = math.pi / 3       # delta_x [rad]
    altitude: float = 0.8              # z_0 [m]

    def __post_init__(self):
        for name in ("amplitude_x", "amplitude_y", "frequency_x", "frequency_y",
                     "phase_x", "altitude"):
            finite("Lissajous", name, getattr(self, name))


# ------------------------------------------------------ S6 filters, S9 observer
@dataclass(frozen=True)
class FilterSettings:
    """First-order low-pass cut-offs of INDI (MODEL.md S6)."""

    translational_cutoff_hz: float = 30.0  # f_c of the accelerometer / force path [Hz]
    rotational_cutoff_hz: float = 60.0     # f_c of the gyro / torque path [Hz]

    def __post_init__(self):
        positive("FilterSettings", "translational_cutoff_hz", self.translational_cutoff_hz)
        positive("FilterSettings", "rotational_cutoff_hz", self.rotational_cutoff_hz)


@dataclass(frozen=True)
class ObserverGains:
    """First-order disturbance-observer bandwidths (MODEL.md S9)."""

    force_bandwidth: float = 30.0   # lambda_F [rad/s]
    torque_bandwidth: float = 60.0  # lambda_tau [rad/s]

    def __post_init__(self):
        positive("ObserverGains", "force_bandwidth", self.force_bandwidth)
        positive("ObserverGains", "torque_bandwidth", self.torque_bandwidth)

    @classmethod
    def matched_to(cls, filters: FilterSettings) -> "ObserverGains":
        """Observer poles at the filter cut-offs: lambda = 2 pi f_c [rad/s]."""
        return cls(force_bandwidth=2 * math.pi * filters.translational_cutoff_hz,
                   torque_bandwidth=2 * math.pi * filters.rotational_cutoff_hz)


# -------------------------------------------------------------------- S4 wind
WIND_PROCESSES = ("ou", "white", "constant", "dryden")


@dataclass(frozen=True)
class WindModel:
    """Stochastic wind and drag (paper Table II, MODEL.md S4).

    The stationary law of the wind velocity is N(mean, covariance); the drag
    force is ``d_F = -drag (v - v_wind)`` (world frame). ``process`` says how the
    samples follow each other, with ``xi_k`` the k-th draw of the wind stream and
    ``L L^T = covariance``:

    - ``"ou"``: first-order Gauss-Markov with correlation time ``correlation_time``;
    - ``"white"``: ``v_k = mean + L xi_k``, independent at every step;
    - ``"constant"``: one draw per realisation, ``v_k = mean + L xi_0`` for every k
      (the same ``v_0`` as ``"ou"``); with zero covariance, the constant ``mean``;
    - ``"dryden"``: ``v_k = mean + v_dryden,k``, the low-altitude Dryden turbulence and
      log-profile mean wind of ``turbulence`` (``blocks.dryden``, MODEL.md S16) driven
      by the same draws ``xi_k``; the covariance must then be zero (the turbulence
      intensities come from ``turbulence``), and ``turbulence`` is required.

    Bounds: mean 3 finite real numbers; covariance a symmetric positive semi-definite
    3x3 matrix of finite real numbers; ``drag >= 0`` finite, and ``drag > 0`` when the
    mean or the covariance is non-zero, or the process is ``"dryden"`` (otherwise the
    wind would exert no force); ``correlation_time > 0`` finite; ``turbulence`` a
    ``DrydenTurbulence`` exactly when the process is ``"dryden"``, else None.
    """

    name: str = "no_wind"
    mean: Vec3 = (0.0, 0.0, 0.0)                 # mu [m/s]
    covariance: Mat3 = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))  # Sigma [(m/s)^2]
    drag: float = 0.0                            # d, D = d I3 [N s/m]
    process: str = "ou"                          # "ou" | "white" | "constant"
    correlation_time: float = 0.5                # tau_w [s] (for "ou")
    turbulence: DrydenTurbulence | None = None   # for "dryden" (S16)

    def __post_init__(self):
        w = f"WindModel({show(self.name)})"
        mean = finite(w, "mean", self.mean, (3,))
        cov = finite(w, "covariance", self.covariance, (3, 3))
        if not np.allclose(cov, cov.T, rtol=0, atol=1e-12):
            raise ValueError(f"{w}.covariance must be symmetric, got {show(self.covariance)}")
        if not is_psd(cov):
            raise ValueError(
                f"{w}.covariance must be positive semi-definite, got {show(self.covariance)}")
        drag = nonnegative(w, "drag", self.drag)
        if drag == 0 and (np.any(mean) or np.any(cov)):
            raise ValueError(f"{w}.drag must be > 0 when the mean or the covariance is non-zero "
                             f"(the wind would exert no force), got {show(self.drag)}")
        one_of(w, "process", self.process, WIND_PROCESSES)
        positive(w, "correlation_time", self.correlation_time)
        if self.process == "dryden":
            if not isinstance(self.turbulence, DrydenTurbulence):
                raise ValueError(f"{w}.turbulence must be a DrydenTurbulence for the "
                                 f"\"dryden\" process, got {show(self.turbulence)}")
            if np.any(cov):
                raise ValueError(f"{w}.covariance must be zero for the \"dryden\" process "
                                 f"(its intensities come from the turbulence), "
                                 f"got {show(self.covariance)}")
            if drag == 0:
                raise ValueError(f"{w}.drag must be > 0 for the \"dryden\" process (the wind "
                                 f"would exert no force), got {show(self.drag)}")
        elif self.turbulence is not None:
            raise ValueError(f"{w}.turbulence must be None unless the process is \"dryden\", "
                             f"got {show(self.turbulence)}")

    @property
    def is_random(self) -> bool:
        """True when the wind velocity is random: a non-zero covariance, or a Dryden
        turbulence of non-zero intensity."""
        if self.process == "dryden":
            return bool(self.turbulence.w20 > 0.0)
        return bool(np.any(np.asarray(self.covariance) != 0.0))


WIND_MODELS: dict[str, WindModel] = {
    "no_wind": WindModel(),
    "light_breeze": WindModel(
        name="light_breeze", mean=(0.5, 0.3, 0.1),
        covariance=((0.15**2, 0, 0), (0, 0.10**2, 0), (0, 0, 0.05**2)), drag=2.0),
    "strong_gusty": WindModel(
        name="strong_gusty", mean=(3.0, 2.0, 0.5),
        covariance=((4.0, 0.5, 0.1), (0.5, 2.0, 0.0), (0.1, 0.0, 0.5)), drag=2.0),
    "extreme": WindModel(
        name="extreme", mean=(14.0, 9.0, 3.0),
        covariance=((6.0, 0.7, 0.2), (0.7, 3.0, 0.0), (0.2, 0.0, 0.7)), drag=3.0),
}


# ------------------------------------------------------------------ S5 sensors
@dataclass(frozen=True)
class SensorQuality:
    """IMU bias and white-noise variance, equal on the three axes (Table III, MODEL.md S5).

    Bounds: biases finite, variances finite and ``>= 0``.
    """

    name: str = "ideal"
    bias_acc: float = 0.0   # b_a [m/s^2]
    var_acc: float = 0.0    # var_a [(m/s^2)^2]
    bias_gyro: float = 0.0  # b_g [rad/s]
    var_gyro: float = 0.0   # var_g [(rad/s)^2]

    def __post_init__(self):
        w = f"SensorQuality({show(self.name)})"
        finite(w, "bias_acc", self.bias_acc)
        finite(w, "bias_gyro", self.bias_gyro)
        nonnegative(w, "var_acc", self.var_acc)
        nonnegative(w, "var_gyro", self.var_gyro)

    @property
    def is_random(self) -> bool:
        """True when either noise variance is non-zero."""
        return self.var_acc > 0 or self.var_gyro > 0


SENSOR_QUALITIES: dict[str, SensorQuality] = {
    "ideal": SensorQuality(),
    "high_quality": SensorQuality("high_quality", 0.01, 0.001, 0.001, 0.001),
    "low_quality": SensorQuality("low_quality", 1.0, 0.005, 0.05, 0.005),
}


# -------------------------------------------------------------------- S11 cases
@dataclass(frozen=True)
class Case:
    """One operating scenario (paper Table IV, MODEL.md S11).

    Bounds: ``name`` a non-empty printable string; ``mass_variation`` and
    ``inertia_variation`` finite with ``-1 < value <= MAX_VARIATION`` (10); ``reps`` an
    integer (not a bool or a float) from 1 to ``MAX_REPS`` (100000); ``seed`` None or an
    integer with ``0 <= seed < SEED_LIMIT`` (2**63).
    """

    name: str
    mass_variation: float = 0.0       # dm: m = m_n (1 + dm)
    inertia_variation: float = 0.0    # dJ: J = J_n (1 + dJ)
    wind: WindModel = field(default_factory=WindModel)
    sensor: SensorQuality = field(default_factory=SensorQuality)
    reps: int = 20                    # Monte Carlo realisations (stochastic cases)
    seed: int | None = None           # overrides the campaign seed when set

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip() or \
                not self.name.isprintable():
            raise ValueError(f"Case.name must be a non-empty printable string, "
                             f"got {show(self.name)}")
        w = f"Case({self.name!r})"
        for name, what in (("mass_variation", "mass"), ("inertia_variation", "inertia")):
            value = float(finite(w, name, getattr(self, name)))
            if not -1.0 < value <= MAX_VARIATION:
                raise ValueError(f"{w}.{name} must be > -1 (positive {what}) and "
                                 f"<= {MAX_VARIATION:g}, got {show(getattr(self, name))}")
        instance_of(w, "wind", self.wind, WindModel)
        instance_of(w, "sensor", self.sensor, SensorQuality)
        integer(w, "reps", self.reps, 1, MAX_REPS)
        if self.seed is not None:
            integer(w, "seed", self.seed, 0, SEED_LIMIT - 1)

    @property
    def is_deterministic(self) -> bool:
        """No wind covariance and no sensor noise: one realisation suffices (S11).

        A ``"constant"`` wind with a non-zero covariance is random: each realisation
        draws its own constant.
        """
        return not (self.wind.is_random or self.sensor.is_random)

    @property
    def n_realisations(self) -> int:
        """1 when deterministic, else ``reps``."""
        return 1 if self.is_deterministic else int(self.reps)


def _case(name, dm, dj, wind, sensor):
    return Case(name, dm, dj, WIND_MODELS[wind], SENSOR_QUALITIES[sensor])


PAPER_CASES: tuple[Case, ...] = (
    _case("nominal", 0.0, 0.0, "no_wind", "ideal"),
    _case("light_model", -0.2, -0.2, "light_breeze", "high_quality"),
    _case("heavy_model", 0.2, 0.2, "light_breeze", "high_quality"),
    _case("bad_sensors", 0.0, 0.0, "light_breeze", "low_quality"),
    _case("extreme_wind", 0.0, 0.0, "extreme", "high_quality"),
    _case("combined_stress", 0.2, 0.2, "strong_gusty", "low_quality"),
)
CASES: dict[str, Case] = {c.name: c for c in PAPER_CASES}


# ------------------------------------------------------- everything else (S3, S10)
@dataclass(frozen=True)
class ModelOptions:
    """Modelling choices the paper leaves open (MODEL.md S3, S5, S8)."""

    synchronize: bool = True               # S8: filter the applied wrench like the measurement
    noisy_state_feedback: bool = False     # S5: feed Omega_meas to S7 and the model terms
    center_of_pressure: Vec3 = (0.0, 0.0, 0.02)  # r_cp, body frame [m] (S3)

    def __post_init__(self):
        finite("ModelOptions", "center_of_pressure", self.center_of_pressure, (3,))


#: Named vehicle presets of ``Settings.with_vehicle`` (MODEL.md S16).
VEHICLE_PRESETS = ("paper", "realistic")
#: How a run starts (``Settings.start``, MODEL.md S18): the paper's start, on the
#: reference at t = 0, or a ramp-in of the reference from the paper's start.
START_OPTIONS = ("paper", "on_path", "ramp_in")


def _check_reference(value) -> None:
    """A ``Lissajous`` or a reference path: a frozen, hashable dataclass with the class
    attribute ``reference_key`` and ``pack()`` (``blocks.paths``, registered in
    ``blocks.references``)."""
    key = getattr(type(value), "reference_key", None)
    ok = isinstance(value, Lissajous) or (isinstance(key, str)
                                          and callable(getattr(value, "pack", None)))
    if ok:
        try:
            hash(value)
        except TypeError:
            ok = False
    if not ok:
        raise ValueError(f"Settings.reference must be a Lissajous or a reference path of "
                         f"blocks.paths (a registered path of blocks.references), "
                         f"got {show(value)}")


@dataclass(frozen=True)
class Settings:
    """Everything that is the same for both controllers and every case.

    ``vehicle`` holds the realistic-vehicle options (``blocks.vehicle.VehicleOptions``,
    MODEL.md S16); its default, every option off, is the paper's model bit for bit.

    Bounds: ``sample_time`` and ``duration`` finite and positive, and the horizon covers
    at least one sample (``n_steps = round(duration / sample_time) >= 1``);
    ``steady_state_start >= 0`` finite; the filter cut-offs below the Nyquist frequency;
    with rotor limits, a platform of 6 rotors (the box-constrained allocation needs a
    square ``F``) whose ``u_max`` is above ``u_min``; ``reference`` a ``Lissajous`` or a
    registered reference path (``blocks.references``, MODEL.md S18); ``start`` one of
    ``START_OPTIONS``; ``ramp_time > 0`` finite.
    """

    platform: Platform = field(default_factory=Platform)
    gains: TrackingGains = field(default_factory=TrackingGains)
    reference: Any = field(default_factory=Lissajous)   # a registered path (S7, S18)
    filters: FilterSettings = field(default_factory=FilterSettings)
    observer: ObserverGains = field(default_factory=ObserverGains)
    options: ModelOptions = field(default_factory=ModelOptions)
    sample_time: float = 1e-4                     # Ts [s] (S1)
    duration: float = 10.0                        # T [s] (S1)
    steady_state_start: float = 2.5               # t_ss [s] (S12)
    initial_position: Vec3 = (1.0, 0.2, 0.1)      # p0 [m] (S3); v0 = 0, R0 = I, Omega0 = 0
    vehicle: VehicleOptions = field(default_factory=VehicleOptions)  # S16
    start: str = "paper"                          # S18: "paper" | "on_path" | "ramp_in"
    ramp_time: float = 2.0                        # T_r [s] of the "ramp_in" start (S18)

    def __post_init__(self):
        w = "Settings"
        for name, kind in (("platform", Platform), ("gains", TrackingGains),
                           ("filters", FilterSettings),
                           ("observer", ObserverGains), ("options", ModelOptions)):
            instance_of(w, name, getattr(self, name), kind)
        _check_reference(self.reference)
        one_of(w, "start", self.start, START_OPTIONS)
        positive(w, "ramp_time", self.ramp_time)
        ts = float(positive(w, "sample_time", self.sample_time))
        duration = float(positive(w, "duration", self.duration))
        steps = duration / ts
        if not math.isfinite(steps):
            raise ValueError(f"{w}.duration: {show(self.duration)} s is too many samples "
                             f"(sample_time = {show(self.sample_time)} s)")
        if round(steps) < 1:
            raise ValueError(f"{w}.duration: {show(self.duration)} s is shorter than one sample "
                             f"(sample_time = {show(self.sample_time)} s; "
                             f"n_steps = round(duration / sample_time) = 0)")
        nonnegative(w, "steady_state_start", self.steady_state_start)
        finite(w, "initial_position", self.initial_position, (3,))
        nyquist = 1.0 / (2.0 * self.sample_time)
        for name in ("translational_cutoff_hz", "rotational_cutoff_hz"):
            fc = getattr(self.filters, name)
            if fc >= nyquist:
                raise ValueError(
                    f"FilterSettings.{name} = {fc!r} Hz must be below the Nyquist frequency "
                    f"1/(2 Ts) = {nyquist!r} Hz")
        instance_of(w, "vehicle", self.vehicle, VehicleOptions)
        limits = self.vehicle.rotor_limits
        if limits is not None:
            if int(self.platform.n_rotors) != 6:
                raise ValueError(f"Platform.n_rotors must be 6 with rotor limits (the "
                                 f"box-constrained allocation needs a square F), "
                                 f"got {show(self.platform.n_rotors)}")
            limits.upper(self.platform)  # u_max from TW: a one-line error when unusable
        if self.vehicle.changes_effectiveness:  # a bad matrix is one line, before any run
            self.vehicle.plant_effectiveness(self.platform)
        if self.vehicle.state_estimation is not None:
            # the pose rate divides the loop rate and the correction does not overshoot
            estimator_constants(self.vehicle.state_estimation, self.sample_time)

    @property
    def n_steps(self) -> int:
        """N = T / Ts control steps (S1)."""
        return int(round(self.duration / self.sample_time))

    def with_options(self, **changes) -> "Settings":
        """A copy with some ``ModelOptions`` fields changed."""
        return replace(self, options=replace(self.options, **changes))

    def with_vehicle(self, vehicle) -> "Settings":
        """A copy with the vehicle options ``vehicle``: a ``VehicleOptions`` or a preset
        name of ``VEHICLE_PRESETS`` (``"paper"``: every option off; ``"realistic"``:
        ``blocks.vehicle.REALISTIC_VEHICLE``)."""
        if isinstance(vehicle, str):
            if vehicle not in VEHICLE_PRESETS:
                raise ValueError(f"vehicle must be a VehicleOptions or one of "
                                 f"{VEHICLE_PRESETS}, got {show(vehicle)}")
            vehicle = REALISTIC_VEHICLE if vehicle == "realistic" else VehicleOptions()
        return replace(self, vehicle=vehicle)


PLATFORM = Platform()
GAINS = TrackingGains()
FILTERS = FilterSettings()
OBSERVER = ObserverGains()
OBSERVER_MATCHED = ObserverGains.matched_to(FILTERS)


#: The paper's settings (every vehicle option off).
DEFAULT_SETTINGS = Settings()
#: The paper's settings on the realistic vehicle (``blocks.vehicle.REALISTIC_VEHICLE``).
REALISTIC_SETTINGS = DEFAULT_SETTINGS.with_vehicle("realistic")
