"""Shared plumbing of the analysis commands: output options, Markdown and JSON files."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_output_options(parser: argparse.ArgumentParser, section: str) -> None:
    """``--json FILE`` and ``--out DIR`` (default "reports") of an analysis command."""
    parser.add_argument("--json", type=Path, default=None, help="write the key numbers here")
    parser.add_argument("--out", type=Path, default=Path("reports"),
                        help=f"directory for figures and {section}.md (default: reports)")


def write_markdown(out_dir: Path, name: str, text: str) -> Path:
    """Write ``out_dir/<name>.md`` (creating the folder) and return its path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{name}.md"
    path.write_text(text)
    return path


def write_json(path: Path | None, data: dict) -> None:
    """Write ``data`` as indented JSON to ``path`` (nothing when path is None)."""
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(data, indent=2))
