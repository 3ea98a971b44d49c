"""Tests of analysis.linear.stability: the stability boundary is found wherever the
estimators' poles put it, checked against the closed form and a brute-force scan."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from indindo.analysis import linear as lin
from indindo.analysis.frequency import estimator_poles
from indindo.blocks.parameters import DEFAULT_SETTINGS, FilterSettings

TS = DEFAULT_SETTINGS.sample_time
#: INDI's filters just below Nyquist (0.45 / Ts): its mass boundary lies on the map's range
NEAR_NYQUIST = lin.hover_settings(replace(DEFAULT_SETTINGS,
                                          filters=FilterSettings(0.45 / TS, 0.45 / TS)))
SCAN = 81  # points of the brute-force scan over the whole search range


@pytest.fixture(scope="module")
def near_nyquist_boundary():
    return lin.stability_boundary("indi", NEAR_NYQUIST, "mass", tol=1e-5)


def test_near_nyquist_boundary_lies_inside_the_map_range(near_nyquist_boundary):
    # where a search below the map's range finds nothing
    assert lin.MISMATCH_RANGE[0] < near_nyquist_boundary < 0.0


def test_near_nyquist_boundary_near_discrete_closed_form(near_nyquist_boundary):
    closed = lin.discrete_boundary_closed_form(estimator_poles(NEAR_NYQUIST)["indi_force"])
    # the outer loop moves the boundary by a few 1e-3 of the mass
    assert near_nyquist_boundary == pytest.approx(closed, abs=3e-3)


def test_near_nyquist_boundary_matches_a_brute_force_scan(near_nyquist_boundary):
    # the first unstable point of a fine scan down from the nominal, and the stable one
    # before it, bracket the boundary
    v = np.linspace(*lin.BOUNDARY_SEARCH[::-1], SCAN)
    rho = np.array([lin.spectral_radius("indi", NEAR_NYQUIST, x, 0.0) for x in v])
    k = int(np.flatnonzero(rho > 1.0)[0])
    assert rho[0] < 1.0
    assert v[k] <= near_nyquist_boundary <= v[k - 1]


def test_boundary_does_not_depend_on_the_scan(near_nyquist_boundary):
    # three points (0, -0.35, -0.7) bracket the same crossing: bisection to the same tol
    b = lin.stability_boundary("indi", NEAR_NYQUIST, "mass", lo=-0.7, tol=1e-5, scan=3)
    assert b == pytest.approx(near_nyquist_boundary, abs=2e-5)


def test_a_range_wholly_unstable_has_no_boundary():
    assert lin.stability_boundary("indi", NEAR_NYQUIST, "mass", lo=-0.9, hi=-0.7, tol=1e-3,
                                  scan=3) is None


def test_no_boundary_when_the_whole_range_is_stable():
    assert lin.stability_boundary("ndi", NEAR_NYQUIST, "mass", lo=-0.5, hi=0.0, tol=1e-3,
                                  scan=3) is None


@pytest.mark.parametrize("kwargs, name", [({"direction": "up"}, "direction"),
                                          ({"lo": 0.2}, "lo"), ({"tol": 0.0}, "tol"),
                                          ({"scan": 1}, "scan")])
def test_stability_boundary_names_bad_input(kwargs, name):
    args = {"direction": "mass", **kwargs}
    with pytest.raises(ValueError, match=name):
        lin.stability_boundary("indi", NEAR_NYQUIST, args.pop("direction"), **args)


def test_search_steps_bound_the_scan_and_bisection():
    # 11 points 0.09999 apart, bisected to 1e-6: 11 + ceil(log2(99990)) = 28
    assert lin.boundary_search_steps(1e-6) == 28
