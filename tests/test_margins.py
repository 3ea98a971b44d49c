"""Tests of analysis.margins: closed-form margins of a first-order loop, the fast engine's
and the python-control loop's margins against each other, and the linear delay and gain
margins against simulation (coarse sample time, small sizes)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from indindo.analysis import margins as mg
from indindo.analysis.linear import hover_case, hover_settings
from indindo.blocks._lazy import control as ct
from indindo.blocks.filters import filter_pole
from indindo.blocks.parameters import DEFAULT_SETTINGS, FilterSettings

#: a coarse sample time keeps the delay margins at tens of samples
COARSE = replace(DEFAULT_SETTINGS, sample_time=1e-3)
N_FREQ = 1500


def _integrator(k: float, ts: float) -> mg.BrokenLoop:
    # P = -k/(z - 1): x+ = x + w_in, w_cmd = -k x, so L = -P = k/(z - 1)
    return mg.BrokenLoop(np.array([[1.0]]), np.array([[1.0]]), np.array([[-k]]), ts)


@pytest.mark.parametrize("k", [0.05, 0.5, 1.2])
def test_first_order_margins_match_closed_form(k):
    ts = 0.01
    loop = _integrator(k, ts)
    w = mg.frequency_grid(ts, 3000)
    got = mg.siso_margins(loop.loop_response(w)[:, 0, 0], w, ts,
                          complex(loop.loop_response(np.array([math.pi / ts]))[0, 0, 0]),
                          lambda x: loop.loop_response(x)[:, 0, 0])
    want = mg.first_order_margins(k, ts)
    for key in ("gain_margin", "phase_margin_deg", "crossover_rad_s", "delay_margin_samples"):
        assert got[key] == pytest.approx(want[key], rel=1e-6), key


def _second_order() -> mg.BrokenLoop:
    # L = k (z - 0.5) / ((z - 1)(z - 0.2)(z + 0.3)): two phase and one gain crossover
    ts = 0.01
    L = ct.tf([0.25, -0.125], np.poly([1.0, 0.2, -0.3]), ts)
    s = ct.ss(L)
    return mg.BrokenLoop(np.asarray(s.A), np.asarray(s.B), -np.asarray(s.C), ts), L


@pytest.mark.parametrize("key, index", [("gain_margin", 0), ("phase_margin_deg", 1),
                                        ("crossover_rad_s", 4)])
def test_margins_match_ct_stability_margins_of_the_transfer_function(key, index):
    # python-control's polynomial method on the transfer function, independently
    loop, L = _second_order()
    w = mg.frequency_grid(loop.sample_time, 300)
    got = mg.siso_margins(loop.loop_response(w)[:, 0, 0], w, loop.sample_time,
                          complex(loop.loop_response(np.array([math.pi / loop.sample_time]))
                                  [0, 0, 0]), lambda x: loop.loop_response(x)[:, 0, 0])
    want = ct.stability_margins(L)
    assert got[key] == pytest.approx(float(want[index]), rel=1e-8)


def test_margins_without_the_exact_response_interpolate_the_grid():
    # 3000 log-spaced points: the interpolated crossover is within 1e-4 of the exact one
    loop, L = _second_order()
    w = mg.frequency_grid(loop.sample_time, 3000)
    got = mg.siso_margins(loop.loop_response(w)[:, 0, 0], w, loop.sample_time)
    assert got["crossover_rad_s"] == pytest.approx(float(ct.stability_margins(L)[4]),
                                                   rel=1e-4)


def test_first_order_disk_margin_matches_ct_disk_margins():
    ts, k = 0.01, 0.5
    loop = _integrator(k, ts)
    w = mg.frequency_grid(ts, 5000)
    got = mg.siso_margins(loop.loop_response(w)[:, 0, 0], w, ts)["disk_margin"]
    dm, _, _ = ct.disk_margins(loop.state_space(), w, skew=0.0)
    assert got == pytest.approx(float(dm), rel=1e-9)


def test_first_order_delay_margin_is_first_unstable_whole_delay():
    # the closed loop with d samples of delay leaves the unit circle at d > DM
    ts, k = 0.01, 0.3
    loop = _integrator(k, ts)
    dm = mg.first_order_margins(k, ts)["delay_margin_samples"]
    rho = lambda d: np.max(np.abs(np.linalg.eigvals(loop.closed_with_delay(d))))  # noqa
    assert rho(math.floor(dm)) < 1.0 < rho(math.floor(dm) + 1)


@pytest.fixture(scope="module")
def indi_engines():
    """INDI's margins on the coarse settings from both engines, both break points."""
    return {(e, b): mg.law_margins("indi", COARSE, engine=e, break_point=b,
                                   n_frequencies=N_FREQ)
            for e in mg.ENGINES for b in mg.BREAKS}


