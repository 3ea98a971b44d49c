"""Every file in ``examples/`` runs: the scripts write their figure, the scenario files parse
and run a (very short) campaign. An example that rots fails here."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest

from indindo.analysis.campaign.scenarios import load_scenarios
from indindo.analysis.studies.plan import plan_sweep
from indindo.analysis.studies.sweep_file import design_points, parse_sweep

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(EXAMPLES.glob("*.py"))
SCENARIOS = sorted(p for p in EXAMPLES.glob("*.toml") if not p.name.endswith("_sweep.toml"))
SWEEPS = sorted(EXAMPLES.glob("*_sweep.toml"))
TIMEOUT_S = 300  # a first run compiles the numba kernels (cached afterwards)


def _run(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=TIMEOUT_S)


def test_there_are_examples():
    assert SCRIPTS and SCENARIOS and SWEEPS  # the globs below would otherwise test nothing


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_script_runs_and_writes_its_figure(script, tmp_path):
    figure = tmp_path / "figure.png"
    proc = _run([str(script), str(figure)], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert figure.stat().st_size > 1000  # a rendered PNG, not an empty file


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_scenario_file_parses(path):
    cases = load_scenarios(path)
    names = [c.name for c in cases]
    assert names and len(set(names)) == len(names)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_scenario_file_runs_a_campaign(path, tmp_path):
    out = tmp_path / "out"
    proc = _run(["-m", "indindo.analysis.cli", "campaign", "--scenarios", str(path),
                 "--reps", "1", "--duration", "0.02", "--out", str(out)], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    with open(out / "metrics.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    # one row per case and controller (one realisation each)
    assert sorted({r["case"] for r in rows}) == sorted(c.name for c in load_scenarios(path))
    assert len(rows) == 2 * len(load_scenarios(path))
    assert (out / "summary.csv").is_file()


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: p.name)
def test_sweep_file_plans_every_point(path):
    spec = parse_sweep(path)
    assert len(plan_sweep(spec).points) == len(design_points(spec)) > 1
