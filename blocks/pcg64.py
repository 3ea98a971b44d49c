"""NumPy's random streams, compiled: ``default_rng(entropy).standard_normal`` bit for bit.

The exogenous inputs (MODEL.md S11) are the standard normals of
``numpy.random.default_rng([seed, c, r, j])``. This module computes the same numbers in
compiled code, so a lane's wind and noise cost a few nanoseconds per number and no Python
per stream:

- ``stream_state(entropy)``: the generator's state after seeding, by NumPy's
  ``SeedSequence`` (a pool of 4 32-bit words, hashed and mixed) and ``PCG64``'s seeding;
- ``normals(state, scale, out)``: ``out = scale * standard_normal(out.shape)``, by
  ``PCG64`` (a 128-bit linear congruential generator with the XSL-RR output) and NumPy's
  256-layer ziggurat, whose tables are NumPy's (numba ships them: ``numba.np.random``).

A state is four ``uint64``: the 128-bit LCG state (high, low word) and its increment
(high, low word), as ``generator_state`` reads them from a NumPy generator. The numbers
and the state after a draw are NumPy's exactly (``tests/test_pcg64.py`` compares them on
millions of draws, rejection branches included); ``math.exp`` and ``math.log1p`` of the
rare rejection steps are the C library's, as in NumPy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np
from numba.np.random._constants import (fi_double, ki_double, wi_double, ziggurat_nor_inv_r,
                                        ziggurat_nor_r)

from ._jit import driver, kernel, small_kernel

__all__ = ["PCG64_MULTIPLIER", "MASK64", "POOL_SIZE", "xsl_rr", "next_uint64", "next_double",
           "standard_normal", "normals", "seeded_state", "entropy_words", "stream_state",
           "stream_states", "many_stream_states", "generator_state"]

#: ``kernel`` with numba's runtime (``driver``): seeding keeps its pool in arrays of its own
_seeding = driver

#: PCG64's 128-bit multiplier, NumPy's ``PCG_DEFAULT_MULTIPLIER_128``
PCG64_MULTIPLIER = (2549297995355413924 << 64) + 4865540595714422341
MASK64 = 2**64 - 1
# SeedSequence's hash constants (NumPy's ``bit_generator.pyx``)
_INIT_A, _MULT_A, _INIT_B, _MULT_B = 0x43B0D7E5, 0x931E8875, 0x8B51F9DD, 0x58F38DED
_MIX_MULT_L, _MIX_MULT_R, _XSHIFT, _MASK32 = 0xCA01F9DD, 0x4973F715, 16, 0xFFFFFFFF
#: SeedSequence's pool of 32-bit words
POOL_SIZE = 4

_U = np.uint64
_WI, _KI, _FI = wi_double, ki_double, fi_double


def _lcg128_python(s_hi, s_lo, i_hi, i_lo):
    """``state * PCG64_MULTIPLIER + inc`` modulo 2^128 as (high, low) words, in Python."""
    s = (int(s_hi) << 64 | int(s_lo)) * PCG64_MULTIPLIER + (int(i_hi) << 64 | int(i_lo))
    return _U((s >> 64) & MASK64), _U(s & MASK64)


if numba.config.DISABLE_JIT:
    lcg128 = _lcg128_python
else:
    from llvmlite import ir
    from numba.core import types
    from numba.extending import intrinsic

    @intrinsic
    def lcg128(typingctx, s_hi, s_lo, i_hi, i_lo):
        """``state * PCG64_MULTIPLIER + inc`` modulo 2^128 as (high, low) words: one
        128-bit multiply-add in LLVM's integer arithmetic."""
        u64 = types.uint64
        sig = types.UniTuple(u64, 2)(u64, u64, u64, u64)

        def codegen(context, builder, signature, args):
            wide, word = ir.IntType(128), ir.IntType(64)

            def join(hi, lo):
                return builder.or_(builder.shl(builder.zext(hi, wide), ir.Constant(wide, 64)),
                                   builder.zext(lo, wide))

            s = builder.add(builder.mul(join(args[0], args[1]),
                                        ir.Constant(wide, PCG64_MULTIPLIER)),
                            join(args[2], args[3]))
            hi = builder.trunc(builder.lshr(s, ir.Constant(wide, 64)), word)
            return context.make_tuple(builder, signature.return_type,
                                      [hi, builder.trunc(s, word)])

        return sig, codegen


@small_kernel
def xsl_rr(hi, lo):
    """PCG64's output of the LCG state ``(hi, lo)``: its XSL-RR permutation, 64 bits."""
    v = hi ^ lo
    rot = hi >> _U(58)
    return (v >> rot) | (v << ((_U(64) - rot) & _U(63)))


@small_kernel
def next_uint64(state):
    """PCG64's next 64 random bits: one LCG step, then the XSL-RR output of the new state."""
    hi, lo = lcg128(state[0], state[1], state[2], state[3])
    state[0], state[1] = hi, lo
    return xsl_rr(hi, lo)


