"""The options of the commands that run campaigns: controllers and the vehicle (MODEL.md S16)."""

import argparse
import importlib

import pytest

from indindo.analysis import cli
from indindo.analysis.campaign.options import cases_and_settings, vehicle_from_args


@pytest.mark.parametrize("command", ["campaign", "simulate", "report"])
def test_controllers_option_reaches_the_command(command):
    parser = argparse.ArgumentParser()
    importlib.import_module(cli.COMMANDS[command][0]).configure(parser)
    args = parser.parse_args(["--controllers", "ndi,indi", "--reference", "ndi"])
    assert (args.controllers, args.reference) == ("ndi,indi", "ndi")


# ---------------------------------------------------------------- vehicle options (S16)
def _settings(command, options):
    """The settings a command builds from its options (campaign / report: through
    ``cases_and_settings``; simulate: ``vehicle_from_args`` on its base settings)."""
    from indindo.blocks.parameters import DEFAULT_SETTINGS

    parser = argparse.ArgumentParser()
    importlib.import_module(cli.COMMANDS[command][0]).configure(parser)
    args = parser.parse_args(options)
    if command == "simulate":
        return vehicle_from_args(args, DEFAULT_SETTINGS)
    return cases_and_settings(args)[1]


def _vehicles():
    from dataclasses import replace

    from indindo.blocks.estimation import PoseSensor, StateEstimation
    from indindo.blocks.vehicle import (REALISTIC_VEHICLE, Latency, RotorDynamics, RotorLimits,
                                        VehicleOptions)

    return [
        ([], VehicleOptions()),
        (["--vehicle", "paper"], VehicleOptions()),
        (["--vehicle", "realistic"], REALISTIC_VEHICLE),
        (["--thrust-to-weight", "3"], VehicleOptions(rotor_limits=RotorLimits(3.0))),
        (["--rotor-tau", "0.05"], VehicleOptions(rotor_dynamics=RotorDynamics(0.05))),
        (["--rotor-feedback", "commanded"],
         VehicleOptions(rotor_dynamics=RotorDynamics(feedback="commanded"))),
        (["--imu-latency", "2"], VehicleOptions(latency=Latency(imu_samples=2))),
        (["--command-latency", "3"], VehicleOptions(latency=Latency(command_samples=3))),
        (["--specific-force"], VehicleOptions(specific_force=True)),
        (["--state-estimation"], VehicleOptions(state_estimation=StateEstimation())),
        (["--pose-rate", "200", "--pose-latency", "4"], VehicleOptions(
            state_estimation=StateEstimation(PoseSensor(rate_hz=200.0, latency_samples=4)))),
        (["--vehicle", "realistic", "--pose-noise", "0.002"], replace(
            REALISTIC_VEHICLE,
            state_estimation=StateEstimation(PoseSensor(position_noise_std=0.002)))),
        (["--vehicle", "realistic", "--rotor-feedback", "modelled", "--imu-latency", "0"],
         replace(REALISTIC_VEHICLE, rotor_dynamics=RotorDynamics(feedback="modelled"),
                 latency=Latency(imu_samples=0, command_samples=1))),
        (["--vehicle", "realistic", "--thrust-to-weight", "4", "--rotor-tau", "0.01"],
         replace(REALISTIC_VEHICLE, rotor_limits=RotorLimits(4.0),
                 rotor_dynamics=RotorDynamics(0.01))),
    ]


@pytest.mark.parametrize("command", ["campaign", "simulate", "report"])
@pytest.mark.parametrize("options, expected", _vehicles(), ids=lambda v: " ".join(v)
                         if isinstance(v, list) else "")
def test_vehicle_options_set_the_vehicle_of_the_settings(command, options, expected):
    assert _settings(command, options).vehicle == expected


# ---------------------------------------------------------------- run options, named as typed
from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from indindo.analysis.campaign.options import (check_duration_option,  # noqa: E402
                                               check_reps_option, check_seed_option)
from indindo.blocks.parameters import MAX_REPS, SEED_LIMIT  # noqa: E402

_NUMBERS = st.one_of(st.integers(-2 ** 64, 2 ** 64), st.floats(allow_nan=True),
                     st.booleans(), st.none())


@given(value=_NUMBERS)
def test_reps_is_valid_exactly_when_an_integer_from_1_to_max_reps(value):
    ok = value is None or (type(value) is int and 1 <= value <= MAX_REPS)
    try:
        assert check_reps_option(value) == value and ok
    except ValueError as exc:
        assert not ok and str(exc).startswith("--reps must be an integer from 1 to ")


@given(value=_NUMBERS)
def test_seed_is_valid_exactly_when_an_integer_below_the_limit(value):
    ok = value is None or (type(value) is int and 0 <= value < SEED_LIMIT)
    try:
        assert check_seed_option(value) == value and ok
    except ValueError as exc:
        assert not ok and str(exc).startswith("--seed must be an integer from 0 to ")


@given(value=_NUMBERS)
def test_duration_is_valid_exactly_when_a_finite_positive_number(value):
    import math

    ok = value is None or (type(value) in (int, float) and math.isfinite(value) and value > 0)
    try:
        result = check_duration_option(value)
        assert ok and (result is None if value is None else result == float(value))
    except ValueError as exc:
        assert not ok and str(exc).startswith("--duration must be a finite number")


def test_a_horizon_shorter_than_one_sample_names_duration():
    parser = argparse.ArgumentParser()
    importlib.import_module(cli.COMMANDS["campaign"][0]).configure(parser)
    with pytest.raises(ValueError, match=r"^--duration: 1e-09 s is shorter than one sample"):
        cases_and_settings(parser.parse_args(["--duration", "1e-9"]))


def test_every_registered_vehicle_flag_is_an_option_of_the_commands():
    from indindo.diagrams import vehicle_options

    parser = argparse.ArgumentParser()
    importlib.import_module(cli.COMMANDS["campaign"][0]).configure(parser)
    known = {a for action in parser._actions for a in action.option_strings}
    assert {flag.name for _, flag in vehicle_options.flags()} <= known


def test_a_pose_rate_the_loop_rate_does_not_divide_is_one_line_naming_the_flag():
    with pytest.raises(ValueError, match=r"^--pose-rate: PoseSensor\.rate_hz must divide the "
                                         r"loop rate 1/Ts = 10000\.0 Hz, got 333\.0$"):
        _settings("campaign", ["--pose-rate", "333"])
