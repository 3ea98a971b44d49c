"""Tests of analysis.frequency: the estimators as transfer functions, checked against
closed forms, the python-control blocks and the kernels."""

from __future__ import annotations

import math
from dataclasses import replace

import control as ct
import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from indindo.analysis import frequency as fq  # noqa: E402
from indindo.diagrams import estimators  # noqa: E402
from indindo.blocks.exogenous import ACC_STREAM, GYRO_STREAM, stream  # noqa: E402
from indindo.blocks.filters import filter_pole, low_pass  # noqa: E402
from indindo.blocks.ndo import disturbance_observer  # noqa: E402
from indindo.blocks.parameters import DEFAULT_SETTINGS, OBSERVER_MATCHED, SENSOR_QUALITIES  # noqa: E402,E501


S = DEFAULT_SETTINGS


TS = S.sample_time


@pytest.fixture(scope="module")
def summary():
    # 4e5 noise steps per quality: enough for the 10 % variance check below
    return fq.summary(S, n_noise_steps=400_000)


# ------------------------------------------------------------ -3 dB closed form
@pytest.mark.parametrize("pole", [filter_pole(30.0, TS), filter_pole(60.0, TS),
                                  math.exp(-30.0 * TS), math.exp(-60.0 * TS)])
def test_first_order_bandwidth_equals_closed_form(pole):
    bw = fq.bandwidth(estimators.first_order_tf(pole, TS))
    assert bw == pytest.approx(fq.first_order_bandwidth(pole, TS), rel=1e-9)


def test_gain_at_closed_form_bandwidth_is_half_power():
    pole = filter_pole(30.0, TS)
    g = fq.frequency_value(estimators.first_order_tf(pole, TS), fq.first_order_bandwidth(pole, TS))
    assert abs(g[0]) == pytest.approx(1 / math.sqrt(2), rel=1e-12)


def test_filter_bandwidth_is_its_cutoff_in_hz():
    # discretisation moves the -3 dB point of exp(-2 pi f_c Ts) by < 0.01 % at f_c Ts = 3e-3
    bw = fq.bandwidth(fq.estimator_tfs(S)["indi_force"])
    assert bw / (2 * math.pi) == pytest.approx(30.0, rel=1e-4)


def test_observer_bandwidth_is_lambda_in_rad_s():
    bw = fq.bandwidth(fq.estimator_tfs(S)["ndo_force"])
    assert bw == pytest.approx(30.0, rel=1e-5)


def test_bandwidth_factor_is_two_pi(summary):
    # lambda in rad/s against f_c in Hz: 2 pi, up to the discretisation (< 0.1 %)
    assert summary["estimators"]["bandwidth_factor_force"] == pytest.approx(2 * math.pi, rel=1e-3)
    assert summary["estimators"]["bandwidth_factor_torque"] == pytest.approx(2 * math.pi,
                                                                             rel=1e-3)


def test_phase_lag_at_bandwidth_is_near_45_deg(summary):
    # a discrete first-order lag: 45 deg in continuous time, less by ~ omega Ts / 2 rad
    for key in ("indi_force", "ndo_force"):
        assert summary["estimators"][key]["phase_lag_at_bandwidth_deg"] == pytest.approx(45.0,
                                                                                        abs=1.0)


def test_phase_lag_at_1_rad_s_equals_closed_form(summary):
    # arg of (1-p) / (1 - p e^{-j theta}) is -atan(p sin(theta) / (1 - p cos(theta)))
    p, theta = math.exp(-30.0 * TS), 1.0 * TS
    expected = math.degrees(math.atan2(p * math.sin(theta), 1 - p * math.cos(theta)))
    lag = summary["estimators"]["ndo_force"]["phase_lag_at_1_rad_s_deg"]
    assert lag == pytest.approx(expected, rel=1e-9)


# ------------------------------------------------------------ against the blocks
def test_low_pass_block_linearises_to_the_filter_tf():
    block = low_pass(30.0, TS, 1, name="lpf")
    lin = ct.linearize(block, [0.0], [0.0])
    w = np.array([1.0, 100.0, 1000.0])
    np.testing.assert_allclose(fq.frequency_value(lin, w),
                               fq.frequency_value(fq.estimator_tfs(S)["indi_force"], w),
                               rtol=1e-6)


