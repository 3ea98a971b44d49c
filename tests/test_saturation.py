"""Saturation without wind-up (MODEL.md S16.10), in the fast engine.

Every registered law hovers on the rotor-limited vehicle (thrust-to-weight 2.5) and takes a
lateral force step that the rotor box cannot balance (the tilted rotors give little
lateral force at level attitude): the demand ``F^-1 w`` leaves the box for the whole step
and after it, while the vehicle drifts and comes back. Once the demand is back inside the
box, a law that does not wind up returns to its hover point in the time its gains take;
``ndi``, which has no state beyond the plant's, sets that time, and the laws with an
estimator must not need longer.
"""

import numpy as np
import pytest

from indindo.blocks.parameters import PAPER_CASES, Lissajous, Settings
from indindo.blocks.vehicle import RotorLimits, VehicleOptions
from indindo.diagrams import registry
from indindo.diagrams.fast import Lane, run_lanes
from indindo.diagrams.metrics import rotor_box

#: hover at (0, 0, 0.8) m on the rotor-limited vehicle, 6 s
SETTINGS = Settings(reference=Lissajous(amplitude_x=0.0, amplitude_y=0.0),
                    initial_position=(0.0, 0.0, 0.8), duration=6.0).with_vehicle(
                        VehicleOptions(rotor_limits=RotorLimits()))
#: the external force step along world x [N] and its start and end [s]
STEP_FORCE, STEP_START, STEP_END = 4.0, 1.0, 2.0
#: the position error a recovered law stays within [m]
RECOVERED = 0.05
#: measured: every law is back within RECOVERED 1.63 s (indi) to 1.68 s (ndi) after its
#: demand last leaves the box (at 2.97 s to 3.07 s); bound with margin
RECOVERY_TIME = 2.0
#: and within this of ndi's recovery time [s] (measured: at most 0.05 s)
RECOVERY_SPREAD = 0.15


@pytest.fixture(scope="module")
def clipped():
    n, ts = SETTINGS.n_steps, SETTINGS.sample_time
    d_ext = np.zeros((n, 6))
    d_ext[round(STEP_START / ts):round(STEP_END / ts), 0] = STEP_FORCE
    laws = registry.keys()
    result = run_lanes([Lane(law, PAPER_CASES[0], 0, 0, 0, record=True) for law in laws],
                       SETTINGS, d_ext=d_ext)
    box = rotor_box(SETTINGS)
    out = {}
    for i, law in enumerate(laws):
        run = result.runs[i]
        u_dem = run["w"] @ box.F_inv.T
        outside = ((u_dem < box.lower) | (u_dem > box.upper)).any(axis=1)
        off = np.linalg.norm(run["e_p"], axis=1) > RECOVERED
        out[law] = (run, outside, off)
    return out


def _last(flags):
    return np.flatnonzero(flags).max() * SETTINGS.sample_time


def test_the_step_drives_every_law_outside_the_box(clipped):
    k0, k1 = (round(t / SETTINGS.sample_time) for t in (STEP_START, STEP_END))
    shares = {law: float(outside[k0:k1].mean()) for law, (_, outside, _) in clipped.items()}
    assert all(share > 0.5 for share in shares.values()), shares


def test_the_demand_returns_inside_the_box(clipped):
    last = {law: _last(outside) for law, (_, outside, _) in clipped.items()}
    assert all(STEP_END < t < SETTINGS.duration - RECOVERY_TIME for t in last.values()), last


def test_no_run_diverges_under_the_clipped_step(clipped):
    assert all(run.diverged_at is None for run, _, _ in clipped.values())


def test_every_law_recovers_within_the_stated_time_after_the_demand_is_inside(clipped):
    times = {law: _last(off) - _last(outside) for law, (_, outside, off) in clipped.items()}
    assert all(0.0 < t <= RECOVERY_TIME for t in times.values()), times


def test_no_estimator_needs_longer_than_ndi_to_recover(clipped):
    times = {law: _last(off) - _last(outside) for law, (_, outside, off) in clipped.items()}
    assert all(t <= times["ndi"] + RECOVERY_SPREAD for t in times.values()), times
