"""``indindo equivalence``: the section and the JSON, bad input in one line."""

import json

import pytest

from indindo.analysis.commands import equivalence as command
from indindo.analysis.symbolic import GAP_SCENARIOS


def test_cli_writes_section_and_json(tmp_path):
    import argparse

    parser = argparse.ArgumentParser()
    command.configure(parser)
    args = parser.parse_args(["--out", str(tmp_path / "rep"), "--json",
                              str(tmp_path / "eq.json"), "--steps", "60"])
    assert command.run(args) == 0
    text = (tmp_path / "rep" / "equivalence.md").read_text()
    assert "S_k" in text and "What this means in practice" in text
    data = json.loads((tmp_path / "eq.json").read_text())
    assert data["all_passed"] and len(data["gap"]) == len(GAP_SCENARIOS)


def test_cli_rejects_too_few_steps():
    import argparse

    parser = argparse.ArgumentParser()
    command.configure(parser)
    with pytest.raises(ValueError, match="steps"):
        command.run(parser.parse_args(["--steps", "1"]))
