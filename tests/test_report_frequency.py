"""The frequency section of the report: every number printed comes from the summary."""

from __future__ import annotations

import math

import matplotlib
import pytest

matplotlib.use("Agg")

from indindo.analysis import frequency as fq  # noqa: E402
from indindo.analysis.format import number  # noqa: E402
from indindo.analysis.report.frequency import section_text  # noqa: E402
from indindo.blocks.parameters import DEFAULT_SETTINGS


S = DEFAULT_SETTINGS


@pytest.fixture(scope="module")
def summary():
    # the section's text reads every number of the summary, whatever its noise run's size
    return fq.summary(S, n_noise_steps=50_000)


# ------------------------------------------------------------ output
def test_every_number_in_the_section_is_computed(summary, printed_numbers, summary_values):
    text = section_text(summary)
    allowed = set()
    for v in summary_values(summary):
        allowed.add(number(v, 3))
        if v >= 0:
            allowed.add(number(math.sqrt(v), 3))  # standard deviations from variances
    for tok in printed_numbers(text):
        assert tok in allowed, f"number {tok!r} in the section is not from the summary"


def test_section_factor_is_the_computed_factor(summary):
    text = section_text(summary)
    assert f"factor {number(summary['estimators']['bandwidth_factor_force'], 3)}" in text
