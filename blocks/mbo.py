"""Momentum-based wrench observer for the NDI law (Tomic, Ott and Haddadin, IEEE T-RO 2017).

Continuous time, with the nominal model (``m_n``, ``J_n``) and the applied body wrench
``[F_b; tau_b]``::

    r_F   = K_F   (m_n v - m_n v_0 - int(R F_b - m_n g e3 + r_F) dt)              (world)
    r_tau = K_tau (J_n Omega - J_n Omega_0 - int(tau_b - Omega x J_n Omega + r_tau) dt)  (body)

so that ``r_dot = K (d - r)`` in the nominal model: a first-order estimate of the external
wrench ``d`` (the same convention as the NDO's ``d_hat``: force in the world frame, torque in
the body frame) obtained from the momentum, without differentiating a signal and without
the accelerometer.

Discretisation (sample time ``Ts``, wrench ``[F_b; tau_b]_k-1 = w_applied,k`` held over
``[t_k-1, t_k]``):

1. The step-average disturbance from the momentum change over the last step::

       e_F,k   = m_n (v_k - v_k-1) / Ts - (R_k-1 + R_k) F_b,k-1 / 2 + m_n g e3
       e_tau,k = J_n (Omega_k - Omega_k-1) / Ts - tau_b,k-1
                 + (Omega_k-1 x J_n Omega_k-1 + Omega_k x J_n Omega_k) / 2

   The only terms that vary within the step, ``R(t) F_b`` and ``Omega x J_n Omega``, are
   integrated by the trapezoid rule: its error on ``e_F`` is at most
   ``Ts^2 / 12 max|d^2/dt^2 (R F_b)|`` (``Ts^2 |Omega|^2 |F_b| / 12`` at a constant rate),
   where the one-sided rule ``R_k-1 F_b`` errs by ``Ts |Omega| |F_b| / 2``.
2. ``r_dot = K (e - r)`` with ``e`` held over the step, discretised exactly (ZOH)::

       r_k = exp(-K Ts) r_k-1 + (1 - exp(-K Ts)) e_k

   (the NDO's filter, ``blocks.ndo.observer_step`` with ``blocks.ndo.observer_decay``).
   For a disturbance constant over each step, ``r_k`` is the continuous observer sampled at
   ``t_k``: a step ``d`` held from ``t_j`` gives ``r_k = (1 - exp(-K (t_k - t_j))) d``.
   A ramp ``d = s t`` is followed with the lag ``s / K + s K Ts^2 / 12``.

A disturbance held over ``[t_j, t_j+1]`` enters the momentum at ``t_j+1``, the same sample
at which it enters the NDO's accelerometer reading. With exact measurements, the nominal
model and a constant attitude, ``e_k`` is the NDO's residual (the acceleration is constant
over the step) and both observers give the same estimate. They differ at the start: the
NDO's accelerometer at ``t_0`` already reads the wrench held over ``[t_-1, t_0]``, which the
MBO, with no momentum sample before ``t_0``, does not see.

State (21): ``v_prev`` (3), ``Omega_prev`` (3), ``R_prev`` (9), ``d_hat_prev`` (6).
Initial state: the first samples of the inputs the block reads (``v_0``, ``Omega_0``,
``R_0``) and ``d_hat_prev = 0``; then ``d_hat_0 = (1 - exp(-K Ts)) e_0`` with ``e_0`` the
nominal imbalance of the initial wrench (exactly 0 for the hover start ``R_0 = I``,
``Omega_0 = 0``, ``w_-1 = w_hover``).
"""

from __future__ import annotations

import numpy as np

from ._jit import kernel
from ._lazy import control as ct
from .linalg3 import gyroscopic, inline, mat3_vec, rot_vec
from .ndo import observer_decay
from .parameters import ObserverGains, Platform
from .signals import signals, vec
from .validators import signal_name

__all__ = ["N_STATE", "V_PREV", "OMEGA_PREV", "R_PREV", "D_HAT_PREV", "momentum_residual",
           "momentum_observer_step", "momentum_observer_initial_state", "momentum_observer"]

#: sizes of the state parts, in order
N_STATE = 21
V_PREV, OMEGA_PREV, R_PREV, D_HAT_PREV = slice(0, 3), slice(3, 6), slice(6, 15), slice(15, 21)


