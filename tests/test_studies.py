"""The three sweep studies: sizes, sweep files, reductions and section text.

Every reduction is fed a Dataset built by hand (the sweep's layout: point, case,
controller, rep), so the expected numbers are computed here independently; the sweep's
execution is the sweep module's own tests' business.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import xarray as xr

from indindo.analysis import studies as S
from indindo.analysis import studies_report as R
from indindo.analysis.claims import VERDICT_CODES
from indindo.analysis.frequency import first_order_h2_squared
from indindo.analysis.sweep_file import design_points, parse_sweep, point_settings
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
    assert S.pareto_front(points).tolist() == [True, True, True, False, False, False]


def test_pareto_front_keeps_equal_points():
    assert S.pareto_front([[1, 1], [1, 1], [2, 2]]).tolist() == [True, True, False]


def test_sign_change_of_a_line_is_its_root():
    x = np.linspace(-0.5, 0.5, 11)
    (root,) = S.sign_changes(x, x - 0.23)
    assert root == pytest.approx(0.23, abs=1e-12)


def test_sign_change_across_a_run_of_zeros_is_its_middle():
    assert S.sign_changes([0, 1, 2, 3], [-1, 0, 1e-12, 1], zero=1e-9) == [1.5]


def test_no_sign_change_through_a_zero_between_equal_signs():
    assert S.sign_changes([0, 1, 2], [-1, 0, -2]) == []


def test_grid_map_places_shuffled_points():
    xs, ys, z = S.grid_map([2, 1, 2, 1], [10, 10, 20, 20], [3, 1, 4, 2])
    assert xs.tolist() == [1, 2] and ys.tolist() == [10, 20] and z.tolist() == [[1, 3], [2, 4]]


def test_grid_map_refuses_two_points_at_one_place():
    with pytest.raises(ValueError, match="two points at x = 1"):
        S.grid_map([1, 1], [2, 2], [0, 0])


def test_paired_ratio_skips_a_realisation_one_side_lacks():
    # point 0: INDI reps (1, 2, 4), law (2, NaN, 8): paired on reps 0 and 2 -> 10 / 5
    v = np.ones((1, 1, 2, 3))
    v[0, 0, 0] = [1, 2, 4]
    v[0, 0, 1] = [2, np.nan, 8]
    ds = _dataset({"rms_R": v}, {"k": [1.0]}, ["c"], ["indi", "ndi_ndo"], 3)
    assert float(S.paired_ratio(ds, "rms_R", "ndi_ndo").values[0, 0]) == pytest.approx(2.0,
                                                                                      rel=1e-15)


def test_paired_difference_mean_stderr_t():
    d = np.array([1.0, 2.0, 4.0])
    v = np.zeros((1, 1, 2, 3))
    v[0, 0, 0] = d
    ds = _dataset({"rms_p": v}, {"k": [1.0]}, ["c"], ["indi", "ndi_ndo"], 3)
    mean, se, t = S.paired_difference(ds, "rms_p", "indi", "ndi_ndo")
    se_hand = np.std(d, ddof=1) / math.sqrt(3)
    assert (float(mean[0, 0]), float(se[0, 0]), float(t[0, 0])) == pytest.approx(
        (d.mean(), se_hand, d.mean() / se_hand), rel=1e-12)


# ------------------------------------------------------------------ study 1
def test_noise_variance_of_the_ndo_is_the_first_order_closed_form():
    s = Settings()
    pole = math.exp(-s.observer.force_bandwidth * s.sample_time)
    sensor = SensorQuality("acc_only", var_acc=0.01)
    expect = 3 * 0.01 * s.platform.mass ** 2 * first_order_h2_squared(pole)
    assert S.noise_induced_variance(s, "ndi_ndo", sensor) == pytest.approx(expect, rel=1e-9)


def test_noise_variance_of_indi_follows_its_filter():
    s = Settings()
    pole = filter_pole(s.filters.translational_cutoff_hz, s.sample_time)
    sensor = SensorQuality("acc_only", var_acc=0.02)
    expect = 3 * 0.02 * s.platform.mass ** 2 * first_order_h2_squared(pole)
    assert S.noise_induced_variance(s, "indi", sensor) == pytest.approx(expect, rel=1e-9)


def test_momentum_observer_reading_the_true_state_has_no_noise_variance():
    sensor = SensorQuality("noisy", var_acc=1.0, var_gyro=1.0)
    assert S.noise_induced_variance(Settings(), "ndi_mbo", sensor) == 0.0


def test_tradeoff_sweep_sets_lambda_from_the_scaled_cutoffs():
    size = replace(S.TRADEOFF_PRESETS["report"], bandwidth_factors=(0.5,), cutoff_scales=(2.0,))
    spec = parse_sweep(S.tradeoff_sweep_text(size, 2.0))
    settings, _ = point_settings(spec, design_points(spec)[0])
    assert (settings.observer.force_bandwidth, settings.observer.torque_bandwidth) == \
        pytest.approx((0.5 * 2 * math.pi * 60.0, 0.5 * 2 * math.pi * 120.0), rel=1e-12)


def _tradeoff_runner(metric_of):
    """A stand-in for run_sweep: metrics from the point's settings, no simulation."""
    def run(spec, out, client, progress):
        points = design_points(spec)
        ctrls = spec.controllers
        v = {m: np.ones((len(points), len(spec.cases), len(ctrls), 2)) for m in METRICS}
        v["diverged"][:] = 0.0
        for p, pt in enumerate(points):
            st, _ = point_settings(spec, pt)
            for c, ctrl in enumerate(ctrls):
                v["rms_R"][p, :, c] = metric_of(ctrl, st)
        coords = {f.name: [pt[f.name] for pt in points] for f in spec.factors}
        return _dataset(v, coords, list(spec.cases), list(ctrls), 2)
    return run


