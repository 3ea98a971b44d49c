"""Allocation errors and rotor lag mapped per law (see the package's docstring)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from indindo.blocks.vehicle import RotorErrors
from indindo.blocks.parameters import (DEFAULT_SETTINGS, Settings)

from ..linear import (hover_settings)
from .loops import N_FREQUENCIES, BrokenLoop, broken_loop, law_margins

__all__ = ["ROTOR_MODEL_RATIOS", "THRUST_RATIOS", "TILT_ERRORS_DEG", "TORQUE_RATIOS",
           "allocation_error", "allocation_error_map", "error_radius", "rotor_lag_map",
           "rotor_variants"]

# ------------------------------------------------------------------ allocation errors
THRUST_RATIOS = (0.5, 0.75, 1.0, 1.5, 2.0)     # true c_f over the laws' (map axis)
TORQUE_RATIOS = (0.5, 0.75, 1.0, 1.5, 2.0)     # true c_t over the laws' (map axis)
TILT_ERRORS_DEG = (-10.0, -5.0, 0.0, 5.0, 10.0)  # true tilt minus the laws' (both angles)


def allocation_error(platform, *, thrust_ratio: float = 1.0, torque_ratio: float = 1.0,
                     tilt_error_deg: float = 0.0) -> np.ndarray:
    """``E = F_true F^-1 - I``: the plant's wrench is ``(I + E) w_cmd`` when the true
    rotors differ from the allocation the laws invert (thrust and torque coefficients
    scaled, both tilt angles off by ``tilt_error_deg``: ``blocks.vehicle.RotorErrors``)."""
    errors = RotorErrors(thrust_ratio=thrust_ratio, torque_ratio=torque_ratio,
                         tilt_error_deg=tilt_error_deg)
    return errors.wrench_map(platform) - np.eye(6)


def error_radius(loop: BrokenLoop, E: np.ndarray) -> float:
    """Spectral radius of the effectiveness loop closed through the true allocation:
    ``A + B (I + E) C`` (> 1: unstable)."""
    return float(np.max(np.abs(np.linalg.eigvals(loop.A + loop.B @ (np.eye(6) + E)
                                                 @ loop.C))))


def allocation_error_map(controller: str, settings: Settings = DEFAULT_SETTINGS, *,
                         thrust_ratios: Sequence[float] = THRUST_RATIOS,
                         torque_ratios: Sequence[float] = TORQUE_RATIOS,
                         tilt_errors_deg: Sequence[float] = TILT_ERRORS_DEG,
                         loop: BrokenLoop | None = None) -> dict:
    """Linear stability of one law under allocation errors at hover: the spectral radius
    over thrust x torque coefficient ratios (``[i, j] = (torque_ratios[i],
    thrust_ratios[j])``), over tilt errors, and the uniform thrust-and-torque ratio where
    the loop first leaves the unit circle (bisection in [1, 1e4], None if stable)."""
    hs = hover_settings(settings)
    loop = loop or broken_loop(controller, hs, break_point="effectiveness")
    P = hs.platform
    grid = [[error_radius(loop, allocation_error(P, thrust_ratio=a, torque_ratio=b))
             for a in thrust_ratios] for b in torque_ratios]
    tilt = [error_radius(loop, allocation_error(P, tilt_error_deg=e)) for e in tilt_errors_deg]
    radius = lambda k: error_radius(loop, allocation_error(P, thrust_ratio=k,  # noqa: E731
                                                           torque_ratio=k))
    lo, hi = 1.0, 1e4
    limit = None
    if radius(hi) > 1.0:
        while hi / lo > 1.0 + 1e-4:
            mid = math.sqrt(lo * hi)
            lo, hi = (lo, mid) if radius(mid) > 1.0 else (mid, hi)
        limit = hi
    return {"thrust_ratios": list(map(float, thrust_ratios)),
            "torque_ratios": list(map(float, torque_ratios)),
            "coefficient_radius": grid, "tilt_errors_deg": list(map(float, tilt_errors_deg)),
            "tilt_radius": tilt, "uniform_ratio_limit": limit,
            "all_stable": bool(max(max(r) for r in grid) < 1.0 and max(tilt) < 1.0)}


# ------------------------------------------------------------------ rotor lag
#: the laws' rotor time constant over the true one (``"modelled"`` feedback, S16)
ROTOR_MODEL_RATIOS = (0.5, 1.0, 2.0)


def rotor_variants(time_constant: float, ratios: Sequence[float] = ROTOR_MODEL_RATIOS, *,
                   measured: bool = True) -> dict[str, object]:
    """``{name: RotorDynamics}``: the modelled feedback with the laws' time constant at
    each ratio of the true one, the commanded and (``measured``) the measured feedback
    (which equals the modelled one at ratio 1 in a deterministic, noise-free loop)."""
    from indindo.blocks.vehicle import RotorDynamics
    out: dict[str, object] = {f"modelled x{r:g}": RotorDynamics(time_constant, "modelled",
                                                                time_constant * r)
                              for r in ratios}
    out["commanded"] = RotorDynamics(time_constant, "commanded")
    if measured:
        out["measured"] = RotorDynamics(time_constant, "measured")
    return out


def rotor_lag_map(controller: str, settings: Settings = DEFAULT_SETTINGS, *,
                  time_constant: float | None = None,
                  ratios: Sequence[float] = ROTOR_MODEL_RATIOS,
                  n_frequencies: int = N_FREQUENCIES, measured: bool = True) -> dict:
    """The effectiveness loop's smallest margins over the channels for each rotor-speed
    feedback of ``rotor_variants`` (first-order rotors of ``time_constant``, default
    ``blocks.vehicle.DEFAULT_ROTOR_TIME_CONSTANT``), the plant input being the rotors'
    output. ``stable``: the closed loop's spectral radius below 1."""
    from indindo.blocks.vehicle import DEFAULT_ROTOR_TIME_CONSTANT
    tau = DEFAULT_ROTOR_TIME_CONSTANT if time_constant is None else float(time_constant)
    hs = hover_settings(settings)
    out = {"time_constant_s": tau, "ratios": list(map(float, ratios)), "variants": {}}
    for name, dyn in rotor_variants(tau, ratios, measured=measured).items():
        vs = hs.with_vehicle(replace(hs.vehicle, rotor_dynamics=dyn))
        m = law_margins(controller, vs, break_point="effectiveness",
                        n_frequencies=n_frequencies)
        ch = m["channels"]
        out["variants"][name] = {
            "spectral_radius": m["closed_loop_spectral_radius"],
            "stable": bool(m["closed_loop_spectral_radius"] < 1.0),
            "min_gain_margin": min(c["gain_margin"] for c in ch.values()),
            "min_phase_margin_deg": min(c["phase_margin_deg"] for c in ch.values()),
            "min_delay_margin_samples": min(c["delay_margin_samples"] for c in ch.values()),
            "min_disk_margin": min(c["disk_margin"] for c in ch.values())}
    return out
