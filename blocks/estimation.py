"""State estimation from a motion-capture-like pose sensor and the IMU.

Every law can read the same estimated state ``(p_hat, v_hat, R_hat, Omega_hat)``:

- ``PoseSensor``: position and attitude sampled every ``N`` loop steps (``N = f_loop /
  rate_hz``), with white noise (the attitude's as a small body-frame rotation) and a
  latency of whole loop samples (``pose_sensor_step``);
- ``PositionFilter``: a linear Kalman filter per world axis on ``x = [p, v]``, predicted
  at every loop step with the world-frame accelerometer reading ``acc_meas`` (MODEL.md
  S5, bias included) and updated when a pose sample arrives (``kalman_predict``,
  ``kalman_update``);
- ``AttitudeFilter``: the gyro, less its bias estimate, integrated on SO(3) with a
  complementary correction towards the pose sensor's attitude, whose integral estimates
  the gyro's bias (``attitude_propagate``, ``attitude_correct``); the rate estimate is the
  gyro less that estimate, ``Omega_hat = Omega_meas - b_hat``.

``estimator_step`` runs one loop step of both filters. The noise of the pose sensor enters
as an input (already scaled, like the IMU's, MODEL.md S5), never inside a block.

Every state layout is declared once as ``(name, size)`` pairs (``ESTIMATOR_STATES``,
``pose_sensor_states``), and the kernels read the offsets ``layout_offsets`` derives.
The equations, with the closed forms of the steady state, are numbered E1-E12 in
docs/MODEL.md S19.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import accumulate

import numpy as np

from ._jit import kernel
from ._lazy import control as ct
from .linalg3 import PROJECTED_R, inline, project_to_so3
from .signals import signals
from .validators import MAX_DELAY_SAMPLES, integer, nonnegative, positive, show

__all__ = ["layout_offsets", "layout_size", "POSE_LAYOUT", "POSE_SENSOR_INPUTS",
           "POSE_SENSOR_OUTPUTS", "ESTIMATOR_STATES", "ESTIMATOR_INPUTS", "ESTIMATOR_OUTPUTS",
           "PoseSensor", "PositionFilter", "AttitudeFilter", "StateEstimation",
           "pose_sensor_states", "pose_slots", "pose_noise", "so3_exp", "pose_sample",
           "pose_sensor_step", "kalman_predict", "kalman_update", "attitude_propagate",
           "attitude_correct", "attitude_estimate_step", "position_estimate_step",
           "estimator_outputs", "estimator_step", "pose_sensor_initial_state",
           "estimator_initial_state", "estimator_constants", "pose_sensor", "state_estimator"]


def layout_offsets(layout: tuple[tuple[str, int], ...]) -> dict[str, int]:
    """Offset of each part of a layout of ``(name, size)`` pairs, in order."""
    names = [name for name, _ in layout]
    if len(set(names)) != len(names):
        raise ValueError(f"layout names must be distinct, got {names!r}")
    return dict(zip(names, accumulate((n for _, n in layout), initial=0)))


def layout_size(layout: tuple[tuple[str, int], ...]) -> int:
    """Total size of a layout of ``(name, size)`` pairs."""
    return sum(n for _, n in layout)


#: One pose sample: position [m] and row-major attitude.
POSE_LAYOUT: tuple[tuple[str, int], ...] = (("p_meas", 3), ("R_meas", 9))
_POSE_SIZE = layout_size(POSE_LAYOUT)
_PM, _RM = (layout_offsets(POSE_LAYOUT)[k] for k in ("p_meas", "R_meas"))
#: Inputs of the pose sensor block: true pose and the scaled noise ``[n_p (3), n_R (3)]``.
POSE_SENSOR_INPUTS: tuple[tuple[str, int], ...] = (("p", 3), ("R", 9), ("n_pose", 6))
#: Outputs of the pose sensor block: the last sample that arrived, and 1.0 on its arrival.
POSE_SENSOR_OUTPUTS: tuple[tuple[str, int], ...] = POSE_LAYOUT + (("pose_fresh", 1),)
_FRESH = layout_offsets(POSE_SENSOR_OUTPUTS)["pose_fresh"]

#: State of the estimator (30): the position filter's ``[p, v]`` and covariance
#: ``[[P_pp, P_pv], [P_pv, P_vv]]`` per world axis, the attitude estimate, the gyro
#: reading of the last step and the gyro's bias estimate. ``R_hat`` sits where the plant
#: keeps ``R`` (MODEL.md S3), so the plant's Newton step ``linalg3.project_to_so3`` keeps it
#: on SO(3).
ESTIMATOR_STATES: tuple[tuple[str, int], ...] = (
    ("p_hat", 3), ("v_hat", 3), ("R_hat", 9), ("P_pp", 3), ("P_pv", 3), ("P_vv", 3),
    ("Omega_prev", 3), ("b_gyro", 3))
_N_EST = layout_size(ESTIMATOR_STATES)
_S = layout_offsets(ESTIMATOR_STATES)
_PH, _VH, _RH = _S["p_hat"], _S["v_hat"], _S["R_hat"]
_PP, _PV, _VV, _OP, _BG = (_S["P_pp"], _S["P_pv"], _S["P_vv"], _S["Omega_prev"],
                           _S["b_gyro"])
if _RH != PROJECTED_R.start:  # where project_to_so3 works
    raise ImportError("ESTIMATOR_STATES must put R_hat at the plant's R offset")
#: Inputs of the estimator block.
ESTIMATOR_INPUTS: tuple[tuple[str, int], ...] = (
    ("acc_meas", 3), ("Omega_meas", 3)) + POSE_SENSOR_OUTPUTS
_IN = layout_offsets(ESTIMATOR_INPUTS)
#: Outputs of the estimator block: the estimated state.
ESTIMATOR_OUTPUTS: tuple[tuple[str, int], ...] = (
    ("p_hat", 3), ("v_hat", 3), ("R_hat", 9), ("Omega_hat", 3))
_N_OUT = layout_size(ESTIMATOR_OUTPUTS)
_O = layout_offsets(ESTIMATOR_OUTPUTS)
_OH = _O["Omega_hat"]
if any(_O[k] != _S[k] for k in ("p_hat", "v_hat", "R_hat")):
    raise ImportError("ESTIMATOR_OUTPUTS must start with the state's p_hat, v_hat, R_hat")


# --------------------------------------------------------------------------- parameters
@dataclass(frozen=True)
class PoseSensor:
    """A motion-capture-like pose sensor (eq. E1-E2).

    It samples the true position and attitude every ``N = 1 / (rate_hz Ts)`` loop steps
    (at ``k = 0, N, 2N, ...``), adds white noise, ``p_m = p + n_p``,
    ``R_m = R Exp(n_R)`` (a small body-frame rotation), and delivers each sample
    ``latency_samples`` loop steps later.

    Bounds: ``rate_hz`` positive finite (an integer divisor of the loop rate, checked by
    ``period_samples``); ``position_noise_std > 0`` (the Kalman filter's measurement
    variance); ``attitude_noise_std >= 0``; ``latency_samples`` an integer from 0 to
    ``MAX_DELAY_SAMPLES``.
    """

    rate_hz: float = 100.0              # f_m [Hz]
    position_noise_std: float = 1e-3    # sigma_p [m]
    attitude_noise_std: float = 1e-3    # sigma_R [rad]
    latency_samples: int = 0            # L [loop samples]

    def __post_init__(self):
        w = "PoseSensor"
        positive(w, "rate_hz", self.rate_hz)
        positive(w, "position_noise_std", self.position_noise_std)
        nonnegative(w, "attitude_noise_std", self.attitude_noise_std)
        integer(w, "latency_samples", self.latency_samples, 0, MAX_DELAY_SAMPLES)

    def period_samples(self, sample_time: float) -> int:
        """``N = 1 / (rate_hz Ts)`` loop steps between samples.

        Raises
        ------
        ValueError
            Unless ``N`` is a whole number >= 1 (to 1e-9 relative): the rate must divide
            the loop rate ``1 / Ts``.
        """
        if not (math.isfinite(sample_time) and sample_time > 0):
            raise ValueError(f"sample_time must be positive and finite, got {sample_time!r}")
        ratio = 1.0 / (float(self.rate_hz) * sample_time)
        n = round(ratio)
        if n < 1 or abs(ratio - n) > 1e-9 * n:
            raise ValueError(f"PoseSensor.rate_hz must divide the loop rate 1/Ts = "
                             f"{1.0 / sample_time!r} Hz, got {show(self.rate_hz)}")
        return int(n)


@dataclass(frozen=True)
class PositionFilter:
    """Kalman filter on ``[p, v]`` per world axis (eq. E3-E6).

    ``acc_variance`` is the variance per loop step of the acceleration error the filter
    assumes in its prediction (``Q = q B B^T``): the accelerometer's white noise
    together with what the prediction does not model (bias, the change of the
    acceleration over a step). The default 16 (m/s^2)^2 gives, with the default pose
    sensor (1 mm at 100 Hz) and ``Ts = 1e-4 s``, a filter of bandwidth about 20 rad/s
    (``(q Ts / (sigma_p^2 N Ts))^(1/4)``, the continuous-time limit). The initial
    covariance is ``diag(initial_position_std^2, initial_velocity_std^2)`` (eq. E12).

    Steady state (eq. E6, E11). With an update every ``N`` steps the covariance at the
    update instants is the Riccati fixed point of the lifted system ``A_N = A^N``,
    ``Q_N = sum_{j<N} A^j q B B^T A^jT``, with the gain ``K = [k_p, k_v]``. A constant
    accelerometer bias ``b`` enters each prediction as ``B b``, so the posterior error
    ``e = x_hat - x`` at the updates solves ``e = (I - K H)(A_N e + [T^2/2, T] b)``,
    ``T = N Ts``::

        e_p = (1 - k_p) T b / k_v,      e_v = (k_p / k_v - T / 2) b

    Bounds: ``acc_variance > 0``; the initial standard deviations ``>= 0``; all finite.
    """

    acc_variance: float = 16.0            # q [(m/s^2)^2]
    initial_position_std: float = 1e-2    # sqrt(P0_pp) [m]
    initial_velocity_std: float = 1e-2    # sqrt(P0_vv) [m/s]

    def __post_init__(self):
        w = "PositionFilter"
        positive(w, "acc_variance", self.acc_variance)
        nonnegative(w, "initial_position_std", self.initial_position_std)
        nonnegative(w, "initial_velocity_std", self.initial_velocity_std)


@dataclass(frozen=True)
class AttitudeFilter:
    """Complementary attitude filter with a gyro-bias estimate (eq. E7-E9, E13).

    At each pose sample the estimate turns by ``kappa = correction_gain N Ts`` of the
    (small-angle) rotation ``e`` to the measured attitude, a first-order pull at
    ``correction_gain`` ``k_R`` [rad/s], and the bias estimate moves by
    ``-bias_gain N Ts e``, its integral at ``bias_gain`` ``k_I`` [1/s^2] (the explicit
    complementary filter). The attitude error then obeys ``theta'' + k_R theta' + k_I theta
    = 0`` under a constant gyro bias: the bias estimate converges to the bias and the
    attitude error to zero. The default ``k_I = k_R^2 / 4`` makes the pair critically
    damped (a double pole at ``-k_R / 2``: 0.4 s at the defaults). ``bias_gain = 0`` leaves
    the bias uncorrected: the error ``arcsin(|b| / correction_gain)`` before each
    correction (about ``|b| / gain``, E9).

    Bounds: ``correction_gain > 0`` finite, and ``kappa <= 1`` (checked with the sensor's
    period by ``estimator_constants``); ``bias_gain >= 0`` finite.
    """

    correction_gain: float = 5.0    # k_R [rad/s]
    bias_gain: float = 6.25         # k_I [1/s^2]

    def __post_init__(self):
        positive("AttitudeFilter", "correction_gain", self.correction_gain)
        nonnegative("AttitudeFilter", "bias_gain", self.bias_gain)


@dataclass(frozen=True)
class StateEstimation:
    """The pose sensor and the two filters: everything the estimator needs."""

    sensor: PoseSensor = field(default_factory=PoseSensor)
    position: PositionFilter = field(default_factory=PositionFilter)
    attitude: AttitudeFilter = field(default_factory=AttitudeFilter)

    def __post_init__(self):
        for name, kind in (("sensor", PoseSensor), ("position", PositionFilter),
                           ("attitude", AttitudeFilter)):
            if not isinstance(getattr(self, name), kind):
                raise ValueError(f"StateEstimation.{name} must be a {kind.__name__}, "
                                 f"got {show(getattr(self, name))}")


def pose_slots(sensor: PoseSensor, sample_time: float) -> int:
    """Samples in flight at most: ``L // N + 1`` (the slots of the sensor's buffer)."""
    return sensor.latency_samples // sensor.period_samples(sample_time) + 1


