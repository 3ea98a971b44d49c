"""``indindo linear``: closed-loop linearisation and the mismatch stability map; the
section, its figures and (``--json``) every number."""

from __future__ import annotations

import argparse
from pathlib import Path

from indindo.blocks.parameters import DEFAULT_SETTINGS

from ..linear import summary
from ..outputs import atomic_savefig, write_json
from ..progress import Progress
from ..report.linear import write_section
from ..report.linear_figures import disturbance_figure, stability_map_figure
from .analysis_options import add_output_options

__all__ = ["configure", "run"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Options of ``indindo linear``."""
    add_output_options(parser, "linear")
    parser.add_argument("--grid", type=int, default=22,
                        help="points per axis of the stability map (default 22)")
    parser.add_argument("--no-simulate", action="store_true",
                        help="skip the time-simulation checks")


def run(args: argparse.Namespace) -> int:
    """Compute, write figures, the JSON and the Markdown section."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    s = summary(DEFAULT_SETTINGS, grid=args.grid, simulate=not args.no_simulate,
                progress=Progress("linear"))
    atomic_savefig(stability_map_figure(s), out / "linear_stability_map.png", dpi=120)
    atomic_savefig(disturbance_figure(DEFAULT_SETTINGS), out / "linear_disturbance.png", dpi=120)
    path = write_section(out, s)
    data = {k: v for k, v in s.items() if k != "_maps"}
    data["stability_map"] = dict(s["stability_map"], spectral_radius=s["_maps"])
    write_json(args.json, data)
    print(f"linear: section {path}")
    return 0
