"""Tracking under control-effectiveness errors, simulated (see the package's docstring).

The plant's rotors differ from the allocation the laws invert (``maps.allocation_error``:
thrust and torque coefficients scaled, rotor tilts off), so the plant applies
``(I + E) w_cmd`` where the laws command ``w_cmd``. A deterministic fast-engine run of the
reference (no wind, ideal sensors) emulates it through the external wrench: each step
``d_ext = E w_cmd`` (the force turned to the world frame with the step's attitude), as
``checks.effectiveness_growth`` does at hover. The map gives per law and error whether
the run stays bounded and its position and attitude RMS error over the nominal run's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from indindo.blocks.parameters import DEFAULT_SETTINGS, Case, Settings
from indindo.blocks.reference import lissajous, reference_arrays
from indindo.diagrams import fast, registry
from indindo.diagrams.fast import W_HELD

from ..linear import D_EXT, N_EXO, attitude_error_from_states, fast_stepper
from .maps import allocation_error

__all__ = ["DIVERGED_POSITION_M", "TRACKING_DURATION_S", "TRACKING_ERRORS",
           "TRACKING_SETTLE_S", "allocation_error_tracking", "tracking_errors_map",
           "tracking_run"]

#: the errors of the map: (label, thrust ratio, torque ratio, tilt error [deg])
TRACKING_ERRORS = (("nominal", 1.0, 1.0, 0.0), ("c_f, c_t x0.5", 0.5, 0.5, 0.0),
                   ("c_f, c_t x2", 2.0, 2.0, 0.0), ("c_t x0.5, tilt +5 deg", 1.0, 0.5, 5.0))
TRACKING_DURATION_S = 0.3   # [s] of each run
TRACKING_SETTLE_S = 0.1     # [s] left out of the RMS (the start from rest)
DIVERGED_POSITION_M = 1e2   # a run this far from the reference has diverged


def tracking_run(controller: str, settings: Settings, E: np.ndarray, duration_s: float, *,
                 case: Case | None = None) -> dict:
    """One deterministic run of the reference with the plant's wrench ``(I + E) w_cmd``.

    Returns ``status`` (``"completed"`` or ``"diverged at t=... s"``) and, when completed,
    the position error ``e_p`` (n, 3) [m] and attitude error ``e_R`` (n, 3) of each step.
    """
    E = np.asarray(E, dtype=float)
    if E.shape != (6, 6) or not np.all(np.isfinite(E)):
        raise ValueError(f"E must be a finite (6, 6) matrix, got shape {E.shape}")
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ValueError(f"duration_s must be positive and finite, got {duration_s!r}")
    case = case or Case("effectiveness_error", reps=1)
    Ts = settings.sample_time
    n = int(round(duration_s / Ts))
    f = fast_stepper(controller, settings, case)
    x = fast.initial_loop_state(controller, settings, case, np.zeros(N_EXO))
    ref, out = reference_arrays(settings.reference), np.zeros(24)
    zero, exo = np.zeros(N_EXO), np.zeros(N_EXO)
    states, p_r = np.empty((n, x.size)), np.empty((n, 3))
    with np.errstate(all="ignore"):
        for k in range(n):
            t = k * Ts
            w_cmd = f(x, zero, t)[W_HELD:W_HELD + 6]  # the wrench does not read d_ext_k
            extra = E @ w_cmd
            extra[0:3] = x[6:15].reshape(3, 3) @ extra[0:3]
            exo[D_EXT] = extra
            x = f(x, exo, t)
            lissajous(t + Ts, *ref, out)
            states[k], p_r[k] = x, out[0:3]
            if not np.all(np.isfinite(x)) or np.linalg.norm(x[0:3] - p_r[k]) > \
                    DIVERGED_POSITION_M:
                return {"status": f"diverged at t={t + Ts:.4g} s"}
    return {"status": "completed", "e_p": states[:, 0:3] - p_r,
            "e_R": attitude_error_from_states(states)}


def _rms(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(e * e, axis=1))))


def allocation_error_tracking(controller: str, settings: Settings, *, thrust_ratio: float = 1.0,
                              torque_ratio: float = 1.0, tilt_error_deg: float = 0.0,
                              duration_s: float = TRACKING_DURATION_S,
                              settle_s: float = TRACKING_SETTLE_S,
                              nominal: dict | None = None) -> dict:
    """``status`` and the RMS position [m] and attitude errors after ``settle_s`` of a
    ``tracking_run`` with the allocation error of the given coefficients and tilt; with
    ``nominal`` (the run without error, ``tracking_run``), also the RMS of the difference
    of the errors from it (``extra_rms_position_m``, ``extra_rms_attitude``: what the
    effectiveness error adds, the start's transient removed). ``_run`` keeps the run."""
    if not (math.isfinite(settle_s) and 0 <= settle_s < duration_s):
        raise ValueError(f"settle_s must be in [0, duration_s = {duration_s!r}), got "
                         f"{settle_s!r}")
    E = allocation_error(settings.platform, thrust_ratio=thrust_ratio,
                         torque_ratio=torque_ratio, tilt_error_deg=tilt_error_deg)
    run = tracking_run(controller, settings, E, duration_s)
    out = {"thrust_ratio": float(thrust_ratio), "torque_ratio": float(torque_ratio),
           "tilt_error_deg": float(tilt_error_deg), "status": run["status"]}
    if run["status"] == "completed":
        k0 = int(round(settle_s / settings.sample_time))
        out.update(rms_position_m=_rms(run["e_p"][k0:]), rms_attitude=_rms(run["e_R"][k0:]))
        if nominal is not None and nominal.get("status") == "completed":
            out.update(extra_rms_position_m=_rms(run["e_p"] - nominal["e_p"]),
                       extra_rms_attitude=_rms(run["e_R"] - nominal["e_R"]))
    out["_run"] = run
    return out


def tracking_errors_map(settings: Settings = DEFAULT_SETTINGS, *,
                        controllers: Sequence[str] | None = None,
                        errors: Sequence[tuple] = TRACKING_ERRORS,
                        duration_s: float = TRACKING_DURATION_S) -> dict:
    """Per law and error of ``errors`` (label, thrust ratio, torque ratio, tilt [deg]): the
    run's status, RMS errors and the RMS of what the error adds to the law's run without
    error (the first entry, which must be the nominal one)."""
    laws = list(registry.keys() if controllers is None else controllers)
    for c in laws:
        registry.get(c)
    if not errors or tuple(float(v) for v in errors[0][1:]) != (1.0, 1.0, 0.0):
        raise ValueError(f"errors must start with the nominal entry (label, 1, 1, 0), got "
                         f"{list(errors[:1])!r}")
    out: dict = {"duration_s": float(duration_s), "settle_s": TRACKING_SETTLE_S,
                 "errors": [list(e) for e in errors], "laws": {}}
    for c in laws:
        rows, nominal = {}, None
        for label, cf, ct_, tilt in errors:
            r = allocation_error_tracking(c, settings, thrust_ratio=cf, torque_ratio=ct_,
                                          tilt_error_deg=tilt, duration_s=duration_s,
                                          nominal=nominal)
            run = r.pop("_run")
            nominal = run if nominal is None else nominal
            rows[label] = r
        out["laws"][c] = rows
    return out