def pose_sensor_states(sensor: PoseSensor, sample_time: float) -> tuple[tuple[str, int], ...]:
    """State layout of the pose sensor: ``pose_buffer`` (slots x 12) and ``pose_held`` (12).

    Sample j (taken at ``k = j N``) sits in slot ``j mod slots`` until it arrives at
    ``k = j N + L``; ``pose_held`` is the last sample that arrived.
    """
    return (("pose_buffer", pose_slots(sensor, sample_time) * _POSE_SIZE),
            ("pose_held", _POSE_SIZE))


def pose_noise(sensor: PoseSensor, n_steps: int, rng: np.random.Generator | int) -> np.ndarray:
    """Scaled pose noise ``[sigma_p eta (3), sigma_R eta (3)]`` per loop step, (n_steps, 6).

    ``rng`` is a numpy ``Generator`` or a seed for ``numpy.random.default_rng``; the
    standard normals are drawn six per step, in step order.
    """
    n = integer("pose_noise", "n_steps", n_steps, 0)
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    scale = np.array([sensor.position_noise_std] * 3 + [sensor.attitude_noise_std] * 3)
    return gen.standard_normal((n, 6)) * scale


# ------------------------------------------------------------------------- SO(3) helpers
@inline
def _exp_coefficients(w0, w1, w2):
    """``(a, b)`` of ``Exp(w) = I + a hat(w) + b hat(w)^2``: ``sin t / t``,
    ``(1 - cos t) / t^2``, ``t = |w|``."""
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    if t2 < 1e-8:  # series to t^4: truncation below 1e-18
        return 1.0 - t2 / 6.0 + t2 * t2 / 120.0, 0.5 - t2 / 24.0 + t2 * t2 / 720.0
    t = math.sqrt(t2)
    h = math.sin(0.5 * t) / t
    return math.sin(t) / t, 2.0 * h * h


