"""The end of the report: ``run_info.md`` (what varies between runs) and the list of files."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Mapping

from ..format import fixed
from ..outputs import atomic_write, git_commit, machine_kind
from .context import RUN_INFO, ReportContext, SectionOutput, section

__all__ = ["files_markdown", "run_info_markdown", "write_files"]


def files_markdown(out: Path, since: float) -> list[str]:
    """The list of files of ``out`` written since ``since`` (``time.time()``).

    No sizes: a table's or figure's bytes depend on the last bits of its numbers, which
    differ between CPU kinds, and the list is part of the report's text.

    A file an earlier run left in the folder (e.g. a figure since renamed) is counted,
    not listed as part of this report; ``report.md`` itself and hidden files are skipped.
    """
    files = [p for p in sorted(out.rglob("*"))
             if p.is_file() and p.name != "report.md" and not p.name.startswith(".")]
    lines, n_stale = [], 0
    for p in files:
        if p.stat().st_mtime < since:
            n_stale += 1
            continue
        rel = p.relative_to(out).as_posix()
        lines.append(f"- [{rel}]({rel})" + (" (varies between runs)" if rel == RUN_INFO
                                             else ""))
    if n_stale:
        lines.append(f"\n{n_stale} other file(s) in this folder were not written by this run "
                     "and are not part of this report.")
    return lines


def run_info_markdown(command: str, out: Path, commit: str, wall: Mapping[str, float],
                      machine: Mapping[str, str] | None = None) -> str:
    """``run_info.md``: what varies between two runs of the same code, settings and seed.

    Parameters
    ----------
    command : the command of the run (without ``--out``).
    out : the output folder, as given.
    commit : git commit of the code at run time.
    wall : wall time [s] per stage.
    machine : the CPU kind and the BLAS (``outputs.machine_kind``): the data files' last
        bits are the same on machines of the same CPU kind.
    """
    lines = ["# Run information (varies between runs)\n",
             "Wall times, the git commit, the output folder and the machine of the run that "
             "wrote this folder. No other file of the folder holds a time, a date, a host "
             "name or an absolute path. The data files' values are bitwise the same when a "
             "machine of the same CPU kind reruns the command; on another kind their last "
             "bits may differ.\n",
             "| item | value |", "|---|---|",
             f"| command | `{command} --out {shlex.quote(str(out))}` |",
             f"| git commit (at run time) | {commit} |"]
    machine = dict(machine or {})
    for key, label in (("cpu_kind", "CPU kind (LLVM host CPU, what numba compiles for)"),
                       ("vector_extension", "widest vector extension"),
                       ("machine", "architecture"), ("blas", "BLAS of NumPy")):
        if key in machine:
            lines.append(f"| {label} | {machine[key]} |")
    lines += [f"| wall time: {k} | {fixed(v, 1)} s |" for k, v in wall.items()]
    return "\n".join(lines) + "\n"


def write_files(ctx: ReportContext, since: float, wall: Mapping[str, float]) -> SectionOutput:
    """``run_info.md``, then the list of the files this run wrote (which names it).

    ``since``: the ``time.time()`` before which a file is an earlier run's; ``wall``: the
    wall time [s] per stage, for ``run_info.md``.
    """
    # the execution options (where the studies ran) change no number: named here only
    command = " ".join(c for c in (ctx.command, ctx.execution) if c)
    info = atomic_write(ctx.out / RUN_INFO,
                        run_info_markdown(command, ctx.out,
                                          git_commit(short=True) or "unknown", wall,
                                          machine_kind()))
    return section(["## Files\n", *files_markdown(ctx.out, since)], [info])
