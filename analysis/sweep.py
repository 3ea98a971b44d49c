"""Sweeps on Dask (MODEL.md S17) and the ``indindo sweep`` command.

A sweep file (``analysis.sweep_file``) names factors and a design; every design point is a
campaign (``run_campaign``) with the point's settings, cases and controllers. The points'
lanes are cut into tasks for the fast engine: a task holds whole realisations of ONE
point (every controller of a (case, rep) together, so the wrench differences of a
realisation stay in one task), at most ``task_lanes`` lanes, in the campaign's order
(cases in file order, realisations, controllers). A lane's numbers depend on its
settings, its case and its streams only (seeded by (seed, case index, realisation) as in
the campaign, the case index being the case's row in Table IV), never on the other lanes
of its batch: the results are bitwise the same whatever the number of workers or the
task size, and a point equals ``run_campaign`` with its settings.

The tasks run on ``dask.distributed``: a ``LocalCluster`` sized to the machine (worker
processes of one thread, numba held to one thread per task), an existing scheduler
(``scheduler=``) or a client the caller keeps (``client=``, to run several sweeps on one
cluster). ``workers=0`` runs them in this process, one after the other.

Results: an ``xarray.Dataset`` with dims ``point``, ``case``, ``controller``, ``rep``
(every metric column of the campaign, ``diverged`` as 1 / 0, NaN where a (point, case,
controller, rep) was not run) and per (point, claim) the verdict code, the effect and t
of every claim. With ``out`` it is kept as Zarr in ``out/sweep.zarr``: the store is
created first, NaN-filled, with a ``done`` flag per task; finished tasks are written from
the client, the one writer (their points' data, then their flags), in checkpoints at
most ``checkpoint_seconds`` apart and whenever the sweep stops, so a sweep run again with
the same file and folder computes only the tasks not done. The claims are computed when
every task is done and the store is then marked complete.
"""

from __future__ import annotations

import argparse
import inspect
import logging
import json
import math
import os
import shutil
import time
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Iterator, Sequence

import numpy as np

from indindo.blocks.parameters import DEFAULT_SETTINGS, Case, Settings
from indindo.diagrams.metrics import METRICS, VEHICLE_METRICS

from .campaign.cases import PAPER_PAIR, realisations
from .campaign.limits import check_limits, fast_memory
from .campaign.options import add_limit_arguments, limits_from_args
from .campaign.run import summarise, value_columns
from .outputs import git_commit, package_versions, utc_now
from .progress import Progress
from .sweep_file import (SweepError, SweepSpec, design_points, parse_sweep, point_controllers,
                         point_label, point_settings)

__all__ = ["SweepSpec", "SweepError", "parse_sweep", "design_points", "point_settings",
           "point_label", "dataset_rows", "warm_up",
           "point_controllers", "run_sweep", "sweep_client", "benchmark_overhead",
           "STORE_NAME", "DEFAULT_TASK_LANES"]

#: the Zarr store under the output folder
STORE_NAME = "sweep.zarr"
#: lanes per task by default: at 10 s horizons 6.4e6 lane-steps, seconds of work, so that
#: Dask's few milliseconds per task do not count; small enough to spread a point's
#: realisations over the workers
DEFAULT_TASK_LANES = 64
#: finished tasks go to the store at most this often [s] (and when the sweep stops)
DEFAULT_CHECKPOINT_SECONDS = 5.0
#: Dask settings of the sweeps' own LocalCluster. The workers' statistical profiler samples
#: every thread each 10 ms (measured here: 17 % of the engine's CPU time on short tasks),
#: and the event-loop tick (20 ms) and the monitors (0.1 s and 0.5 s) cost an idle worker
#: 2.1 % of a core and the scheduler 3.5 % (0.5 % and 0.8 % at 1 s): nobody reads them here
QUIET_CLUSTER = {"distributed.worker.profile.enabled": False,
                 "distributed.admin.tick.interval": "1s",
                 "distributed.admin.system-monitor.interval": "1s",
                 "distributed.worker.memory.monitor-interval": "1s"}
#: elements per chunk of a data variable in the store (64 kB of floats)
_CHUNK_ELEMENTS = 8192


def variables(reference: str) -> tuple[str, ...]:
    """The data variables over (point, case, controller, rep): the campaign's metric
    columns (``metric_columns(reference)`` without case, controller, rep)."""
    return value_columns(reference) + ("diverged", "diverged_at")


# ---------------------------------------------------------------- the plan
@dataclass(frozen=True)
class Task:
    """Whole realisations ``(case position, rep)`` of one design point."""

    index: int
    point: int
    realisations: tuple[tuple[int, int], ...]
    n_lanes: int
    n_steps: int

    @property
    def lane_steps(self) -> int:
        return self.n_lanes * self.n_steps


