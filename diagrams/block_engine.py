"""The fast engine's lane blocks: ``LANE_BLOCK`` lanes of one law per vector loop (MODEL.md S10).

A law's lanes step in blocks, on the paper's vehicle and under the vehicle options (S16).
A block is one flat array (``BlockLayout``) of lane regions: each lane's state, next
state, signals, wind and noise of the step, body, plant scratch and metric sums,
component ``i`` of lane ``l`` at ``offset + i * LANE_BLOCK + l``. What every lane reads
alike (the arrays of ``fast.params.UNIFORM_FIELDS``: gains, ``r_cp``, ``F``, ``F^-1``, the
box allocation's constants, ...; the reference of the step) sits in arrays of its own.
``block_step`` runs the step functions of ``diagrams.fast.kernels`` (``sense_and_track``,
the law step, ``allocate_and_fly`` or its parts, ``accumulate_lane``, ``divergence_sum``:
the very functions the lane-by-lane step calls) on lane views (``diagrams.lanes``) in a
loop over the block's lanes, which LLVM vectorises once every kernel is inlined into it:
the fields of ``Shared`` that fix the step's structure (``fast.params.STRUCTURE_FIELDS``:
which options are on, where their states sit) are constants of the block kernels, so the
loop has no branch on them. Under rotor limits the lanes whose unconstrained input leaves
the box take the active-set solve one by one between two vector loops. ``advance``
steps a range of a group's blocks through a chunk: after each block step, lane by lane,
the wrench kept for ``RMS_dw``, the records and the divergence decision. It holds no
lock and reads no other law's lanes (the ``RMS_dw`` sums of the chunk follow it,
``fast.kernels.chunk_pair_sums``), so ``run_lanes`` steps the block ranges of all laws at once
on its threads. The results are bitwise those of the lane-by-lane step: the same
operations in the same order on every lane.

The block kernels are generated per law and layout from ``fast.templates.BLOCK_TEMPLATE``
(``block_text``: the region offsets and the structure fields are constants of the
generated module, so every address is a constant plus the lane) and compiled in a
child process (``compile_blocks``) with LLVM options that let it inline the kernels, unroll
their small loops, pay for a few run-time overlap checks and use the widest vectors. The
options are process-wide, so they stay in the child; the caller loads the compiled block
kernels from numba's on-disk cache. Where a law has no block kernels (it is defined in
``__main__``, numba's JIT is disabled, its compile failed) its lanes step one by one: the
same numbers, more slowly.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import subprocess
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from indindo.blocks.plant import N_STATE
from indindo.blocks.rotors import BOX_SIZE

from .codegen import exec_generated, source_digest, write_generated
from .fast.layout import N_EXO, PLANT_WORK_ROWS
from .fast.params import STRUCTURE_FIELDS, UNIFORM_FIELDS, Shared
from .fast.templates import BLOCK_TEMPLATE
from .lanes import LANE_BLOCK
from .metrics import N_SUMS, N_VEHICLE_SUMS
from .registry import S_OWN, Controller

__all__ = ["MIN_BLOCK_LANES", "LLVM_OPTIONS", "AVX512_VECTOR_WIDTH", "BlockLayout",
           "step_arguments", "block_text", "import_generated", "compiled_mark", "llvm_options",
           "block_engines", "usable_cpus", "compile_blocks", "block_layout"]

#: a group of fewer lanes steps lane by lane, and so do fewer lanes beyond a group's last
#: full block: a block computes all its LANE_BLOCK lanes, each about a quarter of a lane
#: stepped alone, so a block costs about as much as this many lanes one by one (and it
#: steps beside the other blocks, on the threads, where those lanes would follow them)
MIN_BLOCK_LANES = max(1, LANE_BLOCK // 4)
#: LLVM options of the compile child: inline every kernel into the lane loop (cold call
#: sites included); unroll the kernels' small loops fully (runtime unrolling would hide
#: their constant trip counts), but not the lane loop, far larger; allow the few run-time
#: overlap checks the lane loop needs. Only the inner loops left, the lane loop is the
#: innermost one, which is what LLVM vectorises.
LLVM_OPTIONS = ("-inline-threshold=100000", "-inline-cold-callsite-threshold=100000",
                "-unroll-runtime=false", "-unroll-threshold=2000",
                "-runtime-memory-check-threshold=1000", "-memory-check-merge-threshold=1000",
                "-vectorizer-min-trip-count=4")
#: doubles per vector on a CPU with AVX-512 (LLVM's x86 default prefers 256-bit vectors)
AVX512_VECTOR_WIDTH = 8


@dataclass(frozen=True)
class BlockLayout:
    """The regions of a block array of one law's lanes, and the structure of its step.

    A block array holds the ``lane`` regions, ``LANE_BLOCK`` copies of each component
    (component-major); the uniform array of the law's blocks holds the ``uniform``
    regions, one copy each (an array of its own: LLVM vectorises the lane loop only if
    what the lanes read alike is not in the array they write): the arrays of
    ``fast.params.UNIFORM_FIELDS``, of the shapes ``uniform_shapes``. ``structure`` holds
    the values of ``fast.params.STRUCTURE_FIELDS`` (the vehicle options' switches and
    state offsets), constants of the generated kernels. ``offsets`` gives the first
    element of each region in its array, ``size`` and ``uniform_size`` the two lengths.
    """

    n_x: int
    c0: int
    c1: int
    n_y: int
    n_u: int
    structure: tuple[tuple[str, int], ...]
    uniform_shapes: tuple[tuple[str, tuple[int, ...]], ...]

    def __post_init__(self) -> None:
        # as a job's JSON gives them back (lists): tuples, so the layout stays hashable
        object.__setattr__(self, "structure", tuple((str(k), v) for k, v in self.structure))
        object.__setattr__(self, "uniform_shapes", tuple(
            (str(k), tuple(int(n) for n in shape)) for k, shape in self.uniform_shapes))

    @property
    def lane_regions(self) -> tuple[tuple[str, int], ...]:
        return (("x", self.n_x), ("x_next", self.n_x), ("y", self.n_y), ("exo", N_EXO),
                ("mass", 1), ("drag", 1), ("bias_acc", 1), ("bias_gyro", 1), ("inertia", 9),
                ("inertia_inv", 9), ("work", PLANT_WORK_ROWS * N_STATE),
                ("sums", N_SUMS + N_VEHICLE_SUMS), ("check", 1), ("outside", 1),
                ("live", 1), ("box_pattern", BOX_SIZE))

    @property
    def uniform_regions(self) -> tuple[tuple[str, int], ...]:
        return tuple((name, math.prod(shape)) for name, shape in self.uniform_shapes)

    @property
    def offsets(self) -> dict[str, int]:
        out, offset = {}, 0
        for name, n in self.lane_regions:
            out[name], offset = offset, offset + n * LANE_BLOCK
        offset = 0
        for name, n in self.uniform_regions:
            out[name], offset = offset, offset + n
        return out

    @property
    def size(self) -> int:
        return sum(n for _, n in self.lane_regions) * LANE_BLOCK

    @property
    def uniform_size(self) -> int:
        return sum(n for _, n in self.uniform_regions)

    def lane(self, blocks: np.ndarray, region: str, n: int) -> np.ndarray:
        """The (n_blocks, n, LANE_BLOCK) array view of lane region ``region`` (n components)."""
        o = self.offsets[region]
        return blocks[:, o:o + n * LANE_BLOCK].reshape(blocks.shape[0], n, LANE_BLOCK)

    def uniform(self, uniform: np.ndarray, region: str) -> np.ndarray:
        """The (n,) view of uniform region ``region`` of the uniform array."""
        o = self.offsets[region]
        return uniform[o:o + dict(self.uniform_regions)[region]]

    def fill_uniform(self, c: Shared) -> np.ndarray:
        """The uniform array of the shared parameters ``c``."""
        uniform = np.zeros(self.uniform_size)
        for name, shape in self.uniform_shapes:
            value = np.asarray(getattr(c, name), dtype=float)
            if value.shape != shape:
                raise ValueError(f"Shared.{name} has shape {value.shape}, the block layout "
                                 f"{shape}")
            self.uniform(uniform, name)[:] = value.ravel()
        return uniform


def step_arguments(layout: BlockLayout) -> str:
    """The arguments of ``Shared`` in a block's step, in its field order, one a line: a
    structure field's constant, a view of a uniform region, else ``c``'s own field."""
    shapes = dict(layout.uniform_shapes)
    out = []
    for name in Shared._fields:
        if name in STRUCTURE_FIELDS:
            out.append(f"K_{name.upper()}")
        elif name in shapes and len(shapes[name]) == 1:
            out.append(f"uniform_vector(uniform, O_{name.upper()}, {shapes[name][0]})")
        elif name in shapes:
            rows, cols = shapes[name]
            out.append(f"uniform_matrix(uniform, O_{name.upper()}, {rows}, {cols})")
        else:
            out.append(f"c.{name}")
    # one per line, each with its field's name (positional: numba builds it so)
    return "\n".join(f"        {arg},  # {name}" for arg, name in zip(out, Shared._fields))


# the compile child: LLVM options first, then the block kernels of the given jobs
_CHILD = """
import json, sys
import llvmlite.binding as llvm
for option in json.loads(sys.argv[1]):
    llvm.set_option("indindo", option)
