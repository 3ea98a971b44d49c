"""``indindo campaign``: run the Monte Carlo campaign, write its tables and manifest, print
the summary."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from ..campaign.cases import steady_state_note
from ..campaign.options import (add_campaign_arguments, add_limit_arguments,
                                add_reference_arguments, cases_and_settings,
                                controllers_from_args, limits_from_args)
from ..campaign.run import (campaign_manifest, reference_column, row_reference, run_campaign,
                            write_tables)
from ..format import fixed, general, scientific
from ..outputs import MANIFEST_NAME
from ..progress import Progress, say_if_compiling

__all__ = ["configure", "format_summary", "run", "seeds_line"]


def format_summary(summary: Sequence[dict], notes: Sequence[str] = ()) -> str:
    """The summary as a fixed-width text table, with a ``note:`` line per note.

    ``rms_dw`` is the paper pair's; the last column, when the rows carry it, is each
    controller's difference from the reference (``vs <reference>``).
    """
    reference = row_reference(summary)
    vs = f"{'vs ' + reference:>11}" if reference is not None else ""
    head = (f"{'case':<16} {'controller':<8} {'reps':>4} {'div':>3} {'rms_p [m]':>11} "
            f"{'rms_R':>11} {'rms_p_ss':>11} {'rms_R_ss':>11} {'energy':>11} {'rms_dw':>11}"
            + (f" {vs}" if vs else ""))
    lines = [head, "-" * len(head)]
    for s in summary:
        line = (f"{s['case']:<16} {s['controller']:<8} {s['n_reps']:>4} "
                f"{s['n_diverged']:>3} {scientific(s['rms_p'], 4):>11} "
                f"{scientific(s['rms_R'], 4):>11} {scientific(s['rms_p_ss'], 4):>11} "
                f"{scientific(s['rms_R_ss'], 4):>11} {general(s['energy'], 5):>11} "
                f"{scientific(s['rms_dw'], 4):>11}")
        if reference is not None:
            line += f" {scientific(s[reference_column(reference)], 4):>11}"
        lines.append(line)
    lines += [f"note: {note}" for note in notes]
    return "\n".join(lines)


def seeds_line(case_seeds: dict[str, int]) -> str:
    """``seed 0`` when every case used the same seed, else the seed of each case."""
    seeds = set(case_seeds.values())
    if len(seeds) == 1:
        return f"seed {seeds.pop()}"
    return "seeds " + ", ".join(f"{name} {s}" for name, s in case_seeds.items())


def configure(parser: argparse.ArgumentParser) -> None:
    add_campaign_arguments(parser)
    add_reference_arguments(parser)
    add_limit_arguments(parser)
    parser.add_argument("--out", type=Path, default=Path("out/campaign"),
                        help="folder for metrics.csv, summary.csv and manifest.json "
                             "(default out/campaign)")


def run(args: argparse.Namespace) -> int:
    controllers, reference = controllers_from_args(args)  # before the cases are resolved
    cases, settings = cases_and_settings(args)
    limits = limits_from_args(args)
    note = steady_state_note(settings)
    if note:
        print(f"note: {note}", file=sys.stderr)
    say_if_compiling(args.engine)
    result = run_campaign(cases, settings, controllers=controllers, reference=reference,
                          reps=args.reps, seed=args.seed, engine=args.engine,
                          progress=Progress(f"campaign ({args.engine})"), **limits)
    metrics_path, summary_path = write_tables(result, args.out,
                                              manifest=campaign_manifest(result))
    print(format_summary(result.summary, result.notes))
    print(f"\n{result.n_lanes} runs ({', '.join(controllers)}; reference {reference}) of "
          f"{settings.n_steps} steps, engine {args.engine}, "
          f"{seeds_line(result.case_seeds)}: {fixed(result.wall_time, 1)} s")
    print(f"wrote {metrics_path}, {summary_path} and {Path(args.out) / MANIFEST_NAME}")
    n_div = sum(s["n_diverged"] for s in result.summary)
    if n_div:
        print(f"warning: {n_div} run(s) diverged (metrics NaN, see the 'diverged' column)")
    return 0
