"""The paper's figures' section and the S14 summary: the disturbance RMS, the nominal RMS_dw
against its threshold."""

import matplotlib
import numpy as np
import pytest

from indindo.analysis.report.paper import disturbance_rms, nominal_dw_sentence

matplotlib.use("Agg")


def test_nominal_wrench_difference_is_placed_against_the_threshold():
    text = nominal_dw_sentence(2e-10, 1)
    assert "above the threshold 1e-10" in text


# ------------------------------------------------------------ the section writers
def test_disturbance_rms_of_a_constant_error_is_its_norm():
    t = np.linspace(0.0, 1.0, 11)
    d_true = np.tile([1.0, 2.0, 3.0, 0.5, 0.25, 0.0], (11, 1))
    d_hat = d_true + np.array([3.0, 4.0, 0.0, 0.0, 0.0, 12.0])
    d = disturbance_rms(d_hat, d_true, t, 0.5)
    assert (d["force_err"], d["torque_err"]) == pytest.approx((5.0, 12.0), rel=1e-12)


def test_disturbance_rms_reads_only_the_steady_state_window():
    # the error is 1 before t_ss and 2 after it: the RMS over t >= t_ss is 2
    t = np.linspace(0.0, 1.0, 11)
    err = np.where(t[:, None] >= 0.5, 2.0, 1.0) * np.array([1.0, 0, 0, 0, 0, 0])
    d = disturbance_rms(err, np.zeros((11, 6)), t, 0.5)
    assert d["force_err"] == pytest.approx(2.0, rel=1e-12)


def test_disturbance_rms_without_a_window_reads_the_whole_horizon():
    t = np.linspace(0.0, 1.0, 11)
    assert disturbance_rms(np.zeros((11, 6)), np.zeros((11, 6)), t, 2.0)["window"] == \
        "whole horizon"
