"""Every registered law on the cases: what each reads, its metrics, the lowest per case;
every number printed is computed."""

import math

import matplotlib
import pytest

from indindo.analysis.format import number
from indindo.analysis.report.laws import (LAW_METRICS, exposure, exposure_sentence, laws_markdown,
                                          laws_summary, lowest_laws)
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES
from indindo.diagrams import registry

matplotlib.use("Agg")


# ------------------------------------------------------------ every law compared
def _laws_section(md: str) -> str:
    return md.split("## Every registered law on the cases", 1)[1].split("\n## ", 1)[0]


def _law_rows(md: str) -> list[list[str]]:
    """Cells of the metrics table of the comparison (case, law, reps, diverged, values)."""
    table = _laws_section(md).split("### Metrics per case and law", 1)[1].split("###", 1)[0]
    rows = [line.strip("|").split("|") for line in table.splitlines()
            if line.startswith("| ") and not line.startswith("| case")]
    return [[c.strip() for c in row] for row in rows]


#: the five built-in laws over the six cases; each value says (case k, law j)
FIVE = ("indi", "ndi_ndo", "ndi", "ndi_mbo", "ndi_eso")


@pytest.fixture(scope="module")
def five_law_summary():
    rows = []
    for k, case in enumerate(PAPER_CASES):
        for j, ctrl in enumerate(FIVE):
            row = {"case": case.name, "controller": ctrl, "n_reps": 1 + k, "n_diverged": 0}
            for m in LAW_METRICS + ("rms_dw", "rms_dw_vs_indi"):
                row[m] = 0.0 if m == "rms_dw_vs_indi" and ctrl == "indi" else \
                    (1.0 + k) * 10.0 ** (-j) + 0.123
                row[f"{m}_std"] = 0.0457 * (j + 1)
            rows.append(row)
    return rows


@pytest.fixture(scope="module")
def five_laws(five_law_summary):
    return laws_summary(five_law_summary, FIVE, list(PAPER_CASES), DEFAULT_SETTINGS,
                               "indi")


def test_every_number_in_the_laws_section_is_computed(five_laws, printed_numbers,
                                                      summary_values):
    allowed = {number(v, d) for v in summary_values(five_laws) for d in (2, 4)}
    allowed |= {f"{v:.0e}" for v in summary_values(five_laws)}  # the tolerances
    # the differentiated gyro's noise, sqrt(2 var_g) / Ts, of the noisiest IMU (low_quality)
    allowed.add(number(math.sqrt(2 * 0.005) / DEFAULT_SETTINGS.sample_time))
    allowed |= {"1", "2"}  # u_k-1, N^2 s, sqrt(2 var_g) in the text
    text = laws_markdown(five_laws)
    assert [t for t in printed_numbers(text) if t not in allowed] == []


def test_laws_table_has_a_row_per_case_and_law_in_order(five_laws):
    rows = _law_rows("## Every registered law on the cases\n" + laws_markdown(five_laws))
    labels = [registry.get(k).label for k in FIVE]
    assert [(r[0], r[1]) for r in rows] == [(c.name, lbl) for c in PAPER_CASES for lbl in labels]


def test_laws_table_cells_are_summary_mean_and_std(five_laws, five_law_summary):
    rows = _law_rows("## Every registered law on the cases\n" + laws_markdown(five_laws))
    s = five_law_summary[-1]  # combined_stress, ndi_eso: 6 realisations, so a spread
    assert rows[-1][4] == f"{number(s['rms_p'])} ± {number(s['rms_p_std'], 2)}"


def test_lowest_law_per_case_is_the_smallest_mean(five_laws):
    # the values fall with the law's index: NDI+ESO (j = 4) is lowest in every case
    assert {c: v["rms_p"]["keys"] for c, v in five_laws["lowest"].items()} == \
        {c.name: ["ndi_eso"] for c in PAPER_CASES}


def test_laws_within_rounding_of_the_lowest_tie_with_it():
    rows = [{"controller": "indi", "rms_R": 1.2e-15}, {"controller": "ndi", "rms_R": 1.1e-15},
            {"controller": "ndi_eso", "rms_R": 0.3}]
    assert lowest_laws(rows, "rms_R") == (["indi", "ndi"], 1.1e-15)


def test_a_law_that_reads_the_accelerometer_sees_its_bias_and_noise():
    text = exposure_sentence("X", ("accelerometer",), DEFAULT_SETTINGS,
                                    [CASES["bad_sensors"]])
    assert text == "X sees the accelerometer's bias b_a and noise var_a."


def test_a_law_on_the_true_state_sees_no_imu_error():
    text = exposure_sentence("X", ("true velocity or rate", "applied wrench"),
                                    DEFAULT_SETTINGS, [CASES["bad_sensors"]])
    assert text.startswith("No IMU bias or noise reaches X")


def test_the_fed_back_rate_is_the_gyro_with_noisy_state_feedback():
    noisy = DEFAULT_SETTINGS.with_options(noisy_state_feedback=True)
    sensor_error, _ = exposure("true velocity or rate", noisy, [CASES["bad_sensors"]])
    assert sensor_error


def test_differentiated_gyro_noise_is_sqrt_2_var_over_ts():
    _, text = exposure("differentiated gyro", DEFAULT_SETTINGS, [CASES["bad_sensors"]])
    q = CASES["bad_sensors"].sensor
    assert f"= {number(math.sqrt(2 * q.var_gyro) / DEFAULT_SETTINGS.sample_time)} rad/s^2" \
        in text
