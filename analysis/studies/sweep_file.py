"""Sweep files (MODEL.md S17): factors, a design and the campaign they vary, in strict TOML.

Example::

    [sweep]
    cases = ["light_model", "heavy_model"]   # paper case names (default: all six)
    reps = 10                                 # per stochastic case (default: the case's own)
    seed = 0                                  # the campaign seed (a case's own seed wins)
    controllers = ["indi", "ndi_ndo"]         # or "indi,ndi_ndo" (default: the paper pair)
    reference = "indi"                        # rms_dw_vs_<reference> (default indi)
    duration = 2.0                            # horizon T [s] (default: the Settings' 10 s)
    vehicle = "paper"                         # or "realistic" (the base vehicle, S16)
    design = "grid"                           # "grid" | "one_at_a_time" | "latin_hypercube"
    # samples = 40                            # latin_hypercube only: number of points
    # design_seed = 0                         # latin_hypercube only

    [[factor]]
    path = "observer.bandwidth_factor"        # what the factor sets
    name = "bandwidth"                        # its coordinate's name (default: the path)
    levels = [0.5, 1.0, 2.0]                  # grid and one_at_a_time
    # low = 0.5, high = 2.0                   # latin_hypercube: the range instead of levels

A factor's ``path`` is

- any field of ``Settings`` by its dotted path (``observer.force_bandwidth``,
  ``filters.translational_cutoff_hz``, ``options.center_of_pressure``,
  ``options.synchronize``, ``duration``, ``vehicle.latency.imu_samples``, ...); its levels
  have the field's type (a real number, an integer, a boolean, a string, or an array of
  as many real numbers as the field holds). ``vehicle.<key>`` is a registered vehicle
  option (``diagrams.vehicle_options``): one that may be off (``vehicle.rotor_limits``,
  ``vehicle.rotor_dynamics``) takes booleans (the option with its defaults, or off), and a
  field below it (``vehicle.rotor_limits.thrust_to_weight``) turns it on;
- ``vehicle``: the preset ``"paper"`` or ``"realistic"``;
- ``observer.bandwidth_factor``: ``lambda_F = k 2 pi f_c,t`` and ``lambda_tau = k 2 pi
  f_c,r`` from the point's filter cut-offs (``ObserverGains.matched_to`` is ``k = 1``);
- a case field, set on every case of the point: ``case.mass_variation``,
  ``case.inertia_variation`` (``-1 < value <= 10``), ``case.wind_scale`` (``>= 0``: the
  wind's mean times s and its covariance times s^2, so every standard deviation times s;
  a Dryden wind has its W20 times s, which scales its log-profile mean wind and its
  intensities), ``case.wind_correlation_time`` (``tau_w > 0``), ``case.sensor_scale``
  (``>= 0``: the IMU biases times s and the noise variances times s^2);
- ``controllers``: the controller set, each level an array of registered keys or a
  ``"a,b"`` string (the reference must be among every level).

No factor path may repeat or lie below another's. Every bad input raises a one-line
:class:`SweepError` (a ``ValueError``) naming the table, the key and the value as TOML
writes it, before any work starts, e.g.
``factor 'observer.force_bandwidth' key 'levels': expected distinct levels, got [1.0, 1.0]``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import re
import sys
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

from indindo.blocks.parameters import (CASES, DEFAULT_SETTINGS, MAX_REPS, MAX_VARIATION,
                                       PAPER_CASES, SEED_LIMIT, VEHICLE_PRESETS, Case, Settings,
                                       is_integer, is_real)
from indindo.diagrams import controllers as _builtin  # noqa: F401  (registers the laws)
from indindo.diagrams import registry, vehicle_options
from indindo.diagrams.controllers import PAPER_CONTROLLERS

from ..campaign.cases import DEFAULT_REFERENCE, CampaignCase, paper_cases
from ..campaign.scenarios import _error as _scenario_error
from ..campaign.scenarios import _integer as _scenario_integer
from ..campaign.scenarios import _real as _scenario_real
from ..campaign.scenarios import toml_value

__all__ = ["BANDWIDTH_FACTOR", "CASE_FACTORS", "DESIGNS", "FACTOR_KEYS", "RESERVED_NAMES",
           "SWEEP_KEYS", "Factor", "SweepError", "SweepSpec", "design_points", "parse_document",
           "parse_factor", "parse_sweep", "point_controllers", "point_label", "point_settings"]

SWEEP_KEYS = ("cases", "reps", "seed", "controllers", "reference", "duration", "vehicle",
              "design", "samples", "design_seed")
FACTOR_KEYS = ("path", "name", "levels", "low", "high")
DESIGNS = ("grid", "one_at_a_time", "latin_hypercube")
#: the derived factor of the observer bandwidth in units of 2 pi f_c
BANDWIDTH_FACTOR = "observer.bandwidth_factor"
#: case-field factors: (check of a level, bound as text)
CASE_FACTORS = ("case.mass_variation", "case.inertia_variation", "case.wind_scale",
                "case.wind_correlation_time", "case.sensor_scale")
#: the path of the vehicle preset; ``vehicle.<key>`` are the registered vehicle options
VEHICLE = "vehicle"
#: names the Dataset uses itself: no factor may be called so
RESERVED_NAMES = ("point", "case", "controller", "rep", "claim", "task")
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*")
_NOT_GIVEN = object()


class SweepError(ValueError):
    """A sweep file is invalid; the one-line message names the table, the key and the value."""


def _error(where: str, key: str, problem: str, value=_NOT_GIVEN) -> SweepError:
    """``<where> key '<key>': <problem>, got <value>``, on one line (as scenario files)."""
    if value is _NOT_GIVEN:
        return _scenario_error(where, key, problem, error=SweepError)
    return _scenario_error(where, key, problem, value, error=SweepError)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


# --------------------------------------------------------------------------- factors
@dataclass(frozen=True)
class Factor:
    """One factor: what it sets (``path``), its coordinate name and its levels or range.

    ``kind`` is how its levels are read: ``real``, ``integer``, ``bool``, ``string``,
    ``vector`` (``size`` real numbers), ``switch`` (an option on or off), ``preset``,
    ``controllers``.
    """

    path: str
    name: str
    kind: str
    levels: tuple = ()
    low: float | None = None
    high: float | None = None
    size: int = 0
    #: the value at the base point (None: each case's or the settings' own, "unset")
    default: Any = None


@dataclass(frozen=True)
class _Field:
    kind: str
    size: int
    default: Any
    apply: Callable[[Settings, Any], Settings]


def _option_class(owner, name: str):
    """The dataclass of an option that may be off (a field ``Kind | None``), else None."""
    hint = str({f.name: f.type for f in dataclasses.fields(owner)}[name])
    module = vars(sys.modules[type(owner).__module__])
    for word in re.findall(r"[A-Za-z_]\w*", hint) if "None" in hint else ():
        kind = module.get(word)
        if isinstance(kind, type) and dataclasses.is_dataclass(kind):
            return kind
    return None


def _settings_field(where: str, path: str, base: Settings) -> _Field:
    """The Settings field at ``path``: how its levels are read and how it is set.

    ``vehicle.<key>`` and the fields below it are the registered vehicle options
    (``diagrams.vehicle_options``); every other path is read from the dataclasses."""
    parts = path.split(".")
    if parts[0] == VEHICLE and len(parts) > 1:
        return _vehicle_field(where, parts, base)
    kind, size, default = _walk(where, parts, 0, base, False)
    return _Field(kind, size, default, _setter(parts))


def _walk(where: str, parts: list[str], start: int, obj: Any,
          off: bool) -> tuple[str, int, Any]:
    """(kind, size, default) of the field at ``parts[start:]`` below ``obj``; ``off``: the
    path runs through an option that is off in the base."""
    path = ".".join(parts)
    for depth in range(start, len(parts)):
        part = parts[depth]
        names = [f.name for f in dataclasses.fields(obj)]
        if part not in names:
            at = ".".join(parts[:depth]) or "Settings"
            raise _error(where, "path", f"unknown field {part!r} of {at} (fields: "
                                        f"{', '.join(names)})", path)
        value = getattr(obj, part)
        option = _option_class(obj, part)
        last = depth == len(parts) - 1
        if option is not None:
            if last:
                return "switch", 0, None if off else value is not None
            off = off or value is None
            obj = option() if value is None else value
            continue
        if dataclasses.is_dataclass(value):
            if last:
                _table_error(where, path, value)
            obj = value
            continue
        if not last:
            raise _error(where, "path", f"{'.'.join(parts[:depth + 1])} is a value, not a "
                                        f"table", path)
        kind, size = _value_kind(value, obj, part)
        return kind, size, None if off else _normal(kind, value)
    raise AssertionError(path)  # pragma: no cover


def _table_error(where: str, path: str, value) -> None:
    fields = ", ".join(f.name for f in dataclasses.fields(value))
    raise _error(where, "path", f"expected a field, not the table {path} (fields: {fields})",
                 path)


def _vehicle_field(where: str, parts: list[str], base: Settings) -> _Field:
    """The field at ``vehicle.<key>[.<field>...]``: a registered vehicle option (on / off
    when it may be off, else its value) or a field of its parameters."""
    path = ".".join(parts)
    known = vehicle_options.keys()
    if parts[1] not in known:
        raise _error(where, "path", f"unknown field {parts[1]!r} of {VEHICLE} (fields: "
                                    f"{', '.join(known)})", path)
    option = vehicle_options.get(parts[1])
    value = option.read(base.vehicle)

    def apply(settings: Settings, level) -> Settings:
        current = option.read(settings.vehicle)
        if len(parts) == 2:
            new = ((current or option.defaults()) if level else None) if option.optional \
                else level
        else:
            new = _put(option.defaults() if current is None else current, parts, 2, level)
        return settings.with_vehicle(option.write(settings.vehicle, new))

    if len(parts) == 2:
        if option.optional:
            return _Field("switch", 0, value is not None, apply)
        if dataclasses.is_dataclass(value):
            _table_error(where, path, value)
        kind, size = _value_kind(value, base.vehicle, parts[1])
        return _Field(kind, size, _normal(kind, value), apply)
    if option.parameters is None:
        raise _error(where, "path", f"{VEHICLE}.{parts[1]} is a value, not a table", path)
    obj = option.defaults() if value is None else value
    kind, size, default = _walk(where, parts, 2, obj, value is None)
    return _Field(kind, size, default, apply)


def _value_kind(value, owner, name: str) -> tuple[str, int]:
    if isinstance(value, (bool, np.bool_)):
        return "bool", 0
    if is_integer(value):
        return "integer", 0
    hint = str({f.name: f.type for f in dataclasses.fields(owner)}.get(name, ""))
    if is_real(value) or (value is None and "float" in hint):
        return "real", 0
    if isinstance(value, str):
        return "string", 0
    if isinstance(value, tuple) and all(is_real(v) for v in value):
        return "vector", len(value)
    raise SweepError(f"field {name!r} of {type(owner).__name__} cannot be swept "
                     f"(value {toml_value(value)})")  # pragma: no cover (no such field today)


def _put(obj, parts: list[str], i: int, value):
    """``obj`` with the field at ``parts[i:]`` set to ``value`` (an option: on / off)."""
    name = parts[i]
    child = getattr(obj, name)
    option = _option_class(obj, name)
    if i == len(parts) - 1:
        if option is not None:  # on keeps the option as it is (or its defaults)
            return replace(obj, **{name: (child or option()) if value else None})
        return replace(obj, **{name: value})
    if child is None:
        child = option()
    return replace(obj, **{name: _put(child, parts, i + 1, value)})


def _setter(parts: list[str]) -> Callable[[Settings, Any], Settings]:
    """``settings`` with the field at ``parts`` set to a level (an option: on / off)."""
    return lambda settings, value: _put(settings, parts, 0, value)


def _normal(kind: str, value):
    """A level in the form the point dicts hold: floats, ints, bools, tuples of floats."""
    if value is None:
        return None
    if kind == "real":
        return float(value)
    if kind == "integer":
        return int(value)
    if kind in ("bool", "switch"):
        return bool(value)
    if kind == "vector":
        return tuple(float(v) for v in value)
    if kind == "controllers":
        return tuple(value)
    return value


def _read_level(where: str, key: str, kind: str, size: int, value):
    """A level of ``kind`` from TOML, or a one-line error."""
    if kind == "real":
        if not is_real(value) or not _finite(value):
            raise _error(where, key, "expected finite real numbers", value)
        return float(value)
    if kind == "integer":
        if not is_integer(value):
            raise _error(where, key, "expected integers", value)
        return int(value)
    if kind in ("bool", "switch"):
        if not isinstance(value, bool):
            raise _error(where, key, "expected true or false", value)
        return value
    if kind in ("string", "preset"):
        if not isinstance(value, str):
            raise _error(where, key, "expected strings", value)
        if kind == "preset" and value not in VEHICLE_PRESETS:
            raise _error(where, key, f"expected one of {', '.join(VEHICLE_PRESETS)}", value)
        return value
    if kind == "vector":
        if not (isinstance(value, list) and len(value) == size
                and all(is_real(v) and _finite(v) for v in value)):
            raise _error(where, key, f"expected arrays of {size} finite real numbers", value)
        return tuple(float(v) for v in value)
    if kind == "controllers":
        return _controller_set(where, key, value)
    raise AssertionError(kind)  # pragma: no cover


def _finite(value) -> bool:
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def _controller_set(where: str, key: str, value) -> tuple[str, ...]:
    if isinstance(value, list) and all(isinstance(v, str) for v in value):
        text = ",".join(value)
        if any("," in v or not v.strip() for v in value):
            raise _error(where, key, "expected registered controller keys", value)
    elif isinstance(value, str):
        text = value
    else:
        raise _error(where, key, "expected an array of controller keys or a \"a,b\" string",
                     value)
    try:
        return registry.parse_controllers(text)
    except ValueError as exc:
        raise _error(where, key, _one_line(exc), value) from None


# --------------------------------------------------------------------------- the spec
@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file: the campaign it varies, its factors and its design.

    ``text`` is the file as given (kept in the results); ``digest`` identifies the sweep
    by its meaning (``canonical()``), not its spelling.
    """

    cases: tuple[str, ...] = tuple(c.name for c in PAPER_CASES)
    reps: int | None = None
    seed: int = 0
    controllers: tuple[str, ...] = PAPER_CONTROLLERS
    reference: str = DEFAULT_REFERENCE
    duration: float | None = None
    vehicle: str = "paper"
    design: str = "grid"
    samples: int | None = None
    design_seed: int = 0
    factors: tuple[Factor, ...] = ()
    text: str = dataclasses.field(default="", compare=False)

    def canonical(self) -> dict:
        """The spec as JSON-ready data, every default filled in (what the digest hashes)."""
        out = {k: getattr(self, k) for k in ("cases", "reps", "seed", "controllers",
                                              "reference", "duration", "vehicle", "design",
                                              "samples", "design_seed")}
        out["factors"] = [{"path": f.path, "name": f.name, "levels": list(f.levels),
                           "low": f.low, "high": f.high} for f in self.factors]
        return json.loads(json.dumps(out))

    @property
    def digest(self) -> str:
        """SHA-256 of the canonical spec (sorted keys), hex."""
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def base_settings(self) -> Settings:
        """The settings every point starts from: the defaults, the duration, the vehicle."""
        settings = DEFAULT_SETTINGS
        if self.duration is not None:
            settings = replace(settings, duration=self.duration)
        return settings.with_vehicle(self.vehicle)

    def factor(self, name: str) -> Factor:
        for f in self.factors:
            if f.name == name:
                return f
        raise KeyError(name)


