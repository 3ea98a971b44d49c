"""A progress bar with elapsed time and ETA on stderr (one line per 10 % in a log file), and
the line that says a long silence is the engine compiling."""

from __future__ import annotations

import importlib.util
import os
import sys
import time
from pathlib import Path

__all__ = ["COMPILE_NOTE", "Progress", "engine_cache_is_cold", "say_if_compiling"]

#: said on stderr before a run that compiles the fast engine (no compiled code on disk yet)
COMPILE_NOTE = ("compiling the fast engine's kernels (once per install, about a minute "
                "per law on one core; later runs load them in seconds)")


class Progress:
    """A progress bar with elapsed time and ETA on stderr.

    ``progress(done, total)`` with the work done so far; ``initial`` is what was done
    before this bar started (a resumed run): the ETA counts the pace of this run only.
    ``detail`` (a callable of ``done``, e.g. ``lambda d: f"{n} of {m} tasks"``) adds a
    count to the line.
    """

    def __init__(self, label: str, stream=None, width: int = 30, *, initial: float = 0,
                 detail=None):
        self.label, self.stream, self.width = label, stream or sys.stderr, width
        self.initial, self.detail = initial, detail
        self.start = time.perf_counter()
        self._last_decile = -1

    def __call__(self, done: float, total: float) -> None:
        frac = min(1.0, done / total) if total else 1.0
        elapsed = time.perf_counter() - self.start
        gained = done - self.initial
        eta = (total - done) * elapsed / gained if gained > 0 else float("nan")
        bar = "#" * int(frac * self.width)
        detail = f" {self.detail(done)}" if self.detail is not None else ""
        line = (f"{self.label} [{bar:<{self.width}}] {100 * frac:5.1f}%{detail}  "
                f"{elapsed:6.1f} s elapsed, ETA {eta:6.1f} s")
        if self.stream.isatty():
            self.stream.write("\r" + line + ("\n" if done >= total else ""))
        elif int(frac * 10) > self._last_decile:  # a log file gets one line per 10 %
            self._last_decile = int(frac * 10)
            self.stream.write(line + "\n")
        self.stream.flush()


def _cache_folders() -> list[Path]:
    """Where numba keeps the fast engine's compiled code (without importing the engine)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return [Path(os.environ["NUMBA_CACHE_DIR"])]
    spec = importlib.util.find_spec("indindo.diagrams")
    if spec is None or not spec.submodule_search_locations:
        return []
    return [Path(p) / "__pycache__" for p in spec.submodule_search_locations]


def engine_cache_is_cold() -> bool:
    """Whether numba's on-disk cache holds none of the fast engine's compiled code (a
    first run after installing or after ``make clean``)."""
    for folder in _cache_folders():
        # the generated engine modules' cache: a law's lane kernels or its lane blocks
        if folder.is_dir() and any(next(folder.rglob(pattern), None) is not None
                                   for pattern in ("law_*.nbi", "blocks_*.nbi")):
            return False
    return True


def say_if_compiling(engine: str = "fast", stream=None) -> bool:
    """One line on stderr (``COMPILE_NOTE``) when the fast engine is about to compile;
    whether it was said."""
    if engine != "fast" or not engine_cache_is_cold():
        return False
    stream = stream or sys.stderr
    stream.write(f"note: {COMPILE_NOTE}\n")
    stream.flush()
    return True
