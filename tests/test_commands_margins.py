"""``indindo margins``: the options, the JSON, the section and the CSV."""

from __future__ import annotations

import argparse
import json

import pytest

from indindo.analysis.commands import margins as command


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser()
    command.configure(parser)
    return parser


@pytest.mark.parametrize("bad", ["0", "-1", "nan", "inf", "x"])
def test_sample_time_must_be_positive(bad, capsys):
    with pytest.raises(SystemExit):
        _parser().parse_args(["--sample-time", bad])
    assert "--sample-time" in capsys.readouterr().err


def test_command_writes_json_section_and_csv(tmp_path, monkeypatch):
    # a coarse sample time and every law; the linear part only (the checks are tested
    # in test_margins)
    args = _parser().parse_args(["--out", str(tmp_path), "--json", str(tmp_path / "m.json"),
                                 "--no-simulate", "--sample-time", "0.002", "--frequencies", "200"])
    assert command.run(args) == 0
    data = json.loads((tmp_path / "m.json").read_text())
    assert data["sample_time_s"] == 0.002
    assert (tmp_path / "margins.md").read_text().startswith("## Margins and robustness")
    n_rows = len((tmp_path / "data" / "margins.csv").read_text().splitlines()) - 1
    assert n_rows == 6 * len(data["controllers"])
