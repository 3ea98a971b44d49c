"""Output files: atomic writes, reproducible figure bytes, output paths checked first."""

import csv
import json
import math
import os
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd

matplotlib.use("Agg")

import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from indindo.analysis.outputs import (MANIFEST_NAME, atomic_file, atomic_savefig,  # noqa: E402
                                      atomic_write, atomic_write_many, check_out_dir,
                                      check_out_file, csv_text, current_umask, format_cell,
                                      json_safe, machine_kind, utc_now, write_json,
                                      write_markdown, write_tables_with_manifest)


def _figure() -> Figure:
    fig = Figure(figsize=(3, 2))
    fig.add_subplot().plot([0, 1, 2], [0, 1, 4], label="x^2")
    return fig


def test_atomic_write_writes_the_content(tmp_path):
    path = atomic_write(tmp_path / "a" / "t.txt", "1,2\n")
    assert path.read_text() == "1,2\n"


def test_atomic_write_leaves_no_temporary_file(tmp_path):
    atomic_write(tmp_path / "t.txt", b"x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.txt"]


def test_atomic_write_keeps_the_old_file_when_interrupted(tmp_path, monkeypatch):
    path = tmp_path / "t.txt"
    path.write_text("old")

    def interrupted(*_args):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        atomic_write(path, "new")
    assert [p.name for p in tmp_path.iterdir()] == ["t.txt"] and path.read_text() == "old"


def test_atomic_write_many_renames_nothing_when_a_file_fails(tmp_path):
    (tmp_path / "a.csv").write_text("old a")
    with pytest.raises(TypeError):
        atomic_write_many({tmp_path / "a.csv": "new a", tmp_path / "b.csv": 3})
    assert [p.name for p in tmp_path.iterdir()] == ["a.csv"]


def test_atomic_file_appears_only_when_the_block_ends(tmp_path):
    with atomic_file(tmp_path / "r.bin") as fh:
        fh.write(b"abc")
        inside = (tmp_path / "r.bin").exists()
    assert (inside, (tmp_path / "r.bin").read_bytes()) == (False, b"abc")


def test_atomic_file_leaves_nothing_when_the_block_raises(tmp_path):
    with pytest.raises(RuntimeError):
        with atomic_file(tmp_path / "r.bin") as fh:
            fh.write(b"abc")
            raise RuntimeError("stop")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("suffix", ["svg", "png"])
def test_the_same_figure_gives_the_same_bytes(tmp_path, suffix):
    a = atomic_savefig(_figure(), tmp_path / f"a.{suffix}").read_bytes()
    b = atomic_savefig(_figure(), tmp_path / f"b.{suffix}").read_bytes()
    assert a == b


def test_svg_has_no_date(tmp_path):
    svg = atomic_savefig(_figure(), tmp_path / "f.svg").read_text()
    assert "<dc:date>" not in svg


