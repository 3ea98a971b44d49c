"""``indindo frequency``: observer vs filter in the frequency domain; the section, its
figures and (``--json``) every number."""

from __future__ import annotations

import argparse
from pathlib import Path

from indindo.blocks.parameters import DEFAULT_SETTINGS

from ..format import general
from ..frequency import summary
from ..outputs import atomic_savefig, write_json
from ..report.frequency import write_section
from ..report.frequency_figures import bode_figure, gap_figure, law_bode_figure
from .analysis_options import add_output_options

__all__ = ["configure", "run"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Options of ``indindo frequency``."""
    add_output_options(parser, "frequency")
    parser.add_argument("--noise-steps", type=int, default=1_000_000,
                        help="length of the noise-only runs [steps] (default 1e6)")


def run(args: argparse.Namespace) -> int:
    """Compute, write figures, the JSON and the Markdown section."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    s = summary(DEFAULT_SETTINGS, n_noise_steps=int(args.noise_steps))
    atomic_savefig(bode_figure(DEFAULT_SETTINGS), out / "frequency_bode.png", dpi=120)
    atomic_savefig(gap_figure(DEFAULT_SETTINGS), out / "frequency_gap.png", dpi=120)
    atomic_savefig(law_bode_figure(DEFAULT_SETTINGS), out / "frequency_laws.png", dpi=120)
    path = write_section(out, s)
    write_json(args.json, s)
    e = s["estimators"]
    print(f"bandwidth factor (filter / observer): force "
          f"{general(e['bandwidth_factor_force'], 4)}, torque "
          f"{general(e['bandwidth_factor_torque'], 4)}; section {path}")
    return 0
