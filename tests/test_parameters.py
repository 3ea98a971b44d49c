"""Parameter dataclasses: presets and rejection of bad inputs naming parameter and value."""

import dataclasses
import math
import re

import numpy as np
import pytest

from indindo.blocks.parameters import (CASES, DEFAULT_SETTINGS, MAX_REPS, MAX_VARIATION,
                                       PAPER_CASES, SEED_LIMIT, SENSOR_QUALITIES, WIND_MODELS,
                                       Case, FilterSettings, Lissajous, ModelOptions,
                                       ObserverGains, Platform, SensorQuality, Settings,
                                       TrackingGains, WindModel)
from indindo.blocks.plant import RigidBody


def _names(param: str, value) -> str:
    """Regex: the message names the parameter and then its value."""
    return re.escape(param) + r".*" + re.escape(repr(value))


# ------------------------------------------------------------------ bad inputs
@pytest.mark.parametrize("make, param, value", [
    (lambda v: SensorQuality(var_acc=v), "var_acc", -0.001),
    (lambda v: SensorQuality(var_gyro=v), "var_gyro", -1.0),
    (lambda v: Platform(mass=v), "mass", -0.935),
    (lambda v: Platform(mass=v), "mass", 0.0),
    (lambda v: RigidBody(mass=v, inertia=(1e-3, 1e-3, 1e-3)), "mass", -1.0),
    (lambda v: Case("c", mass_variation=v), "mass_variation", -1.5),
    (lambda v: Settings(sample_time=v), "sample_time", 0.0),
    (lambda v: Settings(sample_time=v), "sample_time", -1e-4),
    (lambda v: WindModel(drag=v), "drag", -2.0),
    (lambda v: WindModel(correlation_time=v), "correlation_time", 0.0),
    (lambda v: FilterSettings(translational_cutoff_hz=v), "translational_cutoff_hz", -30.0),
    (lambda v: ObserverGains(force_bandwidth=v), "force_bandwidth", 0.0),
    (lambda v: Case("c", reps=v), "reps", 0),
    (lambda v: Case("c", seed=v), "seed", -3),
])
def test_bad_value_is_rejected_naming_parameter_and_value(make, param, value):
    with pytest.raises(ValueError, match=_names(param, value)):
        make(value)


@pytest.mark.parametrize("make, param, value", [
    (lambda v: Platform(mass=v), "mass", math.nan),
    (lambda v: Platform(arm_length=v), "arm_length", math.inf),
    (lambda v: Platform(radial_tilt_deg=v), "radial_tilt_deg", math.nan),
    (lambda v: Settings(duration=v), "duration", math.inf),
    (lambda v: Settings(sample_time=v), "sample_time", math.nan),
    (lambda v: SensorQuality(bias_acc=v), "bias_acc", math.inf),
    (lambda v: Case("c", inertia_variation=v), "inertia_variation", math.nan),
    (lambda v: Lissajous(altitude=v), "altitude", -math.inf),
])
def test_non_finite_value_is_rejected_naming_parameter_and_value(make, param, value):
    with pytest.raises(ValueError, match=_names(param, value)):
        make(value)


def test_non_finite_vector_entry_is_rejected_naming_parameter():
    with pytest.raises(ValueError, match=r"inertia must be finite, got .*nan"):
        Platform(inertia=(1e-3, math.nan, 1e-3))


def test_non_finite_wind_mean_is_rejected_naming_parameter():
    with pytest.raises(ValueError, match=r"mean must be finite, got .*inf"):
        WindModel(mean=(math.inf, 0.0, 0.0))


def test_negative_gain_is_rejected_naming_it():
    with pytest.raises(ValueError, match=r"TrackingGains\.velocity must be positive"):
        TrackingGains(velocity=(9.5, -38.0, 13.5))


def test_wrong_shape_is_rejected_naming_parameter():
    with pytest.raises(ValueError, match=r"center_of_pressure must be 3 real numbers"):
        ModelOptions(center_of_pressure=(0.0, 0.02))


def test_unknown_wind_process_is_rejected():
    with pytest.raises(ValueError, match=r"process must be one of .*'karman'"):
        WindModel(process="karman")


def test_parameters_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        DEFAULT_SETTINGS.sample_time = 1e-3


