"""The three studies' sizes, presets and sweep files (MODEL.md S17)."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from indindo.analysis.studies.designs import (BANDWIDTH, MISMATCH_PRESETS, TRADEOFF_PRESETS,
                                              VERDICT_PRESETS, MismatchSize, TradeoffSize,
                                              VerdictSize, preset, tradeoff_sweep_text,
                                              verdict_sweep_text)
from indindo.analysis.studies.reductions import oat_labels
from indindo.analysis.studies.sweep_file import design_points, parse_sweep, point_settings


def test_tradeoff_sweep_sets_lambda_from_the_scaled_cutoffs():
    size = replace(TRADEOFF_PRESETS["report"], bandwidth_factors=(0.5,), cutoff_scales=(2.0,))
    spec = parse_sweep(tradeoff_sweep_text(size, 2.0))
    settings, _ = point_settings(spec, design_points(spec)[0])
    assert (settings.observer.force_bandwidth, settings.observer.torque_bandwidth) == \
        pytest.approx((0.5 * 2 * math.pi * 60.0, 0.5 * 2 * math.pi * 120.0), rel=1e-12)


# ------------------------------------------------------------------ study 2
def test_verdict_sweep_has_a_point_per_level_and_the_base():
    size = VERDICT_PRESETS["report"]
    labels = oat_labels(design_points(parse_sweep(verdict_sweep_text(size))))
    n = (1 + len(size.bandwidth_scales) + size.matched + len(size.cp_scales)
         + len(size.tau_scales) + size.noisy_state_feedback + size.no_synchronisation
         + len(size.vehicle_options))
    assert len(labels) == n and labels[0] == "base"


# ------------------------------------------------------------------ presets
@pytest.mark.parametrize("make, message", [
    (lambda: TradeoffSize(bandwidth_factors=(0.1, -1.0), cutoff_scales=(1.0,)),
     "TradeoffSize.bandwidth_factors must be"),
    (lambda: TradeoffSize(bandwidth_factors=(0.1,), cutoff_scales=(1.0,), laws=("indi",)),
     "TradeoffSize.laws must be distinct and exclude the reference"),
    (lambda: VerdictSize(vehicle_options=("wings",)), "VerdictSize.vehicle_options"),
    (lambda: VerdictSize(reps=1), "VerdictSize.reps must be an integer >= 2"),
    (lambda: MismatchSize(n=1), "MismatchSize.n must be an integer >= 2, got 1"),
    (lambda: MismatchSize(low=0.5, high=0.1), "MismatchSize.high must be above low"),
    (lambda: preset("mismatch", "huge"), "preset must be one of report, cluster"),
    (lambda: VerdictSize(bandwidth_scales=(), matched=False, cp_scales=(), tau_scales=(),
                           noisy_state_feedback=False, no_synchronisation=False,
                           vehicle_options=()), "VerdictSize: give at least one factor"),
])
def test_bad_size_is_a_one_line_error(make, message):
    with pytest.raises(ValueError, match=message) as info:
        make()
    assert "\n" not in str(info.value)


def test_cluster_mismatch_preset_is_21_by_21():
    assert MISMATCH_PRESETS["cluster"].variations.size == 21


@pytest.mark.parametrize("kind", ["tradeoff", "verdicts", "mismatch"])
def test_quick_presets_run_the_quick_report_horizon(kind):
    from indindo.analysis.report.build import QUICK_DURATION

    assert preset(kind, "quick").duration == QUICK_DURATION


def test_a_verdict_factor_without_levels_is_left_out_of_the_sweep():
    # quick: the bandwidth (one level) and the centre of pressure (one level) only
    spec = parse_sweep(verdict_sweep_text(preset("verdicts", "quick")))
    assert [f.name for f in spec.factors] == [BANDWIDTH, "center_of_pressure"]


def test_the_report_verdict_preset_counts_its_factors():
    # bandwidth (with matched), r_cp, tau_w, noisy feedback, synchronisation, 5 vehicle options
    assert preset("verdicts", "report").n_factors == 10


# ------------------------------------------------------------------ studies 2-4 presets
def test_the_report_verdict_preset_runs_the_base_campaigns_realisations():
    from indindo.blocks.parameters import PAPER_CASES

    assert {VERDICT_PRESETS["report"].reps} == {c.reps for c in PAPER_CASES
                                                if not c.is_deterministic}


def test_the_report_mismatch_map_runs_under_wind():
    from indindo.blocks.parameters import CASES

    case = CASES[MISMATCH_PRESETS["report"].case]
    assert case.wind.is_random and not case.is_deterministic


def test_interaction_sweep_is_the_grid_of_bandwidth_and_r_cp():
    from indindo.analysis.studies.designs import InteractionSize, interaction_sweep_text

    size = InteractionSize(bandwidth_factors=(0.5, 1.0, 2.0), cp_scales=(0.0, 2.0))
    spec = parse_sweep(interaction_sweep_text(size))
    settings = [point_settings(spec, p)[0] for p in design_points(spec)]
    # lambda_F = k 2 pi f_c,t (30 Hz); r_cp = s (0, 0, 0.02) m; rounded to 12 digits
    pairs = sorted((round(s.observer.force_bandwidth / (2 * math.pi * 30.0), 12),
                    round(s.options.center_of_pressure[2] / 0.02, 12)) for s in settings)
    assert pairs == sorted((k, c) for k in (0.5, 1.0, 2.0) for c in (0.0, 2.0))


def test_interaction_laws_default_to_the_registered_observer_laws():
    from indindo.analysis.studies.designs import InteractionSize
    from indindo.diagrams import registry

    size = InteractionSize(bandwidth_factors=(1.0,))
    assert size.laws == tuple(k for k in registry.observer_laws() if k != size.reference)


def test_an_interaction_law_without_an_observer_is_a_one_line_error():
    from indindo.analysis.studies.designs import InteractionSize

    with pytest.raises(ValueError, match="must read the observer bandwidth") as info:
        InteractionSize(bandwidth_factors=(1.0,), laws=("ndi",))
    assert "\n" not in str(info.value)


def test_the_verdict_studys_vehicle_factors_are_the_registrys():
    from indindo.diagrams import vehicle_options

    assert VerdictSize().vehicle_options == tuple(vehicle_options.study_factors())
