"""Wind (MODEL.md S4) and the seeded noise streams (S11)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from indindo.blocks.exogenous import (N_EXOGENOUS, ExogenousBatch, ExogenousSource,
                                      exogenous_sequences, stream, wind_cholesky, wind_pole)
from indindo.blocks.parameters import CASES, SENSOR_QUALITIES, WIND_MODELS, Case, WindModel

TS = 1e-4
GUSTY = WIND_MODELS["strong_gusty"]
MU = np.array(GUSTY.mean)
SIGMA = np.array(GUSTY.covariance)
IDEAL = SENSOR_QUALITIES["ideal"]


# ------------------------------------------------------------------ statistics
# At Ts = 1e-4 and tau_w = 0.5 s an OU sequence of 2e6 steps spans only ~400 correlation
# times, so its sample covariance has few independent samples. The statistics are checked
# (a) on the i.i.d. "white" process and (b) on the OU process sampled at Ts = tau_w, where
# the lag-1 correlation is rho = exp(-1) and the effective sample sizes are known.
N_WHITE = 400_000
N_OU = 400_000


@pytest.fixture(scope="module")
def white_wind():
    wind = replace(GUSTY, process="white")
    return exogenous_sequences(wind, IDEAL, TS, N_WHITE, seed=11)[0]


@pytest.fixture(scope="module")
def ou_wind():
    # Ts = tau_w: phi_w = exp(-1)
    return exogenous_sequences(GUSTY, IDEAL, GUSTY.correlation_time, N_OU, seed=12)[0]


def _mean_tolerance(n_eff):
    # 5 standard errors: sqrt(Sigma_ii / n_eff)
    return 5.0 * np.sqrt(np.diag(SIGMA) / n_eff)


def _cov_tolerance(n_eff):
    # 5 standard errors of a Gaussian sample covariance:
    # var(S_ij) = (Sigma_ii Sigma_jj + Sigma_ij^2) / n_eff
    d = np.diag(SIGMA)
    return 5.0 * np.sqrt((np.outer(d, d) + SIGMA ** 2) / n_eff)


def test_white_wind_mean(white_wind):
    err = np.abs(white_wind.mean(axis=0) - MU)
    assert np.all(err <= _mean_tolerance(N_WHITE)), err


def test_white_wind_covariance(white_wind):
    err = np.abs(np.cov(white_wind.T) - SIGMA)
    assert np.all(err <= _cov_tolerance(N_WHITE)), err


def test_ou_wind_mean(ou_wind):
    # AR(1) with rho: the mean has n_eff = n (1 - rho) / (1 + rho)
    rho = math.exp(-1.0)
    err = np.abs(ou_wind.mean(axis=0) - MU)
    assert np.all(err <= _mean_tolerance(N_OU * (1 - rho) / (1 + rho))), err


def test_ou_wind_covariance(ou_wind):
    # AR(1) with rho: the sample covariance has n_eff = n (1 - rho^2) / (1 + rho^2)
    rho = math.exp(-1.0)
    err = np.abs(np.cov(ou_wind.T) - SIGMA)
    assert np.all(err <= _cov_tolerance(N_OU * (1 - rho ** 2) / (1 + rho ** 2))), err


def test_ou_wind_lag_one_correlation_is_phi(ou_wind):
    # standard error of a lag-1 autocorrelation estimate of an AR(1): sqrt((1 - rho^2) / n)
    rho = math.exp(-1.0)
    dev = ou_wind - ou_wind.mean(axis=0)
    lag1 = (dev[1:] * dev[:-1]).mean(axis=0) / dev.var(axis=0)
    np.testing.assert_allclose(lag1, rho, rtol=0, atol=5.0 * math.sqrt((1 - rho ** 2) / N_OU))


# ------------------------------------------------------------------ exact recurrence
def test_ou_sequence_follows_S4_recurrence_from_stream_zero():
    n = 5000
    seed, c, r = 7, 5, 3
    v = exogenous_sequences(GUSTY, IDEAL, TS, n, seed=seed, case_index=c, rep=r)[0]
    xi = np.random.default_rng([seed, c, r, 0]).standard_normal((n, 3))
    L = np.linalg.cholesky(SIGMA)
    phi = math.exp(-TS / 0.5)
    expected = np.empty((n, 3))
    expected[0] = MU + L @ xi[0]
    for k in range(1, n):
        expected[k] = MU + phi * (expected[k - 1] - MU) + math.sqrt(1 - phi ** 2) * L @ xi[k]
    np.testing.assert_allclose(v, expected, rtol=0, atol=1e-12)


def test_noise_streams_are_scaled_standard_normals():
    n = 1000
    low = SENSOR_QUALITIES["low_quality"]
    _, n_acc, n_gyro = exogenous_sequences(GUSTY, low, TS, n, seed=3, case_index=1, rep=2)
    np.testing.assert_allclose(
        n_acc, math.sqrt(low.var_acc) * np.random.default_rng([3, 1, 2, 1]).standard_normal(
            (n, 3)), rtol=1e-15, atol=0)
    np.testing.assert_allclose(
        n_gyro, math.sqrt(low.var_gyro) * np.random.default_rng([3, 1, 2, 2]).standard_normal(
            (n, 3)), rtol=1e-15, atol=0)


def test_wind_pole_and_cholesky():
    assert wind_pole(GUSTY, TS) == pytest.approx(math.exp(-TS / 0.5), rel=1e-15, abs=0)
    L = wind_cholesky(GUSTY)
    np.testing.assert_allclose(L @ L.T, SIGMA, rtol=0, atol=1e-14)


# ------------------------------------------------------------------ degenerate and bad Sigma
def test_zero_covariance_gives_constant_wind():
    wind = WindModel(name="steady", mean=(1.0, -2.0, 0.5), drag=2.0)
    v = exogenous_sequences(wind, IDEAL, TS, 1000, seed=1)[0]
    np.testing.assert_array_equal(v, np.broadcast_to([1.0, -2.0, 0.5], v.shape))


def test_constant_process_gives_constant_wind():
    v = exogenous_sequences(replace(GUSTY, process="constant", covariance=((0,) * 3,) * 3),
                            IDEAL, TS, 100, seed=1)[0]
    np.testing.assert_array_equal(v, np.broadcast_to(MU, v.shape))


CONSTANT = replace(GUSTY, process="constant")


def test_constant_process_with_covariance_is_constant_over_the_horizon():
    v = exogenous_sequences(CONSTANT, IDEAL, TS, 500, seed=4, case_index=2, rep=1)[0]
    np.testing.assert_array_equal(v, np.broadcast_to(v[0], v.shape))


def test_constant_process_is_one_draw_from_the_first_wind_numbers():
    seed, c, r = 4, 2, 1
    v = exogenous_sequences(CONSTANT, IDEAL, TS, 50, seed=seed, case_index=c, rep=r)[0]
    xi0 = np.random.default_rng([seed, c, r, 0]).standard_normal(3)
    expected = MU + np.linalg.cholesky(SIGMA) @ xi0
    np.testing.assert_allclose(v, np.broadcast_to(expected, v.shape), rtol=0, atol=1e-12)


def test_constant_and_ou_share_the_first_sample():
    a = exogenous_sequences(CONSTANT, IDEAL, TS, 10, seed=4, case_index=2, rep=1)[0]
    b = exogenous_sequences(GUSTY, IDEAL, TS, 10, seed=4, case_index=2, rep=1)[0]
    np.testing.assert_array_equal(a[0], b[0])


def test_constant_process_differs_between_realisations():
    a = exogenous_sequences(CONSTANT, IDEAL, TS, 10, seed=4, case_index=2, rep=0)[0]
    b = exogenous_sequences(CONSTANT, IDEAL, TS, 10, seed=4, case_index=2, rep=1)[0]
    assert np.abs(a[0] - b[0]).max() > 1e-3


def test_constant_process_in_chunks_equals_one_draw():
    whole = ExogenousSource(CONSTANT, IDEAL, TS, 4, 2, 1).take(30)[0]
    src = ExogenousSource(CONSTANT, IDEAL, TS, 4, 2, 1)
    np.testing.assert_array_equal(np.vstack([src.take(0)[0], src.take(7)[0], src.take(23)[0]]),
                                  whole)


def test_constant_process_leaves_the_noise_streams_unchanged():
    # the wind stream still draws three numbers per step, and the other streams are separate
    low = SENSOR_QUALITIES["low_quality"]
    a = exogenous_sequences(CONSTANT, low, TS, 200, seed=4, case_index=2, rep=1)
    b = exogenous_sequences(GUSTY, low, TS, 200, seed=4, case_index=2, rep=1)
    np.testing.assert_array_equal(np.hstack(a[1:]), np.hstack(b[1:]))


def test_constant_process_with_covariance_is_not_deterministic():
    case = Case("steady_gust", wind=CONSTANT, reps=7)
    assert (case.is_deterministic, case.n_realisations) == (False, 7)


def test_constant_process_without_covariance_is_deterministic():
    case = Case("steady", wind=replace(CONSTANT, covariance=((0.0,) * 3,) * 3), reps=7)
    assert (case.is_deterministic, case.n_realisations) == (True, 1)


def test_non_symmetric_covariance_is_rejected():
    cov = ((1.0, 0.5, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="covariance must be symmetric"):
        WindModel(name="bad", covariance=cov)


def test_indefinite_covariance_is_rejected():
    cov = ((1.0, 2.0, 0.0), (2.0, 1.0, 0.0), (0.0, 0.0, 1.0))  # eigenvalues 3, -1, 1
    with pytest.raises(ValueError, match="covariance must be positive semi-definite"):
        WindModel(name="bad", covariance=cov)


def test_negative_variance_in_covariance_is_rejected():
    with pytest.raises(ValueError, match="covariance"):
        WindModel(name="bad", covariance=((-0.1, 0, 0), (0, 1.0, 0), (0, 0, 1.0)))


# ------------------------------------------------------------------ reproducibility (S11)
def _source(rep=0, case_index=5, seed=0):
    case = CASES["combined_stress"]
    return ExogenousSource(case.wind, case.sensor, TS, seed, case_index, rep)


def test_chunked_draws_equal_one_draw():
    whole = _source().take(300)
    src = _source()
    first, second = src.take(100), src.take(200)
    for a, b, full in zip(first, second, whole):
        np.testing.assert_array_equal(np.vstack([a, b]), full)


def test_same_realisation_is_identical():
    for a, b in zip(_source(rep=4).take(200), _source(rep=4).take(200)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("other", [dict(rep=1), dict(case_index=4), dict(seed=1)])
def test_other_realisation_differs(other):
    for a, b in zip(_source().take(200), _source(**other).take(200)):
        assert np.abs(a - b).max() > 1e-3


def test_wind_stream_does_not_depend_on_sensor_quality():
    # streams are independent and drawn even at zero variance
    a = exogenous_sequences(GUSTY, IDEAL, TS, 500, seed=2)[0]
    b = exogenous_sequences(GUSTY, SENSOR_QUALITIES["low_quality"], TS, 500, seed=2)[0]
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("seed", [math.nan, math.inf, 1.5, True, "3", None])
def test_non_integer_seed_is_rejected_naming_it(seed):
    with pytest.raises(ValueError, match=r"^seed must be a non-negative integer, got "):
        stream(seed, 0, 0, 0)


def test_negative_seed_is_rejected_naming_it():
    with pytest.raises(ValueError, match=r"seed must be a non-negative integer, got -1"):
        stream(-1, 0, 0, 0)


# ------------------------------------------------------------------ Dryden wind (S16)
def _dryden_wind(**turbulence):
    from indindo.blocks.dryden import DrydenTurbulence

    return WindModel("dryden", mean=(0.5, 0.0, 0.0), drag=2.0, process="dryden",
                     turbulence=DrydenTurbulence(**turbulence))


def test_dryden_wind_is_the_process_driven_by_the_wind_stream():
    # independent computation: DrydenProcess.take on stream 0, started from stream 3
    from indindo.blocks.dryden import DrydenProcess

    wind = _dryden_wind(intensity="moderate")
    v = exogenous_sequences(wind, IDEAL, TS, 500, seed=5, case_index=2, rep=1)[0]
    process = DrydenProcess(wind.turbulence, TS)
    state = process.initial_state(stream(5, 2, 1, 3).standard_normal(6))
    turbulence = process.take(stream(5, 2, 1, 0).standard_normal((500, 3)), state)
    np.testing.assert_allclose(v, turbulence + np.array(wind.mean), rtol=0, atol=1e-12)


def test_dryden_wind_leaves_the_noise_streams_untouched():
    # common random numbers: the accelerometer noise is that of an "ou" wind's run
    sensor = SENSOR_QUALITIES["low_quality"]
    a = exogenous_sequences(_dryden_wind(), sensor, TS, 300, seed=3)[1]
    b = exogenous_sequences(GUSTY, sensor, TS, 300, seed=3)[1]
    assert np.array_equal(a, b)


def test_dryden_wind_in_chunks_equals_the_whole_horizon():
    wind = _dryden_wind()
    whole = exogenous_sequences(wind, IDEAL, TS, 700, seed=9)[0]
    src = ExogenousSource(wind, IDEAL, TS, 9, 0, 0)
    pieces = np.vstack([src.take(n)[0] for n in (1, 299, 400)])
    assert np.array_equal(whole, pieces)


# ------------------------------------------------------------------ batches of realisations
def _batch_winds():
    return [GUSTY, replace(GUSTY, process="white"), WIND_MODELS["light_breeze"],
            replace(GUSTY, process="constant"), WIND_MODELS["no_wind"],
            _dryden_wind(intensity="moderate")]


def _batch_sources():
    low = SENSOR_QUALITIES["low_quality"]
    return [ExogenousSource(w, low, TS, 3, c, 1) for c, w in enumerate(_batch_winds())]


def _batch_draw(chunks):
    batch = ExogenousBatch(_batch_sources())
    exo = np.zeros((len(batch), sum(chunks), N_EXOGENOUS))
    k = 0
    for n in chunks:
        part = np.zeros((len(batch), n, N_EXOGENOUS))
        batch.take_into(part, n)
        exo[:, k:k + n] = part
        k += n
    return exo


def test_a_batch_draws_what_each_source_draws_alone():
    exo = _batch_draw([70, 1, 129])
    alone = [np.hstack(src.take(200)) for src in _batch_sources()]
    expect = np.stack([np.hstack([a[:, 0:3], a[:, 3:6], a[:, 6:9]]) for a in alone])
    np.testing.assert_array_equal(exo[:, :, [0, 1, 2, 9, 10, 11, 12, 13, 14]], expect)


def test_a_batch_leaves_the_external_wrench_columns_alone():
    assert not _batch_draw([50])[:, :, 3:9].any()


def test_a_source_continues_its_streams_after_a_batch_drew_from_it():
    sources = _batch_sources()
    ExogenousBatch(sources).take_into(np.zeros((len(sources), 40, N_EXOGENOUS)), 40)
    after = [src.take(10) for src in sources]
    fresh = [src.take(50) for src in _batch_sources()]
    for a, f in zip(after, fresh):
        np.testing.assert_array_equal(np.hstack(a), np.hstack(f)[40:])


def test_a_batch_drawn_in_slices_draws_what_it_draws_whole():
    """Slices of a batch (a Dryden wind among them) drawn in any order: the same numbers."""
    batch = ExogenousBatch(_batch_sources())
    exo = np.zeros((len(batch), 90, N_EXOGENOUS))
    for n, k in ((50, 0), (40, 50)):
        part = np.zeros((len(batch), n, N_EXOGENOUS))
        for sl in (slice(4, 6), slice(0, 1), slice(1, 4)):
            batch.take_into(part, n, sl)
        exo[:, k:k + n] = part
    np.testing.assert_array_equal(exo, _batch_draw([90]))  # atol = rtol = 0


def test_a_batch_slice_leaves_the_other_rows_alone():
    batch = ExogenousBatch(_batch_sources())
    exo = np.zeros((len(batch), 30, N_EXOGENOUS))
    batch.take_into(exo, 30, slice(2, 4))
    assert not exo[[0, 1, 4, 5]].any() and exo[2:4].any()


def test_a_batch_slice_with_a_step_is_refused_naming_it():
    batch = ExogenousBatch(_batch_sources())
    message = r"sources must be a slice of step 1, got slice\(0, 6, 2\)"
    with pytest.raises(ValueError, match=message):
        batch.take_into(np.zeros((6, 5, N_EXOGENOUS)), 5, slice(0, 6, 2))


def _realisation_batch():
    """The realisations of ``_batch_sources``, built from their keys, without sources."""
    low = SENSOR_QUALITIES["low_quality"]
    winds = _batch_winds()
    keys = np.array([[3, c, 1] for c in range(len(winds))])
    return ExogenousBatch.of_realisations([(w, low) for w in winds], TS,
                                          np.arange(len(winds)), keys)


def test_a_batch_of_realisations_draws_what_a_batch_of_sources_draws():
    batch = _realisation_batch()
    exo = np.zeros((len(batch), 120, N_EXOGENOUS))
    for n, k in ((70, 0), (50, 70)):
        part = np.zeros((len(batch), n, N_EXOGENOUS))
        batch.take_into(part, n)
        exo[:, k:k + n] = part
    np.testing.assert_array_equal(exo, _batch_draw([120]))  # atol = rtol = 0


def test_a_batch_of_realisations_shares_a_model_between_rows():
    low = SENSOR_QUALITIES["low_quality"]
    batch = ExogenousBatch.of_realisations([(GUSTY, low)], TS, np.zeros(2, np.int64),
                                           np.array([[3, 0, 1], [3, 0, 2]]))
    exo = np.zeros((2, 40, N_EXOGENOUS))
    batch.take_into(exo, 40)
    alone = np.hstack(ExogenousSource(GUSTY, low, TS, 3, 0, 2).take(40))
    np.testing.assert_array_equal(exo[1][:, [0, 1, 2, 9, 10, 11, 12, 13, 14]], alone)


def test_a_batch_of_realisations_refuses_keys_of_the_wrong_shape():
    with pytest.raises(ValueError, match=r"keys must have shape \(2, 3\), got \(2, 2\)"):
        ExogenousBatch.of_realisations([(GUSTY, IDEAL)], TS, np.zeros(2, np.int64),
                                       np.zeros((2, 2), np.int64))
