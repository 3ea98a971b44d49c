"""Closed-loop linearisation about hover, mismatch stability map, disturbance responses.

The python-control loop of every registered law (``diagrams.loops.make_loop``) is
linearised with ``ct.linearize`` about hover with the reference held at a point
(Lissajous amplitudes 0). The equilibrium (``hover_equilibrium``) starts from the true
hover wrench ``m g e3`` held by the plant and each controller block at its own initial
state rule (``Part.init``) for a vehicle at rest; Newton steps on the loop state then
move the observers to their fixed point ``d_hat = (m_n - m) g e3`` under a mismatch (and
plain NDI, which has no observer, off the reference point); one update step leaves it
unchanged to rounding.

Discrete eigenvalues ``z`` map to continuous equivalents ``s = ln(z)/Ts``. Modes with
``|z| ~ 0`` have no such equivalent and are counted apart: the six directions off SO(3)
that the projection of S3 removes in one step, the held wind and external wrench, and
states that copy another one step late (the INDI differentiator's memory of the filtered
gyro, the held wrench, the observers' previous velocity, rate and attitude).

The stability map (spectral radius of the linearised step over mass and inertia
variation, the paper's pair) uses the Jacobian of the fast engine's step
(``diagrams.fast.fast_step``, central differences), which agrees with ``ct.linearize``
of the python-control loop (``mode_difference``: repeated poles compared as clusters);
boundaries found on the map are checked by time simulation (``fast.simulate_from``) on
either side.

``summary`` computes every number as plain data; every sentence of the section with a
number or a verdict is computed from it (``report.linear``), the figures are
``report.linear_figures``, the command is ``indindo linear [--json FILE] [--out DIR]``
(``commands.linear``, with its progress on stderr).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from indindo.blocks._lazy import control as ct
from indindo.blocks.parameters import DEFAULT_SETTINGS, Case, ObserverGains, Settings
from indindo.blocks.tracking import attitude_error
from indindo.blocks.plant import plant_initial_state
from indindo.diagrams import fast, registry
from indindo.diagrams.loops import CONTROLLERS, build_chain, make_loop
from indindo.diagrams.registry import S_OWN

from .frequency import ESTIMATORS, estimator_poles

__all__ = ["BOUNDARY_SEARCH", "CHECK_STEPS", "CLUSTER_RADIUS", "D_EXT", "EQUILIBRIUM_TOL",
           "FREQUENCIES", "MISMATCHES", "MISMATCH_RANGE", "Modes", "N_EXO", "OUTER_LOOP_RTOL",
           "RATIO_TOL", "SLOW_MODE_LIMIT", "VANISHING", "ZERO_TOL", "attitude_error_from_states",
           "discrete_boundary_closed_form", "disturbance_channel", "equilibrium_residual",
           "estimator_bandwidths", "fast_jacobian", "fast_stepper", "gain_at", "hover_case",
           "hover_equilibrium", "hover_samples", "hover_settings", "inner_spectral_radius",
           "linear_laws", "linearize_loop",
           "match_outer_loop", "mode_difference", "modes", "outer_loop_roots",
           "perturbation_growth", "simulate_from", "simulated_amplitude", "spectral_radius",
           "step_jacobian",
           "stability_boundary", "stability_map", "summary"]

N_EXO = 15
D_EXT = slice(3, 9)             # d_ext in the exogenous vector [v_wind, d_ext, n_acc, n_gyro]
ZERO_TOL = 1e-6                 # |z| below this: a one-step (deadbeat) mode
EQUILIBRIUM_TOL = 1e-13         # max |x_next - x| of the hover equilibrium
MISMATCH_RANGE = (-0.6, 1.5)    # dm, dJ range of the stability map
FREQUENCIES = (1.0, 2.0)        # trajectory frequencies a_x, a_y [rad/s]
MISMATCHES = (-0.2, 0.0, 0.2)   # dm = dJ of the disturbance responses
CLUSTER_RADIUS = 1e-4          # eigenvalues closer than this in z form one (repeated) pole
CHECK_STEPS = 100               # steps of the time-simulation check of a boundary
BOUNDARY_SEARCH = (-0.9999, MISMATCH_RANGE[0])  # variations searched for a boundary
SLOW_MODE_LIMIT = 100.0         # [rad/s] modes slower than this are compared across engines
OUTER_LOOP_RTOL = 0.01          # a mode within 1 % of an outer-loop root is that root
RATIO_TOL = 0.1                 # ratios within 10 % of a reference count as equal
VANISHING = -0.9                # a boundary below this needs a true mass/inertia < 10 % of m_n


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
            fast.shared_parameters(settings), entry.pack(settings),
            S_OWN + entry.n_out + entry.n_scratch)


def fast_stepper(controller: str, settings: Settings,
                 case: Case) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """``f(x, exo) -> x_next``: ``fast.fast_step`` at t = 0 with its parameters packed once.

    The Jacobians call it thousands of times, and ``fast_step`` packs the settings on
    every call. The compiled step is called with the arguments ``fast_step`` passes; it
    is checked once against ``fast_step`` (bitwise, at the hover start under a test
    input), and ``fast_step`` itself is used when the two differ in any way.
    """
    step, layout, shared, pack, n_y = _packed(controller, settings)
    lanes = fast.lane_parameters([controller], [case], settings)
    work = np.zeros((5, 18))
    box = (np.zeros((getattr(fast, "BOX_WORK", 0), 6)),
           np.zeros(getattr(fast, "BOX_STATUS", 0), dtype=np.int64))

    def packed(x: np.ndarray, exo: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != (layout.n_states,):
            raise ValueError(f"x must have shape ({layout.n_states},) for {controller!r}, "
                             f"got {x.shape}")
        xn = np.zeros(layout.n_states)
        step(layout.c0, layout.c1, 0.0, x.copy(), np.asarray(exo, dtype=float).reshape(N_EXO),
             lanes.mass[0], lanes.inertia[0], lanes.inertia_inv[0], lanes.drag[0],
             lanes.bias_acc[0], lanes.bias_gyro[0], shared, pack, work, *box, xn, np.zeros(n_y))
        return xn

    def plain(x: np.ndarray, exo: np.ndarray) -> np.ndarray:
        return fast.fast_step(controller, settings, case, x, exo)

    x0 = np.zeros(layout.n_states)
    x0[2], x0[6:15:4] = 1.0, 1.0  # R = I, above ground
    e0 = np.linspace(-1e-2, 1e-2, N_EXO)
    try:
        same = np.array_equal(packed(x0, e0), plain(x0, e0), equal_nan=True)
    except Exception:  # noqa: BLE001  (another signature of the engine's step)
        same = False
    return packed if same else plain


def fast_jacobian(controller: str, settings: Settings, case: Case,
                  x: np.ndarray | None = None, *, eps: float = 1e-7,
                  inputs: bool = False):
    """Central-difference Jacobian of the fast engine's step (``fast_stepper``) at ``x``.

    Returns ``A`` (n, n), or ``(A, B)`` with ``B`` (n, 15) w.r.t. the exogenous inputs when
    ``inputs``. Steps are ``eps * max(1, |x_i|)``.
    """
    x = hover_equilibrium(controller, settings, case) if x is None else np.asarray(x, float)
    f = fast_stepper(controller, settings, case)
    return step_jacobian(f, x, np.zeros(N_EXO), eps=eps, inputs=inputs)


def step_jacobian(f: Callable, x: np.ndarray, exo: np.ndarray, *, eps: float = 1e-7,
                  inputs: bool = True):
    """Central differences of a step ``f(x, exo)``: ``A`` (n, n) in ``x`` (steps
    ``eps * max(1, |x_i|)``) and, when ``inputs``, ``(A, B)`` with ``B`` (n, 15) in ``exo``."""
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


@dataclass
class Modes:
    """Eigen-structure of a linearised discrete loop.

    ``z``: all discrete eigenvalues; ``s``: continuous equivalents ``ln(z)/Ts`` of the
    modes with ``|z| > zero_tol`` (sorted slowest first, i.e. by decreasing real part);
    ``n_zero``: modes with ``|z| <= zero_tol`` (one-step modes, reported apart).
    """

    z: np.ndarray
    s: np.ndarray
    n_zero: int
    sample_time: float

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.z)))

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    def damping(self) -> np.ndarray:
        """Damping ratio ``-Re(s)/|s|`` of each mode in ``s``."""
        return -self.s.real / np.abs(self.s)

    def natural_frequency(self) -> np.ndarray:
        """``|s|`` [rad/s]."""
        return np.abs(self.s)

    def slowest(self, n: int = 6) -> list[dict]:
        """The ``n`` slowest modes (conjugate pairs once): s, frequency, damping."""
        out, seen = [], []
        for s in self.s:
            if any(abs(s.conjugate() - t) < 1e-9 * max(1, abs(s)) for t in seen):
                continue
            seen.append(s)
            out.append({"real_rad_s": float(s.real), "imag_rad_s": float(abs(s.imag)),
                        "natural_frequency_rad_s": float(abs(s)),
                        "damping": float(-s.real / abs(s))})
            if len(out) == n:
                break
        return out


def modes(A: np.ndarray, sample_time: float, *, zero_tol: float = ZERO_TOL) -> Modes:
    """Eigenvalues of a discrete ``A`` and their continuous equivalents ``s = ln(z)/Ts``."""
    z = np.linalg.eigvals(np.asarray(A, dtype=float))
    keep = np.abs(z) > zero_tol
    s = np.log(z[keep].astype(complex)) / sample_time
    s = s[np.argsort(-s.real, kind="stable")]
    return Modes(z=z, s=s, n_zero=int(np.sum(~keep)), sample_time=sample_time)


def _clusters(z: np.ndarray, radius: float) -> list[np.ndarray]:
    """Eigenvalues grouped by single linkage: members closer than ``radius`` join."""
    z = np.asarray(z, dtype=complex)
    label = np.arange(z.size)
    close = np.abs(z[:, None] - z[None, :]) < radius
    for _ in range(z.size):  # propagate the smallest label along the links
        new = np.array([label[close[i]].min() for i in range(z.size)])
        if np.array_equal(new, label):
            break
        label = new
    return [z[label == k] for k in np.unique(label)]


def mode_difference(a: Modes, b: Modes, *, limit_rad_s: float = math.inf,
                    radius: float = CLUSTER_RADIUS) -> float:
    """Largest distance in z between the poles of ``a`` and ``b`` slower than ``limit_rad_s``.

    A pole repeated k times in a Jordan block (the ESO's triple pole, a filter shared by
    two signals) is split by ``delta^(1/k)`` under a perturbation ``delta`` of the matrix,
    so poles closer than ``radius`` are compared as one cluster by their mean, which moves
    by ``delta`` only; each cluster of ``a`` is matched with ``b``'s poles within
    ``radius`` of it (inf when the counts differ). One-step modes (``|z| ~ 0``) are left
    out: they are compared by count (``n_zero``).
    """
    za = np.exp(a.s * a.sample_time)
    zb = np.exp(b.s * b.sample_time)
    worst = 0.0
    for c in _clusters(za, radius):
        if np.min(np.abs(np.log(c))) / a.sample_time >= limit_rad_s:
            continue
        near = zb[np.min(np.abs(zb[:, None] - c[None, :]), axis=1) < radius]
        if near.size != c.size:
            return math.inf
        worst = max(worst, float(abs(near.mean() - c.mean())))
    return worst


def outer_loop_roots(settings: Settings) -> np.ndarray:
    """Roots of ``s^2 + K_v s + K_p`` and ``s^2 + K_Omega s + K_R`` per axis (S7), slowest first.

    The outer loop alone, with the inner loop taken as exact (``nu`` achieved at once);
    12 roots.
    """
    g = settings.gains
    pairs = list(zip(g.velocity, g.position)) + list(zip(g.angular_rate, g.attitude))
    roots = np.concatenate([np.roots([1.0, float(b), float(c)]) for b, c in pairs])
    return roots[np.argsort(-roots.real, kind="stable")].astype(complex)


def _remove_outer_loop(s: np.ndarray, roots: np.ndarray) -> tuple[list, np.ndarray]:
    """Each outer-loop root paired with its nearest mode of ``s`` (each mode used once,
    slowest root first): the modes left over and each root's distance (inf: none left)."""
    left, dist = list(s), []
    for r in roots:
        if not left:
            dist.append(math.inf)
            continue
        j = int(np.argmin(np.abs(np.asarray(left) - r)))
        dist.append(abs(left.pop(j) - r))
    return left, np.asarray(dist, dtype=float)


