"""The two closed loops (MODEL.md S8-S10): structure, wiring and the nominal equivalence."""

import math
import warnings

import control as ct
import numpy as np
import pytest

from indindo.blocks.allocation import allocation_matrix
from indindo.blocks.filters import filter_pole
from indindo.blocks.ndo import observer_decay
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, Case, SensorQuality
from indindo.blocks.signals import signals
from indindo.diagrams.loops import (EXOGENOUS_INPUTS, INDI_OUTPUTS, NDO_OUTPUTS, loop_initial_state,
                            make_indi_loop, make_loop, make_ndi_ndo_loop)
from indindo.diagrams.simulate import simulate_control

S = DEFAULT_SETTINGS
TS = S.sample_time
N_NOMINAL = 500  # 0.05 s
N_STOCH = 300
M_N = S.platform.mass
G = S.platform.gravity
W_HOVER = S.platform.hover_wrench
F = allocation_matrix(S.platform)
NOMINAL = CASES["nominal"]
STRESS = CASES["combined_stress"]


@pytest.fixture(scope="module")
def nominal():
    return {c: simulate_control(c, NOMINAL, S, n_steps=N_NOMINAL) for c in ("indi", "ndi_ndo")}


@pytest.fixture(scope="module")
def nominal_unsync():
    return simulate_control("indi", NOMINAL, S.with_options(synchronize=False),
                            n_steps=N_NOMINAL)


@pytest.fixture(scope="module")
def stress():
    # stochastic case (wind, mismatch, noisy biased sensors): exercises every path
    return {c: simulate_control(c, STRESS, S, seed=3, case_index=5, rep=1, n_steps=N_STOCH)
            for c in ("indi", "ndi_ndo")}


def _lpf(x, phi, y_prev):
    """y_k = phi y_k-1 + (1 - phi) x_k, written with numpy (S6)."""
    y = np.empty_like(x)
    for k in range(len(x)):
        y_prev = y[k] = phi * y_prev + (1 - phi) * x[k]
    return y


def _diff(x, x_prev):
    return np.diff(np.vstack([x_prev, x]), axis=0) / TS


# ------------------------------------------------------------------ nominal equivalence
def test_nominal_loops_command_the_same_wrench(nominal):
    np.testing.assert_allclose(nominal["indi"]["w"], nominal["ndi_ndo"]["w"], rtol=0, atol=1e-10)


def test_unsynchronised_indi_departs_from_ndi(nominal, nominal_unsync):
    assert np.abs(nominal_unsync["w"] - nominal["ndi_ndo"]["w"]).max() > 1e-3


def test_unsynchronised_indi_uses_last_applied_wrench(nominal_unsync):
    np.testing.assert_array_equal(nominal_unsync["w_f"], nominal_unsync["w_applied"])


