"""Running the studies: their sweeps on one Dask client, then their reductions.

Each ``run_<study>`` parses its sweep file (``designs``), runs it (``studies.sweep``),
reduces the Dataset (``reductions``) and returns a ``StudyResult``; ``run_studies`` runs
all of them (``designs.STUDIES``) on one client (or in this process with ``workers=0``).
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Callable

import numpy as np

from indindo.blocks.parameters import CASES, is_integer

from .designs import (PRESETS, STUDIES, InteractionSize, MismatchSize, TradeoffSize,
                      VerdictSize, interaction_sweep_text, mismatch_sweep_text,
                      tradeoff_sweep_text, verdict_sweep_text)
from .designs import preset as _preset  # run_studies' argument ``preset`` hides the name
from .reductions import (MISMATCH_METRICS, horizon_metric, interaction_maps, linear_stability,
                         mismatch_maps, oat_labels, tradeoff_tables, verdict_table)

__all__ = ["StudyResult", "run_interaction", "run_mismatch", "run_studies", "run_tradeoff",
           "run_verdicts", "sizes_of"]


@dataclass
class StudyResult:
    """One study's Dataset, spec(s), sizes, tables and wall time."""

    name: str
    size: Any
    dataset: Any
    specs: list
    tables: Any
    wall_time: float
    extra: dict


def _run(spec, out: Path | None, client, progress: bool | str):
    from .sweep import run_sweep

    return run_sweep(spec, out, client=client, progress=progress)


def _bar(progress: bool, name: str) -> bool | str:
    """What a study passes its sweep as ``progress``: the bar's name, or False."""
    return f"study {name}" if progress else False


def run_tradeoff(size: TradeoffSize, out: Path | None = None, *, client=None,
                 progress: bool = True, runner: Callable | None = None) -> StudyResult:
    """Run the trade-off sweeps (one per cut-off scale), join them, reduce them."""
    import xarray as xr

    from .sweep_file import design_points, parse_sweep, point_settings

    run = runner or _run
    t0 = time.perf_counter()
    specs, parts, settings = [], [], []
    for s in size.cutoff_scales:
        spec = parse_sweep(tradeoff_sweep_text(size, s))
        specs.append(spec)
        sub = None if out is None else Path(out) / f"tradeoff_cutoff_{s:g}"
        ds = run(spec, sub, client, _bar(progress, f"tradeoff (cut-off scale {s:g})"))
        parts.append(ds.drop_dims("task", errors="ignore"))
        settings.extend(point_settings(spec, p)[0] for p in design_points(spec))
    ds = xr.concat(parts, dim="point")
    ds = ds.assign_coords(point=np.arange(ds.sizes["point"]))
    sensors = {c: CASES[c].sensor for c in size.cases}
    tables = tradeoff_tables(ds, size, settings, sensors)
    return StudyResult("tradeoff", size, ds, specs, tables, time.perf_counter() - t0, {})


def run_verdicts(size: VerdictSize, out: Path | None = None, *, client=None,
                 progress: bool = True, runner: Callable | None = None) -> StudyResult:
    """Run the one-at-a-time verdict sweep and tabulate its verdicts."""
    from .sweep_file import design_points, parse_sweep

    run = runner or _run
    t0 = time.perf_counter()
    spec = parse_sweep(verdict_sweep_text(size))
    ds = run(spec, None if out is None else Path(out) / "verdicts", client,
             _bar(progress, "verdicts"))
    labels = oat_labels(design_points(spec))
    table = verdict_table(ds, labels)
    return StudyResult("verdicts", size, ds, [spec], table, time.perf_counter() - t0, {})


def run_mismatch(size: MismatchSize, out: Path | None = None, *, client=None,
                 progress: bool = True, runner: Callable | None = None,
                 linear: bool = True) -> StudyResult:
    """Run the mismatch grid, reduce it, and compute the linear stability on its grid."""
    from .sweep_file import parse_sweep

    run = runner or _run
    t0 = time.perf_counter()
    spec = parse_sweep(mismatch_sweep_text(size))
    ds = run(spec, None if out is None else Path(out) / "mismatch", client,
             _bar(progress, "mismatch"))
    start = spec.base_settings.steady_state_start
    maps = mismatch_maps(ds, size.case, [horizon_metric(m, size.duration, start)
                                         for m in MISMATCH_METRICS])
    t1 = time.perf_counter()
    extra = {"sweep_time": t1 - t0}
    if linear:
        extra["linear"] = linear_stability(spec.base_settings, maps.dm, maps.dJ)
    extra["linear_time"] = time.perf_counter() - t1
    return StudyResult("mismatch", size, ds, [spec], maps, time.perf_counter() - t0, extra)


