"""Paired, Welch and one-sample differences of means against scipy's tests and closed forms."""

import math

import numpy as np
import pytest
from scipy import stats

from indindo.analysis.statistics import (one_sample_difference, paired_difference, ratio,
                                         relative_difference, student_t_critical,
                                         unpaired_difference, welch_difference)

RNG = np.random.default_rng(3)
A, B = RNG.normal(1.0, 0.2, 12), RNG.normal(0.9, 0.3, 12)


def test_paired_t_equals_scipy_ttest_rel():
    assert paired_difference(A, B).t == pytest.approx(stats.ttest_rel(A, B).statistic,
                                                      rel=1e-12)


def test_welch_t_equals_scipy_ttest_ind_unequal_variances():
    x, y = A, B[:7]
    assert welch_difference(x, y).t == pytest.approx(
        stats.ttest_ind(x, y, equal_var=False).statistic, rel=1e-12)


def test_welch_degrees_of_freedom_are_welch_satterthwaites():
    x, y = A, B[:7]
    vx, vy = x.var(ddof=1) / x.size, y.var(ddof=1) / y.size
    dof = (vx + vy) ** 2 / (vx ** 2 / (x.size - 1) + vy ** 2 / (y.size - 1))
    assert welch_difference(x, y).dof == pytest.approx(dof, rel=1e-12)


def test_the_critical_value_at_95_percent_and_10_dof_is_the_tables():
    assert student_t_critical(0.95, 10.0) == pytest.approx(2.228138851986, rel=1e-9)


def test_the_interval_half_width_is_the_critical_value_times_the_standard_error():
    d = paired_difference(A, B)
    assert d.half_width(0.9) == pytest.approx(student_t_critical(0.9, d.dof) * d.se,
                                              rel=1e-15)


def test_an_exact_difference_is_significant_by_its_sign():
    d = paired_difference(np.array([2.0]), np.array([1.0]))
    assert (d.se, d.t, d.significant(0.95)) == (0.0, math.inf, True)


def test_an_exact_zero_difference_has_no_t_and_is_not_significant():
    d = paired_difference(np.array([1.0]), np.array([1.0]))
    assert math.isnan(d.t) and not d.significant(0.95)


@pytest.mark.parametrize("diff, ref, rel", [(1.0, -4.0, 0.25), (1.0, 0.0, math.inf),
                                            (-1.0, 0.0, -math.inf), (0.0, 0.0, 0.0)])
def test_the_relative_difference_is_against_the_magnitude_of_the_reference(diff, ref, rel):
    assert relative_difference(diff, ref) == rel


def test_one_sample_t_equals_scipy_ttest_1samp():
    assert one_sample_difference(A, 0.95).t == pytest.approx(
        stats.ttest_1samp(A, 0.95).statistic, rel=1e-12)


def test_one_sample_has_n_minus_one_degrees_of_freedom():
    assert one_sample_difference(A, 0.95).dof == A.size - 1


def test_unpaired_against_one_realisation_is_the_one_sample_test():
    st = unpaired_difference(A, np.array([0.95]))
    assert (st.kind, st.t) == ("one-sample", one_sample_difference(A, 0.95).t)


def test_unpaired_with_the_single_realisation_first_keeps_the_sides():
    st = unpaired_difference(np.array([0.95]), A)
    assert (st.mean_a, st.mean_b, st.diff) == pytest.approx(
        (0.95, A.mean(), 0.95 - A.mean()), rel=1e-12)


def test_unpaired_of_two_samples_is_welch():
    assert unpaired_difference(A, B[:7]).t == welch_difference(A, B[:7]).t


def test_ratio_to_a_value_at_the_floor_is_nan():
    assert math.isnan(ratio(1.0, 1e-12, floor=1e-10))


def test_ratio_above_the_floor_is_the_quotient():
    assert ratio(3.0, 2.0, floor=1e-10) == 1.5
