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
"""

from __future__ import annotations

from typing import Callable

import control as ct
import numpy as np

from indindo.blocks.allocation import allocation
from indindo.blocks.filters import filter_pole, low_pass_step
from indindo.blocks.parameters import Case, Settings
from indindo.blocks.plant import (RigidBody, initial_state, plant, plant_initial_state,
                                  translational_acceleration)
from indindo.blocks.reference import reference
from indindo.blocks.sensors import imu
from indindo.blocks.signals import signals, vec
from indindo.blocks.tracking import tracking

from . import registry
from .controllers import PAPER_CONTROLLERS  # importing it registers the built-in laws
from .registry import COMMON_OUTPUTS, SHARED_SIGNALS, Controller

#: the paper's pair (``registry.keys()`` lists every registered law)
CONTROLLERS = PAPER_CONTROLLERS
EXOGENOUS_INPUTS = signals(("v_wind", 3), ("d_ext", 6), ("n_acc", 3), ("n_gyro", 3))


def loop_outputs(controller: str) -> tuple[tuple[str, int], ...]:
    """``(name, size)`` of every output of ``controller``'s loop, in order."""
    return COMMON_OUTPUTS + registry.get(controller).outputs


INDI_OUTPUTS = loop_outputs("indi")
NDO_OUTPUTS = loop_outputs("ndi_ndo")


def _shared_blocks(settings: Settings, case: Case) -> list[ct.NonlinearIOSystem]:
    Ts = settings.sample_time
    body = RigidBody.from_case(settings.platform, case, settings.options)
    return [
        plant(settings.platform, body, Ts),
        reference(settings.reference, Ts),
        imu(case.sensor, Ts),
        tracking(settings.gains, Ts),
        allocation(settings.platform, Ts),
    ]


def _fed_back_rate(settings: Settings) -> str:
    # state feedback: true Omega (S5) unless the option feeds the gyro to the outer loop
    return "Omega_meas" if settings.options.noisy_state_feedback else "Omega"


def _shared_connections(settings: Settings) -> list[list[str]]:
    return [
        ["imu.acc", "plant.acc"], ["imu.Omega", "plant.Omega"],
        ["tracking.p", "plant.p"], ["tracking.v", "plant.v"], ["tracking.R", "plant.R"],
        ["tracking.Omega", _SHARED_SOURCES[_fed_back_rate(settings)]],
        ["tracking.p_r", "reference.p_r"], ["tracking.v_r", "reference.v_r"],
        ["tracking.a_r", "reference.a_r"], ["tracking.R_r", "reference.R_r"],
        ["tracking.Omega_r", "reference.Omega_r"],
        ["tracking.Omega_r_dot", "reference.Omega_r_dot"],
        ["plant.u", "allocation.u"],
    ]


_SHARED_INPUTS = ["plant.v_wind", "plant.d_ext", "imu.n_acc", "imu.n_gyro"]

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
    shared : maps a shared signal's name (``SHARED_SIGNALS``, ``"Omega_fb"`` already
        resolved to ``"Omega"`` or ``"Omega_meas"``) to its source in the diagram.
    prefix : prepended to every block name (shadow chains).

    Returns
    -------
    blocks : list of the (renamed) blocks.   connections : ``[input, source]`` pairs.
    sources : ``{output: source(s)}`` of the controller's outputs and of ``"w"``.
    inits : ``{block name: init}`` of the blocks with states.
    """
    chain = entry.chain(settings, case)
    names = {part.system.name for part in chain.parts}
    if len(names) != len(chain.parts):
        raise ValueError(f"block names of controller {entry.key!r} must be unique")
    known = {n for n, _ in SHARED_SIGNALS}
    omega_fb = _fed_back_rate(settings)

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
        base = omega_fb if base == "Omega_fb" else base
        return shared(base) + bracket + rest

    blocks, connections, inits = [], [], {}
    for part in chain.parts:
        system = part.system if not prefix else part.system.copy(name=prefix + part.system.name)
        blocks.append(system)
        for inp, src in part.inputs.items():
            connections.append([f"{system.name}.{inp}", source(src)])
        if system.nstates:
            if part.init is None:
                raise ValueError(f"block {system.name!r} of controller {entry.key!r} has "
                                 f"states but no init")
            inits[system.name] = part.init
    sources = {"w": source(chain.wrench)}
    for base, _ in entry.outputs:
        src = chain.outputs[base]
        sources[base] = [source(s) for s in src] if isinstance(src, list) else source(src)
    return blocks, connections, sources, inits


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
        the shared blocks (the plant) first, then the controller's blocks in order.
    """
    entry = registry.get(controller)
    blocks, connections, sources, _ = build_chain(entry, settings, case,
                                                  _SHARED_SOURCES.__getitem__)
    connections = _shared_connections(settings) + connections + [["allocation.w", sources["w"]]]
    outlist, names = _outlist(dict(_SHARED_SOURCES, **sources), loop_outputs(controller))
    return ct.interconnect(_shared_blocks(settings, case) + blocks, connections=connections,
                           inplist=_SHARED_INPUTS, outlist=outlist, inputs=EXOGENOUS_INPUTS,
                           outputs=names, dt=settings.sample_time,
                           name=name or f"{controller}_loop", check_unused=True)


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
                  d_ext_0=None) -> dict:
    """Signals at k = 0 that initialise the filter states (S6, S10).

    The true acceleration at t_0 is the one under ``w_-1 = w_hover`` and
    ``v_wind,-1 = v_wind,0``.
    """
    body = RigidBody.from_case(settings.platform, case, settings.options)
    mass, _, _, drag, _, g = body.arrays()
    x0 = initial_state(settings.initial_position)
    w_hover = settings.platform.hover_wrench
    d_ext_0 = np.zeros(6) if d_ext_0 is None else np.asarray(d_ext_0, dtype=float)
    acc0 = np.empty(3)
    translational_acceleration(x0, w_hover[:3], np.asarray(v_wind_0, float), d_ext_0, mass, drag,
                               g, acc0)
    acc_meas0 = acc0 + case.sensor.bias_acc + np.asarray(n_acc_0, float)
    omega_meas0 = x0[15:18] + case.sensor.bias_gyro + np.asarray(n_gyro_0, float)
    omega_f0 = np.empty(3)
    phi_rot = filter_pole(settings.filters.rotational_cutoff_hz, settings.sample_time)
    low_pass_step(omega_meas0, omega_meas0, phi_rot, omega_f0)
    return dict(x0=x0, w_hover=w_hover, v_wind0=np.asarray(v_wind_0, float), d_ext0=d_ext_0,
                acc_meas0=acc_meas0, omega_meas0=omega_meas0, omega_f0=omega_f0)


_SHARED_BLOCKS = {"plant", "reference", "imu", "tracking", "allocation"}


def _controller_of(loop: ct.InterconnectedSystem, settings: Settings, case: Case) -> str:
    """The registered controller whose chain makes up the loop's other blocks."""
    key = loop.name[:-len("_loop")] if loop.name.endswith("_loop") else loop.name
    if key in registry.keys():
        return key
    blocks = {b.name for b in loop.syslist} - _SHARED_BLOCKS
    for entry in registry.entries():
        if {p.system.name for p in entry.chain(settings, case).parts} == blocks:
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
    _, _, _, inits = build_chain(registry.get(key), settings, case, _SHARED_SOURCES.__getitem__)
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