@dataclass
class Plan:
    """Every point's settings, cases and controllers, and the tasks, before any work."""

    spec: SweepSpec
    points: list[dict]
    settings: list[Settings]
    cases: list[list]                      # per point: CampaignCase per case position
    controllers: list[tuple[str, ...]]     # per point
    n_realisations: np.ndarray             # (point, case)
    controller_union: tuple[str, ...]
    n_rep: int
    tasks: list[Task]
    task_lanes: int

    @property
    def shape(self) -> tuple[int, int, int, int]:
        return (len(self.points), len(self.spec.cases), len(self.controller_union), self.n_rep)

    def seed_of(self, case: Case) -> int:
        return int(case.seed if case.seed is not None else self.spec.seed)


def plan_sweep(spec: SweepSpec, task_lanes: int | None = None) -> Plan:
    """Build every point and cut the lanes into tasks (checks everything, runs nothing).

    Raises
    ------
    ValueError
        A bad ``task_lanes`` (fewer lanes than the controllers of a realisation), or a
        point whose settings the dataclasses refuse.
    """
    task_lanes = DEFAULT_TASK_LANES if task_lanes is None else task_lanes
    if isinstance(task_lanes, bool) or not isinstance(task_lanes, int) or task_lanes < 1:
        raise ValueError(f"task_lanes must be an integer >= 1, got {task_lanes!r}")
    points = design_points(spec)
    settings, cases, controllers = [], [], []
    for point in points:
        s, cc = point_settings(spec, point)
        settings.append(s)
        cases.append(cc)
        controllers.append(point_controllers(spec, point))
    union: list[str] = []
    for ctrls in controllers:
        union += [c for c in ctrls if c not in union]
    widest = max(len(c) for c in controllers)
    if task_lanes < widest:
        raise ValueError(f"task_lanes: a task holds whole realisations ({widest} controllers "
                         f"each), so it needs at least {widest} lanes, got {task_lanes!r}")
    n_real = np.array([[realisations(cc.case, spec.reps) for cc in point_cases]
                       for point_cases in cases], dtype=np.int64).reshape(len(points),
                                                                          len(spec.cases))
    tasks: list[Task] = []
    for p, point_cases in enumerate(cases):
        per_task = task_lanes // len(controllers[p])
        plan = [(c, r) for c in range(len(point_cases)) for r in range(n_real[p, c])]
        for start in range(0, len(plan), per_task):
            chunk = tuple(plan[start:start + per_task])
            tasks.append(Task(len(tasks), p, chunk, len(chunk) * len(controllers[p]),
                              settings[p].n_steps))
    return Plan(spec, points, settings, cases, controllers, n_real, tuple(union),
                int(n_real.max()) if n_real.size else 1, tasks, task_lanes)


