"""INDI in wrench space (MODEL.md S8)."""

from __future__ import annotations

import control as ct
import numpy as np

from ._jit import kernel
from .parameters import Platform
from .signals import signals, vec


@kernel
def indi_law(nu, R, acc_f, omega_dot_f, w_f, mass_n, inertia_n, w):
    """``w_k = w_f,k + blkdiag(m_n R^T, J_n) (nu_k - ydot_f,k)`` (S8).

    Parameters
    ----------
    nu : (6,) virtual accelerations [a_c; alpha_c].  R : (9,) row-major attitude.
    acc_f : (3,) filtered accelerometer [m/s^2].  omega_dot_f : (3,) derivative of the
    filtered gyro [rad/s^2].  w_f : (6,) filtered (or last) applied wrench.
    mass_n : nominal mass.  inertia_n : (3, 3) nominal inertia.  w : (6,) result.
    """
    d0 = mass_n * (nu[0] - acc_f[0])
    d1 = mass_n * (nu[1] - acc_f[1])
    d2 = mass_n * (nu[2] - acc_f[2])
    for i in range(3):
        w[i] = w_f[i] + R[i] * d0 + R[3 + i] * d1 + R[6 + i] * d2
    a0 = nu[3] - omega_dot_f[0]
    a1 = nu[4] - omega_dot_f[1]
    a2 = nu[5] - omega_dot_f[2]
    for i in range(3):
        w[3 + i] = w_f[3 + i] + inertia_n[i, 0] * a0 + inertia_n[i, 1] * a1 + inertia_n[i, 2] * a2


def indi(platform: Platform, sample_time: float, *, name: str = "indi") -> ct.NonlinearIOSystem:
    """Static INDI law block with the nominal model (S8).

    Inputs: ``nu`` (6), ``R`` (9), ``acc_f`` (3), ``Omega_dot_f`` (3), ``w_f`` (6).
    Outputs: ``w`` (6) commanded wrench [N, N m].
    """
    m_n, J_n = float(platform.mass), platform.inertia_matrix

    def output(t, x, u, params):
        w = np.empty(6)
        indi_law(u[0:6], u[6:15], u[15:18], u[18:21], u[21:27], m_n, J_n, w)
        return w

    return ct.nlsys(None, output, name=name, dt=sample_time,
                    inputs=signals(("nu", 6), ("R", 9), ("acc_f", 3), ("Omega_dot_f", 3),
                                   ("w_f", 6)),
                    outputs=vec("w", 6))
