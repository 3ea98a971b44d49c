"""``indindo bench``: its measuring functions run at small sizes and give finite figures.

Nothing here times anything against a bound: a shared machine makes timed assertions
meaningless. The tests check the figures exist, are positive and finite, and count what
they say they count.
"""

import math

import pytest

from indindo.analysis import bench
from indindo.diagrams import registry


def _positive_finite(values) -> bool:
    return all(isinstance(v, float) and math.isfinite(v) and v > 0 for v in values)


@pytest.fixture(scope="module")
def pair_speed():
    return bench.per_lane_step(("indi", "ndi_ndo"), n_lanes=4, n_steps=50)


def test_per_lane_step_names_what_it_ran(pair_speed):
    assert {k: pair_speed[k] for k in ("controllers", "lanes", "n_steps")} == {
        "controllers": ["indi", "ndi_ndo"], "lanes": 4, "n_steps": 50}


def test_per_lane_step_is_the_wall_time_over_lane_steps(pair_speed):
    # closed form: us per lane-step = wall / (lanes x steps) x 1e6
    assert pair_speed["us_per_lane_step"] == pytest.approx(
        pair_speed["wall_s"] / (4 * 50) * 1e6, rel=1e-12)


def test_per_lane_step_figures_are_positive_and_finite(pair_speed):
    assert _positive_finite([pair_speed["wall_s"], pair_speed["us_per_lane_step"]])


def test_per_law_measures_every_registered_law():
    figures = bench.per_law(n_lanes=2, n_steps=20)
    assert list(figures) == list(registry.keys()) and _positive_finite(figures.values())


def test_speed_ratio_has_every_figure():
    ratio = bench.speed_ratio(n_steps=20, control_steps=3)
    keys = ("control_us_per_lane_step", "fast_single_lane_us_per_lane_step",
            "fast_batch40_us_per_lane_step", "ratio_single_lane", "ratio_batch40")
    assert _positive_finite([ratio[k] for k in keys])


def test_lane_scaling_has_a_row_per_count():
    rows = bench.lane_scaling(counts=(1, 3), duration=0.002)
    assert ([r["lanes"] for r in rows] == [1, 3]
            and _positive_finite([r[k] for r in rows for k in ("wall_s", "us_per_lane_step")]))


def test_the_child_campaign_runs_every_registered_law():
    # the paper's six cases, one realisation, 0.01 s: 6 runs per law
    out = bench._child_campaign(tiny=True, controllers=registry.keys())
    assert ((out["lanes"], out["controllers"]) == (6 * len(registry.keys()),
                                                    list(registry.keys()))
            and _positive_finite([float(out["campaign_s"]), float(out["max_rss_kib"])]))


@pytest.fixture(scope="module")
def vehicle_cost():
    return bench.vehicle_cost(n_lanes=2, n_steps=20, repeats=1)


def test_vehicle_cost_measures_all_off_all_on_and_each_option(vehicle_cost):
    assert list(vehicle_cost["variants"]) == list(bench.vehicle_variants())


def test_vehicle_cost_figures_are_positive_and_finite(vehicle_cost):
    assert _positive_finite([r["us_per_lane_step"] for r in vehicle_cost["variants"].values()]
                            + [vehicle_cost["on_over_off"]])


def test_vehicle_cost_ratio_is_all_on_over_all_off(vehicle_cost):
    v = vehicle_cost["variants"]
    # closed form of the ratio it reports
    assert vehicle_cost["on_over_off"] == pytest.approx(
        v["all on (realistic)"]["us_per_lane_step"] / v["all off (paper)"]["us_per_lane_step"],
        rel=1e-12)


def test_the_all_on_variant_is_the_realistic_preset():
    from indindo.blocks.vehicle import REALISTIC_VEHICLE

    assert bench.vehicle_variants()["all on (realistic)"].vehicle == REALISTIC_VEHICLE


def test_the_all_off_variant_is_the_paper_model():
    assert bench.vehicle_variants()["all off (paper)"].vehicle.is_paper_model


def test_per_lane_step_runs_under_the_given_settings():
    from indindo.blocks.parameters import DEFAULT_SETTINGS

    # the realistic vehicle on 2 lanes of 20 steps: nothing diverges this early
    row = bench.per_lane_step(("indi",), n_lanes=2, n_steps=20,
                              settings=DEFAULT_SETTINGS.with_vehicle("realistic"))
    assert (row["diverged"], _positive_finite([row["us_per_lane_step"]])) == (0, True)
