"""How numbers are printed: one spelling of NaN and infinity, the report's significant
digits, percentages that never read as zero."""

import math

import numpy as np
import pytest

from hypothesis import given
from hypothesis import strategies as st

from indindo.analysis.format import (NAN, RELATIVE_FLOOR, fixed, general, measured,
                                     measured_difference, measured_percent, measured_relative,
                                     number, percent, scientific)

FORMATTERS = [lambda x: number(x), lambda x: number(x, 3, exponent_range=None),
              lambda x: percent(x), lambda x: percent(x, 1, signed=False, tiny=False),
              lambda x: general(x, 4), lambda x: general(x, signed=True),
              lambda x: scientific(x, 3), lambda x: scientific(x, 3, signed=True),
              lambda x: fixed(x, 2), lambda x: fixed(x, 2, signed=True)]


@pytest.mark.parametrize("fmt", FORMATTERS)
def test_nan_is_spelt_nan_by_every_formatter(fmt):
    assert fmt(math.nan).split(" ")[0] == NAN == "nan"


@pytest.mark.parametrize("fmt", FORMATTERS)
def test_minus_infinity_is_spelt_minus_inf_by_every_formatter(fmt):
    assert fmt(-math.inf).split(" ")[0] == "-inf"


def test_infinity_carries_a_sign_where_the_format_shows_one():
    assert (number(math.inf), percent(math.inf), fixed(math.inf, 1, signed=True)) == (
        "inf", "+inf %", "+inf")


@pytest.mark.parametrize("x, text", [(0.0, "0"), (-0.0, "0"), (0.1234567, "0.1235"),
                                     (12345.67, "1.235e+04"), (99990.0, "9.999e+04"),
                                     (100000.0, "1.000e+05"), (0.000999, "9.990e-04"),
                                     (0.001, "0.001"), (-2.5, "-2.5")])
def test_number_has_four_significant_digits_and_an_exponent_outside_the_range(x, text):
    assert number(x) == text


def test_number_with_no_range_lets_g_decide_the_exponent():
    assert (number(1.5e-14, 3, exponent_range=None), number(0.0, 3, exponent_range=None)) == (
        "1.5e-14", "0")


@pytest.mark.parametrize("x", [3, np.int64(7), "ideal", True])
def test_a_non_float_prints_as_str(x):
    assert number(x) == str(x)


def test_number_agrees_with_python_inside_the_range():
    assert all(number(x) == f"{x:.4g}" for x in np.geomspace(1e-3, 9.9e4, 200))


@pytest.mark.parametrize("fraction, text", [(0.12, "+12.00 %"), (-0.3, "-30.00 %"),
                                            (0.0, "+0.00 %"), (3.2e-7, "+3.2e-05 %"),
                                            (1e-4, "+0.01 %")])
def test_percent_shows_a_tiny_value_in_exponent_form(fraction, text):
    assert percent(fraction) == text


def test_percent_with_whole_numbers_and_no_space():
    assert percent(0.123, 0, tiny=False, unit="%") == "+12%"


@pytest.mark.parametrize("fmt, python", [(lambda x: general(x), "{:g}"),
                                         (lambda x: general(x, 3, signed=True), "{:+.3g}"),
                                         (lambda x: scientific(x, 2), "{:.2e}"),
                                         (lambda x: fixed(x, 1, signed=True), "{:+.1f}")])
def test_the_python_formats_print_finite_numbers_as_python_does(fmt, python):
    values = [0.0, 1.0, -2.5e-9, 3.14159, 6.02e23]
    assert [fmt(x) for x in values] == [python.format(x) for x in values]


def test_measured_prints_a_value_below_the_floor_as_below_it():
    assert measured(9.6e-15) == "< 1e-10" and measured(-3e-12, signed=True) == "< 1e-10"


def test_measured_prints_a_value_above_the_floor_as_number_does():
    assert measured(0.6831234) == number(0.6831234)


def test_measured_keeps_an_exact_zero_unless_told_otherwise():
    assert (measured(0.0), measured(0.0, exact_zero=False)) == ("0", "< 1e-10")


def test_measured_signed_is_scientific_with_digits_minus_one_decimals():
    assert measured(0.0373, 3, signed=True) == "+3.73e-02"


def test_measured_relative_of_zero_and_rounding_is_below_the_relative_floor():
    floor = f"< {scientific(RELATIVE_FLOOR, 0)}"
    assert measured_relative(0.0) == measured_relative(2e-11) == floor


def test_measured_percent_below_the_floor_names_the_floor_as_a_percentage():
    assert measured_percent(2e-11) == "< 1e-07 %" and measured_percent(0.25) == percent(0.25)


def test_measured_difference_keeps_only_digits_above_the_rounding_of_its_values():
    # 2.63e-8 of values ~0.69: 2.63e-8 / (1e-9 * 0.69) = 38, one digit above rounding
    assert measured_difference(-2.63e-8, 0.69) == "-3e-08"


def test_measured_difference_of_well_separated_values_has_all_its_digits():
    assert measured_difference(1.715e-2, 0.39) == "+1.715e-02"


@given(st.floats(min_value=-1.0, max_value=1.0, allow_nan=False),
       st.sampled_from((-1.0, 1.0)))
def test_measured_is_unchanged_by_a_rounding_level_perturbation_below_the_floor(x, sign):
    y = x * 1e-11
    assert measured(y) == measured(y * (1 + sign * 1e-11) + sign * 1e-16) or y == 0
