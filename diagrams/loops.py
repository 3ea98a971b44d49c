"""The two closed loops of the paper's Fig. 1, built with ``ct.interconnect``.

Both loops share the plant, the IMU, the reference and the outer loop; they differ
only in how the virtual acceleration ``nu`` becomes a wrench::

    INDI     acc_meas -> LPF30 -> acc_f ----------------------\\
             Omega_meas -> LPF60 -> z^-1 diff -> Omega_dot_f --+-> indi -> w -> allocation -> u
             w_applied -> LPF30 / LPF60 -> w_f ----------------/

    NDI+NDO  acc_meas, Omega_meas -> z^-1 diff, w_applied -> ndo -> d_hat -> ndi -> w -> ...

Exogenous inputs: ``v_wind`` (3) [m/s], ``d_ext`` (6) external wrench at the centre of
mass [force (world) N; torque (body) N m] (zero in the paper's cases; for disturbance
responses), ``n_acc`` (3) [m/s^2], ``n_gyro`` (3) [rad/s].
"""

from __future__ import annotations

import control as ct
import numpy as np

from indindo.blocks.allocation import allocation
from indindo.blocks.filters import differentiator, filter_pole, low_pass, low_pass_step
from indindo.blocks.indi import indi
from indindo.blocks.ndo import disturbance_observer, ndi
from indindo.blocks.parameters import Case, Settings
from indindo.blocks.plant import (RigidBody, initial_state, plant, plant_initial_state,
                          translational_acceleration)
from indindo.blocks.reference import reference
from indindo.blocks.sensors import imu
from indindo.blocks.signals import signals, vec
from indindo.blocks.tracking import tracking

CONTROLLERS = ("indi", "ndi_ndo")
EXOGENOUS_INPUTS = signals(("v_wind", 3), ("d_ext", 6), ("n_acc", 3), ("n_gyro", 3))
COMMON_OUTPUTS = (("p", 3), ("v", 3), ("R", 9), ("Omega", 3), ("e_p", 3), ("e_R", 3),
                  ("nu", 6), ("w", 6), ("u", 6), ("w_applied", 6), ("acc_meas", 3),
                  ("Omega_meas", 3))
INDI_OUTPUTS = COMMON_OUTPUTS + (("acc_f", 3), ("Omega_dot_f", 3), ("w_f", 6))
NDO_OUTPUTS = COMMON_OUTPUTS + (("d_hat", 6), ("Omega_dot_meas", 3))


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


def _shared_connections(settings: Settings) -> list[list[str]]:
    # state feedback: true Omega (S5) unless the option feeds the gyro to the outer loop
    omega = "imu.Omega_meas" if settings.options.noisy_state_feedback else "plant.Omega"
    return [
        ["imu.acc", "plant.acc"], ["imu.Omega", "plant.Omega"],
        ["tracking.p", "plant.p"], ["tracking.v", "plant.v"], ["tracking.R", "plant.R"],
        ["tracking.Omega", omega],
        ["tracking.p_r", "reference.p_r"], ["tracking.v_r", "reference.v_r"],
        ["tracking.a_r", "reference.a_r"], ["tracking.R_r", "reference.R_r"],
        ["tracking.Omega_r", "reference.Omega_r"],
        ["tracking.Omega_r_dot", "reference.Omega_r_dot"],
        ["plant.u", "allocation.u"],
    ]


_SHARED_INPUTS = ["plant.v_wind", "plant.d_ext", "imu.n_acc", "imu.n_gyro"]


def _outlist(spec: dict, outputs) -> tuple[list[str], list[str]]:
    outlist, names = [], []
    for base, n in outputs:
        source = spec[base]
        outlist += source if isinstance(source, list) else [source]
        names += vec(base, n)
    return outlist, names


_COMMON_SOURCES = {
    "p": "plant.p", "v": "plant.v", "R": "plant.R", "Omega": "plant.Omega",
    "e_p": "tracking.e_p", "e_R": "tracking.e_R", "nu": "tracking.nu",
    "u": "allocation.u", "w_applied": "plant.w_applied", "acc_meas": "imu.acc_meas",
    "Omega_meas": "imu.Omega_meas",
}