@kernel
def so3_exp(w, out):
    """``out = Exp(w)`` (9,) row-major, the rotation by ``|w|`` about ``w`` (Rodrigues, eq. E2)."""
    a, b = _exp_coefficients(w[0], w[1], w[2])
    w0, w1, w2 = w[0], w[1], w[2]
    out[0] = 1.0 - b * (w1 * w1 + w2 * w2)
    out[1] = -a * w2 + b * w0 * w1
    out[2] = a * w1 + b * w0 * w2
    out[3] = a * w2 + b * w0 * w1
    out[4] = 1.0 - b * (w0 * w0 + w2 * w2)
    out[5] = -a * w0 + b * w1 * w2
    out[6] = -a * w1 + b * w0 * w2
    out[7] = a * w0 + b * w1 * w2
    out[8] = 1.0 - b * (w0 * w0 + w1 * w1)


@inline
def _turn(R, at, w0, w1, w2, out, out_at):
    """``out[out_at:+9] = R[at:+9] Exp(w)``; ``out`` may be ``R`` (the row is read first)."""
    a, b = _exp_coefficients(w0, w1, w2)
    e00 = 1.0 - b * (w1 * w1 + w2 * w2)
    e01 = -a * w2 + b * w0 * w1
    e02 = a * w1 + b * w0 * w2
    e10 = a * w2 + b * w0 * w1
    e11 = 1.0 - b * (w0 * w0 + w2 * w2)
    e12 = -a * w0 + b * w1 * w2
    e20 = -a * w1 + b * w0 * w2
    e21 = a * w0 + b * w1 * w2
    e22 = 1.0 - b * (w0 * w0 + w1 * w1)
    for i in range(3):
        r0, r1, r2 = R[at + 3 * i], R[at + 3 * i + 1], R[at + 3 * i + 2]
        out[out_at + 3 * i] = r0 * e00 + r1 * e10 + r2 * e20
        out[out_at + 3 * i + 1] = r0 * e01 + r1 * e11 + r2 * e21
        out[out_at + 3 * i + 2] = r0 * e02 + r1 * e12 + r2 * e22


