"""A progress bar with elapsed time and ETA on stderr (one line per 10 % in a log file)."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """A progress bar with elapsed time and ETA on stderr."""

    def __init__(self, label: str, stream=None, width: int = 30):
        self.label, self.stream, self.width = label, stream or sys.stderr, width
        self.start = time.perf_counter()
        self._last_decile = -1

    def __call__(self, done: int, total: int) -> None:
        frac = done / total if total else 1.0
        elapsed = time.perf_counter() - self.start
        eta = elapsed / frac - elapsed if frac > 0 else float("nan")
        bar = "#" * int(frac * self.width)
        line = (f"{self.label} [{bar:<{self.width}}] {100 * frac:5.1f}%  "
                f"{elapsed:6.1f} s elapsed, ETA {eta:6.1f} s")
        if self.stream.isatty():
            self.stream.write("\r" + line + ("\n" if done >= total else ""))
        elif int(frac * 10) > self._last_decile:  # a log file gets one line per 10 %
            self._last_decile = int(frac * 10)
            self.stream.write(line + "\n")
        self.stream.flush()
