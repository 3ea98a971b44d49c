"""Scenario files (MODEL.md S13): user cases as ``[[case]]`` tables in TOML, strict keys.

Example::

    [[case]]
    name = "gusty_light"          # required, unique
    mass_variation = -0.1
    inertia_variation = 0.05
    wind = "strong_gusty"         # a named wind, or an inline table:
    # wind = { mean = [1,0,0], cov = [[0.1,0,0],[0,0.1,0],[0,0,0.1]], drag = 2.0,
    #          process = "ou", tau = 0.5 }
    # or Dryden turbulence (MODEL.md S16):
    # wind = { process = "dryden", altitude = 10.0, intensity = "light", drag = 2.0 }
    sensor = "high_quality"       # a named quality, or an inline table:
    # sensor = { bias_acc = 0.01, var_acc = 0.001, bias_gyro = 0.001, var_gyro = 0.001 }
    reps = 20
    seed = 7

Keys and their bounds (the same as the dataclasses of ``blocks/parameters.py``; a real
number is a TOML integer or float, never a boolean, and finite: an integer beyond the
float range is not):

- ``name``: required, a non-empty printable string, unique in the file;
- ``mass_variation``, ``inertia_variation``: a real number with ``-1 < value <= 10``
  (default 0);
- ``wind``: a named wind (MODEL.md S4) or a table of
  ``mean``: exactly 3 real numbers (default ``[0, 0, 0]``);
  ``cov``: a symmetric positive semi-definite 3x3 matrix of real numbers (default 0);
  ``drag``: a real number ``>= 0`` (default 0), and ``> 0`` when ``mean`` or ``cov`` is
  non-zero, since the wind would otherwise exert no force;
  ``process``: ``"ou"``, ``"white"``, ``"constant"`` or ``"dryden"`` (default ``"ou"``);
  ``tau``: a real number ``> 0`` (default 0.5);
  with ``process = "dryden"`` (``blocks.dryden.DrydenTurbulence``, MODEL.md S16) the
  table takes, instead of ``cov`` and ``tau``: ``altitude`` [m], a real number ``> 0``
  and at most 304.8 (1000 ft; default 3.048); ``intensity``: ``"light"``,
  ``"moderate"`` or ``"severe"`` (default ``"light"``); ``wind_speed_20ft`` [m/s], a real
  number ``>= 0`` that overrides the level; ``airspeed`` [m/s], ``> 0``;
  ``airspeed_floor`` [m/s], ``> 0`` (default 1); ``direction_deg`` (default 0);
  ``add_mean_wind``: a boolean (default true); ``drag`` must be ``> 0``; ``mean`` is
  added to the log-profile mean wind;
- ``sensor``: a named quality (MODEL.md S5) or a table of ``bias_acc``, ``bias_gyro``
  (real numbers) and ``var_acc``, ``var_gyro`` (real numbers ``>= 0``), each default 0;
- ``reps``: an integer (not a float, not a boolean) from 1 to 100000 (default 20);
- ``seed``: an integer from 0 to ``2**63 - 1`` (default: the campaign's seed).

A file may also hold one ``[reference]`` table (MODEL.md S18): the reference path every
case flies and how the runs start::

    [reference]
    path = "figure8"              # a registered path (blocks.references), default lissajous
    peak_speed = 1.0              # the path's parameters, by their field names
    start = "on_path"             # "paper" (default), "on_path" or "ramp_in"
    ramp_time = 2.0               # [s], with start = "ramp_in" (default 2)

The keys of a path are its dataclass's fields (``blocks.paths``; ``lissajous_scaled``
takes those of ``Lissajous`` beside ``speed_factor``): a real number where the field
is a number, an array of n real numbers where it is an n-vector, an array of 3-vectors
for ``waypoints``; omitted keys keep the path's defaults. The command line's
``--reference-path`` cannot be given with a file's ``[reference]`` table.

Every bad input raises a one-line :class:`ScenarioError` (a ``ValueError``) naming the
case (by name, or by position ``#n`` while it has no valid name), the key and the value
as TOML writes it, before any work starts, e.g.
``case 'gusty' key 'wind.mean': expected 3 finite real numbers, got [1, true, 0]``.
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import re
import tomllib
from pathlib import Path

import numpy as np

from indindo.blocks.dryden import FOOT, INTENSITY_W20_KT, MAX_ALTITUDE_FT, DrydenTurbulence
from indindo.blocks import references
from indindo.blocks.parameters import (MAX_REPS, MAX_VARIATION, SEED_LIMIT, SENSOR_QUALITIES,
                                       START_OPTIONS, WIND_MODELS, WIND_PROCESSES, Case,
                                       Lissajous, SensorQuality, WindModel, as_mat3, as_vec3,
                                       is_integer, is_psd, is_real)

__all__ = ["CASE_KEYS", "DRYDEN_WIND_KEYS", "SENSOR_KEYS", "WIND_KEYS", "ScenarioError",
           "REFERENCE_KEYS", "load_reference", "load_scenarios", "parse_case", "parse_document",
           "parse_dryden_wind", "parse_reference", "parse_scenarios", "parse_sensor",
           "parse_wind", "path_keys", "toml_value"]

CASE_KEYS = ("name", "mass_variation", "inertia_variation", "wind", "sensor", "reps", "seed")
WIND_KEYS = ("mean", "cov", "drag", "process", "tau")
#: keys of a ``process = "dryden"`` wind table (instead of ``cov`` and ``tau``)
DRYDEN_WIND_KEYS = ("mean", "drag", "process", "altitude", "intensity", "wind_speed_20ft",
                    "airspeed", "airspeed_floor", "direction_deg", "add_mean_wind")
SENSOR_KEYS = ("bias_acc", "var_acc", "bias_gyro", "var_gyro")
#: keys of the ``[reference]`` table beside the path's own (``path_keys``)
REFERENCE_KEYS = ("path", "start", "ramp_time")

_NOT_GIVEN = object()
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f",
            "\r": "\\r"}


class ScenarioError(ValueError):
    """A scenario file is invalid; the one-line message names the case, the key and the value."""


# --------------------------------------------------------------------------- messages
def _toml_string(text: str) -> str:
    """A TOML basic string; anything not printable is escaped, so it stays on one line."""
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ch.isprintable():
            out.append(ch)
        else:
            out.append(f"\\u{ord(ch):04X}" if ord(ch) <= 0xFFFF else f"\\U{ord(ch):08X}")
    return '"' + "".join(out) + '"'


def toml_value(value) -> str:
    """``value`` written as a TOML value on one line (how a scenario file would spell it).

    Booleans are ``true``/``false``, floats ``inf``/``nan`` where non-finite, strings
    quoted with escapes, dates and times in ISO 8601, arrays ``[...]`` and tables
    ``{ key = value }``. For every value a TOML document can hold,
    ``tomllib.loads("x = " + toml_value(v))["x"] == v`` (NaN aside).
    """
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if is_integer(value):
        try:
            return str(int(value))
        except ValueError:  # beyond sys.get_int_max_str_digits()
            return f"<an integer of about {int(int(value).bit_length() * math.log10(2))} digits>"
    if is_real(value):
        value = float(value)
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, (datetime.date, datetime.time)):  # datetime is a date
        return value.isoformat()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = (f"{k if _BARE_KEY.fullmatch(str(k)) else _toml_string(str(k))} = "
                 f"{toml_value(v)}" for k, v in value.items())
        return "{ " + ", ".join(items) + " }"
    return " ".join(repr(value).splitlines())


def _error(where: str, key: str, problem: str, value=_NOT_GIVEN, *,
           error: type[ValueError] = ScenarioError) -> ValueError:
    """``<where> key '<key>': <problem>, got <value>``, on one line, as ``error`` (the
    sweep files share these checks with their own error class)."""
    got = "not given" if value is _NOT_GIVEN else f"got {toml_value(value)}"
    return error(f"{where} key {key!r}: {problem}, {got}")


# --------------------------------------------------------------------------- values
def _real(where: str, key: str, value, *, low: float | None = None, high: float | None = None,
          low_open: bool = False, error: type[ValueError] = ScenarioError) -> float:
    """A finite real number (not a boolean) in the given bounds."""
    bounds = []
    if low is not None:
        bounds.append(f"{'>' if low_open else '>='} {low:g}")
    if high is not None:
        bounds.append(f"<= {high:g}")
    problem = "expected a finite real number" + (" " + " and ".join(bounds) if bounds else "")
    if not is_real(value):
        raise _error(where, key, problem, value, error=error)
    try:
        number = float(value)
    except OverflowError:  # an integer beyond the float range
        raise _error(where, key, problem, value, error=error) from None
    if not math.isfinite(number):
        raise _error(where, key, problem, value, error=error)
    if low is not None and (number <= low if low_open else number < low):
        raise _error(where, key, problem, value, error=error)
    if high is not None and number > high:
        raise _error(where, key, problem, value, error=error)
    return number


def _integer(where: str, key: str, value, low: int, high: int, *,
             error: type[ValueError] = ScenarioError) -> int:
    """An integer (not a float, not a boolean) in ``[low, high]``."""
    if not is_integer(value) or not low <= value <= high:
        high_text = "2**63 - 1" if high == SEED_LIMIT - 1 else str(high)
        raise _error(where, key, f"expected an integer from {low} to {high_text}", value,
                     error=error)
    return int(value)


def _finite_reals(value, n: int) -> list[float] | None:
    """``value`` as n finite floats when it is an array of n real numbers, else None."""
    if not isinstance(value, (list, tuple)) or len(value) != n:
        return None
    if not all(is_real(v) for v in value):
        return None
    try:
        numbers = [float(v) for v in value]
    except OverflowError:
        return None
    return numbers if all(math.isfinite(v) for v in numbers) else None


def _vector(where: str, key: str, value) -> np.ndarray:
    """Exactly 3 finite real numbers."""
    numbers = _finite_reals(value, 3)
    if numbers is None:
        raise _error(where, key, "expected 3 finite real numbers", value)
    return np.array(numbers)


def _covariance(where: str, key: str, value) -> np.ndarray:
    """A symmetric positive semi-definite 3x3 matrix of finite real numbers."""
    rows = [_finite_reals(row, 3) for row in value] \
        if isinstance(value, (list, tuple)) and len(value) == 3 else None
    if rows is None or any(row is None for row in rows):
        raise _error(where, key, "expected a 3x3 matrix of finite real numbers "
                                 "(3 arrays of 3)", value)
    cov = np.array(rows)
    if not np.allclose(cov, cov.T, rtol=0.0, atol=1e-12):
        raise _error(where, key, "expected a symmetric matrix", value)
    if not is_psd(cov):
        raise _error(where, key, "expected a positive semi-definite matrix", value)
    return cov


def _choice(where: str, key: str, value, options, *, table: bool = False) -> str:
    """One of ``options`` (strings)."""
    if not isinstance(value, str) or value not in options:
        names = ", ".join(_toml_string(o) for o in sorted(options))
        raise _error(where, key, f"expected {'a table or ' if table else ''}one of {names}",
                     value)
    return value


def _unknown(where: str, table: dict, allowed, prefix: str = "") -> None:
    """The first key of ``table`` (in file order) that is not allowed, as an error."""
    for key, value in table.items():
        if key not in allowed:
            raise _error(where, f"{prefix}{key}", f"unknown key (allowed: {', '.join(allowed)})",
                         value)


# --------------------------------------------------------------------------- tables
def parse_wind(where: str, value, name: str) -> WindModel:
    """A named wind (Table II) or an inline ``{mean, cov, drag, process, tau}`` table."""
    if not isinstance(value, dict):
        return WIND_MODELS[_choice(where, "wind", value, WIND_MODELS, table=True)]
    if value.get("process") == "dryden":
        return parse_dryden_wind(where, value, name)
    _unknown(where, value, WIND_KEYS, "wind.")
    mean = _vector(where, "wind.mean", value.get("mean", [0.0, 0.0, 0.0]))
    cov = _covariance(where, "wind.cov", value.get("cov", [[0.0] * 3] * 3))
    drag = _real(where, "wind.drag", value.get("drag", 0.0), low=0.0)
    process = _choice(where, "wind.process", value.get("process", "ou"), WIND_PROCESSES)
    tau = _real(where, "wind.tau", value.get("tau", 0.5), low=0.0, low_open=True)
    if drag == 0.0 and (np.any(mean) or np.any(cov)):
        raise _error(where, "wind.drag", "expected > 0 when wind.mean or wind.cov is non-zero "
                                         "(the wind would exert no force)",
                     value.get("drag", _NOT_GIVEN))
    return _build(where, WindModel, name=name, mean=as_vec3(mean), covariance=as_mat3(cov),
                  drag=drag, process=process, correlation_time=tau)


def parse_dryden_wind(where: str, value: dict, name: str) -> WindModel:
    """A ``{process = "dryden", altitude, intensity, ...}`` wind table (S16)."""
    _unknown(where, value, DRYDEN_WIND_KEYS, "wind.")
    mean = _vector(where, "wind.mean", value.get("mean", [0.0, 0.0, 0.0]))
    if "drag" not in value:
        raise _error(where, "wind.drag", "required > 0 for process \"dryden\" (the wind "
                                         "would exert no force)")
    drag = _real(where, "wind.drag", value["drag"], low=0.0, low_open=True)
    fields = dict(
        altitude=_real(where, "wind.altitude", value.get("altitude", 10.0 * FOOT), low=0.0,
                       low_open=True, high=MAX_ALTITUDE_FT * FOOT),
        intensity=_choice(where, "wind.intensity", value.get("intensity", "light"),
                          INTENSITY_W20_KT),
        airspeed_floor=_real(where, "wind.airspeed_floor", value.get("airspeed_floor", 1.0),
                             low=0.0, low_open=True),
        direction_deg=_real(where, "wind.direction_deg", value.get("direction_deg", 0.0)),
    )
    if "wind_speed_20ft" in value:
        fields["wind_speed_20ft"] = _real(where, "wind.wind_speed_20ft",
                                          value["wind_speed_20ft"], low=0.0)
    if "airspeed" in value:
        fields["airspeed"] = _real(where, "wind.airspeed", value["airspeed"], low=0.0,
                                   low_open=True)
    if "add_mean_wind" in value:
        flag = value["add_mean_wind"]
        if not isinstance(flag, bool):
            raise _error(where, "wind.add_mean_wind", "expected true or false", flag)
        fields["add_mean_wind"] = flag
    turbulence = _build(where, DrydenTurbulence, **fields)
    return _build(where, WindModel, name=name, mean=as_vec3(mean), drag=drag,
                  process="dryden", turbulence=turbulence)


def parse_sensor(where: str, value, name: str) -> SensorQuality:
    """A named quality (Table III) or an inline ``{bias_acc, var_acc, bias_gyro, var_gyro}``."""
    if not isinstance(value, dict):
        return SENSOR_QUALITIES[_choice(where, "sensor", value, SENSOR_QUALITIES, table=True)]
    _unknown(where, value, SENSOR_KEYS, "sensor.")
    fields = {key: _real(where, f"sensor.{key}", value.get(key, 0.0),
                         low=0.0 if key.startswith("var") else None)
              for key in SENSOR_KEYS}
    return _build(where, SensorQuality, name=name, **fields)


def _build(where: str, kind, **fields):
    """``kind(**fields)``; the dataclass's own check backs up the parser's."""
    try:
        return kind(**fields)
    except ValueError as exc:
        raise ScenarioError(f"{where}: {' '.join(str(exc).splitlines())}") from None


def _name(where: str, table: dict) -> str:
    if "name" not in table:
        raise _error(where, "name", "required (a non-empty printable string)")
    name = table["name"]
    if not isinstance(name, str) or not name.strip() or not name.isprintable():
        raise _error(where, "name", "expected a non-empty printable string", name)
    return name


def parse_case(table: dict, position: int) -> Case:
    """One ``[[case]]`` table (``position`` from 0); omitted keys take the S11 defaults."""
    where = f"case #{position + 1}"
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: expected a [[case]] table, got {toml_value(table)}")
    name = _name(where, table)
    where = f"case {name!r}"
    _unknown(where, table, CASE_KEYS)
    kwargs = dict(
        name=name,
        mass_variation=_real(where, "mass_variation", table.get("mass_variation", 0.0),
                             low=-1.0, low_open=True, high=MAX_VARIATION),
        inertia_variation=_real(where, "inertia_variation", table.get("inertia_variation", 0.0),
                                low=-1.0, low_open=True, high=MAX_VARIATION),
        wind=parse_wind(where, table.get("wind", "no_wind"), f"{name}.wind"),
        sensor=parse_sensor(where, table.get("sensor", "ideal"), f"{name}.sensor"),
        reps=_integer(where, "reps", table.get("reps", 20), 1, MAX_REPS),
    )
    if "seed" in table:
        kwargs["seed"] = _integer(where, "seed", table["seed"], 0, SEED_LIMIT - 1)
    return _build(where, Case, **kwargs)


# ----------------------------------------------------------------- the reference (S18)
def path_keys(kind: type) -> dict[str, tuple[str | None, str, object]]:
    """The ``[reference]`` keys of a path kind: ``key -> (nested field or None, field,
    default)``; a ``Lissajous`` field (``ScaledLissajous.shape``) gives its own fields."""
    out: dict[str, tuple[str | None, str, object]] = {}
    default = kind()
    for f in dataclasses.fields(kind):
        value = getattr(default, f.name)
        if isinstance(value, Lissajous):
            for g in dataclasses.fields(Lissajous):
                out[g.name] = (f.name, g.name, getattr(value, g.name))
        else:
            out[f.name] = (None, f.name, value)
    return out


def _path_value(where: str, key: str, value, default):
    """``value`` shaped as the field's ``default``: a real number, an n-vector, or a
    non-empty array of 3-vectors."""
    if is_real(default):
        return _real(where, key, value)
    if default and all(isinstance(v, (tuple, list)) for v in default):
        if not isinstance(value, list) or not value:
            raise _error(where, key, "expected a non-empty array of 3-vectors", value)
        points = [_finite_reals(v, 3) for v in value]
        if any(p is None for p in points):
            raise _error(where, key, "expected an array of 3 finite real numbers each", value)
        return tuple(tuple(p) for p in points)
    reals = _finite_reals(value, len(default))
    if reals is None:
        raise _error(where, key, f"expected {len(default)} finite real numbers", value)
    return tuple(reals)


def parse_reference(table, *, source: str = "<string>") -> dict:
    """The ``[reference]`` table as ``Settings`` changes: ``reference`` (the path), and
    ``start`` / ``ramp_time`` when given."""
    where = f"{source} [reference]"
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: expected a table, got {toml_value(table)}")
    key = _choice(where, "reference.path", table.get("path", references.DEFAULT_REFERENCE),
                  references.keys())
    kind = references.get(key).kind
    keys = path_keys(kind)
    _unknown(where, table, REFERENCE_KEYS + tuple(keys), "reference.")
    fields: dict = {}
    nested: dict[str, dict] = {}
    for name, (outer, inner, default) in keys.items():
        if name not in table:
            continue
        value = _path_value(where, f"reference.{name}", table[name], default)
        if outer is None:
            fields[inner] = value
        else:
            nested.setdefault(outer, {})[inner] = value
    for outer, inner in nested.items():
        fields[outer] = _build(where, Lissajous, **inner)
    changes: dict = {"reference": _build(where, kind, **fields)}
    if "start" in table:
        changes["start"] = _choice(where, "reference.start", table["start"], START_OPTIONS)
    if "ramp_time" in table:
        changes["ramp_time"] = _real(where, "reference.ramp_time", table["ramp_time"],
                                     low=0.0, low_open=True)
    return changes


def _document_reference(data: dict, source: str) -> dict:
    return parse_reference(data["reference"], source=source) if "reference" in data else {}


def parse_document(data: dict, *, source: str = "<string>") -> list[Case]:
    """Cases from a parsed scenario document (the dict ``tomllib`` returns); its
    ``[reference]`` table is checked too (``parse_reference``)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: expected a TOML document, got {toml_value(data)}")
    for key, value in data.items():
        if key not in ("case", "reference"):
            raise _error(source, key, "unknown top-level key (expected only [[case]] tables)",
                         value)
    _document_reference(data, source)
    if "case" not in data:
        raise _error(source, "case", "expected an array of [[case]] tables (at least one)")
    tables = data["case"]
    if not isinstance(tables, list) or not tables:
        raise _error(source, "case", "expected an array of [[case]] tables (at least one)", tables)
    cases = [parse_case(t, i) for i, t in enumerate(tables)]
    first: dict[str, int] = {}
    for i, c in enumerate(cases):
        if c.name in first:
            raise _error(f"case #{i + 1}", "name",
                         f"expected a unique name, not that of case #{first[c.name] + 1}",
                         c.name)
        first[c.name] = i
    return cases


