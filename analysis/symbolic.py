"""The INDI / NDI+NDO gap, derived with sympy and pinned to numbers (``indindo equivalence``).

Three derivations, each a list of ``Check`` objects whose residual must be exactly zero:

1. ``continuous_time_checks(n)``: the Sec. II argument for a control-affine system with
   an explicit ``n x n`` decoupling matrix (n = 2 and 6), step by step, with the exact
   remainder the approximation drops.
2. ``discrete_gap_checks()``: the exact gap of the laws as implemented (MODEL.md S8, S9) on
   the hexarotor, its decomposition into named terms, when it vanishes, and why it does
   not without synchronisation.
3. ``allocation_checks()``: ``det F(alpha, beta)`` in closed form and the under-actuated
   tilts.

``gap_study`` evaluates the exact gap on simulated signals (``diagrams.shadow``) and
``run_all`` gathers everything as plain data; the report's section is written by
``report.equivalence``, the command is ``commands.equivalence``. Every number in the
output is computed when the command runs.
"""

from __future__ import annotations

import math
import random
import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np
import sympy as sp
from sympy.polys.matrices import DomainMatrix

from indindo.blocks.allocation import allocation_matrix
from indindo.blocks.filters import filter_pole
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, OBSERVER_MATCHED, Platform, Settings
from indindo.diagrams.controllers import PAPER_CONTROLLERS

__all__ = ["GAP_SCENARIOS", "ROUNDING_GAP", "SEQUENCE_LENGTH", "AllocationResult", "Check",
           "allocation_checks", "allocation_symbolic", "continuous_time_checks", "det_factors",
           "det_function", "derive_factorisation", "discrete_gap_checks", "gap_study",
           "run_all", "under_actuated_alpha"]

SEQUENCE_LENGTH = 4  # symbolic samples k = 0..K-1 in the sequence identities
ROUNDING_GAP = 1e-9  # a gap below this [N, N m] is rounding: no relative error is quoted


@dataclass
class Check:
    """One derived identity: ``residual`` must be exactly zero.

    Attributes
    ----------
    key : short id ("C2", "D4", ...).  title : what the step does.
    assumption : the assumption used in this step ("none" if exact).
    latex : the identity, as LaTeX.  method : how sympy shows the residual is zero.
    passed : the outcome.  seconds : time spent.
    """

    key: str
    title: str
    assumption: str
    latex: str
    method: str
    passed: bool
    seconds: float = 0.0


def _zero(expr, how: str = "expand") -> bool:
    """True when every entry of ``expr`` reduces to 0 with ``how``."""
    entries = list(expr) if isinstance(expr, sp.MatrixBase) else [expr]
    reduce = {"expand": sp.expand, "cancel": lambda e: sp.cancel(sp.together(e)),
              "simplify": sp.simplify}[how]
    return all(reduce(e) == 0 for e in entries)


def _check(key, title, assumption, latex, method, test) -> Check:
    start = time.perf_counter()
    passed = bool(test())
    return Check(key, title, assumption, latex, method, passed, time.perf_counter() - start)


def _vec(name: str, n: int = 3) -> sp.Matrix:
    return sp.Matrix(sp.symbols(f"{name}_1:{n + 1}"))


def _mat(name: str, n: int, m: int | None = None) -> sp.Matrix:
    m = n if m is None else m
    return sp.Matrix(n, m, lambda i, j: sp.Symbol(f"{name}_{i + 1}{j + 1}"))


