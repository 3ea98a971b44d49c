"""Deterministic runs of the fast engine from the hover equilibrium and the
disturbance-to-error responses of the linearised loop (see the package's docstring)."""

from __future__ import annotations

import math

import numpy as np

from indindo.blocks._lazy import control as ct
from indindo.blocks.parameters import Case, Settings
from indindo.blocks.tracking import attitude_error
from indindo.diagrams import fast

from .hover import hover_equilibrium

__all__ = ["attitude_error_from_states", "disturbance_channel", "gain_at",
           "perturbation_growth", "simulate_from", "simulated_amplitude"]


# ------------------------------------------------------------------ time simulation
def simulate_from(controller: str, settings: Settings, case: Case, x0: np.ndarray,
                  d_ext: np.ndarray, *, record_every: int = 1) -> np.ndarray:
    """Deterministic run of the fast engine from a loop state (``fast.simulate_from``).

    No wind, no noise, ideal IMU; ``d_ext`` (n, 6) is the external wrench of each step.
    Returns the loop states ``x_k`` (k = 0, record_every, ...) as (n_rec, n).
    """
    return fast.simulate_from(controller, settings, case, x0, d_ext, record_every=record_every)


def attitude_error_from_states(states: np.ndarray) -> np.ndarray:
    """``e_R = 0.5 vee(R - R^T)`` (R_r = I, S7) from loop states (n, >= 15): (n, 3)."""
    R_r = np.eye(3).ravel()
    e_R = np.empty((states.shape[0], 3))
    for k in range(states.shape[0]):
        attitude_error(np.ascontiguousarray(states[k, 6:15]), R_r, e_R[k])
    return e_R


def perturbation_growth(controller: str, settings: Settings, case: Case, n_steps: int, *,
                        size: float = 1e-4) -> float:
    """Ratio of the deviation from hover after ``n_steps`` to the initial one.

    The start is the equilibrium moved by ``size`` in position, velocity and body rate on
    every axis (no rotation: R stays on SO(3)). > 1 grows (unstable), < 1 decays.
    """
    x_eq = hover_equilibrium(controller, settings, case)
    x0 = x_eq.copy()
    x0[0:6] += size
    x0[15:18] += size
    with np.errstate(all="ignore"):
        states = simulate_from(controller, settings, case, x0, np.zeros((n_steps + 1, 6)),
                               record_every=n_steps)
    dev = lambda x: np.linalg.norm(np.r_[x[0:6] - x_eq[0:6], x[15:18]])  # noqa: E731
    last = states[-1]
    if not np.all(np.isfinite(last)):
        return math.inf
    return float(dev(last) / dev(x0))


# ------------------------------------------------------------------ disturbance responses
def disturbance_channel(lin: ct.StateSpace, kind: str, axis: int) -> ct.StateSpace:
    """SISO channel of a named linearised loop: force -> e_p or torque -> e_R on ``axis``."""
    inp = f"d_ext[{axis if kind == 'force' else 3 + axis}]"
    out = f"e_p[{axis}]" if kind == "force" else f"e_R[{axis}]"
    i = list(lin.input_labels).index(inp)
    o = list(lin.output_labels).index(out)
    return ct.ss(lin.A, lin.B[:, [i]], lin.C[[o], :], lin.D[[o]][:, [i]], lin.dt)


def gain_at(sys: ct.LTI, omega: float) -> float:
    """``|G(e^{j omega Ts})|``."""
    return float(abs(complex(np.squeeze(sys(np.exp(1j * omega * sys.dt))))))


def simulated_amplitude(controller: str, settings: Settings, case: Case, kind: str, axis: int,
                        omega: float, amplitude: float, *, settle_s: float,
                        periods: int = 2) -> float:
    """Error amplitude per unit disturbance from a sinusoidal ``d_ext`` (fast engine).

    Starts at the hover equilibrium, applies ``amplitude sin(omega t)`` on the force
    (world) or torque (body) axis, waits ``settle_s`` for the transient, then projects
    the error onto sin/cos over ``periods`` whole periods.
    """
    Ts = settings.sample_time
    period_steps = int(round(2 * math.pi / omega / Ts))
    k0 = int(round(settle_s / Ts))
    n = k0 + periods * period_steps
    t = np.arange(n) * Ts
    d = np.zeros((n, 6))
    d[:, axis if kind == "force" else 3 + axis] = amplitude * np.sin(omega * t)
    x_eq = hover_equilibrium(controller, settings, case)
    states = simulate_from(controller, settings, case, x_eq, d)
    if kind == "force":
        e = states[:, axis] - x_eq[axis]
    else:
        e = attitude_error_from_states(states)[:, axis]
    tt, ee = t[k0:], e[k0:]
    a = 2 * np.mean(ee * np.sin(omega * tt))
    b = 2 * np.mean(ee * np.cos(omega * tt))
    return float(math.hypot(a, b) / amplitude)

