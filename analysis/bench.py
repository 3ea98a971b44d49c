"""``indindo bench`` (``make bench``): engine speed, campaign wall time, scaling, memory.

Every figure is measured on the machine that runs it; nothing here is asserted in a
test. The full campaign runs in child processes so that its peak memory (max RSS) and
its cold start (an empty numba cache) are measured on their own: once for the paper's
pair and once for every registered law. The fast engine is registry-driven, so the speed
per lane-step is measured for the paper's pair at 40 lanes and for each law alone, and
the cost of the realistic-vehicle options (MODEL.md S16) per lane-step: every option off
(the paper's model) against every option on (the realistic preset), each option alone, and
the preset with each of its options off in turn, in the same process, interleaved, every
variant in lane blocks.

How the cost scales with the batch: microseconds per lane-step at 1, 64, 1000 and 10^4
lanes (about 10^7 lane-steps each, so fewer steps for the larger batches), split into the
lanes' set-up and the stepping. Floating-point operations per lane-step are counted by
executing one step of the very kernels in plain Python (numba's ``DISABLE_JIT``) on floats
that count every add, subtract, multiply, divide, square root and transcendental call
(``flop_count``; a transcendental weighs ``TRANSCENDENTAL_FLOPS``); the achieved GFLOP/s
are that count over the measured time, against the machine's peak: a large numpy matrix
product (the practical peak) and cores x clock x double-precision flops per cycle from the
CPU flags (``machine_peak``). The same 64 lanes stepped in lane blocks and lane by lane,
alternated, show what the vector loop buys (``blocks_against_lanes``).

The start-up figures (commands in fresh processes, a Dask worker's first task, where a warm
start and a cold compile spend their time) come from ``analysis.bench_startup``; the cost
per lane-step of the flyable campaign beside the paper's from ``analysis.bench_flyable``.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import re
import platform
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Sequence

from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES, Settings
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS

from .format import fixed, scientific
from .outputs import atomic_write

__all__ = ["BASELINE_CONTROL_US_PER_STEP", "BASELINE_PAPER_CAMPAIGN_S",
           "BASELINE_US_PER_LANE_STEP_40", "FLOPS_PER_CYCLE", "LANE_COUNTS", "LANE_STEPS",
           "SPEED_CASE", "SWEEP_BENCH_DURATION", "SWEEP_BENCH_POINTS", "TRANSCENDENTAL_FLOPS",
           "blocks_against_lanes", "configure", "draw_cost", "flop_count", "ir_flop_count",
           "ir_flops", "lane_counts", "lane_scaling", "machine_peak", "per_lane_step", "per_law",
           "run", "speed_ratio", "sweep_overhead", "vehicle_cost", "vehicle_variants"]

#: the paper pair's figures on a quiet 2-core machine before the engine followed the
#: registry: the registry-driven engine is to be no slower
BASELINE_US_PER_LANE_STEP_40 = 0.28
BASELINE_PAPER_CAMPAIGN_S = 6.5
#: python-control's step of the paper pair measured with that baseline (section 2's
#: figure then): the speed of the machine at the time, for comparing across machines
BASELINE_CONTROL_US_PER_STEP = 514.0
SPEED_CASE = "combined_stress"
#: the batch sizes of ``lane_counts`` and the lane-steps each one runs
LANE_COUNTS = (1, 64, 1000, 10**4)
LANE_STEPS = 10**7
#: flops one transcendental call (sin, cos, exp, log, ...) is counted as: a libm
#: evaluation is a polynomial of about ten fused multiply-adds
TRANSCENDENTAL_FLOPS = 20
#: double-precision flops per cycle and core by the widest vector unit in the CPU flags,
#: two fused multiply-add units assumed (AVX-512: 2 x 8 x 2)
FLOPS_PER_CYCLE = (("avx512f", 32), ("fma", 16), ("avx", 8), ("sse2", 4))

# the child process: the full campaign of the given controllers, timed, printing JSON
_CHILD = """
import json, resource, sys, time
from dataclasses import replace
t0 = time.perf_counter()
from indindo.analysis.campaign.cases import paper_cases
from indindo.analysis.campaign.run import run_campaign
from indindo.blocks.parameters import DEFAULT_SETTINGS
t1 = time.perf_counter()
tiny = sys.argv[1] == "tiny"
controllers = sys.argv[2].split(",")
settings = replace(DEFAULT_SETTINGS, duration=0.01) if tiny else DEFAULT_SETTINGS
res = run_campaign(paper_cases(), settings, controllers=controllers,
                   reps=1 if tiny else None, seed=0)
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "campaign_s": t2 - t1, "lanes": res.n_lanes,
                  "controllers": list(res.controllers),
                  "max_rss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