# ------------------------------------------------------------------ bounds (docs/MODEL.md S11)
@pytest.mark.parametrize("make, param, value", [
    (lambda v: Case("c", mass_variation=v), "mass_variation", 1e308),
    (lambda v: Case("c", mass_variation=v), "mass_variation", 10.5),
    (lambda v: Case("c", inertia_variation=v), "inertia_variation", -1.0),
    (lambda v: Case("c", inertia_variation=v), "inertia_variation", 10 ** 400),
    (lambda v: Case("c", reps=v), "reps", 10 ** 12),
    (lambda v: Case("c", reps=v), "reps", MAX_REPS + 1),
    (lambda v: Case("c", reps=v), "reps", True),
    (lambda v: Case("c", reps=v), "reps", 2.0),
    (lambda v: Case("c", seed=v), "seed", SEED_LIMIT),
    (lambda v: Case("c", seed=v), "seed", 1.5),
    (lambda v: Case("c", seed=v), "seed", False),
    (lambda v: WindModel(mean=v, drag=1.0), "mean", (1, True, 0)),
    (lambda v: WindModel(mean=v, drag=1.0), "mean", (1, "2", 0)),
    (lambda v: WindModel(mean=v, drag=1.0), "mean", (1.0, 0.0)),
    (lambda v: WindModel(covariance=v, drag=1.0), "covariance", {"a": 1}),
    (lambda v: WindModel(covariance=v, drag=1.0), "covariance", ((1, 0, 0), (0, 1, 0))),
    (lambda v: Platform(inertia=v), "inertia", {"x": 1e-3}),
    (lambda v: Platform(mass=v), "mass", "0.935"),
    (lambda v: Platform(n_rotors=v), "n_rotors", 6.0),
    (lambda v: Settings(duration=v), "duration", None),
])
def test_value_out_of_bounds_is_rejected_naming_parameter_and_value(make, param, value):
    with pytest.raises(ValueError, match=_names(param, value)):
        make(value)


@pytest.mark.parametrize("make", [
    lambda: Case("c", mass_variation=MAX_VARIATION),
    lambda: Case("c", inertia_variation=-0.999),
    lambda: Case("c", reps=MAX_REPS),
    lambda: Case("c", reps=np.int64(3)),
    lambda: Case("c", seed=SEED_LIMIT - 1),
    lambda: Case("c", seed=0),
])
def test_value_at_a_bound_is_accepted(make):
    assert isinstance(make(), Case)


def test_error_message_is_one_line_for_a_matrix():
    cov = -np.eye(3)
    with pytest.raises(ValueError) as info:
        WindModel(covariance=cov, drag=1.0)
    assert len(str(info.value).splitlines()) == 1


def test_horizon_shorter_than_one_sample_is_rejected():
    with pytest.raises(ValueError, match=re.escape(
            "Settings.duration: 1e-09 s is shorter than one sample (sample_time = 0.0001 s")):
        Settings(duration=1e-9)


def test_horizon_of_half_a_sample_is_one_step():
    # n_steps = round(T / Ts): 0.6 Ts rounds to one step
    assert Settings(duration=0.6e-4).n_steps == 1


def test_horizon_beyond_the_float_range_is_rejected():
    with pytest.raises(ValueError, match=r"Settings\.duration: 1e\+300 s is too many samples"):
        Settings(duration=1e300, sample_time=1e-300)


@pytest.mark.parametrize("change", [dict(mean=(1.0, 0.0, 0.0)),
                                    dict(covariance=((0.1, 0, 0), (0, 0, 0), (0, 0, 0)))])
def test_wind_without_drag_is_rejected(change):
    with pytest.raises(ValueError, match=r"WindModel\('w'\)\.drag must be > 0 .*got 0\.0"):
        WindModel(name="w", drag=0.0, **change)


@pytest.mark.parametrize("name", sorted(WIND_MODELS))
def test_named_wind_still_validates(name):
    # constructing again runs the validation of the preset's values
    assert dataclasses.replace(WIND_MODELS[name]) == WIND_MODELS[name]


@pytest.mark.parametrize("name", [" ", "a\nb", 3])
def test_bad_case_name_is_rejected(name):
    with pytest.raises(ValueError, match=r"Case\.name must be a non-empty printable string"):
        Case(name)


# ------------------------------------------------------------------ presets (docs/MODEL.md)
def test_default_settings_follow_S1():
    s = DEFAULT_SETTINGS
    assert (s.sample_time, s.duration, s.n_steps) == (1e-4, 10.0, 100_000)


def test_platform_preset_follows_S2():
    p = Platform()
    np.testing.assert_allclose(
        [p.mass, *p.inertia, p.arm_length, p.thrust_coefficient, p.torque_coefficient,
         p.radial_tilt_deg, p.tangential_tilt_deg, p.gravity],
        [0.935, 1.49e-3, 1.71e-3, 2.77e-3, 0.155, 6.7e-5, 1.0e-6, 26.0, 14.0, 9.81],
        rtol=1e-15, atol=0)


def test_hover_wrench_is_weight():
    np.testing.assert_allclose(Platform().hover_wrench, [0, 0, 0.935 * 9.81, 0, 0, 0],
                               rtol=1e-15, atol=0)


def test_sensor_presets_follow_S5():
    got = {k: (q.bias_acc, q.var_acc, q.bias_gyro, q.var_gyro)
           for k, q in SENSOR_QUALITIES.items()}
    assert got == {"ideal": (0, 0, 0, 0), "high_quality": (0.01, 0.001, 0.001, 0.001),
                   "low_quality": (1.0, 0.005, 0.05, 0.005)}


