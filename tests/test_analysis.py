"""The analysis package: rooms that import downwards, heavy packages only where they are
used, modules of at most 800 lines with their public names declared."""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "analysis"
MODULES = sorted(p for p in ROOT.rglob("*.py") if "__pycache__" not in p.parts)
#: the floor of each room (analysis/__init__.py): a module imports its floor and below
FLOORS = {"outputs": 0, "format": 0, "progress": 0, "statistics": 0, "campaign": 1,
          "symbolic": 2, "frequency": 2, "linear": 2, "claims": 2, "claim_parts": 2,
          "claim_rows": 2, "claim_checks": 2, "findings": 2, "margins": 2, "studies": 3,
          "report": 4,
          "commands": 5, "cli": 5, "bench": 5, "bench_startup": 5, "bench_flyable": 5}
#: the modules that draw: the only ones importing matplotlib when they are imported
FIGURE_MODULES = {"report/figures.py", "report/diagram_figure.py", "report/study_figures.py",
                  "report/frequency_figures.py", "report/linear_figures.py"}
#: functions that import matplotlib when called: saving a figure, naming its version
MATPLOTLIB_WHEN_CALLED = {("outputs.py", "atomic_savefig"), ("report/setup.py", "versions")}


def _name(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _room(dotted: str) -> str | None:
    """The room of ``indindo.analysis.<room>...``, None for a module outside analysis."""
    parts = dotted.split(".")
    return parts[2] if parts[:2] == ["indindo", "analysis"] and len(parts) > 2 else None


def _imports(path: Path):
    """(module imported, enclosing function or None, under ``if TYPE_CHECKING``) per import."""
    package = ["indindo", "analysis", *path.relative_to(ROOT).parent.parts]

    def absolute(node: ast.ImportFrom) -> list[str]:
        if node.level == 0:
            return [node.module]
        base = package[:len(package) - node.level + 1]
        if node.module:
            return [".".join(base + [node.module])]
        return [".".join(base + [a.name]) for a in node.names]

    def walk(node, function, typing_only):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                walk(child, function or child.name, typing_only)
            elif isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                walk(child, function, True)
            elif isinstance(child, ast.Import):
                for a in child.names:
                    yield a.name, function, typing_only
            elif isinstance(child, ast.ImportFrom):
                for m in absolute(child):
                    yield m, function, typing_only
            else:
                yield from walk(child, function, typing_only)

    yield from walk(ast.parse(path.read_text()), None, False)


def _floor(path: Path) -> int:
    return FLOORS[path.relative_to(ROOT).parts[0].removesuffix(".py")]


@pytest.mark.parametrize("path", [p for p in MODULES if p.name != "__init__.py"], ids=_name)
def test_every_module_imports_its_floor_and_below(path):
    upward = [m for m, _, _ in _imports(path)
              if _room(m) is not None and FLOORS[_room(m)] > _floor(path)]
    assert upward == []


def test_every_room_has_a_floor():
    rooms = {p.relative_to(ROOT).parts[0].removesuffix(".py") for p in MODULES} - {"__init__"}
    assert rooms == set(FLOORS)


@pytest.mark.parametrize("path", MODULES, ids=_name)
def test_only_figure_modules_import_matplotlib_when_imported(path):
    at_import = [m for m, function, typing_only in _imports(path)
                 if m.split(".")[0] == "matplotlib" and function is None and not typing_only]
    assert at_import == [] or _name(path) in FIGURE_MODULES


@pytest.mark.parametrize("path", MODULES, ids=_name)
def test_matplotlib_is_imported_when_called_only_to_save_or_name_a_figure(path):
    called = {function for m, function, _ in _imports(path)
              if m.split(".")[0] == "matplotlib" and function is not None}
    assert {(_name(path), f) for f in called} <= MATPLOTLIB_WHEN_CALLED


@pytest.mark.parametrize("path", MODULES, ids=_name)
def test_python_control_is_imported_on_first_use(path):
    # ``from indindo.blocks._lazy import control as ct``: the package loads when read
    eager = [m for m, function, _ in _imports(path)
             if m.split(".")[0] == "control" and function is None]
    assert eager == []


@pytest.mark.parametrize("path", MODULES, ids=_name)
def test_no_module_is_over_800_lines(path):
    assert len(path.read_text().splitlines()) <= 800


@pytest.mark.parametrize("path", [p for p in MODULES if p.name != "__init__.py"], ids=_name)
def test_every_module_declares_its_public_names(path):
    tree = ast.parse(path.read_text())
    declared = [node for node in tree.body if isinstance(node, ast.Assign)
                and any(getattr(t, "id", "") == "__all__" for t in node.targets)]
    assert len(declared) == 1


@pytest.mark.parametrize("path", [p for p in MODULES if p.name != "__init__.py"], ids=_name)
def test_every_declared_name_is_defined(path):
    import importlib

    dotted = "indindo.analysis." + _name(path).removesuffix(".py").replace("/", ".")
    module = importlib.import_module(dotted)
    assert [n for n in module.__all__ if not hasattr(module, n)] == []


@pytest.mark.parametrize("path", MODULES, ids=_name)
def test_numba_flags_come_from_the_blocks_decorator_sets(path):
    assert re.findall(r"@(?:numba\.)?njit\b|numba\.njit\(", path.read_text()) == []
