"""Allocation matrix F and the allocation block (MODEL.md S2)."""

import math

import numpy as np
import pytest

from indindo.blocks.allocation import (allocation, allocation_inverse, allocation_matrix,
                                       rotor_geometry)
from indindo.blocks.parameters import PLATFORM, Platform

TS = 1e-4


def _rot(axis: int, a: float) -> np.ndarray:
    """Elementary rotation of S1, written out independently of blocks.allocation."""
    c, s = math.cos(a), math.sin(a)
    if axis == 0:
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == 1:
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _reference_F(p: Platform) -> np.ndarray:
    """F built column by column from the S2 text with numpy."""
    cols = []
    for i in range(1, 7):
        theta = (i - 1) * math.pi / 3
        alpha_i = (-1) ** (i - 1) * math.radians(p.radial_tilt_deg)
        beta_i = math.radians(p.tangential_tilt_deg)
        k_i = (-1) ** i
        p_i = p.arm_length * np.array([math.cos(theta), math.sin(theta), 0.0])
        v_i = _rot(2, theta) @ _rot(1, beta_i) @ _rot(0, alpha_i) @ np.array([0.0, 0.0, 1.0])
        force = p.thrust_coefficient * v_i
        cols.append(np.concatenate([force, p.torque_coefficient * k_i * v_i
                                    + np.cross(p_i, force)]))
    return np.array(cols).T


@pytest.fixture(scope="module")
def F():
    return allocation_matrix(PLATFORM)


def test_F_matches_independent_construction(F):
    np.testing.assert_allclose(F, _reference_F(PLATFORM), rtol=0, atol=1e-18)


def test_F_has_full_rank(F):
    assert np.linalg.matrix_rank(F) == 6


def test_F_condition_number_is_10_92(F):
    assert round(float(np.linalg.cond(F)), 2) == 10.92


def test_rotor_geometry_signs_follow_S2():
    _, directions, spins = rotor_geometry(PLATFORM)
    np.testing.assert_array_equal(spins, [-1, 1, -1, 1, -1, 1])
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0, rtol=0, atol=1e-15)


def test_hover_inputs_are_equal(F):
    u = np.linalg.solve(F, PLATFORM.hover_wrench)
    np.testing.assert_allclose(u, np.full(6, u.mean()), rtol=1e-12, atol=0)


def test_hover_input_closed_form(F):
    # every thrust direction has vertical component cos(alpha) cos(beta)
    alpha, beta = math.radians(PLATFORM.radial_tilt_deg), math.radians(PLATFORM.tangential_tilt_deg)
    u_hover = PLATFORM.mass * PLATFORM.gravity / (
        6 * PLATFORM.thrust_coefficient * math.cos(alpha) * math.cos(beta))
    u = np.linalg.solve(F, PLATFORM.hover_wrench)
    np.testing.assert_allclose(u, u_hover, rtol=1e-12, atol=0)


def test_untilted_platform_is_rejected_as_under_actuated():
    flat = Platform(radial_tilt_deg=0.0, tangential_tilt_deg=0.0)
    with pytest.raises(ValueError, match="Platform is under-actuated"):
        allocation_matrix(flat)


def test_untilted_platform_is_rejected_by_the_block():
    flat = Platform(radial_tilt_deg=0.0, tangential_tilt_deg=0.0)
    with pytest.raises(ValueError, match="under-actuated"):
        allocation(flat, TS)


def test_allocation_block_inverts_F(F):
    w = np.array([0.3, -0.2, 9.5, 0.01, -0.02, 0.005])
    u = allocation(PLATFORM, TS).output(0.0, np.zeros(0), w)
    np.testing.assert_allclose(F @ u, w, rtol=0, atol=1e-12)


def test_allocation_inverse_is_exact_inverse(F):
    np.testing.assert_allclose(allocation_inverse(F) @ F, np.eye(6), rtol=0, atol=1e-12)
