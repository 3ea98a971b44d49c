"""Sweeps on Dask (MODEL.md S17): identical whatever the workers and task size, a point is
the campaign, an interrupted sweep resumes with the missing tasks only."""

import math

import numpy as np
import pytest
import xarray as xr

from indindo.analysis.campaign.run import metric_columns, run_campaign
from indindo.analysis.studies.plan import plan_sweep
from indindo.analysis.studies.store import STORE_NAME
from indindo.analysis.studies.sweep import run_sweep, sweep_client, warm_up
from indindo.analysis.studies.sweep_file import (design_points, parse_sweep, point_controllers,
                                                 point_settings)
from indindo.analysis.studies.tasks import variables
from sweep_text import SPEC_TEXT


SPEC = parse_sweep(SPEC_TEXT)


def _results(ds: xr.Dataset) -> xr.Dataset:
    """What a sweep computes: without the task layout and the timestamps."""
    out = ds.drop_dims("task")
    out.attrs = {k: v for k, v in ds.attrs.items()
                 if k not in ("started", "finished", "task_lanes", "n_tasks", "git_commit")}
    return out


@pytest.fixture(scope="module")
def in_process() -> xr.Dataset:
    return run_sweep(SPEC, workers=0, progress=False)


@pytest.fixture(scope="module")
def client():
    with sweep_client(workers=2) as c:
        warm_up(c)  # both workers load the compiled code at once
        yield c


@pytest.fixture(scope="module")
def one_worker_small_tasks(client) -> xr.Dataset:
    return run_sweep(SPEC, client=client, workers=1, task_lanes=3, progress=False)


