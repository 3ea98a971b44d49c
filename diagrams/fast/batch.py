"""The batch driver of the fast engine: ``run_lanes`` (MODEL.md S10-S12).

``run_lanes`` steps all lanes through the horizon in chunks, in five stages:

* plan (``_plan``): the arguments checked, the shared and per-lane parameters, one
  ``LawGroup`` per law (the reference's first), the realisations the lanes share and the
  ``RMS_dw`` pairs, the chunk length;
* allocate (``_allocate``): the lanes' arrays and the chunk buffers (``LaneArrays``);
* stream (``_Streams``): wind and noise drawn per realisation (common random numbers:
  every controller's lane of one realisation reads the same chunk), the next chunk in
  slices of the realisations on the engine's threads while the (nogil) kernels step this
  one;
* step (``_set_up``, ``_step_chunk``): the lanes' initial states, then each chunk: the
  reference of the chunk once (``reference_chunk``), every law's lane blocks at once
  (``BlockGroup``), then the lanes stepped one by one (the reference
  law's first: the other lanes of a realisation add their ``RMS_dw`` terms while they
  step), then the ``RMS_dw`` sums of the block lanes; the S12 metric sums and the
  rotor-input sums are accumulated while stepping;
* collect (``_collect``): metrics, ``RMS_dw``, divergence and the recorded runs.

A chunk is ``DEFAULT_CHUNK`` steps, shorter when its buffers would exceed ``CHUNK_BYTES``
(``chunk_steps``), so memory does not grow with lanes x steps. A lane whose state turns
non-finite or leaves the 100 m box is stopped and marked diverged; the others go on.
"""
from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numba
import numpy as np

from indindo.blocks.parameters import Case, Settings

from .. import block_engine, registry
from ..lanes import LANE_BLOCK
from ..loops import first_sample_rows, loop_outputs
from ..metrics import N_SUMS, N_VEHICLE_SUMS, metrics_of_runs, vehicle_metrics_of_runs
from ..registry import N_COMMON, S_OWN, Controller
from ..simulate import Run
from .kernels import chunk_pair_sums, reference_chunk
from .layout import N_EXO, N_PLANT, N_REF, WORK_ARRAYS
from .params import Lanes, Shared, for_law, lane_parameters, shared_parameters
from .state import LaneLayout, _initialisers, _layout, _write_initial_states
from .streams import (BatchResult, Lane, _draw_chunk, _pairs, _realisations, _source_slices,
                      chunk_steps)
from .templates import engine

__all__ = ["LawGroup", "BlockGroup", "BLOCK_COMPILE_LANE_STEPS", "run_lanes",
           "prepare_lane_blocks", "prepare_block_kernels", "preset_block_layouts"]

#: by default (``lane_blocks`` None) a law's block kernels not yet in numba's cache are
#: compiled (a minute or two per law and layout, once per machine) for the layouts of the
#: vehicle presets (``preset_block_layouts``), and for any other layout only when its
#: group steps at least this many lane-steps: a block saves about 0.7 us per lane-step
#: (``indindo bench``, section 4), so a compile pays for itself near 1e8 lane-steps.
#: Compiled kernels are always used; lanes and blocks give the same bits.
BLOCK_COMPILE_LANE_STEPS = 1.0e8


@dataclass
class BlockGroup:
    """A law's lanes that step in blocks (``diagrams.block_engine``).

    ``blocks`` (n_blocks, layout.size) holds the lanes' regions, ``uniform`` what they
    read alike; ``block_lanes[b, l]`` is the batch lane in slot ``l`` of block ``b`` (-1: a
    filler, which copies the block's first lane so that it computes ordinary numbers);
    ``box_work[b]``, ``box_status[b]`` block ``b``'s scratch of the box allocation.
    """

    kernels: object
    blocks: np.ndarray
    uniform: np.ndarray
    block_lanes: np.ndarray
    layout: block_engine.BlockLayout
    box_work: np.ndarray
    box_status: np.ndarray


@dataclass
class LawGroup:
    """One law's lanes of a batch: its registry entry, its lanes (batch indices), their
    state layout, the law's packed parameters, its generated kernels and the shared
    parameters its lanes read (``params.for_law``); after set-up the
    lanes it steps in blocks (``blocks``) and those it steps one by one (``one_by_one``)."""

    entry: Controller
    lanes: np.ndarray
    layout: LaneLayout
    params: tuple
    kernels: object
    shared: Shared | None = None
    blocks: BlockGroup | None = None
    one_by_one: np.ndarray | None = None


