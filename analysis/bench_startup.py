"""``indindo bench``'s start-up figures: what a command pays besides its work.

Every figure is measured as a user meets it, a command in a fresh process, on the machine
that runs it, warm: numba's cache filled and Python's bytecode kept
(``warm_environment``); nothing here is asserted in a test (the tests check the figures
exist and are what they say).

- ``controllers_against_control``: ``indindo controllers`` against ``python -c "import
  control"`` (python-control with the scipy.signal, scipy.stats and matplotlib.pyplot it
  pulls in), the two alternated, the median of each and their ratio;
- ``campaign_commands``: the full paper campaign as a command (``indindo campaign``) and
  the same on the realistic vehicle (``--vehicle realistic``), alternated: wall times,
  the run the manifest records (``wall_time_s``), the rest (the difference), the ratio
  realistic / paper;
- ``worker_first_task``: whether a Dask worker's first task imports python-control (a
  fresh process unpickles a sweep task's arguments and runs ``tasks.worker_task``);
- ``warm_start``: where a warm command's start-up goes: the imports, numba's first
  cache load (which initialises its compiler), the cached kernels loaded per group;
- ``cold_compile``: where the cold JIT compile time goes (an empty numba cache in a
  child): the lane-block kernels of each law (compiled in the engine's compile child),
  then numba's own compile time per kernel group: the shared kernels (blocks, engine
  steps, streams, metrics), each law's engine module (``fast.templates.engine``) and its
  law step.

``STARTUP_TARGETS`` holds the targets each figure is read against; ``report`` prints the
figures with the verdicts computed from them.
"""

from __future__ import annotations

import csv
import json
import math
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Iterable, Sequence

from .format import fixed, percent

__all__ = ["STARTUP_TARGETS", "alternated", "campaign_commands", "cold_compile",
           "command", "controllers_against_control", "exclusive_times", "kernel_group",
           "report", "warm_environment", "warm_start", "worker_first_task"]

#: the start-up targets: ``indindo controllers`` in at most this fraction of ``import
#: control``; the paper campaign as a command under this many seconds; the realistic
#: campaign within this factor of the paper one (both as commands)
STARTUP_TARGETS = {"controllers_over_import_control": 0.5, "paper_campaign_s": 3.0,
                   "realistic_over_paper": 1.6}
#: the modules a fast-engine process must not load: python-control and what it pulls in
PYTHON_CONTROL = ("control", "matplotlib", "scipy.signal", "scipy.stats")


def command(*args: str) -> list[str]:
    """The command line of ``indindo *args`` as a user runs it: the installed script
    beside this interpreter, else ``python -m indindo.analysis.cli``."""
    script = Path(sys.executable).with_name("indindo")
    if script.is_file() and os.access(script, os.X_OK):
        return [str(script), *args]
    return [sys.executable, "-m", "indindo.analysis.cli", *args]


