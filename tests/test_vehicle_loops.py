"""The realistic-vehicle options (MODEL.md S16) in both engines.

With every option off the fast engine gives today's numbers bit for bit (a stored run of
the six cases and every registered law). With options on, the python-control loop and
the fast engine agree; closed forms check the specific-force IMU at hover, the latency
of each path, the rotor lag and the box the rotor inputs stay in.
"""

from pathlib import Path

import control as ct
import numpy as np
import pytest

from indindo.blocks.allocation import allocation_inverse, allocation_matrix
from indindo.blocks.dryden import DrydenTurbulence
from indindo.blocks.parameters import CASES, PAPER_CASES, Case, Lissajous, Settings, WindModel
from indindo.blocks.signals import vec
from indindo.blocks.vehicle import (Latency, RotorDynamics, RotorErrors, RotorLimits,
                                    VehicleOptions)
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS
from indindo.diagrams.fast import (N_EXO, N_PLANT, Lane, fast_step, initial_loop_state,
                                   lane_layout, run_lanes, simulate_fast, vehicle_offsets)
from indindo.diagrams.lanes import vector_doubles
from indindo.diagrams.registry import Chain, Controller, Part, law
from indindo.diagrams.simulate import simulate_control

#: runs of the engine stored before the options entered it, one per kind of CPU: the linear
#: algebra library picks its kernels by CPU (AVX-512 or not), and they round some last bits
#: differently, so a stored run is bitwise only on its kind
REFERENCES = {8: Path(__file__).parent / "data" / "paper_model_fast_0p05s.npz",
              4: Path(__file__).parent / "data" / "paper_model_fast_0p05s_avx2.npz"}
#: the laws the stored run covers, in its order
STORED_LAWS = ("indi", "ndi_ndo", "ndi", "ndi_mbo", "ndi_eso")
RTOL = 1e-9
N_AGREE = 500            # 0.05 s at Ts = 1e-4
N_ALONE = 200

ALL_ON = VehicleOptions(rotor_limits=RotorLimits(), rotor_dynamics=RotorDynamics(),
                        specific_force=True, latency=Latency(imu_samples=2, command_samples=1),
                        rotor_errors=RotorErrors(tilt_error_deg=3.0))
ALONE = {
    "rotor_limits": VehicleOptions(rotor_limits=RotorLimits()),
    "rotor_dynamics_measured": VehicleOptions(rotor_dynamics=RotorDynamics()),
    "rotor_dynamics_modelled": VehicleOptions(
        rotor_dynamics=RotorDynamics(feedback="modelled", nominal_time_constant=0.02)),
    "rotor_dynamics_commanded": VehicleOptions(
        rotor_dynamics=RotorDynamics(feedback="commanded")),
    "specific_force": VehicleOptions(specific_force=True),
    "imu_latency": VehicleOptions(latency=Latency(imu_samples=3)),
    "imu_latency_unmatched": VehicleOptions(
        latency=Latency(imu_samples=3, wrench_feedback="unmatched")),
    "command_latency": VehicleOptions(latency=Latency(command_samples=3)),
    "rotor_errors": VehicleOptions(rotor_errors=RotorErrors(tilt_error_deg=3.0)),
    "rotor_errors_imu_latency": VehicleOptions(rotor_errors=RotorErrors(),
                                               latency=Latency(imu_samples=2)),
}
DRYDEN_CASE = Case("dryden", wind=WindModel(
    "dryden", drag=2.0, process="dryden", turbulence=DrydenTurbulence(intensity="moderate")),
    sensor=CASES["bad_sensors"].sensor)


def _rel_err(a, b):
    scale = np.maximum(np.abs(a), np.abs(b))
    return float(np.max(np.abs(a - b) / np.where(scale > 1e-12, scale, 1.0)))


def _engines_gap(controller, case, case_index, settings, n_steps):
    """Largest relative gap over every recorded signal of the two engines."""
    a = simulate_control(controller, case, settings, case_index=case_index, n_steps=n_steps)
    b = simulate_fast(controller, case, settings, case_index=case_index, n_steps=n_steps)
    return max(_rel_err(a[name], b[name]) for name in a.signals)


