"""Shadow evaluation (diagrams.shadow): the exact gap on simulated signals."""

from dataclasses import replace

import numpy as np
import pytest

from indindo.blocks.filters import filter_pole
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, OBSERVER_MATCHED
from indindo.diagrams.shadow import make_shadow_loop, shadow_run
from indindo.diagrams.simulate import simulate_control

N_STEPS = 300  # 30 ms: the control engine costs a few ms per step
NOSYNC = DEFAULT_SETTINGS.with_options(synchronize=False)
# the gap formula is an algebraic identity: only rounding separates it from the simulation
REL = 1e-9


def _phi(settings):
    Ts, f = settings.sample_time, settings.filters
    return np.array([filter_pole(f.translational_cutoff_hz, Ts)] * 3
                    + [filter_pole(f.rotational_cutoff_hz, Ts)] * 3)


@pytest.fixture(scope="module")
def runs():
    """Shadow runs shared by the tests, keyed by (case, flying controller, synchronize)."""
    out = {}
    for case, ctrl, settings in [("light_model", "indi", DEFAULT_SETTINGS),
                                 ("light_model", "ndi_ndo", DEFAULT_SETTINGS),
                                 ("extreme_wind", "indi", DEFAULT_SETTINGS),
                                 ("extreme_wind", "ndi_ndo", DEFAULT_SETTINGS),
                                 ("nominal", "indi", DEFAULT_SETTINGS),
                                 ("nominal", "indi", NOSYNC),
                                 ("light_model", "indi", NOSYNC)]:
        out[case, ctrl, settings.options.synchronize] = shadow_run(
            ctrl, CASES[case], settings, n_steps=N_STEPS)
    return out


@pytest.mark.parametrize("key", [("light_model", "indi", True), ("light_model", "ndi_ndo", True),
                                 ("extreme_wind", "indi", True),
                                 ("extreme_wind", "ndi_ndo", True),
                                 ("light_model", "indi", False)])
def test_exact_gap_formula_matches_simulated_difference(runs, key):
    sr = runs[key]
    assert np.max(np.abs(sr.gap)) > 1.0  # a real gap, not rounding
    np.testing.assert_allclose(sr.terms.gap, sr.gap, rtol=0,
                               atol=REL * np.max(np.abs(sr.gap)))


@pytest.mark.parametrize("key", [("light_model", "indi", True), ("extreme_wind", "ndi_ndo", True),
                                 ("light_model", "indi", False)])
def test_parts_sum_to_the_gap(runs, key):
    sr = runs[key]
    np.testing.assert_allclose(sr.terms.in_wrench("residual_sum"), sr.gap, rtol=0,
                               atol=REL * np.max(np.abs(sr.gap)))


def test_observer_replay_from_raw_residual_equals_recorded_estimate(runs):
    # the raw residual rebuilt from the recorded signals is the observer's own input
    T = runs["extreme_wind", "indi", True].terms
    np.testing.assert_allclose(T.d_hat_replay, T.d_hat, rtol=0, atol=1e-12)


def test_nominal_synchronised_gap_is_rounding(runs):
    sr = runs["nominal", "indi", True]
    np.testing.assert_allclose(sr.gap, 0.0, atol=1e-11)  # paper: ~5e-14 RMS


def test_sync_term_vanishes_when_synchronised(runs):
    T = runs["light_model", "indi", True].terms
    np.testing.assert_allclose(T.sync, 0.0, atol=1e-10)


def test_nominal_unsynchronised_gap_is_the_wrench_filter_lag(runs):
    sr = runs["nominal", "indi", False]
    assert np.max(np.abs(sr.gap)) > 1.0
    np.testing.assert_allclose(sr.gap, sr.terms.in_wrench("sync"), rtol=0,
                               atol=REL * np.max(np.abs(sr.gap)))


def test_nominal_unsynchronised_first_step_gap_closed_form(runs):
    sr = runs["nominal", "indi", False]
    w_prev = sr.run["w_applied"]  # w_prev[0] = w_hover, w_prev[1] = w_0
    np.testing.assert_allclose(sr.gap[1], _phi(NOSYNC) * (w_prev[0] - w_prev[1]), rtol=1e-12,
                               atol=1e-12)


def test_matched_observer_filter_part_is_initial_transient():
    settings = replace(DEFAULT_SETTINGS, observer=OBSERVER_MATCHED)
    T = shadow_run("indi", CASES["light_model"], settings, n_steps=200).terms
    k = np.arange(200)[:, None]
    transient = _phi(settings)[None, :] ** (k + 1) * T.r_raw[0][None, :]
    np.testing.assert_allclose(T.filter_difference, transient, rtol=0,
                               atol=1e-9 * np.max(np.abs(transient)))


def test_shadow_does_not_change_the_primary_run(runs):
    ref = simulate_control("indi", CASES["light_model"], DEFAULT_SETTINGS, n_steps=N_STEPS)
    np.testing.assert_array_equal(runs["light_model", "indi", True].run["w"], ref["w"])


def test_shadow_wrench_is_the_other_loop_on_the_same_signals(runs):
    # at step 0 both loops see the same state and first samples
    sr = runs["light_model", "ndi_ndo", True]
    ref = simulate_control("indi", CASES["light_model"], DEFAULT_SETTINGS, n_steps=2)
    np.testing.assert_allclose(sr.w_indi[0], ref["w"][0], rtol=1e-13, atol=1e-13)


def test_unknown_controller_is_rejected():
    with pytest.raises(ValueError, match="controller"):
        make_shadow_loop("pid", DEFAULT_SETTINGS, CASES["nominal"])
