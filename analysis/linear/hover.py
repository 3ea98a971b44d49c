"""The hover operating point of a law's loop and its linear models: the equilibrium,
``ct.linearize`` of the python-control loop and the fast engine's central-difference
Jacobian (see the package's docstring)."""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from indindo.blocks._lazy import control as ct
from indindo.blocks.parameters import DEFAULT_SETTINGS, Case, Settings
from indindo.blocks.plant import plant_initial_state
from indindo.diagrams import fast, registry
from indindo.diagrams.loops import build_chain, make_loop
from indindo.diagrams.fast.layout import EXOGENOUS
from indindo.diagrams.registry import S_OWN

__all__ = ["D_EXT", "EQUILIBRIUM_TOL", "N_EXO", "equilibrium_residual", "fast_jacobian",
           "fast_stepper", "hover_case", "hover_equilibrium", "hover_samples", "hover_settings",
           "linearize_loop", "step_jacobian"]

N_EXO = EXOGENOUS.width
D_EXT = EXOGENOUS.slice("d_ext")  # d_ext in the exogenous vector (``fast.layout.EXOGENOUS``)
EQUILIBRIUM_TOL = 1e-13         # max |x_next - x| of the hover equilibrium


# ------------------------------------------------------------------ operating point
def hover_settings(settings: Settings = DEFAULT_SETTINGS) -> Settings:
    """The settings with the reference held at ``[0, 0, z0]`` and the vehicle starting there."""
    ref = replace(settings.reference, amplitude_x=0.0, amplitude_y=0.0)
    return replace(settings, reference=ref,
                   initial_position=(0.0, 0.0, float(settings.reference.altitude)))


def hover_case(mass_variation: float = 0.0, inertia_variation: float = 0.0) -> Case:
    """A deterministic case (no wind, ideal sensors) with the given mismatch."""
    return Case(f"hover_dm{mass_variation:+.3f}_dJ{inertia_variation:+.3f}",
                mass_variation=float(mass_variation), inertia_variation=float(inertia_variation))


def hover_samples(settings: Settings, case: Case) -> dict:
    """The first samples (``diagrams.loops.first_samples``) of a vehicle resting at hover.

    ``p = [0, 0, z0]``, ``v = 0``, ``R = I``, ``Omega = 0`` under the true hover wrench
    ``[0, 0, m g, 0, 0, 0]`` (``m = m_n (1 + dm)``), no wind or external wrench: the true
    acceleration is zero, so an ideal IMU reads zero.
    """
    if case.sensor.bias_acc or case.sensor.bias_gyro:
        raise ValueError(f"case must have unbiased sensors at hover, got sensor "
                         f"{case.sensor.name!r}")
    m = float(settings.platform.mass) * (1.0 + case.mass_variation)
    body = np.zeros(18)
    body[2] = settings.reference.altitude
    body[6:15] = np.eye(3).ravel()
    return dict(x0=body, w_hover=np.array([0.0, 0.0, m * float(settings.platform.gravity),
                                           0.0, 0.0, 0.0]),
                v_wind0=np.zeros(3), d_ext0=np.zeros(6), acc_meas0=np.zeros(3),
                omega_meas0=np.zeros(3), omega_f0=np.zeros(3))


def hover_equilibrium(controller: str, settings: Settings, case: Case, *,
                      tol: float = EQUILIBRIUM_TOL, max_iter: int = 6) -> np.ndarray:
    """The hover equilibrium state of ``make_loop(controller, settings, case)``.

    The start is the vehicle at rest at the reference point under its true hover wrench
    (``hover_samples``, held by the plant) and every controller block at its own initial
    state rule (``Part.init`` of the registry entry) for those samples: filters at rest,
    observers' previous velocity, rate and attitude, ``d_hat = 0``, the ESO's ``z1`` at
    the velocity or rate. With the nominal model that is the equilibrium. Under a mass or
    inertia mismatch it is not (the observers settle at ``d_hat = (m_n - m) g e3``; plain
    NDI, without an observer, hovers off the reference by ``e_p,z = -dm g / K_p,z``), so
    Newton steps on the whole loop state, with the fast engine's central-difference
    Jacobian, move it to the fixed point until one python-control update moves it by at
    most ``tol`` (the loop is affine near rest, so one or two steps do). The update is the
    fast engine's (``fast_stepper``), equal to the python-control loop's
    (``equilibrium_residual`` measures the latter).
    """
    entry = registry.get(controller)
    layout = fast.lane_layout(controller, settings)
    s = hover_samples(settings, case)
    _, _, _, inits = build_chain(entry, settings, case, lambda name: name)
    x = np.zeros(layout.n_states)
    x[layout.blocks["plant"]] = plant_initial_state(s["x0"], s["w_hover"], s["v_wind0"],
                                                    s["d_ext0"])
    for name, init in inits.items():
        where = layout.blocks[name]
        x[where] = np.asarray(init(s, settings), dtype=float).reshape(where.stop - where.start)
    zero = np.zeros(N_EXO)
    f = fast_stepper(controller, settings, case)  # the python-control update, compiled
    for _ in range(max_iter):
        step = f(x, zero) - x
        if np.max(np.abs(step)) <= tol:
            return x
        A = fast_jacobian(controller, settings, case, x)
        x = x + np.linalg.solve(np.eye(x.size) - A, step)
    raise ValueError(f"no hover equilibrium of {controller!r} for case {case.name!r}: "
                     f"{max_iter} Newton steps leave a residual {np.max(np.abs(step)):.3g}")


def equilibrium_residual(controller: str, settings: Settings, case: Case,
                         x: np.ndarray) -> float:
    """``max |x_next - x|`` after one update of the python-control loop (no inputs)."""
    loop = make_loop(controller, settings, case)
    return float(np.max(np.abs(loop.dynamics(0.0, x, np.zeros(N_EXO)) - x)))


