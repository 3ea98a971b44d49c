"""``indindo report``: run everything and write the report (``analysis.report.build``).

The options in force are printed in the report as one command line (``command_line``),
without ``--out`` and the options that say where the studies ran (``EXECUTION_OPTIONS``:
those go to ``run_info.md`` only, ``execution_line``), so two runs of the same options
give the same report wherever they ran.
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from indindo.diagrams import registry

from ..campaign.options import (add_campaign_arguments, add_limit_arguments, cases_and_settings,
                                controllers_from_args, limits_from_args)
from ..format import fixed
from ..report.ablations import VARIANTS
from ..report.analyses import SECTIONS
from ..report.build import (DEFAULT_HISTORY_CASE, QUICK_DURATION, QUICK_REPS, STUDY_CHOICES,
                            build_report, check_study_options, quick_settings)
from ..studies.cluster import DEFAULT_CONNECT_TIMEOUT, DEFAULT_WAIT_WORKERS, check_seconds

__all__ = ["EXECUTION_OPTIONS", "check_scheduler", "command_line", "configure",
           "execution_line", "run", "workers_option"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Options of ``indindo report``."""
    add_campaign_arguments(parser)
    add_limit_arguments(parser)
    parser.add_argument("--out", type=Path, default=Path("out/report"),
                        help="output folder (default out/report; make report writes reports/)")
    parser.add_argument("--quick", action="store_true",
                        help=f"{QUICK_DURATION} s horizon and {QUICK_REPS} realisations "
                             "(for tests)")
    parser.add_argument("--case", default=None,
                        help=f"case of the time histories (default {DEFAULT_HISTORY_CASE})")
    parser.add_argument("--no-ablations", action="store_true",
                        help=f"skip the {len(VARIANTS)} ablation campaigns")
    parser.add_argument("--no-sections", action="store_true",
                        help="skip the analyses of the other modules")
    parser.add_argument("--laws", default=None,
                        help="comma-separated controllers of the comparison of every law "
                             "(default: every registered one, `indindo controllers`)")
    parser.add_argument("--studies", default=None, metavar="{" + ",".join(STUDY_CHOICES) + "}",
                        help="sizes of the three sweep studies (trade-off, verdicts, "
                             "mismatch map; MODEL.md S17): the report preset (default), the "
                             "cluster preset, the quick one (the default with --quick) or "
                             "none")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="address of a running Dask scheduler for the studies "
                             "(tcp://host:8786); default: a LocalCluster on this machine")
    parser.add_argument("--workers", default=None, metavar="N",
                        help="the studies' LocalCluster worker processes (default: one per "
                             "core; with --quick 0: in this process), or with --scheduler "
                             "how many of its workers; the results do not depend on it")
    parser.add_argument("--connect-timeout", type=float, default=None, metavar="S",
                        help="give up reaching --scheduler after S seconds (default "
                             f"{DEFAULT_CONNECT_TIMEOUT:g})")
    parser.add_argument("--wait-workers", type=float, default=None, metavar="S",
                        help="wait at most S seconds for a worker of --scheduler (default "
                             f"{DEFAULT_WAIT_WORKERS:g})")
    parser.add_argument("--sweep-dir", type=Path, default=None, metavar="DIR",
                        help="folder (outside --out) of the studies' resumable Zarr stores; "
                             "default: kept in memory, nothing written")


def _shown(value: object) -> str:
    """An option value as the report prints it: a path relative, never absolute."""
    if isinstance(value, Path) and value.is_absolute():
        try:
            return value.relative_to(Path.cwd()).as_posix()
        except ValueError:
            return value.name
    return str(value)


#: options that say where and how the run ran, not what it computed (run_info.md only)
EXECUTION_OPTIONS = ("scheduler", "workers", "sweep_dir", "connect_timeout", "wait_workers")


