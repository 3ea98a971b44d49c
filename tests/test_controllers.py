"""The built-in laws beyond the paper's pair (diagrams.controllers, MODEL.md S15), in the loop.

Plain NDI, closed forms from the outer loop (S7): with ``a_c = a_r - K_v e_v - K_p e_p`` and
the plant receiving ``m_n a_c + d`` (nominal mass, no drag), the position error obeys
``e_ddot + K_v e_dot + K_p e = d / m_n`` per axis; at rest ``e_p = K_p^-1 d / m_n``.

Observers, nominal case, under the loop's ``d_ext`` input (held by the plant over
``[t_k, t_k+1]``). Every observer's estimate at ``t_k`` reads the wrench held over the
last step ``[t_k-1, t_k]`` (the accelerometer at ``t_k``, the momentum change, the
velocity), so a step ``d`` in ``d_ext`` from sample ``j`` on gives ``d_hat_j = 0`` and

    d_hat_k = g(t_k - t_j) d,   k >= j

with ``g`` the continuous observer's step response sampled (one sample of delay behind
the ``d_ext`` sample, none behind the continuous step at ``t_j``):
``g = 1 - e^(-lambda t)`` for the NDO and the MBO, ``g = 1 - e^(-w t) (1 + w t - w^2 t^2)``
for the ESO (its estimate of a step is ``w^2 (3 s + w) / (s + w)^3``). A ramp held as a
staircase ``d_k = s (t_k - t_j)`` is then followed, once the transient has gone, with the
lag ``d_k - d_hat_k = s Ts sum_(n>=0) (1 - g(n Ts))``:

    NDO, MBO:  s Ts / (1 - a),  a = e^(-lambda Ts)            = s (1/lambda + Ts/2 + O(Ts^2))
    ESO:       s Ts (1/(1-a) + x a/(1-a)^2 - x^2 a (1+a)/(1-a)^3),  x = w Ts,  a = e^(-x)
                                                              = s Ts/2 (1 + O(x^2))

i.e. ``s / lambda`` for the first-order observers and zero for the ESO against the ramp
``s (t - t_j - Ts/2)`` that the staircase follows on average.
"""

from dataclasses import replace

import numpy as np
import pytest

from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS
from indindo.diagrams.fast import Lane, run_lanes, simulate_fast
from indindo.diagrams.simulate import simulate_control

S = DEFAULT_SETTINGS
M_N = S.platform.mass
G = S.platform.gravity
NOMINAL = CASES["nominal"]
# hover: the reference held at [0, 0, z0] and the vehicle starting there
HOVER = replace(S, reference=replace(S.reference, amplitude_x=0.0, amplitude_y=0.0),
                initial_position=(0.0, 0.0, float(S.reference.altitude)))
D_FORCE = np.array([0.5, -0.3, 0.2])  # constant external force (world) [N]
# slowest outer-loop mode: s^2 + 38 s + 35 (y axis), s = -0.94 1/s; 25 s leaves e^-23
N_SETTLE = 250_000


