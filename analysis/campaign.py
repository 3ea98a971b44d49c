"""The Monte Carlo campaign (MODEL.md S11, S12, S14) and the ``indindo campaign`` command.

Each case runs ``n_realisations`` realisations (1 when deterministic), each with every
chosen controller of the registry (``diagrams.registry``; default the paper's pair) on the
same wind and noise (common random numbers, seeded per (seed, case index, realisation)).
``metrics.csv`` has one row per (case, controller, rep); ``summary.csv`` the mean over
realisations per (case, controller).

Two wrench differences are tabulated. ``rms_dw`` keeps its S12 meaning, RMS(w_INDI -
w_NDO) of the realisation, on the rows of those two controllers (NaN on the others, and
when the pair is not both in the run). ``rms_dw_vs_<reference>`` is RMS(w_X - w_ref) on
controller X's row against the reference controller of the run (0 on the reference's row).

Then what the rotors were asked for (``diagrams.metrics.VEHICLE_METRICS``, MODEL.md S16):
the fractions of steps whose demanded input ``F^-1 w`` has a negative component or leaves
the box of the rotor limits in force (the reference box ``RotorLimits()`` when they are
off), the fraction with an applied input on a bound (NaN without limits), the peak demand
over ``u_max``, whether the run ever asked beyond the box, and the peak and steady-state
force and torque of the commanded wrench. Saturation is not divergence.
"""

from __future__ import annotations

import argparse
import functools
import math
import numbers
import os
import sys
import time
from dataclasses import dataclass, field, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES, Case, Settings
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS
from indindo.diagrams.loops import make_loop
from indindo.diagrams.metrics import (METRICS, N_SUMS, N_VEHICLE_SUMS, VEHICLE_METRICS,
                                      rms_wrench_difference, rotor_box, run_metrics,
                                      steady_state_index, vehicle_run_metrics)
from indindo.diagrams.registry import N_COMMON
from indindo.diagrams.simulate import Run, simulate_control

from .outputs import (MANIFEST_NAME, git_commit, git_tree_clean, json_safe,
                      package_versions, write_tables_with_manifest)

#: the pair whose wrench difference is the S12 ``rms_dw``
PAPER_PAIR = ("indi", "ndi_ndo")
DEFAULT_REFERENCE = "indi"
#: the S14 value columns (before the one against the reference)
PAPER_VALUE_COLUMNS = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", "rms_dw")


def reference_column(reference: str = DEFAULT_REFERENCE) -> str:
    """``rms_dw_vs_<reference>``: RMS(w_X - w_reference) on controller X's row."""
    return f"rms_dw_vs_{reference}"


def value_columns(reference: str = DEFAULT_REFERENCE) -> tuple[str, ...]:
    """The numeric columns summarised per (case, controller): the S14 ones, the
    reference's, then the rotor-input ones (``VEHICLE_METRICS``)."""
    return PAPER_VALUE_COLUMNS + (reference_column(reference),) + VEHICLE_METRICS


def metric_columns(reference: str = DEFAULT_REFERENCE) -> tuple[str, ...]:
    """Columns of ``metrics.csv``: the S14 ones, the reference's, the rotor-input ones,
    the divergence time."""
    return ("case", "controller", "rep") + value_columns(reference) + ("diverged",
                                                                       "diverged_at")


def summary_columns(reference: str = DEFAULT_REFERENCE) -> tuple[str, ...]:
    """Columns of ``summary.csv``: means, counts, then the standard deviations."""
    values = value_columns(reference)
    return (("case", "controller") + values + ("n_reps", "n_diverged")
            + tuple(f"{c}_std" for c in values))


#: the columns of the default run (reference INDI)
METRIC_COLUMNS = metric_columns()
VALUE_COLUMNS = value_columns()
SUMMARY_COLUMNS = summary_columns()
#: the columns of the two tables that are not numbers
TEXT_COLUMNS = ("case", "controller")


@dataclass(frozen=True)
class CampaignCase:
    """A case with its index for the random streams (its row in Table IV or file position)."""

    case: Case
    index: int


