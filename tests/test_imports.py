"""Imports: the blocks load no heavy package, and the indindo modules import no circle.

The import graph is read statically from every ``import`` statement of a module: at its
top level (also under ``if TYPE_CHECKING:``: a type is a dependency of the design) and
inside its functions (an import on first use still makes two modules depend on each
other), and every ``importlib.import_module`` of a literal name. Relative imports are
resolved against the importing module's package; ``from package import name`` depends on
the module ``package.name`` when there is one, else on the package. Modules are found on
disk, subpackages included. A cycle is named with the modules it runs through, an import
made only inside a function drawn ``-(on use)->``.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

import indindo.analysis
import indindo.blocks
import indindo.diagrams

#: the layers, lowest first: each imports only from those before it
LAYERS = {"indindo.blocks": indindo.blocks, "indindo.diagrams": indindo.diagrams,
          "indindo.analysis": indindo.analysis}
#: modules python-control pulls in (seconds at a cold start) that no block needs on import
HEAVY = ("control.iosys", "matplotlib.pyplot", "scipy.signal", "scipy.stats")


def _modules(package: str, root: Path) -> dict[str, Path]:
    """``{dotted name: file}`` of ``package`` and every module and subpackage under it (a
    folder is a subpackage when it has an ``__init__.py``: generated kernels in caches are
    not modules of the layer)."""
    found = {}
    folders = [root]
    while folders:
        folder = folders.pop()
        for path in sorted(folder.iterdir()):
            if path.is_dir() and (path / "__init__.py").is_file():
                folders.append(path)
            elif path.suffix == ".py":
                parts = path.relative_to(root).with_suffix("").parts
                if parts[-1] == "__init__":
                    parts = parts[:-1]
                found[".".join((package, *parts))] = path
    return found


MODULES = {name: path for package, module in LAYERS.items()
           for name, path in _modules(package, Path(module.__file__).parent).items()}


def _imports(tree: ast.Module):
    """``(node, on_use)`` for every import of a module: ``Import`` / ``ImportFrom`` nodes and
    ``importlib.import_module("literal")`` calls; ``on_use`` when inside a function."""

    def walk(node, on_use):
        for child in ast.iter_child_nodes(node):
            inner = on_use or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                 ast.Lambda))
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                yield child, inner
            elif (isinstance(child, ast.Call) and isinstance(child.func, ast.Attribute)
                  and child.func.attr == "import_module" and child.args
                  and isinstance(child.args[0], ast.Constant)
                  and isinstance(child.args[0].value, str)):
                yield ast.Import(names=[ast.alias(name=child.args[0].value)]), inner
            yield from walk(child, inner)

    yield from walk(tree, False)


def _package_of(module: str) -> str:
    """The package a relative import in ``module`` is resolved against."""
    is_package = MODULES[module].name == "__init__.py"
    return module if is_package else module.rpartition(".")[0]


def _within(name: str) -> str | None:
    """The longest prefix of the dotted ``name`` that is an indindo module, else None."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _dependencies(module: str) -> dict[str, bool]:
    """``{imported module: only on use}`` of ``module`` (indindo modules only)."""
    tree = ast.parse(MODULES[module].read_text(), filename=str(MODULES[module]))
    found: dict[str, bool] = {}
    for node, on_use in _imports(tree):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        else:
            base = node.module or ""
            if node.level:
                package = _package_of(module)
                for _ in range(node.level - 1):
                    package = package.rpartition(".")[0]
                base = f"{package}.{base}" if base else package
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base
                       for alias in node.names]
        for target in map(_within, targets):
            if target is not None and target != module:
                found[target] = found.get(target, True) and on_use
    return found


