"""The ``fast`` engine: many lanes of the closed loops, compiled with numba (MODEL.md S10).

A lane is one (controller, case, realisation). One control step (MODEL.md S10) is the
diagram of ``diagrams.loops`` compiled: the shared part (sensors, reference and outer
loop, then allocation and plant) calls the very same block kernels as the python-control
blocks, and between them the controller's compiled law step (``registry.Controller``)
turns ``nu`` into the wrench. The lane state is laid out exactly like the python-control
loop's (``loop.syslist`` order, each block's states), so the two engines can be compared
state for state; the layout is derived from the loop's declared blocks
(``loops.loop_blocks``), never kept by hand.

Lanes are grouped by controller and each group is stepped by a kernel specialised for
its law: a small module generated from ``templates.ENGINE_TEMPLATE`` that imports the law step
(numba caches compiled code per source file, and a generated file per law keeps the
on-disk cache valid for every registered law; its text carries a digest of the sources
it compiles, so editing a law or a block recompiles it). Adding a controller needs no
edit here.

``run_lanes`` steps all lanes through the horizon in chunks: wind and noise are streamed
per realisation (common random numbers: every controller's lane of one realisation reads
the same chunk), the S12 metric sums and the rotor-input sums (``metrics.accumulate_step``,
``metrics.accumulate_vehicle_step``) are accumulated while stepping, ``RMS_dw`` is summed
for every pair (reference controller, other controller) of a realisation, and full
trajectories are kept only for the lanes that ask for them. What does not depend on the
lane is done once per step: the reference of the chunk (``reference_chunk``, the same
kernel at the same ``t_k``) is read by every lane. The reference controller's group steps
each chunk first and keeps its lanes' wrench; the other lanes of the realisation add their
``RMS_dw`` terms while they step. The next chunk of wind and noise is drawn, in slices of
the realisations on the engine's threads, while the (nogil) kernels step this one. A chunk
is ``DEFAULT_CHUNK``
steps, shorter when its buffers would exceed ``CHUNK_BYTES`` (``chunk_steps``), so memory
does not grow with lanes x steps. A lane whose state turns
non-finite or leaves the 100 m box is stopped and marked diverged; the others go on.

A law's lanes step in blocks of ``lanes.LANE_BLOCK`` on every vehicle, one vector loop
over the block's lanes (``diagrams.block_engine``) that calls the step functions of
``kernels`` on lane views, the vehicle options compiled in as constants; under rotor
limits the box solve runs lane by lane between two vector loops: the same numbers, bit
for bit. ``run_lanes(..., lane_blocks=False)`` steps lane by lane.

The realistic-vehicle options (``Settings.vehicle``, MODEL.md S16) live in the shared
step, as in ``diagrams.loops``: the IMU (paper or specific force, then its delay line and
the conversion ``a = R f - g e3``), the laws' applied wrench from the rotor-speed
feedback, the allocation (``F^-1 w`` or ``box_allocate``), the command delay line and the
rotors (``rotor_step``, the model's ``rotor_model_step``). Their states follow the
plant's in the lane state (the loop's order); the delay lines are shift registers,
oldest sample first, like ``blocks.vehicle.delay_line``. With every option off the step
runs today's code path, operation for operation.

The package, lowest first: ``layout`` (every slot of a lane, declared once), ``params``
(``Shared``, ``Lanes``), ``kernels`` (the step kernels), ``templates`` (the generated
modules' texts, ``engine``), ``state`` (the lane-state layout, initial states),
``streams`` (lanes, realisations, pairs, chunks), ``batch`` (``run_lanes``), ``single``
(the one-lane API). Every name below is importable from the package itself; a submodule
is imported on first use of one of its names, so the lane blocks and the loops can read
the layout without the batch driver.
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the modules this package's names come from
    from .. import metrics  # noqa: F401
    from . import batch, kernels, layout, params, single, state, streams, templates  # noqa: F401

#: the package's names, by the module that defines them (``_layout``: the lane layout's
#: cached builder, read by the bench)
_NAMES = {
    ".layout": ("SlotTable", "EXOGENOUS", "BODY", "HELD", "SIGNALS", "VEHICLE_SIGNALS",
               "WORK_ARRAYS", "N_EXO", "N_PLANT", "N_REF", "BOX_WORK", "BOX_STATUS",
               "W_HELD", "WIND_HELD", "DEXT_HELD"),
    ".params": ("Shared", "Lanes", "shared_parameters", "vehicle_offsets", "lane_parameters"),
    ".kernels": ("delay_shift", "vehicle_sense", "track", "paper_sense_and_track",
                "sense_and_track", "vehicle_actuate", "fly", "paper_allocate_and_fly",
                "allocate_and_fly", "accumulate_metrics", "accumulate_lane", "divergence_sum",
                "keep_wrench", "record_step", "pair_and_record", "chunk_pair_sums",
                "is_diverged", "finish_step", "reference_chunk"),
    ".templates": ("ENGINE_TEMPLATE", "BLOCK_TEMPLATE", "engine_text", "engine"),
    ".state": ("LaneLayout", "lane_layout", "initial_loop_state", "_layout"),
    ".streams": ("DEFAULT_CHUNK", "CHUNK_BYTES", "DRAW_FLOATS", "Lane", "BatchResult",
                "chunk_steps"),
    ".batch": ("LawGroup", "BlockGroup", "run_lanes", "prepare_lane_blocks",
               "prepare_block_kernels"),
    ".single": ("simulate_fast", "fast_step", "simulate_from"),
    "..metrics": ("N_SUMS", "N_VEHICLE_SUMS"),
}
_MODULE_OF = {name: module for module, names in _NAMES.items() for name in names}

__all__ = [name for names in _NAMES.values() for name in names if not name.startswith("_")]


def __getattr__(name: str):
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value  # looked up once
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_MODULE_OF))
