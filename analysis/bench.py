"""``indindo bench`` (``make bench``): engine speed, campaign wall time, scaling, memory.

Every figure is measured on the machine that runs it; nothing here is asserted in a
test. The full campaign runs in child processes so that its peak memory (max RSS) and
its cold start (an empty numba cache) are measured on their own.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES

from .outputs import atomic_write

# the child process: the full default campaign, timed, printing JSON
_CHILD = """
import json, resource, sys, time
from dataclasses import replace
t0 = time.perf_counter()
from indindo.analysis.campaign import paper_cases, run_campaign
from indindo.blocks.parameters import DEFAULT_SETTINGS
t1 = time.perf_counter()
tiny = len(sys.argv) > 1 and sys.argv[1] == "tiny"
settings = replace(DEFAULT_SETTINGS, duration=0.01) if tiny else DEFAULT_SETTINGS
res = run_campaign(paper_cases(), settings, reps=1 if tiny else None, seed=0)
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "campaign_s": t2 - t1, "lanes": res.n_lanes,
                  "max_rss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def _child_campaign(env_extra: dict | None = None, tiny: bool = False) -> dict:
    env = dict(os.environ, **(env_extra or {}))
    cmd = [sys.executable, "-c", _CHILD] + (["tiny"] if tiny else [])
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def speed_ratio(case_name: str = "combined_stress", n_steps: int = 10000) -> dict:
    """Seconds per lane-step of the two engines on the same case and horizon."""
    from indindo.diagrams.fast import Lane, run_lanes, simulate_fast
    from indindo.diagrams.simulate import simulate_control

    case = CASES[case_name]
    index = [c.name for c in PAPER_CASES].index(case_name)
    simulate_fast("indi", case, DEFAULT_SETTINGS, case_index=index, n_steps=10)  # JIT warm-up
    simulate_control("indi", case, DEFAULT_SETTINGS, case_index=index, n_steps=5)
    t = time.perf_counter()
    for controller in ("indi", "ndi_ndo"):
        simulate_control(controller, case, DEFAULT_SETTINGS, case_index=index, n_steps=n_steps)
    control_s = (time.perf_counter() - t) / (2 * n_steps)
    t = time.perf_counter()
    for controller in ("indi", "ndi_ndo"):
        simulate_fast(controller, case, DEFAULT_SETTINGS, case_index=index, n_steps=n_steps)
    fast_single_s = (time.perf_counter() - t) / (2 * n_steps)
    lanes = [Lane(c, case, index, r) for r in range(20) for c in ("indi", "ndi_ndo")]
    t = time.perf_counter()
    run_lanes(lanes, DEFAULT_SETTINGS, n_steps=n_steps)
    fast_batch_s = (time.perf_counter() - t) / (len(lanes) * n_steps)
    return {"case": case_name, "n_steps": n_steps,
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
            lanes.append(Lane(("indi", "ndi_ndo")[len(lanes) % 2], case, i, r // 2))
            r += 1
        t = time.perf_counter()
        run_lanes(lanes, settings)
        wall = time.perf_counter() - t
        out.append({"lanes": n, "wall_s": wall,
                    "us_per_lane_step": wall / (n * settings.n_steps) * 1e6})
    return out


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    parser.add_argument("--skip-cold", action="store_true",
                        help="skip the cold-start (empty JIT cache) campaign")


def run(args: argparse.Namespace) -> int:
    info = {"machine": f"{platform.machine()}, {os.cpu_count()} CPUs, Python "
                       f"{platform.python_version()}"}
    print(f"machine: {info['machine']}")
    _child_campaign()  # make sure the JIT cache is warm
    warm = _child_campaign()
    info["campaign_warm"] = warm
    print(f"\n2. full paper campaign, fast engine, JIT cache warm: {warm['lanes']} runs x "
          f"{DEFAULT_SETTINGS.n_steps} steps in {warm['campaign_s']:.2f} s "
          f"(target <= 30 s); peak memory {warm['max_rss_kib'] / 1024:.0f} MiB "
          f"(target < 1024 MiB)")
    if not args.skip_cold:
        # compilation alone: a tiny campaign with an empty cache minus the same warm
        warm_tiny = _child_campaign(tiny=True)
        with tempfile.TemporaryDirectory() as cache:
            cold_tiny = _child_campaign({"NUMBA_CACHE_DIR": cache}, tiny=True)
        compile_s = (cold_tiny["import_s"] + cold_tiny["campaign_s"]
                     - warm_tiny["import_s"] - warm_tiny["campaign_s"])
        info["cold_start_compile_s"] = compile_s
        print(f"   cold start (empty numba cache): {compile_s:.1f} s of JIT compilation "
              f"before the first step, paid once per machine (cache=True)")

    ratio = speed_ratio()
    info["speed_ratio"] = ratio
    print(f"\n1. speed per lane-step, case {ratio['case']}, {ratio['n_steps']} steps:")
    print(f"   control engine (python-control): {ratio['control_us_per_lane_step']:9.1f} us")
    single = ratio["fast_single_lane_us_per_lane_step"]
    print(f"   fast engine, one lane:           {single:9.3f} us"
          f"   ratio {ratio['ratio_single_lane']:8.0f}x")
    print(f"   fast engine, 40 lanes:           {ratio['fast_batch40_us_per_lane_step']:9.3f} us"
          f"   ratio {ratio['ratio_batch40']:8.0f}x   (target >= 1000x)")

    scaling = lane_scaling()
    info["lane_scaling"] = scaling
    print("\n3. wall time against lanes (1 s horizon = 10000 steps):")
    for row in scaling:
        print(f"   {row['lanes']:5d} lanes: {row['wall_s']:7.3f} s   "
              f"{row['us_per_lane_step']:.3f} us per lane-step")
    info["bench_process_max_rss_kib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    if args.json:
        atomic_write(args.json, json.dumps(info, indent=2))
        print(f"\nwrote {args.json}")
    return 0
