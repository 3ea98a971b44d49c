"""The per-realisation rows the claims read (``analysis.claims``), by case and controller.

``Realisations`` keeps the rows of the paper's pair by (case, controller) and realisation;
a diverged realisation or a non-finite value reads as NaN, and ``Missing`` says that a
case, controller or metric a claim needs is not in the rows.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from indindo.blocks.parameters import CASES
from indindo.diagrams.controllers import PAPER_CONTROLLERS

from .statistics import Difference, paired_difference

__all__ = ["Missing", "Realisations", "flag"]

INDI, NDO = PAPER_CONTROLLERS


class Missing(LookupError):
    """A case, controller or metric a claim needs is not in the rows."""


def flag(value) -> bool:
    if isinstance(value, str):
        return value.strip().lower() in ("1", "true", "1.0")
    return bool(value) and not (isinstance(value, float) and math.isnan(value))


class Realisations:
    """The paper pair's per-realisation rows by (case, controller) and ``rep``, and the
    inertia variation ``dJ`` of each case run (default: the paper's, ``CASES``)."""

    def __init__(self, rows: Sequence[dict],
                 inertia_variations: Mapping[str, float] | None = None):
        self.inertia_variations = {name: c.inertia_variation for name, c in CASES.items()}
        self.inertia_variations.update(inertia_variations or {})
        self.rows: dict[tuple[str, str], dict[int, dict]] = {}
        for row in rows:
            if row["controller"] in PAPER_CONTROLLERS:
                rep = int(float(row["rep"]))
                self.rows.setdefault((row["case"], row["controller"]), {})[rep] = row

    def cases(self) -> list[str]:
        seen: list[str] = []
        for case, _ in self.rows:
            if case not in seen:
                seen.append(case)
        return seen

    def value(self, row: dict, metric: str) -> float:
        if flag(row.get("diverged", False)):
            return math.nan
        try:
            return float(row[metric])
        except (TypeError, ValueError):
            return math.nan

    def series(self, case: str, controller: str, metric: str) -> dict[int, float]:
        """rep -> value (NaN for a diverged realisation or a non-finite value)."""
        reps = self.rows.get((case, controller))
        if not reps:
            raise Missing(f"no rows for case {case!r}, controller {controller!r}")
        if not any(metric in r for r in reps.values()):
            raise Missing(f"no {metric} for case {case!r}, controller {controller!r}")
        return {rep: self.value(r, metric) for rep, r in sorted(reps.items())}

    def finite(self, case: str, controller: str, metric: str) -> tuple[np.ndarray, int]:
        """The finite values over the realisations and how many were left out."""
        s = self.series(case, controller, metric)
        v = np.array([x for x in s.values() if math.isfinite(x)])
        if v.size == 0:
            raise Missing(f"{metric} of case {case!r}, controller {controller!r} is not "
                           f"finite in any realisation")
        return v, len(s) - v.size

    def pairs(self, case: str, metric: str, a: str = NDO, b: str = INDI
              ) -> tuple[np.ndarray, np.ndarray, int]:
        """Values of ``a`` and ``b`` over the realisations both completed, paired by rep."""
        sa, sb = self.series(case, a, metric), self.series(case, b, metric)
        reps = sorted(set(sa) | set(sb))
        both = [r for r in reps if math.isfinite(sa.get(r, math.nan))
                and math.isfinite(sb.get(r, math.nan))]
        if not both:
            raise Missing(f"no realisation of case {case!r} with a finite {metric} for "
                           f"both {a!r} and {b!r}")
        return (np.array([sa[r] for r in both]), np.array([sb[r] for r in both]),
                len(reps) - len(both))

    def paired(self, case: str, metric: str, a: str = NDO, b: str = INDI) -> Difference:
        return paired_difference(*self.pairs(case, metric, a, b))

    def gaps(self, case: str, metric: str) -> tuple[np.ndarray, int]:
        """Per-realisation paired gaps m_NDO - m_INDI of a case."""
        a, b, dropped = self.pairs(case, metric)
        return a - b, dropped
