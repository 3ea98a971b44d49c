"""The repository is ruff clean (rules and line length from pyproject.toml)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _ruff() -> list[str]:
    # ruff is a test extra: next to this interpreter in the project's environment
    beside = Path(sys.executable).with_name("ruff")
    if beside.exists():
        return [str(beside)]
    found = shutil.which("ruff")
    if found is None:
        pytest.fail("ruff is not installed (it is in the test extras: pip install -e .[test])")
    return [found]


def test_ruff_check_passes_on_the_repository():
    done = subprocess.run([*_ruff(), "check", "--no-cache", "--output-format", "concise", "."],
                          cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_every_public_module_declares_its_public_names():
    # a module whose name does not start with "_" says what it exports (__all__)
    import ast

    missing = []
    for folder in ("blocks", "diagrams", "analysis"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path.name.startswith("_") or "__pycache__" in path.parts:
                continue
            tree = ast.parse(path.read_text())
            if not any(isinstance(n, ast.Assign) and any(getattr(t, "id", "") == "__all__"
                                                         for t in n.targets) for n in tree.body):
                missing.append(str(path.relative_to(ROOT)))
    assert missing == []