def _real(where: str, key: str, value, **bounds) -> float:
    """A finite real number in the given bounds (the scenario files' check)."""
    return _scenario_real(where, key, value, error=SweepError, **bounds)


def _integer(where: str, key: str, value, low: int, high: int) -> int:
    """An integer in ``[low, high]`` (the scenario files' check)."""
    return _scenario_integer(where, key, value, low, high, error=SweepError)


def _choice(where: str, key: str, value, options) -> str:
    if not isinstance(value, str) or value not in options:
        raise _error(where, key, f"expected one of {', '.join(map(repr, options))}", value)
    return value


def _unknown(where: str, table: dict, allowed) -> None:
    for key, value in table.items():
        if key not in allowed:
            raise _error(where, key, f"unknown key (allowed: {', '.join(allowed)})", value)


#: case factor -> (lower bound, open, upper bound)
_CASE_BOUNDS = {"case.mass_variation": (-1.0, True, MAX_VARIATION),
                "case.inertia_variation": (-1.0, True, MAX_VARIATION),
                "case.wind_scale": (0.0, False, None),
                "case.wind_correlation_time": (0.0, True, None),
                "case.sensor_scale": (0.0, False, None)}
#: case factors whose base value is known for every case (scale 1 changes nothing)
_CASE_DEFAULTS = {"case.wind_scale": 1.0, "case.sensor_scale": 1.0}


