"""Parameters of the realistic-vehicle options and the latency delay line (MODEL.md S16)."""

import numpy as np
import pytest

from indindo.blocks.vehicle import (REALISTIC_VEHICLE, Latency, RotorDynamics, RotorErrors,
                                    RotorLimits, VehicleOptions, delay_line, delay_line_fill,
                                    delay_line_step)

TS = 1e-4


# ------------------------------------------------------------------- parameters
def test_default_options_are_the_paper_model():
    assert VehicleOptions().is_paper_model


def test_realistic_vehicle_is_not_the_paper_model():
    assert not REALISTIC_VEHICLE.is_paper_model


def test_default_thrust_to_weight_is_2_5():
    assert RotorLimits().thrust_to_weight == 2.5


def test_default_rotor_time_constant_is_30_ms():
    assert RotorDynamics().time_constant == 0.03


def test_nominal_time_constant_defaults_to_true_one():
    assert RotorDynamics(time_constant=0.05).model_time_constant == 0.05


@pytest.mark.parametrize("kwargs, message", [
    ({"thrust_to_weight": 1.0}, r"RotorLimits.thrust_to_weight must be > 1 .*got 1.0"),
    ({"u_max": -1.0}, r"RotorLimits.u_max must be positive, got -1.0"),
    ({"u_min": -5.0}, r"RotorLimits.u_min must be >= 0, got -5.0"),
    ({"u_max": 1e4, "u_min": 2e4}, r"RotorLimits.u_min must be below u_max = 10000.0"),
    ({"reversible": True, "u_min": 10.0}, r"u_min must be 0 for reversible rotors, got 10.0"),
    ({"reversible": 1}, r"RotorLimits.reversible must be True or False, got 1"),
    ({"allocation_weights": (1.0,) * 5}, r"RotorLimits.allocation_weights must be 6 real"),
    ({"allocation_weights": (1.0,) * 5 + (0.0,)}, r"allocation_weights must be positive"),
])
def test_rotor_limits_reject_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        RotorLimits(**kwargs)


@pytest.mark.parametrize("kwargs, message", [
    ({"time_constant": 0.0}, r"RotorDynamics.time_constant must be positive, got 0.0"),
    ({"feedback": "telemetry"}, r"RotorDynamics.feedback must be one of .*got 'telemetry'"),
    ({"nominal_time_constant": float("nan")}, r"nominal_time_constant must be finite"),
])
def test_rotor_dynamics_reject_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        RotorDynamics(**kwargs)


@pytest.mark.parametrize("kwargs, message", [
    ({"imu_samples": -1}, r"Latency.imu_samples must be an integer from 0 to 10000, got -1"),
    ({"command_samples": 1.0}, r"Latency.command_samples must be an integer .*got 1.0"),
])
def test_latency_rejects_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Latency(**kwargs)


def test_vehicle_options_reject_a_wrong_type():
    with pytest.raises(ValueError, match=r"VehicleOptions.rotor_limits must be None or a "
                                         r"RotorLimits, got 2.5"):
        VehicleOptions(rotor_limits=2.5)


# ------------------------------------------------------------------- delay line
def _run_delay(d: int, x: np.ndarray) -> np.ndarray:
    buffer, head = np.empty((d, x.shape[1])), np.zeros(1, dtype=np.int64)
    delay_line_fill(buffer, head, x[0])
    out = np.empty_like(x)
    for k in range(x.shape[0]):
        delay_line_step(buffer, head, x[k], out[k])
    return out


@pytest.mark.parametrize("d", [1, 2, 5])
def test_delay_returns_the_input_of_k_minus_d(d):
    x = np.random.default_rng(d).normal(size=(40, 3))
    np.testing.assert_array_equal(_run_delay(d, x)[d:], x[:-d])


@pytest.mark.parametrize("d", [1, 3])
def test_delay_starts_with_the_first_input(d):
    x = np.random.default_rng(10 + d).normal(size=(10, 3))
    np.testing.assert_array_equal(_run_delay(d, x)[:d], np.repeat(x[:1], d, axis=0))


