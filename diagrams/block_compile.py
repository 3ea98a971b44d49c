"""The compile child of the lane blocks (MODEL.md S10): types each law's block kernels as
the fast engine calls them and stores them in numba's cache.

It runs in a child process started by ``block_engine.compile_blocks`` (the LLVM options
stay there), and sits above both ``block_engine`` and ``fast.kernels``, which it compiles together.
"""
from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np
from numba.core.dispatcher import Dispatcher

from indindo.blocks.parameters import DEFAULT_SETTINGS

from . import registry
from .block_engine import BlockLayout, compiled_mark, import_generated
from .fast.layout import BOX_STATUS_SHAPE, BOX_WORK_SHAPE, N_EXO, N_REF
from .fast.params import shared_parameters
from .lanes import LANE_BLOCK

__all__ = ["compile_here"]


def _uncache(dispatcher, seen: set) -> None:
    """Compile ``dispatcher`` and every kernel it calls afresh, without numba's on-disk
    cache: a kernel loaded from the cache is machine code, which LLVM cannot inline."""
    from numba.core.caching import NullCache
    from numba.core.dispatcher import Dispatcher

    if id(dispatcher) in seen:
        return
    seen.add(id(dispatcher))
    dispatcher._cache = NullCache()
    py_func = dispatcher.py_func
    codes = [py_func.__code__]
    names = set()
    while codes:
        code = codes.pop()
        names.update(code.co_names)
        codes.extend(c for c in code.co_consts if hasattr(c, "co_names"))
    for name in names:
        value = py_func.__globals__.get(name)
        if isinstance(value, Dispatcher):
            _uncache(value, seen)


def compile_here(jobs: list[dict]) -> int:
    """The compile child's work: each job's block kernels, typed as ``run_lanes`` calls
    them, into numba's cache; then the job's mark. Returns the exit status."""
    for job in jobs:
        if job["key"] not in registry.keys():
            importlib.import_module(job["module"])  # registers the law
        entry = registry.get(job["key"])
        layout = BlockLayout(**job["layout"])
        path = Path(job["path"])
        mod = import_generated(job["name"], path)
        # afresh: every kernel the generated module calls (the law step among them), and
        # what they call; the module's own kernels go to the cache
        seen = {id(value) for value in vars(mod).values()
                if isinstance(value, Dispatcher) and value.py_func.__module__ == mod.__name__}
        for value in list(vars(mod).values()):
            if isinstance(value, Dispatcher):
                _uncache(value, seen)
        c = shared_parameters(DEFAULT_SETTINGS)
        p = entry.pack(DEFAULT_SETTINGS)
        i64 = np.int64
        mod.advance(np.zeros((1, layout.size)), 0, 1, np.zeros(layout.uniform_size),
                    np.full((1, LANE_BLOCK), -1, i64), 0, 0, 0, np.zeros((1, 1, N_EXO)),
                    np.zeros(1, i64), np.zeros((1, N_REF)), c, p, np.zeros(1, np.bool_),
                    np.zeros(1, i64), 0, np.zeros(1, i64), np.zeros((1, 1, 6)),
                    np.zeros(1, i64), 1, np.zeros((1, 1, 1)), np.zeros((1, *BOX_WORK_SHAPE)),
                    np.zeros((1, *BOX_STATUS_SHAPE), i64))
        compiled_mark(path).write_text(job["key"])
    return 0
