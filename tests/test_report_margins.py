"""Tests of analysis.report.margins: the CSV has one row per law and channel with the
summary's numbers, and the section's sentences follow the numbers."""

from __future__ import annotations

import csv
import math
from dataclasses import replace

import pytest

from indindo.analysis import margins as mg
from indindo.analysis.report import margins as rm
from indindo.blocks.parameters import DEFAULT_SETTINGS

COARSE = replace(DEFAULT_SETTINGS, sample_time=1e-3)


@pytest.fixture(scope="module")
def linear_summary():
    return mg.summary(COARSE, controllers=["ndi"], simulate=False, n_frequencies=300)


def _with_simulation(s: dict, delay_limit: int) -> dict:
    """The summary with simulated parts filled from its own linear numbers."""
    s = dict(s, simulated=True, delay={}, gain={}, noise={})
    for law in s["controllers"]:
        ch, dm = mg.smallest_delay_margin(s["margins"][law]["actuator"]["channels"])
        s["delay"][law] = {c: {"linear_channel": ch, "linear_samples": dm,
                               "linear_ms": 1e3 * dm * s["sample_time_s"],
                               "simulated": {"limit": delay_limit},
                               "simulated_ms": 1e3 * delay_limit * s["sample_time_s"],
                               "difference_samples": delay_limit - dm}
                           for c in ("nominal", "windy")}
        s["gain"][law] = {c: {"linear": 2.0, "simulated": {"limit": 2.02}, "ratio": 1.01}
                          for c in mg.CHANNELS}
        s["noise"][law] = {"predicted": {"rotor_std": [1.0] * 6},
                           "simulated": {"rotor_std": [1.05] * 6, "rotor_rate_rms": [3.0] * 6},
                           "ratio": [1.05] * 6}
    return s


def test_csv_has_one_row_per_law_and_channel(tmp_path, linear_summary):
    s = dict(linear_summary, delay={"ndi": {"nominal": {}}}, gain={"ndi": {
        c: {"linear": 1.0} for c in mg.CHANNELS}})
    path = rm.write_section(tmp_path, s=s)
    rows = list(csv.DictReader(open(tmp_path / "data" / "margins.csv")))
    assert path.exists() and [(r["law"], r["channel"]) for r in rows] == [
        ("ndi", c) for c in mg.CHANNELS]


def test_csv_delay_margin_is_the_summarys_in_ms(tmp_path, linear_summary):
    s = dict(linear_summary, delay={"ndi": {"nominal": {}}}, gain={"ndi": {
        c: {"linear": 1.0} for c in mg.CHANNELS}})
    rm.write_section(tmp_path, s=s)
    row = next(csv.DictReader(open(tmp_path / "data" / "margins.csv")))
    want = linear_summary["margins"]["ndi"]["effectiveness"]["channels"]["F_x"]
    assert float(row["delay_margin_ms"]) == pytest.approx(1e3 * want["delay_margin_s"],
                                                          rel=1e-12)


def test_delay_sentence_counts_agreement_within_one_sample(linear_summary):
    _, dm = mg.smallest_delay_margin(linear_summary["margins"]["ndi"]["actuator"]["channels"])
    near = _with_simulation(linear_summary, math.floor(dm) + 1)
    far = _with_simulation(linear_summary, math.floor(dm) + 5)
    assert "in 2 of 2 comparisons" in "\n".join(rm.section_lines(near))
    assert "in 0 of 2 comparisons" in "\n".join(rm.section_lines(far))


def test_section_has_its_title_and_a_table_per_law(linear_summary):
    text = "\n".join(rm.section_lines(_with_simulation(linear_summary, 1)))
    assert text.startswith(f"## {rm.TITLE}") and "### NDI\n" in text


def test_gain_sentence_counts_the_bracketed_channels(linear_summary):
    s = _with_simulation(linear_summary, 1)
    s["gain"]["ndi"]["F_x"]["simulated"] = {"limit": None, "stable_at": 2.04}
    for c in mg.CHANNELS[1:]:
        s["gain"]["ndi"][c]["simulated"] = {"limit": 2.04, "stable_at": 1.96}
    assert "grows in 5 of 6 channels" in "\n".join(rm.section_lines(s))


def _with_tracking(s: dict, status: str) -> dict:
    rows = {"nominal": {"status": "completed", "extra_rms_position_m": 0.0,
                        "extra_rms_attitude": 0.0},
            "c_f x2": {"status": status, "extra_rms_position_m": 2e-3,
                       "extra_rms_attitude": 1e-3}}
    return dict(s, tracking={"duration_s": 0.4, "errors": [["nominal", 1, 1, 0],
                                                           ["c_f x2", 2, 1, 0]],
                             "laws": {"ndi": rows}})


def test_tracking_table_gives_the_added_error_in_mm(linear_summary):
    text = "\n".join(rm.section_lines(_with_tracking(_with_simulation(linear_summary, 1),
                                                     "completed")))
    assert "| NDI | 2 / 1 |" in text and "Bounded under every error: 1 of 1" in text


def test_tracking_table_marks_a_diverged_run(linear_summary):
    text = "\n".join(rm.section_lines(_with_tracking(_with_simulation(linear_summary, 1),
                                                     "diverged at t=0.2 s")))
    assert "diverged at t=0.2 s" in text and "Bounded under every error: 0 of 1" in text
