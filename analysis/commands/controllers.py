"""``indindo controllers``: the registry, one line per controller (key, label, what it reads)."""

from __future__ import annotations

import argparse

__all__ = ["configure", "lines", "run"]


def configure(parser: argparse.ArgumentParser) -> None:
    """``indindo controllers`` has no options."""


def lines() -> list[str]:
    """``key  label  reads: ...`` for every registered controller, in registry order."""
    from indindo.diagrams import controllers as _builtin  # noqa: F401  (registers them)
    from indindo.diagrams import registry

    entries = registry.entries()
    w_key = max(len(e.key) for e in entries)
    w_label = max(len(e.label) for e in entries)
    return [f"{e.key:<{w_key}}  {e.label:<{w_label}}  reads: {', '.join(e.reads)}"
            for e in entries]


def run(args: argparse.Namespace) -> int:
    print("\n".join(lines()))
    return 0
