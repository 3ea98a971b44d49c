"""The built-in controllers, registered on import (MODEL.md S8, S9).

``indi``     INDI in wrench space (S8): filtered accelerometer, differentiated filtered
             gyro, filtered (synchronised) or last applied wrench.
``ndi_ndo``  NDI with the first-order nonlinear disturbance observer (S9): raw
             accelerometer, differentiated raw gyro, applied wrench.
``ndi``      NDI without disturbance compensation (``d_hat = 0``): the baseline that
             shows what an observer buys; it reads no sensor beyond the state feedback.
``ndi_mbo``  NDI with the momentum-based wrench observer (``blocks.mbo``, MODEL.md S15):
             first order like the NDO, from the momentum, without the accelerometer and
             without differentiating a signal.
``ndi_eso``  NDI with a linear extended-state observer per axis (``blocks.eso``, S15):
             triple pole, no steady-state error on a ramp disturbance.

The two observers read what the outer loop reads: the true velocity and, as the rate,
``Omega_fb`` (the true rate, or the gyro with ``noisy_state_feedback``), plus the applied
wrench ``F u_k-1``. Their gains are the NDO's ``lambda_F``, ``lambda_tau``
(``Settings.observer``), so the matched preset applies to them too.

Each entry also says what the analyses need: its estimator's linear model
(``diagrams.estimators``), whether it has an observer bandwidth (the three observers:
``Settings.observer``) and, for the paper's pair, the law evaluated in its shadow.

Each entry is the python-control chain (blocks of ``indindo.blocks``) and the compiled
law step that calls the same block kernels in the same order, so both engines compute
the same numbers. Every block of a chain is a ``registry.Block``: its name and number of
states declared, the system built only when a python-control loop is (the fast engine
lays out its lanes from the declarations, without python-control).

The vehicle options (MODEL.md S16) need no change here: the laws read ``acc_meas`` and
``w_applied`` from the shared path, which turns a specific-force accelerometer into the
world acceleration ``R f - g e3`` and the rotor-speed feedback into ``F u``
(``diagrams.loops``). So INDI's increment and synchronised filter and the NDO, MBO and
ESO residuals all use the same applied-wrench source.
"""

from __future__ import annotations

import numpy as np

from indindo.blocks._lazy import control as ct
from indindo.blocks.eso import N_STATE as ESO_STATES
from indindo.blocks.eso import (eso_bandwidths, eso_initial_state, eso_matrices, eso_step,
                                extended_state_observer)
from indindo.blocks.filters import (backward_difference, differentiator, filter_pole, low_pass,
                                    low_pass_step)
from indindo.blocks.indi import indi, indi_law
from indindo.blocks.mbo import N_STATE as MBO_STATES
from indindo.blocks.mbo import (momentum_observer, momentum_observer_initial_state,
                                momentum_observer_step)
from indindo.blocks.ndo import (disturbance_observer, ndi, ndi_law, ndo_residual,
                                observer_decay, observer_step)
from indindo.blocks.parameters import Case, Settings
from indindo.blocks.signals import vec

from . import estimators
from .registry import (S_ACC_MEAS, S_NU, S_OMEGA_FB, S_OMEGA_MEAS, S_R_FB, S_V_FB, S_W_APPLIED,
                       Block, Chain, ConstantState, Controller, FirstSample, Part, law,
                       register)

__all__ = ["INDI", "NDI_NDO", "NDI", "NDI_MBO", "NDI_ESO", "PAPER_CONTROLLERS", "indi_chain",
           "indi_pack", "indi_step", "ndi_ndo_chain", "ndi_ndo_pack", "ndi_ndo_step",
           "zero_source", "ndi_chain", "ndi_pack", "ndi_step", "ndi_mbo_chain", "ndi_mbo_step",
           "ndi_eso_chain", "ndi_eso_pack", "ndi_eso_step"]


