"""The reference registry: every path the engines can fly, and how a run starts on it.

Like the controller registry, each entry has a key, a label, its parameter dataclass,
its compiled kernel ``path_kernel(t, p, out)`` (``blocks.paths``' signature: the (24,)
reference output of ``REFERENCE_LAYOUT``) and, through ``reference_block``, its
python-control source block. ``Settings.reference`` holds one of the registered
parameter dataclasses; its key is the class attribute ``reference_key``.

Registered (MODEL.md S18):

- ``"lissajous"``: the paper's Lissajous (``parameters.Lissajous``, S7), the default;
  both engines call ``blocks.reference.lissajous`` on its six numbers exactly as before;
- ``"lissajous_scaled"``: ``paths.ScaledLissajous``, the Lissajous at a speed factor;
- ``"hover"``: ``paths.Hover``, a fixed point (an external-wrench profile
  ``paths.WrenchSteps`` reaches the fast engine through ``run_lanes(d_ext=...)``);
- ``"min_jerk_steps"``: ``paths.MinJerkSteps``, minimum-jerk moves between waypoints;
- ``"figure8"``: ``paths.FigureEight``, a figure-8 at a chosen peak speed.

The engines read a path as one packed array (``pack_reference``): the path's own
parameters, then ``REFERENCE_TAIL`` numbers ``[T_r, p0 (3), ramp, code]``. The compiled
``path_output`` dispatches on the integer ``code`` of the built-in paths; a path
registered later (``register``) runs through its own kernel step by step
(``fill_reference``), in both engines alike.

Start options (``Settings.start``, ``START_OPTIONS``): ``"paper"`` (``p0 =
Settings.initial_position``, ``v0 = 0``), ``"on_path"`` (``p0, v0`` of the reference at
``t = 0``; level attitude, zero rates, as every registered path flies) and ``"ramp_in"``
(``paths.RampIn`` from the paper's start at rest over ``Settings.ramp_time``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ._jit import driver, kernel
from ._lazy import control as ct
from .parameters import START_OPTIONS, Lissajous, Settings
from .paths import (REFERENCE_LAYOUT, REFERENCE_OFFSETS, REFERENCE_SIZE, FigureEight, Hover,
                    MinJerkSteps, RampIn, ScaledLissajous, WrenchSteps, figure8, hover,
                    lissajous_scaled, min_jerk_steps, ramp_in, wrench_steps)
from .reference import lissajous, reference
from .signals import signals
from .validators import show

__all__ = ["ReferenceEntry", "register", "get", "keys", "entries", "entry_of",
           "paper_lissajous", "path_output", "reference_chunk_compiled", "fill_reference",
           "pack_reference", "evaluate_packed", "ramp_of", "reference_block", "initial_motion",
           "path_label", "wrench_profile",
           "REFERENCE_TAIL", "BUILTIN_CODES", "DEFAULT_REFERENCE"]

#: Numbers after a path's parameters in ``pack_reference``: ``[T_r, p0 (3), ramp, code]``.
REFERENCE_TAIL = 6
#: The key of the default reference (the paper's).
DEFAULT_REFERENCE = "lissajous"


@kernel
def paper_lissajous(t, p, out):
    """The paper's Lissajous (S7) in ``path_kernel`` form: ``p = [A_x, A_y, a_x, a_y,
    delta_x, z0]``, ``blocks.reference.lissajous`` on them."""
    lissajous(t, p[0], p[1], p[2], p[3], p[4], p[5], out)


@dataclass(frozen=True)
class ReferenceEntry:
    """One registered reference path.

    ``key`` as the CLI and the scenario file name it; ``label`` for tables and figures;
    ``kind`` its parameter dataclass (frozen, with ``pack()`` and the class attribute
    ``reference_key == key``); ``kernel`` its compiled ``path_kernel(t, p, out)``;
    ``code`` its integer code in the packed array (``path_output`` dispatches on the
    built-in codes).
    """

    key: str
    label: str
    kind: type
    kernel: Callable
    code: int

    def pack(self, path) -> np.ndarray:
        """The path's parameters (n,) as its kernel takes them."""
        if isinstance(path, Lissajous):
            return np.array([path.amplitude_x, path.amplitude_y, path.frequency_x,
                             path.frequency_y, path.phase_x, path.altitude], dtype=float)
        return np.asarray(path.pack(), dtype=float).reshape(-1)


_REGISTRY: dict[str, ReferenceEntry] = {}


