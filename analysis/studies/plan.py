"""A sweep's plan: every design point's settings, cases and controllers, and its tasks.

``plan_sweep`` builds every point (checking it) and cuts the points' lanes into tasks for
the fast engine before any work: a task holds whole realisations of ONE point (every
controller of a (case, rep) together), at most ``task_lanes`` lanes, in the campaign's
order (cases in file order, realisations, controllers).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from indindo.blocks.parameters import Case, Settings

from ..campaign.cases import realisations
from .sweep_file import SweepSpec, design_points, point_controllers, point_settings

__all__ = ["DEFAULT_TASK_LANES", "Plan", "Task", "plan_sweep", "task_arguments"]

#: lanes per task by default: at 10 s horizons 6.4e6 lane-steps, seconds of work, so that
#: Dask's few milliseconds per task do not count; small enough to spread a point's
#: realisations over the workers
DEFAULT_TASK_LANES = 64


@dataclass(frozen=True)
class Task:
    """Whole realisations ``(case position, rep)`` of one design point."""

    index: int
    point: int
    realisations: tuple[tuple[int, int], ...]
    n_lanes: int
    n_steps: int

    @property
    def lane_steps(self) -> int:
        return self.n_lanes * self.n_steps


@dataclass
class Plan:
    """Every point's settings, cases and controllers, and the tasks, before any work."""

    spec: SweepSpec
    points: list[dict]
    settings: list[Settings]
    cases: list[list]                      # per point: CampaignCase per case position
    controllers: list[tuple[str, ...]]     # per point
    n_realisations: np.ndarray             # (point, case)
    controller_union: tuple[str, ...]
    n_rep: int
    tasks: list[Task]
    task_lanes: int

    @property
    def shape(self) -> tuple[int, int, int, int]:
        return (len(self.points), len(self.spec.cases), len(self.controller_union), self.n_rep)

    def seed_of(self, case: Case) -> int:
        return int(case.seed if case.seed is not None else self.spec.seed)


def plan_sweep(spec: SweepSpec, task_lanes: int | None = None) -> Plan:
    """Build every point and cut the lanes into tasks (checks everything, runs nothing).

    Raises
    ------
    ValueError
        A bad ``task_lanes`` (fewer lanes than the controllers of a realisation), or a
        point whose settings the dataclasses refuse.
    """
    task_lanes = DEFAULT_TASK_LANES if task_lanes is None else task_lanes
    if isinstance(task_lanes, bool) or not isinstance(task_lanes, int) or task_lanes < 1:
        raise ValueError(f"--task-lanes must be an integer >= 1, got {task_lanes!r}")
    points = design_points(spec)
    settings, cases, controllers = [], [], []
    for point in points:
        s, cc = point_settings(spec, point)
        settings.append(s)
        cases.append(cc)
        controllers.append(point_controllers(spec, point))
    union: list[str] = []
    for ctrls in controllers:
        union += [c for c in ctrls if c not in union]
    widest = max(len(c) for c in controllers)
    if task_lanes < widest:
        raise ValueError(f"--task-lanes: a task holds whole realisations ({widest} controllers "
                         f"each), so it needs at least {widest} lanes, got {task_lanes!r}")
    n_real = np.array([[realisations(cc.case, spec.reps) for cc in point_cases]
                       for point_cases in cases], dtype=np.int64).reshape(len(points),
                                                                          len(spec.cases))
    tasks: list[Task] = []
    for p, point_cases in enumerate(cases):
        per_task = task_lanes // len(controllers[p])
        plan = [(c, r) for c in range(len(point_cases)) for r in range(n_real[p, c])]
        for start in range(0, len(plan), per_task):
            chunk = tuple(plan[start:start + per_task])
            tasks.append(Task(len(tasks), p, chunk, len(chunk) * len(controllers[p]),
                              settings[p].n_steps))
    return Plan(spec, points, settings, cases, controllers, n_real, tuple(union),
                int(n_real.max()) if n_real.size else 1, tasks, task_lanes)


def task_arguments(plan: Plan, task: Task) -> tuple:
    """The arguments of ``tasks.run_task`` for ``task``: the point's settings, the lanes'
    (case, case index, rep, seed), the point's controllers and the reference."""
    p = task.point
    lanes = []
    for c, r in task.realisations:
        cc = plan.cases[p][c]
        lanes.append((cc.case, cc.index, r, plan.seed_of(cc.case)))
    return plan.settings[p], lanes, plan.controllers[p], plan.spec.reference