@inline
def momentum_residual(v, omega, R, w_applied, state, mass_n, inertia_n, gravity, sample_time, e):
    """Step-average external wrench ``e_k`` (6,) over ``[t_k-1, t_k]`` from the momentum change.

    e_F   = m_n (v_k - v_k-1)/Ts - (R_k-1 + R_k) F_b,k-1 / 2 + m_n g e3                 (world)
    e_tau = J_n (Omega_k - Omega_k-1)/Ts - tau_b,k-1 + (G(Omega_k-1) + G(Omega_k)) / 2  (body)

    with ``G(Omega) = Omega x J_n Omega``, ``w_applied = [F_b; tau_b]_k-1`` and
    ``v_k-1``, ``Omega_k-1``, ``R_k-1`` read from the observer state (21,).
    """
    f0, f1, f2 = w_applied[0], w_applied[1], w_applied[2]
    a0, a1, a2 = rot_vec(state, f0, f1, f2, 6)  # R_k-1 = state[6:15]
    b0, b1, b2 = rot_vec(R, f0, f1, f2)
    e[0] = mass_n * (v[0] - state[0]) / sample_time - 0.5 * (a0 + b0)
    e[1] = mass_n * (v[1] - state[1]) / sample_time - 0.5 * (a1 + b1)
    e[2] = mass_n * (v[2] - state[2]) / sample_time - 0.5 * (a2 + b2) + mass_n * gravity
    p0, p1, p2 = gyroscopic(inertia_n, state[3], state[4], state[5])
    q0, q1, q2 = gyroscopic(inertia_n, omega[0], omega[1], omega[2])
    h0, h1, h2 = mat3_vec(inertia_n, omega[0] - state[3], omega[1] - state[4],
                          omega[2] - state[5])
    e[3] = h0 / sample_time - w_applied[3] + 0.5 * (p0 + q0)
    e[4] = h1 / sample_time - w_applied[4] + 0.5 * (p1 + q1)
    e[5] = h2 / sample_time - w_applied[5] + 0.5 * (p2 + q2)


@kernel
def momentum_observer_step(v, omega, R, w_applied, state, mass_n, inertia_n, gravity,
                           sample_time, decay, d_hat, state_next):
    """One step of the momentum observer: ``d_hat_k`` (6,) and the next state (21,).

    Parameters
    ----------
    v : (3,) velocity (world) [m/s].   omega : (3,) body rate [rad/s].
    R : (9,) row-major attitude.   w_applied : (6,) wrench applied over the last step.
    state : (21,) ``[v_prev, Omega_prev, R_prev, d_hat_prev]``.
    mass_n, inertia_n (3, 3), gravity : nominal model.   sample_time : Ts [s].
    decay : (6,) ``exp(-K Ts)`` per channel.
    d_hat : (6,) result [force (world) N; torque (body) N m].
    state_next : (21,) ``[v_k, Omega_k, R_k, d_hat_k]``.
    """
    # d_hat holds the residual e_k until the filter (blocks.ndo.observer_step) replaces it
    momentum_residual(v, omega, R, w_applied, state, mass_n, inertia_n, gravity, sample_time,
                      d_hat)
    for i in range(6):
        d_hat[i] = decay[i] * state[15 + i] + (1.0 - decay[i]) * d_hat[i]
    for i in range(3):
        state_next[i] = v[i]
        state_next[3 + i] = omega[i]
    for i in range(9):
        state_next[6 + i] = R[i]
    for i in range(6):
        state_next[15 + i] = d_hat[i]


def momentum_observer_initial_state(v0, omega0, R0) -> np.ndarray:
    """Initial state (21,): ``[v_0, Omega_0, R_0 (row-major), 0]`` from the first input samples."""
    parts = [np.asarray(v0, dtype=float).reshape(3), np.asarray(omega0, dtype=float).reshape(3),
             np.asarray(R0, dtype=float).reshape(9), np.zeros(6)]
    return np.concatenate(parts)


def momentum_observer(platform: Platform, gains: ObserverGains, sample_time: float, *,
                      name: str = "mbo", omega: str = "Omega") -> ct.NonlinearIOSystem:
    """Momentum-based wrench observer block (module docstring), gains ``K = lambda`` of ``gains``.

    Parameters
    ----------
    platform : nominal model ``m_n``, ``J_n``, ``g``.
    gains : ``force_bandwidth`` = K_F, ``torque_bandwidth`` = K_tau [rad/s].
    sample_time : Ts [s].   name : block name.
    omega : base name of the rate input: ``"Omega"`` (true rate, the default) or
        ``"Omega_meas"`` (gyro, when the outer loop is fed the measured rate).

    Inputs: ``v`` (3), ``<omega>`` (3), ``R`` (9), ``w_applied`` (6) = ``F u_k-1``.
    States: ``v_prev`` (3), ``Omega_prev`` (3), ``R_prev`` (9), ``d_hat_prev`` (6); initial
    value ``momentum_observer_initial_state(v_0, Omega_0, R_0)``.
    Outputs: ``d_hat`` (6) = [force (world) N; torque (body) N m].
    """
    signal_name("omega", omega)
    m_n, J_n, g = float(platform.mass), platform.inertia_matrix, float(platform.gravity)
    decay = observer_decay(gains, sample_time)
    ts = float(sample_time)

    def step(x, u):
        d_hat, x_next = np.empty(6), np.empty(N_STATE)
        momentum_observer_step(u[0:3], u[3:6], u[6:15], u[15:21], x, m_n, J_n, g, ts, decay,
                               d_hat, x_next)
        return d_hat, x_next

    return ct.nlsys(lambda t, x, u, params: step(x, u)[1],
                    lambda t, x, u, params: step(x, u)[0], name=name, dt=sample_time,
                    inputs=signals(("v", 3), (omega, 3), ("R", 9), ("w_applied", 6)),
                    outputs=vec("d_hat", 6),
                    states=signals(("v_prev", 3), ("Omega_prev", 3), ("R_prev", 9),
                                   ("d_hat_prev", 6)))