@dataclass
class BatchPlan:
    """What a batch is, before any array is allocated (``_plan``)."""

    lanes: list[Lane]
    settings: Settings
    n_total: int
    record_every: int
    reference: str
    lane_blocks: bool | None
    d_ext: np.ndarray | None
    shared: Shared
    params: Lanes
    groups: dict[str, LawGroup]
    streams: object
    exo_index: np.ndarray
    pairs: np.ndarray
    #: per lane: slot of its reference lane's wrench (-1 none), its pair (-1 none), the
    #: slot of its own wrench of the chunk (lane blocks), its record slot (-1 none)
    ref_slot: np.ndarray
    pair_index: np.ndarray
    w_slot: np.ndarray
    record_slot: np.ndarray
    recorded: list[int]
    #: lanes that keep their wrench of the chunk: the reference lanes, then the others of pairs
    n_wrench_lanes: int
    k_ss: int
    chunk: int


@dataclass
class LaneArrays:
    """The lanes' arrays and the chunk buffers (``_allocate``); the kernels read the first
    n steps of the chunk buffers: the wind and noise of two chunks (the next one is drawn
    while the lanes step this one), the wrench of every lane of a pair, the reference."""

    x: np.ndarray
    x_next: np.ndarray
    y: np.ndarray
    works: np.ndarray
    box_works: np.ndarray
    box_status: np.ndarray
    active: np.ndarray
    diverged_step: np.ndarray
    sums: np.ndarray
    pair_sums: np.ndarray
    records: np.ndarray
    exo: list[np.ndarray]
    w_chunk: np.ndarray
    ref: np.ndarray
    starts: list[int] = field(default_factory=list)


def run_lanes(lanes: Sequence[Lane], settings: Settings, *, n_steps: int | None = None,
              record_every: int = 1, chunk: int | None = None,
              d_ext: np.ndarray | None = None,
              progress: Callable[[int, int], None] | None = None,
              reference: str = "indi", lane_blocks: bool | None = None) -> BatchResult:
    """Simulate many lanes with the fast engine.

    Parameters
    ----------
    lanes : the lanes, of any registered controllers.
    settings : shared model settings.
    n_steps : horizon in steps (default ``settings.n_steps``).
    record_every : keep every m-th step of the recorded lanes' signals.
    chunk : steps per chunk of streamed wind / noise (default ``DEFAULT_CHUNK``, shortened
        so the chunk buffers stay within ``CHUNK_BYTES``: ``chunk_steps``); the results do
        not depend on it.
    d_ext : optional (n_steps, 6) external wrench applied to every lane.
    progress : called as ``progress(steps_done, n_steps)`` after each chunk.
    reference : the controller every other one of a realisation is compared with
        (``RMS_dw``).
    lane_blocks : step a law's lanes in blocks of ``LANE_BLOCK`` (``diagrams.block_engine``)
        or lane by lane (False); the default (None) uses blocks
        for every law with at least ``MIN_BLOCK_LANES`` lanes. The results do not depend
        on it, bit for bit.
    """
    lanes = list(lanes)
    _check_arguments(lanes, settings, n_steps, record_every, chunk, d_ext, reference,
                     lane_blocks)
    t0 = time.perf_counter()
    plan = _plan(lanes, settings, n_steps, record_every, chunk, d_ext, reference, lane_blocks)
    arrays = _allocate(plan)
    n_threads = numba.get_num_threads()
    streams = _Streams(plan, n_threads)
    try:
        # the first samples initialise the lanes; the rest of the first chunk is drawn
        # meanwhile (each stream continues in order: the same numbers)
        _draw_chunk(plan.streams, arrays.exo[0], 0, 1, plan.d_ext)
        first = min(plan.chunk, plan.n_total)
        rest_of_first = streams.draw(1, first - 1, arrays.exo[0][:, 1:]) if first > 1 else []
        tasks, block_pairs = _set_up(plan, arrays, n_threads)
        for future in rest_of_first:
            future.result()
        setup_time = time.perf_counter() - t0
        for i, done in enumerate(arrays.starts):
            _step_chunk(plan, arrays, streams, tasks, block_pairs, i, n_threads)
            if progress is not None:
                progress(done + min(plan.chunk, plan.n_total - done), plan.n_total)
    finally:
        streams.close()
    return _collect(plan, arrays, time.perf_counter() - t0, setup_time)


