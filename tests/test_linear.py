"""Tests of analysis.linear: hover equilibrium, linearised modes against the fast
engine's Jacobian, the stability boundary and the disturbance responses against
deterministic simulation."""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from indindo.analysis import linear as lin  # noqa: E402
from indindo.blocks.parameters import DEFAULT_SETTINGS  # noqa: E402
from indindo.diagrams import fast, registry  # noqa: E402
from indindo.diagrams.loops import make_loop  # noqa: E402


HS = lin.hover_settings(DEFAULT_SETTINGS)


TS = HS.sample_time


CONTROLLERS = ("indi", "ndi_ndo")


LAWS = registry.keys()


@pytest.mark.parametrize("controller", LAWS)
@pytest.mark.parametrize("dv", [0.0, 0.2, -0.2])
def test_hover_equilibrium_is_a_fixed_point(controller, dv):
    case = lin.hover_case(dv, dv)
    x = lin.hover_equilibrium(controller, HS, case)
    # one python-control update step; rounding of F F^-1 and RK4 only
    assert lin.equilibrium_residual(controller, HS, case, x) < 1e-12


@pytest.fixture(scope="module")
def mode_pairs():
    """(ct.linearize modes, fast-Jacobian modes) of every law, nominal and +20 %."""
    out = {}
    for c in LAWS:
        for dv in (0.0, 0.2):
            case = lin.hover_case(dv, dv)
            x = lin.hover_equilibrium(c, HS, case)
            out[c, dv] = (lin.modes(lin.linearize_loop(c, HS, case, x=x).A, TS),
                          lin.modes(lin.fast_jacobian(c, HS, case, x), TS))
    return out


@pytest.mark.parametrize("controller", LAWS)
@pytest.mark.parametrize("dv", [0.0, 0.2])
def test_linearised_zero_modes_match_fast_jacobian_by_count(mode_pairs, controller, dv):
    # the z = 0 modes form nilpotent blocks whose eigenvalues move like eps^(1/k) under
    # rounding, so they are compared by count
    m_ct, m_fast = mode_pairs[controller, dv]
    assert m_ct.n_zero == m_fast.n_zero


@pytest.mark.parametrize("controller", LAWS)
@pytest.mark.parametrize("dv", [0.0, 0.2])
def test_linearised_slow_modes_match_fast_jacobian(mode_pairs, controller, dv):
    # the modes slower than 100 rad/s (outer loop, observers) match to 1e-7 in z, i.e.
    # 1e-3 rad/s in s: the accuracy of ct.linearize's forward differences (eps = 1e-7);
    # repeated poles (the ESO's triple one) by their cluster mean, both ways
    m_ct, m_fast = mode_pairs[controller, dv]
    assert max(lin.mode_difference(m_ct, m_fast, limit_rad_s=100.0),
               lin.mode_difference(m_fast, m_ct, limit_rad_s=100.0)) < 1e-7


@pytest.mark.parametrize("controller", LAWS)
@pytest.mark.parametrize("dv", [0.0, 0.2])
def test_linearised_modes_match_fast_jacobian_one_by_one(mode_pairs, controller, dv):
    # every non-zero mode within 1e-4 in z: a perturbation d splits a k-fold pole (filters
    # sharing a pole, the ESO's triple pole) by ~ d^(1/k)
    m_ct, m_fast = mode_pairs[controller, dv]
    za, zb = np.exp(m_ct.s * TS), np.exp(m_fast.s * TS)
    for u, v in ((za, zb), (zb, za)):
        assert np.min(np.abs(u[:, None] - v[None, :]), axis=1).max() < 1e-4


def test_mode_difference_compares_a_split_triple_pole_by_its_mean():
    p, d = math.exp(-30.0 * TS), 1e-15
    A = np.diag([p] * 3) + np.diag([1.0, 1.0], 1)  # a Jordan block
    B = A.copy()
    B[2, 0] = d  # splits the pole by d^(1/3) = 1e-5, keeps the trace
    a, b = lin.modes(A, TS), lin.modes(B, TS)
    assert np.abs(np.exp(b.s * TS) - p).max() > 1e-6  # split, one by one
    assert lin.mode_difference(a, b) < 1e-12           # but not in the mean


def test_mode_difference_sees_a_moved_pole():
    a = lin.modes(np.diag([0.99, 0.5]), TS)
    b = lin.modes(np.diag([0.99 + 2e-7, 0.5]), TS)
    assert lin.mode_difference(a, b) == pytest.approx(2e-7, rel=1e-6)