@dataclass
class CampaignResult:
    """Rows of ``metrics.csv`` and ``summary.csv`` plus the recorded runs."""

    rows: list[dict]
    summary: list[dict]
    runs: dict[tuple[str, str], Run] = field(default_factory=dict)  # (case, controller)
    settings: Settings = DEFAULT_SETTINGS
    seed: int = 0
    engine: str = "fast"
    wall_time: float = 0.0
    n_lanes: int = 0
    #: seed actually used per case (a scenario file's own ``seed`` wins over ``seed``)
    case_seeds: dict[str, int] = field(default_factory=dict)
    #: realisations run per case
    case_reps: dict[str, int] = field(default_factory=dict)
    #: why some numbers are empty (e.g. no steady-state window), one sentence each
    notes: list[str] = field(default_factory=list)
    cases: list[Case] = field(default_factory=list)
    started: str = ""   # ISO 8601 UTC
    finished: str = ""
    #: the controllers run, in the order given (the order of the rows)
    controllers: tuple[str, ...] = PAPER_CONTROLLERS
    #: the controller ``rms_dw_vs_<reference>`` compares every other one with
    reference: str = DEFAULT_REFERENCE

    def summary_for(self, case: str, controller: str) -> dict:
        for row in self.summary:
            if row["case"] == case and row["controller"] == controller:
                return row
        raise KeyError(f"no summary row for case {case!r}, controller {controller!r}")


def paper_cases(names: Sequence[str] | None = None) -> list[CampaignCase]:
    """The paper's cases (Table IV), optionally a subset by name, with their row indices."""
    if not names:
        return [CampaignCase(c, i) for i, c in enumerate(PAPER_CASES)]
    out = []
    index = {c.name: i for i, c in enumerate(PAPER_CASES)}
    for name in names:
        if name not in CASES:
            raise ValueError(f"--cases: unknown case {name!r}; known: {', '.join(CASES)}")
        out.append(CampaignCase(CASES[name], index[name]))
    return out


def realisations(case: Case, reps: int | None) -> int:
    """Realisations of a case: 1 when deterministic (S11), else ``reps`` or its own."""
    if reps is not None and (int(reps) != reps or reps < 1):
        raise ValueError(f"reps must be an integer >= 1, got {reps!r}")
    if case.is_deterministic:
        return 1
    return int(reps) if reps is not None else case.n_realisations


class Progress:
    """A progress bar with elapsed time and ETA on stderr."""

    def __init__(self, label: str, stream=None, width: int = 30):
        self.label, self.stream, self.width = label, stream or sys.stderr, width
        self.start = time.perf_counter()
        self._last_decile = -1

    def __call__(self, done: int, total: int) -> None:
        frac = done / total if total else 1.0
        elapsed = time.perf_counter() - self.start
        eta = elapsed / frac - elapsed if frac > 0 else float("nan")
        bar = "#" * int(frac * self.width)
        line = (f"{self.label} [{bar:<{self.width}}] {100 * frac:5.1f}%  "
                f"{elapsed:6.1f} s elapsed, ETA {eta:6.1f} s")
        if self.stream.isatty():
            self.stream.write("\r" + line + ("\n" if done >= total else ""))
        elif int(frac * 10) > self._last_decile:  # a log file gets one line per 10 %
            self._last_decile = int(frac * 10)
            self.stream.write(line + "\n")
        self.stream.flush()


def _utc_now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def check_horizon(settings: Settings) -> int:
    """The horizon in steps; a horizon shorter than one sample is an error.

    Raises
    ------
    ValueError
        ``duration: 1e-09 s is shorter than one sample (sample_time = 0.0001 s)``.
    """
    n_steps = settings.n_steps
    if n_steps < 1:
        raise ValueError(f"duration: {settings.duration!r} s is shorter than one sample "
                         f"(sample_time = {settings.sample_time!r} s)")
    return n_steps


def steady_state_note(settings: Settings) -> str | None:
    """Why the steady-state metrics are empty, or None when their window has samples."""
    n_steps = check_horizon(settings)
    if n_steps > steady_state_index(settings.steady_state_start, settings.sample_time):
        return None
    return (f"rms_p_ss and rms_R_ss are NaN (force_ss and torque_ss too): the horizon "
            f"T = {settings.duration!r} s ends "
            f"before the steady-state window starts (t_ss = {settings.steady_state_start!r} s)")