def register(key: str, label: str, kind: type, path_kernel: Callable) -> ReferenceEntry:
    """Register a reference path; returns its entry.

    Raises
    ------
    ValueError
        If ``key`` is taken or is not ``kind.reference_key``, or ``kind`` is registered.
    """
    if not isinstance(key, str) or not key.isidentifier():
        raise ValueError(f"reference key must be an identifier, got {show(key)}")
    if key in _REGISTRY:
        raise ValueError(f"reference key {key!r} is already registered")
    if getattr(kind, "reference_key", None) != key:
        raise ValueError(f"{getattr(kind, '__name__', kind)}.reference_key must be {key!r}, "
                         f"got {show(getattr(kind, 'reference_key', None))}")
    if any(e.kind is kind for e in _REGISTRY.values()):
        raise ValueError(f"{kind.__name__} is already registered")
    entry = ReferenceEntry(key, label, kind, path_kernel, len(_REGISTRY))
    _REGISTRY[key] = entry
    return entry


def get(key: str) -> ReferenceEntry:
    """The entry of ``key``; a one-line error naming the known keys otherwise."""
    try:
        return _REGISTRY[key]
    except (KeyError, TypeError):
        raise ValueError(f"reference path must be one of {', '.join(_REGISTRY)}, "
                         f"got {show(key)}") from None


def keys() -> tuple[str, ...]:
    """Registered keys, in registration order."""
    return tuple(_REGISTRY)


def entries() -> tuple[ReferenceEntry, ...]:
    """Registered entries, in registration order."""
    return tuple(_REGISTRY.values())


def entry_of(path) -> ReferenceEntry:
    """The entry of a path instance (by its ``reference_key``, and its kind)."""
    entry = get(getattr(type(path), "reference_key", None))
    if type(path) is not entry.kind:
        raise ValueError(f"reference path of key {entry.key!r} must be a "
                         f"{entry.kind.__name__}, got {show(path)}")
    return entry


def path_label(settings: Settings) -> str:
    """``"<label> (<start>)"``: what a run's manifest names."""
    return f"{entry_of(settings.reference).label}, start {settings.start}"


register("lissajous", "paper's Lissajous", Lissajous, paper_lissajous)
register("lissajous_scaled", "scaled Lissajous", ScaledLissajous, lissajous_scaled)
register("hover", "hover", Hover, hover)
register("min_jerk_steps", "minimum-jerk steps", MinJerkSteps, min_jerk_steps)
register("figure8", "figure-8", FigureEight, figure8)
#: Codes ``path_output`` evaluates compiled (the paths registered above).
BUILTIN_CODES = len(_REGISTRY)


# ----------------------------------------------------------------- the packed path
def ramp_of(settings: Settings) -> RampIn | None:
    """The ramp-in of ``settings`` (``start == "ramp_in"``): from the paper's start
    ``initial_position`` at rest over ``ramp_time``; else None."""
    if settings.start != "ramp_in":
        return None
    return RampIn(start_position=tuple(settings.initial_position),
                  ramp_time=settings.ramp_time)


def pack_reference(settings: Settings) -> np.ndarray:
    """The reference of ``settings`` as the engines read it:
    ``[path parameters (n), T_r, p0 (3), ramp (0/1), code]``.

    For the paper's Lissajous the first six numbers are those of
    ``blocks.reference.reference_arrays``.
    """
    entry = entry_of(settings.reference)
    ramp = ramp_of(settings)
    tail = np.zeros(REFERENCE_TAIL)
    if ramp is not None:
        tail[0:4] = ramp.pack()
        tail[4] = 1.0
    tail[5] = entry.code
    return np.concatenate([entry.pack(settings.reference), tail])


@kernel
def path_output(t, packed, out):
    """The reference (24,) of a packed path (``pack_reference``) at ``t`` into ``out``.

    Dispatch on the built-in code (0: the paper's Lissajous, ``blocks.reference.lissajous``
    on ``packed[0:6]`` as the engines always called it; 1-4: ``paths``' kernels), then the
    ramp-in (``paths.ramp_in``) when ``packed[-2]`` is set. A code beyond the built-in
    ones leaves ``out`` untouched (``fill_reference`` runs such paths).
    """
    n = packed.shape[0]
    code = int(packed[n - 1])
    p = packed[0:n - REFERENCE_TAIL]
    if code == 0:
        lissajous(t, packed[0], packed[1], packed[2], packed[3], packed[4], packed[5], out)
    elif code == 1:
        lissajous_scaled(t, p, out)
    elif code == 2:
        hover(t, p, out)
    elif code == 3:
        min_jerk_steps(t, p, out)
    elif code == 4:
        figure8(t, p, out)
    if packed[n - 2] != 0.0:
        ramp_in(t, packed[n - REFERENCE_TAIL:n - 2], out, out)


@driver
def reference_chunk_compiled(k0, n, sample_time, packed, out):
    """``path_output`` at ``t_k = k Ts`` for ``k = k0 .. k0 + n - 1`` into ``out[:n]``."""
    for j in range(n):
        k = k0 + j
        path_output(k * sample_time, packed, out[j])


