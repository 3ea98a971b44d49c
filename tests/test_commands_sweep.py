"""``indindo sweep``: a sweep file run into a complete store."""

import pytest
import xarray as xr

from indindo.analysis.studies.store import STORE_NAME
from sweep_text import SPEC_TEXT


def test_command_writes_a_complete_store(tmp_path, capsys):
    from indindo.analysis.cli import main

    path = tmp_path / "tiny.toml"
    path.write_text(SPEC_TEXT.replace('levels = [0.5, 1.0]', 'levels = [0.5]')
                    .replace('levels = ["indi,ndi_ndo", "indi,ndi,ndi_ndo"]',
                             'levels = ["indi,ndi_ndo"]'))
    code = main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "0"])
    stored = xr.open_zarr(tmp_path / "out" / STORE_NAME, consolidated=False, chunks=None)
    assert (code, bool(stored.attrs["complete"]), stored.sizes["point"]) == (0, True, 1)


ONE_POINT = (SPEC_TEXT.replace('levels = [0.5, 1.0]', 'levels = [0.5]')
             .replace('levels = ["indi,ndi_ndo", "indi,ndi,ndi_ndo"]', 'levels = ["indi,ndi_ndo"]'))


def test_reps_duration_and_seed_override_the_file(tmp_path, capsys):
    import json

    from indindo.analysis.cli import main

    path = tmp_path / "tiny.toml"
    path.write_text(ONE_POINT)
    code = main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "0",
                 "--reps", "1", "--duration", "0.005", "--seed", "7"])
    stored = xr.open_zarr(tmp_path / "out" / STORE_NAME, consolidated=False, chunks=None)
    spec = json.loads(stored.attrs["spec_json"])
    assert (code, spec["reps"], spec["duration"], spec["seed"]) == (0, 1, 0.005, 7)


@pytest.mark.parametrize("options, message", [
    (["--reps", "0"], "--reps must be an integer from 1 to 100000, got 0"),
    (["--duration", "-1"], "--duration must be a finite number of seconds > 0, got -1.0"),
    (["--duration", "1e-9"], "--duration: 1e-09 s is shorter than one sample"),
    (["--seed", "-1"], "--seed must be an integer from 0 to 2**63 - 1, got -1"),
    (["--wait-workers", "0"], "--wait-workers must be a number of seconds > 0, got 0.0"),
    (["--connect-timeout", "nan"], "--connect-timeout must be a number of seconds > 0"),
])
def test_a_bad_override_is_one_line_naming_the_option(options, message, tmp_path, capsys):
    from indindo.analysis.cli import main

    path = tmp_path / "tiny.toml"
    path.write_text(ONE_POINT)
    code = main(["sweep", str(path), "--out", str(tmp_path / "out"), *options])
    err = capsys.readouterr().err.splitlines()
    assert (code, len(err), err[0].startswith(f"indindo sweep: error: {message}"),
            (tmp_path / "out" / STORE_NAME).exists()) == (2, 1, True, False)


@pytest.mark.parametrize("text", ["", '[sweep]\ncases = ["nominal"]\n'])
def test_an_empty_or_factor_less_sweep_file_is_refused_in_one_line(text, tmp_path, capsys):
    from indindo.analysis.cli import main

    path = tmp_path / "empty.toml"
    path.write_text(text)
    code = main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "0"])
    err = capsys.readouterr().err.splitlines()
    assert (code, len(err), "[[factor]] tables (at least one" in err[0]) == (2, 1, True)


def test_a_resumed_sweep_says_so_and_counts_from_what_is_done(tmp_path, capsys):
    from indindo.analysis.cli import main

    path = tmp_path / "tiny.toml"
    path.write_text(ONE_POINT)
    main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "0"])
    capsys.readouterr()
    main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "0"])
    err = capsys.readouterr().err
    assert err.splitlines()[0] == "sweep: resuming, 1 of 1 tasks done, nothing left to run"


@pytest.mark.parametrize("lanes, message", [
    ("0", "--task-lanes must be an integer >= 1, got 0"),
    ("1", "--task-lanes: a task holds whole realisations (2 controllers each), so it needs "
          "at least 2 lanes, got 1"),
])
def test_a_bad_task_size_names_the_option(lanes, message, tmp_path, capsys):
    from indindo.analysis.cli import main

    path = tmp_path / "tiny.toml"
    path.write_text(ONE_POINT)
    code = main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "0",
                 "--task-lanes", lanes])
    assert (code, capsys.readouterr().err.splitlines()) == (
        2, [f"indindo sweep: error: {message}"])
