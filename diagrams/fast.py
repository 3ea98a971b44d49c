"""The ``fast`` engine: many lanes of the Fig. 1 loops, compiled with numba.

A lane is one (controller, case, realisation). ``loop_step`` is the diagram of
``diagrams.loops`` compiled into one function: it calls the very same block kernels
in the order of one control step (MODEL.md S10), and its state vector is laid out exactly
like the python-control loop's (plant, then the filters / observer in the order of
``loop.syslist``), so the two engines can be compared state for state.

``run_lanes`` steps all lanes through the horizon in chunks: wind and noise are
streamed per realisation (common random numbers: the INDI and NDI+NDO lanes of one
realisation read the same chunk), the S12 metric sums are accumulated while stepping,
and full trajectories are kept only for the lanes that ask for them. A lane whose
state turns non-finite or leaves the 100 m box is stopped and marked diverged; the
others go on.
"""

from __future__ import annotations

import math
import time
from collections import namedtuple
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
from numba import njit, prange

from .metrics import N_SUMS, accumulate_step, metrics_from_sums, wrench_difference_sq
from indindo.blocks.allocation import allocation_inverse, allocation_matrix, matvec
from indindo.blocks.exogenous import ExogenousSource
from indindo.blocks.filters import backward_difference, filter_pole, low_pass_step
from indindo.blocks.indi import indi_law
from indindo.blocks.ndo import ndi_law, ndo_residual, observer_decay, observer_step
from indindo.blocks.parameters import Case, Settings
from indindo.blocks.plant import RigidBody, plant_step, translational_acceleration
from indindo.blocks.reference import lissajous, reference_arrays
from indindo.blocks.sensors import imu_measure
from indindo.blocks.tracking import gain_arrays, tracking_law

from .loops import first_samples
from .simulate import DIVERGENCE_RADIUS, Run

INDI, NDI_NDO = 0, 1
CONTROLLER_CODES = {"indi": INDI, "ndi_ndo": NDI_NDO}
N_EXO = 15        # v_wind (3), d_ext (6), n_acc (3), n_gyro (3)
N_LOOP_STATE = 48  # the largest loop (synchronised INDI)

# ---- lane state: the python-control state vector of the loop (block order of loops.py)
X_BODY, X_W_HELD, X_WIND_HELD, X_DEXT_HELD = 0, 18, 24, 27       # plant (33)
X_ACC_F, X_GYRO_F, X_INDI_DIFF, X_FORCE_F, X_TORQUE_F = 33, 36, 39, 42, 45  # INDI
X_NDO_DIFF, X_D_HAT = 33, 36                                       # NDI+NDO

# ---- signals of one step, named as the python-control loop's outputs
SIGNALS = (("p", 3), ("v", 3), ("R", 9), ("Omega", 3), ("e_p", 3), ("e_R", 3), ("nu", 6),
           ("w", 6), ("u", 6), ("w_applied", 6), ("acc_meas", 3), ("Omega_meas", 3),
           ("acc_f", 3), ("Omega_dot_f", 3), ("w_f", 6), ("d_hat", 6), ("Omega_dot_meas", 3))
_offsets = np.cumsum([0] + [n for _, n in SIGNALS])
SIGNAL_SLICES = {name: slice(int(a), int(a) + n) for (name, n), a in zip(SIGNALS, _offsets)}
N_SIGNALS = int(_offsets[-1])  # recorded part of the step buffer
(Y_P, Y_V, Y_R, Y_OMEGA, Y_EP, Y_ER, Y_NU, Y_W, Y_U, Y_WA, Y_ACCM, Y_OMM, Y_ACCF, Y_OMDF,
 Y_WF, Y_DHAT, Y_OMDM) = (int(a) for a in _offsets[:-1])
# scratch after the recorded signals: true acc, reference (24), residual (6)
Y_ACC = N_SIGNALS
Y_REF = Y_ACC + 3
Y_RES = Y_REF + 24
N_Y = Y_RES + 6
INDI_SIGNALS = ("p", "v", "R", "Omega", "e_p", "e_R", "nu", "w", "u", "w_applied", "acc_meas",
                "Omega_meas", "acc_f", "Omega_dot_f", "w_f")
