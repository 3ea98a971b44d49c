"""The registry of controllers: what a control law is, in one place.

A controller is one ``Controller`` entry. It says

* who it is: ``key``, ``label`` and ``colour`` (figures, tables), and which measured
  signals it reads (``reads``, from ``READS``): that decides its exposure to sensor bias
  and noise;
* its python-control blocks: ``chain(settings, case)`` returns the blocks it adds to the
  shared loop (plant, reference, IMU, tracking, allocation) and how their inputs connect,
  by signal name, to each other and to the shared signals (``SHARED_SIGNALS``);
* its recorded outputs (``outputs``), besides the loop's common ones;
* for the fast engine, its compiled law step and its parameter packing;
* what the analyses and studies need to know of it, so that a new law appears in every
  one of them with no list edited: its disturbance estimator as a linear model
  (``estimator``, an ``Estimator``: the frequency analysis, the noise-induced variance
  of the studies), whether it has an observer bandwidth (``observer_bandwidth``: the
  trade-off study sweeps it) and the law evaluated in its shadow (``shadow``:
  ``diagrams.shadow``).

The law step of the fast engine has one signature for every controller::

    law_step(xc, xc_next, s, p, w, out)

``xc`` / ``xc_next`` : the controller's part of the lane state at k / k+1, laid out as
    its blocks' states in the python-control loop (``loop.syslist`` order, each block's
    states in order).
``s`` : the lane's signal vector of step k; the shared signals sit at the offsets
    ``S_*`` below (read only).
``p`` : ``pack(settings)``, the law's parameters (a tuple of floats, bools, arrays).
``w`` : (6,) the commanded wrench, written by the law.
``out`` : the law's own signals, ``outputs`` first in their order (recorded), then
    ``n_scratch`` values of scratch.

``register`` adds an entry; ``get(key)`` looks one up (an unknown key is a
``ValueError`` that lists the known ones). ``diagrams.controllers`` registers the
built-in laws; docs/EXTENDING.md walks through adding one.
"""

from __future__ import annotations

import numbers
import re
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence, Union

import numpy as np

from indindo.blocks._lazy import control as ct
from indindo.blocks._jit import small_kernel
from indindo.blocks.parameters import Case, Settings

__all__ = ["READS", "IMU_READS", "NOISE_SIGNALS", "CHANNELS", "SHARED_SIGNALS",
           "FED_BACK_SIGNALS", "COMMON_OUTPUTS", "ENGINE_SIGNALS",
           "FIRST_VEHICLE_SIGNAL", "N_COMMON", "S_P", "S_V", "S_R", "S_OMEGA", "S_EP",
           "S_ER", "S_NU", "S_W", "S_U", "S_W_APPLIED", "S_ACC_MEAS", "S_OMEGA_MEAS",
           "S_P_FB", "S_V_FB", "S_R_FB", "S_OMEGA_FB", "S_ACC", "S_REF", "S_VEHICLE",
           "S_OWN", "law", "Source", "FirstSample", "ConstantState", "Block", "build",
           "Part", "Chain", "Estimator", "Controller", "register", "unregister", "get",
           "keys", "entries", "estimators", "observer_laws", "shadow_pairs",
           "parse_controllers"]

#: what a law may read, as the report states it
READS = ("accelerometer", "gyro", "differentiated gyro", "true velocity or rate",
         "applied wrench")

#: the entries of ``READS`` that are the IMU: a law that reads one of them reads the
#: applied wrench delayed like the IMU under matched latency (``Controller.reads_imu``,
#: MODEL.md S16.4)
IMU_READS = ("accelerometer", "gyro", "differentiated gyro")

#: the signals whose white noise may reach an estimate (``Estimator.noise_signals``), and
#: the entries of ``READS`` that expose a law to each (one of them must be in its ``reads``)
NOISE_SIGNALS = {"accelerometer": ("accelerometer",),
                 "gyro": ("gyro", "differentiated gyro"),
                 "velocity": ("true velocity or rate",),
                 "rate": ("true velocity or rate",)}

#: the channels of a disturbance estimate, in the order of ``d_hat = [force; torque]``
CHANNELS = ("force", "torque")

