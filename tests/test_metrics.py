"""S12 metrics and the rotor-input metrics (S16) against closed forms and numpy."""

import math

import numpy as np
import pytest

from indindo.blocks.parameters import DEFAULT_SETTINGS, PAPER_CASES
from indindo.blocks.vehicle import RotorLimits, VehicleOptions
from indindo.diagrams.metrics import (VEHICLE_METRICS, rms_wrench_difference, rotor_box,
                                      run_metrics, steady_state_index, vehicle_run_metrics)

TS = 1e-4


def _zeros(n, m=3):
    return np.zeros((n, m))


def test_rms_of_a_sinusoid_is_amplitude_over_sqrt2():
    n = 100_000  # 10 s = exactly 10 periods of 1 Hz
    t = np.arange(n) * TS
    e_p = _zeros(n)
    e_p[:, 0] = 0.3 * np.sin(2 * np.pi * t)
    m = run_metrics(e_p, _zeros(n), _zeros(n, 6), sample_time=TS)
    assert m["rms_p"] == pytest.approx(0.3 / math.sqrt(2), rel=1e-12)


def test_rms_of_circular_error_is_its_radius():
    n = 20_000
    t = np.arange(n) * TS
    e_R = np.stack([0.2 * np.cos(t), 0.2 * np.sin(t), np.zeros(n)], axis=1)
    m = run_metrics(_zeros(n), e_R, _zeros(n, 6), sample_time=TS)
    assert m["rms_R"] == pytest.approx(0.2, rel=1e-12)


def test_energy_of_a_constant_wrench_is_T_times_its_squared_norm():
    n = 100_000
    w = np.tile([1.0, -2.0, 9.0, 0.1, 0.0, -0.3], (n, 1))
    m = run_metrics(_zeros(n), _zeros(n), w, sample_time=TS)
    # a running sum of 1e5 equal terms: rounding error bound n * eps ~ 2e-11
    assert m["energy"] == pytest.approx(10.0 * np.sum(w[0] ** 2), rel=2e-11)


def test_steady_state_window_starts_at_exactly_2p5_s():
    assert steady_state_index(2.5, TS) == 25_000


def test_steady_state_rms_ignores_samples_before_t_ss():
    n = 100_000
    e_p = _zeros(n)
    e_p[:25_000, 1] = 100.0  # transient: must not count
    e_p[25_000:, 1] = 0.5
    m = run_metrics(e_p, _zeros(n), _zeros(n, 6), sample_time=TS)
    assert m["rms_p_ss"] == pytest.approx(0.5, rel=1e-12)


def test_steady_state_rms_includes_the_sample_at_t_ss():
    n = 100_000
    e_p = _zeros(n)
    e_p[25_000, 2] = 1.0
    m = run_metrics(e_p, _zeros(n), _zeros(n, 6), sample_time=TS)
    assert m["rms_p_ss"] == pytest.approx(math.sqrt(1.0 / 75_000), rel=1e-12)


def test_rms_wrench_difference_of_a_constant_offset():
    w = np.random.default_rng(0).normal(size=(1000, 6))
    offset = np.array([3.0, 0.0, 4.0, 0.0, 0.0, 0.0])
    assert rms_wrench_difference(w + offset, w) == pytest.approx(5.0, rel=1e-12)


def test_rms_wrench_difference_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match="w_indi"):
        rms_wrench_difference(np.zeros((10, 6)), np.zeros((9, 6)))


# ------------------------------------------------ what the rotors were asked for (S16)
def _numpy_vehicle_columns(w, u, box, k_ss):
    """The rotor-input columns computed directly with numpy (independent of the kernel)."""
    u_dem = w @ box.F_inv.T
    on_bound = ((np.abs(u - box.lower) <= 1e-9 * box.u_max)
                | (np.abs(u - box.upper) <= 1e-9 * box.u_max)).any(axis=1)
    force, torque = np.linalg.norm(w[:, :3], axis=1), np.linalg.norm(w[:, 3:], axis=1)
    beyond = ((u_dem < box.lower) | (u_dem > box.upper)).any(axis=1).mean()
    return {"frac_negative_thrust": (u_dem < 0).any(axis=1).mean(),
            "frac_beyond_limits": beyond,
            "frac_at_limit": on_bound.mean() if box.limits else math.nan,
            "u_peak_over_max": np.abs(u_dem).max() / box.u_max,
            "asked_beyond_limits": float(beyond > 0),
            "force_peak": force.max(), "torque_peak": torque.max(),
            "force_ss": force[k_ss:].mean(), "torque_ss": torque[k_ss:].mean()}


@pytest.fixture(scope="module")
def full_runs():
    """Nominal, the paper's model and the realistic vehicle, the whole horizon, recorded:
    (settings, the fast engine's metrics, the recorded run) by vehicle."""
    from indindo.diagrams.fast import Lane, run_lanes

    out = {}
    for vehicle in ("paper", "realistic"):
        settings = DEFAULT_SETTINGS.with_vehicle(vehicle)
        res = run_lanes([Lane("indi", PAPER_CASES[0], 0, record=True)], settings)
        out[vehicle] = (settings, res.metrics[0], res.runs[0])
    return out


