"""What a sweep on Dask costs against the engine alone (``indindo bench``, section 6).

The same sweep of the observer bandwidth factor runs in this process (``run_task`` per
point, numba on one thread) and on a ``LocalCluster`` with its Zarr store, alternated, so
a machine whose speed drifts slows both alike.
"""

from __future__ import annotations

import json
import time
from contextlib import contextmanager

import numpy as np

from .plan import Task, plan_sweep, task_arguments
from .sweep import run_sweep, sweep_client, warm_up
from .sweep_file import SweepSpec, parse_sweep
from .tasks import run_task

__all__ = ["BENCH_CASES", "benchmark_overhead", "benchmark_spec"]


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
                run_task(*task_arguments(plan, whole))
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
