"""The scenario file's ``[reference]`` table (analysis.campaign.scenarios, MODEL.md S18)."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from indindo.analysis.campaign.scenarios import (REFERENCE_KEYS, ScenarioError, load_reference,
                                                 parse_reference, parse_scenarios, path_keys,
                                                 toml_value)
from indindo.blocks import paths, references
from indindo.blocks.parameters import START_OPTIONS, Lissajous

CASE = '[[case]]\nname = "c"\n'
positive = st.floats(min_value=1e-3, max_value=1e3, allow_nan=False)
real = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False)


def _table(text: str) -> dict:
    import tomllib

    return tomllib.loads(text)


@given(half_length=positive, half_width=positive, peak_speed=positive, altitude=real,
       center=st.tuples(real, real), start=st.sampled_from(START_OPTIONS),
       ramp_time=positive)
@settings(max_examples=60, deadline=None)
def test_a_figure8_table_round_trips(half_length, half_width, peak_speed, altitude, center,
                                     start, ramp_time):
    path = paths.FigureEight(half_length, half_width, peak_speed, altitude, center)
    text = "\n".join(['path = "figure8"', f"half_length = {toml_value(half_length)}",
                      f"half_width = {toml_value(half_width)}",
                      f"peak_speed = {toml_value(peak_speed)}",
                      f"altitude = {toml_value(altitude)}", f"center = {toml_value(center)}",
                      f"start = {toml_value(start)}", f"ramp_time = {toml_value(ramp_time)}"])
    assert parse_reference(_table(text)) == dict(reference=path, start=start,
                                                 ramp_time=ramp_time)


@given(points=st.lists(st.tuples(real, real, real), min_size=1, max_size=6),
       dwell=st.floats(min_value=0.0, max_value=10.0), move=positive)
@settings(max_examples=60, deadline=None)
def test_a_min_jerk_table_round_trips(points, dwell, move):
    text = (f'path = "min_jerk_steps"\nwaypoints = {toml_value(points)}\n'
            f"dwell_time = {toml_value(dwell)}\nmove_time = {toml_value(move)}")
    expected = paths.MinJerkSteps(tuple(points), dwell, move)
    assert parse_reference(_table(text))["reference"] == expected


@given(k=positive, amplitude=real)
@settings(max_examples=40, deadline=None)
def test_a_scaled_lissajous_takes_the_lissajous_keys(k, amplitude):
    text = f'path = "lissajous_scaled"\nspeed_factor = {toml_value(k)}\n' \
           f"amplitude_x = {toml_value(amplitude)}"
    expected = paths.ScaledLissajous(Lissajous(amplitude_x=amplitude), k)
    assert parse_reference(_table(text))["reference"] == expected


@pytest.mark.parametrize("key", references.keys())
def test_a_path_alone_takes_its_defaults(key):
    assert parse_reference({"path": key}) == {"reference": references.get(key).kind()}


def test_an_empty_table_is_the_papers_lissajous():
    assert parse_reference({}) == {"reference": Lissajous()}


@pytest.mark.parametrize("key", references.keys())
def test_every_key_of_a_path_is_a_field(key):
    assert not set(path_keys(references.get(key).kind)) & set(REFERENCE_KEYS)


@given(value=st.one_of(st.text(max_size=8), st.booleans(), st.integers(), st.none()))
@settings(max_examples=60, deadline=None)
def test_a_bad_path_is_one_line_naming_the_key(value):
    if value in references.keys():
        return
    table = {"path": value} if value is not None else {"path": []}
    with pytest.raises(ScenarioError, match=r"key 'reference\.path': expected one of ") as err:
        parse_reference(table)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("table, message", [
    ({"path": "figure8", "peak_speed": -1.0},
     "<string> [reference]: FigureEight.peak_speed must be positive, got -1.0"),
    ({"path": "figure8", "peak_speed": True},
     "<string> [reference] key 'reference.peak_speed': expected a finite real number, got true"),
    ({"path": "hover", "position": [1, 2]},
     "<string> [reference] key 'reference.position': expected 3 finite real numbers, "
     "got [1, 2]"),
    ({"path": "min_jerk_steps", "waypoints": []},
     "<string> [reference] key 'reference.waypoints': expected a non-empty array of "
     "3-vectors, got []"),
    ({"path": "hover", "peak_speed": 1.0},
     "<string> [reference] key 'reference.peak_speed': unknown key (allowed: path, start, "
     "ramp_time, position), got 1.0"),
    ({"start": "on-path"},
     """<string> [reference] key 'reference.start': expected one of "on_path", "paper", """
     """"ramp_in", got "on-path\""""),
    ({"ramp_time": 0.0},
     "<string> [reference] key 'reference.ramp_time': expected a finite real number > 0, "
     "got 0.0"),
    ("figure8", '<string> [reference]: expected a table, got "figure8"'),
])
def test_a_bad_reference_table_is_one_line(table, message):
    with pytest.raises(ScenarioError) as err:
        parse_reference(table)
    assert str(err.value) == message


def test_the_cases_of_a_file_with_a_reference_table_are_its_cases():
    cases = parse_scenarios(CASE + '[reference]\npath = "hover"\n')
    assert [c.name for c in cases] == ["c"]


def test_a_bad_reference_table_fails_the_whole_file():
    with pytest.raises(ScenarioError, match="reference.path"):
        parse_scenarios(CASE + '[reference]\npath = "spiral"\n')


def test_a_file_reference_is_loaded(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(CASE + '[reference]\npath = "figure8"\npeak_speed = 0.5\nstart = "ramp_in"\n'
                 "ramp_time = 1.5\n")
    assert load_reference(f) == dict(reference=paths.FigureEight(peak_speed=0.5),
                                     start="ramp_in", ramp_time=1.5)


def test_a_file_without_a_reference_changes_nothing(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(CASE)
    assert load_reference(f) == {}


def test_ramp_time_bound_is_open_at_zero():
    assert parse_reference({"ramp_time": math.ulp(0.0)})["ramp_time"] > 0
