"""``indindo equivalence``: derive and check the INDI / NDI+NDO equivalence gap (sympy),
print every check, write the section (and ``--json``); exit 1 when a check fails."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from indindo.blocks.parameters import DEFAULT_SETTINGS

from ..format import fixed, general, scientific
from ..outputs import atomic_write
from ..report.equivalence import write_section
from ..symbolic import run_all
from .analysis_options import DEFAULT_OUT

__all__ = ["configure", "run"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Options of ``indindo equivalence``."""
    parser.add_argument("--json", metavar="FILE", type=Path, default=None,
                        help="also write the checks and numbers as JSON")
    parser.add_argument("--out", metavar="DIR", type=Path, default=DEFAULT_OUT,
                        help=f"directory of the Markdown section (default: {DEFAULT_OUT})")
    parser.add_argument("--steps", type=int, default=400,
                        help="control steps of each shadow run (default: 400)")


def run(args: argparse.Namespace) -> int:
    """Print the derivation and checks, write the section (and JSON); 0 when all pass."""
    if args.steps < 2:
        raise ValueError(f"--steps must be >= 2, got {args.steps!r}")
    results = run_all(DEFAULT_SETTINGS, args.steps)
    for c in results["checks"]:
        print(f"[{'ok' if c['passed'] else 'FAIL'}] {c['key']:10s} {c['title']}  "
              f"({c['method']}; {fixed(c['seconds'], 2)} s)\n      assumption: {c['assumption']}")
    al = results["allocation"]
    print("det F =", " * ".join(f"({f})" for f in al["det_factors"]))
    print(f"det F at ({general(al['alpha_deg'])}, {general(al['beta_deg'])}) deg: sympy "
          f"{scientific(al['det_symbolic'], 6)}, numpy {scientific(al['det_numpy'], 6)}, "
          f"rank {al['rank']}")
    for b, alphas in al["under_actuated_alpha_deg_by_beta_deg"].items():
        print(f"under-actuated at beta = {b} deg: alpha =",
              ", ".join(fixed(a, 4) for a in alphas), "deg")
    for r in results["gap"]:
        print(f"{r['label']:46s} max gap {scientific(r['max_gap'], 3)}  formula abs err "
              f"{scientific(r['formula_abs_error'], 2)} rel "
              f"{scientific(r['formula_rel_error'], 2)}  parts rel "
              f"{scientific(r['parts_rel_error'], 2)}")
    path = write_section(args.out, results)
    print(f"wrote {path}")
    if args.json is not None:
        atomic_write(args.json, json.dumps(results, indent=2, default=float))
        print(f"wrote {args.json}")
    return 0 if results["all_passed"] else 1
