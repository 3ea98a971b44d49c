"""Rotor limits and box-constrained allocation, first-order rotor dynamics (MODEL.md S16).

Box-constrained allocation. With the rotor limits on, the allocation solves

    min_u ||W (F u - w)||_2   subject to   lower <= u <= upper

(``W = diag(allocation_weights)``, torque rows weighted far above force rows by default:
torque before force). ``A = W F`` is square and invertible (N = 6 rotors), so the
problem is strictly convex and its solution unique. ``box_allocate`` first forms the
unconstrained ``u = F^-1 w`` with ``allocation.matvec``, exactly as the allocation block
does; when it lies in the box (``in_box``) it is returned as is (bitwise the unconstrained
path). Otherwise ``box_solve``, a primal active-set method (Lawson-Hanson generalised
to two bounds), starts from the clipped ``u``, solves the least-squares problem on the
free rotors by Householder QR, steps to the nearest bound when that solution leaves the
box, and frees the bound rotor whose multiplier has the wrong sign, until the KKT
conditions hold.
Every iterate lies in the box, so even a capped solve returns admissible inputs.

Rotor dynamics. The lag acts on the signed rotor speed ``omega = sign(u) sqrt(|u|)``
(the physical state); the rotor input is ``u = omega |omega|``. Over a step the command
is held, so ``omega(t) = c + (omega_k - c) exp(-t / tau_m)`` with ``c = omega_cmd``
exactly, and

    omega_k+1 = c + (omega_k - c) phi,        phi = exp(-Ts / tau_m).

The plant holds its wrench over the step (S3); it is given the exact mean of
``F u(t)`` over the step, ``F u_mean`` with ``u_mean = (1/Ts) int omega |omega| dt``
in closed form (split at the zero crossing when the speed changes sign), so the impulse
the rotors deliver over every step is exact.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel
from ._lazy import control as ct
from .allocation import allocation_inverse, allocation_matrix, matvec
from .parameters import Platform
from .signals import vec
from .validators import positive_argument
from .vehicle import RotorDynamics, RotorLimits

__all__ = ["MAX_ACTIVE_SET_ITERATIONS", "KKT_TOLERANCE", "BOX_SIZE", "BOX_WORK_ROWS",
           "WARM_MARGIN", "in_box", "box_allocate", "box_solve", "warm_box_solve",
           "BoxAllocator", "limited_allocation", "rotor_constants", "rotor_speed",
           "rotor_input", "rotor_step", "rotor_model_step", "rotors"]

#: Iteration cap of the active-set solve: each iteration binds or frees one rotor.
MAX_ACTIVE_SET_ITERATIONS = 60
#: Relative tolerance of the KKT test: a bound rotor's multiplier counts when
#: ``|A_j^T r| > KKT_TOLERANCE ||A_j|| ||W w||``.
KKT_TOLERANCE = 1e-12
#: Rows and columns of the solve: six wrench rows, six rotors (``A`` square). A constant,
#: not ``A.shape``, so that the compiler unrolls the solve's short loops (the same
#: operations in the same order: the same bits).
BOX_SIZE = 6
#: Rows of the solve's float scratch ``work`` (``BOX_SIZE`` wide): the QR (6 rows), then
#: ``W w``, the right-hand side, the least-squares solution, the gradient and the input a
#: warm-started solve started from.
BOX_WORK_ROWS = 11
#: Relative margin by which a warm-started solve's answer must clear the degenerate zone
#: to be kept (``warm_box_solve``): every free rotor inside its bounds by this fraction of
#: the box's width, every bound rotor's multiplier of the right sign by this fraction of
#: ``||A_j|| ||W w||``. Within it two sets of bound rotors can both pass the KKT test
#: (``KKT_TOLERANCE``), so the answer is the cold solve's.
WARM_MARGIN = 1e-6
#: the row of ``work`` that keeps the input a warm-started solve started from
_START_ROW = BOX_WORK_ROWS - 1


# ------------------------------------------------------------ allocation under limits
@kernel
def _free_least_squares(A, free, n_free, rhs, qr, z):
    """``z[free] = argmin ||A[:, free] z - rhs||`` by Householder QR (``rhs`` is overwritten).

    ``qr`` : (m, n) scratch; ``free`` lists the ``n_free`` free columns.
    """
    m = BOX_SIZE
    for c in range(n_free):
        j = free[c]
        for i in range(m):
            qr[i, c] = A[i, j]
    for c in range(n_free):
        # Householder reflector zeroing qr[c+1:, c]
        norm = 0.0
        for i in range(c, m):
            norm += qr[i, c] * qr[i, c]
        norm = math.sqrt(norm)
        if norm == 0.0:
            continue
        alpha = -norm if qr[c, c] >= 0.0 else norm
        v0 = qr[c, c] - alpha
        vnorm2 = v0 * v0
        for i in range(c + 1, m):
            vnorm2 += qr[i, c] * qr[i, c]
        qr[c, c] = v0
        if vnorm2 > 0.0:
            for k in range(c + 1, n_free):
                s = 0.0
                for i in range(c, m):
                    s += qr[i, c] * qr[i, k]
                s = 2.0 * s / vnorm2
                for i in range(c, m):
                    qr[i, k] -= s * qr[i, c]
            s = 0.0
            for i in range(c, m):
                s += qr[i, c] * rhs[i]
            s = 2.0 * s / vnorm2
            for i in range(c, m):
                rhs[i] -= s * qr[i, c]
        qr[c, c] = alpha  # R's diagonal; the reflector below it is no longer needed
    for c in range(n_free - 1, -1, -1):
        s = rhs[c]
        for k in range(c + 1, n_free):
            s -= qr[c, k] * z[free[k]]
        z[free[c]] = s / qr[c, c]


@kernel
def in_box(u, lower, upper):
    """True when every ``u[j]`` lies in ``[lower[j], upper[j]]`` (a NaN counts as inside:
    no bound is crossed). Written without branches, so lanes of a block vectorise it."""
    outside = False
    for j in range(u.shape[0]):
        outside = outside | (u[j] < lower[j]) | (u[j] > upper[j])
    return not outside


@kernel
def box_allocate(F_inv, A, weights, lower, upper, w, u, work, status):
    """Rotor inputs ``u`` minimising ``||W (F u - w)||`` over ``lower <= u <= upper`` (S16).

    Parameters
    ----------
    F_inv : (6, 6) ``F^-1`` as ``allocation.allocation_inverse`` gives it.
    A : (6, 6) ``W F``.   weights : (6,) ``diag(W)``.
    lower, upper : (6,) bounds [(rad/s)^2].   w : (6,) commanded wrench [N, N m].
    u : (6,) output [(rad/s)^2].
    work : (BOX_WORK_ROWS, 6) float scratch.   status : (12,) int64 scratch.

    Returns
    -------
    int
        0 when ``F^-1 w`` lies in the box (then ``u = F^-1 w`` bitwise, by
        ``allocation.matvec``); else the number of active-set iterations, negated when
        the cap ``MAX_ACTIVE_SET_ITERATIONS`` stopped the solve (``u`` is then feasible
        but not optimal).
    """
    matvec(F_inv, w, u)
    if in_box(u, lower, upper):
        return 0
    return box_solve(A, weights, lower, upper, w, u, work, status)


@kernel
def box_solve(A, weights, lower, upper, w, u, work, status):
    """The active-set solve of ``box_allocate`` from its unconstrained ``u = F^-1 w``
    outside the box (``u`` is overwritten with the solution); its return value.

    It starts from ``u`` clipped to the box, its rotors outside the box bound. The scratch
    ``work`` (its first ``BOX_WORK_ROWS`` rows) and ``status`` carry nothing from one call
    to the next.
    """
    _clipped_start(u, lower, upper, status[0:6])
    return _active_set(A, weights, lower, upper, w, u, work, status)


@kernel
def _clipped_start(u, lower, upper, bound):
    """The cold start: ``u`` clipped to the box, the rotors it clips bound (``bound``: -1
    at lower, +1 at upper, 0 free)."""
    for j in range(BOX_SIZE):
        if u[j] <= lower[j]:
            u[j] = lower[j]
            bound[j] = -1
        elif u[j] >= upper[j]:
            u[j] = upper[j]
            bound[j] = 1
        else:
            bound[j] = 0


@kernel
def _pattern_start(u, lower, upper, pattern, bound):
    """The warm start: the rotors of ``pattern`` at their bounds, the others at ``u``
    clipped to the box and free."""
    for j in range(BOX_SIZE):
        if pattern[j] < 0.0:
            u[j] = lower[j]
            bound[j] = -1
        elif pattern[j] > 0.0:
            u[j] = upper[j]
            bound[j] = 1
        else:
            u[j] = min(max(u[j], lower[j]), upper[j])
            bound[j] = 0


@kernel
def warm_box_solve(A, weights, lower, upper, w, u, work, status, pattern):
    """``box_solve`` started from the bound rotors its last solve ended with (S16.1).

    ``pattern`` (6,) holds that solve's bounds, -1 (lower), +1 (upper) or 0 (free); all 0:
    none, and the solve is ``box_solve``. Otherwise those rotors start at their bounds and
    the others at ``u`` clipped to the box. On return ``pattern`` holds the bounds of the
    solution (all 0 when the iteration cap stopped the solve).

    The solution is ``box_solve``'s to the last bit. The solve's answer is a function of
    the bound rotors it ends with alone (their bounds, and the free rotors' least squares
    of what they leave, computed in one order), and the optimum of the strictly convex
    problem has one set of bound rotors. Only where a rotor sits within the KKT test's
    tolerance of the switch between bound and free could two sets pass that test; an
    answer that does not clear that zone by ``WARM_MARGIN`` (``_clear_optimum``) is
    replaced by the cold solve from the same ``u``. Between two control steps the set
    seldom changes, so the solve usually ends after its first least squares, against about
    four iterations from the clipped start.
    """
    bound = status[0:6]
    start = work[_START_ROW]
    warm = False
    for j in range(BOX_SIZE):
        warm = warm or pattern[j] != 0.0
        start[j] = u[j]
    it = 0
    # one call of the iterations for both starts (the warm one, then the cold one where
    # the warm answer does not clear the zone): the compiled step holds them once
    for attempt in range(2):
        cold = attempt == 1 or not warm
        if cold:  # box_solve's start, from the same u
            for j in range(BOX_SIZE):
                u[j] = start[j]
            _clipped_start(u, lower, upper, bound)
        else:
            _pattern_start(u, lower, upper, pattern, bound)
        it = _active_set(A, weights, lower, upper, w, u, work, status)
        if cold or (it > 0 and _clear_optimum(A, lower, upper, u, work, status)):
            break
    for j in range(BOX_SIZE):
        pattern[j] = float(bound[j]) if it > 0 else 0.0
    return it


@kernel
def _clear_optimum(A, lower, upper, u, work, status):
    """True when the solve's answer ``u`` with the bound rotors ``status[0:6]`` clears the
    degenerate zone (``WARM_MARGIN``): free rotors inside their bounds by the margin,
    bound rotors' multipliers of the right sign by it. ``work[6]`` holds ``W w`` as
    ``_active_set`` left it."""
    b = work[6]
    r = work[7]
    bound = status[0:6]
    bnorm = 0.0
    for i in range(BOX_SIZE):
        bnorm += b[i] * b[i]
    bnorm = math.sqrt(bnorm)
    for i in range(BOX_SIZE):
        s = -b[i]
        for j in range(BOX_SIZE):
            s += A[i, j] * u[j]
        r[i] = s
    for j in range(BOX_SIZE):
        if bound[j] == 0:
            margin = WARM_MARGIN * (upper[j] - lower[j])
            if u[j] < lower[j] + margin or u[j] > upper[j] - margin:
                return False
        else:
            gj = 0.0
            cnorm = 0.0
            for i in range(BOX_SIZE):
                gj += A[i, j] * r[i]
                cnorm += A[i, j] * A[i, j]
            if bound[j] * gj > -WARM_MARGIN * math.sqrt(cnorm) * bnorm:
                return False
    return True


@kernel
def _active_set(A, weights, lower, upper, w, u, work, status):
    """The iterations of the box solve from a feasible ``u`` whose bound rotors are
    ``status[0:6]`` (-1 lower, +1 upper, 0 free): the number of iterations, negated at
    the cap."""
    m = n = BOX_SIZE
    qr = work[0:6]
    b = work[6]
    rhs = work[7]
    z = work[8]
    g = work[9]
    bound = status[0:6]    # -1 at lower, +1 at upper, 0 free
    free = status[6:12]    # the free columns, in order
    bnorm = 0.0
    for i in range(m):
        b[i] = weights[i] * w[i]
        bnorm += b[i] * b[i]
    bnorm = math.sqrt(bnorm)
    skip = -1  # a rotor just freed that bounced straight back: not freed again this round
    for it in range(1, MAX_ACTIVE_SET_ITERATIONS + 1):
        n_free = 0
        for i in range(m):
            rhs[i] = b[i]
        for j in range(n):
            if bound[j] == 0:
                free[n_free] = j
                n_free += 1
            else:
                for i in range(m):
                    rhs[i] -= A[i, j] * u[j]
        if n_free > 0:
            _free_least_squares(A, free, n_free, rhs, qr, z)
        # largest step from u towards z that stays in the box
        alpha = 1.0
        block = -1
        for c in range(n_free):
            j = free[c]
            if z[j] < lower[j]:
                t = (lower[j] - u[j]) / (z[j] - u[j])
            elif z[j] > upper[j]:
                t = (upper[j] - u[j]) / (z[j] - u[j])
            else:
                continue
            if t < alpha:
                alpha, block = t, j
        if block >= 0:
            for c in range(n_free):
                j = free[c]
                u[j] += alpha * (z[j] - u[j])
                u[j] = min(max(u[j], lower[j]), upper[j])
            u[block] = lower[block] if z[block] < lower[block] else upper[block]
            bound[block] = -1 if z[block] < lower[block] else 1
            skip = block if alpha == 0.0 else -1
            continue
        for c in range(n_free):
            u[free[c]] = z[free[c]]
        # KKT: the gradient A^T (A u - b) must push every bound rotor against its bound
        for i in range(m):
            s = -b[i]
            for j in range(n):
                s += A[i, j] * u[j]
            rhs[i] = s
        worst = -1
        worst_violation = 0.0
        for j in range(n):
            if bound[j] == 0 or j == skip:
                continue
            gj = 0.0
            cnorm = 0.0
            for i in range(m):
                gj += A[i, j] * rhs[i]
                cnorm += A[i, j] * A[i, j]
            g[j] = gj
            violation = bound[j] * gj  # > 0: moving off the bound lowers the cost
            if violation > KKT_TOLERANCE * math.sqrt(cnorm) * bnorm and \
                    violation > worst_violation:
                worst, worst_violation = j, violation
        if worst < 0:
            return it
        bound[worst] = 0
        skip = -1
    return -MAX_ACTIVE_SET_ITERATIONS


class BoxAllocator:
    """The constants and scratch of ``box_allocate`` for one platform and its limits (S16).

    Attributes ``F``, ``F_inv``, ``A = W F``, ``weights``, ``lower``, ``upper``, ``work``,
    ``status`` are the kernel's arguments; ``allocate(w, u)`` calls it.

    Raises
    ------
    ValueError
        If the platform does not have exactly 6 rotors (the solve needs a square ``F``),
        or ``F`` has rank < 6.
    """

    def __init__(self, platform: Platform, limits: RotorLimits):
        if int(platform.n_rotors) != BOX_SIZE:
            raise ValueError(f"Platform.n_rotors must be 6 for the box-constrained "
                             f"allocation, got {platform.n_rotors!r}")
        self.F = allocation_matrix(platform)
        self.F_inv = allocation_inverse(self.F)
        self.weights = limits.weights
        self.A = self.weights[:, None] * self.F
        self.lower, self.upper = limits.bounds(platform)
        self.work = np.zeros((BOX_WORK_ROWS, BOX_SIZE))
        self.status = np.zeros(2 * BOX_SIZE, dtype=np.int64)

    def allocate(self, w: np.ndarray, u: np.ndarray) -> int:
        """``box_allocate`` into ``u`` (6,); returns its iteration count."""
        return box_allocate(self.F_inv, self.A, self.weights, self.lower, self.upper,
                            np.asarray(w, dtype=float), u, self.work, self.status)


def limited_allocation(platform: Platform, limits: RotorLimits, sample_time: float, *,
                       name: str = "allocation") -> ct.NonlinearIOSystem:
    """Static allocation block under rotor limits (S16), a drop-in for ``allocation``.

    Inputs: ``w[0..5]`` commanded wrench [N, N m].
    Outputs: ``u[0..5]`` rotor inputs in the box [(rad/s)^2].
    """
    solver = BoxAllocator(platform, limits)

    def output(t, x, w, params):
        u = np.empty(6)
        solver.allocate(w, u)
        return u

    return ct.nlsys(None, output, name=name, inputs=vec("w", 6), outputs=vec("u", 6),
                    dt=sample_time)


# ---------------------------------------------------------------------- rotor dynamics
def rotor_constants(time_constant: float, sample_time: float) -> tuple[float, float, float,
                                                                      float]:
    """``(phi, m1, m2, tau/Ts)`` of ``rotor_step`` (S16).

    ``phi = exp(-Ts/tau)``, ``m1 = (tau/Ts)(1 - phi)``, ``m2 = (tau/(2 Ts))(1 - phi^2)``:
    the means over a step of ``exp(-t/tau)`` and ``exp(-2t/tau)``.
    """
    positive_argument("time_constant", time_constant)
    positive_argument("sample_time", sample_time)
    ratio = time_constant / sample_time
    phi = math.exp(-sample_time / time_constant)
    m1 = -ratio * math.expm1(-sample_time / time_constant)
    m2 = -0.5 * ratio * math.expm1(-2.0 * sample_time / time_constant)
    return phi, m1, m2, ratio


@kernel
def rotor_speed(u, omega):
    """``omega = sign(u) sqrt(|u|)`` [rad/s] from rotor inputs [(rad/s)^2] (S16)."""
    for i in range(u.shape[0]):
        omega[i] = math.sqrt(u[i]) if u[i] >= 0.0 else -math.sqrt(-u[i])


@kernel
def rotor_input(omega, u):
    """``u = omega |omega|`` [(rad/s)^2] from signed rotor speeds [rad/s] (S16)."""
    for i in range(omega.shape[0]):
        u[i] = omega[i] * abs(omega[i])


@kernel
def rotor_step(omega, u_cmd, phi, m1, m2, ratio, omega_next, u_mean):
    """One exact step of ``omega_dot = (omega_cmd - omega)/tau_m``, command held (S16).

    ``omega`` : (N,) speeds at ``t_k`` [rad/s]; ``u_cmd`` : (N,) commanded inputs;
    ``phi, m1, m2, ratio`` from ``rotor_constants``. Writes ``omega_next`` (speeds at
    ``t_k+1``) and ``u_mean`` = the mean of ``omega |omega|`` over the step, the input
    the plant holds. With ``c = omega_cmd``, ``d = omega_k - c``::

        omega_k+1 = c + d phi
        u_mean    = s (c^2 + 2 c d m1 + d^2 m2)          (no sign change, s = sign omega)

    and, when the speed crosses 0 at ``t* = -tau ln r`` (``r = -c/d``) inside the step,
    the two pieces with their own signs.
    """
    for i in range(omega.shape[0]):
        u = u_cmd[i]
        c = math.sqrt(u) if u >= 0.0 else -math.sqrt(-u)
        w0 = omega[i]
        d = w0 - c
        omega_next[i] = c + d * phi
        whole = c * c + 2.0 * c * d * m1 + d * d * m2   # mean of omega^2 over the step
        if w0 * c < 0.0 and -c / d > phi:
            r = -c / d
            # mean over the step of omega^2 restricted to [0, t*]
            first = (-c * c * ratio * math.log(r) + 2.0 * c * d * ratio * (1.0 - r)
                     + d * d * 0.5 * ratio * (1.0 - r * r))
            u_mean[i] = (whole - 2.0 * first) if c > 0.0 else (2.0 * first - whole)
        else:
            s = w0 if w0 != 0.0 else c
            u_mean[i] = whole if s >= 0.0 else -whole


@kernel
def rotor_model_step(omega_model, u_cmd, phi, m1, m2, ratio, omega_model_next, u_model):
    """The controller's rotor model (feedback ``"modelled"``, S16): ``rotor_step`` run on
    the commands with the nominal ``tau_m``'s constants; ``u_model`` is its step mean."""
    rotor_step(omega_model, u_cmd, phi, m1, m2, ratio, omega_model_next, u_model)


