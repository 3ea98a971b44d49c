"""The compiled PCG64 streams against NumPy's generator, bit for bit (exact equality)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from indindo.blocks import pcg64

N_LONG = 1_000_000  # normals: about 7000 wedge and 600 tail rejections


def test_stream_state_is_default_rng_state_of_the_realisation_key():
    entropy = [11, 3, 2, 1]
    assert np.array_equal(pcg64.stream_state(entropy),
                          pcg64.generator_state(np.random.default_rng(entropy)))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(min_value=0, max_value=2**130), min_size=1, max_size=9))
def test_stream_state_matches_numpy_for_any_entropy(entropy):
    assert np.array_equal(pcg64.stream_state(entropy),
                          pcg64.generator_state(np.random.default_rng(entropy)))


def test_stream_states_are_the_states_of_each_stream_of_a_key():
    expect = [pcg64.generator_state(np.random.default_rng([7, 2, 5, j])) for j in range(3)]
    assert np.array_equal(pcg64.stream_states([7, 2, 5], 3), np.array(expect))


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(*[st.integers(min_value=0, max_value=2**32 - 1)] * 3), min_size=1,
                max_size=6))
def test_many_stream_states_are_the_stream_states_of_each_prefix(prefixes):
    expect = np.array([pcg64.stream_states(p, 3) for p in prefixes])
    assert np.array_equal(pcg64.many_stream_states(np.array(prefixes, np.int64), 3), expect)


def test_many_stream_states_refuse_a_prefix_of_two_words():
    message = r"prefixes must be integers in \[0, 2\^32\), got 4294967296"
    with pytest.raises(ValueError, match=message):
        pcg64.many_stream_states(np.array([[1, 2**32, 0]]), 3)


def test_lcg_step_is_the_128_bit_multiply_add():
    s, inc = (2**127 + 12345) | 7, (2**100 + 99) | 1
    state = np.array([s >> 64, s & pcg64.MASK64, inc >> 64, inc & pcg64.MASK64], np.uint64)
    pcg64.next_uint64(state)
    expect = (s * pcg64.PCG64_MULTIPLIER + inc) % 2**128
    assert (int(state[0]) << 64 | int(state[1])) == expect


@pytest.fixture(scope="module")
def long_draw():
    rng = np.random.default_rng([5, 1, 2, 0])
    state = pcg64.generator_state(rng)
    out = np.empty((N_LONG // 2, 2))
    pcg64.normals(state, 1.0, out)
    return out, rng.standard_normal((N_LONG // 2, 2)), state, rng


def test_normals_are_numpys_standard_normals(long_draw):
    out, expect, _, _ = long_draw
    assert np.array_equal(out, expect)


def test_long_draw_reaches_the_ziggurat_tail(long_draw):
    # the tail branch (layer 0, |z| > r) is exercised, so its equality above is tested
    assert np.sum(np.abs(long_draw[1]) > pcg64.ziggurat_nor_r) > 100


def test_state_after_a_draw_is_numpys(long_draw):
    _, _, state, rng = long_draw
    assert np.array_equal(state, pcg64.generator_state(rng))


def test_scaled_normals_are_the_scale_times_numpys():
    rng = np.random.default_rng([0, 4, 1, 2])
    state = pcg64.generator_state(rng)
    out = np.empty((1000, 3))
    pcg64.normals(state, 0.037, out)
    assert np.array_equal(out, 0.037 * rng.standard_normal((1000, 3)))


def test_chunked_draws_equal_one_draw():
    a, b = pcg64.stream_state([3, 1, 0, 2]), pcg64.stream_state([3, 1, 0, 2])
    whole = np.empty((300, 3))
    pcg64.normals(a, 1.0, whole)
    parts = np.empty((300, 3))
    for k in range(0, 300, 70):
        pcg64.normals(b, 1.0, parts[k:k + 70])
    assert np.array_equal(whole, parts)


def test_normals_fill_a_strided_view_row_by_row():
    rng = np.random.default_rng([8, 0, 0, 1])
    state = pcg64.generator_state(rng)
    buf = np.zeros((50, 15))
    pcg64.normals(state, 2.0, buf[:, 9:12])
    assert np.array_equal(buf[:, 9:12], 2.0 * rng.standard_normal((50, 3)))


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(min_value=0, max_value=2**64), min_size=1, max_size=5),
       st.integers(min_value=0, max_value=400))
def test_normals_match_numpy_for_any_stream_and_length(entropy, n):
    state = pcg64.stream_state(entropy)
    out = np.empty((n, 1))
    pcg64.normals(state, 1.0, out)
    assert np.array_equal(out[:, 0], np.random.default_rng(entropy).standard_normal(n))


def test_python_lcg_step_equals_the_compiled_one():
    words = (np.uint64(0x0123456789ABCDEF), np.uint64(0xFEDCBA9876543210),
             np.uint64(0x1111), np.uint64(0x2223))
    state = np.array(words, np.uint64)
    pcg64.next_uint64(state)
    assert pcg64._lcg128_python(*words) == (state[0], state[1])


def test_negative_entropy_is_refused_by_name():
    with pytest.raises(ValueError, match="entropy must be non-negative integers, got -1"):
        pcg64.entropy_words([3, -1])


def test_generator_state_refuses_another_bit_generator():
    with pytest.raises(ValueError, match="rng must draw from PCG64, got 'MT19937'"):
        pcg64.generator_state(np.random.Generator(np.random.MT19937(0)))
