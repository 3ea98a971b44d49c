"""Every output table is numeric where it holds numbers: ``float()`` and pandas agree."""

import csv
from pathlib import Path

import pandas as pd
import pytest

from indindo.analysis.cli import main

REPO = Path(__file__).resolve().parents[1]
#: the columns of the output tables that hold text; every other column holds numbers
TEXT_COLUMNS = {"case", "controller", "variant", "metric", "key", "verdict", "statement",
                "source", "evidence", "reading", "claim", "label"}
COMMITTED = sorted((REPO / "reports" / "data").rglob("*.csv"))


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
    n_controllers = len(CONTROLLER_SETS[campaign_dir.name.rstrip("0123456789")].split(","))
    assert len(_value_cells(campaign_dir / "metrics.csv")) == 3 * n_controllers * (10 + 9)


@pytest.mark.parametrize("path", COMMITTED, ids=lambda p: str(p.relative_to(REPO)))
def test_every_value_cell_of_a_committed_table_parses_as_a_float(path):
    assert _unparsable(path) == []


@pytest.mark.parametrize("path", COMMITTED, ids=lambda p: str(p.relative_to(REPO)))
def test_pandas_reads_every_value_column_of_a_committed_table_as_numbers(path):
    assert _non_numeric_columns(path) == []
