"""S12 metrics against closed forms."""

import math

import numpy as np
import pytest

from indindo.diagrams.metrics import rms_wrench_difference, run_metrics, steady_state_index

TS = 1e-4


def _zeros(n, m=3):
    return np.zeros((n, m))


def test_rms_of_a_sinusoid_is_amplitude_over_sqrt2():
    n = 100_000  # 10 s = exactly 10 periods of 1 Hz
    t = np.arange(n) * TS
    e_p = _zeros(n)
    e_p[:, 0] = 0.3 * np.sin(2 * np.pi * t)
    m = run_metrics(e_p, _zeros(n), _zeros(n, 6), sample_time=TS)
    assert m["rms_p"] == pytest.approx(0.3 / math.sqrt(2), rel=1e-12)


def test_rms_of_circular_error_is_its_radius():
    n = 20_000
    t = np.arange(n) * TS
    e_R = np.stack([0.2 * np.cos(t), 0.2 * np.sin(t), np.zeros(n)], axis=1)
    m = run_metrics(_zeros(n), e_R, _zeros(n, 6), sample_time=TS)
    assert m["rms_R"] == pytest.approx(0.2, rel=1e-12)


def test_energy_of_a_constant_wrench_is_T_times_its_squared_norm():
    n = 100_000
    w = np.tile([1.0, -2.0, 9.0, 0.1, 0.0, -0.3], (n, 1))
    m = run_metrics(_zeros(n), _zeros(n), w, sample_time=TS)
    # a running sum of 1e5 equal terms: rounding error bound n * eps ~ 2e-11
    assert m["energy"] == pytest.approx(10.0 * np.sum(w[0] ** 2), rel=2e-11)


def test_steady_state_window_starts_at_exactly_2p5_s():
    assert steady_state_index(2.5, TS) == 25_000


def test_steady_state_rms_ignores_samples_before_t_ss():
    n = 100_000
    e_p = _zeros(n)
    e_p[:25_000, 1] = 100.0  # transient: must not count
    e_p[25_000:, 1] = 0.5
    m = run_metrics(e_p, _zeros(n), _zeros(n, 6), sample_time=TS)
    assert m["rms_p_ss"] == pytest.approx(0.5, rel=1e-12)


def test_steady_state_rms_includes_the_sample_at_t_ss():
    n = 100_000
    e_p = _zeros(n)
    e_p[25_000, 2] = 1.0
    m = run_metrics(e_p, _zeros(n), _zeros(n, 6), sample_time=TS)
    assert m["rms_p_ss"] == pytest.approx(math.sqrt(1.0 / 75_000), rel=1e-12)


def test_rms_wrench_difference_of_a_constant_offset():
    w = np.random.default_rng(0).normal(size=(1000, 6))
    offset = np.array([3.0, 0.0, 4.0, 0.0, 0.0, 0.0])
    assert rms_wrench_difference(w + offset, w) == pytest.approx(5.0, rel=1e-12)


def test_rms_wrench_difference_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match="w_indi"):
        rms_wrench_difference(np.zeros((10, 6)), np.zeros((9, 6)))
