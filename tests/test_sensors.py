"""IMU block (MODEL.md S5)."""

import numpy as np

from indindo.blocks.parameters import SENSOR_QUALITIES, SensorQuality
from indindo.blocks.sensors import imu, imu_measure

TS = 1e-4


def test_imu_adds_equal_axis_bias_and_noise():
    q = SENSOR_QUALITIES["low_quality"]
    acc, omega = np.array([0.1, -0.2, 0.3]), np.array([0.01, 0.02, -0.03])
    n_a, n_g = np.array([0.05, -0.01, 0.02]), np.array([-0.002, 0.001, 0.003])
    y = imu(q, TS).output(0.0, np.zeros(0), np.concatenate([acc, omega, n_a, n_g]))
    np.testing.assert_allclose(y, np.concatenate([acc + 1.0 * np.ones(3) + n_a,
                                                  omega + 0.05 * np.ones(3) + n_g]),
                               rtol=0, atol=1e-15)


def test_ideal_imu_passes_true_signals():
    u = np.random.default_rng(0).normal(size=6)
    y = imu(SENSOR_QUALITIES["ideal"], TS).output(0.0, np.zeros(0),
                                                  np.concatenate([u, np.zeros(6)]))
    np.testing.assert_array_equal(y, u)


def test_imu_kernel_with_bias_only():
    acc_m, om_m = np.empty(3), np.empty(3)
    imu_measure(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), 0.01, 0.001, acc_m, om_m)
    np.testing.assert_allclose(np.concatenate([acc_m, om_m]), [0.01] * 3 + [0.001] * 3,
                               rtol=1e-15, atol=0)


def test_imu_block_ports():
    sys = imu(SensorQuality(), TS)
    assert (sys.input_labels[0], sys.input_labels[-1], sys.output_labels) == (
        "acc[0]", "n_gyro[2]",
        ["acc_meas[0]", "acc_meas[1]", "acc_meas[2]",
         "Omega_meas[0]", "Omega_meas[1]", "Omega_meas[2]"])
