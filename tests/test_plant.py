"""Rigid-body plant, RK4 step and SO(3) projection against closed forms (MODEL.md S3)."""

import math

import numpy as np
import pytest
from indindo.blocks._jit import driver

from indindo.blocks.allocation import allocation_matrix
from indindo.blocks.parameters import CASES, PLATFORM, ModelOptions
from indindo.blocks.plant import (N_STATE, RigidBody, initial_state, plant, plant_step,
                          project_to_so3, rigid_body_derivative, translational_acceleration)

TS = 1e-4
G = 9.81
E3 = np.array([0.0, 0.0, 1.0])
MASS = 0.935
J = np.diag([1.49e-3, 1.71e-3, 2.77e-3])
J_INV = np.linalg.inv(J)
NO_WIND = np.zeros(3)
NO_DEXT = np.zeros(6)
R_CP = np.array([0.0, 0.0, 0.02])


@driver
def _integrate(x0, wrench, v_wind, d_ext, mass, inertia, inertia_inv, drag, r_cp, gravity, dt,
               n):
    """n RK4 steps with everything held; returns the (n + 1, 18) trajectory."""
    traj = np.empty((n + 1, x0.shape[0]))
    traj[0] = x0
    work = np.empty((5, x0.shape[0]))
    for k in range(n):
        plant_step(traj[k], wrench, v_wind, d_ext, mass, inertia, inertia_inv, drag, r_cp,
                   gravity, dt, work, traj[k + 1])
    return traj


def _run(x0, wrench, n, *, drag=0.0, v_wind=NO_WIND, d_ext=NO_DEXT, r_cp=R_CP, dt=TS):
    return _integrate(np.asarray(x0, float), np.asarray(wrench, float), v_wind, d_ext, MASS, J,
                      J_INV, drag, r_cp, G, dt, n)


