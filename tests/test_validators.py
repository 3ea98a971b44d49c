"""Checks of blocks.validators: the value they return and the one-line error they raise."""

import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from indindo.blocks import parameters, validators
from indindo.blocks.validators import (as_mat3, as_vec3, finite, flag, instance_of, integer,
                                       is_integer, is_psd, is_real, nonnegative,
                                       nonnegative_integer, one_of, positive, positive_argument,
                                       show, signal_name)

finite_floats = st.floats(allow_nan=False, allow_infinity=False)
#: values of every kind a parser hands a check: numbers, strings, None, nested sequences
anything = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.tuples(inner, inner, inner),
    max_leaves=12)


def _message(error: pytest.ExceptionInfo) -> str:
    return str(error.value)


# ------------------------------------------------------------------------------ show
def test_show_prints_an_array_as_its_list():
    assert show(np.array([1.0, 2.0])) == "[1.0, 2.0]"


def test_show_prints_a_too_long_integer_by_its_type():
    assert show(10 ** 10_000) == "<int too long to print>"


@given(anything)
def test_show_is_one_line(value):
    assert "\n" not in show(value)


# ------------------------------------------------------------------- is_real, is_integer
@pytest.mark.parametrize("value", [True, np.bool_(False)])
def test_a_boolean_is_not_a_real_number(value):
    assert not is_real(value)


@pytest.mark.parametrize("value", [3, 2.5, np.float64(1.0), np.int32(4)])
def test_ints_and_floats_are_real_numbers(value):
    assert is_real(value)


@pytest.mark.parametrize("value", [3.0, True, "3"])
def test_a_float_a_boolean_or_a_string_is_not_an_integer(value):
    assert not is_integer(value)


def test_a_numpy_integer_is_an_integer():
    assert is_integer(np.int64(7))


# ---------------------------------------------------------------------------- is_psd
def test_a_matrix_with_a_negative_eigenvalue_is_not_psd():
    assert not is_psd(np.diag([1.0, -1e-6, 2.0]))


def test_the_zero_matrix_is_psd():
    assert is_psd(np.zeros((3, 3)))


def test_is_psd_holds_for_entries_near_the_float_range():
    # eigvalsh of the unscaled matrix would overflow to inf / nan
    assert is_psd(np.diag([1e308, 1e308, 0.0]))


# ---------------------------------------------------------------------------- finite
@pytest.mark.parametrize("shape, what", [
    ((), "a real number"),
    ((3,), "3 real numbers (shape (3,))"),
    ((3, 3), "a 3x3 matrix of real numbers (shape (3, 3))"),
])
def test_finite_names_the_shape_it_expects(shape, what):
    with pytest.raises(ValueError) as error:
        finite("Thing", "field", "x", shape)
    assert _message(error) == f"Thing.field must be {what}, got 'x'"


def test_finite_rejects_an_infinite_entry_naming_the_value():
    with pytest.raises(ValueError) as error:
        finite("Thing", "field", [1.0, math.inf, 0.0], (3,))
    assert _message(error) == "Thing.field must be finite, got [1.0, inf, 0.0]"


def test_finite_takes_an_integer_beyond_the_float_range_as_not_finite():
    with pytest.raises(ValueError, match=r"^Thing\.field must be finite, got <int too long"):
        finite("Thing", "field", 10 ** 10_000)


def test_finite_rejects_a_boolean_entry():
    with pytest.raises(ValueError, match=r"must be 3 real numbers"):
        finite("Thing", "field", (1.0, True, 0.0), (3,))


def test_finite_rejects_an_array_of_another_shape():
    with pytest.raises(ValueError, match=r"must be 3 real numbers"):
        finite("Thing", "field", np.zeros(4), (3,))


@given(st.lists(finite_floats, min_size=3, max_size=3))
def test_finite_returns_the_entries_of_a_vector(values):
    assert finite("Thing", "field", values, (3,)).tolist() == values


@given(anything.filter(lambda v: not (isinstance(v, (list, tuple)) and len(v) == 3)))
def test_finite_rejects_anything_but_three_entries_as_a_vector(value):
    with pytest.raises(ValueError, match=r"^Thing\.field must be "):
        finite("Thing", "field", value, (3,))


@given(anything)
def test_finite_raises_nothing_but_a_value_error(value):
    try:
        finite("Thing", "field", value, (3,))
    except ValueError as error:
        assert "\n" not in str(error)


# ------------------------------------------------------------------ positive, nonnegative
def test_positive_rejects_zero():
    with pytest.raises(ValueError) as error:
        positive("Thing", "mass", 0.0)
    assert _message(error) == "Thing.mass must be positive, got 0.0"


def test_positive_rejects_a_vector_with_one_zero_entry():
    with pytest.raises(ValueError, match=r"^Thing\.inertia must be positive, got \[1, 0, 1\]$"):
        positive("Thing", "inertia", [1, 0, 1], (3,))


def test_nonnegative_takes_zero():
    assert float(nonnegative("Thing", "drag", 0)) == 0.0


def test_nonnegative_rejects_a_negative_value():
    with pytest.raises(ValueError) as error:
        nonnegative("Thing", "drag", -2.0)
    assert _message(error) == "Thing.drag must be non-negative, got -2.0"


# --------------------------------------------------------------------------- integer
def test_integer_names_its_bounds():
    with pytest.raises(ValueError) as error:
        integer("Thing", "reps", 0, 1, 5)
    assert _message(error) == "Thing.reps must be an integer from 1 to 5, got 0"


