"""Differences of two means with their standard errors: paired, or Welch's unpaired.

The claims (``analysis.claims``) compare the per-realisation metrics of two controllers in
one case (paired: both see the same wind and noise) and of two cases (unpaired: other
streams). A case with a single realisation (the deterministic nominal case) is a value, not
a sample: a comparison with it is a one-sample test of the other side's realisations
against that value (``one_sample_difference``; ``unpaired_difference`` picks it), never
Welch's with ``n = 1``. A ``Difference`` holds the means, their difference, its standard error and
degrees of freedom; it is significant when ``|t|`` reaches the two-sided Student-t
critical value at the chosen confidence (scipy.stats, imported when a quantile is first
asked for).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Difference", "one_sample_difference", "paired_difference", "ratio",
           "relative_difference", "student_t_critical", "unpaired_difference",
           "welch_difference"]


def student_t_critical(confidence: float, dof: float) -> float:
    """Two-sided Student-t critical value at ``confidence`` with ``dof`` degrees of freedom."""
    from scipy import stats  # seconds at a cold start; only when a claim is decided

    return float(stats.t.ppf(0.5 + confidence / 2.0, dof))


@dataclass(frozen=True)
class Difference:
    """A difference of two means with its standard error (paired or Welch)."""

    kind: str          # "paired", "Welch" or "one-sample"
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


def one_sample_difference(x: np.ndarray, value: float, dropped: int = 0) -> Difference:
    """``mean(x) - value`` with ``value`` a fixed number (one deterministic realisation):
    ``s.d.(x) / sqrt(n)``, ``n - 1`` dof; ``n_b`` is 1, the single value."""
    n = x.size
    se = float(np.std(x, ddof=1) / math.sqrt(n)) if n > 1 else 0.0
    return Difference("one-sample", float(x.mean()), float(value), float(x.mean() - value),
                      se, float(max(n - 1, 1)), n, 1, dropped)


def unpaired_difference(x: np.ndarray, y: np.ndarray, dropped: int = 0) -> Difference:
    """``mean(x) - mean(y)`` of two independent samples: Welch's, or, when one side is a
    single realisation, the one-sample test of the other side against it (the sign and
    the sides kept: ``mean_a`` is always ``x``'s)."""
    if y.size == 1 and x.size > 1:
        return one_sample_difference(x, float(y[0]), dropped)
    if x.size == 1 and y.size > 1:
        st = one_sample_difference(y, float(x[0]), dropped)
        return Difference("one-sample", st.mean_b, st.mean_a, -st.diff, st.se, st.dof,
                          1, st.n_a, dropped)
    return welch_difference(x, y, dropped)


def ratio(a: float, b: float, floor: float = 0.0) -> float:
    """``a / b``; NaN when ``|b|`` is at most ``floor`` (no ratio to rounding noise) or
    either is not finite."""
    if not (math.isfinite(a) and math.isfinite(b)) or abs(b) <= floor or b == 0:
        return math.nan
    return a / b
