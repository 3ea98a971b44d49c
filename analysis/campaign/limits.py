"""How large a run may be: memory and lane-step estimates, checked before any work.

``run_campaign``, ``indindo simulate`` and the sweeps refuse a run whose estimated peak
memory is above the limit (default half the physical memory) or whose lane-steps are
above ``MAX_LANE_STEPS``, with one line naming the estimate and the options that set it.
"""

from __future__ import annotations

import math
import numbers
import os
from typing import Sequence

from indindo.blocks.parameters import DEFAULT_SETTINGS, Settings
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS
from indindo.diagrams.metrics import N_SUMS, N_VEHICLE_SUMS
from indindo.diagrams.registry import N_COMMON

__all__ = ["MAX_LANE_STEPS", "SECONDS_PER_LANE_STEP", "campaign_memory", "check_limits",
           "control_memory", "control_run_floats", "default_memory_limit", "fast_memory",
           "physical_memory", "signal_floats", "state_floats"]

#: lane-steps above which a campaign is refused: about 3 h of the fast engine at
#: 1 us per lane-step, about 10 h of the control engine at 3.5 ms per lane-step
MAX_LANE_STEPS = {"fast": 1e10, "control": 1e7}
#: measured order of the cost of one lane-step [s], for the estimate in the message
SECONDS_PER_LANE_STEP = {"fast": 1e-6, "control": 3.5e-3}
_EXO_FLOATS = 15  # exogenous inputs of a step: wind, external wrench, IMU noise
_FLOAT = 8  # bytes
_LANE_OBJECTS = 4096  # Python objects per lane: lane, parameters, metric and table rows
_CONTROL_RUN_OBJECTS = 512 * 1024  # the loop and python-control's response of a control run
_CAMPAIGN_OBJECTS = 1024 * 1024  # the campaign's own tables, summary and bookkeeping


def signal_floats(controllers: Sequence[str] | None = None) -> int:
    """Floats of one recorded step of the largest loop among ``controllers``.

    Every output signal of a loop: the common ones and the law's own (the paper's INDI
    loop has 66, NDI+NDO 63), read off the registry entries (default: every registered
    controller).
    """
    keys = registry.keys() if controllers is None else controllers
    return N_COMMON + max(registry.get(k).n_out for k in keys)


def state_floats(controllers: Sequence[str] | None = None,
                 settings: Settings = DEFAULT_SETTINGS) -> int:
    """States of the largest closed loop among ``controllers`` (default: every registered).

    Read off the fast engine's lane layout (``fast.lane_layout``), which is the loop's
    state block by block (the plant's 33 and the law's blocks: 48 for synchronised INDI).
    """
    from indindo.diagrams.fast import lane_layout  # numba, once a run is sized

    keys = registry.keys() if controllers is None else controllers
    return max(lane_layout(registry.get(k).key, settings).n_states for k in keys)


def _lane_floats(signals: int, states: int) -> int:
    # fast engine, per lane: state and next state, the step's signals and scratch, the
    # plant's work, the box allocation's work and status, the metric sums, the lane's
    # parameters
    return (2 * states + 2 * signals + 5 * 18 + 10 * 6 + 12 + N_SUMS + N_VEHICLE_SUMS
            + 23)


