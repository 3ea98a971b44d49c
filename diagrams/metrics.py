"""Performance metrics of a run (MODEL.md S12).

One implementation: ``accumulate_step`` adds step k's contribution to running sums
(the fast engine calls it while stepping) and ``metrics_from_sums`` turns the sums into
the metrics. ``run_metrics`` feeds a recorded trajectory through the same kernel.

    RMS_p    = sqrt(mean_k |e_p,k|^2),   RMS_R = sqrt(mean_k |e_R,k|^2)
    RMS_*_ss = the same over k >= round(t_ss / Ts)
    E_w      = Ts * sum_k |w_k|^2
    RMS_dw   = sqrt(mean_k |w_INDI,k - w_NDO,k|^2)
    T_off    = Ts * the longest run of consecutive steps with |e_p,k| > OFF_TRACK_DISTANCE

(``off_track_time``: a run whose ``T_off`` reaches a stated time is *lost*, S12.)

What the rotors were asked for (MODEL.md S16), one kernel too: ``accumulate_vehicle_step``
(the fast engine calls it while stepping, ``vehicle_run_metrics`` feeds it a recorded
run; the demand ``F^-1 w`` comes from ``demanded_input``, or is the unlimited
allocation's ``u`` itself), ``vehicle_metrics_from_sums`` turns its sums into
``VEHICLE_METRICS``. With
``u_dem = F^-1 w_k`` the demanded and ``u_k`` the applied rotor inputs:

    frac_negative_thrust = mean_k [any_i u_dem,i < 0]
    frac_beyond_limits   = mean_k [any_i u_dem,i outside [lower_i, upper_i]]
    frac_at_limit        = mean_k [any_i |u_i - bound| <= 1e-9 u_max]   (NaN, limits off)
    u_peak_over_max      = max_k,i |u_dem,i| / u_max
    asked_beyond_limits  = 1 if frac_beyond_limits > 0 else 0
    force_peak, torque_peak = max_k |F_b,k|, max_k |tau_b,k|
    force_ss, torque_ss     = the same means over k >= k_ss
    energy_applied          = Ts * sum_k |w_held,k|^2

``energy_applied`` is ``E_w`` on the wrench the rotors produce, ``w_held,k`` the wrench the
plant holds over step k (``F u`` of the rotor inputs it receives: after the box
allocation, the command delay and the rotor lag); on the paper's vehicle ``w_held = F F^-1
w``, so it equals ``energy`` to rounding. It is a column of its own
(``APPLIED_WRENCH_METRICS``), beside ``VEHICLE_METRICS``.

The box is that of the rotor limits in force, or the reference ``RotorLimits()``
(thrust-to-weight 2.5, ``u_min = 0``) when they are off (``rotor_box``).
"""

from __future__ import annotations

import itertools
import math
from typing import NamedTuple

import numpy as np

from indindo.blocks._jit import kernel

__all__ = ["SUM_EP", "SUM_ER", "SUM_EP_SS", "SUM_ER_SS", "SUM_W", "SUM_OFF_TRACK",
           "SUM_OFF_TRACK_LONGEST", "N_SUMS", "METRICS", "LOSS_METRICS", "OFF_TRACK_DISTANCE",
           "accumulate_step", "accumulate_run", "steady_state_index", "metrics_from_sums",
           "metrics_of_runs", "run_metrics", "wrench_difference_sq", "rms_wrench_difference",
           "N_VEHICLE_SUMS", "ROTOR_INPUT_METRICS", "WRENCH_METRICS", "VEHICLE_METRICS",
           "APPLIED_WRENCH_METRICS",
           "AT_LIMIT_TOLERANCE", "RotorBox", "rotor_box", "demanded_input",
           "accumulate_vehicle_step", "accumulate_vehicle_run", "vehicle_metrics_from_sums",
           "vehicle_metrics_of_runs", "vehicle_run_metrics"]

#: running sums: |e_p|^2, |e_R|^2, the same from k_ss on, |w|^2, then the steps of the
#: current run of steps off the track and the longest such run so far
SUM_EP, SUM_ER, SUM_EP_SS, SUM_ER_SS, SUM_W, SUM_OFF_TRACK, SUM_OFF_TRACK_LONGEST = range(7)
N_SUMS = 7
METRICS = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy")
#: the metric of tracking loss: the longest time the position error stays off the track
LOSS_METRICS = ("off_track_time",)
#: a position error above this distance [m] is off the track (S12)
OFF_TRACK_DISTANCE = 1.0


