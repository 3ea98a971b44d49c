"""The lane state of the fast engine: where a law's loop keeps its states (``LaneLayout``)
and the lanes' initial states (MODEL.md S6, S10).

The layout is derived from the loop's declared blocks (``loops.loop_blocks``: each block's
name and number of states, ``registry.Block``), in the order python-control lays out the
loop's state, never counted by hand; no python-control system is built, so the fast
engine never imports python-control. ``make_loop`` builds the same declarations and
checks every system against its own (tests compare the two layouts)."""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from indindo.blocks.parameters import Case, Settings
from indindo.blocks.plant import N_STATE

from .. import registry
from ..loops import (REALISATION_SAMPLES, VEHICLE_BLOCKS, chain_initialisers,
                     first_sample_rows, loop_blocks, vehicle_blocks)
from ..registry import ConstantState, Controller, FirstSample
from .layout import HELD, N_EXO, N_PLANT, W_HELD, W_HELD_END
from .params import vehicle_offsets

__all__ = ["LaneLayout", "lane_layout", "initial_loop_state"]


@dataclass(frozen=True)
class LaneLayout:
    """Where a controller's loop keeps its states (the loop's blocks in ``syslist`` order,
    each its ``nstates``, from their declarations ``loops.loop_blocks``).

    ``blocks`` maps every block with states to its slice of the lane state; the plant
    comes first, the controller's blocks fill ``law`` = ``[c0, c1)``.
    """

    controller: str
    n_states: int
    law: slice
    blocks: dict

    @property
    def c0(self) -> int:
        return self.law.start

    @property
    def c1(self) -> int:
        return self.law.stop


@functools.lru_cache(maxsize=None)
def _layout(entry: Controller, settings: Settings) -> LaneLayout:
    declared = loop_blocks(entry, settings, Case("layout"))
    blocks, offset = {}, 0
    for block in declared:
        if block.nstates:
            blocks[block.name] = slice(offset, offset + block.nstates)
            offset += block.nstates
    if blocks.get("plant") != slice(0, N_PLANT):
        raise ValueError(f"loop of {entry.key!r}: the plant must hold the first {N_PLANT} "
                         f"states, got {blocks.get('plant')}")
    shared = {"plant", "reference", "imu", "tracking", "allocation"}
    other = [b.name for b in declared if b.nstates and b.name in shared - {"plant"}]
    if other:
        raise ValueError(f"loop of {entry.key!r}: shared block {other[0]!r} has states")
    # the vehicle blocks (S16) follow the plant, where shared_parameters expects them
    start = N_PLANT
    for name, where in vehicle_offsets(settings).items():
        if blocks.get(name) is None or blocks[name].start != where:
            raise ValueError(f"loop of {entry.key!r}: vehicle block {name!r} must start at "
                             f"state {where}, got {blocks.get(name)}")
        start = blocks[name].stop
    return LaneLayout(entry.key, offset, slice(start, offset), blocks)


def lane_layout(controller: str, settings: Settings) -> LaneLayout:
    """The lane-state layout of ``controller`` under ``settings`` (from its loop's
    declared blocks)."""
    return _layout(registry.get(controller), settings)


@functools.lru_cache(maxsize=None)
def _initialisers(entry: Controller, settings: Settings, case: Case) -> tuple:
    inits = chain_initialisers(entry, settings, case)
    layout = _layout(entry, settings)
    if set(inits) != set(layout.blocks) - {"plant"} - set(VEHICLE_BLOCKS):
        raise ValueError(f"controller {entry.key!r}: blocks with states {sorted(inits)} do "
                         f"not match its loop's {sorted(layout.blocks)}")
    vehicle = [(layout.blocks[b.name], init) for b, init in vehicle_blocks(settings)[0]
               if b.nstates]
    return tuple(vehicle) + tuple((layout.blocks[name], init) for name, init in inits.items())


def initial_loop_state(controller: str, settings: Settings, case: Case,
                       exo_0: np.ndarray) -> np.ndarray:
    """Initial lane state (n,) from the first exogenous sample (S6, S10).

    The same values, in the same order, as ``diagrams.loops.loop_initial_state`` gives the
    python-control loop (the tests check the two engines step for step).
    """
    entry = registry.get(controller)
    layout = _layout(entry, settings)
    x = np.zeros((1, layout.n_states))
    rows = first_sample_rows(settings, case, np.asarray(exo_0, dtype=float).reshape(1, N_EXO))
    _write_initial_states(layout, _initialisers(entry, settings, case), settings, rows,
                          np.zeros(1, np.int64), x, np.zeros(1, np.int64))
    return x[0]


def _write_initial_states(layout: LaneLayout, initialisers: tuple, settings: Settings,
                          rows: dict, row_of: np.ndarray, x: np.ndarray,
                          lanes: np.ndarray) -> None:
    """The initial states of the lanes ``lanes`` of one law and case into their rows of
    ``x``: lane ``lanes[i]`` starts from realisation ``row_of[i]`` of the first samples
    ``rows`` (``loops.first_sample_rows``).

    The plant's part, ``FirstSample`` and ``ConstantState`` initialisers are written for
    all the lanes at once; any other initialiser is called lane by lane with the
    realisation's first samples (``loops.first_samples``' dict).
    """
    x[lanes, 0:N_STATE] = rows["x0"]
    x[lanes, W_HELD:W_HELD_END] = rows["w_hover"]
    x[lanes, HELD.slice("v_wind")] = rows["v_wind0"][row_of]
    x[lanes, HELD.slice("d_ext")] = rows["d_ext0"][row_of]
    samples: dict[int, dict] = {}  # realisation -> its first samples, when a call needs them
    for where, init in initialisers:
        size = where.stop - where.start
        if isinstance(init, (FirstSample, ConstantState)):
            if isinstance(init, ConstantState):
                value = np.asarray(init.value, dtype=float)
            else:
                value = rows[init.name]
                value = (value[init.start:init.stop] if value.ndim == 1
                         else value[row_of, init.start:init.stop])
            if value.shape[-1] != size:
                raise ValueError(f"initialiser {init!r} gives {value.shape[-1]} values for a "
                                 f"block of {size} states")
            x[lanes, where] = value
            continue
        for lane, r in zip(lanes.tolist(), row_of.tolist()):
            if r not in samples:
                samples[r] = {name: value[r] if name in REALISATION_SAMPLES else value.copy()
                              for name, value in rows.items()}
            value = init(samples[r], settings)
            if getattr(value, "shape", None) == (size,):
                x[lane, where] = value  # the common case: already the block's state vector
            else:
                x[lane, where] = np.asarray(value, dtype=float).reshape(size)
