"""The cost of a sweep on Dask against the engine alone: its sweep and its lane-steps."""

from indindo.analysis.studies.overhead import benchmark_overhead, benchmark_spec
from indindo.analysis.studies.plan import plan_sweep
from indindo.analysis.studies.sweep_file import design_points


def test_benchmark_sweep_has_the_points_asked_for():
    assert len(design_points(benchmark_spec())) == 40


def test_benchmark_overhead_counts_the_lane_steps_of_its_sweep():
    figures = benchmark_overhead(2, duration=0.002, reps=1, workers=1, rounds=1)
    plan = plan_sweep(benchmark_spec(2, duration=0.002, reps=1))
    # 2 points x 2 cases x 1 realisation x 2 controllers x 20 steps
    assert figures["lane_steps"] == sum(t.lane_steps for t in plan.tasks) == 160
