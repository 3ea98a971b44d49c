"""``indindo margins``: loop margins at the plant input of every law, the simulated delay
and effectiveness limits and the rotor noise; the section, ``data/margins.csv`` and
(``--json``) every number."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from indindo.blocks.parameters import DEFAULT_SETTINGS

from ..margins import DELAY_HORIZON_S, N_FREQUENCIES, NOISE_DURATION_S, summary
from ..outputs import write_json
from ..progress import Progress
from ..report.margins import write_section
from .analysis_options import add_output_options

__all__ = ["configure", "run"]


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return value


def configure(parser: argparse.ArgumentParser) -> None:
    """Options of ``indindo margins``."""
    add_output_options(parser, "margins")
    parser.add_argument("--no-simulate", action="store_true",
                        help="skip the simulated delay, gain and noise checks")
    parser.add_argument("--sample-time", type=_positive, default=None,
                        help="control sample time [s] (default: the paper's 1e-4)")
    parser.add_argument("--delay-horizon", type=_positive, default=DELAY_HORIZON_S,
                        help=f"length of each command-latency run [s] (default "
                             f"{DELAY_HORIZON_S:g})")
    parser.add_argument("--frequencies", type=int, default=N_FREQUENCIES,
                        help=f"points of the frequency grid (default {N_FREQUENCIES})")
    parser.add_argument("--noise-duration", type=_positive, default=NOISE_DURATION_S,
                        help=f"length of each rotor-noise run [s] (default "
                             f"{NOISE_DURATION_S:g})")


def run(args: argparse.Namespace) -> int:
    """Compute, write the CSV, the JSON and the Markdown section."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    settings = DEFAULT_SETTINGS if args.sample_time is None else replace(
        DEFAULT_SETTINGS, sample_time=args.sample_time)
    s = summary(settings, simulate=not args.no_simulate, delay_horizon_s=args.delay_horizon,
                noise_duration_s=args.noise_duration,
                n_frequencies=args.frequencies, progress=Progress("margins"))
    path = write_section(out, settings, s=s)
    write_json(args.json, s)
    print(f"margins: section {path}, table {out / 'data' / 'margins.csv'}")
    return 0
