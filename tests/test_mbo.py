"""Momentum-based wrench observer (blocks/mbo.py) against closed forms.

The observer is driven by signals of an exact point-mass / rigid-body motion written
here: ``m v' = R F_b - m g e3 + d_F`` and, about a principal axis, ``J_ii Omega_i' =
tau_i + d_tau,i`` (the gyroscopic term vanishes), with the nominal model equal to the
true one. ``w_applied`` at step k is the wrench held over ``[t_k-1, t_k]``.
"""

import numpy as np
import pytest

from indindo.blocks.allocation import rotation_x, rotation_y, rotation_z
from indindo.blocks.mbo import (N_STATE, momentum_observer, momentum_observer_initial_state,
                                momentum_observer_step)
from indindo.blocks.ndo import ndo_residual, observer_decay, observer_step
from indindo.blocks.parameters import OBSERVER, PLATFORM

TS = 1e-4
M, G = PLATFORM.mass, PLATFORM.gravity
J = PLATFORM.inertia_matrix
K = np.array([OBSERVER.force_bandwidth] * 3 + [OBSERVER.torque_bandwidth] * 3)
HOVER = PLATFORM.hover_wrench
E3 = np.array([0.0, 0.0, 1.0])


def _run(v, omega, R, w_applied):
    """``d_hat_k`` (n, 6) of the observer kernel over the sampled signals (initial-state rule)."""
    decay = observer_decay(OBSERVER, TS)
    state = momentum_observer_initial_state(v[0], omega[0], R[0])
    out = np.empty((len(v), 6))
    nxt = np.empty(N_STATE)
    for k in range(len(v)):
        momentum_observer_step(v[k], omega[k], R[k].ravel(), w_applied[k], state, M, J, G, TS,
                               decay, out[k], nxt)
        state = nxt.copy()
    return out


def _hover_start(n, wrench):
    """``w_applied``: the hover wrench over ``[t_-1, t_0]``, then ``wrench`` from t_0 on."""
    w = np.tile(np.asarray(wrench, dtype=float), (n, 1))
    w[0] = HOVER
    return w


def _force_step(n, d_F, F_b):
    """Exact samples for R = I, Omega = 0 and a constant force imbalance from t_0."""
    t = np.arange(n) * TS
    v0 = np.array([0.4, -0.3, 0.1])
    v = v0 + t[:, None] * ((F_b - M * G * E3 + d_F) / M)
    return t, v, np.zeros((n, 3)), np.tile(np.eye(3), (n, 1, 1))


# ----------------------------------------------------------------- step responses
def test_force_step_is_first_order_with_time_constant_1_over_K():
    # a step d_F from t_0 is seen from t_1 on (momentum change over [t_0, t_1]); for a
    # disturbance held over each step the ZOH filter is exact: r_k = (1 - exp(-K t_k)) d.
    # tolerance: the 1/Ts-amplified rounding of the velocity difference (m eps |v| / Ts < 1e-11 N)
    n = 3000
    d_F, F_b = np.array([1.0, -2.0, 0.5]), np.array([0.2, -0.1, M * G + 0.3])
    t, v, om, R = _force_step(n, d_F, F_b)
    got = _run(v, om, R, _hover_start(n, np.concatenate([F_b, np.zeros(3)])))
    expected = (1.0 - np.exp(-K[0] * t))[:, None] * d_F
    np.testing.assert_allclose(got[:, :3], expected, rtol=0, atol=1e-11)


def test_force_step_estimate_is_zero_at_the_hover_start():
    n = 3
    d_F, F_b = np.array([1.0, -2.0, 0.5]), np.array([0.2, -0.1, M * G + 0.3])
    t, v, om, R = _force_step(n, d_F, F_b)
    got = _run(v, om, R, _hover_start(n, np.concatenate([F_b, np.zeros(3)])))
    assert np.all(got[0] == 0.0)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_torque_step_is_first_order_with_time_constant_1_over_K(axis):
    # free fall (F_b = 0), torque d about a principal axis from t_0: Omega = (d/J_ii) t e_i,
    # attitude R = exp(theta hat(e_i)), theta = d t^2 / (2 J_ii); tolerance as for the force
    n = 3000
    d_tau = 0.02
    t = np.arange(n) * TS
    om = np.zeros((n, 3))
    om[:, axis] = d_tau / J[axis, axis] * t
    theta = 0.5 * d_tau / J[axis, axis] * t**2
    rot = [rotation_x, rotation_y, rotation_z][axis]
    R = np.array([rot(a) for a in theta])
    v = np.array([0.1, 0.2, 0.0]) - G * t[:, None] * E3
    w = np.zeros((n, 6))
    got = _run(v, om, R, w)
    expected = (1.0 - np.exp(-K[3] * t)) * d_tau
    np.testing.assert_allclose(got[:, 3 + axis], expected, rtol=0, atol=1e-11)