def check_controllers(controllers: str | Sequence[str],
                      reference: str = DEFAULT_REFERENCE) -> tuple[str, ...]:
    """The chosen controllers as a tuple of registered keys, the reference among them.

    ``controllers`` is a sequence of keys or ``"a,b,..."`` (``registry.parse_controllers``).

    Raises
    ------
    ValueError
        An unknown or repeated key (naming it and the known ones), or a reference that
        is not among the controllers.
    """
    if isinstance(controllers, str):
        chosen = registry.parse_controllers(controllers)
    else:
        chosen = registry.parse_controllers(",".join(map(str, controllers)))
    registry.get(reference)
    if reference not in chosen:
        raise ValueError(f"reference: {reference!r} is not among the controllers "
                         f"{','.join(chosen)}")
    return chosen


def _reference_row(diverged: bool) -> float:
    # the reference against itself: 0 when it completed, NaN (no wrench) when it diverged
    return math.nan if diverged else 0.0


def run_campaign(cases: Sequence[CampaignCase], settings: Settings = DEFAULT_SETTINGS, *,
                 controllers: str | Sequence[str] = PAPER_CONTROLLERS,
                 reference: str = DEFAULT_REFERENCE,
                 reps: int | None = None, seed: int = 0, engine: str = "fast",
                 record: Sequence[str] | bool = False, record_every: int = 10,
                 progress: Callable[[int, int], None] | None = None,
                 max_memory: float | None = None,
                 max_lane_steps: float | None = None) -> CampaignResult:
    """Run every realisation of every case with every chosen controller.

    Parameters
    ----------
    cases : cases with their stream indices (``paper_cases()`` or a scenario file's).
    settings : shared model settings (horizon, options, gains, ...).
    controllers : registered keys (or ``"a,b,..."``), in the order of the rows; every
        controller of a realisation sees the same wind and noise.
    reference : the controller of ``rms_dw_vs_<reference>`` (one of ``controllers``).
    reps : realisations per stochastic case (default: each case's ``reps``).
    seed : campaign seed; a case's own ``seed`` overrides it.
    engine : "fast" (numba lanes) or "control" (python-control, slow reference).
    record : case names (or True for all) whose realisation 0 is kept as a trajectory.
    record_every : keep every m-th step of recorded trajectories (fast engine).
    progress : ``progress(done, total)`` callback.
    max_memory : refuse to start when the estimated memory [bytes] is above this
        (default ``default_memory_limit()``, half the physical memory).
    max_lane_steps : refuse to start above this many lane-steps (default
        ``MAX_LANE_STEPS[engine]``).

    Raises
    ------
    ValueError
        Bad input, or a run too large for the limits, before any work starts.
    """
    if engine not in ("fast", "control"):
        raise ValueError(f"engine must be 'fast' or 'control', got {engine!r}")
    controllers = check_controllers(controllers, reference)
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if isinstance(record_every, bool) or int(record_every) != record_every or record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    names = [cc.case.name for cc in cases]
    if len(set(names)) != len(names):
        raise ValueError(f"case names must be unique, got {names}")
    n_steps = check_horizon(settings)
    want = set(names) if record is True else set(record or ())
    case_reps = {cc.case.name: realisations(cc.case, reps) for cc in cases}
    case_seeds = {cc.case.name: int(cc.case.seed if cc.case.seed is not None else seed)
                  for cc in cases}
    # the limits are checked on counts, before the plan of every lane is built
    n_real = sum(case_reps.values())
    n_recorded = len(controllers) * sum(1 for name in names if name in want)
    need = campaign_memory(n_steps, n_real, n_recorded, engine=engine,
                           record_every=record_every, controllers=controllers,
                           settings=settings)
    check_limits(need, len(controllers) * n_real, n_steps, engine=engine,
                 max_memory=max_memory, max_lane_steps=max_lane_steps,
                 what="the campaign", options="--reps, reps or --duration")
    note = steady_state_note(settings)
    started = _utc_now()
    t0 = time.perf_counter()
    plan = []  # (case, rep, seed, controller)
    for cc in cases:
        for r in range(case_reps[cc.case.name]):
            for controller in controllers:
                plan.append((cc, r, case_seeds[cc.case.name], controller))

    per_lane: list[tuple[dict, float | None]] = []
    paper_dw: dict[tuple[str, int], float] = {}  # (case, rep) -> RMS(w_indi - w_ndi_ndo)
    vs_reference: dict[tuple[str, int, str], float] = {}  # (case, rep, controller)
    runs: dict[tuple[str, str], Run] = {}
    has_pair = all(c in controllers for c in PAPER_PAIR)
    if engine == "fast":
        from indindo.diagrams.fast import Lane, run_lanes  # numba compile only when used

        lanes = [Lane(ctrl, cc.case, cc.index, r, s, record=(r == 0 and cc.case.name in want))
                 for cc, r, s, ctrl in plan]
        res = run_lanes(lanes, settings, record_every=record_every, progress=progress,
                        reference=reference)
        per_lane = list(zip(res.metrics, res.diverged_at))
        for (a, b), value in res.pair_rms_dw.items():
            la, lb = lanes[a], lanes[b]
            vs_reference[(lb.case.name, lb.rep, lb.controller)] = value
            if {la.controller, lb.controller} == set(PAPER_PAIR):
                paper_dw[(la.case.name, la.rep)] = value  # |a - b|^2 is symmetric, bitwise
        if has_pair and reference not in PAPER_PAIR:
            # the engine sums differences against one reference: the paper's pair again,
            # on the same streams (the same numbers), for its own rms_dw
            pair_lanes = [replace(ln, record=False) for ln in lanes if ln.controller in PAPER_PAIR]
            again = run_lanes(pair_lanes, settings, reference=PAPER_PAIR[0])
            for (a, _b), value in again.pair_rms_dw.items():
                paper_dw[(pair_lanes[a].case.name, pair_lanes[a].rep)] = value
        for i, run in res.runs.items():
            runs[(lanes[i].case.name, lanes[i].controller)] = run
    else:
        wrenches: dict[tuple[str, int, str], np.ndarray | None] = {}
        box = rotor_box(settings)
        for j, (cc, r, s, ctrl) in enumerate(plan):
            run = simulate_control(ctrl, cc.case, settings, seed=s, case_index=cc.index, rep=r)
            m = run_metrics(run["e_p"], run["e_R"], run["w"], sample_time=settings.sample_time,
                            steady_state_start=settings.steady_state_start)
            m.update(vehicle_run_metrics(run["w"], run["u"], box,
                                         sample_time=settings.sample_time,
                                         steady_state_start=settings.steady_state_start))
            if run.diverged_at is not None:
                m = {k: math.nan for k in m}
            per_lane.append((m, run.diverged_at))
            wrenches[(cc.case.name, r, ctrl)] = None if run.diverged_at is not None else run["w"]
            if r == 0 and cc.case.name in want:
                runs[(cc.case.name, ctrl)] = run
            if progress is not None:
                progress(j + 1, len(plan))

        def difference(w_a, w_b) -> float:
            return math.nan if w_a is None or w_b is None else rms_wrench_difference(w_a, w_b)

        for (name, r, ctrl), w in wrenches.items():
            w_ref = wrenches[(name, r, reference)]
            if ctrl != reference:
                vs_reference[(name, r, ctrl)] = difference(w_ref, w)
            if has_pair and ctrl == PAPER_PAIR[0]:
                paper_dw[(name, r)] = difference(w, wrenches[(name, r, PAPER_PAIR[1])])

    ref_col = reference_column(reference)
    rows = []
    for (cc, r, _s, ctrl), (m, t_div) in zip(plan, per_lane):
        row = {"case": cc.case.name, "controller": ctrl, "rep": r}
        row.update({k: float(m[k]) for k in METRICS})
        row["rms_dw"] = (float(paper_dw.get((cc.case.name, r), math.nan))
                         if ctrl in PAPER_PAIR else math.nan)
        row[ref_col] = (_reference_row(t_div is not None) if ctrl == reference
                        else float(vs_reference.get((cc.case.name, r, ctrl), math.nan)))
        row.update({k: float(m[k]) for k in VEHICLE_METRICS})
        row["diverged"] = t_div is not None
        row["diverged_at"] = math.nan if t_div is None else float(t_div)
        rows.append(row)
    return CampaignResult(rows, summarise(rows, reference), runs, settings, seed, engine,
                          time.perf_counter() - t0, len(plan), case_seeds, case_reps,
                          [note] if note else [], [cc.case for cc in cases], started,
                          _utc_now(), controllers, reference)