def test_first_wrench_is_ndi_of_initial_error(nominal):
    # k = 0: p = p0, v = 0, R = I; a_c = a_r - K_v (0 - v_r) - K_p (p0 - p_r) at t = 0
    K_p, K_v = np.array(S.gains.position), np.array(S.gains.velocity)
    p_r = np.array([math.sin(math.pi / 3), 0.0, 0.8])
    v_r = np.array([math.cos(math.pi / 3), 1.4, 0.0])
    a_r = np.array([-math.sin(math.pi / 3), 0.0, 0.0])
    a_c = a_r + K_v * v_r - K_p * (np.array(S.initial_position) - p_r)
    expected = np.concatenate([M_N * (a_c + G * np.array([0, 0, 1.0])), np.zeros(3)])
    for run in nominal.values():
        np.testing.assert_allclose(run["w"][0], expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("controller", ["indi", "ndi_ndo"])
def test_nominal_attitude_stays_identity(nominal, controller):
    run = nominal[controller]
    np.testing.assert_allclose(run["R"], np.broadcast_to(np.eye(3).ravel(), run["R"].shape),
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("controller", ["indi", "ndi_ndo"])
def test_nominal_run_completes_from_p0(nominal, controller):
    run = nominal[controller]
    assert (run.status, tuple(run["p"][0]), run["p"].shape) == (
        "completed", S.initial_position, (N_NOMINAL, 3))


# ------------------------------------------------------------------ wiring (S10)
@pytest.mark.parametrize("controller", ["indi", "ndi_ndo"])
def test_applied_wrench_is_F_u_of_previous_step(stress, controller):
    run = stress[controller]
    expected = np.vstack([W_HOVER, run["u"][:-1] @ F.T])
    np.testing.assert_allclose(run["w_applied"], expected, rtol=0, atol=1e-10)


@pytest.mark.parametrize("controller", ["indi", "ndi_ndo"])
def test_rotor_inputs_realise_commanded_wrench(stress, controller):
    run = stress[controller]
    np.testing.assert_allclose(run["u"] @ F.T, run["w"], rtol=0, atol=1e-10)


def test_indi_filters_measured_acceleration(stress):
    run = stress["indi"]
    phi = filter_pole(S.filters.translational_cutoff_hz, TS)
    np.testing.assert_allclose(run["acc_f"], _lpf(run["acc_meas"], phi, run["acc_meas"][0]),
                               rtol=0, atol=1e-12)


def test_indi_differentiates_filtered_gyro(stress):
    run = stress["indi"]
    phi = filter_pole(S.filters.rotational_cutoff_hz, TS)
    om_f = _lpf(run["Omega_meas"], phi, run["Omega_meas"][0])
    np.testing.assert_allclose(run["Omega_dot_f"], _diff(om_f, om_f[0]), rtol=0, atol=1e-8)


def test_indi_filters_applied_wrench_with_same_filters(stress):
    run = stress["indi"]
    phi_t = filter_pole(S.filters.translational_cutoff_hz, TS)
    phi_r = filter_pole(S.filters.rotational_cutoff_hz, TS)
    expected = np.hstack([_lpf(run["w_applied"][:, :3], phi_t, W_HOVER[:3]),
                          _lpf(run["w_applied"][:, 3:], phi_r, W_HOVER[3:])])
    np.testing.assert_allclose(run["w_f"], expected, rtol=0, atol=1e-11)


def test_indi_law_in_loop(stress):
    run = stress["indi"]
    R = run["R"].reshape(-1, 3, 3)
    J_n = S.platform.inertia_matrix
    force = run["w_f"][:, :3] + M_N * np.einsum("kji,kj->ki", R, run["nu"][:, :3] - run["acc_f"])
    torque = run["w_f"][:, 3:] + (run["nu"][:, 3:] - run["Omega_dot_f"]) @ J_n.T
    np.testing.assert_allclose(run["w"], np.hstack([force, torque]), rtol=0, atol=1e-10)


def test_ndo_differentiates_raw_gyro(stress):
    run = stress["ndi_ndo"]
    om = run["Omega_meas"]
    np.testing.assert_allclose(run["Omega_dot_meas"], _diff(om, om[0]), rtol=0, atol=1e-8)


def test_ndo_estimate_follows_residual_recurrence(stress):
    run = stress["ndi_ndo"]
    R = run["R"].reshape(-1, 3, 3)
    J_n = S.platform.inertia_matrix
    om, w_prev = run["Omega_meas"], run["w_applied"]
    r_F = M_N * (run["acc_meas"] + G * np.array([0, 0, 1.0])) - np.einsum(
        "kij,kj->ki", R, w_prev[:, :3])
    r_tau = run["Omega_dot_meas"] @ J_n.T + np.cross(om, om @ J_n.T) - w_prev[:, 3:]
    decay = observer_decay(S.observer, TS)
    expected = _lpf(np.hstack([r_F, r_tau]), decay, np.zeros(6))
    # r_tau carries J_n Omega_dot_meas ~ 1e-3 * 1e3 rad/s^2 from gyro noise differences
    np.testing.assert_allclose(run["d_hat"], expected, rtol=0, atol=1e-9)


def test_ndi_law_in_loop(stress):
    run = stress["ndi_ndo"]
    R = run["R"].reshape(-1, 3, 3)
    J_n = S.platform.inertia_matrix
    om, nu, d = run["Omega"], run["nu"], run["d_hat"]
    force = np.einsum("kji,kj->ki", R, M_N * (nu[:, :3] + G * np.array([0, 0, 1.0])) - d[:, :3])
    torque = nu[:, 3:] @ J_n.T + np.cross(om, om @ J_n.T) - d[:, 3:]
    np.testing.assert_allclose(run["w"], np.hstack([force, torque]), rtol=0, atol=1e-10)


def test_same_realisation_drives_both_loops(stress):
    # common random numbers (S11): identical first measurement noise on both loops
    np.testing.assert_array_equal(stress["indi"]["acc_meas"][0], stress["ndi_ndo"]["acc_meas"][0])


# ------------------------------------------------------------------ external disturbance
def test_constant_external_force_is_estimated_exactly():
    # nominal model, ideal sensors, constant world force d at the CoM: the residual r_F is d
    # at every step, so d_hat_F,k = (1 - e^(-lambda_F t_k+1)) d and d_hat_tau = 0
    n = 200
    d = np.array([0.5, -0.3, 0.2])
    loop = make_ndi_ndo_loop(S, NOMINAL)
    d_ext = np.concatenate([d, np.zeros(3)])
    x0 = loop_initial_state(loop, S, NOMINAL, np.zeros(3), np.zeros(3), np.zeros(3), d_ext)
    U = np.zeros((len(EXOGENOUS_INPUTS), n))
    U[3:9] = d_ext[:, None]
    resp = ct.input_output_response(loop, np.arange(n) * TS, U, X0=x0)
    labels = list(loop.output_labels)
    d_hat = resp.outputs[[labels.index(f"d_hat[{i}]") for i in range(6)]].T
    lam = S.observer.force_bandwidth
    t_next = (np.arange(n) + 1)[:, None] * TS
    expected = np.hstack([(1 - np.exp(-lam * t_next)) * d, np.zeros((n, 3))])
    np.testing.assert_allclose(d_hat, expected, rtol=0, atol=1e-12)


def test_noisy_state_feedback_feeds_gyro_bias_to_outer_loop():
    # R = I, Omega = 0 at k = 0: alpha_c = -K_Omega b_g [1, 1, 1]
    b_g = 0.01
    case = Case("gyro_bias", sensor=SensorQuality("b", bias_gyro=b_g))
    run = simulate_control("ndi_ndo", case, S.with_options(noisy_state_feedback=True),
                           n_steps=3)
    np.testing.assert_allclose(run["nu"][0, 3:], -np.array(S.gains.angular_rate) * b_g,
                               rtol=1e-12, atol=0)


# ------------------------------------------------------------------ diagram structure
VARIANTS = [dict(synchronize=s, noisy_state_feedback=n) for s in (True, False)
            for n in (False, True)]


@pytest.mark.parametrize("controller", ["indi", "ndi_ndo"])
@pytest.mark.parametrize("options", VARIANTS)
def test_diagram_has_no_unused_signal(controller, options):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # python-control warns on any unused signal
        loop = make_loop(controller, S.with_options(**options), STRESS)
    assert isinstance(loop, ct.InterconnectedSystem)


@pytest.mark.parametrize("make", [make_indi_loop, make_ndi_ndo_loop])
def test_exogenous_inputs_are_named(make):
    assert list(make(S, NOMINAL).input_labels) == signals(
        ("v_wind", 3), ("d_ext", 6), ("n_acc", 3), ("n_gyro", 3), ("n_pose", 6))


@pytest.mark.parametrize("make, outputs", [(make_indi_loop, INDI_OUTPUTS),
                                           (make_ndi_ndo_loop, NDO_OUTPUTS)])
def test_named_outputs_exist(make, outputs):
    assert list(make(S, NOMINAL).output_labels) == signals(*outputs)


def test_required_outputs_are_present():
    needed = {"p", "R", "Omega", "w", "u"}
    bases = [{lab.split("[")[0] for lab in make(S, NOMINAL).output_labels}
             for make in (make_indi_loop, make_ndi_ndo_loop)]
    assert (needed <= bases[0], needed | {"d_hat"} <= bases[1]) == (True, True)


def test_loops_are_discrete_at_Ts():
    assert {make(S, NOMINAL).dt for make in (make_indi_loop, make_ndi_ndo_loop)} == {TS}


def test_unsynchronised_indi_has_no_wrench_filters():
    names = {b.name for b in make_indi_loop(S.with_options(synchronize=False), NOMINAL).syslist}
    assert names.isdisjoint({"force_filter", "torque_filter"})


def test_unknown_controller_is_rejected():
    with pytest.raises(ValueError, match=r"unknown controller 'pid'; known: indi, ndi_ndo"):
        make_loop("pid", S, NOMINAL)


def test_first_samples_from_the_case_constants_equal_the_first_samples_alone():
    from indindo.diagrams.loops import first_sample_constants, first_samples

    case = CASES["combined_stress"]
    args = (DEFAULT_SETTINGS, case, [1.0, -0.5, 0.2], [0.01, 0.02, -0.03], [0.1, 0.0, -0.1])
    alone = first_samples(*args)
    shared = first_samples(*args, constants=first_sample_constants(DEFAULT_SETTINGS, case))
    assert all(np.array_equal(alone[k], shared[k]) for k in alone)  # atol = rtol = 0


# ------------------------------------------------------------------ matched latency (S16.4)
#: the two laws' wrenches agree to rounding: relative to the largest wrench component
EQUIVALENCE_RTOL = 1e-9
N_LATENCY = 150


def _latency_settings(d, feedback="matched"):
    from indindo.blocks.vehicle import Latency, VehicleOptions

    return S.with_vehicle(VehicleOptions(latency=Latency(imu_samples=d, wrench_feedback=feedback)))


@pytest.fixture(scope="module")
def latency_runs():
    return {(d, fb, c): simulate_control(c, NOMINAL, _latency_settings(d, fb), n_steps=N_LATENCY)
            for d in (1, 3) for fb in ("matched", "unmatched") for c in ("indi", "ndi_ndo")}


@pytest.mark.parametrize("d", [1, 3])
def test_matched_imu_latency_keeps_the_nominal_equivalence(latency_runs, d):
    a, b = latency_runs[d, "matched", "indi"]["w"], latency_runs[d, "matched", "ndi_ndo"]["w"]
    assert np.abs(a - b).max() <= EQUIVALENCE_RTOL * np.abs(a).max()


@pytest.mark.parametrize("d", [1, 3])
def test_unmatched_imu_latency_breaks_the_nominal_equivalence(latency_runs, d):
    a, b = latency_runs[d, "unmatched", "indi"]["w"], latency_runs[d, "unmatched", "ndi_ndo"]["w"]
    assert np.abs(a - b).max() > 1e-3 * np.abs(a).max()


@pytest.mark.parametrize("controller, source", [("indi", "wrench_delay.y"),
                                                ("ndi_ndo", "wrench_delay.y"),
                                                ("ndi_mbo", "plant.w_applied"),
                                                ("ndi_eso", "plant.w_applied")])
def test_only_the_laws_that_read_the_imu_read_the_delayed_wrench(controller, source):
    from indindo.diagrams import registry
    from indindo.diagrams.loops import shared_sources

    sources = shared_sources(_latency_settings(2), registry.get(controller))
    assert sources["w_applied"] == source


def test_unmatched_latency_adds_no_wrench_delay():
    from indindo.diagrams import registry
    from indindo.diagrams.loops import loop_blocks

    names = [b.name for b in loop_blocks(registry.get("indi"), _latency_settings(2, "unmatched"),
                                         NOMINAL)]
    assert "wrench_delay" not in names and "imu_acc_delay" in names


def test_the_delayed_wrench_is_the_applied_wrench_d_samples_late(latency_runs):
    # the recorded w_applied of INDI under matched latency is the wrench its delay line
    # gives: F u of the command d + 1 steps before (the hover wrench before the first)
    d, run = 3, latency_runs[3, "matched", "indi"]
    expected = np.vstack([np.tile(W_HOVER, (d + 1, 1)), run["u"][:-(d + 1)] @ F.T])
    np.testing.assert_allclose(run["w_applied"], expected, rtol=0, atol=1e-10)
