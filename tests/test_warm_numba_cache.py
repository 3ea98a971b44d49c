"""The kernel warm-up of ``make test``: it says what it does before a cold compile."""

import importlib.util
from pathlib import Path

import pytest


@pytest.fixture
def warm(monkeypatch):
    """The warm-up script as a module, its children replaced by ones that succeed at once."""
    spec = importlib.util.spec_from_file_location(
        "warm_numba_cache", Path(__file__).resolve().parent / "warm_numba_cache.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)

    class Child:
        def __init__(self, *args, **kwargs):
            pass

        def wait(self):
            return 0
    monkeypatch.setattr(module.subprocess, "Popen", Child)
    return module


@pytest.mark.parametrize("cold, first", [(True, "compiling the kernels the tests need"),
                                         (False, None)])
def test_the_warm_up_says_it_compiles_only_when_the_cache_is_cold(warm, monkeypatch, capsys,
                                                                   cold, first):
    import indindo.analysis.progress as progress

    monkeypatch.setattr(progress, "engine_cache_is_cold", lambda: cold)
    assert warm.main() == 0
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith(first) if first else lines == []