def _rot(axis: int, a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    m = np.eye(3)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def _hat(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def _state(p, v, R, omega):
    return np.concatenate([p, v, np.asarray(R).ravel(), omega])


def _so3_error(traj):
    Rs = traj[:, 6:15].reshape(-1, 3, 3)
    return np.abs(np.einsum("kji,kjl->kil", Rs, Rs) - np.eye(3)).max(axis=(1, 2))


# ------------------------------------------------------------ closed-form motions
def test_free_fall_is_exact_parabola():
    # zero wrench, no drag: RK4 integrates the quadratic p(t) exactly; only rounding remains
    n = 2000
    x0 = initial_state((1.0, 0.2, 0.1))
    traj = _run(x0, np.zeros(6), n)
    t = np.arange(n + 1) * TS
    p_exact = x0[0:3] - 0.5 * G * t[:, None] ** 2 * E3
    np.testing.assert_allclose(traj[:, 0:3], p_exact, rtol=0, atol=1e-12)


def test_free_fall_velocity_is_linear():
    n = 2000
    traj = _run(initial_state(), np.zeros(6), n)
    t = np.arange(n + 1) * TS
    np.testing.assert_allclose(traj[:, 3:6], -G * t[:, None] * E3, rtol=0, atol=1e-12)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_spin_up_about_principal_axis(axis):
    # constant torque tau about principal axis i: Omega_i = tau/J_i t (exact for RK4),
    # R = R_axis(tau t^2 / (2 J_i)). R is not polynomial in t; the RK4 global error is
    # O(Ts^4) (~1e-16 here), so the tolerance covers rounding over the steps.
    n = 10000  # 1 s
    tau = 0.5 * J[axis, axis]  # angular acceleration 0.5 rad/s^2
    wrench = np.zeros(6)
    wrench[3 + axis] = tau
    traj = _run(initial_state(), wrench, n)
    t = np.arange(n + 1) * TS
    omega_exact = np.zeros((n + 1, 3))
    omega_exact[:, axis] = tau / J[axis, axis] * t
    np.testing.assert_allclose(traj[:, 15:18], omega_exact, rtol=0, atol=1e-12)
    angle = tau * t ** 2 / (2 * J[axis, axis])
    R_exact = np.array([_rot(axis, a) for a in angle]).reshape(-1, 9)
    np.testing.assert_allclose(traj[:, 6:15], R_exact, rtol=0, atol=1e-12)


def test_constant_force_motion_is_exact_parabola():
    # body force constant, R constant (Omega = 0): uniform acceleration R F/m - g e3
    n = 2000
    R0 = _rot(2, 0.7) @ _rot(1, 0.3) @ _rot(0, -0.2)
    force = np.array([1.0, -2.0, 12.0])
    v0 = np.array([0.3, -0.1, 0.2])
    x0 = _state([1.0, 0.2, 0.1], v0, R0, np.zeros(3))
    traj = _run(x0, np.concatenate([force, np.zeros(3)]), n)
    t = np.arange(n + 1)[:, None] * TS
    acc = R0 @ force / MASS - G * E3
    np.testing.assert_allclose(traj[:, 0:3], x0[0:3] + v0 * t + 0.5 * acc * t ** 2,
                               rtol=0, atol=1e-12)


def test_drag_relaxes_to_wind_velocity():
    # hover thrust, drag d, wind v_w, r_cp = 0: v(t) = v_w + (v0 - v_w) exp(-d t / m).
    # RK4 error per step ~ (d Ts / m)^5 / 120 ~ 1e-20: rounding dominates.
    n = 5000
    d = 2.0
    v_w = np.array([3.0, 2.0, 0.5])
    x0 = initial_state()
    wrench = np.array([0.0, 0.0, MASS * G, 0.0, 0.0, 0.0])
    traj = _run(x0, wrench, n, drag=d, v_wind=v_w, r_cp=np.zeros(3))
    t = np.arange(n + 1)[:, None] * TS
    np.testing.assert_allclose(traj[:, 3:6], v_w - v_w * np.exp(-d * t / MASS),
                               rtol=0, atol=1e-12)


# ------------------------------------------------------------ SO(3) and invariants
@pytest.fixture(scope="module")
def tumbling():
    """1e5 torque-free steps of an asymmetric body spinning about no principal axis."""
    x0 = _state(np.zeros(3), np.zeros(3), _rot(0, 0.4) @ _rot(1, -1.1), [3.0, -5.0, 4.0])
    return _run(x0, np.zeros(6), 100_000)


def test_R_stays_on_SO3_over_1e5_tumbling_steps(tumbling):
    assert _so3_error(tumbling).max() <= 1e-12


def test_R_keeps_determinant_one(tumbling):
    dets = np.linalg.det(tumbling[:, 6:15].reshape(-1, 3, 3))
    np.testing.assert_allclose(dets, 1.0, rtol=0, atol=1e-12)


def test_tumbling_conserves_world_angular_momentum(tumbling):
    # torque-free: R J Omega constant; RK4 drift over 10 s at |Omega| ~ 7 rad/s is
    # O(Ts^4) per unit time, below the rounding accumulated over 1e5 steps (~1e-13)
    Rs = tumbling[:, 6:15].reshape(-1, 3, 3)
    h = np.einsum("kij,kj->ki", Rs, tumbling[:, 15:18] @ J.T)
    np.testing.assert_allclose(h, np.broadcast_to(h[0], h.shape), rtol=0,
                               atol=1e-11 * np.linalg.norm(h[0]))


def test_tumbling_conserves_kinetic_energy(tumbling):
    om = tumbling[:, 15:18]
    energy = 0.5 * np.einsum("ki,ij,kj->k", om, J, om)
    # same budget as the angular momentum
    np.testing.assert_allclose(energy, energy[0], rtol=1e-11, atol=0)


def test_projection_pulls_perturbed_R_back():
    # one Newton step: an O(eps) departure from SO(3) becomes O(eps^2)
    x = _state(np.zeros(3), np.zeros(3), _rot(2, 0.3) @ (np.eye(3) + 1e-5 * np.eye(3)),
               np.zeros(3))
    project_to_so3(x)
    R = x[6:15].reshape(3, 3)
    assert np.abs(R.T @ R - np.eye(3)).max() <= 1e-9


# ------------------------------------------------------------ derivative vs numpy
def _numpy_derivative(x, w, v_wind, d_ext, mass, inertia, drag, r_cp):
    v, R, om = x[3:6], x[6:15].reshape(3, 3), x[15:18]
    d_F = -drag * (v - v_wind)
    v_dot = -G * E3 + (R @ w[:3] + d_F + d_ext[:3]) / mass
    R_dot = R @ _hat(om)
    tau_ext = np.cross(r_cp, R.T @ d_F)
    om_dot = np.linalg.solve(inertia, -np.cross(om, inertia @ om) + w[3:] + tau_ext + d_ext[3:])
    return np.concatenate([v, v_dot, R_dot.ravel(), om_dot])


def test_rigid_body_derivative_matches_S3_equations():
    rng = np.random.default_rng(1)
    R = _rot(0, 0.5) @ _rot(1, -0.3) @ _rot(2, 1.2)
    x = _state(rng.normal(size=3), rng.normal(size=3), R, rng.normal(size=3))
    w, v_wind, d_ext = rng.normal(size=6), rng.normal(size=3), rng.normal(size=6)
    inertia = np.diag([1.2e-3, 1.9e-3, 2.5e-3])
    r_cp = np.array([0.01, -0.02, 0.03])
    dx = np.empty(N_STATE)
    rigid_body_derivative(x, w[:3], w[3:], v_wind, d_ext, 1.1, inertia, np.linalg.inv(inertia),
                          2.5, r_cp, G, dx)
    expected = _numpy_derivative(x, w, v_wind, d_ext, 1.1, inertia, 2.5, r_cp)
    np.testing.assert_allclose(dx, expected, rtol=1e-12, atol=1e-12)


def test_translational_acceleration_matches_S3():
    R = _rot(1, 0.4)
    x = _state(np.zeros(3), [1.0, 0.5, -0.2], R, np.zeros(3))
    force, v_wind, d_ext = np.array([0.2, 0.1, 9.0]), np.array([3.0, 2.0, 0.5]), np.zeros(6)
    out = np.empty(3)
    translational_acceleration(x, force, v_wind, d_ext, MASS, 2.0, G, out)
    expected = -G * E3 + (R @ force - 2.0 * (x[3:6] - v_wind)) / MASS
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-13)


# ------------------------------------------------------------ the python-control block
def test_true_parameters_follow_case_variations():
    body = RigidBody.from_case(PLATFORM, CASES["heavy_model"], ModelOptions())
    np.testing.assert_allclose([body.mass, *body.inertia],
                               [PLATFORM.mass * 1.2, *(1.2 * np.array(PLATFORM.inertia))],
                               rtol=1e-15, atol=0)


def test_plant_block_step_equals_kernel_with_allocated_wrench():
    body = RigidBody(mass=MASS, inertia=tuple(np.diag(J)), drag=2.0)
    sys = plant(PLATFORM, body, TS)
    F = allocation_matrix(PLATFORM)
    x = _state([1.0, 0.2, 0.1], [0.1, 0.0, -0.1], _rot(2, 0.2), [0.1, -0.2, 0.3])
    xs = np.concatenate([x, np.zeros(15)])
    u = np.full(6, 26000.0) + np.arange(6) * 100.0
    v_wind, d_ext = np.array([1.0, 0.5, 0.0]), np.array([0.1, 0, 0, 0, 0, 0.001])
    nxt = sys.dynamics(0.0, xs, np.concatenate([u, v_wind, d_ext]))
    expected = np.empty(N_STATE)
    plant_step(x, F @ u, v_wind, d_ext, MASS, J, J_INV, 2.0, R_CP, G, TS,
               np.empty((5, N_STATE)), expected)
    np.testing.assert_allclose(nxt[:N_STATE], expected, rtol=0, atol=1e-14)


def test_plant_block_holds_applied_wrench_and_wind():
    body = RigidBody(mass=MASS, inertia=tuple(np.diag(J)), drag=2.0)
    sys = plant(PLATFORM, body, TS)
    F = allocation_matrix(PLATFORM)
    u, v_wind, d_ext = np.linspace(2e4, 3e4, 6), np.array([1.0, 0.5, 0.0]), np.arange(6.0)
    nxt = sys.dynamics(0.0, np.concatenate([initial_state(), np.zeros(15)]),
                       np.concatenate([u, v_wind, d_ext]))
    np.testing.assert_allclose(nxt[N_STATE:], np.concatenate([F @ u, v_wind, d_ext]),
                               rtol=0, atol=1e-13)


def test_plant_block_holds_its_true_effectiveness_times_the_rotor_inputs():
    # S16.11: the plant feels F_true u, not the F the laws invert
    body = RigidBody(mass=MASS, inertia=tuple(np.diag(J)), drag=2.0)
    F_true = 0.8 * allocation_matrix(PLATFORM)
    F_true[0, 3] += 0.01  # a rotor's thrust turned a little
    sys = plant(PLATFORM, body, TS, effectiveness=F_true)
    u = np.linspace(2e4, 3e4, 6)
    nxt = sys.dynamics(0.0, np.concatenate([initial_state(), np.zeros(15)]),
                       np.concatenate([u, np.zeros(9)]))
    np.testing.assert_allclose(nxt[N_STATE:N_STATE + 6], F_true @ u, rtol=0, atol=1e-12)


def test_plant_block_acc_output_uses_held_inputs():
    # S5: the accelerometer reads v_dot(x_k, w_k-1, v_wind,k-1)
    body = RigidBody(mass=MASS, inertia=tuple(np.diag(J)), drag=2.0)
    sys = plant(PLATFORM, body, TS)
    R = _rot(0, 0.3)
    x = _state(np.zeros(3), [0.5, 0.0, 0.0], R, np.zeros(3))
    w_held, v_held, d_held = np.array([0.1, 0.2, 9.0, 0, 0, 0]), np.array([2.0, 0, 0]), \
        np.array([0.3, 0, 0, 0, 0, 0])
    y = sys.output(0.0, np.concatenate([x, w_held, v_held, d_held]), np.zeros(15))
    expected = -G * E3 + (R @ w_held[:3] - 2.0 * (x[3:6] - v_held) + d_held[:3]) / MASS
    np.testing.assert_allclose(y[N_STATE:N_STATE + 3], expected, rtol=0, atol=1e-13)
    np.testing.assert_allclose(y[N_STATE + 3:], w_held, rtol=0, atol=0)
