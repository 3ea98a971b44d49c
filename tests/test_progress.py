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
