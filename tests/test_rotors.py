"""Rotor limits, box-constrained allocation and rotor dynamics (MODEL.md S16)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import lsq_linear

from indindo.blocks.allocation import allocation, allocation_matrix, matvec
from indindo.blocks.parameters import PLATFORM, Platform
from indindo.blocks.rotors import (BOX_WORK_ROWS, BoxAllocator, box_solve, in_box,
                                   limited_allocation, rotor_constants, rotor_input,
                                   rotor_model_step, rotor_speed, rotor_step, rotors,
                                   warm_box_solve)
from indindo.blocks.vehicle import RotorDynamics, RotorLimits

TS = 1e-4
N_WRENCHES = 2000
LIMITS = {"unidirectional": RotorLimits(), "idle": RotorLimits(u_min=5e3),
          "reversible": RotorLimits(reversible=True)}


def _wrenches(seed: int, n: int) -> np.ndarray:
    """Hover plus perturbations from 0.1x to 20x (force 5 N, torque 0.3 N m per unit)."""
    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.uniform(-1.0, 1.3, size=(n, 1))
    dw = np.hstack([5.0 * rng.normal(size=(n, 3)), 0.3 * rng.normal(size=(n, 3))])
    return PLATFORM.hover_wrench + scale * dw


def _cost(A, b, u):
    return float(np.sum((A @ u - b) ** 2))


@pytest.fixture(scope="module", params=list(LIMITS))
def solved(request):
    """Our solution and scipy's best for N_WRENCHES random wrenches under one set of limits.

    The reference is ``lsq_linear(method="bvls")``; where its cost is above ours, the
    ``"trf"`` solution (exact inner solver, tol 1e-15) is taken instead when it is better:
    scipy's BVLS can stop short of the optimum on this problem.
    """
    solver = BoxAllocator(PLATFORM, LIMITS[request.param])
    bounds = (solver.lower, solver.upper)
    rows = []
    for w in _wrenches(7, N_WRENCHES):
        b = solver.weights * w
        u = np.empty(6)
        iterations = solver.allocate(w, u)
        ref = lsq_linear(solver.A, b, bounds=bounds, method="bvls", tol=1e-15).x
        if _cost(solver.A, b, ref) > _cost(solver.A, b, u) * (1 + 1e-12) + 1e-24:
            alt = lsq_linear(solver.A, b, bounds=bounds, method="trf", tol=1e-15,
                             lsq_solver="exact").x
            if _cost(solver.A, b, alt) < _cost(solver.A, b, ref):
                ref = alt
        rows.append((w, b, u, ref, iterations))
    return solver, rows


def test_random_wrenches_are_both_saturated_and_not(solved):
    _, rows = solved
    saturated = np.mean([it != 0 for *_, it in rows])
    assert 0.3 < saturated < 0.95, saturated


def test_box_allocation_stays_in_the_box(solved):
    solver, rows = solved
    u = np.array([r[2] for r in rows])
    assert np.all(u >= solver.lower) and np.all(u <= solver.upper)


def test_box_allocation_converges_within_the_cap(solved):
    _, rows = solved
    assert min(it for *_, it in rows) >= 0


def test_box_allocation_cost_equals_lsq_linear(solved):
    # cost ||W (F u - w)||^2: ours is no larger than scipy's, to 1e-9 relative of ||W w||^2
    solver, rows = solved
    excess = [(_cost(solver.A, b, u) - _cost(solver.A, b, ref)) / float(b @ b)
              for _, b, u, ref, _ in rows]
    assert max(excess) <= 1e-9, max(excess)


def test_box_allocation_input_equals_lsq_linear(solved):
    # W F is invertible: the solution is unique; agreement to 1e-9 u_max
    solver, rows = solved
    err = max(np.max(np.abs(u - ref)) for _, _, u, ref, _ in rows) / solver.upper[0]
    assert err <= 1e-9, err


def test_box_allocation_satisfies_kkt(solved):
    # gradient g = A^T (A u - b): >= 0 at a lower bound, <= 0 at an upper, 0 when free;
    # scaled by ||A_j|| ||b||, to 1e-10
    solver, rows = solved
    A, lo, hi = solver.A, solver.lower, solver.upper
    worst = 0.0
    for _, b, u, _, _ in rows:
        g = A.T @ (A @ u - b) / (np.linalg.norm(A, axis=0) * np.linalg.norm(b))
        at_lo, at_hi = u == lo, u == hi
        free = ~(at_lo | at_hi)
        worst = max(worst, np.max(np.abs(g[free]), initial=0.0),
                    np.max(-g[at_lo], initial=0.0), np.max(g[at_hi], initial=0.0))
    assert worst <= 1e-10, worst


def test_inside_the_box_the_unconstrained_inverse_is_returned_bitwise(solved):
    solver, rows = solved
    for w, _, u, _, it in rows:
        if it == 0:
            expected = np.empty(6)
            matvec(solver.F_inv, w, expected)
            np.testing.assert_array_equal(u, expected)


def test_limited_allocation_block_equals_allocation_block_at_hover():
    w = PLATFORM.hover_wrench
    free = allocation(PLATFORM, TS).output(0.0, np.zeros(0), w)
    limited = limited_allocation(PLATFORM, RotorLimits(), TS).output(0.0, np.zeros(0), w)
    np.testing.assert_array_equal(limited, free)


def test_limited_allocation_block_clips_a_large_thrust_to_u_max():
    # 10 m g of pure thrust: every rotor at u_max, the equal-rotor hover direction
    w = 10.0 * PLATFORM.hover_wrench
    u = limited_allocation(PLATFORM, RotorLimits(), TS).output(0.0, np.zeros(0), w)
    np.testing.assert_allclose(u, RotorLimits().upper(PLATFORM), rtol=1e-12, atol=0)


def test_box_allocator_rejects_eight_rotors():
    with pytest.raises(ValueError, match="n_rotors must be 6"):
        BoxAllocator(Platform(n_rotors=8), RotorLimits())


# ---------------------------------------------------------------------- rotor limits
def test_u_max_from_thrust_to_weight_is_tw_times_hover():
    # paper platform: sum v_i . e3 = 6 cos(alpha) cos(beta), so u_max = TW u_hover
    u_hover = np.linalg.solve(allocation_matrix(PLATFORM), PLATFORM.hover_wrench)[0]
    assert RotorLimits(thrust_to_weight=2.5).upper(PLATFORM) == pytest.approx(
        2.5 * u_hover, rel=1e-12)


def test_u_max_total_thrust_along_body_z_is_tw_weight():
    F = allocation_matrix(PLATFORM)
    u_max = RotorLimits(thrust_to_weight=3.0).upper(PLATFORM)
    thrust = F[2] @ np.full(6, u_max)
    assert thrust == pytest.approx(3.0 * PLATFORM.mass * PLATFORM.gravity, rel=1e-12)


def test_reversible_bounds_are_symmetric():
    lo, hi = RotorLimits(reversible=True, u_max=4e4).bounds(PLATFORM)
    np.testing.assert_array_equal(np.concatenate([lo, hi]), [-4e4] * 6 + [4e4] * 6)


# -------------------------------------------------------------------- rotor dynamics
def test_rotor_constants_reject_zero_time_constant():
    with pytest.raises(ValueError, match="time_constant must be positive"):
        rotor_constants(0.0, TS)


def test_step_response_is_one_minus_exp():
    tau = 0.03
    phi, m1, m2, ratio = rotor_constants(tau, TS)
    omega, nxt, mean = np.zeros(1), np.empty(1), np.empty(1)
    samples = []
    for _ in range(3000):
        rotor_step(omega, np.ones(1), phi, m1, m2, ratio, nxt, mean)
        omega[:] = nxt
        samples.append(omega[0])
    t = TS * np.arange(1, 3001)
    np.testing.assert_allclose(samples, 1.0 - np.exp(-t / tau), rtol=0, atol=1e-12)


def _mean_by_quadrature(w0, u_cmd, tau, ts):
    c = math.copysign(math.sqrt(abs(u_cmd)), u_cmd)

    def u(t):
        om = c + (w0 - c) * math.exp(-t / tau)
        return om * abs(om)

    points = None
    if w0 * c < 0 and -c / (w0 - c) > math.exp(-ts / tau):
        points = [tau * math.log((w0 - c) / -c)]
    return quad(u, 0.0, ts, points=points, epsabs=0, epsrel=1e-13, limit=200)[0] / ts


@pytest.mark.parametrize("w0, u_cmd", [(300.0, 250.0 ** 2), (100.0, 400.0 ** 2),
                                       (-50.0, 200.0 ** 2), (120.0, -300.0 ** 2),
                                       (-10.0, 0.0), (0.0, -9.0e4), (-200.0, -150.0 ** 2)])
def test_step_mean_equals_quadrature(w0, u_cmd):
    # long step (Ts = tau) so the sign changes happen inside it; to 1e-11 relative
    tau, ts = 0.03, 0.03
    nxt, mean = np.empty(1), np.empty(1)
    rotor_step(np.array([w0]), np.array([u_cmd]), *rotor_constants(tau, ts), nxt, mean)
    expected = _mean_by_quadrature(w0, u_cmd, tau, ts)
    assert mean[0] == pytest.approx(expected, rel=1e-11, abs=1e-9)


def test_modelled_feedback_equals_true_rotor_when_tau_is_nominal():
    rng = np.random.default_rng(3)
    tau = RotorDynamics().time_constant
    consts_true = rotor_constants(tau, TS)
    consts_model = rotor_constants(RotorDynamics().model_time_constant, TS)
    omega = np.full(6, 300.0)
    model = omega.copy()
    nxt, mean, model_nxt, model_mean = (np.empty(6) for _ in range(4))
    for _ in range(500):
        u_cmd = rng.uniform(-1e4, 1.2e5, size=6)
        rotor_step(omega, u_cmd, *consts_true, nxt, mean)
        rotor_model_step(model, u_cmd, *consts_model, model_nxt, model_mean)
        np.testing.assert_array_equal(model_mean, mean)
        omega[:], model[:] = nxt, model_nxt
    np.testing.assert_array_equal(model, omega)


def test_speed_and_input_are_inverse():
    u = np.array([-4.0e4, -1.0, 0.0, 2.5e-3, 9.0e4, 1.234e5])
    omega, back = np.empty(6), np.empty(6)
    rotor_speed(u, omega)
    rotor_input(omega, back)
    np.testing.assert_allclose(back, u, rtol=1e-15, atol=0)


def test_rotor_block_holds_a_steady_command():
    # omega_k = sqrt(u_cmd): next state unchanged, mean input = command to rounding
    u_cmd = np.full(6, 4.0e4)
    sys = rotors(RotorDynamics(), 6, TS)
    x = np.full(6, 200.0)
    y = sys.output(0.0, x, u_cmd)
    np.testing.assert_allclose(np.concatenate([sys.dynamics(0.0, x, u_cmd), y]),
                               np.concatenate([x, u_cmd, u_cmd]), rtol=1e-15, atol=0)


def test_in_box_is_true_inside_false_beyond_either_bound():
    lower, upper = np.zeros(6), np.ones(6)
    inside = np.full(6, 0.5)
    below, above = inside.copy(), inside.copy()
    below[2], above[4] = -1e-300, 1.0 + 1e-15
    assert in_box(inside, lower, upper) and in_box(upper.copy(), lower, upper)
    assert not in_box(below, lower, upper) and not in_box(above, lower, upper)


def test_in_box_counts_a_nan_as_inside_like_the_allocations_bound_tests():
    """No bound test of the active-set solve fires on a NaN, so nothing is clipped."""
    u = np.full(6, 0.5)
    u[0] = math.nan
    assert in_box(u, np.zeros(6), np.ones(6))


def test_box_solve_from_the_unconstrained_input_is_box_allocate_bit_for_bit():
    """``box_allocate`` = ``F^-1 w``, ``in_box``, ``box_solve``: the lane blocks call the
    last two apart, on the lanes outside the box."""
    solver = BoxAllocator(PLATFORM, RotorLimits())
    checked = 0
    for w in _wrenches(11, 200):
        u_whole, u_parts = np.empty(6), np.empty(6)
        n_whole = solver.allocate(w, u_whole)
        matvec(solver.F_inv, w, u_parts)
        if in_box(u_parts, solver.lower, solver.upper):
            continue
        n_parts = box_solve(solver.A, solver.weights, solver.lower, solver.upper, w, u_parts,
                            np.zeros((BOX_WORK_ROWS, 6)), np.zeros(12, np.int64))
        np.testing.assert_array_equal(u_parts, u_whole)  # atol = rtol = 0
        assert n_parts == n_whole
        checked += 1
    assert checked > 50


# ------------------------------------------------------------ the warm-started solve
def _turning_wrenches(n: int) -> np.ndarray:
    """A demand beyond the box turning slowly, as a control loop's does step to step."""
    t = np.linspace(0.0, 2.0 * math.pi, n)[:, None]
    dw = np.hstack([40.0 * np.cos(t), 40.0 * np.sin(t), 10.0 * np.sin(2 * t),
                    0.6 * np.sin(t), 0.6 * np.cos(3 * t), 0.2 * np.sin(t)])
    return PLATFORM.hover_wrench + dw