# =========================================================== 1. continuous time
def continuous_time_checks(n: int, *, seed: int = 1) -> list[Check]:
    """The paper's continuous-time equivalence, step by step, for an explicit n x n ``A``.

    For ``n <= 3`` ``A^-1`` is sympy's explicit inverse of the generic matrix. For larger
    ``n`` the generic inverse is too large to simplify in a test, so ``A^-1`` is a second
    generic matrix ``B`` and every step that uses invertibility is shown to leave exactly
    ``(B A - I) q`` (zero by the assumption ``B A = I``); the same residual is also
    evaluated exactly (rationals) with a random invertible integer ``A`` and ``B = A^-1``.

    Parameters
    ----------
    n : size of the output (= input) vector.
    seed : seed of the random integer matrix used for ``n > 3``.
    """
    A = _mat("A", n)
    nu, a, dhat, ydot_f, u_f, u, d, eps_f, eps_d = (
        _vec(s, n) for s in ("nu", "a", "dhat", "ydotf", "uf", "u", "d", "epsf", "epsd"))
    eye = sp.eye(n)
    explicit = n <= 3
    Ainv = A.inv() if explicit else _mat("B", n)
    rng = random.Random(seed)
    while True:  # a random invertible integer matrix for the exact spot check
        A_num = sp.Matrix(n, n, lambda i, j: rng.randint(-5, 5))
        if A_num.det() != 0:
            break
    spot = dict(zip(list(A) + ([] if explicit else list(Ainv)),
                    list(A_num) + ([] if explicit else list(A_num.inv()))))

    def uses_inverse(residual, q):
        if explicit:
            return _zero(residual, "simplify")
        return (_zero(residual - (Ainv * A - eye) * q)
                and _zero(residual.xreplace(spot)))

    method_inv = ("explicit inverse, simplify" if explicit else
                  "expand: residual = (B A - I) q; exact rationals at a random A")
    u_ndo = Ainv * (nu - a - dhat)                     # NDI + NDO
    u_indi = u_f + Ainv * (nu - ydot_f)                # INDI
    r_hat = ydot_f - a - A * u_f                       # incremental disturbance estimate
    delta = r_hat - dhat
    ydot = a + A * u + d                               # input-output dynamics
    gap_exact = Ainv * (eps_f - eps_d) + (u - u_f)
    tag = f"n={n}"
    return [
        _check(f"C1 ({tag})", "add and subtract the INDI terms inside the NDI argument",
               "none", r"\nu-a-\hat d=(\nu-a-\hat d+\dot y_f-Au_f)+(-\dot y_f+Au_f)", "expand",
               lambda: _zero((nu - a - dhat) - ((nu - a - dhat + ydot_f - A * u_f)
                                               + (-ydot_f + A * u_f)))),
        _check(f"C2 ({tag})", "regroup: NDO = INDI + A^-1 (r_hat - d_hat)",
               "A(x) invertible (A^-1 A = I)",
               r"u_{NDO}=u_f+A^{-1}(\nu-\dot y_f)+A^{-1}(\hat r-\hat d)", method_inv,
               lambda: uses_inverse(u_ndo - (u_indi + Ainv * delta), u_f)),
        _check(f"C3 ({tag})", "substitute ydot = a + A u + d and ydot_f = ydot + eps_f",
               "relative degree one (input-output model); filter error eps_f defined",
               r"\hat r=d+\varepsilon_f+A(u-u_f)", "expand",
               lambda: _zero(r_hat.subs(dict(zip(ydot_f, ydot + eps_f)))
                             - (d + eps_f + A * (u - u_f)))),
        _check(f"C4 ({tag})", "exact continuous gap with d_hat = d + eps_d",
               "A invertible; estimation error eps_d defined",
               r"u_{NDO}-u_{INDI}=A^{-1}(\varepsilon_f-\varepsilon_d)+(u-u_f)", method_inv,
               lambda: uses_inverse(
                   (u_ndo - u_indi).subs(dict(zip(ydot_f, ydot + eps_f)))
                   .subs(dict(zip(dhat, d + eps_d))) - gap_exact, u)),
        _check(f"C5 ({tag})", "the approximation u = u_f (input held over one period)",
               "u(t) = u(t - Ts): the only step that is not exact",
               r"u=u_f,\ \varepsilon_f=\varepsilon_d\ \Rightarrow\ u_{NDO}=u_{INDI}", "expand",
               lambda: _zero(gap_exact.subs(dict(zip(u, u_f))).subs(dict(zip(eps_d, eps_f))))),
    ]


# ====================================================== 2. the discrete gap (S8, S9)
def _skew(q: sp.Matrix) -> sp.Matrix:
    return sp.Matrix([[0, -q[2], q[1]], [q[2], 0, -q[0]], [-q[1], q[0], 0]])


def _cayley_rotation() -> sp.Matrix:
    """A generic rotation from Cayley parameters: rational, so ``R^T R = I`` cancels."""
    K = _skew(_vec("q"))
    return (sp.eye(3) - K).inv() * (sp.eye(3) + K)


def _blkdiag(A: sp.Matrix, B: sp.Matrix) -> sp.Matrix:
    return sp.diag(A, B)


def _lpf(xs, phi, init=None):
    """S6 low-pass of a symbolic sequence, state initialised with the first sample."""
    prev, out = (xs[0] if init is None else init), []
    for x in xs:
        prev = phi * prev + (1 - phi) * x
        out.append(prev)
    return out


