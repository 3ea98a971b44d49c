"""The stability map over mass and inertia variation and its boundaries (see the
package's docstring)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np

from indindo.blocks.parameters import Settings

from .hover import fast_jacobian, hover_case
from .modes import ZERO_TOL, _remove_outer_loop, outer_loop_roots

__all__ = ["BOUNDARY_SCAN", "BOUNDARY_SEARCH", "DIRECTIONS", "MISMATCH_RANGE",
           "boundary_search_steps", "discrete_boundary_closed_form",
           "inner_spectral_radius", "spectral_radius", "stability_boundary", "stability_map"]

MISMATCH_RANGE = (-0.6, 1.5)    # dm, dJ range of the stability map
#: variations searched for a boundary: every one where the closed form can put it (a true
#: mass or inertia between 1e-4 of the nominal and the nominal, ``discrete_boundary_closed_form``)
BOUNDARY_SEARCH = (-0.9999, 0.0)
BOUNDARY_SCAN = 11              # evenly spaced points of the search, both ends included
DIRECTIONS = ("mass", "inertia", "both")  # dJ = 0, dm = 0, dm = dJ


# ------------------------------------------------------------------ stability map
@functools.lru_cache(maxsize=4096)
def _hover_eigenvalues(controller: str, settings: Settings, mass_variation: float,
                       inertia_variation: float) -> np.ndarray:
    """Eigenvalues of the fast-engine Jacobian at hover (read-only; kept, so that the full
    and the inner spectral radius of a point cost one Jacobian)."""
    case = hover_case(mass_variation, inertia_variation)
    z = np.linalg.eigvals(fast_jacobian(controller, settings, case))
    z.setflags(write=False)
    return z


def spectral_radius(controller: str, settings: Settings, mass_variation: float,
                    inertia_variation: float) -> float:
    """Spectral radius of the linearised hover step (fast-engine Jacobian)."""
    return float(np.max(np.abs(_hover_eigenvalues(controller, settings, float(mass_variation),
                                                  float(inertia_variation)))))


def inner_spectral_radius(controller: str, settings: Settings, mass_variation: float,
                          inertia_variation: float) -> float:
    """Spectral radius of the inner (inversion and estimation) loop at hover.

    The full spectral radius is the outer attitude loop's slowest root, ``exp(s Ts)`` of
    ``s^2 + K_Omega s + K_R`` (S7), which no mismatch moves. Here every root of
    ``outer_loop_roots(settings)`` is removed with the mode nearest to it (as
    ``match_outer_loop`` pairs them) from the fast-engine Jacobian's modes (``modes``), and
    the largest ``|z|`` of the modes left is returned: the filters', observers' and
    inversion's. One-step modes (``|z| <= ZERO_TOL``) count as 0, as does a loop with no
    mode left (plain NDI: every mode is an outer-loop root). ``settings`` should be the
    hover settings (``hover_settings``), as for ``spectral_radius``.
    """
    z = _hover_eigenvalues(controller, settings, float(mass_variation),
                           float(inertia_variation))
    keep = np.abs(z) > ZERO_TOL
    s = np.log(z[keep].astype(complex)) / settings.sample_time
    left, _ = _remove_outer_loop(s, outer_loop_roots(settings))
    return float(max((abs(np.exp(x * settings.sample_time)) for x in left), default=0.0))


def stability_map(controller: str, settings: Settings, dms: np.ndarray,
                  dJs: np.ndarray, *, row_done: Callable[[], None] | None = None,
                  inner: bool = False) -> np.ndarray:
    """Spectral radius on the grid ``[i, j] = (dJs[i], dms[j])``; > 1 is unstable.

    ``inner``: the inner loop's (``inner_spectral_radius``, the outer-loop roots removed)
    instead of the full one. ``row_done()`` is called after each row (progress reporting).
    """
    radius = inner_spectral_radius if inner else spectral_radius
    rows = []
    for dJ in dJs:
        rows.append([radius(controller, settings, dm, dJ) for dm in dms])
        if row_done is not None:
            row_done()
    return np.array(rows)


def boundary_search_steps(tol: float, scan: int = BOUNDARY_SCAN,
                          search: tuple[float, float] = BOUNDARY_SEARCH) -> int:
    """Upper bound of the spectral radii ``stability_boundary`` computes: the scan's points
    and the bisection's steps within one scan interval."""
    width = (search[1] - search[0]) / (int(scan) - 1)
    return int(scan) + max(0, int(math.ceil(math.log2(width / tol))))


def stability_boundary(controller: str, settings: Settings, direction: str, *,
                       lo: float = BOUNDARY_SEARCH[0], hi: float = BOUNDARY_SEARCH[1],
                       tol: float = 1e-6, scan: int = BOUNDARY_SCAN) -> float | None:
    """The variation nearest ``hi`` in ``[lo, hi]`` where the spectral radius crosses 1.

    ``direction``: ``"mass"`` (dJ = 0), ``"inertia"`` (dm = 0) or ``"both"`` (dm = dJ).
    The spectral radius is evaluated on ``scan`` evenly spaced variations from ``hi`` down
    to ``lo``; the first interval whose ends lie on either side of 1 is bisected to
    ``tol``. The default range is every variation where a boundary of the inner loop can
    lie (``BOUNDARY_SEARCH``: from the nominal, stable, down to a true mass or inertia of
    1e-4 of the nominal; the closed form ``(1 - p)/2 - 1`` lies in it for every estimator
    pole ``|p| < 1``), so the boundary is found wherever the estimators' poles put it, the
    map's range included (cut-offs near Nyquist move it there). A band of instability
    narrower than the scan's spacing, ``(hi - lo) / (scan - 1)``, may be missed. None when
    no scan interval crosses 1.
    """
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be one of {DIRECTIONS}, got {direction!r}")
    if not (math.isfinite(lo) and math.isfinite(hi) and -1.0 < lo < hi):
        raise ValueError(f"lo, hi must satisfy -1 < lo < hi, got lo={lo!r}, hi={hi!r}")
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be positive and finite, got {tol!r}")
    if int(scan) != scan or scan < 2:
        raise ValueError(f"scan must be an integer >= 2, got {scan!r}")

    def unstable(v: float) -> bool:
        dm, dJ = {"mass": (v, 0.0), "inertia": (0.0, v), "both": (v, v)}[direction]
        return spectral_radius(controller, settings, dm, dJ) > 1.0

    points = np.linspace(hi, lo, int(scan))
    inside = unstable(float(points[0]))
    for near, far in zip(points[:-1], points[1:]):
        if unstable(float(far)) == inside:
            continue
        a, b = float(far), float(near)  # a: the far side's, b: the side of hi
        while b - a > tol:
            mid = 0.5 * (a + b)
            if unstable(mid) == inside:
                b = mid
            else:
                a = mid
        return 0.5 * (a + b)
    return None


def discrete_boundary_closed_form(pole: float) -> float:
    """Mass (or inertia) variation where the inner loop's pole reaches ``z = -1``.

    With the nominal model, the acceleration feedback through a first-order estimator of
    pole ``p`` closes the inner loop at ``z = 1 - (1 - p) m_n / m``; it leaves the unit
    circle when ``m / m_n < (1 - p) / 2``, i.e. ``dm < (1 - p)/2 - 1``. The outer loop
    barely moves this (its gains are slow next to ``1/Ts``).
    """
    return (1.0 - pole) / 2.0 - 1.0

