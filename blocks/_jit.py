"""Every numba compile flag set of the project, in one place.

A kernel is the math of a block: a pure function on numpy arrays that writes
its result into caller-provided output arrays (so the fast engine's step never
allocates). The python-control block calls the compiled kernel, and the fast
engine calls the same compiled kernel: one copy of every law.

No set uses ``fastmath``: results stay IEEE-exact, so the python-control diagram
and the fast engine agree to the last bit. Every set caches its machine code next
to the source (``cache=True``) and releases the GIL (``nogil=True``: the engine
steps and draws on threads). ``error_model="numpy"``: a division by zero gives
``inf`` / ``nan`` as numpy does, without a check per division.

Set ``NUMBA_DISABLE_JIT=1`` to run the kernels as plain Python (debugging).
"""

from numba import njit

__all__ = ["kernel", "small_kernel", "driver", "parallel_kernel"]

#: ``kernel(f)``: a block kernel, compiled without numba's runtime (``_nrt=False``): a
#: kernel never allocates, so the reference counts numba would otherwise keep on every
#: array view (two atomic operations per slice, hundreds per control step) are pure
#: cost; a kernel that allocates fails to compile.
kernel = njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
#: ``small_kernel(f)``: a ``kernel`` that numba inlines into every caller (the step
#: functions of the fast engine, the law steps, the small products of
#: ``blocks.linalg3``, and the few kernels LLVM would leave as calls: the rigid-body
#: derivative, ``M x``, the low-pass step)
small_kernel = njit(cache=True, nogil=True, error_model="numpy", _nrt=False, inline="always")
#: ``driver(f)``: compiled code that may allocate (numba's runtime on): one-lane drivers
#: of the engine, seeding of the random streams, analyses' simulation loops
driver = njit(cache=True, nogil=True, error_model="numpy")
#: ``parallel_kernel(f)``: a ``kernel`` whose ``prange`` loops run on numba's threads
#: (the lane-by-lane step of a law's lanes)
parallel_kernel = njit(cache=True, nogil=True, error_model="numpy", _nrt=False, parallel=True)