def _check_arguments(lanes, settings, n_steps, record_every, chunk, d_ext, reference,
                     lane_blocks) -> None:
    """The one-line errors of ``run_lanes``' arguments, before any work."""
    for ln in lanes:
        registry.get(ln.controller)
    registry.get(reference)
    n_total = settings.n_steps if n_steps is None else int(n_steps)
    if n_total < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps!r}")
    if int(record_every) != record_every or record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    if d_ext is not None:
        shape = np.shape(d_ext)
        if shape != (n_total, 6):
            raise ValueError(f"d_ext must have shape ({n_total}, 6), got {shape}")
    if chunk is not None and (int(chunk) != chunk or chunk < 1):
        raise ValueError(f"chunk must be an integer >= 1, got {chunk!r}")
    if lane_blocks not in (None, True, False):
        raise ValueError(f"lane_blocks must be None, True or False, got {lane_blocks!r}")


def _plan(lanes: list[Lane], settings: Settings, n_steps, record_every, chunk, d_ext,
          reference: str, lane_blocks) -> BatchPlan:
    """The batch's parameters, law groups, realisations, pairs and slots (checked input)."""
    n_lanes = len(lanes)
    entries = [registry.get(ln.controller) for ln in lanes]
    n_total = settings.n_steps if n_steps is None else int(n_steps)
    if d_ext is not None:
        d_ext = np.asarray(d_ext, dtype=float)
    Ts = settings.sample_time
    c = shared_parameters(settings)
    params = lane_parameters([ln.controller for ln in lanes], [ln.case for ln in lanes], settings)

    # one group per controller; the reference's group steps its lanes one by one first
    # (the others read its wrench)
    members: dict[str, list[int]] = {}
    for i in sorted(range(n_lanes), key=lambda i: entries[i].key != reference):
        members.setdefault(entries[i].key, []).append(i)
    groups = {}
    for key, rows in members.items():
        entry = registry.get(key)
        groups[key] = LawGroup(entry, np.array(rows, dtype=np.int64), _layout(entry, settings),
                               entry.pack(settings), engine(entry), for_law(c, key))

    # one exogenous stream per distinct realisation (common random numbers)
    streams, exo_index, key_code = _realisations(lanes, Ts, settings.vehicle.state_estimation)
    pairs = _pairs(lanes, reference, key_code)

    # the reference lane of each pair keeps its wrench of the chunk, the other lane sums
    # its distance to it (a lane in a block keeps its wrench too, in its own slot
    # ``w_slot``: the sums of block lanes follow the chunk, ``chunk_pair_sums``)
    ref_lanes = np.unique(pairs[:, 0])
    ref_slot = np.full(n_lanes, -1, np.int64)
    ref_slot[ref_lanes] = np.arange(ref_lanes.size)
    pair_index = np.full(n_lanes, -1, np.int64)
    pair_index[pairs[:, 1]] = np.arange(len(pairs))
    w_slot = ref_slot.copy()
    w_slot[pairs[:, 1]] = ref_lanes.size + np.arange(len(pairs))
    ref_slot[pairs[:, 1]] = ref_slot[pairs[:, 0]]

    record_slot = np.full(n_lanes, -1, np.int64)
    recorded = [i for i, ln in enumerate(lanes) if ln.record]
    record_slot[recorded] = np.arange(len(recorded))
    return BatchPlan(
        lanes=lanes, settings=settings, n_total=n_total, record_every=record_every,
        reference=reference, lane_blocks=lane_blocks, d_ext=d_ext, shared=c, params=params,
        groups=groups, streams=streams, exo_index=exo_index, pairs=pairs, ref_slot=ref_slot,
        pair_index=pair_index, w_slot=w_slot, record_slot=record_slot, recorded=recorded,
        n_wrench_lanes=ref_lanes.size + len(pairs),
        k_ss=int(round(settings.steady_state_start / Ts)),
        chunk=chunk_steps(len(streams), ref_lanes.size + len(pairs), n_total, chunk))


