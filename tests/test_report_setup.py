"""The opening of the report: the seeds actually used, the settings against the defaults."""

from dataclasses import replace

import matplotlib

from indindo.analysis.report.setup import seed_rows, settings_rows
from indindo.blocks.parameters import DEFAULT_SETTINGS

matplotlib.use("Agg")


def test_seed_rows_give_the_campaign_seed_and_a_cases_own():
    rows = seed_rows(3, {"nominal": 3, "extreme_wind": 7})
    assert rows == [("campaign seed (`--seed`)", 3),
                    ("seed of case `extreme_wind` (the case's own)", 7)]


def test_seed_rows_give_one_row_when_no_case_has_its_own():
    assert seed_rows(3, {"nominal": 3, "extreme_wind": 3}) == [("seed", 3)]


def test_settings_rows_mark_only_changed_values_as_overrides():
    rows = settings_rows(replace(DEFAULT_SETTINGS, sample_time=2e-4))
    assert [r[0] for r in rows if r[3] != "default"] == ["sample_time"]