@kernel
def accumulate_step(sums, k, k_ss, e_p, e_R, w):
    """Add step k's squared errors and squared wrench to ``sums`` (``N_SUMS``,), and count
    it in the run of steps off the track (``|e_p| > OFF_TRACK_DISTANCE``)."""
    ep2 = e_p[0] * e_p[0] + e_p[1] * e_p[1] + e_p[2] * e_p[2]
    eR2 = e_R[0] * e_R[0] + e_R[1] * e_R[1] + e_R[2] * e_R[2]
    w2 = 0.0
    for i in range(6):
        w2 += w[i] * w[i]
    sums[SUM_EP] += ep2
    sums[SUM_ER] += eR2
    if k >= k_ss:
        sums[SUM_EP_SS] += ep2
        sums[SUM_ER_SS] += eR2
    sums[SUM_W] += w2
    # a choice of values, no branch around the stores (the lane blocks' vector loop)
    off = ep2 > OFF_TRACK_DISTANCE * OFF_TRACK_DISTANCE
    streak = sums[SUM_OFF_TRACK] + 1.0 if off else 0.0
    sums[SUM_OFF_TRACK] = streak
    longest = sums[SUM_OFF_TRACK_LONGEST]
    sums[SUM_OFF_TRACK_LONGEST] = streak if streak > longest else longest


@kernel
def accumulate_run(e_p, e_R, w, k_ss, sums):
    """``accumulate_step`` over a whole (n, 3), (n, 3), (n, 6) trajectory."""
    for k in range(e_p.shape[0]):
        accumulate_step(sums, k, k_ss, e_p[k], e_R[k], w[k])


def steady_state_index(steady_state_start: float, sample_time: float) -> int:
    """First sample of the steady-state window, ``round(t_ss / Ts)`` (S12)."""
    return int(round(steady_state_start / sample_time))


def metrics_from_sums(sums: np.ndarray, n_steps: int, k_ss: int,
                      sample_time: float) -> dict[str, float]:
    """The S12 metrics of one run from its running sums over ``n_steps`` samples."""
    return metrics_of_runs(np.asarray(sums)[None], n_steps, k_ss, sample_time)[0]


def metrics_of_runs(sums: np.ndarray, n_steps: int, k_ss: int,
                    sample_time: float) -> list[dict[str, float]]:
    """``metrics_from_sums`` of many runs at once: row r of ``sums`` (m, >= N_SUMS) the sums
    of run r (the same values, computed column by column)."""
    n_ss = n_steps - k_ss
    none = math.nan  # one object, as ``metrics_from_sums`` always gave (equal to itself)
    return _rows({
        "rms_p": np.sqrt(sums[:, SUM_EP] / n_steps),
        "rms_R": np.sqrt(sums[:, SUM_ER] / n_steps),
        "rms_p_ss": np.sqrt(sums[:, SUM_EP_SS] / n_ss) if n_ss > 0 else none,
        "rms_R_ss": np.sqrt(sums[:, SUM_ER_SS] / n_ss) if n_ss > 0 else none,
        "energy": sample_time * sums[:, SUM_W],
        "off_track_time": sample_time * sums[:, SUM_OFF_TRACK_LONGEST],
    })


def _rows(columns: dict[str, np.ndarray | float]) -> list[dict[str, float]]:
    """One ``{name: float}`` per row of the equally long ``columns`` (a float: the same
    value in every row)."""
    names = list(columns)
    values = [c.tolist() if isinstance(c, np.ndarray) else itertools.repeat(c)
              for c in columns.values()]
    return [dict(zip(names, row)) for row in zip(*values)]