def _allocate(plan: BatchPlan) -> LaneArrays:
    """The lanes' arrays and the chunk buffers of ``plan``."""
    n_lanes, groups = len(plan.lanes), plan.groups.values()
    n_x = max(g.layout.n_states for g in groups) if groups else N_PLANT
    n_y = S_OWN + max((g.entry.n_out + g.entry.n_scratch for g in groups), default=0)
    n_records = (plan.n_total + plan.record_every - 1) // plan.record_every
    n_rec = N_COMMON + max((registry.get(plan.lanes[i].controller).n_out
                            for i in plan.recorded), default=0)
    x = np.zeros((n_lanes, n_x))

    return LaneArrays(
        x=x, x_next=np.zeros_like(x), y=np.zeros((n_lanes, n_y)), works=work("work", n_lanes),
        box_works=work("box_work", n_lanes), box_status=work("box_status", n_lanes),
        active=np.ones(n_lanes, dtype=np.bool_), diverged_step=np.full(n_lanes, -1, np.int64),
        sums=np.zeros((n_lanes, N_SUMS + N_VEHICLE_SUMS)), pair_sums=np.zeros(len(plan.pairs)),
        records=np.zeros((len(plan.recorded), n_records, n_rec)),
        exo=[np.zeros((len(plan.streams), plan.chunk, N_EXO)) for _ in range(2)],
        w_chunk=np.zeros((plan.n_wrench_lanes, plan.chunk, 6)),  # reference lanes first
        ref=np.zeros((plan.chunk, N_REF)), starts=list(range(0, plan.n_total, plan.chunk)))


def work(name: str, n: int) -> np.ndarray:
    """``n`` zeroed scratch arrays ``name`` of ``layout.WORK_ARRAYS``."""
    shape, dtype = WORK_ARRAYS[name]
    return np.zeros((n, *shape), dtype=dtype)


class _Streams:
    """One pool of the engine's threads that draws and steps: the realisations are drawn
    in slices (``_source_slices``) beside the work of the main thread or of the pool."""

    def __init__(self, plan: BatchPlan, n_threads: int):
        self.plan = plan
        self.workers = ThreadPoolExecutor(max_workers=n_threads)
        self.slices = _source_slices(len(plan.streams), n_threads)

    def draw(self, k0: int, n: int, into: np.ndarray) -> list:
        """Start drawing the chunk of n steps at k0 into ``into``; its futures."""
        return [self.workers.submit(_draw_chunk, self.plan.streams, into, k0, n,
                                    self.plan.d_ext, sl) for sl in self.slices]

    def submit(self, fn, *args):
        return self.workers.submit(fn, *args)

    def close(self) -> None:
        self.workers.shutdown(wait=True, cancel_futures=True)


def _set_up(plan: BatchPlan, arrays: LaneArrays, n_threads: int) -> tuple[list, np.ndarray]:
    """The lanes' initial states into ``arrays.x`` (from the first samples of their
    realisations), then the groups' blocks and the lanes they step one by one; the block
    tasks (``_block_tasks``) and the block lanes of ``RMS_dw`` pairs."""
    _initial_states(plan.lanes, plan.settings, plan.groups, arrays.exo[0][:, 0],
                    plan.exo_index, arrays.x)
    blocked = _block_groups(plan.groups, plan.lane_blocks, arrays.x, plan.params, plan.n_total)
    for key, group in plan.groups.items():
        group.blocks, group.one_by_one = blocked.get(key, (None, group.lanes))
    tasks = _block_tasks({key: g.blocks.blocks.shape[0] for key, g in plan.groups.items()
                          if g.blocks is not None}, n_threads)
    block_pairs = np.array([lane for g in plan.groups.values() if g.blocks is not None
                            for lane in g.blocks.block_lanes.ravel()
                            if lane >= 0 and plan.pair_index[lane] >= 0], np.int64)
    return tasks, block_pairs


def _step_blocks(plan: BatchPlan, arrays: LaneArrays, key: str, b0: int, b1: int, k0: int,
                 n: int, exo_chunk: np.ndarray) -> None:
    """Blocks ``b0 .. b1 - 1`` of law ``key`` through the n steps of the chunk at k0."""
    group = plan.groups[key]
    bg = group.blocks
    bg.kernels.advance(bg.blocks, b0, b1, bg.uniform, bg.block_lanes, group.entry.n_out, k0, n,
                       exo_chunk, plan.exo_index, arrays.ref, group.shared, group.params,
                       arrays.active, arrays.diverged_step, plan.k_ss, plan.w_slot,
                       arrays.w_chunk, plan.record_slot, plan.record_every, arrays.records,
                       bg.box_work, bg.box_status)


