"""The fast engine's layout tables against the kernels that read them.

Every table is contiguous and free of overlaps, its widths are the ones the engine and
the blocks use, the kernels read the slots where the tables put them, and no engine
source counts an offset by hand.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import indindo.diagrams.fast as fast_package
from indindo.blocks.parameters import DEFAULT_SETTINGS, Case
from indindo.blocks.plant import N_HELD, N_STATE
from indindo.blocks.rotors import BoxAllocator
from indindo.blocks.signals import signals
from indindo.blocks.vehicle import ROTOR_FEEDBACKS, RotorLimits
from indindo.diagrams import registry
from indindo.diagrams.block_engine import BlockLayout
from indindo.diagrams.fast import layout
from indindo.diagrams.loops import EXOGENOUS_INPUTS

TABLES = (layout.EXOGENOUS, layout.BODY, layout.HELD, layout.SIGNALS, layout.VEHICLE_SIGNALS)

ENGINE = Path(fast_package.__file__).parent
#: the engine's sources: the package, the lane blocks and their compile child, the loops'
#: first samples
SOURCES = sorted(ENGINE.glob("*.py")) + [ENGINE.parent / name for name in
                                         ("block_engine.py", "block_compile.py", "loops.py")]
#: offsets counted by hand: a slot's start plus a literal, a literal index into the
#: exogenous sample, the plant scratch's or the box scratch's shape, a feedback code
HAND_COUNTED = (r"S_VEHICLE\s*\+", r"_HELD\s*\+\s*\d", r"\bexo(_0)?\[[^\]]*\b(3|9|12|15)\b",
                r"\be\[\s*\d", r"\(5,\s*18\)", r"\(10,\s*6\)", r"feedback\s*==\s*\d",
                r"N_EXO\s*=\s*\d", r"S_REF\s*\+\s*\d", r"@njit\(")


@pytest.mark.parametrize("table", TABLES, ids=lambda t: t.name)
def test_each_slot_starts_where_the_one_before_it_ends(table):
    offsets = list(table.offsets.values())
    sizes = [size for _, size in table.slots]
    assert offsets[0] == table.start
    assert all(b == a + n for a, b, n in zip(offsets, offsets[1:], sizes))
    assert table.end == table.start + sum(sizes)


@pytest.mark.parametrize("table", TABLES, ids=lambda t: t.name)
def test_no_two_slots_of_a_table_share_an_element(table):
    covered = np.zeros(table.end, dtype=int)
    for name, _ in table.slots:
        covered[table.slice(name)] += 1
    assert covered[table.start:].tolist() == [1] * table.width


def test_the_exogenous_sample_is_the_loops_input_vector():
    assert signals(*layout.EXOGENOUS.slots) == EXOGENOUS_INPUTS
    assert layout.N_EXO == len(EXOGENOUS_INPUTS) == 21


def test_the_plant_block_holds_body_then_wrench_wind_and_external_wrench():
    assert (layout.BODY.width, layout.HELD.start, layout.HELD.width) == (N_STATE, N_STATE,
                                                                        N_HELD)
    assert layout.N_PLANT == N_STATE + N_HELD
    plant = fast_package.lane_layout("indi", DEFAULT_SETTINGS).blocks["plant"]
    assert plant == slice(0, layout.N_PLANT)


def test_the_signal_vector_is_the_common_outputs_then_the_engine_slots_then_the_law():
    assert layout.SIGNALS.slots == tuple(registry.COMMON_OUTPUTS) + registry.ENGINE_SIGNALS
    assert layout.SIGNALS.end == registry.S_OWN
    for name, where in (("p", registry.S_P), ("w", registry.S_W), ("u", registry.S_U),
                        ("Omega_fb", registry.S_OMEGA_FB), ("acc", registry.S_ACC),
                        ("ref", registry.S_REF), ("imu_raw_acc", registry.S_VEHICLE)):
        assert layout.SIGNALS.offset(name) == where


def test_the_vehicle_signals_are_the_tail_of_the_signal_vector():
    assert layout.VEHICLE_SIGNALS.start == registry.S_VEHICLE
    assert layout.VEHICLE_SIGNALS.end == registry.S_OWN
    assert layout.VEHICLE_SIGNALS.width == 43  # 3 + 3 + 3 + 3 + 6 + 6 + 6 + 13


def test_the_reference_slot_holds_one_reference_sample():
    out = np.zeros((2, layout.N_REF))
    fast_package.reference_chunk(0, 2, fast_package.shared_parameters(DEFAULT_SETTINGS), out)
    assert layout.N_REF == 24 and np.isfinite(out).all()


def test_the_box_scratch_is_the_box_allocators_and_then_the_pattern_row():
    box = BoxAllocator(DEFAULT_SETTINGS.platform, RotorLimits())
    rows, width = box.work.shape
    assert (layout.BOX_WORK_SHAPE, layout.BOX_PATTERN_ROW) == ((rows + 1, width), rows)
    assert layout.BOX_STATUS_SHAPE == box.status.shape


def test_a_block_lane_holds_the_layouts_widths():
    regions = dict(BlockLayout(n_x=40, c0=33, c1=40, n_y=120, n_u=6, structure=(),
                               uniform_shapes=()).lane_regions)
    assert regions["exo"] == layout.N_EXO
    assert regions["work"] == int(np.prod(layout.PLANT_WORK_SHAPE))


def test_the_feedback_codes_are_the_rotor_feedbacks_in_order():
    codes = (layout.FEEDBACK_MEASURED, layout.FEEDBACK_MODELLED, layout.FEEDBACK_COMMANDED)
    assert [ROTOR_FEEDBACKS[c] for c in codes] == ["measured", "modelled", "commanded"]


def test_the_plant_step_holds_the_wind_and_external_wrench_of_their_slots():
    """The kernels read the slots the table declares: one step holds exactly the sample's
    wind and external wrench (distinct values in every exogenous slot)."""
    x = fast_package.initial_loop_state("indi", DEFAULT_SETTINGS, Case("nominal"),
                                        np.zeros(layout.N_EXO))
    exo = 0.01 * np.arange(1.0, layout.N_EXO + 1)
    x_next = fast_package.fast_step("indi", DEFAULT_SETTINGS, Case("nominal"), x, exo)
    np.testing.assert_array_equal(x_next[layout.HELD.slice("v_wind")],
                                  exo[layout.EXOGENOUS.slice("v_wind")])
    np.testing.assert_array_equal(x_next[layout.HELD.slice("d_ext")],
                                  exo[layout.EXOGENOUS.slice("d_ext")])


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_no_engine_source_counts_an_offset_by_hand(path):
    text = path.read_text()
    if path.name == "layout.py":  # the tables themselves
        return
    found = [(pattern, line.strip()) for line in text.splitlines()
             for pattern in HAND_COUNTED if re.search(pattern, line)]
    assert found == []


def test_the_hand_counted_patterns_catch_what_they_name():
    lines = ("y[S_VEHICLE + 6:S_VEHICLE + 12]", "exo[9:12]", "exo[12:15]", "np.zeros((5, 18))",
             "if c.feedback == 1:", "N_EXO = 15", "x[W_HELD + 3]", "e[9 + i]",
             '@njit(cache=True)')
    assert all(any(re.search(p, line) for p in HAND_COUNTED) for line in lines)
    assert not any(re.search(p, "exo[EXO_N_ACC:EXO_N_ACC_END]") for p in HAND_COUNTED)


def test_an_unknown_slot_is_named_with_the_table():
    with pytest.raises(ValueError, match="slot table 'exo' has no slot 'wind'"):
        layout.EXOGENOUS.slice("wind")


def test_a_table_repeating_a_name_is_refused():
    with pytest.raises(ValueError, match="repeats a name"):
        layout.SlotTable("t", (("a", 1), ("a", 2)))