@pytest.fixture(scope="module")
def under_constant_force():
    d_ext = np.tile(np.concatenate([D_FORCE, np.zeros(3)]), (N_SETTLE, 1))
    lanes = [Lane(c, NOMINAL, 0, 0, record=True) for c in ("ndi", "ndi_ndo")]
    res = run_lanes(lanes, HOVER, n_steps=N_SETTLE, record_every=N_SETTLE // 10, d_ext=d_ext)
    return {ln.controller: res.runs[i] for i, ln in enumerate(lanes)}


def test_plain_ndi_steady_position_error_is_Kp_inverse_d_over_m(under_constant_force):
    expected = D_FORCE / (M_N * np.array(S.gains.position))
    np.testing.assert_allclose(under_constant_force["ndi"]["e_p"][-1], expected, rtol=1e-8,
                               atol=0)


def test_ndo_removes_the_steady_position_error(under_constant_force):
    # the observer's estimate converges to d, so the loop sees no disturbance at rest
    np.testing.assert_allclose(under_constant_force["ndi_ndo"]["e_p"][-1], 0.0, atol=1e-10)


@pytest.fixture(scope="module")
def nominal():
    return {c: simulate_control(c, NOMINAL, S, n_steps=500) for c in ("indi", "ndi_ndo", "ndi")}


def test_nominal_observer_estimate_is_rounding(nominal):
    # nominal model, ideal sensors, no wind: the NDO residual is zero but for rounding of
    # m_n (a + g e3) - R F (forces ~ 10 N, eps ~ 2e-16)
    assert np.max(np.abs(nominal["ndi_ndo"]["d_hat"])) <= 1e-12


@pytest.mark.parametrize("other", ["ndi_ndo", "indi"])
def test_nominal_plain_ndi_commands_the_same_wrench(nominal, other):
    # no disturbance: the estimate of NDI+NDO (and INDI's implicit one) is rounding, so all
    # three laws command the same wrench to rounding, not bitwise (measured over the 5 s
    # horizon: 2e-18 N against NDI+NDO, 3e-14 N against INDI)
    np.testing.assert_allclose(nominal["ndi"]["w"], nominal[other]["w"], rtol=0, atol=1e-12)


def test_plain_ndi_law_in_loop():
    # w = [R^T m_n (a_c + g e3); J_n alpha_c + Omega x J_n Omega] with the true Omega (S5)
    run = simulate_control("ndi", CASES["combined_stress"], S, seed=3, case_index=5, rep=1,
                           n_steps=200)
    R = run["R"].reshape(-1, 3, 3)
    J_n = S.platform.inertia_matrix
    om, nu = run["Omega"], run["nu"]
    force = np.einsum("kji,kj->ki", R, M_N * (nu[:, :3] + G * np.array([0, 0, 1.0])))
    torque = nu[:, 3:] @ J_n.T + np.cross(om, om @ J_n.T)
    np.testing.assert_allclose(run["w"], np.hstack([force, torque]), rtol=0, atol=1e-10)



# ---------------------------------------------------------------- observers in the loop
TS = S.sample_time
BANDWIDTH = np.array([S.observer.force_bandwidth] * 3 + [S.observer.torque_bandwidth] * 3)
OBSERVERS = ("ndi_ndo", "ndi_mbo", "ndi_eso")
J_STEP = 100                                   # d_ext switches on at t_j = 0.01 s
D_TORQUE = np.array([0.02, -0.01, 0.015])      # external torque (body) [N m]
D_STEP = np.concatenate([D_FORCE, D_TORQUE])
N_STEP = 3000                                  # 0.3 s: 9 force, 18 torque time constants
SLOPE = np.array([1.0, -0.5, 0.8, 0.02, -0.03, 0.01])  # ramp [N/s, N m/s]
N_RAMP = 14000                                 # w (t - t_j) >= 41 at the end: transient 1e-15
FORCE, TORQUE = slice(0, 3), slice(3, 6)


def _first_order(x):
    return 1.0 - np.exp(-x)


def _triple_pole(x):
    return 1.0 - np.exp(-x) * (1.0 + x - x**2)


def _estimates(d_ext, n_steps, settings=HOVER):
    """``d_hat`` (n, 6) of each observer law under ``d_ext``, minus its run without it."""
    lanes = [Lane(c, NOMINAL, 0, 0, record=True) for c in OBSERVERS]
    pushed = run_lanes(lanes, settings, n_steps=n_steps, d_ext=d_ext)
    free = run_lanes(lanes, settings, n_steps=n_steps)
    return {c: pushed.runs[i]["d_hat"] - free.runs[i]["d_hat"] for i, c in enumerate(OBSERVERS)}


@pytest.fixture(scope="module")
def step_estimates():
    d_ext = np.zeros((N_STEP, 6))
    d_ext[J_STEP:] = D_STEP
    return _estimates(d_ext, N_STEP)


@pytest.fixture(scope="module")
def ramp_lags():
    t = np.arange(N_RAMP) * TS
    d_ext = np.zeros((N_RAMP, 6))
    d_ext[J_STEP:] = (t[J_STEP:, None] - t[J_STEP]) * SLOPE
    return {c: d_ext[-1] - d_hat[-1] for c, d_hat in _estimates(d_ext, N_RAMP).items()}


def _step_expected(controller):
    tau = np.maximum(np.arange(N_STEP) - J_STEP, 0)[:, None] * TS
    shape = _triple_pole if controller == "ndi_eso" else _first_order
    return shape(BANDWIDTH * tau) * D_STEP


# atol per (law, channel): what the discretisation leaves, about 5x the measured error.
# NDO force: exact (rounding, 4e-15 N). NDO torque: the residual's Omega_k x J Omega_k
# against the plant's step average, Ts/2 |d/dt (Omega x J Omega)| (1.4e-8 N m). MBO and
# ESO force: the trapezoid on the rotating thrust, Ts^2/12 |d^2/dt^2 (R F_b)| while the
# torque step turns the vehicle (2.1e-8 N, 2.6e-8 N). MBO and ESO torque: the trapezoid on
# Omega x J Omega (3e-11 N m, 5e-11 N m).
@pytest.mark.parametrize("controller, channel, atol", [
    ("ndi_ndo", FORCE, 1e-12), ("ndi_ndo", TORQUE, 1e-7),
    ("ndi_mbo", FORCE, 1e-7), ("ndi_mbo", TORQUE, 1e-9),
    ("ndi_eso", FORCE, 1e-7), ("ndi_eso", TORQUE, 1e-9)],
    ids=["ndo-force", "ndo-torque", "mbo-force", "mbo-torque", "eso-force", "eso-torque"])
def test_step_estimate_is_the_sampled_continuous_response(step_estimates, controller, channel,
                                                          atol):
    # d_hat_k = g(t_k - t_j) d: first order 1/lambda (NDO, MBO), triple pole (ESO)
    np.testing.assert_allclose(step_estimates[controller][:, channel],
                               _step_expected(controller)[:, channel], rtol=0, atol=atol)


def test_step_estimate_starts_one_sample_after_the_step(step_estimates):
    # d_hat_j reads the wrench held over [t_j-1, t_j]: still zero (to rounding) for every
    # observer (the step test above checks g(t_k - t_j) d from j + 1 on)
    assert max(np.max(np.abs(d[J_STEP])) for d in step_estimates.values()) <= 1e-15


def _first_order_lag():
    return SLOPE * TS / (1.0 - np.exp(-BANDWIDTH * TS))


def _eso_lag():
    x = BANDWIDTH * TS
    a = np.exp(-x)
    return SLOPE * TS * (1 / (1 - a) + x * a / (1 - a) ** 2 - x**2 * a * (1 + a) / (1 - a) ** 3)


@pytest.mark.parametrize("controller", ["ndi_ndo", "ndi_mbo"])
def test_first_order_ramp_lag_is_slope_over_lambda_plus_the_hold(ramp_lags, controller):
    # s Ts / (1 - e^-lambda Ts) = s (1/lambda + Ts/2 + lambda Ts^2/12 ...); rtol 1e-7
    # (measured: 6e-9, the torque channel's gyroscopic term)
    np.testing.assert_allclose(ramp_lags[controller], _first_order_lag(), rtol=1e-7, atol=0)


def test_eso_ramp_lag_is_only_the_hold(ramp_lags):
    # the exact sum equals s Ts/2 (1 + 6e-11 .. 5e-10): no lag behind the staircase's mean
    # line, where the first-order observers lag by s / lambda (667 times more on the force
    # axes); rtol 1e-7 (measured 5e-9)
    np.testing.assert_allclose(ramp_lags["ndi_eso"], _eso_lag(), rtol=1e-7, atol=0)


# ---------------------------------------------------------------- nominal-case equalities
@pytest.fixture(scope="module")
def nominal_fast():
    """Every law on the nominal case, standard reference, full horizon (fast engine)."""
    keys = ("indi", "ndi_ndo", "ndi", "ndi_mbo", "ndi_eso")
    res = run_lanes([Lane(c, NOMINAL, 0, 0, record=True) for c in keys], S)
    return {c: res.runs[i] for i, c in enumerate(keys)}


@pytest.mark.parametrize("controller", ["ndi_mbo", "ndi_eso"])
def test_nominal_momentum_and_eso_estimates_are_rounding(nominal_fast, controller):
    # nominal model, ideal sensors, no wind: nothing to estimate. The difference quotient
    # m_n (v_k - v_k-1) / Ts (MBO) and the observer gains (ESO) scale the rounding of v
    # (eps |v| ~ 2e-16 m/s) by m_n / Ts ~ 2e4: atol 1e-11 N (measured over 10 s:
    # 9e-14 N MBO, 1.1e-12 N ESO)
    assert np.max(np.abs(nominal_fast[controller]["d_hat"])) <= 1e-11


@pytest.mark.parametrize("controller", ["indi", "ndi_ndo", "ndi_mbo", "ndi_eso"])
def test_nominal_laws_command_the_wrench_of_plain_ndi(nominal_fast, controller):
    # with d_hat at rounding every NDI law is plain NDI, and INDI's implicit estimate is
    # rounding too (S8): the same wrench to rounding, atol 1e-11 N (measured 4e-13 N)
    np.testing.assert_allclose(nominal_fast[controller]["w"], nominal_fast["ndi"]["w"],
                               rtol=0, atol=1e-11)


def test_momentum_observer_equals_the_ndo_under_a_force_step():
    # nominal model, exact measurements and a constant attitude (a force at the centre of
    # mass does not turn the fully actuated vehicle): the MBO's step-average residual is
    # the NDO's accelerometer residual, d_ext held over the last step, so both estimates
    # agree from the first sample (the hover wrench over [t_-1, t_0] leaves nothing to
    # estimate at t_0) along the standard reference; atol 1e-11 N as above (measured 7e-14)
    d_ext = np.zeros((N_STEP, 6))
    d_ext[J_STEP:, FORCE] = D_FORCE
    lanes = [Lane(c, NOMINAL, 0, 0, record=True) for c in ("ndi_ndo", "ndi_mbo")]
    runs = run_lanes(lanes, S, n_steps=N_STEP, d_ext=d_ext).runs
    np.testing.assert_allclose(runs[1]["d_hat"], runs[0]["d_hat"], rtol=0, atol=1e-11)


# ---------------------------------------------------------------- what the laws read
@pytest.mark.parametrize("controller", ["ndi", "ndi_mbo", "ndi_eso"])
def test_laws_on_the_fed_back_state_ignore_the_imu(controller):
    # without noisy_state_feedback these laws read the true v, Omega and the applied wrench
    # only (``reads``): a noisy, biased IMU leaves the run bitwise unchanged (NDI+NDO's
    # wrench moves by 0.5 N under the same change)
    bad_imu = replace(NOMINAL, name="nominal_bad_imu", sensor=CASES["bad_sensors"].sensor)
    ideal = simulate_fast(controller, NOMINAL, S, case_index=3, n_steps=2000)
    noisy = simulate_fast(controller, bad_imu, S, case_index=3, n_steps=2000)
    np.testing.assert_array_equal(noisy["w"], ideal["w"])


NOISY_FEEDBACK = S.with_options(noisy_state_feedback=True)


@pytest.mark.parametrize("controller", ["ndi_mbo", "ndi_eso"])
def test_observers_on_the_gyro_agree_between_engines(controller):
    # noisy_state_feedback: the observers read the gyro as Omega_fb; both engines give the
    # same wrench to 1e-9 relative (as tests/test_fast.py for the default options)
    case = CASES["bad_sensors"]
    a = simulate_control(controller, case, NOISY_FEEDBACK, case_index=3, n_steps=200)
    b = simulate_fast(controller, case, NOISY_FEEDBACK, case_index=3, n_steps=200)
    scale = np.maximum(np.maximum(np.abs(a["w"]), np.abs(b["w"])), 1e-12)
    assert np.max(np.abs(a["w"] - b["w"]) / scale) <= 1e-9


def test_momentum_observer_starts_from_the_gyro_sample_it_reads():
    # noisy_state_feedback: Omega_prev starts at the first gyro sample, so the first torque
    # residual is the hover wrench's imbalance G(Omega_m0) = Omega_m0 x J_n Omega_m0 (no
    # J_n b_g / Ts jump from the gyro bias): d_hat_tau,0 = (1 - e^-lambda Ts) G(Omega_m0)
    run = simulate_fast("ndi_mbo", CASES["bad_sensors"], NOISY_FEEDBACK, case_index=3,
                        n_steps=2)
    om = run["Omega_meas"][0]
    J_n = S.platform.inertia_matrix
    expected = (1.0 - np.exp(-BANDWIDTH[3:] * TS)) * np.cross(om, J_n @ om)
    np.testing.assert_allclose(run["d_hat"][0, TORQUE], expected, rtol=1e-9, atol=1e-18)