def run_metrics(e_p: np.ndarray, e_R: np.ndarray, w: np.ndarray, *, sample_time: float,
                steady_state_start: float = 2.5) -> dict[str, float]:
    """S12 metrics of a recorded run (every step recorded).

    Parameters
    ----------
    e_p, e_R : (n, 3) position [m] and attitude errors.   w : (n, 6) commanded wrench.
    sample_time : Ts [s].   steady_state_start : t_ss [s].
    """
    e_p, e_R, w = (np.ascontiguousarray(a, dtype=float) for a in (e_p, e_R, w))
    k_ss = steady_state_index(steady_state_start, sample_time)
    sums = np.zeros(N_SUMS)
    accumulate_run(e_p, e_R, w, k_ss, sums)
    return metrics_from_sums(sums, e_p.shape[0], k_ss, sample_time)


@kernel
def wrench_difference_sq(w_a, w_b):
    """``|w_a - w_b|^2`` of two (6,) wrenches (one step of RMS_dw)."""
    s = 0.0
    for i in range(6):
        d = w_a[i] - w_b[i]
        s += d * d
    return s


@kernel
def _sum_wrench_difference_sq(w_a, w_b):
    s = 0.0
    for k in range(w_a.shape[0]):
        s += wrench_difference_sq(w_a[k], w_b[k])
    return s


def rms_wrench_difference(w_indi: np.ndarray, w_ndo: np.ndarray) -> float:
    """``RMS_dw = sqrt(mean_k |w_INDI,k - w_NDO,k|^2)`` of a paired run (S12)."""
    w_a = np.ascontiguousarray(w_indi, dtype=float)
    w_b = np.ascontiguousarray(w_ndo, dtype=float)
    if w_a.shape != w_b.shape or w_a.ndim != 2 or w_a.shape[1] != 6:
        raise ValueError(f"w_indi and w_ndo must both be (n, 6), got {w_a.shape}, {w_b.shape}")
    return math.sqrt(_sum_wrench_difference_sq(w_a, w_b) / w_a.shape[0])


# ------------------------------------------------ what the rotors were asked for (S16)
#: running sums of the rotor-input and wrench metrics (after the S12 ones in the fast
#: engine's sums): steps with a negative demanded input, steps with the demand outside
#: the box, steps with an applied input on a bound, peak |u_dem,i| / u_max, peak |F_b|,
#: peak |tau_b|, the sums of |F_b|, |tau_b| from k_ss on, and the sum of |w_held|^2
(VSUM_NEGATIVE, VSUM_BEYOND, VSUM_AT_LIMIT, VMAX_U, VMAX_FORCE, VMAX_TORQUE, VSUM_FORCE_SS,
 VSUM_TORQUE_SS, VSUM_W_HELD) = range(9)
N_VEHICLE_SUMS = 9
#: the rotor-input columns: the demand against the rotor box (the rotor limits' columns,
#: ``diagrams.vehicle_options``)
ROTOR_INPUT_METRICS = ("frac_negative_thrust", "frac_beyond_limits", "frac_at_limit",
                       "u_peak_over_max", "asked_beyond_limits")
#: the wrench columns: peaks and steady-state means of the commanded force and torque
WRENCH_METRICS = ("force_peak", "torque_peak", "force_ss", "torque_ss")
#: every column of ``vehicle_metrics_from_sums``, in the tables' order
VEHICLE_METRICS = ROTOR_INPUT_METRICS + WRENCH_METRICS
#: the energy on the wrench the rotors produce (``E_w`` of ``w_held``), a column of its own
APPLIED_WRENCH_METRICS = ("energy_applied",)
#: an applied input within this fraction of u_max of a bound sits on it
AT_LIMIT_TOLERANCE = 1e-9


class RotorBox(NamedTuple):
    """The box the rotor-input metrics measure against (S16).

    ``F_inv`` (6, 6) gives the demanded input ``u_dem = F^-1 w``; ``lower``, ``upper`` (6,)
    and ``u_max`` are those of the rotor limits in force, or of the reference box
    ``RotorLimits()`` (thrust-to-weight 2.5, ``u_min = 0``) when the limits are off
    (``limits`` False: no applied input is ever on a bound); ``F`` (6, 6) the allocation
    matrix (the wrench ``F u`` of rotor inputs ``u``).
    """

    F_inv: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    u_max: float
    limits: bool
    F: np.ndarray | None = None


