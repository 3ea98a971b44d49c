"""Imports on first use (blocks/_lazy.py)."""

import subprocess
import sys

import pytest

from indindo.blocks._lazy import lazy_import


def test_naming_python_control_does_not_import_it():
    code = ("import sys; from indindo.blocks._lazy import control as ct; "
            "print('control' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.strip() == "False", done.stderr


def test_the_first_attribute_read_imports_the_module(tmp_path, monkeypatch):
    (tmp_path / "lazy_probe_a.py").write_text("VALUE = 42\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert lazy_import("lazy_probe_a").VALUE == 42


def test_an_interrupted_first_import_is_tried_again(tmp_path, monkeypatch):
    # the module raises on its first import only (a Ctrl-C in the middle of it)
    flag = tmp_path / "interrupted"
    (tmp_path / "lazy_probe_b.py").write_text(
        "from pathlib import Path\n"
        f"flag = Path({str(flag)!r})\n"
        "if not flag.exists():\n"
        "    flag.write_text('once')\n"
        "    raise KeyboardInterrupt\n"
        "VALUE = 7\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    module = lazy_import("lazy_probe_b")
    with pytest.raises(KeyboardInterrupt):
        module.VALUE
    assert module.VALUE == 7


def test_an_unknown_module_is_refused_at_once():
    with pytest.raises(ModuleNotFoundError, match="no_such_module_here"):
        lazy_import("no_such_module_here")