def match_outer_loop(m: Modes, roots: np.ndarray, *, rtol: float = OUTER_LOOP_RTOL) -> dict:
    """Pair each outer-loop root with its nearest mode of ``m`` (each mode used once).

    Returns ``n_matched`` (roots within ``rtol |root|`` of their mode), the largest
    distance ``max_difference_rad_s``, and the slowest mode left over, ``slowest_other``
    (real part, rad/s; an estimator's or filter's; None when every mode is an outer-loop
    root, as for plain NDI), with ``n_outer_faster_than_other``, the outer-loop roots
    faster than it.
    """
    left, dist = _remove_outer_loop(m.s, roots)
    other = max((float(x.real) for x in left), default=None)
    return {"n_matched": int(np.sum(dist <= rtol * np.abs(roots))),
            "max_difference_rad_s": float(dist.max()),
            "slowest_other_rad_s": other,
            "n_outer_faster_than_other": 0 if other is None else int(np.sum(roots.real < other))}


def estimator_bandwidths(settings: Settings) -> dict[str, float]:
    """Bandwidths ``-ln(pole)/Ts`` [rad/s] of the four estimators (``estimator_poles`` keys).

    INDI's are ``2 pi f_c``, the observer's ``lambda``.
    """
    Ts = settings.sample_time
    return {k: -math.log(p) / Ts for k, p in estimator_poles(settings).items()}