#: ``{module: {imported module: only on use}}``
EDGES = {module: _dependencies(module) for module in MODULES}
GRAPH = {module: set(deps) for module, deps in EDGES.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One closed path ``[a, b, ..., a]`` through each strongly connected set of modules
    that has more than one member (Tarjan's algorithm, then a path inside the set)."""
    index, low, stack, on_stack, sets = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            members = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                members.add(w)
                if w == v:
                    break
            if len(members) > 1:
                sets.append(members)

    for v in sorted(graph):
        if v not in index:
            visit(v)

    def path_back(start, members):
        # breadth-first: the shortest way round from ``start`` back to itself
        paths = {w: [start, w] for w in sorted(graph[start] & members)}
        frontier = list(paths)
        while start not in paths:
            nxt = []
            for v in frontier:
                for w in sorted(graph[v] & members):
                    if w not in paths:
                        paths[w] = paths[v] + [w]
                        nxt.append(w)
            frontier = nxt
        return paths[start]

    return [path_back(min(members), members) for members in sets]


CYCLES = _cycles(GRAPH)


def _spelled(cycle: list[str]) -> str:
    return "".join(a + (" -(on use)-> " if EDGES[a][b] else " -> ")
                   for a, b in zip(cycle, cycle[1:])) + cycle[-1]


def test_every_layer_has_its_modules_found():
    assert {"indindo.blocks.parameters", "indindo.diagrams.registry",
            "indindo.analysis.cli"} <= set(MODULES)


def test_subpackages_are_found_and_folders_without_init_are_not(tmp_path):
    for file in ("__init__.py", "engine.py", "fast/__init__.py", "fast/layout.py",
                 "__pycache__/engine/generated.py"):
        (tmp_path / file).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / file).write_text("")
    assert sorted(_modules("pkg", tmp_path)) == ["pkg", "pkg.engine", "pkg.fast",
                                                 "pkg.fast.layout"]


def test_the_cycle_finder_names_a_circle_of_three():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c", "a"]]


def test_relative_imports_resolve_to_the_imported_module():
    assert {"indindo.blocks.airframe", "indindo.blocks.dryden", "indindo.blocks.validators",
            "indindo.blocks.vehicle"} <= GRAPH["indindo.blocks.parameters"]


def _imported(source: str) -> list[tuple[str, bool]]:
    return [(node.names[0].name, on_use) for node, on_use in _imports(ast.parse(source))
            if isinstance(node, ast.Import)]


def test_an_import_under_type_checking_is_a_load_time_dependency():
    assert _imported("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import x\n"
                     ) == [("x", False)]


def test_an_import_inside_a_function_is_a_dependency_on_use():
    assert _imported("class A:\n    def f(self):\n        import y\n") == [("y", True)]


def test_import_module_of_a_literal_name_is_a_dependency():
    assert _imported("import importlib\nm = importlib.import_module('z')\n") == [
        ("importlib", False), ("z", False)]


@pytest.mark.parametrize("layer", list(LAYERS))
def test_no_import_cycle_runs_through_the_layer(layer):
    through = [_spelled(c) for c in CYCLES if any(m.startswith(layer + ".") or m == layer
                                                      for m in c)]
    assert not through, "import cycles: " + "; ".join(through)


def test_layers_import_downwards_only():
    rank = {layer: i for i, layer in enumerate(LAYERS)}

    def layer_of(module):
        return next(layer for layer in LAYERS if module == layer
                    or module.startswith(layer + "."))

    upward = sorted(f"{m} -> {d}" for m, deps in GRAPH.items() for d in deps
                    if rank[layer_of(d)] > rank[layer_of(m)])
    assert not upward, "upward imports: " + "; ".join(upward)


# ------------------------------------------------------------------ heavy packages
_CHILD = """
import importlib, json, sys
heavy = {heavy!r}
brought = {{}}
for name in {modules!r}:
    importlib.import_module(name)
    new = [h for h in heavy if h in sys.modules and not any(h in v for v in brought.values())]
    if new:
        brought[name] = new
print(json.dumps(brought))
"""


def test_importing_the_blocks_loads_no_heavy_package():
    """Every blocks module imported in one fresh interpreter, one after the other (the
    failure names the module after whose import a heavy one appeared). A module that
    loads a heavy one when imported alone loads it here too, so none is found here only
    when each module alone leaves them out."""
    blocks = [m for m in MODULES if m == "indindo.blocks" or m.startswith("indindo.blocks.")]
    code = _CHILD.format(heavy=HEAVY, modules=blocks)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert json.loads(done.stdout) == {}


# ------------------------------------------------------------------ the fast engine alone
#: what the fast engine must never load: python-control and what it pulls in
PYTHON_CONTROL = ("control", "matplotlib", "scipy.signal", "scipy.stats")

_CAMPAIGN = """
import json, sys
from indindo.analysis.cli import main
code = main(["campaign", "--vehicle", {vehicle!r}, "--cases", "nominal,combined_stress",
             "--controllers", {controllers!r}, "--reps", "1", "--duration", "0.002",
             "--out", {out!r}])
print(json.dumps([code, [m for m in {heavy!r} if m in sys.modules]]))
"""


@pytest.mark.parametrize("vehicle", ["paper", "realistic"])
def test_a_fast_engine_campaign_loads_no_python_control(tmp_path, vehicle):
    # the whole command in a fresh interpreter, every registered law, to its written files
    from indindo.diagrams import registry

    code = _CAMPAIGN.format(vehicle=vehicle, controllers=",".join(registry.keys()),
                            out=str(tmp_path), heavy=PYTHON_CONTROL)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, timeout=900)
    assert json.loads(done.stdout.strip().splitlines()[-1]) == [0, []]


_WORKER = """
import json, pickle, sys
from indindo.analysis.studies.tasks import worker_task
with open({arguments!r}, "rb") as f:
    arguments = pickle.load(f)
worker_task(*arguments)
print(json.dumps([m for m in {heavy!r} if m in sys.modules]))
"""


@pytest.mark.parametrize("vehicle", ["paper", "realistic"])
def test_a_sweep_workers_first_task_loads_no_python_control(tmp_path, vehicle):
    # as a Dask worker runs it: a fresh process unpickles the task's arguments (a sweep's
    # plan, ``plan.task_arguments``) and calls ``tasks.worker_task`` once
    import pickle

    from indindo.analysis.studies.plan import plan_sweep, task_arguments
    from indindo.analysis.studies.sweep_file import parse_sweep
    from indindo.diagrams import registry

    spec = parse_sweep(f"""
[sweep]
cases = ["nominal", "bad_sensors"]
controllers = "{','.join(registry.keys())}"
reps = 1
duration = 0.002
vehicle = "{vehicle}"

[[factor]]
path = "observer.bandwidth_factor"
levels = [1.0]
""")
    plan = plan_sweep(spec)
    arguments = tmp_path / "task.pickle"
    arguments.write_bytes(pickle.dumps(task_arguments(plan, plan.tasks[0])))
    code = _WORKER.format(arguments=str(arguments), heavy=PYTHON_CONTROL)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, timeout=900)
    assert json.loads(done.stdout.strip().splitlines()[-1]) == []