# the child process: one lane-step of the kernels in plain Python on counting floats
_FLOP_CHILD = r"""
import json
import math
import sys

import numba.core.config

# every kernel runs as plain Python, on the counting floats below: numba compiles nothing
numba.core.config.DISABLE_JIT = True

from indindo.blocks import _jit  # noqa: E402


def _marked(flags):
    '''A decorator set of blocks._jit that leaves the function as it is, with the
    ``py_func`` of a compiled one: the engine reads the law steps' ``py_func`` (its
    generated step imports them, its cache digests their source).'''
    def decorate(f):
        f = flags(f)
        if not hasattr(f, "py_func"):
            f.py_func = f
        return f
    return decorate


# before any kernel module is imported: each takes its decorator from blocks._jit
for _name in _jit.__all__:
    setattr(_jit, _name, _marked(getattr(_jit, _name)))
COUNT = dict.fromkeys(("add", "mul", "div", "sqrt", "transcendental"), 0)


class Counted(float):
    '''A float that counts the arithmetic done on it.'''

    __slots__ = ()


def _op(name, kind):
    base = getattr(float, name)

    def op(a, b):
        r = base(a, b)
        if r is NotImplemented:
            return r
        COUNT[kind] += 1
        return Counted(r)
    return op


for _name, _kind in (("add", "add"), ("sub", "add"), ("mul", "mul"), ("truediv", "div"),
                     ("pow", "mul")):
    setattr(Counted, f"__{_name}__", _op(f"__{_name}__", _kind))
    setattr(Counted, f"__r{_name}__", _op(f"__r{_name}__", _kind))
Counted.__neg__ = lambda a: Counted(-float(a))
Counted.__abs__ = lambda a: Counted(abs(float(a)))


def _math(name, kind):
    base = getattr(math, name)

    def f(*a):
        COUNT[kind] += 1
        return Counted(base(*(float(v) for v in a)))
    return f


math.sqrt = _math("sqrt", "sqrt")
for _name in ("sin", "cos", "tan", "exp", "log", "atan2", "acos", "asin", "atan", "tanh"):
    setattr(math, _name, _math(_name, "transcendental"))

import numpy as np  # noqa: E402


def counted(v):
    if isinstance(v, np.ndarray) and v.dtype == float:
        out = np.empty(v.shape, dtype=object)
        out.flat[:] = [Counted(e) for e in v.flat]
        return out
    if isinstance(v, float) and not isinstance(v, bool):
        return Counted(v)
    if isinstance(v, tuple) and not hasattr(v, "_fields"):
        return tuple(counted(e) for e in v)
    if hasattr(v, "_fields"):
        return type(v)(*(counted(e) for e in v))
    return v


from indindo.blocks.exogenous import ExogenousSource  # noqa: E402
from indindo.blocks.parameters import CASES, PAPER_CASES, DEFAULT_SETTINGS  # noqa: E402
from indindo.blocks.reference import lissajous  # noqa: E402
from indindo.diagrams import fast, registry  # noqa: E402
from indindo.diagrams.fast import layout as slots  # noqa: E402
from indindo.diagrams.registry import S_OWN, S_W  # noqa: E402

controller, case_name, vehicle, n_warm = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
settings = DEFAULT_SETTINGS.with_vehicle(vehicle)
case = CASES[case_name]
index = [c.name for c in PAPER_CASES].index(case_name)
entry = registry.get(controller)
layout = fast._layout(entry, settings)
src = ExogenousSource(case.wind, case.sensor, settings.sample_time, 0, index, 0)
v_wind, n_acc, n_gyro = src.take(n_warm + 1)
exo_all = np.zeros((n_warm + 1, fast.N_EXO))
exo_all[:, slots.EXO_V_WIND:slots.EXO_V_WIND_END] = v_wind
exo_all[:, slots.EXO_N_ACC:slots.EXO_N_ACC_END] = n_acc
exo_all[:, slots.EXO_N_GYRO:slots.EXO_N_GYRO_END] = n_gyro
x = counted(fast.initial_loop_state(controller, settings, case, exo_all[0]))
lanes = fast.lane_parameters([controller], [case], settings)
c = counted(fast.shared_parameters(settings, controller))
p = counted(entry.pack(settings))
z = lambda *shape: counted(np.zeros(shape))  # noqa: E731
xn = z(layout.n_states)
y = z(S_OWN + entry.n_out + entry.n_scratch)
work, box_work = z(*slots.PLANT_WORK_SHAPE), z(*slots.BOX_WORK_SHAPE)
box_status = np.zeros(fast.BOX_STATUS, dtype=np.int64)
sums = z(fast.N_SUMS + fast.N_VEHICLE_SUMS)
w_ref, pair_sums = z(1, 1, 6), z(1)
ref = z(24)
mass, drag = Counted(lanes.mass[0]), Counted(lanes.drag[0])
inertia, inertia_inv = counted(lanes.inertia[0]), counted(lanes.inertia_inv[0])
bias_acc, bias_gyro = Counted(lanes.bias_acc[0]), Counted(lanes.bias_gyro[0])
c0, c1 = layout.c0, layout.c1
per_step = []
reference = None
for k in range(n_warm + 1):
    exo = counted(exo_all[k])
    before = dict(COUNT)
    rp = c.reference
    lissajous(k * c.sample_time, rp[0], rp[1], rp[2], rp[3], rp[4], rp[5], ref)
    mid = dict(COUNT)
    fast.sense_and_track(k, ref, x, exo, mass, drag, bias_acc, bias_gyro, c, xn, y)
    entry.law_step(x[c0:c1], xn[c0:c1], y, p, y[S_W:S_W + 6], y[S_OWN:])
    fast.allocate_and_fly(x, exo, mass, inertia, inertia_inv, drag, c, work, box_work,
                          box_status, xn, y)
    fast.finish_step(k, 0, 0, c1, entry.n_out, c, xn, y, work, sums, 0, 0, w_ref, pair_sums, -1,
                     1, None)
    for i in range(c1):
        x[i] = xn[i]
    reference = {key: mid[key] - before[key] for key in COUNT}
    per_step.append({key: COUNT[key] - mid[key] for key in COUNT})
print(json.dumps({"lane": per_step[-1], "reference": reference, "steps": n_warm + 1}))
"""


