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


def test_each_leave_one_out_variant_is_the_realistic_preset_less_that_option():
    from indindo.blocks.vehicle import REALISTIC_VEHICLE
    from indindo.diagrams import vehicle_options

    on = [e for e in vehicle_options.entries() if e.is_on(REALISTIC_VEHICLE)]
    variants = bench.vehicle_variants()
    assert [variants[f"all on, {e.label} off (realistic)"].vehicle for e in on] == [
        e.write(REALISTIC_VEHICLE, e.off) for e in on]


def test_per_lane_step_runs_under_the_given_settings():
    from indindo.blocks.parameters import DEFAULT_SETTINGS

    # the realistic vehicle on 2 lanes of 20 steps: nothing diverges this early
    row = bench.per_lane_step(("indi",), n_lanes=2, n_steps=20,
                              settings=DEFAULT_SETTINGS.with_vehicle("realistic"))
    assert (row["diverged"], _positive_finite([row["us_per_lane_step"]])) == (0, True)


def test_lane_counts_divide_the_lane_steps_among_the_lanes():
    rows = bench.lane_counts(counts=(1, 3), lane_steps=30)
    assert [(r["lanes"], r["n_steps"]) for r in rows] == [(1, 30), (3, 10)]


def test_lane_counts_split_the_wall_time_into_set_up_and_stepping():
    row = bench.lane_counts(counts=(2,), lane_steps=40)[0]
    # closed forms of the two figures from the wall and set-up times
    assert (row["us_per_lane_step"] == pytest.approx(row["wall_s"] / 40 * 1e6, rel=1e-12)
            and row["step_us_per_lane_step"] == pytest.approx(
                (row["wall_s"] - row["setup_s"]) / 40 * 1e6, rel=1e-12))


@pytest.fixture(scope="module")
def indi_flops():
    return bench.flop_count("indi", warm_steps=1)


def test_the_counted_reference_step_is_the_lissajous_closed_form(indi_flops):
    # k Ts (1 mul), the two phases a_x t + delta_x (2 mul, 2 add), a_y t (2 mul), then
    # A s, A s, A a c, A a c, -A a a s, -A a a s (1 + 1 + 2 + 2 + 3 + 3 mul), 4 sin/cos
    assert indi_flops["reference"] == {"add": 2, "mul": 17, "div": 0, "sqrt": 0,
                                       "transcendental": 4}


def test_the_flops_of_a_lane_step_are_the_weighted_sum_of_the_counts(indi_flops):
    c = indi_flops["lane"]
    assert indi_flops["flops"] == (c["add"] + c["mul"] + c["div"] + c["sqrt"]
                                   + bench.TRANSCENDENTAL_FLOPS * c["transcendental"]) > 0


def test_the_ir_count_weighs_vectors_by_width_and_calls_as_stated():
    ir = ("  %a = fadd double %x, %y\n  %b = fmul fast <4 x double> %u, %v\n"
          "  %c = fsub double %a, 1.0\n  %d = fadd i64 %i, %j\n"
          "  %e = tail call double @llvm.sqrt.f64(double %c)\n"
          "  %f = call double @llvm.sin.f64(double %e)\n"
          "  %g = call double @cos(double %f)\n")
    # 1 fadd + 4 fmul lanes + 1 fsub + 1 sqrt; a sin and a cos; the integer add is no flop
    assert bench.ir_flops(ir) == {"counts": {"fadd": 1, "fmul": 4, "fsub": 1, "sqrt": 1,
                                             "sin": 1, "cos": 1},
                                  "flops": 7 + 2 * bench.TRANSCENDENTAL_FLOPS}


def test_the_machine_peak_is_positive_and_the_nominal_one_its_closed_form():
    peak = bench.machine_peak(matmul_size=64, repeats=1)
    nominal_ok = peak["nominal_gflops"] is None or peak["nominal_gflops"] == pytest.approx(
        peak["cores"] * peak["ghz"] * peak["flops_per_cycle"], rel=1e-12)
    assert peak["matmul_gflops"] > 0 and nominal_ok


def test_draw_cost_gives_both_figures_and_their_ratio():
    cost = bench.draw_cost(n_steps=2000, rounds=1)
    assert cost["speedup"] == pytest.approx(cost["numpy_us_per_step"]
                                            / cost["compiled_us_per_step"], rel=1e-12)
