"""The studies' reductions, each fed a Dataset built by hand (the sweep's layout: point, case,
controller, rep), so the expected numbers are computed here independently."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from indindo.analysis.frequency import first_order_h2_squared
from indindo.analysis.studies.designs import INERTIA, MASS, MismatchSize, mismatch_sweep_text
from indindo.analysis.studies.reductions import (grid_map, mismatch_maps, noise_induced_variance,
                                                 paired_difference, paired_ratio, pareto_front,
                                                 product_share, sign_changes, sign_summary)
from indindo.analysis.studies.sweep_file import design_points, parse_sweep
from indindo.blocks.filters import filter_pole
from indindo.blocks.parameters import SensorQuality, Settings


METRICS = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", "rms_dw_vs_indi", "diverged")


def _dataset(values: dict[str, np.ndarray], coords: dict[str, np.ndarray], cases, controllers,
             n_rep: int) -> xr.Dataset:
    """A sweep-shaped Dataset: every metric (point, case, controller, rep)."""
    n_p = len(next(iter(coords.values())))
    shape = (n_p, len(cases), len(controllers), n_rep)
    data = {m: (("point", "case", "controller", "rep"),
                np.asarray(values.get(m, np.ones(shape)), dtype=float)) for m in METRICS}
    c = {"point": np.arange(n_p), "case": np.array(cases, dtype=object),
         "controller": np.array(controllers, dtype=object), "rep": np.arange(n_rep)}
    c.update({k: ("point", np.asarray(v)) for k, v in coords.items()})
    return xr.Dataset(data, coords=c)


# ------------------------------------------------------------------ generic reductions
def test_pareto_front_of_a_known_set():
    points = [[1, 3], [2, 2], [3, 1], [2, 3], [3, 3], [math.nan, 0]]
    assert pareto_front(points).tolist() == [True, True, True, False, False, False]


def test_pareto_front_keeps_equal_points():
    assert pareto_front([[1, 1], [1, 1], [2, 2]]).tolist() == [True, True, False]


def test_sign_change_of_a_line_is_its_root():
    x = np.linspace(-0.5, 0.5, 11)
    (root,) = sign_changes(x, x - 0.23)
    assert root == pytest.approx(0.23, abs=1e-12)


def test_sign_change_across_a_run_of_zeros_is_its_middle():
    assert sign_changes([0, 1, 2, 3], [-1, 0, 1e-12, 1], zero=1e-9) == [1.5]


def test_no_sign_change_through_a_zero_between_equal_signs():
    assert sign_changes([0, 1, 2], [-1, 0, -2]) == []


def test_grid_map_places_shuffled_points():
    xs, ys, z = grid_map([2, 1, 2, 1], [10, 10, 20, 20], [3, 1, 4, 2])
    assert xs.tolist() == [1, 2] and ys.tolist() == [10, 20] and z.tolist() == [[1, 3], [2, 4]]


def test_grid_map_refuses_two_points_at_one_place():
    with pytest.raises(ValueError, match="two points at x = 1"):
        grid_map([1, 1], [2, 2], [0, 0])


def test_paired_ratio_skips_a_realisation_one_side_lacks():
    # point 0: INDI reps (1, 2, 4), law (2, NaN, 8): paired on reps 0 and 2 -> 10 / 5
    v = np.ones((1, 1, 2, 3))
    v[0, 0, 0] = [1, 2, 4]
    v[0, 0, 1] = [2, np.nan, 8]
    ds = _dataset({"rms_R": v}, {"k": [1.0]}, ["c"], ["indi", "ndi_ndo"], 3)
    assert float(paired_ratio(ds, "rms_R", "ndi_ndo").values[0, 0]) == pytest.approx(2.0,
                                                                                      rel=1e-15)


def test_paired_difference_mean_stderr_t():
    d = np.array([1.0, 2.0, 4.0])
    v = np.zeros((1, 1, 2, 3))
    v[0, 0, 0] = d
    ds = _dataset({"rms_p": v}, {"k": [1.0]}, ["c"], ["indi", "ndi_ndo"], 3)
    mean, se, t = paired_difference(ds, "rms_p", "indi", "ndi_ndo")
    se_hand = np.std(d, ddof=1) / math.sqrt(3)
    assert (float(mean[0, 0]), float(se[0, 0]), float(t[0, 0])) == pytest.approx(
        (d.mean(), se_hand, d.mean() / se_hand), rel=1e-12)


# ------------------------------------------------------------------ study 1
def test_noise_variance_of_the_ndo_is_the_first_order_closed_form():
    s = Settings()
    pole = math.exp(-s.observer.force_bandwidth * s.sample_time)
    sensor = SensorQuality("acc_only", var_acc=0.01)
    expect = 3 * 0.01 * s.platform.mass ** 2 * first_order_h2_squared(pole)
    assert noise_induced_variance(s, "ndi_ndo", sensor) == pytest.approx(expect, rel=1e-9)


def test_noise_variance_of_indi_follows_its_filter():
    s = Settings()
    pole = filter_pole(s.filters.translational_cutoff_hz, s.sample_time)
    sensor = SensorQuality("acc_only", var_acc=0.02)
    expect = 3 * 0.02 * s.platform.mass ** 2 * first_order_h2_squared(pole)
    assert noise_induced_variance(s, "indi", sensor) == pytest.approx(expect, rel=1e-9)


def test_momentum_observer_reading_the_true_state_has_no_noise_variance():
    sensor = SensorQuality("noisy", var_acc=1.0, var_gyro=1.0)
    assert noise_induced_variance(Settings(), "ndi_mbo", sensor) == 0.0


# ------------------------------------------------------------------ study 3
def _mismatch_ds(shift: float) -> xr.Dataset:
    """NDI+NDO's metrics 1, INDI's 1 + dm - shift: the relative difference is dm - shift."""
    size = MismatchSize(n=5)
    pts = design_points(parse_sweep(mismatch_sweep_text(size)))
    dm = np.array([p[MASS] for p in pts])
    dj = np.array([p[INERTIA] for p in pts])
    v = {m: np.ones((len(pts), 1, 2, 1)) for m in METRICS}
    for m in ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss"):
        v[m][:, 0, 0, 0] = 1.0 + dm - shift
    return _dataset(v, {MASS: dm, INERTIA: dj}, ["nominal"], ["indi", "ndi_ndo"], 1)


def test_mismatch_sign_change_along_the_mass_axis():
    maps = mismatch_maps(_mismatch_ds(0.1), "nominal")
    (root,) = sign_summary(maps, "rms_R_ss")["along_mass"]
    assert root == pytest.approx(0.1, abs=1e-12)


# ------------------------------------------------------------------ study 4
def test_product_share_of_an_outer_product_is_one():
    L = np.outer([0.0, 1.0, 2.0], [-1.0, 0.5, 3.0, 1.0])
    assert product_share(L) == pytest.approx(1.0, abs=1e-12)


def test_product_share_of_a_sum_is_below_one():
    # a_j + b_i is rank two: its singular values are computed here from the 2 x 2 case
    L = np.add.outer([0.0, 1.0], [0.0, 1.0])  # [[0, 1], [1, 2]]: eigenvalues 1 +- sqrt(2)
    s1, s2 = 1 + math.sqrt(2), math.sqrt(2) - 1
    assert product_share(L) == pytest.approx(s1 ** 2 / (s1 ** 2 + s2 ** 2), rel=1e-12)


def test_interaction_maps_place_each_ratio_at_its_bandwidth_and_r_cp():
    from indindo.analysis.studies.designs import (BANDWIDTH, CENTER_OF_PRESSURE,
                                                  InteractionSize, interaction_sweep_text)
    from indindo.analysis.studies.reductions import interaction_maps

    size = InteractionSize(bandwidth_factors=(0.5, 1.0), cp_scales=(0.0, 2.0),
                           cases=("light_model",), laws=("ndi_ndo",))
    pts = design_points(parse_sweep(interaction_sweep_text(size)))
    k = np.array([p[BANDWIDTH] for p in pts])
    cp = [json.dumps(list(p[CENTER_OF_PRESSURE])) for p in pts]  # as the store keeps it
    scale = np.array([p[CENTER_OF_PRESSURE][2] / 0.02 for p in pts])
    v = {"rms_R_ss": np.ones((len(pts), 1, 2, 1))}
    v["rms_R_ss"][:, 0, 1, 0] = 1.0 + scale / k  # NDI+NDO over INDI = 1 + s / k
    ds = _dataset(v, {BANDWIDTH: k, CENTER_OF_PRESSURE: np.array(cp, dtype=object)},
                  ["light_model"], ["indi", "ndi_ndo"], 1)
    maps = interaction_maps(ds, size)
    np.testing.assert_allclose(maps.ratio[("light_model", "ndi_ndo")],
                               1.0 + np.outer([0.0, 2.0], [2.0, 1.0]), rtol=1e-12)
