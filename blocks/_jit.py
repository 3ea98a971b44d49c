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

numba checks a cached kernel against its own source file only, not against the files of
the kernels it calls: after an edit of ``pcg64.py`` the cached streams of ``exogenous.py``
would still hold the old generator. So on import this module compares a digest of every
source a kernel can call (``kernel_sources_digest``: the blocks and the diagrams) with the
one the caches were written for, and when they differ drops every cached kernel of the
project (``drop_stale_caches``) before any is loaded: the kernels then compile afresh,
once. The generated engine modules carry that digest in their names and are kept.
"""

import functools
import hashlib
import os
from pathlib import Path

import numba
from numba import njit

__all__ = ["kernel", "small_kernel", "driver", "package_sources", "kernel_sources_digest",
           "drop_stale_caches"]

#: the folder holding the code folders (``blocks``, ``diagrams``, ``analysis``), as numba
#: sees the sources' paths (absolute, no symbolic link resolved)
ROOT = Path(os.path.abspath(__file__)).parent.parent
#: the code folders whose sources a kernel can call: the digest's sources
KERNEL_FOLDERS = ("diagrams", "blocks")
#: the folders whose kernels call them: where stale cache files can lie (``tests`` where
#: it exists, beside the code folders)
CACHED_FOLDERS = ("blocks", "diagrams", "analysis", "tests")
#: the file recording the digest the caches were written for
STAMP_NAME = "indindo-kernel-sources.txt"


def package_sources(folder: Path) -> list[Path]:
    """The ``.py`` files of the package ``folder`` and of its subpackages (folders with an
    ``__init__.py``: the generated modules in ``__pycache__`` are not sources)."""
    files = sorted(folder.glob("*.py"))
    for sub in sorted(p for p in folder.iterdir() if (p / "__init__.py").is_file()):
        files.extend(package_sources(sub))
    return files


@functools.lru_cache(maxsize=None)
def kernel_sources_digest(root: Path = ROOT) -> str:
    """SHA-256 of every source of ``KERNEL_FOLDERS`` under ``root``, in order (hex)."""
    h = hashlib.sha256()
    for name in KERNEL_FOLDERS:
        if (root / name).is_dir():
            for f in package_sources(root / name):
                h.update(f.read_bytes())
    return h.hexdigest()


def _cache_folders(root: Path, cache_dir: str) -> list[Path]:
    """Where numba keeps the cache files of the kernels under ``root``: each source
    folder's ``__pycache__``, or with ``NUMBA_CACHE_DIR`` its folder there (numba's
    ``<folder name>_<sha1 of its path>``)."""
    folders = {f.parent for name in CACHED_FOLDERS if (root / name).is_dir()
               for f in package_sources(root / name)}
    if not cache_dir:
        return sorted(folder / "__pycache__" for folder in folders)
    return sorted(Path(cache_dir) / "_".join([folder.name, hashlib.sha1(
        str(folder).encode()).hexdigest()]) for folder in folders)


def drop_stale_caches(root: Path = ROOT, cache_dir: str | None = None) -> int:
    """Remove the project's cached kernels (``*.nbi``, ``*.nbc``) when they were written
    for other sources than today's (``kernel_sources_digest``), then record the digest;
    how many files were removed.

    ``cache_dir``: numba's ``NUMBA_CACHE_DIR`` (default: numba's setting; empty: the
    caches beside the sources). The stamp lives in the blocks' cache folder, or in
    ``cache_dir``. A subfolder (the generated engine modules') is not touched.
    """
    cache_dir = numba.config.CACHE_DIR if cache_dir is None else cache_dir
    stamp = (Path(cache_dir) if cache_dir else root / "blocks" / "__pycache__") / STAMP_NAME
    digest = kernel_sources_digest(root)
    try:
        if stamp.read_text() == digest:
            return 0
    except OSError:
        pass  # no stamp: caches of unknown sources
    removed = 0
    for folder in _cache_folders(root, cache_dir):
        for pattern in ("*.nbi", "*.nbc"):
            for f in folder.glob(pattern):
                try:
                    f.unlink()
                    removed += 1
                except OSError:
                    pass  # another process removed it first
    try:
        stamp.parent.mkdir(parents=True, exist_ok=True)
        tmp = stamp.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(digest)
        os.replace(tmp, stamp)  # atomic: a process reads a whole digest or none
    except OSError:
        pass  # a read-only install: its caches are checked again next time
    return removed


if not numba.config.DISABLE_JIT:
    drop_stale_caches()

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
