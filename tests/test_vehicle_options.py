"""The vehicle-option registry (MODEL.md S16): the built-in entries against the model, and a
toy option that appears in the command-line flags, the sweep files, the verdict study and
the bench's variants, and leaves them when it is unregistered."""

import argparse
import dataclasses
import importlib
import math
import re
from dataclasses import dataclass, replace
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from indindo.analysis import cli
from indindo.analysis.campaign.options import vehicle_from_args
from indindo.analysis.studies.designs import VerdictSize, verdict_sweep_text
from indindo.analysis.studies.sweep_file import (SweepError, design_points, parse_sweep,
                                                 point_settings)
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS
from indindo.blocks.validators import positive
from indindo.blocks.vehicle import (MAX_DELAY_SAMPLES, REALISTIC_VEHICLE, Latency,
                                    RotorDynamics, RotorLimits, VehicleOptions)
from indindo.diagrams import vehicle_options
from indindo.diagrams.metrics import VEHICLE_METRICS
from indindo.diagrams.vehicle_options import Flag, StudyFactor, VehicleOption

FAST = Path(__file__).resolve().parents[1] / "diagrams" / "fast"


# ------------------------------------------------------------------ the built-in entries
def test_every_vehicle_options_field_is_one_entry_in_field_order():
    assert vehicle_options.keys() == tuple(f.name for f in dataclasses.fields(VehicleOptions))


@pytest.mark.parametrize("entry", vehicle_options.entries(), ids=lambda e: e.key)
def test_an_entrys_off_value_is_the_paper_models(entry):
    assert entry.read(VehicleOptions()) == entry.off and not entry.is_on(VehicleOptions())


@pytest.mark.parametrize("entry", vehicle_options.entries(), ids=lambda e: e.key)
def test_an_entrys_parameters_are_the_class_of_its_realistic_value(entry):
    value = entry.realistic()
    assert (type(value) is bool) if entry.parameters is None else isinstance(value,
                                                                             entry.parameters)


@pytest.mark.parametrize("entry", vehicle_options.entries(), ids=lambda e: e.key)
def test_every_kernel_of_an_entry_is_called_by_the_fast_engine(entry):
    source = "\n".join(p.read_text() for p in sorted(FAST.glob("*.py")))
    assert all(f"{k.__name__}(" in source for k in entry.kernels)


@pytest.mark.parametrize("entry", vehicle_options.entries(), ids=lambda e: e.key)
def test_metric_columns_are_campaign_columns(entry):
    assert set(entry.metric_columns) <= set(VEHICLE_METRICS)


def _block_names(vehicle) -> set[str]:
    from indindo.diagrams.loops import make_loop

    return {b.name for b in make_loop("indi", DEFAULT_SETTINGS.with_vehicle(vehicle),
                                      CASES["nominal"]).syslist}


#: every option alone, the rotor dynamics with each of its feedbacks
_ALONE = [(e.key, e.write(VehicleOptions(), e.realistic())) for e in vehicle_options.entries()]
_ALONE += [("rotor_dynamics", VehicleOptions(rotor_dynamics=RotorDynamics(feedback=f)))
           for f in ("modelled", "commanded")]


@pytest.mark.parametrize("key, vehicle", _ALONE, ids=[f"{k}-{i}" for i, (k, _) in
                                                      enumerate(_ALONE)])
def test_the_blocks_an_option_adds_to_the_loop_are_its_declared_blocks(key, vehicle):
    added = _block_names(vehicle) - _block_names(VehicleOptions())
    assert added <= set(vehicle_options.get(key).blocks)


def test_every_declared_block_is_in_the_loop_of_its_option():
    names = {k: set() for k in vehicle_options.keys()}
    for key, vehicle in _ALONE:
        names[key] |= _block_names(vehicle)
    assert all(set(e.blocks) <= names[e.key] for e in vehicle_options.entries())


def test_the_realistic_vehicle_is_every_option_it_has_on_at_its_realistic_value():
    vehicle = VehicleOptions()
    for entry in vehicle_options.entries():
        if entry.is_on(REALISTIC_VEHICLE):
            vehicle = entry.write(vehicle, entry.realistic())
    assert vehicle == REALISTIC_VEHICLE