@pytest.fixture(scope="module")
def two_workers_stored(client, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    return run_sweep(SPEC, out, client=client, workers=2, progress=False), out


def test_one_worker_and_small_tasks_equal_in_process(in_process, one_worker_small_tasks):
    xr.testing.assert_identical(_results(one_worker_small_tasks), _results(in_process))


def test_two_workers_equal_in_process(in_process, two_workers_stored):
    xr.testing.assert_identical(_results(two_workers_stored[0]), _results(in_process))


def test_store_holds_the_returned_dataset(two_workers_stored):
    ds, out = two_workers_stored
    stored = xr.open_zarr(out / STORE_NAME, consolidated=False, chunks=None).load()
    for name in variables(SPEC.reference) + ("claim_verdict", "claim_effect", "claim_t"):
        np.testing.assert_array_equal(stored[name].values, ds[name].values, err_msg=name)


def test_store_is_marked_complete_with_every_task_done(two_workers_stored):
    stored = xr.open_zarr(two_workers_stored[1] / STORE_NAME, consolidated=False, chunks=None)
    assert stored.attrs["complete"] and bool(stored["done"].all())


@pytest.mark.parametrize("p", [0, 3])
def test_a_point_equals_the_campaign_bitwise(in_process, p):
    point = design_points(SPEC)[p]
    settings, cases = point_settings(SPEC, point)
    result = run_campaign(cases, settings, controllers=point_controllers(SPEC, point),
                          reps=SPEC.reps, seed=SPEC.seed)
    mismatches = []
    for row in result.rows:
        at = in_process.sel(point=p, case=row["case"], controller=row["controller"],
                            rep=row["rep"])
        for column in metric_columns(SPEC.reference)[3:]:
            got, want = float(at[column]), float(row[column])
            if not (got == want or (math.isnan(got) and math.isnan(want))):  # rtol = 0
                mismatches.append((row["case"], row["controller"], row["rep"], column))
    assert mismatches == []


def test_interrupted_sweep_resumes_with_the_missing_tasks_only(in_process, tmp_path):
    n_tasks = len(plan_sweep(SPEC, 3).tasks)

    def interrupt(index):
        interrupt.count += 1
        if interrupt.count == 5:
            raise KeyboardInterrupt
    interrupt.count = 0
    with pytest.raises(KeyboardInterrupt):
        run_sweep(SPEC, tmp_path, workers=0, task_lanes=3, progress=False, on_task=interrupt)
    again = []
    ds = run_sweep(SPEC, tmp_path, workers=0, progress=False, on_task=again.append)
    assert len(again) == n_tasks - 5
    xr.testing.assert_identical(_results(ds), _results(in_process))


def test_another_spec_in_the_same_folder_is_one_line_naming_it(two_workers_stored):
    other = parse_sweep(SPEC_TEXT.replace("seed = 3", "seed = 4"))
    with pytest.raises(ValueError, match=r"^--out: .*sweep\.zarr' holds another sweep "
                                         r"\(spec digest [0-9a-f]{12}, this file's [0-9a-f]{12}\)"):
        run_sweep(other, two_workers_stored[1], workers=0, progress=False)


def test_lane_step_bound_is_checked_before_any_work():
    with pytest.raises(ValueError, match=r"the sweep is .* lane-steps .* above the bound"):
        run_sweep(SPEC, workers=0, progress=False, max_lane_steps=10)


def test_claims_are_not_evaluated_at_points_of_the_pair_without_its_cases(in_process):
    # nominal and light_model only: a claim about extreme wind cannot be decided
    from indindo.analysis.claims import NOT_EVALUATED, VERDICT_CODES

    at = in_process["claim_verdict"].sel(claim="extreme_wind_largest_dw")
    assert (at.values == VERDICT_CODES[NOT_EVALUATED]).all()


def _interrupted_after(n: int, tmp_path, **kwargs) -> None:
    """Run the sweep into ``tmp_path`` and interrupt it after ``n`` tasks."""
    def interrupt(index):
        interrupt.count += 1
        if interrupt.count == n:
            raise KeyboardInterrupt
    interrupt.count = 0
    with pytest.raises(KeyboardInterrupt):
        run_sweep(SPEC, tmp_path, workers=0, progress=False, on_task=interrupt, **kwargs)


def _bar_lines(capsys) -> list[str]:
    """The progress bar's lines on stderr (no resume line, no compile note)."""
    return [ln for ln in capsys.readouterr().err.splitlines() if " tasks " in ln
            and "[" in ln]


def test_a_resumed_sweep_says_how_many_tasks_are_done(tmp_path, capsys):
    n_tasks = len(plan_sweep(SPEC, 3).tasks)
    _interrupted_after(4, tmp_path, task_lanes=3)
    run_sweep(SPEC, tmp_path, workers=0, progress=True)
    assert capsys.readouterr().err.splitlines()[0] == \
        f"sweep: resuming, 4 of {n_tasks} tasks done"


def test_a_resumed_sweeps_bar_starts_at_the_tasks_done(tmp_path, capsys):
    n_tasks = len(plan_sweep(SPEC, 3).tasks)
    _interrupted_after(4, tmp_path, task_lanes=3)
    run_sweep(SPEC, tmp_path, workers=0, progress=True)
    assert f" 4 of {n_tasks} tasks " in _bar_lines(capsys)[0]


def test_a_new_sweeps_bar_starts_at_0_of_every_task(capsys):
    n_tasks = len(plan_sweep(SPEC).tasks)
    run_sweep(SPEC, workers=0, progress=True)
    first = _bar_lines(capsys)[0]
    assert (f" 0 of {n_tasks} tasks " in first, "  0.0%" in first) == (True, True)


def test_the_bar_is_named_after_the_label(capsys):
    run_sweep(SPEC, workers=0, progress="study verdicts")
    assert _bar_lines(capsys)[0].startswith("study verdicts [")


def test_a_claims_effect_of_exactly_0_is_kept(monkeypatch):
    from indindo.analysis.studies import sweep

    class Result:
        key, verdict, effect, t = "extreme_wind_largest_dw", "does not hold", 0.0, 0.0
    monkeypatch.setattr(sweep, "evaluate_claims", lambda *a, **k: [Result()])
    plan = plan_sweep(SPEC)
    data = np.zeros((len(variables(SPEC.reference)),) + plan.shape)
    _verdict, effect, t = sweep.evaluate_point_claims(plan, data, 0)
    i = list(sweep.claim_keys()).index(Result.key)
    assert (effect[i], t[i]) == (0.0, 0.0)