@pytest.mark.parametrize("break_point", mg.BREAKS)
@pytest.mark.parametrize("key", ["gain_margin", "phase_margin_deg", "delay_margin_samples",
                                 "disk_margin", "peak_sensitivity"])
def test_fast_engine_and_python_control_margins_agree(indi_engines, break_point, key):
    # both come from central differences of two implementations of one step: 1e-5 relative
    fast, control = (indi_engines[e, break_point]["channels"] for e in mg.ENGINES)
    for ch in mg.CHANNELS:
        assert fast[ch][key] == pytest.approx(control[ch][key], rel=1e-5), ch


def test_broken_loop_closes_to_the_loop(indi_engines):
    loop = mg.broken_loop("indi", COARSE, break_point="effectiveness")
    A, _, _ = mg.loop_matrices("indi", replace(COARSE, reference=replace(
        COARSE.reference, amplitude_x=0.0, amplitude_y=0.0), initial_position=(
        0.0, 0.0, float(COARSE.reference.altitude))), hover_case())
    assert np.max(np.abs(loop.A + loop.B @ loop.C - A)) < 1e-12


DELAY_STEPS = 2000  # 2 s at the coarse sample time: a dozen periods at the crossover


def test_simulated_first_unstable_delay_within_one_sample_of_linear(indi_engines):
    linear = indi_engines["fast", "actuator"]["uniform_delay_margin_samples"]
    sim = mg.simulated_delay_limit("indi", COARSE, hover_case(), linear, DELAY_STEPS)
    assert abs(sim["limit"] - linear) <= 1.0


def test_delay_search_walks_to_the_limit_from_a_wrong_prediction(indi_engines):
    # predicted two samples short: the walk up finds the same first unstable delay
    linear = indi_engines["fast", "actuator"]["uniform_delay_margin_samples"]
    right = mg.simulated_delay_limit("indi", COARSE, hover_case(), linear, DELAY_STEPS)
    short = mg.simulated_delay_limit("indi", COARSE, hover_case(), linear - 2, DELAY_STEPS)
    assert (short["limit"], short["stable_at"]) == (right["limit"], right["limit"] - 1)


def test_delay_search_gives_up_beyond_its_reach(indi_engines):
    linear = indi_engines["fast", "actuator"]["uniform_delay_margin_samples"]
    far = mg.simulated_delay_limit("indi", COARSE, hover_case(), linear - 6, DELAY_STEPS,
                                   reach=2)
    assert far["limit"] is None and far["runs"] == 3


def test_uniform_coefficient_error_tracks_like_the_equivalent_mass_and_inertia():
    # c_f, c_t x k: the plant's wrench k w_cmd is that of a vehicle of mass m/k and inertia
    # J/k (no drag in the deterministic case): the run of the mismatch dm = dJ = 1/k - 1
    # from the same state; plain NDI (no IMU, no filter memory of the start) makes it exact
    import dataclasses
    from indindo.analysis.linear import fast_stepper
    from indindo.blocks.parameters import Case
    from indindo.diagrams import fast
    k, law, n = 2.0, "ndi", 300
    run = mg.tracking_run(law, COARSE, (k - 1.0) * np.eye(6), n * COARSE.sample_time)
    case = Case("equivalent", mass_variation=1 / k - 1, inertia_variation=1 / k - 1, reps=1)
    assert dataclasses.asdict(case.wind)["drag"] == 0.0
    f = fast_stepper(law, COARSE, case)
    # the same start (the held wrench is the nominal hover command, as in the error run)
    x = fast.initial_loop_state(law, COARSE, Case("effectiveness_error", reps=1),
                                np.zeros(fast.N_EXO))
    for i in range(n):
        x = f(x, np.zeros(fast.N_EXO), i * COARSE.sample_time)
    p_r = run["e_p"][-1]  # the error of the last step, from the reference at the same time
    from indindo.blocks.reference import lissajous, reference_arrays
    out = np.zeros(24)
    lissajous(n * COARSE.sample_time, *reference_arrays(COARSE.reference), out)
    np.testing.assert_allclose(x[0:3] - out[0:3], p_r, rtol=0, atol=1e-9)


