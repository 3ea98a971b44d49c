"""The registry of vehicle options: what a realistic-vehicle option is, in one place (MODEL.md S16).

A vehicle option is one ``VehicleOption`` entry. It says

* who it is: ``key`` (the field of ``blocks.vehicle.VehicleOptions`` that holds it, and
  its sweep-file path ``vehicle.<key>``), ``label`` (tables, the bench) and ``section``
  (its section of docs/MODEL.md);
* its parameters: ``parameters``, the frozen dataclass of its field (None for an option
  that is a plain switch, ``specific_force``), and ``off``, the field's value when the
  option is off (None, False, or the dataclass's zero value: ``Latency()``);
* where it sits in the two engines: ``blocks``, the names of the python-control blocks it
  adds to (or puts in place of one of) the shared loop (``diagrams.loops``), and
  ``kernels``, the compiled functions the fast engine steps it with;
* how the commands set it: ``flags``, its command-line options (``Flag``: name, type, help,
  and how a given value builds the option's value);
* how the studies switch it on alone: ``study_factors`` (``StudyFactor``: a sweep path and
  the level that switches it on);
* what the campaign tables measure of it: ``metric_columns``, columns of
  ``diagrams.metrics.VEHICLE_METRICS``;
* how it reads in a sentence: ``describe(value)``.

The command-line flags (``analysis.campaign.options``), the sweep files' ``vehicle.*``
paths (``analysis.studies.sweep_file``), the verdict study's factors
(``analysis.studies.designs``), the bench's variants (``alone_variants``) and the label of
the realistic-vehicle ablation (``describe_vehicle``) all read this registry, so a new
option appears in every one of them with no list edited. An option that changes the plant's
control effectiveness brings its physics in its parameters (``plant_effectiveness``, read
by both engines through ``VehicleOptions.plant_effectiveness``, MODEL.md S16.11); the
others are wired in the engines: the blocks of ``diagrams.loops.vehicle_blocks`` and the
fast engine's vehicle steps read the ``VehicleOptions`` fields themselves (see
docs/EXTENDING.md, "A vehicle option").

``register`` adds an entry; ``get(key)`` looks one up (an unknown key is a ``ValueError``
that lists the known ones); the built-in options are registered below, in the order of the
``VehicleOptions`` fields.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, replace
from typing import Any, Callable

from indindo.blocks.estimation import (StateEstimation, attitude_estimate_step,
                                       pose_sensor_step, position_estimate_step)
from indindo.blocks.rotors import (in_box, rotor_input, rotor_model_step, rotor_step,
                                   warm_box_solve)
from indindo.blocks.sensors import specific_force_measure, world_acceleration
from indindo.blocks.vehicle import (REALISTIC_VEHICLE, ROTOR_FEEDBACKS, WRENCH_FEEDBACKS, Latency,
                                    RotorDynamics, RotorErrors, RotorLimits, VehicleOptions)

from .fast.kernels import delay_shift
from .metrics import ROTOR_INPUT_METRICS, VEHICLE_METRICS

__all__ = ["Flag", "StudyFactor", "VehicleOption", "register", "unregister", "get", "keys",
           "entries", "flags", "study_factors", "alone_variants", "describe_vehicle",
           "with_option"]

_KEY = re.compile(r"^[a-z][a-z0-9_]*$")
_FLAG = re.compile(r"^--[a-z][a-z0-9-]*$")


# ------------------------------------------------------------------------- the parts
@dataclass(frozen=True)
class Flag:
    """One command-line option of a vehicle option (``indindo campaign``, ``simulate``, ...).

    Attributes
    ----------
    name : the option as typed, ``"--rotor-tau"``; its ``argparse`` destination is the
        name without the dashes, ``-`` read as ``_`` (``dest``).
    help : its line in ``--help``.
    build : ``build(value, given)`` -> the option's new value: ``value`` is the option's
        value so far (the preset's, or the dataclass's defaults when the option is off),
        ``given`` what the user typed, converted by ``type``. A ``ValueError`` it raises
        (the dataclass refusing a value) is reported as ``<name>: <message>``.
    type : converts the text (``float``, ``int``, ``str``); None: a switch that takes no
        value (``store_true``).
    metavar : the value's name in ``--help``.   choices : the values allowed, or None.
    default : the value when the flag is not given; it must be None (not given: the
        preset's value stays), so a command line rebuilt from the options names only what
        was chosen.
    """

    name: str
    help: str
    build: Callable[[Any, Any], Any]
    type: Callable[[str], Any] | None = None
    metavar: str | None = None
    choices: tuple[str, ...] | None = None
    default: None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not _FLAG.match(self.name):
            raise ValueError(f"Flag.name must be '--' then lower case letters, digits and "
                             f"dashes, got {self.name!r}")
        if not callable(self.build):
            raise ValueError(f"Flag.build of {self.name} must be callable, got {self.build!r}")
        if self.type is None and (self.metavar is not None or self.choices is not None):
            raise ValueError(f"Flag {self.name} is a switch (type None): it takes no metavar "
                             f"or choices")
        if self.default is not None:
            raise ValueError(f"Flag.default of {self.name} must be None (a flag not given "
                             f"leaves the preset's value), got {self.default!r}")

    @property
    def dest(self) -> str:
        """The ``argparse`` attribute of the flag: ``--rotor-tau`` -> ``rotor_tau``."""
        return self.name[2:].replace("-", "_")

    def add_to(self, parser) -> None:
        """Add the flag to an ``argparse`` parser or argument group."""
        if self.type is None:
            parser.add_argument(self.name, action="store_true", default=self.default,
                                help=self.help)
            return
        extra: dict = {}
        if self.metavar is not None:
            extra["metavar"] = self.metavar
        if self.choices is not None:
            extra["choices"] = self.choices
        parser.add_argument(self.name, type=self.type, default=self.default, help=self.help,
                            **extra)


@dataclass(frozen=True)
class StudyFactor:
    """A factor of the verdict study (MODEL.md S17) that switches an option on alone.

    ``name`` is the factor's coordinate, ``path`` its sweep-file path (``vehicle.<key>`` or a
    field below it), ``level`` the value that switches the option on (``True`` for a switch).
    """

    name: str
    path: str
    level: bool | int | float

    def __post_init__(self):
        if not isinstance(self.name, str) or not _KEY.match(self.name):
            raise ValueError(f"StudyFactor.name must be lower case letters, digits and "
                             f"underscores, got {self.name!r}")
        if isinstance(self.level, str) or not isinstance(self.level, (bool, int, float)):
            raise ValueError(f"StudyFactor.level of {self.name!r} must be a boolean or a "
                             f"number, got {self.level!r}")

    @property
    def toml_level(self) -> str:
        """The level as a sweep file writes it (``true``, ``1``, ``0.5``)."""
        if isinstance(self.level, bool):
            return "true" if self.level else "false"
        return repr(self.level)


def _field_place(key: str):
    def place(vehicle: VehicleOptions, value) -> VehicleOptions:
        return replace(vehicle, **{key: value})
    return place


@dataclass(frozen=True)
class VehicleOption:
    """A registered vehicle option.

    Attributes
    ----------
    key : the field of ``VehicleOptions`` that holds it (lower case, digits, underscores);
        its sweep path is ``vehicle.<key>``.
    label : its name in tables and the bench.
    parameters : the frozen dataclass of its field, or None for a switch (a boolean field).
    off : the field's value when the option is off (the paper's model).
    description : one line for listings.
    describe : ``describe(value)`` -> the option at ``value`` in a few words
        (``"rotor lag with measured speed"``); reports compose their labels from it.
    blocks : names of the python-control blocks it adds to the shared loop, or puts in the
        place of a paper block of the same name (``diagrams.loops.vehicle_blocks``).
    kernels : the compiled functions (numba dispatchers) that step it in the fast engine.
    flags : its command-line options, in ``--help`` order.
    study_factors : how the verdict study switches it on alone (one factor or several).
    metric_columns : the columns of ``diagrams.metrics.VEHICLE_METRICS`` that measure it.
    section : its section of docs/MODEL.md (``"S16"``).
    place : ``place(vehicle, value)`` -> ``vehicle`` with the option at ``value``; None: the
        field ``key`` of ``VehicleOptions`` (``dataclasses.replace``). Given only for an
        option kept outside the ``VehicleOptions`` fields.
    """

    key: str
    label: str
    parameters: type | None
    off: Any
    description: str
    describe: Callable[[Any], str]
    blocks: tuple[str, ...] = ()
    kernels: tuple[Callable, ...] = ()
    flags: tuple[Flag, ...] = ()
    study_factors: tuple[StudyFactor, ...] = ()
    metric_columns: tuple[str, ...] = ()
    section: str = "S16"
    place: Callable[[VehicleOptions, Any], VehicleOptions] | None = None

    def __post_init__(self):
        if not isinstance(self.key, str) or not _KEY.match(self.key):
            raise ValueError(f"key must be lower case letters, digits and underscores, "
                             f"got {self.key!r}")
        where = f"vehicle option {self.key!r}"
        if self.parameters is not None and not (isinstance(self.parameters, type)
                                                and dataclasses.is_dataclass(self.parameters)):
            raise ValueError(f"parameters of {where} must be a dataclass or None, "
                             f"got {self.parameters!r}")
        if self.parameters is None and self.off is not False:
            raise ValueError(f"off of {where} must be False for a switch (parameters None), "
                             f"got {self.off!r}")
        if self.parameters is not None and not (self.off is None
                                                or isinstance(self.off, self.parameters)):
            raise ValueError(f"off of {where} must be None or a {self.parameters.__name__}, "
                             f"got {self.off!r}")
        if not callable(self.describe):
            raise ValueError(f"describe of {where} must be callable, got {self.describe!r}")
        for name in ("blocks", "kernels", "flags", "study_factors", "metric_columns"):
            if not isinstance(getattr(self, name), tuple):
                raise ValueError(f"{name} of {where} must be a tuple, "
                                 f"got {getattr(self, name)!r}")
        for kernel in self.kernels:
            py_func = getattr(kernel, "py_func", None)
            if py_func is None or "<locals>" in py_func.__qualname__:
                raise ValueError(f"kernels of {where} must be module-level numba functions, "
                                 f"got {kernel!r}")
        bad = [f for f in self.flags if not isinstance(f, Flag)]
        if bad:
            raise ValueError(f"flags of {where} must be Flag entries, got {bad[0]!r}")
        for factor in self.study_factors:
            if not isinstance(factor, StudyFactor):
                raise ValueError(f"study_factors of {where} must be StudyFactor entries, "
                                 f"got {factor!r}")
            if not (factor.path + ".").startswith(f"vehicle.{self.key}."):
                raise ValueError(f"study factor {factor.name!r} of {where} must set "
                                 f"vehicle.{self.key} or a field below it, got {factor.path!r}")
        unknown = [c for c in self.metric_columns if c not in VEHICLE_METRICS]
        if unknown:
            raise ValueError(f"metric_columns of {where} must be among "
                             f"diagrams.metrics.VEHICLE_METRICS (a column needs its running "
                             f"sums in the engines), got {unknown[0]!r}")

    @property
    def optional(self) -> bool:
        """True when the field is ``Kind | None`` (off is None): a sweep switches it."""
        return self.off is None

    def read(self, vehicle: VehicleOptions):
        """The option's value in ``vehicle`` (``off`` when ``vehicle`` has no such field)."""
        return getattr(vehicle, self.key, self.off)

    def is_on(self, vehicle: VehicleOptions) -> bool:
        """True when the option is on in ``vehicle``."""
        return self.read(vehicle) != self.off

    def defaults(self):
        """The option on with its defaults: ``parameters()``, or True for a switch."""
        return True if self.parameters is None else self.parameters()

    def write(self, vehicle: VehicleOptions, value) -> VehicleOptions:
        """``vehicle`` with the option at ``value``."""
        place = self.place or _field_place(self.key)
        return place(vehicle, value)

    def realistic(self):
        """Its value when switched on alone: that of the realistic vehicle
        (``blocks.vehicle.REALISTIC_VEHICLE``), or its defaults when that leaves it off."""
        return self.read(REALISTIC_VEHICLE) if self.is_on(REALISTIC_VEHICLE) else self.defaults()


