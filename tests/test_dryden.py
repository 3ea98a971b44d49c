"""Dryden turbulence (MIL-F-8785C / MIL-HDBK-1797 low altitude, MODEL.md S16)."""

import math

import numpy as np
import pytest
import scipy.linalg as sl
from scipy.integrate import quad
from scipy.signal import welch

from indindo.blocks.dryden import (FOOT, KNOT, DrydenProcess, DrydenTurbulence,
                                   shaping_filters)

TURB = DrydenTurbulence()                      # light, h = 10 ft
TS_LONG = 0.01                                 # the long runs: 2e6 steps = 20000 s
N_LONG = 2_000_000


# ---------------------------------------------------------------- the formulas
def test_intensity_levels_set_w20_in_knots():
    levels = [DrydenTurbulence(intensity=k).w20 for k in ("light", "moderate", "severe")]
    np.testing.assert_allclose(levels, np.array([15.0, 30.0, 45.0]) * 1852 / 3600,
                               rtol=1e-15, atol=0)


def test_scale_lengths_at_100_ft():
    t = DrydenTurbulence(altitude=100 * FOOT)
    l_uv = 100.0 / (0.177 + 0.0823) ** 1.2 * 0.3048
    np.testing.assert_allclose(t.scale_lengths, [l_uv, l_uv, 30.48], rtol=1e-12, atol=0)


def test_intensities_at_100_ft_moderate():
    t = DrydenTurbulence(altitude=100 * FOOT, intensity="moderate")
    s_w = 0.1 * 30 * KNOT
    np.testing.assert_allclose(t.intensities, [s_w / 0.2593 ** 0.4, s_w / 0.2593 ** 0.4, s_w],
                               rtol=1e-12, atol=0)


def test_altitude_below_10_ft_uses_10_ft():
    low, ten = DrydenTurbulence(altitude=0.8), DrydenTurbulence(altitude=10 * FOOT)
    np.testing.assert_array_equal(low.scale_lengths, ten.scale_lengths)


def test_mean_wind_at_20_ft_is_w20():
    t = DrydenTurbulence(altitude=20 * FOOT, intensity="severe")
    assert t.mean_wind_speed == pytest.approx(45 * KNOT, rel=1e-14)


def test_airspeed_is_the_mean_wind_floored():
    calm = DrydenTurbulence(wind_speed_20ft=0.2, airspeed_floor=1.5)
    assert (TURB.speed, calm.speed) == (TURB.mean_wind_speed, 1.5)


@pytest.mark.parametrize("i", [0, 1, 2])
def test_psd_integrates_to_the_variance(i):
    value = quad(lambda w: TURB.psd(np.array([w]))[i, 0], 0.0, np.inf, epsrel=1e-12)[0]
    assert value == pytest.approx(TURB.intensities[i] ** 2, rel=1e-9)


@pytest.mark.parametrize("i", [0, 1, 2])
def test_shaping_filter_gain_is_sqrt_pi_h(i):
    # |C (jw - A)^-1 B|^2 = pi Phi(w) at a few frequencies, to 1e-12
    A, B, C = shaping_filters(TURB)[i]
    omega = np.array([0.01, 0.3, 2.0, 40.0])
    gain = [abs((C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B))[0, 0]) ** 2
            for w in omega]
    np.testing.assert_allclose(gain, math.pi * TURB.psd(omega)[i], rtol=1e-12, atol=0)