# ------------------------------------------------------------------ INDI (S8)
def indi_chain(settings: Settings, case: Case) -> Chain:
    """acc_filter, gyro_filter, gyro_diff, indi (+ force_filter, torque_filter if synchronised)."""
    Ts, f = settings.sample_time, settings.filters
    sync = settings.options.synchronize
    parts = [
        Part(Block("acc_filter", 3, low_pass, f.translational_cutoff_hz, Ts, 3,
                   input="acc_meas", output="acc_f"),
             {"acc_meas": "acc_meas"}, FirstSample("acc_meas0")),
        Part(Block("gyro_filter", 3, low_pass, f.rotational_cutoff_hz, Ts, 3,
                   input="Omega_meas", output="Omega_f"),
             {"Omega_meas": "Omega_meas"}, FirstSample("omega_meas0")),
        Part(Block("gyro_diff", 3, differentiator, Ts, 3, input="Omega_f",
                   output="Omega_dot_f"),
             {"Omega_f": "gyro_filter.Omega_f"}, FirstSample("omega_f0")),
        Part(Block("indi", 0, indi, settings.platform, Ts),
             {"nu": "nu", "R": "R_fb", "acc_f": "acc_filter.acc_f",
              "Omega_dot_f": "gyro_diff.Omega_dot_f",
              **({"w_f[0:3]": "force_filter.F_f", "w_f[3:6]": "torque_filter.tau_f"} if sync
                 else {"w_f": "w_applied"})}),
    ]
    if sync:
        parts += [
            Part(Block("force_filter", 3, low_pass, f.translational_cutoff_hz, Ts, 3,
                       input="F_applied", output="F_f"),
                 {"F_applied": "w_applied[0:3]"}, FirstSample("w_hover", 0, 3)),
            Part(Block("torque_filter", 3, low_pass, f.rotational_cutoff_hz, Ts, 3,
                       input="tau_applied", output="tau_f"),
                 {"tau_applied": "w_applied[3:6]"}, FirstSample("w_hover", 3, 6)),
        ]
    w_f = ["force_filter.F_f", "torque_filter.tau_f"] if sync else "w_applied"
    return Chain(tuple(parts), wrench="indi.w",
                 outputs={"acc_f": "acc_filter.acc_f", "Omega_dot_f": "gyro_diff.Omega_dot_f",
                          "w_f": w_f})


def indi_pack(settings: Settings) -> tuple:
    """``(phi_trans, phi_rot, Ts, m_n, J_n, synchronize)``."""
    Ts, f = settings.sample_time, settings.filters
    return (filter_pole(f.translational_cutoff_hz, Ts), filter_pole(f.rotational_cutoff_hz, Ts),
            float(Ts), float(settings.platform.mass), settings.platform.inertia_matrix,
            bool(settings.options.synchronize))


@law
def indi_step(xc, xc_next, s, p, w, out):
    """INDI law step. ``xc``: acc_f, Omega_f, Omega_f (diff), [F_f, tau_f];
    ``out``: acc_f, Omega_dot_f, w_f."""
    phi_trans, phi_rot, Ts, mass_n, inertia_n, synchronize = p
    w_held = s[S_W_APPLIED:S_W_APPLIED + 6]
    acc_f = out[0:3]
    low_pass_step(xc[0:3], s[S_ACC_MEAS:S_ACC_MEAS + 3], phi_trans, acc_f)
    omega_f = xc_next[3:6]
    low_pass_step(xc[3:6], s[S_OMEGA_MEAS:S_OMEGA_MEAS + 3], phi_rot, omega_f)
    omega_dot_f = out[3:6]
    backward_difference(xc[6:9], omega_f, Ts, omega_dot_f)
    w_f = out[6:12]
    if synchronize:
        low_pass_step(xc[9:12], w_held[0:3], phi_trans, w_f[0:3])
        low_pass_step(xc[12:15], w_held[3:6], phi_rot, w_f[3:6])
        for i in range(6):
            xc_next[9 + i] = w_f[i]
    else:
        for i in range(6):
            w_f[i] = w_held[i]
    indi_law(s[S_NU:S_NU + 6], s[S_R_FB:S_R_FB + 9], acc_f, omega_dot_f, w_f, mass_n, inertia_n, w)
    for i in range(3):
        xc_next[i] = acc_f[i]
        xc_next[6 + i] = omega_f[i]


