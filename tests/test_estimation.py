"""State estimation: pose sensor, position Kalman filter, complementary attitude filter."""

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.spatial.transform import Rotation

from indindo.blocks import estimation as est
from indindo.blocks.signals import signals

TS = 1e-4
S = est.layout_offsets(est.ESTIMATOR_STATES)
PH, VH, RH = slice(S["p_hat"], S["p_hat"] + 3), slice(S["v_hat"], S["v_hat"] + 3), \
    slice(S["R_hat"], S["R_hat"] + 9)
PP, PV, VV = S["P_pp"], S["P_pv"], S["P_vv"]
EYE = np.eye(3).ravel()


def _estimation(rate_hz=100.0, latency=0, q=16.0, gain=5.0, sigma_p=1e-3, bias_gain=0.0):
    return est.StateEstimation(est.PoseSensor(rate_hz=rate_hz, position_noise_std=sigma_p,
                                              latency_samples=latency),
                               est.PositionFilter(acc_variance=q),
                               est.AttitudeFilter(correction_gain=gain, bias_gain=bias_gain))


def _lifted(n, q):
    """``A^N``, ``Q_N = sum_j A^j q B B^T A^jT`` and ``H`` of the filter between updates."""
    A = np.array([[1.0, TS], [0.0, 1.0]])
    B = np.array([[TS ** 2 / 2], [TS]])
    Q = q * B @ B.T
    A_n, Q_n = np.eye(2), np.zeros((2, 2))
    for _ in range(n):
        Q_n = A @ Q_n @ A.T + Q
        A_n = A @ A_n
    return A_n, Q_n, np.array([[1.0, 0.0]])


def _dare(n, q, r):
    """Prior covariance and gain of the steady filter updated every n steps (scipy)."""
    A_n, Q_n, H = _lifted(n, q)
    prior = scipy.linalg.solve_discrete_are(A_n.T, H.T, Q_n, np.array([[r]]))
    gain = prior @ H.T / (H @ prior @ H.T + r)
    return prior, gain.ravel()


def _run_filter(n, steps, acc, q=16.0, r=1e-6, p0=(0, 0, 0), v0=(0, 0, 0)):
    """Predict with ``acc`` every step, update with z = 0 every n steps (static truth).

    Returns the state after the last update and the gain of that update.
    """
    x = est.estimator_initial_state(p0, v0, EYE, np.zeros(3), est.PositionFilter())
    gain = np.empty((3, 2))
    acc = np.asarray(acc, dtype=float)
    for k in range(1, steps + 1):
        est.kalman_predict(x, acc, TS, q, x)
        if k % n == 0:
            est.kalman_update(x, np.zeros(3), r, x, gain)
    return x, gain


def _covariance(x, axis=0):
    return np.array([[x[PP + axis], x[PV + axis]], [x[PV + axis], x[VV + axis]]])


# -------------------------------------------------------------------------- layouts
def test_estimator_outputs_name_the_estimated_state():
    assert signals(*est.ESTIMATOR_OUTPUTS) == signals(("p_hat", 3), ("v_hat", 3), ("R_hat", 9),
                                                      ("Omega_hat", 3))


def test_layout_offsets_follow_the_sizes():
    assert est.layout_offsets((("a", 3), ("b", 9), ("c", 1))) == {"a": 0, "b": 3, "c": 12}


# ---------------------------------------------------------------------- pose sensor
def test_pose_rate_must_divide_the_loop_rate():
    with pytest.raises(ValueError, match=r"^PoseSensor\.rate_hz must divide the loop rate "
                                         r"1/Ts = 10000\.0 Hz, got 300\.0$"):
        est.PoseSensor(rate_hz=300.0).period_samples(TS)


def test_pose_latency_must_be_a_non_negative_integer():
    with pytest.raises(ValueError, match=r"^PoseSensor\.latency_samples must be an integer"):
        est.PoseSensor(latency_samples=-1)


