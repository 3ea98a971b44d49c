"""The symbolic section of the report: every identity in its table, the counts and the
relative errors of a gap at rounding level left out, all from the results."""

import copy
import re

import pytest

from indindo.analysis.report.equivalence import write_section
from indindo.analysis.symbolic import ROUNDING_GAP, run_all
from indindo.blocks.parameters import DEFAULT_SETTINGS


@pytest.fixture(scope="module")
def results():
    return run_all(DEFAULT_SETTINGS, n_steps=40)


def _text(results, tmp_path) -> str:
    return write_section(tmp_path, results).read_text()


def test_the_section_counts_the_identities_that_reduce_to_zero(results, tmp_path):
    n = len(results["checks"])
    assert f"All {n} of {n} symbolic identities below reduce to zero" in _text(results,
                                                                                 tmp_path)


def test_every_identity_has_a_row_of_its_table(results, tmp_path):
    text = _text(results, tmp_path)
    rows = re.findall(r"^\| ([CD][^|]*?) \| \$", text, flags=re.M)
    assert rows == [c["key"] for c in results["checks"] if c["key"][0] in "CD"]


def test_a_failed_identity_is_marked(results, tmp_path):
    failed = copy.deepcopy(results)
    failed["checks"][0]["passed"] = False
    assert "| **no** |" in _text(failed, tmp_path)


def test_a_gap_at_rounding_level_has_no_relative_error(results, tmp_path):
    rounded = copy.deepcopy(results)
    for row in rounded["gap"]:
        row["max_gap"] = ROUNDING_GAP / 2
    rows = [line for line in _text(rounded, tmp_path).splitlines()
            if line.startswith(f"| {rounded['gap'][0]['label']} |")]
    assert rows and rows[0].split(" | ")[5:7] == ["n/a", "n/a"]


def test_the_section_is_written_to_equivalence_md(results, tmp_path):
    assert write_section(tmp_path, results) == tmp_path / "equivalence.md"
