"""Report figures (analysis.report.figures): each builds a Figure with Agg; the true disturbance."""

import dataclasses

import matplotlib
import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure

from indindo.analysis.report import figures as fg
from indindo.blocks.exogenous import exogenous_sequences
from indindo.blocks.ndo import ndo_residual
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, SENSOR_QUALITIES, WIND_MODELS
from indindo.diagrams import registry
from indindo.diagrams.fast import simulate_fast

matplotlib.use("Agg")
SETTINGS = dataclasses.replace(DEFAULT_SETTINGS, duration=0.05, steady_state_start=0.01)
NAMES = ("nominal", "light_model", "extreme_wind")


@pytest.fixture(scope="module")
def runs():
    out = {}
    for i, name in enumerate(NAMES):
        for ctrl in ("indi", "ndi_ndo"):
            out[(name, ctrl)] = simulate_fast(ctrl, CASES[name], SETTINGS, case_index=i,
                                              record_every=5)
    return out


@pytest.fixture(scope="module")
def ndi_runs():
    return {(name, "ndi"): simulate_fast("ndi", CASES[name], SETTINGS, case_index=i,
                                         record_every=5) for i, name in enumerate(NAMES)}


@pytest.fixture(scope="module")
def summary():
    rows = []
    for k, name in enumerate(NAMES):
        for j, ctrl in enumerate(("indi", "ndi_ndo")):
            row = {"case": name, "controller": ctrl, "n_reps": 1 if k == 0 else 3,
                   "n_diverged": 0, "rms_p": 0.15 + 0.01 * j, "rms_R": 0.01 * (k + j),
                   "rms_p_ss": 0.007, "rms_R_ss": 0.005 * (k + j), "energy": 900.0 * (k + 1),
                   "rms_dw": 10.0 ** (k * 7 - 14)}
            row.update({f"{m}_std": 0.0 if k == 0 else 0.001 for m in
                        ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", "rms_dw")})
            rows.append(row)
    return rows


#: every built-in law, and three of them
FIVE = ("indi", "ndi_ndo", "ndi", "ndi_mbo", "ndi_eso")
THREE = ("indi", "ndi_ndo", "ndi")


@pytest.fixture(scope="module")
def summary_five():
    """Summary rows of five laws; a law's value encodes (case k, law j) to be told apart."""
    rows = []
    for k, name in enumerate(NAMES):
        for j, ctrl in enumerate(FIVE):
            row = {"case": name, "controller": ctrl, "n_reps": 3, "n_diverged": 0}
            for m in ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy"):
                row[m], row[f"{m}_std"] = 1.0 + k + 0.1 * j, 0.01
            row["rms_dw_vs_indi"] = 0.0 if ctrl == "indi" else 10.0 ** (k - j)
            row["rms_dw_vs_indi_std"] = 0.0
            rows.append(row)
    return rows


def _renders(fig) -> bool:
    fig.canvas.draw()  # Agg canvas of a bare Figure
    return isinstance(fig, Figure) and fig.canvas.get_width_height()[0] > 0


def test_wind_figure_renders():
    assert _renders(fg.fig_wind_scenarios(WIND_MODELS, SETTINGS))


def test_trajectory_figure_has_one_panel_per_case(runs):
    fig = fg.fig_trajectories(runs, NAMES)
    assert len(fig.axes) == len(NAMES)


def test_trajectory_panel_draws_reference_and_both_controllers(runs):
    ax = fg.fig_trajectories(runs, NAMES).axes[0]
    assert [line.get_label() for line in ax.get_lines()] == ["reference", "INDI", "NDI+NDO"]


def test_rms_bars_render_full_and_steady(summary):
    assert _renders(fg.fig_rms_bars(summary, NAMES)) and \
        _renders(fg.fig_rms_bars(summary, NAMES, steady_state=True))


def test_rms_bars_heights_are_the_summary_means(summary):
    ax = fg.fig_rms_bars(summary, NAMES).axes[0]
    heights = [p.get_height() for p in ax.patches]
    expected = [0.15] * 3 + [0.16] * 3  # INDI bars first, then NDI+NDO
    np.testing.assert_allclose(heights, expected, rtol=0, atol=1e-15)


def test_wrench_difference_is_log_scale_and_prints_nominal(summary):
    ax = fg.fig_wrench_difference(summary, NAMES).axes[0]
    texts = [t.get_text() for t in ax.texts]
    assert ax.get_yscale() == "log" and "1e-14" in texts


def test_energy_figure_renders(summary):
    assert _renders(fg.fig_energy(summary, NAMES))


@pytest.mark.parametrize("controllers", [THREE, FIVE])
def test_rms_bars_heights_are_each_laws_means_in_order(summary_five, controllers):
    ax = fg.fig_rms_bars(summary_five, NAMES, controllers=controllers).axes[0]
    expected = [1.0 + k + 0.1 * FIVE.index(c) for c in controllers for k in range(len(NAMES))]
    np.testing.assert_allclose([p.get_height() for p in ax.patches], expected, rtol=0,
                               atol=1e-15)


@pytest.mark.parametrize("controllers", [THREE, FIVE])
def test_bars_take_the_registry_colours(summary_five, controllers):
    ax = fg.fig_energy(summary_five, NAMES, controllers=controllers).axes[0]
    expected = [to_rgba(registry.get(c).colour) for c in controllers for _ in NAMES]
    assert [p.get_facecolor() for p in ax.patches] == expected


@pytest.mark.parametrize("controllers", [THREE, FIVE])
def test_legend_shows_the_registry_labels(summary_five, controllers):
    ax = fg.fig_rms_bars(summary_five, NAMES, controllers=controllers).axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == \
        [registry.get(c).label for c in controllers]


def test_each_case_group_is_centred_on_its_case(summary_five):
    ax = fg.fig_rms_bars(summary_five, NAMES, controllers=FIVE).axes[0]
    centres = np.array([p.get_x() + p.get_width() / 2 for p in ax.patches])
    # bars run law by law; per case, the mean centre of its five bars is the case index
    per_case = centres.reshape(len(FIVE), len(NAMES)).mean(axis=0)
    np.testing.assert_allclose(per_case, np.arange(len(NAMES)), rtol=0, atol=1e-12)


def test_groups_of_five_bars_do_not_overlap(summary_five):
    ax = fg.fig_rms_bars(summary_five, NAMES, controllers=FIVE).axes[0]
    bars = sorted((p.get_x(), p.get_x() + p.get_width()) for p in ax.patches)
    assert all(right <= left + 1e-12 for (_, right), (left, _) in zip(bars, bars[1:]))


def test_wrench_difference_vs_reference_plots_every_other_law(summary_five):
    ax = fg.fig_wrench_difference_vs(summary_five, NAMES, FIVE, "indi").axes[0]
    expected = [10.0 ** (k - FIVE.index(c)) for c in FIVE[1:] for k in range(len(NAMES))]
    np.testing.assert_allclose([p.get_height() for p in ax.patches], expected, rtol=1e-15,
                               atol=0)


def test_wrench_difference_vs_reference_is_log_scale(summary_five):
    assert fg.fig_wrench_difference_vs(summary_five, NAMES, THREE).axes[0].get_yscale() == "log"


def test_wrench_difference_vs_reference_needs_another_law(summary_five):
    with pytest.raises(ValueError, match="besides the reference 'indi'"):
        fg.fig_wrench_difference_vs(summary_five, NAMES, ("indi",))


def test_unknown_controller_is_an_error_naming_it(summary_five):
    with pytest.raises(ValueError, match="unknown controller 'pid'"):
        fg.fig_rms_bars(summary_five, NAMES, controllers=("indi", "pid"))


def test_trajectory_panel_draws_three_laws_in_their_styles(runs, ndi_runs):
    both = {**runs, **ndi_runs}
    ax = fg.fig_trajectories(both, NAMES, controllers=THREE).axes[0]
    assert [(line.get_label(), line.get_linestyle()) for line in ax.get_lines()] == \
        [("reference", "-"), ("INDI", "-"), ("NDI+NDO", "--"), ("NDI", "-.")]


def test_history_curves_follow_the_given_laws(runs, ndi_runs):
    three = {"indi": runs[("light_model", "indi")], "ndi_ndo": runs[("light_model", "ndi_ndo")],
             "ndi": ndi_runs[("light_model", "ndi")]}
    ax = fg.fig_wrench_histories(three, "light_model").axes[0]
    assert [line.get_label() for line in ax.get_lines()] == ["INDI", "NDI+NDO", "NDI"]


def test_history_figures_render(runs):
    pair = {c: runs[("light_model", c)] for c in ("indi", "ndi_ndo")}
    assert _renders(fg.fig_error_histories(pair, "light_model")) and \
        _renders(fg.fig_wrench_histories(pair, "light_model"))


def test_disturbance_figure_renders(runs):
    run = runs[("light_model", "ndi_ndo")]
    assert _renders(fg.fig_disturbance_estimate(run, np.zeros((len(run.t), 6)), "light_model"))


def test_wind_samples_of_no_wind_are_zero():
    v = fg.wind_samples(WIND_MODELS["no_wind"], SETTINGS)
    assert np.all(v == 0.0)


def test_wind_samples_are_decimated_to_at_most_max_points():
    assert len(fg.wind_samples(WIND_MODELS["extreme"], DEFAULT_SETTINGS, max_points=700)) <= 700


def test_true_disturbance_is_zero_in_the_nominal_case(runs):
    run = runs[("nominal", "ndi_ndo")]
    v_wind = np.zeros((SETTINGS.n_steps, 3))
    d = fg.true_disturbance(run, CASES["nominal"], SETTINGS, v_wind)
    np.testing.assert_allclose(d, 0.0, rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def ideal_sensor_run():
    """Light model in a breeze, ideal sensors, every step recorded."""
    case = dataclasses.replace(CASES["light_model"], sensor=SENSOR_QUALITIES["ideal"])
    run = simulate_fast("ndi_ndo", case, SETTINGS, case_index=1)
    v_wind, _, _ = exogenous_sequences(case.wind, case.sensor, SETTINGS.sample_time,
                                       SETTINGS.n_steps, seed=0, case_index=1)
    return case, run, v_wind


def _residuals(run):
    """The NDO's own residual r_k (S9 kernel) from the recorded signals."""
    p = SETTINGS.platform
    r = np.zeros((len(run.t), 6))
    for k in range(len(run.t)):
        # the recorded w_applied of sample k is F u_k-1, the wrench the residual subtracts
        ndo_residual(run["acc_meas"][k], run["Omega_meas"][k], run["Omega_dot_meas"][k],
                     run["R"][k], run["w_applied"][k], p.mass, p.inertia_matrix,
                     p.gravity, r[k])
    return r


def test_true_force_disturbance_equals_the_ideal_sensor_residual(ideal_sensor_run):
    case, run, v_wind = ideal_sensor_run
    d, r = fg.true_disturbance(run, case, SETTINGS, v_wind), _residuals(run)
    # the accelerometer reads the exact acceleration (S5): agreement to rounding
    np.testing.assert_allclose(d[:, :3], r[:, :3], rtol=0, atol=1e-9)


def test_true_torque_disturbance_matches_the_residual_to_differencing_error(ideal_sensor_run):
    case, run, v_wind = ideal_sensor_run
    d, r = fg.true_disturbance(run, case, SETTINGS, v_wind), _residuals(run)
    # the residual differentiates the gyro backwards (error ~ Ts/2 J Omega_ddot): 5 % of
    # the largest true torque disturbance (~0.03 N m) bounds it. Sample 0 is left out:
    # there the difference is 0 by its initialisation (Omega_meas,-1 = Omega_meas,0, S9).
    scale = np.abs(d[1:, 3:]).max()
    np.testing.assert_allclose(d[1:, 3:], r[1:, 3:], rtol=0, atol=0.05 * scale)


# ------------------------------------------------------------ wrench vs capability
CAPABILITY = {"thrust_to_weight": 2.5, "thrust_max": 22.9, "hover_thrust": 9.17,
              "torque_min": 0.6}


@pytest.fixture(scope="module")
def vehicle_summary(summary):
    rows = []
    for k, r in enumerate(summary):
        rows.append(dict(r, force_peak=10.0 + k, force_ss=9.0 + k, torque_peak=0.1 * (k + 1),
                         torque_ss=0.01 * (k + 1)))
    return rows


def test_vehicle_demand_bars_are_the_peak_and_steady_means(vehicle_summary):
    fig = fg.fig_vehicle_demand(vehicle_summary, NAMES, CAPABILITY)
    heights = [p.get_height() for p in fig.axes[0].patches]
    # per law: the peak bars of the three cases, then the steady bars (rtol 0: copied values)
    indi = [r for r in vehicle_summary if r["controller"] == "indi"]
    assert heights[:6] == [r["force_peak"] for r in indi] + [r["force_ss"] for r in indi]


def test_vehicle_demand_draws_the_capability_lines(vehicle_summary):
    fig = fg.fig_vehicle_demand(vehicle_summary, NAMES, CAPABILITY)
    levels = [line.get_ydata()[0] for line in fig.axes[0].lines]
    assert levels == [CAPABILITY["thrust_max"], CAPABILITY["hover_thrust"]]


def test_vehicle_demand_is_log_scale_and_renders(vehicle_summary):
    fig = fg.fig_vehicle_demand(vehicle_summary, NAMES, CAPABILITY)
    assert [ax.get_yscale() for ax in fig.axes] == ["log", "log"] and _renders(fig)
