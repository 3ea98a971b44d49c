"""The fast engine's one-lane API (MODEL.md S10): one realisation (``simulate_fast``), one
step from a loop state (``fast_step``), a deterministic run from a loop state
(``simulate_from``), all through a law's generated kernels."""
from __future__ import annotations

import numpy as np

from indindo.blocks.parameters import Case, Settings

from .. import registry
from ..registry import S_OWN
from ..simulate import Run
from .batch import run_lanes
from .layout import EXOGENOUS, N_EXO, WORK_ARRAYS
from .params import lane_parameters, shared_parameters
from .state import _layout
from .streams import Lane
from .templates import engine

__all__ = ["simulate_fast", "fast_step", "simulate_from"]


def simulate_fast(controller: str, case: Case, settings: Settings, *, seed: int = 0,
                  case_index: int = 0, rep: int = 0, n_steps: int | None = None,
                  record_every: int = 1, d_ext: np.ndarray | None = None) -> Run:
    """One realisation with the fast engine; the same ``Run`` as ``simulate_control``."""
    result = run_lanes([Lane(controller, case, case_index, rep, seed, record=True)], settings,
                       n_steps=n_steps, record_every=record_every, d_ext=d_ext)
    return result.runs[0]


def _one_lane(controller: str, settings: Settings, case: Case, x: np.ndarray):
    entry = registry.get(controller)
    layout = _layout(entry, settings)
    x = np.asarray(x, dtype=float)
    if x.shape != (layout.n_states,):
        raise ValueError(f"x must have shape ({layout.n_states},) for {controller!r}, "
                         f"got {x.shape}")
    return entry, layout, lane_parameters([controller], [case], settings)


def fast_step(controller: str, settings: Settings, case: Case, x: np.ndarray,
              exo: np.ndarray, t: float = 0.0) -> np.ndarray:
    """One step of the compiled loop from a python-control-ordered loop state.

    Parameters
    ----------
    x : (n,) state of ``make_loop(controller, settings, case)``.
    exo : (N_EXO,) one exogenous sample (``layout.EXOGENOUS``: v_wind, d_ext, n_acc, n_gyro).
    t : time of the step (enters the reference only).

    Returns
    -------
    (n,) the next state, in the same order.
    """
    entry, layout, p = _one_lane(controller, settings, case, x)
    exo = np.asarray(exo, dtype=float).reshape(N_EXO)
    xn = np.zeros(layout.n_states)
    y = np.zeros(S_OWN + entry.n_out + entry.n_scratch)
    engine(entry).step(layout.c0, layout.c1, float(t), np.asarray(x, dtype=float).copy(), exo,
                       p.mass[0], p.inertia[0], p.inertia_inv[0], p.drag[0], p.bias_acc[0],
                       p.bias_gyro[0], shared_parameters(settings, controller),
                       entry.pack(settings),
                       *(np.zeros(shape, dtype) for shape, dtype in WORK_ARRAYS.values()), xn,
                       y)
    return xn


def simulate_from(controller: str, settings: Settings, case: Case, x0: np.ndarray,
                  d_ext: np.ndarray, *, record_every: int = 1) -> np.ndarray:
    """Deterministic run of the compiled loop from a loop state (no wind, no noise).

    The IMU is ideal (no bias); ``d_ext`` (n, 6) is the external wrench of each step.
    Returns the loop states ``x_k`` (k = 0, record_every, ...) as (n_rec, n).
    """
    entry, layout, p = _one_lane(controller, settings, case, x0)
    d_ext = np.ascontiguousarray(d_ext, dtype=float)
    if d_ext.ndim != 2 or d_ext.shape[1] != EXOGENOUS.size("d_ext"):
        raise ValueError(f"d_ext must have shape (n, 6), got {d_ext.shape}")
    if int(record_every) != record_every or record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    states = np.zeros(((d_ext.shape[0] + record_every - 1) // record_every, layout.n_states))
    y = np.zeros(S_OWN + entry.n_out + entry.n_scratch)
    engine(entry).run_from(layout.c0, layout.c1, np.asarray(x0, dtype=float), d_ext,
                           p.mass[0], p.inertia[0], p.inertia_inv[0], p.drag[0],
                           shared_parameters(settings, controller), entry.pack(settings),
                           int(record_every),
                           states, y)
    return states