# -------------------------------------------------------------------------- ramps
def test_force_ramp_lags_by_slope_over_K():
    # d_F = s t: e_k is the step average s (t_k - Ts/2), and the ZOH filter's steady state
    # lags it by s Ts e^-x / (1 - e^-x), x = K Ts: in all s/K + s K Ts^2 / 12 (rtol (K Ts)^2/12
    # = 8e-7 at K = 30); checked after 30 time constants (transient e^-30)
    n = 10001
    s = np.array([2.0, -1.0, 0.5])
    t = np.arange(n) * TS
    v = 0.5 * t[:, None] ** 2 * s / M
    got = _run(v, np.zeros((n, 3)), np.tile(np.eye(3), (n, 1, 1)), _hover_start(n, HOVER))
    lag = s * t[-1] - got[-1, :3]
    np.testing.assert_allclose(lag, s / K[0], rtol=1e-5, atol=0)


def test_torque_ramp_lags_by_slope_over_K():
    # d_tau = s t about body x from rest: Omega_x = s t^2 / (2 J_xx); F_b = hover, R = I
    # (the force channel is not read); same tolerance argument as for the force
    n = 10001
    s = 0.05
    t = np.arange(n) * TS
    om = np.zeros((n, 3))
    om[:, 0] = 0.5 * s * t**2 / J[0, 0]
    got = _run(np.zeros((n, 3)), om, np.tile(np.eye(3), (n, 1, 1)), _hover_start(n, HOVER))
    np.testing.assert_allclose(s * t[-1] - got[-1, 3], s / K[3], rtol=1e-5, atol=0)


# ------------------------------------------------------------ discretisation error
def test_rotating_thrust_error_is_within_the_trapezoid_bound():
    # constant spin Omega = w e3 (R = Rz(w t), torque-free), constant body force F_b and a
    # constant d_F: the estimate's error is the trapezoid's on int R(t) F_b dt, at most
    # Ts^2 w^2 |F_xy| / 12 = 8e-9 N (the one-sided rule R_k-1 F_b would err by
    # Ts w |F_xy| / 2 = 1.7e-4 N); plus 1e-10 N of rounding
    n = 10001
    w, F_b, d_F = 3.0, np.array([1.0, -0.5, M * G]), np.array([0.3, 0.2, -0.1])
    t = np.arange(n) * TS
    sn, cs = np.sin(w * t), np.cos(w * t)
    int_RF = np.stack([sn / w * F_b[0] - (1 - cs) / w * F_b[1],
                       (1 - cs) / w * F_b[0] + sn / w * F_b[1], t * F_b[2]], axis=1)
    v = (int_RF + t[:, None] * (d_F - M * G * E3)) / M
    R = np.array([rotation_z(w * tk) for tk in t])
    om = np.tile([0.0, 0.0, w], (n, 1))
    got = _run(v, om, R, np.tile(np.concatenate([F_b, np.zeros(3)]), (n, 1)))
    bound = TS**2 * w**2 * np.hypot(F_b[0], F_b[1]) / 12
    np.testing.assert_allclose(got[-1, :3], d_F, rtol=0, atol=bound + 1e-10)


