"""Output plumbing shared by the analysis commands."""

import argparse
import json

from indindo.analysis.sections import add_output_options, write_json, write_markdown


def test_write_markdown_creates_the_folder_and_returns_the_path(tmp_path):
    path = write_markdown(tmp_path / "new", "linear", "# Linear\n")
    assert path == tmp_path / "new" / "linear.md" and path.read_text() == "# Linear\n"


def test_write_json_round_trips(tmp_path):
    write_json(tmp_path / "a" / "k.json", {"x_bandwidth_hz": 30.0})
    assert json.loads((tmp_path / "a" / "k.json").read_text()) == {"x_bandwidth_hz": 30.0}


def test_write_json_without_a_path_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a relative default would land here
    write_json(None, {"x": 1})
    assert list(tmp_path.iterdir()) == []


def test_write_json_leaves_no_temporary_file(tmp_path):
    write_json(tmp_path / "k.json", {"x": 1})
    assert [p.name for p in tmp_path.iterdir()] == ["k.json"]


def test_write_markdown_leaves_no_temporary_file(tmp_path):
    write_markdown(tmp_path, "linear", "# Linear\n")
    assert [p.name for p in tmp_path.iterdir()] == ["linear.md"]


def test_output_options_default_to_the_ignored_out_folder():
    parser = argparse.ArgumentParser()
    add_output_options(parser, "frequency")
    args = parser.parse_args([])
    assert (str(args.out), args.json) == ("out", None)
