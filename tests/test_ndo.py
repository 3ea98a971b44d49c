"""Disturbance observer and NDI law (MODEL.md S9) against numpy."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from indindo.blocks.ndo import (disturbance_observer, ndi, ndi_law, ndo_residual, observer_decay,
                        observer_step)
from indindo.blocks.parameters import OBSERVER, PLATFORM
from indindo.blocks.plant import N_STATE, rigid_body_derivative

TS = 1e-4
G = 9.81
E3 = np.array([0.0, 0.0, 1.0])
M_N = 0.935
J_N = np.diag([1.49e-3, 1.71e-3, 2.77e-3])


def _ndi(nu, R, om, d_hat):
    w = np.empty(6)
    ndi_law(nu, R.ravel(), om, d_hat, M_N, J_N, G, w)
    return w


def test_ndi_at_identity_without_disturbance_is_m_times_a_c_plus_g():
    nu = np.array([0.3, -0.4, 1.2, 2.0, -1.0, 0.5])
    w = _ndi(nu, np.eye(3), np.zeros(3), np.zeros(6))
    np.testing.assert_allclose(w, np.concatenate([M_N * (nu[:3] + G * E3), J_N @ nu[3:]]),
                               rtol=1e-15, atol=1e-15)


def test_ndi_law_matches_numpy():
    rng = np.random.default_rng(0)
    R = Rotation.random(random_state=0).as_matrix()
    nu, om, d_hat = rng.normal(size=6), rng.normal(size=3) * 5, rng.normal(size=6)
    expected = np.concatenate([R.T @ (M_N * (nu[:3] + G * E3) - d_hat[:3]),
                               J_N @ nu[3:] + np.cross(om, J_N @ om) - d_hat[3:]])
    np.testing.assert_allclose(_ndi(nu, R, om, d_hat), expected, rtol=0, atol=1e-13)


def test_ndi_block_matches_kernel():
    rng = np.random.default_rng(1)
    R = Rotation.random(random_state=1).as_matrix()
    nu, om, d_hat = rng.normal(size=6), rng.normal(size=3), rng.normal(size=6)
    y = ndi(PLATFORM, TS).output(0.0, np.zeros(0), np.concatenate([nu, R.ravel(), om, d_hat]))
    np.testing.assert_array_equal(y, _ndi(nu, R, om, d_hat))


def test_residual_matches_numpy():
    rng = np.random.default_rng(2)
    R = Rotation.random(random_state=2).as_matrix()
    acc, om, om_dot, w_prev = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3), \
        rng.normal(size=6)
    r = np.empty(6)
    ndo_residual(acc, om, om_dot, R.ravel(), w_prev, M_N, J_N, G, r)
    expected = np.concatenate([M_N * (acc + G * E3) - R @ w_prev[:3],
                               J_N @ om_dot + np.cross(om, J_N @ om) - w_prev[3:]])
    np.testing.assert_allclose(r, expected, rtol=0, atol=1e-13)


def test_residual_of_exact_measurements_is_the_true_disturbance():
    # with m = m_n, J = J_n and exact a, Omega_dot, the residual recovers
    # d = [d_F (world); tau_ext + d_ext,tau (body)] of the plant (S3)
    R = Rotation.from_rotvec([0.2, -0.3, 0.4]).as_matrix()
    v, v_wind, om = np.array([0.5, -0.2, 0.1]), np.array([3.0, 2.0, 0.5]), np.array([0.3, -0.1,
                                                                                     0.2])
    x = np.concatenate([np.zeros(3), v, R.ravel(), om])
    w = np.array([0.2, -0.1, 9.3, 0.01, -0.02, 0.003])
    d_ext = np.array([0.1, 0.2, -0.3, 0.001, 0.0, -0.002])
    drag, r_cp = 2.0, np.array([0.0, 0.0, 0.02])
    dx = np.empty(N_STATE)
    rigid_body_derivative(x, w[:3], w[3:], v_wind, d_ext, M_N, J_N, np.linalg.inv(J_N), drag,
                          r_cp, G, dx)
    r = np.empty(6)
    ndo_residual(dx[3:6], om, dx[15:18], R.ravel(), w, M_N, J_N, G, r)
    d_F = -drag * (v - v_wind)
    expected = np.concatenate([d_F + d_ext[:3], np.cross(r_cp, R.T @ d_F) + d_ext[3:]])
    np.testing.assert_allclose(r, expected, rtol=0, atol=1e-12)


def test_observer_decay_values():
    np.testing.assert_allclose(observer_decay(OBSERVER, TS),
                               [math.exp(-30 * TS)] * 3 + [math.exp(-60 * TS)] * 3,
                               rtol=1e-15, atol=0)


def test_observer_step_response_is_exact_continuous_one():
    # constant r from d_hat_-1 = 0: d_hat_k = (1 - exp(-lambda t_k+1)) r, the continuous
    # first-order response sampled exactly (piecewise-constant r)
    decay = observer_decay(OBSERVER, TS)
    r = np.array([1.0, -2.0, 0.5, 0.01, 0.02, -0.03])
    n = 3000
    d = np.zeros(6)
    got = np.empty((n, 6))
    for k in range(n):
        nxt = np.empty(6)
        observer_step(d, r, decay, nxt)
        got[k] = d = nxt
    lam = np.array([30.0] * 3 + [60.0] * 3)
    t_next = (np.arange(n)[:, None] + 1) * TS
    np.testing.assert_allclose(got, (1 - np.exp(-lam * t_next)) * r, rtol=0, atol=1e-12)


def test_observer_block_output_is_one_step():
    R = np.eye(3)
    u = np.concatenate([np.array([0.0, 0.0, -9.81]), np.zeros(6), R.ravel(), np.zeros(6)])
    # free fall measured with zero applied wrench: r = 0
    y = disturbance_observer(PLATFORM, OBSERVER, TS).output(0.0, np.ones(6), u)
    np.testing.assert_allclose(y, observer_decay(OBSERVER, TS), rtol=1e-15, atol=0)


def test_observer_rejects_non_positive_sample_time():
    with pytest.raises(ValueError, match="sample_time"):
        observer_decay(OBSERVER, 0.0)
