"""``indindo controllers``: every registered law, its label and what it reads, listed
without importing python-control or any other heavy package."""

import json
import subprocess
import sys

from indindo.analysis import cli


# ---------------------------------------------------------------- controllers
def test_controllers_lists_every_registered_key_in_order(capsys):
    from indindo.diagrams import registry

    code = cli.main(["controllers"])
    lines = capsys.readouterr().out.splitlines()
    assert (code, [line.split()[0] for line in lines]) == (0, list(registry.keys()))


def test_controllers_says_label_and_what_each_law_reads(capsys):
    from indindo.diagrams import registry

    cli.main(["controllers"])
    lines = capsys.readouterr().out.splitlines()
    assert all(line.split()[1] == e.label and line.endswith("reads: " + ", ".join(e.reads))
               for line, e in zip(lines, registry.entries()))


# ---------------------------------------------------------------- imports on demand
#: what listing the registry must not import: python-control ("control" itself may be a
#: lazy placeholder), the plotting, statistics and signal packages, the sweeps' and sympy
HEAVY = ("control.iosys", "matplotlib", "scipy.stats", "scipy.signal", "dask", "xarray",
         "zarr", "sympy")


def _loaded(code: str) -> set[str]:
    """The ``HEAVY`` modules in ``sys.modules`` after ``code`` runs in a fresh interpreter."""
    probe = (f"{code}\nimport json, sys\n"
             f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          check=True, timeout=300)
    return set(json.loads(done.stdout.strip().splitlines()[-1]))


def test_indindo_controllers_imports_no_heavy_package():
    # what the registry itself loads is the lower layers' (nothing, once blocks/ and
    # diagrams/ import python-control on first use); the command adds nothing to it
    below = _loaded("from indindo.diagrams import controllers, registry\nregistry.entries()")
    command = _loaded("import contextlib, io\nfrom indindo.analysis.cli import main\n"
                      "with contextlib.redirect_stdout(io.StringIO()):\n"
                      "    assert main(['controllers']) == 0")
    assert command <= below, f"the command imports {sorted(command - below)}"