def physical_memory() -> int | None:
    """Physical memory of the machine [bytes], or None when the system does not say."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return None


def default_memory_limit() -> int:
    """Half the physical memory (8 GB when it is unknown) [bytes]."""
    total = physical_memory()
    return total // 2 if total else 8 * 10**9


def fast_memory(n_steps: int, n_lanes: int, n_sources: int, n_recorded: int,
                record_every: int = 1, *,
                controllers: Sequence[str] = PAPER_CONTROLLERS,
                settings: Settings = DEFAULT_SETTINGS) -> int:
    """Bytes ``run_lanes`` allocates: per-lane state, streamed chunks, trajectories.

    A recorded lane holds its step buffer (every signal, every ``record_every``-th step)
    and the copy handed out as a ``Run``; wind and noise are streamed in chunks
    (``fast.chunk_steps``: at most ``fast.DEFAULT_CHUNK`` steps, shorter when the chunk
    buffers would exceed ``fast.CHUNK_BYTES``), so they grow neither with the horizon nor
    beyond that bound: two chunks of wind and noise per realisation (the next one is drawn
    while the lanes step), the wrench of every lane of an ``RMS_dw`` pair (at most every
    lane), the reference trajectory and the draws of one realisation. The signals and
    states per lane are those of the largest loop among ``controllers``.
    """
    from indindo.diagrams.fast import DRAW_FLOATS, chunk_steps

    signals = signal_floats(controllers)
    chunk = chunk_steps(n_sources, n_lanes, n_steps)  # every lane in a pair, at most
    states = state_floats(controllers, settings)
    per_lane = _lane_floats(signals, states) * _FLOAT
    per_source = chunk * 2 * _EXO_FLOATS * _FLOAT
    per_chunk = chunk * (24 + DRAW_FLOATS) * _FLOAT
    n_records = -(-n_steps // record_every)
    per_record = n_records * (2 * signals + 1) * _FLOAT
    per_lane += chunk * 6 * _FLOAT  # its wrench of the chunk
    return int(n_lanes * (per_lane + _LANE_OBJECTS) + n_sources * per_source + per_chunk
               + n_recorded * per_record)


def control_run_floats(controllers: Sequence[str] = PAPER_CONTROLLERS,
                       settings: Settings = DEFAULT_SETTINGS) -> int:
    """Floats per step a finished ``simulate_control`` run holds (largest loop).

    Its signals by name plus python-control's response (outputs, states, inputs, time).
    """
    return (2 * signal_floats(controllers) + state_floats(controllers, settings)
            + _EXO_FLOATS + 1)


def control_memory(n_steps: int, controllers: Sequence[str] = PAPER_CONTROLLERS,
                   settings: Settings = DEFAULT_SETTINGS) -> int:
    """Peak bytes of one ``simulate_control`` run of the largest loop, its result included.

    On top of the finished run: the exogenous streams and input rows (30 floats a step)
    and two more copies of the outputs while they are stitched and split by name; and
    the loop's own objects.
    """
    return int(n_steps * (control_run_floats(controllers, settings)
                          + 2 * signal_floats(controllers) + 30) * _FLOAT
               + _CONTROL_RUN_OBJECTS)


def campaign_memory(n_steps: int, n_realisations: int, n_recorded: int, *,
                    engine: str = "fast", record_every: int = 1,
                    controllers: Sequence[str] = PAPER_CONTROLLERS,
                    settings: Settings = DEFAULT_SETTINGS) -> int:
    """Estimated peak bytes of ``run_campaign`` with ``n_realisations`` in all cases.

    Every realisation runs every one of ``controllers`` (a lane each); ``n_recorded``
    counts the recorded lanes; ``settings`` decide the loops' states.
    """
    n_lanes = len(controllers) * n_realisations
    if engine == "fast":
        return fast_memory(n_steps, n_lanes, n_realisations, n_recorded, record_every,
                           controllers=controllers, settings=settings) + _CAMPAIGN_OBJECTS
    # one run at a time; every lane's wrench is kept for RMS_dw, recorded runs whole
    run_floats = control_run_floats(controllers, settings)
    return int(control_memory(n_steps, controllers, settings)
               + n_lanes * (n_steps * 6 * _FLOAT + _LANE_OBJECTS)
               + n_recorded * (n_steps * run_floats * _FLOAT + _CONTROL_RUN_OBJECTS))


def _gb(n_bytes: float) -> str:
    return f"{n_bytes / 1e9:.3g} GB"


def check_limits(need_bytes: int, n_lanes: int, n_steps: int, *, engine: str = "fast",
                 max_memory: float | None = None, max_lane_steps: float | None = None,
                 what: str = "the run", options: str = "--duration") -> None:
    """Refuse, before any work, a run whose memory or lane-steps are above the limits.

    Raises
    ------
    ValueError
        One line with the estimate, the limit and the options that set them.
    """
    limit = default_memory_limit() if max_memory is None else max_memory
    if not (isinstance(limit, numbers.Real) and math.isfinite(limit) and limit > 0):
        raise ValueError(f"max_memory must be a positive number of bytes, got {max_memory!r}")
    bound = MAX_LANE_STEPS[engine] if max_lane_steps is None else max_lane_steps
    if not (isinstance(bound, numbers.Real) and bound > 0):
        raise ValueError(f"max_lane_steps must be positive, got {max_lane_steps!r}")
    size = f"{n_lanes} runs x {n_steps} steps"
    if need_bytes > limit:
        raise ValueError(
            f"{options}: {what} needs about {_gb(need_bytes)} of memory for {size} "
            f"(engine {engine}), above the limit of {_gb(limit)} (--max-memory-gb; default "
            f"half the physical memory)")
    lane_steps = n_lanes * n_steps
    if lane_steps > bound:
        hours = lane_steps * SECONDS_PER_LANE_STEP[engine] / 3600
        raise ValueError(
            f"{options}: {what} is {lane_steps:.3g} lane-steps ({size}, engine {engine}, "
            f"about {hours:.3g} h), above the bound of {bound:.3g} lane-steps "
            f"(--max-lane-steps)")
