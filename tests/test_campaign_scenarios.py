"""Scenario files (MODEL.md S13): strict keys, bounds, one-line errors naming case, key, value."""

import datetime
import math
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from indindo.analysis.campaign.scenarios import (CASE_KEYS, SENSOR_KEYS, WIND_KEYS, ScenarioError,
                                                 load_scenarios, parse_document, parse_scenarios,
                                                 toml_value)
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


def _message(text: str) -> str:
    with pytest.raises(ScenarioError) as info:
        parse_scenarios(text)
    return str(info.value)


# ------------------------------------------------------------------ good files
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


@pytest.mark.parametrize("body", ["mass_variation = 10", "inertia_variation = -0.999",
                                  "reps = 100000", "seed = 9223372036854775807", "seed = 0",
                                  "wind = { mean = [0, 0, 0] }"])
def test_value_at_a_bound_is_accepted(body):
    assert len(parse_scenarios(_one(body))) == 1


def test_constant_wind_with_covariance_is_stochastic():
    # one draw per realisation (MODEL.md S4), so the case runs its realisations
    body = 'wind = { mean = [1,0,0], cov = [[1,0,0],[0,1,0],[0,0,1]], drag = 2, ' \
           'process = "constant" }\nreps = 4'
    assert parse_scenarios(_one(body))[0].n_realisations == 4


# ------------------------------------------------------------------ bad files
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
    with pytest.raises(ScenarioError, match=f"^case 'c' key '{key}': "):
        parse_scenarios(_one(body))


@pytest.mark.parametrize("body, message", [
    ("wind = { mean = [1, true, 0], drag = 2 }",
     "case 'c' key 'wind.mean': expected 3 finite real numbers, got [1, true, 0]"),
    ("wind = { mean = { x = 1 }, drag = 2 }",
     "case 'c' key 'wind.mean': expected 3 finite real numbers, got { x = 1 }"),
    ("wind = { mean = 1979-05-27, drag = 2 }",
     "case 'c' key 'wind.mean': expected 3 finite real numbers, got 1979-05-27"),
    ("wind = { mean = [1, 2], drag = 2 }",
     "case 'c' key 'wind.mean': expected 3 finite real numbers, got [1, 2]"),
    ('wind = { mean = ["1", "2", "3"], drag = 2 }',
     """case 'c' key 'wind.mean': expected 3 finite real numbers, got ["1", "2", "3"]"""),
    ("wind = { mean = [1e999, 0, 0], drag = 2 }",
     "case 'c' key 'wind.mean': expected 3 finite real numbers, got [inf, 0, 0]"),
    ("wind = { cov = [[1, 0, 0], [0, 1, 0], 1979-05-27T07:32:00], drag = 2 }",
     "case 'c' key 'wind.cov': expected a 3x3 matrix of finite real numbers (3 arrays of 3), "
     "got [[1, 0, 0], [0, 1, 0], 1979-05-27T07:32:00]"),
    ('mass_variation = "abc"',
     """case 'c' key 'mass_variation': expected a finite real number > -1 and <= 10, """
     """got "abc\""""),
    ("mass_variation = 1e308",
     "case 'c' key 'mass_variation': expected a finite real number > -1 and <= 10, got 1e+308"),
    (f"inertia_variation = {10 ** 340}",
     "case 'c' key 'inertia_variation': expected a finite real number > -1 and <= 10, "
     f"got {10 ** 340}"),
    ("mass_variation = true",
     "case 'c' key 'mass_variation': expected a finite real number > -1 and <= 10, got true"),
    ("reps = 1000000000000",
     "case 'c' key 'reps': expected an integer from 1 to 100000, got 1000000000000"),
    ("reps = 2.0", "case 'c' key 'reps': expected an integer from 1 to 100000, got 2.0"),
    ("reps = true", "case 'c' key 'reps': expected an integer from 1 to 100000, got true"),
    ("seed = 9223372036854775808",
     "case 'c' key 'seed': expected an integer from 0 to 2**63 - 1, got 9223372036854775808"),
    ("wind = { mean = [1, 0, 0] }",
     "case 'c' key 'wind.drag': expected > 0 when wind.mean or wind.cov is non-zero "
     "(the wind would exert no force), not given"),
    ("wind = { cov = [[1, 0, 0], [0, 0, 0], [0, 0, 0]], drag = 0 }",
     "case 'c' key 'wind.drag': expected > 0 when wind.mean or wind.cov is non-zero "
     "(the wind would exert no force), got 0"),
    ('wind = { process = "karman" }',
     """case 'c' key 'wind.process': expected one of "constant", "dryden", "ou", "white", """
     """got "karman\""""),
    ("sensor = [1, 2]",
     """case 'c' key 'sensor': expected a table or one of "high_quality", "ideal", """
     """"low_quality", got [1, 2]"""),
    ('"a\\nb" = 1', """case 'c' key 'a\\nb': unknown key (allowed: name, mass_variation, """
                    """inertia_variation, wind, sensor, reps, seed), got 1"""),
])
def test_error_names_case_key_and_value(body, message):
    assert _message(_one(body)) == message


