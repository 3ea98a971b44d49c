"""The studies' figures: each renders from tables built by hand, a verdict per colour."""

import io

import numpy as np
import pytest

from indindo.analysis.claims import VERDICT_CODES, VERDICTS
from indindo.analysis.report.study_figures import (VERDICT_COLOURS, mismatch_figure,
                                                   tradeoff_front_figure, tradeoff_map_figure,
                                                   verdict_figure)
from indindo.analysis.studies.designs import BANDWIDTH, CUTOFF
from indindo.analysis.studies.reductions import MismatchMaps, TradeoffTables, VerdictTable


def _png_bytes(fig) -> int:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.tell()


@pytest.fixture(scope="module")
def tradeoff():
    """Two bandwidth factors x two cut-off scales of NDI+NDO against INDI, one case."""
    rows = []
    for c, ks in (("indi", (0.5,)), ("ndi_ndo", (0.5, 1.0))):
        for k in ks:
            for s in (1.0, 2.0):
                rows.append({"case": "extreme_wind", "controller": c, BANDWIDTH: k, CUTOFF: s,
                             "ratio_rms_R": 1.0 if c == "indi" else k * s,
                             "ratio_rms_p_ss": 1.0 + 0.1 * s, "rms_dw_vs_ref": 0.1 * k,
                             "noise_variance": 1e-4 * s, "energy": 50.0 + k, "rms_R": k * s,
                             "on_front": k == 0.5})
    return TradeoffTables(rows, [r for r in rows if r["on_front"]], ("extreme_wind",),
                          ("ndi_ndo",), "indi", (0.5, 1.0), (1.0, 2.0), "rms_R")


def test_the_tradeoff_maps_render(tradeoff):
    assert _png_bytes(tradeoff_map_figure(tradeoff, "extreme_wind")) > 1000


def test_the_tradeoff_front_renders(tradeoff):
    assert _png_bytes(tradeoff_front_figure(tradeoff)) > 1000


def test_the_verdict_heat_map_renders():
    codes = np.array([[VERDICT_CODES["holds"], VERDICT_CODES["reversed"]]], dtype=np.int8)
    table = VerdictTable(("claim_0",), ("base", "x=on"), codes, np.array([[0.1, np.nan]]),
                         np.zeros((1, 2)))
    assert _png_bytes(verdict_figure(table)) > 1000


def test_every_verdict_has_a_colour():
    assert list(VERDICT_COLOURS) == list(VERDICTS)


def test_the_mismatch_map_renders_with_a_stability_boundary():
    v = np.linspace(-0.5, 0.5, 3)
    rel = np.add.outer(v, v)
    maps = MismatchMaps(v, v, {"rms_p": rel}, {"rms_p": rel}, {"rms_p": rel + 1},
                        {"rms_p": np.ones((3, 3))})
    linear = {"rho": {"indi": 1.0 - 0.1 * rel}}  # crosses 1 on the grid
    assert _png_bytes(mismatch_figure(maps, linear)) > 1000


def test_the_interaction_map_renders():
    from indindo.analysis.report.study_figures import interaction_figure
    from indindo.analysis.studies.reductions import InteractionMaps

    k, cp = np.array([0.16, 1.0]), np.array([0.0, 1.0, 2.0])
    ratio = np.exp(np.outer(cp, -np.log(k)))
    maps = InteractionMaps(k, cp, ("light_model", "combined_stress"), ("ndi_ndo",), "indi",
                           "rms_R_ss", {("light_model", "ndi_ndo"): ratio,
                                        ("combined_stress", "ndi_ndo"): ratio},
                           {"light_model": ratio, "combined_stress": ratio})
    assert _png_bytes(interaction_figure(maps)) > 1000