#: signals of the shared loop a controller's blocks may read, by name (size): the outer
#: loop's virtual accelerations, the true state, the fed-back state (``p_fb``, ``v_fb``,
#: ``R_fb``: the true state, or its estimate with the state-estimation option, MODEL.md
#: S19.5; ``Omega_fb``: true Omega, or the gyro with ``noisy_state_feedback`` or state
#: estimation), the IMU and the wrench applied over the last step ``F u_k-1``. A law reads
#: the state it feeds back from the ``_fb`` signals, so state estimation reaches it with no
#: edit. Under the vehicle options (``Settings.vehicle``, MODEL.md S16) the shared path
#: supplies them, so no law changes: ``acc_meas`` is always a world-frame acceleration (with
#: the specific-force IMU, ``R f - g e3`` of the possibly delayed ``f``), ``Omega_meas`` the
#: possibly delayed gyro, and ``w_applied`` ``F u`` of the rotor-speed feedback (measured,
#: modelled or commanded) when the rotors have dynamics.
SHARED_SIGNALS = (("p", 3), ("v", 3), ("R", 9), ("Omega", 3), ("p_fb", 3), ("v_fb", 3),
                  ("R_fb", 9), ("Omega_fb", 3), ("nu", 6), ("acc_meas", 3), ("Omega_meas", 3),
                  ("w_applied", 6))
#: the fed-back state of ``SHARED_SIGNALS``, in the order of the estimator's outputs
FED_BACK_SIGNALS = (("p_fb", 3), ("v_fb", 3), ("R_fb", 9), ("Omega_fb", 3))

#: outputs of every loop, in this order (then the controller's own ``outputs``)
COMMON_OUTPUTS = (("p", 3), ("v", 3), ("R", 9), ("Omega", 3), ("e_p", 3), ("e_R", 3),
                  ("nu", 6), ("w", 6), ("u", 6), ("w_applied", 6), ("acc_meas", 3),
                  ("Omega_meas", 3))

# ---- the fast engine's signal vector of one step: the common outputs (recorded), the
# engine's own slots of ``ENGINE_SIGNALS``, then a law's own signals from S_OWN. Every
# offset is derived from the two tables (``diagrams.fast.layout`` checks them).
#: the engine's slots after the common outputs, in order (name, size): the state the
#: outer loop and the laws feed back (``FED_BACK_SIGNALS``), then scratch: the true
#: acceleration, the reference, and the vehicle options' signals (S16, from
#: ``imu_raw_acc`` on): the raw IMU, the IMU after its delay line, the command after its
#: delay line, the rotor input fed back, the applied wrench after its delay line (matched
#: IMU latency), the pose sensor's last sample and its arrival flag (S19)
ENGINE_SIGNALS = FED_BACK_SIGNALS + (
    ("acc", 3), ("ref", 24),
    ("imu_raw_acc", 3), ("imu_raw_gyro", 3), ("imu_acc", 3), ("imu_gyro", 3),
    ("command", 6), ("rotor_input", 6), ("wrench_delayed", 6), ("pose", 13))
#: the first of the vehicle options' slots of ``ENGINE_SIGNALS``
FIRST_VEHICLE_SIGNAL = "imu_raw_acc"


def _slot_offsets(slots, start: int) -> dict[str, int]:
    """The offset of each ``(name, size)`` of ``slots`` laid end to end from ``start``."""
    sizes = [n for _, n in slots]
    return dict(zip([name for name, _ in slots], np.cumsum([start] + sizes)[:-1].tolist()))


_common = _slot_offsets(COMMON_OUTPUTS, 0)
S_P, S_V, S_R, S_OMEGA = _common["p"], _common["v"], _common["R"], _common["Omega"]
S_EP, S_ER, S_NU, S_W, S_U = (_common["e_p"], _common["e_R"], _common["nu"], _common["w"],
                              _common["u"])
S_W_APPLIED, S_ACC_MEAS, S_OMEGA_MEAS = (_common["w_applied"], _common["acc_meas"],
                                         _common["Omega_meas"])
N_COMMON = sum(n for _, n in COMMON_OUTPUTS)
_engine = _slot_offsets(ENGINE_SIGNALS, N_COMMON)
S_P_FB, S_V_FB, S_R_FB = _engine["p_fb"], _engine["v_fb"], _engine["R_fb"]  # fed-back state
S_OMEGA_FB = _engine["Omega_fb"]     # the body rate the outer loop and the laws feed back
S_ACC = _engine["acc"]               # engine scratch: true acceleration
S_REF = _engine["ref"]               # engine scratch: reference
S_VEHICLE = _engine[FIRST_VEHICLE_SIGNAL]  # engine scratch: the vehicle options' signals
S_OWN = N_COMMON + sum(n for _, n in ENGINE_SIGNALS)  # the law's ``out``

#: decorator for law steps: compiled like the block kernels and inlined into the engine
law = small_kernel

_KEY = re.compile(r"^[a-z][a-z0-9_]*$")

Source = Union[str, Sequence[str]]