def test_out_dir_may_not_exist_yet(tmp_path):
    assert check_out_dir(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"


def test_out_dir_that_is_a_file_is_refused_naming_the_option(tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(ValueError, match="^--out: .* is a file"):
        check_out_dir(tmp_path / "f")


def test_out_dir_under_a_file_is_refused_naming_the_option(tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(ValueError, match="^--out: .*which is a file"):
        check_out_dir(tmp_path / "f" / "sub")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_out_dir_that_cannot_be_written_is_refused(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(ValueError, match="^--out: .*not writable"):
            check_out_dir(locked)
    finally:
        locked.chmod(0o700)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_out_dir_that_cannot_be_created_is_refused(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(ValueError, match="^--out: cannot create the folder"):
            check_out_dir(locked / "sub")
    finally:
        locked.chmod(0o700)


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="no /proc")
def test_out_dir_in_proc_is_refused_even_for_root():
    # os.access says yes here for root; only creating the folder tells
    with pytest.raises(ValueError, match="^--out: cannot create the folder '/proc/x'"):
        check_out_dir("/proc/x")


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="no /proc")
def test_an_existing_folder_without_room_for_a_file_is_refused_even_for_root():
    with pytest.raises(ValueError, match="^--out: '/proc' is not writable"):
        check_out_dir("/proc")


def test_the_probe_leaves_the_folder_empty(tmp_path):
    check_out_dir(tmp_path / "new")
    assert list((tmp_path / "new").iterdir()) == []


def test_json_path_in_proc_is_refused_naming_the_option():
    with pytest.raises(ValueError, match="^--json: cannot create the folder"):
        check_out_file("/proc/x/k.json")


@pytest.fixture
def umask():
    """Set the process's umask for a test; the old one back after it."""
    old = os.umask(0o022)
    os.umask(old)
    yield lambda mask: os.umask(mask)
    os.umask(old)


@pytest.mark.parametrize("mask", [0o022, 0o002, 0o077, 0o027])
def test_atomic_write_gives_the_mode_of_the_umask(tmp_path, umask, mask):
    umask(mask)
    path = atomic_write(tmp_path / "t.txt", "x")
    assert (path.stat().st_mode & 0o777) == 0o666 & ~mask


@pytest.mark.parametrize("mask", [0o022, 0o077])
def test_atomic_file_gives_the_mode_of_the_umask(tmp_path, umask, mask):
    umask(mask)
    with atomic_file(tmp_path / "r.bin") as fh:
        fh.write(b"abc")
    assert ((tmp_path / "r.bin").stat().st_mode & 0o777) == 0o666 & ~mask


def test_tables_and_manifest_are_readable_by_others_under_umask_022(tmp_path, umask):
    umask(0o022)
    write_tables_with_manifest(tmp_path, {"a.csv": ([{"x": 1.0}], ["x"])}, manifest={})
    modes = {p.name: p.stat().st_mode & 0o777 for p in tmp_path.iterdir()}
    assert modes == {"a.csv": 0o644, MANIFEST_NAME: 0o644}


def test_the_umask_is_read_without_being_changed(umask):
    umask(0o027)
    assert (current_umask(), os.umask(0o027)) == (0o027, 0o027)


def test_machine_kind_names_the_cpu_and_the_blas():
    kind = machine_kind()
    assert sorted(kind) == ["blas", "cpu_kind", "machine", "vector_extension"] and \
        kind["cpu_kind"] != "unknown"


def test_json_path_that_is_a_directory_is_refused(tmp_path):
    with pytest.raises(ValueError, match="^--json: .* is a directory"):
        check_out_file(tmp_path)


def test_json_path_under_a_file_is_refused(tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(ValueError, match="^--json: .*which is a file"):
        check_out_file(tmp_path / "f" / "k.json")


def test_json_path_in_a_new_folder_is_accepted(tmp_path):
    assert check_out_file(tmp_path / "new" / "k.json") == tmp_path / "new" / "k.json"


# ------------------------------------------------------------------ tables
@pytest.mark.parametrize("value, cell", [(np.float64(908.4371557386846), "908.4371557386846"),
                                         (math.nan, "nan"), (None, "nan"), (True, "1"),
                                         (np.bool_(False), "0"), (np.int64(3), "3"),
                                         ("nominal", "nominal")])
def test_a_cell_is_a_plain_number_or_the_text(value, cell):
    assert format_cell(value) == cell


def test_a_diverged_run_is_written_as_1_with_its_time():
    rows = [{"case": "c", "controller": "indi", "rep": 0, "diverged": True, "diverged_at": 0.25}]
    assert csv_text(rows, ("diverged", "diverged_at")) == "diverged,diverged_at\n1,0.25\n"


def test_tables_without_a_manifest_remove_a_stale_one(tmp_path):
    (tmp_path / MANIFEST_NAME).write_text('{"complete": true}')
    write_tables_with_manifest(tmp_path, {"a.csv": ([{"x": 1.5}], ("x",))})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]


def test_the_manifest_is_written_after_the_tables(tmp_path):
    with pytest.raises(ValueError):
        write_tables_with_manifest(tmp_path, {"a.csv": ([{"x": 1.5}], ("x",))},
                                   manifest={"x": math.nan})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]


# ------------------------------------------------------------------ JSON
def test_json_safe_gives_none_for_nan_and_lists_for_tuples():
    assert json_safe({"a": (1, math.nan), 2: np.float64(0.5)}) == {"a": [1, None], "2": 0.5}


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


# ---------------------------------------------------------------- the committed tables
REPO = Path(__file__).resolve().parents[1]


#: the columns of the output tables that hold text; every other column holds numbers
TEXT_COLUMNS = {"case", "controller", "variant", "metric", "key", "verdict", "statement",
                "source", "evidence", "reading", "claim", "label", "unit", "law", "channel",
                "paper_verdict", "flyable_verdict", "cause", "option"}


COMMITTED = sorted((REPO / "reports" / "data").rglob("*.csv"))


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


@pytest.mark.parametrize("path", COMMITTED, ids=lambda p: str(p.relative_to(REPO)))
def test_every_value_cell_of_a_committed_table_parses_as_a_float(path):
    assert _unparsable(path) == []


@pytest.mark.parametrize("path", COMMITTED, ids=lambda p: str(p.relative_to(REPO)))
def test_pandas_reads_every_value_column_of_a_committed_table_as_numbers(path):
    assert _non_numeric_columns(path) == []


def test_utc_now_is_iso_8601_in_utc_to_the_second():
    from datetime import datetime

    stamp = utc_now()
    assert (datetime.fromisoformat(stamp).utcoffset().total_seconds(), len(stamp)) == (0.0, 25)


def test_write_markdown_creates_the_folder_and_returns_the_path(tmp_path):
    path = write_markdown(tmp_path / "new", "linear", "# Linear\n")
    assert path == tmp_path / "new" / "linear.md" and path.read_text() == "# Linear\n"


def test_write_markdown_leaves_no_temporary_file(tmp_path):
    write_markdown(tmp_path, "linear", "# Linear\n")
    assert [p.name for p in tmp_path.iterdir()] == ["linear.md"]