def make_indi_loop(settings: Settings, case: Case, *,
                   name: str = "indi_loop") -> ct.InterconnectedSystem:
    """The INDI closed loop (S8) as one python-control system.

    With ``settings.options.synchronize`` the applied wrench passes through the same
    low-pass filters as the measurement (``w_f``); without, ``w_f = w_k-1``.
    """
    Ts, f = settings.sample_time, settings.filters
    blocks = _shared_blocks(settings, case) + [
        low_pass(f.translational_cutoff_hz, Ts, 3, name="acc_filter",
                 input="acc_meas", output="acc_f"),
        low_pass(f.rotational_cutoff_hz, Ts, 3, name="gyro_filter",
                 input="Omega_meas", output="Omega_f"),
        differentiator(Ts, 3, name="gyro_diff", input="Omega_f", output="Omega_dot_f"),
        indi(settings.platform, Ts),
    ]
    connections = _shared_connections(settings) + [
        ["acc_filter.acc_meas", "imu.acc_meas"],
        ["gyro_filter.Omega_meas", "imu.Omega_meas"],
        ["gyro_diff.Omega_f", "gyro_filter.Omega_f"],
        ["indi.nu", "tracking.nu"], ["indi.R", "plant.R"],
        ["indi.acc_f", "acc_filter.acc_f"], ["indi.Omega_dot_f", "gyro_diff.Omega_dot_f"],
        ["allocation.w", "indi.w"],
    ]
    sources = dict(_COMMON_SOURCES, w="indi.w", acc_f="acc_filter.acc_f",
                   Omega_dot_f="gyro_diff.Omega_dot_f")
    if settings.options.synchronize:
        blocks += [
            low_pass(f.translational_cutoff_hz, Ts, 3, name="force_filter",
                     input="F_applied", output="F_f"),
            low_pass(f.rotational_cutoff_hz, Ts, 3, name="torque_filter",
                     input="tau_applied", output="tau_f"),
        ]
        connections += [
            ["force_filter.F_applied", "plant.w_applied[0:3]"],
            ["torque_filter.tau_applied", "plant.w_applied[3:6]"],
            ["indi.w_f[0:3]", "force_filter.F_f"], ["indi.w_f[3:6]", "torque_filter.tau_f"],
        ]
        sources["w_f"] = ["force_filter.F_f", "torque_filter.tau_f"]
    else:
        connections += [["indi.w_f", "plant.w_applied"]]
        sources["w_f"] = "plant.w_applied"
    outlist, names = _outlist(sources, INDI_OUTPUTS)
    return ct.interconnect(blocks, connections=connections, inplist=_SHARED_INPUTS,
                           outlist=outlist, inputs=EXOGENOUS_INPUTS, outputs=names,
                           dt=Ts, name=name, check_unused=True)


def make_ndi_ndo_loop(settings: Settings, case: Case, *,
                      name: str = "ndi_ndo_loop") -> ct.InterconnectedSystem:
    """The NDI + NDO closed loop (S9) as one python-control system."""
    Ts = settings.sample_time
    omega = "imu.Omega_meas" if settings.options.noisy_state_feedback else "plant.Omega"
    blocks = _shared_blocks(settings, case) + [
        differentiator(Ts, 3, name="gyro_diff", input="Omega_meas", output="Omega_dot_meas"),
        disturbance_observer(settings.platform, settings.observer, Ts),
        ndi(settings.platform, Ts),
    ]
    connections = _shared_connections(settings) + [
        ["gyro_diff.Omega_meas", "imu.Omega_meas"],
        ["ndo.acc_meas", "imu.acc_meas"], ["ndo.Omega_meas", "imu.Omega_meas"],
        ["ndo.Omega_dot_meas", "gyro_diff.Omega_dot_meas"], ["ndo.R", "plant.R"],
        ["ndo.w_applied", "plant.w_applied"],
        ["ndi.nu", "tracking.nu"], ["ndi.R", "plant.R"], ["ndi.Omega", omega],
        ["ndi.d_hat", "ndo.d_hat"],
        ["allocation.w", "ndi.w"],
    ]
    sources = dict(_COMMON_SOURCES, w="ndi.w", d_hat="ndo.d_hat",
                   Omega_dot_meas="gyro_diff.Omega_dot_meas")
    outlist, names = _outlist(sources, NDO_OUTPUTS)
    return ct.interconnect(blocks, connections=connections, inplist=_SHARED_INPUTS,
                           outlist=outlist, inputs=EXOGENOUS_INPUTS, outputs=names,
                           dt=Ts, name=name, check_unused=True)


def make_loop(controller: str, settings: Settings, case: Case) -> ct.InterconnectedSystem:
    """``make_indi_loop`` or ``make_ndi_ndo_loop`` by name ("indi" | "ndi_ndo")."""
    if controller == "indi":
        return make_indi_loop(settings, case)
    if controller == "ndi_ndo":
        return make_ndi_ndo_loop(settings, case)
    raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")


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


def loop_initial_state(loop: ct.InterconnectedSystem, settings: Settings, case: Case,
                       v_wind_0, n_acc_0, n_gyro_0, d_ext_0=None) -> np.ndarray:
    """Initial state of a loop built by this module, block by block (S6, S10).

    The first samples of the exogenous inputs set the filters' initial states.
    """
    s = first_samples(settings, case, v_wind_0, n_acc_0, n_gyro_0, d_ext_0)
    by_block = {
        "plant": plant_initial_state(s["x0"], s["w_hover"], s["v_wind0"], s["d_ext0"]),
        "acc_filter": s["acc_meas0"],
        "gyro_filter": s["omega_meas0"],
        "force_filter": s["w_hover"][:3],
        "torque_filter": s["w_hover"][3:],
        "ndo": np.zeros(6),
    }
    # the differentiator sees Omega_f in INDI, Omega_meas in NDI+NDO
    diff_input = s["omega_f0"] if "acc_filter" in [b.name for b in loop.syslist] \
        else s["omega_meas0"]
    by_block["gyro_diff"] = diff_input
    parts = []
    for block in loop.syslist:
        if block.nstates:
            parts.append(np.asarray(by_block[block.name], dtype=float).reshape(block.nstates))
    return np.concatenate(parts)

