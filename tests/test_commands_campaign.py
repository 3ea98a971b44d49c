"""``indindo campaign``: tables, manifest and summary on the command line, bad input in one line."""

import csv
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from indindo.analysis import outputs
from indindo.analysis.campaign.cases import paper_cases
from indindo.analysis.campaign.run import SUMMARY_COLUMNS, run_campaign
from indindo.analysis.cli import main
from indindo.analysis.commands.campaign import format_summary
from indindo.blocks.parameters import DEFAULT_SETTINGS
from indindo.diagrams import registry


SHORT = replace(DEFAULT_SETTINGS, duration=0.03)


@pytest.fixture(scope="module")
def small_campaign():
    return run_campaign(paper_cases(["nominal", "bad_sensors"]), SHORT, reps=3, seed=0)


def _interrupt_while_writing_the_summary(monkeypatch):
    render = outputs.csv_text

    def interrupted(rows, columns):
        if columns == SUMMARY_COLUMNS:  # metrics.csv has been produced
            raise KeyboardInterrupt
        return render(rows, columns)

    monkeypatch.setattr(outputs, "csv_text", interrupted)


def test_cli_interrupted_campaign_exits_130_without_a_manifest(tmp_path, monkeypatch, capsys):
    _interrupt_while_writing_the_summary(monkeypatch)
    code = main(["campaign", "--cases", "nominal", "--duration", "0.01", "--out", str(tmp_path)])
    assert (code, sorted(p.name for p in tmp_path.iterdir())) == (130, [])


def test_the_summary_text_carries_the_note(small_campaign):
    text = format_summary(small_campaign.summary, small_campaign.notes)
    assert text.splitlines()[-1] == f"note: {small_campaign.notes[0]}"


def test_cli_prints_the_note_on_stderr_and_in_the_manifest(tmp_path, capsys):
    main(["campaign", "--cases", "nominal", "--duration", "0.01", "--out", str(tmp_path)])
    notes = json.loads((tmp_path / "manifest.json").read_text())["notes"]
    assert len(notes) == 1 and f"note: {notes[0]}" in capsys.readouterr().err


def test_cli_refuses_reps_beyond_memory_in_one_line(tmp_path, capsys):
    code = main(["campaign", "--cases", "bad_sensors", "--reps", "1000000000000",
                 "--out", str(tmp_path)])
    err = capsys.readouterr().err.splitlines()
    assert (code, len(err), list(tmp_path.iterdir())) == (2, 1, [])


def test_cli_refuses_a_non_positive_memory_limit(tmp_path, capsys):
    code = main(["campaign", "--cases", "nominal", "--max-memory-gb", "-1",
                 "--out", str(tmp_path)])
    assert code == 2 and "--max-memory-gb" in capsys.readouterr().err


def test_cli_writes_both_tables_and_the_manifest(tmp_path, capsys):
    code = main(["campaign", "--cases", "nominal", "--duration", "0.01", "--out", str(tmp_path)])
    assert (code, sorted(p.name for p in tmp_path.iterdir())) == (
        0, ["manifest.json", "metrics.csv", "summary.csv"])


def test_cli_footer_reports_the_seed_of_the_scenario_file(tmp_path, capsys):
    scenarios = tmp_path / "cases.toml"
    scenarios.write_text('[[case]]\nname = "own"\nsensor = "high_quality"\nreps = 1\n'
                         'seed = 7\n')
    main(["campaign", "--scenarios", str(scenarios), "--duration", "0.01", "--seed", "3",
          "--out", str(tmp_path / "out")])
    assert ", seed 7:" in capsys.readouterr().out


def test_cli_reports_bad_input_without_traceback(tmp_path, capsys):
    code = main(["campaign", "--cases", "nominal", "--reps", "0", "--out", str(tmp_path)])
    assert code == 2 and "reps" in capsys.readouterr().err


