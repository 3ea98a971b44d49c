"""``indindo report``: the options in force as one command line, bad options refused in one
line before any run."""

import argparse
from pathlib import Path

import matplotlib
import pytest

from indindo.analysis.cli import main
from indindo.analysis.commands.report import command_line, execution_line
from indindo.analysis.report import build

matplotlib.use("Agg")


QUICK_ARGS = ["report", "--quick", "--no-sections", "--case", "extreme_wind"]


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> Path:
    """One quick report through the CLI (ablations on, other analyses off)."""
    out = tmp_path_factory.mktemp("report")
    code = main(QUICK_ARGS + ["--out", str(out)])
    assert code == 0
    return out


def test_command_line_leaves_out_the_output_folder():
    args = argparse.Namespace(command="report", cases=None, seed=0, quick=True,
                              out=Path("/abs/where"), _module="x")
    assert command_line(args) == "indindo report --seed 0 --quick"


def test_command_line_shows_no_absolute_path():
    args = argparse.Namespace(scenarios=Path("/elsewhere/cases.toml"))
    assert command_line(args) == "indindo report --scenarios cases.toml"


def test_unknown_history_case_is_an_error(tmp_path, capsys):
    code = main(["report", "--quick", "--case", "no_such_case", "--out", str(tmp_path)])
    assert code == 2 and "no_such_case" in capsys.readouterr().err


def test_unknown_law_on_the_command_line_is_an_error(tmp_path, capsys):
    code = main(["report", "--quick", "--laws", "indi,pid", "--out", str(tmp_path)])
    assert code == 2 and "--laws: unknown controller 'pid'" in capsys.readouterr().err


@pytest.mark.parametrize("options, named", [
    (["--studies", "all"], "--studies"),
    (["--workers", "two"], "--workers"),
    (["--workers", "-1"], "--workers"),
    (["--workers", "0", "--scheduler", "tcp://127.0.0.1:1"], "--workers"),
    (["--sweep-dir", "{out}/sweeps"], "--sweep-dir"),
])
def test_a_bad_study_option_is_one_line_naming_it_before_any_run(options, named, tmp_path,
                                                                 monkeypatch, capsys):
    ran = []
    monkeypatch.setattr(build, "run_campaign", lambda *a, **k: ran.append(a))
    argv = [o.format(out=tmp_path) for o in options]
    code = main(["report", "--quick", *argv, "--out", str(tmp_path)])
    err = capsys.readouterr().err.splitlines()
    assert (code, ran, len(err), named in err[0]) == (2, [], 1, True)


def test_command_line_leaves_out_where_the_studies_ran():
    args = argparse.Namespace(quick=True, scheduler="tcp://host:8786", workers="2",
                              sweep_dir=Path("sweeps"))
    assert (command_line(args), execution_line(args)) == (
        "indindo report --quick", "--scheduler tcp://host:8786 --workers 2 --sweep-dir sweeps")


def test_an_unreachable_scheduler_is_one_line_before_any_campaign(tmp_path, monkeypatch,
                                                                  capsys):
    import socket

    from indindo.analysis import cli
    from indindo.analysis.commands import report

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    built = []
    monkeypatch.setattr(report, "build_report", lambda *a, **k: built.append(a))
    code = cli.main(["report", "--out", str(tmp_path / "r"), "--scheduler", address,
                     "--connect-timeout", "0.5"])
    err = capsys.readouterr().err.splitlines()
    assert (code, built, err) == (1, [], [
        f"indindo report: error: --scheduler: no Dask scheduler answers at {address!r} "
        f"within 0.5 s (--connect-timeout)"])


def test_the_cluster_options_stay_out_of_the_reports_command_line():
    import argparse

    from indindo.analysis.commands.report import command_line, configure, execution_line

    parser = argparse.ArgumentParser()
    configure(parser)
    args = parser.parse_args(["--scheduler", "tcp://h:1", "--connect-timeout", "2",
                              "--wait-workers", "9"])
    assert (command_line(args), execution_line(args)) == (
        "indindo report --seed 0 --engine fast",
        "--scheduler tcp://h:1 --connect-timeout 2.0 --wait-workers 9.0")
