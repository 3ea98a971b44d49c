"""Inline 3x3 helpers and the kernels written with them (bitwise against the spelled-out sums).

The reference formulas below are plain Python with the evaluation order the kernels
had when they wrote every product out element by element; the kernels must reproduce
them exactly (``==``), so both engines keep agreeing to the bit.
"""

import numpy as np
import pytest
from indindo.blocks._jit import driver
from scipy.spatial.transform import Rotation

from indindo.blocks.indi import indi_law
from indindo.blocks.linalg3 import (add_mat3_vec, add_rot_t_vec, cross, gyroscopic, mat3_vec,
                                    rot_t_vec, rot_vec)
from indindo.blocks.ndo import ndi_law, ndo_residual
from indindo.blocks.plant import rigid_body_derivative, translational_acceleration
from indindo.blocks.tracking import tracking_law

N_DRAWS = 3000


@pytest.fixture(scope="module")
def draws():
    """Random rotations, full (non-diagonal) 3x3 matrices and vectors of mixed scale."""
    rng = np.random.default_rng(13)
    R = Rotation.random(N_DRAWS, random_state=13).as_matrix().reshape(N_DRAWS, 9)
    M = rng.normal(size=(N_DRAWS, 3, 3)) * 10.0 ** rng.integers(-4, 2, size=(N_DRAWS, 1, 1))
    V = rng.normal(size=(N_DRAWS, 8, 6)) * 10.0 ** rng.integers(-3, 3, size=(N_DRAWS, 8, 1))
    return R, M, V


@driver
def _helpers(R, M, a, b):
    return (mat3_vec(M, a[0], a[1], a[2]), rot_vec(R, a[0], a[1], a[2]),
            rot_t_vec(R, a[0], a[1], a[2]), cross(a[0], a[1], a[2], b[0], b[1], b[2]),
            gyroscopic(M, a[0], a[1], a[2]),
            add_mat3_vec(b[0], b[1], b[2], M, a[0], a[1], a[2]),
            add_rot_t_vec(b[0], b[1], b[2], R, a[0], a[1], a[2]))


# ----------------------------------------------------------- spelled-out reference formulas
def _mv(M, x):
    return [M[i][0] * x[0] + M[i][1] * x[1] + M[i][2] * x[2] for i in range(3)]


def _rv(R, x):
    return [R[3 * i] * x[0] + R[3 * i + 1] * x[1] + R[3 * i + 2] * x[2] for i in range(3)]


def _rtv(R, x):
    return [R[i] * x[0] + R[3 + i] * x[1] + R[6 + i] * x[2] for i in range(3)]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _old_ndo_residual(acc, om, om_dot, R, w_prev, m, J, g):
    r = [m * acc[i] - _rv(R, w_prev)[i] for i in range(3)]
    r[2] += m * g
    gy = _cross(om, _mv(J, om))
    jd = _mv(J, om_dot)
    return r + [jd[i] - w_prev[3 + i] + gy[i] for i in range(3)]


def _old_ndi_law(nu, R, om, d_hat, m, J, g):
    f = [m * nu[0] - d_hat[0], m * nu[1] - d_hat[1], m * (nu[2] + g) - d_hat[2]]
    gy = _cross(om, _mv(J, om))
    ja = _mv(J, nu[3:6])
    return _rtv(R, f) + [ja[i] - d_hat[3 + i] + gy[i] for i in range(3)]


def _old_indi_law(nu, R, acc_f, om_dot_f, w_f, m, J):
    d = [m * (nu[i] - acc_f[i]) for i in range(3)]
    a = [nu[3 + i] - om_dot_f[i] for i in range(3)]
    return ([w_f[i] + R[i] * d[0] + R[3 + i] * d[1] + R[6 + i] * d[2] for i in range(3)]
            + [w_f[3 + i] + J[i][0] * a[0] + J[i][1] * a[1] + J[i][2] * a[2] for i in range(3)])


def _old_derivative(x, fb, tb, vw, de, m, J, Ji, drag, rcp, g):
    R, om = x[6:15], x[15:18]
    thrust = _rv(R, fb)
    acc = [(thrust[i] - drag * (x[3 + i] - vw[i]) + de[i]) / m for i in range(3)]
    acc[2] -= g
    rdot = []
    for i in range(3):
        rdot += _cross(R[3 * i:3 * i + 3], om)
    f = [-drag * (x[3 + i] - vw[i]) for i in range(3)]
    b = _rtv(R, f)
    gy = _cross(om, _mv(J, om))
    c = _cross(rcp, b)
    t = [-gy[i] + tb[i] + c[i] + de[3 + i] for i in range(3)]
    return list(x[3:6]) + acc + rdot + _mv(Ji, t)


def _old_tracking(p, v, R, om, ref, kp, kv, kR, kw):
    R_r = ref[9:18]
    E = [[sum(R_r[3 * k + i] * R[3 * k + j] for k in range(3)) for j in range(3)]
         for i in range(3)]
    e_R = [0.5 * (E[2][1] - E[1][2]), 0.5 * (E[0][2] - E[2][0]), 0.5 * (E[1][0] - E[0][1])]
    w = _rv(R_r, ref[18:21])
    bw = _rtv(R, w)
    nu = [ref[6 + i] - kv[i] * (v[i] - ref[3 + i]) - kp[i] * (p[i] - ref[i]) for i in range(3)]
    nu += [ref[21 + i] - kw[i] * (om[i] - bw[i]) - kR[i] * e_R[i] for i in range(3)]
    return nu, e_R


