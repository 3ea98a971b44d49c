"""Sweep files (MODEL.md S17): strict keys and one-line errors, the factors' effect on the
settings and cases, the designs' points."""

import datetime
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from indindo.analysis.campaign.scenarios import toml_value
from indindo.analysis.studies.sweep_file import (SWEEP_KEYS, SweepError, design_points,
                                                 parse_document, parse_sweep, point_controllers,
                                                 point_settings)
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES
from indindo.blocks.vehicle import RotorLimits

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _spec(body: str, sweep: str = 'cases = ["light_model"]'):
    return parse_sweep(f"[sweep]\n{sweep}\n{body}\n")


def _factor(path: str, levels: str, extra: str = "") -> str:
    return f'[[factor]]\npath = "{path}"\nlevels = {levels}\n{extra}'


def _message(text: str) -> str:
    with pytest.raises(SweepError) as info:
        parse_sweep(text)
    return str(info.value)


# ------------------------------------------------------------------ defaults, examples
#: a factor whose one level is the base's own (one_at_a_time: only the base point)
BASE_ONLY = '[[factor]]\npath = "observer.bandwidth_factor"\nlevels = [1.0]\n'
ONE_AT_A_TIME = 'design = "one_at_a_time"'


@pytest.mark.parametrize("text", ["", "# nothing here\n", "[sweep]\n",
                                  '[sweep]\ncases = ["nominal"]\nreps = 3\n'])
def test_an_empty_or_factor_less_file_is_an_error_naming_the_factor_tables(text):
    assert _message(text) == ("<string> key 'factor': expected an array of [[factor]] tables "
                              "(at least one: a sweep varies something), not given")


def test_defaults_are_the_paper_campaign():
    spec = parse_sweep(BASE_ONLY)
    assert (spec.cases, spec.controllers, spec.reference) == \
        (tuple(c.name for c in PAPER_CASES), ("indi", "ndi_ndo"), "indi")


def test_base_point_has_the_default_settings():
    spec = parse_sweep(f"[sweep]\n{ONE_AT_A_TIME}\n{BASE_ONLY}")
    assert point_settings(spec, design_points(spec)[0])[0] == DEFAULT_SETTINGS


def test_overrides_replace_the_files_keys():
    spec = parse_sweep(f"[sweep]\nreps = 3\nseed = 1\n{BASE_ONLY}",
                       {"reps": 5, "seed": 2, "duration": 0.5})
    assert (spec.reps, spec.seed, spec.duration) == (5, 2, 0.5)


def test_overrides_change_the_digest():
    text = f"[sweep]\nreps = 3\n{BASE_ONLY}"
    assert parse_sweep(text).digest != parse_sweep(text, {"reps": 4}).digest


def test_overrides_equal_to_the_file_keep_the_digest():
    text = f"[sweep]\nreps = 3\n{BASE_ONLY}"
    assert parse_sweep(text).digest == parse_sweep(text, {"reps": 3}).digest


def test_cases_keep_their_paper_row_index():
    _, cases = point_settings(_spec(BASE_ONLY, 'cases = ["extreme_wind", "nominal"]'),
                              {"observer.bandwidth_factor": None})
    assert [cc.index for cc in cases] == [4, 0]


@pytest.mark.parametrize("name, n_points", [("quick_sweep.toml", 18),
                                            ("cluster_sweep.toml", 972)])
def test_example_sweep_files_parse_to_their_point_count(name, n_points):
    assert len(design_points(parse_sweep(EXAMPLES / name))) == n_points


# ------------------------------------------------------------------ designs
def test_grid_has_every_combination_first_factor_slowest():
    spec = _spec(_factor("filters.translational_cutoff_hz", "[20.0, 40.0]")
                 + _factor("options.synchronize", "[true, false]"))
    got = [tuple(p.values()) for p in design_points(spec)]
    assert got == [(20.0, True), (20.0, False), (40.0, True), (40.0, False)]


def test_one_at_a_time_is_the_base_then_each_level_without_repeating_the_base():
    # force_bandwidth 30 and synchronize true are the defaults: 1 + 2 + 1 points
    spec = _spec(_factor("observer.force_bandwidth", "[30.0, 60.0, 90.0]")
                 + _factor("options.synchronize", "[true, false]"),
                 'design = "one_at_a_time"')
    got = [tuple(p.values()) for p in design_points(spec)]
    assert got == [(30.0, True), (60.0, True), (90.0, True), (30.0, False)]


