"""The closed loops of the paper's Fig. 1, and of every registered law, built with
``ct.interconnect``.

Every loop shares the plant, the IMU, the reference and the outer loop; a controller
(``diagrams.registry``) adds the blocks that turn the virtual acceleration ``nu`` into a
wrench. The paper's pair::

    INDI     acc_meas -> LPF30 -> acc_f ----------------------\\
             Omega_meas -> LPF60 -> z^-1 diff -> Omega_dot_f --+-> indi -> w -> allocation -> u
             w_applied -> LPF30 / LPF60 -> w_f ----------------/

    NDI+NDO  acc_meas, Omega_meas -> z^-1 diff, w_applied -> ndo -> d_hat -> ndi -> w -> ...

Exogenous inputs: ``v_wind`` (3) [m/s], ``d_ext`` (6) external wrench at the centre of
mass [force (world) N; torque (body) N m] (zero in the paper's cases; for disturbance
responses), ``n_acc`` (3) [m/s^2], ``n_gyro`` (3) [rad/s].

The realistic-vehicle options (``Settings.vehicle``, MODEL.md S16) change the shared
part only, so no law is edited; with every option off the diagram is the paper's::

    plant -> imu -> [imu_acc_delay, imu_gyro_delay] -> [acc_world] -> acc_meas, Omega_meas
    w -> allocation (F^-1 w, or box_allocate under limits) -> u -> [command_delay]
      -> [rotors] -> plant (which holds F u_mean over the step)
    w_applied = [applied_wrench] F u_rotor | F u_model | F u_k-1   (else the plant's F u_k-1)
      -> [wrench_delay] (matched IMU latency, the laws that read the IMU)

- rotor limits: ``blocks.rotors.limited_allocation`` replaces ``allocation``;
- rotor dynamics: the ``rotors`` block between the (delayed) command and the plant; the
  laws' applied wrench ``w_applied`` (INDI's synchronised filter, the NDO / MBO / ESO
  residuals) is ``F u`` of the rotor-speed feedback: the rotor state at t_k
  (``"measured"``), a nominal rotor model run in the controller on the commands the
  rotors receive (``"modelled"``, block ``rotor_model``), or the command of the last
  step ``u_k-1`` (``"commanded"``, block ``command_memory``: the paper's assumption);
- specific-force IMU: the accelerometer reads the body-frame ``f`` and ``acc_world``
  turns it into the world acceleration ``a = R f - g e3`` with the fed-back attitude
  ``R`` of step k (S5 state feedback): every law reads ``acc_meas`` as before, so the
  NDO residual and INDI's increment are written for the specific force through this
  one conversion;
- latency: whole-sample delay lines on the IMU outputs (before the conversion, so the
  delayed ``f`` is converted with the current attitude) and on the rotor commands
  (between the allocation and the rotors); 0 samples adds no block. Under IMU latency
  with ``Latency.wrench_feedback == "matched"`` (the default) the applied wrench passes
  a delay line of the same samples (``wrench_delay``, last of the vehicle blocks): the
  laws that read the IMU read its output as ``w_applied``, so their increment compares
  samples of one instant; the laws that read the true state read the undelayed one.

Their blocks sit after the shared blocks and before the controller's, so their states
follow the plant's in the loop state.
"""

from __future__ import annotations

import functools
from typing import Callable

from indindo.blocks._lazy import control as ct
import numpy as np

from indindo.blocks.allocation import allocation, allocation_inverse, allocation_matrix, matvec
from indindo.blocks.estimation import (ESTIMATOR_STATES, StateEstimation,
                                       estimator_initial_state, layout_size, pose_sensor,
                                       pose_sensor_initial_state, pose_sensor_states,
                                       state_estimator)
from indindo.blocks._jit import kernel
from indindo.blocks.filters import filter_pole, low_pass_step
from indindo.blocks.parameters import Case, Settings
from indindo.blocks.plant import (PLANT_STATES, RigidBody, initial_state, plant,
                                  plant_initial_state, translational_acceleration)
from indindo.blocks.references import initial_motion, reference_block
from indindo.blocks.rotors import BoxAllocator, limited_allocation, rotor_speed, rotors
from indindo.blocks.sensors import (imu, specific_force_imu, specific_force_measure,
                                    world_acceleration)
from indindo.blocks.signals import signals, vec
from indindo.blocks.tracking import tracking, tracking_error
from indindo.blocks.vehicle import RotorDynamics, delay_line

