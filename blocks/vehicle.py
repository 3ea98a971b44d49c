"""Parameters of the realistic-vehicle options, and the latency delay line (MODEL.md S16).

Each option is a frozen dataclass; ``VehicleOptions`` gathers them and its default is the
paper's model (every option off). The options are

- ``RotorLimits``: the box ``u_min <= u <= u_max`` on the rotor inputs (squared rotor
  speeds, S2) and the weights of the box-constrained allocation (``blocks.rotors``);
- ``RotorDynamics``: the first-order rotor-speed lag and the rotor-speed feedback the
  laws use (``blocks.rotors``);
- ``specific_force``: the accelerometer reads the body-frame specific force
  (``blocks.sensors.specific_force_measure``);
- ``Latency``: whole samples of delay on the IMU path and on the command path
  (``delay_line_step`` below);
- ``state_estimation``: every law reads the state estimated from a pose sensor and the
  IMU (``blocks.estimation.StateEstimation``) instead of the true one;
- ``RotorErrors``: the true rotors' thrust, torque and tilt differ from the model the
  allocation and the laws invert; an option whose value has ``plant_effectiveness``
  changes the plant's control effectiveness (``VehicleOptions.plant_effectiveness``).

Bad values raise a one-line ``ValueError`` naming the field and the value.
"""

from __future__ import annotations

from dataclasses import MISSING, dataclass, field, fields, replace

import numpy as np

from ._jit import kernel
from ._lazy import control as ct
from .airframe import Platform
from .allocation import allocation_inverse, allocation_matrix, rotor_geometry
from .signals import vec
from .estimation import StateEstimation
from .validators import (MAX_DELAY_SAMPLES, finite, flag, instance_of, integer, one_of, positive,
                         positive_argument, show)

__all__ = [
    "RotorLimits", "RotorDynamics", "Latency", "RotorErrors", "VehicleOptions", "REALISTIC_VEHICLE",
    "DEFAULT_THRUST_TO_WEIGHT", "DEFAULT_ALLOCATION_WEIGHTS", "DEFAULT_ROTOR_TIME_CONSTANT",
    "ROTOR_FEEDBACKS", "WRENCH_FEEDBACKS", "MAX_DELAY_SAMPLES", "delay_line_step",
    "delay_line_fill", "delay_line",
]

#: Thrust-to-weight ratio used when the limits are enabled without a ``u_max`` (S16).
#: An assumption: the paper gives no rotor limit; 2.5 is a common figure for multirotors.
DEFAULT_THRUST_TO_WEIGHT = 2.5
#: Default allocation weights ``diag(W)`` (S16): force rows 1 [1/N], torque rows 1000
#: [1/(N m)]. At the arm length 0.155 m a torque error weighs about 150 times what the
#: same error as force at the arm would: torque is served before force.
DEFAULT_ALLOCATION_WEIGHTS = (1.0, 1.0, 1.0, 1000.0, 1000.0, 1000.0)
#: Default rotor time constant ``tau_m`` when the rotor dynamics are enabled [s] (S16).
DEFAULT_ROTOR_TIME_CONSTANT = 0.03
#: Rotor-speed feedback of the laws (S16): the true rotor state (ESC telemetry), a
#: nominal first-order model run in the controller, or the command (the paper's model).
ROTOR_FEEDBACKS = ("measured", "modelled", "commanded")
#: The applied-wrench feedback of the laws that read the IMU, under IMU latency (S16.4):
#: delayed by the IMU's samples, so the increment ``IMU - wrench`` compares samples of
#: one instant (``"matched"``, the INDI literature's rule), or not delayed
#: (``"unmatched"``).
WRENCH_FEEDBACKS = ("matched", "unmatched")