def test_one_at_a_time_leaves_an_unset_case_field_to_each_case():
    spec = _spec(_factor("case.mass_variation", "[0.1]"),
                 'cases = ["light_model", "heavy_model"]\ndesign = "one_at_a_time"')
    _, cases = point_settings(spec, design_points(spec)[0])
    assert [cc.case.mass_variation for cc in cases] == [-0.2, 0.2]


LHS = """design = "latin_hypercube"
samples = 7
design_seed = {seed}"""
LHS_FACTORS = (_factor("observer.force_bandwidth", "", "").replace("levels = \n", "")
               + "low = 10.0\nhigh = 80.0\n"
               + '[[factor]]\npath = "case.wind_scale"\nlow = 0.0\nhigh = 2.0\n')


def _lhs(seed: int):
    return design_points(_spec(LHS_FACTORS, LHS.format(seed=seed)))


def test_latin_hypercube_has_samples_points():
    assert len(_lhs(0)) == 7


def test_latin_hypercube_is_reproducible_from_its_seed():
    assert _lhs(5) == _lhs(5) and _lhs(5) != _lhs(6)


@pytest.mark.parametrize("name, low, high", [("observer.force_bandwidth", 10.0, 80.0),
                                             ("case.wind_scale", 0.0, 2.0)])
def test_latin_hypercube_puts_one_level_in_each_stratum(name, low, high):
    strata = sorted(int((p[name] - low) / (high - low) * 7) for p in _lhs(0))
    assert strata == list(range(7))


# ------------------------------------------------------------------ factors
def test_bandwidth_factor_is_k_two_pi_fc_of_the_points_filters():
    spec = _spec(_factor("filters.rotational_cutoff_hz", "[50.0]")
                 + _factor("observer.bandwidth_factor", "[0.5]"))
    observer = point_settings(spec, design_points(spec)[0])[0].observer
    assert (observer.force_bandwidth, observer.torque_bandwidth) == \
        (0.5 * 2 * math.pi * 30.0, 0.5 * 2 * math.pi * 50.0)


def test_wind_scale_scales_the_mean_and_every_standard_deviation():
    spec = _spec(_factor("case.wind_scale", "[3.0]"), 'cases = ["extreme_wind"]')
    wind = point_settings(spec, design_points(spec)[0])[1][0].case.wind
    base = CASES["extreme_wind"].wind
    np.testing.assert_allclose(
        np.r_[wind.mean, np.ravel(wind.covariance)],
        np.r_[3 * np.array(base.mean), 9 * np.ravel(base.covariance)], rtol=1e-15, atol=0)


def test_sensor_scale_scales_biases_and_noise_deviations():
    spec = _spec(_factor("case.sensor_scale", "[2.0]"), 'cases = ["bad_sensors"]')
    q = point_settings(spec, design_points(spec)[0])[1][0].case.sensor
    b = CASES["bad_sensors"].sensor
    assert (q.bias_acc, q.bias_gyro, q.var_acc, q.var_gyro) == \
        (2 * b.bias_acc, 2 * b.bias_gyro, 4 * b.var_acc, 4 * b.var_gyro)


def test_vector_level_sets_the_vector():
    spec = _spec(_factor("options.center_of_pressure", "[[0.0, 0.01, 0.05]]"))
    assert point_settings(spec, design_points(spec)[0])[0].options.center_of_pressure == \
        (0.0, 0.01, 0.05)


def test_option_switch_turns_the_option_on_with_its_defaults():
    spec = _spec(_factor("vehicle.rotor_limits", "[true]"))
    assert point_settings(spec, design_points(spec)[0])[0].vehicle.rotor_limits == RotorLimits()


def test_field_below_an_option_that_is_off_turns_it_on():
    spec = _spec(_factor("vehicle.rotor_limits.thrust_to_weight", "[2.0]"))
    limits = point_settings(spec, design_points(spec)[0])[0].vehicle.rotor_limits
    assert limits == RotorLimits(thrust_to_weight=2.0)