NDO_SIGNALS = ("p", "v", "R", "Omega", "e_p", "e_R", "nu", "w", "u", "w_applied", "acc_meas",
               "Omega_meas", "d_hat", "Omega_dot_meas")

#: Parameters shared by every lane of a batch (one ``Settings``).
Shared = namedtuple("Shared", "synchronize noisy_feedback sample_time gravity mass_n inertia_n "
                              "phi_trans phi_rot decay gains reference r_cp F F_inv")
#: Per-lane arrays: controller code, true plant, sensor biases.
Lanes = namedtuple("Lanes", "controller mass inertia inertia_inv drag bias_acc bias_gyro")


def shared_parameters(settings: Settings) -> Shared:
    """Pack the settings into the compiled step's shared parameters."""
    Ts = settings.sample_time
    F = allocation_matrix(settings.platform)
    return Shared(
        synchronize=bool(settings.options.synchronize),
        noisy_feedback=bool(settings.options.noisy_state_feedback),
        sample_time=float(Ts), gravity=float(settings.platform.gravity),
        mass_n=float(settings.platform.mass), inertia_n=settings.platform.inertia_matrix,
        phi_trans=filter_pole(settings.filters.translational_cutoff_hz, Ts),
        phi_rot=filter_pole(settings.filters.rotational_cutoff_hz, Ts),
        decay=observer_decay(settings.observer, Ts),
        gains=np.array(gain_arrays(settings.gains)),
        reference=np.array(reference_arrays(settings.reference)),
        r_cp=np.asarray(settings.options.center_of_pressure, dtype=float),
        F=F, F_inv=allocation_inverse(F))


