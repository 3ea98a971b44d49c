"""Shared plumbing of the analysis commands: output options, Markdown and JSON files."""

from __future__ import annotations

import argparse
from pathlib import Path

from .outputs import atomic_write

#: where the analysis commands write unless told otherwise (git-ignored; the committed
#: report is written with an explicit ``--out reports``)
DEFAULT_OUT = Path("out")


def add_output_options(parser: argparse.ArgumentParser, section: str) -> None:
    """``--json FILE`` and ``--out DIR`` (default "out") of an analysis command."""
    parser.add_argument("--json", type=Path, default=None, help="write the key numbers here")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help=f"directory for figures and {section}.md (default: {DEFAULT_OUT})")


def write_markdown(out_dir: Path, name: str, text: str) -> Path:
    """Write ``out_dir/<name>.md`` atomically (creating the folder) and return its path."""
    return atomic_write(Path(out_dir) / f"{name}.md", text)


