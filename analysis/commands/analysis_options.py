"""The output options of the analysis commands (``equivalence``, ``frequency``, ``linear``)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["DEFAULT_OUT", "add_output_options"]

#: where the analysis commands write unless told otherwise (git-ignored; the committed
#: report is written with an explicit ``--out reports``)
DEFAULT_OUT = Path("out")


def add_output_options(parser: argparse.ArgumentParser, section: str) -> None:
    """``--json FILE`` and ``--out DIR`` (default "out") of an analysis command."""
    parser.add_argument("--json", type=Path, default=None, help="write the key numbers here")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help=f"directory for figures and {section}.md (default: {DEFAULT_OUT})")
