"""The claims in the report: the verdict grid, the count of claims that hold, claims.csv rows."""

import dataclasses
import math
import types

import numpy as np
import pytest

from indindo.analysis.claims import (FAILS, HOLDS, NEGLIGIBLE, NOT_EVALUATED, REVERSED, VERDICTS,
                                     ClaimResult)
from indindo.analysis.report.claims import (CLAIM_COLUMNS, REALISATION_COUNTS,
                                            claim_count_sentence, claims_csv_rows, claims_grid,
                                            claims_markdown, claims_rows, compare_rows,
                                            realisations_csv_rows, realisations_markdown,
                                            realisations_sentence, run_more_realisations,
                                            t_cell, verdicts_by_realisations)


# ------------------------------------------------------------ the verdicts in the report
def _claim(key: str, verdict: str, effect: float) -> ClaimResult:
    return ClaimResult(key, "a statement", "Sec. V", verdict, "numbers", effect=effect)


def test_claims_grid_gives_each_verdict_with_its_ratio_and_marks_a_change():
    grid = claims_grid([dataclasses.replace(_claim("k", HOLDS, 0.12), ratio=1.12)],
                       {"v": [dataclasses.replace(_claim("k", REVERSED, -0.3), ratio=0.7)]})
    assert grid.splitlines()[-1] == "| 1 | `k` | holds, x1.12 | reversed, x0.7 (changed) |"


def test_claims_grid_falls_back_to_the_difference_in_units():
    grid = claims_grid([dataclasses.replace(_claim("k", HOLDS, math.nan), difference=0.25,
                                            unit="m")], {})
    assert grid.splitlines()[-1] == "| 1 | `k` | holds, +2.50e-01 m |  |"


def test_a_claim_not_evaluated_shows_no_effect_in_the_grid():
    grid = claims_grid([_claim("k", NOT_EVALUATED, math.nan)], {})
    assert grid.splitlines()[-1] == "| 1 | `k` | not evaluated |  |"


def test_claim_count_names_every_other_verdict_with_its_count():
    claims = [_claim("a", HOLDS, 0.1), _claim("b", REVERSED, -0.1),
              _claim("c", HOLDS, 0.2), _claim("d", NEGLIGIBLE, 0.01)]
    assert claim_count_sentence(claims) == (
        "**2 of 4 checked claims of the paper hold** in this run; "
        "the other verdicts: holds but negligible 1, reversed 1")


def test_claims_csv_rows_give_the_verdict_code_and_effect_as_numbers():
    row = claims_csv_rows([_claim("k", REVERSED, -0.3)], {})[0]
    assert (row["variant"], row["verdict_code"], row["effect"]) == \
        ("base", VERDICTS.index(REVERSED), -0.3)


def test_markdown_has_one_row_per_claim():
    md = claims_markdown([_claim("a", HOLDS, 0.1), _claim("b", FAILS, -0.02)]).splitlines()
    assert len(md) == 2 + 2


def test_markdown_rows_have_the_ten_columns_whatever_the_evidence_says():
    claim = ClaimResult("k", "a | b", "Sec. V", HOLDS, "x | y", effect=0.1, t=2.0)
    md = claims_markdown([claim]).splitlines()
    assert {line.replace("\\|", "").count("|") for line in md} == {11}


def test_claims_rows_carry_plain_floats():
    claim = ClaimResult("k", "s", "Sec. V", HOLDS, "e", effect=np.float64(0.1), t=np.float64(2.0))
    row = claims_rows([claim])[0]
    assert (type(row["effect"]), type(row["t"])) == (float, float)


def test_claims_rows_code_matches_verdict():
    rows = claims_rows([_claim(v, v, 0.0) for v in VERDICTS])
    assert [VERDICTS[r["verdict_code"]] for r in rows] == [r["verdict"] for r in rows]


@pytest.mark.parametrize("t, cell", [(math.nan, ""), (math.inf, "exact"), (-2.345, "-2.35")])
def test_the_t_cell_says_exact_for_a_zero_standard_error(t, cell):
    assert t_cell(t) == cell


def _rows(reps: int, gap_from: int | None = None) -> list[dict]:
    """Rows of the pair in light and heavy; from realisation ``gap_from`` on NDI+NDO's RMS_p
    is 10 % above INDI's (before it, equal)."""
    rows = []
    for case in ("light_model", "heavy_model"):
        for r in range(reps):
            for ctrl in ("indi", "ndi_ndo"):
                worse = ctrl == "ndi_ndo" and gap_from is not None and r >= gap_from
                rows.append({"case": case, "controller": ctrl, "rep": r, "diverged": False,
                             "rms_p": (1.1 if worse else 1.0) * (1 + 0.01 * r)})
    return rows


def test_verdicts_by_realisations_reads_each_count_the_rows_reach():
    assert sorted(verdicts_by_realisations(_rows(12), (5, 10, 20))) == [5, 10]


def test_verdicts_by_realisations_read_the_first_n_realisations():
    by_n = verdicts_by_realisations(_rows(10, gap_from=5), (5, 10))
    key = "position_worse_mismatch"
    verdicts = {n: next(r for r in res if r.key == key).verdict for n, res in by_n.items()}
    assert verdicts[5] != HOLDS and verdicts[10] != verdicts[5]


def test_realisations_sentence_names_a_claim_whose_verdict_changes():
    _, text = realisations_markdown(verdicts_by_realisations(_rows(10, gap_from=5), (5, 10)))
    assert "`position_worse_mismatch`" in text