def _cold_and_warm(solver, wrenches, patterns=None):
    """Per wrench outside the box: the cold solution, the warm one, the warm iterations.
    The warm solve starts from the last one's pattern, or from ``patterns[k]``."""
    pattern = np.zeros(6)
    rows = []
    for k, w in enumerate(wrenches):
        cold, warm = np.empty(6), np.empty(6)
        matvec(solver.F_inv, w, warm)
        if in_box(warm, solver.lower, solver.upper):
            continue
        solver.allocate(w, cold)
        if patterns is not None:
            pattern[:] = patterns[k]
        n = warm_box_solve(solver.A, solver.weights, solver.lower, solver.upper, w, warm,
                           np.zeros((BOX_WORK_ROWS, 6)), np.zeros(12, np.int64), pattern)
        rows.append((cold, warm, n))
    return rows


@pytest.mark.parametrize("limits", list(LIMITS))
def test_a_warm_solve_along_a_turning_demand_is_the_cold_solve_bit_for_bit(limits):
    rows = _cold_and_warm(BoxAllocator(PLATFORM, LIMITS[limits]), _turning_wrenches(3000))
    assert len(rows) > 1000 and all(np.array_equal(c, w) for c, w, _ in rows)


def test_along_a_turning_demand_most_warm_solves_end_after_one_least_squares():
    rows = _cold_and_warm(BoxAllocator(PLATFORM, RotorLimits()), _turning_wrenches(3000))
    assert np.mean([n == 1 for _, _, n in rows]) > 0.9


