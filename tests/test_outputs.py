"""Output files: atomic writes, reproducible figure bytes, output paths checked first."""

import os

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from indindo.analysis.outputs import (atomic_file, atomic_savefig, atomic_write,  # noqa: E402
                                      atomic_write_many, check_out_dir, check_out_file)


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
            check_out_dir(locked / "sub")
    finally:
        locked.chmod(0o700)


def test_json_path_that_is_a_directory_is_refused(tmp_path):
    with pytest.raises(ValueError, match="^--json: .* is a directory"):
        check_out_file(tmp_path)


def test_json_path_under_a_file_is_refused(tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(ValueError, match="^--json: .*which is a file"):
        check_out_file(tmp_path / "f" / "k.json")


def test_json_path_in_a_new_folder_is_accepted(tmp_path):
    assert check_out_file(tmp_path / "new" / "k.json") == tmp_path / "new" / "k.json"
