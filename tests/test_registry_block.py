"""``registry.Block``: a python-control block declared by its name and number of states,
built on demand and checked against its declaration; ``Part`` reads either kind."""

import pytest

from indindo.blocks.filters import differentiator, low_pass
from indindo.diagrams.registry import Block, Part, build

TS = 1e-4


def test_a_block_builds_its_factorys_system_under_its_name():
    system = Block("acc_filter", 3, low_pass, 30.0, TS, 3, input="acc_meas",
                   output="acc_f").build()
    assert (system.name, system.nstates, system.input_labels[0]) == ("acc_filter", 3,
                                                                     "acc_meas[0]")


def test_a_block_whose_system_has_other_states_is_refused_when_built():
    block = Block("gyro_diff", 6, differentiator, TS, 3)
    with pytest.raises(ValueError, match="'gyro_diff' declares 6 states, its system has 3"):
        block.build()


def test_a_block_whose_factory_renames_it_is_refused_when_built():
    block = Block("gyro_diff", 3, lambda *a, name: differentiator(TS, 3, name="other"))
    with pytest.raises(ValueError, match="its factory named the system 'other'"):
        block.build()


@pytest.mark.parametrize("nstates", [-1, 1.5, True, "3"])
def test_a_block_needs_a_whole_number_of_states(nstates):
    with pytest.raises(ValueError, match="nstates of block 'b' must be an integer >= 0"):
        Block("b", nstates, differentiator)


def test_a_block_needs_a_name():
    with pytest.raises(ValueError, match="name of a block must be a non-empty string"):
        Block("", 3, differentiator)


def test_a_block_needs_a_factory():
    with pytest.raises(ValueError, match="factory of block 'b' must be callable"):
        Block("b", 3, None)


def test_declaring_builds_nothing():
    calls = []
    Block("b", 3, lambda *a, **k: calls.append(a))
    assert calls == []


def test_a_part_reads_name_and_states_of_a_declared_block_or_a_built_system():
    declared = Part(Block("gyro_diff", 3, differentiator, TS, 3), {})
    built = Part(differentiator(TS, 3, name="gyro_diff"), {})
    assert [(p.name, p.nstates) for p in (declared, built)] == [("gyro_diff", 3)] * 2


def test_build_leaves_a_built_system_as_it_is():
    system = differentiator(TS, 3, name="gyro_diff")
    assert build(system) is system