def test_the_tracking_emulation_agrees_with_the_rotor_errors_option():
    # the emulation (external wrench E w_cmd, the force turned with the step's attitude)
    # against the plant that feels F_true u (blocks.vehicle.RotorErrors, S16.11)
    from indindo.analysis.linear import fast_stepper
    from indindo.blocks.parameters import Case
    from indindo.blocks.reference import lissajous, reference_arrays
    from indindo.blocks.vehicle import RotorErrors, VehicleOptions
    from indindo.diagrams import fast
    errors, law, n = RotorErrors(0.7, 0.9, 4.0), "indi", 300
    E = mg.allocation_error(COARSE.platform, thrust_ratio=0.7, torque_ratio=0.9,
                            tilt_error_deg=4.0)
    emulated = mg.tracking_run(law, COARSE, E, n * COARSE.sample_time)["e_p"][-1]
    settings = COARSE.with_vehicle(VehicleOptions(rotor_errors=errors))
    case = Case("effectiveness_error", reps=1)
    f = fast_stepper(law, settings, case)
    x = fast.initial_loop_state(law, settings, case, np.zeros(fast.N_EXO))
    for i in range(n):
        x = f(x, np.zeros(fast.N_EXO), i * COARSE.sample_time)
    out = np.zeros(24)
    lissajous(n * COARSE.sample_time, *reference_arrays(COARSE.reference), out)
    nominal = mg.tracking_run(law, COARSE, np.zeros((6, 6)), n * COARSE.sample_time)
    added = emulated - nominal["e_p"][-1]
    # the two differ by the attitude's turn within a step only (Ts = 1 ms)
    np.testing.assert_allclose(x[0:3] - out[0:3] - nominal["e_p"][-1], added,
                               rtol=0, atol=0.01 * np.max(np.abs(added)))


def test_tracking_map_marks_nothing_added_without_error():
    m = mg.tracking_errors_map(COARSE, controllers=["ndi"],
                               errors=(("nominal", 1.0, 1.0, 0.0), ("same", 1.0, 1.0, 0.0)),
                               duration_s=0.15)
    assert m["laws"]["ndi"]["same"]["extra_rms_position_m"] == 0.0


def test_tracking_names_a_settle_time_beyond_the_run():
    with pytest.raises(ValueError, match="settle_s"):
        mg.allocation_error_tracking("ndi", COARSE, duration_s=0.05, settle_s=0.1)


def test_tracking_map_needs_the_nominal_entry_first():
    with pytest.raises(ValueError, match="errors"):
        mg.tracking_errors_map(COARSE, controllers=["ndi"], errors=(("x", 2.0, 1.0, 0.0),))


def test_simulated_effectiveness_limit_brackets_linear_gain_margin(indi_engines):
    gm = indi_engines["fast", "effectiveness"]["channels"]["F_x"]["gain_margin"]
    case = hover_case()
    assert mg.effectiveness_growth("indi", COARSE, case, 0, 0.98 * gm, 2000) < 1.0
    assert mg.effectiveness_growth("indi", COARSE, case, 0, 1.02 * gm, 2000) > 1.0


def test_indi_effectiveness_limit_tends_to_ratio_two_without_filter():
    # synchronised INDI closes its increment loop at z = 1 - K (1 - phi): it leaves the
    # unit circle at K = 2 / (1 - phi), 2 for the unfiltered law (phi = 0); the model
    # needs a cut-off below Nyquist, so the fastest filter it allows is checked (the outer
    # loop moves the limit by < 3 %)
    ts = 1e-3
    s = replace(COARSE, filters=FilterSettings(0.45 / ts, 0.45 / ts))
    m = mg.law_margins("indi", s, break_point="effectiveness", n_frequencies=N_FREQ)
    phi = filter_pole(0.45 / ts, ts)
    for ch in ("F_x", "tau_x"):
        assert m["channels"][ch]["gain_margin"] == pytest.approx(2 / (1 - phi), rel=0.03)