def _child_campaign(env_extra: dict | None = None, tiny: bool = False,
                    controllers: Sequence[str] = PAPER_CONTROLLERS) -> dict:
    """The paper's campaign (``tiny``: 0.01 s, one realisation) in a child process.

    Returns its import and campaign wall times [s], lanes, controllers and max RSS [KiB].
    """
    env = dict(os.environ, **(env_extra or {}))
    cmd = [sys.executable, "-c", _CHILD, "tiny" if tiny else "full", ",".join(controllers)]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _speed_case(case_name: str):
    return CASES[case_name], [c.name for c in PAPER_CASES].index(case_name)


def per_lane_step(controllers: Sequence[str] = PAPER_CONTROLLERS, n_lanes: int = 40,
                  n_steps: int = 10000, case_name: str = SPEED_CASE,
                  settings: Settings = DEFAULT_SETTINGS,
                  lane_blocks: bool | None = None) -> dict:
    """Fast-engine microseconds per lane-step of ``n_lanes`` lanes (the controllers in turn).

    The lanes are realisations of one case, every controller on each (common random
    numbers, as in a campaign), under ``settings`` (the vehicle options among them),
    stepped as ``run_lanes``' ``lane_blocks`` says; the kernels are compiled before the
    clock starts. ``diverged`` counts the lanes that stopped early (their remaining steps
    cost nothing, so the figure is then low).
    """
    from indindo.diagrams.fast import run_lanes

    lanes = _lanes_of(controllers, n_lanes, case_name)
    run_lanes(lanes, settings, n_steps=2, lane_blocks=lane_blocks)  # JIT warm-up
    t = time.perf_counter()
    res = run_lanes(lanes, settings, n_steps=n_steps, reference=controllers[0],
                    lane_blocks=lane_blocks)
    wall = time.perf_counter() - t
    return {"controllers": list(controllers), "lanes": n_lanes, "n_steps": n_steps,
            "wall_s": wall, "us_per_lane_step": wall / (n_lanes * n_steps) * 1e6,
            "diverged": sum(d is not None for d in res.diverged_at)}