# ------------------------------------------------------------------ every option off
@pytest.fixture(scope="module")
def paper_model_run():
    settings = Settings(duration=0.05)
    lanes = [Lane(k, c, ci, 0, 0, record=True) for ci, c in enumerate(PAPER_CASES)
             for k in STORED_LAWS]
    return lanes, run_lanes(lanes, settings)


@pytest.mark.parametrize("law_key", STORED_LAWS)
def test_options_off_is_the_stored_paper_model_bit_for_bit(paper_model_run, law_key):
    # the stored run was made before the options entered the engines: exact equality
    lanes, result = paper_model_run
    stored = np.load(REFERENCES[vector_doubles()])
    for i, lane in enumerate(lanes):
        if lane.controller != law_key:
            continue
        run = result.runs[i]
        key = f"{lane.controller}__{lane.case.name}"
        last = np.concatenate([run[n][-1] for n in ("p", "v", "R", "Omega", "w_applied",
                                                    "acc_meas")])
        assert np.array_equal(run["w"][::5], stored[key + "__w"]), key
        assert np.array_equal(last, stored[key + "__last"]), key


def test_options_off_add_no_state():
    # the paper's loop: plant, then the law's blocks, nothing in between
    layout = lane_layout("indi", Settings())
    assert (layout.c0, vehicle_offsets(Settings())) == (N_PLANT, {})


# ------------------------------------------------------------------ both engines
@pytest.mark.parametrize("case_index", range(len(PAPER_CASES)))
def test_engines_agree_with_every_option_on(case_index):
    settings = Settings().with_vehicle(ALL_ON)
    gaps = {k: _engines_gap(k, PAPER_CASES[case_index], case_index, settings, N_AGREE)
            for k in registry.keys()}
    assert max(gaps.values()) <= RTOL, gaps


@pytest.mark.parametrize("option", ALONE)
def test_engines_agree_with_each_option_alone(option):
    settings = Settings().with_vehicle(ALONE[option])
    gaps = {k: _engines_gap(k, PAPER_CASES[5], 5, settings, N_ALONE) for k in registry.keys()}
    assert max(gaps.values()) <= RTOL, gaps


def test_engines_agree_on_a_dryden_wind():
    gap = _engines_gap("indi", DRYDEN_CASE, 0, Settings(), N_ALONE)
    assert gap <= RTOL


def test_realistic_preset_runs_every_law_in_both_engines():
    settings = Settings().with_vehicle("realistic")
    gaps = {k: _engines_gap(k, PAPER_CASES[4], 4, settings, N_ALONE) for k in registry.keys()}
    assert max(gaps.values()) <= RTOL, gaps


# ------------------------------------------------------------------ closed forms
HOVER_SETTINGS = Settings(reference=Lissajous(amplitude_x=0.0, amplitude_y=0.0),
                          initial_position=(0.0, 0.0, 0.8))


def test_specific_force_imu_reads_plus_g_on_body_z_at_hover():
    # one step of the loop from rest at hover (R = I, w_held = w_hover, nominal plant):
    # the IMU's own output enters the delay line; it is (0, 0, +g) to rounding
    settings = HOVER_SETTINGS.with_vehicle(
        VehicleOptions(specific_force=True, latency=Latency(imu_samples=1)))
    case = CASES["nominal"]
    x0 = initial_loop_state("ndi_ndo", settings, case, np.zeros(N_EXO))
    x1 = fast_step("ndi_ndo", settings, case, x0, np.zeros(N_EXO))
    o = vehicle_offsets(settings)["imu_acc_delay"]
    g = settings.platform.gravity
    np.testing.assert_allclose(x1[o:o + 3], [0.0, 0.0, g], rtol=0, atol=1e-12)


def _hover_step_response(controller, vehicle, signal, k0=20, n=60):
    """``signal`` of a run at hover with a 1 N step of ``d_ext`` (world x) from step k0."""
    settings = HOVER_SETTINGS.with_vehicle(vehicle)
    d_ext = np.zeros((n, 6))
    d_ext[k0:, 0] = 1.0
    return simulate_fast(controller, CASES["nominal"], settings, n_steps=n, d_ext=d_ext)[signal]