def test_observer_block_linearises_to_m_n_times_the_observer_tf():
    block = disturbance_observer(S.platform, S.observer, TS)
    u0 = np.zeros(block.ninputs)
    u0[9:18] = np.eye(3).ravel()  # R = I
    lin = ct.linearize(block, np.zeros(6), u0)
    acc_to_force = lin[0, 0]  # acc_meas[0] -> d_hat[0]
    w = np.array([1.0, 30.0, 300.0])
    np.testing.assert_allclose(
        fq.frequency_value(acc_to_force, w),
        S.platform.mass * fq.frequency_value(fq.estimator_tfs(S)["ndo_force"], w), rtol=1e-6)


@pytest.mark.parametrize("est", ["indi", "ndo"])
def test_noise_tfs_reproduce_the_kernel_run(est):
    # the noise-only run of the kernels equals the transfer functions driven by the
    # same sequence (zero-mean noise, so the filters' first-sample start is 0 too)
    n = 6000
    sensor = replace(SENSOR_QUALITIES["high_quality"], bias_acc=0.0, bias_gyro=0.0)
    run = fq.simulate_noise_only(S, sensor, n)[est]
    n_acc = stream(0, 0, 0, ACC_STREAM).standard_normal((n, 3)) * math.sqrt(sensor.var_acc)
    n_gyro = stream(0, 0, 0, GYRO_STREAM).standard_normal((n, 3)) * math.sqrt(sensor.var_gyro)
    tfs = fq.noise_tfs(S)
    T = np.arange(n) * TS
    acc_pred = np.squeeze(ct.forced_response(tfs[f"{est}_acc"][0], T, n_acc[:, 0]).outputs)
    gyro_pred = np.squeeze(ct.forced_response(tfs[f"{est}_gyro"][1], T, n_gyro[:, 1]).outputs)
    # the kernels start from the first sample (S6), the tfs from rest: compare after the
    # slowest start transient (exp(-60 * 0.3) ~ 1e-8) has gone
    k0 = 3000
    np.testing.assert_allclose(run[k0:, 0], acc_pred[k0:], rtol=0, atol=1e-6 * np.std(run[:, 0]))
    # the NDO residual keeps the gyroscopic term Omega x J Omega (~ J var_g, quadratic in
    # the noise), which the linear path leaves out: 1e-3 of the std covers it
    np.testing.assert_allclose(run[k0:, 4], gyro_pred[k0:], rtol=0, atol=1e-3 * np.std(run[:, 4]))


def test_matched_observer_has_no_gap():
    gaps = fq.gap_tfs(replace(S, observer=OBSERVER_MATCHED))
    for ch in fq.CHANNELS:
        g = fq.frequency_value(gaps[ch], np.array([1.0, 100.0, 1000.0]))
        np.testing.assert_allclose(np.abs(g), 0.0, atol=1e-12)


def test_gap_at_low_frequency_is_omega_times_difference_of_time_constants():
    # G_lpf - G_obs ~ j omega (1/lambda - 1/(2 pi f_c)) for omega << lambda
    g = fq.frequency_value(fq.gap_tfs(S)["force"], 0.1)[0]
    assert abs(g) == pytest.approx(0.1 * (1 / 30.0 - 1 / (2 * math.pi * 30.0)), rel=1e-3)


# ------------------------------------------------------------ H2 norms
@pytest.mark.parametrize("pole", [filter_pole(30.0, TS), math.exp(-60.0 * TS)])
def test_h2_lyapunov_equals_closed_form(pole):
    assert fq.h2_squared(estimators.first_order_tf(pole, TS)) == pytest.approx(
        fq.first_order_h2_squared(pole), rel=1e-9)


@pytest.mark.parametrize("pole", [filter_pole(60.0, TS), math.exp(-60.0 * TS)])
def test_h2_of_differentiated_filter_equals_closed_form(pole):
    tf = estimators.difference_tf(TS) * estimators.first_order_tf(pole, TS)
    assert fq.h2_squared(tf) == pytest.approx(fq.differentiated_h2_squared(pole, TS), rel=1e-9)


def test_h2_lyapunov_equals_impulse_energy():
    tf = estimators.difference_tf(TS) * estimators.first_order_tf(filter_pole(60.0, TS), TS)
    # 5000 steps: the pole^(2k) tail is below 1e-12 of the sum
    assert fq.h2_squared(tf) == pytest.approx(fq.impulse_energy(tf, 5000), rel=1e-9)