def _kind_of(where: str, path: str, base: Settings, sweep: dict) -> tuple[str, int, Any]:
    """(kind, size, default) of the factor at ``path``."""
    if path == "controllers":
        return "controllers", 0, sweep["controllers"]
    if path == VEHICLE:
        return "preset", 0, sweep["vehicle"]
    if path == BANDWIDTH_FACTOR:
        return "real", 0, None
    if path.startswith("case."):
        if path not in CASE_FACTORS:
            raise _error(where, "path", f"unknown case field (known: {', '.join(CASE_FACTORS)})",
                         path)
        return "real", 0, _CASE_DEFAULTS.get(path)
    f = _settings_field(where, path, base)
    return f.kind, f.size, f.default


def _check_level(where: str, key: str, path: str, level, raw, base: Settings,
                 sweep: dict) -> None:
    """A level checked on its own, applied to the base point (so a bad value is named)."""
    def refused(exc: ValueError) -> SweepError:
        return SweepError(f"{where} key {key!r}: level {toml_value(raw)} is refused: "
                          f"{_one_line(exc)}")

    if path in _CASE_BOUNDS:
        low, low_open, high = _CASE_BOUNDS[path]
        _real(where, key, raw, low=low, low_open=low_open, high=high)
        try:
            for case in PAPER_CASES:
                _apply_case(case, {path: level})
        except ValueError as exc:
            raise refused(exc) from None
        return
    if path == BANDWIDTH_FACTOR:
        _real(where, key, raw, low=0.0, low_open=True)
    if path == "controllers":
        if sweep["reference"] not in level:
            raise _error(where, key, f"expected every level to include the reference "
                                     f"{sweep['reference']!r}", raw)
        return
    try:
        _apply_settings(base, [(path, level)])
    except ValueError as exc:
        raise refused(exc) from None