# ------------------------------------------------------------------ stability map
@functools.lru_cache(maxsize=4096)
def _hover_eigenvalues(controller: str, settings: Settings, mass_variation: float,
                       inertia_variation: float) -> np.ndarray:
    """Eigenvalues of the fast-engine Jacobian at hover (read-only; kept, so that the full
    and the inner spectral radius of a point cost one Jacobian)."""
    case = hover_case(mass_variation, inertia_variation)
    z = np.linalg.eigvals(fast_jacobian(controller, settings, case))
    z.setflags(write=False)
    return z


def spectral_radius(controller: str, settings: Settings, mass_variation: float,
                    inertia_variation: float) -> float:
    """Spectral radius of the linearised hover step (fast-engine Jacobian)."""
    return float(np.max(np.abs(_hover_eigenvalues(controller, settings, float(mass_variation),
                                                  float(inertia_variation)))))


def inner_spectral_radius(controller: str, settings: Settings, mass_variation: float,
                          inertia_variation: float) -> float:
    """Spectral radius of the inner (inversion and estimation) loop at hover.

    The full spectral radius is the outer attitude loop's slowest root, ``exp(s Ts)`` of
    ``s^2 + K_Omega s + K_R`` (S7), which no mismatch moves. Here every root of
    ``outer_loop_roots(settings)`` is removed with the mode nearest to it (as
    ``match_outer_loop`` pairs them) from the fast-engine Jacobian's modes (``modes``), and
    the largest ``|z|`` of the modes left is returned: the filters', observers' and
    inversion's. One-step modes (``|z| <= ZERO_TOL``) count as 0, as does a loop with no
    mode left (plain NDI: every mode is an outer-loop root). ``settings`` should be the
    hover settings (``hover_settings``), as for ``spectral_radius``.
    """
    z = _hover_eigenvalues(controller, settings, float(mass_variation),
                           float(inertia_variation))
    keep = np.abs(z) > ZERO_TOL
    s = np.log(z[keep].astype(complex)) / settings.sample_time
    left, _ = _remove_outer_loop(s, outer_loop_roots(settings))
    return float(max((abs(np.exp(x * settings.sample_time)) for x in left), default=0.0))