# ---------------------------------------------------------------- one task
def run_task(settings: Settings, lanes: Sequence[tuple[Case, int, int, int]],
             controllers: Sequence[str], reference: str) -> np.ndarray:
    """The metric columns of whole realisations, as ``run_campaign`` computes them.

    Parameters
    ----------
    settings : the point's settings.
    lanes : per realisation ``(case, case index, rep, seed)``.
    controllers : the point's controllers (every one runs every realisation).
    reference : the controller of ``rms_dw_vs_<reference>``.

    Returns
    -------
    (n_realisations, n_controllers, n_variables) array, variables in ``variables(reference)``
    order (``diverged`` as 1.0 / 0.0).
    """
    from indindo.diagrams.fast import Lane, run_lanes

    nc = len(controllers)
    batch = [Lane(ctrl, case, index, rep, seed) for case, index, rep, seed in lanes
             for ctrl in controllers]
    res = run_lanes(batch, settings, reference=reference)
    paper_dw: dict[int, float] = {}       # realisation -> RMS(w_indi - w_ndi_ndo)
    vs_reference: dict[int, float] = {}   # lane -> RMS(w_lane - w_reference)
    for (a, b), value in res.pair_rms_dw.items():
        vs_reference[b] = value
        if {batch[a].controller, batch[b].controller} == set(PAPER_PAIR):
            paper_dw[a // nc] = value
    has_pair = all(c in controllers for c in PAPER_PAIR)
    if has_pair and reference not in PAPER_PAIR:
        # as the campaign: the pair again against INDI, on the same streams, for rms_dw
        which = [i for i, ln in enumerate(batch) if ln.controller in PAPER_PAIR]
        again = run_lanes([batch[i] for i in which], settings, reference=PAPER_PAIR[0])
        for (a, _b), value in again.pair_rms_dw.items():
            paper_dw[which[a] // nc] = value
    names = variables(reference)
    out = np.full((len(lanes), nc, len(names)), math.nan)
    for i, ln in enumerate(batch):
        m, t_div = res.metrics[i], res.diverged_at[i]
        row = [float(m[k]) for k in METRICS]
        row.append(float(paper_dw.get(i // nc, math.nan)) if ln.controller in PAPER_PAIR
                   else math.nan)
        if ln.controller == reference:
            row.append(math.nan if t_div is not None else 0.0)
        else:
            row.append(float(vs_reference.get(i, math.nan)))
        row += [float(m[k]) for k in VEHICLE_METRICS]
        row += [1.0 if t_div is not None else 0.0, math.nan if t_div is None else float(t_div)]
        out[i // nc, i % nc] = row
    return out


def _worker_task(settings, lanes, controllers, reference) -> np.ndarray:
    """``run_task`` in a Dask worker: numba held to one thread (one per worker process)."""
    import numba

    numba.set_num_threads(1)
    return run_task(settings, lanes, controllers, reference)


def _task_arguments(plan: Plan, task: Task) -> tuple:
    p = task.point
    lanes = []
    for c, r in task.realisations:
        cc = plan.cases[p][c]
        lanes.append((cc.case, cc.index, r, plan.seed_of(cc.case)))
    return plan.settings[p], lanes, plan.controllers[p], plan.spec.reference


# ---------------------------------------------------------------- results
def _claims_module():
    from . import claims
    return claims


def claim_keys() -> tuple[str, ...]:
    """The claims evaluated per point, in ``analysis.claims`` order."""
    return tuple(_claims_module().CLAIM_KEYS)


def verdict_codes() -> dict[str, int]:
    """verdict text -> code (``claims.VERDICT_CODES`` when it exists, else the position
    in ``claims.VERDICTS``)."""
    claims = _claims_module()
    codes = getattr(claims, "VERDICT_CODES", None)
    if codes is None:
        return {v: i for i, v in enumerate(claims.VERDICTS)}
    codes = dict(codes)
    if codes and all(isinstance(k, str) for k in codes):
        return {k: int(v) for k, v in codes.items()}
    return {str(v): int(k) for k, v in codes.items()}


def point_rows(plan: Plan, data: np.ndarray, p: int) -> list[dict]:
    """The point's rows as ``CampaignResult.rows`` (case, rep, controller order)."""
    names = variables(plan.spec.reference)
    ctrl_index = {c: i for i, c in enumerate(plan.controller_union)}
    rows = []
    for c, name in enumerate(plan.spec.cases):
        for r in range(plan.n_realisations[p, c]):
            for ctrl in plan.controllers[p]:
                values = data[:, p, c, ctrl_index[ctrl], r]
                row = {"case": name, "controller": ctrl, "rep": r}
                row.update({k: float(v) for k, v in zip(names, values)})
                row["diverged"] = bool(row["diverged"] == 1.0)
                rows.append(row)
    return rows


def dataset_rows(dataset, point: int) -> list[dict]:
    """One point of a sweep's Dataset (or its store) as ``CampaignResult.rows``: one row
    per (case, rep, controller) that ran, in the campaign's order, with every metric
    column (``diverged`` a bool), e.g. to evaluate the claims with other thresholds."""
    reference = str(dataset.attrs["reference"])
    names = variables(reference)
    at = dataset.isel(point=point)
    values = {name: np.asarray(at[name].values) for name in names}
    n_real = np.asarray(at["n_realisations"].values)
    union = [str(c) for c in dataset["controller"].values]
    spec = json.loads(dataset.attrs["spec_json"])
    controllers = spec["controllers"]
    for f in spec["factors"]:
        if f["path"] == "controllers":  # the point's own set, in its order
            controllers = str(at[f["name"]].values).split(",")
    rows = []
    for c, case in enumerate(str(x) for x in dataset["case"].values):
        for r in range(int(n_real[c])):
            for ctrl in controllers:
                k = union.index(ctrl)
                row = {"case": case, "controller": ctrl, "rep": r}
                row.update({n: float(values[n][c, k, r]) for n in names})
                row["diverged"] = bool(row["diverged"] == 1.0)
                rows.append(row)
    return rows


def evaluate_point_claims(plan: Plan, data: np.ndarray, p: int
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Verdict codes, effects and t of every claim at point ``p``.

    The claims are the paper pair's: a point without both of them has every claim not
    evaluated; otherwise ``analysis.claims.evaluate_claims`` decides each (a claim whose
    cases are missing is not evaluated there).
    """
    claims = _claims_module()
    keys, codes = claim_keys(), verdict_codes()
    verdict = np.full(len(keys), codes[claims.NOT_EVALUATED], dtype=np.int8)
    effect = np.full(len(keys), math.nan)
    t = np.full(len(keys), math.nan)
    if not all(c in plan.controllers[p] for c in PAPER_PAIR):
        return verdict, effect, t
    rows = point_rows(plan, data, p)
    if hasattr(claims, "VERDICT_CODES"):  # claims on per-realisation rows (paired)
        kwargs = {}
        if "duration" in inspect.signature(claims.evaluate_claims).parameters:
            kwargs["duration"] = plan.settings[p].duration
        results = claims.evaluate_claims(rows, **kwargs)
    else:
        results = claims.evaluate_claims(summarise(rows, plan.spec.reference))
    where = {k: i for i, k in enumerate(keys)}
    for res in results:
        if res.key in where:
            i = where[res.key]
            verdict[i] = codes[res.verdict]
            effect[i] = float(getattr(res, "effect", math.nan) or math.nan)
            t[i] = float(getattr(res, "t", math.nan) or math.nan)
    return verdict, effect, t


def _coordinate(plan: Plan, name: str) -> np.ndarray:
    """A factor's values along ``point``: numbers as floats (NaN: the base's own value;
    integers as int64 when always set), booleans as bool when always set, everything else
    (vectors, controller sets, strings) as its TOML text (``default`` when unset)."""
    from .campaign.scenarios import toml_value

    f = plan.spec.factor(name)
    values = [pt[name] for pt in plan.points]
    if f.kind in ("real", "integer"):
        if f.kind == "integer" and all(v is not None for v in values):
            return np.array(values, dtype=np.int64)
        return np.array([math.nan if v is None else float(v) for v in values])
    if f.kind in ("bool", "switch") and all(v is not None for v in values):
        return np.array(values, dtype=bool)
    if f.kind == "controllers":
        return np.array([",".join(v) for v in values], dtype=object)
    return np.array(["default" if v is None else
                     toml_value(list(v) if isinstance(v, tuple) else v) for v in values],
                    dtype=object)


def build_dataset(plan: Plan, data: np.ndarray, claims: tuple[np.ndarray, ...] | None,
                  done: np.ndarray, attrs: dict):
    """The labelled Dataset of a sweep from its arrays (the store holds the same)."""
    import xarray as xr

    dims = ("point", "case", "controller", "rep")
    names = variables(plan.spec.reference)
    keys = claim_keys()
    P = len(plan.points)
    verdict, effect, t = claims if claims is not None else (
        np.full((P, len(keys)), -1, np.int8), np.full((P, len(keys)), math.nan),
        np.full((P, len(keys)), math.nan))
    data_vars = {name: (dims, data[i]) for i, name in enumerate(names)}
    data_vars["n_realisations"] = (("point", "case"), plan.n_realisations.astype(np.int64))
    data_vars["claim_verdict"] = (("point", "claim"), verdict)
    data_vars["claim_effect"] = (("point", "claim"), effect)
    data_vars["claim_t"] = (("point", "claim"), t)
    data_vars["done"] = (("task",), done)
    coords = {"point": np.arange(P), "case": np.array(plan.spec.cases, dtype=object),
              "controller": np.array(plan.controller_union, dtype=object),
              "rep": np.arange(plan.n_rep), "claim": np.array(keys, dtype=object),
              "task": np.arange(len(plan.tasks)),
              "case_index": ("case", np.array([cc.index for cc in plan.cases[0]], np.int64)),
              "task_point": ("task", np.array([tk.point for tk in plan.tasks], np.int64))}
    for f in plan.spec.factors:
        coords[f.name] = ("point", _coordinate(plan, f.name))
    return xr.Dataset(data_vars, coords=coords, attrs=dict(attrs))


def sweep_attributes(plan: Plan) -> dict:
    """What the store says about a sweep: the spec (TOML and canonical JSON), its digest,
    the seed, versions, the task layout; ``complete`` is set when every task is done."""
    import dask
    import distributed
    import xarray
    import zarr

    versions = package_versions()
    versions.update({"dask": dask.__version__, "distributed": distributed.__version__,
                     "xarray": xarray.__version__, "zarr": zarr.__version__})
    codes = verdict_codes()
    return {"spec": plan.spec.text, "spec_json": json.dumps(plan.spec.canonical(),
                                                            sort_keys=True),
            "spec_digest": plan.spec.digest, "seed": int(plan.spec.seed),
            "reference": plan.spec.reference, "design": plan.spec.design,
            "engine": "fast", "task_lanes": int(plan.task_lanes),
            "n_tasks": len(plan.tasks),
            "claim_verdicts": json.dumps({str(c): v for v, c in codes.items()}),
            "versions": json.dumps(versions), "git_commit": git_commit() or "",
            "started": utc_now(), "finished": "", "complete": False}


# ---------------------------------------------------------------- the store
class Store:
    """The Zarr store of one sweep: created NaN-filled, then finished tasks' regions."""

    def __init__(self, path: Path):
        import zarr

        self.path = path
        self.group = zarr.open_group(str(path), mode="r+")
        self._arrays: dict = {}

    def array(self, name: str):
        if name not in self._arrays:  # opening reads its metadata: once
            self._arrays[name] = self.group[name]
        return self._arrays[name]

    @staticmethod
    def create(path: Path, dataset) -> "Store":
        """Write the NaN-filled Dataset to a temporary name and rename it into place."""
        chunks = {}
        point_size = int(np.prod(dataset["rms_p"].shape[1:])) or 1
        per_chunk = max(1, min(dataset.sizes["point"], _CHUNK_ELEMENTS // point_size))
        for name, var in dataset.data_vars.items():
            if var.dims[:1] == ("point",):
                chunks[name] = {"chunks": (per_chunk,) + var.shape[1:]}
        tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.partial")
        try:
            dataset.to_zarr(str(tmp), mode="w", consolidated=False, encoding=chunks)
            os.replace(tmp, path)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return Store(path)

    def attrs(self) -> dict:
        return dict(self.group.attrs)

    def read(self, name: str) -> np.ndarray:
        return np.asarray(self.array(name)[...])

    def write_tasks(self, plan: Plan, tasks: Sequence[Task], data: np.ndarray,
                    done: np.ndarray) -> None:
        """The points of finished tasks, every variable, then the ``done`` flags.

        The points are written whole, in runs of consecutive points: what the arrays hold
        there is what the store held plus the finished tasks, so a point's other tasks
        keep their values (or their NaN).
        """
        points = sorted({t.point for t in tasks})
        runs: list[list[int]] = []
        for p in points:
            if runs and p == runs[-1][1]:
                runs[-1][1] = p + 1
            else:
                runs.append([p, p + 1])
        for i, name in enumerate(variables(plan.spec.reference)):
            for lo, hi in runs:
                self.array(name)[lo:hi] = data[i, lo:hi]
        self.array("done")[...] = done

    def finish(self, claims: tuple[np.ndarray, ...], finished: str) -> None:
        for name, values in zip(("claim_verdict", "claim_effect", "claim_t"), claims):
            self.array(name)[...] = values
        self.group.attrs.update({"finished": finished, "complete": True})


def _open_or_create(out: Path, plan: Plan, dataset):
    """The store of this sweep under ``out``: resumed when it holds the same spec."""
    path = Path(out) / STORE_NAME
    if not path.exists():
        Path(out).mkdir(parents=True, exist_ok=True)
        return Store.create(path, dataset), False
    try:
        store = Store(path)
        attrs = store.attrs()
    except Exception as exc:  # not a Zarr group: refuse rather than overwrite it
        raise ValueError(f"--out: {str(path)!r} exists and is not a sweep store "
                         f"({' '.join(str(exc).split())})") from None
    digest = attrs.get("spec_digest")
    if digest != plan.spec.digest:
        raise ValueError(f"--out: {str(path)!r} holds another sweep (spec digest "
                         f"{str(digest)[:12]}, this file's {plan.spec.digest[:12]}); give "
                         f"another folder or remove it")
    return store, True


# ---------------------------------------------------------------- clients
@contextmanager
def sweep_client(*, scheduler: str | None = None, workers: int | None = None
                 ) -> Iterator:
    """A Dask client: connected to ``scheduler``, else on a new ``LocalCluster`` of
    ``workers`` processes (default: one per core) of one thread each; closed on exit.

    Keep one open to run several sweeps on the same workers (their numba code stays
    loaded): ``with sweep_client() as client: run_sweep(a, client=client); ...``.
    """
    from distributed import Client, LocalCluster

    if scheduler is not None:
        client = Client(scheduler)
        try:
            yield client
        finally:
            client.close()
        return
    import dask

    n = (os.cpu_count() or 1) if workers is None else int(workers)
    with dask.config.set(QUIET_CLUSTER):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def _load_kernels(controllers: Sequence[str]) -> float:
    """Run one step of every controller (compiles or loads the engine's code); its time."""
    import numba

    from indindo.blocks.parameters import CASES
    from indindo.diagrams.fast import Lane, run_lanes

    t0 = time.perf_counter()
    numba.set_num_threads(1)
    run_lanes([Lane(c, CASES["nominal"]) for c in controllers], DEFAULT_SETTINGS, n_steps=1,
              reference=controllers[0])
    return time.perf_counter() - t0


def warm_up(client, controllers: Sequence[str] = PAPER_PAIR) -> dict[str, float]:
    """Load the fast engine's compiled code for ``controllers`` on every worker at once
    (seconds per worker process, paid once per process): the first sweep on a new
    cluster then starts at full speed. Returns the seconds each worker took."""
    return client.run(_load_kernels, tuple(controllers))


def _check_workers(workers) -> None:
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 0):
        raise ValueError(f"--workers must be an integer >= 0, got {workers!r}")


def _memory_need(plan: Plan, concurrent: int) -> int:
    """Peak bytes: ``concurrent`` tasks at once plus the result arrays (twice: the arrays
    and the Dataset)."""
    per_task = 0
    seen: set = set()
    for task in plan.tasks:
        s = plan.settings[task.point]
        key = (task.n_lanes, len(task.realisations), task.n_steps, s.vehicle, s.options,
               plan.controllers[task.point])
        if key in seen:
            continue
        seen.add(key)
        layout = replace(DEFAULT_SETTINGS, vehicle=s.vehicle, options=s.options)
        per_task = max(per_task, fast_memory(task.n_steps, task.n_lanes,
                                             len(task.realisations), 0,
                                             controllers=plan.controllers[task.point],
                                             settings=layout))
    n_values = len(variables(plan.spec.reference)) * int(np.prod(plan.shape))
    return int(concurrent * per_task + 2 * 8 * n_values)


# ---------------------------------------------------------------- the sweep
def run_sweep(spec: SweepSpec, out: str | Path | None = None, *, client=None,
              scheduler: str | None = None, workers: int | None = None,
              task_lanes: int | None = None, progress: bool | Callable = True,
              max_memory: float | None = None, max_lane_steps: float | None = None,
              checkpoint_seconds: float = DEFAULT_CHECKPOINT_SECONDS,
              on_task: Callable[[int], None] | None = None):
    """Run every task of a sweep and return its Dataset.

    Parameters
    ----------
    spec : the sweep (``parse_sweep``).
    out : folder of the Zarr store ``out/sweep.zarr`` (None: nothing is written). A store
        of the same spec is resumed: only the tasks not done are run.
    client : a ``distributed.Client`` to run on (kept open).
    scheduler : address of a running Dask scheduler (``tcp://host:8786``).
    workers : with neither, the number of ``LocalCluster`` worker processes (default one
        per core; 0 runs the tasks in this process); with a client or a scheduler, the
        number of its workers to use (default all).
    task_lanes : at most this many lanes per task (default ``DEFAULT_TASK_LANES``, or the
        store's when resuming); the results do not depend on it.
    progress : True for a bar with ETA on stderr, a ``progress(done, total)`` callable
        (lane-steps), or False.
    max_memory, max_lane_steps : limits of ``check_limits`` (defaults as the campaign's).
    checkpoint_seconds : finished tasks are written to the store at most this often (and
        whenever the sweep ends or is interrupted): a killed process loses at most this
        much of the work.
    on_task : called with the task index after each task has finished.

    Raises
    ------
    ValueError
        Bad input, a run above the limits, or a store of another sweep in ``out``, before
        any task runs.
    """
    if not isinstance(spec, SweepSpec):
        raise ValueError(f"spec must be a SweepSpec (parse_sweep), got {type(spec).__name__}")
    _check_workers(workers)
    if not (isinstance(checkpoint_seconds, (int, float)) and checkpoint_seconds >= 0):
        raise ValueError(f"checkpoint_seconds must be a number >= 0, got {checkpoint_seconds!r}")
    if client is not None and scheduler is not None:
        raise ValueError("give either client or scheduler, not both")
    stored_lanes = None
    if out is not None and (Path(out) / STORE_NAME).exists():
        try:
            import zarr
            stored_lanes = int(zarr.open_group(str(Path(out) / STORE_NAME),
                                               mode="r").attrs["task_lanes"])
        except Exception:
            stored_lanes = None  # not a sweep store: _open_or_create says so
    if stored_lanes is not None and task_lanes is not None and task_lanes != stored_lanes:
        raise ValueError(f"--task-lanes: the store in {str(out)!r} was cut into tasks of "
                         f"{stored_lanes} lanes, got {task_lanes!r} (give the same or none)")
    plan = plan_sweep(spec, stored_lanes if task_lanes is None else task_lanes)
    local = client is None and scheduler is None
    if workers == 0 and not local:
        raise ValueError("--workers: 0 runs the tasks in this process, without a cluster; "
                         "give no scheduler or client with it, got 0")
    concurrent = (workers if workers else os.cpu_count() or 1) if local else 1
    total_lanes = sum(t.n_lanes for t in plan.tasks)
    max_steps = max(t.n_steps for t in plan.tasks)
    check_limits(_memory_need(plan, concurrent), total_lanes, max_steps, engine="fast",
                 max_memory=max_memory, max_lane_steps=max_lane_steps, what="the sweep",
                 options="reps, duration or the factors' levels")

    names = variables(spec.reference)
    data = np.full((len(names),) + plan.shape, math.nan)
    done = np.zeros(len(plan.tasks), dtype=bool)
    attrs = sweep_attributes(plan)
    store = None
    claims = None
    if out is not None:
        template = build_dataset(plan, data, None, done, attrs)
        store, resumed = _open_or_create(Path(out), plan, template)
        if resumed:
            done = store.read("done").astype(bool)
            for i, name in enumerate(names):
                data[i] = store.read(name)
            attrs = store.attrs()
            if attrs.get("complete"):
                claims = tuple(store.read(n) for n in
                               ("claim_verdict", "claim_effect", "claim_t"))
    todo = [t for t in plan.tasks if not done[t.index]]
    report = (Progress(f"sweep ({len(todo)} of {len(plan.tasks)} tasks)") if progress is True
              else progress or None)
    total = sum(t.lane_steps for t in todo)
    progressed = 0

    pending: list[Task] = []   # finished, not yet in the store
    last_write = time.perf_counter()

    def write() -> None:
        nonlocal last_write
        if store is not None and pending:
            store.write_tasks(plan, pending, data, done)
        pending.clear()
        last_write = time.perf_counter()

    def finished(task: Task, block: np.ndarray) -> None:
        nonlocal progressed
        ctrl_index = [plan.controller_union.index(c) for c in plan.controllers[task.point]]
        for j, (c, r) in enumerate(task.realisations):
            data[:, task.point, c, ctrl_index, r] = block[j].T
        done[task.index] = True
        pending.append(task)
        if time.perf_counter() - last_write >= checkpoint_seconds:
            write()
        progressed += task.lane_steps
        if report is not None:
            report(progressed, total)
        if on_task is not None:
            on_task(task.index)

    try:
        if todo and local and workers == 0:
            for task in todo:
                finished(task, run_task(*_task_arguments(plan, task)))
        elif todo and client is not None:
            _run_on(client, plan, todo, workers, finished)
        elif todo:
            with sweep_client(scheduler=scheduler,
                              workers=None if scheduler is not None else workers) as own:
                _run_on(own, plan, todo, workers if scheduler is not None else None,
                        finished)
    finally:  # an interrupted sweep keeps every task that finished
        write()
    if claims is None:
        per_point = [evaluate_point_claims(plan, data, p) for p in range(len(plan.points))]
        claims = tuple(np.array([c[i] for c in per_point]).reshape(len(plan.points), -1)
                       for i in range(3))
        claims = (claims[0].astype(np.int8), claims[1], claims[2])
        attrs = {**attrs, "finished": utc_now(), "complete": True}
        if store is not None:
            store.finish(claims, attrs["finished"])
    return build_dataset(plan, data, claims, done, attrs)


def _run_on(client, plan: Plan, todo: list[Task], workers: int | None,
            finished: Callable[[Task, np.ndarray], None]) -> None:
    """Submit the tasks, and write each as it completes; cancel the rest on any error."""
    from distributed import as_completed

    restrict = None
    if workers:
        addresses = sorted(client.scheduler_info()["workers"])
        if len(addresses) < workers:
            raise ValueError(f"--workers: the cluster has {len(addresses)} workers, "
                             f"got {workers!r}")
        restrict = addresses[:workers]
    token = uuid.uuid4().hex[:8]
    futures = {}
    for task in todo:
        future = client.submit(_worker_task, *_task_arguments(plan, task), pure=False,
                               key=f"sweep-{plan.spec.digest[:8]}-{token}-{task.index}",
                               workers=restrict, allow_other_workers=False)
        futures[future] = task
    try:
        for future, block in as_completed(list(futures), with_results=True):
            finished(futures[future], block)
    finally:
        client.cancel(list(futures))


# ---------------------------------------------------------------- benchmark
#: the benchmark's sweep: the observer bandwidth factor over n points, two cases
BENCH_CASES = ("light_model", "extreme_wind")


def benchmark_spec(n_points: int = 40, *, duration: float = 1.5, reps: int = 4) -> SweepSpec:
    """A grid of ``n_points`` observer bandwidth factors from 0.25 to 4 on two stochastic
    cases with the paper pair (``reps`` realisations each: 4 reps lanes a point)."""
    levels = ", ".join(repr(float(v)) for v in np.geomspace(0.25, 4.0, n_points))
    return parse_sweep(f'[sweep]\ncases = {json.dumps(list(BENCH_CASES))}\nreps = {reps}\n'
                       f'duration = {duration!r}\n\n[[factor]]\n'
                       f'path = "observer.bandwidth_factor"\nlevels = [{levels}]\n')


def benchmark_overhead(n_points: int = 40, *, duration: float = 1.5, reps: int = 4,
                       workers: int = 1, task_lanes: int | None = None,
                       client=None, rounds: int = 2) -> dict:
    """Lane-steps per second of the same sweep in-process and on a ``LocalCluster``.

    In-process: ``run_task`` once per point (numba on one thread), no store. Cluster:
    ``run_sweep`` on ``workers`` worker processes (or on ``client``) with its Zarr store,
    started and with the compiled code loaded in the workers before the clock starts.
    The two alternate, ``rounds`` times in the order in-process, cluster, cluster,
    in-process (ABBA), and each side's rate is its lane-steps over its total time: a
    machine whose speed drifts over the minutes (a shared host does) then slows both
    sides alike instead of one of them. The overhead is
    ``100 (workers * rate_in_process / rate_cluster - 1)`` % on the wall clock, what the
    cluster loses per worker against the engine alone; the CPU overhead compares the CPU
    seconds of the workers and of this process (the client, the scheduler of a
    ``LocalCluster`` and the store's writer) with those of the in-process runs.
    ``phases`` lists every timed pass in the order run.
    """
    import tempfile

    import numba

    if not (isinstance(rounds, int) and rounds >= 1):
        raise ValueError(f"rounds must be an integer >= 1, got {rounds!r}")
    spec = benchmark_spec(n_points, duration=duration, reps=reps)
    plan = plan_sweep(spec, task_lanes)
    lane_steps = sum(t.lane_steps for t in plan.tasks)
    warm = benchmark_spec(2, duration=0.001, reps=1)
    wholes = [Task(-1, p, tuple(r for t in plan.tasks if t.point == p
                                for r in t.realisations), 0, 0)
              for p in range(len(plan.points))]

    @contextmanager
    def one_numba_thread():  # as in a worker: one thread per process
        threads = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            yield
        finally:
            numba.set_num_threads(threads)

    def in_process() -> tuple[float, float]:
        with one_numba_thread():
            t0, c0 = time.perf_counter(), time.process_time()
            for whole in wholes:
                run_task(*_task_arguments(plan, whole))
            return time.perf_counter() - t0, time.process_time() - c0

    def on_cluster(c) -> tuple[float, float, float]:
        with tempfile.TemporaryDirectory() as tmp:
            before = c.run(time.process_time)
            t1, c1 = time.perf_counter(), time.process_time()
            run_sweep(spec, tmp, client=c, task_lanes=task_lanes, progress=False)
            wall, own = time.perf_counter() - t1, time.process_time() - c1
            after = c.run(time.process_time)
        return wall, own, sum(after[w] - before.get(w, 0.0) for w in after)

    def measure(c) -> tuple[list[dict], int]:
        with one_numba_thread():
            run_sweep(warm, workers=0, progress=False)  # compile / load the kernels here
        warm_up(c)  # the workers load the kernels before the clock starts
        phases = []
        for _ in range(rounds):
            for side in ("in_process", "cluster", "cluster", "in_process"):
                if side == "in_process":
                    wall, cpu = in_process()
                    phases.append({"side": side, "wall_s": wall, "cpu_s": cpu})
                else:
                    wall, client_cpu, worker_cpu = on_cluster(c)
                    phases.append({"side": side, "wall_s": wall, "client_cpu_s": client_cpu,
                                   "worker_cpu_s": worker_cpu,
                                   "cpu_s": client_cpu + worker_cpu})
        return phases, len(c.scheduler_info()["workers"])

    if client is not None:
        phases, n_workers = measure(client)
    else:
        with sweep_client(workers=workers) as own:
            phases, n_workers = measure(own)

    def total(side: str, key: str) -> float:
        return sum(ph[key] for ph in phases if ph["side"] == side)

    n_pass = 2 * rounds  # passes per side
    in_wall, cl_wall = total("in_process", "wall_s"), total("cluster", "wall_s")
    in_cpu, cl_cpu = total("in_process", "cpu_s"), total("cluster", "cpu_s")
    rate_in, rate_cluster = n_pass * lane_steps / in_wall, n_pass * lane_steps / cl_wall
    return {"n_points": len(plan.points), "n_tasks": len(plan.tasks),
            "task_lanes": plan.task_lanes, "lane_steps": lane_steps, "workers": n_workers,
            "rounds": rounds, "passes_per_side": n_pass, "phases": phases,
            "in_process_s": in_wall / n_pass, "cluster_s": cl_wall / n_pass,
            "in_process_cpu_s": in_cpu / n_pass, "cluster_cpu_s": cl_cpu / n_pass,
            "worker_cpu_s": total("cluster", "worker_cpu_s") / n_pass,
            "client_cpu_s": total("cluster", "client_cpu_s") / n_pass,
            "in_process_lane_steps_per_s": rate_in, "cluster_lane_steps_per_s": rate_cluster,
            "overhead_pct": 100.0 * (n_workers * rate_in / rate_cluster - 1.0),
            "cpu_overhead_pct": 100.0 * (cl_cpu / in_cpu - 1.0)}


# ---------------------------------------------------------------- the CLI
def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", type=Path, help="the sweep file (TOML, MODEL.md S17)")
    parser.add_argument("--out", type=Path, default=Path("out/sweep"),
                        help=f"folder of the Zarr store {STORE_NAME} (default out/sweep); a "
                             "store of the same file is resumed")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="address of a running Dask scheduler (tcp://host:8786); "
                             "default: a LocalCluster on this machine")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="LocalCluster worker processes (default: one per core; 0: in "
                             "this process), or with --scheduler how many of its workers")
    parser.add_argument("--task-lanes", type=int, default=None, metavar="N",
                        help=f"at most N lanes per task (default {DEFAULT_TASK_LANES}); the "
                             "results do not depend on it")
    add_limit_arguments(parser)


#: one character per verdict in the command's table
VERDICT_MARKS = {"holds": "+", "holds but negligible": "~", "does not hold": "-",
                 "reversed": "!", "not evaluated": "."}


def format_claims(dataset) -> str:
    """Per point its label and the verdict of every claim, as a fixed-width table."""
    inverse = {c: v for v, c in verdict_codes().items()}
    keys = [str(k) for k in dataset["claim"].values]
    lines = [f"claims: {', '.join(f'{i + 1} {k}' for i, k in enumerate(keys))}",
             "verdicts: " + ", ".join(f"{m} {v}" for v, m in VERDICT_MARKS.items())
             + " (other codes: their number)"]
    short = VERDICT_MARKS
    factors = [n for n in dataset.coords if dataset[n].dims == ("point",) and n != "point"]
    for p in range(dataset.sizes["point"]):
        marks = "".join(short.get(inverse.get(int(c), ""), str(int(c)))
                        for c in dataset["claim_verdict"].values[p])
        label = ", ".join(f"{n}={dataset[n].values[p]}" for n in factors) or "base"
        lines.append(f"{p:>5} {marks}  {label}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    spec = parse_sweep(args.file)
    _check_workers(args.workers)
    limits = limits_from_args(args)
    t0 = time.perf_counter()
    ds = run_sweep(spec, args.out, scheduler=args.scheduler, workers=args.workers,
                   task_lanes=args.task_lanes, **limits)
    print(format_claims(ds))
    n_div = int(np.nansum(ds["diverged"].values))
    print(f"\n{ds.sizes['point']} points, {ds.sizes['task']} tasks, design {spec.design}, "
          f"seed {spec.seed}: {time.perf_counter() - t0:.1f} s")
    print(f"wrote {Path(args.out) / STORE_NAME}")
    if n_div:
        print(f"warning: {n_div} run(s) diverged (metrics NaN, see the 'diverged' variable)")
    return 0