# ----------------------------------------------------------------- limits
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


@functools.lru_cache(maxsize=None)
def _loop_states(entry: registry.Controller, settings: Settings) -> int:
    return int(make_loop(entry.key, settings, Case("layout")).nstates)


def state_floats(controllers: Sequence[str] | None = None,
                 settings: Settings = DEFAULT_SETTINGS) -> int:
    """States of the largest closed loop among ``controllers`` (default: every registered).

    Read off the python-control loops (the plant's 33 and the law's blocks: 48 for
    synchronised INDI); the fast engine lays its lanes out the same way.
    """
    keys = registry.keys() if controllers is None else controllers
    return max(_loop_states(registry.get(k), settings) for k in keys)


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
    lane), the reference trajectory and the draws of one realisation. The signals and states per lane are those of the largest
    loop among ``controllers``.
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


def add_limit_arguments(parser: argparse.ArgumentParser) -> None:
    """``--max-memory-gb`` and ``--max-lane-steps``."""
    parser.add_argument("--max-memory-gb", type=float, default=None,
                        help="refuse to start when the estimated memory is above this many GB "
                             "(default: half the physical memory)")
    parser.add_argument("--max-lane-steps", type=float, default=None,
                        help="refuse to start above this many lane-steps (runs x steps; "
                             "default 1e10 with the fast engine, 1e7 with the control engine)")


