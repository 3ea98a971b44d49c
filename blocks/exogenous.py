"""Exogenous inputs of the loops: wind velocity (MODEL.md S4) and IMU noise (S5), seeded per S11.

Realisation ``r`` of case ``c`` draws from three independent streams
``numpy.random.default_rng([seed, c, r, j])``: j = 0 wind, 1 accelerometer, 2 gyro;
a ``"dryden"`` wind also draws its stationary start, 6 standard normals, from a fourth
stream j = 3 (so streams 0-2 hold the same numbers whatever the process).
Each stream yields three ``standard_normal`` numbers per step, in step order, and is
drawn even when its variance is zero (or, for a ``"constant"`` wind, when only the first
draw is used). Drawing in chunks gives the same numbers as drawing the whole horizon at
once, so any run can be reproduced alone and the fast engine can stream the inputs
instead of storing them.

Wind processes, with ``xi_k`` the k-th draw of the wind stream and ``L L^T = Sigma``:

- ``"ou"``: ``v_0 = mu + L xi_0``, ``v_k = mu + phi (v_k-1 - mu) + sqrt(1 - phi^2) L xi_k``;
- ``"white"``: ``v_k = mu + L xi_k``;
- ``"constant"``: ``v_k = mu + L xi_0`` for every k, one draw per realisation (the same
  ``v_0`` as ``"ou"``); the constant ``mu`` when ``Sigma = 0``;
- ``"dryden"``: ``v_k = mu + W(h) + axes y_k`` with ``y_k`` the Dryden turbulence of
  ``blocks.dryden`` (MODEL.md S16) in its innovations form, driven by ``xi_k`` (one
  normal per turbulence axis u, v, w), its predictor state started from the stationary
  law (``DrydenProcess.initial_state`` of the 6 normals of stream 3), like ``"ou"``'s
  ``v_0``; ``W(h)`` the log-profile mean wind (zero when ``add_mean_wind`` is off).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ._jit import kernel
from .dryden import DrydenProcess, dryden_wind
from .parameters import SensorQuality, WindModel, is_integer, is_real, show
from .pcg64 import normals, stream_states

WIND_STREAM, ACC_STREAM, GYRO_STREAM, DRYDEN_START_STREAM = 0, 1, 2, 3


def _index(name: str, value) -> int:
    """A non-negative integer (an integral float too); otherwise a one-line ValueError."""
    if type(value) is int and value >= 0:  # the common case, before the generic checks
        return value
    if is_integer(value) and value >= 0:
        return int(value)
    if is_real(value) and math.isfinite(value) and value >= 0 and float(value).is_integer():
        return int(value)
    raise ValueError(f"{name} must be a non-negative integer, got {show(value)}")


def _realisation_key(seed, case_index, rep) -> list[int]:
    return [_index(name, value) for name, value in
            (("seed", seed), ("case_index", case_index), ("rep", rep))]


def stream(seed: int, case_index: int, rep: int, j: int) -> np.random.Generator:
    """The generator of stream j for realisation ``rep`` of case ``case_index`` (S11)."""
    return np.random.default_rng(_realisation_key(seed, case_index, rep)
                                 + [_index("stream", j)])


def wind_cholesky(wind: WindModel) -> np.ndarray:
    """``L`` with ``L L^T = Sigma`` (S4): Cholesky when positive definite, 0 for Sigma = 0.

    A singular but non-zero positive semi-definite Sigma (which docs/MODEL.md S4 leaves
    open) uses the symmetric square root from its eigen-decomposition. A new array each
    call (computed once per covariance).
    """
    try:
        return _cholesky(wind.covariance).copy()
    except TypeError:  # an unhashable covariance (a list or an array): not cached
        return _cholesky.__wrapped__(wind.covariance)


@functools.lru_cache(maxsize=256)
def _cholesky(covariance) -> np.ndarray:
    cov = np.asarray(covariance, dtype=float)
    if not np.any(cov):
        return np.zeros((3, 3))
    try:
        return np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:
        vals, vecs = np.linalg.eigh(cov)
        return vecs @ np.diag(np.sqrt(np.clip(vals, 0.0, None))) @ vecs.T


def wind_pole(wind: WindModel, sample_time: float) -> float:
    """``phi_w = exp(-Ts / tau_w)`` for "ou", 0 for "white" and "constant".

    A ``"constant"`` wind does not use the pole: its samples all equal the first.
    """
    return math.exp(-sample_time / wind.correlation_time) if wind.process == "ou" else 0.0


@kernel
def gauss_markov(xi, mean, chol, phi, v_prev, has_prev, out):
    """Wind velocity samples of a first-order Gauss-Markov process (S4).

    ``v_0 = mu + L xi_0``; ``v_k = mu + phi (v_k-1 - mu) + sqrt(1 - phi^2) L xi_k``.
    ``xi`` : (n, 3) standard normals; ``v_prev`` : (3,) last sample of the previous chunk
    (used when ``has_prev``); ``out`` : (n, 3).
    """
    gain = math.sqrt(1.0 - phi * phi)
    for k in range(xi.shape[0]):
        for i in range(3):
            noise = chol[i, 0] * xi[k, 0] + chol[i, 1] * xi[k, 1] + chol[i, 2] * xi[k, 2]
            if k == 0 and not has_prev:
                out[k, i] = mean[i] + noise
            else:
                last = out[k - 1, i] if k > 0 else v_prev[i]
                out[k, i] = mean[i] + phi * (last - mean[i]) + gain * noise


@dataclass
class ExogenousSource:
    """Streams the wind and noise of one realisation, chunk by chunk.

    ``take(n)`` returns the next n samples of ``(v_wind, n_acc, n_gyro)``, each (n, 3):
    ``v_wind`` in m/s, the noise in physical units (already scaled by sqrt(var)).
    """

    wind: WindModel
    sensor: SensorQuality
    sample_time: float
    seed: int
    case_index: int
    rep: int

    def __post_init__(self):
        key = _realisation_key(self.seed, self.case_index, self.rep)  # checked once
        # the states of default_rng(key + [j]), drawn from by the compiled PCG64 (S11)
        self._states = stream_states(key, 3)
        self._mean = np.asarray(self.wind.mean, dtype=float)
        self._chol = wind_cholesky(self.wind)
        self._phi = wind_pole(self.wind, self.sample_time)
        self._sd_acc = math.sqrt(self.sensor.var_acc)
        self._sd_gyro = math.sqrt(self.sensor.var_gyro)
        self._last = np.zeros(3)
        self._started = False
        if self.wind.process == "dryden":
            self._dryden = DrydenProcess(self.wind.turbulence, self.sample_time)
            zeta = stream(self.seed, self.case_index, self.rep,
                          DRYDEN_START_STREAM).standard_normal(6)
            self._dryden_state = self._dryden.initial_state(zeta)
            self._dryden_mean = self._mean + self._dryden.mean

    def take(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The next ``n`` samples of ``(v_wind, n_acc, n_gyro)``, each (n, 3)."""
        v_wind, n_acc, n_gyro = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        self.take_into(v_wind, n_acc, n_gyro)
        return v_wind, n_acc, n_gyro

    def take_into(self, v_wind: np.ndarray, n_acc: np.ndarray, n_gyro: np.ndarray) -> None:
        """The next ``n = len(v_wind)`` samples into three (n, 3) arrays (views allowed)."""
        n = v_wind.shape[0]
        xi = np.empty((n, 3))
        normals(self._states[WIND_STREAM], 1.0, xi)
        if self.wind.process == "constant":
            # one draw per realisation: v_k = v_0 = mu + L xi_0, by the kernel that gives
            # the "ou" process its v_0, so the two share it to the last bit
            if n and not self._started:
                gauss_markov(xi[:1], self._mean, self._chol, 0.0, self._last, False,
                             v_wind[:1])
                self._last = v_wind[0].copy()
            v_wind[:] = self._last
        elif self.wind.process == "dryden":
            d = self._dryden
            dryden_wind(xi, d.phi, d.gain, d.out, d.sd, d.axes, self._dryden_mean,
                        self._dryden_state, v_wind)
        else:
            gauss_markov(xi, self._mean, self._chol, self._phi, self._last, self._started,
                         v_wind)
        if n:
            self._last = v_wind[-1].copy()
            self._started = True
        # sd * z, the product NumPy's ``sd * standard_normal`` forms
        normals(self._states[ACC_STREAM], self._sd_acc, n_acc)
        normals(self._states[GYRO_STREAM], self._sd_gyro, n_gyro)


def exogenous_sequences(wind: WindModel, sensor: SensorQuality, sample_time: float,
                        n_steps: int, *, seed: int = 0, case_index: int = 0,
                        rep: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The whole horizon of ``(v_wind, n_acc, n_gyro)``, each (n_steps, 3)."""
    return ExogenousSource(wind, sensor, sample_time, seed, case_index, rep).take(n_steps)