@pytest.mark.parametrize("quality", ["high_quality", "low_quality"])
def test_predicted_variance_matches_sample_variance(summary, quality):
    # 10 %: sample variance of correlated noise over 4e5 steps (3 axes) scatters by ~3 %
    d = summary["noise"][quality]
    for key, pred in d["predicted"].items():
        np.testing.assert_allclose(d["sample"][key], pred, rtol=0.10)


def test_ideal_sensor_gives_zero_variance(summary):
    d = summary["noise"]["ideal"]
    for key in d["predicted"]:
        assert d["predicted"][key] == [0.0, 0.0, 0.0]
        np.testing.assert_allclose(d["sample"][key], 0.0, atol=1e-20)


# ------------------------------------------------------------ every law's estimator
N_RESP = 4000  # 0.4 s: the slowest estimator (30 rad/s) settles to exp(-12) ~ 6e-6


def _step_disturbance(n=N_RESP):
    """A unit step applied over [t_0, ...): d_k = 1 for every k (N, or N m)."""
    return np.ones(n)


def _kernel_sample(d, scale):
    """What the sensors read at t_k under d held over [t_k-1, t_k] at hover (R = I):
    the acceleration d_k-1 / scale, and the velocity (or rate) it integrates to."""
    acc = np.r_[0.0, d[:-1]] / scale
    vel = TS * np.cumsum(acc)
    return acc, vel


def _tf_response(tf, d):
    return np.squeeze(ct.forced_response(tf, np.arange(d.size) * TS, d).outputs)


@pytest.mark.parametrize("est,channel", [("indi", "force"), ("ndo", "force"),
                                         ("indi", "torque"), ("ndo", "torque")])
def test_residual_estimators_step_response_matches_their_tf(est, channel):
    # the INDI filters / NDO kernels (_noise_only_run) on what the IMU reads under a step
    d = _step_disturbance()
    axis = 0 if channel == "force" else 3
    scale = S.platform.mass if channel == "force" else S.platform.inertia[0]
    acc, vel = _kernel_sample(d, scale)
    n_acc, n_gyro = np.zeros((d.size, 3)), np.zeros((d.size, 3))
    if channel == "force":
        n_acc[:, 0] = acc
    else:
        n_gyro[:, 0] = vel  # rate about a principal axis: no gyroscopic term
    P = fq.estimator_poles(S)
    out = {"indi": np.empty((d.size, 6)), "ndo": np.empty((d.size, 6))}
    fq._noise_only_run(n_acc, n_gyro, 0.0, 0.0, P["indi_force"], P["indi_torque"],
                       fq.observer_decay(S.observer, TS), float(S.platform.mass),
                       S.platform.inertia_matrix, float(S.platform.gravity), TS,
                       out["indi"], out["ndo"])
    expected = _tf_response(fq.disturbance_tfs(S)[f"{est}_{channel}"], d)
    # the rate is a cumulative sum, differenced back: rounding ~ 1e-16 |Omega| / Ts
    np.testing.assert_allclose(out[est][:, axis], expected, rtol=0, atol=1e-9)


@pytest.mark.parametrize("est", ["mbo", "eso"])
@pytest.mark.parametrize("channel", ["force", "torque"])
def test_state_observers_step_response_matches_their_tf(est, channel):
    d = _step_disturbance()
    scale = S.platform.mass if channel == "force" else S.platform.inertia[0]
    _, vel = _kernel_sample(d, scale)
    v, om = np.zeros((d.size, 3)), np.zeros((d.size, 3))
    (v if channel == "force" else om)[:, 0] = vel
    run = fq.run_state_observers(S, v, om)[est]
    expected = _tf_response(fq.disturbance_tfs(S)[f"{est}_{channel}"], d)
    # velocities differenced over Ts: rounding ~ 1e-16 |v| / Ts ~ 1e-13 of the unit step
    np.testing.assert_allclose(run[:, 0 if channel == "force" else 3], expected, rtol=0,
                               atol=1e-9)