def test_cli_runs_a_scenario_file(tmp_path):
    scenarios = tmp_path / "cases.toml"
    scenarios.write_text('[[case]]\nname = "gusty"\nwind = "strong_gusty"\n'
                         'sensor = "high_quality"\nreps = 2\n')
    code = main(["campaign", "--scenarios", str(scenarios), "--duration", "0.01",
                 "--out", str(tmp_path)])
    with (tmp_path / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert code == 0 and [(r["case"], r["rep"]) for r in rows] == [
        ("gusty", "0"), ("gusty", "0"), ("gusty", "1"), ("gusty", "1")]


def test_cli_names_the_bad_key_of_a_scenario_file(tmp_path, capsys):
    scenarios = tmp_path / "cases.toml"
    scenarios.write_text('[[case]]\nname = "x"\ntfinal = 3\n')
    code = main(["campaign", "--scenarios", str(scenarios), "--out", str(tmp_path)])
    assert code == 2 and "'tfinal'" in capsys.readouterr().err


def test_cli_names_an_unknown_controller_in_one_line_before_any_work(tmp_path, capsys):
    code = main(["campaign", "--controllers", "indi,pid", "--duration", "0.01",
                 "--out", str(tmp_path)])
    err = capsys.readouterr().err.splitlines()
    assert (code, list(tmp_path.iterdir()), err) == (2, [], [
        "indindo campaign: error: --controllers: unknown controller 'pid'; known: "
        + ", ".join(registry.keys())])


def test_cli_refuses_a_reference_outside_the_controllers(tmp_path, capsys):
    code = main(["campaign", "--controllers", "indi,ndi", "--reference", "ndi_ndo",
                 "--out", str(tmp_path)])
    assert code == 2 and "--reference: 'ndi_ndo'" in capsys.readouterr().err


def test_cli_writes_the_chosen_controllers(tmp_path, capsys):
    main(["campaign", "--cases", "nominal", "--controllers", "ndi,indi", "--duration", "0.01",
          "--out", str(tmp_path)])
    with (tmp_path / "summary.csv").open() as fh:
        assert [r["controller"] for r in csv.DictReader(fh)] == ["ndi", "indi"]


def test_cli_reference_defaults_to_the_first_controller_without_indi(tmp_path, capsys):
    main(["campaign", "--cases", "nominal", "--controllers", "ndi_mbo,ndi", "--duration", "0.01",
          "--out", str(tmp_path)])
    assert json.loads((tmp_path / "manifest.json").read_text())["reference"] == "ndi_mbo"


# ---------------------------------------------------------------- the tables are numeric
#: the columns of the output tables that hold text; every other column holds numbers
TEXT_COLUMNS = {"case", "controller", "variant", "metric", "key", "verdict", "statement",
                "source", "evidence", "reading", "claim", "label"}


#: the paper's pair (the default) and every law beyond it
CONTROLLER_SETS = {"paper_pair": "indi,ndi_ndo", "five_laws": "indi,ndi_ndo,ndi,ndi_mbo,ndi_eso"}


@pytest.fixture(scope="module", params=list(CONTROLLER_SETS))
def campaign_dir(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param)
    code = main(["campaign", "--cases", "nominal,bad_sensors", "--reps", "2",
                 "--duration", "0.05", "--controllers", CONTROLLER_SETS[request.param],
                 "--out", str(out)])
    assert code == 0
    return out


def _value_cells(path: Path) -> list[tuple[str, str]]:
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [(col, cell) for row in rows for col, cell in row.items() if col not in TEXT_COLUMNS]


def _unparsable(path: Path) -> list[tuple[str, str]]:
    bad = []
    for col, cell in _value_cells(path):
        try:
            float(cell)
        except ValueError:
            bad.append((col, cell))
    return bad


def _non_numeric_columns(path: Path) -> list[str]:
    frame = pd.read_csv(path)
    return [c for c in frame.columns
            if c not in TEXT_COLUMNS and not pd.api.types.is_numeric_dtype(frame[c])]


def test_the_campaign_writes_both_tables(campaign_dir):
    assert sorted(p.name for p in campaign_dir.glob("*.csv")) == ["metrics.csv", "summary.csv"]


@pytest.mark.parametrize("name", ["metrics.csv", "summary.csv"])
def test_every_value_cell_of_a_campaign_table_parses_as_a_float(campaign_dir, name):
    assert _unparsable(campaign_dir / name) == []


@pytest.mark.parametrize("name", ["metrics.csv", "summary.csv"])
def test_pandas_reads_every_value_column_of_a_campaign_table_as_numbers(campaign_dir, name):
    assert _non_numeric_columns(campaign_dir / name) == []


def test_the_campaign_tables_have_value_cells(campaign_dir):
    # (1 realisation of nominal + 2 of bad_sensors) x controllers rows, 10 value columns
    # (rep, the S14 ones, the reference's, diverged, diverged_at) + the 9 rotor-input ones
    # + energy_applied + off_track_time and lost
    n_controllers = len(CONTROLLER_SETS[campaign_dir.name.rstrip("0123456789")].split(","))
    assert len(_value_cells(campaign_dir / "metrics.csv")) == 3 * n_controllers * (10 + 9 + 3)


# ---------------------------------------------------------------- imports on demand
#: what a campaign on the fast engine must not import: python-control ("control" itself
#: may be a lazy placeholder), matplotlib, sympy, scipy.stats (the claims' quantiles)
HEAVY = ("control.iosys", "matplotlib", "sympy", "scipy.stats")


def _loaded(code: str) -> set[str]:
    """The ``HEAVY`` modules in ``sys.modules`` after ``code`` runs in a fresh interpreter."""
    probe = (f"{code}\nimport json, sys\n"
             f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          check=True, timeout=600)
    return set(json.loads(done.stdout.strip().splitlines()[-1]))


def test_a_fast_campaign_command_imports_no_heavy_package(tmp_path):
    # the fast engine on the same lanes is what the lower layers load (nothing, once
    # blocks/ and diagrams/ import python-control on first use); the command adds nothing
    below = _loaded(
        "from dataclasses import replace\n"
        "from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS\n"
        "from indindo.diagrams.fast import Lane, run_lanes\n"
        "run_lanes([Lane(c, CASES['bad_sensors'], 3) for c in ('indi', 'ndi_ndo')],\n"
        "          replace(DEFAULT_SETTINGS, duration=0.002), reference='indi')")
    command = _loaded(
        "import contextlib, io\nfrom indindo.analysis.cli import main\nout = io.StringIO()\n"
        "with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):\n"
        f"    assert main(['campaign', '--cases', 'bad_sensors', '--reps', '1', '--duration',\n"
        f"                 '0.002', '--out', {str(tmp_path)!r}]) == 0")
    assert command <= below, f"the command imports {sorted(command - below)}"
