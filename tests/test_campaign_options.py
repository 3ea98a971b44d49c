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
