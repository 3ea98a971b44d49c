"""One task of a sweep: whole realisations on the fast engine, the campaign's numbers, and
no python-control in the worker that runs it."""

import json
import math
import subprocess
import sys
from dataclasses import replace

import numba
import numpy as np
import pytest

from indindo.analysis.campaign.cases import paper_cases
from indindo.analysis.campaign.run import run_campaign
from indindo.analysis.studies.tasks import run_task, variables, worker_task
from indindo.blocks.parameters import DEFAULT_SETTINGS

SHORT = replace(DEFAULT_SETTINGS, duration=0.01)
CONTROLLERS = ("indi", "ndi", "ndi_ndo")


@pytest.fixture(scope="module")
def campaign():
    return run_campaign(paper_cases(["bad_sensors"]), SHORT, controllers=CONTROLLERS, reps=2,
                        seed=5)


def _lanes(campaign):
    cc = paper_cases(["bad_sensors"])[0]
    return [(cc.case, cc.index, rep, 5) for rep in range(2)]


def test_a_task_gives_one_row_per_realisation_and_controller(campaign):
    block = run_task(SHORT, _lanes(campaign), CONTROLLERS, "indi")
    assert block.shape == (2, len(CONTROLLERS), len(variables("indi")))


def test_a_task_is_the_campaign_bitwise(campaign):
    block = run_task(SHORT, _lanes(campaign), CONTROLLERS, "indi")
    names = variables("indi")
    mismatches = []
    for row in campaign.rows:
        got = block[row["rep"], CONTROLLERS.index(row["controller"])]
        for name, value in zip(names, got):
            want = float(row[name])
            if not (value == want or (math.isnan(value) and math.isnan(want))):
                mismatches.append((row["rep"], row["controller"], name))
    assert mismatches == []


def test_the_worker_task_is_the_task(campaign):
    lanes = _lanes(campaign)
    threads = numba.get_num_threads()
    try:
        block = worker_task(SHORT, lanes, CONTROLLERS, "indi")  # holds numba to one thread
    finally:
        numba.set_num_threads(threads)
    np.testing.assert_array_equal(block, run_task(SHORT, lanes, CONTROLLERS, "indi"))


def _loaded(code: str, heavy: tuple[str, ...]) -> set[str]:
    """The ``heavy`` modules in ``sys.modules`` after ``code`` runs in a fresh interpreter."""
    probe = (f"{code}\nimport json, sys\n"
             f"print(json.dumps([m for m in {heavy!r} if m in sys.modules]))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          check=True, timeout=600)
    return set(json.loads(done.stdout.strip().splitlines()[-1]))


def test_the_worker_task_imports_no_python_control():
    # a Dask worker imports the task's module and calls it: python-control ("control" may
    # be a lazy placeholder) and the packages it pulls in stay out, beyond what the fast
    # engine itself loads on the same lanes (nothing, once blocks/ and diagrams/ import
    # python-control on first use)
    heavy = ("control.iosys", "matplotlib", "scipy.stats", "sympy", "xarray", "zarr")
    setup = ("from dataclasses import replace\n"
             "from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS\n"
             "settings = replace(DEFAULT_SETTINGS, duration=0.002)\n")
    below = _loaded(setup + "from indindo.diagrams.fast import Lane, run_lanes\n"
                    "run_lanes([Lane(c, CASES['bad_sensors'], 3) for c in ('indi', 'ndi_ndo')],\n"
                    "          settings, reference='indi')", heavy)
    task = _loaded(setup + "from indindo.analysis.studies.tasks import worker_task\n"
                   "worker_task(settings, [(CASES['bad_sensors'], 3, 0, 0)], ('indi', 'ndi_ndo'),\n"
                   "            'indi')", heavy)
    assert task <= below, f"the task imports {sorted(task - below)}"