# ------------------------------------------------------------------ NDI + NDO (S9)
def ndi_ndo_chain(settings: Settings, case: Case) -> Chain:
    """gyro_diff (raw gyro), ndo, ndi."""
    Ts = settings.sample_time
    parts = (
        Part(Block("gyro_diff", 3, differentiator, Ts, 3, input="Omega_meas",
                   output="Omega_dot_meas"),
             {"Omega_meas": "Omega_meas"}, FirstSample("omega_meas0")),
        Part(Block("ndo", 6, disturbance_observer, settings.platform, settings.observer, Ts),
             {"acc_meas": "acc_meas", "Omega_meas": "Omega_meas",
              "Omega_dot_meas": "gyro_diff.Omega_dot_meas", "R": "R_fb", "w_applied": "w_applied"},
             ConstantState((0.0,) * 6)),
        Part(Block("ndi", 0, ndi, settings.platform, Ts),
             {"nu": "nu", "R": "R_fb", "Omega": "Omega_fb", "d_hat": "ndo.d_hat"}),
    )
    return Chain(parts, wrench="ndi.w",
                 outputs={"d_hat": "ndo.d_hat", "Omega_dot_meas": "gyro_diff.Omega_dot_meas"})


def ndi_ndo_pack(settings: Settings) -> tuple:
    """``(Ts, m_n, J_n, g, exp(-lambda Ts))``; the MBO packs the same (its gains are the
    NDO's ``lambda`` per channel)."""
    P, Ts = settings.platform, settings.sample_time
    return (float(Ts), float(P.mass), P.inertia_matrix, float(P.gravity),
            observer_decay(settings.observer, Ts))


@law
def ndi_ndo_step(xc, xc_next, s, p, w, out):
    """NDI + NDO law step. ``xc``: Omega_meas (diff), d_hat_k-1;
    ``out``: d_hat, Omega_dot_meas, then the raw residual (scratch, 6)."""
    Ts, mass_n, inertia_n, gravity, decay = p
    R = s[S_R_FB:S_R_FB + 9]
    omega_meas = s[S_OMEGA_MEAS:S_OMEGA_MEAS + 3]
    omega_dot_meas = out[6:9]
    backward_difference(xc[0:3], omega_meas, Ts, omega_dot_meas)
    r = out[9:15]
    ndo_residual(s[S_ACC_MEAS:S_ACC_MEAS + 3], omega_meas, omega_dot_meas, R,
                 s[S_W_APPLIED:S_W_APPLIED + 6], mass_n, inertia_n, gravity, r)
    d_hat = out[0:6]
    observer_step(xc[3:9], r, decay, d_hat)
    ndi_law(s[S_NU:S_NU + 6], R, s[S_OMEGA_FB:S_OMEGA_FB + 3], d_hat, mass_n, inertia_n,
            gravity, w)
    for i in range(3):
        xc_next[i] = omega_meas[i]
    for i in range(6):
        xc_next[3 + i] = d_hat[i]


# ------------------------------------------------------------------ NDI, no observer
def zero_source(n: int, sample_time: float, *, name: str, output: str) -> ct.NonlinearIOSystem:
    """A static block without inputs whose ``n`` outputs ``output[i]`` are 0."""
    zeros = np.zeros(n)
    return ct.nlsys(None, lambda t, x, u, params: zeros.copy(), name=name, dt=sample_time,
                    inputs=0, outputs=vec(output, n))


def ndi_chain(settings: Settings, case: Case) -> Chain:
    """no_observer (d_hat = 0), ndi."""
    Ts = settings.sample_time
    parts = (
        Part(Block("no_observer", 0, zero_source, 6, Ts, output="d_hat"), {}),
        Part(Block("ndi", 0, ndi, settings.platform, Ts),
             {"nu": "nu", "R": "R_fb", "Omega": "Omega_fb", "d_hat": "no_observer.d_hat"}),
    )
    return Chain(parts, wrench="ndi.w")