def test_the_changed_verdicts_are_marked_against_the_base_number():
    by_n = verdicts_by_realisations(_rows(10, gap_from=5), (5, 10))
    table, _ = realisations_markdown(by_n, base_n=10)
    row = next(line for line in table.splitlines() if "`position_worse_mismatch`" in line)
    assert row.split("|")[3].strip().endswith("(changed)") and \
        "(changed)" not in row.split("|")[4]


def test_the_realisations_sentence_gives_each_verdict_of_a_changing_claim():
    by_n = verdicts_by_realisations(_rows(10, gap_from=5), (5, 10))
    _, text = realisations_markdown(by_n)
    verdicts = [next(r for r in by_n[n] if r.key == "position_worse_mismatch").verdict
                for n in (5, 10)]
    assert f"`position_worse_mismatch` ({verdicts[0]} at 5, {verdicts[1]} at 10)" in text


def test_realisations_csv_has_one_row_per_number_and_claim():
    by_n = verdicts_by_realisations(_rows(10), (5, 10))
    rows = realisations_csv_rows(by_n)
    assert [(r["realisations"], r["key"]) for r in rows] == \
        [(n, c.key) for n in (5, 10) for c in by_n[n]]


def test_the_counts_reach_fifty_realisations():
    assert REALISATION_COUNTS == (5, 10, 20, 50)


# ------------------------------------------------------------ more realisations
def _row(case: str, ctrl: str, rep: int, value: float) -> dict:
    return {"case": case, "controller": ctrl, "rep": rep, "diverged": False,
            **{c: value for c in CLAIM_COLUMNS if c != "diverged"}}


def test_compare_rows_counts_a_value_one_bit_away():
    base = [_row("light_model", "indi", 0, 0.1), _row("light_model", "ndi_ndo", 0, 0.2)]
    other = [dict(r) for r in base]
    other[1]["rms_R"] = float(np.nextafter(0.2, 1.0))
    assert compare_rows(base, other) == (2 * len(CLAIM_COLUMNS), 1)


def test_compare_rows_reads_only_the_paper_pair():
    base = [_row("light_model", "ndi", 0, 0.1)]
    assert compare_rows(base, []) == (0, 0)


def test_a_row_the_longer_campaign_lacks_counts_as_differing():
    base = [_row("light_model", "indi", 0, 0.1)]
    assert compare_rows(base, []) == (len(CLAIM_COLUMNS), len(CLAIM_COLUMNS))


@pytest.fixture(scope="module")
def short_campaigns():
    """A base like the report's (the pair and one more law, 4 realisations) and the pair
    at 9 realisations from it, on a 0.05 s horizon."""
    from indindo.analysis.campaign.cases import paper_cases
    from indindo.analysis.campaign.run import run_campaign
    from indindo.blocks.parameters import DEFAULT_SETTINGS

    settings = dataclasses.replace(DEFAULT_SETTINGS, duration=0.05, steady_state_start=0.02)
    cases = paper_cases()
    base = run_campaign(cases, settings, controllers=("indi", "ndi_ndo", "ndi"), reps=4)
    return base, run_more_realisations(cases, base, counts=(2, 9))


def test_the_longer_campaign_gives_the_bases_realisations_bit_for_bit(short_campaigns):
    base, more = short_campaigns
    # 1 nominal + 5 stochastic cases x 4 realisations, two controllers
    assert (more.checked, more.differing) == (2 * (1 + 5 * 4) * len(CLAIM_COLUMNS), 0)


def test_the_longer_campaign_runs_the_pair_at_the_largest_count(short_campaigns):
    _, more = short_campaigns
    assert (set(more.campaign.controllers), max(more.campaign.case_reps.values())) == \
        ({"indi", "ndi_ndo"}, 9)


def test_the_rows_join_the_bases_and_the_further_realisations(short_campaigns):
    base, more = short_campaigns
    reps = sorted({int(r["rep"]) for r in more.rows(base.rows) if r["case"] == "light_model"})
    assert reps == list(range(9)) and all(r["controller"] != "ndi" for r in more.rows(base.rows))


def test_no_further_campaign_when_the_base_reaches_every_count(short_campaigns):
    base, _ = short_campaigns
    assert run_more_realisations([], base, counts=(2, 4)) is None


def test_the_sentence_says_where_each_realisation_comes_from(short_campaigns):
    _, more = short_campaigns
    text = realisations_sentence(more, (2, 9))
    assert "realisations 0 to 3 are the base campaign's, 4 to 8 come from a campaign of the " \
        "paper's pair at 9 realisations" in text and "bit for bit" in text


def test_no_further_campaign_on_the_control_engine(short_campaigns):
    base, _ = short_campaigns
    assert run_more_realisations([], dataclasses.replace(base, engine="control")) is None


def test_a_case_with_more_realisations_in_the_base_keeps_its_own():
    from indindo.analysis.report.context import RealisationRows
    base = [_row("light_model", c, r, 0.1) for c in ("indi", "ndi_ndo") for r in range(6)] + \
        [_row("heavy_model", c, r, 0.1) for c in ("indi", "ndi_ndo") for r in range(3)]
    longer = [_row(case, c, r, 0.2) for case in ("light_model", "heavy_model")
              for c in ("indi", "ndi_ndo") for r in range(8)]
    # only the campaign's rows are read: a stand-in with its rows suffices
    rows = RealisationRows(types.SimpleNamespace(rows=longer), 3, 0, 0).rows(base)
    idents = [(r["case"], r["controller"], r["rep"]) for r in rows]
    assert len(idents) == len(set(idents)) == 2 * 2 * 8
