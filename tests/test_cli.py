"""The ``indindo`` entry point: output paths checked first, bad input and Ctrl-C in one line."""

import argparse
import importlib
import sys
import types
from pathlib import Path

import pytest

from indindo.analysis import cli


#: every command with an ``--out`` folder (simulate's is optional)
OUT_COMMANDS = ("campaign", "equivalence", "frequency", "linear", "report", "simulate")


JSON_COMMANDS = ("equivalence", "frequency", "linear", "bench")


@pytest.fixture
def fake_command(monkeypatch):
    """A sub-command ``fake`` whose ``run`` does what the test sets in ``behaviour``."""
    module = types.ModuleType("indindo_fake_command")
    behaviour = {"run": lambda args: 0}
    module.configure = lambda p: p.add_argument("--out", default=None)
    module.run = lambda args: behaviour["run"](args)
    monkeypatch.setitem(sys.modules, module.__name__, module)
    monkeypatch.setitem(cli.COMMANDS, "fake", (module.__name__, "a test command"))
    return behaviour


def _interrupt(args):
    raise KeyboardInterrupt


def _bad_input(args):
    raise ValueError("--thing: 3 is\nnot allowed")


def test_ctrl_c_exits_130(fake_command, capsys):
    fake_command["run"] = _interrupt
    assert cli.main(["fake"]) == 130


def test_ctrl_c_prints_one_line_and_no_traceback(fake_command, capsys):
    fake_command["run"] = _interrupt
    cli.main(["fake"])
    assert capsys.readouterr().err.strip().splitlines() == ["interrupted"]


def test_bad_input_exits_2(fake_command, capsys):
    fake_command["run"] = _bad_input
    assert cli.main(["fake"]) == 2


def test_bad_input_is_one_error_line(fake_command, capsys):
    fake_command["run"] = _bad_input
    cli.main(["fake"])
    assert capsys.readouterr().err.splitlines() == [
        "indindo fake: error: --thing: 3 is not allowed"]


@pytest.mark.parametrize("command", OUT_COMMANDS)
def test_out_that_is_a_file_is_refused_before_the_command_runs(command, tmp_path, monkeypatch,
                                                                capsys):
    module = importlib.import_module(cli.COMMANDS[command][0])
    ran = []
    monkeypatch.setattr(module, "run", lambda args: ran.append(args) or 0)
    (tmp_path / "file").write_text("")
    code = cli.main([command, "--out", str(tmp_path / "file")])
    assert (code, ran, "--out" in capsys.readouterr().err) == (2, [], True)


@pytest.mark.parametrize("command", JSON_COMMANDS)
def test_json_that_is_a_directory_is_refused_before_the_command_runs(command, tmp_path,
                                                                     monkeypatch, capsys):
    module = importlib.import_module(cli.COMMANDS[command][0])
    ran = []
    monkeypatch.setattr(module, "run", lambda args: ran.append(args) or 0)
    code = cli.main([command, "--json", str(tmp_path), "--out", str(tmp_path)]
                    if command != "bench" else [command, "--json", str(tmp_path)])
    assert (code, ran, "--json" in capsys.readouterr().err) == (2, [], True)


