"""``indindo sweep``: run a sweep file on Dask into its resumable Zarr store, print the
verdict of every claim at every point."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from indindo.blocks.parameters import DEFAULT_SETTINGS

from ..campaign.options import (add_limit_arguments, check_duration_option, check_reps_option,
                                check_seed_option, limits_from_args, settings_with_duration)
from ..format import fixed
from ..studies.cluster import DEFAULT_CONNECT_TIMEOUT, DEFAULT_WAIT_WORKERS, check_seconds
from ..studies.plan import DEFAULT_TASK_LANES
from ..studies.store import STORE_NAME, verdict_codes
from ..studies.sweep import check_workers, run_sweep
from ..studies.sweep_file import parse_sweep

__all__ = ["VERDICT_MARKS", "configure", "format_claims", "overrides_from_args", "run"]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", type=Path, help="the sweep file (TOML, MODEL.md S17)")
    parser.add_argument("--out", type=Path, default=Path("out/sweep"),
                        help=f"folder of the Zarr store {STORE_NAME} (default out/sweep); a "
                             "store of the same file is resumed")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="address of a running Dask scheduler (tcp://host:8786); "
                             "default: a LocalCluster on this machine")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="LocalCluster worker processes (default: one per core; 0: in "
                             "this process), or with --scheduler how many of its workers")
    parser.add_argument("--task-lanes", type=int, default=None, metavar="N",
                        help=f"at most N lanes per task (default {DEFAULT_TASK_LANES}); the "
                             "results do not depend on it")
    parser.add_argument("--connect-timeout", type=float, default=DEFAULT_CONNECT_TIMEOUT,
                        metavar="S", help="give up reaching --scheduler after S seconds "
                                          f"(default {DEFAULT_CONNECT_TIMEOUT:g})")
    parser.add_argument("--wait-workers", type=float, default=DEFAULT_WAIT_WORKERS,
                        metavar="S", help="wait at most S seconds for a worker when the "
                                          "cluster has none, at the start or when every "
                                          f"worker is gone (default {DEFAULT_WAIT_WORKERS:g})")
    parser.add_argument("--reps", type=int, default=None,
                        help="realisations per stochastic case, replacing the file's reps")
    parser.add_argument("--duration", type=float, default=None,
                        help="horizon T [s], replacing the file's duration")
    parser.add_argument("--seed", type=int, default=None,
                        help="the campaign seed, replacing the file's seed")
    add_limit_arguments(parser)


def overrides_from_args(args: argparse.Namespace) -> dict:
    """The ``[sweep]`` keys ``--reps``, ``--duration`` and ``--seed`` replace (those given),
    each checked in one line that names the option."""
    values = {"reps": check_reps_option(args.reps),
              "duration": check_duration_option(args.duration),
              "seed": check_seed_option(args.seed)}
    settings_with_duration(DEFAULT_SETTINGS, values["duration"])
    return {k: v for k, v in values.items() if v is not None}


#: one character per verdict in the command's table
VERDICT_MARKS = {"holds": "+", "holds but negligible": "~", "does not hold": "-",
                 "reversed": "!", "not evaluated": "."}


def format_claims(dataset) -> str:
    """Per point its label and the verdict of every claim, as a fixed-width table."""
    inverse = {c: v for v, c in verdict_codes().items()}
    keys = [str(k) for k in dataset["claim"].values]
    lines = [f"claims: {', '.join(f'{i + 1} {k}' for i, k in enumerate(keys))}",
             "verdicts: " + ", ".join(f"{m} {v}" for v, m in VERDICT_MARKS.items())
             + " (other codes: their number)"]
    short = VERDICT_MARKS
    factors = [n for n in dataset.coords if dataset[n].dims == ("point",) and n != "point"]
    for p in range(dataset.sizes["point"]):
        marks = "".join(short.get(inverse.get(int(c), ""), str(int(c)))
                        for c in dataset["claim_verdict"].values[p])
        label = ", ".join(f"{n}={dataset[n].values[p]}" for n in factors) or "base"
        lines.append(f"{p:>5} {marks}  {label}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    check_workers(args.workers)
    connect_timeout = check_seconds(args.connect_timeout, "--connect-timeout")
    wait_workers = check_seconds(args.wait_workers, "--wait-workers")
    spec = parse_sweep(args.file, overrides_from_args(args))
    limits = limits_from_args(args)
    t0 = time.perf_counter()
    ds = run_sweep(spec, args.out, scheduler=args.scheduler, workers=args.workers,
                   task_lanes=args.task_lanes, connect_timeout=connect_timeout,
                   wait_workers=wait_workers, **limits)
    print(format_claims(ds))
    n_div = int(np.nansum(ds["diverged"].values))
    print(f"\n{ds.sizes['point']} points, {ds.sizes['task']} tasks, design {spec.design}, "
          f"seed {spec.seed}: {fixed(time.perf_counter() - t0, 1)} s")
    print(f"wrote {Path(args.out) / STORE_NAME}")
    if n_div:
        print(f"warning: {n_div} run(s) diverged (metrics NaN, see the 'diverged' variable)")
    return 0
