"""The lanes of a batch and their random streams (MODEL.md S11, S12): ``Lane``, what a
batch returns (``BatchResult``), the realisations the lanes share (common random numbers),
the ``RMS_dw`` pairs, and the chunks the wind and noise are streamed in."""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from indindo.blocks.estimation import PoseSensor, StateEstimation, pose_noise
from indindo.blocks.exogenous import (POSE_NOISE_COLUMNS, ExogenousBatch, pose_noise_stream,
                                      realisation_key)
from indindo.blocks.parameters import Case

from ..simulate import Run
from .layout import EXOGENOUS, N_EXO, N_REF

__all__ = ["DEFAULT_CHUNK", "CHUNK_BYTES", "DRAW_FLOATS", "Lane", "BatchResult", "PoseNoiseBatch",
           "chunk_steps"]

#: steps per chunk of streamed wind and noise, unless the buffers would exceed CHUNK_BYTES
DEFAULT_CHUNK = 2000
#: bound of the per-chunk buffers of ``run_lanes`` [bytes] (``chunk_steps``)
CHUNK_BYTES = 2**27
#: floats per step ``ExogenousBatch.take_into`` allocates while it draws (the wind's normals)
DRAW_FLOATS = 3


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
    """What ``run_lanes`` returns: per-lane metrics, status and optional trajectories.

    ``pair_rms_dw[(a, b)]`` is ``RMS_dw`` between lane ``a`` (the reference controller)
    and lane ``b`` (another controller) of the same realisation. ``wall_time`` [s] is the
    whole call, ``setup_time`` [s] its part before the first step (the lanes' parameters,
    streams, first chunk and initial states); ``chunk`` the steps per chunk it used.
    """

    lanes: list[Lane]
    metrics: list[dict[str, float]]
    diverged_at: list[float | None]
    pair_rms_dw: dict[tuple[int, int], float]
    runs: dict[int, Run] = field(default_factory=dict)
    wall_time: float = 0.0
    n_steps: int = 0
    reference: str = "indi"
    setup_time: float = 0.0
    chunk: int = 0

    def rms_dw(self, other: str) -> dict[tuple[str, int, int, int], float]:
        """``RMS_dw`` of ``other`` against the reference, by (case, case_index, rep, seed)."""
        out = {}
        for (a, b), value in self.pair_rms_dw.items():
            lb = self.lanes[b]
            if lb.controller == other:
                out[(lb.case.name, lb.case_index, lb.rep, lb.seed)] = value
        return out


class PoseNoiseBatch:
    """The streams of ``batch`` (an ``ExogenousBatch``) with the pose sensor's noise of each
    realisation (state estimation, MODEL.md S19): one numpy generator per realisation
    (``exogenous.pose_noise_stream`` of its key), drawn chunk by chunk into the ``n_pose``
    columns after the wind and the IMU noise; ``take_into`` and ``len`` as the batch's."""

    def __init__(self, batch: ExogenousBatch, sensor: PoseSensor, keys) -> None:
        self.batch, self.sensor = batch, sensor
        self.generators = [pose_noise_stream(*(int(v) for v in key)) for key in keys]

    def __len__(self) -> int:
        return len(self.batch)

    def take_into(self, exo: np.ndarray, n: int, sources: slice = slice(None)) -> None:
        self.batch.take_into(exo, n, sources)
        for s in range(*sources.indices(len(self))):
            exo[s, :n, POSE_NOISE_COLUMNS] = pose_noise(self.sensor, n, self.generators[s])


def _realisations(lanes: Sequence[Lane], sample_time: float,
                  estimation: StateEstimation | None = None) -> tuple[
        ExogenousBatch | PoseNoiseBatch, np.ndarray, np.ndarray]:
    """The streams of the lanes' distinct realisations, in the order they first appear, the
    realisation of each lane (n_lanes,), and a code of each lane's (seed, case index, rep)
    (n_lanes,: equal codes, equal keys). Under state estimation (``estimation``) the
    streams draw the pose sensor's noise too (``PoseNoiseBatch``).

    Lanes share a realisation when their (seed, case index, rep) and their case's wind and
    sensor are equal (S11: the same numbers). Keys are checked once per lane.
    """
    if not lanes:
        return ExogenousBatch([]), np.zeros(0, np.int64), np.zeros(0, np.int64)
    key_code, keys = _lane_keys(lanes)
    cases: dict[int, int] = {}  # id(case) -> its (wind, sensor) model; the cases live
    models: dict[tuple, int] = {}  # through this call, so their identities are stable
    for ln in lanes:
        if id(ln.case) not in cases:
            cases[id(ln.case)] = models.setdefault((ln.case.wind, ln.case.sensor), len(models))
    lane_model = np.array([cases[id(ln.case)] for ln in lanes], np.int64)
    first, exo_index = _first_appearance(np.column_stack([lane_model, key_code]))
    own = key_code[first]  # the key of each realisation
    own_keys = keys[own] if isinstance(keys, np.ndarray) else [keys[k] for k in own]
    batch = ExogenousBatch.of_realisations(list(models), sample_time, lane_model[first],
                                           own_keys)
    if estimation is not None:
        batch = PoseNoiseBatch(batch, estimation.sensor, own_keys)
    return batch, exo_index, key_code