def warm_environment(extra: dict | None = None) -> dict:
    """The environment of a measured child: this one, with Python's bytecode kept
    (``PYTHONDONTWRITEBYTECODE`` dropped, as the Makefile does: without it every process
    would compile the packages' sources again, seconds of each start-up), plus ``extra``."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    return dict(env, **(extra or {}))


def _wall(cmd: Sequence[str]) -> float:
    """Wall seconds of ``cmd`` to its exit in ``warm_environment`` (its output discarded;
    a failure raises)."""
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                   env=warm_environment())
    return time.perf_counter() - t


def alternated(runs: dict, rounds: int) -> dict[str, list]:
    """Each callable of ``runs`` (name -> run) called ``rounds`` times, in turn (a
    drifting machine slows all alike); ``{name: [result of each round]}``."""
    if rounds < 1:
        raise ValueError(f"rounds must be at least 1, got {rounds!r}")
    out: dict[str, list] = {name: [] for name in runs}
    for _ in range(rounds):
        for name, run in runs.items():
            out[name].append(run())
    return out


def controllers_against_control(rounds: int = 5) -> dict:
    """``indindo controllers`` against ``python -c "import control"``, alternated
    ``rounds`` times: the median wall seconds of each and their ratio."""
    times = alternated({"controllers": lambda: _wall(command("controllers")),
                        "import_control": lambda: _wall([sys.executable, "-c",
                                                         "import control"])}, rounds)
    median = {k: statistics.median(v) for k, v in times.items()}
    return {"rounds": rounds, "controllers_s": median["controllers"],
            "import_control_s": median["import_control"],
            "ratio": median["controllers"] / median["import_control"], "times": times}


def _campaign(vehicle: str, out: Path, extra: Sequence[str] = ()) -> dict:
    """One ``indindo campaign --vehicle <vehicle>`` run: its wall seconds, the run's
    seconds its manifest records (``wall_time_s``: the lanes' set-up, numba's cache loads
    and the stepping) and ``at_limit``, the mean over the runs that completed of their
    fraction of steps with a rotor at a limit (``frac_at_limit``: the steps whose
    allocation is the box solve's, MODEL.md S16; NaN without rotor limits)."""
    folder = out / vehicle
    wall = _wall(command("campaign", "--vehicle", vehicle, "--out", str(folder), *extra))
    manifest = json.loads((folder / "manifest.json").read_text())
    with open(folder / "metrics.csv", newline="") as f:
        at_limit = [float(row["frac_at_limit"]) for row in csv.DictReader(f)]
    at_limit = [v for v in at_limit if math.isfinite(v)]
    return {"wall_s": wall, "run_s": float(manifest["wall_time_s"]),
            "runs": int(manifest["n_runs"]),
            "at_limit": statistics.fmean(at_limit) if at_limit else math.nan}


def campaign_commands(rounds: int = 3, extra: Sequence[str] = ()) -> dict:
    """The paper campaign as a command and the same on the realistic vehicle, alternated
    ``rounds`` times after one short warm-up run of each (the kernels loaded once into
    the page cache). ``extra``: more arguments of both (the tests shorten the horizon).

    Returns, per vehicle, the median wall time, the median run time of the manifests
    (``run_s``), the median of the rest (``outside_run_s``, wall minus run, round by
    round: start-up and the writing of the outputs) and the runs' fraction of steps at a
    rotor limit (``at_limit``, the same every round: the same seed); and the ratio of the
    realistic median wall time to the paper one.
    """
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for vehicle in ("paper", "realistic"):  # warm-up, not measured
            _campaign(vehicle, out, ("--duration", "0.01", "--reps", "1"))
        runs = alternated({v: lambda v=v: _campaign(v, out, extra)
                           for v in ("paper", "realistic")}, rounds)
    figures: dict = {"rounds": rounds}
    for vehicle, rows in runs.items():
        figures[vehicle] = {
            "wall_s": statistics.median(r["wall_s"] for r in rows),
            "run_s": statistics.median(r["run_s"] for r in rows),
            "outside_run_s": statistics.median(r["wall_s"] - r["run_s"] for r in rows),
            "runs": rows[0]["runs"], "at_limit": rows[0]["at_limit"], "rounds": rows}
    figures["realistic_over_paper"] = figures["realistic"]["wall_s"] / figures["paper"]["wall_s"]
    return figures


_WORKER_CHILD = """
import json, pickle, sys, time
t0 = time.perf_counter()
from indindo.analysis.studies.tasks import worker_task
with open(sys.argv[1], "rb") as f:
    arguments = pickle.load(f)
t1 = time.perf_counter()
worker_task(*arguments)
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "task_s": t2 - t1,
                  "loaded": [m for m in sys.argv[2].split(",") if m in sys.modules]}))
"""

#: the sweep of ``worker_first_task``: one point, every registered law, two short cases
_WORKER_SWEEP = """
[sweep]
cases = ["nominal", "bad_sensors"]
controllers = "{controllers}"
reps = 1
duration = {duration}

[[factor]]
path = "observer.bandwidth_factor"
levels = [1.0]
"""


def worker_first_task(duration: float = 0.01) -> dict:
    """A Dask worker's first task, as the worker runs it: a fresh process unpickles the
    arguments of a sweep's first task (``plan.task_arguments``; every registered law, two
    cases) and calls ``tasks.worker_task``. Returns its import and task seconds and the
    modules of ``PYTHON_CONTROL`` it loaded (``imports_python_control``: any)."""
    from indindo.diagrams import registry

    from .studies.plan import plan_sweep, task_arguments
    from .studies.sweep_file import parse_sweep

    spec = parse_sweep(_WORKER_SWEEP.format(controllers=",".join(registry.keys()),
                                            duration=duration))
    plan = plan_sweep(spec)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "task.pickle"
        path.write_bytes(pickle.dumps(task_arguments(plan, plan.tasks[0])))
        t = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", _WORKER_CHILD, str(path),
                               ",".join(PYTHON_CONTROL)], capture_output=True, text=True,
                              check=True, env=warm_environment())
        wall = time.perf_counter() - t
    figures = json.loads(done.stdout.strip().splitlines()[-1])
    return dict(figures, wall_s=wall, imports_python_control=bool(figures["loaded"]))


