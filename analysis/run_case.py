"""``indindo simulate``: one realisation of one case, both controllers, either engine."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES

from indindo.diagrams.metrics import rms_wrench_difference, run_metrics


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--case", default="nominal", choices=list(CASES),
                        help="paper case (default nominal)")
    parser.add_argument("--engine", choices=("fast", "control"), default="fast")
    parser.add_argument("--duration", type=float, help="horizon T [s] (default 10)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rep", type=int, default=0, help="realisation index")
    parser.add_argument("--no-sync", action="store_true", help="INDI with w_f = w_k-1 (S8)")
    parser.add_argument("--noisy-feedback", action="store_true",
                        help="feed the gyro to the outer loop and model terms (S5 option)")
    parser.add_argument("--out", type=Path, help="write both trajectories to OUT/<case>.npz")


def run(args: argparse.Namespace) -> int:
    settings = DEFAULT_SETTINGS
    if args.duration is not None:
        settings = replace(settings, duration=args.duration)
    settings = settings.with_options(synchronize=not args.no_sync,
                                     noisy_state_feedback=args.noisy_feedback)
    case = CASES[args.case]
    index = [c.name for c in PAPER_CASES].index(case.name)
    if args.engine == "fast":
        from indindo.diagrams.fast import simulate_fast as simulate
    else:
        from indindo.diagrams.simulate import simulate_control as simulate
    runs = {c: simulate(c, case, settings, seed=args.seed, case_index=index, rep=args.rep)
            for c in ("indi", "ndi_ndo")}
    print(f"case {case.name}, realisation {args.rep}, seed {args.seed}, engine {args.engine}, "
          f"{settings.n_steps} steps of {settings.sample_time} s")
    for controller, r in runs.items():
        m = run_metrics(r["e_p"], r["e_R"], r["w"], sample_time=settings.sample_time,
                        steady_state_start=settings.steady_state_start)
        values = "  ".join(f"{k}={v:.5g}" for k, v in m.items())
        print(f"  {controller:8s} {r.status:10s} {values}")
    if all(r.diverged_at is None for r in runs.values()):
        print(f"  rms_dw = {rms_wrench_difference(runs['indi']['w'], runs['ndi_ndo']['w']):.5g}")
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        path = args.out / f"{case.name}.npz"
        np.savez_compressed(path, t=runs["indi"].t, **{f"{c}_{k}": v for c, r in runs.items()
                                                      for k, v in r.signals.items()})
        print(f"wrote {path}")
    return 0
