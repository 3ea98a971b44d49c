"""Helpers shared by the tests that check a report section's numbers are computed."""

import re

import numpy as np
import pytest

#: a number as it is printed in a section (integers, decimals, exponents)
_NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _flatten(x):
    if isinstance(x, dict):
        for v in x.values():
            yield from _flatten(v)
    elif isinstance(x, (list, tuple)):
        for v in x:
            yield from _flatten(v)
    elif isinstance(x, (int, float)):
        yield float(x)


@pytest.fixture
def printed_numbers():
    """``printed_numbers(text)``: every number token printed in a Markdown text."""
    return _NUMBER.findall


@pytest.fixture
def summary_values():
    """``summary_values(nested)``: every int / float in nested dicts and lists."""
    return lambda nested: list(_flatten(nested))


def _gyroscopic_run(n: int, inertia: np.ndarray, sample_time: float, hover: np.ndarray):
    """Omega = Omega_0 + c t and the held torques that make that rate exact.

    tau_b,k-1 = J c + (1/Ts) int G dt - d over each step (Simpson: exact for the quadratic
    G(t) = Omega x J Omega), so an observer with a trapezoid on G settles at
    ``d + Ts^2 G'' / 12 = d + Ts^2 (c x J c) / 6``, the trapezoid's error on G.
    Returns (Omega (n, 3), held applied wrench (n, 6), that expected estimate (3,)).
    """
    om0, c = np.array([0.5, -0.3, 0.8]), np.array([20.0, 10.0, -15.0])
    d = np.array([0.01, -0.02, 0.005])
    t = np.arange(n) * sample_time
    om = om0 + t[:, None] * c

    def gyro(w):
        return np.cross(w, w @ inertia.T)

    mid = gyro(om0 + (t[1:, None] - sample_time / 2) * c)
    tau = np.empty((n, 3))
    tau[0] = gyro(om0) - d
    tau[1:] = inertia @ c + (gyro(om[:-1]) + 4 * mid + gyro(om[1:])) / 6 - d
    expected = d + sample_time**2 * np.cross(c, inertia @ c) / 6
    return om, np.hstack([np.tile(hover[:3], (n, 1)), tau]), expected


@pytest.fixture
def gyroscopic_run():
    """``gyroscopic_run(n, J, Ts, hover)``: a rate ramp with exact held torques (MBO, ESO)."""
    return _gyroscopic_run
