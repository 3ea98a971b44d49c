"""Differences of two means with their standard errors: paired, or Welch's unpaired.

The claims (``analysis.claims``) compare the per-realisation metrics of two controllers in
one case (paired: both see the same wind and noise) and of two cases (unpaired: other
streams). A ``Difference`` holds the means, their difference, its standard error and
degrees of freedom; it is significant when ``|t|`` reaches the two-sided Student-t
critical value at the chosen confidence (scipy.stats, imported when a quantile is first
asked for).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Difference", "paired_difference", "relative_difference", "student_t_critical",
           "welch_difference"]


def student_t_critical(confidence: float, dof: float) -> float:
    """Two-sided Student-t critical value at ``confidence`` with ``dof`` degrees of freedom."""
    from scipy import stats  # seconds at a cold start; only when a claim is decided

    return float(stats.t.ppf(0.5 + confidence / 2.0, dof))


@dataclass(frozen=True)
class Difference:
    """A difference of two means with its standard error (paired or Welch)."""

    kind: str          # "paired" or "Welch"
    mean_a: float
    mean_b: float
    diff: float        # mean_a - mean_b (paired: the mean of the differences)
    se: float
    dof: float
    n_a: int
    n_b: int
    dropped: int = 0   # realisations left out (diverged or not finite)

    @property
    def t(self) -> float:
        """``diff / se``; +-inf for an exact non-zero difference, NaN for an exact zero."""
        if self.se > 0:
            return self.diff / self.se
        return math.copysign(math.inf, self.diff) if self.diff != 0 else math.nan

    def significant(self, confidence: float) -> bool:
        """``|t|`` at least the critical value (with a zero standard error: any non-zero
        difference, the sign alone decides)."""
        if self.se > 0:
            return abs(self.t) >= student_t_critical(confidence, self.dof)
        return self.diff != 0

    def half_width(self, confidence: float) -> float:
        """Half the width of the two-sided confidence interval of ``diff``."""
        return student_t_critical(confidence, self.dof) * self.se if self.se > 0 else 0.0


def paired_difference(a: np.ndarray, b: np.ndarray, dropped: int = 0) -> Difference:
    """``a - b`` paired element by element: mean, ``s.d. / sqrt(n)``, ``n - 1`` dof."""
    d = a - b
    n = d.size
    se = float(np.std(d, ddof=1) / math.sqrt(n)) if n > 1 else 0.0
    return Difference("paired", float(a.mean()), float(b.mean()), float(d.mean()), se,
                      float(n - 1), n, n, dropped)


def welch_difference(x: np.ndarray, y: np.ndarray, dropped: int = 0) -> Difference:
    """``mean(x) - mean(y)`` unpaired: Welch's standard error and Welch-Satterthwaite dof."""
    terms = [(float(np.var(v, ddof=1)) / v.size if v.size > 1 else 0.0, v.size) for v in (x, y)]
    var = sum(t for t, _ in terms)
    den = sum(t * t / (n - 1) for t, n in terms if n > 1)
    dof = var * var / den if den > 0 else 1.0
    return Difference("Welch", float(x.mean()), float(y.mean()), float(x.mean() - y.mean()),
                      math.sqrt(var), dof, x.size, y.size, dropped)


def relative_difference(diff: float, ref: float) -> float:
    """``diff / |ref|``; +-inf for a non-zero ``diff`` against a zero ``ref``, else 0."""
    if ref != 0:
        return diff / abs(ref)
    return math.copysign(math.inf, diff) if diff != 0 else 0.0