def limits_from_args(args: argparse.Namespace) -> dict:
    """``max_memory`` [bytes] and ``max_lane_steps`` for ``run_campaign`` from the options."""
    gb = getattr(args, "max_memory_gb", None)
    if gb is not None and not (math.isfinite(gb) and gb > 0):
        raise ValueError(f"--max-memory-gb must be a positive number, got {gb!r}")
    steps = getattr(args, "max_lane_steps", None)
    if steps is not None and not (math.isfinite(steps) and steps > 0):
        raise ValueError(f"--max-lane-steps must be a positive number, got {steps!r}")
    return {"max_memory": None if gb is None else gb * 1e9, "max_lane_steps": steps}


def row_reference(rows: Sequence[dict]) -> str | None:
    """The reference of rows that carry an ``rms_dw_vs_<reference>`` column, else None."""
    prefix = reference_column("")
    for key in (rows[0] if rows else {}):
        if key.startswith(prefix) and not key.endswith("_std"):
            return key[len(prefix):]
    return None


def summarise(rows: Sequence[dict], reference: str | None = None) -> list[dict]:
    """Mean (and standard deviation) over realisations per (case, controller) (S14).

    Diverged runs have NaN metrics; the means are over the runs that completed, and
    ``n_diverged`` counts the others, so a divergence is never hidden. Groups come in
    the order of their first row (cases in run order, controllers in the run's order).
    ``reference`` names the ``rms_dw_vs_<reference>`` column (default: the one the rows
    carry, if any).
    """
    reference = row_reference(rows) if reference is None else reference
    columns = PAPER_VALUE_COLUMNS if reference is None else value_columns(reference)
    if rows and not all(c in rows[0] for c in VEHICLE_METRICS):
        # rows of a table written before the rotor-input columns existed
        columns = tuple(c for c in columns if c not in VEHICLE_METRICS)
    groups: dict[tuple[str, str], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["case"], row["controller"]), []).append(row)
    out = []
    for (case, ctrl), group in groups.items():
        s = {"case": case, "controller": ctrl}
        for col in columns:
            vals = np.array([g[col] for g in group], dtype=float)
            ok = vals[np.isfinite(vals)]
            s[col] = float(ok.mean()) if ok.size else math.nan
            s[f"{col}_std"] = float(ok.std(ddof=1)) if ok.size > 1 else 0.0 if ok.size else math.nan
        s["n_reps"] = len(group)
        s["n_diverged"] = sum(1 for g in group if g["diverged"])
        out.append(s)
    return out


