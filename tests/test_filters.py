"""Low-pass filter and backward difference (MODEL.md S6)."""

import math

import control as ct
import numpy as np
import pytest

from indindo.blocks.filters import (backward_difference, differentiator, filter_pole, low_pass,
                            low_pass_step)
from indindo.blocks.parameters import FilterSettings, Settings

TS = 1e-4


def test_filter_pole_formula():
    assert filter_pole(30.0, TS) == pytest.approx(math.exp(-2 * math.pi * 30.0 * TS),
                                                  rel=1e-15, abs=0)


def test_step_response_kernel_is_one_minus_phi_power():
    # y_-1 = 0, x_k = 1: y_k = 1 - phi^(k+1)
    phi = filter_pole(30.0, TS)
    n = 2000
    y = np.empty((n, 1))
    prev = np.zeros(1)
    for k in range(n):
        low_pass_step(prev, np.ones(1), phi, y[k])
        prev = y[k]
    expected = 1.0 - phi ** (np.arange(n) + 1.0)
    np.testing.assert_allclose(y[:, 0], expected, rtol=0, atol=1e-13)


def test_step_response_of_block_is_one_minus_phi_power():
    phi = filter_pole(60.0, TS)
    n = 500
    sys = low_pass(60.0, TS, 2, name="lpf")
    resp = ct.input_output_response(sys, np.arange(n) * TS, np.ones((2, n)), X0=np.zeros(2))
    expected = 1.0 - phi ** (np.arange(n) + 1.0)
    np.testing.assert_allclose(resp.outputs, np.vstack([expected, expected]), rtol=0,
                               atol=1e-13)


def test_block_equals_transfer_function():
    # G(z) = (1 - phi) z / (z - phi) from zero state, against python-control's LTI response
    phi = filter_pole(30.0, TS)
    n = 800
    t = np.arange(n) * TS
    x = np.random.default_rng(3).normal(size=n)
    resp = ct.input_output_response(low_pass(30.0, TS, 1, name="lpf"), t, x, X0=0.0)
    G = ct.tf([1 - phi, 0], [1, -phi], TS)
    lti = ct.forced_response(G, t, x)
    np.testing.assert_allclose(resp.outputs, lti.outputs, rtol=0, atol=1e-12)


def test_filter_initialised_with_first_sample_has_no_transient():
    # y_-1 = x_0 (S6): a constant input passes unchanged from k = 0
    n = 100
    resp = ct.input_output_response(low_pass(30.0, TS, 1, name="lpf"), np.arange(n) * TS,
                                    np.full(n, 9.17), X0=9.17)
    np.testing.assert_allclose(resp.outputs, 9.17, rtol=1e-15, atol=0)


@pytest.mark.parametrize("cutoff", [5000.0, 5000.1, 1e6])
def test_cutoff_at_or_above_nyquist_is_rejected(cutoff):
    with pytest.raises(ValueError, match="cutoff"):
        filter_pole(cutoff, TS)


def test_low_pass_block_rejects_cutoff_above_nyquist():
    with pytest.raises(ValueError, match="cutoff"):
        low_pass(6000.0, TS, 3, name="lpf")


def test_settings_reject_cutoff_above_nyquist():
    with pytest.raises(ValueError, match="rotational_cutoff_hz"):
        Settings(filters=FilterSettings(rotational_cutoff_hz=5000.0))


def test_cutoff_just_below_nyquist_is_accepted():
    assert 0.0 < filter_pole(4999.0, TS) < 1.0


def test_non_positive_sample_time_is_rejected():
    with pytest.raises(ValueError, match="sample_time"):
        filter_pole(30.0, 0.0)


def test_backward_difference_of_ramp_is_slope():
    out = np.empty(3)
    backward_difference(np.array([0.1, 0.2, 0.3]), np.array([0.1, 0.2, 0.3]) + 2.5 * TS,
                        TS, out)
    np.testing.assert_allclose(out, 2.5, rtol=1e-10, atol=0)


def test_differentiator_block_on_quadratic():
    # x_k = t_k^2: (x_k - x_k-1)/Ts = (2k - 1) Ts for k >= 1, and 0 at k = 0 (x_-1 = x_0)
    n = 300
    t = np.arange(n) * TS
    resp = ct.input_output_response(differentiator(TS, 1, name="d"), t, t ** 2, X0=0.0)
    expected = np.concatenate([[0.0], (2 * np.arange(1, n) - 1) * TS])
    np.testing.assert_allclose(resp.outputs, expected, rtol=0, atol=1e-12)
