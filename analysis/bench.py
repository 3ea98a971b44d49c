"""``indindo bench`` (``make bench``): engine speed, campaign wall time, scaling, memory.

Every figure is measured on the machine that runs it; nothing here is asserted in a
test. The full campaign runs in child processes so that its peak memory (max RSS) and
its cold start (an empty numba cache) are measured on their own: once for the paper's
pair and once for every registered law. The fast engine is registry-driven, so the speed
per lane-step is measured for the paper's pair at 40 lanes and for each law alone, and
the cost of the realistic-vehicle options (MODEL.md S16) per lane-step: every option off
(the paper's model) against every option on (the realistic preset), and each option alone,
in the same process, interleaved.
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
from typing import Sequence

from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES, Settings
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS

from .outputs import atomic_write

#: the paper pair's figures on a quiet 2-core machine before the engine followed the
#: registry: the registry-driven engine is to be no slower
BASELINE_US_PER_LANE_STEP_40 = 0.28
BASELINE_PAPER_CAMPAIGN_S = 6.5
SPEED_CASE = "combined_stress"

# the child process: the full campaign of the given controllers, timed, printing JSON
_CHILD = """
import json, resource, sys, time
from dataclasses import replace
t0 = time.perf_counter()
from indindo.analysis.campaign import paper_cases, run_campaign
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
                  settings: Settings = DEFAULT_SETTINGS) -> dict:
    """Fast-engine microseconds per lane-step of ``n_lanes`` lanes (the controllers in turn).

    The lanes are realisations of one case, every controller on each (common random
    numbers, as in a campaign), under ``settings`` (the vehicle options among them); the
    kernels are compiled before the clock starts. ``diverged`` counts the lanes that
    stopped early (their remaining steps cost nothing, so the figure is then low).
    """
    from indindo.diagrams.fast import Lane, run_lanes

    case, index = _speed_case(case_name)
    lanes = [Lane(controllers[i % len(controllers)], case, index, i // len(controllers))
             for i in range(n_lanes)]
    run_lanes(lanes, settings, n_steps=2)  # JIT warm-up
    t = time.perf_counter()
    res = run_lanes(lanes, settings, n_steps=n_steps, reference=controllers[0])
    wall = time.perf_counter() - t
    return {"controllers": list(controllers), "lanes": n_lanes, "n_steps": n_steps,
            "wall_s": wall, "us_per_lane_step": wall / (n_lanes * n_steps) * 1e6,
            "diverged": sum(d is not None for d in res.diverged_at)}


def vehicle_variants() -> dict[str, Settings]:
    """The settings whose cost ``vehicle_cost`` measures: every option off, every option on
    (the realistic preset), and each option of the preset alone."""
    from indindo.blocks.vehicle import REALISTIC_VEHICLE, VehicleOptions

    v = REALISTIC_VEHICLE
    return {"all off (paper)": DEFAULT_SETTINGS.with_vehicle("paper"),
            "all on (realistic)": DEFAULT_SETTINGS.with_vehicle("realistic"),
            "rotor limits": DEFAULT_SETTINGS.with_vehicle(
                VehicleOptions(rotor_limits=v.rotor_limits)),
            "rotor dynamics": DEFAULT_SETTINGS.with_vehicle(
                VehicleOptions(rotor_dynamics=v.rotor_dynamics)),
            "specific force": DEFAULT_SETTINGS.with_vehicle(VehicleOptions(specific_force=True)),
            "latency": DEFAULT_SETTINGS.with_vehicle(VehicleOptions(latency=v.latency))}


def vehicle_cost(controllers: Sequence[str] = PAPER_CONTROLLERS, n_lanes: int = 40,
                 n_steps: int = 10000, case_name: str = SPEED_CASE,
                 repeats: int = 3) -> dict:
    """Microseconds per lane-step under each of ``vehicle_variants``, measured in turn
    ``repeats`` times (the fastest of each kept: the least disturbed by other load).

    Returns ``{"variants": {name: per_lane_step figures}, "on_over_off": ratio}``.
    """
    variants = vehicle_variants()
    best: dict[str, dict] = {}
    for _ in range(repeats):
        for name, settings in variants.items():
            row = per_lane_step(controllers, n_lanes, n_steps, case_name, settings)
            if name not in best or row["us_per_lane_step"] < best[name]["us_per_lane_step"]:
                best[name] = row
    off = best["all off (paper)"]["us_per_lane_step"]
    return {"case": case_name, "lanes": n_lanes, "n_steps": n_steps, "repeats": repeats,
            "variants": best,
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
    simulate_fast("indi", case, DEFAULT_SETTINGS, case_index=index, n_steps=10)  # JIT warm-up
    simulate_control("indi", case, DEFAULT_SETTINGS, case_index=index, n_steps=5)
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


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    parser.add_argument("--skip-cold", action="store_true",
                        help="skip the cold-start (empty JIT cache) campaign")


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
          f"{DEFAULT_SETTINGS.n_steps} steps in {warm['campaign_s']:.2f} s "
          f"(target <= 30 s); peak memory {warm['max_rss_kib'] / 1024:.0f} MiB "
          f"(target < 1024 MiB)")
    every = _child_campaign(controllers=laws)
    info["campaign_every_law"] = every
    print(f"   the same campaign for all {len(laws)} registered laws ({', '.join(laws)}): "
          f"{every['lanes']} runs in {every['campaign_s']:.2f} s; peak memory "
          f"{every['max_rss_kib'] / 1024:.0f} MiB")
    if not args.skip_cold:
        # compilation alone: a tiny campaign with an empty cache minus the same warm
        warm_tiny = _child_campaign(tiny=True)
        with tempfile.TemporaryDirectory() as cache:
            cold_tiny = _child_campaign({"NUMBA_CACHE_DIR": cache}, tiny=True)
        compile_s = (cold_tiny["import_s"] + cold_tiny["campaign_s"]
                     - warm_tiny["import_s"] - warm_tiny["campaign_s"])
        info["cold_start_compile_s"] = compile_s
        print(f"   cold start (empty numba cache): {compile_s:.1f} s of JIT compilation "
              f"before the first step of the paper's pair, paid once per machine (cache=True)")

    ratio = speed_ratio()
    info["speed_ratio"] = ratio
    print(f"\n2. speed per lane-step, paper pair, case {ratio['case']}, {ratio['n_steps']} steps "
          f"({ratio['control_steps']} for the control engine):")
    print(f"   control engine (python-control): {ratio['control_us_per_lane_step']:9.1f} us")
    single = ratio["fast_single_lane_us_per_lane_step"]
    print(f"   fast engine, one lane:           {single:9.3f} us"
          f"   ratio {ratio['ratio_single_lane']:8.0f}x")
    print(f"   fast engine, 40 lanes:           {ratio['fast_batch40_us_per_lane_step']:9.3f} us"
          f"   ratio {ratio['ratio_batch40']:8.0f}x   (target >= 1000x)")
    each = per_law(laws)
    info["per_law_us_per_lane_step_40"] = each
    print("   fast engine, 40 lanes of one law:")
    for key, us in each.items():
        print(f"     {key:<10} {us:9.3f} us")

    cost = vehicle_cost()
    info["vehicle_cost"] = cost
    off = cost["variants"]["all off (paper)"]["us_per_lane_step"]
    print(f"\n   vehicle options (MODEL.md S16), paper pair, {cost['lanes']} lanes, "
          f"{cost['n_steps']} steps, fastest of {cost['repeats']}:")
    for name, row in cost["variants"].items():
        note = f"  ({row['diverged']} lanes diverged)" if row["diverged"] else ""
        print(f"     {name:<20} {row['us_per_lane_step']:9.3f} us   "
              f"x{row['us_per_lane_step'] / off:5.2f}{note}")
    print(f"     all on / all off: x{cost['on_over_off']:.2f}")

    scaling = lane_scaling()
    info["lane_scaling"] = scaling
    print("\n3. wall time against lanes (1 s horizon = 10000 steps):")
    for row in scaling:
        print(f"   {row['lanes']:5d} lanes: {row['wall_s']:7.3f} s   "
              f"{row['us_per_lane_step']:.3f} us per lane-step")

    print("\n4. registry-driven engine, measured in this run, against the paper pair's "
          "quiet-machine baseline:")
    print(f"   40 lanes, paper pair: {ratio['fast_batch40_us_per_lane_step']:.3f} us per "
          f"lane-step (baseline {BASELINE_US_PER_LANE_STEP_40} us)")
    print(f"   full paper campaign:  {warm['campaign_s']:.2f} s "
          f"(baseline {BASELINE_PAPER_CAMPAIGN_S} s); all {len(laws)} laws: "
          f"{every['campaign_s']:.2f} s")
    info["bench_process_max_rss_kib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    if args.json:
        atomic_write(args.json, json.dumps(info, indent=2))
        print(f"\nwrote {args.json}")
    return 0
