"""What every section writer shares: the context's paths, the output type, figures saved
with reproducible bytes and embedded by their first file."""

from pathlib import Path

import pytest
from matplotlib.figure import Figure

from indindo.analysis.report.context import (DPI, SectionOutput, count_word, img, save_figure,
                                             section)


def test_a_section_flattens_a_figures_list_of_files():
    out = section(["a"], [Path("t.csv"), [Path("f.png"), Path("f.svg")]])
    assert out == SectionOutput(("a",), (Path("t.csv"), Path("f.png"), Path("f.svg")))


def test_a_figure_is_embedded_by_its_first_file_and_links_the_others(tmp_path):
    text = img(tmp_path, [tmp_path / "figures" / "f.png", tmp_path / "figures" / "f.svg"], "alt")
    assert text == "![alt](figures/f.png)\n\n[SVG](figures/f.svg)"


@pytest.mark.parametrize("n, word", [(0, "no"), (2, "two"), (9, "nine"), (12, "12")])
def test_counts_below_ten_are_spelt_out(n, word):
    assert count_word(n) == word


def _figure() -> Figure:
    fig = Figure(figsize=(2, 1.5))
    fig.add_subplot().plot([0, 1], [1, 0])
    return fig


def test_a_saved_figure_is_png_and_svg_at_the_reports_resolution(tmp_path):
    paths = save_figure(_figure(), tmp_path / "fig", svg=True)
    assert [p.name for p in paths] == ["fig.png", "fig.svg"] and DPI == 120


def test_saving_a_figure_twice_gives_the_same_bytes(tmp_path):
    first = [p.read_bytes() for p in save_figure(_figure(), tmp_path / "a", svg=True)]
    second = [p.read_bytes() for p in save_figure(_figure(), tmp_path / "b", svg=True)]
    assert first == second


def test_a_saved_figure_is_released(tmp_path):
    fig = _figure()
    save_figure(fig, tmp_path / "fig")
    assert fig.axes == []