def test_simulated_rotor_noise_matches_linear_prediction_within_ten_percent():
    from indindo.blocks.parameters import SENSOR_QUALITIES
    sensor = SENSOR_QUALITIES["high_quality"]
    pred = mg.predicted_rotor_noise("indi", COARSE, sensor)["rotor_std"]
    sim = mg.simulated_rotor_noise("indi", COARSE, sensor, 10.0)["rotor_std"]
    assert np.allclose(sim, pred, rtol=mg.NOISE_TOL)


def test_law_without_imu_gets_no_rotor_noise():
    from indindo.blocks.parameters import SENSOR_QUALITIES
    pred = mg.predicted_rotor_noise("ndi", COARSE, SENSOR_QUALITIES["high_quality"])
    assert max(pred["rotor_std"]) < 1e-9


@pytest.mark.parametrize("kwargs, name", [({"n_frequencies": 10}, "n_frequencies"),
                                          ({"delay_horizon_s": -1.0}, "delay_horizon_s"),
                                          ({"controllers": ["nope"]}, "nope")])
def test_summary_rejects_bad_input_by_name(kwargs, name):
    with pytest.raises(ValueError, match=name):
        mg.summary(COARSE, **kwargs)


def test_allocation_error_of_the_nominal_platform_is_zero():
    assert np.max(np.abs(mg.allocation_error(COARSE.platform))) < 1e-12


def test_thrust_coefficient_error_scales_the_force_rows():
    # c_f -> 1.5 c_f and c_t -> 1.5 c_t scale F: E = 0.5 I
    E = mg.allocation_error(COARSE.platform, thrust_ratio=1.5, torque_ratio=1.5)
    assert np.allclose(E, 0.5 * np.eye(6), atol=1e-9)


def test_eigenvalues_confirm_the_frequency_domain_gain_margin(indi_engines):
    loop = mg.broken_loop("indi", COARSE, break_point="effectiveness")
    for i, ch in enumerate(mg.CHANNELS):
        gm = indi_engines["fast", "effectiveness"]["channels"][ch]["gain_margin"]
        radius = [mg.error_radius(loop, np.diag(np.eye(6)[i] * (f * gm - 1.0)))
                  for f in (0.99, 1.01)]
        assert radius[0] < 1.0 < radius[1], ch


def test_modelled_rotor_feedback_with_the_true_time_constant_is_the_measured_one():
    # deterministic and noise-free, a rotor model with the true time constant is the
    # rotor state: the two loops have the same margins
    m = mg.rotor_lag_map("ndi_ndo", COARSE, ratios=(1.0,), n_frequencies=300)["variants"]
    for key in ("min_phase_margin_deg", "min_delay_margin_samples", "min_gain_margin"):
        assert m["modelled x1"][key] == pytest.approx(m["measured"][key], rel=1e-6), key


def test_uniform_delay_margin_is_the_smallest_channel_margin_when_decoupled(indi_engines):
    m = indi_engines["fast", "actuator"]
    channel = min(c["delay_margin_samples"] for c in m["channels"].values())
    assert m["uniform_delay_margin_samples"] == pytest.approx(channel, rel=1e-4)


def test_uniform_delay_margin_gives_the_first_unstable_whole_delay_in_the_wind():
    # the wind's trim couples the channels: every channel delayed at once goes unstable
    # below the smallest loop-at-a-time margin; the eigenvalues of the delayed loop decide
    d_ext = mg.windy_wrench(hover_settings(COARSE))
    loop = mg.broken_loop("indi", COARSE, mg.windy_case(), break_point="actuator", d_ext=d_ext)
    dm = mg.uniform_delay_margin(loop, mg.frequency_grid(COARSE.sample_time, N_FREQ))
    rho = lambda d: np.max(np.abs(np.linalg.eigvals(loop.closed_with_delay(d))))  # noqa
    assert rho(math.floor(dm)) < 1.0 < rho(math.floor(dm) + 1)
