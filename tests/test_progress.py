"""The progress bar: elapsed time and ETA, one line per tenth of the work in a log file."""

import io

from indindo.analysis.progress import Progress


def test_a_log_file_gets_one_line_per_tenth_and_the_last():
    stream = io.StringIO()
    bar = Progress("work", stream=stream)
    for done in range(101):
        bar(done, 100)
    assert len(stream.getvalue().splitlines()) == 11


def test_the_last_line_says_all_of_the_work_is_done():
    stream = io.StringIO()
    Progress("work", stream=stream)(7, 7)
    assert "100.0%" in stream.getvalue().splitlines()[-1]


def test_the_line_names_the_work():
    stream = io.StringIO()
    Progress("campaign (fast)", stream=stream)(1, 4)
    assert stream.getvalue().startswith("campaign (fast) [")


def test_the_eta_counts_only_the_work_of_this_run(monkeypatch):
    # half was done before (a resumed run); a quarter more in 10 s: 1/4 left takes 10 s
    import indindo.analysis.progress as progress

    clock = iter([0.0, 10.0])
    monkeypatch.setattr(progress.time, "perf_counter", lambda: next(clock))
    stream = io.StringIO()
    bar = Progress("work", stream=stream, initial=50)
    bar(75, 100)
    assert "ETA   10.0 s" in stream.getvalue()


def test_the_detail_is_on_the_line():
    stream = io.StringIO()
    Progress("work", stream=stream, detail=lambda done: f"{done} of 4 tasks")(1, 4)
    assert " 1 of 4 tasks " in stream.getvalue()


def test_a_cold_cache_is_said_before_compiling(tmp_path, monkeypatch):
    from indindo.analysis.progress import COMPILE_NOTE, say_if_compiling

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    stream = io.StringIO()
    assert (say_if_compiling("fast", stream), stream.getvalue()) == (
        True, f"note: {COMPILE_NOTE}\n")


def test_a_warm_cache_says_nothing(tmp_path, monkeypatch):
    from indindo.analysis.progress import say_if_compiling

    (tmp_path / "diagrams").mkdir()
    (tmp_path / "diagrams" / "blocks_indi_0123456789abcdef.advance-1.py311.nbi").write_bytes(b"")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    stream = io.StringIO()
    assert (say_if_compiling("fast", stream), stream.getvalue()) == (False, "")


def test_the_control_engine_says_nothing(tmp_path, monkeypatch):
    from indindo.analysis.progress import say_if_compiling

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert say_if_compiling("control", io.StringIO()) is False