@dataclass(frozen=True)
class FirstSample:
    """A block's initial state that is one of the first samples, or a slice of it:
    ``FirstSample("acc_meas0")``, ``FirstSample("w_hover", 0, 3)`` (S6, S10).

    A ``Part.init`` like any other (``init(samples, settings)``); the fast engine sees what
    it is and copies it for all the lanes of a batch at once.
    """

    name: str
    start: int | None = None
    stop: int | None = None

    def __call__(self, samples: dict, settings: Settings | None = None) -> np.ndarray:
        return samples[self.name][self.start:self.stop]


@dataclass(frozen=True)
class ConstantState:
    """A block's initial state that is the same for every run: ``ConstantState((0.0,) * 6)``.

    A ``Part.init`` like any other; the fast engine writes it for all lanes at once.
    """

    value: tuple[float, ...]

    def __call__(self, samples: dict | None = None,
                 settings: Settings | None = None) -> np.ndarray:
        return np.array(self.value, dtype=float)


class Block:
    """A python-control block declared by what a loop's layout reads of it (its name and
    its number of states) and built on demand.

    ``Block("acc_filter", 3, low_pass, cutoff_hz, Ts, 3, input="acc_meas", output="acc_f")``
    declares the block ``low_pass(cutoff_hz, Ts, 3, name="acc_filter", input="acc_meas",
    output="acc_f")`` with 3 states. ``build()`` calls the factory and checks that the
    system has the declared name and number of states. The fast engine lays out a lane's
    state from the declarations (``diagrams.fast.state``) and never builds a system, so
    it never imports python-control; ``diagrams.loops.make_loop`` builds them all.

    Parameters
    ----------
    name : the block's name in the loop (passed to the factory as ``name=``).
    nstates : its number of states (python-control's ``nstates`` of the built system).
    factory : ``factory(*args, name=name, **kwargs)`` -> the python-control system.
    """

    __slots__ = ("name", "nstates", "factory", "args", "kwargs")

    def __init__(self, name: str, nstates: int, factory: Callable[..., ct.NonlinearIOSystem],
                 /, *args, **kwargs):
        if not isinstance(name, str) or not name:
            raise ValueError(f"name of a block must be a non-empty string, got {name!r}")
        if (not isinstance(nstates, numbers.Integral) or isinstance(nstates, bool)
                or nstates < 0):
            raise ValueError(f"nstates of block {name!r} must be an integer >= 0, "
                             f"got {nstates!r}")
        if not callable(factory):
            raise ValueError(f"factory of block {name!r} must be callable, got {factory!r}")
        self.name, self.nstates, self.factory = name, int(nstates), factory
        self.args, self.kwargs = args, kwargs

    def build(self) -> ct.NonlinearIOSystem:
        """The python-control system, checked against the declaration."""
        system = self.factory(*self.args, name=self.name, **self.kwargs)
        if system.name != self.name:
            raise ValueError(f"block {self.name!r}: its factory named the system "
                             f"{system.name!r}")
        if system.nstates != self.nstates:
            raise ValueError(f"block {self.name!r} declares {self.nstates} states, its "
                             f"system has {system.nstates}")
        return system

    def __repr__(self) -> str:
        factory = getattr(self.factory, "__qualname__", repr(self.factory))
        return f"Block({self.name!r}, {self.nstates}, {factory})"


def build(block) -> ct.NonlinearIOSystem:
    """The python-control system of ``block``: a ``Block`` built, a system as it is."""
    return block.build() if isinstance(block, Block) else block


@dataclass(frozen=True)
class Part:
    """One python-control block a controller adds to the loop.

    Attributes
    ----------
    system : the block (its ``name`` must be unique in the loop): a ``Block`` that
        declares its name and number of states and builds the system on demand (the
        built-in laws: the fast engine then never imports python-control), or a
        python-control system already built.
    inputs : ``{input: source}``; ``input`` is one of the block's vector inputs, possibly
        sliced (``"w_f[0:3]"``); ``source`` is another part's output (``"block.signal"``)
        or a shared signal by name (``"acc_meas"``, ``"w_applied[3:6]"``, see
        ``SHARED_SIGNALS``).
    init : ``init(samples, settings)`` -> the block's initial state (``nstates``,) from
        the first samples of ``diagrams.loops.first_samples``; None for a static block.
        ``FirstSample`` and ``ConstantState`` say so for the common cases (the fast
        engine then sets up many lanes at once).
    """

    system: Block | ct.NonlinearIOSystem
    inputs: Mapping[str, str]
    init: Callable[[dict, Settings], np.ndarray] | None = None

    @property
    def name(self) -> str:
        """The block's name (declared, or the built system's)."""
        return self.system.name

    @property
    def nstates(self) -> int:
        """The block's number of states (declared, or the built system's)."""
        return self.system.nstates

    def build(self) -> ct.NonlinearIOSystem:
        """The python-control system (``build(self.system)``)."""
        return build(self.system)