# ------------------------------------------------------------------------- the registry
_REGISTRY: dict[str, VehicleOption] = {}


def register(entry: VehicleOption, *, replace: bool = False) -> VehicleOption:
    """Add a vehicle option (``replace=True`` swaps an entry of the same key).

    Its key must be a field of ``VehicleOptions`` (unless the entry gives ``place``); its
    flags' destinations and its study factors' names must not be another option's.
    """
    if not isinstance(entry, VehicleOption):
        raise ValueError(f"register takes a VehicleOption, got {entry!r}")
    if entry.key in _REGISTRY and not replace:
        raise ValueError(f"vehicle option {entry.key!r} is already registered")
    if entry.place is None and entry.key not in {f.name for f in
                                                 dataclasses.fields(VehicleOptions)}:
        raise ValueError(f"key of vehicle option {entry.key!r} must be a field of "
                         f"VehicleOptions (or the entry gives place), got {entry.key!r}")
    others = [e for k, e in _REGISTRY.items() if k != entry.key]
    taken_flags = {f.dest for e in others for f in e.flags}
    taken_factors = {s.name for e in others for s in e.study_factors}
    own_flags = [f.dest for f in entry.flags]
    own_factors = [s.name for s in entry.study_factors]
    for dest in own_flags:
        if dest in taken_flags or own_flags.count(dest) > 1:
            raise ValueError(f"flag --{dest.replace('_', '-')} of vehicle option "
                             f"{entry.key!r} is already taken")
    for name in own_factors:
        if name in taken_factors or own_factors.count(name) > 1:
            raise ValueError(f"study factor {name!r} of vehicle option {entry.key!r} is "
                             f"already taken")
    _REGISTRY[entry.key] = entry
    return entry