# ------------------------------------------------------------------ linear models
def linearize_loop(controller: str, settings: Settings, case: Case, *,
                   eps: float = 1e-7, x: np.ndarray | None = None) -> ct.StateSpace:
    """``ct.linearize`` of the python-control loop at its hover equilibrium (dt = Ts).

    Signal names are kept, so ``lin[["e_p[0]"], ["d_ext[0]"]]``-style indexing by
    ``lin.output_labels`` / ``lin.input_labels`` works. ``x``: the equilibrium, when
    already computed (``hover_equilibrium``).
    """
    loop = make_loop(controller, settings, case)
    x = hover_equilibrium(controller, settings, case) if x is None else np.asarray(x, float)
    return ct.linearize(loop, x, np.zeros(N_EXO), eps=eps, copy_names=True)


@functools.lru_cache(maxsize=8)
def _packed(controller: str, settings: Settings) -> tuple:
    entry = registry.get(controller)
    return (fast.engine(entry).step, fast.lane_layout(controller, settings),
            fast.shared_parameters(settings, controller), entry.pack(settings),
            S_OWN + entry.n_out + entry.n_scratch)


@functools.lru_cache(maxsize=64)
def _lanes_and_check(controller: str, settings: Settings, case: Case) -> tuple:
    """The case's lane parameters and whether the packed step equals ``fast_step`` (the
    check of ``fast_stepper``, once per law, settings and case)."""
    step, layout, shared, pack, n_y = _packed(controller, settings)
    lanes = fast.lane_parameters([controller], [case], settings)
    packed = _packed_step(controller, settings, lanes)
    x0 = np.zeros(layout.n_states)
    x0[2], x0[6:15:4] = 1.0, 1.0  # R = I, above ground
    e0 = np.linspace(-1e-2, 1e-2, N_EXO)
    try:
        same = all(np.array_equal(packed(x0, e0, t),
                                  fast.fast_step(controller, settings, case, x0, e0, t),
                                  equal_nan=True) for t in (0.0, 0.37))
    except Exception:  # noqa: BLE001  (another signature of the engine's step)
        same = False
    return lanes, same


def _packed_step(controller: str, settings: Settings, lanes) -> Callable:
    step, layout, shared, pack, n_y = _packed(controller, settings)
    work = np.zeros((5, 18))
    box = (np.zeros((getattr(fast, "BOX_WORK", 0), 6)),
           np.zeros(getattr(fast, "BOX_STATUS", 0), dtype=np.int64))

    def packed(x: np.ndarray, exo: np.ndarray, t: float = 0.0) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != (layout.n_states,):
            raise ValueError(f"x must have shape ({layout.n_states},) for {controller!r}, "
                             f"got {x.shape}")
        xn = np.zeros(layout.n_states)
        step(layout.c0, layout.c1, float(t), x.copy(),
             np.asarray(exo, dtype=float).reshape(N_EXO),
             lanes.mass[0], lanes.inertia[0], lanes.inertia_inv[0], lanes.drag[0],
             lanes.bias_acc[0], lanes.bias_gyro[0], shared, pack, work, *box, xn, np.zeros(n_y))
        return xn

    return packed


def fast_stepper(controller: str, settings: Settings,
                 case: Case) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """``f(x, exo, t=0) -> x_next``: ``fast.fast_step`` (t enters the reference only) with
    its parameters packed once.

    The Jacobians call it thousands of times, and ``fast_step`` packs the settings on
    every call. The compiled step is called with the arguments ``fast_step`` passes; it
    is checked against ``fast_step`` once per law, settings and case (bitwise, at the
    hover start under a test input, at two times), and ``fast_step`` itself is used when
    the two differ in any way. Each stepper has its own work buffers.
    """
    lanes, same = _lanes_and_check(controller, settings, case)
    if same:
        return _packed_step(controller, settings, lanes)

    def plain(x: np.ndarray, exo: np.ndarray, t: float = 0.0) -> np.ndarray:
        return fast.fast_step(controller, settings, case, x, exo, t)

    return plain


def fast_jacobian(controller: str, settings: Settings, case: Case,
                  x: np.ndarray | None = None, *, eps: float = 1e-7,
                  inputs: bool = False):
    """Central-difference Jacobian of the fast engine's step (``fast_stepper``) at ``x``.

    Returns ``A`` (n, n), or ``(A, B)`` with ``B`` (n, N_EXO) w.r.t. the exogenous inputs when
    ``inputs``. Steps are ``eps * max(1, |x_i|)``.
    """
    x = hover_equilibrium(controller, settings, case) if x is None else np.asarray(x, float)
    f = fast_stepper(controller, settings, case)
    return step_jacobian(f, x, np.zeros(N_EXO), eps=eps, inputs=inputs)


def step_jacobian(f: Callable, x: np.ndarray, exo: np.ndarray, *, eps: float = 1e-7,
                  inputs: bool = True):
    """Central differences of a step ``f(x, exo)``: ``A`` (n, n) in ``x`` (steps
    ``eps * max(1, |x_i|)``) and, when ``inputs``, ``(A, B)`` with ``B`` (n, N_EXO) in ``exo``."""
    n = x.size
    A = np.zeros((n, n))
    for i in range(n):
        h = eps * max(1.0, abs(x[i]))
        d = np.zeros(n)
        d[i] = h
        A[:, i] = (f(x + d, exo) - f(x - d, exo)) / (2 * h)
    if not inputs:
        return A
    B = np.zeros((n, N_EXO))
    for j in range(N_EXO):
        d = np.zeros(N_EXO)
        d[j] = eps
        B[:, j] = (f(x, exo + d) - f(x, exo - d)) / (2 * eps)
    return A, B