def _options(args: argparse.Namespace, keep) -> list[str]:
    parts = []
    for name, value in vars(args).items():
        if name.startswith("_") or not keep(name) or value is None or value is False:
            continue
        parts.append("--" + name.replace("_", "-"))
        if value is not True:
            parts.append(shlex.quote(_shown(value)))
    return parts


def command_line(args: argparse.Namespace, command: str = "report") -> str:
    """The options in force as one command line, ``--out`` and ``EXECUTION_OPTIONS`` left
    out (they change no number of the report; ``execution_line`` gives them).

    Built from the parsed options (not ``sys.argv``), so the report reads the same
    whether it was started from a shell or through ``main([...])``.
    """
    skip = ("command", "out", *EXECUTION_OPTIONS)
    return " ".join(["indindo", command, *_options(args, lambda n: n not in skip)])


def execution_line(args: argparse.Namespace) -> str:
    """The ``EXECUTION_OPTIONS`` given, as command-line options (for ``run_info.md``)."""
    return " ".join(_options(args, lambda n: n in EXECUTION_OPTIONS))


def check_scheduler(scheduler: str, connect_timeout: float | None = None,
                    wait_workers: float | None = None) -> None:
    """Reach ``--scheduler`` and see it has a worker before any campaign runs: a cluster
    that fails is one line (``studies.cluster.ClusterError``) before anything is written."""
    from ..studies.cluster import connect, wait_for_workers

    timeout = DEFAULT_CONNECT_TIMEOUT if connect_timeout is None else connect_timeout
    wait = DEFAULT_WAIT_WORKERS if wait_workers is None else wait_workers
    check_seconds(timeout, "--connect-timeout")
    check_seconds(wait, "--wait-workers")
    client = connect(scheduler, timeout)
    try:
        wait_for_workers(client, wait)
    finally:
        client.close()


def workers_option(text: str | int | None) -> int | None:
    """``--workers`` as an integer >= 0 (None: not given); else a one-line ValueError."""
    if text is None or (isinstance(text, int) and not isinstance(text, bool)):
        value = text
    else:
        try:
            value = int(str(text).strip())
        except ValueError:
            raise ValueError(f"--workers must be an integer >= 0, got {text!r}") from None
    if value is not None and value < 0:
        raise ValueError(f"--workers must be an integer >= 0, got {text!r}")
    return value


def run(args: argparse.Namespace) -> int:
    # the studies' options first: a bad one is refused before any campaign runs
    studies = args.studies if args.studies is not None else (
        "quick" if args.quick else "report")
    workers = workers_option(args.workers)
    preset, _ = check_study_options(studies, scheduler=args.scheduler, workers=workers,
                                    sweep_dir=args.sweep_dir, out=args.out)
    if preset is not None and args.scheduler is not None:
        check_scheduler(args.scheduler, args.connect_timeout, args.wait_workers)
    controllers, reference = controllers_from_args(args)
    laws = None
    if args.laws is not None:
        try:
            laws = registry.parse_controllers(args.laws)
        except ValueError as exc:
            raise ValueError(f"--laws: {exc}") from None
    cases, settings = cases_and_settings(args)
    reps = args.reps
    if args.quick:
        settings = quick_settings(settings)
        reps = QUICK_REPS if reps is None else reps
    path = build_report(cases, settings, args.out, controllers=controllers, laws=laws,
                        reference=reference, reps=reps, seed=args.seed,
                        engine=args.engine, history_case=args.case,
                        ablations=not args.no_ablations,
                        sections=() if args.no_sections else SECTIONS,
                        command=command_line(args), limits=limits_from_args(args),
                        studies=studies, scheduler=args.scheduler, workers=workers,
                        sweep_dir=args.sweep_dir, execution=execution_line(args))
    size = sum(p.stat().st_size for p in Path(args.out).rglob("*") if p.is_file())
    print(f"wrote {path} ({fixed(size / 1e6, 2)} MB in {args.out})")
    return 0