def rotor_box(settings) -> RotorBox:
    """The ``RotorBox`` of a ``blocks.parameters.Settings``."""
    from indindo.blocks.allocation import allocation_inverse, allocation_matrix
    from indindo.blocks.vehicle import RotorLimits

    limits = settings.vehicle.rotor_limits
    box = RotorLimits() if limits is None else limits
    lower, upper = box.bounds(settings.platform)
    F = allocation_matrix(settings.platform)
    return RotorBox(np.ascontiguousarray(allocation_inverse(F)),
                    np.ascontiguousarray(lower, dtype=float),
                    np.ascontiguousarray(upper, dtype=float),
                    float(box.upper(settings.platform)), limits is not None,
                    np.ascontiguousarray(F, dtype=float))


@kernel
def demanded_input(F_inv, w, u_dem):
    """``u_dem = F^-1 w`` (6,), each entry summed ``j = 0..5`` in order, like
    ``allocation.matvec``: the unlimited allocation's ``u`` is the demand to the last bit."""
    for i in range(F_inv.shape[0]):
        s = 0.0
        for j in range(6):
            s += F_inv[i, j] * w[j]
        u_dem[i] = s


@kernel
def accumulate_vehicle_step(vsums, k, k_ss, w, u_dem, u, w_held, lower, upper, u_max, limits):
    """Add step k's rotor-input and wrench terms to ``vsums`` (``N_VEHICLE_SUMS``,).

    ``w`` (6,) the commanded wrench, ``u_dem`` (6,) the demand ``F^-1 w``
    (``demanded_input``; without limits it is the allocation's ``u``), ``u`` (6,) the rotor
    inputs applied (the limited allocation's output), ``w_held`` (6,) the wrench the plant
    holds over the step (the rotors' ``F u``).
    """
    # written without branches around loads and stores (choices of values only), so that
    # the fast engine's blocks of lanes run it as one vector loop (diagrams.block_engine);
    # a count adds 0.0 or 1.0 to a non-negative sum, a peak keeps the larger of two values
    # (the old one when the new is NaN): the numbers of the plain ``if`` form, bit for bit
    negative = False
    beyond = False
    at_limit = False
    peak = 0.0
    tol = AT_LIMIT_TOLERANCE * u_max
    for i in range(u_dem.shape[0]):
        d, a = u_dem[i], u[i]
        negative = negative | (d < 0.0)
        beyond = beyond | (d < lower[i]) | (d > upper[i])
        magnitude = abs(d)
        peak = magnitude if magnitude > peak else peak
        at_limit = at_limit | (limits & ((abs(a - lower[i]) <= tol) | (abs(a - upper[i]) <= tol)))
    force = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    torque = math.sqrt(w[3] * w[3] + w[4] * w[4] + w[5] * w[5])
    vsums[VSUM_NEGATIVE] += 1.0 if negative else 0.0
    vsums[VSUM_BEYOND] += 1.0 if beyond else 0.0
    vsums[VSUM_AT_LIMIT] += 1.0 if at_limit else 0.0
    ratio, old = peak / u_max, vsums[VMAX_U]
    vsums[VMAX_U] = ratio if ratio > old else old
    old = vsums[VMAX_FORCE]
    vsums[VMAX_FORCE] = force if force > old else old
    old = vsums[VMAX_TORQUE]
    vsums[VMAX_TORQUE] = torque if torque > old else old
    if k >= k_ss:
        vsums[VSUM_FORCE_SS] += force
        vsums[VSUM_TORQUE_SS] += torque
    held2 = 0.0
    for i in range(6):
        held2 += w_held[i] * w_held[i]
    vsums[VSUM_W_HELD] += held2


@kernel
def accumulate_vehicle_run(w, u, w_held, k_ss, F_inv, lower, upper, u_max, limits, vsums,
                           u_dem):
    """``accumulate_vehicle_step`` over a whole (n, 6), (n, 6), (n, 6) trajectory
    (``u_dem``: a scratch row of ``F_inv.shape[0]``)."""
    for k in range(w.shape[0]):
        demanded_input(F_inv, w[k], u_dem)
        accumulate_vehicle_step(vsums, k, k_ss, w[k], u_dem, u[k], w_held[k], lower, upper,
                                u_max, limits)