def ndi_pack(settings: Settings) -> tuple:
    """``(m_n, J_n, g, zeros(6))``: the NDI law with ``d_hat = 0``."""
    P = settings.platform
    return float(P.mass), P.inertia_matrix, float(P.gravity), np.zeros(6)


@law
def ndi_step(xc, xc_next, s, p, w, out):
    """NDI law step without disturbance compensation (no state, no outputs)."""
    mass_n, inertia_n, gravity, zero = p
    ndi_law(s[S_NU:S_NU + 6], s[S_R_FB:S_R_FB + 9], s[S_OMEGA_FB:S_OMEGA_FB + 3], zero, mass_n,
            inertia_n, gravity, w)


# ------------------------------------------------------------------ observers on the fed-back state
def _first_rate(samples: dict, settings: Settings) -> np.ndarray:
    """The first sample of ``Omega_fb``: the gyro with ``noisy_state_feedback`` or state
    estimation (S19.5), else true."""
    gyro = (settings.options.noisy_state_feedback
            or settings.vehicle.state_estimation is not None)
    return samples["omega_meas0"] if gyro else samples["x0"][15:18]


# ------------------------------------------------------------------ NDI + MBO (S15)
def ndi_mbo_chain(settings: Settings, case: Case) -> Chain:
    """mbo (momentum observer on v, Omega_fb, R, w_applied), ndi."""
    Ts = settings.sample_time
    parts = (
        Part(Block("mbo", MBO_STATES, momentum_observer, settings.platform, settings.observer,
                   Ts),
             {"v": "v_fb", "Omega": "Omega_fb", "R": "R_fb", "w_applied": "w_applied"},
             lambda s, st: momentum_observer_initial_state(s["x0"][3:6], _first_rate(s, st),
                                                           s["x0"][6:15])),
        Part(Block("ndi", 0, ndi, settings.platform, Ts),
             {"nu": "nu", "R": "R_fb", "Omega": "Omega_fb", "d_hat": "mbo.d_hat"}),
    )
    return Chain(parts, wrench="ndi.w", outputs={"d_hat": "mbo.d_hat"})


@law
def ndi_mbo_step(xc, xc_next, s, p, w, out):
    """NDI + momentum observer. ``xc``: v, Omega, R of k-1 and d_hat_k-1 (21); ``out``: d_hat."""
    Ts, mass_n, inertia_n, gravity, decay = p
    R = s[S_R_FB:S_R_FB + 9]
    omega = s[S_OMEGA_FB:S_OMEGA_FB + 3]
    d_hat = out[0:6]
    momentum_observer_step(s[S_V_FB:S_V_FB + 3], omega, R, s[S_W_APPLIED:S_W_APPLIED + 6], xc,
                           mass_n, inertia_n, gravity, Ts, decay, d_hat, xc_next)
    ndi_law(s[S_NU:S_NU + 6], R, omega, d_hat, mass_n, inertia_n, gravity, w)


# ------------------------------------------------------------------ NDI + ESO (S15)
def ndi_eso_chain(settings: Settings, case: Case) -> Chain:
    """eso (extended-state observer on v, Omega_fb, R, w_applied), ndi."""
    Ts = settings.sample_time
    parts = (
        Part(Block("eso", ESO_STATES, extended_state_observer, settings.platform,
                   settings.observer, Ts),
             {"v": "v_fb", "Omega": "Omega_fb", "R": "R_fb", "w_applied": "w_applied"},
             lambda s, st: eso_initial_state(s["x0"][3:6], _first_rate(s, st), s["x0"][6:15])),
        Part(Block("ndi", 0, ndi, settings.platform, Ts),
             {"nu": "nu", "R": "R_fb", "Omega": "Omega_fb", "d_hat": "eso.d_hat"}),
    )
    return Chain(parts, wrench="ndi.w", outputs={"d_hat": "eso.d_hat"})