from . import registry
from .controllers import PAPER_CONTROLLERS  # importing it registers the built-in laws
from .fast.layout import (EXO_D_EXT, EXO_D_EXT_END, EXO_N_ACC, EXO_N_ACC_END, EXO_N_GYRO,
                          EXO_N_GYRO_END, EXO_V_WIND, EXO_V_WIND_END, EXOGENOUS, N_EXO, X_OMEGA,
                          X_OMEGA_END, X_R, X_R_END)
from .registry import COMMON_OUTPUTS, SHARED_SIGNALS, Block, Controller

__all__ = ["CONTROLLERS", "EXOGENOUS_INPUTS", "fed_back_names", "INDI_OUTPUTS", "NDO_OUTPUTS",
           "REALISATION_SAMPLES", "VEHICLE_BLOCKS", "build_chain", "chain_initialisers",
           "first_sample_constants", "first_sample_rows", "first_sample_signals",
           "first_samples", "loop_blocks", "loop_initial_state", "loop_outputs",
           "make_indi_loop", "make_loop", "make_ndi_ndo_loop", "shared_sources",
           "vehicle_blocks"]

#: the paper's pair (``registry.keys()`` lists every registered law)
CONTROLLERS = PAPER_CONTROLLERS
EXOGENOUS_INPUTS = signals(*EXOGENOUS.slots)


def loop_outputs(controller: str) -> tuple[tuple[str, int], ...]:
    """``(name, size)`` of every output of ``controller``'s loop, in order."""
    return COMMON_OUTPUTS + registry.get(controller).outputs


INDI_OUTPUTS = loop_outputs("indi")
NDO_OUTPUTS = loop_outputs("ndi_ndo")


def _shared_blocks(settings: Settings, case: Case) -> list[Block]:
    """The shared part of every loop, declared (``registry.Block``): the plant (its states
    ``PLANT_STATES``), reference, IMU, outer loop and allocation (static)."""
    Ts = settings.sample_time
    body = RigidBody.from_case(settings.platform, case, settings.options)
    vehicle = settings.vehicle
    effectiveness = (vehicle.plant_effectiveness(settings.platform)
                     if vehicle.changes_effectiveness else None)
    return [
        Block("plant", len(PLANT_STATES), plant, settings.platform, body, Ts,
              effectiveness=effectiveness),
        Block("reference", 0, reference_block, settings, Ts),
        Block("imu", 0, specific_force_imu, case.sensor, settings.platform.gravity, Ts)
        if vehicle.specific_force else Block("imu", 0, imu, case.sensor, Ts),
        Block("tracking", 0, tracking, settings.gains, Ts),
        Block("allocation", 0, allocation, settings.platform, Ts)
        if vehicle.rotor_limits is None
        else Block("allocation", 0, limited_allocation, settings.platform,
                   vehicle.rotor_limits, Ts),
    ]


def _fed_back_rate(settings: Settings) -> str:
    # state feedback: true Omega (S5) unless the option feeds the gyro to the outer loop
    return "Omega_meas" if settings.options.noisy_state_feedback else "Omega"


#: the estimator's outputs that stand for the fed-back state under state estimation
_ESTIMATES = {"p_fb": "p_hat", "v_fb": "v_hat", "R_fb": "R_hat", "Omega_fb": "Omega_hat"}


def fed_back_names(settings: Settings) -> dict[str, str]:
    """The signal of ``shared_sources`` each fed-back signal (``registry.FED_BACK_SIGNALS``)
    is under ``settings``: the true state, the rate the gyro with ``noisy_state_feedback``
    (S5); under state estimation the estimator's outputs (S19.5)."""
    if settings.vehicle.state_estimation is not None:
        return dict(_ESTIMATES)
    return {"p_fb": "p", "v_fb": "v", "R_fb": "R", "Omega_fb": _fed_back_rate(settings)}


def shared_sources(settings: Settings, entry: Controller | None = None) -> dict[str, str]:
    """Where each shared signal comes from in a loop under ``settings`` (S16 options), for
    the law ``entry``: under matched IMU latency a law that reads the IMU
    (``Controller.reads_imu``) reads the delayed applied wrench (``wrench_delay``);
    ``entry`` None gives the shared signals every law reads alike (the applied wrench
    undelayed)."""
    sources = dict(_SHARED_SOURCES)
    vehicle = settings.vehicle
    delayed = vehicle.latency.imu_samples > 0
    if vehicle.specific_force:
        sources["acc_meas"] = "acc_world.acc_meas"
    elif delayed:
        sources["acc_meas"] = "imu_acc_delay.y"
    if delayed:
        sources["Omega_meas"] = "imu_gyro_delay.y"
    if vehicle.rotor_dynamics is not None or vehicle.changes_effectiveness:
        sources["w_applied"] = "applied_wrench.w"
    if _reads_delayed_wrench(settings, entry):
        sources["w_applied"] = "wrench_delay.y"
    if vehicle.state_estimation is not None:
        sources.update({name: f"estimator.{name}" for name in _ESTIMATES.values()})
        sources.update(e_p="tracking_error.e_p", e_R="tracking_error.e_R")
    return sources


