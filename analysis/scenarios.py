"""Scenario files (MODEL.md S13): user cases as ``[[case]]`` tables in TOML, strict keys.

Example::

    [[case]]
    name = "gusty_light"          # required, unique
    mass_variation = -0.1
    inertia_variation = 0.05
    wind = "strong_gusty"         # a named wind, or an inline table:
    # wind = { mean = [1,0,0], cov = [[0.1,0,0],[0,0.1,0],[0,0,0.1]], drag = 2.0,
    #          process = "ou", tau = 0.5 }
    sensor = "high_quality"       # a named quality, or an inline table:
    # sensor = { bias_acc = 0.01, var_acc = 0.001, bias_gyro = 0.001, var_gyro = 0.001 }
    reps = 20
    seed = 7

Every error names the case and the key.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np

from indindo.blocks.parameters import (SENSOR_QUALITIES, WIND_MODELS, WIND_PROCESSES, Case,
                                       SensorQuality,
                                       WindModel, as_mat3, as_vec3)

CASE_KEYS = {"name", "mass_variation", "inertia_variation", "wind", "sensor", "reps", "seed"}
WIND_KEYS = {"mean", "cov", "drag", "process", "tau"}
SENSOR_KEYS = {"bias_acc", "var_acc", "bias_gyro", "var_gyro"}


class ScenarioError(ValueError):
    """A scenario file is invalid; the message names the case and the key."""


def _number(where: str, key: str, value, *, minimum: float | None = None,
            strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{where}: key '{key}' must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ScenarioError(f"{where}: key '{key}' must be finite, got {value!r}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        rel = ">" if strict else ">="
        raise ScenarioError(f"{where}: key '{key}' must be {rel} {minimum}, got {value!r}")
    return float(value)


def _integer(where: str, key: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ScenarioError(f"{where}: key '{key}' must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _unknown(where: str, table: dict, allowed: set[str], prefix: str = "") -> None:
    extra = sorted(set(table) - allowed)
    if extra:
        raise ScenarioError(f"{where}: unknown key '{prefix}{extra[0]}' "
                            f"(allowed: {', '.join(sorted(allowed))})")


def parse_wind(where: str, value, name: str) -> WindModel:
    """A named wind (Table II) or an inline ``{mean, cov, drag, process, tau}`` table."""
    if isinstance(value, str):
        if value not in WIND_MODELS:
            raise ScenarioError(f"{where}: key 'wind' = {value!r} is not one of "
                                f"{sorted(WIND_MODELS)}")
        return WIND_MODELS[value]
    if not isinstance(value, dict):
        raise ScenarioError(f"{where}: key 'wind' must be a name or a table, got {value!r}")
    _unknown(where, value, WIND_KEYS, "wind.")
    mean = np.asarray(value.get("mean", [0.0, 0.0, 0.0]), dtype=float)
    if mean.shape != (3,) or not np.all(np.isfinite(mean)):
        raise ScenarioError(f"{where}: key 'wind.mean' must be 3 finite numbers, "
                            f"got {value.get('mean')!r}")
    try:
        cov = np.asarray(value.get("cov", np.zeros((3, 3))), dtype=float)
    except ValueError:
        raise ScenarioError(f"{where}: key 'wind.cov' must be a 3x3 matrix, "
                            f"got {value.get('cov')!r}") from None
    if cov.shape != (3, 3) or not np.all(np.isfinite(cov)):
        raise ScenarioError(f"{where}: key 'wind.cov' must be a finite 3x3 matrix, "
                            f"got {value.get('cov')!r}")
    if not np.allclose(cov, cov.T, rtol=0.0, atol=1e-12):
        raise ScenarioError(f"{where}: key 'wind.cov' must be symmetric, got {cov.tolist()!r}")
    if np.linalg.eigvalsh(cov).min() < -1e-12:
        raise ScenarioError(f"{where}: key 'wind.cov' must be positive semi-definite, "
                            f"got {cov.tolist()!r}")
    drag = _number(where, "wind.drag", value.get("drag", 0.0), minimum=0.0)
    process = value.get("process", "ou")
    if process not in WIND_PROCESSES:
        raise ScenarioError(f"{where}: key 'wind.process' must be one of {WIND_PROCESSES}, "
                            f"got {process!r}")
    tau = _number(where, "wind.tau", value.get("tau", 0.5), minimum=0.0, strict=True)
    return WindModel(name=name, mean=as_vec3(mean), covariance=as_mat3(cov), drag=drag,
                     process=process, correlation_time=tau)


def parse_sensor(where: str, value, name: str) -> SensorQuality:
    """A named quality (Table III) or an inline ``{bias_acc, var_acc, bias_gyro, var_gyro}``."""
    if isinstance(value, str):
        if value not in SENSOR_QUALITIES:
            raise ScenarioError(f"{where}: key 'sensor' = {value!r} is not one of "
                                f"{sorted(SENSOR_QUALITIES)}")
        return SENSOR_QUALITIES[value]
    if not isinstance(value, dict):
        raise ScenarioError(f"{where}: key 'sensor' must be a name or a table, got {value!r}")
    _unknown(where, value, SENSOR_KEYS, "sensor.")
    return SensorQuality(
        name=name,
        bias_acc=_number(where, "sensor.bias_acc", value.get("bias_acc", 0.0)),
        var_acc=_number(where, "sensor.var_acc", value.get("var_acc", 0.0), minimum=0.0),
        bias_gyro=_number(where, "sensor.bias_gyro", value.get("bias_gyro", 0.0)),
        var_gyro=_number(where, "sensor.var_gyro", value.get("var_gyro", 0.0), minimum=0.0))


def parse_case(table: dict, position: int) -> Case:
    """One ``[[case]]`` table; omitted keys take the S11 defaults."""
    where = f"case #{position + 1}"
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: must be a table, got {table!r}")
    if "name" not in table:
        raise ScenarioError(f"{where}: key 'name' is required")
    name = table["name"]
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{where}: key 'name' must be a non-empty string, got {name!r}")
    where = f"case {name!r}"
    _unknown(where, table, CASE_KEYS)
    kwargs = dict(
        name=name,
        mass_variation=_number(where, "mass_variation", table.get("mass_variation", 0.0),
                               minimum=-1.0, strict=True),
        inertia_variation=_number(where, "inertia_variation",
                                  table.get("inertia_variation", 0.0), minimum=-1.0, strict=True),
        wind=parse_wind(where, table.get("wind", "no_wind"), f"{name}.wind"),
        sensor=parse_sensor(where, table.get("sensor", "ideal"), f"{name}.sensor"),
        reps=_integer(where, "reps", table.get("reps", 20), 1),
    )
    if "seed" in table:
        kwargs["seed"] = _integer(where, "seed", table["seed"], 0)
    return Case(**kwargs)


def parse_scenarios(text: str, *, source: str = "<string>") -> list[Case]:
    """Cases from the text of a scenario file."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    extra = sorted(set(data) - {"case"})
    if extra:
        raise ScenarioError(f"{source}: unknown top-level key '{extra[0]}' (expected [[case]])")
    tables = data.get("case", [])
    if not isinstance(tables, list) or not tables:
        raise ScenarioError(f"{source}: no [[case]] table")
    cases = [parse_case(t, i) for i, t in enumerate(tables)]
    seen: set[str] = set()
    for c in cases:
        if c.name in seen:
            raise ScenarioError(f"{source}: case name {c.name!r} is not unique (key 'name')")
        seen.add(c.name)
    return cases


def load_scenarios(path: str | Path) -> list[Case]:
    """Cases from a scenario file (S13). The case index of each is its position."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario file {str(path)!r} does not exist")
    return parse_scenarios(path.read_text(), source=str(path))
