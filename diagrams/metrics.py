"""Performance metrics of a run (MODEL.md S12).

One implementation: ``accumulate_step`` adds step k's contribution to running sums
(the fast engine calls it while stepping) and ``metrics_from_sums`` turns the sums into
the metrics. ``run_metrics`` feeds a recorded trajectory through the same kernel.

    RMS_p    = sqrt(mean_k |e_p,k|^2),   RMS_R = sqrt(mean_k |e_R,k|^2)
    RMS_*_ss = the same over k >= round(t_ss / Ts)
    E_w      = Ts * sum_k |w_k|^2
    RMS_dw   = sqrt(mean_k |w_INDI,k - w_NDO,k|^2)
"""

from __future__ import annotations

import math

import numpy as np

from indindo.blocks._jit import kernel

#: running sums: |e_p|^2, |e_R|^2, the same from k_ss on, |w|^2
SUM_EP, SUM_ER, SUM_EP_SS, SUM_ER_SS, SUM_W = range(5)
N_SUMS = 5
METRICS = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy")


@kernel
def accumulate_step(sums, k, k_ss, e_p, e_R, w):
    """Add step k's squared errors and squared wrench to ``sums`` (5,)."""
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
    n_ss = n_steps - k_ss
    return {
        "rms_p": math.sqrt(sums[SUM_EP] / n_steps),
        "rms_R": math.sqrt(sums[SUM_ER] / n_steps),
        "rms_p_ss": math.sqrt(sums[SUM_EP_SS] / n_ss) if n_ss > 0 else math.nan,
        "rms_R_ss": math.sqrt(sums[SUM_ER_SS] / n_ss) if n_ss > 0 else math.nan,
        "energy": sample_time * sums[SUM_W],
    }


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
