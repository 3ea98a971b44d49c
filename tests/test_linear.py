"""Tests of analysis.linear: hover equilibrium, linearised modes against the fast
engine's Jacobian, the stability boundary and the disturbance responses against
deterministic simulation."""

from __future__ import annotations

import io
import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from indindo.analysis import linear as lin  # noqa: E402
from indindo.blocks.parameters import DEFAULT_SETTINGS  # noqa: E402

HS = lin.hover_settings(DEFAULT_SETTINGS)
TS = HS.sample_time
CONTROLLERS = ("indi", "ndi_ndo")


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("dv", [0.0, 0.2, -0.2])
def test_hover_equilibrium_is_a_fixed_point(controller, dv):
    case = lin.hover_case(dv, dv)
    x = lin.hover_equilibrium(controller, HS, case)
    # one python-control update step; rounding of F F^-1 and RK4 only
    assert lin.equilibrium_residual(controller, HS, case, x) < 1e-12


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("dv", [0.0, 0.2])
def test_linearised_eigenvalues_match_fast_jacobian(controller, dv):
    case = lin.hover_case(dv, dv)
    m_ct = lin.modes(lin.linearize_loop(controller, HS, case).A, TS)
    m_fast = lin.modes(lin.fast_jacobian(controller, HS, case), TS)
    # the z = 0 modes form nilpotent blocks whose eigenvalues move like eps^(1/k) under
    # rounding, so they are compared by count; the others one by one
    assert m_ct.n_zero == m_fast.n_zero
    a, b = m_ct.s, m_fast.s
    za, zb = np.exp(a * TS), np.exp(b * TS)
    for u, v in ((za, zb), (zb, za)):
        dist = np.min(np.abs(u[:, None] - v[None, :]), axis=1)
        # the modes slower than 100 rad/s (outer loop, observer) match to 1e-7 in z, i.e.
        # 1e-3 rad/s in s: the accuracy of ct.linearize's forward differences (eps = 1e-7)
        slow = np.abs(np.log(u)) / TS < 100.0
        assert dist[slow].max() < 1e-7
        # the filter poles are repeated (Jordan blocks: acc and force filter share the
        # pole); a perturbation d splits them by ~ sqrt(d), hence 1e-4 for those
        assert dist.max() < 1e-4


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_linearised_matrix_matches_fast_jacobian(controller):
    case = lin.hover_case()
    A_ct = lin.linearize_loop(controller, HS, case).A
    A_fast = lin.fast_jacobian(controller, HS, case)
    # forward (ct) vs central differences, eps = 1e-7: truncation ~ eps |f''|
    np.testing.assert_allclose(A_ct, A_fast, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_slowest_mode_is_the_outer_attitude_loop(controller):
    # s^2 + K_Omega s + K_R = 0 on the roll axis: s = (-14 + sqrt(14^2 - 4 * 3.2)) / 2
    expected = (-14.0 + math.sqrt(14.0 ** 2 - 4 * 3.2)) / 2
    m = lin.modes(lin.linearize_loop(controller, HS, lin.hover_case()).A, TS)
    assert m.s[0].real == pytest.approx(expected, rel=1e-3)
    assert m.s[0].imag == pytest.approx(0.0, abs=1e-9)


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


# ------------------------------------------------------------ output
@pytest.fixture(scope="module")
def small_summary():
    return lin.summary(DEFAULT_SETTINGS, grid=3, simulate=False, boundary_tol=1e-4)


def test_every_number_in_the_section_is_computed(small_summary, printed_numbers,
                                                  summary_values):
    s = small_summary
    text = lin.section_text(s)
    allowed = {lin._fmt(v) for v in summary_values(s)}
    allowed |= {lin._fmt(100 * v) for v in summary_values(s)}  # percentages
    r = s["disturbance_response"]
    for kind in ("force", "torque"):  # the two ratios quoted in the text
        allowed.add(lin._fmt(r["ndi_ndo_dm+0.0"][f"{kind}_x_gain_at_1_rad_s"]
                             / r["indi_dm+0.0"][f"{kind}_x_gain_at_1_rad_s"]))
    allowed |= {"1", "2"}  # the trajectory frequencies named in column headers
    for tok in printed_numbers(text):
        assert tok in allowed, f"number {tok!r} in the section is not from the summary"


def test_figures_render(small_summary):
    for fig in (lin.stability_map_figure(small_summary), lin.disturbance_figure(DEFAULT_SETTINGS)):
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        assert buf.tell() > 1000


def test_write_section(tmp_path, small_summary):
    path = lin.write_section(tmp_path, small_summary)
    assert path == tmp_path / "linear.md"
    assert path.read_text().startswith("## Closed-loop linearisation")