def write_tables(result: CampaignResult, out: Path, *,
                 manifest: dict | None = None) -> tuple[Path, Path]:
    """``metrics.csv`` and ``summary.csv`` (S14) in ``out``, then ``manifest.json``.

    An existing manifest is removed first, both tables are written to temporary names and
    renamed into place, and the manifest (when given) comes last: a folder whose
    manifest says ``complete`` holds the tables it describes, never a shortened one.
    """
    metrics_path, summary_path = write_tables_with_manifest(out, {
        "metrics.csv": (result.rows, metric_columns(result.reference)),
        "summary.csv": (result.summary, summary_columns(result.reference))},
        manifest=manifest)
    return metrics_path, summary_path


def campaign_manifest(result: CampaignResult) -> dict:
    """What ``manifest.json`` says about a campaign: inputs, versions, times, notes."""
    return {
        "tables": ["metrics.csv", "summary.csv"],
        "engine": result.engine,
        "controllers": list(result.controllers),
        "reference": result.reference,
        "seed": result.seed,
        "case_seeds": dict(result.case_seeds),
        "reps_per_case": dict(result.case_reps),
        "n_runs": result.n_lanes,
        "n_steps": result.settings.n_steps,
        "settings": json_safe(result.settings),
        "cases": [json_safe(c) for c in result.cases],
        "versions": package_versions(),
        "git_commit": git_commit(),
        "git_tree_clean": git_tree_clean(),
        "started": result.started,
        "finished": result.finished,
        "wall_time_s": result.wall_time,
        "notes": list(result.notes),
        "complete": True,
    }


def format_summary(summary: Sequence[dict], notes: Sequence[str] = ()) -> str:
    """The summary as a fixed-width text table, with a ``note:`` line per note.

    ``rms_dw`` is the paper pair's; the last column, when the rows carry it, is each
    controller's difference from the reference (``vs <reference>``).
    """
    reference = row_reference(summary)
    vs = f"{'vs ' + reference:>11}" if reference is not None else ""
    head = (f"{'case':<16} {'controller':<8} {'reps':>4} {'div':>3} {'rms_p [m]':>11} "
            f"{'rms_R':>11} {'rms_p_ss':>11} {'rms_R_ss':>11} {'energy':>11} {'rms_dw':>11}"
            + (f" {vs}" if vs else ""))
    lines = [head, "-" * len(head)]
    for s in summary:
        line = (f"{s['case']:<16} {s['controller']:<8} {s['n_reps']:>4} "
                f"{s['n_diverged']:>3} {s['rms_p']:>11.4e} {s['rms_R']:>11.4e} "
                f"{s['rms_p_ss']:>11.4e} {s['rms_R_ss']:>11.4e} {s['energy']:>11.5g} "
                f"{s['rms_dw']:>11.4e}")
        if reference is not None:
            line += f" {s[reference_column(reference)]:>11.4e}"
        lines.append(line)
    lines += [f"note: {note}" for note in notes]
    return "\n".join(lines)


def seeds_line(case_seeds: dict[str, int]) -> str:
    """``seed 0`` when every case used the same seed, else the seed of each case."""
    seeds = set(case_seeds.values())
    if len(seeds) == 1:
        return f"seed {seeds.pop()}"
    return "seeds " + ", ".join(f"{name} {s}" for name, s in case_seeds.items())


# -------------------------------------------------------------------- the CLI
def add_controller_arguments(parser: argparse.ArgumentParser) -> None:
    """``--controllers`` and ``--reference`` (``campaign``, ``simulate``, ``report``)."""
    # default None: a command line rebuilt from the options names only what was chosen
    parser.add_argument("--controllers", default=None,
                        help="comma-separated registered controllers (default "
                             f"{','.join(PAPER_CONTROLLERS)}; `indindo controllers` lists them)")
    parser.add_argument("--reference", default=None,
                        help="controller every other one is compared with, rms_dw_vs_<reference> "
                             f"(default {DEFAULT_REFERENCE} when chosen, else the first of "
                             "--controllers)")