def _first_departure(values, tol=1e-6):
    """First step whose value differs from the first sample by more than ``tol``."""
    moved = np.any(np.abs(values - values[0]) > tol, axis=1)
    return int(np.argmax(moved)) if moved.any() else None


@pytest.mark.parametrize("d", [1, 4])
@pytest.mark.parametrize("controller", ["indi", "ndi_ndo"])
def test_imu_latency_delays_the_measured_response_by_d_samples(controller, d):
    base = _first_departure(_hover_step_response(controller, VehicleOptions(), "acc_meas"))
    late = _first_departure(_hover_step_response(
        controller, VehicleOptions(latency=Latency(imu_samples=d)), "acc_meas"))
    assert (base, late) == (21, 21 + d)


@pytest.mark.parametrize("d", [1, 4])
@pytest.mark.parametrize("controller", ["indi", "ndi"])
def test_command_latency_delays_the_applied_wrench_by_d_samples(controller, d):
    # the law reacts at k0 + 1; F u_k-1 acts from k0 + 2, d samples later with the delay
    base = _first_departure(_hover_step_response(controller, VehicleOptions(), "w_applied"))
    late = _first_departure(_hover_step_response(
        controller, VehicleOptions(latency=Latency(command_samples=d)), "w_applied"))
    assert (base, late) == (22, 22 + d)


# ---- a law that commands one constant wrench: a step from the hover rotor speeds
STEP_WRENCH = np.array([0.3, -0.2, 12.0, 0.01, -0.02, 0.005])


def constant_wrench_chain(settings, case):
    w = STEP_WRENCH.copy()
    block = ct.nlsys(None, lambda t, x, u, params: w.copy(), name="constant_wrench",
                     dt=settings.sample_time, inputs=0, outputs=vec("w", 6))
    return Chain((Part(block, {}),), wrench="constant_wrench.w")


@law
def constant_wrench_step(xc, xc_next, s, p, w, out):
    wrench = p[0]
    for i in range(6):
        w[i] = wrench[i]


CONSTANT = Controller(key="constant_wrench", label="constant wrench", colour="k", reads=(),
                      chain=constant_wrench_chain, outputs=(),
                      law_step=constant_wrench_step, pack=lambda settings: (STEP_WRENCH,),
                      description="a constant commanded wrench (test law)")


@pytest.fixture(scope="module")
def constant_law():
    registry.register(CONSTANT)
    yield CONSTANT.key
    registry.unregister(CONSTANT.key)


def test_rotor_speeds_after_a_commanded_step_follow_the_first_order_lag(constant_law):
    # the rotors start at the hover speeds; the command u_c = F^-1 w_step is held from
    # k = 0. Compared: the rotor speeds omega = sign(u) sqrt(|u|) recovered from the
    # measured feedback (u = F^-1 w_applied), normalised as (omega_k - c)/(omega_0 - c)
    # with c = sqrt(u_c), against exp(-t_k / tau_m). The wrench itself is F omega|omega|,
    # not a first-order response in w. On the python-control loop: the test law's fast
    # engine would compile for half a minute, and the engines' agreement under rotor
    # dynamics is tested on their own.
    tau, n = 0.03, 900
    settings = Settings().with_vehicle(VehicleOptions(rotor_dynamics=RotorDynamics(tau)))
    run = simulate_control(constant_law, CASES["nominal"], settings, n_steps=n)
    F = allocation_matrix(settings.platform)
    u = run["w_applied"] @ allocation_inverse(F).T
    omega = np.sign(u) * np.sqrt(np.abs(u))
    c = np.sqrt(allocation_inverse(F) @ STEP_WRENCH)
    ratio = (omega - c) / (omega[0] - c)
    expected = np.exp(-np.arange(n) * settings.sample_time / tau)
    np.testing.assert_allclose(ratio, np.broadcast_to(expected[:, None], ratio.shape),
                               rtol=0, atol=1e-9)