def test_state_estimation_is_off_on_the_realistic_vehicle():
    # the flyable vehicle adds it (campaign.flyable.FLYABLE_VEHICLE); the realistic
    # ablation keeps the paper's state feedback
    assert not vehicle_options.get("state_estimation").is_on(REALISTIC_VEHICLE)


def test_the_paper_vehicle_is_described_by_no_option():
    assert vehicle_options.describe_vehicle(VehicleOptions()) == ""


@pytest.mark.parametrize("entry", [e for e in vehicle_options.entries()
                                   if e.is_on(REALISTIC_VEHICLE)], ids=lambda e: e.key)
def test_the_realistic_vehicles_description_holds_each_options(entry):
    assert entry.describe(entry.read(REALISTIC_VEHICLE)) in \
        vehicle_options.describe_vehicle(REALISTIC_VEHICLE).split(", ")


@pytest.mark.parametrize("imu, command, text", [
    (1, 1, "one sample of IMU and command latency with matched wrench feedback"),
    (2, 0, "2 samples of IMU latency with matched wrench feedback"),
    (0, 1, "one sample of command latency"),
    (1, 3, "one sample of IMU latency and 3 samples of command latency with matched wrench "
           "feedback")])
def test_latency_is_described_by_its_samples(imu, command, text):
    assert vehicle_options.get("latency").describe(Latency(imu, command)) == text


def test_unmatched_wrench_feedback_is_described():
    text = vehicle_options.get("latency").describe(Latency(2, 0, "unmatched"))
    assert text == "2 samples of IMU latency with unmatched wrench feedback"


def test_the_wrench_latency_flag_sets_the_wrench_feedback():
    flag = {f.name: f for _, f in vehicle_options.flags()}["--wrench-latency"]
    assert flag.build(Latency(imu_samples=1), "unmatched") == Latency(1, 0, "unmatched")
    assert flag.choices == ("matched", "unmatched")


def test_the_bench_patch_gives_todays_variants():
    from indindo.analysis import bench

    today = {k: v for k, v in bench.vehicle_variants().items() if "(" not in k}
    assert {label: DEFAULT_SETTINGS.with_vehicle(v)
            for label, v in vehicle_options.alone_variants().items()} == today


def test_study_factors_switch_each_option_on_as_the_realistic_vehicle_has_it():
    # the verdict study's levels: the realistic vehicle's value, field by field
    spec = parse_sweep(verdict_sweep_text(VerdictSize(
        bandwidth_scales=(), matched=False, cp_scales=(), tau_scales=(),
        noisy_state_feedback=False, no_synchronisation=False, reps=2)))
    points = design_points(spec)[1:]
    got = [point_settings(spec, p)[0].vehicle for p in points]
    expected = [VehicleOptions(rotor_limits=RotorLimits()),
                VehicleOptions(rotor_dynamics=RotorDynamics()),
                VehicleOptions(specific_force=True), VehicleOptions(latency=Latency(1, 0)),
                VehicleOptions(latency=Latency(0, 1))]
    assert got == expected


# ------------------------------------------------------------------ entries refused
def _entry(**changes) -> VehicleOption:
    base = dict(key="latency", label="x", parameters=Latency, off=Latency(), description="",
                describe=str)
    return VehicleOption(**{**base, **changes})


@pytest.mark.parametrize("changes, match", [
    ({"key": "Bad-Key"}, "^key must be lower case"),
    ({"parameters": dict}, "^parameters of vehicle option 'latency' must be a dataclass"),
    ({"parameters": None}, "^off of vehicle option 'latency' must be False for a switch"),
    ({"off": 0}, "^off of vehicle option 'latency' must be None or a Latency"),
    ({"kernels": (len,)}, "^kernels of vehicle option 'latency' must be module-level numba"),
    ({"metric_columns": ("rms_wings",)}, "^metric_columns of vehicle option 'latency' must "
                                         "be among"),
    ({"study_factors": (StudyFactor("x", "vehicle.rotor_limits", True),)},
     "^study factor 'x' of vehicle option 'latency' must set vehicle.latency"),
    ({"blocks": ["imu"]}, "^blocks of vehicle option 'latency' must be a tuple"),
])
def test_a_bad_entry_is_one_line_naming_the_field(changes, match):
    with pytest.raises(ValueError, match=match):
        _entry(**changes)


