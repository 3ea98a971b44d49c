"""The control engine: chunked responses and divergence handling."""

import math
from dataclasses import replace

import numpy as np

from indindo.analysis.campaign import CampaignCase, run_campaign
from indindo.blocks.exogenous import exogenous_sequences
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, Case
from indindo.diagrams.fast import simulate_fast
from indindo.diagrams.loops import loop_initial_state, make_loop
from indindo.diagrams.simulate import respond_until_divergence, simulate_control

# 99 % lighter and less inertial than the model: INDI blows up within milliseconds
UNSTABLE = Case("unstable", mass_variation=-0.99, inertia_variation=-0.99)


def _inputs(case, n):
    v, a, g = exogenous_sequences(case.wind, case.sensor, 1e-4, n, case_index=5)
    return np.hstack([v, np.zeros((n, 6)), a, g]).T


def test_segments_give_the_same_samples_as_one_response():
    case, n = CASES["combined_stress"], 60
    loop = make_loop("ndi_ndo", DEFAULT_SETTINGS, case)
    U = _inputs(case, n)
    x0 = loop_initial_state(loop, DEFAULT_SETTINGS, case, U[0:3, 0], U[9:12, 0], U[12:15, 0])
    t = np.arange(n) * 1e-4
    whole, _ = respond_until_divergence(loop, t, U, x0, chunk=n)
    pieces, _ = respond_until_divergence(loop, t, U, x0, chunk=7)
    np.testing.assert_array_equal(pieces, whole)


def test_control_engine_marks_a_diverging_run():
    run = simulate_control("indi", UNSTABLE, DEFAULT_SETTINGS, n_steps=600)
    assert run.status.startswith("diverged at t=")


def test_control_and_fast_engines_diverge_at_the_same_time():
    a = simulate_control("indi", UNSTABLE, DEFAULT_SETTINGS, n_steps=600)
    b = simulate_fast("indi", UNSTABLE, DEFAULT_SETTINGS, n_steps=600)
    assert a.diverged_at == b.diverged_at


def test_diverged_run_keeps_its_samples_up_to_the_divergence():
    run = simulate_control("indi", UNSTABLE, DEFAULT_SETTINGS, n_steps=600)
    assert run["p"].shape[0] == run.t.size and run.t[-1] == run.diverged_at


def test_control_engine_campaign_survives_a_divergence():
    settings = replace(DEFAULT_SETTINGS, duration=0.01)
    res = run_campaign([CampaignCase(UNSTABLE, 0)], settings, engine="control")
    indi, ndo = res.rows
    assert math.isnan(indi["rms_p"]) and indi["diverged"] and math.isfinite(ndo["rms_p"])
