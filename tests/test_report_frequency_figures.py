"""The frequency analysis' figures render."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")

from indindo.analysis.report.frequency_figures import (bode_figure, gap_figure,  # noqa: E402
                                                       law_bode_figure)
from indindo.blocks.parameters import DEFAULT_SETTINGS  # noqa: E402

S = DEFAULT_SETTINGS


def test_figures_render():
    for fig in (bode_figure(S), gap_figure(S)):
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        assert buf.tell() > 1000


def test_law_figure_renders():
    buf = io.BytesIO()
    law_bode_figure(S).savefig(buf, format="png")
    assert buf.tell() > 1000
