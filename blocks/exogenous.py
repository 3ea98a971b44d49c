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
from .estimation import StateEstimation, pose_noise
from .parameters import SensorQuality, WindModel
from .pcg64 import many_stream_states, normals, stream_states
from .validators import nonnegative_integer

__all__ = [
    "WIND_STREAM", "ACC_STREAM", "GYRO_STREAM", "DRYDEN_START_STREAM", "POSE_STREAM",
    "realisation_key",
    "stream", "wind_cholesky", "wind_pole", "gauss_markov", "WIND_PROCESS_CODES",
    "GAUSS_MARKOV", "CONSTANT", "DRYDEN", "draw_source", "draw_sources", "ExogenousSource",
    "ExogenousBatch", "exogenous_sequences", "EXOGENOUS_SLOTS", "N_EXOGENOUS", "WIND_COLUMNS",
    "ACC_NOISE_COLUMNS", "GYRO_NOISE_COLUMNS", "POSE_NOISE_COLUMNS", "pose_noise_stream",
    "pose_noise_sequence",
]

WIND_STREAM, ACC_STREAM, GYRO_STREAM, DRYDEN_START_STREAM = 0, 1, 2, 3
#: the stream of the pose sensor's noise (state estimation, MODEL.md S19), drawn by numpy
#: (``blocks.estimation.pose_noise``) only when the option is on
POSE_STREAM = 4

#: one sample of a step's exogenous inputs, ``(name, size)`` in order: wind velocity,
#: external wrench, accelerometer and gyro noise, the pose sensor's noise (the fast
#: engine's ``EXOGENOUS`` table)
EXOGENOUS_SLOTS: tuple[tuple[str, int], ...] = (("v_wind", 3), ("d_ext", 6), ("n_acc", 3),
                                                ("n_gyro", 3), ("n_pose", 6))


def _slot_slices(slots) -> dict[str, slice]:
    out, offset = {}, 0
    for name, size in slots:
        out[name], offset = slice(offset, offset + size), offset + size
    return out


_EXO = _slot_slices(EXOGENOUS_SLOTS)
#: the columns of a sample that a source draws into
WIND_COLUMNS, ACC_NOISE_COLUMNS, GYRO_NOISE_COLUMNS = _EXO["v_wind"], _EXO["n_acc"], _EXO["n_gyro"]
POSE_NOISE_COLUMNS = _EXO["n_pose"]
#: columns of one sample
N_EXOGENOUS = sum(size for _, size in EXOGENOUS_SLOTS)


def realisation_key(seed, case_index, rep) -> list[int]:
    """``[seed, case_index, rep]`` as non-negative ints (S11); a one-line ValueError naming
    the first that is not one."""
    return [nonnegative_integer(name, value) for name, value in
            (("seed", seed), ("case_index", case_index), ("rep", rep))]


def stream(seed: int, case_index: int, rep: int, j: int) -> np.random.Generator:
    """The generator of stream j for realisation ``rep`` of case ``case_index`` (S11)."""
    return np.random.default_rng(realisation_key(seed, case_index, rep)
                                 + [nonnegative_integer("stream", j)])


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


#: wind process codes of the compiled draw (``draw_source``): Gauss-Markov ("ou", and
#: "white" with pole 0), constant, Dryden (drawn by its ``ExogenousSource``)
WIND_PROCESS_CODES = {"ou": 0, "white": 0, "constant": 1, "dryden": 2}
GAUSS_MARKOV, CONSTANT, DRYDEN = 0, 1, 2


@kernel
def draw_source(kind, states, mean, chol, phi, last, started, sd_acc, sd_gyro, xi, v_wind,
                n_acc, n_gyro):
    """The next ``n = len(v_wind)`` samples of one realisation's wind (S4) and noise (S5).

    ``kind`` : ``GAUSS_MARKOV`` or ``CONSTANT`` (``WIND_PROCESS_CODES``); ``states`` (3, 4)
    the wind, accelerometer and gyro streams (``pcg64``); ``last`` (3,) the last wind
    sample and ``started`` (1,) whether there is one, both updated; ``xi`` (>= n, 3)
    scratch for the wind's normals; ``v_wind``, ``n_acc``, ``n_gyro`` (n, 3) the samples.
    The noise is ``sd * z``, the product NumPy's ``sd * standard_normal`` forms.
    """
    n = v_wind.shape[0]
    z = xi[:n]
    normals(states[WIND_STREAM], 1.0, z)
    if kind == CONSTANT:
        # one draw per realisation: v_k = v_0 = mu + L xi_0, by the kernel that gives the
        # "ou" process its v_0, so the two share it to the last bit
        if n > 0 and not started[0]:
            gauss_markov(z[:1], mean, chol, 0.0, last, False, v_wind[:1])
            for i in range(3):
                last[i] = v_wind[0, i]
        for k in range(n):
            for i in range(3):
                v_wind[k, i] = last[i]
    else:
        gauss_markov(z, mean, chol, phi, last, started[0], v_wind)
    if n > 0:
        for i in range(3):
            last[i] = v_wind[n - 1, i]
        started[0] = True
    normals(states[ACC_STREAM], sd_acc, n_acc)
    normals(states[GYRO_STREAM], sd_gyro, n_gyro)