def test_missing_name_is_an_error():
    assert _message("[[case]]\nreps = 2\n") == \
        "case #1 key 'name': required (a non-empty printable string), not given"


@pytest.mark.parametrize("name", ['""', '" "', '"a\\u0007"', "3", "[1]"])
def test_bad_name_is_an_error_naming_the_case_position(name):
    with pytest.raises(ScenarioError, match=r"^case #1 key 'name': expected a non-empty "):
        parse_scenarios(f"[[case]]\nname = {name}\n")


def test_duplicate_names_are_an_error():
    assert _message(_one("") + _one("")) == \
        """case #2 key 'name': expected a unique name, not that of case #1, got "c\""""


@pytest.mark.parametrize("text, message", [
    ("", "<string> key 'case': expected an array of [[case]] tables (at least one), not given"),
    ("case = []",
     "<string> key 'case': expected an array of [[case]] tables (at least one), got []"),
    ('[case]\nname = "c"', "<string> key 'case': expected an array of [[case]] tables "
                           """(at least one), got { name = "c" }"""),
    ("x = 1\n" + _one(""), "<string> key 'x': unknown top-level key (expected only [[case]] "
                           "tables), got 1"),
    ("case = [3]", "case #1: expected a [[case]] table, got 3"),
])
def test_bad_document_is_an_error_naming_the_key(text, message):
    assert _message(text) == message


@pytest.mark.parametrize("text", ["x = " + "[" * 3000 + "]" * 3000,
                                  "x = " + "9" * 5000,
                                  '[[case]]\nname = "c\n"'])
def test_text_that_is_not_toml_is_a_one_line_error(text):
    message = _message(text)
    assert message.startswith("<string>: not valid TOML: ") and len(message.splitlines()) == 1


def test_integer_too_long_to_print_is_named():
    with pytest.raises(ScenarioError, match=r"^case 'c' key 'mass_variation': .*got <an integer"):
        parse_document({"case": [{"name": "c", "mass_variation": 10 ** 5000}]})


def test_missing_file_is_an_error(tmp_path):
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenarios(tmp_path / "nope.toml")


def test_directory_is_not_a_scenario_file(tmp_path):
    with pytest.raises(ScenarioError, match="is not a file"):
        load_scenarios(tmp_path)


def test_file_that_is_not_utf8_is_an_error(tmp_path):
    path = tmp_path / "cases.toml"
    path.write_bytes(b'[[case]]\nname = "\xff"\n')
    with pytest.raises(ScenarioError, match=r"is not UTF-8 text \(byte 17"):
        load_scenarios(path)


def test_scenario_error_is_a_value_error():
    assert issubclass(ScenarioError, ValueError)


# ------------------------------------------------------------------ property-based fuzz
# Values as tomllib yields them: booleans, integers of any size, floats with inf and
# nan, strings, dates and times, arrays of mixed types and tables, nested.
_TIMEZONES = st.builds(datetime.timezone,
                       st.integers(-1439, 1439).map(lambda m: datetime.timedelta(minutes=m)))
