"""Reference paths with one kernel signature, start options and a feasibility scaling.

Every path is a frozen dataclass of parameters with ``pack()`` (its (n,) float64
parameter array), ``scaled(k)`` (the same path flown ``k`` times faster), ``period`` (the
time over which it shows every demand it makes) and a compiled kernel

    path_kernel(t, p, out)

``t`` time [s], ``p`` the packed parameters, ``out`` (24,) the reference laid out as
``blocks.reference.lissajous`` writes it, ``[p_r, v_r, a_r, R_r (row-major), Omega_r,
Omega_r_dot]`` (``REFERENCE_LAYOUT``). Derivatives are analytic; every path flies at level
attitude (``R_r = I``, ``Omega_r = Omega_r_dot = 0``). ``kernel_of(path)`` gives a path's
kernel and ``path_reference`` its python-control source block. Each class names its key in
the reference registry (``blocks.references``, which the engines and ``Settings.reference``
read) in the class attribute ``reference_key``.

Paths (each equation in docs/MODEL.md S18, numbered P1-P13 there):

- ``ScaledLissajous``: the paper's Lissajous (MODEL.md S7) at a speed factor ``k``;
- ``Hover``: a fixed point; ``WrenchSteps`` is an external-wrench step profile for
  ``d_ext`` (MODEL.md S3) to fly it against;
- ``MinJerkSteps``: waypoints joined by minimum-jerk moves, held for a dwell time;
- ``FigureEight``: a Gerono lemniscate (a 1:2 Lissajous) at a chosen peak speed.

Start options: ``RampIn`` blends any path's output from a start point at rest
(``ramp_in``); ``start_on_path`` gives an initial state on the path.

Feasibility: ``demanded_inputs`` are the rotor inputs the reference demands at level
attitude under the mean drag, and ``largest_speed_factor`` the largest speed factor whose
demand stays within a fraction of the rotor box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import ClassVar
from fractions import Fraction
from itertools import accumulate

import numpy as np

from ._jit import kernel
from ._lazy import control as ct
from .allocation import allocation_inverse, allocation_matrix
from .parameters import Case, Lissajous, ModelOptions, Platform
from .reference import lissajous
from .signals import signals
from .validators import Vec3, as_vec3, finite, integer, nonnegative, positive, show
from .vehicle import RotorLimits

__all__ = [
    "REFERENCE_LAYOUT", "REFERENCE_SIZE", "REFERENCE_OFFSETS", "ScaledLissajous", "Hover",
    "WrenchSteps", "MinJerkSteps", "FigureEight", "ReferencePath", "RampIn", "PathStart",
    "FlightConditions",
    "lissajous_scaled", "hover", "min_jerk_steps", "figure8", "wrench_steps", "ramp_in",
    "min_jerk_profile", "kernel_of", "evaluate", "sample_path", "start_on_path",
    "path_reference", "external_wrench", "demanded_inputs", "is_feasible",
    "largest_speed_factor", "DEFAULT_FRACTION", "DEFAULT_SAMPLES", "MAX_SPEED_FACTOR",
]

#: The (24,) reference output, declared once: ``(name, size)`` in order.
REFERENCE_LAYOUT: tuple[tuple[str, int], ...] = (
    ("p_r", 3), ("v_r", 3), ("a_r", 3), ("R_r", 9), ("Omega_r", 3), ("Omega_r_dot", 3))
REFERENCE_SIZE = sum(n for _, n in REFERENCE_LAYOUT)
#: Offset of each part of the reference output.
REFERENCE_OFFSETS: dict[str, int] = dict(zip(
    (name for name, _ in REFERENCE_LAYOUT),
    accumulate((n for _, n in REFERENCE_LAYOUT), initial=0)))
_P, _V, _A, _R = (REFERENCE_OFFSETS[k] for k in ("p_r", "v_r", "a_r", "R_r"))
_OMEGA = REFERENCE_OFFSETS["Omega_r"]

#: Default share of the rotor box a feasible reference may demand (``largest_speed_factor``).
DEFAULT_FRACTION = 0.7
#: Default number of samples of a period in the feasibility check.
DEFAULT_SAMPLES = 4097
#: Largest speed factor ``largest_speed_factor`` looks at.
MAX_SPEED_FACTOR = 1.0e4
#: Largest ratio of the Lissajous frequencies' denominators for a closed period.
_MAX_FREQUENCY_DENOMINATOR = 1000


# --------------------------------------------------------------------- level attitude
@kernel
def _level(out):
    """``out = 0`` except ``R_r = I`` (row-major)."""
    for i in range(out.shape[0]):
        out[i] = 0.0
    out[_R] = 1.0
    out[_R + 4] = 1.0
    out[_R + 8] = 1.0


# ------------------------------------------------------------------ scaled Lissajous
@dataclass(frozen=True)
class ScaledLissajous:
    """The paper's Lissajous (MODEL.md S7) flown ``speed_factor`` times faster.

    ``p_r(t) = L(k t)``, ``v_r = k L'(k t)``, ``a_r = k^2 L''(k t)`` with ``L`` the
    Lissajous of ``shape``. Bounds: ``shape`` a ``Lissajous``, ``speed_factor > 0`` finite.
    """

    reference_key: ClassVar[str] = "lissajous_scaled"

    shape: Lissajous = field(default_factory=Lissajous)
    speed_factor: float = 1.0          # k [-]

    def __post_init__(self):
        if not isinstance(self.shape, Lissajous):
            raise ValueError(f"ScaledLissajous.shape must be a Lissajous, got {show(self.shape)}")
        positive("ScaledLissajous", "speed_factor", self.speed_factor)

    def pack(self) -> np.ndarray:
        """``[A_x, A_y, a_x, a_y, delta_x, z0, k]`` (7,)."""
        s = self.shape
        return np.array([s.amplitude_x, s.amplitude_y, s.frequency_x, s.frequency_y,
                         s.phase_x, s.altitude, self.speed_factor], dtype=float)

    def scaled(self, k: float) -> "ScaledLissajous":
        """This path ``k`` times faster: speed factor ``k * speed_factor``."""
        return replace(self, speed_factor=self.speed_factor * float(k))

    @property
    def period(self) -> float:
        """``2 pi / (k g)`` with ``g`` the largest frequency both ``a_x`` and ``a_y`` are
        whole multiples of (their ratio as a fraction with denominator <= 1000, exact
        to 1e-12); when one frequency is 0, ``2 pi / (k |other|)``; ``0`` when both are.

        Raises
        ------
        ValueError
            When ``a_x / a_y`` is not such a fraction (the path never closes).
        """
        a_x, a_y = abs(self.shape.frequency_x), abs(self.shape.frequency_y)
        if a_x == 0.0 and a_y == 0.0:
            return 0.0
        if a_x == 0.0 or a_y == 0.0:
            return 2.0 * math.pi / (self.speed_factor * max(a_x, a_y))
        ratio = Fraction(a_x / a_y).limit_denominator(_MAX_FREQUENCY_DENOMINATOR)
        if abs(float(ratio) * a_y - a_x) > 1e-12 * a_x:
            raise ValueError(f"ScaledLissajous.shape: frequency_x / frequency_y = {a_x / a_y!r} "
                             f"is not a ratio of integers up to {_MAX_FREQUENCY_DENOMINATOR}: "
                             f"the path has no period")
        common = a_x / ratio.numerator
        return 2.0 * math.pi / (self.speed_factor * common)


@kernel
def lissajous_scaled(t, p, out):
    """The Lissajous of S7 with frequencies ``k a_x``, ``k a_y``: ``L(k t)`` and its
    derivatives ``k L'``, ``k^2 L''`` (eq. P1). ``p = ScaledLissajous.pack()``.

    With ``k = 1`` the frequencies are multiplied by 1.0 exactly, so the output is
    ``blocks.reference.lissajous`` bit for bit.
    """
    k = p[6]
    lissajous(t, p[0], p[1], p[2] * k, p[3] * k, p[4], p[5], out)


# ---------------------------------------------------------------------------- hover
@dataclass(frozen=True)
class Hover:
    """Hold ``position`` [m] at level attitude (eq. P2). Bounds: 3 finite numbers."""

    reference_key: ClassVar[str] = "hover"

    position: Vec3 = (0.0, 0.0, 0.8)   # [m]

    def __post_init__(self):
        finite("Hover", "position", self.position, (3,))

    def pack(self) -> np.ndarray:
        """``[x, y, z]`` (3,)."""
        return np.array(as_vec3(self.position), dtype=float)

    def scaled(self, k: float) -> "Hover":
        """The same path: a point does not move at any speed factor."""
        return self

    @property
    def period(self) -> float:
        """0: one sample shows the whole demand."""
        return 0.0


@kernel
def hover(t, p, out):
    """``p_r = [x, y, z]``, every derivative 0, ``R_r = I`` (eq. P2). ``p = Hover.pack()``."""
    _level(out)
    for i in range(3):
        out[_P + i] = p[i]


# ----------------------------------------------------------------- wrench steps
@dataclass(frozen=True)
class WrenchSteps:
    """External wrench ``d_ext(t)`` made of steps (eq. P3), MODEL.md S3's frames.

    ``steps`` is a tuple of ``(time, wrench)``: at ``time`` [s] the wrench (6,)
    ``[force (world) N; torque (body) N m]`` is added to what acts already, and stays:
    ``d_ext(t) = sum of the wrenches of the steps with time <= t``.

    Bounds: each time finite and the times non-decreasing; each wrench 6 finite numbers.
    The default is a 1 N force along world x from 2 s and a 0.02 N m torque about body z
    from 5 s.
    """

    steps: tuple[tuple[float, tuple[float, ...]], ...] = (
        (2.0, (1.0, 0.0, 0.0, 0.0, 0.0, 0.0)), (5.0, (0.0, 0.0, 0.0, 0.0, 0.0, 0.02)))

    def __post_init__(self):
        w = "WrenchSteps"
        if not isinstance(self.steps, (tuple, list)):
            raise ValueError(f"{w}.steps must be a tuple of (time, wrench), got {show(self.steps)}")
        previous = -math.inf
        for j, step in enumerate(self.steps):
            if not isinstance(step, (tuple, list)) or len(step) != 2:
                raise ValueError(f"{w}.steps[{j}] must be a pair (time, wrench), got {show(step)}")
            time = float(finite(w, f"steps[{j}] time", step[0]))
            finite(w, f"steps[{j}] wrench", step[1], (6,))
            if time < previous:
                raise ValueError(f"{w}.steps[{j}] time must not be earlier than the step "
                                 f"before ({previous!r}), got {show(step[0])}")
            previous = time

    def pack(self) -> np.ndarray:
        """``[n, t_1 .. t_n, wrench_1 (6) .. wrench_n (6)]`` (1 + 7 n,)."""
        n = len(self.steps)
        p = np.zeros(1 + 7 * n)
        p[0] = n
        for j, (time, wrench) in enumerate(self.steps):
            p[1 + j] = time
            p[1 + n + 6 * j:1 + n + 6 * (j + 1)] = np.asarray(wrench, dtype=float)
        return p

    @property
    def times(self) -> np.ndarray:
        """The step times (n,) [s]."""
        return np.array([float(time) for time, _ in self.steps])


@kernel
def wrench_steps(t, p, out6):
    """``d_ext(t) = sum_{t_j <= t} Delta_j`` (eq. P3) into ``out6`` (6,).

    ``p = WrenchSteps.pack()``.
    """
    n = int(p[0])
    for i in range(6):
        out6[i] = 0.0
    for j in range(n):
        if t >= p[1 + j]:
            for i in range(6):
                out6[i] += p[1 + n + 6 * j + i]


# ---------------------------------------------------------------- minimum-jerk steps
@dataclass(frozen=True)
class MinJerkSteps:
    """Waypoints held for ``dwell_time`` and joined by minimum-jerk moves (eq. P4-P5).

    The path holds waypoint 0 for ``dwell_time``, moves to waypoint 1 in ``move_time``,
    holds it for ``dwell_time``, and so on; it holds the last waypoint for ever.

    Bounds: at least one waypoint, each 3 finite numbers; ``dwell_time >= 0`` and
    ``move_time > 0`` finite.
    """

    reference_key: ClassVar[str] = "min_jerk_steps"

    waypoints: tuple[Vec3, ...] = ((0.0, 0.0, 0.8), (1.0, 0.0, 0.8), (1.0, 1.0, 0.8),
                                   (0.0, 1.0, 0.8), (0.0, 0.0, 0.8))   # [m]
    dwell_time: float = 0.5    # T_d [s]
    move_time: float = 1.5     # T_m [s]

    def __post_init__(self):
        w = "MinJerkSteps"
        if not isinstance(self.waypoints, (tuple, list)) or len(self.waypoints) == 0:
            raise ValueError(f"{w}.waypoints must be a non-empty tuple of 3-vectors, "
                             f"got {show(self.waypoints)}")
        for j, point in enumerate(self.waypoints):
            finite(w, f"waypoints[{j}]", point, (3,))
        nonnegative(w, "dwell_time", self.dwell_time)
        positive(w, "move_time", self.move_time)

    def pack(self) -> np.ndarray:
        """``[n, T_d, T_m, waypoint_0 (3) .. waypoint_n-1 (3)]`` (3 + 3 n,)."""
        points = np.asarray(self.waypoints, dtype=float).reshape(-1)
        return np.concatenate([[len(self.waypoints), self.dwell_time, self.move_time], points])

    def scaled(self, k: float) -> "MinJerkSteps":
        """This path ``k`` times faster: dwell and move times divided by ``k``."""
        return replace(self, dwell_time=self.dwell_time / float(k),
                       move_time=self.move_time / float(k))

    @property
    def period(self) -> float:
        """``(n - 1)(T_d + T_m) + T_d``: until the last waypoint has been held a dwell [s]."""
        return (len(self.waypoints) - 1) * (self.dwell_time + self.move_time) + self.dwell_time


@kernel
def min_jerk_profile(s):
    """``(sigma, sigma', sigma'')`` of ``sigma(s) = 10 s^3 - 15 s^4 + 6 s^5`` (eq. P4),
    derivatives with respect to ``s``; ``s`` is clipped to [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    r = 1.0 - s
    return (s * s * s * (10.0 - 15.0 * s + 6.0 * s * s), 30.0 * s * s * r * r,
            60.0 * s * r * (1.0 - 2.0 * s))


@kernel
def min_jerk_steps(t, p, out):
    """Minimum-jerk steps between waypoints (eq. P5). ``p = MinJerkSteps.pack()``.

    On leg j (``0 <= j < n - 1``), ``tau = t - j (T_d + T_m)``: hold ``w_j`` for
    ``tau <= T_d``, then with ``s = (tau - T_d) / T_m``::

        p_r = w_j + sigma(s) d,   v_r = sigma'(s) d / T_m,   a_r = sigma''(s) d / T_m^2,
        d = w_j+1 - w_j

    Before ``t = 0`` the path holds ``w_0``; after the last leg, ``w_n-1``.
    """
    n = int(p[0])
    dwell, move = p[1], p[2]
    _level(out)
    leg = dwell + move
    j = 0
    if t > 0.0:
        j = int(math.floor(t / leg))
    if t <= 0.0 or j >= n - 1:
        last = 0 if t <= 0.0 else n - 1
        for i in range(3):
            out[_P + i] = p[3 + 3 * last + i]
        return
    tau = t - j * leg
    if tau <= dwell:
        for i in range(3):
            out[_P + i] = p[3 + 3 * j + i]
        return
    sigma, d_sigma, dd_sigma = min_jerk_profile((tau - dwell) / move)
    for i in range(3):
        start = p[3 + 3 * j + i]
        delta = p[3 + 3 * (j + 1) + i] - start
        out[_P + i] = start + sigma * delta
        out[_V + i] = d_sigma * delta / move
        out[_A + i] = dd_sigma * delta / (move * move)


# ----------------------------------------------------------------------- figure-8
@dataclass(frozen=True)
class FigureEight:
    """A Gerono lemniscate in the horizontal plane at a chosen peak speed (eq. P6-P7).

    ``p_r = [c_x + A sin(w t), c_y + B sin(2 w t), z0]``, a 1:2 Lissajous: x spans
    ``+-A``, y spans ``+-B``, and the path crosses itself at the centre, where its speed
    is largest: ``max |v_r| = w sqrt(A^2 + 4 B^2)``, so ``w = V / sqrt(A^2 + 4 B^2)``.

    Bounds: ``half_length``, ``half_width`` and ``peak_speed`` positive finite; ``center``
    2 finite numbers; ``altitude`` finite.
    """

    reference_key: ClassVar[str] = "figure8"

    half_length: float = 1.0             # A [m]
    half_width: float = 0.5              # B [m]
    peak_speed: float = 1.0              # V [m/s]
    altitude: float = 0.8                # z0 [m]
    center: tuple[float, float] = (0.0, 0.0)   # (c_x, c_y) [m]

    def __post_init__(self):
        w = "FigureEight"
        positive(w, "half_length", self.half_length)
        positive(w, "half_width", self.half_width)
        positive(w, "peak_speed", self.peak_speed)
        finite(w, "altitude", self.altitude)
        finite(w, "center", self.center, (2,))

    @property
    def frequency(self) -> float:
        """``w = V / sqrt(A^2 + 4 B^2)`` [rad/s] (eq. P7)."""
        return self.peak_speed / math.hypot(self.half_length, 2.0 * self.half_width)

    def pack(self) -> np.ndarray:
        """``[c_x, c_y, z0, A, B, w]`` (6,)."""
        return np.array([self.center[0], self.center[1], self.altitude, self.half_length,
                         self.half_width, self.frequency], dtype=float)

    def scaled(self, k: float) -> "FigureEight":
        """This path ``k`` times faster: peak speed ``k V``."""
        return replace(self, peak_speed=self.peak_speed * float(k))

    @property
    def period(self) -> float:
        """``2 pi / w`` [s]."""
        return 2.0 * math.pi / self.frequency


@kernel
def figure8(t, p, out):
    """The Gerono lemniscate of eq. P6 and its analytic derivatives. ``p = FigureEight.pack()``."""
    w = p[5]
    s1, c1 = math.sin(w * t), math.cos(w * t)
    s2, c2 = math.sin(2.0 * w * t), math.cos(2.0 * w * t)
    _level(out)
    out[_P] = p[0] + p[3] * s1
    out[_P + 1] = p[1] + p[4] * s2
    out[_P + 2] = p[2]
    out[_V] = p[3] * w * c1
    out[_V + 1] = 2.0 * p[4] * w * c2
    out[_A] = -p[3] * w * w * s1
    out[_A + 1] = -4.0 * p[4] * w * w * s2


# ------------------------------------------------------------------------ ramp-in
@dataclass(frozen=True)
class RampIn:
    """Blend a path in from ``start_position`` at rest over ``ramp_time`` (eq. P8-P9).

    Bounds: ``start_position`` 3 finite numbers; ``ramp_time > 0`` finite.
    """

    start_position: Vec3 = (1.0, 0.2, 0.1)   # p0 [m] (the paper's start, MODEL.md S3)
    ramp_time: float = 2.0                   # T_r [s]

    def __post_init__(self):
        finite("RampIn", "start_position", self.start_position, (3,))
        positive("RampIn", "ramp_time", self.ramp_time)

    def pack(self) -> np.ndarray:
        """``[T_r, p0 (3)]`` (4,)."""
        return np.concatenate([[self.ramp_time], np.asarray(self.start_position, dtype=float)])


@kernel
def ramp_in(t, q, path_out, out):
    """``p = p0 + s (p_path - p0)`` with the quintic blend ``s = sigma(t / T_r)`` (eq. P9).

    ``q = RampIn.pack()``; ``path_out`` (24,) the path's output at ``t``; ``out`` (24,)
    may be ``path_out`` itself. Product rule, with ``d = p_path - p0``::

        v = s' d + s v_path,     a = s'' d + 2 s' v_path + s a_path

    ``s = s' = s'' = 0`` for ``t <= 0`` (the start at rest); from ``t >= T_r`` on the
    output is the path's, copied bit for bit. ``R_r``, ``Omega_r``, ``Omega_r_dot`` pass
    through.
    """
    ramp = q[0]
    if t >= ramp:
        for i in range(out.shape[0]):
            out[i] = path_out[i]
        return
    s, ds, dds = min_jerk_profile(t / ramp)
    ds /= ramp
    dds /= ramp * ramp
    for i in range(3):
        pos, vel, acc = path_out[_P + i], path_out[_V + i], path_out[_A + i]
        d = pos - q[1 + i]
        out[_P + i] = q[1 + i] + s * d
        out[_V + i] = ds * d + s * vel
        out[_A + i] = dds * d + 2.0 * ds * vel + s * acc
    for i in range(_R, out.shape[0]):
        out[i] = path_out[i]


# ------------------------------------------------------------------- path functions
_KERNELS = {ScaledLissajous: lissajous_scaled, Hover: hover, MinJerkSteps: min_jerk_steps,
            FigureEight: figure8}
#: Any path of this module.
ReferencePath = ScaledLissajous | Hover | MinJerkSteps | FigureEight


def kernel_of(path: ReferencePath):
    """The compiled kernel ``path_kernel(t, p, out)`` of ``path``'s kind.

    Raises
    ------
    ValueError
        If ``path`` is not one of this module's path dataclasses.
    """
    try:
        return _KERNELS[type(path)]
    except KeyError:
        names = ", ".join(kind.__name__ for kind in _KERNELS)
        raise ValueError(f"path must be one of {names}, got {show(path)}") from None


def evaluate(path: ReferencePath, t: float, ramp: RampIn | None = None) -> np.ndarray:
    """The reference (24,) of ``path`` at ``t`` (through ``ramp`` when given)."""
    out = np.empty(REFERENCE_SIZE)
    kernel_of(path)(float(t), path.pack(), out)
    if ramp is not None:
        ramp_in(float(t), ramp.pack(), out, out)
    return out


def sample_path(path: ReferencePath, times, ramp: RampIn | None = None) -> np.ndarray:
    """The reference of ``path`` at each of ``times`` (n,): an (n, 24) array."""
    times = np.asarray(times, dtype=float).reshape(-1)
    f, p = kernel_of(path), path.pack()
    q = None if ramp is None else ramp.pack()
    out = np.empty((times.size, REFERENCE_SIZE))
    for i, t in enumerate(times):
        f(float(t), p, out[i])
        if q is not None:
            ramp_in(float(t), q, out[i], out[i])
    return out


@dataclass(frozen=True)
class PathStart:
    """An initial state on a path: ``p0, v0`` [m, m/s], ``R0`` (3, 3), ``Omega0`` [rad/s]."""

    position: np.ndarray
    velocity: np.ndarray
    attitude: np.ndarray
    angular_rate: np.ndarray

    def state(self) -> np.ndarray:
        """The plant's 18 numbers ``(p, v, R row-major, Omega)`` (MODEL.md S3)."""
        return np.concatenate([self.position, self.velocity, self.attitude.reshape(9),
                               self.angular_rate])


def start_on_path(path: ReferencePath) -> PathStart:
    """``p0 = p_r(0)``, ``v0 = v_r(0)``, ``R0 = R_r(0)``, ``Omega0 = Omega_r(0)`` (eq. P10)."""
    out = evaluate(path, 0.0)
    o = REFERENCE_OFFSETS
    return PathStart(out[o["p_r"]:o["p_r"] + 3].copy(), out[o["v_r"]:o["v_r"] + 3].copy(),
                     out[o["R_r"]:o["R_r"] + 9].reshape(3, 3).copy(),
                     out[o["Omega_r"]:o["Omega_r"] + 3].copy())


def path_reference(path: ReferencePath, sample_time: float, *, ramp: RampIn | None = None,
                   name: str = "reference") -> "ct.NonlinearIOSystem":
    """Source block (no inputs, no state) of ``path`` (and ``ramp``), like
    ``blocks.reference.reference``.

    Outputs: ``p_r, v_r, a_r`` [m, m/s, m/s^2], ``R_r`` (9), ``Omega_r``, ``Omega_r_dot``.
    """
    f, p = kernel_of(path), path.pack()
    q = None if ramp is None else ramp.pack()
    if not (math.isfinite(sample_time) and sample_time > 0):
        raise ValueError(f"sample_time must be positive and finite, got {sample_time!r}")

    def output(t, x, u, params):
        y = np.empty(REFERENCE_SIZE)
        f(float(t), p, y)
        if q is not None:
            ramp_in(float(t), q, y, y)
        return y

    return ct.nlsys(None, output, name=name, dt=sample_time, inputs=[],
                    outputs=signals(*REFERENCE_LAYOUT))


def external_wrench(steps: WrenchSteps, sample_time: float, *,
                    name: str = "external_wrench") -> "ct.NonlinearIOSystem":
    """Source block of the step profile ``d_ext(t)`` (eq. P3). Outputs ``d_ext`` (6)."""
    p = steps.pack()
    if not (math.isfinite(sample_time) and sample_time > 0):
        raise ValueError(f"sample_time must be positive and finite, got {sample_time!r}")

    def output(t, x, u, params):
        y = np.empty(6)
        wrench_steps(float(t), p, y)
        return y

    return ct.nlsys(None, output, name=name, dt=sample_time, inputs=[],
                    outputs=signals(("d_ext", 6)))


# ---------------------------------------------------------------------- feasibility
@dataclass(frozen=True)
class FlightConditions:
    """What the demanded wrench depends on besides the path (eq. P11).

    ``mass`` the true mass [kg]; ``wind_mean`` the mean wind velocity [m/s] and ``drag``
    ``d`` [N s/m] of MODEL.md S4; ``center_of_pressure`` ``r_cp`` (body) [m] of S3;
    ``gravity`` [m/s^2]; ``external`` an optional ``WrenchSteps`` profile of ``d_ext``.

    Bounds: mass, gravity positive; drag >= 0; vectors 3 finite numbers.
    """

    mass: float = 0.935
    wind_mean: Vec3 = (0.0, 0.0, 0.0)
    drag: float = 0.0
    center_of_pressure: Vec3 = (0.0, 0.0, 0.02)
    gravity: float = 9.81
    external: WrenchSteps | None = None

    def __post_init__(self):
        w = "FlightConditions"
        positive(w, "mass", self.mass)
        finite(w, "wind_mean", self.wind_mean, (3,))
        nonnegative(w, "drag", self.drag)
        finite(w, "center_of_pressure", self.center_of_pressure, (3,))
        positive(w, "gravity", self.gravity)
        if self.external is not None and not isinstance(self.external, WrenchSteps):
            raise ValueError(f"{w}.external must be None or a WrenchSteps, "
                             f"got {show(self.external)}")

    @classmethod
    def from_case(cls, platform: Platform, case: Case, options: ModelOptions | None = None,
                  external: WrenchSteps | None = None) -> "FlightConditions":
        """``m = m_n (1 + dm)``; the case's mean wind (with a Dryden wind's log-profile
        mean, MODEL.md S16.6) and drag; ``r_cp`` of ``options``."""
        wind = case.wind
        mean = np.asarray(wind.mean, dtype=float)
        if wind.process == "dryden":
            mean = mean + wind.turbulence.mean_wind
        return cls(mass=platform.mass * (1.0 + case.mass_variation), wind_mean=as_vec3(mean),
                   drag=float(wind.drag),
                   center_of_pressure=(options or ModelOptions()).center_of_pressure,
                   gravity=platform.gravity, external=external)

    def describe(self) -> str:
        """``wind_mean``, ``drag`` and the external steps, on one line."""
        text = f"mean wind {show(tuple(self.wind_mean))} m/s with drag {self.drag!r} N s/m"
        if self.external is not None:
            text += f" and the external wrench steps {show(self.external.steps)}"
        return text


def _sample_times(path: ReferencePath, conditions: FlightConditions,
                  n_samples: int) -> np.ndarray:
    period = path.period
    times = np.linspace(0.0, period, n_samples) if period > 0.0 else np.zeros(1)
    if conditions.external is not None:
        times = np.union1d(times, conditions.external.times)
    return times


def demanded_inputs(path: ReferencePath, platform: Platform, conditions: FlightConditions, *,
                    n_samples: int = DEFAULT_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Rotor inputs the reference demands at level attitude, ``u(t) = F^-1 w(t)`` (eq. P11).

    With ``R = I`` the plant of MODEL.md S3 (``v_dot = -g e3 + (R F_b + d_F + d_ext,F)/m``,
    ``Omega = 0``, ``J Omega_dot = tau_b + r_cp x (R^T d_F) + d_ext,tau = 0``) flies the
    reference exactly with::

        d_F = -d (v_r - v_wind_mean)
        w   = [ m (a_r + g e3) - d_F - d_ext,F ;  -(r_cp x d_F) - d_ext,tau ]

    sampled at ``n_samples`` times evenly over ``[0, path.period]`` (one sample for a
    period 0), joined with the step times of ``conditions.external``.

    Returns
    -------
    times : (n,) [s]
    u : (n, N) rotor inputs [(rad/s)^2]
    """
    integer("demanded_inputs", "n_samples", n_samples, 2)
    if not isinstance(conditions, FlightConditions):
        raise ValueError(f"conditions must be a FlightConditions, got {show(conditions)}")
    F_inv = allocation_inverse(allocation_matrix(platform))
    times = _sample_times(path, conditions, n_samples)
    ref = sample_path(path, times)
    o = REFERENCE_OFFSETS
    v_r, a_r = ref[:, o["v_r"]:o["v_r"] + 3], ref[:, o["a_r"]:o["a_r"] + 3]
    d_F = -conditions.drag * (v_r - np.asarray(conditions.wind_mean, dtype=float))
    force = conditions.mass * a_r - d_F
    force[:, 2] += conditions.mass * conditions.gravity
    torque = -np.cross(np.asarray(conditions.center_of_pressure, dtype=float), d_F)
    wrench = np.hstack([force, torque])
    if conditions.external is not None:
        d_ext = np.empty((times.size, 6))
        p = conditions.external.pack()
        for i, t in enumerate(times):
            wrench_steps(float(t), p, d_ext[i])
        wrench -= d_ext
    return times, wrench @ F_inv.T


def _box(platform: Platform, limits: RotorLimits, fraction: float) -> tuple[float, float]:
    u_max = limits.upper(platform)
    low = -fraction * u_max if limits.reversible else float(limits.u_min)
    return low, fraction * u_max


def is_feasible(path: ReferencePath, platform: Platform, limits: RotorLimits,
                conditions: FlightConditions, *, fraction: float = DEFAULT_FRACTION,
                n_samples: int = DEFAULT_SAMPLES) -> bool:
    """``max_t,i u_i <= fraction u_max`` and ``min_t,i u_i >= u_min`` (eq. P12).

    For reversible rotors the lower bound is ``-fraction u_max``.
    """
    _check_fraction(fraction)
    low, high = _box(platform, limits, fraction)
    _, u = demanded_inputs(path, platform, conditions, n_samples=n_samples)
    return bool(u.max() <= high and u.min() >= low)


def _check_fraction(fraction):
    f = float(finite("largest_speed_factor", "fraction", fraction))
    if not 0.0 < f <= 1.0:
        raise ValueError(f"largest_speed_factor.fraction must be in (0, 1], got {show(fraction)}")


def largest_speed_factor(path: ReferencePath, platform: Platform, limits: RotorLimits,
                         conditions: FlightConditions, *, fraction: float = DEFAULT_FRACTION,
                         tolerance: float = 1e-9, n_samples: int = DEFAULT_SAMPLES) -> float:
    """The largest ``k`` for which ``path.scaled(k)`` is feasible (eq. P12-P13).

    Bracket: the hover demand (``k -> 0``: the path at rest, ``v_r = a_r = 0``) must be
    feasible; ``k`` doubles from 1 (or halves, down to 2^-40) to a feasible ``k_lo`` and an
    infeasible ``k_hi = 2 k_lo``; bisection then halves the bracket until
    ``k_hi - k_lo <= tolerance k_lo`` and returns ``k_lo`` (feasible). The feasible speed
    factors are taken to form an interval ``(0, k*]``. A path that ``scaled`` leaves
    unchanged (``Hover``), or one feasible at ``MAX_SPEED_FACTOR``, returns ``inf``.

    Raises
    ------
    ValueError
        If even hovering at the path's start is infeasible (the message names the wind,
        the drag and the fraction), for a bad fraction or tolerance, or when no speed
        factor down to 2^-40 is feasible.
    """
    _check_fraction(fraction)
    tol = float(positive("largest_speed_factor", "tolerance", tolerance))
    if not tol < 1.0:
        raise ValueError(f"largest_speed_factor.tolerance must be below 1, got {show(tolerance)}")

    def ok(k: float) -> bool:
        return is_feasible(path.scaled(k), platform, limits, conditions, fraction=fraction,
                           n_samples=n_samples)

    at_rest = Hover(position=tuple(evaluate(path, 0.0)[_P:_P + 3]))
    if not is_feasible(at_rest, platform, limits, conditions, fraction=fraction,
                       n_samples=n_samples):
        raise ValueError(f"largest_speed_factor: even hovering is infeasible in the "
                         f"{conditions.describe()} at fraction {fraction!r} of u_max")
    if path.scaled(2.0) == path:
        return math.inf
    k = 1.0
    if ok(k):
        while ok(2.0 * k):
            k *= 2.0
            if k >= MAX_SPEED_FACTOR:
                return math.inf
        low, high = k, 2.0 * k
    else:
        while not ok(0.5 * k):
            k *= 0.5
            if k < 2.0 ** -40:
                raise ValueError(f"largest_speed_factor: no speed factor down to 2^-40 is "
                                 f"feasible in the {conditions.describe()} at fraction "
                                 f"{fraction!r} of u_max")
        low, high = 0.5 * k, k
    while high - low > tol * low:
        mid = 0.5 * (low + high)
        if ok(mid):
            low = mid
        else:
            high = mid
    return low