def unregister(key: str) -> None:
    """Remove a vehicle option (tests that register a toy option clean up with this)."""
    get(key)
    del _REGISTRY[key]


def get(key: str) -> VehicleOption:
    """The entry of ``key``; an unknown key is a ``ValueError`` naming the known ones."""
    try:
        return _REGISTRY[key]
    except (KeyError, TypeError):
        raise ValueError(f"unknown vehicle option {key!r}; known: "
                         f"{', '.join(_REGISTRY)}") from None


def keys() -> tuple[str, ...]:
    """Registered keys, in registration order."""
    return tuple(_REGISTRY)


def entries() -> tuple[VehicleOption, ...]:
    """Registered entries, in registration order."""
    return tuple(_REGISTRY.values())


def flags() -> tuple[tuple[VehicleOption, Flag], ...]:
    """Every ``(option, flag)`` of the registered options, in ``--help`` order."""
    return tuple((e, f) for e in _REGISTRY.values() for f in e.flags)


def study_factors() -> dict[str, StudyFactor]:
    """``{name: factor}`` of the registered options' study factors, in order."""
    return {s.name: s for e in _REGISTRY.values() for s in e.study_factors}


def with_option(vehicle: VehicleOptions, key: str, value) -> VehicleOptions:
    """``vehicle`` with the option ``key`` at ``value``."""
    return get(key).write(vehicle, value)


