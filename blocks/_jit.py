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
#: python-control diagram and the fast engine agree to the last bit. No numba
#: runtime (``_nrt=False``): a kernel never allocates, so the reference counts numba
#: would otherwise keep on every array view (two atomic operations per slice, hundreds
#: per control step) are pure cost; a kernel that allocates fails to compile.
kernel = njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
#: ``small_kernel(f)``: a ``kernel`` that numba inlines into every caller (the few
#: kernels of the step that LLVM leaves as calls: the rigid-body derivative, ``M x``,
#: the low-pass step)
small_kernel = njit(cache=True, nogil=True, error_model="numpy", _nrt=False, inline="always")
