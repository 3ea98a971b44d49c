"""The stale-cache guard of ``blocks/_jit.py``: numba checks a cached kernel against its
own file only, so an edit of a kernel another file's kernel calls drops the caches."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from indindo.blocks import _jit

CALLEE = """
from numba import njit

@njit(cache=True)
def value():
    return {value}
"""

CALLER = """
from numba import njit
from callee import value

@njit(cache=True)
def twice():
    return 2 * value()
"""


def _tree(root: Path, value: int) -> None:
    """A project of two kernel files in ``blocks``: ``caller.twice`` calls ``callee.value``."""
    (root / "blocks").mkdir(exist_ok=True)
    (root / "blocks" / "callee.py").write_text(CALLEE.format(value=value))
    (root / "blocks" / "caller.py").write_text(CALLER)


def _twice(root: Path, guard: bool) -> int:
    """``caller.twice()`` in a fresh process, after the guard on ``root`` when ``guard``."""
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(root / "blocks")!r})
        from pathlib import Path
        from indindo.blocks._jit import drop_stale_caches
        if {guard}:
            drop_stale_caches(Path({str(root)!r}), cache_dir="")
        from caller import twice
        print(twice())
    """)
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    # no bytecode cache: a .pyc keeps its source's mtime in whole seconds, and the edit
    # keeps the file's size, so an edit within the second of the first run would be read
    # from the old .pyc, whatever numba's caches hold
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, env=env)
    return int(done.stdout.split()[-1])


@pytest.fixture
def edited(tmp_path):
    """Per guard: ``twice()`` after caching it with ``value = 1`` and then editing the
    callee's file alone to ``value = 2``."""
    out = {}
    for guard in (False, True):
        root = tmp_path / str(guard)
        root.mkdir()
        _tree(root, 1)
        _twice(root, guard)
        (root / "blocks" / "callee.py").write_text(CALLEE.format(value=2))
        out[guard] = _twice(root, guard)
    return out


def test_without_the_guard_numba_keeps_the_callers_stale_cache(edited):
    # the hazard itself: the caller's file did not change, so its cache still holds 1
    assert edited[False] == 2


def test_with_the_guard_the_caller_sees_the_edited_callee(edited):
    assert edited[True] == 4


def test_the_digest_changes_with_any_kernel_source(tmp_path):
    _tree(tmp_path, 1)
    before = _jit.kernel_sources_digest(tmp_path)
    (tmp_path / "blocks" / "callee.py").write_text(CALLEE.format(value=3))
    _jit.kernel_sources_digest.cache_clear()
    assert _jit.kernel_sources_digest(tmp_path) != before


def _cached(root: Path) -> list[Path]:
    cache = root / "blocks" / "__pycache__"
    cache.mkdir(parents=True, exist_ok=True)
    files = [cache / "caller.twice-6.py311.nbi", cache / "caller.twice-6.py311.1.nbc"]
    engine = cache / "engine" / "__pycache__"
    engine.mkdir(parents=True)
    files.append(engine / "blocks_indi_0123.advance-1.py311.nbi")
    for f in files:
        f.write_text("cached")
    return files


def test_unchanged_sources_keep_every_cache_file(tmp_path):
    _tree(tmp_path, 1)
    _jit.drop_stale_caches(tmp_path, cache_dir="")  # the stamp
    files = _cached(tmp_path)
    assert (_jit.drop_stale_caches(tmp_path, cache_dir=""), all(f.exists() for f in files)) == (
        0, True)


def test_changed_sources_drop_the_cache_files_but_not_a_subfolders(tmp_path):
    _tree(tmp_path, 1)
    _jit.drop_stale_caches(tmp_path, cache_dir="")
    files = _cached(tmp_path)
    (tmp_path / "blocks" / "callee.py").write_text(CALLEE.format(value=5))
    _jit.kernel_sources_digest.cache_clear()
    assert (_jit.drop_stale_caches(tmp_path, cache_dir=""), [f.exists() for f in files]) == (
        2, [False, False, True])


def test_a_numba_cache_dir_is_cleaned_in_numbas_folder_of_the_source(tmp_path):
    root, cache = tmp_path / "project", tmp_path / "cache"
    root.mkdir()
    _tree(root, 1)
    folder = _jit._cache_folders(root, str(cache))[0]
    folder.mkdir(parents=True)
    (folder / "caller.twice-6.py311.nbi").write_text("cached")
    assert (_jit.drop_stale_caches(root, cache_dir=str(cache)),
            (cache / _jit.STAMP_NAME).read_text()) == (1, _jit.kernel_sources_digest(root))
