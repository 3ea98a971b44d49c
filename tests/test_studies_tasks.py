"""One task of a sweep: whole realisations on the fast engine, the campaign's numbers."""

import math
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
