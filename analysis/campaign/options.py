"""The options of the commands that run campaigns (``campaign``, ``simulate``, ``report``,
``sweep``): controllers, vehicle (MODEL.md S16), cases and settings, size limits.

Each ``add_*_arguments`` adds options to a parser; each ``*_from_args`` turns the parsed
options into the campaign's inputs, refusing a bad value in one line that names the
option, before any work.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from pathlib import Path

from indindo.blocks import references
from indindo.blocks.parameters import (DEFAULT_SETTINGS, MAX_REPS, SEED_LIMIT, START_OPTIONS,
                                       Settings)
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS

from .cases import DEFAULT_REFERENCE, CampaignCase, check_horizon, paper_cases

__all__ = ["VEHICLE_CHOICES", "add_campaign_arguments", "add_controller_arguments",
           "add_limit_arguments", "add_reference_arguments", "add_vehicle_arguments",
           "cases_and_settings", "reference_from_args",
           "check_duration_option", "check_reps_option", "check_seed_option",
           "controllers_from_args", "limits_from_args", "settings_with_duration",
           "vehicle_from_args"]


def check_reps_option(value, option: str = "--reps") -> int | None:
    """``--reps`` (None: not given) as an integer from 1 to ``MAX_REPS``, else one line
    naming the option."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_REPS:
        raise ValueError(f"{option} must be an integer from 1 to {MAX_REPS}, got {value!r}")
    return value


def check_seed_option(value, option: str = "--seed") -> int | None:
    """``--seed`` (None: not given) as an integer from 0 to 2**63 - 1, else one line
    naming the option."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < SEED_LIMIT:
        raise ValueError(f"{option} must be an integer from 0 to 2**63 - 1, got {value!r}")
    return value


def check_duration_option(value, option: str = "--duration") -> float | None:
    """``--duration`` (None: not given) as a finite number of seconds > 0, else one line
    naming the option (``check_horizon(settings, option)`` then checks it holds a sample)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not (math.isfinite(value) and value > 0):
        raise ValueError(f"{option} must be a finite number of seconds > 0, got {value!r}")
    return float(value)


def settings_with_duration(settings: Settings, value: float | None,
                           option: str = "--duration") -> Settings:
    """``settings`` with the horizon ``value`` (None: as it is); a horizon the settings
    refuse (shorter than one sample, ...) is one line naming ``option``."""
    if check_duration_option(value, option) is None:
        return settings
    try:
        settings = replace(settings, duration=value)
    except ValueError as exc:
        text = " ".join(str(exc).split())
        rest = text.removeprefix("Settings.duration")
        raise ValueError(f"{option}{rest}" if rest != text else f"{option}: {text}") from None
    check_horizon(settings, option)
    return settings


def add_controller_arguments(parser: argparse.ArgumentParser) -> None:
    """``--controllers`` and ``--reference`` (``campaign``, ``simulate``, ``report``)."""
    # default None: a command line rebuilt from the options names only what was chosen
    parser.add_argument("--controllers", default=None,
                        help="comma-separated registered controllers (default "
                             f"{','.join(PAPER_CONTROLLERS)}; `indindo controllers` lists them)")
    parser.add_argument("--reference", default=None,
                        help="controller every other one is compared with, rms_dw_vs_<reference> "
                             f"(default {DEFAULT_REFERENCE} when chosen, else the first of "
                             "--controllers)")


def controllers_from_args(args: argparse.Namespace) -> tuple[tuple[str, ...], str]:
    """``(controllers, reference)`` from ``--controllers`` / ``--reference``.

    Raises
    ------
    ValueError
        ``--controllers: unknown controller 'x'; known: indi, ...`` and the like, one line.
    """
    text = getattr(args, "controllers", None)
    text = ",".join(PAPER_CONTROLLERS) if text is None else text
    try:
        chosen = registry.parse_controllers(text if isinstance(text, str) else ",".join(text))
    except ValueError as exc:
        raise ValueError(f"--controllers: {exc}") from None
    reference = getattr(args, "reference", None)
    if reference is None:
        reference = DEFAULT_REFERENCE if DEFAULT_REFERENCE in chosen else chosen[0]
    try:
        registry.get(reference)
    except ValueError as exc:
        raise ValueError(f"--reference: {exc}") from None
    if reference not in chosen:
        raise ValueError(f"--reference: {reference!r} is not among --controllers "
                         f"{','.join(chosen)}")
    return chosen, reference


#: ``--vehicle`` presets (``Settings.with_vehicle``)
VEHICLE_CHOICES = ("paper", "realistic")