def lane_parameters(controllers: Sequence[str], cases: Sequence[Case],
                    settings: Settings) -> Lanes:
    """Per-lane arrays for the given (controller, case) pairs."""
    n = len(controllers)
    lanes = Lanes(np.zeros(n, np.int64), np.zeros(n), np.zeros((n, 3, 3)), np.zeros((n, 3, 3)),
                  np.zeros(n), np.zeros(n), np.zeros(n))
    for i, (controller, case) in enumerate(zip(controllers, cases)):
        if controller not in CONTROLLER_CODES:
            raise ValueError(f"controller must be one of {tuple(CONTROLLER_CODES)}, "
                             f"got {controller!r}")
        mass, J, J_inv, drag, _, _ = RigidBody.from_case(settings.platform, case,
                                                         settings.options).arrays()
        lanes.controller[i] = CONTROLLER_CODES[controller]
        lanes.mass[i], lanes.inertia[i], lanes.inertia_inv[i] = mass, J, J_inv
        lanes.drag[i] = drag
        lanes.bias_acc[i], lanes.bias_gyro[i] = case.sensor.bias_acc, case.sensor.bias_gyro
    return lanes


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def loop_step(controller, t, x, exo, mass, inertia, inertia_inv, drag, bias_acc, bias_gyro,
              c, work, x_next, y):
    """One control step of either loop (MODEL.md S10), from state ``x`` to ``x_next``.

    Parameters
    ----------
    controller : INDI (0) or NDI_NDO (1).   t : time t_k [s].
    x : (48,) loop state (python-control order).   exo : (15,) v_wind, d_ext, n_acc, n_gyro.
    mass, inertia, inertia_inv, drag : true plant.   bias_acc, bias_gyro : IMU biases.
    c : ``Shared`` parameters.   work : (5, 18) RK4 scratch.
    x_next : (48,) next state.   y : (N_Y,) signals of this step (see ``SIGNALS``).
    """
    body = x[0:18]
    w_held = x[X_W_HELD:X_W_HELD + 6]
    R = body[6:15]
    omega = body[15:18]
    v_wind = exo[0:3]
    d_ext = exo[3:9]
    # (1) sensors, from x_k and the inputs held over the last step
    acc = y[Y_ACC:Y_ACC + 3]
    translational_acceleration(body, w_held[0:3], x[X_WIND_HELD:X_WIND_HELD + 3],
                               x[X_DEXT_HELD:X_DEXT_HELD + 6], mass, drag, c.gravity, acc)
    acc_meas = y[Y_ACCM:Y_ACCM + 3]
    omega_meas = y[Y_OMM:Y_OMM + 3]
    imu_measure(acc, omega, exo[9:12], exo[12:15], bias_acc, bias_gyro, acc_meas, omega_meas)
    # (2) reference and virtual accelerations
    ref = y[Y_REF:Y_REF + 24]
    rp = c.reference
    lissajous(t, rp[0], rp[1], rp[2], rp[3], rp[4], rp[5], ref)
    omega_fb = omega_meas if c.noisy_feedback else omega
    nu = y[Y_NU:Y_NU + 6]
    tracking_law(body[0:3], body[3:6], R, omega_fb, ref, c.gains[0], c.gains[1], c.gains[2],
                 c.gains[3], nu, y[Y_EP:Y_EP + 3], y[Y_ER:Y_ER + 3])
    # (3) controller
    w = y[Y_W:Y_W + 6]
    if controller == INDI:
        acc_f = y[Y_ACCF:Y_ACCF + 3]
        low_pass_step(x[X_ACC_F:X_ACC_F + 3], acc_meas, c.phi_trans, acc_f)
        omega_f = x_next[X_GYRO_F:X_GYRO_F + 3]
        low_pass_step(x[X_GYRO_F:X_GYRO_F + 3], omega_meas, c.phi_rot, omega_f)
        omega_dot_f = y[Y_OMDF:Y_OMDF + 3]
        backward_difference(x[X_INDI_DIFF:X_INDI_DIFF + 3], omega_f, c.sample_time, omega_dot_f)
        w_f = y[Y_WF:Y_WF + 6]
        if c.synchronize:
            low_pass_step(x[X_FORCE_F:X_FORCE_F + 3], w_held[0:3], c.phi_trans, w_f[0:3])
            low_pass_step(x[X_TORQUE_F:X_TORQUE_F + 3], w_held[3:6], c.phi_rot, w_f[3:6])
            for i in range(6):
                x_next[X_FORCE_F + i] = w_f[i]
        else:
            for i in range(6):
                w_f[i] = w_held[i]
        indi_law(nu, R, acc_f, omega_dot_f, w_f, c.mass_n, c.inertia_n, w)
        for i in range(3):
            x_next[X_ACC_F + i] = acc_f[i]
            x_next[X_INDI_DIFF + i] = omega_f[i]
    else:
        omega_dot_meas = y[Y_OMDM:Y_OMDM + 3]
        backward_difference(x[X_NDO_DIFF:X_NDO_DIFF + 3], omega_meas, c.sample_time,
                            omega_dot_meas)
        r = y[Y_RES:Y_RES + 6]
        ndo_residual(acc_meas, omega_meas, omega_dot_meas, R, w_held, c.mass_n, c.inertia_n,
                     c.gravity, r)
        d_hat = y[Y_DHAT:Y_DHAT + 6]
        observer_step(x[X_D_HAT:X_D_HAT + 6], r, c.decay, d_hat)
        ndi_law(nu, R, omega_fb, d_hat, c.mass_n, c.inertia_n, c.gravity, w)
        for i in range(3):
            x_next[X_NDO_DIFF + i] = omega_meas[i]
        for i in range(6):
            x_next[X_D_HAT + i] = d_hat[i]
    # (4) allocation u = F^-1 w, applied wrench F u
    u = y[Y_U:Y_U + 6]
    matvec(c.F_inv, w, u)
    w_applied = x_next[X_W_HELD:X_W_HELD + 6]
    matvec(c.F, u, w_applied)
    # (5) plant
    plant_step(body, w_applied, v_wind, d_ext, mass, inertia, inertia_inv, drag, c.r_cp,
               c.gravity, c.sample_time, work, x_next[0:18])
    for i in range(3):
        x_next[X_WIND_HELD + i] = v_wind[i]
    for i in range(6):
        x_next[X_DEXT_HELD + i] = d_ext[i]
    # outputs that are states at t_k
    for i in range(18):
        y[Y_P + i] = body[i]
    for i in range(6):
        y[Y_WA + i] = w_held[i]


@njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _advance(k0, n, x, x_next, y, exo, exo_index, lanes, c, active, diverged_step, sums,
             k_ss, w_hist, record_slot, record_every, records, works):
    """Step every active lane through ``n`` steps starting at step ``k0`` (lanes in parallel)."""
    for lane in prange(x.shape[0]):
        if not active[lane]:
            continue
        e = exo_index[lane]
        slot = record_slot[lane]
        controller = lanes.controller[lane]
        for j in range(n):
            k = k0 + j
            xl = x[lane]
            yl = y[lane]
            loop_step(controller, k * c.sample_time, xl, exo[e, j], lanes.mass[lane],
                      lanes.inertia[lane], lanes.inertia_inv[lane], lanes.drag[lane],
                      lanes.bias_acc[lane], lanes.bias_gyro[lane], c, works[lane],
                      x_next[lane], yl)
            accumulate_step(sums[lane], k, k_ss, yl[Y_EP:Y_EP + 3], yl[Y_ER:Y_ER + 3],
                            yl[Y_W:Y_W + 6])
            for i in range(6):
                w_hist[lane, j, i] = yl[Y_W + i]
            if slot >= 0 and k % record_every == 0:
                records[slot, k // record_every, :] = yl[:N_SIGNALS]
            # divergence: non-finite state or signals, or |p| > 100 m (every step: cheap)
            s = 0.0
            for i in range(x.shape[1]):
                s += x_next[lane, i]
            for i in range(6):
                s += yl[Y_W + i]
            p2 = yl[Y_P] ** 2 + yl[Y_P + 1] ** 2 + yl[Y_P + 2] ** 2
            if not math.isfinite(s) or p2 > DIVERGENCE_RADIUS ** 2:
                active[lane] = False
                diverged_step[lane] = k
                break
            for i in range(x.shape[1]):
                xl[i] = x_next[lane, i]


@njit(cache=True, nogil=True)
def _accumulate_pairs(n, pairs, w_hist, pair_sums):
    """Add ``|w_INDI,k - w_NDO,k|^2`` of each lane pair over a chunk (S12 RMS_dw)."""
    for p in range(pairs.shape[0]):
        a, b = pairs[p, 0], pairs[p, 1]
        for j in range(n):
            pair_sums[p] += wrench_difference_sq(w_hist[a, j], w_hist[b, j])


# ---------------------------------------------------------------- the Python API
@dataclass(frozen=True)
class Lane:
    """One lane: a controller on one realisation of a case.

    ``case_index`` and ``rep`` (with ``seed``) select the random streams (S11); lanes
    with the same (case_index, rep, seed) share wind and noise (common random numbers).
    """

    controller: str
    case: Case
    case_index: int = 0
    rep: int = 0
    seed: int = 0
    record: bool = False


@dataclass
class BatchResult:
    """What ``run_lanes`` returns: per-lane metrics, status and optional trajectories."""

    lanes: list[Lane]
    metrics: list[dict[str, float]]
    diverged_at: list[float | None]
    pair_rms_dw: dict[tuple[int, int], float]
    runs: dict[int, Run] = field(default_factory=dict)
    wall_time: float = 0.0
    n_steps: int = 0


def _exogenous_key(lane: Lane) -> tuple:
    return (lane.seed, lane.case_index, lane.rep, lane.case.wind, lane.case.sensor)


def run_lanes(lanes: Sequence[Lane], settings: Settings, *, n_steps: int | None = None,
              record_every: int = 1, chunk: int | None = None,
              d_ext: np.ndarray | None = None,
              progress: Callable[[int, int], None] | None = None) -> BatchResult:
    """Simulate many lanes with the fast engine.

    Parameters
    ----------
    lanes : the lanes; INDI and NDI+NDO lanes of the same realisation are paired
        for ``RMS_dw``.
    settings : shared model settings.
    n_steps : horizon in steps (default ``settings.n_steps``).
    record_every : keep every m-th step of the recorded lanes' signals.
    chunk : steps per chunk of streamed wind / noise (default 2000; the results do not
        depend on it).
    d_ext : optional (n_steps, 6) external wrench applied to every lane.
    progress : called as ``progress(steps_done, n_steps)`` after each chunk.
    """
    lanes = list(lanes)
    n_total = settings.n_steps if n_steps is None else int(n_steps)
    if n_total < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps!r}")
    if int(record_every) != record_every or record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    if d_ext is not None:
        d_ext = np.asarray(d_ext, dtype=float)
        if d_ext.shape != (n_total, 6):
            raise ValueError(f"d_ext must have shape ({n_total}, 6), got {d_ext.shape}")
    t0 = time.perf_counter()
    Ts = settings.sample_time
    c = shared_parameters(settings)
    params = lane_parameters([ln.controller for ln in lanes], [ln.case for ln in lanes], settings)
    n_lanes = len(lanes)

    # one exogenous stream per distinct realisation (common random numbers)
    keys: dict[tuple, int] = {}
    sources: list[ExogenousSource] = []
    exo_index = np.zeros(n_lanes, np.int64)
    for i, ln in enumerate(lanes):
        key = _exogenous_key(ln)
        if key not in keys:
            keys[key] = len(sources)
            sources.append(ExogenousSource(ln.case.wind, ln.case.sensor, Ts, ln.seed,
                                           ln.case_index, ln.rep))
        exo_index[i] = keys[key]

    # pairs (INDI, NDI+NDO) of the same case and realisation
    by_real: dict[tuple, dict[str, int]] = {}
    for i, ln in enumerate(lanes):
        by_real.setdefault((ln.case.name, ln.case_index, ln.rep, ln.seed), {})[ln.controller] = i
    pairs = np.array([[d["indi"], d["ndi_ndo"]] for d in by_real.values()
                      if "indi" in d and "ndi_ndo" in d], dtype=np.int64).reshape(-1, 2)

    x = np.zeros((n_lanes, N_LOOP_STATE))
    x_next = np.zeros_like(x)
    y = np.zeros((n_lanes, N_Y))
    works = np.zeros((n_lanes, 5, 18))
    active = np.ones(n_lanes, dtype=np.bool_)
    diverged_step = np.full(n_lanes, -1, np.int64)
    sums = np.zeros((n_lanes, N_SUMS))
    pair_sums = np.zeros(len(pairs))
    record_slot = np.full(n_lanes, -1, np.int64)
    recorded = [i for i, ln in enumerate(lanes) if ln.record]
    record_slot[recorded] = np.arange(len(recorded))
    n_records = (n_total + record_every - 1) // record_every
    records = np.zeros((len(recorded), n_records, N_SIGNALS))
    k_ss = int(round(settings.steady_state_start / Ts))

    chunk = min(2000 if chunk is None else int(chunk), n_total)
    if chunk < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk!r}")
    # buffers reused by every chunk; the kernels read the first n steps of them
    exo = np.zeros((len(sources), chunk, N_EXO))
    w_hist = np.zeros((n_lanes, chunk, 6))
    done = 0
    while done < n_total:
        n = min(chunk, n_total - done)
        for s, src in enumerate(sources):
            v_wind, n_acc, n_gyro = src.take(n)
            exo[s, :n, 0:3], exo[s, :n, 9:12], exo[s, :n, 12:15] = v_wind, n_acc, n_gyro
        if d_ext is not None:
            exo[:, :n, 3:9] = d_ext[done:done + n]
        if done == 0:
            for i, ln in enumerate(lanes):
                x[i] = initial_loop_state(ln.controller, settings, ln.case,
                                          exo[exo_index[i], 0])
        _advance(done, n, x, x_next, y, exo, exo_index, params, c, active, diverged_step,
                 sums, k_ss, w_hist, record_slot, record_every, records, works)
        _accumulate_pairs(n, pairs, w_hist, pair_sums)
        done += n
        if progress is not None:
            progress(done, n_total)

    diverged_at = [None if d < 0 else float(d * Ts) for d in diverged_step]
    metrics = []
    for i in range(n_lanes):
        m = metrics_from_sums(sums[i], n_total, k_ss, Ts)
        if diverged_at[i] is not None:
            m = {k: math.nan for k in m}
        metrics.append(m)
    pair_rms = {}
    for p, (a, b) in enumerate(pairs):
        bad = diverged_at[a] is not None or diverged_at[b] is not None
        pair_rms[(int(a), int(b))] = math.nan if bad else math.sqrt(pair_sums[p] / n_total)
    runs = {}
    t = np.arange(0, n_total, record_every) * Ts
    for i in recorded:
        ln = lanes[i]
        names = INDI_SIGNALS if ln.controller == "indi" else NDO_SIGNALS
        rec = records[record_slot[i]]
        run = Run(ln.controller, ln.case.name, ln.rep, t,
                  {name: rec[:, SIGNAL_SLICES[name]].copy() for name in names})
        if diverged_at[i] is not None:
            run.status, run.diverged_at = f"diverged at t={diverged_at[i]:.4g} s", diverged_at[i]
            keep = t <= diverged_at[i]
            run.t = t[keep]
            run.signals = {k: v[keep] for k, v in run.signals.items()}
        runs[i] = run
    return BatchResult(lanes, metrics, diverged_at, pair_rms, runs,
                       time.perf_counter() - t0, n_total)


