"""Output plumbing shared by the analysis commands."""

import argparse
from indindo.analysis.sections import add_output_options, write_markdown


def test_write_markdown_creates_the_folder_and_returns_the_path(tmp_path):
    path = write_markdown(tmp_path / "new", "linear", "# Linear\n")
    assert path == tmp_path / "new" / "linear.md" and path.read_text() == "# Linear\n"


def test_write_markdown_leaves_no_temporary_file(tmp_path):
    write_markdown(tmp_path, "linear", "# Linear\n")
    assert [p.name for p in tmp_path.iterdir()] == ["linear.md"]


def test_output_options_default_to_the_ignored_out_folder():
    parser = argparse.ArgumentParser()
    add_output_options(parser, "frequency")
    args = parser.parse_args([])
    assert (str(args.out), args.json) == ("out", None)