def kernel_group(module: str, qualname: str, law_steps: dict[tuple[str, str], str]) -> str:
    """The group a compiled kernel's time is counted in: ``"engine module <law>"`` (a
    law's generated module), ``"block kernels <law>"``, ``"law step <law>"`` (its
    ``(module, qualname)`` in ``law_steps``), else ``"shared: <module>"``."""
    for prefix, what in (("indindo_engine_law_", "engine module"),
                         ("indindo_engine_blocks_", "block kernels")):
        if module.startswith(prefix):
            key = module[len(prefix):]
            if what == "block kernels":
                key = key.rpartition("_")[0]  # the digest follows the key
            return f"{what} {key}"
    law = law_steps.get((module, qualname))
    if law is not None:
        return f"law step {law}"
    return f"shared: {module.removeprefix('indindo.')}"


def exclusive_times(events: Iterable[tuple[float, str, bool]]) -> dict[str, float]:
    """Seconds each name spent compiling itself, from ``(time, name, is_start)`` events
    of nested compiles (numba compiles a callee while it types its caller): a compile's
    duration less the durations of the compiles nested in it."""
    own: dict[str, float] = {}
    stack: list[list] = []  # [name, start, time of the nested compiles]
    for t, name, start in sorted(events, key=lambda e: e[0]):
        if start:
            stack.append([name, t, 0.0])
            continue
        if not stack or stack[-1][0] != name:
            raise ValueError(f"compile events not nested: {name!r} ends out of turn")
        name, t0, nested = stack.pop()
        own[name] = own.get(name, 0.0) + (t - t0) - nested
        if stack:
            stack[-1][2] += t - t0
    if stack:
        raise ValueError(f"compile of {stack[-1][0]!r} never ended")
    return own


_COLD_CHILD = """
import json, sys, time
from dataclasses import replace
from numba.core import event
from indindo.analysis.bench_startup import exclusive_times, kernel_group
from indindo.analysis.campaign.cases import paper_cases
from indindo.analysis.campaign.run import run_campaign
from indindo.blocks.parameters import DEFAULT_SETTINGS
from indindo.diagrams import registry
from indindo.diagrams.fast import prepare_lane_blocks

laws = sys.argv[1].split(",")
law_steps = {(e.law_step.py_func.__module__, e.law_step.py_func.__qualname__): e.key
             for e in registry.entries()}
blocks = {}
for law in laws:
    t = time.perf_counter()
    prepare_lane_blocks([law], DEFAULT_SETTINGS)
    blocks[law] = time.perf_counter() - t
settings = replace(DEFAULT_SETTINGS, duration=0.002, steady_state_start=0.001)
phases, groups, counts = {}, {}, {}
for vehicle in ("paper", "realistic"):
    t = time.perf_counter()
    with event.install_recorder("numba:compile") as recorder:
        run_campaign(paper_cases(["bad_sensors"]), settings.with_vehicle(vehicle),
                     controllers=laws, reference=laws[0], reps=1)
    phases[vehicle] = time.perf_counter() - t
    events, names = [], {}
    for t, ev in recorder.buffer:
        f = ev.data["dispatcher"].py_func
        name = f"{f.__module__}.{f.__qualname__}"
        names[name] = kernel_group(f.__module__, f.__qualname__, law_steps)
        events.append((t, name, ev.is_start))
    groups[vehicle], counts[vehicle] = {}, {}
    for name, seconds in exclusive_times(events).items():
        g = names[name]
        groups[vehicle][g] = groups[vehicle].get(g, 0.0) + seconds
        counts[vehicle][g] = counts[vehicle].get(g, 0) + 1
print(json.dumps({"block_kernels_s": blocks, "campaign_s": phases, "groups_s": groups,
                  "kernels": counts}))
"""