def _reads_delayed_wrench(settings: Settings, entry: Controller | None) -> bool:
    """True when ``entry`` reads the applied wrench through ``wrench_delay`` (S16.4)."""
    return (entry is not None and entry.reads_imu
            and settings.vehicle.latency.wrench_samples > 0)


def _reference_connections(block: str) -> list[list[str]]:
    return [[f"{block}.{name}", f"reference.{name}"]
            for name in ("p_r", "v_r", "a_r", "R_r", "Omega_r", "Omega_r_dot")]


def _shared_connections(settings: Settings) -> list[list[str]]:
    sources, fed_back = shared_sources(settings), fed_back_names(settings)
    connections = [["imu.acc", "plant.acc"], ["imu.Omega", "plant.Omega"]]
    connections += [[f"tracking.{name}", sources[fed_back[f"{name}_fb"]]]
                    for name in ("p", "v", "R", "Omega")]
    connections += _reference_connections("tracking")
    if settings.vehicle.specific_force:
        connections.append(["imu.R", "plant.R"])
    return connections


# ---------------------------------------------------------------- vehicle blocks (S16)
def _acc_world(gravity: float, sample_time: float, *,
               name: str = "acc_world") -> ct.NonlinearIOSystem:
    """Static block ``acc_meas = R f_meas - g e3`` (``sensors.world_acceleration``)."""
    g = float(gravity)

    def output(t, x, u, params):
        return np.array(world_acceleration(np.asarray(u[3:12], dtype=float), u[0], u[1], u[2],
                                           g), dtype=float)

    return ct.nlsys(None, output, name=name, dt=sample_time,
                    inputs=signals(("f_meas", 3), ("R", 9)), outputs=vec("acc_meas", 3))


def _applied_wrench(platform, sample_time: float, *,
                    name: str = "applied_wrench") -> ct.NonlinearIOSystem:
    """Static block ``w = F u``: the laws' applied wrench from the rotor-speed feedback."""
    F = allocation_matrix(platform)

    def output(t, x, u, params):
        w = np.empty(6)
        matvec(F, np.asarray(u, dtype=float), w)
        return w

    return ct.nlsys(None, output, name=name, dt=sample_time,
                    inputs=vec("u", F.shape[1]), outputs=vec("w", 6))


def _tile(name: str, d: int):
    return lambda s, _: np.tile(s[name], d)


def _rotor_speeds(s, _):
    omega = np.empty(s["u_hover"].size)
    rotor_speed(s["u_hover"], omega)
    return omega