@kernel
def draw_sources(kinds, states, means, chols, phis, lasts, started, sds, xi, exo, n):
    """``draw_source`` for every realisation but the Dryden ones, into ``exo[s, :n]``
    (wind, accelerometer and gyro noise at their ``EXOGENOUS_SLOTS`` columns)."""
    for s in range(kinds.shape[0]):
        if kinds[s] != DRYDEN:
            draw_source(kinds[s], states[s], means[s], chols[s], phis[s], lasts[s],
                        started[s:s + 1], sds[s, 0], sds[s, 1], xi, exo[s, :n, WIND_COLUMNS],
                        exo[s, :n, ACC_NOISE_COLUMNS], exo[s, :n, GYRO_NOISE_COLUMNS])


def _draw_constants(wind: WindModel, sensor: SensorQuality, sample_time: float) -> tuple:
    """What a realisation's draw reads besides its streams, the same for every realisation
    of a wind and sensor: its process code (``WIND_PROCESS_CODES``), mean, ``L``, pole and
    the two noise standard deviations."""
    return (WIND_PROCESS_CODES[wind.process], np.asarray(wind.mean, dtype=float),
            wind_cholesky(wind), wind_pole(wind, sample_time),
            np.array([math.sqrt(sensor.var_acc), math.sqrt(sensor.var_gyro)]))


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
        key = realisation_key(self.seed, self.case_index, self.rep)  # checked once
        # the states of default_rng(key + [j]), drawn from by the compiled PCG64 (S11)
        self._states = stream_states(key, 3)
        self._kind, self._mean, self._chol, self._phi, self._sd = _draw_constants(
            self.wind, self.sensor, self.sample_time)
        self._last = np.zeros(3)
        self._started = np.zeros(1, np.bool_)
        if self._kind == DRYDEN:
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
        if self._kind != DRYDEN:
            draw_source(self._kind, self._states, self._mean, self._chol, self._phi,
                        self._last, self._started, self._sd[0], self._sd[1], xi, v_wind,
                        n_acc, n_gyro)
            return
        normals(self._states[WIND_STREAM], 1.0, xi)
        d = self._dryden
        dryden_wind(xi, d.phi, d.gain, d.out, d.sd, d.axes, self._dryden_mean,
                    self._dryden_state, v_wind)
        if n:
            self._last[:] = v_wind[-1]
            self._started[0] = True
        normals(self._states[ACC_STREAM], self._sd[0], n_acc)
        normals(self._states[GYRO_STREAM], self._sd[1], n_gyro)


