"""Outer-loop tracking law (MODEL.md S7) against numpy."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from indindo.blocks.parameters import TrackingGains
from indindo.blocks.tracking import attitude_error, gain_arrays, tracking, tracking_law

TS = 1e-4
K_P, K_V, K_R, K_OM = (np.array(g) for g in
                       [(15.5, 35, 16.7), (9.5, 38, 13.5), (3.2, 3.5, 6.6), (14, 15, 26)])


def _vee(M):
    return np.array([M[2, 1], M[0, 2], M[1, 0]])


def _numpy_law(p, v, R, om, p_r, v_r, a_r, R_r, om_r, om_r_dot):
    e_p, e_v = p - p_r, v - v_r
    e_R = 0.5 * _vee(R_r.T @ R - R.T @ R_r)
    e_om = om - R.T @ R_r @ om_r
    return (np.concatenate([a_r - K_V * e_v - K_P * e_p, om_r_dot - K_OM * e_om - K_R * e_R]),
            e_p, e_R)


def _kernel(p, v, R, om, ref):
    nu, e_p, e_R = np.empty(6), np.empty(3), np.empty(3)
    tracking_law(p, v, R.ravel(), om, ref, K_P, K_V, K_R, K_OM, nu, e_p, e_R)
    return nu, e_p, e_R


@pytest.fixture(scope="module")
def random_point():
    rng = np.random.default_rng(5)
    R, R_r = Rotation.random(2, random_state=6).as_matrix()
    p, v, om, p_r, v_r, a_r, om_r, om_r_dot = rng.normal(size=(8, 3))
    ref = np.concatenate([p_r, v_r, a_r, R_r.ravel(), om_r, om_r_dot])
    return (p, v, R, om, ref), (p, v, R, om, p_r, v_r, a_r, R_r, om_r, om_r_dot)


def test_tracking_law_matches_numpy_nu(random_point):
    args, full = random_point
    np.testing.assert_allclose(_kernel(*args)[0], _numpy_law(*full)[0], rtol=0, atol=1e-12)


def test_tracking_law_matches_numpy_errors(random_point):
    args, full = random_point
    got, expected = _kernel(*args), _numpy_law(*full)
    np.testing.assert_allclose(np.concatenate(got[1:]), np.concatenate(expected[1:]),
                               rtol=0, atol=1e-14)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_attitude_error_is_sine_of_angle_about_axis(axis):
    # R = exp(a hat(n)), R_r = I: e_R = sin(a) n
    a = 0.7
    n = np.eye(3)[axis]
    R = Rotation.from_rotvec(a * n).as_matrix()
    e_R = np.empty(3)
    attitude_error(R.ravel(), np.eye(3).ravel(), e_R)
    np.testing.assert_allclose(e_R, math.sin(a) * n, rtol=0, atol=1e-15)


def test_hover_at_reference_gives_zero_nu_beyond_feedforward():
    ref = np.concatenate([[1, 2, 3], [0.1, 0.2, 0.3], [0.5, -0.5, 0.0], np.eye(3).ravel(),
                          np.zeros(3), np.zeros(3)])
    nu, _, _ = _kernel(np.array([1.0, 2, 3]), np.array([0.1, 0.2, 0.3]), np.eye(3),
                       np.zeros(3), ref)
    np.testing.assert_allclose(nu, [0.5, -0.5, 0, 0, 0, 0], rtol=0, atol=1e-15)


def test_tracking_block_uses_gain_presets(random_point):
    (p, v, R, om, ref), full = random_point
    sys = tracking(TrackingGains(), TS)
    y = sys.output(0.0, np.zeros(0), np.concatenate([p, v, R.ravel(), om, ref]))
    nu, e_p, e_R = _numpy_law(*full)
    np.testing.assert_allclose(y, np.concatenate([nu, e_p, e_R]), rtol=0, atol=1e-12)


def test_gain_arrays_order():
    got = np.concatenate(gain_arrays(TrackingGains()))
    np.testing.assert_array_equal(got, np.concatenate([K_P, K_V, K_R, K_OM]))
