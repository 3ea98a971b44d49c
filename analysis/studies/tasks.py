"""One task of a sweep: whole realisations of one design point on the fast engine.

A task holds every controller of its (case, rep) realisations together, so the wrench
differences of a realisation stay in one task. Its numbers depend on the point's settings,
the cases and their streams only (seeded by (seed, case index, realisation) as in the
campaign), never on the other lanes of its batch: a point's tasks equal ``run_campaign``
with its settings, bit for bit, whatever the task size. ``worker_task`` is what a Dask
worker runs; this module imports only the fast engine and the campaign's columns.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from indindo.blocks.parameters import Case, Settings
from indindo.diagrams.metrics import (APPLIED_WRENCH_METRICS, LOSS_METRICS, METRICS,
                                      VEHICLE_METRICS)

from ..campaign.cases import PAPER_PAIR
from ..campaign.run import is_lost, value_columns

__all__ = ["run_task", "variables", "worker_task"]


def variables(reference: str) -> tuple[str, ...]:
    """The data variables over (point, case, controller, rep): the campaign's metric
    columns (``metric_columns(reference)`` without case, controller, rep)."""
    return value_columns(reference) + ("diverged", "diverged_at", "lost")


def run_task(settings: Settings, lanes: Sequence[tuple[Case, int, int, int]],
             controllers: Sequence[str], reference: str) -> np.ndarray:
    """The metric columns of whole realisations, as ``run_campaign`` computes them.

    Parameters
    ----------
    settings : the point's settings.
    lanes : per realisation ``(case, case index, rep, seed)``.
    controllers : the point's controllers (every one runs every realisation).
    reference : the controller of ``rms_dw_vs_<reference>``.

    Returns
    -------
    (n_realisations, n_controllers, n_variables) array, variables in ``variables(reference)``
    order (``diverged`` and ``lost`` as 1.0 / 0.0).
    """
    from indindo.diagrams.fast import Lane, run_lanes

    nc = len(controllers)
    batch = [Lane(ctrl, case, index, rep, seed) for case, index, rep, seed in lanes
             for ctrl in controllers]
    res = run_lanes(batch, settings, reference=reference)
    paper_dw: dict[int, float] = {}       # realisation -> RMS(w_indi - w_ndi_ndo)
    vs_reference: dict[int, float] = {}   # lane -> RMS(w_lane - w_reference)
    for (a, b), value in res.pair_rms_dw.items():
        vs_reference[b] = value
        if {batch[a].controller, batch[b].controller} == set(PAPER_PAIR):
            paper_dw[a // nc] = value
    has_pair = all(c in controllers for c in PAPER_PAIR)
    if has_pair and reference not in PAPER_PAIR:
        # as the campaign: the pair again against INDI, on the same streams, for rms_dw
        which = [i for i, ln in enumerate(batch) if ln.controller in PAPER_PAIR]
        again = run_lanes([batch[i] for i in which], settings, reference=PAPER_PAIR[0])
        for (a, _b), value in again.pair_rms_dw.items():
            paper_dw[which[a] // nc] = value
    names = variables(reference)
    out = np.full((len(lanes), nc, len(names)), math.nan)
    for i, ln in enumerate(batch):
        m, t_div = res.metrics[i], res.diverged_at[i]
        row = [float(m[k]) for k in METRICS]
        row.append(float(paper_dw.get(i // nc, math.nan)) if ln.controller in PAPER_PAIR
                   else math.nan)
        if ln.controller == reference:
            row.append(math.nan if t_div is not None else 0.0)
        else:
            row.append(float(vs_reference.get(i, math.nan)))
        row += [float(m[k]) for k in VEHICLE_METRICS + APPLIED_WRENCH_METRICS]
        row += [float(m[k]) for k in LOSS_METRICS]
        row += [1.0 if t_div is not None else 0.0, math.nan if t_div is None else float(t_div)]
        row.append(1.0 if is_lost({"off_track_time": m["off_track_time"],
                                   "diverged": t_div is not None}) else 0.0)
        out[i // nc, i % nc] = row
    return out


def worker_task(settings, lanes, controllers, reference) -> np.ndarray:
    """``run_task`` in a Dask worker: numba held to one thread (one per worker process)."""
    import numba

    numba.set_num_threads(1)
    return run_task(settings, lanes, controllers, reference)
