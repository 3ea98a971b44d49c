"""Sweeps on Dask (MODEL.md S17): ``run_sweep``, its clients and its checkpoints.

A sweep file (``studies.sweep_file``) names factors and a design; every design point is a
campaign (``run_campaign``) with the point's settings, cases and controllers. The points'
lanes are cut into tasks for the fast engine (``studies.plan``; a task is run by
``studies.tasks``): a task holds whole realisations of ONE point (every controller of a
(case, rep) together, so the wrench differences of a realisation stay in one task), at
most ``task_lanes`` lanes, in the campaign's order (cases in file order, realisations,
controllers). A lane's numbers depend on its settings, its case and its streams only
(seeded by (seed, case index, realisation) as in the campaign, the case index being the
case's row in Table IV), never on the other lanes of its batch: the results are bitwise
the same whatever the number of workers or the task size, and a point equals
``run_campaign`` with its settings, on workers of one CPU kind (another kind may change
the last bits: ``outputs.machine_kind``, kept in the store's ``machine`` attribute).

The tasks run on ``dask.distributed``: a ``LocalCluster`` sized to the machine (worker
processes of one thread, numba held to one thread per task), an existing scheduler
(``scheduler=``) or a client the caller keeps (``client=``, to run several sweeps on one
cluster). ``workers=0`` runs them in this process, one after the other. A cluster that
fails (unreachable, without workers, every worker lost) is one line (``studies.cluster``).

Results: an ``xarray.Dataset`` with dims ``point``, ``case``, ``controller``, ``rep``
(every metric column of the campaign, ``diverged`` as 1 / 0, NaN where a (point, case,
controller, rep) was not run) and per (point, claim) the verdict code, the effect and t
of every claim. With ``out`` it is kept as Zarr in ``out/sweep.zarr`` (``studies.store``):
the store is created first, NaN-filled, with a ``done`` flag per task; finished tasks are
written from the client, the one writer (their points' data, then their flags), in
checkpoints at most ``checkpoint_seconds`` apart and whenever the sweep stops, so a sweep
run again with the same file and folder computes only the tasks not done. The claims are
computed when every task is done and the store is then marked complete.
"""

from __future__ import annotations

import math
import os
import sys
import time
import uuid
from contextlib import ExitStack, contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Callable, Iterator, Sequence

import numpy as np

from indindo.blocks.parameters import DEFAULT_SETTINGS

from ..campaign.cases import PAPER_PAIR
from ..campaign.limits import check_limits, fast_memory
from ..claims import NOT_EVALUATED, evaluate_claims
from ..outputs import utc_now
from ..progress import Progress, say_if_compiling
from .cluster import (DEFAULT_CONNECT_TIMEOUT, DEFAULT_WAIT_WORKERS, QUIET_CLUSTER, ClusterError,
                      WorkerWatch, connect, local_cluster, wait_for_workers)
from .plan import Plan, Task, plan_sweep, task_arguments
from .store import (STORE_NAME, build_dataset, claim_keys, open_store, sweep_attributes,
                    verdict_codes)
from .sweep_file import SweepSpec
from .tasks import run_task, variables, worker_task

__all__ = ["DEFAULT_CHECKPOINT_SECONDS", "DEFAULT_CONNECT_TIMEOUT", "DEFAULT_WAIT_WORKERS",
           "QUIET_CLUSTER", "ClusterError", "check_workers", "evaluate_point_claims",
           "point_rows", "run_sweep", "sweep_client", "warm_up"]

#: finished tasks go to the store at most this often [s] (and when the sweep stops)
DEFAULT_CHECKPOINT_SECONDS = 5.0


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
                row["lost"] = bool(row.get("lost", 0.0) == 1.0)
                rows.append(row)
    return rows