def add_vehicle_arguments(parser: argparse.ArgumentParser) -> None:
    """``--vehicle`` and the flags of every registered vehicle option (MODEL.md S16,
    ``diagrams.vehicle_options``).

    Each option's flag enables its option on top of the preset (``--rotor-tau 0.05`` turns
    the rotor dynamics on, with the default feedback unless ``--rotor-feedback`` says).
    """
    from indindo.diagrams import vehicle_options

    group = parser.add_argument_group("vehicle (MODEL.md S16)")
    group.add_argument("--vehicle", choices=VEHICLE_CHOICES, default=None,
                       help="paper: every option off, the paper's model (default); realistic: "
                            "rotor limits at thrust-to-weight 2.5, rotor lag with measured "
                            "speed, specific-force IMU, one sample of latency on both paths")
    for _, flag in vehicle_options.flags():
        flag.add_to(group)


def vehicle_from_args(args: argparse.Namespace, settings: Settings) -> Settings:
    """``settings`` with the vehicle of ``--vehicle`` and the options' flags.

    Flags absent from ``args`` (a command without them) leave ``settings`` as it is; each
    flag given builds on its option's value in the preset (or its defaults when off).

    Raises
    ------
    ValueError
        One line naming the option and its value, e.g. ``--thrust-to-weight: ...``.
    """
    from indindo.diagrams import vehicle_options

    preset = getattr(args, "vehicle", None)
    if preset is not None:
        settings = settings.with_vehicle(preset)
    vehicle = settings.vehicle

    def part(option: str, build):
        try:
            return build()
        except ValueError as exc:
            raise ValueError(f"{option}: {exc}") from None

    changes: dict = {}
    used: list[str] = []
    for entry, flag in vehicle_options.flags():
        given = getattr(args, flag.dest, None)
        if given is None or (flag.type is None and not given):
            continue  # not given (a switch: not set)
        value = changes.get(entry.key, entry.read(vehicle))
        if value is None:
            value = entry.defaults()
        changes[entry.key] = part(flag.name, lambda: flag.build(value, given))
        used.append(flag.name)
    if not changes:
        return settings

    def changed() -> Settings:
        out = vehicle
        for key, value in changes.items():
            out = vehicle_options.with_option(out, key, value)
        return settings.with_vehicle(out)

    # a value each flag accepts may still not fit the settings (a pose rate that does not
    # divide the loop rate): the error names the flags given
    return part(", ".join(used), changed)


def add_reference_arguments(parser: argparse.ArgumentParser) -> None:
    """``--reference-path``, ``--start`` and ``--ramp-time`` (MODEL.md S18): ``campaign``
    and ``simulate`` (the report's analyses read the paper's Lissajous)."""
    group = parser.add_argument_group("reference path and start (MODEL.md S18)")
    group.add_argument("--reference-path", default=None, metavar="KEY",
                       help=f"registered reference path ({', '.join(references.keys())}; "
                            f"default {references.DEFAULT_REFERENCE}, the paper's), with its "
                            "default parameters (a scenario file's [reference] table sets them)")
    group.add_argument("--start", default=None, metavar="|".join(START_OPTIONS),
                       help="paper: the paper's start at rest (default); on_path: p0, v0 of "
                            "the reference at t = 0; ramp_in: the reference blended in from "
                            "the paper's start over --ramp-time")
    group.add_argument("--ramp-time", type=float, default=None, metavar="SECONDS",
                       help="duration of the ramp-in [s] (default 2; with --start ramp_in)")


def reference_from_args(args: argparse.Namespace, settings: Settings,
                        file_changes: dict | None = None) -> Settings:
    """``settings`` with the reference and start of ``--reference-path`` / ``--start`` /
    ``--ramp-time`` over a scenario file's ``[reference]`` changes ``file_changes``
    (``scenarios.load_reference``); options absent from ``args`` change nothing.

    Raises
    ------
    ValueError
        One line naming the option and its value (``--start must be one of ...``), or
        ``--reference-path`` given with a file's ``[reference]`` table.
    """
    changes = dict(file_changes or {})
    key = getattr(args, "reference_path", None)
    if key is not None:
        if "reference" in changes:
            raise ValueError(f"--reference-path {key!r}: the scenario file has a [reference] "
                             f"table; give the path in one of them")
        if key not in references.keys():
            raise ValueError(f"--reference-path must be one of {', '.join(references.keys())}, "
                             f"got {key!r}")
        changes["reference"] = references.get(key).kind()
    start = getattr(args, "start", None)
    if start is not None:
        if start not in START_OPTIONS:
            raise ValueError(f"--start must be one of {', '.join(START_OPTIONS)}, got {start!r}")
        changes["start"] = start
    ramp = getattr(args, "ramp_time", None)
    if ramp is not None:
        if not (math.isfinite(ramp) and ramp > 0):
            raise ValueError(f"--ramp-time must be a finite number of seconds > 0, got {ramp!r}")
        if changes.get("start", settings.start) != "ramp_in":
            raise ValueError(f"--ramp-time {ramp!r} needs --start ramp_in")
        changes["ramp_time"] = float(ramp)
    return replace(settings, **changes) if changes else settings


