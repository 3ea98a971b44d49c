"""The Monte Carlo campaign (MODEL.md S11, S12, S14): every realisation of every case with
every chosen controller, its two tables and its manifest.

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
force and torque of the commanded wrench; then ``energy_applied``, ``E_w`` on the wrench the
plant holds over each step (``APPLIED_WRENCH_METRICS``: after the box allocation, the command
delay and the rotor lag). Saturation is not divergence.

A run that neither diverges nor tracks is *lost*: its position error stays above
``metrics.OFF_TRACK_DISTANCE`` (1 m) for at least ``lost_after`` seconds in a row
(``off_track_time``, MODEL.md S12); ``lost`` beside ``diverged`` in ``metrics.csv``, and
``n_lost`` beside ``n_diverged`` in ``summary.csv``.

The fast engine runs the lanes (numba, imported when a campaign runs); the control
engine (python-control, the slow reference) only when asked for.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from indindo.blocks import references
from indindo.blocks.parameters import DEFAULT_SETTINGS, Case, Settings
from indindo.diagrams.controllers import PAPER_CONTROLLERS
from indindo.diagrams.metrics import (APPLIED_WRENCH_METRICS, LOSS_METRICS, METRICS,
                                      VEHICLE_METRICS, rms_wrench_difference, rotor_box,
                                      run_metrics, vehicle_run_metrics)

from ..outputs import (git_commit, git_tree_clean, json_safe, machine_kind, package_versions,
                       utc_now, write_tables_with_manifest)
from .cases import (DEFAULT_REFERENCE, PAPER_PAIR, CampaignCase, check_controllers,
                    check_horizon, realisations, steady_state_note)
from .limits import campaign_memory, check_limits

if TYPE_CHECKING:  # the recorded runs' type; the control engine is imported when it runs
    from indindo.diagrams.simulate import Run

__all__ = ["LOST_AFTER", "METRIC_COLUMNS", "PAPER_VALUE_COLUMNS", "SUMMARY_COLUMNS", "TEXT_COLUMNS",
           "VALUE_COLUMNS", "CampaignResult", "campaign_manifest", "metric_columns",
           "reference_column", "row_reference", "run_campaign", "summarise", "summary_columns",
           "value_columns", "write_tables", "is_lost"]

#: a run off the track (``metrics.OFF_TRACK_DISTANCE``) this long in a row is lost [s]
LOST_AFTER = 1.0


def is_lost(row: dict, lost_after: float = LOST_AFTER) -> bool:
    """Whether a run that did not diverge stayed off the track for ``lost_after`` seconds
    in a row (its ``off_track_time``, S12)."""
    t = float(row.get("off_track_time", math.nan))
    return bool(not _flag(row.get("diverged", False)) and math.isfinite(t) and t >= lost_after)


def _flag(value) -> bool:
    """A row's boolean as a campaign holds it or as ``metrics.csv`` reads back."""
    if isinstance(value, str):
        return value.strip().lower() in ("true", "1")
    return bool(value)


#: the S14 value columns (before the one against the reference)
PAPER_VALUE_COLUMNS = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", "rms_dw")


def reference_column(reference: str = DEFAULT_REFERENCE) -> str:
    """``rms_dw_vs_<reference>``: RMS(w_X - w_reference) on controller X's row."""
    return f"rms_dw_vs_{reference}"


def value_columns(reference: str = DEFAULT_REFERENCE) -> tuple[str, ...]:
    """The numeric columns summarised per (case, controller): the S14 ones, the
    reference's, the rotor-input ones (``VEHICLE_METRICS``), the applied wrench's energy
    (``APPLIED_WRENCH_METRICS``), then the time off the track."""
    return (PAPER_VALUE_COLUMNS + (reference_column(reference),) + VEHICLE_METRICS
            + APPLIED_WRENCH_METRICS + LOSS_METRICS)


def metric_columns(reference: str = DEFAULT_REFERENCE) -> tuple[str, ...]:
    """Columns of ``metrics.csv``: the S14 ones, the reference's, the rotor-input ones,
    the divergence time."""
    return ("case", "controller", "rep") + value_columns(reference) + ("diverged",
                                                                       "diverged_at", "lost")


def summary_columns(reference: str = DEFAULT_REFERENCE) -> tuple[str, ...]:
    """Columns of ``summary.csv``: means, counts, then the standard deviations."""
    values = value_columns(reference)
    return (("case", "controller") + values + ("n_reps", "n_diverged", "n_lost")
            + tuple(f"{c}_std" for c in values))


#: the columns of the default run (reference INDI)
METRIC_COLUMNS = metric_columns()
VALUE_COLUMNS = value_columns()
SUMMARY_COLUMNS = summary_columns()
#: the columns of the two tables that are not numbers
TEXT_COLUMNS = ("case", "controller")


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
                 max_lane_steps: float | None = None,
                 lost_after: float = LOST_AFTER) -> CampaignResult:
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
    lost_after : a run whose position error stays above ``OFF_TRACK_DISTANCE`` this long
        in a row [s] is lost (``LOST_AFTER``, 1 s).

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
    if isinstance(lost_after, bool) or not isinstance(lost_after, (int, float)) or not (
            math.isfinite(lost_after) and lost_after > 0):
        raise ValueError(f"lost_after must be a finite number of seconds > 0, got {lost_after!r}")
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
    started = utc_now()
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
        from indindo.diagrams.simulate import simulate_control  # python-control, when asked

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
        row.update({k: float(m[k]) for k in VEHICLE_METRICS + APPLIED_WRENCH_METRICS})
        row["diverged"] = t_div is not None
        row["diverged_at"] = math.nan if t_div is None else float(t_div)
        row.update({k: float(m[k]) for k in LOSS_METRICS})
        row["lost"] = is_lost(row, lost_after)
        rows.append(row)
    return CampaignResult(rows, summarise(rows, reference), runs, settings, seed, engine,
                          time.perf_counter() - t0, len(plan), case_seeds, case_reps,
                          [note] if note else [], [cc.case for cc in cases], started,
                          utc_now(), controllers, reference)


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
    for newer in (VEHICLE_METRICS, APPLIED_WRENCH_METRICS, LOSS_METRICS):
        if rows and not all(c in rows[0] for c in newer):
            # rows of a table written before these columns existed
            columns = tuple(c for c in columns if c not in newer)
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
        s["n_lost"] = sum(1 for g in group if _flag(g.get("lost", False)))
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
        "reference_path": references.entry_of(result.settings.reference).key,
        "start": result.settings.start,
        "seed": result.seed,
        "case_seeds": dict(result.case_seeds),
        "reps_per_case": dict(result.case_reps),
        "n_runs": result.n_lanes,
        "n_steps": result.settings.n_steps,
        "settings": json_safe(result.settings),
        "cases": [json_safe(c) for c in result.cases],
        "versions": package_versions(),
        "machine": machine_kind(),
        "git_commit": git_commit(),
        "git_tree_clean": git_tree_clean(),
        "started": result.started,
        "finished": result.finished,
        "wall_time_s": result.wall_time,
        "notes": list(result.notes),
        "complete": True,
    }