from indindo.diagrams.block_compile import compile_here
sys.exit(compile_here(json.loads(sys.argv[2])))
"""


def block_text(entry: Controller, layout: BlockLayout) -> tuple[str, str]:
    """The generated module's text and file name for ``entry`` under ``layout``."""
    py_func = entry.law_step.py_func
    offsets = "\n".join(f"O_{name.upper()} = {o}" for name, o in layout.offsets.items())
    constants = "\n".join(f"K_{name.upper()} = {value!r}" for name, value in layout.structure)
    # the digest of what the text compiles and how: the sources, the layout, the options
    digest = hashlib.sha256((source_digest(entry.law_step) + repr(layout)
                             + repr(llvm_options()) + BLOCK_TEMPLATE).encode()).hexdigest()[:16]
    text = BLOCK_TEMPLATE.format(key=entry.key, module=py_func.__module__,
                                 name=py_func.__qualname__, digest=digest, n_x=layout.n_x,
                                 c0=layout.c0, c1=layout.c1, n_y=layout.n_y, n_u=layout.n_u,
                                 n_exo=N_EXO, n_sums=N_SUMS + N_VEHICLE_SUMS, offsets=offsets,
                                 constants=constants, step_arguments=step_arguments(layout))
    return text, f"blocks_{entry.key}_{digest}"