def vehicle_blocks(settings: Settings):
    """The blocks the vehicle options add to the shared part of every loop (S16).

    Returns
    -------
    blocks : list of ``(block, init)``, ``block`` a ``registry.Block`` (declared: its name
        and number of states; ``block.build()`` the python-control system),
        ``init(samples, settings)`` the block's initial state from ``first_samples``
        (None for a static block); in loop-state order.
    connections : ``[input, source]`` pairs, the plant's input ``u`` included.
    ignored : outputs nothing reads (the rotor model's mean input, say).
    """
    vehicle, Ts = settings.vehicle, settings.sample_time
    d_imu, d_cmd = vehicle.latency.imu_samples, vehicle.latency.command_samples
    n_u = int(settings.platform.n_rotors)
    blocks, connections, ignored = [], [], []
    raw_acc = "imu.f_meas" if vehicle.specific_force else "imu.acc_meas"
    if d_imu:
        blocks += [(Block("imu_acc_delay", 3 * d_imu, delay_line, d_imu, 3, Ts),
                    _tile("imu_acc0", d_imu)),
                   (Block("imu_gyro_delay", 3 * d_imu, delay_line, d_imu, 3, Ts),
                    _tile("omega_meas0", d_imu))]
        connections += [["imu_acc_delay.x", raw_acc], ["imu_gyro_delay.x", "imu.Omega_meas"]]
        raw_acc = "imu_acc_delay.y"
    estimation = vehicle.state_estimation
    if vehicle.specific_force:
        # the conversion with the attitude the laws feed back: under state estimation the
        # estimate of step k (the estimator's attitude part does not read acc_meas)
        blocks.append((Block("acc_world", 0, _acc_world, settings.platform.gravity, Ts), None))
        connections += [["acc_world.f_meas", raw_acc],
                        ["acc_world.R", "plant.R" if estimation is None else "estimator.R_hat"]]
    command = "allocation.u"
    if d_cmd:
        blocks.append((Block("command_delay", n_u * d_cmd, delay_line, d_cmd, n_u, Ts),
                       _tile("u_hover", d_cmd)))
        connections.append(["command_delay.x", command])
        command = "command_delay.y"
    dynamics = vehicle.rotor_dynamics
    if dynamics is not None:
        _rotor_blocks(settings, dynamics, command, blocks, connections, ignored)
    elif vehicle.changes_effectiveness:
        _nominal_wrench_blocks(settings, command, blocks, connections, ignored)
    else:
        connections.append(["plant.u", command])
    d_wrench = vehicle.latency.wrench_samples
    if d_wrench:
        # matched IMU latency: the applied wrench through a delay line like the IMU's; the
        # laws that read the IMU read its output (shared_sources), the others ignore it
        blocks.append((Block("wrench_delay", 6 * d_wrench, delay_line, d_wrench, 6, Ts),
                       _tile("w_hover", d_wrench)))
        connections.append(["wrench_delay.x", shared_sources(settings)["w_applied"]])
    if estimation is not None:
        acc = "acc_world.acc_meas" if vehicle.specific_force else raw_acc
        gyro = "imu_gyro_delay.y" if d_imu else "imu.Omega_meas"
        _estimation_blocks(settings, estimation, acc, gyro, blocks, connections, ignored)
    return blocks, connections, ignored


def _estimation_blocks(settings: Settings, estimation: StateEstimation, acc: str, gyro: str,
                       blocks: list, connections: list, ignored: list) -> None:
    """The state-estimation part of ``vehicle_blocks`` (S19.5): the pose sensor on the true
    pose, the estimator on the IMU the laws read (``acc``, ``gyro``) and the pose samples,
    and the true tracking errors of the loop's outputs (``tracking_error``); the outer loop
    and the laws read the estimate (``fed_back_names``)."""
    Ts = settings.sample_time
    blocks += [
        (Block("pose_sensor", layout_size(pose_sensor_states(estimation.sensor, Ts)),
               pose_sensor, estimation.sensor, Ts),
         lambda s, _: pose_sensor_initial_state(estimation.sensor, Ts, s["x0"][0:3],
                                                s["x0"][6:15])),
        (Block("estimator", layout_size(ESTIMATOR_STATES), state_estimator, estimation, Ts),
         lambda s, _: estimator_initial_state(s["x0"][0:3], s["x0"][3:6], s["x0"][6:15],
                                              s["omega_meas0"], estimation.position)),
        (Block("tracking_error", 0, tracking_error, Ts), None),
    ]
    connections += [["pose_sensor.p", "plant.p"], ["pose_sensor.R", "plant.R"],
                    ["estimator.acc_meas", acc], ["estimator.Omega_meas", gyro],
                    ["estimator.p_meas", "pose_sensor.p_meas"],
                    ["estimator.R_meas", "pose_sensor.R_meas"],
                    ["estimator.pose_fresh", "pose_sensor.pose_fresh"],
                    ["tracking_error.p", "plant.p"], ["tracking_error.R", "plant.R"]]
    connections += _reference_connections("tracking_error")
    ignored += ["tracking.e_p", "tracking.e_R"]  # the estimate's errors: the loop's are true


def _nominal_wrench_blocks(settings: Settings, command: str, blocks: list,
                           connections: list, ignored: list) -> None:
    """The part of ``vehicle_blocks`` for an option that changes the plant's control
    effectiveness without rotor dynamics (S16.11): the plant feels its true effectiveness
    times the command, the laws read the nominal ``F u_k-1`` of the command it received
    (``command_memory``, ``applied_wrench``), as without the option."""
    Ts, n_u = settings.sample_time, int(settings.platform.n_rotors)
    blocks += [(Block("command_memory", n_u, delay_line, 1, n_u, Ts), _tile("u_hover", 1)),
               (Block("applied_wrench", 0, _applied_wrench, settings.platform, Ts), None)]
    connections += [["plant.u", command], ["command_memory.x", command],
                    ["applied_wrench.u", "command_memory.y"]]
    ignored.append("plant.w_applied")  # the true wrench: the laws read the nominal one