@dataclass(frozen=True)
class Chain:
    """The blocks of one controller for one ``Settings`` (options may change them).

    ``wrench`` is the source of the commanded wrench ``w`` (6); ``outputs`` maps each of
    the controller's recorded outputs to its source (a list concatenates sources).
    """

    parts: tuple[Part, ...]
    wrench: str
    outputs: Mapping[str, Source] = field(default_factory=dict)


@dataclass(frozen=True)
class Estimator:
    """A law's disturbance estimate as a linear model at hover (frequency analysis).

    Attributes
    ----------
    key : names the estimator in the analyses' tables (``"<key>_force"``, ...); laws that
        share an estimator share its key (lower case, digits, underscores).
    label : its name in tables and figures.
    noise_signals : the signal whose white noise reaches the force and the torque
        estimate, keys of ``NOISE_SIGNALS``; () for ``disturbance is None``.
    disturbance : ``disturbance(settings)`` -> ``{channel: LTI}``, the external wrench
        held over a step to its estimate, one axis, per entry of ``CHANNELS``; None for a
        law that estimates nothing (``d_hat = 0``).
    noise : ``noise(settings)`` -> ``{channel: [LTI] * 3}``, the noise of its
        ``noise_signals`` to the estimate, per axis.
    """

    key: str
    label: str
    noise_signals: tuple[str, ...] = ()
    disturbance: Callable[[Settings], Mapping[str, object]] | None = None
    noise: Callable[[Settings], Mapping[str, list]] | None = None

    def __post_init__(self):
        if not isinstance(self.key, str) or not _KEY.match(self.key):
            raise ValueError(f"key must be lower case letters, digits and underscores, "
                             f"got {self.key!r}")
        if (self.disturbance is None) != (self.noise is None):
            raise ValueError(f"disturbance and noise of estimator {self.key!r} must both be "
                             f"given or both be None")
        expected = 0 if self.disturbance is None else len(CHANNELS)
        if len(self.noise_signals) != expected or any(
                n not in NOISE_SIGNALS for n in self.noise_signals):
            raise ValueError(f"noise_signals of estimator {self.key!r} must be {expected} of "
                             f"{tuple(NOISE_SIGNALS)}, got {self.noise_signals!r}")

    @property
    def estimates(self) -> bool:
        """False for a law that estimates nothing (``d_hat = 0``)."""
        return self.disturbance is not None


