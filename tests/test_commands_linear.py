"""``indindo linear``: its progress on stderr."""

from __future__ import annotations

import argparse

import matplotlib
import pytest

matplotlib.use("Agg")

from indindo.analysis import linear as lin  # noqa: E402
from indindo.analysis.commands import linear as command  # noqa: E402
from indindo.blocks.parameters import DEFAULT_SETTINGS  # noqa: E402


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


def test_cli_prints_progress_on_stderr(monkeypatch, capsys, tmp_path, small_summary):
    def fake_summary(settings, *, grid, simulate, progress):
        progress(1, 2)
        progress(2, 2)
        return small_summary

    monkeypatch.setattr(command, "summary", fake_summary)
    parser = argparse.ArgumentParser()
    command.configure(parser)
    command.run(parser.parse_args(["--out", str(tmp_path), "--no-simulate"]))
    err = capsys.readouterr().err
    assert "linear [" in err and "100.0%" in err and "ETA" in err