def test_cases_follow_S11_table():
    got = [(c.name, c.mass_variation, c.inertia_variation, c.wind.name, c.sensor.name)
           for c in PAPER_CASES]
    assert got == [
        ("nominal", 0.0, 0.0, "no_wind", "ideal"),
        ("light_model", -0.2, -0.2, "light_breeze", "high_quality"),
        ("heavy_model", 0.2, 0.2, "light_breeze", "high_quality"),
        ("bad_sensors", 0.0, 0.0, "light_breeze", "low_quality"),
        ("extreme_wind", 0.0, 0.0, "extreme", "high_quality"),
        ("combined_stress", 0.2, 0.2, "strong_gusty", "low_quality"),
    ]


def test_drag_per_wind_follows_S4():
    assert [c.wind.drag for c in PAPER_CASES] == [0.0, 2.0, 2.0, 2.0, 3.0, 2.0]


def test_nominal_case_runs_once():
    assert CASES["nominal"].n_realisations == 1


def test_bias_only_case_is_deterministic():
    # S11: biases may be non-zero in a deterministic case
    case = Case("biased", sensor=SensorQuality("b", bias_acc=0.5, bias_gyro=0.01), reps=20)
    assert case.n_realisations == 1


def test_stochastic_case_runs_its_reps():
    assert CASES["combined_stress"].n_realisations == 20


def test_with_options_changes_only_options():
    s = DEFAULT_SETTINGS.with_options(synchronize=False)
    assert (s.options.synchronize, s.options.noisy_state_feedback,
            dataclasses.replace(s, options=ModelOptions()) == DEFAULT_SETTINGS) == \
        (False, False, True)


# ------------------------------------------------------------------ vehicle options (S16)
def test_settings_vehicle_default_is_the_paper_model():
    assert Settings().vehicle.is_paper_model


def test_settings_vehicle_rejects_a_non_options_value():
    with pytest.raises(ValueError, match=r"Settings\.vehicle must be a VehicleOptions, got 3"):
        Settings(vehicle=3)


def test_realistic_preset_is_reachable_as_settings():
    from indindo.blocks import parameters
    from indindo.blocks.vehicle import REALISTIC_VEHICLE

    assert parameters.REALISTIC_SETTINGS.vehicle == REALISTIC_VEHICLE


def test_with_vehicle_rejects_an_unknown_preset():
    with pytest.raises(ValueError, match=r"vehicle must be .*got 'fancy'"):
        Settings().with_vehicle("fancy")


def test_rotor_limits_need_six_rotors():
    from indindo.blocks.vehicle import RotorLimits, VehicleOptions

    with pytest.raises(ValueError, match=r"Platform\.n_rotors must be 6 .*got 4"):
        Settings(platform=Platform(n_rotors=4),
                 vehicle=VehicleOptions(rotor_limits=RotorLimits()))


def test_rotor_limits_with_u_min_above_the_derived_u_max_are_rejected():
    from indindo.blocks.vehicle import RotorLimits, VehicleOptions

    with pytest.raises(ValueError, match=r"RotorLimits\.u_min must be below u_max"):
        Settings(vehicle=VehicleOptions(rotor_limits=RotorLimits(u_min=1e9)))


# ------------------------------------------------------------------ Dryden wind (S16)
def _dryden(**changes):
    from indindo.blocks.dryden import DrydenTurbulence

    return dict(dict(name="d", drag=2.0, process="dryden", turbulence=DrydenTurbulence()),
                **changes)


def test_dryden_wind_is_random():
    assert WindModel(**_dryden()).is_random


def test_dryden_wind_of_zero_intensity_is_deterministic():
    from indindo.blocks.dryden import DrydenTurbulence

    turbulence = DrydenTurbulence(wind_speed_20ft=0.0)
    assert not WindModel(**_dryden(turbulence=turbulence)).is_random


def test_dryden_wind_needs_a_turbulence():
    with pytest.raises(ValueError, match=r"turbulence must be a DrydenTurbulence.*got None"):
        WindModel(**_dryden(turbulence=None))


def test_dryden_wind_needs_drag():
    with pytest.raises(ValueError, match=r"drag must be > 0 for the \"dryden\".*got 0\.0"):
        WindModel(**_dryden(drag=0.0))


def test_dryden_wind_rejects_a_covariance():
    cov = ((1.0, 0, 0), (0, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match=r"covariance must be zero for the \"dryden\""):
        WindModel(**_dryden(covariance=cov))


def test_turbulence_without_the_dryden_process_is_rejected():
    with pytest.raises(ValueError, match=r"turbulence must be None unless"):
        WindModel(**_dryden(process="ou"))


def test_a_pose_rate_that_does_not_divide_the_loop_rate_is_one_line_naming_it():
    from indindo.blocks.estimation import PoseSensor, StateEstimation
    from indindo.blocks.vehicle import VehicleOptions

    vehicle = VehicleOptions(state_estimation=StateEstimation(PoseSensor(rate_hz=333.0)))
    with pytest.raises(ValueError, match=r"^PoseSensor\.rate_hz must divide the loop rate "
                                         r"1/Ts = 10000\.0 Hz, got 333\.0$"):
        DEFAULT_SETTINGS.with_vehicle(vehicle)