@pytest.mark.parametrize("vehicle", ["paper", "realistic"])
def test_vehicle_columns_of_the_fast_engine_equal_numpy_on_its_recorded_run(full_runs, vehicle):
    settings, metrics, run = full_runs[vehicle]
    expected = _numpy_vehicle_columns(run["w"], run["u"], rotor_box(settings),
                                      steady_state_index(settings.steady_state_start,
                                                         settings.sample_time))
    got = {k: metrics[k] for k in VEHICLE_METRICS}
    # running sums over 1e5 steps against numpy's pairwise sums: rtol 1e-12
    assert got == pytest.approx(expected, rel=1e-12, nan_ok=True)


def test_the_paper_model_commands_negative_thrust_in_the_nominal_case(full_runs):
    assert full_runs["paper"][1]["frac_negative_thrust"] > 0.0


def test_the_paper_model_has_no_applied_input_on_a_bound(full_runs):
    assert math.isnan(full_runs["paper"][1]["frac_at_limit"])


def test_the_realistic_vehicle_saturates_in_the_nominal_case(full_runs):
    assert full_runs["realistic"][1]["frac_at_limit"] > 0.0


def test_saturation_is_not_divergence(full_runs):
    assert full_runs["realistic"][2].diverged_at is None


def test_the_paper_model_metrics_are_those_of_run_metrics(full_runs):
    settings, metrics, run = full_runs["paper"]
    m = run_metrics(run["e_p"], run["e_R"], run["w"], sample_time=settings.sample_time,
                    steady_state_start=settings.steady_state_start)
    # the same kernel on the same numbers: bitwise
    assert {k: metrics[k] for k in m} == m


def _hover(n):
    box = rotor_box(DEFAULT_SETTINGS)
    p = DEFAULT_SETTINGS.platform
    w = np.tile([0.0, 0.0, p.mass * p.gravity, 0.0, 0.0, 0.0], (n, 1))
    return w, w @ box.F_inv.T, box


def test_hover_demand_is_one_over_the_thrust_to_weight_ratio_of_u_max():
    w, u, box = _hover(10)
    m = vehicle_run_metrics(w, u, box, sample_time=TS, steady_state_start=0.0)
    # u_max = TW u_hover for the paper's platform (RotorLimits), TW = 2.5
    assert m["u_peak_over_max"] == pytest.approx(1 / 2.5, rel=1e-12)


def test_hover_asks_nothing_beyond_the_reference_box():
    w, u, box = _hover(10)
    m = vehicle_run_metrics(w, u, box, sample_time=TS, steady_state_start=0.0)
    assert (m["frac_negative_thrust"], m["frac_beyond_limits"], m["asked_beyond_limits"]) == (
        0.0, 0.0, 0.0)


def test_hover_force_is_the_weight_peak_and_steady_state():
    w, u, box = _hover(10)
    m = vehicle_run_metrics(w, u, box, sample_time=TS, steady_state_start=0.0)
    weight = DEFAULT_SETTINGS.platform.mass * DEFAULT_SETTINGS.platform.gravity
    assert (m["force_peak"], m["force_ss"]) == pytest.approx((weight, weight), rel=1e-12)


def test_one_reversed_step_in_four_is_a_quarter_of_negative_thrust():
    w, u, box = _hover(4)
    w[2] *= -1.0  # every rotor asked for -u_hover
    m = vehicle_run_metrics(w, u, box, sample_time=TS, steady_state_start=0.0)
    assert m["frac_negative_thrust"] == pytest.approx(0.25, rel=1e-15)


def test_applied_inputs_on_the_upper_bound_count_under_limits():
    limits = RotorLimits()
    settings = DEFAULT_SETTINGS.with_vehicle(VehicleOptions(rotor_limits=limits))
    box = rotor_box(settings)
    w, u, _ = _hover(5)
    u[1:3] = box.upper  # two steps of five with every rotor at u_max
    m = vehicle_run_metrics(w, u, box, sample_time=TS, steady_state_start=0.0)
    assert m["frac_at_limit"] == pytest.approx(0.4, rel=1e-15)


def test_empty_steady_state_window_gives_nan_steady_state_force():
    w, u, box = _hover(10)
    m = vehicle_run_metrics(w, u, box, sample_time=TS, steady_state_start=1.0)
    assert math.isnan(m["force_ss"])


def test_vehicle_run_metrics_rejects_mismatched_shapes():
    box = rotor_box(DEFAULT_SETTINGS)
    with pytest.raises(ValueError, match="w and u"):
        vehicle_run_metrics(np.zeros((10, 6)), np.zeros((9, 6)), box, sample_time=TS)


def test_the_demanded_input_is_the_allocation_to_the_last_bit():
    from indindo.blocks.allocation import allocation_inverse, allocation_matrix, matvec
    from indindo.diagrams.metrics import demanded_input

    F_inv = allocation_inverse(allocation_matrix(DEFAULT_SETTINGS.platform))
    w = np.random.default_rng(5).normal(size=6)
    u_dem, u = np.empty(6), np.empty(6)
    demanded_input(F_inv, w, u_dem)
    matvec(F_inv, w, u)
    assert np.array_equal(u_dem, u) and np.allclose(u_dem, F_inv @ w, rtol=1e-12, atol=0)