def add_campaign_arguments(parser: argparse.ArgumentParser) -> None:
    """Options shared by ``campaign`` and ``report`` (``--controllers`` and the vehicle's
    among them)."""
    add_controller_arguments(parser)
    add_vehicle_arguments(parser)
    parser.add_argument("--cases", help="comma-separated paper case names (default: all six)")
    parser.add_argument("--scenarios", type=Path, help="a TOML scenario file (MODEL.md S13)")
    parser.add_argument("--reps", type=int, help="realisations per stochastic case (default 20)")
    parser.add_argument("--duration", type=float, help="horizon T [s] (default 10)")
    parser.add_argument("--seed", type=int, default=0,
                        help="campaign seed (default 0); a scenario file's own seed wins")
    parser.add_argument("--engine", choices=("fast", "control"), default="fast",
                        help="fast: numba lanes (default); control: python-control's "
                             "input_output_response, the slow reference")
    parser.add_argument("--no-sync", action="store_true",
                        help="INDI with w_f = w_k-1 (MODEL.md S8 option synchronize = false)")


def cases_and_settings(args: argparse.Namespace) -> tuple[list[CampaignCase], Settings]:
    """Resolve ``--cases`` / ``--scenarios`` / ``--duration`` / ``--no-sync``, the
    vehicle options (``vehicle_from_args``) and the reference and start
    (``reference_from_args``, over the scenario file's ``[reference]`` table); ``--reps``
    and ``--seed`` are checked too,
    so that every bad option is refused before any note or work.

    Raises
    ------
    ValueError
        One line naming the option as typed (``--duration must be ...``).
    """
    check_reps_option(getattr(args, "reps", None))
    check_seed_option(getattr(args, "seed", None))
    check_duration_option(args.duration)
    if args.scenarios and args.cases:
        raise ValueError("give either --cases or --scenarios, not both")
    file_reference: dict = {}
    if args.scenarios:
        from .scenarios import load_reference, load_scenarios

        cases = [CampaignCase(c, i) for i, c in enumerate(load_scenarios(args.scenarios))]
        file_reference = load_reference(args.scenarios)
        if file_reference and not hasattr(args, "reference_path"):
            raise ValueError(f"--scenarios {str(args.scenarios)!r}: this command flies the "
                             f"paper's reference; its [reference] table is read by "
                             f"`indindo campaign` only")
    else:
        names = [n.strip() for n in args.cases.split(",") if n.strip()] if args.cases else None
        cases = paper_cases(names)
    settings = settings_with_duration(DEFAULT_SETTINGS, args.duration)
    if args.no_sync:
        settings = settings.with_options(synchronize=False)
    settings = vehicle_from_args(args, settings)
    settings = reference_from_args(args, settings, file_reference)
    check_horizon(settings, "--duration")
    return cases, settings


def add_limit_arguments(parser: argparse.ArgumentParser) -> None:
    """``--max-memory-gb`` and ``--max-lane-steps``."""
    parser.add_argument("--max-memory-gb", type=float, default=None,
                        help="refuse to start when the estimated memory is above this many GB "
                             "(default: half the physical memory)")
    parser.add_argument("--max-lane-steps", type=float, default=None,
                        help="refuse to start above this many lane-steps (runs x steps; "
                             "default 1e10 with the fast engine, 1e7 with the control engine)")


def limits_from_args(args: argparse.Namespace) -> dict:
    """``max_memory`` [bytes] and ``max_lane_steps`` for ``run_campaign`` from the options."""
    gb = getattr(args, "max_memory_gb", None)
    if gb is not None and not (math.isfinite(gb) and gb > 0):
        raise ValueError(f"--max-memory-gb must be a positive number, got {gb!r}")
    steps = getattr(args, "max_lane_steps", None)
    if steps is not None and not (math.isfinite(steps) and steps > 0):
        raise ValueError(f"--max-lane-steps must be a positive number, got {steps!r}")
    return {"max_memory": None if gb is None else gb * 1e9, "max_lane_steps": steps}
