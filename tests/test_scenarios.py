"""Scenario files (S13): strict keys, clear errors naming the key."""

import pytest

from indindo.analysis.scenarios import ScenarioError, load_scenarios, parse_scenarios
from indindo.blocks.parameters import WIND_MODELS

EXAMPLE = """
[[case]]
name = "gusty_light"
mass_variation = -0.1
inertia_variation = 0.05
wind = "strong_gusty"
sensor = "high_quality"
reps = 20
seed = 7

[[case]]
name = "custom"
wind = { mean = [1,0,0], cov = [[0.1,0,0],[0,0.1,0],[0,0,0.1]], drag = 2.0, """ \
    """process = "ou", tau = 0.5 }
sensor = { bias_acc = 0.1, var_acc = 0.01, bias_gyro = 0.0, var_gyro = 0.0 }
"""


def _one(body: str) -> str:
    return f'[[case]]\nname = "c"\n{body}\n'


def test_example_file_parses_two_cases():
    assert [c.name for c in parse_scenarios(EXAMPLE)] == ["gusty_light", "custom"]


def test_named_wind_is_the_preset():
    assert parse_scenarios(EXAMPLE)[0].wind == WIND_MODELS["strong_gusty"]


def test_inline_wind_covariance_is_read():
    assert parse_scenarios(EXAMPLE)[1].wind.covariance[1][1] == 0.1


def test_omitted_keys_take_defaults():
    case = parse_scenarios(_one(""))[0]
    assert (case.mass_variation, case.reps, case.seed, case.wind.name) == (0.0, 20, None, "no_wind")


def test_case_seed_is_kept():
    assert parse_scenarios(EXAMPLE)[0].seed == 7


@pytest.mark.parametrize("body, key", [
    ("tfinal = 3", "tfinal"),
    ("reps = 0", "reps"),
    ("mass_variation = nan", "mass_variation"),
    ("inertia_variation = inf", "inertia_variation"),
    ('wind = "hurricane"', "wind"),
    ("wind = { mean = [1,0,0], cov = [[1,0.5,0],[0,1,0],[0,0,1]] }", "wind.cov"),
    ("wind = { cov = [[1,0,0],[0,-1,0],[0,0,1]] }", "wind.cov"),
    ("wind = { speed = 3 }", "wind.speed"),
    ("wind = { tau = 0 }", "wind.tau"),
    ("sensor = { var_acc = -0.1 }", "sensor.var_acc"),
    ("sensor = { bias_gyro = nan }", "sensor.bias_gyro"),
    ("seed = -1", "seed"),
])
def test_bad_key_is_named_in_the_error(body, key):
    with pytest.raises(ScenarioError, match=f"'{key}'"):
        parse_scenarios(_one(body))


def test_missing_name_is_an_error():
    with pytest.raises(ScenarioError, match="'name' is required"):
        parse_scenarios("[[case]]\nreps = 2\n")


def test_duplicate_names_are_an_error():
    with pytest.raises(ScenarioError, match="not unique"):
        parse_scenarios(_one("") + _one(""))


def test_missing_file_is_an_error(tmp_path):
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenarios(tmp_path / "nope.toml")


def test_scenario_error_is_a_value_error():
    assert issubclass(ScenarioError, ValueError)