# --------------------------------------------------------------------------- tests
def test_helpers_equal_spelled_out_sums_bitwise(draws):
    R, M, V = draws
    for k in range(N_DRAWS):
        a, b = V[k, 0, :3], V[k, 0, 3:]
        got = [list(t) for t in _helpers(R[k], M[k], a, b)]
        expected = [_mv(M[k], a), _rv(R[k], a), _rtv(R[k], a), _cross(a, b),
                    _cross(a, _mv(M[k], a)),
                    [b[i] + M[k][i][0] * a[0] + M[k][i][1] * a[1] + M[k][i][2] * a[2]
                     for i in range(3)],
                    [b[i] + R[k][i] * a[0] + R[k][3 + i] * a[1] + R[k][6 + i] * a[2]
                     for i in range(3)]]
        assert got == expected, k


def test_rot_helpers_are_R_and_R_transpose():
    R = Rotation.from_rotvec([0.3, -1.1, 0.7]).as_matrix()
    x = np.array([0.4, -2.0, 1.5])
    got = np.array([rot_vec(R.ravel(), *x), rot_t_vec(R.ravel(), *x)])
    np.testing.assert_allclose(got, [R @ x, R.T @ x], rtol=0, atol=1e-15)


def test_ndo_residual_bitwise(draws):
    R, M, V = draws
    r = np.empty(6)
    for k in range(N_DRAWS):
        m, g = 0.5 + abs(V[k, 7, 0]), 9.81
        ndo_residual(V[k, 1, :3], V[k, 1, 3:], V[k, 2, :3], R[k], V[k, 3], m, M[k], g, r)
        assert list(r) == _old_ndo_residual(V[k, 1, :3], V[k, 1, 3:], V[k, 2, :3], R[k],
                                            V[k, 3], m, M[k], g), k


def test_ndi_law_bitwise(draws):
    R, M, V = draws
    w = np.empty(6)
    for k in range(N_DRAWS):
        m, g = 0.5 + abs(V[k, 7, 0]), 9.81
        ndi_law(V[k, 1], R[k], V[k, 2, :3], V[k, 3], m, M[k], g, w)
        assert list(w) == _old_ndi_law(V[k, 1], R[k], V[k, 2, :3], V[k, 3], m, M[k], g), k


def test_indi_law_bitwise(draws):
    R, M, V = draws
    w = np.empty(6)
    for k in range(N_DRAWS):
        m = 0.5 + abs(V[k, 7, 0])
        indi_law(V[k, 1], R[k], V[k, 2, :3], V[k, 2, 3:], V[k, 3], m, M[k], w)
        assert list(w) == _old_indi_law(V[k, 1], R[k], V[k, 2, :3], V[k, 2, 3:], V[k, 3], m,
                                        M[k]), k


def test_rigid_body_derivative_bitwise(draws):
    R, M, V = draws
    dx, acc = np.empty(18), np.empty(3)
    for k in range(N_DRAWS):
        x = np.concatenate([V[k, 4, :6], R[k], V[k, 4, 3:]])
        Ji = np.linalg.inv(M[k])
        m, drag, g = 0.5 + abs(V[k, 7, 0]), abs(V[k, 7, 1]), 9.81
        args = (x, V[k, 5, :3], V[k, 5, 3:], V[k, 6, :3], V[k, 3], m, M[k], Ji, drag,
                V[k, 6, 3:], g)
        rigid_body_derivative(*args, dx)
        translational_acceleration(x, V[k, 5, :3], V[k, 6, :3], V[k, 3], m, drag, g, acc)
        expected = _old_derivative(*args)
        assert list(dx) == expected and list(acc) == expected[3:6], k


def test_tracking_law_bitwise(draws):
    R, M, V = draws
    nu, e_p, e_R = np.empty(6), np.empty(3), np.empty(3)
    for k in range(N_DRAWS):
        ref = np.concatenate([V[k, 1], V[k, 2, :3], R[(k + 1) % N_DRAWS], V[k, 3]])
        gains = [np.abs(V[k, 4 + j, :3]) for j in range(4)]
        tracking_law(V[k, 5, :3], V[k, 5, 3:], R[k], V[k, 6, :3], ref, *gains, nu, e_p, e_R)
        exp_nu, exp_e_R = _old_tracking(V[k, 5, :3], V[k, 5, 3:], R[k], V[k, 6, :3], ref,
                                        *gains)
        assert list(nu) == exp_nu and list(e_R) == exp_e_R, k


def test_rotation_at_an_offset_equals_the_rotation_sliced_out_bitwise(draws):
    R, _, V = draws
    for k in range(50):
        x = np.concatenate([V[k, 0], R[k], V[k, 1, :3]])
        a = V[k, 2, :3]
        assert (rot_vec(x, *a, 6) == rot_vec(R[k], *a)
                and rot_t_vec(x, *a, 6) == rot_t_vec(R[k], *a)), k
