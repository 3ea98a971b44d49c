"""``indindo simulate``: one realisation of one case, the chosen controllers, either engine."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES, Settings
from indindo.diagrams.controllers import PAPER_CONTROLLERS
from indindo.diagrams.metrics import (rms_wrench_difference, rotor_box, run_metrics,
                                      vehicle_run_metrics)

from ..campaign.cases import check_horizon, steady_state_note
from ..campaign.limits import check_limits, control_memory, fast_memory, signal_floats
from ..campaign.options import (add_controller_arguments, add_reference_arguments,
                                add_vehicle_arguments, check_duration_option, check_seed_option,
                                controllers_from_args, limits_from_args, reference_from_args,
                                settings_with_duration, vehicle_from_args)
from ..format import general
from ..outputs import atomic_file
from ..progress import say_if_compiling

__all__ = ["configure", "run", "simulate_memory"]


def simulate_memory(n_steps: int, engine: str,
                    controllers: Sequence[str] = PAPER_CONTROLLERS,
                    settings: Settings = DEFAULT_SETTINGS) -> int:
    """Estimated peak bytes of the command: every run is kept, one is simulated at a time.

    Every step of every trajectory is recorded (all signals, 8 bytes each), so the
    memory grows with the horizon: ``n_steps x signals x 8 bytes`` for each finished
    run and the buffers of the run in progress (signals of the largest loop among
    ``controllers``; ``settings`` decide the loops' states).
    """
    kept = len(controllers) - 1  # finished runs held while the last one runs
    if engine == "fast":
        return (kept * n_steps * (signal_floats(controllers) + 1) * 8
                + fast_memory(n_steps, 1, 1, 1, 1, controllers=controllers,
                              settings=settings))
    # a finished run is smaller than the peak of one
    return (kept + 1) * control_memory(n_steps, controllers, settings)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--case", default="nominal", choices=list(CASES),
                        help="paper case (default nominal)")
    add_controller_arguments(parser)
    add_vehicle_arguments(parser)
    add_reference_arguments(parser)
    parser.add_argument("--engine", choices=("fast", "control"), default="fast",
                        help="fast: numba lanes (default); control: python-control's "
                             "input_output_response, the slow reference")
    parser.add_argument("--duration", type=float, help="horizon T [s] (default 10)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the wind and sensor-noise streams (default 0, MODEL.md S11)")
    parser.add_argument("--rep", type=int, default=0, help="realisation index")
    parser.add_argument("--no-sync", action="store_true", help="INDI with w_f = w_k-1 (S8)")
    parser.add_argument("--noisy-feedback", action="store_true",
                        help="feed the gyro to the outer loop and model terms (S5 option)")
    parser.add_argument("--max-memory-gb", type=float, default=None,
                        help="refuse to start when the estimated memory is above this many GB "
                             "(default: half the physical memory)")
    parser.add_argument("--out", type=Path,
                        help="write every trajectory to OUT/<case>.npz (<controller>_<signal>)")


def run(args: argparse.Namespace) -> int:
    controllers, reference = controllers_from_args(args)
    check_duration_option(args.duration)
    check_seed_option(args.seed)
    if args.rep < 0:
        raise ValueError(f"--rep must be a non-negative integer, got {args.rep!r}")
    settings = settings_with_duration(DEFAULT_SETTINGS, args.duration)
    settings = settings.with_options(synchronize=not args.no_sync,
                                     noisy_state_feedback=args.noisy_feedback)
    settings = vehicle_from_args(args, settings)
    settings = reference_from_args(args, settings)
    n_steps = check_horizon(settings, "--duration")
    check_limits(simulate_memory(n_steps, args.engine, controllers, settings), len(controllers),
                 n_steps,
                 engine=args.engine, max_memory=limits_from_args(args)["max_memory"],
                 what="simulate (every step of every run recorded)", options="--duration")
    case = CASES[args.case]
    index = [c.name for c in PAPER_CASES].index(case.name)
    say_if_compiling(args.engine)
    if args.engine == "fast":
        from indindo.diagrams.fast import simulate_fast as simulate
    else:
        from indindo.diagrams.simulate import simulate_control as simulate
    runs = {c: simulate(c, case, settings, seed=args.seed, case_index=index, rep=args.rep)
            for c in controllers}
    print(f"case {case.name}, realisation {args.rep}, seed {args.seed}, engine {args.engine}, "
          f"{settings.n_steps} steps of {settings.sample_time} s")
    for controller, r in runs.items():
        m = run_metrics(r["e_p"], r["e_R"], r["w"], sample_time=settings.sample_time,
                        steady_state_start=settings.steady_state_start)
        values = "  ".join(f"{k}={general(v, 5)}" for k, v in m.items())
        print(f"  {controller:8s} {r.status:10s} {values}")
    # what the rotors were asked for (S16), against the limits in force or the reference box
    box = rotor_box(settings)
    for controller, r in runs.items():
        rotors = vehicle_run_metrics(r["w"], r["u"], box, sample_time=settings.sample_time,
                                     steady_state_start=settings.steady_state_start)
        print(f"  rotors {controller:8s} "
              + "  ".join(f"{k}={general(v, 5)}" for k, v in rotors.items()))
    ref = runs[reference]
    for controller, r in runs.items():
        if controller == reference:
            continue
        completed = ref.diverged_at is None and r.diverged_at is None
        dw = rms_wrench_difference(ref["w"], r["w"]) if completed else math.nan
        print(f"  rms_dw {controller} vs {reference} = {general(dw, 5)}"
              + ("" if completed else " (a run diverged)"))
    note = steady_state_note(settings)
    if note:
        print(f"  note: {note}")
    if args.out:
        path = Path(args.out) / f"{case.name}.npz"
        with atomic_file(path) as fh:
            # a diverged run stops early: t is the longest run's time axis
            t = max((r.t for r in runs.values()), key=len)
            np.savez_compressed(fh, t=t, **{f"{c}_{k}": v for c, r in runs.items()
                                          for k, v in r.signals.items()})
        print(f"wrote {path}")
    return 0
