"""The fast engine's lane blocks (MODEL.md S10): bit for bit the lane-by-lane step."""

import os
from dataclasses import replace

import numpy as np
import pytest

from indindo.blocks.estimation import PoseSensor, StateEstimation
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES
from indindo.blocks.vehicle import REALISTIC_VEHICLE, RotorErrors, VehicleOptions
from indindo.diagrams import registry
from indindo.diagrams.block_engine import (MIN_BLOCK_LANES, BlockLayout, block_layout,
                                          compile_blocks, usable_cpus)
from indindo.diagrams.fast.params import UNIFORM_FIELDS, shared_parameters
from indindo.diagrams.fast.state import lane_layout
from indindo.diagrams.fast import Lane, prepare_block_kernels, prepare_lane_blocks, run_lanes
from indindo.diagrams.lanes import LANE_BLOCK

N_STEPS = 300
CASE = CASES["combined_stress"]
CASE_INDEX = [c.name for c in PAPER_CASES].index("combined_stress")


def _lanes(laws, n_per_law):
    """``n_per_law`` realisations of the case, every law on each; the first two recorded."""
    return [Lane(law, CASE, CASE_INDEX, rep, 5, record=rep < 2)
            for rep in range(n_per_law) for law in laws]


@pytest.fixture(scope="module")
def both_ways():
    """Every registered law, a block and a half of lanes each, stepped both ways."""
    laws = list(registry.keys())
    lanes = _lanes(laws, LANE_BLOCK + LANE_BLOCK // 2)
    return {blocks: run_lanes(lanes, DEFAULT_SETTINGS, n_steps=N_STEPS, chunk=120,
                              lane_blocks=blocks)
            for blocks in (True, False)}


def _by_law(result, law):
    return [i for i, ln in enumerate(result.lanes) if ln.controller == law]


@pytest.mark.parametrize("law", registry.keys())
def test_the_blocks_give_the_lane_by_lane_metrics_bit_for_bit(both_ways, law):
    a, b = both_ways[True], both_ways[False]
    for i in _by_law(a, law):
        np.testing.assert_array_equal(list(a.metrics[i].values()),
                                      list(b.metrics[i].values()))  # atol = rtol = 0


@pytest.mark.parametrize("law", registry.keys())
def test_the_blocks_record_the_lane_by_lane_signals_bit_for_bit(both_ways, law):
    a, b = both_ways[True], both_ways[False]
    for i in _by_law(a, law):
        if i in a.runs:
            for name, signal in a.runs[i].signals.items():
                np.testing.assert_array_equal(signal, b.runs[i].signals[name])


def test_the_blocks_give_the_lane_by_lane_rms_dw_bit_for_bit(both_ways):
    a, b = both_ways[True], both_ways[False]
    assert a.pair_rms_dw == b.pair_rms_dw


REALISTIC = DEFAULT_SETTINGS.with_vehicle("realistic")
#: each option of the realistic vehicle alone (S16)
#: each vehicle option alone, with the law it is stepped with: every law meets every option
#: on the realistic vehicle above; here one law each (a layout's block kernels take a
#: minute or two to compile), the one the option reaches through what it reads
OPTIONS_ALONE = {
    "rotor limits": ("ndi_eso", VehicleOptions(rotor_limits=REALISTIC_VEHICLE.rotor_limits)),
    "rotor dynamics": ("ndi_mbo",
                       VehicleOptions(rotor_dynamics=REALISTIC_VEHICLE.rotor_dynamics)),
    "specific force": ("ndi_ndo", VehicleOptions(specific_force=True)),
    "latency": ("indi", VehicleOptions(latency=REALISTIC_VEHICLE.latency)),
    "latency, unmatched wrench feedback": ("ndi_ndo", VehicleOptions(
        latency=replace(REALISTIC_VEHICLE.latency, wrench_feedback="unmatched"))),
    # with the realistic vehicle's specific force, whose conversion reads the estimate
    "state estimation on the realistic vehicle": ("ndi_mbo", replace(
        REALISTIC_VEHICLE, state_estimation=StateEstimation(
            sensor=PoseSensor(rate_hz=1000.0, latency_samples=3)))),
    "rotor errors": ("ndi", VehicleOptions(rotor_errors=RotorErrors(tilt_error_deg=3.0))),
}


@pytest.fixture(scope="module")
def realistic_both_ways():
    """Every registered law on the realistic vehicle, a block and a half of lanes each."""
    lanes = _lanes(list(registry.keys()), LANE_BLOCK + LANE_BLOCK // 2)
    return {blocks: run_lanes(lanes, REALISTIC, n_steps=N_STEPS, chunk=120, lane_blocks=blocks)
            for blocks in (True, False)}


@pytest.mark.parametrize("law", registry.keys())
def test_the_realistic_blocks_give_the_lane_by_lane_metrics_bit_for_bit(realistic_both_ways,
                                                                        law):
    a, b = realistic_both_ways[True], realistic_both_ways[False]
    for i in _by_law(a, law):
        np.testing.assert_array_equal(list(a.metrics[i].values()),
                                      list(b.metrics[i].values()))  # atol = rtol = 0


@pytest.mark.parametrize("law", registry.keys())
def test_the_realistic_blocks_record_the_lane_by_lane_signals_bit_for_bit(realistic_both_ways,
                                                                          law):
    a, b = realistic_both_ways[True], realistic_both_ways[False]
    for i in _by_law(a, law):
        if i in a.runs:
            for name, signal in a.runs[i].signals.items():
                np.testing.assert_array_equal(signal, b.runs[i].signals[name])


def test_the_realistic_blocks_give_the_lane_by_lane_rms_dw_bit_for_bit(realistic_both_ways):
    a, b = realistic_both_ways[True], realistic_both_ways[False]
    assert a.pair_rms_dw == b.pair_rms_dw


def test_the_realistic_blocks_run_the_box_solve(realistic_both_ways):
    """The case asks for inputs beyond the limits: the lanes outside the box take the
    box solve of the blocks' second loop (else the comparisons above would not cover it)."""
    a = realistic_both_ways[True]
    assert all(m["asked_beyond_limits"] == 1.0 for m in a.metrics)


@pytest.fixture(scope="module")
def options_alone_compiled():
    """The block kernels of every ``OPTIONS_ALONE`` pair, in one compile child (the kernels
    they share compile once); whether each pair has them."""
    return prepare_block_kernels([(law, DEFAULT_SETTINGS.with_vehicle(vehicle))
                                  for law, vehicle in OPTIONS_ALONE.values()])


@pytest.fixture(scope="module", params=list(OPTIONS_ALONE))
def option_both_ways(request, options_alone_compiled):
    """One law under one vehicle option alone (``OPTIONS_ALONE``), stepped both ways (the
    blocks' RMS_dw pairs are checked on the paper's and the realistic vehicle above)."""
    law, vehicle = OPTIONS_ALONE[request.param]
    settings = DEFAULT_SETTINGS.with_vehicle(vehicle)
    lanes = _lanes([law], LANE_BLOCK + LANE_BLOCK // 2)
    return {blocks: run_lanes(lanes, settings, n_steps=N_STEPS, chunk=120, lane_blocks=blocks,
                              reference=law)
            for blocks in (True, False)}


def test_one_option_alone_gives_the_lane_by_lane_metrics_bit_for_bit(option_both_ways):
    a, b = option_both_ways[True], option_both_ways[False]
    np.testing.assert_array_equal([list(m.values()) for m in a.metrics],
                                  [list(m.values()) for m in b.metrics])  # atol = rtol = 0


def test_one_option_alone_records_the_lane_by_lane_signals_bit_for_bit(option_both_ways):
    a, b = option_both_ways[True], option_both_ways[False]
    for i, run in a.runs.items():
        for name, signal in run.signals.items():
            np.testing.assert_array_equal(signal, b.runs[i].signals[name])


@pytest.fixture(scope="module")
def with_a_remainder():
    """The paper pair, a full block and a remainder each: by default too few lanes for
    another block step one by one (fewer than ``MIN_BLOCK_LANES``), else they fill a last
    block with fillers."""
    lanes = _lanes(["indi", "ndi_ndo"], LANE_BLOCK + max(1, MIN_BLOCK_LANES - 1))
    return {blocks: run_lanes(lanes, DEFAULT_SETTINGS, n_steps=N_STEPS, chunk=120,
                              lane_blocks=blocks)
            for blocks in (None, False)}


def test_lanes_beyond_the_last_full_block_give_the_lane_by_lane_metrics(with_a_remainder):
    a, b = with_a_remainder[None], with_a_remainder[False]
    np.testing.assert_array_equal([list(m.values()) for m in a.metrics],
                                  [list(m.values()) for m in b.metrics])  # atol = rtol = 0


def test_lanes_beyond_the_last_full_block_give_the_lane_by_lane_rms_dw(with_a_remainder):
    assert with_a_remainder[None].pair_rms_dw == with_a_remainder[False].pair_rms_dw


def test_block_tasks_cover_every_block_once_about_two_per_thread():
    from indindo.diagrams.fast.batch import _block_tasks

    assert _block_tasks({"a": 9, "b": 1}, 2) == [("a", 0, 3), ("a", 3, 6), ("a", 6, 9),
                                                 ("b", 0, 1)]


def test_the_blocks_report_a_diverging_lane_at_the_same_step():
    """A push far beyond the vehicle's authority: lanes diverge, some steps in."""
    lanes = _lanes(["indi", "ndi_ndo"], 9)
    d_ext = np.zeros((N_STEPS, 6))
    d_ext[:, 0] = 1e6
    res = {blocks: run_lanes(lanes, DEFAULT_SETTINGS, n_steps=N_STEPS, d_ext=d_ext,
                             lane_blocks=blocks).diverged_at for blocks in (True, False)}
    assert res[True] == res[False] and any(t is not None for t in res[True])


def test_prepare_lane_blocks_has_the_block_kernels_of_the_registered_laws():
    assert all(prepare_lane_blocks(list(registry.keys()), DEFAULT_SETTINGS).values())


def test_prepare_lane_blocks_has_the_block_kernels_on_the_realistic_vehicle():
    assert all(prepare_lane_blocks(["indi"], REALISTIC).values())


def test_prepare_lane_blocks_has_them_under_several_settings_at_once():
    assert prepare_lane_blocks(["indi", "ndi"], [DEFAULT_SETTINGS, REALISTIC]) == {
        "indi": True, "ndi": True}


def test_every_option_alone_pair_has_its_block_kernels(options_alone_compiled):
    assert options_alone_compiled == [True] * len(OPTIONS_ALONE)


def test_lane_blocks_must_be_none_true_or_false():
    with pytest.raises(ValueError, match="lane_blocks must be None, True or False, got 'yes'"):
        run_lanes(_lanes(["indi"], 1), DEFAULT_SETTINGS, n_steps=2, lane_blocks="yes")


def _realistic_layout(law="indi"):
    return block_layout(registry.get(law), lane_layout(law, REALISTIC),
                        shared_parameters(REALISTIC))


def test_a_block_layout_packs_its_regions_without_overlap():
    layout = BlockLayout(n_x=40, c0=33, c1=40, n_y=150, n_u=6, structure=(),
                         uniform_shapes=(("F", (6, 6)),))
    spans = sorted((layout.offsets[name], layout.offsets[name] + n * LANE_BLOCK)
                   for name, n in layout.lane_regions)
    assert all(a[1] == b[0] for a, b in zip(spans, spans[1:])) and spans[-1][1] == layout.size


def test_a_block_layout_packs_its_uniform_regions_without_overlap():
    layout = _realistic_layout()
    spans = sorted((layout.offsets[name], layout.offsets[name] + n)
                   for name, n in layout.uniform_regions)
    assert (all(a[1] == b[0] for a, b in zip(spans, spans[1:])) and spans[0][0] == 0
            and spans[-1][1] == layout.uniform_size)


def test_the_uniform_array_holds_every_uniform_field_of_the_shared_parameters():
    layout, c = _realistic_layout(), shared_parameters(REALISTIC)
    uniform = layout.fill_uniform(c)
    for name in UNIFORM_FIELDS:
        np.testing.assert_array_equal(layout.uniform(uniform, name),
                                      np.ravel(getattr(c, name)))  # a copy: exact


def test_a_block_layout_survives_its_compile_job_as_json():
    import json

    layout = _realistic_layout()
    assert BlockLayout(**json.loads(json.dumps(layout.__dict__))) == layout


def test_the_vehicle_options_give_their_own_block_layouts():
    paper = block_layout(registry.get("indi"), lane_layout("indi", DEFAULT_SETTINGS),
                         shared_parameters(DEFAULT_SETTINGS))
    assert dict(paper.structure)["vehicle"] is False
    assert dict(_realistic_layout().structure)["limits"] is True


def test_a_short_horizon_steps_the_same_in_blocks_and_lane_by_lane():
    """One step, one chunk: the smallest run."""
    lanes = _lanes(["ndi"], LANE_BLOCK)
    settings = replace(DEFAULT_SETTINGS, duration=0.01)
    a, b = (run_lanes(lanes, settings, n_steps=1, lane_blocks=blocks) for blocks in (True, False))
    assert [list(m.values()) for m in a.metrics] == [list(m.values()) for m in b.metrics]


def test_the_compile_children_are_at_least_one_and_at_most_the_cpus():
    assert 1 <= usable_cpus() <= (os.cpu_count() or 1)


def test_a_failed_compile_child_gives_its_last_error_line():
    # a job naming no registered law and no importable module: the child fails, one line
    problem = compile_blocks([{"key": "no_such_law", "module": "no_such_module", "name": "x",
                               "path": "x.py", "layout": {}}] * 2, children=2)
    assert "no_such_module" in problem