def test_so3_exp_matches_scipy_rotation_vector():
    w, out = np.array([0.3, -1.2, 0.7]), np.empty(9)
    est.so3_exp(w, out)
    np.testing.assert_allclose(out, Rotation.from_rotvec(w).as_matrix().ravel(), rtol=0,
                               atol=1e-15)


def test_so3_exp_small_angle_series_matches_scipy():
    w, out = np.array([2e-5, -1e-5, 3e-5]), np.empty(9)
    est.so3_exp(w, out)
    np.testing.assert_allclose(out, Rotation.from_rotvec(w).as_matrix().ravel(), rtol=0,
                               atol=1e-16)


def test_pose_sample_rotates_the_attitude_in_the_body_frame():
    R = Rotation.from_rotvec([0.4, 0.1, -0.9]).as_matrix()
    noise = np.array([1e-3, -2e-3, 5e-4, 2e-3, -1e-3, 4e-3])
    out = np.empty(12)
    est.pose_sample(np.array([1.0, 2.0, 3.0]), R.ravel(), noise, out)
    expected = np.concatenate([[1.001, 1.998, 3.0005],
                               (R @ Rotation.from_rotvec(noise[3:]).as_matrix()).ravel()])
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-15)


def _run_sensor(sensor, steps):
    """Sensor fed with p_k = [k, 0, 0]: returns the (steps, 13) outputs."""
    state = est.pose_sensor_initial_state(sensor, TS, np.zeros(3), np.eye(3))
    period = sensor.period_samples(TS)
    out = np.empty((steps, 13))
    for k in range(steps):
        est.pose_sensor_step(k, np.array([float(k), 0.0, 0.0]), EYE, np.zeros(6), period,
                             sensor.latency_samples, state, state, out[k])
    return out


@pytest.mark.parametrize("latency", [0, 30, 250])
def test_pose_samples_arrive_every_period_after_the_latency(latency):
    out = _run_sensor(est.PoseSensor(latency_samples=latency), 1000)
    k = np.arange(1000)
    expected = (k >= latency) & ((k - latency) % 100 == 0)
    np.testing.assert_array_equal(out[:, 12] == 1.0, expected)


@pytest.mark.parametrize("latency", [0, 30, 250])
def test_pose_sample_delivered_is_the_one_taken_latency_steps_before(latency):
    out = _run_sensor(est.PoseSensor(latency_samples=latency), 1000)
    k = np.arange(1000)
    # held: the sample of the last arrival, taken at 100 floor((k - L) / 100); p0 before
    taken = np.where(k >= latency, 100 * ((k - latency) // 100), 0)
    np.testing.assert_array_equal(out[:, 0], taken.astype(float))


def test_pose_noise_is_seeded_and_scaled():
    sensor = est.PoseSensor(position_noise_std=2e-3, attitude_noise_std=5e-3)
    expected = np.random.default_rng(7).standard_normal((50, 6)) * np.array([2e-3] * 3
                                                                            + [5e-3] * 3)
    np.testing.assert_array_equal(est.pose_noise(sensor, 50, 7), expected)


# ------------------------------------------------------------------ position filter
def test_prediction_covariance_is_A_P_At_plus_q_B_Bt():
    x = est.estimator_initial_state(np.zeros(3), np.zeros(3), EYE, np.zeros(3),
                                    est.PositionFilter())
    x[PP:PP + 3], x[PV:PV + 3], x[VV:VV + 3] = 2e-4, -3e-5, 4e-3
    P0 = _covariance(x)
    est.kalman_predict(x, np.zeros(3), TS, 16.0, x)
    A, Q, _ = _lifted(1, 16.0)
    np.testing.assert_allclose(_covariance(x), A @ P0 @ A.T + Q, rtol=1e-14, atol=0)


def test_update_is_the_joseph_form_kalman_update():
    x = est.estimator_initial_state([0.1, 0, 0], [0.2, 0, 0], EYE, np.zeros(3),
                                    est.PositionFilter())
    x[PP:PP + 3], x[PV:PV + 3], x[VV:VV + 3] = 2e-4, -3e-5, 4e-3
    prior, xm = _covariance(x), np.array([0.1, 0.2])
    r, z = 1e-6, 0.13
    est.kalman_update(x, np.full(3, z), r, x, np.empty((3, 2)))
    H = np.array([[1.0, 0.0]])
    K = prior @ H.T / (H @ prior @ H.T + r)
    I_KH = np.eye(2) - K @ H
    joseph = I_KH @ prior @ I_KH.T + r * K @ K.T
    expected = np.concatenate([xm + K.ravel() * (z - 0.1), joseph[[0, 0, 1], [0, 1, 1]]])
    got = np.array([x[PH][0], x[VH][0], x[PP], x[PV], x[VV]])
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=0)


def test_filter_tracks_a_constant_acceleration_exactly():
    # p = p0 + v0 t + a t^2 / 2 is what the prediction integrates: the innovation stays 0
    p0, v0, a = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.1, -0.4]), np.array([2.0, -1.0, 3.0])
    e = _estimation()
    x = est.estimator_initial_state(p0, v0, EYE, np.zeros(3), e.position)
    consts = est.estimator_constants(e, TS)
    out = np.empty(18)
    worst = 0.0
    for k in range(3000):
        t = k * TS
        pose = np.concatenate([p0 + v0 * t + 0.5 * a * t * t, EYE])
        est.estimator_step(k, x, a, np.zeros(3), pose, float(k % 100 == 0), *consts, x, out)
        worst = max(worst, np.abs(out[0:3] - pose[:3]).max(), np.abs(out[3:6] - v0 - a * t).max())
    assert worst <= 1e-12


