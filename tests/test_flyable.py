"""The flyable case set (analysis.campaign.flyable, MODEL.md S22)."""

from dataclasses import replace

import numpy as np
import pytest

from indindo.analysis.campaign.flyable import (FLYABLE_SUFFIX, FLYABLE_VEHICLE, FlyableDesign,
                                               flyable_set, scaled_wind, wind_scale)
from indindo.blocks import paths
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES
from indindo.blocks.reference import lissajous
from indindo.blocks.vehicle import REALISTIC_VEHICLE

REALISTIC = DEFAULT_SETTINGS.with_vehicle("realistic")


@pytest.fixture(scope="module")
def flyable():
    return flyable_set(DEFAULT_SETTINGS)


def _hover_demand(case, scale, position):
    conditions = paths.FlightConditions.from_case(
        REALISTIC.platform, replace(case, wind=scaled_wind(case.wind, scale)), REALISTIC.options)
    return paths.demanded_inputs(paths.Hover(position=position), REALISTIC.platform,
                                 conditions)[1][0]


def test_windless_case_keeps_its_wind():
    assert wind_scale(CASES["nominal"], REALISTIC) == 1.0


def test_wind_scale_puts_a_rotor_on_the_headroom_bound():
    # the closed form against the bound it solves for: at s one input sits on it (1e-9 u_max)
    case, f, rf = CASES["extreme_wind"], 0.5, 0.7
    s = wind_scale(case, REALISTIC, f, reference_fraction=rf)
    u_max = REALISTIC.vehicle.rotor_limits.upper(REALISTIC.platform)
    u0, u = _hover_demand(case, 0.0, (0, 0, 0)), _hover_demand(case, s, (0, 0, 0))
    high = u0.max() + f * (rf * u_max - u0.max())
    low = u0.min() - f * u0.min()
    assert min(abs(u.max() - high), abs(u.min() - low)) < 1e-9 * u_max


def test_wind_scale_is_inside_the_headroom_just_below_it():
    case = CASES["combined_stress"]
    s = wind_scale(case, REALISTIC)
    assert wind_scale(replace(case, wind=scaled_wind(case.wind, 0.999 * s)), REALISTIC) == 1.0


def test_scaled_wind_scales_the_covariance_by_the_square():
    wind = CASES["extreme_wind"].wind
    np.testing.assert_array_equal(np.asarray(scaled_wind(wind, 0.5).covariance),
                                  0.25 * np.asarray(wind.covariance))


def test_flyable_cases_keep_mismatch_and_sensors(flyable):
    assert [(c.case.mass_variation, c.case.inertia_variation, c.case.sensor)
            for c in flyable.cases] == [(c.mass_variation, c.inertia_variation, c.sensor)
                                        for c in PAPER_CASES]


def test_flyable_cases_keep_the_paper_stream_indices(flyable):
    assert [c.index for c in flyable.cases] == list(range(len(PAPER_CASES)))


def test_flyable_case_names_carry_the_suffix(flyable):
    assert all(c.case.name.endswith(FLYABLE_SUFFIX) for c in flyable.cases)


def test_peak_demand_stays_within_the_reference_fraction(flyable):
    assert max(flyable.peak_demand.values()) <= flyable.design.reference_fraction + 1e-9


def test_limiting_case_sits_on_the_reference_fraction(flyable):
    # bisection to 1e-9 relative: the limiting case's peak is at the bound within 1e-6
    peak = flyable.peak_demand[flyable.limiting_case]
    assert abs(peak - flyable.design.reference_fraction) < 1e-6


def test_slowed_reference_is_the_scaled_lissajous_bitwise(flyable):
    r, out = flyable.settings.reference, np.empty(24)
    t = 3.7
    lissajous(t, r.amplitude_x, r.amplitude_y, r.frequency_x, r.frequency_y, r.phase_x,
              r.altitude, out)
    expected = paths.evaluate(paths.ScaledLissajous(DEFAULT_SETTINGS.reference,
                                                    flyable.speed_factor), t)
    np.testing.assert_array_equal(out, expected)


def test_start_is_on_the_reference(flyable):
    p0 = paths.evaluate(paths.ScaledLissajous(DEFAULT_SETTINGS.reference), 0.0)[:3]
    np.testing.assert_array_equal(np.asarray(flyable.settings.initial_position), p0)


