"""The margins confirmed in simulation: command latency, control effectiveness, noise at
the rotors (see the package's docstring)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from indindo.blocks.allocation import allocation_inverse, allocation_matrix
from indindo.blocks.parameters import (Case, Settings)
from indindo.diagrams import fast
from indindo.diagrams.fast import N_PLANT, W_HELD
from indindo.diagrams.fast.layout import EXOGENOUS

from ..linear import (D_EXT, N_EXO, fast_stepper, hover_case, hover_equilibrium,
                      hover_settings)
from .loops import (GROWTH_SIZE, _jacobian, equilibrium)

__all__ = ["ACC_NOISE", "DELAY_REACH", "DELAY_RECORD_EVERY", "GYRO_NOISE", "delay_settings",
           "delayed_equilibrium", "deviation_growth", "effectiveness_growth",
           "predicted_rotor_noise", "simulated_delay_limit", "simulated_gain_limit",
           "simulated_rotor_noise"]

# ------------------------------------------------------------------ simulation
def delay_settings(settings: Settings, samples: int) -> Settings:
    """``settings`` with ``samples`` of command latency (the IMU latency kept)."""
    lat = replace(settings.vehicle.latency, command_samples=int(samples))
    return settings.with_vehicle(replace(settings.vehicle, latency=lat))


def delayed_equilibrium(controller: str, settings: Settings, x_eq: np.ndarray,
                        samples: int) -> np.ndarray:
    """The equilibrium ``x_eq`` of the loop without latency, with a command delay line of
    ``samples`` full of its rotor input ``F^-1 w_held`` inserted after the plant."""
    if settings.vehicle.rotor_dynamics is not None or settings.vehicle.latency.imu_samples:
        raise ValueError("settings.vehicle must have no rotor dynamics and no IMU latency "
                         "for the command-latency sweep")
    d = int(samples)
    if d == 0:
        return np.array(x_eq, dtype=float)
    u = allocation_inverse(allocation_matrix(settings.platform)) @ x_eq[W_HELD:W_HELD + 6]
    layout = fast.lane_layout(controller, delay_settings(settings, d))
    where = layout.blocks["command_delay"]
    if where.start != N_PLANT:
        raise ValueError(f"the command delay of {controller!r} must follow the plant")
    return np.concatenate([x_eq[:N_PLANT], np.tile(u, d), x_eq[N_PLANT:]])


def _growth(dev: np.ndarray) -> float:
    """Peak deviation over the last quarter over the peak over the third quarter."""
    n = dev.size
    if not np.all(np.isfinite(dev)):
        return math.inf
    late, before = dev[3 * n // 4:].max(), dev[n // 2:3 * n // 4].max()
    return float(late / before) if before > 0 else math.inf


#: a delay run records every this many steps (its state holds the whole delay line)
DELAY_RECORD_EVERY = 10


def _change(states: np.ndarray) -> np.ndarray:
    """Change of position, velocity and rate between records: the outer loop's slow
    transient from the start (|z| near 1) does not hide a slowly growing mode of the
    loop."""
    body = np.r_[0:6, 15:18]
    return np.linalg.norm(np.diff(states[:, body], axis=0), axis=1)


def deviation_growth(controller: str, settings: Settings, case: Case, n_steps: int, *,
                     delay: int = 0, d_ext: np.ndarray | None = None,
                     size: float = GROWTH_SIZE, x_eq: np.ndarray | None = None) -> float:
    """Growth (``_growth``: > 1 grows) of the change of position, velocity and rate over
    ``DELAY_RECORD_EVERY`` steps in a deterministic fast-engine run from the equilibrium
    moved by ``size`` in position, velocity and rate, with ``delay`` samples of command
    latency and the constant external wrench ``d_ext``."""
    hs = hover_settings(settings)
    x_eq = equilibrium(controller, hs, case, d_ext) if x_eq is None else x_eq
    ds = delay_settings(hs, delay)
    x0 = delayed_equilibrium(controller, hs, x_eq, delay)
    x0[0:6] += size
    x0[15:18] += size
    d = np.tile(np.zeros(6) if d_ext is None else np.asarray(d_ext, float), (int(n_steps), 1))
    with np.errstate(all="ignore"):
        states = fast.simulate_from(controller, ds, case, x0, d,
                                    record_every=DELAY_RECORD_EVERY)
        return _growth(_change(states))


#: samples the delay search walks from the linear prediction before it gives up
DELAY_REACH = 3


def simulated_delay_limit(controller: str, settings: Settings, case: Case, predicted: float,
                          n_steps: int, *, d_ext: np.ndarray | None = None,
                          reach: int = DELAY_REACH) -> dict:
    """Smallest command latency [samples] whose run grows, searched from the linear delay
    margin ``predicted``: its first unstable whole delay ``floor(predicted) + 1`` and the
    one before are run; where a run disagrees, the search walks on by one sample, at most
    ``reach`` samples from the prediction (stability taken as monotone in the delay).

    Returns ``limit`` (the smallest delay that grows, None when not found within reach),
    ``stable_at`` (the largest delay run that does not grow, None if none), ``predicted``,
    ``runs`` and ``steps``.
    """
    if not (math.isfinite(predicted) and predicted >= 0):
        raise ValueError(f"predicted must be finite and >= 0, got {predicted!r}")
    hs = hover_settings(settings)
    x_eq = equilibrium(controller, hs, case, d_ext)
    runs: dict[int, bool] = {}

    def grows(d: int) -> bool:
        if d not in runs:
            runs[d] = deviation_growth(controller, settings, case, n_steps, delay=d,
                                       d_ext=d_ext, x_eq=x_eq) > 1.0
        return runs[d]

    first = int(math.floor(predicted)) + 1
    lo_end, hi_end = max(0, first - 1 - int(reach)), first + int(reach)
    d = first
    if grows(d):  # walk down while the delay before also grows
        while d - 1 >= lo_end and grows(d - 1):
            d -= 1
        limit = d if (d == 0 or runs.get(d - 1) is False) else None
    else:         # walk up until one grows
        while d + 1 <= hi_end and not grows(d + 1):
            d += 1
        limit = d + 1 if d + 1 <= hi_end else None
    stable = [k for k, g in runs.items() if not g]
    return {"limit": limit, "stable_at": max(stable) if stable else None,
            "predicted": float(predicted), "runs": len(runs), "steps": int(n_steps)}


def effectiveness_growth(controller: str, settings: Settings, case: Case, channel: int,
                         scale: float, n_steps: int, *, size: float = GROWTH_SIZE,
                         x_eq: np.ndarray | None = None) -> float:
    """Growth of a run whose plant applies ``scale`` times the commanded wrench in
    ``channel`` (the others as commanded): ``d_ext = (scale - 1) w_cmd`` each step, the
    force turned to the world frame with the step's attitude. The growth is that of the
    step-to-step change of position, velocity and rate."""
    hs = hover_settings(settings)
    f = fast_stepper(controller, hs, case)
    x = (hover_equilibrium(controller, hs, case) if x_eq is None else x_eq).copy()
    x_ref = x.copy()
    x[0:6] += size
    x[15:18] += size
    exo = np.zeros(N_EXO)
    dev = np.empty(int(n_steps))
    with np.errstate(all="ignore"):
        for k in range(int(n_steps)):
            exo[:] = 0.0
            w_cmd = f(x, exo)[W_HELD:W_HELD + 6]  # the wrench does not read d_ext_k
            extra = np.zeros(6)
            extra[channel] = (scale - 1.0) * w_cmd[channel]
            if channel < 3:
                extra[0:3] = x[6:15].reshape(3, 3) @ extra[0:3]
            exo[D_EXT] = extra
            x_next = f(x, exo)
            # the step-to-step change: the slow outer-loop transient of the start does not
            # hide a growing fast mode (an effectiveness limit is a crossing at Nyquist)
            dev[k] = np.linalg.norm(np.r_[x_next[0:6] - x[0:6], x_next[15:18] - x[15:18]])
            x = x_next
            if not np.isfinite(dev[k]) or np.linalg.norm(x[0:3] - x_ref[0:3]) > 1e3:
                return math.inf
    return _growth(dev)


def simulated_gain_limit(controller: str, settings: Settings, case: Case, channel: int,
                         lo: float, hi: float, n_steps: int, *, rtol: float = 1e-2) -> dict:
    """The effectiveness factor in ``[lo, hi]`` (``lo`` stable) where the run starts to
    grow, by bisection to ``rtol``; ``limit`` None when ``hi`` is still stable."""
    hs = hover_settings(settings)
    x_eq = hover_equilibrium(controller, hs, case)
    grows = lambda k: effectiveness_growth(controller, settings, case, channel, k,  # noqa
                                           n_steps, x_eq=x_eq) > 1.0
    if grows(lo):
        return {"limit": None, "stable_at": None, "lo": lo, "hi": hi, "error": "lo grows"}
    if not grows(hi):
        return {"limit": None, "stable_at": hi, "lo": lo, "hi": hi}
    while hi - lo > rtol * lo:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if grows(mid) else (mid, hi)
    return {"limit": hi, "stable_at": lo, "lo": lo, "hi": hi, "steps": int(n_steps)}


# ------------------------------------------------------------------ noise at the rotors
#: the exogenous inputs of the accelerometer and the gyro noise (``linear.N_EXO`` layout)
ACC_NOISE, GYRO_NOISE = EXOGENOUS.slice("n_acc"), EXOGENOUS.slice("n_gyro")


def predicted_rotor_noise(controller: str, settings: Settings, sensor) -> dict:
    """Stationary std of the rotor commands ``u = F^-1 w_cmd`` under white IMU noise.

    The closed loop at hover (fast engine's Jacobian, ``x+ = A x + B_n n``) driven by the
    accelerometer and gyro noise of ``sensor`` (variances ``var_acc``, ``var_gyro``): the
    state covariance solves ``P = A P A^T + B_n Sigma B_n^T`` and the command's is
    the held wrench's block of ``P`` (``x_k+1[w_held] = w_cmd,k``, so the noise of step k,
    which the command reads at once, is in it), turned to the rotors with ``F^-1``: the
    H2 gain of each noise path times the sensor variance. Returns
    ``{"rotor_std": [...], "wrench_std": [...]}`` per rotor and per wrench channel.
    """
    import scipy.linalg

    hs = hover_settings(settings)
    case = hover_case()
    x = hover_equilibrium(controller, hs, case)
    A, B = _jacobian(fast_stepper(controller, hs, case), x, np.zeros(N_EXO))
    Bn = np.c_[B[:, ACC_NOISE], B[:, GYRO_NOISE]]
    sigma = np.diag([sensor.var_acc] * 3 + [sensor.var_gyro] * 3)
    P = scipy.linalg.solve_discrete_lyapunov(A, Bn @ sigma @ Bn.T)
    P_w = P[W_HELD:W_HELD + 6, W_HELD:W_HELD + 6]  # the held wrench is w_cmd one step late
    F_inv = allocation_inverse(allocation_matrix(hs.platform))
    return {"rotor_std": np.sqrt(np.diag(F_inv @ P_w @ F_inv.T)).tolist(),
            "wrench_std": np.sqrt(np.diag(P_w)).tolist()}


def simulated_rotor_noise(controller: str, settings: Settings, sensor, duration_s: float, *,
                          seed: int = 0, discard_s: float = 1.0) -> dict:
    """Sample std of the rotor commands and the wrench in a fast-engine run at hover with
    the IMU noise of ``sensor`` (its biases removed: they only move the mean), after
    ``discard_s``; ``rotor_rate_rms`` is the RMS of ``(u_k - u_k-1)/Ts``."""
    hs = replace(hover_settings(settings), duration=float(duration_s))
    quiet = replace(sensor, bias_acc=0.0, bias_gyro=0.0)
    run = fast.simulate_fast(controller, Case("rotor_noise", sensor=quiet, reps=1), hs,
                             seed=seed)
    if run.status != "completed":
        return {"status": run.status}
    k0 = int(round(discard_s / hs.sample_time))
    u, w = run["u"][k0:], run["w"][k0:]
    du = np.diff(u, axis=0) / hs.sample_time
    return {"status": run.status, "rotor_std": u.std(axis=0).tolist(),
            "wrench_std": w.std(axis=0).tolist(),
            "rotor_rate_rms": np.sqrt(np.mean(du * du, axis=0)).tolist()}