@pytest.mark.parametrize("controller", LAWS)
def test_linearised_matrix_matches_fast_jacobian(controller):
    case = lin.hover_case()
    A_ct = lin.linearize_loop(controller, HS, case).A
    A_fast = lin.fast_jacobian(controller, HS, case)
    # forward (ct) vs central differences, eps = 1e-7: truncation ~ eps |f''|
    np.testing.assert_allclose(A_ct, A_fast, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("controller", LAWS)
def test_slowest_mode_is_the_outer_attitude_loop(controller):
    # s^2 + K_Omega s + K_R = 0 on the roll axis: s = (-14 + sqrt(14^2 - 4 * 3.2)) / 2
    expected = (-14.0 + math.sqrt(14.0 ** 2 - 4 * 3.2)) / 2
    m = lin.modes(lin.linearize_loop(controller, HS, lin.hover_case()).A, TS)
    assert m.s[0].real == pytest.approx(expected, rel=1e-3)
    assert m.s[0].imag == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("dv", [0.2, -0.2])
def test_plain_ndi_hovers_off_the_reference_under_mass_mismatch(dv):
    # no observer: m_n (nu_z + g) = m g needs nu_z = dm g = -K_p,z e_p,z at rest
    x = lin.hover_equilibrium("ndi", HS, lin.hover_case(dv, dv))
    expected = -dv * HS.platform.gravity / HS.gains.position[2]
    # Newton on an affine map near rest: to rounding
    assert x[2] - HS.reference.altitude == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("controller", ["ndi_ndo", "ndi_mbo", "ndi_eso"])
def test_observers_settle_at_the_mass_error(controller):
    # nominal model m_n against the true m = 1.2 m_n: d_hat = (m_n - m) g e3, read off the
    # loop's recorded estimate at the equilibrium
    case = lin.hover_case(0.2, 0.2)
    x = lin.hover_equilibrium(controller, HS, case)
    loop = make_loop(controller, HS, case)
    y = loop.output(0.0, x, np.zeros(lin.N_EXO))
    d_hat = y[[list(loop.output_labels).index(f"d_hat[{i}]") for i in range(6)]]
    m_n, g = HS.platform.mass, HS.platform.gravity
    np.testing.assert_allclose(d_hat, [0, 0, -0.2 * m_n * g, 0, 0, 0], rtol=0, atol=1e-9)


def test_zero_modes_include_so3_and_held_inputs():
    m = lin.modes(lin.linearize_loop("ndi_ndo", HS, lin.hover_case()).A, TS)
    # 6 directions off SO(3) + 3 held wind + 6 held external wrench, at least
    assert m.n_zero >= 15
    assert m.n_zero + m.s.size == m.z.size


def test_continuous_equivalent_inverts_exp():
    A = np.diag([math.exp(-2.0 * TS), 0.0, math.exp(-30.0 * TS)])
    m = lin.modes(A, TS)
    np.testing.assert_allclose(m.s.real, [-2.0, -30.0], rtol=1e-9)
    assert m.n_zero == 1


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_stable_over_the_mismatch_range(controller):
    v = np.linspace(*lin.MISMATCH_RANGE, 3)
    rho = lin.stability_map(controller, HS, v, v)
    assert rho.max() < 1.0


@pytest.fixture(scope="module")
def boundaries():
    return {c: lin.stability_boundary(c, HS, "mass", tol=1e-5) for c in CONTROLLERS}


@pytest.mark.parametrize("controller,est", [("indi", "indi_force"), ("ndi_ndo", "ndo_force")])
def test_mass_boundary_near_discrete_closed_form(boundaries, controller, est):
    from indindo.analysis.frequency import estimator_poles
    closed = lin.discrete_boundary_closed_form(estimator_poles(HS)[est])
    # the outer loop moves the boundary by a few 1e-3 of the mass
    assert boundaries[controller] == pytest.approx(closed, abs=3e-3)


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_time_simulation_confirms_boundary(boundaries, controller):
    b = boundaries[controller]
    n = lin.CHECK_STEPS
    stable = lin.perturbation_growth(controller, HS, lin.hover_case(b + 0.1 * (1 + b)), n)
    unstable = lin.perturbation_growth(controller, HS, lin.hover_case(b - 0.1 * (1 + b)), n)
    assert stable < 1.0
    assert unstable > 10.0


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("omega", [1.0, 2.0])
def test_force_to_position_gain_matches_simulation(controller, omega):
    case = lin.hover_case()
    ch = lin.disturbance_channel(lin.linearize_loop(controller, HS, case), "force", 0)
    sim = lin.simulated_amplitude(controller, HS, case, "force", 0, omega, 1.0, settle_s=6.0)
    assert sim == pytest.approx(lin.gain_at(ch, omega), rel=0.10)


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_torque_to_attitude_gain_matches_simulation_with_mismatch(controller):
    # +20 % mass and inertia, 2 rad/s; 40 s settle: the roll mode decays at 0.23 rad/s
    case = lin.hover_case(0.2, 0.2)
    ch = lin.disturbance_channel(lin.linearize_loop(controller, HS, case), "torque", 0)
    sim = lin.simulated_amplitude(controller, HS, case, "torque", 0, 2.0, 1e-3, settle_s=40.0)
    assert sim == pytest.approx(lin.gain_at(ch, 2.0), rel=0.10)


def test_ndo_rejects_slow_force_disturbance_worse_than_indi():
    g = {c: lin.gain_at(lin.disturbance_channel(
        lin.linearize_loop(c, HS, lin.hover_case()), "force", 0), 1.0) for c in CONTROLLERS}
    # ~ omega / bandwidth: 2 pi f_c / lambda = 2 pi, reduced by the outer loop's phase
    assert g["ndi_ndo"] / g["indi"] > 3.0


# ------------------------------------------------------------ outer loop, bandwidths
def test_outer_loop_roots_hold_the_roll_root():
    # s^2 + K_Omega s + K_R on the roll axis (14, 3.2): the slowest root
    expected = (-14.0 + math.sqrt(14.0 ** 2 - 4 * 3.2)) / 2
    roots = lin.outer_loop_roots(HS)
    assert roots.size == 12 and roots[0].real == pytest.approx(expected, rel=1e-12)


def test_match_outer_loop_leaves_the_extra_mode():
    roots = lin.outer_loop_roots(HS)
    extra = -50.0
    A = np.diag(np.r_[np.exp(roots.real * TS), math.exp(extra * TS)])
    m = lin.match_outer_loop(lin.modes(A, TS), roots)
    # every root is a mode (to rounding of exp/log, 1e-9 rad/s); the extra one is left
    assert m["n_matched"] == 12 and m["max_difference_rad_s"] < 1e-9
    assert m["slowest_other_rad_s"] == pytest.approx(extra, rel=1e-9)


def test_match_outer_loop_counts_the_faster_roots():
    roots = lin.outer_loop_roots(HS)
    A = np.diag(np.r_[np.exp(roots.real * TS), math.exp(-30.0 * TS)])
    # of the 12 roots only -37.06 (s^2 + 38 s + 35) is faster than -30 rad/s
    assert lin.match_outer_loop(lin.modes(A, TS), roots)["n_outer_faster_than_other"] == 1


def test_estimator_bandwidths_are_2_pi_fc_and_lambda():
    bw = lin.estimator_bandwidths(HS)
    assert bw["indi_force"] == pytest.approx(2 * math.pi * HS.filters.translational_cutoff_hz,
                                             rel=1e-12)
    assert bw["ndo_torque"] == pytest.approx(HS.observer.torque_bandwidth, rel=1e-12)


# ------------------------------------------------------------ output
@pytest.fixture(scope="module")
def recorded_summary():
    calls = []
    s = lin.summary(DEFAULT_SETTINGS, grid=3, simulate=False, boundary_tol=1e-4,
                    progress=lambda done, total: calls.append((done, total)))
    return s, calls


@pytest.fixture(scope="module")
def small_summary(recorded_summary):
    return recorded_summary[0]


def test_summary_reports_progress_up_to_its_total(recorded_summary):
    _, calls = recorded_summary
    assert calls[-1][0] == calls[-1][1]


def test_summary_progress_never_goes_back(recorded_summary):
    done = [d for d, _ in recorded_summary[1]]
    assert done == sorted(done) and len(set(t for _, t in recorded_summary[1])) == 1


def test_summary_progress_counts_each_map_row(recorded_summary):
    # 3 linearisations per law + 2 x 3 map rows + 6 boundaries + the matched observer
    assert len(recorded_summary[1]) >= 3 * len(LAWS) + 2 * 3 + 6 + 1


def test_summary_covers_every_registered_law(small_summary):
    assert {k.split("_dm")[0] for k in small_summary["modes"]} == set(LAWS)


def test_summary_names_an_unknown_law():
    with pytest.raises(ValueError, match="unknown controller 'nope'"):
        lin.summary(DEFAULT_SETTINGS, grid=2, controllers=["nope"])


def test_summary_names_a_bad_grid():
    with pytest.raises(ValueError, match="grid must be an integer >= 2, got 1"):
        lin.summary(DEFAULT_SETTINGS, grid=1)


def test_matched_observer_closes_the_gap(small_summary):
    # lambda = 2 pi f_c makes the observer's estimate INDI's (frequency section)
    assert abs(small_summary["matched_observer"]["force"] - 1.0) < 1e-3


@pytest.mark.parametrize("controller", LAWS)
def test_fast_stepper_equals_fast_step(controller):
    # the packed step the Jacobians use is the fast engine's step, bitwise
    case = lin.hover_case(0.1, -0.1)
    rng = np.random.default_rng(1)
    x = lin.hover_equilibrium(controller, HS, case)
    x = x + 1e-3 * rng.normal(size=x.size)
    exo = 1e-2 * rng.normal(size=lin.N_EXO)
    np.testing.assert_array_equal(lin.fast_stepper(controller, HS, case)(x, exo),
                                  fast.fast_step(controller, HS, case, x, exo))


# ------------------------------------------------------------ inner-loop spectral radius
def test_full_spectral_radius_is_the_outer_loops_slowest_root_under_mismatch():
    # exp(s Ts) of the roll root of s^2 + 14 s + 3.2: no mismatch moves it (to 1e-9)
    slow = math.exp(lin.outer_loop_roots(HS)[0].real * TS)
    assert lin.spectral_radius("indi", HS, 0.3, -0.3) == pytest.approx(slow, abs=1e-9)


def test_inner_spectral_radius_of_plain_ndi_is_zero():
    # plain NDI has no estimator: every mode is an outer-loop root or a one-step mode
    assert lin.inner_spectral_radius("ndi", HS, 0.2, -0.2) == 0.0


def test_inner_spectral_radius_of_indi_at_nominal_is_its_translational_filter_pole():
    # the pole is repeated (the measurement's and the synchronised wrench's filters), so
    # the Jacobian's rounding splits it by its square root: within CLUSTER_RADIUS
    pole = math.exp(-2 * math.pi * HS.filters.translational_cutoff_hz * TS)
    assert lin.inner_spectral_radius("indi", HS, 0.0, 0.0) == pytest.approx(
        pole, abs=lin.CLUSTER_RADIUS)


def test_inner_spectral_radius_of_the_ndo_at_nominal_is_its_force_observer_pole():
    pole = math.exp(-HS.observer.force_bandwidth * TS)
    assert lin.inner_spectral_radius("ndi_ndo", HS, 0.0, 0.0) == pytest.approx(pole, rel=1e-9)


@pytest.mark.parametrize("controller, dm, dJ", [("indi", 0.5, -0.3), ("ndi_ndo", -0.4, 0.4),
                                                ("ndi_eso", 0.3, 0.3)])
def test_inner_spectral_radius_matches_an_independent_eig_computation(controller, dm, dJ):
    # scipy's eig of the Jacobian, the outer-loop roots removed in the z plane
    import scipy.linalg

    A = lin.fast_jacobian(controller, HS, lin.hover_case(dm, dJ))
    z = list(scipy.linalg.eig(A, right=False))
    for r in lin.outer_loop_roots(HS):
        z.pop(int(np.argmin(np.abs(np.asarray(z) - np.exp(r * TS)))))
    expected = float(np.max(np.abs(z)))
    assert lin.inner_spectral_radius(controller, HS, dm, dJ) == pytest.approx(expected,
                                                                              abs=1e-9)


def test_inner_stability_map_is_the_inner_radius_pointwise():
    dms, dJs = np.array([-0.3, 0.4]), np.array([0.0, 0.2])
    z = lin.stability_map("ndi_ndo", HS, dms, dJs, inner=True)
    assert z[1, 0] == lin.inner_spectral_radius("ndi_ndo", HS, -0.3, 0.2)


def test_summary_inner_radius_moves_with_mismatch(small_summary):
    # the full radius is pinned by the outer loop; the inner one is not
    sm = small_summary["stability_map"]
    assert sm["ndi_ndo_inner_spectral_radius_max"] - sm["ndi_ndo_inner_spectral_radius_min"] \
        > 1e-4
