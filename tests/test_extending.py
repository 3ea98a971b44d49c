"""docs/EXTENDING.md's recipes for a vehicle option, a reference path, a report section and
a study, followed as written.

(The law recipe is followed by tests/test_registry.py and tests/test_registry_analyses.py.)
The vehicle option's code and the study's sweep file are read from the page itself, so the
page stays true.
"""

import argparse
import dataclasses
import importlib
import re
from dataclasses import dataclass, replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

from indindo.analysis.report.build import WRITERS, run_writers
from indindo.analysis.report.context import ReportSection, SectionOutput, section
from indindo.analysis.studies.reductions import paired_ratio
from indindo.analysis.studies.sweep_file import design_points, parse_sweep, point_settings

PAGE = Path(__file__).resolve().parents[1] / "docs" / "EXTENDING.md"


def _page_blocks(language: str, recipe: str | None = None) -> list[str]:
    """The page's code blocks in ``language`` (only those of the recipe titled ``recipe``)."""
    text = PAGE.read_text()
    if recipe is not None:  # from its title to the next title outside a code block
        lines, fenced = [], False
        for line in text.split(f"\n# {recipe}\n", 1)[1].splitlines():
            fenced ^= line.startswith("```")
            if line.startswith("# ") and not fenced:
                break
            lines.append(line)
        text = "\n".join(lines)
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


# ------------------------------------------------------------------ a vehicle option
def _page_option():
    """The recipe's parameters and entry, run as written. The ``VehicleOptions`` field of
    step 1 is a stand-in subclass here (the test cannot edit blocks/vehicle.py), placed
    through the entry's ``place``; ``register`` is caught to register it so."""
    from indindo.blocks.validators import finite, show
    from indindo.blocks.vehicle import VehicleOptions
    from indindo.diagrams import vehicle_options

    parameters, entry = _page_blocks("python", "A vehicle option")
    scope = {"dataclass": dataclass, "replace": replace, "finite": finite, "show": show}
    exec(parameters, scope)
    kind = scope["ThrustLoss"]
    stand_in = dataclasses.make_dataclass(
        "StandInVehicle", [("thrust_loss", kind | None, dataclasses.field(default=None))],
        bases=(VehicleOptions,), frozen=True)

    def place(vehicle, value):
        return stand_in(**{f.name: getattr(vehicle, f.name)
                           for f in dataclasses.fields(VehicleOptions)}, thrust_loss=value)

    caught = []
    scope.update({name: getattr(vehicle_options, name)
                  for name in ("Flag", "StudyFactor", "VehicleOption")},
                 register=caught.append)
    exec(entry, scope)
    return kind, replace(caught[0], place=place)


@pytest.fixture
def page_option():
    from indindo.diagrams import vehicle_options

    kind, entry = _page_option()
    vehicle_options.register(entry)
    try:
        yield kind
    finally:
        vehicle_options.unregister(entry.key)


def _campaign_settings(options):
    from indindo.analysis import cli
    from indindo.analysis.campaign.options import cases_and_settings

    parser = argparse.ArgumentParser()
    importlib.import_module(cli.COMMANDS["campaign"][0]).configure(parser)
    return cases_and_settings(parser.parse_args(options))[1]


def test_the_pages_option_flag_sets_its_field(page_option):
    assert _campaign_settings(["--thrust-loss", "0.2"]).vehicle.thrust_loss == \
        page_option(0.2)


def test_the_pages_option_flag_error_is_the_pages(page_option):
    with pytest.raises(ValueError) as info:
        _campaign_settings(["--thrust-loss", "1.5"])
    assert f"`{info.value}`" in PAGE.read_text()


def test_the_pages_option_field_is_a_sweep_path(page_option):
    spec = parse_sweep('[sweep]\ncases = ["nominal"]\n[[factor]]\n'
                       'path = "vehicle.thrust_loss.fraction"\nlevels = [0.3]\n')
    assert point_settings(spec, design_points(spec)[0])[0].vehicle.thrust_loss == \
        page_option(0.3)


def test_the_verdict_study_switches_the_pages_option_on_alone(page_option):
    from indindo.analysis.studies.designs import VerdictSize

    assert VerdictSize().vehicle_options[-1] == "thrust_loss"


def test_the_bench_times_the_pages_option_alone(page_option):
    from indindo.diagrams import vehicle_options

    assert vehicle_options.alone_variants()["thrust loss"].thrust_loss == page_option()


def _gap(a, b) -> float:
    """Largest relative gap over the recorded signals of two runs."""
    worst = 0.0
    for name in a.signals:
        x, y = np.asarray(a[name]), np.asarray(b[name])
        scale = np.maximum(np.abs(x), np.abs(y))
        worst = max(worst, float(np.max(np.abs(x - y) / np.where(scale > 1e-12, scale, 1.0))))
    return worst


def test_both_engines_fly_the_pages_option_alike(page_option):
    from indindo.blocks.parameters import PAPER_CASES
    from indindo.diagrams.fast import simulate_fast
    from indindo.diagrams.simulate import simulate_control

    settings = _campaign_settings(["--thrust-loss", "0.2"])
    runs = [simulate("indi", PAPER_CASES[1], settings, case_index=1, n_steps=200)
            for simulate in (simulate_control, simulate_fast)]
    assert _gap(*runs) <= 1e-9