@pytest.mark.parametrize("n", [1, 100])
def test_steady_covariance_is_the_riccati_fixed_point(n):
    # every n steps an update: the posterior at the update instants is (I - K H) P_dare
    x, _ = _run_filter(n, 60000, np.zeros(3))
    prior, gain = _dare(n, 16.0, 1e-6)
    posterior = (np.eye(2) - np.outer(gain, [1.0, 0.0])) @ prior
    np.testing.assert_allclose(_covariance(x), posterior, rtol=1e-8, atol=0)


@pytest.mark.parametrize("n", [1, 100])
def test_steady_gain_is_the_dare_gain(n):
    _, gain = _run_filter(n, 60000, np.zeros(3))
    np.testing.assert_allclose(gain[0], _dare(n, 16.0, 1e-6)[1], rtol=1e-8, atol=0)


@pytest.mark.parametrize("n", [1, 100])
def test_accelerometer_bias_position_error_closed_form(n):
    # e+ = (I - K H)(A^N e+ + S b), S = [T^2/2, T], T = N Ts, gives e_p = (1 - k_p) T b / k_v
    b = 0.3
    x, _ = _run_filter(n, 60000, np.full(3, b))
    k_p, k_v = _dare(n, 16.0, 1e-6)[1]
    assert x[PH][0] == pytest.approx((1 - k_p) * n * TS * b / k_v, rel=1e-8)


@pytest.mark.parametrize("n", [1, 100])
def test_accelerometer_bias_velocity_error_closed_form(n):
    # the same fixed point: e_v = (k_p / k_v - T / 2) b
    b = 0.3
    x, _ = _run_filter(n, 60000, np.full(3, b))
    k_p, k_v = _dare(n, 16.0, 1e-6)[1]
    assert x[VH][0] == pytest.approx((k_p / k_v - n * TS / 2) * b, rel=1e-8)


# ------------------------------------------------------------------ attitude filter
def test_correction_gain_above_the_pose_rate_is_rejected():
    with pytest.raises(ValueError, match=r"^AttitudeFilter\.correction_gain must be at most "
                                         r"1/\(N Ts\) = 100\.0 rad/s at the pose rate, "
                                         r"got 150\.0$"):
        est.estimator_constants(_estimation(gain=150.0), TS)


