"""The built-in laws beyond the paper's pair (diagrams.controllers): plain NDI.

Closed forms from the outer loop (S7): with ``a_c = a_r - K_v e_v - K_p e_p`` and the
plant receiving ``m_n a_c + d`` (nominal mass, no drag), the position error obeys
``e_ddot + K_v e_dot + K_p e = d / m_n`` per axis; at rest ``e_p = K_p^-1 d / m_n``.
"""

from dataclasses import replace

import numpy as np
import pytest

from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS
from indindo.diagrams.fast import Lane, run_lanes
from indindo.diagrams.simulate import simulate_control

S = DEFAULT_SETTINGS
M_N = S.platform.mass
G = S.platform.gravity
NOMINAL = CASES["nominal"]
# hover: the reference held at [0, 0, z0] and the vehicle starting there
HOVER = replace(S, reference=replace(S.reference, amplitude_x=0.0, amplitude_y=0.0),
                initial_position=(0.0, 0.0, float(S.reference.altitude)))
D_FORCE = np.array([0.5, -0.3, 0.2])  # constant external force (world) [N]
# slowest outer-loop mode: s^2 + 38 s + 35 (y axis), s = -0.94 1/s; 25 s leaves e^-23
N_SETTLE = 250_000


@pytest.fixture(scope="module")
def under_constant_force():
    d_ext = np.tile(np.concatenate([D_FORCE, np.zeros(3)]), (N_SETTLE, 1))
    lanes = [Lane(c, NOMINAL, 0, 0, record=True) for c in ("ndi", "ndi_ndo")]
    res = run_lanes(lanes, HOVER, n_steps=N_SETTLE, record_every=N_SETTLE // 10, d_ext=d_ext)
    return {ln.controller: res.runs[i] for i, ln in enumerate(lanes)}


def test_plain_ndi_steady_position_error_is_Kp_inverse_d_over_m(under_constant_force):
    expected = D_FORCE / (M_N * np.array(S.gains.position))
    np.testing.assert_allclose(under_constant_force["ndi"]["e_p"][-1], expected, rtol=1e-8,
                               atol=0)


def test_ndo_removes_the_steady_position_error(under_constant_force):
    # the observer's estimate converges to d, so the loop sees no disturbance at rest
    np.testing.assert_allclose(under_constant_force["ndi_ndo"]["e_p"][-1], 0.0, atol=1e-10)


@pytest.fixture(scope="module")
def nominal():
    return {c: simulate_control(c, NOMINAL, S, n_steps=500) for c in ("indi", "ndi_ndo", "ndi")}


def test_nominal_observer_estimate_is_rounding(nominal):
    # nominal model, ideal sensors, no wind: the NDO residual is zero but for rounding of
    # m_n (a + g e3) - R F (forces ~ 10 N, eps ~ 2e-16)
    assert np.max(np.abs(nominal["ndi_ndo"]["d_hat"])) <= 1e-12


@pytest.mark.parametrize("other", ["ndi_ndo", "indi"])
def test_nominal_plain_ndi_commands_the_same_wrench(nominal, other):
    # no disturbance: the estimate of NDI+NDO (and INDI's implicit one) is rounding, so all
    # three laws command the same wrench to rounding, not bitwise (measured over the 5 s
    # horizon: 2e-18 N against NDI+NDO, 3e-14 N against INDI)
    np.testing.assert_allclose(nominal["ndi"]["w"], nominal[other]["w"], rtol=0, atol=1e-12)


def test_plain_ndi_law_in_loop():
    # w = [R^T m_n (a_c + g e3); J_n alpha_c + Omega x J_n Omega] with the true Omega (S5)
    run = simulate_control("ndi", CASES["combined_stress"], S, seed=3, case_index=5, rep=1,
                           n_steps=200)
    R = run["R"].reshape(-1, 3, 3)
    J_n = S.platform.inertia_matrix
    om, nu = run["Omega"], run["nu"]
    force = np.einsum("kji,kj->ki", R, M_N * (nu[:, :3] + G * np.array([0, 0, 1.0])))
    torque = nu[:, 3:] @ J_n.T + np.cross(om, om @ J_n.T)
    np.testing.assert_allclose(run["w"], np.hstack([force, torque]), rtol=0, atol=1e-10)

