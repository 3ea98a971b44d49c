"""Observer vs filter: the two disturbance estimators in the frequency domain.

Both controllers estimate the same lumped disturbance from the same raw residual
``r = [r_F; r_tau]`` (MODEL.md S9):

* NDI+NDO filters it explicitly with the first-order observer
  ``G_obs(z) = (1 - e^(-lambda Ts)) / (1 - e^(-lambda Ts) z^-1)`` (S9).
* INDI never forms ``r``, but its law (S8) equals the NDI law with the implicit estimate
  ``d_hat_INDI = [m_n (acc_f + g e3) - R F_f ; J_n Omega_dot_f - tau_f]``. Because the
  measured acceleration and the applied wrench pass through the same low-pass filter
  (synchronised INDI), this is ``G_lpf(z) r`` with ``G_lpf = (1 - phi)/(1 - phi z^-1)``,
  ``phi = exp(-2 pi f_c Ts)`` (S6). In the rotational channel INDI differentiates after
  the filter and the NDO before it; the two orders commute for the linear part
  (the gyroscopic term vanishes at hover), so only the pole differs.

Every registered law enters the per-law part (``disturbance_tfs``, ``noise_paths``,
``law_summary``) through its registry entry: its ``estimator`` is a linear model
(``registry.Estimator``, the built-in ones in ``diagrams.estimators``) of the external
wrench to the estimate and of the noise of the signals it reads to the estimate. Beyond
the paper's pair, the MBO (``blocks.mbo``) has the same first-order filter
``(1 - p)/(z - p)`` from the external wrench, and the ESO (``blocks.eso``) a triple pole at
``exp(-w Ts)`` (``estimators.eso_disturbance_ss``, from its exact step matrices ``Phi``,
``Gamma``); both read the velocity and the rate, not the accelerometer. Plain NDI
estimates nothing.

So the two estimators of the pair are the same first-order low-pass with different poles: the
paper's ``lambda = 30, 60 rad/s`` against cut-offs of ``30, 60 Hz`` (188, 377 rad/s).
This module computes the transfer functions with python-control (``dt = Ts``), their
-3 dB (half-power) bandwidths and phase lags, the transfer of the gap between them, and
the noise paths (accelerometer and gyro white noise to each estimate) with their H2
variance gains, checked against a simulated noise-only run of the block kernels.

``summary`` computes every number as plain data; the section's prose is written by
``report.frequency``, its figures by ``report.frequency_figures``, the command is
``indindo frequency [--json FILE] [--out DIR]`` (``commands.frequency``). python-control
is imported when a transfer function is first built.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import scipy.linalg

from indindo.blocks._jit import driver
from indindo.blocks._lazy import control as ct
from indindo.blocks.eso import eso_bandwidths, eso_initial_state, eso_matrices, eso_step
from indindo.blocks.exogenous import ACC_STREAM, GYRO_STREAM, stream
from indindo.blocks.mbo import momentum_observer_initial_state, momentum_observer_step
from indindo.blocks.filters import backward_difference, low_pass_step
from indindo.blocks.indi import indi_law
from indindo.blocks.ndo import ndo_residual, observer_decay, observer_step
from indindo.blocks.parameters import (DEFAULT_SETTINGS, OBSERVER_MATCHED, SENSOR_QUALITIES,
                               SensorQuality, Settings)
from indindo.diagrams import estimators, registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS
from indindo.diagrams.estimators import first_order_tf

__all__ = ["CHANNELS", "ESTIMATORS", "HALF_POWER", "STATE_NOISE_STD", "TRAJECTORY_FREQUENCIES",
           "bandwidth", "differentiated_h2_squared", "disturbance_tfs", "estimator_labels",
           "estimator_models", "estimator_poles", "estimator_summary", "estimator_tfs",
           "first_order_bandwidth", "first_order_h2_squared", "frequency_value", "gap_tfs",
           "h2_squared", "impulse_energy", "law_estimators", "law_summary", "noise_paths",
           "noise_signals", "noise_tfs", "noise_variance_gains", "phase_lag_deg",
           "predicted_noise_variances", "run_state_observers", "sample_noise_variances",
           "simulate_noise_only", "state_noise_gains", "state_noise_tfs", "summary"]

CHANNELS = registry.CHANNELS
#: the two estimators of the same raw residual: those of the paper's pair (``"indi"``,
#: ``"ndo"``)
ESTIMATORS = tuple(registry.get(k).estimator.key for k in PAPER_CONTROLLERS)
#: white-noise standard deviation of the velocity and rate in the kernel check
STATE_NOISE_STD = (1e-3, 1e-3)  # [m/s], [rad/s]
#: frequencies of the Lissajous reference (a_x, a_y) where phase lags are reported [rad/s]
TRAJECTORY_FREQUENCIES = (1.0, 2.0)
HALF_POWER = 1.0 / math.sqrt(2.0)  # the "-3 dB" level (exactly -3.0103 dB)


# ------------------------------------------------------------------ transfer functions
def estimator_poles(settings: Settings) -> dict[str, float]:
    """Discrete poles of the four estimators, keyed ``"<estimator>_<channel>"``.

    INDI: ``phi = exp(-2 pi f_c Ts)`` (S6); NDO: ``exp(-lambda Ts)`` (S9). Both come from
    the functions the blocks use, so the analysis follows the settings.
    """
    indi, ndo = ESTIMATORS
    poles = {indi: estimators.filter_poles(settings), ndo: estimators.observer_poles(settings)}
    return {f"{est}_{ch}": poles[est][i] for est in ESTIMATORS for i, ch in enumerate(CHANNELS)}


def estimator_tfs(settings: Settings) -> dict[str, ct.TransferFunction]:
    """Residual-to-estimate transfer functions, keyed ``"<estimator>_<channel>"``.

    ``indi_*`` is INDI's implicit estimate (synchronised LPF of the residual, S8),
    ``ndo_*`` the observer of S9. Unit DC gain, one channel (the same on each axis).
    """
    Ts = settings.sample_time
    return {key: first_order_tf(pole, Ts) for key, pole in estimator_poles(settings).items()}


def gap_tfs(settings: Settings) -> dict[str, ct.TransferFunction]:
    """Residual-to-gap ``Delta = d_hat_INDI - d_hat_NDO`` per channel.

    The wrench of NDI+NDO minus INDI's is ``-Delta`` in the NDI law's coordinates, so this
    is the transfer of the control gap from the residual (zero when the observer is
    matched, ``lambda = 2 pi f_c``).
    """
    tfs = estimator_tfs(settings)
    indi, ndo = ESTIMATORS
    return {ch: ct.minreal(tfs[f"{indi}_{ch}"] - tfs[f"{ndo}_{ch}"], verbose=False)
            for ch in CHANNELS}


def noise_tfs(settings: Settings) -> dict[str, list[ct.TransferFunction]]:
    """White sensor noise to each estimate, per axis (3 per key), block order kept.

    * ``"<est>_acc"``: accelerometer noise [m/s^2] to the force estimate [N]: ``m_n G``.
    * ``"<est>_gyro"``: gyro noise [rad/s] to the torque estimate [N m]. INDI filters,
      then differentiates (``J_i D G``, S8); the NDO differentiates the raw gyro, then
      observes (``G J_i D``, S9).
    """
    paths = {est: registry.get(law).estimator.noise(settings)
             for law, est in zip(PAPER_CONTROLLERS, ESTIMATORS)}
    return {**{f"{est}_acc": paths[est]["force"] for est in ESTIMATORS},
            **{f"{est}_gyro": paths[est]["torque"] for est in ESTIMATORS}}


def estimator_models(controllers=None) -> dict[str, registry.Estimator]:
    """``{estimator key: Estimator}`` of the registered laws (or ``controllers``) whose
    registry entry gives a linear model of their estimate, in law order; laws may share one.
    """
    out: dict[str, registry.Estimator] = {}
    for law, est in registry.estimators(controllers).items():
        if out.setdefault(est.key, est) != est:
            raise ValueError(f"estimator key {est.key!r} of {law!r} names another estimator")
    return out


def law_estimators(controllers=None) -> dict[str, str]:
    """``{law: estimator key}`` of the registered laws (or ``controllers``) with a linear
    model of their estimate (``registry.Controller.estimator``)."""
    return {law: est.key for law, est in registry.estimators(controllers).items()}


def estimator_labels(controllers=None) -> dict[str, str]:
    """``{estimator key: label}`` of ``estimator_models``."""
    return {key: est.label for key, est in estimator_models(controllers).items()}


def noise_signals(controllers=None) -> dict[str, tuple[str, ...]]:
    """``{estimator key: (signal of the force estimate, of the torque estimate)}``: the
    signal whose white noise reaches each (``registry.NOISE_SIGNALS``)."""
    return {key: est.noise_signals for key, est in estimator_models(controllers).items()}


def disturbance_tfs(settings: Settings, controllers=None) -> dict[str, ct.LTI]:
    """External wrench to estimate, keyed ``"<estimator>_<channel>"``, of every registered
    law (or ``controllers``) with an estimator model (``Estimator.disturbance``).

    At hover with the nominal model, the wrench ``d`` applied over ``[t_k, t_k+1]``
    reaches the accelerometer at ``t_k+1`` and the momentum over the same step, so:

    * INDI (implicit) and NDO: the residual is ``r_k+1 = d_k``, hence ``z^-1 G(z)``;
    * MBO: the momentum residual is ``e_k+1 = m_n (v_k+1 - v_k)/Ts - R F_b + m_n g e3 =
      d_k`` and ``d_hat_k+1 = p d_hat_k + (1 - p) e_k+1``: the same ``(1 - p)/(z - p)``
      with ``p = exp(-K Ts)``;
    * ESO: ``estimators.eso_disturbance_ss`` (triple pole at ``exp(-w Ts)``).
    """
    out: dict[str, ct.LTI] = {}
    for key, est in estimator_models(controllers).items():
        tfs = est.disturbance(settings)
        for ch in CHANNELS:
            out[f"{key}_{ch}"] = tfs[ch]
    return out


def state_noise_tfs(settings: Settings) -> dict[str, list[ct.LTI]]:
    """White noise on the velocity and rate a law reads to its estimate, 3 per key.

    ``"mbo_velocity"``: ``m_n D G_obs`` (the momentum residual differences the velocity);
    ``"mbo_rate"``: ``J_i D G_obs``; ``"eso_velocity"``: ``m_n`` times
    ``eso_measurement_ss``; ``"eso_rate"``: ``J_i`` times it (torque bandwidth). The
    gyroscopic term, quadratic in the rate, is left out (it vanishes at hover).
    """
    out = {}
    for est in (estimators.MBO, estimators.ESO):
        paths = est.noise(settings)
        out[f"{est.key}_velocity"], out[f"{est.key}_rate"] = paths["force"], paths["torque"]
    return out


def noise_paths(settings: Settings, controllers=None) -> dict[str, list[ct.LTI]]:
    """Every registered law's (or ``controllers``') noise paths, keyed
    ``"<estimator>_<channel>"``: the signal of ``noise_signals`` (accelerometer, gyro,
    velocity or rate) to the estimate (``Estimator.noise``)."""
    out = {}
    for key, est in estimator_models(controllers).items():
        paths = est.noise(settings)
        for ch in CHANNELS:
            out[f"{key}_{ch}"] = paths[ch]
    return out


def frequency_value(sys: ct.LTI, omega) -> np.ndarray:
    """Complex response ``G(e^{j omega Ts})`` at the angular frequencies ``omega`` [rad/s]."""
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    return np.array([complex(np.squeeze(sys(np.exp(1j * w * sys.dt)))) for w in omega])


def first_order_bandwidth(pole: float, sample_time: float) -> float:
    """Closed-form half-power frequency [rad/s] of ``(1 - pole)/(1 - pole z^-1)``.

    ``|G|^2 = (1-p)^2 / (1 - 2 p cos(theta) + p^2) = 1/2`` gives
    ``cos(theta) = (4 p - 1 - p^2) / (2 p)``, ``omega = theta / Ts``.
    """
    c = (4.0 * pole - 1.0 - pole * pole) / (2.0 * pole)
    if not -1.0 <= c <= 1.0:
        raise ValueError(f"pole = {pole!r} has no half-power frequency below Nyquist")
    return math.acos(c) / sample_time


def bandwidth(sys: ct.LTI, *, level: float = HALF_POWER) -> float:
    """Frequency [rad/s] where ``|G|`` first falls to ``level`` times its DC gain.

    Found by bisection on a log grid up to Nyquist (``pi / Ts``), numerically, so it
    also applies to composite systems without a closed form.
    """
    Ts = sys.dt
    dc = abs(frequency_value(sys, 1e-9)[0])
    target = level * dc
    grid = np.logspace(-3, math.log10(math.pi / Ts), 2000)
    mag = np.abs(frequency_value(sys, grid))
    below = np.flatnonzero(mag < target)
    if below.size == 0:
        raise ValueError("the gain never falls to the requested level below Nyquist")
    lo, hi = (grid[below[0] - 1] if below[0] > 0 else 0.0), grid[below[0]]
    for _ in range(100):  # bisection to machine precision
        mid = 0.5 * (lo + hi)
        if abs(frequency_value(sys, mid)[0]) < target:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def phase_lag_deg(sys: ct.LTI, omega: float) -> float:
    """Phase lag ``-arg G(e^{j omega Ts})`` [deg] (positive = the estimate lags)."""
    return float(-np.degrees(np.angle(frequency_value(sys, omega)[0])))


# ------------------------------------------------------------------ H2 / variance gains
def h2_squared(sys: ct.LTI) -> float:
    """Squared H2 norm of a stable discrete SISO system: ``sum_k h_k^2``.

    Output variance per unit input variance for white noise. Solved with the discrete
    Lyapunov equation ``P = A P A^T + B B^T``, ``|H|^2 = C P C^T + D D^T``.
    """
    ss = ct.ss(sys)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (ss.A, ss.B, ss.C, ss.D))
    if A.size:
        P = scipy.linalg.solve_discrete_lyapunov(A, B @ B.T)
        val = C @ P @ C.T + D @ D.T
    else:
        val = D @ D.T
    return float(np.squeeze(val))


def impulse_energy(sys: ct.LTI, n_steps: int) -> float:
    """``sum_{k<n} h_k^2`` from a simulated unit pulse (``ct.forced_response``)."""
    T = np.arange(n_steps) * sys.dt
    u = np.zeros(n_steps)
    u[0] = 1.0
    h = np.squeeze(ct.forced_response(sys, T, u).outputs)
    return float(np.sum(h * h))


def first_order_h2_squared(pole: float) -> float:
    """Closed form ``sum ((1-p) p^k)^2 = (1-p)/(1+p)``."""
    return (1.0 - pole) / (1.0 + pole)


def differentiated_h2_squared(pole: float, sample_time: float) -> float:
    """Closed form of ``|D G|^2``: ``h = (1-p)/Ts [1, p-1, p(p-1), ...]`` gives
    ``((1-p)/Ts)^2 * 2/(1+p)``."""
    return ((1.0 - pole) / sample_time) ** 2 * 2.0 / (1.0 + pole)


def noise_variance_gains(settings: Settings) -> dict[str, list[float]]:
    """H2^2 of every noise path (``noise_tfs``), per axis.

    Units: [N^2/(m/s^2)^2] (accelerometer paths) or [(N m)^2/(rad/s)^2] (gyro paths).
    """
    return {key: [h2_squared(tf) for tf in tfs] for key, tfs in noise_tfs(settings).items()}


def predicted_noise_variances(settings: Settings, sensor: SensorQuality) -> dict[str, list[float]]:
    """Stationary variance of each estimate, per axis, for a sensor quality (S5).

    Keys ``"<est>_force"`` [N^2] (accelerometer path) and ``"<est>_torque"`` [(N m)^2]
    (gyro path). Biases only shift the mean (the gyro bias is removed by the difference).
    """
    gains = noise_variance_gains(settings)
    out = {}
    for est in ESTIMATORS:
        out[f"{est}_force"] = [g * sensor.var_acc for g in gains[f"{est}_acc"]]
        out[f"{est}_torque"] = [g * sensor.var_gyro for g in gains[f"{est}_gyro"]]
    return out


@driver
def _noise_only_run(n_acc, n_gyro, bias_acc, bias_gyro, phi_t, phi_r, decay, mass_n,
                    inertia_n, gravity, sample_time, d_indi, d_ndo):
    """Both estimators on pure sensor noise, at hover (R = I, no applied wrench).

    Calls the block kernels in the order of one control step (S10): the INDI filters,
    the backward difference and ``indi_law`` (with ``nu = 0``, ``w_f = 0``, so that
    ``-w`` is INDI's implicit estimate up to the constant ``m_n g e3``), and
    ``ndo_residual`` + ``observer_step`` for the NDO. Filters start at their first
    samples (S6), ``d_hat_-1 = 0`` (S9).
    """
    n = n_acc.shape[0]
    R = np.array([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0])
    zero6 = np.zeros(6)
    acc = np.empty(3)
    om = np.empty(3)
    acc_f = np.empty(3)
    om_f = np.empty(3)
    om_dot_f = np.empty(3)
    om_dot = np.empty(3)
    w = np.empty(6)
    r = np.empty(6)
    d = np.empty(6)
    for i in range(3):
        acc_f[i] = n_acc[0, i] + bias_acc
        om_f[i] = n_gyro[0, i] + bias_gyro
    om_f_prev = om_f.copy()
    om_prev = om_f.copy()
    d_prev = np.zeros(6)
    acc_f_prev = acc_f.copy()
    om_f_state = om_f.copy()
    for k in range(n):
        for i in range(3):
            acc[i] = n_acc[k, i] + bias_acc
            om[i] = n_gyro[k, i] + bias_gyro
        # INDI (S8)
        low_pass_step(acc_f_prev, acc, phi_t, acc_f)
        low_pass_step(om_f_state, om, phi_r, om_f)
        backward_difference(om_f_prev, om_f, sample_time, om_dot_f)
        indi_law(zero6, R, acc_f, om_dot_f, zero6, mass_n, inertia_n, w)
        for i in range(6):
            d_indi[k, i] = -w[i]
        d_indi[k, 2] += mass_n * gravity
        for i in range(3):
            acc_f_prev[i] = acc_f[i]
            om_f_state[i] = om_f[i]
            om_f_prev[i] = om_f[i]
        # NDI + NDO (S9)
        backward_difference(om_prev, om, sample_time, om_dot)
        ndo_residual(acc, om, om_dot, R, zero6, mass_n, inertia_n, gravity, r)
        observer_step(d_prev, r, decay, d)
        for i in range(6):
            d_ndo[k, i] = d[i]
            d_prev[i] = d[i]
        for i in range(3):
            om_prev[i] = om[i]


def simulate_noise_only(settings: Settings, sensor: SensorQuality, n_steps: int, *,
                        seed: int = 0) -> dict[str, np.ndarray]:
    """Run both estimators on white sensor noise (streams of S11, case 0, rep 0).

    Returns
    -------
    dict with ``"indi"`` and ``"ndo"``: (n_steps, 6) estimates ``[force (N); torque (N m)]``.
    """
    Ts = settings.sample_time
    n_acc = stream(seed, 0, 0, ACC_STREAM).standard_normal((n_steps, 3)) * math.sqrt(
        sensor.var_acc)
    n_gyro = stream(seed, 0, 0, GYRO_STREAM).standard_normal((n_steps, 3)) * math.sqrt(
        sensor.var_gyro)
    poles = estimator_poles(settings)
    d_indi = np.empty((n_steps, 6))
    d_ndo = np.empty((n_steps, 6))
    _noise_only_run(n_acc, n_gyro, float(sensor.bias_acc), float(sensor.bias_gyro),
                    poles[f"{ESTIMATORS[0]}_force"], poles[f"{ESTIMATORS[0]}_torque"],
                    observer_decay(settings.observer, Ts), float(settings.platform.mass),
                    settings.platform.inertia_matrix, float(settings.platform.gravity), Ts,
                    d_indi, d_ndo)
    return dict(zip(ESTIMATORS, (d_indi, d_ndo)))


def sample_noise_variances(settings: Settings, sensor: SensorQuality, n_steps: int, *,
                           seed: int = 0, discard_s: float = 1.0) -> dict[str, list[float]]:
    """Sample variance per axis of each estimate in a noise-only run.

    The first ``discard_s`` seconds are dropped: the NDO starts from ``d_hat = 0`` while
    its residual carries ``m_n g``, a transient of ~ ``1/lambda``.
    """
    run = simulate_noise_only(settings, sensor, n_steps, seed=seed)
    k0 = int(round(discard_s / settings.sample_time))
    out = {}
    for est in ESTIMATORS:
        d = run[est][k0:]
        out[f"{est}_force"] = [float(v) for v in d[:, 0:3].var(axis=0)]
        out[f"{est}_torque"] = [float(v) for v in d[:, 3:6].var(axis=0)]
    return out


@driver
def _state_observer_run(v, omega, mass_n, inertia_n, inertia_n_inv, gravity, sample_time,
                        decay, phi, gamma, w_applied, x_mbo, x_eso, d_mbo, d_eso):
    """The MBO and ESO kernels (``blocks.mbo``, ``blocks.eso``) on given velocity and rate
    sequences (n, 3), at ``R = I`` with the applied wrench ``w_applied`` (n, 6) of each
    step; ``x_mbo``, ``x_eso``: initial states (updated)."""
    R = np.array([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0])
    xn_mbo = np.empty_like(x_mbo)
    xn_eso = np.empty_like(x_eso)
    d = np.empty(6)
    for k in range(v.shape[0]):
        momentum_observer_step(v[k], omega[k], R, w_applied[k], x_mbo, mass_n, inertia_n,
                               gravity, sample_time, decay, d, xn_mbo)
        d_mbo[k, :] = d
        eso_step(v[k], omega[k], R, w_applied[k], x_eso, mass_n, inertia_n, inertia_n_inv,
                 gravity, phi, gamma, d, xn_eso)
        d_eso[k, :] = d
        x_mbo[:] = xn_mbo
        x_eso[:] = xn_eso


def run_state_observers(settings: Settings, v: np.ndarray, omega: np.ndarray,
                        w_applied: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Run the MBO and ESO kernels on velocity / rate sequences (n, 3) at ``R = I``.

    ``w_applied`` (n, 6) defaults to the nominal hover wrench; the observers start from
    their initial-state rules at ``v_0``, ``Omega_0``. Returns ``{"mbo", "eso"}``: (n, 6).
    """
    v = np.ascontiguousarray(v, dtype=float)
    omega = np.ascontiguousarray(omega, dtype=float)
    if v.ndim != 2 or v.shape[1] != 3 or omega.shape != v.shape:
        raise ValueError(f"v and omega must have the same shape (n, 3), got {v.shape} and "
                         f"{omega.shape}")
    n = v.shape[0]
    P, Ts = settings.platform, settings.sample_time
    if w_applied is None:
        w_applied = np.tile(P.hover_wrench, (n, 1))
    w_applied = np.ascontiguousarray(w_applied, dtype=float)
    phi, gamma = eso_matrices(eso_bandwidths(settings.observer), Ts)
    R0 = np.eye(3).ravel()
    d_mbo, d_eso = np.empty((n, 6)), np.empty((n, 6))
    _state_observer_run(v, omega, float(P.mass), P.inertia_matrix,
                        np.linalg.inv(P.inertia_matrix), float(P.gravity), Ts,
                        observer_decay(settings.observer, Ts), phi, gamma, w_applied,
                        momentum_observer_initial_state(v[0], omega[0], R0),
                        eso_initial_state(v[0], omega[0], R0), d_mbo, d_eso)
    return {estimators.MBO.key: d_mbo, estimators.ESO.key: d_eso}


def state_noise_gains(settings: Settings, n_steps: int, *, seed: int = 0,
                      discard_s: float = 1.0) -> dict[str, dict]:
    """H2^2 of the MBO's and ESO's velocity and rate noise paths: predicted
    (``state_noise_tfs``) and sampled (their kernels on white noise of ``STATE_NOISE_STD``,
    streams of S11; sample variance over input variance, x axis, after ``discard_s``)."""
    sv, sr = STATE_NOISE_STD
    v = stream(seed, 0, 0, ACC_STREAM).standard_normal((n_steps, 3)) * sv
    om = stream(seed, 0, 0, GYRO_STREAM).standard_normal((n_steps, 3)) * sr
    run = run_state_observers(settings, v, om)
    k0 = int(round(discard_s / settings.sample_time))
    tfs = state_noise_tfs(settings)
    out = {}
    for est in (estimators.MBO.key, estimators.ESO.key):
        d = run[est][k0:]
        out[f"{est}_force"] = {"predicted": h2_squared(tfs[f"{est}_velocity"][0]),
                               "sample": float(d[:, 0].var() / sv**2)}
        out[f"{est}_torque"] = {"predicted": h2_squared(tfs[f"{est}_rate"][0]),
                                "sample": float(d[:, 3].var() / sr**2)}
    return out


# ------------------------------------------------------------------ summary
def estimator_summary(settings: Settings) -> dict:
    """Bandwidths, phase lags and the filter/observer factor (JSON-ready, units in keys)."""
    tfs = estimator_tfs(settings)
    out: dict = {}
    for key, tf in tfs.items():
        bw = bandwidth(tf)
        entry = {"bandwidth_rad_s": bw, "bandwidth_hz": bw / (2 * math.pi),
                 "phase_lag_at_bandwidth_deg": phase_lag_deg(tf, bw)}
        for w in TRAJECTORY_FREQUENCIES:
            entry[f"phase_lag_at_{w:g}_rad_s_deg"] = phase_lag_deg(tf, w)
            entry[f"gain_at_{w:g}_rad_s"] = float(abs(frequency_value(tf, w)[0]))
        out[key] = entry
    indi, ndo = ESTIMATORS
    for ch in CHANNELS:
        out[f"bandwidth_factor_{ch}"] = (out[f"{indi}_{ch}"]["bandwidth_rad_s"]
                                         / out[f"{ndo}_{ch}"]["bandwidth_rad_s"])
    gaps = gap_tfs(settings)
    for ch in CHANNELS:
        out[f"gap_{ch}"] = {f"gain_at_{w:g}_rad_s": float(abs(frequency_value(gaps[ch], w)[0]))
                            for w in TRAJECTORY_FREQUENCIES}
    return out


def law_summary(settings: Settings, controllers=None) -> dict:
    """Per law: its estimator's disturbance-to-estimate bandwidth, lags and noise gains.

    ``{"estimators": {est: {...}}, "laws": {law: est or None}, "labels": {law: label}}``;
    a law that estimates nothing (``estimators.NONE``) maps to None, a registered law
    without an estimator model (``estimator=None``) is listed in ``"not_modelled"``.
    """
    keys = list(registry.keys() if controllers is None else controllers)
    chosen = law_estimators(keys)
    tfs = disturbance_tfs(settings, keys)
    paths = noise_paths(settings, keys)
    signals = noise_signals(keys)
    none = [k for k in keys if registry.get(k).estimator is not None and k not in chosen]
    ests: dict = {}
    for est in dict.fromkeys(chosen.values()):
        for ch, signal in zip(CHANNELS, signals[est]):
            tf = tfs[f"{est}_{ch}"]
            bw = bandwidth(tf)
            entry = {"bandwidth_rad_s": bw, "bandwidth_hz": bw / (2 * math.pi),
                     "noise_signal": signal,
                     "noise_variance_gain_x": h2_squared(paths[f"{est}_{ch}"][0]),
                     "poles_abs": sorted(float(abs(z)) for z in ct.ss(tf).poles())}
            for w in TRAJECTORY_FREQUENCIES:
                entry[f"phase_lag_at_{w:g}_rad_s_deg"] = phase_lag_deg(tf, w)
                entry[f"error_gain_at_{w:g}_rad_s"] = float(
                    abs(1.0 - frequency_value(tf, w)[0]))
            ests[f"{est}_{ch}"] = entry
    return {"estimators": ests,
            "laws": {k: chosen.get(k) for k in keys if k in chosen or k in none},
            "not_modelled": [k for k in keys if k not in chosen and k not in none],
            "labels": {k: registry.get(k).label for k in keys}}


def summary(settings: Settings = DEFAULT_SETTINGS, *, n_noise_steps: int = 1_000_000,
            seed: int = 0, controllers=None) -> dict:
    """Every number of the frequency section, computed (JSON-ready).

    ``controllers``: the laws of the per-law part (default: every registered law).
    """
    matched = replace(settings, observer=OBSERVER_MATCHED)
    out = {
        "sample_time_s": settings.sample_time,
        "trajectory_frequencies_rad_s": list(TRAJECTORY_FREQUENCIES),
        "filter_cutoff_force_hz": settings.filters.translational_cutoff_hz,
        "filter_cutoff_torque_hz": settings.filters.rotational_cutoff_hz,
        "observer_lambda_force_rad_s": settings.observer.force_bandwidth,
        "observer_lambda_torque_rad_s": settings.observer.torque_bandwidth,
        "matched_lambda_force_rad_s": OBSERVER_MATCHED.force_bandwidth,
        "matched_lambda_torque_rad_s": OBSERVER_MATCHED.torque_bandwidth,
        "estimators": estimator_summary(settings),
        "matched_estimators": estimator_summary(matched),
    }
    gains = noise_variance_gains(settings)
    out["noise_variance_gains"] = gains
    noise = {}
    for name, sensor in SENSOR_QUALITIES.items():
        pred = predicted_noise_variances(settings, sensor)
        samp = sample_noise_variances(settings, sensor, n_noise_steps, seed=seed)
        noise[name] = {
            "predicted": pred, "sample": samp,
            "predicted_std": {k: [math.sqrt(v) for v in vals] for k, vals in pred.items()},
        }
    out["noise"] = noise
    out["every_law"] = law_summary(settings, controllers)
    out["state_noise"] = state_noise_gains(settings, n_noise_steps, seed=seed)
    out["state_noise_std"] = list(STATE_NOISE_STD)
    return out