def _run_attitude(omega_true, gyro_bias, steps, R0, bias_gain=0.0, rates=None):
    """Estimator on the rotation ``R0 Exp(omega t)`` with pose samples every 100 steps
    (the gyro-bias estimate off unless ``bias_gain``).

    Returns the rotation vectors of ``R^T R_hat`` (steps, 3); the rate estimates into
    ``rates`` (steps, 3) when given.
    """
    e = _estimation(bias_gain=bias_gain)
    consts = est.estimator_constants(e, TS)
    x = est.estimator_initial_state(np.zeros(3), np.zeros(3), R0, omega_true, e.position)
    out = np.empty(18)
    truth = (Rotation.from_matrix(R0)
             * Rotation.from_rotvec(np.outer(np.arange(steps) * TS, omega_true))).as_matrix()
    estimate = np.empty((steps, 3, 3))
    pose = np.zeros(12)
    for k in range(steps):
        pose[3:] = truth[k].ravel()
        est.estimator_step(k, x, np.zeros(3), omega_true + gyro_bias, pose,
                           float(k % 100 == 0), *consts, x, out)
        estimate[k] = out[6:15].reshape(3, 3)
        if rates is not None:
            rates[k] = out[15:18]
    return Rotation.from_matrix(np.transpose(truth, (0, 2, 1)) @ estimate).as_rotvec()


def test_exact_gyro_tracks_a_rotation_exactly():
    R0 = Rotation.from_rotvec([0.2, -0.5, 1.0]).as_matrix()
    errors = _run_attitude(np.array([0.8, -0.3, 1.5]), np.zeros(3), 5000, R0)
    assert np.abs(errors).max() <= 1e-11


def test_gyro_bias_steady_attitude_error_closed_form():
    # about the fixed axis [1, 1, 1]: between samples the error grows by beta Ts per step,
    # the correction takes kappa sin(theta-): sin(theta-) = beta / gain, so after the
    # correction theta+ = arcsin(beta / gain) - beta N Ts (small angle: (1 - kappa) beta / gain);
    # the transient decays by 1 - kappa cos(theta-) = 0.95 per sample: 0.95^800 ~ 1e-18
    b_g, gain = 0.05, 5.0
    beta = math.sqrt(3) * b_g
    errors = _run_attitude(np.zeros(3), np.full(3, b_g), 80001, np.eye(3))
    expected = math.asin(beta / gain) - beta * 100 * TS
    assert np.linalg.norm(errors[-1]) == pytest.approx(expected, rel=1e-9)


def test_gyro_bias_attitude_error_is_about_bias_over_gain():
    # the small-angle form b / gain of the error before a correction, to O((b / gain)^2)
    b_g, gain = 0.05, 5.0
    beta = math.sqrt(3) * b_g
    errors = _run_attitude(np.zeros(3), np.full(3, b_g), 80000, np.eye(3))
    # step 79999 is one step before a sample: theta- - beta Ts
    assert np.linalg.norm(errors[-1]) + beta * TS == pytest.approx(beta / gain, rel=1e-4)


def test_gyro_bias_attitude_error_lies_along_the_bias():
    b_g = 0.05
    errors = _run_attitude(np.zeros(3), np.full(3, b_g), 20001, np.eye(3))
    np.testing.assert_allclose(errors[-1] / np.linalg.norm(errors[-1]),
                               np.full(3, 1 / math.sqrt(3)), rtol=0, atol=1e-12)


#: the explicit complementary filter's bias gain at its default, k_R^2 / 4 (critical damping)
BIAS_GAIN = est.AttitudeFilter().bias_gain


def test_the_default_bias_gain_damps_the_attitude_error_critically():
    gain = est.AttitudeFilter()
    assert gain.bias_gain == gain.correction_gain ** 2 / 4


def test_with_the_bias_estimate_a_gyro_bias_leaves_no_attitude_error():
    # theta'' + k_R theta' + k_I theta = 0: a double pole at -2.5 rad/s, e^-25 t^.. after 10 s
    errors = _run_attitude(np.zeros(3), np.full(3, 0.05), 100001, np.eye(3),
                           bias_gain=BIAS_GAIN)
    assert np.linalg.norm(errors[-1]) < 1e-8  # [rad], against 17.3 mrad without it


