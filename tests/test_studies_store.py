"""A sweep's Dataset and store: a point read back is the campaign's rows, a controller
not run at a point is NaN."""

import numpy as np
import pytest
import xarray as xr

from indindo.analysis.campaign.run import run_campaign
from indindo.analysis.studies.store import dataset_rows
from indindo.analysis.studies.sweep import run_sweep
from indindo.analysis.studies.sweep_file import (design_points, parse_sweep, point_controllers,
                                                 point_settings)
from sweep_text import SPEC_TEXT


SPEC = parse_sweep(SPEC_TEXT)


@pytest.fixture(scope="module")
def in_process() -> xr.Dataset:
    return run_sweep(SPEC, workers=0, progress=False)


def test_a_controller_not_run_at_a_point_is_nan(in_process):
    # ndi runs at points 1 and 3 only (the controllers factor varies fastest)
    assert bool(np.isnan(in_process["rms_p"].sel(controller="ndi", point=[0, 2])).all())


@pytest.mark.parametrize("p", [1, 2])
def test_dataset_rows_of_a_point_are_the_campaigns_rows(in_process, p):
    point = design_points(SPEC)[p]
    settings, cases = point_settings(SPEC, point)
    result = run_campaign(cases, settings, controllers=point_controllers(SPEC, point),
                          reps=SPEC.reps, seed=SPEC.seed)
    got = [tuple(row[k] for k in ("case", "controller", "rep", "rms_p", "diverged"))
           for row in dataset_rows(in_process, p)]
    want = [tuple(row[k] for k in ("case", "controller", "rep", "rms_p", "diverged"))
            for row in result.rows]
    assert got == want  # rms_p bitwise (no NaN: the horizon has no divergence)