# ------------------------------------------------------------------ rotor limits
@dataclass(frozen=True)
class RotorLimits:
    """Bounds on the rotor inputs ``u_i`` [(rad/s)^2] and the allocation weights (S16).

    ``u_max`` is set directly, or (``u_max=None``) from the thrust-to-weight ratio ``TW``:
    the total thrust of all rotors at ``u_max``, projected on the body z axis, equals
    ``TW m_n g``::

        u_max = TW m_n g / (c_f sum_i v_i . e3)

    (``v_i`` the rotor axes of S2; for the paper's platform ``sum_i v_i . e3 =
    6 cos(alpha) cos(beta)``, so ``u_max = TW u_hover``.)

    Unidirectional rotors (default): ``u_min <= u_i <= u_max`` with ``0 <= u_min < u_max``
    (``u_min`` the idle input, 0 by default). Reversible rotors: ``-u_max <= u_i <= u_max``,
    and ``u_min`` must be 0.

    ``allocation_weights`` is ``diag(W)`` of ``min ||W (F u - w)||`` (6 positive numbers,
    force rows first).

    Bounds: ``thrust_to_weight > 1`` finite (below 1 the vehicle cannot hover);
    ``u_max`` None or positive finite; ``u_min`` finite, ``>= 0`` and below ``u_max``.
    """

    thrust_to_weight: float = DEFAULT_THRUST_TO_WEIGHT  # TW (used when u_max is None)
    u_max: float | None = None                          # [(rad/s)^2]
    u_min: float = 0.0                                  # idle [(rad/s)^2]
    reversible: bool = False
    allocation_weights: tuple[float, ...] = DEFAULT_ALLOCATION_WEIGHTS  # diag(W)

    def __post_init__(self):
        w = "RotorLimits"
        tw = float(finite(w, "thrust_to_weight", self.thrust_to_weight))
        if tw <= 1.0:
            raise ValueError(f"{w}.thrust_to_weight must be > 1 (the rotors must lift the "
                             f"vehicle), got {show(self.thrust_to_weight)}")
        if self.u_max is not None:
            positive(w, "u_max", self.u_max)
        u_min = float(finite(w, "u_min", self.u_min))
        if u_min < 0.0:
            raise ValueError(f"{w}.u_min must be >= 0, got {show(self.u_min)}")
        if self.u_max is not None and u_min >= self.u_max:
            raise ValueError(f"{w}.u_min must be below u_max = {show(self.u_max)}, "
                             f"got {show(self.u_min)}")
        if flag(w, "reversible", self.reversible) and u_min != 0.0:
            raise ValueError(f"{w}.u_min must be 0 for reversible rotors, got {show(self.u_min)}")
        positive(w, "allocation_weights", self.allocation_weights, (6,))

    def upper(self, platform: Platform) -> float:
        """``u_max`` [(rad/s)^2]: as given, or from the thrust-to-weight ratio (S16).

        Raises
        ------
        ValueError
            If the rotor axes give no upward thrust (``sum_i v_i . e3 <= 0``), or the
            derived ``u_max`` is not above ``u_min``.
        """
        if self.u_max is not None:
            return float(self.u_max)
        _, directions, _ = rotor_geometry(platform)
        lift = float(np.sum(directions[:, 2]))
        if lift <= 0.0:
            raise ValueError(f"RotorLimits.thrust_to_weight: the rotor axes give no upward "
                             f"thrust (sum of v_i . e3 = {lift!r})")
        u_max = self.thrust_to_weight * platform.mass * platform.gravity / (
            platform.thrust_coefficient * lift)
        if u_max <= self.u_min:
            raise ValueError(f"RotorLimits.u_min must be below u_max = {u_max!r}, "
                             f"got {show(self.u_min)}")
        return u_max

    def bounds(self, platform: Platform) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)``, each (N,) [(rad/s)^2], for the N rotors of ``platform``."""
        n = int(platform.n_rotors)
        u_max = self.upper(platform)
        low = -u_max if self.reversible else float(self.u_min)
        return np.full(n, low), np.full(n, u_max)

    @property
    def weights(self) -> np.ndarray:
        """``diag(W)`` as a (6,) array."""
        return np.asarray(self.allocation_weights, dtype=float)


# --------------------------------------------------------------- rotor dynamics
@dataclass(frozen=True)
class RotorDynamics:
    """First-order rotor speed and the rotor-speed feedback of the laws (S16).

    ``omega_dot = (omega_cmd - omega) / tau_m`` on the signed rotor speed
    ``omega = sign(u) sqrt(|u|)``; ``feedback`` is one of ``ROTOR_FEEDBACKS``:

    - ``"measured"``: the true rotor state, as ESC telemetry gives it;
    - ``"modelled"``: a first-order model with ``nominal_time_constant`` (None: the true
      ``time_constant``) run in the controller on the commands;
    - ``"commanded"``: the command itself (what the paper's model assumes).

    Bounds: time constants positive and finite.
    """

    time_constant: float = DEFAULT_ROTOR_TIME_CONSTANT   # tau_m [s]
    feedback: str = "measured"
    nominal_time_constant: float | None = None           # tau_m of the controller's model [s]

    def __post_init__(self):
        w = "RotorDynamics"
        positive(w, "time_constant", self.time_constant)
        one_of(w, "feedback", self.feedback, ROTOR_FEEDBACKS)
        if self.nominal_time_constant is not None:
            positive(w, "nominal_time_constant", self.nominal_time_constant)

    @property
    def model_time_constant(self) -> float:
        """``tau_m`` of the controller's model: the nominal one, else the true one [s]."""
        if self.nominal_time_constant is None:
            return float(self.time_constant)
        return float(self.nominal_time_constant)


# ---------------------------------------------------------------------- latency
@dataclass(frozen=True)
class Latency:
    """Whole samples of delay (S16): 0 is today's model.

    ``imu_samples`` delays the IMU outputs (accelerometer and gyro) before the laws;
    ``command_samples`` delays the rotor commands before the rotors;
    ``wrench_feedback`` (one of ``WRENCH_FEEDBACKS``) says whether the laws that read the
    IMU read the applied wrench delayed by ``imu_samples`` too (``"matched"``, default)
    or as it is (``"unmatched"``); the laws that read the true velocity and rate always
    read it as it is. Without IMU latency there is nothing to match: the field is stored
    as ``"matched"`` (so ``Latency(wrench_feedback="unmatched") == Latency()``).

    Bounds: integers from 0 to ``MAX_DELAY_SAMPLES``.
    """

    imu_samples: int = 0
    command_samples: int = 0
    wrench_feedback: str = "matched"

    def __post_init__(self):
        integer("Latency", "imu_samples", self.imu_samples, 0, MAX_DELAY_SAMPLES)
        integer("Latency", "command_samples", self.command_samples, 0, MAX_DELAY_SAMPLES)
        one_of("Latency", "wrench_feedback", self.wrench_feedback, WRENCH_FEEDBACKS)
        if self.imu_samples == 0:
            object.__setattr__(self, "wrench_feedback", "matched")

    @property
    def wrench_samples(self) -> int:
        """Samples of delay on the applied-wrench feedback of the laws that read the IMU:
        ``imu_samples`` when matched, else 0."""
        return int(self.imu_samples) if self.wrench_feedback == "matched" else 0


# -------------------------------------------------------------------- all of them
@dataclass(frozen=True)
class RotorErrors:
    """The true rotors differ from the model the allocation and the laws invert (S16.11).

    The plant's thrust and torque coefficients are ``thrust_ratio`` and ``torque_ratio``
    times the platform's, and both tilt angles of every rotor are off by
    ``tilt_error_deg``; the laws keep the nominal ``F``. The plant feels
    ``W F u`` for the rotor inputs ``u``, ``W = F_true F^-1`` (``wrench_map``).
    The defaults: rotors 20 % weaker than modelled, a worn propeller or a sagging battery.
    """

    thrust_ratio: float = 0.8      # true c_f over the platform's [-]
    torque_ratio: float = 0.8      # true c_t over the platform's [-]
    tilt_error_deg: float = 0.0    # true tilt angles minus the platform's [deg]

    def __post_init__(self):
        for name in ("thrust_ratio", "torque_ratio"):
            positive("RotorErrors", name, getattr(self, name))
        value = float(finite("RotorErrors", "tilt_error_deg", self.tilt_error_deg))
        if abs(value) >= 90.0:
            raise ValueError(f"RotorErrors.tilt_error_deg must be in (-90, 90), "
                             f"got {show(self.tilt_error_deg)}")

    def true_platform(self, platform: Platform) -> Platform:
        """The platform of the true rotors."""
        return replace(platform, thrust_coefficient=platform.thrust_coefficient
                       * self.thrust_ratio,
                       torque_coefficient=platform.torque_coefficient * self.torque_ratio,
                       radial_tilt_deg=platform.radial_tilt_deg + self.tilt_error_deg,
                       tangential_tilt_deg=platform.tangential_tilt_deg + self.tilt_error_deg)

    def wrench_map(self, platform: Platform) -> np.ndarray:
        """``W = F_true F^-1`` (6, 6): the wrench the plant feels for a commanded wrench
        the nominal allocation turns into rotor inputs."""
        return (allocation_matrix(self.true_platform(platform))
                @ allocation_inverse(allocation_matrix(platform)))

    def plant_effectiveness(self, platform: Platform, F: np.ndarray) -> np.ndarray:
        """``W F``: the effectiveness ``F`` so far with the true rotors' errors."""
        return self.wrench_map(platform) @ F


@dataclass(frozen=True)
class VehicleOptions:
    """The realistic-vehicle options (S16); the default is the paper's model.

    ``rotor_limits`` / ``rotor_dynamics`` / ``state_estimation``: None is off.
    ``specific_force``: the accelerometer reads ``R^T (p_ddot + g e3)`` instead of
    ``p_ddot``.
    """

    rotor_limits: RotorLimits | None = None
    rotor_dynamics: RotorDynamics | None = None
    specific_force: bool = False
    latency: Latency = field(default_factory=Latency)
    state_estimation: StateEstimation | None = None
    rotor_errors: RotorErrors | None = None

    def __post_init__(self):
        w = "VehicleOptions"
        instance_of(w, "rotor_limits", self.rotor_limits, RotorLimits, optional=True)
        instance_of(w, "rotor_dynamics", self.rotor_dynamics, RotorDynamics, optional=True)
        flag(w, "specific_force", self.specific_force)
        instance_of(w, "latency", self.latency, Latency)
        instance_of(w, "state_estimation", self.state_estimation, StateEstimation,
                    optional=True)
        instance_of(w, "rotor_errors", self.rotor_errors, RotorErrors, optional=True)

    @property
    def changes_effectiveness(self) -> bool:
        """True when an option changes the plant's control effectiveness: its value has a
        ``plant_effectiveness`` method (S16.11)."""
        return bool(self._effectiveness_changes())

    def plant_effectiveness(self, platform: Platform) -> np.ndarray:
        """The plant's true control effectiveness under the options (S16.11): the (6, N)
        matrix that maps the rotor inputs the plant receives to the wrench it feels.

        It starts from the nominal ``F`` of ``platform`` (which the allocation and the laws
        keep using) and passes it through ``value.plant_effectiveness(platform, F)`` of
        every option whose value has that method, in field order; with none it is ``F``.
        A result that is not a finite matrix of ``F``'s shape is a one-line ``ValueError``
        naming the option.
        """
        F = allocation_matrix(platform)
        for name, change in self._effectiveness_changes():
            out = np.asarray(change(platform, F), dtype=float)
            if out.shape != F.shape or not np.all(np.isfinite(out)):
                raise ValueError(f"VehicleOptions.{name}.plant_effectiveness must return a "
                                 f"finite {F.shape} matrix, got "
                                 + (f"shape {out.shape}" if out.shape != F.shape
                                    else "non-finite entries"))
            F = out
        return F

    def _effectiveness_changes(self) -> list:
        changes = []
        for f in fields(self):
            change = getattr(getattr(self, f.name), "plant_effectiveness", None)
            if callable(change):
                changes.append((f.name, change))
        return changes

    @property
    def is_paper_model(self) -> bool:
        """True when every option is off (the paper's model, bit for bit): every field at
        its default, so a new option is off unless it is set."""
        return all(getattr(self, f.name) == (f.default if f.default_factory is MISSING
                                             else f.default_factory()) for f in fields(self))


#: The "realistic vehicle" of the ablation: limits at TW 2.5, rotor lag with measured
#: speed, specific-force accelerometer, one sample of latency on both paths.
REALISTIC_VEHICLE = VehicleOptions(rotor_limits=RotorLimits(), rotor_dynamics=RotorDynamics(),
                                   specific_force=True,
                                   latency=Latency(imu_samples=1, command_samples=1))


# ----------------------------------------------------------------- the delay line
@kernel
def delay_line_step(buffer, head, x, out):
    """One step of a delay of ``d = buffer.shape[0]`` samples: ``out_k = x_k-d`` (S16).

    ``buffer`` : (d, n) ring buffer, ``head`` : (1,) int64, the row holding ``x_k-d``;
    both are the delay's state, updated in place. ``d = 0`` copies ``x`` to ``out``.
    Initialise with ``delay_line_fill`` (``x_k-d = x_0`` for ``k < d``).
    """
    d = buffer.shape[0]
    if d == 0:
        for i in range(x.shape[0]):
            out[i] = x[i]
        return
    h = head[0]
    for i in range(x.shape[0]):
        out[i] = buffer[h, i]
        buffer[h, i] = x[i]
    head[0] = h + 1 if h + 1 < d else 0


@kernel
def delay_line_fill(buffer, head, x0):
    """Fill the delay's state with ``x0`` (the samples before the first, like S6's filters)."""
    for j in range(buffer.shape[0]):
        for i in range(x0.shape[0]):
            buffer[j, i] = x0[i]
    head[0] = 0


def delay_line(samples: int, n: int, sample_time: float, *, name: str, input: str = "x",
               output: str = "y") -> ct.NonlinearIOSystem:
    """An n-channel delay of ``samples`` steps, ``y_k = x_k-d`` (S16).

    States ``buf[0..d*n-1]`` hold ``x_k-d .. x_k-1``, oldest first (a shift register:
    python-control keeps the state as one vector). Initialise every slot with ``x_0``.
    ``samples = 0`` gives a static block ``y = x``.
    """
    d = integer("delay_line", "samples", samples, 0, MAX_DELAY_SAMPLES)
    positive_argument("sample_time", sample_time)
    if d == 0:
        return ct.nlsys(None, lambda t, s, x, params: np.array(x, dtype=float), name=name,
                        dt=sample_time, inputs=vec(input, n), outputs=vec(output, n))

    def update(t, s, x, params):
        return np.concatenate([s[n:], np.asarray(x, dtype=float)])

    def out_fn(t, s, x, params):
        return np.array(s[:n], dtype=float)

    return ct.nlsys(update, out_fn, name=name, dt=sample_time, inputs=vec(input, n),
                    outputs=vec(output, n), states=vec("buf", d * n))