def test_controllers_factor_sets_the_points_controllers():
    spec = _spec(_factor("controllers", '["indi,ndi", ["indi", "ndi_eso"]]'))
    assert [point_controllers(spec, p) for p in design_points(spec)] == \
        [("indi", "ndi"), ("indi", "ndi_eso")]


def test_digest_ignores_spelling_and_follows_meaning():
    a = _spec(_factor("duration", "[1.0]"))
    b = parse_sweep('[sweep]\ncases = [ "light_model" ]  # comment\n'
                    '[[factor]]\nlevels = [1.0]\npath = "duration"\n')
    c = _spec(_factor("duration", "[2.0]"))
    assert a.digest == b.digest != c.digest


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize("text, start, end", [
    ("[sweep]\nreps = 0", "sweep key 'reps': expected an integer from 1 to 100000", "got 0"),
    ("[sweep]\nsamples = 3", "sweep key 'samples': only used by the latin_hypercube", "got 3"),
    ('[sweep]\ncases = ["windy"]', "sweep key 'cases': unknown case 'windy'", 'got ["windy"]'),
    ('[sweep]\ncontrollers = "indi,pid"', "sweep key 'controllers': unknown controller 'pid'",
     'got "indi,pid"'),
    ('[sweep]\nreference = "ndi"', "sweep key 'reference': expected one of the controllers",
     'got "ndi"'),
    ('[sweep]\ndesign = "random"', "sweep key 'design': expected one of", 'got "random"'),
    ("[sweep]\nduration = 1e-9", "sweep key 'duration': Settings.duration", "got 1e-09"),
    ("[sweep]\nwidth = 2", "sweep key 'width': unknown key", "got 2"),
    ("[run]\nx = 1", "<string> key 'run': unknown top-level key", "got { x = 1 }"),
    (_factor("observer.gain", "[1.0]"),
     "factor 'observer.gain' key 'path': unknown field 'gain' of observer", 'got "observer.gain"'),
    (_factor("observer", "[1.0]"), "factor 'observer' key 'path': expected a field",
     'got "observer"'),
    (_factor("observer.force_bandwidth", "[-1.0]"),
     "factor 'observer.force_bandwidth' key 'levels': level -1.0 is refused: "
     "ObserverGains.force_bandwidth must be positive", "got -1.0"),
    (_factor("observer.force_bandwidth", "[1.0, 1]"),
     "factor 'observer.force_bandwidth' key 'levels': expected distinct levels", "got [1.0, 1]"),
    (_factor("options.synchronize", '["no"]'),
     "factor 'options.synchronize' key 'levels': expected true or false", 'got "no"'),
    (_factor("options.center_of_pressure", "[[0, 0]]"),
     "factor 'options.center_of_pressure' key 'levels': expected arrays of 3", "got [0, 0]"),
    (_factor("vehicle.latency.imu_samples", "[1.5]"),
     "factor 'vehicle.latency.imu_samples' key 'levels': expected integers", "got 1.5"),
    (_factor("case.mass_variation", "[-1]"),
     "factor 'case.mass_variation' key 'levels': expected a finite real number > -1", "got -1"),
    (_factor("case.wind", "[1.0]"), "factor 'case.wind' key 'path': unknown case field",
     'got "case.wind"'),
    (_factor("controllers", '["ndi"]'),
     "factor 'controllers' key 'levels': expected every level to include the reference",
     'got "ndi"'),
    (_factor("observer.bandwidth_factor", "[0]"),
     "factor 'observer.bandwidth_factor' key 'levels': expected a finite real number > 0",
     "got 0"),
    (_factor("duration", "[1.0]", "low = 0.5"),
     "factor 'duration' key 'low': only used by the latin_hypercube design", "got 0.5"),
    (_factor("duration", "[1.0]") + _factor("duration", "[2.0]"),
     "factor 'duration' key 'name': expected a unique name", 'got "duration"'),
    (_factor("vehicle.rotor_limits", "[true]")
     + _factor("vehicle.rotor_limits.u_min", "[0.0]"),
     "factor 'vehicle.rotor_limits.u_min' key 'path': expected a path apart from",
     'got "vehicle.rotor_limits.u_min"'),
    (_factor("observer.bandwidth_factor", "[1.0]") + _factor("observer.torque_bandwidth", "[9.0]"),
     "factor 'observer.torque_bandwidth' key 'path': expected a path apart from",
     'got "observer.torque_bandwidth"'),
    ('[sweep]\ndesign = "latin_hypercube"\nsamples = 4\n'
     + _factor("options.synchronize", "[true]").replace("levels = [true]\n", "low = 0\nhigh = 1"),
     "factor 'options.synchronize' key 'path': expected a real-valued factor",
     'got "options.synchronize"'),
])
def test_bad_input_is_one_line_naming_the_key_and_the_value(text, start, end):
    message = _message(text)
    assert (len(message.splitlines()), message.startswith(start), message.endswith(end)) == \
        (1, True, True), message