class ExogenousBatch:
    """The wind and noise of many realisations, chunk by chunk, in one compiled call.

    ``ExogenousBatch(sources)`` takes the sources' states into arrays of the batch (each
    source keeps views of its rows, so a source drawn through the batch or alone continues
    the same streams); ``ExogenousBatch.of_realisations`` builds the same arrays without a
    source per realisation. ``take_into(exo, n)`` fills ``exo[s, :n]`` for every
    realisation ``s``: wind at columns 0-2, accelerometer noise 9-11, gyro noise 12-14 (the
    fast engine's layout). ``len(batch)`` is the number of realisations.
    """

    def __init__(self, sources: list[ExogenousSource]):
        sources = list(sources)
        self._allocate(len(sources))
        self._kinds[:] = [src._kind for src in sources]
        self._phis[:] = [src._phi for src in sources]
        for s, src in enumerate(sources):
            self._means[s], self._chols[s], self._states[s] = src._mean, src._chol, src._states
            self._lasts[s], self._sds[s], self._started[s] = src._last, src._sd, src._started[0]
            self._bind(s, src)

    @classmethod
    def of_realisations(cls, models: list[tuple[WindModel, SensorQuality]],
                        sample_time: float, model_of: np.ndarray,
                        keys: np.ndarray) -> ExogenousBatch:
        """The batch of realisations ``s``: wind and sensor ``models[model_of[s]]``, streams
        of ``keys[s] = (seed, case_index, rep)`` (S11), non-negative ints.

        The same numbers as ``ExogenousBatch`` of ``ExogenousSource(*models[model_of[s]],
        sample_time, *keys[s])``. ``model_of`` is an (m,) integer array, ``keys`` an (m, 3)
        one (a list of int triples for keys beyond 64 bits): keys below 2^32 are seeded in
        one compiled call, larger ones one realisation at a time.
        """
        model_of = np.asarray(model_of, np.int64)
        if np.shape(keys) != (model_of.size, 3):
            raise ValueError(f"keys must have shape ({model_of.size}, 3), got {np.shape(keys)}")
        batch = cls.__new__(cls)
        batch._allocate(model_of.size)
        try:
            words = np.asarray(keys, np.int64)
        except OverflowError:  # beyond 64 bits
            words = None
        if words is not None and (not words.size or (words.min() >= 0
                                                     and words.max() < 2**32)):
            batch._states[:] = many_stream_states(words, 3)
        else:
            for s, key in enumerate(keys):
                batch._states[s] = stream_states(realisation_key(*key), 3)
        constants = [_draw_constants(wind, sensor, sample_time) for wind, sensor in models]
        batch._kinds[:] = np.array([k[0] for k in constants], np.int64)[model_of]
        batch._phis[:] = np.array([k[3] for k in constants], dtype=float)[model_of]
        batch._means[:] = np.array([k[1] for k in constants]).reshape(-1, 3)[model_of]
        batch._chols[:] = np.array([k[2] for k in constants]).reshape(-1, 3, 3)[model_of]
        batch._sds[:] = np.array([k[4] for k in constants]).reshape(-1, 2)[model_of]
        for s in np.flatnonzero(batch._kinds == DRYDEN):  # drawn by a source of its own
            wind, sensor = models[model_of[s]]
            src = ExogenousSource(wind, sensor, sample_time, *(int(v) for v in keys[s]))
            batch._bind(int(s), src)
        return batch

    def _allocate(self, m: int) -> None:
        self._kinds = np.zeros(m, np.int64)
        self._phis = np.zeros(m)
        self._means = np.zeros((m, 3))
        self._chols = np.zeros((m, 3, 3))
        self._states = np.zeros((m, 3, 4), np.uint64)
        self._lasts = np.zeros((m, 3))
        self._started = np.zeros(m, np.bool_)
        self._sds = np.zeros((m, 2))
        self._dryden: dict[int, ExogenousSource] = {}  # row -> the source that draws it

    def _bind(self, s: int, src: ExogenousSource) -> None:
        """Source ``src`` keeps views of row ``s``: drawn alone, it continues the same
        streams; a Dryden wind's row is drawn by its source."""
        src._mean, src._chol, src._states = self._means[s], self._chols[s], self._states[s]
        src._last, src._sd = self._lasts[s], self._sds[s]
        src._started = self._started[s:s + 1]
        if src._kind == DRYDEN:
            self._dryden[s] = src

    def __len__(self) -> int:
        return self._kinds.size

    def take_into(self, exo: np.ndarray, n: int, sources: slice = slice(None)) -> None:
        """The next ``n`` samples of every source into ``exo[:, :n]`` (m, >= n, >= N_EXOGENOUS), or
        of the sources ``sources`` (a slice) into their rows: the sources are independent,
        so the slices of a batch can be drawn at the same time."""
        a, b, step = sources.indices(len(self))
        if step != 1:
            raise ValueError(f"sources must be a slice of step 1, got {sources!r}")
        if b <= a:
            return
        draw_sources(self._kinds[a:b], self._states[a:b], self._means[a:b], self._chols[a:b],
                     self._phis[a:b], self._lasts[a:b], self._started[a:b], self._sds[a:b],
                     np.empty((n, 3)), exo[a:b], n)
        for s, src in self._dryden.items():
            if a <= s < b:
                src.take_into(exo[s, :n, WIND_COLUMNS], exo[s, :n, ACC_NOISE_COLUMNS],
                              exo[s, :n, GYRO_NOISE_COLUMNS])


def exogenous_sequences(wind: WindModel, sensor: SensorQuality, sample_time: float,
                        n_steps: int, *, seed: int = 0, case_index: int = 0,
                        rep: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The whole horizon of ``(v_wind, n_acc, n_gyro)``, each (n_steps, 3)."""
    return ExogenousSource(wind, sensor, sample_time, seed, case_index, rep).take(n_steps)


def pose_noise_stream(seed: int, case_index: int, rep: int) -> np.random.Generator:
    """The generator of the pose sensor's noise of a realisation (``POSE_STREAM``, S11,
    S19): ``estimation.pose_noise`` draws it six normals a step, in step order, so draws
    in chunks continue the same numbers."""
    return stream(seed, case_index, rep, POSE_STREAM)


def pose_noise_sequence(estimation: StateEstimation | None, n_steps: int, *, seed: int = 0,
                        case_index: int = 0, rep: int = 0) -> np.ndarray:
    """The whole horizon of the pose sensor's scaled noise (n_steps, 6): zeros when state
    estimation is off (``estimation`` None)."""
    if estimation is None:
        return np.zeros((int(n_steps), 6))
    return pose_noise(estimation.sensor, n_steps, pose_noise_stream(seed, case_index, rep))
