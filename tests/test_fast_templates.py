"""The generated kernel modules' templates: every law's rendered text compiles, lints clean
and imports what it names; it carries the digest of the sources it compiles."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from indindo.blocks.parameters import DEFAULT_SETTINGS
from indindo.diagrams import block_engine, registry
from indindo.diagrams.codegen import exec_generated, source_digest
from indindo.diagrams.fast import templates
from indindo.diagrams.fast.params import shared_parameters
from indindo.diagrams.fast.state import lane_layout

ROOT = Path(__file__).resolve().parents[1]


REALISTIC = DEFAULT_SETTINGS.with_vehicle("realistic")


def _texts(key: str) -> dict[str, str]:
    entry = registry.get(key)
    layouts = {name: block_engine.block_layout(entry, lane_layout(key, s), shared_parameters(s))
               for name, s in (("paper", DEFAULT_SETTINGS), ("realistic", REALISTIC))}
    return {"engine": templates.engine_text(entry),
            **{f"blocks_{name}": block_engine.block_text(entry, layout)[0]
               for name, layout in layouts.items()}}


@pytest.fixture(scope="module", params=registry.keys())
def rendered(request):
    return request.param, _texts(request.param)


def test_every_rendered_module_compiles(rendered):
    key, texts = rendered
    for kind, text in texts.items():
        compile(text, f"<{kind} of {key}>", "exec")


def test_every_rendered_module_lints_clean(rendered):
    key, texts = rendered
    for kind, text in texts.items():
        done = subprocess.run([str(Path(sys.executable).parent / "ruff"), "check",
                               "--stdin-filename", f"generated_{kind}_{key}.py", "-"],
                              input=text, capture_output=True, text=True, cwd=ROOT)
        assert done.returncode == 0, done.stdout


def test_every_rendered_module_imports_what_it_names(rendered, tmp_path):
    """Importing the text defines its kernels (numba compiles them only on a call)."""
    key, texts = rendered
    for kind, text in texts.items():
        path = tmp_path / f"rendered_{kind}_{key}.py"
        path.write_text(text)
        module = exec_generated(f"indindo_test_rendered_{kind}_{key}", path)
        assert callable(module.advance)


def test_the_engine_text_carries_the_digest_of_its_sources():
    entry = registry.get("indi")
    assert f"digest {source_digest(entry.law_step)}" in templates.engine_text(entry)


def test_the_block_text_holds_the_vehicle_structure_as_constants():
    entry = registry.get("indi")
    layout = block_engine.block_layout(entry, lane_layout("indi", REALISTIC),
                                       shared_parameters(REALISTIC))
    text = block_engine.block_text(entry, layout)[0]
    assert "K_LIMITS = True" in text and "K_D_IMU = 1" in text