def test_factor_combination_refused_is_one_line_naming_the_point():
    # each cut-off alone is below the Nyquist frequency of its own sample time
    spec = _spec(_factor("sample_time", "[0.001]") + _factor("filters.rotational_cutoff_hz",
                                                             "[600.0]"))
    with pytest.raises(SweepError, match=r"^point \(sample_time=0\.001, "
                                         r"filters\.rotational_cutoff_hz=600\.0\): "
                                         r"FilterSettings\.rotational_cutoff_hz = 600\.0 Hz"):
        point_settings(spec, design_points(spec)[0])


def test_missing_file_is_one_line_naming_it(tmp_path):
    assert _message_of_path(tmp_path / "none.toml").startswith("sweep file '")


def _message_of_path(path) -> str:
    with pytest.raises(SweepError) as info:
        parse_sweep(path)
    return str(info.value)


def test_sweep_error_is_a_value_error():
    assert issubclass(SweepError, ValueError)


# ------------------------------------------------------------------ property-based fuzz
_SCALARS = st.one_of(
    st.booleans(), st.integers(), st.integers(-(2 ** 70), 2 ** 70),
    st.sampled_from([0, 1, -1, 10, 100_000, 100_001, 2 ** 63 - 1, 2 ** 63, 10 ** 400]),
    st.floats(), st.sampled_from([1e308, 5e-324, -0.0, 0.5, -0.999, -1.0, 10.0, 1e-9]),
    st.text(max_size=8),
    st.sampled_from(["indi", "ndi_ndo", "ndi", "indi,ndi", "nominal", "light_model", "grid",
                     "paper", "realistic", "one_at_a_time", ""]),
    st.dates(), st.times(),
)
_ANY = st.recursive(_SCALARS, lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=8)
FUZZ = settings(max_examples=80, derandomize=True, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])
KNOWN = ("indi", "ndi_ndo", "ndi", "ndi_mbo", "ndi_eso")


def _real(v, low=None, high=None, low_open=False) -> bool:
    """The bounds of MODEL.md S17 for a real number, written independently of the parser."""
    if type(v) not in (int, float):
        return False
    try:
        if not math.isfinite(float(v)):
            return False
    except OverflowError:
        return False
    return ((low is None or (v > low if low_open else v >= low))
            and (high is None or v <= high))


def _controller_list(v) -> bool:
    parts = ([p.strip() for p in v.split(",") if p.strip()] if isinstance(v, str) else
             [p.strip() for p in v] if isinstance(v, list) and v
             and all(isinstance(p, str) and p.strip() and "," not in p for p in v) else None)
    return bool(parts) and len(set(parts)) == len(parts) and all(p in KNOWN for p in parts)


#: whether a value is valid at a key of [sweep] (with the paper pair's default)
SWEEP_ORACLE = {
    "reps": lambda v: type(v) is int and 1 <= v <= 100_000,
    "seed": lambda v: type(v) is int and 0 <= v < 2 ** 63,
    "duration": lambda v: _real(v, 0, low_open=True) and round(v / 1e-4) >= 1,
    "vehicle": lambda v: v in ("paper", "realistic"),
    "reference": lambda v: v in ("indi", "ndi_ndo"),
    "cases": lambda v: isinstance(v, list) and bool(v) and all(
        isinstance(c, str) and c in CASES for c in v) and len(set(v)) == len(v),
    # without indi the reference is the first controller: any valid set is accepted
    "controllers": _controller_list,
}
#: (path, validity of one level)
FACTOR_ORACLE = {
    "observer.force_bandwidth": lambda v: _real(v, 0, low_open=True),
    "options.synchronize": lambda v: type(v) is bool,
    "options.center_of_pressure": lambda v: isinstance(v, list) and len(v) == 3 and all(
        _real(x) for x in v),
    "vehicle.latency.imu_samples": lambda v: type(v) is int and 0 <= v <= 10_000,
    "case.mass_variation": lambda v: _real(v, -1, 10, True),
    "case.wind_scale": lambda v: _real(v, 0),
}
_TYPED = st.one_of(_ANY, st.floats(-2, 12), st.integers(-2, 12),
                   st.lists(st.floats(-1, 1), min_size=3, max_size=3),
                   st.lists(st.sampled_from(list(CASES) + ["x"]), min_size=1, max_size=3),
                   st.lists(st.sampled_from(KNOWN + ("pid",)), min_size=1, max_size=3))


