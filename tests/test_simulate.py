"""The control engine: chunked responses, divergence handling, python-control's own form."""

import math
from dataclasses import replace

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import control as ct  # noqa: E402
from matplotlib import pyplot as plt  # noqa: E402

from indindo.analysis.campaign import CampaignCase, run_campaign  # noqa: E402
from indindo.blocks.exogenous import exogenous_sequences  # noqa: E402
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, Case  # noqa: E402
from indindo.diagrams.fast import simulate_fast  # noqa: E402
from indindo.diagrams.loops import loop_initial_state, make_loop  # noqa: E402
from indindo.diagrams.simulate import (Run, respond_until_divergence,  # noqa: E402
                                       response_until_divergence, simulate_control)

# 99 % lighter and less inertial than the model: INDI blows up within milliseconds
UNSTABLE = Case("unstable", mass_variation=-0.99, inertia_variation=-0.99)


def _inputs(case, n):
    v, a, g = exogenous_sequences(case.wind, case.sensor, 1e-4, n, case_index=5)
    return np.hstack([v, np.zeros((n, 6)), a, g, np.zeros((n, 6))]).T  # no pose noise (off)


def _start(case, n):
    loop = make_loop("ndi_ndo", DEFAULT_SETTINGS, case)
    U = _inputs(case, n)
    x0 = loop_initial_state(loop, DEFAULT_SETTINGS, case, U[0:3, 0], U[9:12, 0], U[12:15, 0])
    return loop, np.arange(n) * 1e-4, U, x0


@pytest.fixture(scope="module")
def diverged():
    return simulate_control("indi", UNSTABLE, DEFAULT_SETTINGS, n_steps=600)


@pytest.fixture(scope="module")
def short_run():
    return simulate_control("ndi_ndo", CASES["combined_stress"], DEFAULT_SETTINGS, n_steps=40)


def _columns(run):
    """The run's signals as (label, column) pairs, in the order of ``run.signals``."""
    return [(f"{name}[{i}]", data[:, i]) for name, data in run.signals.items()
            for i in range(data.shape[1])]


def test_segments_give_the_same_samples_as_one_response():
    loop, t, U, x0 = _start(CASES["combined_stress"], 60)
    whole, _ = respond_until_divergence(loop, t, U, x0, chunk=60)
    pieces, _ = respond_until_divergence(loop, t, U, x0, chunk=7)
    np.testing.assert_array_equal(pieces, whole)


def test_joined_segments_keep_python_controls_states_and_time():
    loop, t, U, x0 = _start(CASES["combined_stress"], 60)
    whole, _ = response_until_divergence(loop, t, U, x0, chunk=60)
    pieces, _ = response_until_divergence(loop, t, U, x0, chunk=7)
    # the joined response is the one long response, sample for sample (exact)
    for attr in ("time", "y", "x", "u"):
        np.testing.assert_array_equal(np.asarray(getattr(pieces, attr)),
                                      np.asarray(getattr(whole, attr)), err_msg=attr)


def test_one_segment_is_python_controls_response():
    loop, t, U, x0 = _start(CASES["nominal"], 20)
    resp, _ = response_until_divergence(loop, t, U, x0, chunk=20)
    direct = ct.input_output_response(loop, t, U, X0=x0, return_x=True)
    assert resp.message == direct.message and np.array_equal(resp.x, direct.x)


def test_joined_response_says_it_was_joined():
    loop, t, U, x0 = _start(CASES["nominal"], 20)
    resp, _ = response_until_divergence(loop, t, U, x0, chunk=7)
    assert resp.message.startswith("3 consecutive segments")  # 7 + 7 + 6 steps


def test_control_engine_marks_a_diverging_run(diverged):
    assert diverged.status.startswith("diverged at t=")


def test_control_and_fast_engines_diverge_at_the_same_time(diverged):
    b = simulate_fast("indi", UNSTABLE, DEFAULT_SETTINGS, n_steps=600)
    assert diverged.diverged_at == b.diverged_at


def test_diverged_run_keeps_its_samples_up_to_the_divergence(diverged):
    assert diverged["p"].shape[0] == diverged.t.size and diverged.t[-1] == diverged.diverged_at


def test_control_engine_campaign_survives_a_divergence():
    settings = replace(DEFAULT_SETTINGS, duration=0.01)
    res = run_campaign([CampaignCase(UNSTABLE, 0)], settings, engine="control")
    indi, ndo = res.rows
    assert math.isnan(indi["rms_p"]) and indi["diverged"] and math.isfinite(ndo["rms_p"])


# ------------------------------------------------------------ python-control's own form
@pytest.mark.parametrize("which", ["short_run", "diverged"])
def test_kept_response_equals_the_runs_outputs(request, which):
    run = request.getfixturevalue(which)
    resp = run.response
    np.testing.assert_array_equal(resp.time, run.t)
    y = np.asarray(resp.y)
    for label, column in _columns(run):
        np.testing.assert_array_equal(y[list(resp.output_labels).index(label)], column,
                                      err_msg=label)


def test_kept_response_of_a_diverged_run_ends_at_the_divergence(diverged):
    assert diverged.response.time[-1] == diverged.diverged_at


def test_to_pandas_has_the_runs_columns(short_run):
    df = short_run.to_response().to_pandas()
    assert list(df.columns) == ["time"] + [label for label, _ in _columns(short_run)]


def test_to_pandas_has_the_runs_values(short_run):
    df = short_run.to_response().to_pandas()
    np.testing.assert_array_equal(df["time"].to_numpy(), short_run.t)
    for label, column in _columns(short_run):
        np.testing.assert_array_equal(df[label].to_numpy(), column, err_msg=label)


def test_fast_run_converts_too():
    run = simulate_fast("indi", CASES["nominal"], DEFAULT_SETTINGS, n_steps=30)
    df = run.to_response(["e_p", "w"]).to_pandas()
    np.testing.assert_array_equal(df[["e_p[0]", "e_p[1]", "e_p[2]"]].to_numpy(), run["e_p"])


def test_response_names_controller_and_case(short_run):
    resp = short_run.to_response()
    assert "ndi_ndo" in resp.title and "combined_stress" in resp.title
    assert resp.sysname == "ndi_ndo/combined_stress"


def test_diverged_response_is_marked_unsuccessful(diverged):
    resp = diverged.to_response(["p"])
    assert not resp.success and resp.message == diverged.status


def test_plot_draws_each_selected_output(short_run):
    cplt = short_run.to_response(["e_p", "e_R"]).plot()
    try:
        assert isinstance(cplt, ct.ControlPlot) and cplt.lines.shape[0] == 6
        # the second output row (e_p[1]) draws the run's own samples
        x, y = cplt.lines[1, 0][0].get_data()
        np.testing.assert_array_equal(y, short_run["e_p"][:, 1])
    finally:
        plt.close(cplt.figure)


def test_to_response_names_an_unknown_signal(short_run):
    with pytest.raises(ValueError, match="'acc_f'"):  # an INDI signal, absent from NDI+NDO
        short_run.to_response(["e_p", "acc_f"])


def test_to_response_rejects_a_signal_of_the_wrong_length():
    run = Run("indi", "nominal", 0, np.arange(3) * 1e-4, {"p": np.zeros((4, 3))})
    with pytest.raises(ValueError, match=r"signals\['p'\]"):
        run.to_response()
