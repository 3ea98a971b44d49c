"""The ``control`` engine: run a loop with ``ct.input_output_response``.

This is the slow reference (a Python loop inside python-control that evaluates
every block's output several times per step); the fast engine must agree with it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import control as ct
import numpy as np

from indindo.blocks.exogenous import exogenous_sequences
from indindo.blocks.parameters import Case, Settings

from .loops import make_loop, loop_initial_state

DIVERGENCE_RADIUS = 100.0  # |p| beyond this [m] marks a run as diverged (S12)


@dataclass
class Run:
    """One simulated run: time, named signals and an exit status.

    ``signals[name]`` is an (n_steps, n) array sampled at ``t_k = k Ts``, e.g.
    ``signals["w"]`` the commanded wrench and ``signals["p"]`` the position.
    """

    controller: str
    case: str
    rep: int
    t: np.ndarray
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    status: str = "completed"
    diverged_at: float | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]


def split_signals(labels: list[str], data: np.ndarray) -> dict[str, np.ndarray]:
    """Group rows labelled ``base[i]`` of ``data`` (n_labels, n_steps) by base name."""
    data = np.array(data, dtype=float)  # a plain array, not python-control's NamedSignal
    groups: dict[str, list[int]] = {}
    for row, label in enumerate(labels):
        base = label.split("[", 1)[0]
        groups.setdefault(base, []).append(row)
    return {base: data[rows].T.copy() for base, rows in groups.items()}


def divergence_time(t: np.ndarray, position: np.ndarray, *other: np.ndarray) -> float | None:
    """First time a state is non-finite or ``|p| > 100 m``, or None (S12)."""
    bad = ~np.isfinite(position).all(axis=1) | (np.linalg.norm(
        np.nan_to_num(position, nan=np.inf), axis=1) > DIVERGENCE_RADIUS)
    for arr in other:
        bad |= ~np.isfinite(arr).all(axis=1)
    idx = np.flatnonzero(bad)
    return float(t[idx[0]]) if idx.size else None


def simulate_control(controller: str, case: Case, settings: Settings, *, seed: int = 0,
                     case_index: int = 0, rep: int = 0,
                     n_steps: int | None = None) -> Run:
    """Simulate one realisation of a case with python-control (the reference engine).

    Parameters
    ----------
    controller : "indi" or "ndi_ndo".
    case : the scenario (true parameters, wind, sensors).
    settings : the shared model settings.
    seed, case_index, rep : identify the realisation's random streams (S11).
    n_steps : number of control steps (default ``settings.n_steps``).
    """
    loop = make_loop(controller, settings, case)
    return simulate_diagram(loop, loop_initial_state, controller, case, settings, seed=seed,
                            case_index=case_index, rep=rep, n_steps=n_steps)


def simulate_diagram(diagram: ct.InterconnectedSystem, initial_state: Callable, controller: str,
                     case: Case, settings: Settings, *, seed: int = 0, case_index: int = 0,
                     rep: int = 0, n_steps: int | None = None) -> Run:
    """Run any diagram with the loops' exogenous inputs through ``ct.input_output_response``.

    ``initial_state(diagram, settings, case, v_wind_0, n_acc_0, n_gyro_0)`` gives X0
    (e.g. ``loop_initial_state``); the outputs are grouped by base name into a ``Run``.
    """
    n = settings.n_steps if n_steps is None else int(n_steps)
    if n < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps!r}")
    Ts = settings.sample_time
    v_wind, n_acc, n_gyro = exogenous_sequences(case.wind, case.sensor, Ts, n, seed=seed,
                                                case_index=case_index, rep=rep)
    x0 = initial_state(diagram, settings, case, v_wind[0], n_acc[0], n_gyro[0])
    t = np.arange(n) * Ts
    U = np.hstack([v_wind, np.zeros((n, 6)), n_acc, n_gyro]).T
    outputs, t_div = respond_until_divergence(diagram, t, U, x0)
    sig = split_signals(list(diagram.output_labels), outputs)
    run = Run(controller, case.name, rep, t[:outputs.shape[1]], sig)
    if t_div is not None:
        run.status, run.diverged_at = f"diverged at t={t_div:.4g} s", t_div
    return run


def _segment(diagram, t, U, x):
    """Outputs and states of ``len(t)`` consecutive steps from state ``x``."""
    if t.size == 1:  # input_output_response needs two time points
        y = np.asarray(diagram.output(t[0], x, U[:, 0]), dtype=float).reshape(-1, 1)
        return y, np.asarray(x, dtype=float).reshape(-1, 1)
    resp = ct.input_output_response(diagram, t, U, X0=x, return_x=True)
    m = t.size
    return (np.array(resp.outputs, dtype=float).reshape(-1, m),
            np.array(resp.states, dtype=float).reshape(-1, m))


def respond_until_divergence(diagram: ct.InterconnectedSystem, t: np.ndarray, U: np.ndarray,
                             x0: np.ndarray, *,
                             chunk: int = 2000) -> tuple[np.ndarray, float | None]:
    """``ct.input_output_response`` in segments, stopping at a divergence (S12).

    The segments continue exactly where the previous one ended (the next state comes
    from ``diagram.dynamics``), so the samples equal one long response. A diverging run
    is cut at its first non-finite or out-of-box sample; when python-control cannot
    even evaluate the outputs (non-finite signals never settle: "algebraic loop
    detected"), the segment is halved down to the step that fails.

    Returns
    -------
    outputs : (n_outputs, n_done) ndarray, the samples up to the divergence (inclusive).
    t_div : time of the divergence, or None.
    """
    n, pieces, k, x = t.size, [], 0, np.asarray(x0, dtype=float)
    step = chunk
    t_div = None
    with np.errstate(all="ignore"):
        while k < n:
            m = min(step, n - k)
            try:
                y, xs = _segment(diagram, t[k:k + m], U[:, k:k + m], x)
            except RuntimeError:  # signals no longer finite
                if m > 1:
                    step = max(1, m // 2)
                    continue
                t_div = float(t[k])
                break
            p = y[[diagram.output_labels.index(f"p[{i}]") for i in range(3)]].T
            bad = divergence_time(t[k:k + m], p, y.T)
            if bad is not None:
                keep = int(np.searchsorted(t[k:k + m], bad)) + 1
                pieces.append(y[:, :keep])
                t_div = bad
                break
            pieces.append(y)
            k += m
            if k < n:
                x = np.asarray(diagram.dynamics(t[k - 1], xs[:, -1], U[:, k - 1]), dtype=float)
                if not np.all(np.isfinite(x)):
                    t_div = float(t[k])
                    break
            step = chunk
    outputs = np.hstack(pieces) if pieces else np.empty((diagram.noutputs, 0))
    return outputs, t_div