def _step_lanes(plan: BatchPlan, arrays: LaneArrays, group: LawGroup, lanes: np.ndarray,
                k0: int, n: int, exo_chunk: np.ndarray) -> None:
    """The lanes ``lanes`` of ``group``, one by one, through the n steps of the chunk at k0
    (a lane reads and writes its own rows only, and the wrench of its realisation's
    reference lane, stepped before)."""
    a = arrays
    group.kernels.advance(lanes, group.layout.c0, group.layout.c1, group.entry.n_out, k0, n,
                          a.x, a.x_next, a.y, exo_chunk, plan.exo_index, a.ref, plan.params,
                          group.shared, group.params, a.active, a.diverged_step, a.sums,
                          plan.k_ss, plan.ref_slot, plan.pair_index, a.w_chunk, a.pair_sums,
                          plan.record_slot, plan.record_every, a.records, a.works,
                          a.box_works, a.box_status)


def _step_chunk(plan: BatchPlan, arrays: LaneArrays, streams: _Streams, tasks: list,
                block_pairs: np.ndarray, i: int, n_threads: int) -> None:
    """Chunk ``i``: every law's blocks at once (they read no other lane), the next chunk
    drawn beside them; then the lanes one by one (the reference's first), then the
    ``RMS_dw`` sums of the block lanes."""
    a = arrays
    done = a.starts[i]
    n = min(plan.chunk, plan.n_total - done)
    buf = a.exo[i % 2]
    reference_chunk(done, n, plan.shared, a.ref)
    in_pool = len(tasks) > 1 and n_threads > 1
    stepping = ([streams.submit(_step_blocks, plan, a, *task, done, n, buf) for task in tasks]
                if in_pool else [])
    pending = []
    if i + 1 < len(a.starts):
        k1 = a.starts[i + 1]
        pending = streams.draw(k1, min(plan.chunk, plan.n_total - k1), a.exo[(i + 1) % 2])
    if not in_pool:
        for task in tasks:
            _step_blocks(plan, a, *task, done, n, buf)
    for future in stepping:
        future.result()
    for group in plan.groups.values():  # the reference's group first
        if not group.one_by_one.size:
            continue
        # the group's lanes in slices on the threads, at most one slice per thread
        slices = np.array_split(group.one_by_one, min(n_threads, group.one_by_one.size))
        if len(slices) > 1:
            for future in [streams.submit(_step_lanes, plan, a, group, lanes, done, n, buf)
                           for lanes in slices]:
                future.result()
        else:
            _step_lanes(plan, a, group, group.one_by_one, done, n, buf)
    if block_pairs.size:
        chunk_pair_sums(done, n, block_pairs, plan.ref_slot, plan.w_slot, plan.pair_index,
                        a.w_chunk, a.diverged_step, a.pair_sums)
    for future in pending:
        future.result()


def _collect(plan: BatchPlan, arrays: LaneArrays, wall_time: float,
             setup_time: float) -> BatchResult:
    """The batch's result: each lane's metrics (NaN when it diverged), ``RMS_dw`` of the
    pairs, the recorded runs."""
    sums, n_total, Ts = arrays.sums, plan.n_total, plan.settings.sample_time
    for group in plan.groups.values():
        if group.blocks is None:
            continue
        bg = group.blocks
        in_block = bg.block_lanes >= 0  # the lanes' metric sums, kept in their blocks
        block_sums = bg.layout.lane(bg.blocks, "sums", sums.shape[1]).transpose(0, 2, 1)
        sums[bg.block_lanes[in_block]] = block_sums[in_block]
    diverged_at = [None if d < 0 else float(d * Ts) for d in arrays.diverged_step]
    metrics = metrics_of_runs(sums, n_total, plan.k_ss, Ts)
    for i, (m, v) in enumerate(zip(metrics, vehicle_metrics_of_runs(
            sums[:, N_SUMS:], n_total, plan.k_ss, plan.shared.limits, sample_time=Ts))):
        m.update(v)
        if diverged_at[i] is not None:
            metrics[i] = {k: math.nan for k in m}
    pair_rms = {}
    for p, (a, b) in enumerate(plan.pairs):
        bad = diverged_at[a] is not None or diverged_at[b] is not None
        pair_rms[(int(a), int(b))] = (math.nan if bad
                                      else math.sqrt(arrays.pair_sums[p] / n_total))
    runs = {}
    t = np.arange(0, n_total, plan.record_every) * Ts
    for i in plan.recorded:
        ln = plan.lanes[i]
        rec = arrays.records[plan.record_slot[i]]
        signals, offset = {}, 0
        for name, size in loop_outputs(ln.controller):
            signals[name] = rec[:, offset:offset + size].copy()
            offset += size
        run = Run(ln.controller, ln.case.name, ln.rep, t, signals)
        if diverged_at[i] is not None:
            run.status, run.diverged_at = f"diverged at t={diverged_at[i]:.4g} s", diverged_at[i]
            keep = t <= diverged_at[i]
            run.t = t[keep]
            run.signals = {k: v[keep] for k, v in run.signals.items()}
        runs[i] = run
    return BatchResult(plan.lanes, metrics, diverged_at, pair_rms, runs, wall_time, n_total,
                       plan.reference, setup_time, plan.chunk)


