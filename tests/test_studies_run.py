"""The studies run and reduced: a stand-in sweep gives the tables, bad options fail first."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import xarray as xr

from indindo.analysis.studies.designs import TRADEOFF_PRESETS
from indindo.analysis.studies.reductions import tradeoff_map
from indindo.analysis.studies.run import run_studies, run_tradeoff
from indindo.analysis.studies.sweep_file import design_points, point_settings


METRICS = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", "rms_dw_vs_indi", "diverged")


def _dataset(values: dict[str, np.ndarray], coords: dict[str, np.ndarray], cases, controllers,
             n_rep: int) -> xr.Dataset:
    """A sweep-shaped Dataset: every metric (point, case, controller, rep)."""
    n_p = len(next(iter(coords.values())))
    shape = (n_p, len(cases), len(controllers), n_rep)
    data = {m: (("point", "case", "controller", "rep"),
                np.asarray(values.get(m, np.ones(shape)), dtype=float)) for m in METRICS}
    c = {"point": np.arange(n_p), "case": np.array(cases, dtype=object),
         "controller": np.array(controllers, dtype=object), "rep": np.arange(n_rep)}
    c.update({k: ("point", np.asarray(v)) for k, v in coords.items()})
    return xr.Dataset(data, coords=c)


def _tradeoff_runner(metric_of):
    """A stand-in for run_sweep: metrics from the point's settings, no simulation."""
    def run(spec, out, client, progress):
        points = design_points(spec)
        ctrls = spec.controllers
        v = {m: np.ones((len(points), len(spec.cases), len(ctrls), 2)) for m in METRICS}
        v["diverged"][:] = 0.0
        for p, pt in enumerate(points):
            st, _ = point_settings(spec, pt)
            for c, ctrl in enumerate(ctrls):
                v["rms_R"][p, :, c] = metric_of(ctrl, st)
        coords = {f.name: [pt[f.name] for pt in points] for f in spec.factors}
        return _dataset(v, coords, list(spec.cases), list(ctrls), 2)
    return run


def test_tradeoff_tables_ratio_map_from_a_stand_in_sweep():
    size = replace(TRADEOFF_PRESETS["report"], bandwidth_factors=(0.25, 1.0),
                   cutoff_scales=(0.5, 1.0), cases=("extreme_wind",))
    # RMS_R of a law = lambda_F [rad/s], INDI's = 1: the ratio map is k 2 pi f_c
    run = _tradeoff_runner(lambda c, st: 1.0 if c == "indi" else st.observer.force_bandwidth)
    res = run_tradeoff(size, runner=run)
    xs, ys, z = tradeoff_map(res.tables, "extreme_wind", "ndi_eso", "ratio_rms_R")
    expect = np.outer(ys * 30.0, xs) * 2 * math.pi
    np.testing.assert_allclose(z, expect, rtol=1e-12)


@pytest.mark.parametrize("options, message", [
    ({"preset": "huge"}, "preset must be one of report, cluster, quick"),
    ({"preset": "quick", "workers": -1}, "workers must be an integer >= 0"),
    ({"preset": "quick", "workers": 0, "client": object()},
     "workers: 0 runs the tasks in this process"),
])
def test_bad_study_options_are_a_one_line_error(options, message):
    with pytest.raises(ValueError, match=message) as info:
        run_studies(**options)
    assert "\n" not in str(info.value)


def test_a_studys_bar_is_named_after_the_study():
    from indindo.analysis.studies.run import _bar

    assert (_bar(True, "verdicts"), _bar(False, "verdicts")) == ("study verdicts", False)


def test_verdict_study_base_point_gives_the_campaigns_verdicts():
    # the base point is the base campaign: the same seed, realisations and settings (and
    # the claims read the paper's pair only, whatever other laws the campaign runs)
    from indindo.analysis.campaign.cases import paper_cases
    from indindo.analysis.campaign.run import run_campaign
    from indindo.analysis.claims import evaluate_claims
    from indindo.analysis.studies.designs import VerdictSize
    from indindo.analysis.studies.run import run_verdicts
    from indindo.analysis.studies.sweep import run_sweep
    from indindo.blocks.parameters import DEFAULT_SETTINGS
    from indindo.diagrams import registry

    size = VerdictSize(bandwidth_scales=(2.0,), matched=False, cp_scales=(), tau_scales=(),
                       noisy_state_feedback=False, no_synchronisation=False,
                       vehicle_options=(), reps=2, duration=3.0, seed=5)
    study = run_verdicts(size, runner=lambda spec, out, client, progress: run_sweep(
        spec, None, workers=0, progress=False))
    settings = replace(DEFAULT_SETTINGS, duration=size.duration)
    base = run_campaign(paper_cases(), settings, controllers=registry.keys(), reps=size.reps,
                        seed=size.seed)
    claims = evaluate_claims(base.rows, duration=settings.duration)
    assert {c.key: c.verdict for c in claims if c.key in study.tables.claims} == \
        {c: study.tables.verdict(c, "base") for c in study.tables.claims}