def _toml_ready(value):
    return list(value) if isinstance(value, tuple) else value


def parse_factor(table, position: int, base: Settings, sweep: dict) -> Factor:
    """One ``[[factor]]`` table (``position`` from 0)."""
    where = f"factor #{position + 1}"
    if not isinstance(table, dict):
        raise SweepError(f"{where}: expected a [[factor]] table, got {toml_value(table)}")
    if "path" not in table:
        raise _error(where, "path", "required (a setting's dotted path, a case field, "
                                    "controllers or observer.bandwidth_factor)")
    path = table["path"]
    if not isinstance(path, str) or not path:
        raise _error(where, "path", "expected a dotted path", path)
    where = f"factor {path!r}"
    _unknown(where, table, FACTOR_KEYS)
    name = table.get("name", path)
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise _error(where, "name", "expected a name of letters, digits, '_', '.', '-' "
                                    "starting with a letter", name)
    if name in RESERVED_NAMES:
        raise _error(where, "name", f"expected a name other than {', '.join(RESERVED_NAMES)}",
                     name)
    kind, size, default = _kind_of(where, path, base, sweep)
    if sweep["design"] == "latin_hypercube":
        for key in ("levels",):
            if key in table:
                raise _error(where, key, "not used by the latin_hypercube design (give low "
                                         "and high)", table[key])
        if kind != "real":
            raise _error(where, "path", "expected a real-valued factor for the "
                                        "latin_hypercube design", path)
        for key in ("low", "high"):
            if key not in table:
                raise _error(where, key, "required by the latin_hypercube design")
        low = _real(where, "low", table["low"])
        high = _real(where, "high", table["high"])
        if not high > low:
            raise _error(where, "high", f"expected a value above low = {low!r}", table["high"])
        for key, value in (("low", low), ("high", high)):
            _check_level(where, key, path, value, table[key], base, sweep)
        return Factor(path, name, kind, (), low, high, size, default)
    for key in ("low", "high"):
        if key in table:
            raise _error(where, key, f"only used by the latin_hypercube design (design "
                                     f"{sweep['design']!r} takes levels)", table[key])
    if "levels" not in table:
        raise _error(where, "levels", "required (a non-empty array)")
    raw = table["levels"]
    if not isinstance(raw, list) or not raw:
        raise _error(where, "levels", "expected a non-empty array", raw)
    levels = []
    for value in raw:
        level = _read_level(where, "levels", kind, size, value)
        _check_level(where, "levels", path, level, value, base, sweep)
        levels.append(_normal(kind, level))
    if len(set(levels)) != len(levels):
        raise _error(where, "levels", "expected distinct levels", raw)
    return Factor(path, name, kind, tuple(levels), None, None, size, default)