@pytest.mark.parametrize("est", ["eso"])
def test_state_observer_impulse_response_matches_its_tf(est):
    d = np.zeros(N_RESP)
    d[0] = 1.0 / TS  # 1 N s over one step
    _, vel = _kernel_sample(d, S.platform.mass)
    v = np.zeros((d.size, 3))
    v[:, 0] = vel
    run = fq.run_state_observers(S, v, np.zeros_like(v))[est]
    expected = _tf_response(fq.disturbance_tfs(S)[f"{est}_force"], d)
    # the peak is ~ 1e2 N: 1e-9 of it
    np.testing.assert_allclose(run[:, 0], expected, rtol=0, atol=1e-7)


@pytest.mark.parametrize("key", ["indi_force", "ndo_torque", "mbo_force", "eso_force",
                                 "eso_torque"])
def test_disturbance_tfs_have_unit_dc_gain(key):
    g = fq.frequency_value(fq.disturbance_tfs(S)[key], 1e-9)[0]
    assert abs(g - 1.0) < 1e-9


@pytest.mark.parametrize("est,channel,lam", [("ndo", "force", 30.0), ("mbo", "force", 30.0),
                                             ("mbo", "torque", 60.0)])
def test_first_order_observer_bandwidth_is_lambda(est, channel, lam):
    # continuous first order: -3 dB at lambda; the discretisation moves it by ~ (lambda Ts)^2
    bw = fq.bandwidth(fq.disturbance_tfs(S)[f"{est}_{channel}"])
    assert bw == pytest.approx(lam, rel=1e-5)


@pytest.mark.parametrize("channel,w", [("force", 30.0), ("torque", 60.0)])
def test_eso_bandwidth_equals_the_continuous_closed_form(channel, w):
    # (3 w^2 s + w^3)/(s + w)^3 at half power: x = (omega/w)^2 solves x^3 + 3x^2 - 15x - 1 = 0
    x = max(np.roots([1.0, 3.0, -15.0, -1.0]).real)
    bw = fq.bandwidth(fq.disturbance_tfs(S)[f"eso_{channel}"])
    # discretisation at w Ts = 3e-3 / 6e-3: below 1e-5 relative
    assert bw == pytest.approx(w * math.sqrt(x), rel=1e-5)


@pytest.mark.parametrize("w", [30.0, 60.0])
def test_eso_has_a_triple_pole_at_exp_minus_w_ts(w):
    tf = estimators.eso_disturbance_ss(w, TS)
    # the characteristic polynomial, well conditioned where the roots of a triple pole
    # are not (they split by eps^(1/3))
    np.testing.assert_allclose(np.poly(tf.A), np.poly([math.exp(-w * TS)] * 3), rtol=0,
                               atol=1e-12)


def test_eso_constant_measurement_is_a_fixed_point():
    # the identity eso_disturbance_ss relies on: Phi e1 + Gamma_1 + Gamma_2 = e1
    from indindo.blocks.eso import eso_matrices
    phi, gamma = eso_matrices([30.0, 60.0], TS)
    for i in range(2):
        np.testing.assert_allclose(phi[i][:, 0] + gamma[i][:, 1] + gamma[i][:, 2],
                                   [1.0, 0.0, 0.0], rtol=0, atol=1e-12)


def test_mbo_velocity_noise_gain_equals_closed_form():
    # m_n D G_obs: m_n^2 ((1-p)/Ts)^2 2/(1+p)
    p = fq.estimator_poles(S)["ndo_force"]
    gain = fq.h2_squared(fq.state_noise_tfs(S)["mbo_velocity"][0])
    assert gain == pytest.approx(S.platform.mass ** 2 * fq.differentiated_h2_squared(p, TS),
                                 rel=1e-9)


@pytest.mark.parametrize("key", ["mbo_force", "mbo_torque", "eso_force", "eso_torque"])
def test_state_noise_gain_matches_kernel_run(summary, key):
    # 10 %: sample variance of correlated noise over 4e5 steps scatters by a few %
    d = summary["state_noise"][key]
    assert d["sample"] == pytest.approx(d["predicted"], rel=0.10)


def test_every_registered_law_is_listed(summary):
    from indindo.diagrams import registry
    listed = set(summary["every_law"]["laws"]) | set(summary["every_law"]["not_modelled"])
    assert listed == set(registry.keys())


def test_plain_ndi_has_no_estimator(summary):
    assert summary["every_law"]["laws"]["ndi"] is None
