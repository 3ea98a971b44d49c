"""``diagrams.fast.batch``: when a law's missing block kernels are compiled by default.

``block_engine``'s cache is replaced by an empty one whose compiles are recorded and never
run, so these tests neither compile nor depend on what an earlier test compiled.
"""

import warnings

import pytest

from indindo.blocks.parameters import DEFAULT_SETTINGS, PAPER_CASES
from indindo.blocks.vehicle import Latency, VehicleOptions
from indindo.diagrams import block_engine, registry
from indindo.diagrams.fast import Lane, batch, run_lanes

LAW = "ndi"


@pytest.fixture
def compiles(monkeypatch, tmp_path):
    """The law keys whose block kernels ``run_lanes`` asks to compile."""
    asked: list[str] = []
    monkeypatch.setattr(block_engine, "_MODULES", {})
    monkeypatch.setattr(block_engine, "_FAILED", set())
    monkeypatch.setattr(block_engine, "compiled_mark", lambda path: tmp_path / "absent")
    monkeypatch.setattr(block_engine, "compile_blocks",
                        lambda jobs, children=None: asked.extend(j["key"] for j in jobs) or "")
    return asked


def _run(settings, n_lanes: int = 8, n_steps: int = 3, lane_blocks=None):
    lanes = [Lane(LAW, PAPER_CASES[1], 1, rep) for rep in range(n_lanes)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # 'lane blocks unavailable'
        return run_lanes(lanes, settings, n_steps=n_steps, reference=LAW,
                         lane_blocks=lane_blocks)


OTHER = DEFAULT_SETTINGS.with_vehicle(VehicleOptions(latency=Latency(imu_samples=2)))


def test_a_presets_missing_kernels_are_compiled_by_default(compiles):
    _run(DEFAULT_SETTINGS)
    assert compiles == [LAW]


def test_another_layouts_missing_kernels_step_lane_by_lane_in_a_small_run(compiles):
    _run(OTHER)
    assert compiles == []


def test_another_layouts_missing_kernels_are_compiled_in_a_large_run(compiles, monkeypatch):
    monkeypatch.setattr(batch, "BLOCK_COMPILE_LANE_STEPS", 8 * 3)
    _run(OTHER)
    assert compiles == [LAW]


def test_lane_blocks_true_compiles_whatever_is_missing(compiles):
    _run(OTHER, lane_blocks=True)
    assert compiles == [LAW]


def test_the_presets_layouts_are_the_paper_models_and_the_realistic_vehicles():
    layouts = batch.preset_block_layouts(registry.get(LAW))
    assert len(set(layouts)) == 2
