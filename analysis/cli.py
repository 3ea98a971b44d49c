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


def check_output_paths(args: argparse.Namespace) -> None:
    """Check ``--out`` (a writable folder) and ``--json`` (a writable file) before any work."""
    from .outputs import check_out_dir, check_out_file

    if getattr(args, "out", None) is not None:
        check_out_dir(args.out, "--out")
    if getattr(args, "json", None) is not None:
        check_out_file(args.json, "--json")


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    """Run ``indindo COMMAND ...``; the exit code: 0, 2 for bad input, 130 when interrupted."""
    try:
        return _main(argv)
    except KeyboardInterrupt:  # Ctrl-C: one line, no traceback, the shell's code for SIGINT
        if sys.stderr.isatty():
            sys.stderr.write("\n")  # leave a progress bar's line
        print("interrupted", file=sys.stderr)
        return 130


def _main(argv: list[str] | None) -> int:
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
        check_output_paths(args)
        return int(importlib.import_module(args._module).run(args) or 0)
    except ValueError as exc:  # bad input: a clear message, no traceback
        print(f"indindo {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
