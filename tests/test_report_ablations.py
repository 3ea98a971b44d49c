"""The ablations and every law under the realistic vehicle: rows and table computed from
the summaries."""

import math

import matplotlib

from indindo.analysis.format import number
from indindo.analysis.report.ablations import REALISTIC_METRICS, realistic_markdown, realistic_rows
from indindo.blocks.parameters import PAPER_CASES

matplotlib.use("Agg")


#: the five built-in laws over the six cases; each value says (case k, law j)
FIVE = ("indi", "ndi_ndo", "ndi", "ndi_mbo", "ndi_eso")


def test_a_diverged_realistic_run_is_shown_as_diverged():
    base = [{"case": "nominal", "controller": "indi", "n_reps": 2, "n_diverged": 0,
             "rms_p": 0.1, "rms_R": 0.2, "energy": 3.0, "frac_at_limit": math.nan}]
    real = [{"case": "nominal", "controller": "indi", "n_reps": 2, "n_diverged": 2,
             "rms_p": math.nan, "rms_R": math.nan, "energy": math.nan,
             "frac_at_limit": math.nan}]
    table = realistic_markdown(realistic_rows(base, real, ("indi",)))
    assert "| nominal | INDI | 2 | 0 | 2 | 0.1 | nan | 0.2 | nan | 3 | nan | nan |" in table


def test_every_number_in_the_realistic_table_is_computed(printed_numbers, summary_values):
    base, real = [], []
    for k, case in enumerate(PAPER_CASES):
        for j, ctrl in enumerate(FIVE):
            values = {m: (1.0 + k) * 0.173 * (j + 2) for m in REALISTIC_METRICS}
            base.append({"case": case.name, "controller": ctrl, "n_reps": 3, "n_diverged": 0,
                         **values, "frac_at_limit": math.nan})
            real.append({"case": case.name, "controller": ctrl, "n_reps": 3,
                         "n_diverged": k % 2, **{m: 1.7 * v for m, v in values.items()}})
    rows = realistic_rows(base, real, FIVE)
    allowed = {number(v) for v in summary_values(rows)}
    allowed |= {str(int(v)) for v in summary_values(rows) if math.isfinite(v) and v == int(v)}
    allowed.add("2")  # N^2 s
    text = realistic_markdown(rows)
    assert [t for t in printed_numbers(text) if t not in allowed] == []