# --------------------------------------------------------------------------- pose sensor
@kernel
def pose_sample(p, R, noise, out):
    """One pose sample (12,): ``[p + n_p, R Exp(n_R)]`` (eq. E1-E2); ``noise`` (6,) scaled."""
    for i in range(3):
        out[_PM + i] = p[i] + noise[i]
    _turn(R, 0, noise[3], noise[4], noise[5], out, _RM)


@kernel
def pose_sensor_step(k, p, R, noise, period, latency, state, state_next, out):
    """Step ``k`` of the pose sensor (eq. E1): sample, buffer, deliver.

    At ``k mod N = 0`` the sample of ``(p, R, noise)`` goes to slot ``(k / N) mod slots``
    of ``pose_buffer``; at ``k >= L`` with ``(k - L) mod N = 0`` the sample taken at
    ``k - L`` arrives: ``pose_held`` takes it and ``pose_fresh = 1``. ``out`` (13,) is
    ``[pose_held (12), pose_fresh]``. ``state`` / ``state_next`` follow
    ``pose_sensor_states``; ``state_next`` may be ``state``.
    """
    n = state.shape[0]
    held = n - _POSE_SIZE
    slots = held // _POSE_SIZE
    for i in range(n):
        state_next[i] = state[i]
    if k % period == 0:
        pose_sample(p, R, noise, state_next[((k // period) % slots) * _POSE_SIZE:])
    fresh = 0.0
    if k >= latency and (k - latency) % period == 0:
        slot = ((k - latency) // period) % slots
        for i in range(_POSE_SIZE):
            state_next[held + i] = state_next[slot * _POSE_SIZE + i]
        fresh = 1.0
    for i in range(_POSE_SIZE):
        out[i] = state_next[held + i]
    out[_FRESH] = fresh


# ------------------------------------------------------------------------ position filter
@kernel
def kalman_predict(state, acc, sample_time, acc_variance, state_next):
    """Prediction of the position filter over one loop step, per axis (eq. E3-E4)::

        x- = A x + B a_meas,   P- = A P A^T + q B B^T,   A = [[1, Ts], [0, 1]],  B = [Ts^2/2, Ts]

    ``state`` / ``state_next`` (30,) in ``ESTIMATOR_STATES``; only ``p_hat``, ``v_hat`` and
    ``P_*`` change; ``state_next`` may be ``state``. ``acc`` (3,) world frame [m/s^2].
    """
    ts = sample_time
    half = 0.5 * ts * ts
    for i in range(_N_EST):
        state_next[i] = state[i]
    for i in range(3):
        p, v, a = state[_PH + i], state[_VH + i], acc[i]
        pp, pv, vv = state[_PP + i], state[_PV + i], state[_VV + i]
        state_next[_PH + i] = p + ts * v + half * a
        state_next[_VH + i] = v + ts * a
        state_next[_PP + i] = pp + 2.0 * ts * pv + ts * ts * vv + acc_variance * half * half
        state_next[_PV + i] = pv + ts * vv + acc_variance * half * ts
        state_next[_VV + i] = vv + acc_variance * ts * ts


@inline
def _update_axis(state, i, z, position_variance, state_next):
    """Measurement update of axis i with ``z`` (eq. E5); returns the gain ``(k_p, k_v)``."""
    p, v = state[_PH + i], state[_VH + i]
    pp, pv, vv = state[_PP + i], state[_PV + i], state[_VV + i]
    s = pp + position_variance
    k_p, k_v = pp / s, pv / s
    innovation = z - p
    state_next[_PH + i] = p + k_p * innovation
    state_next[_VH + i] = v + k_v * innovation
    state_next[_PP + i] = pp * position_variance / s
    state_next[_PV + i] = pv * position_variance / s
    state_next[_VV + i] = vv - k_v * pv
    return k_p, k_v


@kernel
def kalman_update(state, z, position_variance, state_next, gain):
    """Measurement update of the position filter with ``z`` (3,) [m], per axis (eq. E5)::

        S = P-_pp + r,   K = [P-_pp, P-_pv] / S,   x+ = x- + K (z - p-),   P+ = (I - K H) P-

    ``H = [1, 0]``, ``r = sigma_p^2``. ``gain`` (3, 2) receives ``K`` per axis.
    ``state_next`` may be ``state``.
    """
    for i in range(_N_EST):
        state_next[i] = state[i]
    for i in range(3):
        gain[i, 0], gain[i, 1] = _update_axis(state, i, z[i], position_variance, state_next)


# ------------------------------------------------------------------------ attitude filter
@kernel
def attitude_propagate(state, omega_meas, sample_time, state_next):
    """``R_hat <- R_hat Exp(Ts ((Omega_prev + Omega_meas) / 2 - b_hat))`` (eq. E7), then one
    Newton step back onto SO(3) (MODEL.md S3's ``project_to_so3``);
    ``Omega_prev <- Omega_meas``.

    ``state`` / ``state_next`` (30,); ``state_next`` may be ``state``.
    """
    for i in range(_N_EST):
        state_next[i] = state[i]
    h = 0.5 * sample_time
    _turn(state, _RH, h * (state[_OP] + omega_meas[0] - 2.0 * state[_BG]),
          h * (state[_OP + 1] + omega_meas[1] - 2.0 * state[_BG + 1]),
          h * (state[_OP + 2] + omega_meas[2] - 2.0 * state[_BG + 2]), state_next, _RH)
    project_to_so3(state_next)
    for i in range(3):
        state_next[_OP + i] = omega_meas[i]


@kernel
def attitude_correct(state, R_meas, correction_step, bias_step, state_next):
    """``R_hat <- R_hat Exp(kappa e)``, ``b_hat <- b_hat - kappa_I e``,
    ``e = vee(skew(R_hat^T R_m))`` (eq. E8, E13), then the Newton step onto SO(3).
    ``skew(M) = (M - M^T) / 2``; ``e = sin(theta) n`` for the rotation ``theta n`` from
    ``R_hat`` to ``R_m``; ``kappa_I = bias_gain N Ts``. ``state_next`` may be ``state``.
    """
    for i in range(_N_EST):
        state_next[i] = state[i]
    # M = R_hat^T R_m; only its off-diagonal entries are needed
    m = state
    m01 = m10 = m02 = m20 = m12 = m21 = 0.0
    for r in range(3):
        a0, a1, a2 = m[_RH + 3 * r], m[_RH + 3 * r + 1], m[_RH + 3 * r + 2]
        b0, b1, b2 = R_meas[3 * r], R_meas[3 * r + 1], R_meas[3 * r + 2]
        m01 += a0 * b1
        m10 += a1 * b0
        m02 += a0 * b2
        m20 += a2 * b0
        m12 += a1 * b2
        m21 += a2 * b1
    e0, e1, e2 = 0.5 * (m21 - m12), 0.5 * (m02 - m20), 0.5 * (m10 - m01)
    _turn(state, _RH, correction_step * e0, correction_step * e1, correction_step * e2,
          state_next, _RH)
    project_to_so3(state_next)
    state_next[_BG] = state[_BG] - bias_step * e0
    state_next[_BG + 1] = state[_BG + 1] - bias_step * e1
    state_next[_BG + 2] = state[_BG + 2] - bias_step * e2


# ------------------------------------------------------------------------------ estimator
@kernel
def attitude_estimate_step(k, state, omega_meas, pose, fresh, sample_time, correction_step,
                           bias_step, state_next):
    """The attitude part of step ``k`` of the estimator (eq. E10): for ``k >= 1`` propagate
    ``R_hat`` with the gyro (E7), at step 0 keep ``Omega_prev = omega_meas``; when
    ``fresh > 0.5`` correct towards ``pose[3:12]`` and the bias estimate (E8, E13). Only
    ``R_hat``, ``Omega_prev`` and ``b_gyro`` change, so it runs before the position part
    (``position_estimate_step``), whose world-frame acceleration may need the attitude
    estimate of the step (S19.5).
    ``state_next`` may be ``state``."""
    if k > 0:
        attitude_propagate(state, omega_meas, sample_time, state_next)
    else:
        for i in range(_N_EST):
            state_next[i] = state[i]
        for i in range(3):
            state_next[_OP + i] = omega_meas[i]
    if fresh > 0.5:
        attitude_correct(state_next, pose[_RM:], correction_step, bias_step, state_next)


@kernel
def position_estimate_step(k, state, acc_meas, pose, fresh, sample_time, acc_variance,
                           position_variance, state_next):
    """The position part of step ``k`` of the estimator (eq. E10): for ``k >= 1`` predict
    with ``acc_meas`` (E3-E4); when ``fresh > 0.5`` update with ``pose[0:3]`` (E5). Only
    ``p_hat``, ``v_hat`` and the covariance change. ``state_next`` may be ``state``."""
    if k > 0:
        kalman_predict(state, acc_meas, sample_time, acc_variance, state_next)
    else:
        for i in range(_N_EST):
            state_next[i] = state[i]
    if fresh > 0.5:
        for i in range(3):
            _update_axis(state_next, i, pose[_PM + i], position_variance, state_next)


@kernel
def estimator_outputs(state, omega_meas, out):
    """``out`` (18,) ``ESTIMATOR_OUTPUTS`` =
    ``[p_hat, v_hat, R_hat, Omega_hat = omega_meas - b_hat]`` of the estimator's state after
    a step."""
    for i in range(_OH):
        out[i] = state[i]
    for i in range(3):
        out[_OH + i] = omega_meas[i] - state[_BG + i]


@kernel
def estimator_step(k, state, acc_meas, omega_meas, pose, fresh, sample_time, acc_variance,
                   position_variance, correction_step, bias_step, state_next, out):
    """Step ``k`` of the estimator (eq. E10): ``attitude_estimate_step`` then
    ``position_estimate_step`` (the two touch separate states), then the outputs.

    For ``k >= 1`` predict the position filter with ``acc_meas`` and propagate the
    attitude with the gyro; when ``fresh > 0.5`` update the position filter with
    ``pose[0:3]`` and correct the attitude and the gyro-bias estimate towards
    ``pose[3:12]``. Step 0 does not predict: the initial state is the estimate at ``t_0``
    before its measurement.

    Parameters
    ----------
    k : loop step.   state, state_next : (30,) ``ESTIMATOR_STATES`` (may be the same).
    acc_meas : (3,) world acceleration reading [m/s^2].   omega_meas : (3,) gyro [rad/s].
    pose : (12,) ``POSE_LAYOUT``.   fresh : 1.0 when ``pose`` arrived at this step.
    sample_time, acc_variance, position_variance, correction_step, bias_step : ``Ts``,
    ``q``, ``r = sigma_p^2``, ``kappa``, ``kappa_I`` (``estimator_constants``).
    out : (18,) ``ESTIMATOR_OUTPUTS`` =
    ``[p_hat, v_hat, R_hat, Omega_hat = omega_meas - b_hat]``.
    """
    attitude_estimate_step(k, state, omega_meas, pose, fresh, sample_time, correction_step,
                           bias_step, state_next)
    position_estimate_step(k, state_next, acc_meas, pose, fresh, sample_time, acc_variance,
                           position_variance, state_next)
    estimator_outputs(state_next, omega_meas, out)


def estimator_constants(estimation: StateEstimation,
                        sample_time: float) -> tuple[float, float, float, float, float]:
    """``(Ts, q, r, kappa, kappa_I)`` of ``estimator_step``: ``r = sigma_p^2``,
    ``kappa = correction_gain N Ts``, ``kappa_I = bias_gain N Ts``.

    Raises
    ------
    ValueError
        If the sensor's rate does not divide the loop rate, or ``kappa > 1`` (the
        correction would overshoot the measured attitude).
    """
    n = estimation.sensor.period_samples(sample_time)
    kappa = float(estimation.attitude.correction_gain) * n * sample_time
    if kappa > 1.0:
        raise ValueError(f"AttitudeFilter.correction_gain must be at most 1/(N Ts) = "
                         f"{1.0 / (n * sample_time)!r} rad/s at the pose rate, "
                         f"got {show(estimation.attitude.correction_gain)}")
    return (float(sample_time), float(estimation.position.acc_variance),
            float(estimation.sensor.position_noise_std) ** 2, kappa,
            float(estimation.attitude.bias_gain) * n * sample_time)


def pose_sensor_initial_state(sensor: PoseSensor, sample_time: float, p0, R0) -> np.ndarray:
    """Every slot and ``pose_held`` set to the initial pose ``(p0, R0)``."""
    sample = np.concatenate([np.asarray(p0, dtype=float).reshape(3),
                             np.asarray(R0, dtype=float).reshape(9)])
    return np.tile(sample, pose_slots(sensor, sample_time) + 1)


def estimator_initial_state(p0, v0, R0, omega0, position: PositionFilter) -> np.ndarray:
    """Initial estimate ``(p0, v0, R0)``, covariance ``diag(sigma_p0^2, sigma_v0^2)`` per axis,
    ``Omega_prev = omega0``, no gyro bias (30,) (eq. E12)."""
    x = np.zeros(_N_EST)
    x[_PH:_PH + 3] = np.asarray(p0, dtype=float).reshape(3)
    x[_VH:_VH + 3] = np.asarray(v0, dtype=float).reshape(3)
    x[_RH:_RH + 9] = np.asarray(R0, dtype=float).reshape(9)
    x[_PP:_PP + 3] = position.initial_position_std ** 2
    x[_VV:_VV + 3] = position.initial_velocity_std ** 2
    x[_OP:_OP + 3] = np.asarray(omega0, dtype=float).reshape(3)
    return x


# ---------------------------------------------------------------------------- the blocks
def _step_index(t: float, sample_time: float) -> int:
    return int(round(float(t) / sample_time))


def pose_sensor(sensor: PoseSensor, sample_time: float, *,
                name: str = "pose_sensor") -> "ct.NonlinearIOSystem":
    """The pose sensor as a block (eq. E1-E2).

    Inputs: ``p`` (3) [m], ``R`` (9) true pose, ``n_pose`` (6) scaled noise (``pose_noise``).
    States: ``pose_sensor_states(sensor, sample_time)``; initial value
    ``pose_sensor_initial_state``. Outputs: ``p_meas`` (3), ``R_meas`` (9), the last sample
    that arrived, and ``pose_fresh`` (1), 1.0 at its arrival step.
    """
    period = sensor.period_samples(sample_time)
    latency = int(sensor.latency_samples)
    layout = pose_sensor_states(sensor, sample_time)
    n_out = layout_size(POSE_SENSOR_OUTPUTS)

    def step(t, x, u):
        x_next, y = np.empty(x.shape[0]), np.empty(n_out)
        pose_sensor_step(_step_index(t, sample_time), u[0:3], u[3:12], u[12:18], period,
                         latency, np.asarray(x, dtype=float), x_next, y)
        return x_next, y

    return ct.nlsys(lambda t, x, u, params: step(t, x, u)[0],
                    lambda t, x, u, params: step(t, x, u)[1], name=name, dt=sample_time,
                    inputs=signals(*POSE_SENSOR_INPUTS), outputs=signals(*POSE_SENSOR_OUTPUTS),
                    states=signals(*layout))


def state_estimator(estimation: StateEstimation, sample_time: float, *,
                    name: str = "estimator") -> "ct.NonlinearIOSystem":
    """The estimator as a block (eq. E10).

    Inputs: ``acc_meas`` (3), ``Omega_meas`` (3), ``p_meas`` (3), ``R_meas`` (9),
    ``pose_fresh`` (1). States: ``ESTIMATOR_STATES`` (30); initial value
    ``estimator_initial_state``. Outputs: ``p_hat``, ``v_hat``, ``R_hat`` (9),
    ``Omega_hat`` (the gyro less the bias estimate).
    """
    ts, q, r, kappa, kappa_i = estimator_constants(estimation, sample_time)
    a, o, pm, fr = _IN["acc_meas"], _IN["Omega_meas"], _IN["p_meas"], _IN["pose_fresh"]

    def step(t, x, u):
        x_next, y = np.empty(_N_EST), np.empty(_N_OUT)
        estimator_step(_step_index(t, sample_time), np.asarray(x, dtype=float), u[a:a + 3],
                       u[o:o + 3], u[pm:pm + _POSE_SIZE], float(u[fr]), ts, q, r, kappa,
                       kappa_i, x_next, y)
        return x_next, y

    return ct.nlsys(lambda t, x, u, params: step(t, x, u)[0],
                    lambda t, x, u, params: step(t, x, u)[1], name=name, dt=sample_time,
                    inputs=signals(*ESTIMATOR_INPUTS), outputs=signals(*ESTIMATOR_OUTPUTS),
                    states=signals(*ESTIMATOR_STATES))