@small_kernel
def next_double(state):
    """A uniform double in [0, 1): the top 53 of the next 64 bits."""
    return float(next_uint64(state) >> _U(11)) * (1.0 / 9007199254740992.0)


@small_kernel
def _ziggurat_rectangle(r):
    """The ziggurat's draw from 64 random bits ``r``: 8 bits pick the layer, one the sign,
    52 the abscissa. Returns ``(x, layer, rabs, inside)``; ``x`` is the normal when
    ``inside`` (the layer's rectangle, about 99.3 % of the draws)."""
    layer = np.intp(r & _U(0xFF))
    r >>= _U(8)
    sign = r & _U(1)
    rabs = (r >> _U(1)) & _U(0x000FFFFFFFFFFFFF)
    x = float(rabs) * _WI[layer]
    if sign:
        x = -x
    return x, layer, rabs, rabs < _KI[layer]


@kernel
def _ziggurat_edge(state, layer, rabs, x):
    """The ziggurat's rare branches after a draw ``x`` outside its layer's rectangle, which
    draw uniforms from ``state``: the tail beyond ``ziggurat_nor_r`` (layer 0), else the
    wedge test. Returns ``(normal, accepted)``; a rejected wedge draw is drawn again."""
    if layer == 0:
        while True:
            xx = -ziggurat_nor_inv_r * math.log1p(-next_double(state))
            yy = -math.log1p(-next_double(state))
            if yy + yy > xx * xx:
                if (rabs >> _U(8)) & _U(1):
                    return -(ziggurat_nor_r + xx), True
                return ziggurat_nor_r + xx, True
    if (_FI[layer - 1] - _FI[layer]) * next_double(state) + _FI[layer] < math.exp(-0.5 * x * x):
        return x, True
    return x, False


@small_kernel
def standard_normal(state):
    """One standard normal by NumPy's ziggurat (``random_standard_normal``)."""
    while True:
        x, layer, rabs, inside = _ziggurat_rectangle(next_uint64(state))
        if inside:
            return x
        x, accepted = _ziggurat_edge(state, layer, rabs, x)
        if accepted:
            return x


@kernel
def normals(state, scale, out):
    """``out[i, j] = scale * z`` with z the stream's next standard normals, row by row:
    ``scale * Generator.standard_normal(out.shape)`` of the same state, bit for bit
    (``scale = 1.0`` gives the normals themselves).

    ``standard_normal`` draw by draw, with the LCG state held in registers between the
    draws (written back only for the rare edge draws, which read it from ``state``): a
    step then waits on the 128-bit multiply alone, not on a store and a load of the state.
    """
    hi, lo, inc_hi, inc_lo = state[0], state[1], state[2], state[3]
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            while True:
                hi, lo = lcg128(hi, lo, inc_hi, inc_lo)
                x, layer, rabs, inside = _ziggurat_rectangle(xsl_rr(hi, lo))
                if inside:
                    break
                state[0], state[1] = hi, lo
                x, accepted = _ziggurat_edge(state, layer, rabs, x)
                hi, lo = state[0], state[1]
                if accepted:
                    break
            out[i, j] = scale * x
    state[0], state[1] = hi, lo


@small_kernel
def _hashmix(value, hash_const):
    """SeedSequence's ``hashmix`` on 32-bit words; returns (value, new hash constant)."""
    value ^= hash_const
    hash_const = (hash_const * _U(_MULT_A)) & _U(_MASK32)
    value = (value * hash_const) & _U(_MASK32)
    return value ^ (value >> _U(_XSHIFT)), hash_const


@small_kernel
def _mix(x, y):
    result = (_U(_MIX_MULT_L) * x - _U(_MIX_MULT_R) * y) & _U(_MASK32)
    return result ^ (result >> _U(_XSHIFT))


