"""A sweep's plan: its points and tasks, cut before any work."""

import pytest

from indindo.analysis.studies.plan import plan_sweep
from indindo.analysis.studies.sweep_file import parse_sweep
from sweep_text import SPEC_TEXT


SPEC = parse_sweep(SPEC_TEXT)


def test_small_tasks_cut_realisations_apart():
    # the test of task-size independence needs a layout that differs: 3 lanes a task holds
    # one realisation of two or three controllers, the default holds a whole point
    assert (len(plan_sweep(SPEC, 3).tasks), len(plan_sweep(SPEC).tasks)) == (12, 4)


def test_task_size_below_a_realisation_is_refused():
    with pytest.raises(ValueError, match=r"^--task-lanes: .* needs at least 3 lanes, got 2$"):
        plan_sweep(SPEC, 2)