def alone_variants() -> dict[str, VehicleOptions]:
    """``{label: vehicle}``: every registered option switched on alone
    (``VehicleOption.realistic``), the others off."""
    return {e.label: e.write(VehicleOptions(), e.realistic()) for e in _REGISTRY.values()}


def describe_vehicle(vehicle: VehicleOptions) -> str:
    """The options on in ``vehicle``, each in a few words, joined by commas (empty: none)."""
    return ", ".join(e.describe(e.read(vehicle)) for e in _REGISTRY.values()
                     if e.is_on(vehicle))


# ------------------------------------------------------------------------- the built-ins
def _number(value: float) -> str:
    return f"{value:g}"


def _describe_limits(limits: RotorLimits) -> str:
    if limits.u_max is None:
        return f"rotor limits at thrust-to-weight {_number(limits.thrust_to_weight)}"
    return f"rotor limits at u_max = {_number(limits.u_max)} (rad/s)^2"


def _describe_dynamics(dynamics: RotorDynamics) -> str:
    return f"rotor lag with {dynamics.feedback} speed"


def _samples(n: int) -> str:
    return "one sample" if n == 1 else f"{n} samples"


def _describe_latency(latency: Latency) -> str:
    imu, command = latency.imu_samples, latency.command_samples
    if imu == command:
        text = f"{_samples(imu)} of IMU and command latency"
    else:
        text = " and ".join(f"{_samples(n)} of {path} latency"
                            for n, path in ((imu, "IMU"), (command, "command")) if n)
    return text + (f" with {latency.wrench_feedback} wrench feedback" if imu else "")