def parse_scenarios(text: str, *, source: str = "<string>") -> list[Case]:
    """Cases from the text of a scenario file."""
    try:
        data = tomllib.loads(text)
    except (ValueError, RecursionError) as exc:  # TOMLDecodeError is a ValueError
        reason = "nested too deeply" if isinstance(exc, RecursionError) else \
            " ".join(str(exc).splitlines())
        raise ScenarioError(f"{source}: not valid TOML: {reason}") from None
    return parse_document(data, source=source)


def load_scenarios(path: str | Path) -> list[Case]:
    """Cases from a scenario file (S13). The case index of each is its position."""
    return parse_scenarios(_read(path), source=str(path))


def load_reference(path: str | Path) -> dict:
    """The ``Settings`` changes of a scenario file's ``[reference]`` table ({} without
    one; ``parse_reference``), the file checked whole as ``load_scenarios`` does."""
    text = _read(path)
    parse_scenarios(text, source=str(path))
    return _document_reference(tomllib.loads(text), str(path))


def _read(path: str | Path) -> str:
    """The text of a scenario file; one line naming it when it cannot be read."""
    path = Path(path)
    if not path.exists():
        raise ScenarioError(f"scenario file {str(path)!r} does not exist")
    if not path.is_file():
        raise ScenarioError(f"scenario file {str(path)!r} is not a file")
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as exc:
        raise ScenarioError(f"scenario file {str(path)!r} cannot be read: "
                            f"{exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"scenario file {str(path)!r} is not UTF-8 text "
                            f"(byte {exc.start}: {exc.reason})") from None
    return text
