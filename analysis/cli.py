"""``indindo``: the entry point of every job.

Each sub-command lives in its own module, which provides
``configure(parser: argparse.ArgumentParser) -> None`` and ``run(args) -> int``.
Modules are imported only when their command runs, so ``indindo --help`` is quick.
"""

from __future__ import annotations

import argparse
import importlib
import sys

#: sub-command -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "simulate": ("indindo.analysis.run_case",
                 "simulate one case with either engine and print its metrics"),
    "campaign": ("indindo.analysis.campaign",
                 "run the Monte Carlo campaign and write metrics.csv, summary.csv"),
    "equivalence": ("indindo.analysis.symbolic",
                    "derive and check the INDI / NDI+NDO equivalence gap (sympy)"),
    "frequency": ("indindo.analysis.frequency", "observer vs filter in the frequency domain"),
    "linear": ("indindo.analysis.linear", "closed-loop linearisation and mismatch stability map"),
    "report": ("indindo.analysis.report", "run everything and write the report"),
    "bench": ("indindo.analysis.bench", "measure engine speed, campaign wall time and memory"),
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(
        prog="indindo", description="INDI vs NDI+NDO on a fully actuated hexarotor.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module)
        if argv[:1] == [name]:
            importlib.import_module(module).configure(p)
    args = parser.parse_args(argv)
    try:
        return int(importlib.import_module(args._module).run(args) or 0)
    except ValueError as exc:  # bad input: a clear message, no traceback
        print(f"indindo {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