@dataclass(frozen=True)
class Controller:
    """A registered control law.

    Attributes
    ----------
    key : identifier used everywhere (``"indi"``, lower case, digits, underscores).
    label : name in figures and tables.   colour : matplotlib colour of its curves.
    reads : the measured signals the law uses (entries of ``READS``).
    chain : ``chain(settings, case)`` -> ``Chain``: its python-control blocks.
    outputs : its recorded signals ``((name, size), ...)`` after the common ones.
    law_step : compiled ``law_step(xc, xc_next, s, p, w, out)`` (module-level function,
        decorated with ``registry.law``).
    pack : ``pack(settings)`` -> the tuple ``p`` the law step reads.
    n_scratch : scratch values the law step uses after its outputs in ``out``.
    description : one line for listings.
    estimator : its disturbance estimator as a linear model (``Estimator``); None when
        no linear model is given (the frequency analysis lists it as not modelled).
    observer_bandwidth : True when it reads the observer gains ``Settings.observer``
        (the trade-off study sweeps them against INDI).
    shadow : the law evaluated in its shadow when it flies (``diagrams.shadow``), or None.
    """

    key: str
    label: str
    colour: str
    reads: tuple[str, ...]
    chain: Callable[[Settings, Case], Chain]
    outputs: tuple[tuple[str, int], ...]
    law_step: Callable
    pack: Callable[[Settings], tuple]
    n_scratch: int = 0
    description: str = ""
    estimator: Estimator | None = None
    observer_bandwidth: bool = False
    shadow: str | None = None

    def __post_init__(self):
        if not isinstance(self.key, str) or not _KEY.match(self.key):
            raise ValueError(f"key must be lower case letters, digits and underscores, "
                             f"got {self.key!r}")
        bad = [r for r in self.reads if r not in READS]
        if bad:
            raise ValueError(f"reads of {self.key!r} must be among {READS}, got {bad[0]!r}")
        common = {n for n, _ in COMMON_OUTPUTS}
        clash = [n for n, _ in self.outputs if n in common]
        if clash:
            raise ValueError(f"outputs of {self.key!r} repeat a common output: {clash[0]!r}")
        py_func = getattr(self.law_step, "py_func", None)
        if py_func is None or "<locals>" in py_func.__qualname__:
            raise ValueError(f"law_step of {self.key!r} must be a module-level numba function, "
                             f"got {self.law_step!r}")
        if int(self.n_scratch) != self.n_scratch or self.n_scratch < 0:
            raise ValueError(f"n_scratch of {self.key!r} must be an integer >= 0, "
                             f"got {self.n_scratch!r}")
        if self.estimator is not None and not isinstance(self.estimator, Estimator):
            raise ValueError(f"estimator of {self.key!r} must be an Estimator or None, "
                             f"got {self.estimator!r}")
        for signal in self.estimator.noise_signals if self.estimator else ():
            if not set(NOISE_SIGNALS[signal]) & set(self.reads):
                raise ValueError(f"reads of {self.key!r} must include one of "
                                 f"{NOISE_SIGNALS[signal]} (its estimator reads the "
                                 f"{signal}), got {self.reads!r}")
        if not isinstance(self.observer_bandwidth, bool):
            raise ValueError(f"observer_bandwidth of {self.key!r} must be True or False, "
                             f"got {self.observer_bandwidth!r}")
        if self.shadow is not None and (not isinstance(self.shadow, str)
                                        or self.shadow == self.key):
            raise ValueError(f"shadow of {self.key!r} must be another law's key or None, "
                             f"got {self.shadow!r}")

    @property
    def n_out(self) -> int:
        """Size of the recorded part of ``out``."""
        return sum(n for _, n in self.outputs)

    @property
    def reads_imu(self) -> bool:
        """True when the law reads the IMU (one of ``IMU_READS``): under IMU latency with
        ``Latency.wrench_feedback == "matched"`` its ``w_applied`` is delayed alike."""
        return bool(set(self.reads) & set(IMU_READS))


_REGISTRY: dict[str, Controller] = {}


def register(entry: Controller, *, replace: bool = False) -> Controller:
    """Add a controller to the registry (``replace=True`` to redefine a key)."""
    if not isinstance(entry, Controller):
        raise ValueError(f"entry must be a Controller, got {type(entry).__name__}")
    if entry.key in _REGISTRY and not replace:
        raise ValueError(f"controller {entry.key!r} is already registered")
    _REGISTRY[entry.key] = entry
    return entry


def unregister(key: str) -> None:
    """Remove a controller (tests that register a toy law clean up with this)."""
    get(key)
    del _REGISTRY[key]


def get(key: str) -> Controller:
    """The entry of ``key``; an unknown key is a ``ValueError`` naming the known ones."""
    try:
        return _REGISTRY[key]
    except (KeyError, TypeError):
        raise ValueError(f"unknown controller {key!r}; known: {', '.join(_REGISTRY)}") from None


def keys() -> tuple[str, ...]:
    """Registered keys, in registration order."""
    return tuple(_REGISTRY)


def entries() -> tuple[Controller, ...]:
    """Registered entries, in registration order."""
    return tuple(_REGISTRY.values())


def estimators(controllers: Sequence[str] | None = None) -> dict[str, Estimator]:
    """``{law: estimator}`` of the registered laws (or ``controllers``, each checked) that
    estimate a disturbance with a linear model, in that order."""
    chosen = [get(k) for k in (keys() if controllers is None else controllers)]
    return {e.key: e.estimator for e in chosen if e.estimator is not None
            and e.estimator.estimates}


def observer_laws() -> tuple[str, ...]:
    """The registered laws with an observer bandwidth (``observer_bandwidth``), in order."""
    return tuple(e.key for e in _REGISTRY.values() if e.observer_bandwidth)


def shadow_pairs() -> dict[str, str]:
    """``{law: the law evaluated in its shadow}`` of the registered laws with a ``shadow``."""
    return {e.key: e.shadow for e in _REGISTRY.values() if e.shadow is not None}


def parse_controllers(text: str) -> tuple[str, ...]:
    """``"indi,ndi"`` -> ``("indi", "ndi")``, every key checked, none repeated."""
    chosen = tuple(k.strip() for k in str(text).split(",") if k.strip())
    if not chosen:
        raise ValueError(f"controllers must name at least one controller, got {text!r}")
    for k in chosen:
        get(k)
    if len(set(chosen)) != len(chosen):
        raise ValueError(f"controllers must not repeat a key, got {text!r}")
    return chosen
