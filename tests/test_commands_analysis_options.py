"""The output options of the analysis commands."""

import argparse

from indindo.analysis.commands.analysis_options import DEFAULT_OUT, add_output_options


def test_output_options_default_to_the_ignored_out_folder():
    parser = argparse.ArgumentParser()
    add_output_options(parser, "frequency")
    args = parser.parse_args([])
    assert (args.out, args.json) == (DEFAULT_OUT, None) and str(DEFAULT_OUT) == "out"


def test_the_help_names_the_section_file():
    parser = argparse.ArgumentParser()
    add_output_options(parser, "linear")
    assert "linear.md" in parser.format_help()