def _lane_keys(lanes: Sequence[Lane]) -> tuple[np.ndarray, np.ndarray | list]:
    """The lanes' distinct (seed, case index, rep) in the order they first appear: the
    number of each lane's key (n_lanes,), and the keys (a (m, 3) int64 array, or a list of
    int tuples when a key does not fit 64 bits)."""
    # per lane only ints (which the garbage collector does not track): at 10^4 lanes a
    # tuple per lane would start full collections of the caller's heap
    seeds, indices, reps = ([ln.seed for ln in lanes], [ln.case_index for ln in lanes],
                            [ln.rep for ln in lanes])
    if not all(type(v) is int for v in itertools.chain(seeds, indices, reps)):
        checked = [realisation_key(*key) for key in zip(seeds, indices, reps)]  # names a bad one
        seeds, indices, reps = ([k[j] for k in checked] for j in range(3))
    try:
        keys = np.array([seeds, indices, reps], np.int64).T.reshape(-1, 3)
    except OverflowError:  # a key beyond 64 bits: numbered one by one
        codes: dict[tuple, int] = {}
        key_code = np.array([codes.setdefault(k, len(codes))
                             for k in zip(seeds, indices, reps)], np.int64)
        return key_code, list(codes)
    if keys.min() < 0:
        for key in zip(seeds, indices, reps):
            realisation_key(*key)  # the one-line error of the negative key
    first_key, key_code = _first_appearance(keys)
    return key_code, keys[first_key]


def _first_appearance(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of ``rows`` (n, k) in the order they first appear: the index of
    each one's first row, and the number of the distinct row of each row (n,)."""
    _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return first[order], rank[inverse.reshape(-1)]


def chunk_steps(n_sources: int, n_wrench_lanes: int, n_steps: int,
                chunk: int | None = None) -> int:
    """Steps per chunk of ``run_lanes``: ``chunk`` when given, else ``DEFAULT_CHUNK``
    shortened so that the per-chunk buffers stay within ``CHUNK_BYTES`` (never above the
    horizon, at least 1).

    The buffers per step of a chunk: two chunks of wind and noise per realisation
    (``N_EXO`` floats each), the wrench of every lane of an ``RMS_dw`` pair (6 each,
    ``n_wrench_lanes``), the reference (``N_REF``), and the draws of the realisation being drawn
    (``DRAW_FLOATS``).
    """
    if chunk is None:
        per_step = 8 * (2 * N_EXO * n_sources + 6 * n_wrench_lanes + N_REF + DRAW_FLOATS)
        chunk = max(1, min(DEFAULT_CHUNK, CHUNK_BYTES // per_step))
    return max(1, min(int(chunk), int(n_steps)))


def _draw_chunk(streams: ExogenousBatch, exo: np.ndarray, k0: int, n: int,
                d_ext: np.ndarray | None, sources: slice = slice(None)) -> None:
    """The next ``n`` samples of the wind and noise of the realisations ``sources`` into
    their rows of ``exo[:, :n]`` (each source draws its chunks in order, so the numbers do
    not depend on the chunk, nor on the slices)."""
    streams.take_into(exo, n, sources)
    if d_ext is not None:
        exo[sources, :n, EXOGENOUS.slice("d_ext")] = d_ext[k0:k0 + n]


def _source_slices(n_sources: int, n_threads: int) -> list[slice]:
    """The realisations in slices of about two per thread, drawn side by side."""
    size = max(1, -(-n_sources // (2 * n_threads)))
    return [slice(a, min(a + size, n_sources)) for a in range(0, n_sources, size)]


def _pairs(lanes: Sequence[Lane], reference: str, key_code: np.ndarray) -> np.ndarray:
    """(reference lane, other lane) of every realisation that has the reference.

    The lanes of a realisation have the same case name and key (``key_code``, from
    ``_realisations``); of several lanes of one controller on it, the last counts. The
    realisations come in the order they first appear, on each the controllers in the order
    they first appear on it.
    """
    names: dict[str, int] = {}
    controllers: dict[str, int] = {}
    name_code = np.array([names.setdefault(ln.case.name, len(names)) for ln in lanes], np.int64)
    law = np.array([controllers.setdefault(ln.controller, len(controllers)) for ln in lanes],
                   np.int64)
    if reference not in controllers:
        return np.zeros((0, 2), np.int64)
    _, real = _first_appearance(np.column_stack([name_code, key_code]))
    # a cell: one controller on one realisation, its last lane
    _, cell = _first_appearance(np.column_stack([real, law]))
    last = np.full(cell.max() + 1, -1, np.int64)
    np.maximum.at(last, cell, np.arange(len(lanes)))
    cell_real, cell_law = real[last], law[last]
    order = np.lexsort((np.arange(last.size), cell_real))  # by realisation, then appearance
    last, cell_real, cell_law = last[order], cell_real[order], cell_law[order]
    is_ref = cell_law == controllers[reference]
    ref_lane = np.full(real.max() + 1, -1, np.int64)
    ref_lane[cell_real[is_ref]] = last[is_ref]
    keep = ~is_ref & (ref_lane[cell_real] >= 0)
    return np.column_stack([ref_lane[cell_real[keep]], last[keep]]).astype(np.int64)
