"""Generated kernel modules: where they are written, how they are imported, and the
digest of the sources they compile (MODEL.md S10).

The fast engine (``diagrams.fast``) and the lane blocks (``diagrams.block_engine``) both
compile small modules generated from a template; this is the one place that writes and
imports them, so neither needs the other for it.
"""
from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
import tempfile
from pathlib import Path

from indindo.blocks._jit import kernel_sources_digest

__all__ = ["source_digest", "engine_dir", "write_generated", "exec_generated"]

def source_digest(law_step) -> str:
    """Digest of the law's module and of every module the engine compiles with it (the
    blocks and the diagrams, subpackages included: ``blocks._jit.kernel_sources_digest``)."""
    h = hashlib.sha256(kernel_sources_digest().encode())
    try:
        h.update(Path(inspect.getsourcefile(law_step.py_func)).read_bytes())
    except (TypeError, OSError):
        h.update(law_step.py_func.__code__.co_code)
    return h.hexdigest()[:16]


def engine_dir() -> Path:
    """Where the generated kernels live: beside numba's cache when it is redirected,
    else in this package's ``__pycache__``, else in the temporary directory."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"]) / "indindo_engine"
    here = Path(__file__).resolve().parent / "__pycache__" / "engine"
    try:
        here.mkdir(parents=True, exist_ok=True)
        if os.access(here, os.W_OK):
            return here
    except OSError:
        pass
    return Path(tempfile.gettempdir()) / f"indindo_engine_{os.getuid()}"


def write_generated(text: str, stem: str) -> Path:
    """Write a generated kernel module ``<stem>.py`` into ``_engine_dir`` (atomically, and
    only when its text changed: numba's cache keys on the file) and return its path."""
    folder = engine_dir()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{stem}.py"
    if not path.exists() or path.read_text() != text:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)  # atomic: concurrent processes see a whole file
    return path


def exec_generated(module_name: str, path: Path):
    """Import the generated module at ``path`` as ``module_name``."""
    spec = importlib.util.spec_from_file_location(module_name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = mod
    spec.loader.exec_module(mod)
    return mod