@pytest.mark.parametrize("kwargs, match", [
    ({"name": "rotor-tau"}, "^Flag.name must be '--'"),
    ({"name": "--x", "metavar": "N"}, "^Flag --x is a switch"),
    ({"name": "--x", "type": int, "default": 0}, "^Flag.default of --x must be None"),
    ({"name": "--x", "build": 3}, "^Flag.build of --x must be callable"),
])
def test_a_bad_flag_is_one_line_naming_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Flag(**{"help": "", "build": lambda v, g: v, **kwargs})


def test_an_option_that_is_no_field_of_vehicle_options_is_refused():
    with pytest.raises(ValueError, match="^key of vehicle option 'wings' must be a field of "
                                         "VehicleOptions"):
        vehicle_options.register(_entry(key="wings"))


def test_a_flag_taken_by_another_option_is_refused():
    taken = Flag("--rotor-tau", "", lambda v, g: v, type=float)
    with pytest.raises(ValueError, match="^flag --rotor-tau of vehicle option 'latency' is "
                                         "already taken"):
        vehicle_options.register(_entry(flags=(taken,)), replace=True)


def test_a_study_factor_name_taken_by_another_option_is_refused():
    factor = StudyFactor("rotor_limits", "vehicle.latency.imu_samples", 1)
    with pytest.raises(ValueError, match="^study factor 'rotor_limits' of vehicle option "
                                         "'latency' is already taken"):
        vehicle_options.register(_entry(study_factors=(factor,)), replace=True)


def test_an_unknown_option_names_the_known_ones():
    with pytest.raises(ValueError, match="^unknown vehicle option 'wings'; known: rotor_limits"):
        vehicle_options.get("wings")


# ------------------------------------------------------------------ the flags as parsers
def _parse(options):
    parser = argparse.ArgumentParser()
    importlib.import_module(cli.COMMANDS["campaign"][0]).configure(parser)
    return parser.parse_args(options)


def _flag_result(options):
    """The vehicle, or the error's first line."""
    try:
        return vehicle_from_args(_parse(options), DEFAULT_SETTINGS).vehicle
    except ValueError as exc:
        return str(exc)


_REALS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10))


@given(tau=_REALS)
def test_rotor_tau_is_taken_exactly_when_a_finite_positive_number(tau):
    got = _flag_result([f"--rotor-tau={float(tau)!r}"])
    if math.isfinite(tau) and tau > 0:
        assert got == VehicleOptions(rotor_dynamics=RotorDynamics(float(tau)))
    else:
        assert got.startswith("--rotor-tau: RotorDynamics.time_constant must be")


@given(tw=_REALS)
def test_thrust_to_weight_is_taken_exactly_when_above_one(tw):
    got = _flag_result([f"--thrust-to-weight={float(tw)!r}"])
    if math.isfinite(tw) and tw > 1:
        assert got == VehicleOptions(rotor_limits=RotorLimits(float(tw)))
    else:
        assert got.startswith("--thrust-to-weight: RotorLimits.thrust_to_weight must be")


@given(n=st.integers(-5, MAX_DELAY_SAMPLES + 5))
def test_command_latency_is_taken_exactly_when_within_its_bounds(n):
    got = _flag_result([f"--command-latency={n}"])
    if 0 <= n <= MAX_DELAY_SAMPLES:
        assert got == VehicleOptions(latency=Latency(command_samples=n))
    else:
        assert got.startswith("--command-latency: Latency.command_samples must be")


@pytest.mark.parametrize("feedback", ["matched", "unmatched"])
def test_wrench_latency_sets_the_wrench_feedback_of_the_realistic_vehicle(feedback):
    got = _flag_result(["--vehicle", "realistic", "--wrench-latency", feedback])
    assert got.latency == Latency(imu_samples=1, command_samples=1, wrench_feedback=feedback)


def test_wrench_latency_refuses_another_value():
    with pytest.raises(SystemExit):
        _parse(["--wrench-latency", "late"])


# ------------------------------------------------------------------ a toy option
@dataclass(frozen=True)
class ToyGain:
    """A toy option's parameters: one positive gain."""

    gain: float = 1.0

    def __post_init__(self):
        positive("ToyGain", "gain", self.gain)


@dataclass(frozen=True)
class ToyVehicle(VehicleOptions):
    """``VehicleOptions`` with the toy's field (what the recipe adds to blocks/vehicle.py)."""

    toy_gain: ToyGain | None = None


