"""IMU: accelerometer and gyro with bias and exogenous white noise (MODEL.md S5).

The noise enters the diagram as an input sequence (drawn by ``blocks.exogenous``),
never inside the block, so a realisation is fixed by its seed alone.
"""

from __future__ import annotations

import control as ct
import numpy as np

from ._jit import kernel
from .parameters import SensorQuality
from .signals import signals, vec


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