def test_flyable_vehicle_is_the_design_vehicle(flyable):
    assert flyable.settings.vehicle == FLYABLE_VEHICLE


def test_the_flyable_vehicle_is_the_realistic_one_on_estimated_state():
    assert replace(FLYABLE_VEHICLE, state_estimation=None) == REALISTIC_VEHICLE


def test_speed_factor_is_at_most_the_cap():
    assert flyable_set(DEFAULT_SETTINGS, FlyableDesign(max_speed_factor=0.05)).speed_factor \
        == 0.05


def test_wind_fraction_above_reference_fraction_is_refused():
    with pytest.raises(ValueError, match=r"wind_fraction .*got 0\.8"):
        FlyableDesign(wind_fraction=0.8, reference_fraction=0.7)


def test_vehicle_without_rotor_limits_is_refused():
    with pytest.raises(ValueError, match="rotor_limits=None"):
        FlyableDesign(vehicle=replace(REALISTIC_VEHICLE, rotor_limits=None))


def test_model_md_quotes_the_computed_speed_factor(flyable):
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "MODEL.md").read_text()
    quoted = re.search(r"`k = ([0-9.]+)`, set by `(\w+)`", text.partition("\n## S22 ")[2])
    assert (float(quoted.group(1)), quoted.group(2) + FLYABLE_SUFFIX) == (
        round(flyable.speed_factor, 4), flyable.limiting_case)


def test_the_gust_spread_is_the_inputs_std_under_the_wind_covariance():
    # independent: the sample std of the hover inputs over draws of the wind (1e-2 relative
    # for 2e5 draws)
    from indindo.analysis.campaign.flyable import _hover_inputs, gust_spread

    case = CASES["combined_stress"]
    rng = np.random.default_rng(5)
    winds = rng.multivariate_normal(np.zeros(3), np.asarray(case.wind.covariance), 200_000)
    calm = replace(case.wind, mean=(0.0, 0.0, 0.0))
    base = _hover_inputs(REALISTIC.platform, replace(case, wind=calm), REALISTIC.options,
                         (0, 0, 0), 1.0)
    g = np.column_stack([_hover_inputs(REALISTIC.platform, replace(
        case, wind=replace(calm, mean=tuple(e))), REALISTIC.options, (0, 0, 0), 1.0) - base
        for e in np.eye(3)])
    np.testing.assert_allclose(gust_spread(case, REALISTIC), (winds @ g.T).std(axis=0),
                               rtol=1e-2)


def test_a_windless_case_has_no_gust_spread():
    from indindo.analysis.campaign.flyable import gust_spread

    assert not gust_spread(CASES["nominal"], REALISTIC).any()


def test_gusts_put_a_rotor_on_the_headroom_bound():
    # at s, one input plus or minus g of its gust spread sits on a bound (1e-9 u_max)
    from indindo.analysis.campaign.flyable import gust_spread

    case, f, rf, g = CASES["light_model"], 0.5, 0.7, 3.0
    s = wind_scale(case, REALISTIC, f, reference_fraction=rf, gust_sigmas=g)
    u_max = REALISTIC.vehicle.rotor_limits.upper(REALISTIC.platform)
    u0, u = _hover_demand(case, 0.0, (0, 0, 0)), _hover_demand(case, s, (0, 0, 0))
    b = s * g * gust_spread(case, REALISTIC)
    high = u0.max() + f * (rf * u_max - u0.max())
    low = u0.min() - f * u0.min()
    assert min(abs((u + b).max() - high), abs((u - b).min() - low)) < 1e-9 * u_max


def test_gusts_lower_the_wind_scale():
    case = CASES["combined_stress"]
    assert wind_scale(case, REALISTIC, gust_sigmas=3.0) < wind_scale(case, REALISTIC)


@pytest.mark.parametrize("bad", [-1.0, float("nan")])
def test_a_bad_gust_sigmas_is_a_one_line_error_naming_it(bad):
    with pytest.raises(ValueError, match=r"FlyableDesign\.gust_sigmas"):
        FlyableDesign(gust_sigmas=bad)