def _latency_flag(name: str, field_name: str, help: str) -> Flag:
    return Flag(name, help, lambda latency, n: replace(latency, **{field_name: n}), type=int,
                metavar="N")


def _latency_factor(name: str, field_name: str) -> StudyFactor:
    key = "latency"
    return StudyFactor(name, f"vehicle.{key}.{field_name}", 1)


register(VehicleOption(
    key="rotor_limits", label="rotor limits", parameters=RotorLimits, off=None,
    description="box u_min <= u <= u_max on the rotor inputs, box-constrained allocation",
    describe=_describe_limits, blocks=("allocation",), kernels=(in_box, warm_box_solve),
    flags=(Flag("--thrust-to-weight",
                "rotor limits on, u_max from this thrust-to-weight ratio (> 1)",
                lambda limits, tw: replace(limits, thrust_to_weight=tw, u_max=None),
                type=float, metavar="TW"),),
    study_factors=(StudyFactor("rotor_limits", "vehicle.rotor_limits", True),),
    metric_columns=ROTOR_INPUT_METRICS))

register(VehicleOption(
    key="rotor_dynamics", label="rotor dynamics", parameters=RotorDynamics, off=None,
    description="first-order rotor-speed lag and the laws' rotor-speed feedback",
    describe=_describe_dynamics,
    blocks=("rotors", "rotor_model", "command_memory", "applied_wrench"),
    kernels=(rotor_step, rotor_model_step, rotor_input),
    flags=(Flag("--rotor-tau", "rotor dynamics on, with this time constant tau_m [s]",
                lambda dynamics, tau: replace(dynamics, time_constant=tau), type=float,
                metavar="S"),
           Flag("--rotor-feedback", "rotor dynamics on, the laws' rotor-speed feedback",
                lambda dynamics, feedback: replace(dynamics, feedback=feedback), type=str,
                choices=ROTOR_FEEDBACKS)),
    study_factors=(StudyFactor("rotor_dynamics", "vehicle.rotor_dynamics", True),)))

register(VehicleOption(
    key="specific_force", label="specific force", parameters=None, off=False,
    description="the accelerometer reads the body-frame specific force R^T (p_ddot + g e3)",
    describe=lambda on: "specific-force accelerometer", blocks=("imu", "acc_world"),
    kernels=(specific_force_measure, world_acceleration),
    flags=(Flag("--specific-force", "the accelerometer reads the body-frame specific force",
                lambda on, given: True),),
    study_factors=(StudyFactor("specific_force", "vehicle.specific_force", True),)))

