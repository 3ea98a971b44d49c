"""Every number of the margins section (see the package's docstring)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence


from indindo.blocks.parameters import (DEFAULT_SETTINGS, WIND_MODELS, Settings)
from indindo.diagrams import registry

from ..linear import (hover_case, hover_settings)
from .checks import (predicted_rotor_noise, simulated_delay_limit, simulated_gain_limit,
                     simulated_rotor_noise)
from .loops import (BREAKS, CHANNELS, N_FREQUENCIES, WINDY_MODEL, law_margins, windy_case,
                    windy_wrench)
from .maps import allocation_error_map, rotor_lag_map
from .tracking import TRACKING_DURATION_S, tracking_errors_map

__all__ = ["DELAY_HORIZON_S", "GAIN_BRACKET", "GAIN_RTOL", "GAIN_STEPS", "NOISE_DURATION_S",
           "NOISE_SENSOR", "NOISE_TOL", "smallest_delay_margin",
           "summary"]

# ------------------------------------------------------------------ summary
NOISE_SENSOR = "high_quality"    # the sensor quality of the rotor-noise runs
DELAY_HORIZON_S = 2.0            # [s] of each delay run (a dozen periods at the crossover)
GAIN_STEPS = 500                 # steps of each effectiveness run (the limit is at Nyquist)
GAIN_BRACKET = (0.98, 1.02)      # the simulated gain limit is searched in this x linear GM
GAIN_RTOL = 0.05                 # relative bisection tolerance: the bracket's ends only
NOISE_DURATION_S = 5.0           # [s] of each rotor-noise run
NOISE_TOL = 0.1                  # simulated and predicted rotor noise agree within 10 %


def smallest_delay_margin(channels: dict) -> tuple[str, float]:
    """``(channel, samples)`` of the smallest loop-at-a-time delay margin."""
    name = min(channels, key=lambda c: channels[c]["delay_margin_samples"])
    return name, float(channels[name]["delay_margin_samples"])


def summary(settings: Settings = DEFAULT_SETTINGS, *, controllers: Sequence[str] | None = None,
            simulate: bool = True, n_frequencies: int = N_FREQUENCIES,
            delay_horizon_s: float = DELAY_HORIZON_S, gain_steps: int = GAIN_STEPS,
            noise_duration_s: float = NOISE_DURATION_S,
            tracking_duration_s: float = TRACKING_DURATION_S,
            progress: Callable[[int, int], None] | None = None) -> dict:
    """Every number of the margins section (JSON-ready).

    Per law of ``controllers`` (default: every registered law): the margins of both break
    points at hover (fast engine) and of the actuator break in the windy case; with
    ``simulate``, the simulated command-latency limit (nominal and windy), the simulated
    effectiveness limit per channel and the rotor noise, beside the linear predictions,
    and the tracking of the reference under allocation errors (``tracking``).
    """
    laws = list(registry.keys() if controllers is None else controllers)
    for c in laws:
        registry.get(c)
    for name, v in (("n_frequencies", n_frequencies), ("gain_steps", gain_steps)):
        if int(v) != v or v < 100:
            raise ValueError(f"{name} must be an integer >= 100, got {v!r}")
    for name, v in (("delay_horizon_s", delay_horizon_s),
                    ("noise_duration_s", noise_duration_s),
                    ("tracking_duration_s", tracking_duration_s)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be positive and finite, got {v!r}")
    from indindo.blocks.parameters import SENSOR_QUALITIES

    hs = hover_settings(settings)
    Ts = hs.sample_time
    wind_case, wind_wrench = windy_case(), windy_wrench(hs)
    total = len(laws) * (3 + (2 + len(CHANNELS) + 2 if simulate else 0))
    done = [0]

    def tick():
        done[0] += 1
        if progress is not None:
            progress(done[0], total)

    out: dict = {"sample_time_s": Ts, "controllers": laws,
                 "labels": {c: registry.get(c).label for c in laws},
                 "channels": list(CHANNELS), "break_points": list(BREAKS),
                 "windy": {"model": WINDY_MODEL, "drag": float(wind_case.wind.drag),
                           "mean_wind_m_s": list(WIND_MODELS[WINDY_MODEL].mean),
                           "wrench": wind_wrench.tolist()},
                 "noise_sensor": NOISE_SENSOR, "simulated": bool(simulate),
                 "settings": {"delay_horizon_s": float(delay_horizon_s),
                              "gain_steps": int(gain_steps), "gain_bracket": list(GAIN_BRACKET),
                              "gain_rtol": GAIN_RTOL, "noise_duration_s": float(noise_duration_s),
                              "noise_tol": NOISE_TOL, "n_frequencies": int(n_frequencies),
                              "tracking_duration_s": float(tracking_duration_s)},
                 "margins": {}, "windy_margins": {}, "delay": {}, "gain": {}, "noise": {},
                 "allocation_errors": {}, "rotor_lag": {}, "tracking": {}}
    for c in laws:
        out["margins"][c] = {}
        for b in BREAKS:
            out["margins"][c][b] = law_margins(c, hs, break_point=b,
                                               n_frequencies=n_frequencies)
            tick()
        out["allocation_errors"][c] = allocation_error_map(c, hs)
        # the measured feedback is the modelled one at ratio 1 here (deterministic)
        out["rotor_lag"][c] = rotor_lag_map(c, hs, n_frequencies=n_frequencies,
                                            measured=False)
        try:
            out["windy_margins"][c] = law_margins(c, hs, break_point="actuator",
                                                  case=wind_case, d_ext=wind_wrench,
                                                  n_frequencies=n_frequencies)
        except ValueError as exc:  # no hover under the wind (a law without an estimator)
            out["windy_margins"][c] = {"error": str(exc)}
        tick()
        delay = {}
        for label, m, case, d_ext in (
                ("nominal", out["margins"][c]["actuator"], hover_case(), None),
                ("windy", out["windy_margins"][c], wind_case, wind_wrench)):
            if "error" in m:
                delay[label] = {"error": m["error"]}
                if simulate:
                    tick()
                continue
            ch, dm_channel = smallest_delay_margin(m["channels"])
            dm = float(m["uniform_delay_margin_samples"])
            entry = {"linear_channel": ch, "channel_samples": dm_channel,
                     "linear_samples": dm, "linear_ms": 1e3 * dm * Ts}
            if simulate and math.isfinite(dm):
                sim = simulated_delay_limit(c, hs, case, dm, int(round(delay_horizon_s / Ts)),
                                            d_ext=d_ext)
                entry["simulated"] = sim
                if sim["limit"] is not None:
                    entry["simulated_ms"] = 1e3 * sim["limit"] * Ts
                    entry["difference_samples"] = float(sim["limit"] - dm)
                tick()
            delay[label] = entry
        out["delay"][c] = delay
        gains = {}
        for i, ch in enumerate(CHANNELS):
            gm = out["margins"][c]["effectiveness"]["channels"][ch]["gain_margin"]
            entry = {"linear": gm}
            if simulate and math.isfinite(gm):
                sim = simulated_gain_limit(c, hs, hover_case(), i, GAIN_BRACKET[0] * gm,
                                           GAIN_BRACKET[1] * gm, int(gain_steps),
                                           rtol=GAIN_RTOL)
                entry["simulated"] = sim
                if sim["limit"] is not None:
                    entry["ratio"] = sim["limit"] / gm
            if simulate:
                tick()
            gains[ch] = entry
        out["gain"][c] = gains
        if simulate:
            sensor = SENSOR_QUALITIES[NOISE_SENSOR]
            pred = predicted_rotor_noise(c, hs, sensor)
            sim = simulated_rotor_noise(c, hs, sensor, noise_duration_s)
            ratio = [a / b if b > 0 else None for a, b in
                     zip(sim.get("rotor_std", []), pred["rotor_std"])]
            out["noise"][c] = {"predicted": pred, "simulated": sim, "ratio": ratio}
            tick()
            tr = tracking_errors_map(settings, controllers=[c], duration_s=tracking_duration_s)
            out["tracking"] = {**tr, "laws": {**out["tracking"].get("laws", {}), **tr["laws"]}}
            tick()
    return out
