"""The built-in laws' estimator models (``diagrams.estimators``) against closed forms."""

import math

import numpy as np
import pytest

from indindo.analysis.frequency import (differentiated_h2_squared, first_order_h2_squared,
                                        frequency_value, h2_squared)
from indindo.blocks.eso import eso_bandwidths
from indindo.blocks.parameters import DEFAULT_SETTINGS
from indindo.diagrams import estimators, registry

S = DEFAULT_SETTINGS
TS = S.sample_time
RTOL = 1e-9
MODELS = (estimators.INDI, estimators.NDO, estimators.MBO, estimators.ESO)


@pytest.mark.parametrize("est", MODELS, ids=lambda e: e.key)
@pytest.mark.parametrize("channel", registry.CHANNELS)
def test_disturbance_path_has_unit_dc_gain(est, channel):
    g = frequency_value(est.disturbance(S)[channel], 1e-9)[0]
    assert abs(g - 1.0) <= 1e-6


@pytest.mark.parametrize("est", (estimators.INDI, estimators.NDO), ids=lambda e: e.key)
def test_first_order_disturbance_path_is_one_step_late(est):
    # (1 - p)/(z - p) = z^-1 (1 - p) z/(z - p): the same gain, a phase of omega Ts more
    tf = est.disturbance(S)["force"]
    p = float(np.squeeze(-tf.den[0][0][1]))
    w = 10.0
    late = frequency_value(tf, w)[0]
    now = frequency_value(estimators.first_order_tf(p, TS), w)[0]
    assert abs(late * np.exp(1j * w * TS) - now) <= RTOL * abs(now)


def test_eso_disturbance_poles_are_the_triple_bandwidth_pole():
    w = float(eso_bandwidths(S.observer)[0])
    poles = np.sort(np.abs(estimators.eso_disturbance(S)["force"].poles()))
    np.testing.assert_allclose(poles, [math.exp(-w * TS)] * 3, rtol=1e-4)


def test_indi_force_noise_gain_is_the_first_order_closed_form():
    p = estimators.filter_poles(S)[0]
    m = float(S.platform.mass)
    assert math.isclose(h2_squared(estimators.INDI.noise(S)["force"][0]),
                        m * m * first_order_h2_squared(p), rel_tol=RTOL)


@pytest.mark.parametrize("est", (estimators.NDO, estimators.MBO), ids=lambda e: e.key)
def test_differentiated_torque_noise_gain_is_the_closed_form(est):
    p = estimators.observer_poles(S)[1]
    J = float(S.platform.inertia[0])
    assert math.isclose(h2_squared(est.noise(S)["torque"][0]),
                        J * J * differentiated_h2_squared(p, TS), rel_tol=RTOL)


def test_observer_poles_are_exp_minus_lambda_ts():
    assert estimators.observer_poles(S) == pytest.approx(
        (math.exp(-S.observer.force_bandwidth * TS), math.exp(-S.observer.torque_bandwidth * TS)),
        rel=1e-15)


@pytest.mark.parametrize("law", ("indi", "ndi_ndo", "ndi_mbo", "ndi_eso"))
def test_builtin_estimators_read_what_their_law_reads(law):
    entry = registry.get(law)
    assert all(set(registry.NOISE_SIGNALS[n]) & set(entry.reads)
               for n in entry.estimator.noise_signals)


def test_plain_ndi_estimates_nothing():
    assert (registry.get("ndi").estimator is estimators.NONE
            and not estimators.NONE.estimates and estimators.NONE.noise_signals == ())