def initial_loop_state(controller: str, settings: Settings, case: Case,
                       exo_0: np.ndarray) -> np.ndarray:
    """(48,) initial lane state from the first exogenous sample (S6, S10).

    The same values, in the same order, as ``diagrams.loops.loop_initial_state`` gives the
    python-control loop (the tests check the two engines step for step).
    """
    s = first_samples(settings, case, exo_0[0:3], exo_0[9:12], exo_0[12:15], exo_0[3:9])
    x = np.zeros(N_LOOP_STATE)
    x[X_BODY:X_BODY + 18] = s["x0"]
    x[X_W_HELD:X_W_HELD + 6] = s["w_hover"]
    x[X_WIND_HELD:X_WIND_HELD + 3] = s["v_wind0"]
    x[X_DEXT_HELD:X_DEXT_HELD + 6] = s["d_ext0"]
    if controller == "indi":
        x[X_ACC_F:X_ACC_F + 3] = s["acc_meas0"]
        x[X_GYRO_F:X_GYRO_F + 3] = s["omega_meas0"]
        x[X_INDI_DIFF:X_INDI_DIFF + 3] = s["omega_f0"]
        x[X_FORCE_F:X_FORCE_F + 6] = s["w_hover"]  # unused without synchronisation
    else:
        x[X_NDO_DIFF:X_NDO_DIFF + 3] = s["omega_meas0"]
    return x