_KEYS = st.text(max_size=6)
_SCALARS = st.one_of(
    st.booleans(),
    st.integers(),
    st.integers(-(2 ** 70), 2 ** 70),
    st.sampled_from([0, 1, -1, 10, 11, 100_000, 100_001, 10 ** 12, 2 ** 63 - 1, 2 ** 63,
                     10 ** 400, -10 ** 400]),
    st.floats(),
    st.sampled_from([1e308, -1e308, 5e-324, -0.0, 0.5, -0.999, -1.0, 10.0, 10.000000001]),
    st.text(max_size=8),
    st.sampled_from(["ou", "white", "constant", "no_wind", "strong_gusty", "ideal",
                     "low_quality", "abc", "1.5", ""]),
    st.dates(),
    st.times(),
    st.datetimes(timezones=st.none() | _TIMEZONES),
)
_VALUES = st.recursive(_SCALARS, lambda inner: st.lists(inner, max_size=4)
                       | st.dictionaries(_KEYS, inner, max_size=3), max_leaves=10)
_NUMBERS = st.one_of(st.floats(-5, 5), st.integers(-5, 5), _SCALARS)
_VECTORS = st.lists(_NUMBERS, min_size=2, max_size=4) | st.lists(_NUMBERS, min_size=3,
                                                                 max_size=3)
_SYMMETRIC = st.builds(lambda a, b, c, d, e, f: [[a, d, e], [d, b, f], [e, f, c]],
                       *[st.floats(-3, 3) | st.integers(-3, 3)] * 6)
_MATRICES = st.one_of(_SYMMETRIC, st.lists(_VECTORS, min_size=2, max_size=4),
                      st.lists(st.lists(_NUMBERS, min_size=3, max_size=3), min_size=3,
                               max_size=3))
_ANY = st.one_of(_VALUES, _VECTORS, _MATRICES)

BASE = {"name": "gusty", "mass_variation": 0.1, "inertia_variation": -0.1,
        "wind": {"mean": [1.0, 0.5, 0.0], "cov": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]],
                 "drag": 2.0, "process": "ou", "tau": 0.5},
        "sensor": {"bias_acc": 0.01, "var_acc": 0.001, "bias_gyro": 0.0, "var_gyro": 0.0},
        "reps": 5, "seed": 3}
_PATHS = ([(k,) for k in CASE_KEYS] + [("wind", k) for k in WIND_KEYS]
          + [("sensor", k) for k in SENSOR_KEYS])
# values aimed at each kind of key: its own type near its bounds, and the wrong types
_EDGE_REALS = st.sampled_from([0, 0.0, -0.0, -1, -1.0, -0.999, 10, 10.0, 10.5, 11, 1e308,
                               -1e308, 5e-324, 10 ** 400, True, False, math.inf, math.nan])
_EDGE_INTEGERS = st.sampled_from([0, 1, -1, 100_000, 100_001, 10 ** 12, 2 ** 63 - 1, 2 ** 63,
                                  True, False, 2.0, 5.0, 1e308])
_TYPED = {
    "real": st.one_of(st.floats(), st.integers(), _EDGE_REALS),
    "integer": st.one_of(st.integers(), _EDGE_INTEGERS),
    "vector": _VECTORS,
    "matrix": _MATRICES,
    "string": st.one_of(st.text(max_size=8), _SCALARS),
    "wind": st.one_of(st.sampled_from(sorted(WIND_MODELS) + ["hurricane"]),
                      st.fixed_dictionaries({}, optional={k: _ANY for k in WIND_KEYS})),
    "sensor": st.one_of(st.sampled_from(["ideal", "low_quality", "bad"]),
                        st.fixed_dictionaries({}, optional={k: _ANY for k in SENSOR_KEYS})),
}
_KIND = {("name",): "string", ("mass_variation",): "real", ("inertia_variation",): "real",
         ("wind",): "wind", ("sensor",): "sensor", ("reps",): "integer", ("seed",): "integer",
         ("wind", "mean"): "vector", ("wind", "cov"): "matrix", ("wind", "drag"): "real",
         ("wind", "process"): "string", ("wind", "tau"): "real",
         **{("sensor", k): "real" for k in SENSOR_KEYS}}
_UNKNOWN = [("",), ("wind", ""), ("sensor", "")]  # an unknown key, drawn per example
FUZZ = settings(max_examples=300, derandomize=True, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])
#: per key of the one-key fuzz (19 keys): 2,850 examples in all
FUZZ_PER_KEY = settings(FUZZ, max_examples=150)


