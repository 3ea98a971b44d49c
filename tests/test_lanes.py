"""Lane views (MODEL.md S10): they index one lane of a block like the kernels' own arrays."""

import numpy as np
import pytest
from indindo.blocks._jit import driver

from indindo.blocks.filters import low_pass_step
from indindo.diagrams.lanes import (LANE_BLOCK, lane_matrix, lane_vector, uniform_matrix,
                                    uniform_vector)

B = LANE_BLOCK


@driver
def _vector_reads(block, offset):
    v = lane_vector(block, offset, 20)
    return v[5], v[2:9][1], v[2:9].shape[0], len(v), v[18:40].shape[0]


@driver
def _matrix_reads(block, offset):
    m = lane_matrix(block, offset, 4, 3)
    return m[1, 2], m[2][0], m[3, 1:3][1], m.shape[0], m.shape[1]


@driver
def _uniform_reads(data):
    v = uniform_vector(data, 4, 6)
    m = uniform_matrix(data, 10, 2, 3)
    return v[2], m[1, 2], m[1][0]


@driver
def _writes(block, offset, value):
    lane_vector(block, offset, 20)[4] = value
    lane_matrix(block, offset, 4, 3)[2, 1] = 2.0 * value


@driver
def _low_pass_on_lanes(block, phi):
    for lane in range(B):
        low_pass_step(lane_vector(block, lane, 3), lane_vector(block, 3 * B + lane, 3), phi,
                      lane_vector(block, 6 * B + lane, 3))


def test_a_lane_vector_element_i_is_at_offset_plus_i_lane_blocks():
    block = np.arange(30.0 * B)
    assert _vector_reads(block, 3)[0] == 3 + 5 * B


def test_a_slice_of_a_lane_vector_starts_at_its_first_component():
    block = np.arange(30.0 * B)
    assert _vector_reads(block, 3)[1] == 3 + 3 * B


def test_a_slice_of_a_lane_vector_has_the_slice_length():
    block = np.arange(30.0 * B)
    assert _vector_reads(block, 3)[2:4] == (7, 20)


def test_a_slice_past_the_end_is_clipped_like_numpy():
    block = np.arange(30.0 * B)
    assert _vector_reads(block, 3)[4] == 2


def test_a_lane_matrix_element_is_row_major_in_lane_blocks():
    block = np.arange(30.0 * B)
    assert _matrix_reads(block, 1)[0] == 1 + (1 * 3 + 2) * B


def test_a_row_of_a_lane_matrix_is_a_lane_vector_of_the_row():
    block = np.arange(30.0 * B)
    assert _matrix_reads(block, 1)[1:3] == (1 + (2 * 3) * B, 1 + (3 * 3 + 2) * B)


def test_a_lane_matrix_has_its_shape():
    block = np.arange(30.0 * B)
    assert _matrix_reads(block, 1)[3:] == (4, 3)


def test_uniform_views_read_contiguous_numbers():
    data = np.arange(20.0)
    assert _uniform_reads(data) == (6.0, 15.0, 13.0)


def test_writes_through_lane_views_land_where_reads_find_them():
    block = np.zeros(30 * B)
    _writes(block, 2, 1.5)
    expected = np.zeros(30 * B)
    expected[2 + 4 * B], expected[2 + 7 * B] = 1.5, 3.0
    np.testing.assert_array_equal(block, expected)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_kernel_on_lane_views_is_bitwise_the_kernel_on_each_lane(seed):
    """The same kernel, on a block's lanes and on plain arrays: equal to the last bit."""
    rng = np.random.default_rng(seed)
    block = np.zeros(9 * B)
    block[:6 * B] = rng.normal(size=6 * B)
    phi = 0.8731
    _low_pass_on_lanes(block, phi)
    out = np.zeros(3)
    for lane in range(B):
        low_pass_step(block[lane:3 * B:B].copy(), block[3 * B + lane:6 * B:B].copy(), phi, out)
        np.testing.assert_array_equal(block[6 * B + lane::B], out)  # atol = rtol = 0
