"""State estimation in the loops (MODEL.md S19.5): both engines, and what the laws read.

With the option on, the outer loop and every law feed back the estimate of the pose sensor
and the IMU, while the loop's tracking errors (the metrics) stay those of the true state.
The python-control loop and the fast engine agree; the accelerometer bias reaches the
laws that read the velocity; the paper's pair stays equivalent on the same estimate.
"""

from dataclasses import replace

import numpy as np
import pytest

from indindo.blocks.estimation import PoseSensor, StateEstimation
from indindo.blocks.parameters import CASES, Case, Settings
from indindo.blocks.references import path_output
from indindo.blocks.vehicle import REALISTIC_VEHICLE, VehicleOptions
from indindo.diagrams import registry
from indindo.diagrams.fast import Lane, run_lanes, simulate_fast
from indindo.diagrams.fast.params import shared_parameters
from indindo.diagrams.shadow import make_shadow_loop
from indindo.diagrams.simulate import simulate_control

#: a fast pose sensor with latency, so a short run holds many samples and a delayed one
ESTIMATION = StateEstimation(sensor=PoseSensor(rate_hz=1000.0, latency_samples=3))
ALONE = Settings(duration=0.05).with_vehicle(VehicleOptions(state_estimation=ESTIMATION))
REALISTIC = Settings(duration=0.05).with_vehicle(replace(REALISTIC_VEHICLE,
                                                         state_estimation=ESTIMATION))
N_AGREE = 200
RTOL = 1e-9
BAD = CASES["bad_sensors"]


def _rel_err(a, b):
    scale = np.maximum(np.abs(a), np.abs(b))
    return float(np.max(np.abs(a - b) / np.where(scale > 1e-12, scale, 1.0)))


def _engines_gap(controller, case, settings, n_steps=N_AGREE):
    """Largest relative gap over every recorded signal of the two engines."""
    a = simulate_control(controller, case, settings, case_index=5, rep=1, n_steps=n_steps)
    b = simulate_fast(controller, case, settings, case_index=5, rep=1, n_steps=n_steps)
    return max(_rel_err(a[name], b[name]) for name in a.signals)


@pytest.mark.parametrize("controller", registry.keys())
def test_engines_agree_with_estimation_on_the_realistic_vehicle(controller):
    assert _engines_gap(controller, BAD, REALISTIC) < RTOL


def test_engines_agree_with_estimation_alone():
    assert _engines_gap("ndi_ndo", BAD, ALONE) < RTOL


def test_the_loop_outputs_the_tracking_error_of_the_true_state():
    run = simulate_fast("ndi_mbo", BAD, ALONE, case_index=5, n_steps=N_AGREE)
    c = shared_parameters(ALONE)
    ref = np.empty(24)
    errors = []
    for k in range(N_AGREE):
        path_output(k * ALONE.sample_time, c.reference, ref)
        errors.append(run["p"][k] - ref[0:3])
    np.testing.assert_array_equal(run["e_p"], np.array(errors))  # the metrics' error: exact


def test_the_outer_loop_feeds_back_the_estimate():
    true = simulate_fast("ndi_mbo", BAD, ALONE.with_vehicle(VehicleOptions()), case_index=5,
                         n_steps=N_AGREE)
    estimated = simulate_fast("ndi_mbo", BAD, ALONE, case_index=5, n_steps=N_AGREE)
    assert np.max(np.abs(true["nu"] - estimated["nu"])) > 1e-3  # [m/s^2]: a pose error moves nu


def _biased(bias_acc: float) -> Case:
    return replace(BAD, sensor=replace(BAD.sensor, bias_acc=bias_acc))


def _mbo_wrench_gap(settings) -> float:
    """Largest wrench difference of NDI+MBO between two accelerometer biases [N]."""
    runs = [simulate_fast("ndi_mbo", _biased(b), settings, case_index=5, n_steps=2000)
            for b in (0.0, 1.0)]
    return float(np.max(np.abs(runs[0]["w"] - runs[1]["w"])))


def test_without_estimation_the_accelerometer_bias_never_reaches_the_momentum_observer():
    assert _mbo_wrench_gap(ALONE.with_vehicle(VehicleOptions())) == 0.0


def test_with_estimation_the_accelerometer_bias_reaches_the_momentum_observer():
    # the filter's velocity error e_v = 0.0659 b at the defaults (S19.2): here a force of
    # the order of m K_v e_v, far above rounding
    assert _mbo_wrench_gap(replace(ALONE, duration=0.2)) > 1e-3


def _nominal_pair_gap(attitude_noise_std: float) -> float:
    """RMS_dw of NDI+NDO against INDI in the nominal case [N], estimation alone."""
    sensor = replace(ESTIMATION.sensor, attitude_noise_std=attitude_noise_std)
    settings = replace(ALONE, duration=0.5).with_vehicle(
        VehicleOptions(state_estimation=replace(ESTIMATION, sensor=sensor)))
    result = run_lanes([Lane(k, CASES["nominal"], 0, 0, 0) for k in ("indi", "ndi_ndo")],
                       settings)
    (rms_dw,) = result.pair_rms_dw.values()
    return rms_dw


def test_the_paper_pair_stays_equivalent_on_an_exact_attitude_estimate():
    # the same estimate, IMU and wrench: the pair's wrenches agree to rounding [N]
    assert _nominal_pair_gap(0.0) < 1e-9


def test_the_pair_gap_under_attitude_noise_grows_with_its_standard_deviation():
    # the S8/S9 gap of a rotation that varies over the filters' memory: first order in it
    ratio = _nominal_pair_gap(1e-3) / _nominal_pair_gap(1e-4)
    assert ratio == pytest.approx(10.0, rel=0.01)


def test_the_pose_noise_does_not_depend_on_the_chunk():
    lanes = [Lane(k, BAD, 5, r, 2) for k in ("indi", "ndi_eso") for r in (0, 1)]
    a = run_lanes(lanes, ALONE, n_steps=600, chunk=600)
    b = run_lanes(lanes, ALONE, n_steps=600, chunk=77)
    np.testing.assert_array_equal([list(m.values()) for m in a.metrics],
                                  [list(m.values()) for m in b.metrics])


def test_a_shadow_loop_refuses_state_estimation():
    with pytest.raises(ValueError, match="state_estimation"):
        make_shadow_loop("indi", ALONE, CASES["nominal"])