def _same(a, b) -> bool:
    """Equality of parsed TOML values, NaN equal to NaN and types compared too."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if type(a) is not type(b):
        return False
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


def _real(v, low=None, high=None, low_open=False) -> bool:
    """The bounds of MODEL.md S13 for a real number, written independently of the parser."""
    if type(v) not in (int, float):
        return False
    try:
        if not math.isfinite(float(v)):  # an integer beyond the float range is not finite
            return False
    except OverflowError:
        return False
    return ((low is None or (v > low if low_open else v >= low))
            and (high is None or v <= high))


def _reals(v, n) -> bool:
    return isinstance(v, list) and len(v) == n and all(_real(x) for x in v)


def _covariance(v) -> bool:
    if not (isinstance(v, list) and len(v) == 3 and all(_reals(r, 3) for r in v)):
        return False
    cov = np.array(v, dtype=float)
    scale = np.abs(cov).max()
    return bool(np.all(np.abs(cov - cov.T) <= 1e-12)) and (
        scale == 0 or np.linalg.eigvalsh(cov / scale).min() * scale >= -1e-12)


#: Whether a value is valid at a key of BASE (whose wind has drag 2 and a non-zero mean).
ORACLE = {
    ("name",): lambda v: isinstance(v, str) and bool(v.strip()) and v.isprintable(),
    ("mass_variation",): lambda v: _real(v, -1, 10, True),
    ("inertia_variation",): lambda v: _real(v, -1, 10, True),
    ("reps",): lambda v: type(v) is int and 1 <= v <= 100_000,
    ("seed",): lambda v: type(v) is int and 0 <= v < 2 ** 63,
    ("wind", "mean"): lambda v: _reals(v, 3),
    ("wind", "cov"): _covariance,
    ("wind", "drag"): lambda v: _real(v, 0, low_open=True),
    ("wind", "process"): lambda v: v in ("ou", "white", "constant"),
    ("wind", "tau"): lambda v: _real(v, 0, low_open=True),
    ("sensor", "bias_acc"): _real,
    ("sensor", "bias_gyro"): _real,
    ("sensor", "var_acc"): lambda v: _real(v, 0),
    ("sensor", "var_gyro"): lambda v: _real(v, 0),
    ("wind",): lambda v: isinstance(v, str) and v in WIND_MODELS,
    ("sensor",): lambda v: v in ("ideal", "high_quality", "low_quality"),
}


def _perturbed(path, value) -> dict:
    case = {k: dict(v) if isinstance(v, dict) else v for k, v in BASE.items()}
    table = case if len(path) == 1 else case[path[0]]
    table[path[-1]] = value
    return case


@FUZZ
@given(_ANY)
def test_fuzz_toml_value_reads_back_as_the_value(value):
    assert _same(tomllib.loads("x = " + toml_value(value))["x"], value)


def _values(path):
    if path in _UNKNOWN:  # a key name not allowed in that table, any value
        allowed = CASE_KEYS if len(path) == 1 else WIND_KEYS + SENSOR_KEYS
        return st.tuples(_KEYS.filter(lambda k: k not in allowed).map(
            lambda k: path[:-1] + (k,)), _ANY)
    return st.tuples(st.just(path), _TYPED[_KIND[path]] | _ANY)


@pytest.mark.parametrize("key", _PATHS + _UNKNOWN,
                         ids=lambda p: ".".join(p[:-1] + (p[-1] or "<unknown>",)))
@FUZZ_PER_KEY
@given(data=st.data())
def test_fuzz_one_bad_key_is_named_with_its_case_and_value(key, data):
    # one key of a valid case set to an arbitrary value, written as a TOML file: the file
    # parses exactly when the value is valid there, else one line names case, key and value
    path, value = data.draw(_values(key))
    text = "case = " + toml_value([_perturbed(path, value)])
    key = ".".join(path)
    where = "case #1" if path == ("name",) else "case 'gusty'"
    table_at_a_table_key = path in (("wind",), ("sensor",)) and isinstance(value, dict)
    try:
        parse_scenarios(text)
    except ScenarioError as exc:
        message = str(exc)
        assert len(message.splitlines()) == 1, message
        if table_at_a_table_key:   # the error is about one key inside the table
            assert message.startswith(f"{where} key '{key}."), message
        else:
            assert message.startswith(f"{where} key {key!r}: "), message
            assert message.endswith(f", got {toml_value(value)}"), message
        assert table_at_a_table_key or not ORACLE.get(path, lambda v: False)(value), message
    else:
        assert table_at_a_table_key or ORACLE.get(path, lambda v: False)(value), text


_PLAUSIBLE = st.one_of(
    _ANY,
    st.fixed_dictionaries({}, optional={k: _ANY for k in WIND_KEYS}),
    st.fixed_dictionaries({}, optional={k: _ANY for k in SENSOR_KEYS}),
)
_CASE_TABLES = st.one_of(
    st.dictionaries(st.sampled_from(CASE_KEYS) | _KEYS, _PLAUSIBLE, max_size=7),
    st.fixed_dictionaries({"name": st.sampled_from(["a", "b"])},
                          optional={k: _PLAUSIBLE for k in CASE_KEYS if k != "name"}),
    _ANY,
)
_DOCUMENTS = st.dictionaries(st.just("case") | _KEYS,
                             st.lists(_CASE_TABLES, max_size=3) | _ANY, max_size=2)


def _valid(case) -> bool:
    """A parsed case within every bound of MODEL.md S13, checked on the result."""
    mean, cov = np.array(case.wind.mean), np.array(case.wind.covariance)
    w, s = case.wind, case.sensor
    return all([
        -1 < case.mass_variation <= 10, -1 < case.inertia_variation <= 10,
        type(case.reps) is int and 1 <= case.reps <= 100_000,
        case.seed is None or (type(case.seed) is int and 0 <= case.seed < 2 ** 63),
        _covariance(cov.tolist()), bool(np.all(np.isfinite(mean))),
        math.isfinite(w.drag) and (w.drag > 0 or not (mean.any() or cov.any())),
        w.process in ("ou", "white", "constant"), 0 < w.correlation_time < math.inf,
        all(math.isfinite(x) for x in (s.bias_acc, s.bias_gyro, s.var_acc, s.var_gyro)),
        s.var_acc >= 0 and s.var_gyro >= 0,
    ])


@FUZZ
@given(_DOCUMENTS)
def test_fuzz_any_document_parses_to_valid_cases_or_one_line_naming_a_key(document):
    try:
        cases = parse_document(document)
    except ScenarioError as exc:
        message = str(exc)
        assert len(message.splitlines()) == 1, message
        assert (message.startswith(("case #", "case '", "case \"", "<string> key "))
                and (" key " in message or ": expected a [[case]] table" in message)), message
    else:
        assert all(_valid(c) for c in cases)


# ------------------------------------------------------------------ Dryden wind (S16)
def _dryden_case(wind: str) -> str:
    return f'[[case]]\nname = "turbulent"\nwind = {{ {wind} }}\n'


def test_dryden_wind_table_is_read():
    (case,) = parse_scenarios(_dryden_case(
        'process = "dryden", altitude = 20.0, intensity = "moderate", drag = 2.0'))
    t = case.wind.turbulence
    assert (case.wind.process, t.altitude, t.intensity, case.wind.drag) == \
        ("dryden", 20.0, "moderate", 2.0)


def test_dryden_wind_table_makes_a_stochastic_case():
    (case,) = parse_scenarios(_dryden_case('process = "dryden", drag = 2.0'))
    assert not case.is_deterministic


@pytest.mark.parametrize("body, key", [
    ('process = "dryden"', "wind.drag"),
    ('process = "dryden", drag = 2.0, tau = 0.5', "wind.tau"),
    ('process = "dryden", drag = 2.0, cov = [[1,0,0],[0,1,0],[0,0,1]]', "wind.cov"),
    ('process = "dryden", drag = 2.0, altitude = 400.0', "wind.altitude"),
    ('process = "dryden", drag = 2.0, intensity = "gale"', "wind.intensity"),
    ('process = "dryden", drag = 2.0, airspeed = 0', "wind.airspeed"),
    ('process = "dryden", drag = 2.0, add_mean_wind = 1', "wind.add_mean_wind"),
    ('process = "ou", drag = 2.0, altitude = 10.0', "wind.altitude"),
])
def test_bad_dryden_key_is_named_in_the_error(body, key):
    with pytest.raises(ScenarioError, match=rf"case 'turbulent' key '{key}'"):
        parse_scenarios(_dryden_case(body))
