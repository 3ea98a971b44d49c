"""``indindo bench``'s start-up figures (``analysis.bench_startup``): they run, count what
they say they count, and their ratios are the ratios of their figures.

Nothing is timed against a bound here: a shared machine makes timed assertions
meaningless.
"""

import math
import os
import sys

import pytest

from indindo.analysis import bench_startup
from indindo.diagrams.controllers import PAPER_CONTROLLERS


def _positive_finite(values) -> bool:
    return all(isinstance(v, float) and math.isfinite(v) and v > 0 for v in values)


# ------------------------------------------------------------------ compile-time bookkeeping
def test_a_compile_owns_its_time_less_the_compiles_nested_in_it():
    # a compiles from 0 to 5 s, b inside it from 1 to 3 s: a owns 3 s, b 2 s
    events = [(0.0, "a", True), (1.0, "b", True), (3.0, "b", False), (5.0, "a", False)]
    assert bench_startup.exclusive_times(events) == {"a": 3.0, "b": 2.0}


def test_compiles_of_one_kernel_add_up():
    events = [(0.0, "a", True), (1.0, "a", False), (2.0, "a", True), (4.0, "a", False)]
    assert bench_startup.exclusive_times(events) == {"a": 3.0}


def test_events_are_read_in_time_order():
    events = [(5.0, "a", False), (0.0, "a", True), (3.0, "b", False), (1.0, "b", True)]
    assert bench_startup.exclusive_times(events) == {"a": 3.0, "b": 2.0}


def test_a_compile_that_ends_out_of_turn_is_refused():
    events = [(0.0, "a", True), (1.0, "b", True), (2.0, "a", False), (3.0, "b", False)]
    with pytest.raises(ValueError, match="'a' ends out of turn"):
        bench_startup.exclusive_times(events)


def test_a_compile_that_never_ends_is_refused():
    with pytest.raises(ValueError, match="'a' never ended"):
        bench_startup.exclusive_times([(0.0, "a", True)])


LAW_STEPS = {("indindo.diagrams.controllers", "indi_step"): "indi"}


@pytest.mark.parametrize("module, qualname, group", [
    ("indindo_engine_law_ndi_ndo", "advance", "engine module ndi_ndo"),
    ("indindo_engine_blocks_ndi_eso_cd808f3ef4d896b4", "block_step", "block kernels ndi_eso"),
    ("indindo.diagrams.controllers", "indi_step", "law step indi"),
    ("indindo.blocks.pcg64", "fill_normals", "shared: blocks.pcg64"),
])
def test_each_kernel_is_counted_in_its_group(module, qualname, group):
    assert bench_startup.kernel_group(module, qualname, LAW_STEPS) == group


# ------------------------------------------------------------------ measuring
def test_alternated_runs_each_in_turn_every_round():
    calls = []
    out = bench_startup.alternated({"a": lambda: calls.append("a") or 1,
                                    "b": lambda: calls.append("b") or 2}, 3)
    assert (calls, out) == (["a", "b"] * 3, {"a": [1, 1, 1], "b": [2, 2, 2]})


def test_alternated_needs_a_round():
    with pytest.raises(ValueError, match="rounds must be at least 1, got 0"):
        bench_startup.alternated({"a": lambda: 1}, 0)


def test_a_command_is_the_installed_script_beside_the_interpreter():
    script = os.path.join(os.path.dirname(sys.executable), "indindo")
    assert bench_startup.command("controllers") == [script, "controllers"]


def test_the_measured_children_keep_their_bytecode(monkeypatch):
    monkeypatch.setenv("PYTHONDONTWRITEBYTECODE", "1")
    env = bench_startup.warm_environment({"NUMBA_CACHE_DIR": "/cache"})
    assert ("PYTHONDONTWRITEBYTECODE" not in env, env["NUMBA_CACHE_DIR"]) == (True, "/cache")


def test_the_controllers_ratio_is_that_of_the_two_medians():
    figures = bench_startup.controllers_against_control(rounds=1)
    assert (_positive_finite([figures["controllers_s"], figures["import_control_s"]])
            and figures["ratio"] == figures["controllers_s"] / figures["import_control_s"])


@pytest.fixture(scope="module")
def campaigns():
    return bench_startup.campaign_commands(rounds=1, extra=("--cases", "nominal",
                                                            "--duration", "0.01"))


def test_the_campaign_ratio_is_realistic_over_paper(campaigns):
    assert campaigns["realistic_over_paper"] == (campaigns["realistic"]["wall_s"]
                                                 / campaigns["paper"]["wall_s"])


@pytest.mark.parametrize("vehicle", ["paper", "realistic"])
def test_outside_the_run_is_the_wall_time_less_the_manifests_run(campaigns, vehicle):
    row = campaigns[vehicle]
    assert (row["outside_run_s"], row["runs"]) == (row["wall_s"] - row["run_s"],
                                                   len(PAPER_CONTROLLERS))


def test_a_workers_first_task_loads_no_python_control():
    figures = bench_startup.worker_first_task(duration=0.002)
    assert (figures["imports_python_control"], figures["loaded"]) == (False, [])


def test_a_warm_start_is_split_into_imports_loads_and_the_run():
    warm = bench_startup.warm_start()
    assert (warm["code"] == 0 and warm["loads"] >= 1
            and _positive_finite([warm["numba_s"], warm["first_load_s"], warm["run_s"]])
            and warm["loads_s"] <= warm["run_s"])


def test_the_compile_child_times_each_laws_block_kernels_and_both_vehicles():
    # on this environment's cache (``cold=False``): the child's bookkeeping end to end,
    # compiling only what the cache misses
    figures = bench_startup.cold_compile(("ndi",), cold=False)
    assert ((list(figures["block_kernels_s"]), sorted(figures["campaign_s"]),
             sorted(figures["groups_s"]), sorted(figures["kernels"]))
            == (["ndi"], ["paper", "realistic"], ["paper", "realistic"],
                ["paper", "realistic"]))


def test_the_realistic_campaigns_share_of_steps_at_a_limit_is_a_fraction(campaigns):
    assert 0.0 <= campaigns["realistic"]["at_limit"] <= 1.0


def test_the_paper_campaign_has_no_steps_at_a_limit(campaigns):
    assert math.isnan(campaigns["paper"]["at_limit"])
