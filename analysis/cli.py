"""``indindo``: the entry point of every job.

Each sub-command lives in its own module (``analysis.commands``), which provides
``configure(parser: argparse.ArgumentParser) -> None`` and ``run(args) -> int``
(``"module:name"`` names an object of a module that provides them). A command's module
is imported only when that command runs, and imports only what the command uses, so
``indindo --help`` and ``indindo controllers`` start at once.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import sys

__all__ = ["COMMANDS", "check_controller_arguments", "check_output_paths",
           "check_vehicle_arguments", "main"]

#: sub-command -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "simulate": ("indindo.analysis.commands.simulate",
                 "simulate one case with either engine and print its metrics"),
    "campaign": ("indindo.analysis.commands.campaign",
                 "run the Monte Carlo campaign and write metrics.csv, summary.csv"),
    "equivalence": ("indindo.analysis.commands.equivalence",
                    "derive and check the INDI / NDI+NDO equivalence gap (sympy)"),
    "frequency": ("indindo.analysis.commands.frequency",
                  "observer vs filter in the frequency domain"),
    "linear": ("indindo.analysis.commands.linear",
               "closed-loop linearisation and mismatch stability map"),
    "margins": ("indindo.analysis.commands.margins",
                "loop margins at the plant input, latency, effectiveness and rotor noise"),
    "report": ("indindo.analysis.commands.report", "run everything and write the report"),
    "bench": ("indindo.analysis.bench", "measure engine speed, campaign wall time and memory"),
    "sweep": ("indindo.analysis.commands.sweep",
              "run a sweep file (factors x design) on Dask into a resumable Zarr store"),
    "controllers": ("indindo.analysis.commands.controllers",
                    "list the registered controllers: key, label, the signals each reads"),
}


def _command(target: str):
    """The module (or ``module:name`` object) with ``configure`` and ``run``."""
    module, _, name = target.partition(":")
    loaded = importlib.import_module(module)
    return getattr(loaded, name) if name else loaded


def check_controller_arguments(args: argparse.Namespace) -> None:
    """Check ``--controllers`` / ``--reference`` against the registry before any work."""
    if hasattr(args, "controllers"):
        from .campaign.options import controllers_from_args

        controllers_from_args(args)


def check_vehicle_arguments(args: argparse.Namespace) -> None:
    """Check ``--vehicle`` and the vehicle part options (MODEL.md S16) before any work."""
    if hasattr(args, "vehicle"):
        from indindo.blocks.parameters import DEFAULT_SETTINGS

        from .campaign.options import vehicle_from_args

        vehicle_from_args(args, DEFAULT_SETTINGS)


def check_output_paths(args: argparse.Namespace) -> None:
    """Prove ``--out`` and ``--sweep-dir`` (writable folders) and ``--json`` (a writable
    file) before any work, by creating the folders and a probe file in each
    (``outputs.check_out_dir``)."""
    from .outputs import check_out_dir, check_out_file

    for name, option in (("out", "--out"), ("sweep_dir", "--sweep-dir")):
        if getattr(args, name, None) is not None:
            check_out_dir(getattr(args, name), option)
    if getattr(args, "json", None) is not None:
        check_out_file(args.json, "--json")


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    """Run ``indindo COMMAND ...``; the exit code: 0, 2 for bad input, 1 when the Dask
    cluster failed, 130 when interrupted."""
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
            _command(module).configure(p)
    args = parser.parse_args(argv)
    try:
        check_output_paths(args)
        check_controller_arguments(args)
        check_vehicle_arguments(args)
        command = _command(args._module)
        # what is imported lives to the exit: the collector's full passes need not scan it
        # again (a tenth of a second of a campaign command), nor, once the command is
        # done, the exit's
        gc.freeze()
        code = int(command.run(args) or 0)
        gc.freeze()
        return code
    except ValueError as exc:  # bad input: a clear message, no traceback
        print(f"indindo {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except RuntimeError as exc:  # a Dask cluster that failed: one line, no traceback
        from .studies.cluster import ClusterError

        if not isinstance(exc, ClusterError):
            raise
        print(f"indindo {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