def _write(text: str, name: str) -> Path:
    return write_generated(text, name)


def import_generated(name: str, path: Path):
    """The generated block module ``name`` at ``path`` (imported once per process)."""
    module_name = f"indindo_engine_{name}"
    if module_name in sys.modules:  # the name carries the digest of the text
        return sys.modules[module_name]
    return exec_generated(module_name, path)


def compiled_mark(path: Path) -> Path:
    return path.with_suffix(".compiled")


def llvm_options() -> list[str]:
    """The compile child's LLVM options on this CPU (``LLVM_OPTIONS``, plus the vector
    width of AVX-512 where the CPU has it)."""
    import llvmlite.binding as llvm

    options = list(LLVM_OPTIONS)
    if llvm.get_host_cpu_features().get("avx512f", False):
        options.append(f"-force-vector-width={AVX512_VECTOR_WIDTH}")
    return options


_MODULES: dict[tuple, object] = {}
#: the generated modules whose compile failed in this process (not tried again)
_FAILED: set[str] = set()


def block_engines(entries: list[Controller], layouts: list[BlockLayout],
                  compile_missing: list[bool] | None = None,
                  children: int | None = None) -> list:
    """The compiled block kernels of each (law, layout), or None where there are none
    (``children``: the compile children at most, as ``compile_blocks``).

    Compiles the missing ones first, in child processes at once (``compile_blocks``), where
    ``compile_missing`` says so (default: everywhere); elsewhere a missing one is None.
    """
    out: list = [None] * len(entries)
    if numba.config.DISABLE_JIT:
        return out
    if compile_missing is None:
        compile_missing = [True] * len(entries)
    jobs, pending = [], {}
    for i, (entry, layout) in enumerate(zip(entries, layouts)):
        ident = (entry.key, id(entry.law_step), layout)
        if ident in _MODULES:
            out[i] = _MODULES[ident]
        elif entry.law_step.py_func.__module__ != "__main__":  # else no child can import it
            text, name = block_text(entry, layout)
            path = _write(text, name)
            if name in _FAILED:
                continue
            if not compiled_mark(path).exists():
                if not compile_missing[i]:
                    continue
                jobs.append({"key": entry.key, "module": entry.law_step.py_func.__module__,
                             "name": name, "path": str(path), "layout": layout.__dict__})
            pending[i] = (ident, name, path)
    if jobs:
        problem = compile_blocks(jobs, children)
        if problem:
            warnings.warn(f"lane blocks unavailable, stepping lane by lane: {problem}",
                          RuntimeWarning, stacklevel=3)
    for i, (ident, name, path) in pending.items():
        if compiled_mark(path).exists():
            out[i] = _MODULES[ident] = import_generated(name, path)
        else:  # its compile failed: lane by lane
            _FAILED.add(name)
    return out


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity where the system says, else all)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def compile_blocks(jobs: list[dict], children: int | None = None) -> str:
    """Compile the block kernels of ``jobs`` into numba's cache in child processes (the
    LLVM options of ``llvm_options`` stay in them), at the same time: ``children`` of them
    (default ``usable_cpus()``, at most one per job), each a share of the jobs dealt in
    turn (a child compiles the kernels its jobs share once). The last error line of the
    first child that failed, else ``""``; the jobs of the others are compiled."""
    n = max(1, min(len(jobs), children or usable_cpus()))
    options = json.dumps(llvm_options())
    running = [subprocess.Popen([sys.executable, "-c", _CHILD, options, json.dumps(jobs[i::n])],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
               for i in range(n)]
    problems = []
    for child in running:
        _, err = child.communicate()
        if child.returncode != 0:
            lines = [line for line in err.splitlines() if line.strip()]
            problems.append(lines[-1] if lines else
                            f"compile child exited with {child.returncode}")
    return problems[0] if problems else ""


def block_layout(entry: Controller, lanes, c: Shared) -> BlockLayout:
    """The block layout of a law whose lane state is laid out as ``lanes``
    (``fast.state.LaneLayout``: its states, its own at ``[c0, c1)``) under the shared
    parameters ``c`` (``fast.params.shared_parameters``)."""
    return BlockLayout(n_x=lanes.n_states, c0=lanes.c0, c1=lanes.c1,
                       n_y=S_OWN + entry.n_out + entry.n_scratch, n_u=c.F.shape[1],
                       structure=tuple((name, _constant(getattr(c, name)))
                                       for name in STRUCTURE_FIELDS),
                       uniform_shapes=tuple((name, np.shape(getattr(c, name)))
                                            for name in UNIFORM_FIELDS))


def _constant(value) -> bool | int:
    """A structure field as a Python constant (a flag stays a flag)."""
    return bool(value) if isinstance(value, (bool, np.bool_)) else int(value)
