"""Symbolic derivations (analysis.symbolic): every identity reduces to zero."""

import math

import numpy as np
import pytest
import sympy as sp

from indindo.analysis import symbolic
from indindo.blocks.allocation import allocation_matrix
from indindo.blocks.parameters import PLATFORM, Platform


@pytest.fixture(scope="module")
def continuous():
    return {c.key: c for n in (2, 6) for c in symbolic.continuous_time_checks(n)}


@pytest.fixture(scope="module")
def discrete():
    return {c.key: c for c in symbolic.discrete_gap_checks()}


@pytest.fixture(scope="module")
def allocation():
    return symbolic.allocation_checks()


@pytest.mark.parametrize("key", [f"C{i} (n={n})" for n in (2, 6) for i in range(1, 6)])
def test_continuous_time_step_is_an_identity(continuous, key):
    assert continuous[key].passed


@pytest.mark.parametrize("key", [f"D{i}" for i in range(1, 10)])
def test_discrete_gap_step_is_an_identity(discrete, key):
    assert discrete[key].passed


def test_zero_test_rejects_a_nonzero_residual():
    x, y = sp.symbols("x y")
    assert not symbolic._zero(sp.Matrix([(x + y) ** 2 - x ** 2 - y ** 2]))


@pytest.mark.parametrize("key", ["A1", "A2", "A3"])
def test_allocation_identity(allocation, key):
    assert {c.key: c for c in allocation.checks}[key].passed


@pytest.mark.parametrize("alpha_deg, beta_deg", [(26.0, 14.0), (10.0, -20.0), (-40.0, 5.0),
                                                 (60.0, 30.0), (3.0, 0.0)])
def test_symbolic_det_equals_numpy_det(alpha_deg, beta_deg):
    p = Platform(radial_tilt_deg=alpha_deg, tangential_tilt_deg=beta_deg)
    det_sym = symbolic.det_function()(math.radians(alpha_deg), math.radians(beta_deg),
                                      p.thrust_coefficient, p.torque_coefficient, p.arm_length)
    # |det F| ~ 1e-27: relative tolerance only; rounding of a 6x6 LU is ~1e-15 relative
    np.testing.assert_allclose(det_sym, np.linalg.det(allocation_matrix(p, check_rank=False)),
                               rtol=1e-9, atol=0)


def test_full_rank_at_paper_tilts():
    assert np.linalg.matrix_rank(allocation_matrix(PLATFORM)) == 6


@pytest.mark.parametrize("beta_deg", [0.0, 14.0])
def test_under_actuated_tilts_lose_rank(beta_deg):
    alphas = symbolic.under_actuated_alpha(math.radians(beta_deg), PLATFORM)
    assert len(alphas) == 4
    for a in alphas:
        F = allocation_matrix(Platform(radial_tilt_deg=a, tangential_tilt_deg=beta_deg),
                              check_rank=False)
        s = np.linalg.svd(F, compute_uv=False)
        assert s[-1] / s[0] < 1e-9  # singular to the accuracy of the bracketed root


def test_no_tilt_is_rejected_by_the_allocation():
    with pytest.raises(ValueError, match="under-actuated"):
        allocation_matrix(Platform(radial_tilt_deg=0.0, tangential_tilt_deg=0.0))


def test_paper_tilts_are_away_from_every_root():
    alphas = symbolic.under_actuated_alpha(math.radians(PLATFORM.tangential_tilt_deg), PLATFORM)
    assert min(abs(a - PLATFORM.radial_tilt_deg) for a in alphas) > 20.0
