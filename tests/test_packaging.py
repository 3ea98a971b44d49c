"""The installed distribution claims one top-level name, ``indindo``."""

import ast
import importlib.metadata as md
import sysconfig
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("blocks", "diagrams", "analysis")  # import order: each may import only the ones before


def _installed() -> md.Distribution:
    """The installed ``indindo`` (site-packages, not a build's ``.egg-info`` in the work tree)."""
    site = sorted({sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]})
    (dist,) = [d for d in md.distributions(path=site) if d.metadata["Name"] == "indindo"]
    return dist


def _installed_top_levels() -> set[str]:
    """Top-level importable names the installed ``indindo`` distribution provides."""
    dist = _installed()
    names = set((dist.read_text("top_level.txt") or "").split())
    for f in dist.files or []:
        parts = Path(str(f)).parts
        # a wheel's files are its packages; an editable install's are finder hooks
        if parts and not parts[0].startswith(("..", "__editable__", "__pycache__")) \
                and not parts[0].endswith(".dist-info"):
            names.add(parts[0].removesuffix(".py"))
    return names


def _editable_mapping() -> dict[str, str]:
    """The package -> folder map of an editable install (empty for a wheel)."""
    dist = _installed()
    for f in dist.files or []:
        if str(f).startswith("__editable___") and str(f).endswith("_finder.py"):
            tree = ast.parse(Path(f.locate()).read_text())
            for node in tree.body:
                if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "MAPPING":
                    return ast.literal_eval(node.value)
    return {}


def test_distribution_has_only_the_indindo_top_level_name():
    assert _installed_top_levels() == {"indindo"}


def test_editable_install_maps_only_names_under_indindo():
    assert all(name.startswith("indindo.") for name in _editable_mapping())


def test_layers_import_downwards_only():
    """blocks imports neither diagrams nor analysis; diagrams does not import analysis."""
    upward = []
    for i, layer in enumerate(LAYERS):
        above = {f"indindo.{name}" for name in LAYERS[i + 1:]}
        for path in (ROOT / layer).glob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                mods = []
                if isinstance(node, ast.ImportFrom) and node.module:
                    mods = [node.module]
                elif isinstance(node, ast.Import):
                    mods = [a.name for a in node.names]
                upward += [f"{path.name}: {m}" for m in mods
                           if any(m == a or m.startswith(a + ".") for a in above)]
    assert upward == []