@pytest.fixture(scope="module")
def limited_runs():
    settings = Settings(duration=0.05).with_vehicle(VehicleOptions(rotor_limits=RotorLimits()))
    lanes = [Lane(k, c, ci, 0, 0, record=True) for ci, c in enumerate(PAPER_CASES)
             for k in registry.keys()]
    return settings, lanes, run_lanes(lanes, settings)


def test_rotor_inputs_stay_inside_the_box_at_every_step(limited_runs):
    settings, lanes, result = limited_runs
    low, high = settings.vehicle.rotor_limits.bounds(settings.platform)
    u = np.stack([result.runs[i]["u"] for i in range(len(lanes))])
    assert np.all(u >= low) and np.all(u <= high)


def test_saturated_runs_are_not_diverged(limited_runs):
    # the transient from p0 drives rotors to u_max in most lanes; none of them is diverged
    settings, lanes, result = limited_runs
    high = settings.vehicle.rotor_limits.upper(settings.platform)
    saturated = [i for i in range(len(lanes)) if np.any(result.runs[i]["u"] == high)]
    assert len(saturated) >= len(lanes) // 2
    assert [result.diverged_at[i] for i in saturated] == [None] * len(saturated)


def test_limits_leave_an_unsaturated_command_bitwise():
    # inside the box box_allocate returns F^-1 w itself: the first step from hover (whose
    # command lies inside the box) gives the same next state with and without limits
    case = CASES["nominal"]
    off = HOVER_SETTINGS
    on = HOVER_SETTINGS.with_vehicle(VehicleOptions(rotor_limits=RotorLimits()))
    x0 = initial_loop_state("indi", off, case, np.zeros(N_EXO))
    assert np.array_equal(fast_step("indi", off, case, x0, np.zeros(N_EXO)),
                          fast_step("indi", on, case, x0, np.zeros(N_EXO)))


def test_modelled_feedback_with_the_true_time_constant_is_the_measured_one():
    # the controller's model runs on the commands the rotors receive: with tau_n = tau it
    # reproduces the rotor state, so every signal is the same
    measured = Settings(duration=0.02).with_vehicle(
        VehicleOptions(rotor_dynamics=RotorDynamics(feedback="measured")))
    modelled = Settings(duration=0.02).with_vehicle(
        VehicleOptions(rotor_dynamics=RotorDynamics(feedback="modelled")))
    a = simulate_fast("indi", PAPER_CASES[3], measured, case_index=3)
    b = simulate_fast("indi", PAPER_CASES[3], modelled, case_index=3)
    assert all(np.array_equal(a[n], b[n]) for n in a.signals)


def test_command_memory_feedback_is_the_last_command():
    # "commanded": the laws' applied wrench is F u_k-1 of the allocation's own output
    settings = Settings(duration=0.01).with_vehicle(
        VehicleOptions(rotor_dynamics=RotorDynamics(feedback="commanded"),
                       latency=Latency(command_samples=2)))
    run = simulate_fast("ndi_ndo", PAPER_CASES[1], settings, case_index=1)
    F = allocation_matrix(settings.platform)
    np.testing.assert_allclose(run["w_applied"][1:], run["u"][:-1] @ F.T, rtol=1e-13,
                               atol=1e-12)


# ------------------------------------------------------------------ rotor errors (S16.11)
ERRORS = RotorErrors(thrust_ratio=0.8, torque_ratio=0.8)


@pytest.fixture(scope="module")
def error_hover_runs():
    settings = HOVER_SETTINGS.with_vehicle(VehicleOptions(rotor_errors=ERRORS))
    return settings, {k: simulate_fast(k, Case("hover"), settings, n_steps=20000)
                      for k in PAPER_CONTROLLERS}


def test_rotor_errors_leave_the_laws_reading_the_nominal_wrench_of_the_last_command():
    settings = Settings(duration=0.01).with_vehicle(VehicleOptions(rotor_errors=ERRORS))
    run = simulate_fast("indi", PAPER_CASES[1], settings, case_index=1)
    F = allocation_matrix(settings.platform)
    np.testing.assert_allclose(run["w_applied"][1:], run["u"][:-1] @ F.T, rtol=1e-13,
                               atol=1e-12)