def _observer(xs, psi):
    """S9 observer ``d_k = psi d_k-1 + (1 - psi) r_k``, ``d_-1 = 0``."""
    prev, out = xs[0] * 0, []
    for x in xs:
        prev = psi * prev + (1 - psi) * x
        out.append(prev)
    return out


def _diff(xs, Ts):
    """S6 backward difference, ``x_-1 = x_0``."""
    prev, out = xs[0], []
    for x in xs:
        out.append((x - prev) / Ts)
        prev = x
    return out


def _seq(name: str, K: int, n: int = 3):
    return [_vec(f"{name}{k}", n) for k in range(K)]


def discrete_gap_checks(K: int = SEQUENCE_LENGTH) -> list[Check]:
    """The exact gap of S8 and S9 on the hexarotor and its decomposition.

    Notation: ``S_k = blkdiag(R_k^T, I3)``; ``g(W) = W x J_n W``; ``LPF`` the S6 filter
    (pole ``phi``, state from the first sample); ``O`` the S9 observer (pole ``psi``,
    ``d_-1 = 0``); sequences are checked symbolically for ``k = 0..K-1``.
    """
    m, g, Ts, phi_t, phi_r, psi = sp.symbols("m_n g T_s phi_t phi_r psi", positive=True)
    J = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"J_{min(i, j) + 1}{max(i, j) + 1}"))
    e3 = sp.Matrix([0, 0, 1])
    gyro = lambda W: W.cross(J * W)  # noqa: E731 - the gyroscopic model term
    checks = []

    # D1: the laws as implemented, at one step
    R = _cayley_rotation()
    a_c, alpha_c, acc_f, om_dot_f, F_f, tau_f, Om, dF, dtau = (
        _vec(s) for s in ("ac", "alphac", "accf", "Omdotf", "Ff", "tauf", "Om", "dF", "dtau"))
    nu = sp.Matrix.vstack(a_c, alpha_c)
    w_f = sp.Matrix.vstack(F_f, tau_f)
    d_hat = sp.Matrix.vstack(dF, dtau)
    w_indi = w_f + _blkdiag(m * R.T, J) * (nu - sp.Matrix.vstack(acc_f, om_dot_f))
    w_ndo = sp.Matrix.vstack(R.T * (m * (a_c + g * e3) - dF),
                             J * alpha_c + gyro(Om) - dtau)
    r_indi = sp.Matrix.vstack(m * (acc_f + g * e3) - R * F_f, J * om_dot_f + gyro(Om) - tau_f)
    S = _blkdiag(R.T, sp.eye(3))
    checks.append(_check(
        "D1", "exact gap of the implemented laws through INDI's implicit estimate",
        "R orthogonal; both laws use m_n, J_n and the same Omega in the model terms (S5)",
        r"w_{NDO,k}-w_{INDI,k}=S_k\,(r_{INDI,k}-\hat d_k),\ "
        r"r_{INDI}=\begin{bmatrix}m_n(a_f+g e_3)-R F_f\\ J_n\dot\Omega_f+g(\Omega)-\tau_f"
        r"\end{bmatrix}", "cancel (Cayley rotation)",
        lambda: _zero(w_ndo - w_indi - S * (r_indi - d_hat), "cancel")))

    # D2, D3: the filters commute with what the laws do to the measurement
    a_seq = _seq("a", K)
    lhs = _lpf([m * (a + g * e3) for a in a_seq], phi_t)
    rhs = [m * (y + g * e3) for y in _lpf(a_seq, phi_t)]
    checks.append(_check(
        "D2", "the low-pass commutes with the affine map m_n (a + g e3)",
        "filter state initialised with the first sample (S6): unit DC gain, no transient",
        r"\mathrm{LPF}(m_n(a+g e_3))=m_n(\mathrm{LPF}(a)+g e_3)", "expand",
        lambda: all(_zero(x - y) for x, y in zip(lhs, rhs))))
    om_seq = [sp.Symbol(f"W{k}") for k in range(K)]
    checks.append(_check(
        "D3", "differentiating the filtered gyro = filtering the differentiated gyro",
        "S6 initial states (x_-1 = x_0 for both)",
        r"D(\mathrm{LPF}(\Omega_m))=\mathrm{LPF}(D\,\Omega_m)", "expand",
        lambda: all(_zero(x - y) for x, y in zip(_diff(_lpf(om_seq, phi_r), Ts),
                                                 _lpf(_diff(om_seq, Ts), phi_r)))))

    # D4: decomposition of INDI's estimate over a sequence (generic R_k, any w_f)
    Rs = [_mat(f"R{k}", 3) for k in range(K)]
    acc, om_m, om, Fp, taup, Ffs, taufs = (_seq(s, K) for s in
                                           ("am", "Wm", "W", "Fp", "tp", "Ff", "tf"))
    om_dot_m = _diff(om_m, Ts)
    r_raw = [sp.Matrix.vstack(m * (acc[k] + g * e3) - Rs[k] * Fp[k],
                              J * om_dot_m[k] + gyro(om_m[k]) - taup[k]) for k in range(K)]
    acc_fs, om_dot_fs = _lpf(acc, phi_t), _diff(_lpf(om_m, phi_r), Ts)
    r_indi_seq = [sp.Matrix.vstack(m * (acc_fs[k] + g * e3) - Rs[k] * Ffs[k],
                                   J * om_dot_fs[k] + gyro(om[k]) - taufs[k])
                  for k in range(K)]

    def lpf6(xs):
        f = _lpf([x[:3, :] for x in xs], phi_t)
        t = _lpf([x[3:, :] for x in xs], phi_r)
        return [sp.Matrix.vstack(a, b) for a, b in zip(f, t)]

    lpf_r = lpf6(r_raw)
    F_sync, tau_sync = _lpf(Fp, phi_t), _lpf(taup, phi_r)
    RF_f = _lpf([Rs[k] * Fp[k] for k in range(K)], phi_t)
    g_m = _lpf([gyro(x) for x in om_m], phi_r)
    z3 = sp.zeros(3, 1)
    parts = [
        [sp.Matrix.vstack(RF_f[k] - Rs[k] * F_sync[k], z3),                      # rotation
         sp.Matrix.vstack(z3, gyro(om_m[k]) - g_m[k]),                            # gyro var.
         sp.Matrix.vstack(z3, gyro(om[k]) - gyro(om_m[k])),                       # gyro meas.
         sp.Matrix.vstack(Rs[k] * (F_sync[k] - Ffs[k]), tau_sync[k] - taufs[k])]  # sync
        for k in range(K)]
    checks.append(_check(
        "D4", "INDI's estimate = low-pass of the raw S9 residual + named terms",
        "none (exact; R_k need not even be orthogonal)",
        r"r_{INDI,k}=\mathrm{LPF}_\phi(r)_k+c_{R,k}+c_{\Omega,k}^{var}+c_{\Omega,k}^{meas}"
        r"+\sigma_k", "expand",
        lambda: all(_zero(r_indi_seq[k] - lpf_r[k] - sum(parts[k], sp.zeros(6, 1)))
                    for k in range(K))))

    # D5, D6: the two estimators are two first-order filters of the same residual
    zi = sp.Symbol("z^{-1}")
    G = lambda p: (1 - p) / (1 - p * zi)  # noqa: E731
    band_pass = (psi - phi_t) * (1 - zi) / ((1 - phi_t * zi) * (1 - psi * zi))
    checks.append(_check(
        "D5", "INDI low-pass minus observer, as transfer functions",
        "zero initial states (the transient is D6)",
        r"G_\phi(z)-O_\psi(z)=\frac{(\psi-\phi)(1-z^{-1})}{(1-\phi z^{-1})(1-\psi z^{-1})}",
        "cancel", lambda: _zero(G(phi_t) - G(psi) - band_pass, "cancel")))
    rs = [sp.Symbol(f"r{k}") for k in range(K)]
    checks.append(_check(
        "D6", "equal poles: the filters differ only by their initial states",
        "psi = phi (lambda = 2 pi f_c)",
        r"\mathrm{LPF}_\phi(r)_k-O_\phi(r)_k=\phi^{k+1}r_0", "expand",
        lambda: all(_zero(x - y - phi_t ** (k + 1) * rs[0])
                    for k, (x, y) in enumerate(zip(_lpf(rs, phi_t), _observer(rs, phi_t))))))

    # D7: the raw residual in physical terms (S3, S5)
    m_true, b_a = sp.symbols("m b_a", positive=True)
    J_true = _mat("Jt", 3)
    R1, Fb, tb, dFw, n_a, om_t, om_dot, dW, t_ext, om_meas = (
        _mat("R", 3) if s == "R" else _vec(s) for s in
        ("R", "Fb", "tb", "dFw", "na", "Wt", "Wdot", "DWm", "text", "Wmeas"))
    a_meas = -g * e3 + (R1 * Fb + dFw) / m_true + b_a * sp.ones(3, 1) + n_a
    tau_prev = J_true * om_dot + om_t.cross(J_true * om_t) - t_ext  # S3 solved for tau_b
    r_F = m * (a_meas + g * e3) - R1 * Fb
    r_tau = J * dW + gyro(om_meas) - tau_prev
    checks.append(_check(
        "D7", "the raw residual in terms of mismatch, wind, sensor and derivative errors",
        "plant of S3 at t_k under w_k-1 (what the accelerometer sees, S5)",
        r"r_F=(\tfrac{m_n}{m}-1)RF_b+\tfrac{m_n}{m}d_F+m_n(b_a\mathbf 1+n_a),\ "
        r"r_\tau=(J_n-J)\dot\Omega+J_n(D\Omega_m-\dot\Omega)+g(\Omega_m)-\Omega\times J\Omega"
        r"+\tau_{ext}", "expand",
        lambda: _zero(r_F - ((m / m_true - 1) * R1 * Fb + m / m_true * dFw
                             + m * (b_a * sp.ones(3, 1) + n_a)))
        and _zero(r_tau - ((J - J_true) * om_dot + J * (dW - om_dot) + gyro(om_meas)
                           - om_t.cross(J_true * om_t) + t_ext))))

    # D8, D9: nominal conditions, with and without synchronisation
    R0 = _mat("Rc", 3)   # any constant attitude (the nominal flight keeps R = I)
    nominal = {}
    for k in range(K):
        nominal.update(dict(zip(Rs[k], R0)))
        nominal.update(dict(zip(acc[k], R0 * Fp[k] / m - g * e3)))   # r_F = 0 (D7)
        # Omega = 0, hence zero torque (S3 with J Omega_dot = tau_b = 0)
        nominal.update({s: 0 for s in list(om_m[k]) + list(om[k]) + list(taup[k])})
    d_hat_seq = _observer(r_raw, psi)  # any observer pole: its input is zero
    # xreplace: plain symbol replacement (subs is far slower on these nested sums)
    gap_sync = [(r_indi_seq[k] - d_hat_seq[k]).xreplace(
        dict(zip(list(Ffs[k]) + list(taufs[k]), list(F_sync[k]) + list(tau_sync[k]))))
        .xreplace(nominal) for k in range(K)]
    checks.append(_check(
        "D8", "nominal and synchronised: the gap is exactly zero",
        "m = m_n, J = J_n, no wind, ideal IMU (r = 0 by D7); R constant, Omega = 0 "
        "(invariant: alpha_c = 0 and both laws command zero torque); w_f = LPF(w_k-1)",
        r"r=0,\ R_k=R_0,\ \Omega_k=0,\ \sigma=0\ \Rightarrow\ w_{NDO,k}=w_{INDI,k}", "expand",
        lambda: all(_zero(x) for x in gap_sync)))
    lag = [sp.Matrix.vstack(R0 * (F_sync[k] - Fp[k]), tau_sync[k] - taup[k]).xreplace(nominal)
           for k in range(K)]
    gap_nosync = [(r_indi_seq[k] - d_hat_seq[k]).xreplace(
        dict(zip(list(Ffs[k]) + list(taufs[k]), list(Fp[k]) + list(taup[k]))))
        .xreplace(nominal) for k in range(K)]
    closed_form = [sum((-phi_t ** (k - j + 1) * (Fp[j] - Fp[j - 1]) for j in range(1, k + 1)),
                       sp.zeros(3, 1)) for k in range(K)]
    checks.append(_check(
        "D9", "nominal without synchronisation: the gap is the lag of the wrench filter",
        "as D8 but w_f = w_k-1 (S8 option): the measurement is filtered, the wrench is not",
        r"w_{NDO,k}-w_{INDI,k}=\mathrm{LPF}(w_{\cdot-1})_k-w_{k-1}"
        r"=-\sum_{j=1}^{k}\phi^{k-j+1}(w_{j-1}-w_{j-2})", "expand",
        lambda: all(_zero(gap_nosync[k] - lag[k]) for k in range(K))
        and all(_zero(F_sync[k] - Fp[k] - closed_form[k]) for k in range(K))))
    return checks