def _parse_sweep_table(data) -> dict:
    where = "sweep"
    if not isinstance(data, dict):
        raise SweepError(f"[sweep]: expected a table, got {toml_value(data)}")
    _unknown(where, data, SWEEP_KEYS)
    out: dict = {}
    cases = data.get("cases", [c.name for c in PAPER_CASES])
    if not (isinstance(cases, list) and cases and all(isinstance(c, str) for c in cases)):
        raise _error(where, "cases", "expected a non-empty array of case names", cases)
    for name in cases:
        if name not in CASES:
            raise _error(where, "cases", f"unknown case {name!r} (known: {', '.join(CASES)})",
                         cases)
    if len(set(cases)) != len(cases):
        raise _error(where, "cases", "expected distinct case names", cases)
    out["cases"] = tuple(cases)
    out["reps"] = (_integer(where, "reps", data["reps"], 1, MAX_REPS)
                   if "reps" in data else None)
    out["seed"] = _integer(where, "seed", data.get("seed", 0), 0, SEED_LIMIT - 1)
    out["controllers"] = _controller_set(where, "controllers",
                                         data.get("controllers", list(PAPER_CONTROLLERS)))
    if "reference" in data:
        reference = data["reference"]
        if not isinstance(reference, str):
            raise _error(where, "reference", "expected a controller key", reference)
        try:
            registry.get(reference)
        except ValueError as exc:
            raise _error(where, "reference", _one_line(exc), reference) from None
    else:
        reference = (DEFAULT_REFERENCE if DEFAULT_REFERENCE in out["controllers"]
                     else out["controllers"][0])
    out["reference"] = reference
    out["duration"] = (_real(where, "duration", data["duration"], low=0.0, low_open=True)
                       if "duration" in data else None)
    out["vehicle"] = _choice(where, "vehicle", data.get("vehicle", "paper"), VEHICLE_PRESETS)
    out["design"] = _choice(where, "design", data.get("design", "grid"), DESIGNS)
    lhs = out["design"] == "latin_hypercube"
    for key in ("samples", "design_seed"):
        if key in data and not lhs:
            raise _error(where, key, f"only used by the latin_hypercube design (design is "
                                     f"{out['design']!r})", data[key])
    if lhs and "samples" not in data:
        raise _error(where, "samples", "required by the latin_hypercube design (an integer "
                                       ">= 1)")
    out["samples"] = _integer(where, "samples", data["samples"], 1, MAX_REPS) if lhs else None
    out["design_seed"] = _integer(where, "design_seed", data.get("design_seed", 0), 0,
                                  SEED_LIMIT - 1)
    return out