def vehicle_metrics_from_sums(vsums: np.ndarray, n_steps: int, k_ss: int, limits: bool, *,
                              sample_time: float = math.nan) -> dict[str, float]:
    """The rotor-input and wrench metrics (``VEHICLE_METRICS``, then
    ``APPLIED_WRENCH_METRICS``) of one run from its sums.

    ``frac_at_limit`` is NaN when the limits are off, ``force_ss`` / ``torque_ss`` when the
    steady-state window is empty, ``energy_applied`` when ``sample_time`` is not given.
    """
    return vehicle_metrics_of_runs(np.asarray(vsums)[None], n_steps, k_ss, limits,
                                   sample_time=sample_time)[0]


def vehicle_metrics_of_runs(vsums: np.ndarray, n_steps: int, k_ss: int, limits: bool, *,
                            sample_time: float = math.nan) -> list[dict[str, float]]:
    """``vehicle_metrics_from_sums`` of many runs at once: row r of ``vsums``
    (m, >= N_VEHICLE_SUMS) the sums of run r."""
    n_ss = n_steps - k_ss
    none = math.nan
    beyond = vsums[:, VSUM_BEYOND] / n_steps
    return _rows({
        "frac_negative_thrust": vsums[:, VSUM_NEGATIVE] / n_steps,
        "frac_beyond_limits": beyond,
        "frac_at_limit": vsums[:, VSUM_AT_LIMIT] / n_steps if limits else none,
        "u_peak_over_max": vsums[:, VMAX_U],
        "asked_beyond_limits": np.where(beyond > 0.0, 1.0, 0.0),
        "force_peak": vsums[:, VMAX_FORCE],
        "torque_peak": vsums[:, VMAX_TORQUE],
        "force_ss": vsums[:, VSUM_FORCE_SS] / n_ss if n_ss > 0 else none,
        "torque_ss": vsums[:, VSUM_TORQUE_SS] / n_ss if n_ss > 0 else none,
        "energy_applied": sample_time * vsums[:, VSUM_W_HELD],
    })


def vehicle_run_metrics(w: np.ndarray, u: np.ndarray, box: RotorBox, *, sample_time: float,
                        steady_state_start: float = 2.5,
                        w_held: np.ndarray | None = None) -> dict[str, float]:
    """Rotor-input and wrench metrics (``VEHICLE_METRICS``, ``APPLIED_WRENCH_METRICS``) of a
    recorded run.

    Parameters
    ----------
    w : (n, 6) commanded wrench [N, N m].   u : (n, 6) applied rotor inputs [(rad/s)^2].
    box : ``rotor_box(settings)``.   sample_time : Ts [s].   steady_state_start : t_ss [s].
    w_held : (n, 6) the wrench the plant held over each step; default ``F u`` (the held
        wrench when the rotors have no lag and the commands no delay).
    """
    w, u = (np.ascontiguousarray(a, dtype=float) for a in (w, u))
    if w.ndim != 2 or w.shape[1] != 6 or u.shape != w.shape:
        raise ValueError(f"w and u must both be (n, 6), got {w.shape}, {u.shape}")
    if w_held is None:
        w_held = _wrench_of(box, u)
    w_held = np.ascontiguousarray(w_held, dtype=float)
    if w_held.shape != w.shape:
        raise ValueError(f"w_held must be (n, 6) like w, got {w_held.shape}")
    k_ss = steady_state_index(steady_state_start, sample_time)
    vsums = np.zeros(N_VEHICLE_SUMS)
    accumulate_vehicle_run(w, u, w_held, k_ss, box.F_inv, box.lower, box.upper, box.u_max,
                           box.limits, vsums, np.empty(box.F_inv.shape[0]))
    return vehicle_metrics_from_sums(vsums, w.shape[0], k_ss, box.limits,
                                     sample_time=sample_time)


def _wrench_of(box: RotorBox, u: np.ndarray) -> np.ndarray:
    """``F u_k`` of every row (``allocation.matvec``'s order of sums)."""
    from indindo.blocks.allocation import matvec

    F = box.F if box.F is not None else np.linalg.inv(box.F_inv)
    out = np.empty_like(u)
    for k in range(u.shape[0]):
        matvec(F, u[k], out[k])
    return out