def test_under_the_pages_thrust_loss_indi_hovers_on_the_weight_over_what_is_left(page_option):
    # the plant feels 0.8 F u: INDI's increment makes up the lost fifth of the weight
    from indindo.blocks.parameters import Case, Lissajous
    from indindo.diagrams.fast import simulate_fast

    settings = replace(_campaign_settings(["--thrust-loss", "0.2"]),
                       reference=Lissajous(amplitude_x=0.0, amplitude_y=0.0),
                       initial_position=(0.0, 0.0, 0.8))
    run = simulate_fast("indi", Case("hover"), settings, n_steps=20000)
    weight = settings.platform.mass * settings.platform.gravity
    assert run["w"][-1, 2] == pytest.approx(weight / 0.8, rel=1e-4)


# ------------------------------------------------------------------ a reference path
#: what the recipe's code takes as given (a module of blocks/ would import the same)
_PATH_HEADER = """\
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from indindo.blocks._jit import kernel
from indindo.blocks.references import register
from indindo.blocks.validators import finite, positive
"""


@pytest.fixture
def page_path(tmp_path, monkeypatch):
    """The recipe's two steps written as a module (numba caches a kernel next to its
    source) and imported; the registry is restored afterwards."""
    import sys

    from indindo.blocks import references

    monkeypatch.setattr(references, "_REGISTRY", dict(references._REGISTRY))
    parameters, registration = _page_blocks("python", "A reference path")
    (tmp_path / "page_circle.py").write_text(_PATH_HEADER + parameters + "\n" + registration)
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("page_circle")
    yield module
    sys.modules.pop("page_circle", None)


def test_the_pages_path_is_registered_under_its_key(page_path):
    from indindo.blocks import references

    assert references.get("circle").kind is page_path.Circle


def test_the_pages_path_is_its_kernel_in_the_packed_form(page_path):
    from indindo.blocks import references
    from indindo.blocks.parameters import DEFAULT_SETTINGS

    settings = replace(DEFAULT_SETTINGS, reference=page_path.Circle())
    packed = references.pack_reference(settings)
    expected = np.empty(24)
    page_path.circle(0.7, page_path.Circle().pack(), expected)
    assert np.array_equal(references.evaluate_packed(0.7, packed), expected)


def test_the_pages_velocity_is_the_derivative_of_its_position(page_path):
    """Central difference over 1e-6 s: error of order r w^3 1e-12, rounding 1e-10."""
    p, out = page_path.Circle().pack(), np.empty((3, 24))
    for i, t in enumerate((0.3 - 1e-6, 0.3, 0.3 + 1e-6)):
        page_path.circle(t, p, out[i])
    np.testing.assert_allclose((out[2, 0:6] - out[0, 0:6]) / 2e-6, out[1, 3:9], atol=1e-8)


@pytest.mark.parametrize("start", ["paper", "on_path", "ramp_in"])
def test_the_pages_path_flies_alike_in_both_engines(page_path, start):
    from indindo.blocks.parameters import DEFAULT_SETTINGS, PAPER_CASES
    from indindo.diagrams.fast import simulate_fast
    from indindo.diagrams.simulate import simulate_control

    settings = replace(DEFAULT_SETTINGS, reference=page_path.Circle(), start=start,
                       ramp_time=0.01)
    a = simulate_control("indi", PAPER_CASES[1], settings, case_index=1, n_steps=200)
    b = simulate_fast("indi", PAPER_CASES[1], settings, case_index=1, n_steps=200)
    assert all(np.array_equal(a[k], b[k]) for k in a.signals)


def test_the_pages_path_is_a_scenario_files_choice(page_path):
    from indindo.analysis.campaign.scenarios import parse_reference

    assert parse_reference({"path": "circle", "radius": 1.0}) == {
        "reference": page_path.Circle(radius=1.0)}


# ------------------------------------------------------------------ a section of the report
def write_toy_section(ctx) -> SectionOutput:
    """A writer of the recipe's shape: numbers from the context, its lines, no file."""
    return section(["## Toy section\n", f"{len(ctx.cases)} cases."])


def test_a_writer_runs_through_run_writers_on_its_own():
    outputs, seconds = run_writers(SimpleNamespace(cases=("a", "b")),
                                   (ReportSection("toy", write_toy_section),))
    assert (outputs["toy"].lines, set(seconds)) == (("## Toy section\n", "2 cases."), {"toy"})


def test_every_report_section_is_one_entry_with_a_distinct_key():
    keys = [w.key for w in WRITERS]
    assert all(isinstance(w, ReportSection) for w in WRITERS) and len(set(keys)) == len(keys)


# ------------------------------------------------------------------ a study
def _study_spec():
    (text,) = _page_blocks("toml")
    return parse_sweep(text)


def test_the_pages_sweep_file_parses_to_its_two_points():
    spec = _study_spec()
    assert (spec.controllers, [p["bandwidth_factor"] for p in design_points(spec)]) == (
        ("indi", "ndi_ndo"), [0.5, 1.0])


def test_a_reduction_of_the_sweeps_layout_is_a_paired_ratio():
    # the Dataset of the page's sweep, built by hand: 2 points, 1 case, 2 laws, 2 reps
    spec = _study_spec()
    rms_p = np.array([[[[1.0, 3.0], [4.0, 4.0]]], [[[2.0, 2.0], [1.0, np.nan]]]])
    ds = xr.Dataset({"rms_p": (("point", "case", "controller", "rep"), rms_p)},
                    coords={"point": [0, 1], "case": list(spec.cases),
                            "controller": list(spec.controllers), "rep": [0, 1]})
    ratio = paired_ratio(ds, "rms_p", "ndi_ndo", spec.reference)
    # point 0: mean(4, 4) / mean(1, 3); point 1: only rep 0 has both, 1 / 2
    np.testing.assert_array_equal(ratio.values, [[2.0], [0.5]])
