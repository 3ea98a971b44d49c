"""IMU block (MODEL.md S5) and the specific-force accelerometer (S16)."""

import numpy as np
from numba import njit

from indindo.blocks.parameters import PLATFORM, SENSOR_QUALITIES, SensorQuality
from indindo.blocks.sensors import (imu, imu_measure, specific_force_imu,
                                    specific_force_measure, world_acceleration)

TS = 1e-4
G = PLATFORM.gravity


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


# ------------------------------------------------------- real accelerometer (S16)
def _rotation(seed: int) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=4)
    a, b, c, d = q / np.linalg.norm(q)
    return np.array([[a*a + b*b - c*c - d*d, 2*(b*c - a*d), 2*(b*d + a*c)],
                     [2*(b*c + a*d), a*a - b*b + c*c - d*d, 2*(c*d - a*b)],
                     [2*(b*d - a*c), 2*(c*d + a*b), a*a - b*b - c*c + d*d]])


def _specific_force(acc, R, bias_acc=0.0, noise=np.zeros(3)):
    f, om = np.empty(3), np.empty(3)
    specific_force_measure(acc, R.ravel(), np.zeros(3), noise, np.zeros(3), bias_acc, 0.0,
                           G, f, om)
    return f


def test_specific_force_at_hover_reads_plus_g_along_body_z():
    np.testing.assert_array_equal(_specific_force(np.zeros(3), np.eye(3)), [0.0, 0.0, G])


def test_specific_force_at_rest_tilted_is_gravity_in_body_frame():
    # at rest f = R^T g e3: its norm is g whatever the attitude
    R = _rotation(1)
    np.testing.assert_allclose(_specific_force(np.zeros(3), R), R.T @ [0.0, 0.0, G],
                               rtol=0, atol=1e-14)


def test_specific_force_in_free_fall_is_zero():
    f = _specific_force(np.array([0.0, 0.0, -G]), _rotation(2))
    np.testing.assert_allclose(f, 0.0, rtol=0, atol=1e-15)


def test_specific_force_bias_and_noise_are_body_frame():
    R, acc = _rotation(3), np.array([0.4, -1.1, 0.7])
    noise = np.array([0.02, -0.03, 0.01])
    np.testing.assert_allclose(_specific_force(acc, R, 0.5, noise),
                               R.T @ (acc + [0.0, 0.0, G]) + 0.5 + noise, rtol=0, atol=1e-14)


@njit
def _world(R, f, g):
    return world_acceleration(R, f[0], f[1], f[2], g)


def test_world_acceleration_inverts_the_specific_force():
    R, acc = _rotation(4), np.array([1.5, -0.3, 2.2])
    f = _specific_force(acc, R)
    np.testing.assert_allclose(_world(R.ravel(), f, G), acc, rtol=0, atol=1e-14)


def test_specific_force_imu_block_matches_kernel():
    R, acc = _rotation(5), np.array([0.2, 0.1, -0.4])
    q = SENSOR_QUALITIES["low_quality"]
    omega, n_a, n_g = np.array([0.1, -0.2, 0.3]), np.full(3, 0.01), np.full(3, -0.002)
    y = specific_force_imu(q, G, TS).output(
        0.0, np.zeros(0), np.concatenate([acc, R.ravel(), omega, n_a, n_g]))
    np.testing.assert_allclose(y, np.concatenate([R.T @ (acc + [0, 0, G]) + 1.0 + n_a,
                                                  omega + 0.05 + n_g]), rtol=0, atol=1e-14)
