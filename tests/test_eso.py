"""Extended-state observer (blocks/eso.py) against closed forms.

The observer is driven by signals of an exact point-mass / rigid-body motion written
here (nominal model = true model): ``m v' = R F_b - m g e3 + d_F`` and, about a principal
axis, ``J_ii Omega_i' = tau_i + d_tau,i`` (no gyroscopic term). For a step ``d`` the
estimate error ``e = d - z2`` obeys ``e''' + 3 w e'' + 3 w^2 e' + w^3 e = 0`` with
``e(0) = d``, ``e'(0) = 0``, ``e''(0) = -3 w^2 d`` (the observer's initial slope), so
``z2 = d (1 - e^(-w t) (1 + w t - w^2 t^2))``.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from indindo.blocks.allocation import rotation_x, rotation_y, rotation_z
from indindo.blocks.eso import (N_STATE, eso_bandwidths, eso_initial_state, eso_matrices,
                                eso_step, extended_state_observer)
from indindo.blocks.parameters import OBSERVER, PLATFORM

TS = 1e-4
M, G = PLATFORM.mass, PLATFORM.gravity
J = PLATFORM.inertia_matrix
J_INV = np.linalg.inv(J)
W = eso_bandwidths(OBSERVER)
PHI, GAMMA = eso_matrices(W, TS)
HOVER = PLATFORM.hover_wrench
E3 = np.array([0.0, 0.0, 1.0])


def _run(v, omega, R, w_applied):
    """``d_hat_k`` (n, 6) of the ESO kernel over the sampled signals (initial-state rule)."""
    state = eso_initial_state(v[0], omega[0], R[0])
    out = np.empty((len(v), 6))
    nxt = np.empty(N_STATE)
    for k in range(len(v)):
        eso_step(v[k], omega[k], R[k].ravel(), w_applied[k], state, M, J, J_INV, G, PHI, GAMMA,
                 out[k], nxt)
        state = nxt.copy()
    return out


def _triple_pole_step(w, t):
    return 1.0 - np.exp(-w * t) * (1.0 + w * t - (w * t) ** 2)


def _level(n):
    return np.tile(np.eye(3), (n, 1, 1))


# ------------------------------------------------------------------ discretisation
def test_step_matrices_equal_the_integrated_observer():
    # z' = (A - L C) z + B b + L y(t), b held, y linear from y_k-1 to y_k, integrated by
    # DOP853 at rtol 1e-12: the one-step map agrees to rtol 1e-9
    w = W[3]
    rng = np.random.default_rng(5)
    z0, b, y0, y1 = rng.normal(size=3), rng.normal(), rng.normal(), rng.normal()
    F = np.array([[-3 * w, 1.0, 0.0], [-3 * w**2, 0.0, 1.0], [-w**3, 0.0, 0.0]])
    L = np.array([3 * w, 3 * w**2, w**3])

    def rhs(t, z):
        return F @ z + np.array([b, 0.0, 0.0]) + L * (y0 + (y1 - y0) * t / TS)

    ref = solve_ivp(rhs, (0.0, TS), z0, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
    got = PHI[3] @ z0 + GAMMA[3] @ np.array([b, y0, y1])
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=0)


@pytest.mark.parametrize("axis", [0, 3])
def test_phi_has_a_triple_eigenvalue_exp_minus_w_Ts(axis):
    # char. polynomial (x - p)^3, p = exp(-w Ts): trace 3p, principal 2x2 minors 3p^2, det p^3
    P, p = PHI[axis], np.exp(-W[axis] * TS)
    minors = sum(np.linalg.det(P[np.ix_(ij, ij)]) for ij in ([0, 1], [0, 2], [1, 2]))
    np.testing.assert_allclose([np.trace(P), minors, np.linalg.det(P)],
                               [3 * p, 3 * p**2, p**3], rtol=1e-12, atol=0)


# ----------------------------------------------------------------- step responses
def test_force_step_is_the_triple_pole_response():
    # constant d_F and known input: v is linear in time, so ZOH (b) and first-order hold (y)
    # are exact and the samples equal the continuous response; atol: rounding (1e-10 N)
    n = 3000
    d_F, F_b = np.array([1.0, -2.0, 0.5]), np.array([0.2, -0.1, M * G + 0.3])
    t = np.arange(n) * TS
    v = np.array([0.4, -0.3, 0.1]) + t[:, None] * ((F_b - M * G * E3 + d_F) / M)
    w_applied = np.tile(np.concatenate([F_b, np.zeros(3)]), (n, 1))
    w_applied[0] = HOVER  # the hover wrench over [t_-1, t_0]: nothing to estimate at t_0
    got = _run(v, np.zeros((n, 3)), _level(n), w_applied)
    expected = _triple_pole_step(W[0], t)[:, None] * d_F
    np.testing.assert_allclose(got[:, :3], expected, rtol=0, atol=1e-10)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_torque_step_is_the_triple_pole_response(axis):
    # free fall, torque d about a principal axis from t_0, attitude rotating about it;
    # atol: rounding (1e-13 N m)
    n = 3000
    d_tau = 0.02
    t = np.arange(n) * TS
    om = np.zeros((n, 3))
    om[:, axis] = d_tau / J[axis, axis] * t
    rot = [rotation_x, rotation_y, rotation_z][axis]
    R = np.array([rot(a) for a in 0.5 * d_tau / J[axis, axis] * t**2])
    v = np.array([0.1, 0.2, 0.0]) - G * t[:, None] * E3
    got = _run(v, om, R, np.zeros((n, 6)))
    np.testing.assert_allclose(got[:, 3 + axis], _triple_pole_step(W[3], t) * d_tau, rtol=0,
                               atol=1e-13)


def test_estimate_is_zero_at_the_hover_start():
    n = 2
    got = _run(np.zeros((n, 3)), np.zeros((n, 3)), _level(n), np.tile(HOVER, (n, 1)))
    np.testing.assert_allclose(got[0], 0.0, rtol=0, atol=1e-15)


# -------------------------------------------------------------------------- ramps
def test_force_ramp_has_no_steady_state_error():
    # d_F = s t: zero error after 30 time constants (transient e^-30 ~ 1e-13); the first-order
    # observers lag by s / lambda = 0.067 N here. atol 1e-9 N: the first-order hold's error on
    # the quadratic velocity, O(Ts^2), and rounding
    n = 10001
    s = np.array([2.0, -1.0, 0.5])
    t = np.arange(n) * TS
    v = 0.5 * t[:, None] ** 2 * s / M
    got = _run(v, np.zeros((n, 3)), _level(n), np.tile(HOVER, (n, 1)))
    np.testing.assert_allclose(got[-1, :3], s * t[-1], rtol=0, atol=1e-9)


def test_torque_ramp_has_no_steady_state_error():
    # d_tau = s t about body x from rest; same tolerance argument (s / lambda = 8e-4 N m)
    n = 10001
    s = 0.05
    t = np.arange(n) * TS
    om = np.zeros((n, 3))
    om[:, 0] = 0.5 * s * t**2 / J[0, 0]
    got = _run(np.zeros((n, 3)), om, _level(n), np.tile(HOVER, (n, 1)))
    np.testing.assert_allclose(got[-1, 3], s * t[-1], rtol=0, atol=1e-12)


def test_rotating_thrust_error_is_within_the_trapezoid_bound():
    # constant spin w e3 (R = Rz(w t)), constant body force and d_F: the error is the
    # trapezoid's on the step-average thrust, at most Ts^2 w^2 |F_xy| / 12 = 8e-9 N, plus
    # 1e-10 N of rounding
    n = 10001
    w, F_b, d_F = 3.0, np.array([1.0, -0.5, M * G]), np.array([0.3, 0.2, -0.1])
    t = np.arange(n) * TS
    sn, cs = np.sin(w * t), np.cos(w * t)
    int_RF = np.stack([sn / w * F_b[0] - (1 - cs) / w * F_b[1],
                       (1 - cs) / w * F_b[0] + sn / w * F_b[1], t * F_b[2]], axis=1)
    v = (int_RF + t[:, None] * (d_F - M * G * E3)) / M
    R = np.array([rotation_z(w * tk) for tk in t])
    got = _run(v, np.tile([0.0, 0.0, w], (n, 1)), R,
               np.tile(np.concatenate([F_b, np.zeros(3)]), (n, 1)))
    bound = TS**2 * w**2 * np.hypot(F_b[0], F_b[1]) / 12
    np.testing.assert_allclose(got[-1, :3], d_F, rtol=0, atol=bound + 1e-10)


# --------------------------------------------------------------------------- block
def _random_block_point(seed=4):
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.normal(size=24), rotation_z(0.3).ravel()])
    u = np.concatenate([rng.normal(size=6), rotation_x(0.2).ravel(), rng.normal(size=6)])
    return x, u


def _kernel(x, u):
    d_hat, nxt = np.empty(6), np.empty(N_STATE)
    eso_step(u[0:3], u[3:6], u[6:15], u[15:21], x, M, J, J_INV, G, PHI, GAMMA, d_hat, nxt)
    return d_hat, nxt


def test_block_output_equals_kernel():
    x, u = _random_block_point()
    y = extended_state_observer(PLATFORM, OBSERVER, TS).output(0.0, x, u)
    np.testing.assert_array_equal(y, _kernel(x, u)[0])


def test_block_update_equals_kernel():
    x, u = _random_block_point()
    x_next = extended_state_observer(PLATFORM, OBSERVER, TS).dynamics(0.0, x, u)
    np.testing.assert_array_equal(x_next, _kernel(x, u)[1])


def test_block_reads_the_named_rate_signal():
    block = extended_state_observer(PLATFORM, OBSERVER, TS, omega="Omega_meas")
    assert [block.input_labels[i] for i in range(3, 6)] == [f"Omega_meas[{i}]" for i in range(3)]


@pytest.mark.parametrize("kwargs, key", [(dict(omega="1x"), "omega"),
                                         (dict(bandwidths=[30.0] * 5), "bandwidths"),
                                         (dict(bandwidths=[30.0] * 5 + [0.0]), "bandwidths")])
def test_block_rejects_bad_arguments(kwargs, key):
    with pytest.raises(ValueError, match=key):
        extended_state_observer(PLATFORM, OBSERVER, TS, **kwargs)


def test_block_rejects_non_positive_sample_time():
    with pytest.raises(ValueError, match="sample_time"):
        extended_state_observer(PLATFORM, OBSERVER, -1e-4)



def test_gyroscopic_term_error_is_the_trapezoid_error(gyroscopic_run):
    # the rate is linear in time (first-order hold exact), so the steady estimate carries the
    # trapezoid's error on G alone (6e-10 N m here; the end-point rule G(Omega_k) would err by
    # Ts/2 |G'| ~ 1e-5 N m). atol 1e-12 N m: rounding at |Omega| = 20 rad/s, transient e^-60
    n = 10001
    om, w_applied, expected = gyroscopic_run(n, J, TS, HOVER)
    got = _run(np.zeros((n, 3)), om, _level(n), w_applied)
    np.testing.assert_allclose(got[-1, 3:], expected, rtol=0, atol=1e-12)
