"""Eigen-structure of a linearised loop: discrete modes and their continuous
equivalents, poles compared as clusters, the outer loop's roots (see the package's
docstring)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from indindo.blocks.parameters import Settings

from ..frequency import estimator_poles

__all__ = ["CLUSTER_RADIUS", "Modes", "OUTER_LOOP_RTOL", "ZERO_TOL", "estimator_bandwidths",
           "match_outer_loop", "mode_difference", "modes", "outer_loop_roots"]

ZERO_TOL = 1e-6                 # |z| below this: a one-step (deadbeat) mode
CLUSTER_RADIUS = 1e-4          # eigenvalues closer than this in z form one (repeated) pole
OUTER_LOOP_RTOL = 0.01          # a mode within 1 % of an outer-loop root is that root


@dataclass
class Modes:
    """Eigen-structure of a linearised discrete loop.

    ``z``: all discrete eigenvalues; ``s``: continuous equivalents ``ln(z)/Ts`` of the
    modes with ``|z| > zero_tol`` (sorted slowest first, i.e. by decreasing real part);
    ``n_zero``: modes with ``|z| <= zero_tol`` (one-step modes, reported apart).
    """

    z: np.ndarray
    s: np.ndarray
    n_zero: int
    sample_time: float

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.z)))

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    def damping(self) -> np.ndarray:
        """Damping ratio ``-Re(s)/|s|`` of each mode in ``s``."""
        return -self.s.real / np.abs(self.s)

    def natural_frequency(self) -> np.ndarray:
        """``|s|`` [rad/s]."""
        return np.abs(self.s)

    def slowest(self, n: int = 6) -> list[dict]:
        """The ``n`` slowest modes (conjugate pairs once): s, frequency, damping."""
        out, seen = [], []
        for s in self.s:
            if any(abs(s.conjugate() - t) < 1e-9 * max(1, abs(s)) for t in seen):
                continue
            seen.append(s)
            out.append({"real_rad_s": float(s.real), "imag_rad_s": float(abs(s.imag)),
                        "natural_frequency_rad_s": float(abs(s)),
                        "damping": float(-s.real / abs(s))})
            if len(out) == n:
                break
        return out


def modes(A: np.ndarray, sample_time: float, *, zero_tol: float = ZERO_TOL) -> Modes:
    """Eigenvalues of a discrete ``A`` and their continuous equivalents ``s = ln(z)/Ts``."""
    z = np.linalg.eigvals(np.asarray(A, dtype=float))
    keep = np.abs(z) > zero_tol
    s = np.log(z[keep].astype(complex)) / sample_time
    s = s[np.argsort(-s.real, kind="stable")]
    return Modes(z=z, s=s, n_zero=int(np.sum(~keep)), sample_time=sample_time)


def _clusters(z: np.ndarray, radius: float) -> list[np.ndarray]:
    """Eigenvalues grouped by single linkage: members closer than ``radius`` join."""
    z = np.asarray(z, dtype=complex)
    label = np.arange(z.size)
    close = np.abs(z[:, None] - z[None, :]) < radius
    for _ in range(z.size):  # propagate the smallest label along the links
        new = np.array([label[close[i]].min() for i in range(z.size)])
        if np.array_equal(new, label):
            break
        label = new
    return [z[label == k] for k in np.unique(label)]


def mode_difference(a: Modes, b: Modes, *, limit_rad_s: float = math.inf,
                    radius: float = CLUSTER_RADIUS) -> float:
    """Largest distance in z between the poles of ``a`` and ``b`` slower than ``limit_rad_s``.

    A pole repeated k times in a Jordan block (the ESO's triple pole, a filter shared by
    two signals) is split by ``delta^(1/k)`` under a perturbation ``delta`` of the matrix,
    so poles closer than ``radius`` are compared as one cluster by their mean, which moves
    by ``delta`` only; each cluster of ``a`` is matched with ``b``'s poles within
    ``radius`` of it (inf when the counts differ). One-step modes (``|z| ~ 0``) are left
    out: they are compared by count (``n_zero``).
    """
    za = np.exp(a.s * a.sample_time)
    zb = np.exp(b.s * b.sample_time)
    worst = 0.0
    for c in _clusters(za, radius):
        if np.min(np.abs(np.log(c))) / a.sample_time >= limit_rad_s:
            continue
        near = zb[np.min(np.abs(zb[:, None] - c[None, :]), axis=1) < radius]
        if near.size != c.size:
            return math.inf
        worst = max(worst, float(abs(near.mean() - c.mean())))
    return worst


def outer_loop_roots(settings: Settings) -> np.ndarray:
    """Roots of ``s^2 + K_v s + K_p`` and ``s^2 + K_Omega s + K_R`` per axis (S7), slowest first.

    The outer loop alone, with the inner loop taken as exact (``nu`` achieved at once);
    12 roots.
    """
    g = settings.gains
    pairs = list(zip(g.velocity, g.position)) + list(zip(g.angular_rate, g.attitude))
    roots = np.concatenate([np.roots([1.0, float(b), float(c)]) for b, c in pairs])
    return roots[np.argsort(-roots.real, kind="stable")].astype(complex)


def _remove_outer_loop(s: np.ndarray, roots: np.ndarray) -> tuple[list, np.ndarray]:
    """Each outer-loop root paired with its nearest mode of ``s`` (each mode used once,
    slowest root first): the modes left over and each root's distance (inf: none left)."""
    left, dist = list(s), []
    for r in roots:
        if not left:
            dist.append(math.inf)
            continue
        j = int(np.argmin(np.abs(np.asarray(left) - r)))
        dist.append(abs(left.pop(j) - r))
    return left, np.asarray(dist, dtype=float)


def match_outer_loop(m: Modes, roots: np.ndarray, *, rtol: float = OUTER_LOOP_RTOL) -> dict:
    """Pair each outer-loop root with its nearest mode of ``m`` (each mode used once).

    Returns ``n_matched`` (roots within ``rtol |root|`` of their mode), the largest
    distance ``max_difference_rad_s``, and the slowest mode left over, ``slowest_other``
    (real part, rad/s; an estimator's or filter's; None when every mode is an outer-loop
    root, as for plain NDI), with ``n_outer_faster_than_other``, the outer-loop roots
    faster than it.
    """
    left, dist = _remove_outer_loop(m.s, roots)
    other = max((float(x.real) for x in left), default=None)
    return {"n_matched": int(np.sum(dist <= rtol * np.abs(roots))),
            "max_difference_rad_s": float(dist.max()),
            "slowest_other_rad_s": other,
            "n_outer_faster_than_other": 0 if other is None else int(np.sum(roots.real < other))}


def estimator_bandwidths(settings: Settings) -> dict[str, float]:
    """Bandwidths ``-ln(pole)/Ts`` [rad/s] of the four estimators (``estimator_poles`` keys).

    INDI's are ``2 pi f_c``, the observer's ``lambda``.
    """
    Ts = settings.sample_time
    return {k: -math.log(p) / Ts for k, p in estimator_poles(settings).items()}