@pytest.mark.parametrize("kwargs, message", [
    ({"altitude": 400.0}, r"DrydenTurbulence.altitude must be at most 304.8.* got 400.0"),
    ({"altitude": 0.0}, r"DrydenTurbulence.altitude must be positive, got 0.0"),
    ({"intensity": "calm"}, r"DrydenTurbulence.intensity must be one of .*got 'calm'"),
    ({"wind_speed_20ft": -1.0}, r"DrydenTurbulence.wind_speed_20ft must be >= 0, got -1.0"),
    ({"airspeed": 0.0}, r"DrydenTurbulence.airspeed must be positive, got 0.0"),
])
def test_bad_parameters_are_rejected(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DrydenTurbulence(**kwargs)


# ------------------------------------------------------- the exact discretisation
def _model_autocovariance(p, i, lags):
    """Autocovariance of the innovations model of axis i, started stationary."""
    phi, K, C, om = p.phi[i], p.gain[i], p.out[i], p.sd[i] ** 2
    P_hat = p.init_sqrt[i] @ p.init_sqrt[i].T
    out = []
    for k in lags:
        if k == 0:
            out.append(C @ P_hat @ C + om)
        else:
            out.append(C @ np.linalg.matrix_power(phi, k) @ P_hat @ C
                       + C @ np.linalg.matrix_power(phi, k - 1) @ K * om)
    return np.array(out)


@pytest.mark.parametrize("ts", [1e-4, 1e-2])
@pytest.mark.parametrize("i", [0, 1, 2])
def test_sampled_autocovariance_equals_continuous(ts, i):
    # r(k) = C exp(A k Ts) P C^T at every lag, to 1e-10 sigma^2
    p = DrydenProcess(TURB, ts)
    A, B, C = shaping_filters(TURB)[i]
    P = sl.solve_continuous_lyapunov(A, -B @ B.T)
    lags = [0, 1, 2, 3, 10, 100, 1000, 5000]
    exact = [(C @ sl.expm(A * k * ts) @ P @ C.T)[0, 0] for k in lags]
    np.testing.assert_allclose(_model_autocovariance(p, i, lags), exact, rtol=0,
                               atol=1e-10 * TURB.intensities[i] ** 2)


def test_chunks_give_the_whole_run_bitwise():
    p = DrydenProcess(TURB, 1e-3)
    xi = np.random.default_rng(5).standard_normal((1000, 3))
    zeta = np.random.default_rng(6).standard_normal(6)
    s1, s2 = p.initial_state(zeta), p.initial_state(zeta)
    whole = p.take(xi, s1)
    parts = np.vstack([p.take(xi[:313], s2), p.take(xi[313:], s2)])
    np.testing.assert_array_equal(parts, whole)


def test_direction_90_deg_turns_the_along_wind_axis_to_world_y():
    t = DrydenTurbulence(direction_deg=90.0, add_mean_wind=False)
    p = DrydenProcess(t, 1e-2)
    xi = np.zeros((5, 3))
    xi[:, 0] = 1.0   # only the u axis is driven
    v = p.take(xi, p.initial_state())
    np.testing.assert_allclose(v[:, [0, 2]], 0.0, rtol=0, atol=1e-15)


# ------------------------------------------------------------- the long seeded run
@pytest.fixture(scope="module")
def long_run():
    t = DrydenTurbulence(add_mean_wind=False)
    p = DrydenProcess(t, TS_LONG)
    rng = np.random.default_rng(2024)
    state = p.initial_state(rng.standard_normal(6))
    return t, p, p.take(rng.standard_normal((N_LONG, 3)), state)


@pytest.mark.parametrize("i", [0, 1, 2])
def test_long_run_variance_is_sigma_squared(long_run, i):
    # 5 standard errors of the sample variance of a Gaussian sequence:
    # var(s^2) = (2/N) sum_k r(k)^2 over all lags, r(k) the exact autocovariance
    t, p, v = long_run
    A, B, C = shaping_filters(t)[i]
    T = -1.0 / A[0, 0]
    lags = np.arange(0, int(30 * T / TS_LONG))
    phi = sl.expm(A * TS_LONG)
    P = sl.solve_continuous_lyapunov(A, -B @ B.T)
    r, M = [], P.copy()
    for _ in lags:
        r.append((C @ M @ C.T)[0, 0])
        M = phi @ M
    r = np.array(r)
    se = math.sqrt(2.0 / N_LONG * (r[0] ** 2 + 2.0 * np.sum(r[1:] ** 2)))
    assert abs(np.var(v[:, i]) - t.intensities[i] ** 2) <= 5.0 * se


@pytest.mark.parametrize("i", [0, 1, 2])
def test_long_run_spectrum_matches_the_closed_form(long_run, i):
    # Welch (Hann, 2^15 samples, 50 % overlap: ~120 segments) averaged over log-spaced
    # bands of >= 8 bins from 0.01 Hz to fs/20 = 5 Hz (aliasing < 0.3 %), against the
    # closed form on the same bins: within 10 % in every band
    t, _, v = long_run
    f, s = welch(v[:, i], fs=1.0 / TS_LONG, nperseg=2 ** 15)
    closed = 2.0 * math.pi * t.psd(2.0 * math.pi * f)[i]   # one-sided, per Hz
    edges = np.geomspace(0.01, 5.0, 13)
    ratios = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (f >= lo) & (f < hi)
        if band.sum() >= 8:
            ratios.append(s[band].mean() / closed[band].mean())
    assert len(ratios) >= 8 and np.all(np.abs(np.array(ratios) - 1.0) <= 0.10), ratios
