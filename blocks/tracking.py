"""Outer-loop tracking law shared by both controllers (MODEL.md S7)."""

from __future__ import annotations

import numpy as np

from ._jit import kernel
from ._lazy import control as ct
from .linalg3 import rot_t_vec, rot_vec
from .parameters import TrackingGains
from .reference import REFERENCE_OUTPUTS
from .signals import signals

__all__ = ["attitude_error", "tracking_errors", "tracking_law", "gain_arrays", "tracking",
           "tracking_error"]


@kernel
def attitude_error(R, R_r, e_R):
    """``e_R = 0.5 vee(R_r^T R - R^T R_r)`` for row-major (9,) rotations (S7)."""
    # E = R_r^T R;  vee(E - E^T) = [E21 - E12, E02 - E20, E10 - E01]
    e01 = R_r[0] * R[1] + R_r[3] * R[4] + R_r[6] * R[7]
    e02 = R_r[0] * R[2] + R_r[3] * R[5] + R_r[6] * R[8]
    e10 = R_r[1] * R[0] + R_r[4] * R[3] + R_r[7] * R[6]
    e12 = R_r[1] * R[2] + R_r[4] * R[5] + R_r[7] * R[8]
    e20 = R_r[2] * R[0] + R_r[5] * R[3] + R_r[8] * R[6]
    e21 = R_r[2] * R[1] + R_r[5] * R[4] + R_r[8] * R[7]
    e_R[0] = 0.5 * (e21 - e12)
    e_R[1] = 0.5 * (e02 - e20)
    e_R[2] = 0.5 * (e10 - e01)


@kernel
def tracking_errors(p, R, ref, e_p, e_R):
    """The tracking errors of ``tracking_law``, ``e_p = p - p_r`` and ``e_R`` (S7), alone:
    what the metrics read of the true state when the laws feed back an estimate (S19.5)."""
    attitude_error(R, ref[9:18], e_R)
    for i in range(3):
        e_p[i] = p[i] - ref[i]


@kernel
def tracking_law(p, v, R, omega, ref, k_p, k_v, k_R, k_omega, nu, e_p, e_R):
    """Virtual accelerations ``nu = [a_c; alpha_c]`` and the errors (S7).

    a_c = p_r_ddot - K_v e_v - K_p e_p;  alpha_c = Omega_r_dot - K_Omega e_Omega - K_R e_R,
    with ``e_Omega = Omega - R^T R_r Omega_r``. ``ref`` is the reference block's (24,) output.
    """
    R_r = ref[9:18]
    attitude_error(R, R_r, e_R)
    # R_r Omega_r (world), then R^T of it (body)
    w0, w1, w2 = rot_vec(R_r, ref[18], ref[19], ref[20])
    b0, b1, b2 = rot_t_vec(R, w0, w1, w2)
    for i in range(3):
        e_p[i] = p[i] - ref[i]
        e_v = v[i] - ref[3 + i]
        nu[i] = ref[6 + i] - k_v[i] * e_v - k_p[i] * e_p[i]
    nu[3] = ref[21] - k_omega[0] * (omega[0] - b0) - k_R[0] * e_R[0]
    nu[4] = ref[22] - k_omega[1] * (omega[1] - b1) - k_R[1] * e_R[1]
    nu[5] = ref[23] - k_omega[2] * (omega[2] - b2) - k_R[2] * e_R[2]


def gain_arrays(gains: TrackingGains) -> tuple[np.ndarray, ...]:
    """``(K_p, K_v, K_R, K_Omega)`` diagonals as arrays."""
    return tuple(np.asarray(g, dtype=float) for g in
                 (gains.position, gains.velocity, gains.attitude, gains.angular_rate))


def tracking(gains: TrackingGains, sample_time: float, *,
             name: str = "tracking") -> ct.NonlinearIOSystem:
    """Static outer-loop block (S7).

    Inputs: ``p, v, R, Omega`` (state feedback) and the reference signals.
    Outputs: ``nu`` (6) = [a_c; alpha_c], ``e_p`` [m], ``e_R`` [-].
    """
    k_p, k_v, k_R, k_omega = gain_arrays(gains)

    def output(t, x, u, params):
        y = np.empty(12)
        tracking_law(u[0:3], u[3:6], u[6:15], u[15:18], u[18:42], k_p, k_v, k_R, k_omega,
                     y[0:6], y[6:9], y[9:12])
        return y

    return ct.nlsys(None, output, name=name, dt=sample_time,
                    inputs=signals(("p", 3), ("v", 3), ("R", 9), ("Omega", 3)) + REFERENCE_OUTPUTS,
                    outputs=signals(("nu", 6), ("e_p", 3), ("e_R", 3)))


def tracking_error(sample_time: float, *, name: str = "tracking_error") -> ct.NonlinearIOSystem:
    """Static block of the true tracking errors (``tracking_errors``, S7, S19.5).

    Inputs: ``p``, ``R`` (the true state) and the reference signals.
    Outputs: ``e_p`` [m], ``e_R`` [-].
    """
    def output(t, x, u, params):
        y = np.empty(6)
        tracking_errors(u[0:3], u[3:12], u[12:36], y[0:3], y[3:6])
        return y

    return ct.nlsys(None, output, name=name, dt=sample_time,
                    inputs=signals(("p", 3), ("R", 9)) + REFERENCE_OUTPUTS,
                    outputs=signals(("e_p", 3), ("e_R", 3)))
