"""Nonlinear disturbance observer and NDI law (MODEL.md S9)."""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel
from ._lazy import control as ct
from .linalg3 import gyroscopic, mat3_vec, rot_t_vec, rot_vec
from .parameters import ObserverGains, Platform
from .signals import signals, vec
from .validators import positive_argument

__all__ = ["observer_decay", "ndo_residual", "observer_step", "ndi_law", "disturbance_observer",
           "ndi"]


def observer_decay(gains: ObserverGains, sample_time: float) -> np.ndarray:
    """``exp(-lambda Ts)`` per channel (6,): exact discretisation of ``d_dot = lambda (r - d)``."""
    positive_argument("sample_time", sample_time)
    return np.array([math.exp(-gains.force_bandwidth * sample_time)] * 3
                    + [math.exp(-gains.torque_bandwidth * sample_time)] * 3)


@kernel
def ndo_residual(acc_meas, omega_meas, omega_dot_meas, R, w_prev, mass_n, inertia_n, gravity, r):
    """Raw residual ``r = [r_F; r_tau]`` from measurements and the applied wrench (S9).

    r_F   = m_n (a_meas + g e3) - R F_b,k-1                                  (world)
    r_tau = J_n Omega_dot_meas + Omega_meas x (J_n Omega_meas) - tau_b,k-1    (body)
    """
    f0, f1, f2 = rot_vec(R, w_prev[0], w_prev[1], w_prev[2])
    r[0] = mass_n * acc_meas[0] - f0
    r[1] = mass_n * acc_meas[1] - f1
    r[2] = mass_n * acc_meas[2] - f2
    r[2] += mass_n * gravity
    g0, g1, g2 = gyroscopic(inertia_n, omega_meas[0], omega_meas[1], omega_meas[2])
    j0, j1, j2 = mat3_vec(inertia_n, omega_dot_meas[0], omega_dot_meas[1], omega_dot_meas[2])
    r[3] = j0 - w_prev[3] + g0
    r[4] = j1 - w_prev[4] + g1
    r[5] = j2 - w_prev[5] + g2


@kernel
def observer_step(d_prev, r, decay, d):
    """``d_hat_k = e^(-lambda Ts) d_hat_k-1 + (1 - e^(-lambda Ts)) r_k`` (S9)."""
    for i in range(6):
        d[i] = decay[i] * d_prev[i] + (1.0 - decay[i]) * r[i]


@kernel
def ndi_law(nu, R, omega, d_hat, mass_n, inertia_n, gravity, w):
    """NDI with disturbance compensation (S9).

    F_b = R^T (m_n (a_c + g e3) - d_hat_F);  tau_b = J_n alpha_c + Omega x (J_n Omega) - d_hat_tau.
    """
    f0 = mass_n * nu[0] - d_hat[0]
    f1 = mass_n * nu[1] - d_hat[1]
    f2 = mass_n * (nu[2] + gravity) - d_hat[2]
    w[0], w[1], w[2] = rot_t_vec(R, f0, f1, f2)
    j0, j1, j2 = mat3_vec(inertia_n, nu[3], nu[4], nu[5])
    g0, g1, g2 = gyroscopic(inertia_n, omega[0], omega[1], omega[2])
    w[3] = j0 - d_hat[3] + g0
    w[4] = j1 - d_hat[4] + g1
    w[5] = j2 - d_hat[5] + g2


def disturbance_observer(platform: Platform, gains: ObserverGains, sample_time: float, *,
                         name: str = "ndo") -> ct.NonlinearIOSystem:
    """First-order NDO on the raw residual (S9).

    Inputs: ``acc_meas`` (3), ``Omega_meas`` (3), ``Omega_dot_meas`` (3), ``R`` (9),
    ``w_applied`` (6) = ``F u_k-1``.  States: ``d_prev`` (6), initial 0.
    Outputs: ``d_hat`` (6) = [force (world) N; torque (body) N m].
    """
    m_n, J_n, g = float(platform.mass), platform.inertia_matrix, float(platform.gravity)
    decay = observer_decay(gains, sample_time)

    def out_fn(t, d_prev, u, params):
        r = np.empty(6)
        ndo_residual(u[0:3], u[3:6], u[6:9], u[9:18], u[18:24], m_n, J_n, g, r)
        d = np.empty(6)
        observer_step(d_prev, r, decay, d)
        return d

    return ct.nlsys(out_fn, out_fn, name=name, dt=sample_time,
                    inputs=signals(("acc_meas", 3), ("Omega_meas", 3), ("Omega_dot_meas", 3),
                                   ("R", 9), ("w_applied", 6)),
                    outputs=vec("d_hat", 6), states=vec("d_prev", 6))


def ndi(platform: Platform, sample_time: float, *, name: str = "ndi") -> ct.NonlinearIOSystem:
    """Static NDI law block with the nominal model (S9).

    Inputs: ``nu`` (6), ``R`` (9), ``Omega`` (3), ``d_hat`` (6).  Outputs: ``w`` (6).
    """
    m_n, J_n, g = float(platform.mass), platform.inertia_matrix, float(platform.gravity)

    def output(t, x, u, params):
        w = np.empty(6)
        ndi_law(u[0:6], u[6:15], u[15:18], u[18:24], m_n, J_n, g, w)
        return w

    return ct.nlsys(None, output, name=name, dt=sample_time,
                    inputs=signals(("nu", 6), ("R", 9), ("Omega", 3), ("d_hat", 6)),
                    outputs=vec("w", 6))
