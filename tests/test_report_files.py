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
        ["- [figures/fig7_energy.png](figures/fig7_energy.png)"]


def test_file_list_counts_an_earlier_runs_file(tmp_path):
    since = _folder_with_an_old_file(tmp_path)
    assert files_markdown(tmp_path, since)[-1].startswith("\n1 other file(s)")


def test_run_info_records_the_cpu_kind_and_the_blas(tmp_path):
    from indindo.analysis.report.files import run_info_markdown

    machine = {"cpu_kind": "znver3", "vector_extension": "AVX2", "machine": "x86_64",
               "blas": "scipy-openblas 0.3.31"}
    text = run_info_markdown("indindo report", tmp_path, "abc1234", {"campaign": 1.0},
                             machine)
    assert ("| CPU kind (LLVM host CPU, what numba compiles for) | znver3 |" in text,
            "| widest vector extension | AVX2 |" in text,
            "| BLAS of NumPy | scipy-openblas 0.3.31 |" in text) == (True, True, True)


def test_run_info_says_where_the_bits_are_the_same(tmp_path):
    from indindo.analysis.report.files import run_info_markdown

    text = run_info_markdown("indindo report", tmp_path, "abc1234", {}, {})
    assert "bitwise the same when a machine of the same CPU kind reruns" in " ".join(
        text.split())