def parse_document(data: dict, *, source: str = "<string>", text: str = "") -> SweepSpec:
    """A spec from a parsed sweep document (the dict ``tomllib`` returns)."""
    if not isinstance(data, dict):
        raise SweepError(f"{source}: expected a TOML document, got {toml_value(data)}")
    for key, value in data.items():
        if key not in ("sweep", "factor"):
            raise _error(source, key, "unknown top-level key (expected [sweep] and "
                                      "[[factor]] tables)", value)
    sweep = _parse_sweep_table(data.get("sweep", {}))
    if sweep["reference"] not in sweep["controllers"]:
        raise _error("sweep", "reference", f"expected one of the controllers "
                                           f"{','.join(sweep['controllers'])}",
                     sweep["reference"])
    try:
        base = SweepSpec(**sweep).base_settings
    except ValueError as exc:
        raise _error("sweep", "duration", _one_line(exc), data["sweep"]["duration"]) from None
    tables = data.get("factor", [])
    if not isinstance(tables, list):
        raise _error(source, "factor", "expected an array of [[factor]] tables", tables)
    factors = [parse_factor(t, i, base, sweep) for i, t in enumerate(tables)]
    seen: dict[str, Factor] = {}
    for i, f in enumerate(factors):
        where = f"factor {f.path!r}"
        if f.name in seen:
            raise _error(where, "name", "expected a unique name", f.name)
        seen[f.name] = f
        for g in factors[:i]:
            inside = (f.path + ".").startswith(g.path + ".") or \
                (g.path + ".").startswith(f.path + ".")
            if inside:
                raise _error(where, "path", f"expected a path apart from factor {g.path!r} "
                                            f"(one may not repeat or lie below another)",
                             f.path)
            pair = {f.path, g.path}
            if BANDWIDTH_FACTOR in pair and pair & {"observer.force_bandwidth",
                                                     "observer.torque_bandwidth"}:
                raise _error(where, "path", f"expected a path apart from factor {g.path!r} "
                                            f"(both set the observer bandwidth)", f.path)
    if not factors:  # a sweep varies something (one point is ``indindo campaign``)
        raise _error(source, "factor", "expected an array of [[factor]] tables (at least "
                                       "one: a sweep varies something)")
    return SweepSpec(**sweep, factors=tuple(factors), text=text)