def cold_compile(laws: Sequence[str] | None = None, *, cold: bool = True) -> dict:
    """Where the cold JIT compile time goes, in a child with an empty numba cache
    (``cold=False``: the same child on this environment's cache, which compiles only
    what is missing there).

    The child first compiles each law's lane-block kernels alone (``block_kernels_s``:
    the wall time of the engine's compile child, its start included), then runs a tiny
    campaign of ``laws`` (default every registered) on the paper's and then on the
    realistic vehicle (``campaign_s``, per vehicle), recording numba's compile events:
    ``groups_s[vehicle]`` the compile seconds per ``kernel_group`` (each kernel's own
    time, the compiles nested in it counted where they belong), ``kernels[vehicle]`` how
    many kernels each group compiled. ``total_s`` is the child's wall time.
    """
    from indindo.diagrams import registry

    keys = tuple(registry.keys() if laws is None else laws)
    with tempfile.TemporaryDirectory() as cache:
        env = warm_environment({"NUMBA_CACHE_DIR": cache} if cold else None)
        t = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", _COLD_CHILD, ",".join(keys)], env=env,
                              capture_output=True, text=True, check=True)
        total = time.perf_counter() - t
    figures = json.loads(done.stdout.strip().splitlines()[-1])
    return dict(figures, laws=list(keys), total_s=total)


_WARM_CHILD = """
import json, sys, time
t0 = time.perf_counter()
import numpy
t_numpy = time.perf_counter()
import numba
from numba.core import caching
t_numba = time.perf_counter()
loads = []
load_overload = caching.Cache.load_overload


def timed(self, sig, target_context):
    t = time.perf_counter()
    try:
        return load_overload(self, sig, target_context)
    finally:
        loads.append((self._py_func.__module__, self._py_func.__qualname__,
                      time.perf_counter() - t))


caching.Cache.load_overload = timed
from indindo.analysis.bench_startup import kernel_group
from indindo.analysis.cli import main
from indindo.diagrams import registry
t_cli = time.perf_counter()
code = main(["campaign", "--vehicle", sys.argv[2], "--duration", "0.01", "--reps", "1",
             "--out", sys.argv[1]])
t_end = time.perf_counter()
manifest = json.load(open(sys.argv[1] + "/manifest.json"))
law_steps = {(e.law_step.py_func.__module__, e.law_step.py_func.__qualname__): e.key
             for e in registry.entries()}
groups = {}
for module, qualname, seconds in loads[1:]:
    g = kernel_group(module, qualname, law_steps)
    groups[g] = groups.get(g, 0.0) + seconds
print(json.dumps({"code": code, "numpy_s": t_numpy - t0, "numba_s": t_numba - t_numpy,
                  "cli_s": t_cli - t_numba, "command_s": t_end - t_cli,
                  "run_s": manifest["wall_time_s"],
                  "first_load_s": loads[0][2] if loads else 0.0,
                  "loads": len(loads), "loads_s": sum(s for _, _, s in loads),
                  "load_groups_s": groups}))
"""


def warm_start(vehicle: str = "paper") -> dict:
    """Where a warm command's start-up goes: a tiny campaign (0.01 s, one realisation) as
    ``indindo campaign`` runs it, in a child: the seconds of importing numpy, numba, the
    CLI; the command's seconds (``command_s``) and the run's its manifest records
    (``run_s``, which includes the cache loads);
    numba's cache loads (``loads`` kernels in ``loads_s``; the first, ``first_load_s``,
    initialises numba's compiler, the others per ``kernel_group`` in ``load_groups_s``).
    """
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", _WARM_CHILD, tmp, vehicle],
                              capture_output=True, text=True, check=True,
                              env=warm_environment())
        wall = time.perf_counter() - t
    return dict(json.loads(done.stdout.strip().splitlines()[-1]), wall_s=wall, vehicle=vehicle)


def _verdict(value: float, target: float, below: bool = True, strict: bool = False) -> str:
    """``"met"`` or ``"not met"``: ``value`` against ``target`` (at most it, or under it
    with ``strict``; at least it with ``below=False``)."""
    if below:
        ok = value < target if strict else value <= target
    else:
        ok = value >= target
    return "met" if ok else "not met"


