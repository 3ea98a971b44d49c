"""A campaign's cases, realisations, horizon and controllers, checked before any work."""

from dataclasses import replace

import pytest

from indindo.analysis.campaign.cases import (check_controllers, paper_cases, realisations,
                                             steady_state_note)
from indindo.analysis.campaign.run import run_campaign
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS
from indindo.diagrams import registry


SHORT = replace(DEFAULT_SETTINGS, duration=0.03)


def test_deterministic_case_runs_once_whatever_reps_says():
    assert realisations(CASES["nominal"], 20) == 1


def test_stochastic_case_runs_reps_realisations():
    assert realisations(CASES["bad_sensors"], 5) == 5


def test_a_horizon_past_t_ss_has_no_note():
    assert steady_state_note(replace(DEFAULT_SETTINGS, duration=3.0)) is None


def test_unknown_case_name_is_rejected():
    with pytest.raises(ValueError, match="windy"):
        paper_cases(["windy"])


# ---------------------------------------------------------------- any set of controllers
FIVE = ("indi", "ndi_ndo", "ndi", "ndi_mbo", "ndi_eso")


def test_five_laws_are_registered():
    assert set(FIVE) <= set(registry.keys())


@pytest.mark.parametrize("controllers, reference, match", [
    (("indi", "pid"), "indi", r"unknown controller 'pid'; known: indi, ndi_ndo"),
    (("indi", "indi"), "indi", "repeat"),
    ((), "indi", "at least one"),
    (("ndi", "ndi_eso"), "indi", r"reference: 'indi' is not among the controllers ndi,ndi_eso"),
    (("indi", "ndi"), "pid", "unknown controller 'pid'")])
def test_bad_controllers_are_refused(controllers, reference, match):
    with pytest.raises(ValueError, match=match):
        check_controllers(controllers, reference)


def test_controllers_as_text_are_the_same_keys():
    assert check_controllers("ndi,indi", "ndi") == ("ndi", "indi")


def test_bad_controllers_are_refused_by_the_campaign_before_any_work():
    with pytest.raises(ValueError, match="unknown controller 'pid'"):
        run_campaign(paper_cases(["nominal"]), SHORT, controllers=("indi", "pid"))