def stability_map(controller: str, settings: Settings, dms: np.ndarray,
                  dJs: np.ndarray, *, row_done: Callable[[], None] | None = None,
                  inner: bool = False) -> np.ndarray:
    """Spectral radius on the grid ``[i, j] = (dJs[i], dms[j])``; > 1 is unstable.

    ``inner``: the inner loop's (``inner_spectral_radius``, the outer-loop roots removed)
    instead of the full one. ``row_done()`` is called after each row (progress reporting).
    """
    radius = inner_spectral_radius if inner else spectral_radius
    rows = []
    for dJ in dJs:
        rows.append([radius(controller, settings, dm, dJ) for dm in dms])
        if row_done is not None:
            row_done()
    return np.array(rows)


def stability_boundary(controller: str, settings: Settings, direction: str, *,
                       lo: float = BOUNDARY_SEARCH[0], hi: float = BOUNDARY_SEARCH[1],
                       tol: float = 1e-6) -> float | None:
    """Variation where the spectral radius crosses 1 between ``lo`` (unstable side) and ``hi``.

    ``direction``: ``"mass"`` (dJ = 0), ``"inertia"`` (dm = 0) or ``"both"`` (dm = dJ).
    Bisection; None when both ends are on the same side.
    """
    def point(v):
        dm, dJ = {"mass": (v, 0.0), "inertia": (0.0, v), "both": (v, v)}[direction]
        return spectral_radius(controller, settings, dm, dJ) - 1.0

    f_lo, f_hi = point(lo), point(hi)
    if (f_lo > 0) == (f_hi > 0):
        return None
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if (point(mid) > 0) == (f_lo > 0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def discrete_boundary_closed_form(pole: float) -> float:
    """Mass (or inertia) variation where the inner loop's pole reaches ``z = -1``.

    With the nominal model, the acceleration feedback through a first-order estimator of
    pole ``p`` closes the inner loop at ``z = 1 - (1 - p) m_n / m``; it leaves the unit
    circle when ``m / m_n < (1 - p) / 2``, i.e. ``dm < (1 - p)/2 - 1``. The outer loop
    barely moves this (its gains are slow next to ``1/Ts``).
    """
    return (1.0 - pole) / 2.0 - 1.0


# ------------------------------------------------------------------ time simulation
def simulate_from(controller: str, settings: Settings, case: Case, x0: np.ndarray,
                  d_ext: np.ndarray, *, record_every: int = 1) -> np.ndarray:
    """Deterministic run of the fast engine from a loop state (``fast.simulate_from``).

    No wind, no noise, ideal IMU; ``d_ext`` (n, 6) is the external wrench of each step.
    Returns the loop states ``x_k`` (k = 0, record_every, ...) as (n_rec, n).
    """
    return fast.simulate_from(controller, settings, case, x0, d_ext, record_every=record_every)


def attitude_error_from_states(states: np.ndarray) -> np.ndarray:
    """``e_R = 0.5 vee(R - R^T)`` (R_r = I, S7) from loop states (n, >= 15): (n, 3)."""
    R_r = np.eye(3).ravel()
    e_R = np.empty((states.shape[0], 3))
    for k in range(states.shape[0]):
        attitude_error(np.ascontiguousarray(states[k, 6:15]), R_r, e_R[k])
    return e_R


def perturbation_growth(controller: str, settings: Settings, case: Case, n_steps: int, *,
                        size: float = 1e-4) -> float:
    """Ratio of the deviation from hover after ``n_steps`` to the initial one.

    The start is the equilibrium moved by ``size`` in position, velocity and body rate on
    every axis (no rotation: R stays on SO(3)). > 1 grows (unstable), < 1 decays.
    """
    x_eq = hover_equilibrium(controller, settings, case)
    x0 = x_eq.copy()
    x0[0:6] += size
    x0[15:18] += size
    with np.errstate(all="ignore"):
        states = simulate_from(controller, settings, case, x0, np.zeros((n_steps + 1, 6)),
                               record_every=n_steps)
    dev = lambda x: np.linalg.norm(np.r_[x[0:6] - x_eq[0:6], x[15:18]])  # noqa: E731
    last = states[-1]
    if not np.all(np.isfinite(last)):
        return math.inf
    return float(dev(last) / dev(x0))


# ------------------------------------------------------------------ disturbance responses
def disturbance_channel(lin: ct.StateSpace, kind: str, axis: int) -> ct.StateSpace:
    """SISO channel of a named linearised loop: force -> e_p or torque -> e_R on ``axis``."""
    inp = f"d_ext[{axis if kind == 'force' else 3 + axis}]"
    out = f"e_p[{axis}]" if kind == "force" else f"e_R[{axis}]"
    i = list(lin.input_labels).index(inp)
    o = list(lin.output_labels).index(out)
    return ct.ss(lin.A, lin.B[:, [i]], lin.C[[o], :], lin.D[[o]][:, [i]], lin.dt)


def gain_at(sys: ct.LTI, omega: float) -> float:
    """``|G(e^{j omega Ts})|``."""
    return float(abs(complex(np.squeeze(sys(np.exp(1j * omega * sys.dt))))))


def simulated_amplitude(controller: str, settings: Settings, case: Case, kind: str, axis: int,
                        omega: float, amplitude: float, *, settle_s: float,
                        periods: int = 2) -> float:
    """Error amplitude per unit disturbance from a sinusoidal ``d_ext`` (fast engine).

    Starts at the hover equilibrium, applies ``amplitude sin(omega t)`` on the force
    (world) or torque (body) axis, waits ``settle_s`` for the transient, then projects
    the error onto sin/cos over ``periods`` whole periods.
    """
    Ts = settings.sample_time
    period_steps = int(round(2 * math.pi / omega / Ts))
    k0 = int(round(settle_s / Ts))
    n = k0 + periods * period_steps
    t = np.arange(n) * Ts
    d = np.zeros((n, 6))
    d[:, axis if kind == "force" else 3 + axis] = amplitude * np.sin(omega * t)
    x_eq = hover_equilibrium(controller, settings, case)
    states = simulate_from(controller, settings, case, x_eq, d)
    if kind == "force":
        e = states[:, axis] - x_eq[axis]
    else:
        e = attitude_error_from_states(states)[:, axis]
    tt, ee = t[k0:], e[k0:]
    a = 2 * np.mean(ee * np.sin(omega * tt))
    b = 2 * np.mean(ee * np.cos(omega * tt))
    return float(math.hypot(a, b) / amplitude)


# ------------------------------------------------------------------ summary
def _modes_entry(m: Modes, n_slow: int = 6) -> dict:
    return {"spectral_radius": m.spectral_radius,
            "one_minus_spectral_radius": 1.0 - m.spectral_radius, "n_modes": int(m.z.size),
            "n_zero_modes": m.n_zero, "slowest": m.slowest(n_slow),
            "fastest_rad_s": float(m.s.real.min())}


class _Work:
    """Work done across the summary's stages, reported as ``progress(done, total)``.

    Units are roughly one stability-map point (one fast Jacobian and its eigenvalues), so
    the ETA holds across stages of different cost.
    """

    def __init__(self, progress: Callable[[int, int], None] | None, total: int):
        self.progress, self.total, self.done = progress, int(total), 0

    def __call__(self, units: int = 1) -> None:
        self.done += int(units)
        if self.progress is not None:
            self.progress(min(self.done, self.total), self.total)


# cost of a stage in map points (measured: a map point ~0.1 s, a linearisation ~1 s,
# a simulated disturbance response 1-3 s)
_COST_MODES, _COST_CHECK, _COST_SIM, _COST_MATCHED = 10, 2, 60, 10


def _bisection_steps(tol: float) -> int:
    return int(math.ceil(math.log2((BOUNDARY_SEARCH[1] - BOUNDARY_SEARCH[0]) / tol))) + 2


def _ratio(a: float, b: float) -> float:
    return a / b if b != 0 else math.inf


def linear_laws(controllers: Sequence[str] | None = None) -> list[str]:
    """The laws of ``summary``'s modes and disturbance gains: the paper's pair
    (``CONTROLLERS``) first, then every other registered law (or of ``controllers``)."""
    laws = list(registry.keys() if controllers is None else controllers)
    for c in laws:
        registry.get(c)
    return list(CONTROLLERS) + [c for c in laws if c not in CONTROLLERS]


def summary(settings: Settings = DEFAULT_SETTINGS, *, grid: int = 22,
            simulate: bool = True, boundary_tol: float = 1e-6,
            progress: Callable[[int, int], None] | None = None,
            controllers: Sequence[str] | None = None) -> dict:
    """Every number of the linear section, computed (JSON-ready).

    Hover modes and disturbance-to-error gains cover every law of ``controllers``; the
    stability map, its boundaries and the time-simulation checks cover the paper's pair
    (``diagrams.loops.CONTROLLERS``, always included).

    Parameters
    ----------
    settings : model settings (the reference is held at hover).
    grid : points per axis of the stability map.
    simulate : also run the time-simulation checks (boundaries, disturbance gains).
    boundary_tol : bisection tolerance of the stability boundaries.
    progress : ``progress(done, total)`` callback (e.g. ``analysis.progress.Progress``).
    controllers : registry keys (default: every registered law).
    """
    laws = linear_laws(controllers)
    law_indi, law_ndo = CONTROLLERS  # the paper's pair, and their estimators
    est_indi, est_ndo = ESTIMATORS
    if int(grid) != grid or grid < 2:
        raise ValueError(f"grid must be an integer >= 2, got {grid!r}")
    if not (math.isfinite(boundary_tol) and boundary_tol > 0):
        raise ValueError(f"boundary_tol must be positive and finite, got {boundary_tol!r}")
    grid = int(grid)
    n_c, n_m, n_l = len(CONTROLLERS), len(MISMATCHES), len(laws)
    work = _Work(progress, n_l * n_m * _COST_MODES + n_c * grid * grid
                 + 3 * n_c * _bisection_steps(boundary_tol) + _COST_MATCHED
                 + (n_c * _COST_CHECK + n_c * n_m * _COST_SIM if simulate else 0))
    hs = hover_settings(settings)
    Ts = hs.sample_time
    out: dict = {"sample_time_s": Ts, "mismatch_range": list(MISMATCH_RANGE),
                 "mismatches": list(MISMATCHES), "frequencies_rad_s": list(FREQUENCIES),
                 "boundary_search": list(BOUNDARY_SEARCH),
                 "slow_mode_limit_rad_s": SLOW_MODE_LIMIT, "controllers": laws,
                 "labels": {c: registry.get(c).label for c in laws},
                 "cluster_radius": CLUSTER_RADIUS,
                 "tolerances": {"outer_loop_rtol": OUTER_LOOP_RTOL, "ratio_tol": RATIO_TOL,
                                "vanishing_variation": VANISHING}}
    # modes and equilibrium residuals, nominal and +-20 %
    roots = outer_loop_roots(hs)
    out["outer_loop"] = {"roots_real_rad_s": [float(r.real) for r in roots],
                         "roots_imag_rad_s": [float(r.imag) for r in roots],
                         "n_roots": int(roots.size)}
    lin_models: dict = {}
    out["modes"] = {}
    for ctrl in laws:
        for dv in MISMATCHES:
            case = hover_case(dv, dv)
            x = hover_equilibrium(ctrl, hs, case)
            lin = linearize_loop(ctrl, hs, case, x=x)
            lin_models[(ctrl, dv)] = lin
            m = modes(lin.A, Ts)
            entry = _modes_entry(m)
            entry["equilibrium_residual"] = equilibrium_residual(ctrl, hs, case, x)
            entry["equilibrium_offset_z_m"] = float(x[2] - hs.reference.altitude)
            if dv == 0.0:
                A_fast = fast_jacobian(ctrl, hs, case, x)
                mf = modes(A_fast, Ts)
                # in z, then in rad/s (|dz| / Ts near z = 1)
                entry["max_slow_mode_difference_vs_fast_jacobian_rad_s"] = mode_difference(
                    m, mf, limit_rad_s=SLOW_MODE_LIMIT) / Ts
                entry["max_matrix_difference_vs_fast_jacobian"] = float(
                    np.max(np.abs(A_fast - lin.A)))
                out["outer_loop"][ctrl] = match_outer_loop(m, roots)
            out["modes"][f"{ctrl}_dm{dv:+.1f}"] = entry
            work(_COST_MODES)
    # the slowest modes of every law side by side with INDI's (nominal)
    slowest = {c: out["modes"][f"{c}_dm+0.0"]["slowest"] for c in laws}
    n_cmp = min(len(v) for v in slowest.values())
    out["outer_loop"]["n_slowest_compared"] = n_cmp
    out["outer_loop"]["max_slowest_difference_between_controllers_rad_s"] = float(max(
        abs(complex(a["real_rad_s"], a["imag_rad_s"]) - complex(b["real_rad_s"], b["imag_rad_s"]))
        for c in laws for a, b in zip(slowest[laws[0]][:n_cmp], slowest[c][:n_cmp])))
    # stability map over the range, then boundaries beyond it
    dms = np.linspace(*MISMATCH_RANGE, grid)
    maps = {ctrl: stability_map(ctrl, hs, dms, dms, row_done=lambda: work(grid))
            for ctrl in CONTROLLERS}
    # the same Jacobians' modes with the outer loop's roots removed (its slowest root is
    # the full radius everywhere)
    inner = {ctrl: stability_map(ctrl, hs, dms, dms, inner=True) for ctrl in CONTROLLERS}
    out["stability_map"] = {
        "variations": [float(v) for v in dms],
        **{f"{ctrl}_max_spectral_radius": float(maps[ctrl].max()) for ctrl in CONTROLLERS},
        **{f"{ctrl}_all_stable": bool(maps[ctrl].max() < 1.0) for ctrl in CONTROLLERS},
        **{f"{ctrl}_min_one_minus_spectral_radius": float(1.0 - maps[ctrl].max())
           for ctrl in CONTROLLERS},
        **{f"{ctrl}_inner_spectral_radius_{k}": float(getattr(inner[ctrl], k)())
           for ctrl in CONTROLLERS for k in ("min", "max")},
        **{f"{ctrl}_inner_one_minus_spectral_radius_{k}": float(getattr(1.0 - inner[ctrl], k)())
           for ctrl in CONTROLLERS for k in ("min", "max")},
    }
    poles = estimator_poles(hs)
    bounds = {}
    for ctrl in CONTROLLERS:
        est = registry.get(ctrl).estimator.key
        bounds[ctrl] = {}
        for direction in ("mass", "inertia", "both"):
            bounds[ctrl][direction] = stability_boundary(ctrl, hs, direction, tol=boundary_tol)
            work(_bisection_steps(boundary_tol))
        bounds[ctrl]["mass_closed_form"] = discrete_boundary_closed_form(poles[f"{est}_force"])
        bounds[ctrl]["inertia_closed_form"] = discrete_boundary_closed_form(
            poles[f"{est}_torque"])
    out["boundaries"] = bounds
    if simulate:
        checks = {}
        for ctrl in CONTROLLERS:
            b = bounds[ctrl]["mass"]
            if b is not None:
                # either side by 10 % of the remaining mass ratio 1 + b
                inside, outside = b + 0.1 * (1 + b), b - 0.1 * (1 + b)
                checks[ctrl] = {
                    "stable_side_variation": inside, "unstable_side_variation": outside,
                    "stable_side_growth": perturbation_growth(
                        ctrl, hs, hover_case(inside, 0.0), CHECK_STEPS),
                    "unstable_side_growth": perturbation_growth(
                        ctrl, hs, hover_case(outside, 0.0), CHECK_STEPS),
                    "steps": CHECK_STEPS,
                }
            work(_COST_CHECK)
        out["boundary_checks"] = checks
    # disturbance-to-error responses
    resp = {}
    for ctrl in laws:
        for dv in MISMATCHES:
            lin = lin_models[(ctrl, dv)]
            entry = {}
            for kind in ("force", "torque"):
                ch = disturbance_channel(lin, kind, 0)
                for w in FREQUENCIES:
                    entry[f"{kind}_x_gain_at_{w:g}_rad_s"] = gain_at(ch, w)
            resp[f"{ctrl}_dm{dv:+.1f}"] = entry
    out["disturbance_response"] = resp
    w0 = FREQUENCIES[0]
    ndo, indi = resp[f"{law_ndo}_dm+0.0"], resp[f"{law_indi}_dm+0.0"]
    bw = estimator_bandwidths(hs)
    out["estimators"] = {
        "bandwidths_rad_s": bw,
        "cutoffs_hz": {"translational": float(hs.filters.translational_cutoff_hz),
                       "rotational": float(hs.filters.rotational_cutoff_hz)},
        "filter_over_observer": {k: _ratio(bw[f"{est_indi}_{k}"], bw[f"{est_ndo}_{k}"])
                                 for k in ("force", "torque")},
        "observer_over_filter": {k: _ratio(bw[f"{est_ndo}_{k}"], bw[f"{est_indi}_{k}"])
                                 for k in ("force", "torque")},
    }
    out["disturbance_ratio"] = {  # NDI+NDO's error over INDI's, nominal, at FREQUENCIES[0]
        "frequency_rad_s": w0,
        **{k: _ratio(ndo[f"{k}_x_gain_at_{w0:g}_rad_s"], indi[f"{k}_x_gain_at_{w0:g}_rad_s"])
           for k in ("force", "torque")}}
    # every other law's error over INDI's, nominal, at both frequencies
    out["disturbance_ratios"] = {
        c: {f"{k}_at_{w:g}_rad_s": _ratio(resp[f"{c}_dm+0.0"][f"{k}_x_gain_at_{w:g}_rad_s"],
                                         indi[f"{k}_x_gain_at_{w:g}_rad_s"])
            for k in ("force", "torque") for w in FREQUENCIES}
        for c in laws if c != law_indi}
    # the same ratio with an observer matched to INDI's filters (lambda = 2 pi f_c)
    hm = replace(hs, observer=ObserverGains.matched_to(hs.filters))
    lin_m = linearize_loop(law_ndo, hm, hover_case())
    out["matched_observer"] = {
        "force_bandwidth_rad_s": float(hm.observer.force_bandwidth),
        "torque_bandwidth_rad_s": float(hm.observer.torque_bandwidth),
        **{k: _ratio(gain_at(disturbance_channel(lin_m, k, 0), w0),
                     indi[f"{k}_x_gain_at_{w0:g}_rad_s"]) for k in ("force", "torque")}}
    work(_COST_MATCHED)
    if simulate:
        sims = {}
        for ctrl in CONTROLLERS:
            for dv in MISMATCHES:
                case = hover_case(dv, dv)
                entry = {}
                for w in FREQUENCIES:
                    entry[f"force_x_gain_at_{w:g}_rad_s"] = simulated_amplitude(
                        ctrl, hs, case, "force", 0, w, 1.0, settle_s=6.0)
                    entry[f"torque_x_gain_at_{w:g}_rad_s"] = simulated_amplitude(
                        ctrl, hs, case, "torque", 0, w, 1e-3, settle_s=40.0)
                sims[f"{ctrl}_dm{dv:+.1f}"] = entry
                work(_COST_SIM)
        out["disturbance_response_simulated"] = sims
    out["_maps"] = {ctrl: maps[ctrl].tolist() for ctrl in CONTROLLERS}
    out["_inner_maps"] = {ctrl: inner[ctrl].tolist() for ctrl in CONTROLLERS}
    return out
