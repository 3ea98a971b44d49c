"""IMU: accelerometer and gyro with bias and exogenous white noise (MODEL.md S5, S16).

``imu_measure`` is the paper's IMU: the accelerometer reads the world-frame acceleration
``p_ddot``. ``specific_force_measure`` is a real accelerometer (S16): it reads the
body-frame specific force ``f = R^T (p_ddot + g e3)``, and ``world_acceleration`` is the
inverse the laws use, ``p_ddot = R f - g e3``.

The noise enters the diagram as an input sequence (drawn by ``blocks.exogenous``),
never inside the block, so a realisation is fixed by its seed alone.
"""

from __future__ import annotations

import numpy as np

from ._jit import kernel
from ._lazy import control as ct
from .linalg3 import inline, rot_t_vec, rot_vec
from .parameters import SensorQuality
from .signals import signals, vec

__all__ = ["imu_measure", "imu", "specific_force_measure", "world_acceleration",
           "specific_force_imu"]


@kernel
def imu_measure(acc, omega, noise_acc, noise_gyro, bias_acc, bias_gyro, acc_meas, omega_meas):
    """``a_meas = p_ddot + b_a [1,1,1] + n_a``, ``Omega_meas = Omega + b_g [1,1,1] + n_g`` (S5)."""
    for i in range(3):
        acc_meas[i] = acc[i] + bias_acc + noise_acc[i]
        omega_meas[i] = omega[i] + bias_gyro + noise_gyro[i]


def imu(sensor: SensorQuality, sample_time: float, *, name: str = "imu") -> ct.NonlinearIOSystem:
    """Static IMU block (S5).

    Inputs: ``acc`` true acceleration [m/s^2], ``Omega`` true rate [rad/s],
    ``n_acc``, ``n_gyro`` noise samples (already scaled by the standard deviation).
    Outputs: ``acc_meas`` [m/s^2], ``Omega_meas`` [rad/s].
    """
    b_a, b_g = float(sensor.bias_acc), float(sensor.bias_gyro)

    def output(t, x, u, params):
        y = np.empty(6)
        imu_measure(u[0:3], u[3:6], u[6:9], u[9:12], b_a, b_g, y[0:3], y[3:6])
        return y

    return ct.nlsys(None, output, name=name, dt=sample_time,
                    inputs=signals(("acc", 3), ("Omega", 3), ("n_acc", 3), ("n_gyro", 3)),
                    outputs=vec("acc_meas", 3) + vec("Omega_meas", 3))


@kernel
def specific_force_measure(acc, R, omega, noise_acc, noise_gyro, bias_acc, bias_gyro, gravity,
                           f_meas, omega_meas):
    """A real IMU (S16): ``f_meas = R^T (p_ddot + g e3) + b_a [1,1,1] + n_a`` (body frame),
    ``Omega_meas = Omega + b_g [1,1,1] + n_g``.

    ``acc`` : (3,) world acceleration ``p_ddot`` [m/s^2]; ``R`` : (9,) row-major attitude
    (body to world); ``gravity`` : g [m/s^2]. The bias and the noise are body-frame, one
    value per axis as in ``imu_measure``. At rest with ``R = I`` it reads ``(0, 0, +g)``.
    """
    f0, f1, f2 = rot_t_vec(R, acc[0], acc[1], acc[2] + gravity)
    f_meas[0] = f0 + bias_acc + noise_acc[0]
    f_meas[1] = f1 + bias_acc + noise_acc[1]
    f_meas[2] = f2 + bias_acc + noise_acc[2]
    for i in range(3):
        omega_meas[i] = omega[i] + bias_gyro + noise_gyro[i]


@inline
def world_acceleration(R, f0, f1, f2, gravity, at=0):
    """``p_ddot = R f - g e3`` (S16): the world acceleration a specific force implies.

    ``R`` : row-major attitude at ``R[at:at+9]``; returns a tuple of three floats.
    """
    a0, a1, a2 = rot_vec(R, f0, f1, f2, at)
    return a0, a1, a2 - gravity


def specific_force_imu(sensor: SensorQuality, gravity: float, sample_time: float, *,
                       name: str = "imu") -> ct.NonlinearIOSystem:
    """Static real-IMU block (S16).

    Inputs: ``acc`` true world acceleration [m/s^2], ``R`` row-major attitude (9),
    ``Omega`` true rate [rad/s], ``n_acc``, ``n_gyro`` noise samples (scaled).
    Outputs: ``f_meas`` body-frame specific force [m/s^2], ``Omega_meas`` [rad/s].
    """
    b_a, b_g, g = float(sensor.bias_acc), float(sensor.bias_gyro), float(gravity)

    def output(t, x, u, params):
        y = np.empty(6)
        specific_force_measure(u[0:3], u[3:12], u[12:15], u[15:18], u[18:21], b_a, b_g, g,
                               y[0:3], y[3:6])
        return y

    return ct.nlsys(None, output, name=name, dt=sample_time,
                    inputs=signals(("acc", 3), ("R", 9), ("Omega", 3), ("n_acc", 3),
                                   ("n_gyro", 3)),
                    outputs=vec("f_meas", 3) + vec("Omega_meas", 3))