def parse_sweep(text_or_path: str | Path, overrides: dict | None = None) -> SweepSpec:
    """A sweep spec from the text of a sweep file or from its path (a ``Path``, or a
    string naming an existing ``.toml`` file).

    ``overrides`` replace keys of the file's ``[sweep]`` table (``{"reps": 2}``: the
    command's ``--reps``), as if the file said so; the spec's digest follows them.

    Raises
    ------
    SweepError
        One line naming the table, the key and the value, before any work starts.
    """
    if isinstance(text_or_path, Path) or (
            isinstance(text_or_path, str) and "\n" not in text_or_path
            and text_or_path.endswith(".toml")):
        path = Path(text_or_path)
        if not path.is_file():
            raise SweepError(f"sweep file {str(path)!r} does not exist or is not a file")
        try:
            text = path.read_bytes().decode("utf-8")
        except OSError as exc:
            raise SweepError(f"sweep file {str(path)!r} cannot be read: {exc.strerror}") from None
        except UnicodeDecodeError as exc:
            raise SweepError(f"sweep file {str(path)!r} is not UTF-8 text (byte {exc.start}: "
                             f"{exc.reason})") from None
        source = str(path)
    else:
        text, source = str(text_or_path), "<string>"
    try:
        data = tomllib.loads(text)
    except (ValueError, RecursionError) as exc:
        reason = "nested too deeply" if isinstance(exc, RecursionError) else _one_line(exc)
        raise SweepError(f"{source}: not valid TOML: {reason}") from None
    if overrides:
        table = data.get("sweep", {})
        if isinstance(table, dict):
            data["sweep"] = {**table, **overrides}
    return parse_document(data, source=source, text=text)


# --------------------------------------------------------------------------- designs
def _lhs_values(spec: SweepSpec) -> list[list[float]]:
    """Per factor, ``samples`` values with one in each of as many equal strata of
    ``[low, high)``, strata shuffled independently per factor (seeded by design_seed)."""
    n = int(spec.samples)
    rng = np.random.default_rng(spec.design_seed)
    out = []
    for f in spec.factors:
        strata = rng.permutation(n)
        u = rng.random(n)
        out.append([float(f.low + (s + v) / n * (f.high - f.low)) for s, v in zip(strata, u)])
    return out