def test_integer_without_upper_bound_says_so():
    with pytest.raises(ValueError) as error:
        integer("Thing", "n", -1, 0)
    assert _message(error) == "Thing.n must be an integer >= 0, got -1"


@pytest.mark.parametrize("value", [2.0, True, "2"])
def test_integer_rejects_what_is_not_an_int(value):
    with pytest.raises(ValueError, match=r"must be an integer"):
        integer("Thing", "n", value, 0)


@given(st.integers(), st.integers(-50, 50), st.integers(0, 100))
def test_integer_accepts_exactly_the_ints_in_its_bounds(value, low, width):
    high = low + width
    if low <= value <= high:
        assert integer("Thing", "n", value, low, high) == value
    else:
        with pytest.raises(ValueError, match=r"^Thing\.n must be an integer from "):
            integer("Thing", "n", value, low, high)


# ------------------------------------------------------------------ flag, one_of, kinds
def test_flag_takes_a_numpy_boolean():
    assert flag("Thing", "on", np.bool_(True)) is True


def test_flag_rejects_one():
    with pytest.raises(ValueError) as error:
        flag("Thing", "on", 1)
    assert _message(error) == "Thing.on must be True or False, got 1"


def test_one_of_lists_the_choices():
    with pytest.raises(ValueError) as error:
        one_of("Thing", "kind", "c", ("a", "b"))
    assert _message(error) == "Thing.kind must be one of ('a', 'b'), got 'c'"


@given(anything)
def test_one_of_accepts_nothing_but_a_listed_string(value):
    choices = ("a", "b")
    if isinstance(value, str) and value in choices:
        assert one_of("Thing", "kind", value, choices) == value
    else:
        with pytest.raises(ValueError, match=r"^Thing\.kind must be one of"):
            one_of("Thing", "kind", value, choices)


def test_instance_of_names_the_kind():
    with pytest.raises(ValueError) as error:
        instance_of("Thing", "part", 3, dict)
    assert _message(error) == "Thing.part must be a dict, got 3"


def test_an_optional_instance_may_be_none():
    assert instance_of("Thing", "part", None, dict, optional=True) is None


def test_an_optional_instance_says_none_is_allowed():
    with pytest.raises(ValueError, match=r"^Thing\.part must be None or a dict, got 3$"):
        instance_of("Thing", "part", 3, dict, optional=True)


# ----------------------------------------------------------------- positive_argument
def test_positive_argument_returns_the_value_itself():
    value = np.float64(1e-4)
    assert positive_argument("sample_time", value) is value


@pytest.mark.parametrize("value", [0.0, -1e-4, math.nan, math.inf, True, "0.1", None,
                                   10 ** 400])
def test_positive_argument_rejects_a_bad_value_naming_it(value):
    with pytest.raises(ValueError) as error:
        positive_argument("sample_time", value)
    assert _message(error) == f"sample_time must be positive and finite, got {show(value)}"


# ------------------------------------------------------------------- nonnegative_integer
@given(st.integers(min_value=0, max_value=2 ** 1023))
def test_a_non_negative_integral_float_is_an_index(value):
    assert nonnegative_integer("rep", float(value)) == int(float(value))


@given(finite_floats.filter(lambda v: not v.is_integer()))
def test_a_fractional_float_is_not_an_index(value):
    with pytest.raises(ValueError, match=r"^rep must be a non-negative integer, got "):
        nonnegative_integer("rep", value)


def test_a_negative_integer_is_not_an_index():
    with pytest.raises(ValueError) as error:
        nonnegative_integer("seed", -1)
    assert _message(error) == "seed must be a non-negative integer, got -1"


def test_a_numpy_index_becomes_an_int():
    assert type(nonnegative_integer("rep", np.int64(3))) is int


@pytest.mark.parametrize("value", [True, "1", math.inf])
def test_a_boolean_a_string_or_infinity_is_not_an_index(value):
    with pytest.raises(ValueError, match=r"must be a non-negative integer"):
        nonnegative_integer("rep", value)


# -------------------------------------------------------------------------- signal_name
@given(st.text(max_size=12))
def test_a_signal_name_is_an_identifier(text):
    if text.isidentifier():
        assert signal_name("omega", text) == text
    else:
        with pytest.raises(ValueError, match=r"^omega must be a signal base name, got "):
            signal_name("omega", text)


def test_a_signal_name_is_a_string():
    with pytest.raises(ValueError) as error:
        signal_name("omega", 3)
    assert _message(error) == "omega must be a signal base name, got 3"


# --------------------------------------------------------------------- as_vec3, as_mat3
def test_as_vec3_gives_a_tuple_of_floats():
    assert as_vec3(np.array([1, 2, 3])) == (1.0, 2.0, 3.0)


def test_as_mat3_gives_nested_tuples_of_floats():
    assert as_mat3(np.eye(3)) == ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def test_as_vec3_names_itself_in_its_error():
    with pytest.raises(ValueError, match=re.escape("as_vec3.value must be 3 real numbers")):
        as_vec3([1.0, 2.0])


# ---------------------------------------------------------------------- re-exports
@pytest.mark.parametrize("name", ["is_real", "is_integer", "is_psd", "as_vec3", "as_mat3"])
def test_the_checks_parameters_offers_are_those_of_validators(name):
    assert getattr(parameters, name) is getattr(validators, name)
