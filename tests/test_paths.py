"""Reference paths, start options and the feasibility scaling (blocks.paths)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from indindo.blocks import paths
from indindo.blocks.allocation import allocation_matrix
from indindo.blocks.parameters import CASES, Lissajous, ModelOptions, Platform
from indindo.blocks.plant import rigid_body_derivative
from indindo.blocks.reference import REFERENCE_OUTPUTS, lissajous, reference_arrays
from indindo.blocks.signals import signals
from indindo.blocks.vehicle import RotorLimits

TS = 1e-4
TIMES = [0.0, 0.37, 1.0, 2.5, 4.2, 9.9999]
PLATFORM = Platform()
LIMITS = RotorLimits()
OFF = paths.REFERENCE_OFFSETS
P, V, A = (slice(OFF[k], OFF[k] + 3) for k in ("p_r", "v_r", "a_r"))


def _paper(t):
    out = np.empty(24)
    lissajous(t, *reference_arrays(Lissajous()), out)
    return out


def _central(path, t, part, h=1e-5, ramp=None):
    """Central difference of the slice ``part`` of the output at t."""
    return (paths.evaluate(path, t + h, ramp)[part] - paths.evaluate(path, t - h, ramp)[part]) \
        / (2 * h)


# ----------------------------------------------------------------------- layout
def test_reference_layout_names_the_reference_outputs():
    assert signals(*paths.REFERENCE_LAYOUT) == REFERENCE_OUTPUTS


# ------------------------------------------------------------- scaled Lissajous
@pytest.mark.parametrize("t", TIMES)
def test_unit_speed_factor_is_the_paper_lissajous_bit_for_bit(t):
    np.testing.assert_array_equal(paths.evaluate(paths.ScaledLissajous(), t), _paper(t))


@pytest.mark.parametrize("t", TIMES)
def test_scaled_position_is_the_lissajous_at_scaled_time(t):
    k = 1.7
    # L(k t) against a_x (k t) evaluated as (k a_x) t: rounding of a few ulp
    np.testing.assert_allclose(paths.evaluate(paths.ScaledLissajous(speed_factor=k), t)[P],
                               _paper(k * t)[P], rtol=0, atol=1e-14)


@pytest.mark.parametrize("t", TIMES)
def test_scaled_velocity_is_k_times_the_lissajous_velocity(t):
    k = 1.7
    np.testing.assert_allclose(paths.evaluate(paths.ScaledLissajous(speed_factor=k), t)[V],
                               k * _paper(k * t)[V], rtol=0, atol=1e-13)


@pytest.mark.parametrize("t", TIMES)
def test_scaled_acceleration_is_k_squared_times_the_lissajous_acceleration(t):
    k = 1.7
    np.testing.assert_allclose(paths.evaluate(paths.ScaledLissajous(speed_factor=k), t)[A],
                               k * k * _paper(k * t)[A], rtol=0, atol=1e-13)


def test_scaled_lissajous_period_is_two_pi_over_k():
    # a_x = 1, a_y = 2: common frequency 1 rad/s
    assert paths.ScaledLissajous(speed_factor=0.5).period == pytest.approx(4 * math.pi,
                                                                            rel=1e-15)


def test_lissajous_without_rational_frequency_ratio_has_no_period():
    path = paths.ScaledLissajous(shape=Lissajous(frequency_y=math.sqrt(2)))
    with pytest.raises(ValueError, match="no period"):
        path.period


def test_speed_factor_must_be_positive():
    with pytest.raises(ValueError, match=r"^ScaledLissajous\.speed_factor must be positive, "
                                         r"got 0\.0$"):
        paths.ScaledLissajous(speed_factor=0.0)


# --------------------------------------------------------------------------- hover
def test_hover_holds_the_point_at_level_attitude():
    expected = np.zeros(24)
    expected[P] = (0.3, -0.2, 1.1)
    expected[OFF["R_r"]:OFF["R_r"] + 9] = np.eye(3).ravel()
    np.testing.assert_array_equal(paths.evaluate(paths.Hover((0.3, -0.2, 1.1)), 3.3), expected)


def test_wrench_steps_add_up_from_their_times():
    steps = paths.WrenchSteps(((1.0, (1, 0, 0, 0, 0, 0)), (2.0, (0.5, 0, 0, 0, 0, 0.1))))
    out = np.empty(6)
    got = []
    for t in (0.5, 1.0, 1.5, 2.0, 7.0):
        paths.wrench_steps(t, steps.pack(), out)
        got.append(out.copy())
    expected = [[0] * 6, [1, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0], [1.5, 0, 0, 0, 0, 0.1],
                [1.5, 0, 0, 0, 0, 0.1]]
    np.testing.assert_array_equal(got, expected)


def test_wrench_steps_reject_times_out_of_order():
    with pytest.raises(ValueError, match=r"^WrenchSteps\.steps\[1\] time must not be earlier"):
        paths.WrenchSteps(((2.0, (0,) * 6), (1.0, (0,) * 6)))


def test_external_wrench_block_outputs_the_profile():
    steps = paths.WrenchSteps()
    y = paths.external_wrench(steps, TS).output(6.0, np.zeros(0), np.zeros(0))
    np.testing.assert_array_equal(y, [1.0, 0, 0, 0, 0, 0.02])


# --------------------------------------------------------------- minimum-jerk steps
STEPS = paths.MinJerkSteps(waypoints=((0, 0, 1), (2, -1, 1.5), (2, 1, 1)), dwell_time=0.4,
                           move_time=1.2)
LEG = STEPS.dwell_time + STEPS.move_time
DELTA = np.array([0.0, 2.0, 0.5])   # waypoint 2 - waypoint 1


def test_min_jerk_move_starts_at_rest_on_its_waypoint():
    out = paths.evaluate(STEPS, LEG + STEPS.dwell_time)   # start of the second move
    np.testing.assert_array_equal(out[:9], [2, -1, 1.5, 0, 0, 0, 0, 0, 0])


def test_min_jerk_move_ends_at_rest_on_the_next_waypoint():
    out = paths.evaluate(STEPS, 2 * LEG)   # end of the second move: s = 1
    np.testing.assert_allclose(out[:9], [2, 1, 1, 0, 0, 0, 0, 0, 0], rtol=0, atol=1e-15)


def test_min_jerk_peak_speed_is_15_8_distance_over_move_time():
    out = paths.evaluate(STEPS, LEG + STEPS.dwell_time + STEPS.move_time / 2)
    assert np.linalg.norm(out[V]) == pytest.approx(
        15 / 8 * np.linalg.norm(DELTA) / STEPS.move_time, rel=1e-14)


def test_min_jerk_speed_never_exceeds_the_peak_of_the_longest_move():
    longest = np.linalg.norm(np.diff(np.array(STEPS.waypoints), axis=0), axis=1).max()
    ref = paths.sample_path(STEPS, np.linspace(0, STEPS.period, 20001))
    assert np.linalg.norm(ref[:, V], axis=1).max() <= \
        15 / 8 * longest / STEPS.move_time * (1 + 1e-14)


def test_min_jerk_peak_acceleration_is_10_over_sqrt3_distance_over_move_time_squared():
    # sigma'' peaks at s = 1/2 - sqrt(3)/6 with the value 10 / sqrt(3)
    s = 0.5 - math.sqrt(3) / 6
    out = paths.evaluate(STEPS, LEG + STEPS.dwell_time + s * STEPS.move_time)
    assert np.linalg.norm(out[A]) == pytest.approx(
        10 / math.sqrt(3) * np.linalg.norm(DELTA) / STEPS.move_time ** 2, rel=1e-12)


@pytest.mark.parametrize("t", [0.5, 0.9, 1.3, 2.3, 3.0])
def test_min_jerk_velocity_is_the_derivative_of_position(t):
    # h = 1e-5: truncation h^2 |p'''| / 6 < 1e-9 (|p'''| <= 60 |d| / T_m^3 ~ 80)
    np.testing.assert_allclose(paths.evaluate(STEPS, t)[V], _central(STEPS, t, P),
                               rtol=0, atol=1e-8)


@pytest.mark.parametrize("t", [0.5, 0.9, 1.3, 2.3, 3.0])
def test_min_jerk_acceleration_is_the_derivative_of_velocity(t):
    # truncation h^2 |p''''| / 6 < 1e-8 (|p''''| <= 360 |d| / T_m^4 ~ 400)
    np.testing.assert_allclose(paths.evaluate(STEPS, t)[A], _central(STEPS, t, V),
                               rtol=0, atol=1e-7)


def test_min_jerk_holds_the_last_waypoint_after_the_last_move():
    np.testing.assert_array_equal(paths.evaluate(STEPS, 100.0)[P], [2, 1, 1])


def test_min_jerk_scaled_divides_the_times():
    fast = STEPS.scaled(2.0)
    assert (fast.dwell_time, fast.move_time) == (0.2, 0.6)


# ------------------------------------------------------------------------ figure-8
EIGHT = paths.FigureEight(half_length=1.2, half_width=0.4, peak_speed=1.5, altitude=1.0,
                          center=(0.5, -0.5))


def test_figure8_sampled_peak_speed_is_the_requested_one():
    ref = paths.sample_path(EIGHT, np.linspace(0.0, EIGHT.period, 100001))
    assert np.linalg.norm(ref[:, V], axis=1).max() == pytest.approx(1.5, rel=1e-9)


def test_figure8_frequency_closed_form():
    assert EIGHT.frequency == pytest.approx(1.5 / math.sqrt(1.2 ** 2 + 4 * 0.4 ** 2), rel=1e-15)


@pytest.mark.parametrize("t", TIMES)
def test_figure8_velocity_is_the_derivative_of_position(t):
    np.testing.assert_allclose(paths.evaluate(EIGHT, t)[V], _central(EIGHT, t, P),
                               rtol=0, atol=1e-9)


@pytest.mark.parametrize("t", TIMES)
def test_figure8_acceleration_is_the_derivative_of_velocity(t):
    np.testing.assert_allclose(paths.evaluate(EIGHT, t)[A], _central(EIGHT, t, V),
                               rtol=0, atol=1e-9)


def test_figure8_stays_in_its_box_at_its_altitude():
    ref = paths.sample_path(EIGHT, np.linspace(0.0, EIGHT.period, 10001))
    bound = np.array([1.2, 0.4]) * (1 + 1e-15)
    assert np.all(np.abs(ref[:, 0:2] - (0.5, -0.5)) <= bound) and np.all(ref[:, 2] == 1.0)


# ------------------------------------------------------------------------- ramp-in
RAMP = paths.RampIn(start_position=(1.0, 0.2, 0.1), ramp_time=2.0)
LISS = paths.ScaledLissajous()


def test_ramp_starts_at_rest_on_the_start_point():
    out = paths.evaluate(LISS, 0.0, RAMP)
    np.testing.assert_array_equal(out[:9], [1.0, 0.2, 0.1, 0, 0, 0, 0, 0, 0])


@pytest.mark.parametrize("t", [2.0, 2.5, 7.0])
def test_ramp_is_the_path_bit_for_bit_from_the_ramp_time_on(t):
    np.testing.assert_array_equal(paths.evaluate(LISS, t, RAMP), paths.evaluate(LISS, t))


def test_ramp_is_continuous_in_acceleration_at_the_ramp_time():
    # just below T_r, delta = 1 - t / T_r: |a_ramp - a_path| <= 60 delta |d| / T_r^2 + ...
    # ~ 3e-8 for delta = 1e-9, |d| ~ 2 m
    t = 2.0 * (1 - 1e-9)
    np.testing.assert_allclose(paths.evaluate(LISS, t, RAMP)[:9], paths.evaluate(LISS, t)[:9],
                               rtol=0, atol=1e-7)


@pytest.mark.parametrize("t", [0.3, 1.0, 1.7, 1.99])
def test_ramp_velocity_is_the_derivative_of_position(t):
    np.testing.assert_allclose(paths.evaluate(LISS, t, RAMP)[V], _central(LISS, t, P, ramp=RAMP),
                               rtol=0, atol=1e-8)


@pytest.mark.parametrize("t", [0.3, 1.0, 1.7, 1.99])
def test_ramp_acceleration_is_the_derivative_of_velocity(t):
    np.testing.assert_allclose(paths.evaluate(LISS, t, RAMP)[A], _central(LISS, t, V, ramp=RAMP),
                               rtol=0, atol=1e-8)


def test_ramp_blend_is_the_quintic_at_half_time():
    # sigma(1/2) = 1/2: p = (p0 + p_path) / 2
    out = paths.evaluate(LISS, 1.0, RAMP)
    np.testing.assert_allclose(out[P], 0.5 * (np.array([1.0, 0.2, 0.1]) + _paper(1.0)[P]),
                               rtol=0, atol=1e-15)


# --------------------------------------------------------------------- start on path
def test_start_on_path_takes_position_velocity_and_attitude_at_zero():
    start = paths.start_on_path(EIGHT)
    w = EIGHT.frequency
    np.testing.assert_allclose(start.state(), np.concatenate(
        [[0.5, -0.5, 1.0], [1.2 * w, 2 * 0.4 * w, 0.0], np.eye(3).ravel(), np.zeros(3)]),
        rtol=0, atol=1e-15)


def test_path_reference_block_outputs_the_ramped_path():
    block = paths.path_reference(EIGHT, TS, ramp=RAMP)
    np.testing.assert_array_equal(block.output(0.7, np.zeros(0), np.zeros(0)),
                                  paths.evaluate(EIGHT, 0.7, RAMP))


def test_kernel_of_rejects_a_lissajous_dataclass():
    with pytest.raises(ValueError, match="^path must be one of"):
        paths.kernel_of(Lissajous())


# ----------------------------------------------------------------------- feasibility
WINDY = paths.FlightConditions(mass=1.05, wind_mean=(0.5, -0.3, 0.1), drag=1.0,
                               center_of_pressure=(0.01, -0.02, 0.03))


def test_demanded_wrench_makes_the_plant_fly_the_reference():
    # S3's plant at (p_r, v_r, R = I, Omega = 0) under F u: v_dot = a_r and Omega_dot = 0
    F = allocation_matrix(PLATFORM)
    times, u = paths.demanded_inputs(EIGHT, PLATFORM, WINDY, n_samples=33)
    ref = paths.sample_path(EIGHT, times)
    J = np.diag([1.49e-3, 1.71e-3, 2.77e-3])
    worst = 0.0
    for k in range(times.size):
        x = np.concatenate([ref[k, P], ref[k, V], np.eye(3).ravel(), np.zeros(3)])
        w, dx = F @ u[k], np.empty(18)
        rigid_body_derivative(x, w[:3], w[3:], np.array(WINDY.wind_mean), np.zeros(6),
                              WINDY.mass, J, np.linalg.inv(J), WINDY.drag,
                              np.array(WINDY.center_of_pressure), WINDY.gravity, dx)
        worst = max(worst, np.abs(dx[3:6] - ref[k, A]).max(), np.abs(dx[15:18]).max())
    assert worst <= 1e-12


def test_demanded_inputs_include_the_external_wrench_steps():
    steps = paths.WrenchSteps(((1.0, (0.5, 0, 0, 0, 0, 0.01)),))
    cond = replace(WINDY, external=steps)
    times, u = paths.demanded_inputs(paths.Hover(), PLATFORM, cond)
    F = allocation_matrix(PLATFORM)
    d_F = 1.0 * np.array([0.5, -0.3, 0.1])   # -d (0 - v_wind)
    w = np.concatenate([1.05 * 9.81 * np.array([0, 0, 1.0]) - d_F - [0.5, 0, 0],
                        -np.cross([0.01, -0.02, 0.03], d_F) - [0, 0, 0.01]])
    np.testing.assert_allclose(u[times == 1.0][0], np.linalg.solve(F, w), rtol=1e-12)


def test_hover_speed_factor_is_unbounded():
    assert paths.largest_speed_factor(paths.Hover(), PLATFORM, LIMITS, WINDY) == math.inf


def test_infeasible_hover_names_the_wind_and_the_fraction():
    cond = paths.FlightConditions.from_case(PLATFORM, CASES["extreme_wind"])
    with pytest.raises(ValueError, match=r"^largest_speed_factor: even hovering is infeasible "
                                         r"in the mean wind \(14\.0, 9\.0, 3\.0\) m/s with drag "
                                         r"3\.0 N s/m at fraction 0\.7 of u_max$"):
        paths.largest_speed_factor(LISS, PLATFORM, LIMITS, cond)


def test_speed_factor_of_a_one_axis_lissajous_closed_form():
    # x = A sin(a k t), no wind: u = u_hover - m A a^2 k^2 sin(a k t) G, G = F^-1[:, 0];
    # max u_i = u_h,i + m A a^2 k^2 |G_i| <= f u_max and min u_i >= 0 give k*. The 4096
    # intervals of a period (a multiple of 4) sample sin at +-1 exactly.
    shape = Lissajous(amplitude_x=0.8, amplitude_y=0.0, frequency_x=1.3, frequency_y=2.6,
                      phase_x=0.0)
    path = paths.ScaledLissajous(shape=shape)
    cond = paths.FlightConditions(mass=PLATFORM.mass)
    F_inv = np.linalg.inv(allocation_matrix(PLATFORM))
    u_h = F_inv @ PLATFORM.hover_wrench
    G = np.abs(F_inv[:, 0]) * PLATFORM.mass * 0.8 * 1.3 ** 2
    room = np.minimum(0.7 * LIMITS.upper(PLATFORM) - u_h, u_h - 0.0)
    expected = math.sqrt(np.min(room / G))
    got = paths.largest_speed_factor(path, PLATFORM, LIMITS, cond, tolerance=1e-12)
    assert got == pytest.approx(expected, rel=1e-10)


def test_largest_speed_factor_is_the_feasibility_boundary():
    cond = paths.FlightConditions.from_case(PLATFORM, CASES["light_model"])
    k = paths.largest_speed_factor(EIGHT, PLATFORM, LIMITS, cond, tolerance=1e-9)
    feasible = [paths.is_feasible(EIGHT.scaled(f), PLATFORM, LIMITS, cond)
                for f in (k, k * (1 + 1e-8))]
    assert feasible == [True, False]


def test_flight_conditions_from_case_take_the_true_mass_and_the_mean_wind():
    cond = paths.FlightConditions.from_case(PLATFORM, CASES["heavy_model"], ModelOptions())
    assert (cond.mass, cond.wind_mean, cond.drag) == (0.935 * 1.2, (0.5, 0.3, 0.1), 2.0)


def test_fraction_must_lie_in_the_unit_interval():
    with pytest.raises(ValueError, match=r"^largest_speed_factor\.fraction must be in \(0, 1\], "
                                         r"got 1\.5$"):
        paths.largest_speed_factor(LISS, PLATFORM, LIMITS, WINDY, fraction=1.5)
