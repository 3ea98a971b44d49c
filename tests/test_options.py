"""``--reference-path``, ``--start`` and ``--ramp-time`` (analysis.campaign.options, S18)."""

import argparse

import pytest

from indindo.analysis.campaign.options import (add_campaign_arguments, add_reference_arguments,
                                               cases_and_settings, reference_from_args)
from indindo.blocks import paths, references
from indindo.blocks.parameters import DEFAULT_SETTINGS, Lissajous


def _args(*argv, campaign=False, reference=True):
    parser = argparse.ArgumentParser()
    if campaign:
        add_campaign_arguments(parser)
    if reference:
        add_reference_arguments(parser)
    return parser.parse_args(list(argv))


def test_no_option_leaves_the_settings_as_they_are():
    assert reference_from_args(_args(), DEFAULT_SETTINGS) is DEFAULT_SETTINGS


@pytest.mark.parametrize("key", references.keys())
def test_a_reference_path_takes_its_defaults(key):
    settings = reference_from_args(_args("--reference-path", key), DEFAULT_SETTINGS)
    assert settings.reference == references.get(key).kind()


def test_start_and_ramp_time_reach_the_settings():
    settings = reference_from_args(_args("--start", "ramp_in", "--ramp-time", "0.5"),
                                   DEFAULT_SETTINGS)
    assert (settings.start, settings.ramp_time) == ("ramp_in", 0.5)


@pytest.mark.parametrize("argv, message", [
    (("--reference-path", "spiral"),
     "--reference-path must be one of lissajous, lissajous_scaled, hover, min_jerk_steps, "
     "figure8, got 'spiral'"),
    (("--start", "on-path"), "--start must be one of paper, on_path, ramp_in, got 'on-path'"),
    (("--start", "ramp_in", "--ramp-time", "0"),
     "--ramp-time must be a finite number of seconds > 0, got 0.0"),
    (("--start", "ramp_in", "--ramp-time", "nan"),
     "--ramp-time must be a finite number of seconds > 0, got nan"),
    (("--ramp-time", "1"), "--ramp-time 1.0 needs --start ramp_in"),
])
def test_a_bad_option_is_one_line_naming_it(argv, message):
    with pytest.raises(ValueError) as err:
        reference_from_args(_args(*argv), DEFAULT_SETTINGS)
    assert str(err.value) == message


def test_the_command_line_start_wins_over_the_files():
    file = {"reference": paths.Hover(), "start": "on_path"}
    settings = reference_from_args(_args("--start", "paper"), DEFAULT_SETTINGS, file)
    assert (settings.reference, settings.start) == (paths.Hover(), "paper")


def test_a_path_in_both_the_file_and_the_command_line_is_refused():
    with pytest.raises(ValueError, match=r"^--reference-path 'hover': the scenario file has"):
        reference_from_args(_args("--reference-path", "hover"), DEFAULT_SETTINGS,
                            {"reference": Lissajous()})


def test_a_scenario_files_reference_reaches_the_campaign(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[[case]]\nname = "c"\n[reference]\npath = "figure8"\npeak_speed = 0.5\n'
                 'start = "on_path"\n')
    cases, settings = cases_and_settings(_args("--scenarios", str(f), campaign=True))
    assert [c.case.name for c in cases] == ["c"]
    assert (settings.reference, settings.start) == (paths.FigureEight(peak_speed=0.5),
                                                    "on_path")


def test_the_campaign_command_refuses_a_bad_start_before_any_work(capsys):
    from indindo.analysis.cli import main

    assert main(["campaign", "--start", "nowhere", "--duration", "0.01"]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--start must be one of" in err[0] and "'nowhere'" in err[0]


def test_a_command_without_the_reference_options_refuses_a_files_reference(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[[case]]\nname = "c"\n[reference]\npath = "hover"\n')
    with pytest.raises(ValueError, match=r"^--scenarios .*: this command flies the paper's"):
        cases_and_settings(_args("--scenarios", str(f), campaign=True, reference=False))


def test_a_command_without_the_reference_options_reads_a_file_without_one(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[[case]]\nname = "c"\n')
    _, settings = cases_and_settings(_args("--scenarios", str(f), campaign=True,
                                           reference=False))
    assert settings.reference == DEFAULT_SETTINGS.reference
