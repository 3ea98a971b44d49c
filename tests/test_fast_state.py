"""The fast engine's lane-state layout and initial states (``diagrams.fast.state``).

The layout is derived from the loop's declared blocks, without python-control; here it is
checked against the layout python-control gives the built loop (``loop.syslist``, each
block's ``nstates``), for every registered law under every vehicle option set.
"""

import numpy as np
import pytest

from indindo.blocks.parameters import CASES, Settings
from indindo.blocks.vehicle import (REALISTIC_VEHICLE, Latency, RotorDynamics, RotorLimits,
                                    VehicleOptions)
from indindo.diagrams import registry
from indindo.diagrams.fast.layout import EXOGENOUS, N_EXO
from indindo.diagrams.fast.state import initial_loop_state, lane_layout
from indindo.diagrams.loops import chain_initialisers, loop_initial_state, make_loop

#: every vehicle option alone, all of them at once, and the realistic preset
VEHICLES = {
    "paper": VehicleOptions(),
    "rotor_limits": VehicleOptions(rotor_limits=RotorLimits()),
    "rotors_measured": VehicleOptions(rotor_dynamics=RotorDynamics()),
    "rotors_modelled": VehicleOptions(
        rotor_dynamics=RotorDynamics(feedback="modelled", nominal_time_constant=0.02)),
    "rotors_commanded": VehicleOptions(rotor_dynamics=RotorDynamics(feedback="commanded")),
    "specific_force": VehicleOptions(specific_force=True),
    "imu_latency": VehicleOptions(latency=Latency(imu_samples=3)),
    "command_latency": VehicleOptions(latency=Latency(command_samples=2)),
    "all_on": VehicleOptions(rotor_limits=RotorLimits(), rotor_dynamics=RotorDynamics(),
                             specific_force=True,
                             latency=Latency(imu_samples=2, command_samples=1)),
    "realistic": REALISTIC_VEHICLE,
}
#: the model options that change a law's chain or its feedback
OPTIONS = {"default": {}, "no_sync": {"synchronize": False},
           "noisy_feedback": {"noisy_state_feedback": True}}
CASE = CASES["combined_stress"]


def _settings(vehicle: str, options: str) -> Settings:
    return Settings().with_vehicle(VEHICLES[vehicle]).with_options(**OPTIONS[options])


def _loop_layout(loop) -> tuple[int, dict]:
    """``(n_states, {block: slice})`` as python-control lays out the built loop."""
    blocks, offset = {}, 0
    for block in loop.syslist:
        if block.nstates:
            blocks[block.name] = slice(offset, offset + block.nstates)
            offset += block.nstates
    return loop.nstates, blocks


@pytest.mark.parametrize("options", list(OPTIONS))
@pytest.mark.parametrize("vehicle", list(VEHICLES))
@pytest.mark.parametrize("controller", registry.keys())
def test_declared_layout_is_the_python_control_loops(controller, vehicle, options):
    settings = _settings(vehicle, options)
    layout = lane_layout(controller, settings)
    loop = make_loop(controller, settings, CASE)
    assert (layout.n_states, layout.blocks) == _loop_layout(loop)


@pytest.mark.parametrize("controller", registry.keys())
def test_law_part_holds_exactly_the_chains_blocks_last(controller):
    settings = _settings("all_on", "default")
    layout = lane_layout(controller, settings)
    in_law = [name for name, where in layout.blocks.items() if where.start >= layout.c0]
    assert (in_law, layout.c1) == (list(chain_initialisers(registry.get(controller), settings,
                                                           CASE)), layout.n_states)


@pytest.mark.parametrize("vehicle", ["paper", "all_on"])
@pytest.mark.parametrize("controller", registry.keys())
def test_initial_state_is_the_python_control_loops(controller, vehicle):
    # the same values, in the same order, as loops.loop_initial_state (exactly)
    settings = _settings(vehicle, "default")
    rng = np.random.default_rng(7)
    v_wind, d_ext, n_acc, n_gyro = (rng.normal(size=3), rng.normal(size=6),
                                    rng.normal(size=3), rng.normal(size=3))
    exo = np.zeros(N_EXO)
    for name, value in (("v_wind", v_wind), ("d_ext", d_ext), ("n_acc", n_acc),
                        ("n_gyro", n_gyro)):
        exo[EXOGENOUS.slice(name)] = value
    loop = make_loop(controller, settings, CASE)
    expected = loop_initial_state(loop, settings, CASE, v_wind, n_acc, n_gyro, d_ext,
                                  controller=controller)
    np.testing.assert_array_equal(initial_loop_state(controller, settings, CASE, exo),
                                  expected)
