"""The end of the report: the list of the files this run wrote."""

import os

import matplotlib

from indindo.analysis.report.files import files_markdown

matplotlib.use("Agg")


def _folder_with_an_old_file(tmp_path) -> float:
    """A figure of an earlier run (mtime 1e9 s) and one of this run (2e9 s); the run start."""
    (tmp_path / "figures").mkdir()
    for name, data, mtime in (("fig9_energy.png", b"x", 1e9),
                              ("fig7_energy.png", b"y" * 2048, 2e9)):
        (tmp_path / "figures" / name).write_bytes(data)
        os.utime(tmp_path / "figures" / name, (mtime, mtime))
    return 1.5e9


def test_file_list_leaves_out_an_earlier_runs_file(tmp_path):
    since = _folder_with_an_old_file(tmp_path)
    assert [line for line in files_markdown(tmp_path, since) if "fig" in line] == \
        ["- [figures/fig7_energy.png](figures/fig7_energy.png) (2 kB)"]


def test_file_list_counts_an_earlier_runs_file(tmp_path):
    since = _folder_with_an_old_file(tmp_path)
    assert files_markdown(tmp_path, since)[-1].startswith("\n1 other file(s)")