def prepare_lane_blocks(controllers: Sequence[str], settings: Settings | Sequence[Settings],
                        *, children: int | None = None) -> dict[str, bool]:
    """Compile the block kernels (``diagrams.block_engine``) of ``controllers`` under
    ``settings`` (one, or several: every law under each) into numba's cache, if they are
    not there yet; whether each law has them (under every one of the settings).

    ``run_lanes`` does this by itself when it first needs them; calling it first moves the
    compilation (once per machine) out of the first run. Several settings compile
    together (``prepare_block_kernels``, in at most ``children`` compile children).
    """
    many = [settings] if isinstance(settings, Settings) else list(settings)
    pairs = [(name, s) for s in many for name in controllers]
    have: dict[str, bool] = {}
    for (name, _), ok in zip(pairs, prepare_block_kernels(pairs, children=children)):
        key = registry.get(name).key
        have[key] = have.get(key, True) and ok
    return have


def prepare_block_kernels(pairs: Sequence[tuple[str, Settings]], *,
                          children: int | None = None) -> list[bool]:
    """Compile the block kernels of each (controller, settings) pair into numba's cache if
    they are not there yet, in compile children at once, each a share of the pairs
    (``block_engine.compile_blocks``: at most ``children`` of them, default one per CPU);
    whether each pair has them."""
    entries, layouts = [], []
    for name, settings in pairs:
        entry = registry.get(name)
        c = shared_parameters(settings)
        entries.append(entry)
        layouts.append(block_engine.block_layout(entry, _layout(entry, settings),
                                                 for_law(c, entry.key)))
    return [kernel is not None
            for kernel in block_engine.block_engines(entries, layouts, children=children)]


def _initial_states(lanes: Sequence[Lane], settings: Settings, groups: dict[str, LawGroup],
                    exo_0: np.ndarray, exo_index: np.ndarray, x: np.ndarray) -> None:
    """Every lane's initial state into its row of ``x``, case by case and law by law: the
    first samples of a case's realisations at once (``loops.first_sample_rows``, from their
    first exogenous samples ``exo_0``), then ``_write_initial_states``."""
    # cases by object identity (the objects live through this call): hashing a case, a
    # nested frozen dataclass, once per lane would cost more than the rest
    cases: dict[int, int] = {}
    case_list: list[Case] = []
    for ln in lanes:
        if id(ln.case) not in cases:
            cases[id(ln.case)] = len(case_list)
            case_list.append(ln.case)
    case_of = np.array([cases[id(ln.case)] for ln in lanes], np.int64)
    law_of = np.empty(len(lanes), np.int64)
    for g, group in enumerate(groups.values()):
        law_of[group.lanes] = g
    for ci, case in enumerate(case_list):
        in_case = np.flatnonzero(case_of == ci)
        realisations, row_of = np.unique(exo_index[in_case], return_inverse=True)
        rows = first_sample_rows(settings, case, exo_0[realisations])
        for g, group in enumerate(groups.values()):
            mine = law_of[in_case] == g
            if mine.any():
                _write_initial_states(group.layout, _initialisers(group.entry, settings, case),
                                      settings, rows, row_of.reshape(-1)[mine], x,
                                      in_case[mine])


