"""The linear section of the report: every number and verdict of its text follows the
summary (a summary changed by hand changes the sentence)."""

from __future__ import annotations

import copy

import matplotlib
import pytest

matplotlib.use("Agg")

from indindo.analysis import linear as lin  # noqa: E402
from indindo.analysis.format import number  # noqa: E402
from indindo.analysis.report.linear import section_text, write_section  # noqa: E402
from indindo.blocks.parameters import DEFAULT_SETTINGS  # noqa: E402


HS = lin.hover_settings(DEFAULT_SETTINGS)


CONTROLLERS = ("indi", "ndi_ndo")


@pytest.fixture(scope="module")
def boundaries():
    return {c: lin.stability_boundary(c, HS, "mass", tol=1e-5) for c in CONTROLLERS}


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


def test_every_number_in_the_section_is_computed(small_summary, printed_numbers,
                                                  summary_values):
    s = small_summary
    text = section_text(s)
    values = summary_values(s)
    allowed = {number(v, 3) for v in values}
    allowed |= {number(100 * v, d) for v in values for d in (3, 4)}  # percentages
    allowed |= {"1", "2"}  # the trajectory frequencies named in column headers, s^2
    for tok in printed_numbers(text):
        assert tok in allowed, f"number {tok!r} in the section is not from the summary"


# ------------------------------------------------------------ computed sentences
def _changed(s, path, value):
    """A deep copy of the summary ``s`` with ``s[path[0]][path[1]]... = value``."""
    t = copy.deepcopy(s)
    node = t
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return t


def test_conclusion_says_no_loop_loses_stability_on_the_map(small_summary):
    assert "Neither loop loses stability" in section_text(small_summary)


def test_conclusion_follows_an_unstable_map(small_summary):
    s = _changed(small_summary, ("stability_map", "indi_all_stable"), False)
    s = _changed(s, ("stability_map", "indi_min_one_minus_spectral_radius"), -0.0123)
    text = section_text(s)
    assert "INDI loses stability inside the mismatch range" in text
    assert "-0.0123 for INDI" in text and "Neither loop" not in text


def test_conclusion_follows_a_boundary_near_the_map(small_summary):
    s = _changed(small_summary, ("boundaries", "ndi_ndo", "mass"), -0.7)
    assert "NDI+NDO's at -70 % (mass variation), not far beyond the map" in section_text(s)


def test_conclusion_follows_missing_boundaries(small_summary):
    s = copy.deepcopy(small_summary)
    for c in CONTROLLERS:
        for d in ("mass", "inertia", "both"):
            s["boundaries"][c][d] = None
    assert "no boundary down to -99.99 %" in section_text(s)


def test_conclusion_quotes_the_computed_ratio(small_summary):
    s = _changed(small_summary, ("disturbance_ratio", "force"), 4.56)
    assert "leaves 4.56 times the position error" in section_text(s)


def test_conclusion_follows_a_reversed_ratio(small_summary):
    s = _changed(small_summary, ("disturbance_ratio", "force"), 0.25)
    s = _changed(s, ("disturbance_ratio", "torque"), 0.3)
    text = section_text(s)
    assert "rejects slow disturbances and model errors better" in text


def test_conclusion_follows_equal_ratios(small_summary):
    s = _changed(small_summary, ("disturbance_ratio", "force"), 1.02)
    s = _changed(s, ("disturbance_ratio", "torque"), 0.97)
    assert "reject slow disturbances equally well" in section_text(s)


def test_ratio_sentence_follows_a_ratio_off_the_bandwidths(small_summary):
    s = _changed(small_summary, ("disturbance_ratio", "torque"), 2.0)
    assert "they are not; the outer loop shapes the response" in section_text(s)


def test_conclusion_follows_a_matched_observer_that_does_not_close_the_gap(small_summary):
    s = _changed(small_summary, ("matched_observer", "force"), 3.0)
    assert "does not close the gap: the ratios become 3 and" in section_text(s)


def test_modes_sentence_follows_unmatched_outer_loop_roots(small_summary):
    s = _changed(small_summary, ("outer_loop", "indi", "n_matched"), 9)
    assert "Not all 12 roots" in section_text(s) and "9 for INDI" in section_text(s)


def test_modes_sentence_places_the_estimator_mode(small_summary):
    s = _changed(small_summary, ("outer_loop", "ndi_ndo", "n_outer_faster_than_other"), 12)
    assert "NDI+NDO (slower than every outer-loop root)" in section_text(s)


def test_boundary_check_sentence_follows_the_growth(small_summary):
    check = {"stable_side_variation": -0.9, "unstable_side_variation": -0.99,
             "stable_side_growth": 2.5, "unstable_side_growth": 40.0, "steps": 100}
    s = _changed(small_summary, ("boundary_checks",), {"indi": check})
    text = section_text(s)
    assert "grows by a factor 2.5 at dm = -90 %: the boundary is not confirmed" in text


def test_write_section(tmp_path, small_summary):
    path = write_section(tmp_path, small_summary)
    assert path == tmp_path / "linear.md"
    assert path.read_text().startswith("## Closed-loop linearisation")


def test_stability_sentence_quotes_the_inner_radius(small_summary):
    s = _changed(small_summary, ("stability_map", "indi_inner_one_minus_spectral_radius_max"),
                 0.0123)
    assert "loop's spectral radius goes from" in section_text(s) and "0.0123" in section_text(s)