def evaluate_point_claims(plan: Plan, data: np.ndarray, p: int
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Verdict codes, effects and t of every claim at point ``p``.

    The claims are the paper pair's: a point without both of them has every claim not
    evaluated; otherwise ``analysis.claims.evaluate_claims`` decides each (a claim whose
    cases are missing is not evaluated there).
    """
    keys, codes = claim_keys(), verdict_codes()
    verdict = np.full(len(keys), codes[NOT_EVALUATED], dtype=np.int8)
    effect = np.full(len(keys), math.nan)
    t = np.full(len(keys), math.nan)
    if not all(c in plan.controllers[p] for c in PAPER_PAIR):
        return verdict, effect, t
    results = evaluate_claims(point_rows(plan, data, p), duration=plan.settings[p].duration)
    where = {k: i for i, k in enumerate(keys)}
    for res in results:
        if res.key in where:
            i = where[res.key]
            verdict[i] = codes[res.verdict]
            effect[i] = math.nan if res.effect is None else float(res.effect)
            t[i] = math.nan if res.t is None else float(res.t)
    return verdict, effect, t


# ---------------------------------------------------------------- clients
@contextmanager
def sweep_client(*, scheduler: str | None = None, workers: int | None = None,
                 connect_timeout: float = DEFAULT_CONNECT_TIMEOUT,
                 wait_workers: float = DEFAULT_WAIT_WORKERS) -> Iterator:
    """A Dask client: connected to ``scheduler`` (within ``connect_timeout`` seconds, then
    waiting up to ``wait_workers`` seconds for a worker, ``studies.cluster``), else on a
    new ``LocalCluster`` of ``workers`` processes (default: one per core) of one thread
    each; closed on exit.

    Keep one open to run several sweeps on the same workers (their numba code stays
    loaded): ``with sweep_client() as client: run_sweep(a, client=client); ...``.

    Raises
    ------
    ClusterError
        One line: the scheduler does not answer, or has no worker in time.
    """
    if scheduler is None:
        with local_cluster(workers) as client:
            yield client
        return
    client = connect(scheduler, connect_timeout)
    try:
        wait_for_workers(client, wait_workers)
        yield client
    finally:
        client.close()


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


def check_workers(workers) -> None:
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
              task_lanes: int | None = None, progress: bool | str | Callable = True,
              max_memory: float | None = None, max_lane_steps: float | None = None,
              checkpoint_seconds: float = DEFAULT_CHECKPOINT_SECONDS,
              on_task: Callable[[int], None] | None = None,
              connect_timeout: float = DEFAULT_CONNECT_TIMEOUT,
              wait_workers: float = DEFAULT_WAIT_WORKERS, label: str = "sweep"):
    """Run every task of a sweep and return its Dataset.

    Parameters
    ----------
    spec : the sweep (``parse_sweep``).
    out : folder of the Zarr store ``out/sweep.zarr`` (None: nothing is written). A store
        of the same spec is resumed: only the tasks not done are run.
    client : a ``distributed.Client`` to run on (kept open).
    scheduler : address of a running Dask scheduler (``tcp://host:8786``), reached (and
        given a worker) before the store is created.
    workers : with neither, the number of ``LocalCluster`` worker processes (default one
        per core; 0 runs the tasks in this process); with a client or a scheduler, the
        number of its workers to use (default all).
    task_lanes : at most this many lanes per task (default ``DEFAULT_TASK_LANES``, or the
        store's when resuming); the results do not depend on it.
    progress : True for a bar with ETA on stderr (named ``label``; a string: the bar's
        name instead), a ``progress(done, total)`` callable (lane-steps, those of the
        tasks a resumed store holds included), or False.
    max_memory, max_lane_steps : limits of ``check_limits`` (defaults as the campaign's).
    checkpoint_seconds : finished tasks are written to the store at most this often (and
        whenever the sweep ends or is interrupted): a killed process loses at most this
        much of the work.
    on_task : called with the task index after each task has finished.
    connect_timeout : seconds to reach ``scheduler``.
    wait_workers : seconds to wait for a worker when the cluster has none (at the start,
        or when every worker is gone in the middle of the sweep).
    label : the name of the sweep on its progress lines.

    Raises
    ------
    ValueError
        Bad input, a run above the limits, or a store of another sweep in ``out``, before
        any task runs.
    ClusterError
        The scheduler does not answer or has no worker (before the store is created), or
        every worker is gone for ``wait_workers`` seconds (the store keeps what finished).
    """
    if not isinstance(spec, SweepSpec):
        raise ValueError(f"spec must be a SweepSpec (parse_sweep), got {type(spec).__name__}")
    check_workers(workers)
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
    with ExitStack() as stack:
        if scheduler is not None:  # reached, with a worker, before anything is written
            client = stack.enter_context(sweep_client(
                scheduler=scheduler, connect_timeout=connect_timeout,
                wait_workers=wait_workers))
        return _run_plan(plan, out, client, stack, local=local, workers=workers,
                         progress=progress, checkpoint_seconds=checkpoint_seconds,
                         on_task=on_task, wait_workers=wait_workers, label=label)


def _run_plan(plan: Plan, out, client, stack: ExitStack, *, local: bool, workers,
              progress, checkpoint_seconds: float, on_task, wait_workers: float, label: str):
    """The store (created or resumed), the tasks not done, the claims: ``run_sweep``'s
    work once its inputs are checked."""
    names = variables(plan.spec.reference)
    data = np.full((len(names),) + plan.shape, math.nan)
    done = np.zeros(len(plan.tasks), dtype=bool)
    attrs = sweep_attributes(plan)
    store = None
    claims = None
    if out is not None:
        template = build_dataset(plan, data, None, done, attrs)
        store, resumed = open_store(Path(out), plan, template)
        if resumed:
            done = store.read("done").astype(bool)
            for i, name in enumerate(names):
                data[i] = store.read(name)
            attrs = store.attrs()
            if attrs.get("complete"):
                claims = tuple(store.read(n) for n in
                               ("claim_verdict", "claim_effect", "claim_t"))
    todo = [t for t in plan.tasks if not done[t.index]]
    n_tasks = len(plan.tasks)
    n_done = n_tasks - len(todo)
    total = sum(t.lane_steps for t in plan.tasks)
    progressed = total - sum(t.lane_steps for t in todo)
    finished_now: list[int] = []
    if isinstance(progress, str):  # a bar with this name
        label, progress = progress, True
    report = progress or None
    if progress is True:
        if n_done:
            sys.stderr.write(f"{label}: resuming, {n_done} of {n_tasks} tasks done"
                             + (", nothing left to run\n" if not todo else "\n"))
        if todo:
            say_if_compiling("fast")
        report = Progress(label, initial=progressed,
                          detail=lambda _d: f"{n_tasks - len(todo) + len(finished_now)} of "
                                            f"{n_tasks} tasks")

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
        finished_now.append(task.index)
        if time.perf_counter() - last_write >= checkpoint_seconds:
            write()
        progressed += task.lane_steps
        if report is not None:
            report(progressed, total)
        if on_task is not None:
            on_task(task.index)

    try:
        if todo and report is not None and progress is True:
            report(progressed, total)  # the count from the start: what is done already
        if todo and local and workers == 0:
            for task in todo:
                finished(task, run_task(*task_arguments(plan, task)))
        elif todo:
            restrict = workers
            if client is None:  # a LocalCluster of ``workers`` processes, all of them used
                client = stack.enter_context(sweep_client(workers=workers))
                restrict = None
            _run_on(client, plan, todo, restrict, finished, wait_workers)
    finally:  # an interrupted or failed sweep keeps every task that finished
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
            finished: Callable[[Task, np.ndarray], None],
            wait_workers: float = DEFAULT_WAIT_WORKERS) -> None:
    """Submit the tasks, and write each as it completes; cancel the rest on any error.

    While tasks are pending and the cluster has no worker left (of the ``workers`` used),
    ``WorkerWatch`` says so and, after ``wait_workers`` seconds, stops the sweep.
    """
    from distributed import KilledWorker, as_completed

    wait_for_workers(client, wait_workers)
    restrict = None
    if workers:
        addresses = sorted(client.scheduler_info()["workers"])
        if len(addresses) < workers:
            raise ValueError(f"--workers: the cluster has {len(addresses)} workers, "
                             f"got {workers!r}")
        restrict = addresses[:workers]
    watch = WorkerWatch(client, wait_workers, among=restrict)
    token = uuid.uuid4().hex[:8]
    futures = {}
    for task in todo:
        future = client.submit(worker_task, *task_arguments(plan, task), pure=False,
                               key=f"sweep-{plan.spec.digest[:8]}-{token}-{task.index}",
                               workers=restrict, allow_other_workers=False)
        futures[future] = task
    try:
        pending = as_completed(list(futures), with_results=True)
        while not pending.is_empty():
            batch = pending.next_batch(block=False)
            for future, block in batch:
                finished(futures[future], block)
            if not batch:
                watch.check()
                time.sleep(0.05)
    except KilledWorker as exc:
        raise ClusterError(f"a task of the sweep was running on every worker that died "
                           f"({' '.join(str(exc).split())}); the store keeps what finished, "
                           f"run the same command again to resume") from None
    finally:
        client.cancel(list(futures))