def preset_block_layouts(entry: Controller) -> tuple:
    """The block layouts of ``entry`` on the vehicle presets (``VEHICLE_PRESETS``, the
    paper's model options): the ones whose kernels ``run_lanes`` compiles by default."""
    from indindo.blocks.parameters import DEFAULT_SETTINGS, VEHICLE_PRESETS

    ident = (entry.key, id(entry.law_step))
    if ident not in _PRESET_LAYOUTS:
        layouts = []
        for preset in VEHICLE_PRESETS:
            s = DEFAULT_SETTINGS.with_vehicle(preset)
            layouts.append(block_engine.block_layout(
                entry, _layout(entry, s), for_law(shared_parameters(s), entry.key)))
        _PRESET_LAYOUTS[ident] = tuple(layouts)
    return _PRESET_LAYOUTS[ident]


_PRESET_LAYOUTS: dict = {}


def _block_groups(groups: dict[str, LawGroup], lane_blocks: bool | None, x: np.ndarray,
                  params: Lanes, n_steps: int) -> dict[str, tuple[BlockGroup, np.ndarray]]:
    """The groups that step in blocks: key -> (their ``BlockGroup``, the group's lanes
    that step one by one).

    By default (``lane_blocks`` None) the lanes beyond the last full block step one by one
    when they are fewer than ``MIN_BLOCK_LANES`` (a block of them would cost more), and a
    group whose block kernels are not compiled yet steps lane by lane unless its layout is
    a preset's or it steps ``BLOCK_COMPILE_LANE_STEPS``; ``lane_blocks=True`` compiles
    what is missing and puts every lane in a block.
    """
    if lane_blocks is False:
        return {}
    keys = [key for key, group in groups.items()
            if lane_blocks or group.lanes.size >= block_engine.MIN_BLOCK_LANES]
    layouts = [block_engine.block_layout(groups[k].entry, groups[k].layout, groups[k].shared)
               for k in keys]
    compile_missing = [bool(lane_blocks) or groups[k].lanes.size * n_steps
                       >= BLOCK_COMPILE_LANE_STEPS
                       or layout in preset_block_layouts(groups[k].entry)
                       for k, layout in zip(keys, layouts)]
    kernels = block_engine.block_engines([groups[k].entry for k in keys], layouts,
                                         compile_missing)
    out = {}
    B = LANE_BLOCK
    for key, layout, kernel in zip(keys, layouts, kernels):
        if kernel is None:
            continue
        lanes, rest = groups[key].lanes, groups[key].lanes[:0]
        extra = lanes.size % B
        if not lane_blocks and lanes.size > B and extra < block_engine.MIN_BLOCK_LANES:
            lanes, rest = lanes[:lanes.size - extra], lanes[lanes.size - extra:]
        n_blocks = -(-lanes.size // B)
        block_lanes = np.full(n_blocks * B, -1, np.int64)
        block_lanes[:lanes.size] = lanes
        block_lanes = block_lanes.reshape(n_blocks, B)
        source = np.where(block_lanes >= 0, block_lanes, block_lanes[:, :1])  # fillers
        blocks = np.zeros((n_blocks, layout.size))

        def put(region, values):  # values (n_blocks, B, n)
            n = values.shape[2]
            layout.lane(blocks, region, n)[:] = values.transpose(0, 2, 1)

        put("x", x[source, :layout.n_x])
        put("mass", params.mass[source][..., None])
        put("drag", params.drag[source][..., None])
        put("bias_acc", params.bias_acc[source][..., None])
        put("bias_gyro", params.bias_gyro[source][..., None])
        put("inertia", params.inertia[source].reshape(n_blocks, B, 9))
        put("inertia_inv", params.inertia_inv[source].reshape(n_blocks, B, 9))
        out[key] = (BlockGroup(kernel, blocks, layout.fill_uniform(groups[key].shared),
                               block_lanes, layout,
                               work("box_work", n_blocks), work("box_status", n_blocks)), rest)
    return out


def _block_tasks(n_blocks: dict[str, int], n_threads: int) -> list[tuple[str, int, int]]:
    """(group, first block, end block) ranges of every group of ``n_blocks[group]``
    blocks: about two per thread and group, so that ``n_threads`` threads share them
    evenly."""
    tasks = []
    for key, count in n_blocks.items():
        size = max(1, -(-count // (2 * n_threads)))
        tasks.extend((key, b, min(b + size, count)) for b in range(0, count, size))
    return tasks