def test_zero_delay_is_the_identity_bitwise():
    x = np.random.default_rng(0).normal(size=(25, 6))
    np.testing.assert_array_equal(_run_delay(0, x), x)


@pytest.mark.parametrize("d", [0, 1, 4])
def test_delay_block_equals_kernel(d):
    x = np.random.default_rng(20 + d).normal(size=(12, 2))
    sys = delay_line(d, 2, TS, name="delay")
    state = np.tile(x[0], d)
    out = []
    for k in range(x.shape[0]):
        out.append(sys.output(0.0, state, x[k]))
        state = sys.dynamics(0.0, state, x[k]) if d else state
    np.testing.assert_array_equal(np.array(out), _run_delay(d, x))


def test_delay_block_rejects_negative_samples():
    with pytest.raises(ValueError, match="delay_line.samples must be an integer"):
        delay_line(-2, 3, TS, name="delay")


def test_latency_wrench_feedback_must_be_matched_or_unmatched():
    with pytest.raises(ValueError, match=r"^Latency\.wrench_feedback must be one of "
                                         r"\('matched', 'unmatched'\), got 'late'$"):
        Latency(imu_samples=1, wrench_feedback="late")


def test_latency_without_imu_samples_has_nothing_to_match():
    assert Latency(command_samples=2, wrench_feedback="unmatched") == Latency(command_samples=2)


@pytest.mark.parametrize("feedback, samples", [("matched", 3), ("unmatched", 0)])
def test_the_wrench_feedback_is_delayed_by_the_imu_samples_when_matched(feedback, samples):
    assert Latency(imu_samples=3, wrench_feedback=feedback).wrench_samples == samples


# ------------------------------------------------------------ rotor errors (S16.11)
def _platform():
    from indindo.blocks.parameters import DEFAULT_SETTINGS

    return DEFAULT_SETTINGS.platform


def test_the_plant_effectiveness_is_F_when_no_option_changes_it():
    from indindo.blocks.allocation import allocation_matrix

    assert np.array_equal(REALISTIC_VEHICLE.plant_effectiveness(_platform()),
                          allocation_matrix(_platform()))


def test_equal_thrust_and_torque_ratios_scale_the_effectiveness():
    from indindo.blocks.allocation import allocation_matrix

    vehicle = VehicleOptions(rotor_errors=RotorErrors(0.7, 0.7, 0.0))
    np.testing.assert_allclose(vehicle.plant_effectiveness(_platform()),
                               0.7 * allocation_matrix(_platform()), rtol=0, atol=1e-12)


def test_a_tilt_error_couples_the_wrench_channels():
    # tilting every rotor turns its thrust: the map is no longer diagonal
    W = RotorErrors(1.0, 1.0, 5.0).wrench_map(_platform())
    assert np.max(np.abs(W - np.diag(np.diag(W)))) > 1e-3


def test_rotor_errors_make_the_vehicle_no_paper_model():
    assert not VehicleOptions(rotor_errors=RotorErrors()).is_paper_model


@pytest.mark.parametrize("kwargs, message", [
    ({"thrust_ratio": 0.0}, "^RotorErrors.thrust_ratio must be positive"),
    ({"torque_ratio": -1.0}, "^RotorErrors.torque_ratio must be positive"),
    ({"tilt_error_deg": 90.0}, r"^RotorErrors.tilt_error_deg must be in \(-90, 90\)"),
])
def test_rotor_errors_reject_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        RotorErrors(**kwargs)


def test_a_bad_effectiveness_is_one_line_naming_the_option_when_settings_are_made():
    import dataclasses

    from indindo.blocks.parameters import DEFAULT_SETTINGS

    class Broken:
        def plant_effectiveness(self, platform, F):
            return F[:3]

    stand_in = dataclasses.make_dataclass(
        "StandIn", [("broken", object, dataclasses.field(default=None))],
        bases=(VehicleOptions,), frozen=True)
    with pytest.raises(ValueError, match=r"^VehicleOptions.broken.plant_effectiveness must "
                                         r"return a finite \(6, 6\) matrix, got shape \(3, 6\)$"):
        DEFAULT_SETTINGS.with_vehicle(stand_in(broken=Broken()))