def test_tradeoff_tables_ratio_map_from_a_stand_in_sweep():
    size = replace(S.TRADEOFF_PRESETS["report"], bandwidth_factors=(0.25, 1.0),
                   cutoff_scales=(0.5, 1.0), cases=("extreme_wind",))
    # RMS_R of a law = lambda_F [rad/s], INDI's = 1: the ratio map is k 2 pi f_c
    run = _tradeoff_runner(lambda c, st: 1.0 if c == "indi" else st.observer.force_bandwidth)
    res = S.run_tradeoff(size, runner=run)
    xs, ys, z = S.tradeoff_map(res.tables, "extreme_wind", "ndi_eso", "ratio_rms_R")
    expect = np.outer(ys * 30.0, xs) * 2 * math.pi
    np.testing.assert_allclose(z, expect, rtol=1e-12)


# ------------------------------------------------------------------ study 2
def test_verdict_sweep_has_a_point_per_level_and_the_base():
    size = S.VERDICT_PRESETS["report"]
    labels = S.oat_labels(design_points(parse_sweep(S.verdict_sweep_text(size))))
    n = (1 + len(size.bandwidth_scales) + size.matched + len(size.cp_scales)
         + len(size.tau_scales) + size.noisy_state_feedback + size.no_synchronisation
         + len(size.vehicle_options))
    assert len(labels) == n and labels[0] == "base"


def _verdict_ds(codes: np.ndarray, effects: np.ndarray) -> xr.Dataset:
    claims = [f"claim_{i}" for i in range(codes.shape[1])]
    return xr.Dataset({S.VERDICT_VAR: (("point", "claim"), codes),
                       S.EFFECT_VAR: (("point", "claim"), effects),
                       S.T_VAR: (("point", "claim"), np.zeros(codes.shape))},
                      coords={"point": np.arange(codes.shape[0]),
                              "claim": np.array(claims, dtype=object)})


def test_verdict_table_markdown_from_known_verdicts():
    h, f = VERDICT_CODES["holds"], VERDICT_CODES["reversed"]
    ds = _verdict_ds(np.array([[h], [f]], dtype=np.int8), np.array([[0.12], [-0.3]]))
    md = R.verdict_markdown(S.verdict_table(ds, ["base", "x=on"]))
    assert md.splitlines()[2] == "| `claim_0` | ✔ +12% | ⇄ -30% |"


def test_claim_sentence_names_where_the_verdict_flips():
    h, n = VERDICT_CODES["holds"], VERDICT_CODES["holds but negligible"]
    ds = _verdict_ds(np.array([[h], [n], [h]], dtype=np.int8), np.array([[0.2], [0.01], [0.3]]))
    text = R.claim_sentence(S.verdict_table(ds, ["base", "a=1", "b=2"]), "claim_0")
    assert text == ("- `claim_0`: holds at the base; negligible at a=1; 1 of 2 points "
                    "change it.")