def design_points(spec: SweepSpec) -> list[dict]:
    """The design's points, each a dict factor name -> value (None: the base's own value).

    ``grid``: every combination of the levels, the first factor varying slowest;
    ``one_at_a_time``: the base point (every factor at its default), then each factor's
    levels in turn with the others at their defaults, a level equal to the default left
    out (it is the base point); ``latin_hypercube``: ``samples`` points, each factor's
    range cut in ``samples`` equal strata with one value in each.
    """
    names = [f.name for f in spec.factors]
    if spec.design == "grid":
        return [dict(zip(names, combo)) for combo in
                itertools.product(*(f.levels for f in spec.factors))]
    if spec.design == "one_at_a_time":
        base = {f.name: f.default for f in spec.factors}
        points = [dict(base)]
        for f in spec.factors:
            for level in f.levels:
                if level != f.default:
                    points.append({**base, f.name: level})
        return points
    columns = _lhs_values(spec)
    return [dict(zip(names, row)) for row in zip(*columns)]


def _apply_settings(settings: Settings, items) -> Settings:
    """Settings with the (path, value) items set: the preset first, the bandwidth last."""
    items = [(p, v) for p, v in items if v is not None]
    for path, value in items:
        if path == VEHICLE:
            settings = settings.with_vehicle(value)
    for path, value in items:
        if path not in (VEHICLE, "controllers", BANDWIDTH_FACTOR) and \
                not path.startswith("case."):
            settings = _settings_field("factor", path, settings).apply(settings, value)
    for path, value in items:
        if path == BANDWIDTH_FACTOR:
            filters = settings.filters
            settings = replace(settings, observer=replace(
                settings.observer,
                force_bandwidth=value * 2 * math.pi * filters.translational_cutoff_hz,
                torque_bandwidth=value * 2 * math.pi * filters.rotational_cutoff_hz))
    return settings


def _apply_case(case: Case, values: dict) -> Case:
    """``case`` with the case-field factors of a point (None: left as it is)."""
    changes: dict = {}
    for path, key in (("case.mass_variation", "mass_variation"),
                      ("case.inertia_variation", "inertia_variation")):
        if values.get(path) is not None:
            changes[key] = float(values[path])
    wind = case.wind
    scale = values.get("case.wind_scale")
    if scale is not None:
        s = float(scale)
        wind_changes: dict = {"mean": tuple(s * m for m in wind.mean),
                              "covariance": tuple(tuple(s * s * c for c in row)
                                                  for row in wind.covariance)}
        if wind.turbulence is not None:
            wind_changes["turbulence"] = replace(wind.turbulence,
                                                 wind_speed_20ft=s * wind.turbulence.w20)
        wind = replace(wind, **wind_changes)
    tau = values.get("case.wind_correlation_time")
    if tau is not None:
        wind = replace(wind, correlation_time=float(tau))
    if wind is not case.wind:
        changes["wind"] = wind
    scale = values.get("case.sensor_scale")
    if scale is not None:
        s = float(scale)
        q = case.sensor
        changes["sensor"] = replace(q, bias_acc=s * q.bias_acc, bias_gyro=s * q.bias_gyro,
                                    var_acc=s * s * q.var_acc, var_gyro=s * s * q.var_gyro)
    return replace(case, **changes) if changes else case


def point_label(point: dict) -> str:
    """``name=value, ...`` of a point, values as TOML writes them (``default`` for None)."""
    return ", ".join(f"{k}={'default' if v is None else toml_value(_toml_ready(v))}"
                     for k, v in point.items()) or "the base point"


def point_settings(spec: SweepSpec, point: dict) -> tuple[Settings, list[CampaignCase]]:
    """The settings and the cases (with their paper row indices) of one design point.

    Raises
    ------
    SweepError
        A combination of levels the dataclasses refuse, naming the point.
    """
    by_path = {f.path: point.get(f.name) for f in spec.factors}
    try:
        settings = _apply_settings(spec.base_settings, by_path.items())
        cases = [CampaignCase(_apply_case(cc.case, by_path), cc.index)
                 for cc in paper_cases(spec.cases)]
    except ValueError as exc:
        raise SweepError(f"point ({point_label(point)}): {_one_line(exc)}") from None
    return settings, cases


def point_controllers(spec: SweepSpec, point: dict) -> tuple[str, ...]:
    """The controllers of one design point (the ``controllers`` factor's level, if any)."""
    for f in spec.factors:
        if f.path == "controllers" and point.get(f.name) is not None:
            return tuple(point[f.name])
    return spec.controllers