def _place_toy(vehicle: VehicleOptions, value) -> VehicleOptions:
    fields = {f.name: getattr(vehicle, f.name) for f in dataclasses.fields(VehicleOptions)}
    return ToyVehicle(**fields, toy_gain=value)


TOY = VehicleOption(
    key="toy_gain", label="toy gain", parameters=ToyGain, off=None,
    description="a toy option", describe=lambda v: f"toy gain {v.gain:g}",
    flags=(Flag("--toy-gain", "toy option on, with this gain", type=float, metavar="K",
                build=lambda toy, k: replace(toy, gain=k)),),
    study_factors=(StudyFactor("toy_gain", "vehicle.toy_gain", True),), place=_place_toy)


@pytest.fixture
def toy():
    vehicle_options.register(TOY)
    try:
        yield TOY
    finally:
        vehicle_options.unregister(TOY.key)


def _toy_sweep(path: str, levels: str):
    return parse_sweep(f'[sweep]\ncases = ["nominal"]\n[[factor]]\npath = "{path}"\n'
                       f"levels = {levels}\n")


def test_a_toy_options_flag_sets_its_parameters(toy):
    vehicle = vehicle_from_args(_parse(["--toy-gain", "2.5"]), DEFAULT_SETTINGS).vehicle
    assert vehicle.toy_gain == ToyGain(2.5)


def test_a_toy_options_flag_error_names_the_flag(toy):
    with pytest.raises(ValueError, match=r"^--toy-gain: ToyGain.gain must be"):
        vehicle_from_args(_parse(["--toy-gain=-1"]), DEFAULT_SETTINGS)


def test_a_toy_options_field_is_a_sweep_factor(toy):
    spec = _toy_sweep("vehicle.toy_gain.gain", "[3.0]")
    assert point_settings(spec, design_points(spec)[0])[0].vehicle.toy_gain == ToyGain(3.0)


def test_a_toy_option_is_a_sweep_switch(toy):
    spec = _toy_sweep("vehicle.toy_gain", "[true]")
    assert point_settings(spec, design_points(spec)[0])[0].vehicle.toy_gain == ToyGain()


def test_a_toy_option_is_a_verdict_study_factor(toy):
    size = VerdictSize()
    assert size.vehicle_options[-1] == "toy_gain" and \
        'path = "vehicle.toy_gain"' in verdict_sweep_text(size)


def test_a_toy_option_is_a_bench_variant(toy):
    assert vehicle_options.alone_variants()["toy gain"] == _place_toy(VehicleOptions(),
                                                                      ToyGain())


def test_unregistering_the_toy_restores_every_list():
    before = (vehicle_options.alone_variants(), VerdictSize(), vehicle_options.flags())
    vehicle_options.register(TOY)
    vehicle_options.unregister(TOY.key)
    assert (vehicle_options.alone_variants(), VerdictSize(), vehicle_options.flags()) == before


def test_without_the_toy_its_flag_is_unknown():
    with pytest.raises(SystemExit):
        _parse(["--toy-gain", "2"])


def test_without_the_toy_its_sweep_path_is_unknown():
    fields = ", ".join(vehicle_options.keys())
    with pytest.raises(SweepError, match=re.escape(f"unknown field 'toy_gain' of vehicle "
                                                   f"(fields: {fields})")):
        _toy_sweep("vehicle.toy_gain", "[true]")


_LEVELS = st.one_of(st.floats(allow_nan=False, allow_infinity=False, width=64),
                    st.integers(-3, 3), st.booleans(), st.text(max_size=3))


@given(level=_LEVELS)
def test_a_toy_field_level_is_valid_exactly_when_its_dataclass_takes_it(level):
    from indindo.analysis.campaign.scenarios import toml_value

    ok = not isinstance(level, (bool, str)) and level > 0
    vehicle_options.register(TOY)
    try:
        spec = _toy_sweep("vehicle.toy_gain.gain", f"[{toml_value(level)}]")
        assert ok and point_settings(spec, design_points(spec)[0])[0].vehicle.toy_gain == \
            ToyGain(float(level))
    except SweepError as exc:
        assert not ok and str(exc).startswith("factor 'vehicle.toy_gain.gain' key 'levels': ")
    finally:
        vehicle_options.unregister(TOY.key)