def _path_kernel(packed: np.ndarray) -> tuple[Callable, np.ndarray, np.ndarray | None]:
    """The kernel of a packed path beyond the built-in codes, its parameters, its ramp."""
    code = int(packed[-1])
    entry = next(e for e in _REGISTRY.values() if e.code == code)
    ramp = packed[-REFERENCE_TAIL:-2] if packed[-2] != 0.0 else None
    return entry.kernel, np.ascontiguousarray(packed[:-REFERENCE_TAIL]), ramp


def fill_reference(k0: int, n: int, sample_time: float, packed: np.ndarray,
                   out: np.ndarray) -> None:
    """The reference of steps ``k0 .. k0 + n - 1`` into ``out[:n]`` (n, 24): compiled for
    the built-in paths (``reference_chunk_compiled``), else the path's own kernel step by
    step at the same ``t_k = k Ts``."""
    if int(packed[-1]) < BUILTIN_CODES:
        reference_chunk_compiled(k0, n, sample_time, packed, out)
        return
    f, p, ramp = _path_kernel(packed)
    for j in range(n):
        t = float((k0 + j) * sample_time)
        f(t, p, out[j])
        if ramp is not None:
            ramp_in(t, ramp, out[j], out[j])


def evaluate_packed(t: float, packed: np.ndarray) -> np.ndarray:
    """The reference (24,) of a packed path at ``t`` (either kind of path)."""
    out = np.empty((1, REFERENCE_SIZE))
    if int(packed[-1]) < BUILTIN_CODES:
        path_output(float(t), packed, out[0])
    else:
        f, p, ramp = _path_kernel(packed)
        f(float(t), p, out[0])
        if ramp is not None:
            ramp_in(float(t), ramp, out[0], out[0])
    return out[0]


# --------------------------------------------------------------- python-control
def reference_block(settings: Settings, sample_time: float, *,
                    name: str = "reference") -> "ct.NonlinearIOSystem":
    """The reference source block of ``settings`` (no inputs, no state).

    The paper's Lissajous without a ramp is ``blocks.reference.reference`` itself; any
    other path (or start) evaluates the packed path as the fast engine does
    (``evaluate_packed``). Outputs as ``REFERENCE_LAYOUT``.
    """
    if isinstance(settings.reference, Lissajous) and settings.start != "ramp_in":
        return reference(settings.reference, sample_time, name=name)
    if not (math.isfinite(sample_time) and sample_time > 0):
        raise ValueError(f"sample_time must be positive and finite, got {sample_time!r}")
    packed = pack_reference(settings)

    def output(t, x, u, params):
        return evaluate_packed(float(t), packed)

    return ct.nlsys(None, output, name=name, dt=sample_time, inputs=[],
                    outputs=signals(*REFERENCE_LAYOUT))


# ------------------------------------------------------------------------ start
def initial_motion(settings: Settings) -> tuple[np.ndarray, np.ndarray]:
    """``(p0, v0)`` of the start option (``Settings.start``).

    ``"paper"`` and ``"ramp_in"``: ``initial_position`` at rest (the ramp starts there);
    ``"on_path"``: the reference's ``p_r(0)``, ``v_r(0)`` (attitude level, rates zero:
    every registered path flies at ``R_r = I``, ``Omega_r = 0``).
    """
    if settings.start == "on_path":
        out = evaluate_packed(0.0, pack_reference(settings))
        o_p, o_v = REFERENCE_OFFSETS["p_r"], REFERENCE_OFFSETS["v_r"]
        return out[o_p:o_p + 3].copy(), out[o_v:o_v + 3].copy()
    if settings.start not in START_OPTIONS:  # Settings checks it; a guard for copies
        raise ValueError(f"Settings.start must be one of {START_OPTIONS}, "
                         f"got {show(settings.start)}")
    return np.asarray(settings.initial_position, dtype=float), np.zeros(3)


def wrench_profile(steps: WrenchSteps, n_steps: int, sample_time: float) -> np.ndarray:
    """The external wrench ``d_ext(t_k)`` (eq. P3) at ``t_k = k Ts``, ``k < n_steps``: the
    (n_steps, 6) profile the fast engine takes (``run_lanes(d_ext=...)``, ``simulate_fast``)
    to fly a ``Hover`` against ``steps``."""
    if not isinstance(steps, WrenchSteps):
        raise ValueError(f"steps must be a WrenchSteps, got {show(steps)}")
    n = int(n_steps)
    if n != n_steps or n < 1:
        raise ValueError(f"n_steps must be an integer >= 1, got {show(n_steps)}")
    p, out = steps.pack(), np.empty((n, 6))
    for k in range(n):
        wrench_steps(k * float(sample_time), p, out[k])
    return out