# ================================================================= 3. allocation
@dataclass
class AllocationResult:
    """Symbolic allocation: ``F(alpha, beta)``, ``det F`` and where it vanishes."""

    F: sp.Matrix
    det: sp.Expr
    factors: list[sp.Expr]
    symbols: dict[str, sp.Symbol]
    checks: list[Check] = field(default_factory=list)


_ALLOC = dict(zip(("s_alpha", "c_alpha", "s_beta", "c_beta", "c_f", "c_t", "l", "r3"),
                  sp.symbols("s_alpha c_alpha s_beta c_beta c_f c_t l r3", real=True)))


def allocation_symbolic() -> sp.Matrix:
    """``F`` of S2 with ``s_alpha = sin(alpha)``, ... as symbols (and ``r3 = sqrt(3)``).

    Polynomial entries keep the determinant fast; the Pythagorean relations and
    ``r3^2 = 3`` are applied by polynomial reduction.
    """
    s = _ALLOC
    sa, ca, sb, cb, cf, ct, l, r3 = (s[k] for k in _ALLOC)
    cos_t = [1, sp.Rational(1, 2), -sp.Rational(1, 2), -1, -sp.Rational(1, 2), sp.Rational(1, 2)]
    sin_t = [0, r3 / 2, r3 / 2, 0, -r3 / 2, -r3 / 2]   # theta_i = (i-1) pi/3
    cols = []
    for i in range(6):
        sign = 1 if i % 2 == 0 else -1                  # alpha_i = (-1)^(i-1) alpha
        spin = -1 if i % 2 == 0 else 1                  # k_i = (-1)^i
        c, si = cos_t[i], sin_t[i]
        Rz = sp.Matrix([[c, -si, 0], [si, c, 0], [0, 0, 1]])
        Ry = sp.Matrix([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
        Rx = sp.Matrix([[1, 0, 0], [0, ca, -sign * sa], [0, sign * sa, ca]])
        v = Rz * Ry * Rx * sp.Matrix([0, 0, 1])
        p = l * sp.Matrix([c, si, 0])
        cols.append(sp.Matrix.vstack(cf * v, ct * spin * v + p.cross(cf * v)))
    return sp.Matrix.hstack(*cols)


def _reduce(expr: sp.Expr) -> sp.Expr:
    s = _ALLOC
    rel = [s["r3"] ** 2 - 3, s["s_alpha"] ** 2 + s["c_alpha"] ** 2 - 1,
           s["s_beta"] ** 2 + s["c_beta"] ** 2 - 1]
    return sp.reduced(sp.expand(expr), rel, *(s[k] for k in ("r3", "s_alpha", "s_beta",
                                                            "c_alpha", "c_beta", "c_f", "c_t",
                                                            "l")))[1]


def det_factors() -> list[sp.Expr]:
    """The factors of ``det F``: ``-54 c_f^3 cos(a) cos(b) P1 P2^2``.

    Found once with ``factor(trigsimp(det F))`` on the trigonometric form (about 12 s,
    ``derive_factorisation``); ``allocation_checks`` verifies it by reduction.
    """
    s = _ALLOC
    sa, ca, cb, cf, ct, l = (s[k] for k in ("s_alpha", "c_alpha", "c_beta", "c_f", "c_t", "l"))
    P1 = cf * l * sa + ct * ca * cb
    P2 = cf * l * sa * ca * cb - ct * (1 - ca ** 2 * cb ** 2)
    return [sp.Integer(-54) * cf ** 3, ca, cb, P1, P2 ** 2]


def derive_factorisation() -> sp.Expr:
    """Factor ``det F`` from scratch in trigonometric form (slow: ~12 s)."""
    a, b = sp.symbols("alpha beta", real=True)
    s = _ALLOC
    F = allocation_symbolic().subs({s["s_alpha"]: sp.sin(a), s["c_alpha"]: sp.cos(a),
                                    s["s_beta"]: sp.sin(b), s["c_beta"]: sp.cos(b),
                                    s["r3"]: sp.sqrt(3)})
    return sp.factor(sp.trigsimp(sp.expand(F.det(method="berkowitz"))))


def det_function():
    """``det F(alpha, beta, c_f, c_t, l)`` as a numpy function (angles in radians)."""
    s = _ALLOC
    a, b = sp.symbols("alpha beta", real=True)
    expr = sp.Mul(*det_factors()).subs({s["s_alpha"]: sp.sin(a), s["c_alpha"]: sp.cos(a),
                                        s["c_beta"]: sp.cos(b)})
    return sp.lambdify((a, b, s["c_f"], s["c_t"], s["l"]), expr, "numpy")


def under_actuated_alpha(beta_rad: float, platform: Platform) -> list[float]:
    """Radial tilts ``alpha`` in (-90, 90] deg where ``det F = 0`` at a given ``beta``.

    Roots of ``P1`` and ``P2`` (``det_factors``), bracketed on a fine grid and refined
    with bisection; ``cos(alpha) = 0`` adds 90 deg. Returned in degrees, sorted.
    """
    from scipy.optimize import brentq

    cf, ct, l = platform.thrust_coefficient, platform.torque_coefficient, platform.arm_length
    cb = math.cos(beta_rad)
    p1 = lambda a: cf * l * math.sin(a) + ct * math.cos(a) * cb  # noqa: E731
    p2 = lambda a: cf * l * math.sin(a) * math.cos(a) * cb - ct * (1 - (math.cos(a) * cb) ** 2)  # noqa: E731,E501
    grid = np.linspace(-math.pi / 2 + 1e-9, math.pi / 2 - 1e-9, 3601)
    roots = []
    for fn in (p1, p2):
        vals = [fn(a) for a in grid]
        for a0, a1, v0, v1 in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
            if v0 == 0.0:
                roots.append(a0)
            elif v0 * v1 < 0:
                roots.append(brentq(fn, a0, a1, xtol=1e-15))
        # a double root touches zero without a sign change: minimise |fn| near it
        i = int(np.argmin(np.abs(vals)))
        if abs(vals[i]) < 1e-14 and not any(abs(grid[i] - r) < 1e-3 for r in roots):
            roots.append(float(grid[i]))
    if cb > 1e-12:
        roots.append(math.pi / 2)
    return sorted(math.degrees(r) for r in roots)


def allocation_checks() -> AllocationResult:
    """``det F`` in closed form, its roots, and full rank at the paper's tilts."""
    s = _ALLOC
    F = allocation_symbolic()
    start = time.perf_counter()
    dm = DomainMatrix.from_Matrix(F)
    det = dm.domain.to_sympy(dm.det())
    t_det = time.perf_counter() - start
    factors = det_factors()
    res = AllocationResult(F=F, det=det, factors=factors, symbols=dict(s))
    zero_tilt = {s["s_alpha"]: 0, s["c_alpha"]: 1, s["s_beta"]: 0, s["c_beta"]: 1}
    res.checks = [
        _check("A1", "closed form of det F", "none (polynomial reduction with "
               "sin^2+cos^2 = 1, sqrt(3)^2 = 3)",
               r"\det F=-54\,c_f^3\cos\alpha\cos\beta\,P_1\,P_2^2", "reduced (Groebner)",
               lambda: _reduce(det - sp.Mul(*factors)) == 0),
        _check("A2", "no tilt (alpha = beta = 0): rank F = 4", "none",
               r"\operatorname{rank}F(0,0)=4", "exact rank",
               lambda: F.subs(zero_tilt).subs(s["r3"], sp.sqrt(3)).rank() == 4),
        _check("A3", "alpha = beta = 0 is a double root of P2", "none",
               r"P_2(0,0)=0,\ P_1(0,0)=c_t\neq0", "substitution",
               lambda: factors[4].subs(zero_tilt) == 0
               and factors[3].subs(zero_tilt) == s["c_t"]),
    ]
    res.checks[0].seconds += t_det
    return res


# ============================================================ numbers: shadow runs
_INDI, _NDO = PAPER_CONTROLLERS  # the gap is the paper's pair's
GAP_SCENARIOS = (
    # label, case, flying controller, synchronize, matched observer
    ("nominal / INDI flies", "nominal", _INDI, True, False),
    ("nominal / NDI+NDO flies", "nominal", _NDO, True, False),
    ("light_model / INDI flies", "light_model", _INDI, True, False),
    ("light_model / NDI+NDO flies", "light_model", _NDO, True, False),
    ("extreme_wind / INDI flies", "extreme_wind", _INDI, True, False),
    ("nominal, synchronize=False / INDI flies", "nominal", _INDI, False, False),
    ("light_model, lambda = 2 pi f_c / INDI flies", "light_model", _INDI, True, True),
)


def gap_study(settings: Settings = DEFAULT_SETTINGS, n_steps: int = 400) -> list[dict]:
    """Evaluate the exact gap on shadow runs of ``GAP_SCENARIOS``.

    Returns one dict per scenario: the largest simulated gap, the relative error of the
    formula ``S_k (r_INDI - d_hat)`` and of the sum of its parts, and the largest
    wrench-space size of each part. Relative errors are ``max|err| / max|gap|``.
    """
    from indindo.diagrams.shadow import shadow_run

    rows = []
    for label, case, controller, sync, matched in GAP_SCENARIOS:
        st = settings.with_options(synchronize=sync)
        if matched:
            st = replace(st, observer=OBSERVER_MATCHED)
        start = time.perf_counter()
        sr = shadow_run(controller, CASES[case], st, n_steps=n_steps)
        T = sr.terms
        scale = float(np.max(np.abs(sr.gap)))
        sum_err = float(np.max(np.abs(T.in_wrench("residual_sum") - sr.gap)))
        row = dict(label=label, case=case, controller=controller, synchronize=sync,
                   matched_observer=matched, n_steps=n_steps,
                   max_gap=scale,
                   # second half of the run: what is left once start-up transients decay
                   late_max_gap=float(np.max(np.abs(sr.gap[n_steps // 2:]))),
                   formula_abs_error=float(np.max(np.abs(T.gap - sr.gap))),
                   formula_rel_error=sr.relative_error(),
                   parts_rel_error=sum_err / scale if scale else 0.0,
                   parts_max={name: float(np.max(np.abs(T.in_wrench(name))))
                              for name in T.PARTS},
                   seconds=time.perf_counter() - start)
        Ts = st.sample_time
        if not sync:  # D9 at k = 1: phi (w_hover - w_0), channel by channel
            phi = np.array([filter_pole(st.filters.translational_cutoff_hz, Ts)] * 3
                           + [filter_pole(st.filters.rotational_cutoff_hz, Ts)] * 3)
            w_prev = sr.run["w_applied"]
            row["step1_gap"] = sr.gap[1].tolist()
            row["step1_closed_form_error"] = float(np.max(np.abs(
                sr.gap[1] - phi * (w_prev[0] - w_prev[1]))))
        if matched:  # D6: filter difference = phi^(k+1) r_0
            phi = np.array([filter_pole(st.filters.translational_cutoff_hz, Ts)] * 3
                           + [filter_pole(st.filters.rotational_cutoff_hz, Ts)] * 3)
            k = np.arange(n_steps)[:, None]
            transient = phi[None, :] ** (k + 1) * T.r_raw[0][None, :]
            fd = T.filter_difference
            row["transient_rel_error"] = float(np.max(np.abs(fd - transient))
                                               / max(np.max(np.abs(fd)), 1e-300))
        rows.append(row)
    return rows


# ================================================================== every result
def run_all(settings: Settings = DEFAULT_SETTINGS, n_steps: int = 400) -> dict:
    """Every derivation and the gap study, as plain data (for JSON and the section)."""
    checks = continuous_time_checks(2) + continuous_time_checks(6) + discrete_gap_checks()
    alloc = allocation_checks()
    checks += alloc.checks
    P = settings.platform
    F_num = allocation_matrix(P)
    det_np = det_function()
    det_sym = float(det_np(math.radians(P.radial_tilt_deg), math.radians(P.tangential_tilt_deg),
                           P.thrust_coefficient, P.torque_coefficient, P.arm_length))
    roots = {f"{b:g}": under_actuated_alpha(math.radians(b), P)
             for b in (0.0, P.tangential_tilt_deg)}
    return dict(
        checks=[asdict(c) for c in checks],
        all_passed=all(c.passed for c in checks),
        allocation=dict(
            det_factors=[str(f) for f in alloc.factors],
            alpha_deg=P.radial_tilt_deg, beta_deg=P.tangential_tilt_deg,
            det_symbolic=det_sym, det_numpy=float(np.linalg.det(F_num)),
            rank=int(np.linalg.matrix_rank(F_num)), cond=float(np.linalg.cond(F_num)),
            under_actuated_alpha_deg_by_beta_deg=roots,
            rank_zero_tilt=int(np.linalg.matrix_rank(allocation_matrix(
                Platform(radial_tilt_deg=0.0, tangential_tilt_deg=0.0), check_rank=False)))),
        gap=gap_study(settings, n_steps),
        observer=dict(lambda_F=settings.observer.force_bandwidth,
                      lambda_tau=settings.observer.torque_bandwidth,
                      two_pi_fc_F=2 * math.pi * settings.filters.translational_cutoff_hz,
                      two_pi_fc_tau=2 * math.pi * settings.filters.rotational_cutoff_hz),
    )