def controllers_from_args(args: argparse.Namespace) -> tuple[tuple[str, ...], str]:
    """``(controllers, reference)`` from ``--controllers`` / ``--reference``.

    Raises
    ------
    ValueError
        ``--controllers: unknown controller 'x'; known: indi, ...`` and the like, one line.
    """
    text = getattr(args, "controllers", None)
    text = ",".join(PAPER_CONTROLLERS) if text is None else text
    try:
        chosen = registry.parse_controllers(text if isinstance(text, str) else ",".join(text))
    except ValueError as exc:
        raise ValueError(f"--controllers: {exc}") from None
    reference = getattr(args, "reference", None)
    if reference is None:
        reference = DEFAULT_REFERENCE if DEFAULT_REFERENCE in chosen else chosen[0]
    try:
        registry.get(reference)
    except ValueError as exc:
        raise ValueError(f"--reference: {exc}") from None
    if reference not in chosen:
        raise ValueError(f"--reference: {reference!r} is not among --controllers "
                         f"{','.join(chosen)}")
    return chosen, reference


#: ``--vehicle`` presets (``Settings.with_vehicle``)
VEHICLE_CHOICES = ("paper", "realistic")


def add_vehicle_arguments(parser: argparse.ArgumentParser) -> None:
    """``--vehicle`` and the options that change one part of it (MODEL.md S16).

    Each part option enables its part on top of the preset (``--rotor-tau 0.05`` turns the
    rotor dynamics on, with the default feedback unless ``--rotor-feedback`` says).
    """
    from indindo.blocks.vehicle import ROTOR_FEEDBACKS

    group = parser.add_argument_group("vehicle (MODEL.md S16)")
    group.add_argument("--vehicle", choices=VEHICLE_CHOICES, default=None,
                       help="paper: every option off, the paper's model (default); realistic: "
                            "rotor limits at thrust-to-weight 2.5, rotor lag with measured "
                            "speed, specific-force IMU, one sample of latency on both paths")
    group.add_argument("--thrust-to-weight", type=float, default=None, metavar="TW",
                       help="rotor limits on, u_max from this thrust-to-weight ratio (> 1)")
    group.add_argument("--rotor-tau", type=float, default=None, metavar="S",
                       help="rotor dynamics on, with this time constant tau_m [s]")
    group.add_argument("--rotor-feedback", choices=ROTOR_FEEDBACKS, default=None,
                       help="rotor dynamics on, the laws' rotor-speed feedback")
    group.add_argument("--imu-latency", type=int, default=None, metavar="N",
                       help="delay of the IMU path [samples]")
    group.add_argument("--command-latency", type=int, default=None, metavar="N",
                       help="delay of the command path [samples]")
    group.add_argument("--specific-force", action="store_true", default=None,
                       help="the accelerometer reads the body-frame specific force")


def vehicle_from_args(args: argparse.Namespace, settings: Settings) -> Settings:
    """``settings`` with the vehicle of ``--vehicle`` and the part options.

    Options absent from ``args`` (a command without them) leave ``settings`` as it is.

    Raises
    ------
    ValueError
        One line naming the option and its value, e.g. ``--thrust-to-weight: ...``.
    """
    from indindo.blocks.vehicle import RotorDynamics, RotorLimits

    preset = getattr(args, "vehicle", None)
    if preset is not None:
        settings = settings.with_vehicle(preset)
    vehicle = settings.vehicle
    changes: dict = {}

    def part(option: str, build):
        try:
            return build()
        except ValueError as exc:
            raise ValueError(f"{option}: {exc}") from None

    tw = getattr(args, "thrust_to_weight", None)
    if tw is not None:
        changes["rotor_limits"] = part("--thrust-to-weight", lambda: replace(
            vehicle.rotor_limits or RotorLimits(), thrust_to_weight=tw, u_max=None))
    tau = getattr(args, "rotor_tau", None)
    feedback = getattr(args, "rotor_feedback", None)
    if tau is not None or feedback is not None:
        dynamics = vehicle.rotor_dynamics or RotorDynamics()
        if tau is not None:
            dynamics = part("--rotor-tau", lambda: replace(dynamics, time_constant=tau))
        if feedback is not None:
            dynamics = part("--rotor-feedback", lambda: replace(dynamics, feedback=feedback))
        changes["rotor_dynamics"] = dynamics
    latency = vehicle.latency
    for option, name, field_name in (("--imu-latency", "imu_latency", "imu_samples"),
                                     ("--command-latency", "command_latency",
                                      "command_samples")):
        value = getattr(args, name, None)
        if value is not None:
            latency = part(option, lambda: replace(latency, **{field_name: value}))
            changes["latency"] = latency
    if getattr(args, "specific_force", None):
        changes["specific_force"] = True
    if not changes:
        return settings
    return part("--vehicle", lambda: settings.with_vehicle(replace(vehicle, **changes)))