def _rotor_blocks(settings: Settings, dynamics: RotorDynamics, command: str, blocks: list,
                  connections: list, ignored: list) -> None:
    """The rotor-dynamics part of ``vehicle_blocks``: the rotors, the rotor-speed feedback
    and the applied wrench ``F u`` the laws read."""
    Ts, n_u = settings.sample_time, int(settings.platform.n_rotors)
    blocks.append((Block("rotors", n_u, rotors, dynamics, n_u, Ts), _rotor_speeds))
    connections += [["rotors.u_cmd", command], ["plant.u", "rotors.u"]]
    ignored.append("plant.w_applied")  # the laws read the rotor-speed feedback's F u
    if dynamics.feedback == "measured":
        feedback = "rotors.u_rotor"
    else:
        ignored.append("rotors.u_rotor")
    if dynamics.feedback == "modelled":
        model = RotorDynamics(time_constant=dynamics.model_time_constant)
        blocks.append((Block("rotor_model", n_u, rotors, model, n_u, Ts), _rotor_speeds))
        connections.append(["rotor_model.u_cmd", command])
        ignored.append("rotor_model.u")
        feedback = "rotor_model.u_rotor"
    elif dynamics.feedback == "commanded":
        blocks.append((Block("command_memory", n_u, delay_line, 1, n_u, Ts),
                       _tile("u_hover", 1)))
        connections.append(["command_memory.x", "allocation.u"])
        feedback = "command_memory.y"
    blocks.append((Block("applied_wrench", 0, _applied_wrench, settings.platform, Ts), None))
    connections.append(["applied_wrench.u", feedback])


def _shared_inputs(settings: Settings) -> list:
    """Where the loop's exogenous inputs go (``EXOGENOUS_INPUTS``): the pose noise to the pose
    sensor under state estimation, else nowhere (its six inputs are unused)."""
    pose = ("pose_sensor.n_pose" if settings.vehicle.state_estimation is not None
            else [[]] * EXOGENOUS.size("n_pose"))
    return (["plant.v_wind", "plant.d_ext", "imu.n_acc", "imu.n_gyro"]
            + ([pose] if isinstance(pose, str) else pose))


#: where each shared signal comes from inside a loop
_SHARED_SOURCES = {
    "p": "plant.p", "v": "plant.v", "R": "plant.R", "Omega": "plant.Omega",
    "e_p": "tracking.e_p", "e_R": "tracking.e_R", "nu": "tracking.nu",
    "u": "allocation.u", "w_applied": "plant.w_applied", "acc_meas": "imu.acc_meas",
    "Omega_meas": "imu.Omega_meas",
}


def _outlist(spec: dict, outputs) -> tuple[list[str], list[str]]:
    outlist, names = [], []
    for base, n in outputs:
        source = spec[base]
        outlist += source if isinstance(source, list) else [source]
        names += vec(base, n)
    return outlist, names


def build_chain(entry: Controller, settings: Settings, case: Case,
                shared: Callable[[str], str], *, prefix: str = ""):
    """The blocks of ``entry`` wired to the shared signals, ready for ``ct.interconnect``.

    Parameters
    ----------
    entry : the registered controller.
    settings, case : as for ``make_loop``.
    shared : maps a shared signal's name (``SHARED_SIGNALS``, the fed-back ones already
        resolved by ``fed_back_names``: ``"Omega_fb"`` to ``"Omega"`` or ``"Omega_meas"``,
        say) to its source in the diagram.
    prefix : prepended to every block name (shadow chains).

    Returns
    -------
    blocks : list of the (renamed) blocks.   connections : ``[input, source]`` pairs.
    sources : ``{output: source(s)}`` of the controller's outputs and of ``"w"``.
    inits : ``{block name: init}`` of the blocks with states.
    """
    chain = _checked_chain(entry, settings, case)
    names = {part.name for part in chain.parts}
    known = {n for n, _ in SHARED_SIGNALS}
    fed_back = fed_back_names(settings)

    def source(spec: str) -> str:
        block, dot, _ = spec.partition(".")
        if dot:
            if block not in names:
                raise ValueError(f"controller {entry.key!r}: source {spec!r} names no block "
                                 f"of its chain")
            return prefix + spec
        base, bracket, rest = spec.partition("[")
        if base not in known:
            raise ValueError(f"controller {entry.key!r}: {spec!r} is not a shared signal; "
                             f"known: {', '.join(sorted(known))}")
        return shared(fed_back.get(base, base)) + bracket + rest

    blocks, connections, inits = [], [], {}
    for part in chain.parts:
        system = part.build()
        system = system if not prefix else system.copy(name=prefix + system.name)
        blocks.append(system)
        for inp, src in part.inputs.items():
            connections.append([f"{system.name}.{inp}", source(src)])
        if part.nstates:
            inits[system.name] = part.init
    sources = {"w": source(chain.wrench)}
    for base, _ in entry.outputs:
        src = chain.outputs[base]
        sources[base] = [source(s) for s in src] if isinstance(src, list) else source(src)
    return blocks, connections, sources, inits


