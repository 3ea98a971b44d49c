"""Compile the kernels every test module needs into numba's on-disk cache, once, before the
parallel test workers start (``make test``): otherwise each worker compiles them again.

The laws are split between two processes that compile at the same time (one core each);
each compiles its laws' lane-block kernels (``fast.prepare_lane_blocks``, the fast
engine's batches on the paper's and the realistic vehicle, in one compile child), their
lane-by-lane kernels (``advance``, which small batches and the vehicle options beyond the
presets step with, and the one-lane ``step`` of ``fast_step``), runs a few steps of a tiny
campaign per law on both vehicles, and the second also runs the python-control engine,
which compiles the python-control blocks' kernels. Without the lane-by-lane kernels here,
the first test worker to need one compiles it (a quarter of a minute a law), and another
worker may compile it again at the same time. (Every block kernel first, in compile
children one per core, then the groups, was slower: the groups then wait for the last
compile.)
"""

from __future__ import annotations

import subprocess
import sys
import time

_CHILD = """
import sys
from dataclasses import replace
from indindo.analysis.campaign import paper_cases, run_campaign
from indindo.blocks.parameters import DEFAULT_SETTINGS
import numpy as np
from indindo.blocks.parameters import CASES
from indindo.diagrams.fast import (N_EXO, Lane, fast_step, initial_loop_state,
                                   prepare_lane_blocks, run_lanes)
laws, control = sys.argv[1].split(","), sys.argv[2] == "control"
# both vehicles in one compile child (the two groups already share the cores): the
# kernels they share compile once
prepare_lane_blocks(laws, [DEFAULT_SETTINGS, DEFAULT_SETTINGS.with_vehicle("realistic")],
                    children=1)
nominal, exo = CASES["nominal"], np.zeros(N_EXO)
for law in laws:  # the lane-by-lane kernels: advance, and the one-lane step
    run_lanes([Lane(law, nominal)], DEFAULT_SETTINGS, n_steps=2, lane_blocks=False)
    fast_step(law, DEFAULT_SETTINGS, nominal,
              initial_loop_state(law, DEFAULT_SETTINGS, nominal, exo), exo)
settings = replace(DEFAULT_SETTINGS, duration=0.002, steady_state_start=0.001)
for vehicle in ("paper", "realistic"):
    s = settings.with_vehicle(vehicle)
    run_campaign(paper_cases(["bad_sensors"]), s, controllers=laws, reference=laws[0], reps=1,
                 record=True)
    if control:
        run_campaign(paper_cases(["bad_sensors"]), replace(s, duration=0.0005),
                     controllers=laws, reference=laws[0], reps=1, engine="control")
"""

GROUPS = (("indi,ndi_ndo,ndi", "fast"), ("ndi_mbo,ndi_eso", "control"))


def main() -> int:
    from indindo.analysis.progress import engine_cache_is_cold

    cold = engine_cache_is_cold()
    if cold:
        print("compiling the kernels the tests need (once per install, about 4 minutes on "
              "two cores; later runs load them in seconds)", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    children = [subprocess.Popen([sys.executable, "-c", _CHILD, laws, engine])
                for laws, engine in GROUPS]
    code = max(child.wait() for child in children)
    if cold and code == 0:
        print(f"kernels compiled in {time.perf_counter() - t0:.0f} s", file=sys.stderr,
              flush=True)
    return code


if __name__ == "__main__":
    sys.exit(main())
