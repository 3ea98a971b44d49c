"""The one decorator every block kernel wears.

A kernel is the math of a block: a pure function on numpy arrays that writes
its result into caller-provided output arrays (so the fast engine's step never
allocates). The python-control block calls the compiled kernel, and the fast
engine calls the same compiled kernel: one copy of every law.

Set ``NUMBA_DISABLE_JIT=1`` to run the kernels as plain Python (debugging).
"""

from numba import njit

#: ``kernel(f)`` compiles ``f`` in numba's nopython mode and caches the machine
#: code next to the source. No ``fastmath``: results stay IEEE-exact, so the
#: python-control diagram and the fast engine agree to the last bit.
kernel = njit(cache=True, nogil=True, error_model="numpy")