def _checked_chain(entry: Controller, settings: Settings, case: Case):
    """``entry.chain(settings, case)``, its block names unique and every block with states
    initialised (nothing built)."""
    chain = entry.chain(settings, case)
    if len({part.name for part in chain.parts}) != len(chain.parts):
        raise ValueError(f"block names of controller {entry.key!r} must be unique")
    for part in chain.parts:
        if part.nstates and part.init is None:
            raise ValueError(f"block {part.name!r} of controller {entry.key!r} has states "
                             f"but no init")
    return chain


def chain_initialisers(entry: Controller, settings: Settings, case: Case) -> dict:
    """``{block name: init}`` of the blocks with states of ``entry``'s chain, in order,
    from the chain's declarations (no python-control system is built)."""
    return {part.name: part.init for part in _checked_chain(entry, settings, case).parts
            if part.nstates}


def loop_blocks(entry: Controller, settings: Settings, case: Case) -> tuple:
    """The blocks of ``make_loop(entry.key, settings, case)`` as declared, in the order of
    the loop's ``syslist``: the shared blocks, the vehicle blocks (``vehicle_blocks``),
    then the controller's chain.

    Each has the ``name`` and ``nstates`` of its python-control system (a
    ``registry.Block``, or a chain's system built already); nothing is built, so the
    loop's state layout, which python-control lays out block after block in this order,
    is read off without python-control (``diagrams.fast.state``).
    """
    chain = _checked_chain(entry, settings, case)
    vehicle = tuple(block for block, _ in vehicle_blocks(settings)[0])
    return (tuple(_shared_blocks(settings, case)) + vehicle
            + tuple(part.system for part in chain.parts))


def make_loop(controller: str, settings: Settings, case: Case, *,
              name: str | None = None) -> ct.InterconnectedSystem:
    """The closed loop of a registered controller as one python-control system.

    Parameters
    ----------
    controller : a key of the registry (``registry.keys()``), e.g. ``"indi"``.
    settings, case : the model settings and the scenario (true plant, sensors).
    name : the system's name (default ``"<controller>_loop"``).

    Returns
    -------
    ct.InterconnectedSystem
        Inputs ``EXOGENOUS_INPUTS``; outputs ``loop_outputs(controller)``; the states of
        the shared blocks (the plant) first, then the vehicle blocks of the S16 options
        (``vehicle_blocks``), then the controller's blocks in order.
    """
    entry = registry.get(controller)
    shared = shared_sources(settings, entry)
    blocks, connections, sources, _ = build_chain(entry, settings, case, shared.__getitem__)
    vehicle, vehicle_connections, ignored = vehicle_blocks(settings)
    if settings.vehicle.latency.wrench_samples and not entry.reads_imu:
        ignored = ignored + ["wrench_delay.y"]  # the law reads the true state, undelayed
    connections = (_shared_connections(settings) + vehicle_connections + connections
                   + [["allocation.w", sources["w"]]])
    outlist, names = _outlist(dict(shared, **sources), loop_outputs(controller))
    systems = [b.build() for b in _shared_blocks(settings, case)] + [b.build() for b, _ in vehicle]
    return ct.interconnect(systems + blocks,
                           connections=connections, inplist=_shared_inputs(settings),
                           outlist=outlist,
                           inputs=EXOGENOUS_INPUTS, outputs=names, dt=settings.sample_time,
                           name=name or f"{controller}_loop", check_unused=True,
                           ignore_outputs=ignored or None)


def make_indi_loop(settings: Settings, case: Case, *,
                   name: str = "indi_loop") -> ct.InterconnectedSystem:
    """The INDI closed loop (S8) as one python-control system.

    With ``settings.options.synchronize`` the applied wrench passes through the same
    low-pass filters as the measurement (``w_f``); without, ``w_f = w_k-1``.
    """
    return make_loop("indi", settings, case, name=name)


def make_ndi_ndo_loop(settings: Settings, case: Case, *,
                      name: str = "ndi_ndo_loop") -> ct.InterconnectedSystem:
    """The NDI + NDO closed loop (S9) as one python-control system."""
    return make_loop("ndi_ndo", settings, case, name=name)


