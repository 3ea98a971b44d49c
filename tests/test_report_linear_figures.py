"""The linear analysis' figures render."""

from __future__ import annotations

import io

import matplotlib
import pytest

matplotlib.use("Agg")

from indindo.analysis import linear as lin  # noqa: E402
from indindo.analysis.report.linear_figures import (disturbance_figure, stability_map_figure)  # noqa: E402
from indindo.blocks.parameters import DEFAULT_SETTINGS  # noqa: E402


# ------------------------------------------------------------ output
@pytest.fixture(scope="module")
def recorded_summary():
    calls = []
    s = lin.summary(DEFAULT_SETTINGS, grid=3, simulate=False, boundary_tol=1e-4,
                    progress=lambda done, total: calls.append((done, total)))
    return s, calls


@pytest.fixture(scope="module")
def small_summary(recorded_summary):
    return recorded_summary[0]


def test_figures_render(small_summary):
    for fig in (stability_map_figure(small_summary), disturbance_figure(DEFAULT_SETTINGS)):
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        assert buf.tell() > 1000
