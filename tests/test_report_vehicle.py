"""Could a real vehicle fly the cases? The capability in closed form against a linear
program, the table and verdict from the summary."""

import math

import matplotlib
import pytest

from indindo.analysis.format import number
from indindo.analysis.report.vehicle import (VEHICLE_COLUMNS, vehicle_capability, vehicle_markdown,
                                             vehicle_summary, verdict_text)
from indindo.blocks.parameters import DEFAULT_SETTINGS, PAPER_CASES
from indindo.diagrams.controllers import PAPER_CONTROLLERS

matplotlib.use("Agg")


# ------------------------------------------------------------ could a real vehicle fly
def _vehicle_row(case, ctrl, k, j, *, n_reps=3, n_diverged=0):
    """A summary row with the realistic-vehicle columns; the values say (case k, law j)."""
    row = {"case": case, "controller": ctrl, "n_reps": n_reps, "n_diverged": n_diverged}
    for i, c in enumerate(VEHICLE_COLUMNS):
        row[c] = (1.0 + k) * (2.0 + j) * 0.137 * (i + 1)
    row["asked_beyond_limits"] = (k % 2) * 2.0 / 3.0  # two of three runs in odd cases
    return row


@pytest.fixture(scope="module")
def summary():
    rows = [_vehicle_row(c.name, ctrl, k, j) for k, c in enumerate(PAPER_CASES)
            for j, ctrl in enumerate(PAPER_CONTROLLERS)]
    return vehicle_summary(rows, PAPER_CONTROLLERS, DEFAULT_SETTINGS.platform)


def test_every_number_in_the_vehicle_section_is_computed(summary, printed_numbers,
                                                         summary_values):
    allowed = {number(v, d) for v in summary_values(summary) for d in (2, 4)}
    allowed |= {str(int(v)) for v in summary_values(summary)
                if math.isfinite(v) and v == int(v)}
    allowed |= {"2", "16", "-1"}  # (rad/s)^2, MODEL.md S16, F^-1
    text = vehicle_markdown(summary)
    assert [t for t in printed_numbers(text) if t not in allowed] == []


def test_vehicle_table_cells_are_the_summary_means(summary):
    text = vehicle_markdown(summary)
    r = summary["rows"][0]
    assert f"| nominal | INDI | {number(r['force_peak'])} | {number(r['force_ss'])} |" \
        in text


def test_vehicle_verdict_counts_the_runs_that_asked_beyond_the_limits(summary):
    # light_model (k = 1): asked_beyond_limits = 2/3 of three runs
    row = summary["rows"][2]
    assert (row["case"], verdict_text(row)) == \
        ("light_model", "no: beyond the limits in 2 of 3 run(s)")


def test_a_case_whose_runs_all_diverged_is_reported_as_diverged():
    row = _vehicle_row("nominal", "indi", 0, 0, n_reps=2, n_diverged=2)
    vs = vehicle_summary([row], ("indi",), DEFAULT_SETTINGS.platform)
    assert "| diverged (2 of 2 runs) |" in vehicle_markdown(vs)


def test_a_summary_without_the_vehicle_columns_says_not_measured():
    row = {"case": "nominal", "controller": "indi", "n_reps": 1, "n_diverged": 0}
    vs = vehicle_summary([row], ("indi",), DEFAULT_SETTINGS.platform)
    assert vs["rows"][0]["verdict"] == "not measured"


def test_largest_thrust_is_thrust_to_weight_times_weight():
    p = DEFAULT_SETTINGS.platform
    cap = vehicle_capability(p)
    assert cap["thrust_max"] == pytest.approx(2.5 * p.mass * p.gravity, rel=1e-12)


def _linprog_torque(axis: int, sign: float) -> float:
    """Largest sign * tau_axis over the box holding the hover force, no other torque."""
    import numpy as np
    from scipy.optimize import linprog

    from indindo.blocks.allocation import allocation_matrix
    from indindo.blocks.vehicle import RotorLimits
    p = DEFAULT_SETTINGS.platform
    F = allocation_matrix(p)
    low, up = RotorLimits().bounds(p)
    res = linprog(-sign * F[3 + axis], A_eq=np.delete(F, 3 + axis, axis=0),
                  b_eq=np.delete(p.hover_wrench, 3 + axis), bounds=list(zip(low, up)),
                  method="highs")
    assert res.status == 0
    return float(sign * F[3 + axis] @ res.x)


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_torque_capability_at_hover_matches_a_linear_program(axis, sign):
    cap = vehicle_capability(DEFAULT_SETTINGS.platform)
    closed = cap["torque_pos" if sign > 0 else "torque_neg"][axis]
    assert closed == pytest.approx(_linprog_torque(axis, sign), rel=1e-7)