@pytest.mark.parametrize("command", ["campaign", "simulate"])
def test_a_horizon_shorter_than_one_sample_is_named(command, tmp_path, capsys):
    code = cli.main([command, "--duration", "1e-9", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "shorter than one sample" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("command", ["campaign", "simulate", "report"])
def test_every_option_has_help_text(command):
    parser = argparse.ArgumentParser()
    importlib.import_module(cli.COMMANDS[command][0]).configure(parser)
    missing = [a.option_strings for a in parser._actions
               if a.option_strings and a.help in (None, "")]
    assert missing == []


@pytest.mark.parametrize("command", ["campaign", "simulate", "report"])
def test_an_unknown_controller_is_refused_in_one_line_before_the_command_runs(
        command, tmp_path, monkeypatch, capsys):
    module = importlib.import_module(cli.COMMANDS[command][0])
    ran = []
    monkeypatch.setattr(module, "run", lambda args: ran.append(args) or 0)
    code = cli.main([command, "--controllers", "indi,pid", "--out", str(tmp_path)])
    err = capsys.readouterr().err.splitlines()
    assert (code, ran, len(err), "unknown controller 'pid'; known: indi," in err[0]) == (
        2, [], 1, True)


@pytest.mark.parametrize("command", ["campaign", "simulate", "report"])
@pytest.mark.parametrize("options, named", [
    (["--thrust-to-weight", "0.5"], "--thrust-to-weight"),
    (["--thrust-to-weight", "nan"], "--thrust-to-weight"),
    (["--rotor-tau", "-0.01"], "--rotor-tau"),
    (["--rotor-tau", "0"], "--rotor-tau"),
    (["--imu-latency", "-1"], "--imu-latency"),
    (["--command-latency", "-2"], "--command-latency"),
    (["--command-latency", "100000"], "--command-latency"),
])
def test_a_bad_vehicle_option_is_refused_in_one_line_before_the_command_runs(
        command, options, named, tmp_path, monkeypatch, capsys):
    module = importlib.import_module(cli.COMMANDS[command][0])
    ran = []
    monkeypatch.setattr(module, "run", lambda args: ran.append(args) or 0)
    code = cli.main([command, *options, "--out", str(tmp_path)])
    err = capsys.readouterr().err.splitlines()
    assert (code, ran, len(err), named in err[0]) == (2, [], 1, True)


@pytest.mark.parametrize("options", [["--rotor-feedback", "guessed"], ["--vehicle", "toy"]])
def test_an_unknown_vehicle_choice_is_refused_by_the_parser(options, tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["campaign", *options, "--out", str(tmp_path)])
    assert (stop.value.code, options[0] in capsys.readouterr().err) == (2, True)


def test_simulate_prints_the_rotor_input_metrics_of_the_realistic_vehicle(capsys):
    code = cli.main(["simulate", "--vehicle", "realistic", "--duration", "0.002"])
    out = capsys.readouterr().out
    assert (code, out.count("frac_at_limit=")) == (0, 2)


#: every command that writes, with what it needs besides its output options
WRITING_COMMANDS = {"campaign": [], "simulate": [], "report": [], "equivalence": [],
                    "frequency": [], "linear": [], "sweep": ["examples/quick_sweep.toml"]}


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="no /proc")
@pytest.mark.parametrize("command", sorted(WRITING_COMMANDS))
def test_out_in_proc_is_refused_in_one_line_before_any_work(command, monkeypatch, capsys):
    # os.access says yes for root there: the folder and a probe file must be created
    module = importlib.import_module(cli.COMMANDS[command][0])
    ran = []
    monkeypatch.setattr(module, "run", lambda args: ran.append(args) or 0)
    code = cli.main([command, *WRITING_COMMANDS[command], "--out", "/proc/x"])
    err = capsys.readouterr().err.splitlines()
    assert (code, ran, err) == (2, [], [f"indindo {command}: error: --out: cannot create "
                                        "the folder '/proc/x' (No such file or directory)"])


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="no /proc")
@pytest.mark.parametrize("option", ["--json", "--sweep-dir"])
def test_json_and_sweep_dir_in_proc_are_refused_before_any_work(option, tmp_path, monkeypatch,
                                                                capsys):
    command = "equivalence" if option == "--json" else "report"
    module = importlib.import_module(cli.COMMANDS[command][0])
    ran = []
    monkeypatch.setattr(module, "run", lambda args: ran.append(args) or 0)
    code = cli.main([command, option, "/proc/x/y", "--out", str(tmp_path)])
    err = capsys.readouterr().err.splitlines()
    assert (code, ran, len(err), f"error: {option}: cannot create" in err[0]) == (
        2, [], 1, True)


@pytest.mark.parametrize("command", ["campaign", "simulate", "report"])
@pytest.mark.parametrize("options, message", [
    (["--duration", "-1"], "--duration must be a finite number of seconds > 0, got -1.0"),
    (["--duration", "inf"], "--duration must be a finite number of seconds > 0, got inf"),
    (["--seed", "-3"], "--seed must be an integer from 0 to 2**63 - 1, got -3"),
])
def test_a_bad_run_option_is_named_as_typed(command, options, message, tmp_path, capsys):
    code = cli.main([command, *options, "--out", str(tmp_path)])
    assert (code, capsys.readouterr().err.splitlines()) == (
        2, [f"indindo {command}: error: {message}"])


@pytest.mark.parametrize("command", ["campaign", "report"])
def test_reps_0_is_the_only_line_no_note_before_it(command, tmp_path, capsys):
    # 0.5 s ends before the steady-state window: the note would come first
    code = cli.main([command, "--reps", "0", "--duration", "0.5", "--out", str(tmp_path)])
    assert (code, capsys.readouterr().err.splitlines()) == (
        2, [f"indindo {command}: error: --reps must be an integer from 1 to 100000, got 0"])
