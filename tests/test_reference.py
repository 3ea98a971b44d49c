"""Lissajous reference (MODEL.md S7)."""

import math

import numpy as np
import pytest

from indindo.blocks.parameters import Lissajous
from indindo.blocks.reference import lissajous, reference, reference_arrays

TS = 1e-4
REF = Lissajous()
TIMES = [0.0, 0.37, 1.0, 4.2, 9.9999]


def _evaluate(t):
    out = np.empty(24)
    lissajous(t, *reference_arrays(REF), out)
    return out


def _p_r(t):
    return np.array([1.0 * math.sin(t + math.pi / 3), 0.7 * math.sin(2 * t), 0.8])


@pytest.mark.parametrize("t", TIMES)
def test_position_matches_S7(t):
    np.testing.assert_allclose(_evaluate(t)[0:3], _p_r(t), rtol=0, atol=1e-15)


@pytest.mark.parametrize("t", TIMES)
def test_velocity_is_derivative_of_position(t):
    # central difference with h = 1e-5: truncation ~ h^2 |p'''| / 6 ~ 1e-10,
    # rounding ~ eps / h ~ 1e-11
    h = 1e-5
    np.testing.assert_allclose(_evaluate(t)[3:6], (_p_r(t + h) - _p_r(t - h)) / (2 * h),
                               rtol=0, atol=1e-9)


@pytest.mark.parametrize("t", TIMES)
def test_acceleration_is_second_derivative(t):
    # analytic: [-A_x a_x^2 sin(a_x t + delta), -A_y a_y^2 sin(a_y t), 0]
    expected = [-math.sin(t + math.pi / 3), -0.7 * 4 * math.sin(2 * t), 0.0]
    np.testing.assert_allclose(_evaluate(t)[6:9], expected, rtol=0, atol=1e-15)


def test_reference_attitude_is_identity_and_rates_zero():
    out = _evaluate(2.0)
    np.testing.assert_array_equal(out[9:], np.concatenate([np.eye(3).ravel(), np.zeros(6)]))


def test_reference_block_output_at_time():
    y = reference(REF, TS).output(1.234, np.zeros(0), np.zeros(0))
    np.testing.assert_allclose(y, _evaluate(1.234), rtol=0, atol=0)


def test_initial_reference_point():
    # p_r(0) = [sin(pi/3), 0, 0.8]
    np.testing.assert_allclose(_evaluate(0.0)[0:3], [math.sqrt(3) / 2, 0.0, 0.8],
                               rtol=0, atol=1e-15)