def first_samples(settings: Settings, case: Case, v_wind_0, n_acc_0, n_gyro_0,
                  d_ext_0=None, constants: dict | None = None) -> dict:
    """Signals at k = 0 that initialise the filter states (S6, S10, S16).

    The true acceleration at t_0 is the one under ``w_-1 = w_hover`` and
    ``v_wind,-1 = v_wind,0``. ``imu_acc0`` is the accelerometer's own output (the
    body-frame specific force with that option), ``acc_meas0`` what the laws read at
    k = 0 (its world-frame acceleration; the IMU delay lines start full of the first
    sample); ``u_hover`` the allocation of ``w_hover`` (under the limits when set).
    ``constants`` is ``first_sample_constants(settings, case)`` when the caller has it
    (the realisations of a case share it).
    """
    exo_0 = np.zeros((1, N_EXO))
    exo_0[0, EXOGENOUS.slice("v_wind")] = v_wind_0
    exo_0[0, EXOGENOUS.slice("n_acc")] = n_acc_0
    exo_0[0, EXOGENOUS.slice("n_gyro")] = n_gyro_0
    if d_ext_0 is not None:
        exo_0[0, EXOGENOUS.slice("d_ext")] = d_ext_0
    rows = first_sample_rows(settings, case, exo_0, constants)
    return {name: value[0] if name in REALISATION_SAMPLES else value.copy()
            for name, value in rows.items()}


#: the first samples that differ between the realisations of a case (the others are the
#: case's constants, ``first_sample_constants``)
REALISATION_SAMPLES = ("v_wind0", "d_ext0", "acc_meas0", "omega_meas0", "omega_f0",
                       "imu_acc0")


def first_sample_rows(settings: Settings, case: Case, exo_0: np.ndarray,
                      constants: dict | None = None) -> dict:
    """``first_samples`` of m realisations of ``case`` at once, from their first exogenous
    samples ``exo_0`` (m, N_EXO: wind 0-2, external wrench 3-8, noise 9-14 and 15-20, the
    fast engine's layout): each of ``REALISATION_SAMPLES`` an (m, n) array, row r that of
    realisation r; ``x0``, ``w_hover`` and ``u_hover`` the case's, one (n,) array each
    (shared, not copied).
    """
    k = first_sample_constants(settings, case) if constants is None else constants
    m = exo_0.shape[0]
    out = {name: np.empty((m, 6 if name == "d_ext0" else 3)) for name in REALISATION_SAMPLES}
    out["v_wind0"][:] = exo_0[:, EXOGENOUS.slice("v_wind")]
    out["d_ext0"][:] = exo_0[:, EXOGENOUS.slice("d_ext")]
    first_sample_signals(k["x0"], k["w_hover"], np.ascontiguousarray(exo_0, dtype=float),
                         k["mass"], k["drag"], k["gravity"], float(case.sensor.bias_acc),
                         float(case.sensor.bias_gyro), k["phi_rot"],
                         bool(settings.vehicle.specific_force), out["acc_meas0"],
                         out["omega_meas0"], out["omega_f0"], out["imu_acc0"], np.empty(3))
    return dict(out, x0=k["x0"], w_hover=k["w_hover"], u_hover=k["u_hover"])


@kernel
def first_sample_signals(x0, w_hover, exo_0, mass, drag, gravity, bias_acc, bias_gyro,
                         phi_rot, specific_force, acc_meas0, omega_meas0, omega_f0, imu_acc0,
                         acc0):
    """The first samples of each realisation r that depend on its wind and noise
    ``exo_0[r]`` (``first_sample_rows``), into row r of the four (m, 3) outputs.

    ``acc0``, the true acceleration under ``w_hover`` and the first wind (S6); the ideal
    IMU adds bias and noise to it and to the rate (S5), the specific-force IMU measures it
    in the body frame (S16), which ``acc_meas0`` turns back into the world frame;
    ``omega_f0`` is the rotational filter's first step from the first rate (S6). ``acc0``
    (3,) is scratch.
    """
    for r in range(exo_0.shape[0]):
        e = exo_0[r]
        translational_acceleration(x0, w_hover[0:3], e[EXO_V_WIND:EXO_V_WIND_END],
                                   e[EXO_D_EXT:EXO_D_EXT_END], mass, drag, gravity, acc0)
        if specific_force:
            specific_force_measure(acc0, x0[X_R:X_R_END], x0[X_OMEGA:X_OMEGA_END],
                                   e[EXO_N_ACC:EXO_N_ACC_END], e[EXO_N_GYRO:EXO_N_GYRO_END],
                                   bias_acc, bias_gyro, gravity, imu_acc0[r], omega_meas0[r])
            a0, a1, a2 = world_acceleration(x0[X_R:X_R_END], imu_acc0[r, 0], imu_acc0[r, 1],
                                            imu_acc0[r, 2], gravity)
            acc_meas0[r, 0], acc_meas0[r, 1], acc_meas0[r, 2] = a0, a1, a2
        else:
            for i in range(3):
                acc_meas0[r, i] = acc0[i] + bias_acc + e[EXO_N_ACC + i]
                omega_meas0[r, i] = x0[X_OMEGA + i] + bias_gyro + e[EXO_N_GYRO + i]
                imu_acc0[r, i] = acc_meas0[r, i]
        low_pass_step(omega_meas0[r], omega_meas0[r], phi_rot, omega_f0[r])


