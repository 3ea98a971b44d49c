"""INDI law (MODEL.md S8) against numpy."""

import numpy as np
from scipy.spatial.transform import Rotation

from indindo.blocks.indi import indi, indi_law
from indindo.blocks.parameters import PLATFORM

TS = 1e-4
M_N = 0.935
J_N = np.diag([1.49e-3, 1.71e-3, 2.77e-3])


def _numpy_indi(nu, R, acc_f, om_dot_f, w_f):
    Minv = np.zeros((6, 6))
    Minv[:3, :3], Minv[3:, 3:] = M_N * R.T, J_N
    return w_f + Minv @ (nu - np.concatenate([acc_f, om_dot_f]))


def _random_inputs(seed=0):
    rng = np.random.default_rng(seed)
    R = Rotation.random(random_state=seed).as_matrix()
    return rng.normal(size=6), R, rng.normal(size=3), rng.normal(size=3) * 10, \
        rng.normal(size=6)


def test_indi_law_matches_numpy():
    nu, R, acc_f, om_dot_f, w_f = _random_inputs()
    w = np.empty(6)
    indi_law(nu, R.ravel(), acc_f, om_dot_f, w_f, M_N, J_N, w)
    np.testing.assert_allclose(w, _numpy_indi(nu, R, acc_f, om_dot_f, w_f), rtol=0, atol=1e-13)


def test_indi_keeps_wrench_when_acceleration_is_achieved():
    # ydot_f = nu: the increment vanishes and w = w_f
    nu, R, _, _, w_f = _random_inputs(1)
    w = np.empty(6)
    indi_law(nu, R.ravel(), nu[:3].copy(), nu[3:].copy(), w_f, M_N, J_N, w)
    np.testing.assert_allclose(w, w_f, rtol=0, atol=1e-15)


def test_indi_increment_from_free_fall_is_the_weight():
    # R = I, w_f = 0, measured free fall acc_f = -g e3, nu = 0: the increment is m_n g e3
    w = np.empty(6)
    indi_law(np.zeros(6), np.eye(3).ravel(), np.array([0, 0, -9.81]), np.zeros(3), np.zeros(6),
             M_N, J_N, w)
    np.testing.assert_allclose(w, [0, 0, M_N * 9.81, 0, 0, 0], rtol=1e-15, atol=0)


def test_indi_block_matches_numpy():
    nu, R, acc_f, om_dot_f, w_f = _random_inputs(2)
    y = indi(PLATFORM, TS).output(0.0, np.zeros(0),
                                  np.concatenate([nu, R.ravel(), acc_f, om_dot_f, w_f]))
    np.testing.assert_allclose(y, _numpy_indi(nu, R, acc_f, om_dot_f, w_f), rtol=0, atol=1e-13)