@pytest.mark.parametrize("controller", PAPER_CONTROLLERS)
def test_under_weaker_rotors_the_papers_laws_command_the_hover_thrust_over_the_ratio(
        error_hover_runs, controller):
    # the plant feels r F u: the disturbance estimate makes up the missing (1 - r) m g;
    # after 2 s the slowest (the NDO's) is within 1e-4 of it
    settings, runs = error_hover_runs
    weight = settings.platform.mass * settings.platform.gravity
    assert run_thrust(runs[controller]) == pytest.approx(weight / ERRORS.thrust_ratio,
                                                         rel=5e-4)


def run_thrust(run) -> float:
    """The commanded body-z force of the run's last step [N]."""
    return float(run["w"][-1, 2])


def test_world_acceleration_undoes_the_specific_force_with_an_ideal_sensor():
    # ideal IMU: acc_meas = R (R^T (a + g e3)) - g e3 = a to rounding, so the laws read
    # the paper's signal; the runs stay within 1e-9 of the paper's over 0.02 s
    on = Settings(duration=0.02).with_vehicle(VehicleOptions(specific_force=True))
    off = Settings(duration=0.02)
    a = simulate_fast("indi", CASES["nominal"], off)
    b = simulate_fast("indi", CASES["nominal"], on)
    assert _rel_err(a["w"], b["w"]) <= 1e-9


# ------------------------------------------------ saturation: no law winds up (S16.1)
#: a lateral force step on the nominal case of the realistic vehicle: 4 N along x for 1 s
#: from t = 3 s clips the rotor box (the lateral force of the tilted rotors at level
#: attitude is small), yet the vehicle can still recover once it ends
STEP_FORCE, STEP_START, STEP_END, WINDUP_HORIZON = 4.0, 3.0, 4.0, 8.0
#: the disturbance estimate of a law that does not wind up is back on the undisturbed
#: run's within this [N or N m] 2 s after the step ends
ESTIMATE_RECOVERED = 0.05
#: and the position is back within this [m] of the undisturbed run's 3 s after it
POSITION_RECOVERED = 0.15


@pytest.fixture(scope="module")
def clipped_step_runs():
    settings = Settings(duration=WINDUP_HORIZON).with_vehicle("realistic")
    n, ts = settings.n_steps, settings.sample_time
    d_ext = np.zeros((n, 6))
    d_ext[round(STEP_START / ts):round(STEP_END / ts), 0] = STEP_FORCE
    nominal = PAPER_CASES[0]
    return settings, {key: (simulate_fast(key, nominal, settings),
                            simulate_fast(key, nominal, settings, d_ext=d_ext))
                      for key in STORED_LAWS}


def _step_index(seconds, settings):
    return round(seconds / settings.sample_time)


def test_the_force_step_clips_the_rotor_box_for_every_law(clipped_step_runs):
    settings, runs = clipped_step_runs
    k0, k1 = _step_index(STEP_START, settings), _step_index(STEP_END, settings)
    clipped = {}
    for key, (_, stepped) in runs.items():
        u = stepped["u"]
        at_limit = np.isclose(u, u.max(), rtol=1e-12) | np.isclose(u, 0.0, atol=1e-12)
        clipped[key] = at_limit[k0:k1].any(axis=1).mean()
    assert all(share > 0.1 for share in clipped.values()), clipped


def test_no_disturbance_estimate_winds_up_under_clipping(clipped_step_runs):
    settings, runs = clipped_step_runs
    k = _step_index(STEP_END + 2.0, settings)
    gaps = {key: float(np.abs(stepped["d_hat"][k:] - plain["d_hat"][k:]).max())
            for key, (plain, stepped) in runs.items() if "d_hat" in stepped.signals}
    assert gaps and all(g < ESTIMATE_RECOVERED for g in gaps.values()), gaps


def test_every_law_recovers_its_path_after_the_clipped_step(clipped_step_runs):
    settings, runs = clipped_step_runs
    k = _step_index(STEP_END + 3.0, settings)
    gaps = {key: float(np.linalg.norm(stepped["p"][k:] - plain["p"][k:], axis=1).max())
            for key, (plain, stepped) in runs.items()}
    assert all(g < POSITION_RECOVERED for g in gaps.values()), gaps