def first_sample_constants(settings: Settings, case: Case) -> dict:
    """What ``first_samples`` reads of a case, the same for all its realisations: the
    body's mass, drag and gravity, ``x_0``, ``w_hover``, ``u_hover``, the rotational
    filter's pole."""
    body = RigidBody.from_case(settings.platform, case, settings.options)
    return dict(mass=float(body.mass), drag=float(body.drag), gravity=float(body.gravity),
                x0=initial_state(*initial_motion(settings)),
                w_hover=settings.platform.hover_wrench,
                u_hover=_hover_input(settings.platform, settings.vehicle.rotor_limits),
                phi_rot=filter_pole(settings.filters.rotational_cutoff_hz,
                                    settings.sample_time))


@functools.lru_cache(maxsize=64)
def _hover_input(platform, rotor_limits) -> np.ndarray:
    """``u_hover``, the allocation of ``w_hover`` (under the limits when set), once per
    platform and limits."""
    w_hover = platform.hover_wrench
    F = allocation_matrix(platform)
    u_hover = np.empty(F.shape[1])
    if rotor_limits is not None:
        BoxAllocator(platform, rotor_limits).allocate(w_hover, u_hover)
    else:
        matvec(allocation_inverse(F), w_hover, u_hover)
    return u_hover


_SHARED_BLOCKS = {"plant", "reference", "imu", "tracking", "allocation"}
#: blocks the vehicle options may add (``vehicle_blocks``)
VEHICLE_BLOCKS = ("imu_acc_delay", "imu_gyro_delay", "acc_world", "command_delay", "rotors",
                  "rotor_model", "command_memory", "applied_wrench", "wrench_delay",
                  "pose_sensor", "estimator", "tracking_error")


def _controller_of(loop: ct.InterconnectedSystem, settings: Settings, case: Case) -> str:
    """The registered controller whose chain makes up the loop's other blocks."""
    key = loop.name[:-len("_loop")] if loop.name.endswith("_loop") else loop.name
    if key in registry.keys():
        return key
    blocks = {b.name for b in loop.syslist} - _SHARED_BLOCKS - set(VEHICLE_BLOCKS)
    for entry in registry.entries():
        if {p.name for p in entry.chain(settings, case).parts} == blocks:
            return entry.key
    raise ValueError(f"loop {loop.name!r} is not the loop of a registered controller; "
                     f"known: {', '.join(registry.keys())}")


def loop_initial_state(loop: ct.InterconnectedSystem, settings: Settings, case: Case,
                       v_wind_0, n_acc_0, n_gyro_0, d_ext_0=None, *,
                       controller: str | None = None) -> np.ndarray:
    """Initial state of a loop built by ``make_loop``, block by block (S6, S10).

    The first samples of the exogenous inputs set the filters' initial states; each
    controller block starts from its ``Part.init``. ``controller`` defaults to the one
    the loop's name (``"<controller>_loop"``) says.
    """
    key = controller or _controller_of(loop, settings, case)
    s = first_samples(settings, case, v_wind_0, n_acc_0, n_gyro_0, d_ext_0)
    inits = chain_initialisers(registry.get(key), settings, case)
    inits = dict(inits, **{b.name: init for b, init in vehicle_blocks(settings)[0]
                           if b.nstates})
    parts = []
    for block in loop.syslist:
        if not block.nstates:
            continue
        if block.name == "plant":
            x = plant_initial_state(s["x0"], s["w_hover"], s["v_wind0"], s["d_ext0"])
        elif block.name in inits:
            x = inits[block.name](s, settings)
        else:
            raise ValueError(f"block {block.name!r} of loop {loop.name!r} is neither the plant "
                             f"nor a block of controller {key!r}")
        parts.append(np.asarray(x, dtype=float).reshape(block.nstates))
    return np.concatenate(parts)
