"""The claims in the report: the verdict grid, the count of claims that hold, claims.csv rows."""

import math

import matplotlib

from indindo.analysis.claims import (HOLDS, NEGLIGIBLE, NOT_EVALUATED, REVERSED, VERDICTS,
                                     ClaimResult)
from indindo.analysis.report.claims import claim_count_sentence, claims_csv_rows, claims_grid

matplotlib.use("Agg")


# ------------------------------------------------------------ the verdicts in the report
def _claim(key: str, verdict: str, effect: float) -> ClaimResult:
    return ClaimResult(key, "a statement", "Sec. V", verdict, "numbers", effect=effect)


def test_claims_grid_gives_each_verdict_with_its_effect_and_marks_a_change():
    grid = claims_grid([_claim("k", HOLDS, 0.12)],
                              {"v": [_claim("k", REVERSED, -0.3)]})
    assert grid.splitlines()[-1] == "| 1 | `k` | holds, +12.00 % | reversed, -30.00 % (changed) |"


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