register(VehicleOption(
    key="latency", label="latency", parameters=Latency, off=Latency(),
    description="whole samples of delay on the IMU path and on the command path, the "
                "applied-wrench feedback of the laws that read the IMU delayed alike "
                "(matched) or not",
    describe=_describe_latency,
    blocks=("imu_acc_delay", "imu_gyro_delay", "command_delay", "wrench_delay"),
    kernels=(delay_shift,),
    flags=(_latency_flag("--imu-latency", "imu_samples", "delay of the IMU path [samples]"),
           _latency_flag("--command-latency", "command_samples",
                         "delay of the command path [samples]"),
           Flag("--wrench-latency", "the applied-wrench feedback of the laws that read the "
                "IMU: delayed like the IMU (matched) or not (unmatched)",
                lambda latency, given: replace(latency, wrench_feedback=given), type=str,
                choices=WRENCH_FEEDBACKS)),
    study_factors=(_latency_factor("imu_latency", "imu_samples"),
                   _latency_factor("command_latency", "command_samples"))))


def _describe_estimation(estimation: StateEstimation) -> str:
    sensor = estimation.sensor
    text = f"state estimation from a {_number(sensor.rate_hz)} Hz pose sensor"
    return text + (f" with {_samples(sensor.latency_samples)} of latency"
                   if sensor.latency_samples else "")


def _pose_flag(name: str, field_name: str, help: str, kind, metavar: str) -> Flag:
    def build(estimation: StateEstimation, given) -> StateEstimation:
        return replace(estimation, sensor=replace(estimation.sensor, **{field_name: given}))
    return Flag(name, help, build, type=kind, metavar=metavar)


register(VehicleOption(
    key="state_estimation", label="state estimation", parameters=StateEstimation, off=None,
    description="every law and the outer loop read the state estimated from a "
                "motion-capture-like pose sensor and the IMU (Kalman filter, complementary "
                "attitude filter); the metrics read the true state",
    describe=_describe_estimation, section="S19",
    blocks=("pose_sensor", "estimator", "tracking_error"),
    kernels=(pose_sensor_step, attitude_estimate_step, position_estimate_step),
    flags=(Flag("--state-estimation", "every law reads the state estimated from a pose "
                "sensor and the IMU", lambda estimation, given: estimation),
           _pose_flag("--pose-rate", "rate_hz", "state estimation on, the pose sensor's "
                      "rate [Hz] (a divisor of the loop rate)", float, "HZ"),
           _pose_flag("--pose-noise", "position_noise_std", "state estimation on, the pose "
                      "sensor's position noise standard deviation [m]", float, "M"),
           _pose_flag("--pose-latency", "latency_samples", "state estimation on, the pose "
                      "sensor's latency [loop samples]", int, "N"))))


def _describe_errors(errors: RotorErrors) -> str:
    parts = [f"{name} x{_number(ratio)}" for name, ratio in
             (("thrust", errors.thrust_ratio), ("torque", errors.torque_ratio)) if ratio != 1.0]
    if errors.tilt_error_deg:
        parts.append(f"tilt {errors.tilt_error_deg:+g} deg")
    return "rotor errors: " + (", ".join(parts) if parts else "none")


def _errors_flag(name: str, field_name: str, help: str, metavar: str) -> Flag:
    return Flag(name, help, lambda errors, given: replace(errors, **{field_name: given}),
                type=float, metavar=metavar)


register(VehicleOption(
    key="rotor_errors", label="rotor errors", parameters=RotorErrors, off=None,
    description="the true rotors' thrust, torque and tilt differ from the model the "
                "allocation and the laws invert (the plant's control effectiveness)",
    describe=_describe_errors, section="S16.11",
    blocks=("command_memory", "applied_wrench"),
    flags=(_errors_flag("--thrust-ratio", "thrust_ratio", "rotor errors on, the true thrust "
                        "coefficient over the modelled one", "R"),
           _errors_flag("--torque-ratio", "torque_ratio", "rotor errors on, the true torque "
                        "coefficient over the modelled one", "R"),
           _errors_flag("--rotor-tilt-error", "tilt_error_deg", "rotor errors on, the true "
                        "rotor tilts minus the modelled ones [deg]", "DEG"))))