# ------------------------------------------------------------------ against the NDO
def test_nominal_estimate_equals_the_ndo_estimate():
    # exact measurements, nominal model, R = I, hover until t_0, then F_b and a force step
    # held from t_5: the NDO's residual at t_k is m_n (a_k + g e3) - F_b with a_k the
    # acceleration over [t_k-1, t_k], the MBO's the momentum change over the same step / Ts:
    # equal, and both feed the same first-order filter from 0. So d_hat_MBO,k = d_hat_NDO,k
    # (rtol 0, atol 1e-11 N of rounding)
    n, j = 2000, 5
    d_F, F_b = np.array([1.0, -2.0, 0.5]), np.array([0.2, -0.1, M * G + 0.3])
    t = np.arange(n) * TS
    held = (t >= j * TS)[:, None] * d_F        # force held over [t_k, t_k+1]
    acc = (F_b - M * G * E3 + held) / M        # acceleration over [t_k, t_k+1]
    v = np.vstack([np.zeros(3), np.cumsum(acc[:-1] * TS, axis=0)]) + np.array([0.4, 0.0, 0.1])
    w_applied = _hover_start(n, np.concatenate([F_b, np.zeros(3)]))
    mbo = _run(v, np.zeros((n, 3)), np.tile(np.eye(3), (n, 1, 1)), w_applied)
    decay = observer_decay(OBSERVER, TS)
    d, r, ndo = np.zeros(6), np.empty(6), np.empty((n, 6))
    for k in range(n):
        a_k = acc[k - 1] if k else np.zeros(3)   # hover over [t_-1, t_0]
        ndo_residual(a_k, np.zeros(3), np.zeros(3), np.eye(3).ravel(), w_applied[k], M, J, G,
                     r)
        observer_step(d, r, decay, ndo[k])
        d = ndo[k]
    assert np.abs(mbo[:, :3]).max() > 0.5   # the step is estimated at all
    np.testing.assert_allclose(mbo[:, :3], ndo[:, :3], rtol=0, atol=1e-11)


# --------------------------------------------------------------------------- block
def _random_block_point(seed=3):
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.normal(size=6), rotation_z(0.3).ravel(), rng.normal(size=6)])
    u = np.concatenate([rng.normal(size=6), rotation_x(0.2).ravel(), rng.normal(size=6)])
    return x, u


def _kernel(x, u):
    d_hat, nxt = np.empty(6), np.empty(N_STATE)
    momentum_observer_step(u[0:3], u[3:6], u[6:15], u[15:21], x, M, J, G, TS,
                           observer_decay(OBSERVER, TS), d_hat, nxt)
    return d_hat, nxt


def test_block_output_equals_kernel():
    x, u = _random_block_point()
    y = momentum_observer(PLATFORM, OBSERVER, TS).output(0.0, x, u)
    np.testing.assert_array_equal(y, _kernel(x, u)[0])


def test_block_update_equals_kernel():
    x, u = _random_block_point()
    x_next = momentum_observer(PLATFORM, OBSERVER, TS).dynamics(0.0, x, u)
    np.testing.assert_array_equal(x_next, _kernel(x, u)[1])


def test_block_reads_the_named_rate_signal():
    block = momentum_observer(PLATFORM, OBSERVER, TS, omega="Omega_meas")
    assert [block.input_labels[i] for i in range(3, 6)] == [f"Omega_meas[{i}]" for i in range(3)]


def test_block_rejects_a_bad_rate_signal_name():
    with pytest.raises(ValueError, match="omega"):
        momentum_observer(PLATFORM, OBSERVER, TS, omega="Omega[0]")


def test_block_rejects_non_positive_sample_time():
    with pytest.raises(ValueError, match="sample_time"):
        momentum_observer(PLATFORM, OBSERVER, 0.0)


def test_gyroscopic_term_error_is_the_trapezoid_error(gyroscopic_run):
    # steady estimate = d + Ts^2 (c x J c)/6 (6e-10 N m here; the end-point rule G(Omega_k)
    # would err by Ts/2 |G'| ~ 1e-5 N m); atol 1e-12 N m: rounding of J dOmega / Ts at
    # |Omega| = 20 rad/s (1e-13) and the transient e^-60
    n = 10001
    om, w_applied, expected = gyroscopic_run(n, J, TS, HOVER)
    got = _run(np.zeros((n, 3)), om, np.tile(np.eye(3), (n, 1, 1)), w_applied)
    np.testing.assert_allclose(got[-1, 3:], expected, rtol=0, atol=1e-12)