def ndi_eso_pack(settings: Settings) -> tuple:
    """``(m_n, J_n, J_n^-1, g, Phi, Gamma)``, bandwidths the NDO's ``lambda`` per axis."""
    P, Ts = settings.platform, settings.sample_time
    phi, gamma = eso_matrices(eso_bandwidths(settings.observer), Ts)
    return (float(P.mass), P.inertia_matrix, np.linalg.inv(P.inertia_matrix), float(P.gravity),
            phi, gamma)


@law
def ndi_eso_step(xc, xc_next, s, p, w, out):
    """NDI + ESO. ``xc``: z (18), v and Omega of k-1 (6), R_k-1 (9); ``out``: d_hat."""
    mass_n, inertia_n, inertia_n_inv, gravity, phi, gamma = p
    R = s[S_R_FB:S_R_FB + 9]
    omega = s[S_OMEGA_FB:S_OMEGA_FB + 3]
    d_hat = out[0:6]
    eso_step(s[S_V_FB:S_V_FB + 3], omega, R, s[S_W_APPLIED:S_W_APPLIED + 6], xc, mass_n, inertia_n,
             inertia_n_inv, gravity, phi, gamma, d_hat, xc_next)
    ndi_law(s[S_NU:S_NU + 6], R, omega, d_hat, mass_n, inertia_n, gravity, w)


INDI = register(Controller(
    key="indi", label="INDI", colour="tab:blue",
    reads=("accelerometer", "differentiated gyro", "applied wrench"),
    chain=indi_chain, outputs=(("acc_f", 3), ("Omega_dot_f", 3), ("w_f", 6)),
    law_step=indi_step, pack=indi_pack, estimator=estimators.INDI, shadow="ndi_ndo",
    description="incremental NDI in wrench space, filtered sensors and wrench (S8)"))

NDI_NDO = register(Controller(
    key="ndi_ndo", label="NDI+NDO", colour="tab:red",
    reads=("accelerometer", "gyro", "differentiated gyro", "true velocity or rate",
           "applied wrench"),
    chain=ndi_ndo_chain, outputs=(("d_hat", 6), ("Omega_dot_meas", 3)),
    law_step=ndi_ndo_step, pack=ndi_ndo_pack, n_scratch=6, estimator=estimators.NDO,
    observer_bandwidth=True, shadow="indi",
    description="NDI with a first-order nonlinear disturbance observer (S9)"))

NDI = register(Controller(
    key="ndi", label="NDI", colour="tab:gray",
    reads=("true velocity or rate",),
    chain=ndi_chain, outputs=(), law_step=ndi_step, pack=ndi_pack,
    estimator=estimators.NONE,
    description="NDI without disturbance compensation (d_hat = 0)"))

# the rate they read is Omega_fb: the gyro under noisy_state_feedback (then "gyro" applies)
NDI_MBO = register(Controller(
    key="ndi_mbo", label="NDI+MBO", colour="tab:green",
    reads=("true velocity or rate", "applied wrench"),
    chain=ndi_mbo_chain, outputs=(("d_hat", 6),), law_step=ndi_mbo_step, pack=ndi_ndo_pack,
    estimator=estimators.MBO, observer_bandwidth=True,
    description="NDI with a momentum-based wrench observer, first order (S15)"))

NDI_ESO = register(Controller(
    key="ndi_eso", label="NDI+ESO", colour="tab:purple",
    reads=("true velocity or rate", "applied wrench"),
    chain=ndi_eso_chain, outputs=(("d_hat", 6),), law_step=ndi_eso_step, pack=ndi_eso_pack,
    estimator=estimators.ESO, observer_bandwidth=True,
    description="NDI with a linear extended-state observer per axis, triple pole (S15)"))

#: the paper's pair, in the order the paper compares them
PAPER_CONTROLLERS = ("indi", "ndi_ndo")