def run_interaction(size: InteractionSize, out: Path | None = None, *, client=None,
                    progress: bool = True, runner: Callable | None = None) -> StudyResult:
    """Run the bandwidth x centre-of-pressure grid and map each observer law's paired
    orientation-error ratio to the reference."""
    from .sweep_file import parse_sweep

    run = runner or _run
    t0 = time.perf_counter()
    spec = parse_sweep(interaction_sweep_text(size))
    ds = run(spec, None if out is None else Path(out) / "interaction", client,
             _bar(progress, "interaction"))
    metric = horizon_metric(size.metric, size.duration, spec.base_settings.steady_state_start)
    maps = interaction_maps(ds, size, metric)
    return StudyResult("interaction", size, ds, [spec], maps, time.perf_counter() - t0, {})


def run_studies(out: Path | str | None = None, *, client=None, preset: str = "report",
                progress: bool = True, sizes: dict | None = None,
                workers: int | None = None) -> dict[str, StudyResult]:
    """Run the studies (``STUDIES``) on one Dask client and return what their writers need.

    Parameters
    ----------
    out : directory for the sweeps' Zarr stores (None: kept in memory only).
    client : a ``dask.distributed.Client`` shared by the sweeps (None: a LocalCluster of
        ``workers`` processes, started once here and closed after).
    preset : ``"report"``, ``"cluster"`` or ``"quick"`` (sizes of every study).
    progress : progress with ETA on stderr.
    sizes : per study (``"tradeoff"``, ``"interaction"``, ``"verdicts"``, ``"mismatch"``) a
        size replacing the preset's (tests, custom runs).
    workers : with a client, how many of its workers to use (default all); without one,
        the LocalCluster's worker processes (default one per core), 0 running the tasks in
        this process without a cluster (no start-up: the cheapest for tiny sweeps). The
        results do not depend on it.

    Returns
    -------
    ``{"tradeoff": StudyResult, "interaction": ..., "verdicts": ..., "mismatch": ...,
    "wall_time": seconds}``.
    """
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {', '.join(PRESETS)}, got {preset!r}")
    if workers is not None and (isinstance(workers, bool) or not is_integer(workers)
                                or workers < 0):
        raise ValueError(f"workers must be an integer >= 0, got {workers!r}")
    if workers == 0 and client is not None:
        raise ValueError("workers: 0 runs the tasks in this process, without a cluster; "
                         "give no client with it, got 0")
    chosen = {k: _preset(k, preset) for k in STUDIES}
    kinds = {"tradeoff": TradeoffSize, "interaction": InteractionSize, "verdicts": VerdictSize,
             "mismatch": MismatchSize}
    for key, value in (sizes or {}).items():
        if key not in kinds:
            raise ValueError(f"sizes: unknown study {key!r} (known: {', '.join(kinds)})")
        if not isinstance(value, kinds[key]):
            raise ValueError(f"sizes[{key!r}] must be a {kinds[key].__name__}, got {value!r}")
        chosen[key] = value
    out = None if out is None else Path(out)
    t0 = time.perf_counter()
    with contextlib.ExitStack() as stack:
        from .sweep import run_sweep, sweep_client

        if client is None and workers != 0:
            client = stack.enter_context(sweep_client(workers=workers))
            workers = None  # every worker of the cluster started for these sweeps

        def runner(spec, sub, client, progress):
            return run_sweep(spec, sub, client=client, workers=workers, progress=progress)

        runs = {"tradeoff": run_tradeoff, "interaction": run_interaction,
                "verdicts": run_verdicts, "mismatch": run_mismatch}
        results = {k: runs[k](chosen[k], out, client=client, progress=progress, runner=runner)
                   for k in STUDIES}
    results["wall_time"] = time.perf_counter() - t0
    return results


def sizes_of(size) -> dict:
    """A size dataclass as plain data (for the section's parameter lines)."""
    return {f.name: getattr(size, f.name) for f in fields(size)}