# ------------------------------------------------------------------ study 3
def _mismatch_ds(shift: float) -> xr.Dataset:
    """NDI+NDO's metrics 1, INDI's 1 + dm - shift: the relative difference is dm - shift."""
    size = S.MismatchSize(n=5)
    pts = design_points(parse_sweep(S.mismatch_sweep_text(size)))
    dm = np.array([p[S.MASS] for p in pts])
    dj = np.array([p[S.INERTIA] for p in pts])
    v = {m: np.ones((len(pts), 1, 2, 1)) for m in METRICS}
    for m in ("rms_p", "rms_R"):
        v[m][:, 0, 0, 0] = 1.0 + dm - shift
    return _dataset(v, {S.MASS: dm, S.INERTIA: dj}, ["nominal"], ["indi", "ndi_ndo"], 1)


def test_mismatch_sign_change_along_the_mass_axis():
    maps = S.mismatch_maps(_mismatch_ds(0.1), "nominal")
    (root,) = S.sign_summary(maps, "rms_R")["along_mass"]
    assert root == pytest.approx(0.1, abs=1e-12)


def test_mismatch_section_states_the_computed_sign_change(tmp_path):
    ds = _mismatch_ds(0.1)
    maps = S.mismatch_maps(ds, "nominal")
    result = S.StudyResult("mismatch", S.MismatchSize(n=5), ds.assign(
        n_realisations=(("point", "case"), np.ones((ds.sizes["point"], 1), int))),
        [], maps, 1.0, {})
    text = "\n".join(R.write_mismatch_section(result, tmp_path))
    assert "along the mass axis (dJ = 0): +10.0 %" in text


# ------------------------------------------------------------------ presets
@pytest.mark.parametrize("make, message", [
    (lambda: S.TradeoffSize(bandwidth_factors=(0.1, -1.0), cutoff_scales=(1.0,)),
     "TradeoffSize.bandwidth_factors must be"),
    (lambda: S.TradeoffSize(bandwidth_factors=(0.1,), cutoff_scales=(1.0,), laws=("indi",)),
     "TradeoffSize.laws must be distinct and exclude the reference"),
    (lambda: S.VerdictSize(vehicle_options=("wings",)), "VerdictSize.vehicle_options"),
    (lambda: S.VerdictSize(reps=1), "VerdictSize.reps must be an integer >= 2"),
    (lambda: S.MismatchSize(n=1), "MismatchSize.n must be an integer >= 2, got 1"),
    (lambda: S.MismatchSize(low=0.5, high=0.1), "MismatchSize.high must be above low"),
    (lambda: S.preset("mismatch", "huge"), "preset must be one of report, cluster"),
    (lambda: S.VerdictSize(bandwidth_scales=(), matched=False, cp_scales=(), tau_scales=(),
                           noisy_state_feedback=False, no_synchronisation=False,
                           vehicle_options=()), "VerdictSize: give at least one factor"),
    (lambda: S.run_studies(preset="huge"), "preset must be one of report, cluster, quick"),
    (lambda: S.run_studies(preset="quick", workers=-1), "workers must be an integer >= 0"),
    (lambda: S.run_studies(preset="quick", workers=0, client=object()),
     "workers: 0 runs the tasks in this process"),
])
def test_bad_size_is_a_one_line_error(make, message):
    with pytest.raises(ValueError, match=message) as info:
        make()
    assert "\n" not in str(info.value)


def test_cluster_mismatch_preset_is_21_by_21():
    assert S.MISMATCH_PRESETS["cluster"].variations.size == 21


@pytest.mark.parametrize("kind", ["tradeoff", "verdicts", "mismatch"])
def test_quick_presets_run_the_quick_report_horizon(kind):
    from indindo.analysis.report import QUICK_DURATION
    assert S.preset(kind, "quick").duration == QUICK_DURATION


def test_a_verdict_factor_without_levels_is_left_out_of_the_sweep():
    # quick: the bandwidth (one level) and the centre of pressure (one level) only
    spec = parse_sweep(S.verdict_sweep_text(S.preset("verdicts", "quick")))
    assert [f.name for f in spec.factors] == [S.BANDWIDTH, "center_of_pressure"]


def test_the_verdict_section_names_only_the_factors_swept():
    assert R.verdict_factors(S.preset("verdicts", "quick")) == [
        "the observer bandwidth (times 2 of its default)", "the centre of pressure r_cp (times 0)"]


def test_the_report_verdict_preset_counts_its_factors():
    # bandwidth (with matched), r_cp, tau_w, noisy feedback, synchronisation, 5 vehicle options
    assert S.preset("verdicts", "report").n_factors == 10