def _lanes_of(controllers: Sequence[str], n_lanes: int, case_name: str) -> list:
    from indindo.diagrams.fast import Lane

    case, index = _speed_case(case_name)
    return [Lane(controllers[i % len(controllers)], case, index, i // len(controllers))
            for i in range(n_lanes)]


def lane_counts(counts: Sequence[int] = LANE_COUNTS, lane_steps: int = LANE_STEPS,
                controllers: Sequence[str] = PAPER_CONTROLLERS, case_name: str = SPEED_CASE,
                settings: Settings = DEFAULT_SETTINGS) -> list[dict]:
    """Microseconds per lane-step at each batch size of ``counts``, ``lane_steps`` each.

    The lanes are realisations of one case, every controller on each (as in
    ``per_lane_step``); ``n_steps = max(1, round(lane_steps / lanes))``. Besides the whole
    wall time (``us_per_lane_step``) each row gives the lanes' set-up (parameters,
    streams, initial states: ``setup_s``) and the stepping alone
    (``step_us_per_lane_step``), and the chunk length the engine chose.
    """
    from indindo.diagrams.fast import run_lanes

    run_lanes(_lanes_of(controllers, 2 * len(controllers), case_name), settings,
              n_steps=2)  # JIT warm-up
    rows = []
    for n in counts:
        n_steps = max(1, round(lane_steps / n))
        lanes = _lanes_of(controllers, n, case_name)
        gc.collect()  # not the engine's: the collection the new lanes would start
        t = time.perf_counter()
        res = run_lanes(lanes, settings, n_steps=n_steps, reference=controllers[0])
        wall = time.perf_counter() - t
        step_s = wall - res.setup_time
        rows.append({"lanes": n, "n_steps": n_steps, "wall_s": wall, "setup_s": res.setup_time,
                     "chunk": res.chunk,
                     "us_per_lane_step": wall / (n * n_steps) * 1e6,
                     "step_us_per_lane_step": step_s / (n * n_steps) * 1e6,
                     "diverged": sum(d is not None for d in res.diverged_at)})
    return rows


def blocks_against_lanes(n_lanes: int = 64, n_steps: int = 20000, rounds: int = 3,
                         controllers: Sequence[str] = PAPER_CONTROLLERS,
                         case_name: str = SPEED_CASE) -> dict:
    """Microseconds per lane-step of the same batch stepped in lane blocks and lane by lane
    (``run_lanes(lane_blocks=...)``), the two alternating ``rounds`` times (a drifting
    machine slows both alike); the fastest of each, and the ratio."""
    from indindo.diagrams.fast import run_lanes

    lanes = _lanes_of(controllers, n_lanes, case_name)
    for blocks in (True, False):  # JIT warm-up
        run_lanes(lanes, DEFAULT_SETTINGS, n_steps=2, lane_blocks=blocks)
    times: dict[bool, list[float]] = {True: [], False: []}
    for _ in range(rounds):
        for blocks in (True, False):
            res = run_lanes(lanes, DEFAULT_SETTINGS, n_steps=n_steps, lane_blocks=blocks,
                            reference=controllers[0])
            times[blocks].append((res.wall_time - res.setup_time) / (n_lanes * n_steps) * 1e6)
    best = {k: min(v) for k, v in times.items()}
    return {"lanes": n_lanes, "n_steps": n_steps, "rounds": rounds,
            "blocks_us_per_lane_step": best[True], "lanes_us_per_lane_step": best[False],
            "speedup": best[False] / best[True]}


def draw_cost(n_steps: int = 100_000, rounds: int = 3, case_name: str = SPEED_CASE) -> dict:
    """Microseconds per step of one realisation's wind and noise (9 standard normals and
    the wind process): ``ExogenousSource.take_into``, the compiled PCG64 streams the engine
    draws from, against NumPy's own generators drawing the same normals alone (no wind
    process), alternated ``rounds`` times; the fastest of each."""
    import numpy as np

    from indindo.blocks.exogenous import (ACC_NOISE_COLUMNS, GYRO_NOISE_COLUMNS, N_EXOGENOUS,
                                          WIND_COLUMNS, ExogenousSource)

    case, index = _speed_case(case_name)
    exo = np.zeros((n_steps, N_EXOGENOUS))
    times: dict[str, list[float]] = {"compiled": [], "numpy": []}
    for r in range(rounds + 1):  # the first round compiles and warms up
        src = ExogenousSource(case.wind, case.sensor, DEFAULT_SETTINGS.sample_time, 0, index, r)
        t = time.perf_counter()
        src.take_into(exo[:, WIND_COLUMNS], exo[:, ACC_NOISE_COLUMNS], exo[:, GYRO_NOISE_COLUMNS])
        compiled = time.perf_counter() - t
        rngs = [np.random.default_rng([0, index, r, j]) for j in range(3)]
        t = time.perf_counter()
        for rng in rngs:
            rng.standard_normal((n_steps, 3))
        numpy_s = time.perf_counter() - t
        if r:
            times["compiled"].append(compiled / n_steps * 1e6)
            times["numpy"].append(numpy_s / n_steps * 1e6)
    best = {k: min(v) for k, v in times.items()}
    return {"n_steps": n_steps, "rounds": rounds, "compiled_us_per_step": best["compiled"],
            "numpy_us_per_step": best["numpy"], "speedup": best["numpy"] / best["compiled"]}


def flop_count(controller: str, case_name: str = SPEED_CASE, vehicle: str = "paper",
               warm_steps: int = 3) -> dict:
    """Floating-point operations of one lane-step of ``controller``, counted.

    A child process runs the engine's step (``sense_and_track``, the law step,
    ``allocate_and_fly``, ``finish_step``, as ``advance`` calls them for a paired lane)
    in plain Python on floats that count their operations, for ``warm_steps + 1`` steps
    from the initial state, and reports the last step. ``lane`` holds the counts by kind
    (add: additions and subtractions, mul, div, sqrt, transcendental), ``flops`` their sum
    with a transcendental weighing ``TRANSCENDENTAL_FLOPS``; ``reference`` is the
    reference trajectory's step, computed once per step for all lanes.
    """
    cmd = [sys.executable, "-c", _FLOP_CHILD, controller, case_name, vehicle, str(warm_steps)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    counts = json.loads(out.stdout.strip().splitlines()[-1])

    def flops(c):
        return (c["add"] + c["mul"] + c["div"] + c["sqrt"]
                + TRANSCENDENTAL_FLOPS * c["transcendental"])
    return {"controller": controller, "vehicle": vehicle, "lane": counts["lane"],
            "flops": flops(counts["lane"]), "reference": counts["reference"],
            "reference_flops": flops(counts["reference"])}


def ir_flops(ir: str) -> dict:
    """Floating-point instructions of an LLVM IR text, each counted once.

    ``counts``: ``fadd``, ``fsub``, ``fmul``, ``fdiv`` on doubles (a ``<n x double>``
    vector instruction counts n) and calls of ``llvm.sqrt`` / ``sin`` / ``cos`` / ``exp`` /
    ``log`` / ``pow``; ``flops``: their sum, a transcendental call weighing
    ``TRANSCENDENTAL_FLOPS``.
    """
    counts: dict[str, int] = {}
    for m in re.finditer(r"= (fadd|fsub|fmul|fdiv)(?: [a-z]+)* (?:<(\d+) x double>|double) ", ir):
        counts[m.group(1)] = counts.get(m.group(1), 0) + int(m.group(2) or 1)
    for m in re.finditer(r"call [^@\n]*@(?:llvm\.)?(sqrt|sin|cos|exp|log|pow)(?:\.f64)?\(", ir):
        counts[m.group(1)] = counts.get(m.group(1), 0) + 1
    arith = sum(counts.get(k, 0) for k in ("fadd", "fsub", "fmul", "fdiv", "sqrt"))
    calls = sum(counts.get(k, 0) for k in ("sin", "cos", "exp", "log", "pow"))
    return {"counts": counts, "flops": arith + TRANSCENDENTAL_FLOPS * calls}


# the child process: compile one lane-step function afresh and count its IR
_IR_CHILD = """
import json, sys
import numpy as np
from indindo.analysis.bench import ir_flops
from indindo.blocks.parameters import Case, DEFAULT_SETTINGS
from indindo.diagrams import registry
from indindo.diagrams.fast import engine, fast_step, lane_layout
from indindo.diagrams.fast.layout import N_EXO
controller = sys.argv[1]
n = lane_layout(controller, DEFAULT_SETTINGS).n_states
fast_step(controller, DEFAULT_SETTINGS, Case("ir"), np.ones(n), np.zeros(N_EXO))
ir = "\\n".join(engine(registry.get(controller)).step.inspect_llvm().values())
print(json.dumps(ir_flops(ir)))
"""


def ir_flop_count(controller: str) -> dict:
    """``ir_flops`` of numba's LLVM IR of ``engine(entry).step`` (one lane-step, the
    paper's model): a static figure, every instruction once, that includes the branches
    a run does not take (the vehicle options) and counts a loop body once. Compiled
    afresh in a child process with an empty numba cache (cached code has no IR).
    """
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = subprocess.run([sys.executable, "-c", _IR_CHILD, controller], env=env,
                             capture_output=True, text=True, check=True)
    return {"controller": controller, **json.loads(out.stdout.strip().splitlines()[-1])}


def machine_peak(matmul_size: int = 2048, repeats: int = 3) -> dict:
    """The machine's double-precision peak [GFLOP/s], two ways.

    ``matmul_gflops``: ``2 n^3`` over the fastest of ``repeats`` numpy ``n x n`` matrix
    products (BLAS on every core: the practical peak). ``nominal_gflops``: cores x clock
    (``/proc/cpuinfo``) x flops per cycle of the widest vector unit among the CPU flags
    (``FLOPS_PER_CYCLE``); None when the system does not say.
    """
    import numpy as np

    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((2, matmul_size, matmul_size))
    best = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - t)
    out = {"matmul_size": matmul_size, "matmul_gflops": 2 * matmul_size**3 / best / 1e9,
           "cores": os.cpu_count(), "ghz": None, "flops_per_cycle": None,
           "nominal_gflops": None}
    try:
        info = Path("/proc/cpuinfo").read_text()
    except OSError:
        return out
    mhz = re.findall(r"^cpu MHz\s*:\s*([0-9.]+)", info, re.M)
    flags = set(next(iter(re.findall(r"^flags\s*:(.*)$", info, re.M)), "").split())
    per_cycle = next((n for flag, n in FLOPS_PER_CYCLE if flag in flags), None)
    if mhz and per_cycle:
        ghz = max(float(m) for m in mhz) / 1000
        out.update(ghz=ghz, flops_per_cycle=per_cycle,
                   nominal_gflops=out["cores"] * ghz * per_cycle)
    return out


def vehicle_variants() -> dict[str, Settings]:
    """The settings whose cost ``vehicle_cost`` measures: every option off, every option on
    (the realistic preset), each registered vehicle option alone
    (``diagrams.vehicle_options.alone_variants``), and the realistic preset with each of its
    options off in turn (``"all on, <option> off (realistic)"``: what that option costs
    within the realistic vehicle)."""
    from indindo.blocks.vehicle import REALISTIC_VEHICLE
    from indindo.diagrams import vehicle_options

    return {"all off (paper)": DEFAULT_SETTINGS.with_vehicle("paper"),
            "all on (realistic)": DEFAULT_SETTINGS.with_vehicle("realistic"),
            **{label: DEFAULT_SETTINGS.with_vehicle(vehicle)
               for label, vehicle in vehicle_options.alone_variants().items()},
            **{f"all on, {e.label} off (realistic)":
               DEFAULT_SETTINGS.with_vehicle(e.write(REALISTIC_VEHICLE, e.off))
               for e in vehicle_options.entries() if e.is_on(REALISTIC_VEHICLE)}}


def vehicle_cost(controllers: Sequence[str] = PAPER_CONTROLLERS, n_lanes: int = 40,
                 n_steps: int = 10000, case_name: str = SPEED_CASE,
                 repeats: int = 3, lane_blocks: bool | None = None) -> dict:
    """Microseconds per lane-step under each of ``vehicle_variants``, measured in turn
    ``repeats`` times (the fastest of each kept: the least disturbed by other load).
    ``lane_blocks=True`` steps every variant in lane blocks (compiling the block kernels
    the cache lacks first), so that the variants compare like with like; by default a
    variant whose layout is no preset's steps lane by lane until its kernels are compiled.

    Returns ``{"variants": {name: per_lane_step figures}, "on_over_off": ratio}``.
    """
    variants = vehicle_variants()
    best: dict[str, dict] = {}
    for _ in range(repeats):
        for name, settings in variants.items():
            row = per_lane_step(controllers, n_lanes, n_steps, case_name, settings,
                                lane_blocks)
            if name not in best or row["us_per_lane_step"] < best[name]["us_per_lane_step"]:
                best[name] = row
    off = best["all off (paper)"]["us_per_lane_step"]
    return {"case": case_name, "lanes": n_lanes, "n_steps": n_steps, "repeats": repeats,
            "lane_blocks": lane_blocks, "variants": best,
            "on_over_off": best["all on (realistic)"]["us_per_lane_step"] / off}


def per_law(controllers: Sequence[str] | None = None, n_lanes: int = 40,
            n_steps: int = 10000, case_name: str = SPEED_CASE) -> dict[str, float]:
    """Microseconds per lane-step of each law alone at ``n_lanes`` lanes (every registered)."""
    keys = registry.keys() if controllers is None else tuple(controllers)
    return {k: per_lane_step((k,), n_lanes, n_steps, case_name)["us_per_lane_step"]
            for k in keys}


def speed_ratio(case_name: str = SPEED_CASE, n_steps: int = 10000,
                control_steps: int = 2000) -> dict:
    """Seconds per lane-step of the two engines on the paper's pair and the same case.

    The control engine (milliseconds per step) runs ``control_steps`` steps, the fast
    engine ``n_steps``; a lane-step costs the same at any horizon.
    """
    from indindo.diagrams.fast import simulate_fast
    from indindo.diagrams.simulate import simulate_control

    case, index = _speed_case(case_name)
    for controller in PAPER_CONTROLLERS:  # JIT warm-up: each law's kernels loaded
        simulate_fast(controller, case, DEFAULT_SETTINGS, case_index=index, n_steps=10)
    simulate_control(PAPER_CONTROLLERS[0], case, DEFAULT_SETTINGS, case_index=index, n_steps=5)
    t = time.perf_counter()
    for controller in PAPER_CONTROLLERS:
        simulate_control(controller, case, DEFAULT_SETTINGS, case_index=index,
                         n_steps=control_steps)
    control_s = (time.perf_counter() - t) / (len(PAPER_CONTROLLERS) * control_steps)
    t = time.perf_counter()
    for controller in PAPER_CONTROLLERS:
        simulate_fast(controller, case, DEFAULT_SETTINGS, case_index=index, n_steps=n_steps)
    fast_single_s = (time.perf_counter() - t) / (len(PAPER_CONTROLLERS) * n_steps)
    fast_batch_s = per_lane_step(PAPER_CONTROLLERS, 40, n_steps, case_name)[
        "us_per_lane_step"] * 1e-6
    return {"case": case_name, "n_steps": n_steps, "control_steps": control_steps,
            "control_us_per_lane_step": control_s * 1e6,
            "fast_single_lane_us_per_lane_step": fast_single_s * 1e6,
            "fast_batch40_us_per_lane_step": fast_batch_s * 1e6,
            "ratio_single_lane": control_s / fast_single_s,
            "ratio_batch40": control_s / fast_batch_s}


def lane_scaling(counts=(1, 10, 100, 1000), duration: float = 1.0) -> list[dict]:
    """Wall time of the fast engine against the number of lanes (1 s horizon)."""
    from indindo.diagrams.fast import Lane, run_lanes

    settings = replace(DEFAULT_SETTINGS, duration=duration)
    stochastic = [(i, c) for i, c in enumerate(PAPER_CASES) if not c.is_deterministic]
    out = []
    for n in counts:
        lanes = []
        r = 0
        while len(lanes) < n:
            i, case = stochastic[r % len(stochastic)]
            lanes.append(Lane(PAPER_CONTROLLERS[len(lanes) % 2], case, i, r // 2))
            r += 1
        t = time.perf_counter()
        run_lanes(lanes, settings)
        wall = time.perf_counter() - t
        out.append({"lanes": n, "wall_s": wall,
                    "us_per_lane_step": wall / (n * settings.n_steps) * 1e6})
    return out


#: the sweep of the Dask overhead figure: 40 points of the paper pair on two stochastic
#: cases at half the paper's horizon, so that a task carries the work of a real sweep's
SWEEP_BENCH_POINTS = 40
SWEEP_BENCH_DURATION = 5.0


def sweep_overhead(n_points: int = SWEEP_BENCH_POINTS,
                   duration: float = SWEEP_BENCH_DURATION, **kwargs) -> dict:
    """Lane-steps per second of one sweep on a ``LocalCluster`` against the in-process
    engine on the same work (``sweep.benchmark_overhead``)."""
    from .studies.overhead import benchmark_overhead

    return benchmark_overhead(n_points, duration=duration, **kwargs)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    parser.add_argument("--skip-cold", action="store_true",
                        help="skip the cold compile (an empty JIT cache: where its time goes)")


def run(args: argparse.Namespace) -> int:
    info = {"machine": f"{platform.machine()}, {os.cpu_count()} CPUs, Python "
                       f"{platform.python_version()}"}
    print(f"machine: {info['machine']}")
    laws = registry.keys()
    for controllers in (PAPER_CONTROLLERS, laws):  # make sure every kernel's cache is warm
        _child_campaign(tiny=True, controllers=controllers)
    warm = _child_campaign()
    info["campaign_warm"] = warm
    print(f"\n1. full paper campaign, fast engine, JIT cache warm: {warm['lanes']} runs x "
          f"{DEFAULT_SETTINGS.n_steps} steps in {fixed(warm['campaign_s'], 2)} s "
          f"(target <= 30 s); peak memory {fixed(warm['max_rss_kib'] / 1024, 0)} MiB "
          f"(target < 1024 MiB)")
    every = _child_campaign(controllers=laws)
    info["campaign_every_law"] = every
    print(f"   the same campaign for all {len(laws)} registered laws ({', '.join(laws)}): "
          f"{every['lanes']} runs in {fixed(every['campaign_s'], 2)} s; peak memory "
          f"{fixed(every['max_rss_kib'] / 1024, 0)} MiB")
    if not args.skip_cold:
        print("   cold start (empty numba cache): where its JIT compile time goes, section 7")

    ratio = speed_ratio()
    info["speed_ratio"] = ratio
    print(f"\n2. speed per lane-step, paper pair, case {ratio['case']}, {ratio['n_steps']} steps "
          f"({ratio['control_steps']} for the control engine):")
    control_us = fixed(ratio['control_us_per_lane_step'], 1)
    print(f"   control engine (python-control): {control_us:>9} us")
    single = ratio["fast_single_lane_us_per_lane_step"]
    print(f"   fast engine, one lane:           {fixed(single, 3):>9} us"
          f"   ratio {fixed(ratio['ratio_single_lane'], 0):>8}x")
    batch_us = fixed(ratio['fast_batch40_us_per_lane_step'], 3)
    print(f"   fast engine, 40 lanes:           {batch_us:>9} us"
          f"   ratio {fixed(ratio['ratio_batch40'], 0):>8}x   (target >= 1000x)")
    each = per_law(laws)
    info["per_law_us_per_lane_step_40"] = each
    print("   fast engine, 40 lanes of one law:")
    for key, us in each.items():
        print(f"     {key:<10} {fixed(us, 3):>9} us")

    cost = vehicle_cost(lane_blocks=True)
    info["vehicle_cost"] = cost
    off = cost["variants"]["all off (paper)"]["us_per_lane_step"]
    print(f"\n   vehicle options (MODEL.md S16), paper pair, {cost['lanes']} lanes, "
          f"{cost['n_steps']} steps, fastest of {cost['repeats']}, every variant in lane "
          f"blocks (their kernels compiled first, once per machine):")
    for name, row in cost["variants"].items():
        note = f"  ({row['diverged']} lanes diverged)" if row["diverged"] else ""
        print(f"     {name:<42} {fixed(row['us_per_lane_step'], 3):>9} us   "
              f"x{fixed(row['us_per_lane_step'] / off, 2):>5}{note}")
    print(f"     all on / all off: x{fixed(cost['on_over_off'], 2)}")

    scaling = lane_scaling()
    info["lane_scaling"] = scaling
    print("\n3. wall time against lanes (1 s horizon = 10000 steps):")
    for row in scaling:
        print(f"   {row['lanes']:5d} lanes: {fixed(row['wall_s'], 3):>7} s   "
              f"{fixed(row['us_per_lane_step'], 3)} us per lane-step")

    counts = lane_counts()
    info["lane_counts"] = counts
    flops = {k: flop_count(k) for k in PAPER_CONTROLLERS}
    static = {k: ir_flop_count(k) for k in PAPER_CONTROLLERS}  # compiles afresh
    info["flops_per_lane_step"] = flops
    info["ir_flops_per_lane_step"] = static
    pair_flops = sum(f["flops"] for f in flops.values()) / len(flops)
    peak = machine_peak()
    info["machine_peak"] = peak
    print(f"\n4. batch size, paper pair, case {SPEED_CASE}, about "
          f"{scientific(LANE_STEPS, 0)} lane-steps "
          f"each (set-up: the lanes' parameters, streams and initial states):")
    for row in counts:
        gflops = pair_flops / (row["us_per_lane_step"] * 1e3)
        row["gflops"] = gflops
        print(f"   {row['lanes']:6d} lanes x {row['n_steps']:8d} steps: "
              f"{fixed(row['us_per_lane_step'], 3):>7} us per lane-step "
              f"({fixed(row['step_us_per_lane_step'], 3)}"
              f" stepping, {fixed(row['setup_s'], 2)} s set-up, chunk {row['chunk']}), "
              f"{fixed(gflops, 2):>6} GFLOP/s")
    for key, f in flops.items():
        c = f["lane"]
        print(f"   flops per lane-step, {key}: {f['flops']} counted (add/sub {c['add']}, mul "
              f"{c['mul']}, div {c['div']}, sqrt {c['sqrt']}, transcendental "
              f"{c['transcendental']} x {TRANSCENDENTAL_FLOPS}); static LLVM IR of the step: "
              f"{static[key]['flops']}; the reference, once per step for all lanes: "
              f"{f['reference_flops']}")
    nominal = ("" if peak["nominal_gflops"] is None else
               f"; nominal {peak['cores']} cores x {fixed(peak['ghz'], 2)} GHz x "
               f"{peak['flops_per_cycle']} flops/cycle = "
               f"{fixed(peak['nominal_gflops'], 0)} GFLOP/s")
    best = max(row["gflops"] for row in counts)
    print(f"   machine peak: numpy {peak['matmul_size']}^2 matmul "
          f"{fixed(peak['matmul_gflops'], 1)} GFLOP/s{nominal}; the engine reaches "
          f"{fixed(best, 2)} "
          f"GFLOP/s, {fixed(100 * best / peak['matmul_gflops'], 1)} % of the matmul figure")

    versus = blocks_against_lanes()
    info["blocks_against_lanes"] = versus
    print(f"   {versus['lanes']} lanes in lane blocks against lane by lane, alternated "
          f"{versus['rounds']} times, fastest of each: "
          f"{fixed(versus['blocks_us_per_lane_step'], 3)}"
          f" against {fixed(versus['lanes_us_per_lane_step'], 3)} us per lane-step "
          f"(x{fixed(versus['speedup'], 2)})")

    draws = draw_cost()
    info["draw_cost"] = draws
    print(f"   wind and noise of one realisation (9 normals and the wind process), "
          f"{draws['n_steps']} steps, fastest of {draws['rounds']}: "
          f"{fixed(draws['compiled_us_per_step'], 3)} us per step from the compiled PCG64 streams "
          f"(the same numbers) against {fixed(draws['numpy_us_per_step'], 3)} us for NumPy's "
          f"generators to draw the normals alone (x{fixed(draws['speedup'], 2)})")

    print("\n5. registry-driven engine, measured in this run, against the paper pair's "
          "quiet-machine baseline:")
    print(f"   40 lanes, paper pair: {fixed(ratio['fast_batch40_us_per_lane_step'], 3)} us per "
          f"lane-step (baseline {BASELINE_US_PER_LANE_STEP_40} us)")
    print(f"   full paper campaign:  {fixed(warm['campaign_s'], 2)} s "
          f"(baseline {BASELINE_PAPER_CAMPAIGN_S} s); all {len(laws)} laws: "
          f"{fixed(every['campaign_s'], 2)} s")
    machine = ratio["control_us_per_lane_step"] / BASELINE_CONTROL_US_PER_STEP
    info["baseline_machine_factor"] = machine
    print(f"   the same figures with the machine's speed taken out: python-control's step "
          f"took {fixed(ratio['control_us_per_lane_step'], 0)} us in this run against "
          f"{fixed(BASELINE_CONTROL_US_PER_STEP, 0)} us with the baseline "
          f"(x{fixed(machine, 2)}), so the "
          f"baseline stands here for {fixed(BASELINE_US_PER_LANE_STEP_40 * machine, 3)} us per "
          f"lane-step and {fixed(BASELINE_PAPER_CAMPAIGN_S * machine, 1)} s per campaign")
    sweep = sweep_overhead()
    info["sweep_overhead"] = sweep
    print(f"\n6. a sweep on Dask against the in-process engine, the same work measured in this "
          f"run: {sweep['n_points']} points, {scientific(sweep['lane_steps'], 2)} lane-steps, "
          f"{sweep['n_tasks']} tasks of <= {sweep['task_lanes']} lanes")
    print(f"   {sweep['passes_per_side']} passes of each, alternating in-process, cluster, "
          f"cluster, in-process (a drifting machine speed slows both alike):")
    print(f"   in-process (run_lanes, one thread): "
          f"{scientific(sweep['in_process_lane_steps_per_s'], 3)} "
          f"lane-steps/s")
    print(f"   LocalCluster, {sweep['workers']} worker(s), Zarr store: "
          f"{scientific(sweep['cluster_lane_steps_per_s'], 3)} lane-steps/s")
    print(f"   overhead per worker: {fixed(sweep['overhead_pct'], 1, signed=True)} % wall clock "
          f"(target <= 15 %), {fixed(sweep['cpu_overhead_pct'], 1, signed=True)} % CPU")
    for ph in sweep["phases"]:
        print(f"     {ph['side']:<10} {fixed(ph['wall_s'], 2):>7} s wall, "
              f"{fixed(ph['cpu_s'], 2):>7} s CPU")
    from .bench_startup import report as startup_report

    startup_report(info, cold=not args.skip_cold)
    from .bench_flyable import report as flyable_report

    flyable_report(info)
    info["bench_process_max_rss_kib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    if args.json:
        atomic_write(args.json, json.dumps(info, indent=2))
        print(f"\nwrote {args.json}")
    return 0