def rotors(dynamics: RotorDynamics, n: int, sample_time: float, *,
           name: str = "rotors") -> ct.NonlinearIOSystem:
    """The rotors' first-order speed lag as a block (S16).

    Inputs: ``u_cmd[0..n-1]`` commanded inputs [(rad/s)^2].
    States: ``omega[0..n-1]`` signed rotor speeds at ``t_k`` [rad/s] (initialise with
    ``rotor_speed`` of the hover inputs so the run starts without a rotor transient).
    Outputs: ``u[0..n-1]`` the mean input over the step (the plant's input, feedthrough)
    and ``u_rotor[0..n-1] = omega_k |omega_k|`` (the measured feedback, state only).
    """
    phi, m1, m2, ratio = rotor_constants(dynamics.time_constant, sample_time)

    def update(t, s, u, params):
        nxt, mean = np.empty(n), np.empty(n)
        rotor_step(np.asarray(s, dtype=float), np.asarray(u, dtype=float), phi, m1, m2,
                   ratio, nxt, mean)
        return nxt

    def output(t, s, u, params):
        nxt, y = np.empty(n), np.empty(2 * n)
        rotor_step(np.asarray(s, dtype=float), np.asarray(u, dtype=float), phi, m1, m2,
                   ratio, nxt, y[:n])
        rotor_input(np.asarray(s, dtype=float), y[n:])
        return y

    return ct.nlsys(update, output, name=name, dt=sample_time, inputs=vec("u_cmd", n),
                    outputs=vec("u", n) + vec("u_rotor", n), states=vec("omega", n))
