"""The memory and lane-step limits of a campaign, checked before any work."""

import gc
import tracemalloc
from dataclasses import replace

import pytest

from indindo.analysis.campaign.cases import paper_cases
from indindo.analysis.campaign.limits import campaign_memory, signal_floats, state_floats
from indindo.analysis.campaign.run import run_campaign
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS
from indindo.diagrams import registry
from indindo.diagrams.fast import simulate_fast
from indindo.diagrams.loops import make_loop


SHORT = replace(DEFAULT_SETTINGS, duration=0.03)


def test_reps_beyond_memory_are_refused_before_any_work():
    with pytest.raises(ValueError, match=r"needs about .* GB of memory"):
        run_campaign(paper_cases(["bad_sensors"]), SHORT, reps=10**12)


def test_a_memory_limit_is_obeyed():
    with pytest.raises(ValueError, match="--max-memory-gb"):
        run_campaign(paper_cases(["nominal"]), SHORT, max_memory=1e3)


def test_a_lane_step_bound_is_obeyed():
    # 2 runs x 300 steps = 600 lane-steps
    with pytest.raises(ValueError, match="600 lane-steps"):
        run_campaign(paper_cases(["nominal"]), SHORT, max_lane_steps=599)


@pytest.mark.parametrize("engine, names, reps, duration, vehicle", [
    ("fast", ["nominal", "bad_sensors"], 4, 0.5, "paper"),
    ("fast", ["nominal", "bad_sensors"], 4, 0.5, "realistic"),
    ("control", ["bad_sensors"], 2, 0.01, "paper"),
    ("control", ["bad_sensors"], 2, 0.01, "realistic")])
def test_the_memory_estimate_bounds_the_measured_peak_within_twice(engine, names, reps,
                                                                   duration, vehicle):
    settings = replace(DEFAULT_SETTINGS, duration=duration).with_vehicle(vehicle)
    cases = paper_cases(names)
    # warm-up: the same campaign once, so that compiling and the libraries' first-run caches
    # (python-control's, in a fresh process) fall outside the measurement
    run_campaign(cases, settings, reps=reps, engine=engine, record=True, record_every=1)
    gc.collect()  # the garbage of earlier tests would otherwise be collected, or not, inside
    tracemalloc.start()
    try:
        res = run_campaign(cases, settings, reps=reps, engine=engine, record=True,
                           record_every=1)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    estimate = campaign_memory(settings.n_steps, sum(res.case_reps.values()), 2 * len(names),
                               engine=engine, record_every=1, settings=settings)
    assert peak <= estimate <= 2 * peak


def test_the_memory_estimate_of_every_registered_law_bounds_the_measured_peak_within_twice():
    settings = replace(DEFAULT_SETTINGS, duration=0.5)
    cases, laws = paper_cases(["nominal", "bad_sensors"]), registry.keys()
    run_campaign(cases, replace(settings, duration=0.001), controllers=laws, reps=1,
                 record=True, record_every=1)  # warm-up: compile outside the measurement
    gc.collect()
    tracemalloc.start()
    try:
        res = run_campaign(cases, settings, controllers=laws, reps=4, record=True,
                           record_every=1)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    estimate = campaign_memory(settings.n_steps, sum(res.case_reps.values()), 2 * len(laws),
                               record_every=1, controllers=laws)
    assert peak <= estimate <= 2 * peak


def test_the_memory_estimate_grows_with_the_number_of_controllers():
    # one-step horizon: the per-lane terms dominate (a realisation's stream is one step),
    # so five laws need about 5/2 of the paper pair's memory
    two = campaign_memory(1, 10**4, 0, controllers=("indi", "ndi_ndo"))
    five = campaign_memory(1, 10**4, 0, controllers=registry.keys())
    assert five / two == pytest.approx(len(registry.keys()) / 2, rel=0.15)


def test_the_lane_step_bound_counts_every_controller():
    # 1 realisation x 3 controllers x 300 steps = 900 lane-steps
    with pytest.raises(ValueError, match="900 lane-steps"):
        run_campaign(paper_cases(["nominal"]), SHORT, controllers=("indi", "ndi_ndo", "ndi"),
                     max_lane_steps=899)


def test_the_state_count_is_the_largest_python_control_loop():
    # two independent readings of the loops: the lane layout, python-control's nstates
    assert state_floats() == max(make_loop(k, DEFAULT_SETTINGS, CASES["nominal"]).nstates
                                 for k in registry.keys())


@pytest.mark.parametrize("controller", registry.keys())
def test_the_signal_count_is_every_recorded_signal_of_a_law(controller):
    run = simulate_fast(controller, CASES["nominal"], DEFAULT_SETTINGS, n_steps=3)
    assert sum(v.shape[1] for v in run.signals.values()) == signal_floats([controller])


@pytest.mark.parametrize("controller", registry.keys())
def test_the_signal_bound_of_all_laws_covers_every_recorded_signal(controller):
    run = simulate_fast(controller, CASES["nominal"], DEFAULT_SETTINGS, n_steps=3)
    assert sum(v.shape[1] for v in run.signals.values()) <= signal_floats()