def simulate_fast(controller: str, case: Case, settings: Settings, *, seed: int = 0,
                  case_index: int = 0, rep: int = 0, n_steps: int | None = None,
                  record_every: int = 1, d_ext: np.ndarray | None = None) -> Run:
    """One realisation with the fast engine; the same ``Run`` as ``simulate_control``."""
    result = run_lanes([Lane(controller, case, case_index, rep, seed, record=True)], settings,
                       n_steps=n_steps, record_every=record_every, d_ext=d_ext)
    return result.runs[0]


def fast_step(controller: str, settings: Settings, case: Case, x: np.ndarray,
              exo: np.ndarray, t: float = 0.0) -> np.ndarray:
    """One step of the compiled loop from a python-control-ordered loop state.

    Parameters
    ----------
    x : (n,) state of ``make_loop(controller, settings, case)`` (n = 48, 42 or 42).
    exo : (15,) ``[v_wind, d_ext, n_acc, n_gyro]``.
    t : time of the step (enters the reference only).

    Returns
    -------
    (n,) the next state, in the same order.
    """
    x = np.asarray(x, dtype=float)
    exo = np.asarray(exo, dtype=float).reshape(N_EXO)
    c = shared_parameters(settings)
    p = lane_parameters([controller], [case], settings)
    xs = np.zeros(N_LOOP_STATE)
    xs[:x.size] = x
    xn = np.zeros(N_LOOP_STATE)
    loop_step(p.controller[0], float(t), xs, exo, p.mass[0], p.inertia[0], p.inertia_inv[0],
              p.drag[0], p.bias_acc[0], p.bias_gyro[0], c, np.zeros((5, 18)), xn,
              np.zeros(N_Y))
    return xn[:x.size]
