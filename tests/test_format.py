"""How numbers are printed: one spelling of NaN and infinity, the report's significant
digits, percentages that never read as zero."""

import math

import numpy as np
import pytest

from indindo.analysis.format import NAN, fixed, general, number, percent, scientific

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