def test_with_the_bias_estimate_the_rate_estimate_converges_to_the_true_rate():
    omega = np.array([0.3, -0.2, 0.1])
    rates = np.empty((100001, 3))
    _run_attitude(omega, np.array([0.05, -0.02, 0.03]), 100001, np.eye(3),
                  bias_gain=BIAS_GAIN, rates=rates)
    np.testing.assert_allclose(rates[-1], omega, rtol=0, atol=1e-8)


def test_the_bias_gain_must_be_non_negative():
    with pytest.raises(ValueError,
                       match=r"^AttitudeFilter\.bias_gain must be non-negative, got -1\.0$"):
        est.AttitudeFilter(bias_gain=-1.0)


def test_estimated_attitude_stays_on_so3():
    rng = np.random.default_rng(3)
    e = _estimation()
    consts = est.estimator_constants(e, TS)
    x = est.estimator_initial_state(np.zeros(3), np.zeros(3), EYE, np.zeros(3), e.position)
    out = np.empty(18)
    pose = np.concatenate([np.zeros(3), EYE])
    for k in range(20000):
        est.estimator_step(k, x, np.zeros(3), rng.normal(0.0, 3.0, 3), pose, float(k % 100 == 0),
                           *consts, x, out)
    R = out[6:15].reshape(3, 3)
    assert np.abs(R.T @ R - np.eye(3)).max() <= 1e-14


def test_rate_estimate_is_the_gyro():
    e = _estimation()
    x = est.estimator_initial_state(np.zeros(3), np.zeros(3), EYE, np.zeros(3), e.position)
    out = np.empty(18)
    gyro = np.array([0.1, -0.2, 0.3])
    est.estimator_step(5, x, np.zeros(3), gyro, np.concatenate([np.zeros(3), EYE]), 0.0,
                       *est.estimator_constants(e, TS), x, out)
    np.testing.assert_array_equal(out[15:18], gyro)


# ------------------------------------------------------------------------- the blocks
def _response(block, x0, inputs):
    import control as ct
    t = np.arange(inputs.shape[1]) * TS
    return ct.input_output_response(block, t, inputs, x0).outputs


def test_pose_sensor_block_runs_the_kernel():
    sensor = est.PoseSensor(latency_samples=130)
    steps = 400
    rng = np.random.default_rng(11)
    p = rng.normal(size=(3, steps))
    R = np.tile(EYE[:, None], (1, steps))
    noise = est.pose_noise(sensor, steps, rng).T
    block = est.pose_sensor(sensor, TS)
    x0 = est.pose_sensor_initial_state(sensor, TS, np.zeros(3), np.eye(3))
    got = _response(block, x0, np.vstack([p, R, noise]))
    state, expected = x0.copy(), np.empty((steps, 13))
    for k in range(steps):
        est.pose_sensor_step(k, p[:, k], R[:, k], noise[:, k], 100, 130, state, state,
                             expected[k])
    np.testing.assert_array_equal(got.T, expected)


def test_estimator_block_runs_the_kernel():
    e = _estimation()
    steps = 300
    rng = np.random.default_rng(5)
    acc, gyro = rng.normal(size=(3, steps)), rng.normal(size=(3, steps))
    pose = np.vstack([rng.normal(size=(3, steps)) * 1e-2, np.tile(EYE[:, None], (1, steps))])
    fresh = (np.arange(steps) % 100 == 0).astype(float)[None, :]
    block = est.state_estimator(e, TS)
    x0 = est.estimator_initial_state(np.zeros(3), np.zeros(3), EYE, np.zeros(3), e.position)
    got = _response(block, x0, np.vstack([acc, gyro, pose, fresh]))
    state, expected = x0.copy(), np.empty((steps, 18))
    consts = est.estimator_constants(e, TS)
    for k in range(steps):
        est.estimator_step(k, state, acc[:, k], gyro[:, k], pose[:, k], fresh[0, k], *consts,
                           state, expected[k])
    np.testing.assert_array_equal(got.T, expected)