@pytest.mark.parametrize("limits", list(LIMITS))
def test_a_warm_solve_from_any_pattern_is_the_cold_solve_bit_for_bit(limits):
    # the solution is a function of the bound rotors it ends with, and the optimum has one
    rng = np.random.default_rng(5)
    patterns = rng.integers(-1, 2, size=(N_WRENCHES, 6)).astype(float)
    rows = _cold_and_warm(BoxAllocator(PLATFORM, LIMITS[limits]), _wrenches(13, N_WRENCHES),
                          patterns)
    assert len(rows) > 500 and all(np.array_equal(c, w) for c, w, _ in rows)


def test_a_warm_solve_leaves_the_pattern_of_its_solution():
    solver = BoxAllocator(PLATFORM, RotorLimits())
    w = PLATFORM.hover_wrench + np.array([60.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    u, pattern = np.empty(6), np.zeros(6)
    matvec(solver.F_inv, w, u)
    warm_box_solve(solver.A, solver.weights, solver.lower, solver.upper, w, u,
                   np.zeros((BOX_WORK_ROWS, 6)), np.zeros(12, np.int64), pattern)
    at_lower, at_upper = u <= solver.lower, u >= solver.upper
    assert np.array_equal(pattern, at_upper.astype(float) - at_lower.astype(float))


def test_a_warm_solve_in_the_degenerate_zone_is_the_cold_solve_bit_for_bit():
    # a step of a realistic combined-stress run: rotor 1 ends 9e-5 above its lower bound,
    # where binding it at 0 passes the KKT test too; the warm start found that set
    w = np.array([-196.75644587057096, -220.16915484663025, -19.40700281330028,
                  -0.05792035719972935, 0.009740008985590534, -0.02543190957741484])
    solver = BoxAllocator(PLATFORM, RotorLimits())
    rows = _cold_and_warm(solver, [w], [np.array([0.0, 0.0, -1.0, 1.0, 0.0, 0.0])])
    assert np.array_equal(rows[0][0], rows[0][1])