@pytest.mark.parametrize("key", sorted(SWEEP_ORACLE))
@FUZZ
@given(value=_TYPED)
def test_fuzz_one_sweep_key_is_valid_exactly_when_its_bounds_hold(key, value):
    text = "sweep = " + toml_value({"cases": ["light_model"], key: value})
    if key == "cases":
        text = "sweep = " + toml_value({key: value})
    text += "\nfactor = " + toml_value([{"path": "observer.bandwidth_factor",
                                         "levels": [1.0]}])
    try:
        parse_sweep(text)
    except SweepError as exc:
        message = str(exc)
        assert len(message.splitlines()) == 1, message
        assert message.startswith(f"sweep key {key!r}: "), message
        assert not SWEEP_ORACLE[key](value), message
    else:
        assert SWEEP_ORACLE[key](value), text


@pytest.mark.parametrize("path", sorted(FACTOR_ORACLE))
@FUZZ
@given(value=_TYPED)
def test_fuzz_one_factor_level_is_valid_exactly_when_its_bounds_hold(path, value):
    text = "factor = " + toml_value([{"path": path, "levels": [value]}])
    try:
        parse_sweep(text)
    except SweepError as exc:
        message = str(exc)
        assert len(message.splitlines()) == 1, message
        assert message.startswith(f"factor {path!r} key 'levels': "), message
        assert not FACTOR_ORACLE[path](value), message
    else:
        assert FACTOR_ORACLE[path](value), text


_DOCUMENTS = st.dictionaries(
    st.sampled_from(["sweep", "factor", "x"]),
    st.one_of(_ANY, st.dictionaries(st.sampled_from(SWEEP_KEYS), _TYPED, max_size=4),
              st.lists(st.fixed_dictionaries(
                  {"path": st.sampled_from(sorted(FACTOR_ORACLE) + ["controllers", "x.y"])},
                  optional={"levels": st.lists(_TYPED, max_size=3), "name": _ANY,
                            "low": _ANY}), max_size=2)),
    max_size=2)


@FUZZ
@given(_DOCUMENTS)
def test_fuzz_any_document_is_a_spec_or_one_line_naming_a_key(document):
    try:
        spec = parse_document(document)
    except SweepError as exc:
        message = str(exc)
        assert len(message.splitlines()) == 1, message
        assert " key " in message or ": expected a" in message, message
    else:
        assert len(design_points(spec)) >= 1


def test_toml_dates_are_refused_as_levels():
    text = "factor = " + toml_value([{"path": "duration", "levels": [datetime.date(2020, 1, 1)]}])
    assert _message(text).endswith("got 2020-01-01")


def test_command_with_a_bad_file_is_one_line_and_exit_code_2(tmp_path, capsys):
    from indindo.analysis.cli import main

    path = tmp_path / "bad.toml"
    path.write_text("[sweep]\nreps = -1\n")
    code = main(["sweep", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert (code, err) == (2, "indindo sweep: error: sweep key 'reps': expected an integer "
                              "from 1 to 100000, got -1\n")


@FUZZ
@given(reps=st.integers(1, 100_000), seed=st.integers(0, 2 ** 63 - 1),
       duration=st.floats(0.001, 100.0))
def test_fuzz_overrides_are_the_specs_values(reps, seed, duration):
    spec = parse_sweep(f"[sweep]\nreps = 3\n{BASE_ONLY}",
                       {"reps": reps, "seed": seed, "duration": duration})
    assert (spec.reps, spec.seed, spec.duration) == (reps, seed, duration)
