"""``indindo bench``'s flyable figures (``analysis.bench_flyable``): both campaigns run with
the same laws, and the figures are what they say. Nothing is timed against a bound."""

import pytest

from indindo.analysis import bench_flyable
from indindo.analysis.campaign import paper_cases

LAWS = ("indi", "ndi_ndo")


@pytest.fixture(scope="module")
def cost():
    return bench_flyable.flyable_cost(LAWS, reps=1, rounds=1, duration=0.05)


def test_both_campaigns_run_every_case_with_every_law(cost):
    n = len(LAWS) * len(paper_cases())
    assert [row["lanes"] for row in cost["campaigns"].values()] == [n, n]


def test_a_lane_steps_cost_is_the_wall_time_over_the_lane_steps(cost):
    row = cost["campaigns"]["flyable"]
    assert row["us_per_lane_step"] == pytest.approx(
        row["wall_s"] / (row["lanes"] * row["n_steps"]) * 1e6, rel=1e-12)


def test_the_ratio_is_flyable_over_paper(cost):
    c = cost["campaigns"]
    assert cost["flyable_over_paper"] == (c["flyable"]["us_per_lane_step"]
                                          / c["paper"]["us_per_lane_step"])


def test_rounds_must_be_a_positive_integer():
    with pytest.raises(ValueError, match=r"rounds must be an integer >= 1, got 0"):
        bench_flyable.flyable_cost(LAWS, rounds=0)
