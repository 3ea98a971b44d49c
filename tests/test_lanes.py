"""Lane views and the block plant step (MODEL.md S10)."""

import numpy as np
from numba import njit

from indindo.blocks.plant import plant_step
from indindo.diagrams.fast import PLANT_BLOCK_ROWS, fly_block, plant_blocks, shared_parameters
from indindo.diagrams.lanes import LANE_BLOCK, lane_view
from indindo.blocks.parameters import DEFAULT_SETTINGS

B = LANE_BLOCK


@njit(cache=False)
def _read(block, lane):
    v = lane_view(block, lane)
    m = lane_view(block, lane, 3)
    return v[5], v[2:9][1], m[1, 2], m[2][0]


@njit(cache=False)
def _write(block, lane, value):
    v = lane_view(block, lane)
    v[4] = value
    lane_view(block, lane, 3)[2, 1] += value


def _random_block(n_lanes, seed=0):
    """Plant arrays of one block with ``n_lanes`` random lanes, and the lanes' own arrays."""
    rng = np.random.default_rng(seed)
    plants = [a[0] for a in plant_blocks(1)]
    lanes = []
    for lane in range(n_lanes):
        x = np.concatenate([rng.normal(size=6) * 0.3, np.eye(3).ravel(),
                            rng.normal(size=3) * 0.2])
        wrench = np.concatenate([[0.1, -0.2, 20.0], rng.normal(size=3) * 0.01])
        wind, d_ext = rng.normal(size=3), rng.normal(size=6) * 0.1
        J = np.diag([0.02, 0.03, 0.04]) * (1.0 + 0.2 * rng.random())
        body = (2.0 + rng.random(), 0.1 + rng.random(), J, np.linalg.inv(J))
        for row, value in zip((0, 1, 2, 3), (x, wrench, wind, d_ext)):
            plants[row][lane::B][:value.size] = value
        plants[6][lane], plants[7][lane] = body[0], body[1]
        plants[8][lane::B], plants[9][lane::B] = body[2].ravel(), body[3].ravel()
        lanes.append((x, wrench, wind, d_ext) + body)
    return tuple(plants), lanes


def _scalar_step(lane, c):
    x, wrench, wind, d_ext, mass, drag, J, J_inv = lane
    out = np.zeros(18)
    plant_step(x, wrench, wind, d_ext, mass, J, J_inv, drag, c.r_cp, c.gravity,
               c.sample_time, np.zeros((5, 18)), out)
    return out


def test_a_lane_view_reads_component_i_of_its_lane_at_i_times_the_block():
    block = np.arange(20.0 * B)
    assert _read(block, 3) == (5 * B + 3, 3 * B + 3, 5 * B + 3, 6 * B + 3)


def test_a_lane_view_writes_only_its_lane():
    block = np.zeros(12 * B)
    _write(block, 7, 2.5)
    expected = np.zeros(12 * B)
    expected[4 * B + 7] = 2.5
    expected[7 * B + 7] = 2.5
    assert np.array_equal(block, expected)


def test_the_block_plant_step_is_bitwise_the_scalar_plant_step_of_every_lane():
    c = shared_parameters(DEFAULT_SETTINGS)
    plants, lanes = _random_block(B)
    fly_block(B, c, plants)
    got = np.array([plants[5][lane::B] for lane in range(B)])
    assert np.array_equal(got, np.array([_scalar_step(ln, c) for ln in lanes]))  # atol=0


def test_a_partial_block_steps_its_first_lanes_bitwise_and_no_other():
    c = shared_parameters(DEFAULT_SETTINGS)
    plants, lanes = _random_block(5, seed=1)
    fly_block(5, c, plants)
    got = np.array([plants[5][lane::B] for lane in range(B)])
    expected = np.zeros((B, 18))
    expected[:5] = [_scalar_step(ln, c) for ln in lanes]
    assert np.array_equal(got, expected)  # atol=0


def test_the_plant_arrays_hold_their_rows_of_every_lane_of_every_block():
    shapes = [a.shape for a in plant_blocks(3)]
    assert shapes == [(3, rows * B) for rows in PLANT_BLOCK_ROWS]
