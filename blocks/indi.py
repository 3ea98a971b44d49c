"""INDI in wrench space (MODEL.md S8)."""

from __future__ import annotations

import numpy as np

from ._jit import kernel
from ._lazy import control as ct
from .linalg3 import add_mat3_vec, add_rot_t_vec
from .parameters import Platform
from .signals import signals, vec

__all__ = ["indi_law", "indi"]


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
    w[0], w[1], w[2] = add_rot_t_vec(w_f[0], w_f[1], w_f[2], R, d0, d1, d2)
    a0 = nu[3] - omega_dot_f[0]
    a1 = nu[4] - omega_dot_f[1]
    a2 = nu[5] - omega_dot_f[2]
    w[3], w[4], w[5] = add_mat3_vec(w_f[3], w_f[4], w_f[5], inertia_n, a0, a1, a2)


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