def add_campaign_arguments(parser: argparse.ArgumentParser) -> None:
    """Options shared by ``campaign`` and ``report`` (``--controllers`` and the vehicle's
    among them)."""
    add_controller_arguments(parser)
    add_vehicle_arguments(parser)
    parser.add_argument("--cases", help="comma-separated paper case names (default: all six)")
    parser.add_argument("--scenarios", type=Path, help="a TOML scenario file (MODEL.md S13)")
    parser.add_argument("--reps", type=int, help="realisations per stochastic case (default 20)")
    parser.add_argument("--duration", type=float, help="horizon T [s] (default 10)")
    parser.add_argument("--seed", type=int, default=0,
                        help="campaign seed (default 0); a scenario file's own seed wins")
    parser.add_argument("--engine", choices=("fast", "control"), default="fast",
                        help="fast: numba lanes (default); control: python-control's "
                             "input_output_response, the slow reference")
    parser.add_argument("--no-sync", action="store_true",
                        help="INDI with w_f = w_k-1 (MODEL.md S8 option synchronize = false)")


def configure(parser: argparse.ArgumentParser) -> None:
    add_campaign_arguments(parser)
    add_limit_arguments(parser)
    parser.add_argument("--out", type=Path, default=Path("out/campaign"),
                        help="folder for metrics.csv, summary.csv and manifest.json "
                             "(default out/campaign)")


def cases_and_settings(args: argparse.Namespace) -> tuple[list[CampaignCase], Settings]:
    """Resolve ``--cases`` / ``--scenarios`` / ``--duration`` / ``--no-sync`` and the
    vehicle options (``vehicle_from_args``)."""
    if args.scenarios and args.cases:
        raise ValueError("give either --cases or --scenarios, not both")
    if args.scenarios:
        from .scenarios import load_scenarios
        cases = [CampaignCase(c, i) for i, c in enumerate(load_scenarios(args.scenarios))]
    else:
        names = [n.strip() for n in args.cases.split(",") if n.strip()] if args.cases else None
        cases = paper_cases(names)
    settings = DEFAULT_SETTINGS
    if args.duration is not None:
        settings = replace(settings, duration=args.duration)
    if args.no_sync:
        settings = settings.with_options(synchronize=False)
    settings = vehicle_from_args(args, settings)
    check_horizon(settings)
    return cases, settings


def run(args: argparse.Namespace) -> int:
    controllers, reference = controllers_from_args(args)  # before the cases are resolved
    cases, settings = cases_and_settings(args)
    limits = limits_from_args(args)
    note = steady_state_note(settings)
    if note:
        print(f"note: {note}", file=sys.stderr)
    result = run_campaign(cases, settings, controllers=controllers, reference=reference,
                          reps=args.reps, seed=args.seed, engine=args.engine,
                          progress=Progress(f"campaign ({args.engine})"), **limits)
    metrics_path, summary_path = write_tables(result, args.out,
                                              manifest=campaign_manifest(result))
    print(format_summary(result.summary, result.notes))
    print(f"\n{result.n_lanes} runs ({', '.join(controllers)}; reference {reference}) of "
          f"{settings.n_steps} steps, engine {args.engine}, "
          f"{seeds_line(result.case_seeds)}: {result.wall_time:.1f} s")
    print(f"wrote {metrics_path}, {summary_path} and {Path(args.out) / MANIFEST_NAME}")
    n_div = sum(s["n_diverged"] for s in result.summary)
    if n_div:
        print(f"warning: {n_div} run(s) diverged (metrics NaN, see the 'diverged' column)")
    return 0
