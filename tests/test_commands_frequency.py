"""``indindo frequency``: the JSON, the section and the figures."""

from __future__ import annotations


import matplotlib
import pytest

matplotlib.use("Agg")

from indindo.analysis.commands import frequency as command  # noqa: E402


def test_cli_writes_json_section_and_figures(tmp_path):
    import argparse
    import json
    parser = argparse.ArgumentParser()
    command.configure(parser)
    args = parser.parse_args(["--out", str(tmp_path), "--json", str(tmp_path / "f.json"),
                              "--noise-steps", "50000"])
    assert command.run(args) == 0
    data = json.loads((tmp_path / "f.json").read_text())
    assert data["estimators"]["indi_force"]["bandwidth_hz"] == pytest.approx(30.0, rel=1e-4)
    assert (tmp_path / "frequency.md").exists()
    assert (tmp_path / "frequency_bode.png").exists()