@_seeding
def seeded_state(words, state):
    """PCG64's state seeded by ``SeedSequence(entropy)`` of entropy ``words`` (uint32):
    the pool mixed from the words, 8 words generated from it, then PCG64's
    ``srandom(initstate, initseq)``; into ``state`` (4,) uint64."""
    pool = np.zeros(POOL_SIZE, np.uint64)
    h = _U(_INIT_A)
    for i in range(POOL_SIZE):
        word = _U(words[i]) if i < words.size else _U(0)
        pool[i], h = _hashmix(word, h)
    for i_src in range(POOL_SIZE):
        for i_dst in range(POOL_SIZE):
            if i_src != i_dst:
                v, h = _hashmix(pool[i_src], h)
                pool[i_dst] = _mix(pool[i_dst], v)
    for i_src in range(POOL_SIZE, words.size):
        for i_dst in range(POOL_SIZE):
            v, h = _hashmix(_U(words[i_src]), h)
            pool[i_dst] = _mix(pool[i_dst], v)
    # generate_state(4, uint64): 8 words cycling over the pool, paired little-endian
    h = _U(_INIT_B)
    seed = np.zeros(4, np.uint64)
    for i in range(8):
        v = pool[i % POOL_SIZE] ^ h
        h = (h * _U(_MULT_B)) & _U(_MASK32)
        v = (v * h) & _U(_MASK32)
        v ^= v >> _U(_XSHIFT)
        seed[i // 2] |= v << _U(32 * (i % 2))
    # srandom: inc = 2 initseq + 1, state = 0; step; state += initstate; step
    state[2] = (seed[2] << _U(1)) | (seed[3] >> _U(63))
    state[3] = (seed[3] << _U(1)) | _U(1)
    state[0], state[1] = state[2], state[3]  # 0 * multiplier + inc
    lo = state[1] + seed[1]
    state[0] = state[0] + seed[0] + (_U(1) if lo < seed[1] else _U(0))
    state[1] = lo
    state[0], state[1] = lcg128(state[0], state[1], state[2], state[3])


def entropy_words(entropy: Sequence[int]) -> np.ndarray:
    """The uint32 words SeedSequence makes of a sequence of non-negative integers: each
    integer's 32-bit words, least significant first (one zero word for 0), concatenated."""
    words = []
    for value in entropy:
        value = int(value)
        if value < 0:
            raise ValueError(f"entropy must be non-negative integers, got {value!r}")
        words.append(value & _MASK32)
        value >>= 32
        while value:
            words.append(value & _MASK32)
            value >>= 32
    return np.array(words, dtype=np.uint32)


@_seeding
def _seeded_states(words, states):
    """``states[j]``: the state seeded by ``words`` with ``j`` as its last word."""
    for j in range(states.shape[0]):
        words[words.size - 1] = j
        seeded_state(words, states[j])


def _seed(seeding, words: np.ndarray, states: np.ndarray) -> np.ndarray:
    """``seeding(words, states)``, then ``states``; in plain Python (numba's
    ``DISABLE_JIT``) without NumPy's warnings of the intended wrap-around."""
    if numba.config.DISABLE_JIT:
        with np.errstate(over="ignore"):
            seeding(words, states)
    else:
        seeding(words, states)
    return states


def stream_state(entropy: Sequence[int]) -> np.ndarray:
    """The (4,) uint64 state of ``numpy.random.default_rng(list(entropy))``, unused."""
    return _seed(seeded_state, entropy_words(entropy), np.zeros(4, np.uint64))


def stream_states(prefix: Sequence[int], n_streams: int) -> np.ndarray:
    """(n_streams, 4) uint64: row j the state of ``default_rng(list(prefix) + [j])``."""
    words = entropy_words(list(prefix) + [0])  # j < 2^32 is one word, the last
    return _seed(_seeded_states, words, np.zeros((n_streams, 4), np.uint64))


@_seeding
def _seeded_stream_states(words, states):
    """``_seeded_states(words[r], states[r])`` for every row ``r``."""
    for r in range(words.shape[0]):
        _seeded_states(words[r], states[r])


def many_stream_states(prefixes: np.ndarray, n_streams: int) -> np.ndarray:
    """(m, n_streams, 4) uint64: ``[r, j]`` the state of ``default_rng(list(prefixes[r]) +
    [j])``, for an (m, k) integer array of prefixes, in one compiled call.

    Equal to ``stream_states`` row by row; every entry must be in [0, 2^32) (one entropy
    word each, which keeps the words of all rows the same length).
    """
    prefixes = np.asarray(prefixes)
    if prefixes.ndim != 2 or prefixes.dtype.kind not in "iu":
        raise ValueError(f"prefixes must be a 2-D integer array, got {prefixes.dtype} of "
                         f"shape {prefixes.shape}")
    if prefixes.size and (prefixes.min() < 0 or prefixes.max() > _MASK32):
        bad = prefixes[(prefixes < 0) | (prefixes > _MASK32)][0]
        raise ValueError(f"prefixes must be integers in [0, 2^32), got {int(bad)}")
    words = np.zeros((prefixes.shape[0], prefixes.shape[1] + 1), np.uint32)
    words[:, :-1] = prefixes
    return _seed(_seeded_stream_states, words,
                 np.zeros((prefixes.shape[0], n_streams, 4), np.uint64))


def generator_state(rng: np.random.Generator) -> np.ndarray:
    """The (4,) uint64 state of a NumPy PCG64 generator (high and low words of its state,
    then of its increment)."""
    bits = rng.bit_generator.state
    if bits["bit_generator"] != "PCG64":
        raise ValueError(f"rng must draw from PCG64, got {bits['bit_generator']!r}")
    s, inc = bits["state"]["state"], bits["state"]["inc"]
    return np.array([s >> 64, s & MASK64, inc >> 64, inc & MASK64], dtype=np.uint64)