def _off_track_time(e_x, sample_time=0.01):
    from indindo.diagrams.metrics import run_metrics

    e_p = np.zeros((len(e_x), 3))
    e_p[:, 0] = e_x
    return run_metrics(e_p, np.zeros_like(e_p), np.zeros((len(e_x), 6)),
                       sample_time=sample_time, steady_state_start=0.0)["off_track_time"]


def test_off_track_time_is_the_longest_run_of_steps_beyond_the_distance():
    # 30 steps off, 10 on, 50 off, 5 on: the longest run is 50 steps of 0.01 s
    e = [2.0] * 30 + [0.0] * 10 + [1.5] * 50 + [0.0] * 5
    assert _off_track_time(e) == pytest.approx(0.5, abs=1e-12)


def test_an_error_of_exactly_the_distance_is_on_the_track():
    from indindo.diagrams.metrics import OFF_TRACK_DISTANCE

    assert _off_track_time([OFF_TRACK_DISTANCE] * 20) == 0.0


def test_a_run_never_off_the_track_has_no_off_track_time():
    assert _off_track_time([0.3] * 40) == 0.0


# ------------------------------------------------ energy on the applied wrench (S16.7)
#: the applied wrench F F^-1 w of the paper's allocation is w to rounding: the two energies
#: agree to this relative gap (sums over up to 1e5 steps)
ENERGY_RTOL = 1e-12


def test_applied_energy_at_hover_is_the_commanded_energy():
    w, u, box = _hover(10)
    m = vehicle_run_metrics(w, u, box, sample_time=TS, steady_state_start=0.0)
    weight = DEFAULT_SETTINGS.platform.mass * DEFAULT_SETTINGS.platform.gravity
    assert m["energy_applied"] == pytest.approx(10 * TS * weight ** 2, rel=ENERGY_RTOL)


def test_applied_energy_sums_the_given_held_wrench():
    w, u, box = _hover(4)
    held = np.zeros_like(w)
    held[1, 2], held[3, 0] = 3.0, 4.0
    m = vehicle_run_metrics(w, u, box, sample_time=TS, steady_state_start=0.0, w_held=held)
    assert m["energy_applied"] == TS * (9.0 + 16.0)


def test_vehicle_run_metrics_rejects_a_held_wrench_of_another_shape():
    w, u, box = _hover(4)
    with pytest.raises(ValueError, match=r"^w_held must be \(n, 6\) like w, got \(3, 6\)$"):
        vehicle_run_metrics(w, u, box, sample_time=TS, w_held=np.zeros((3, 6)))


def test_the_paper_models_applied_energy_is_its_commanded_energy(full_runs):
    _, metrics, _ = full_runs["paper"]
    assert metrics["energy_applied"] == pytest.approx(metrics["energy"], rel=ENERGY_RTOL)


@pytest.fixture(scope="module")
def short_vehicle_runs():
    from indindo.blocks.vehicle import Latency
    from indindo.diagrams.fast import Lane, run_lanes

    out = {}
    for name, vehicle in (("limits", VehicleOptions(rotor_limits=RotorLimits())),
                          ("command_latency", VehicleOptions(latency=Latency(command_samples=2)))):
        settings = DEFAULT_SETTINGS.with_vehicle(vehicle)
        res = run_lanes([Lane("indi", PAPER_CASES[0], 0, record=True)], settings, n_steps=3000)
        out[name] = (settings, res.metrics[0], res.runs[0])
    return out


def test_under_limits_the_applied_energy_is_that_of_the_box_inputs(short_vehicle_runs):
    settings, metrics, run = short_vehicle_runs["limits"]
    m = vehicle_run_metrics(run["w"], run["u"], rotor_box(settings),
                            sample_time=settings.sample_time,
                            steady_state_start=settings.steady_state_start)
    assert metrics["energy_applied"] == pytest.approx(m["energy_applied"], rel=ENERGY_RTOL)


def test_under_limits_the_rotors_produce_less_than_the_demand(short_vehicle_runs):
    # the paper's start asks for more force than the box gives (MODEL.md S16.7)
    _, metrics, _ = short_vehicle_runs["limits"]
    assert metrics["frac_at_limit"] > 0.0 and metrics["energy_applied"] < metrics["energy"]


def test_under_command_latency_the_held_wrench_is_the_command_d_steps_before(short_vehicle_runs):
    from indindo.blocks.allocation import allocation_matrix

    settings, metrics, run = short_vehicle_runs["command_latency"]
    F = allocation_matrix(settings.platform)
    u = np.vstack([np.tile(np.linalg.solve(F, settings.platform.hover_wrench),
                           (2, 1)), run["u"][:-2]])
    expected = settings.sample_time * float(np.sum((u @ F.T) ** 2))
    assert metrics["energy_applied"] == pytest.approx(expected, rel=ENERGY_RTOL)