def report(info: dict, *, cold: bool = True, rounds: int = 3) -> None:
    """Measure the start-up figures into ``info`` (``info["startup"]``) and print them."""
    figures: dict = {}
    info["startup"] = figures
    print("\n7. start-up: commands in fresh processes, the JIT cache warm")
    versus = figures["controllers"] = controllers_against_control(rounds=max(5, rounds))
    target = STARTUP_TARGETS["controllers_over_import_control"]
    print(f"   indindo controllers {fixed(versus['controllers_s'], 2)} s against "
          f"{fixed(versus['import_control_s'], 2)} s for python -c \"import control\", median "
          f"of {versus['rounds']} alternated: x{fixed(versus['ratio'], 2)} (target <= "
          f"{target}: {_verdict(versus['ratio'], target)})")
    runs = figures["campaigns"] = campaign_commands(rounds=rounds)
    paper, realistic = runs["paper"], runs["realistic"]
    target = STARTUP_TARGETS["paper_campaign_s"]
    for name, row in (("paper", paper), ("realistic", realistic)):
        print(f"   indindo campaign --vehicle {name:<9}: {fixed(row['wall_s'], 2)} s wall, "
              f"{fixed(row['run_s'], 2)} s in the run (manifest: set-up, cache loads, "
              f"stepping), {fixed(row['outside_run_s'], 2)} s outside it; {row['runs']} runs, "
              f"median of {runs['rounds']} alternated")
    print(f"   paper campaign as a command: target < {target} s: "
          f"{_verdict(paper['wall_s'], target, strict=True)}; realistic / paper: "
          f"x{fixed(runs['realistic_over_paper'], 2)} (target <= "
          f"{STARTUP_TARGETS['realistic_over_paper']}: "
          f"{_verdict(runs['realistic_over_paper'], STARTUP_TARGETS['realistic_over_paper'])})")
    at_limit = percent(realistic["at_limit"], 1, signed=False)
    print(f"   the realistic runs have a rotor at a limit in {at_limit} of their steps (mean "
          f"over the runs that completed): each of those steps allocates by the box solve's "
          f"active-set iterations (MODEL.md S16), which the paper's model never runs")
    warm = figures["warm_start"] = warm_start()
    other = warm["command_s"] - warm["run_s"]
    print(f"   where a warm start goes (a 0.01 s paper campaign in a child, "
          f"{fixed(warm['wall_s'], 2)} s): numpy {fixed(warm['numpy_s'], 2)} s, numba "
          f"{fixed(warm['numba_s'], 2)} s, the CLI's modules {fixed(warm['cli_s'], 2)} s; "
          f"numba's first cache load (its compiler's set-up) {fixed(warm['first_load_s'], 2)} "
          f"s and {warm['loads'] - 1} more cached kernels "
          f"{fixed(warm['loads_s'] - warm['first_load_s'], 2)} s, within the run's "
          f"{fixed(warm['run_s'], 2)} s; the command outside the run {fixed(other, 2)} s")
    worker = figures["worker"] = worker_first_task()
    loaded = ", ".join(worker["loaded"]) or "none of them"
    print(f"   a Dask worker's first task (fresh process, every law): "
          f"{fixed(worker['wall_s'], 2)} s; python-control, matplotlib, scipy.signal, "
          f"scipy.stats loaded: {loaded} (target: none: "
          f"{'not met' if worker['imports_python_control'] else 'met'})")
    if not cold:
        return
    compile_ = figures["cold_compile"] = cold_compile()
    blocks = compile_["block_kernels_s"]
    print(f"   cold compile (empty numba cache, a child, every law): "
          f"{fixed(compile_['total_s'], 1)} s in all")
    print("     lane-block kernels (the compile child of each law, its start included): "
          + ", ".join(f"{k} {fixed(v, 1)} s" for k, v in blocks.items()))
    for vehicle, seconds in compile_["campaign_s"].items():
        groups = compile_["groups_s"][vehicle]
        print(f"     a tiny campaign on the {vehicle} vehicle then: {fixed(seconds, 1)} s, "
              f"of which numba compiled {fixed(sum(groups.values()), 1)} s, by group:")
        for group, own in sorted(groups.items(), key=lambda kv: -kv[1]):
            n = compile_["kernels"][vehicle][group]
            print(f"       {group:<44} {fixed(own, 1):>7} s  "
                  f"({n} kernel{'' if n == 1 else 's'})")
