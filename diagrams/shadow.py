"""Shadow evaluation: run one loop and evaluate the other law on the same signals.

The primary loop (a law with a ``shadow`` in its registry entry: INDI or NDI+NDO,
``registry.shadow_pairs()``, ``diagrams.loops``) flies the vehicle. A shadow
chain built from the SAME block factories reads the primary loop's measurements,
state and applied wrench and computes the wrench the other controller would command
at that step; it never acts on the plant. Both wrenches then belong to one state
and one measurement sequence, so their difference is exactly the discrete gap of
MODEL.md S8/S9 (derived in ``analysis.symbolic``)::

    primary loop  --acc_meas, Omega_meas, R, Omega, nu, w_applied-->  shadow chain
         |                                                              |
         w (acts on the plant)                                shadow_w (recorded only)

``gap_terms`` evaluates the exact gap and its decomposition from the recorded
signals with the blocks' own kernels (``ndo_residual``, ``low_pass_step``,
``observer_step``): no law is written twice. The gap is that of the paper's pair
(``PAPER_CONTROLLERS``): ``shadow_run`` evaluates it when one of the two flies with the
other in its shadow; ``make_shadow_loop`` builds the loop of any registered pair.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from indindo.blocks._lazy import control as ct
from indindo.blocks.filters import filter_pole, low_pass_step
from indindo.blocks.ndo import ndo_residual, observer_decay, observer_step
from indindo.blocks.parameters import Case, Settings
from indindo.blocks.signals import vec

from . import registry
from .controllers import PAPER_CONTROLLERS
from .loops import (EXOGENOUS_INPUTS, build_chain, first_samples, loop_initial_state,
                    loop_outputs, make_loop)
from .simulate import Run, simulate_diagram

__all__ = ["PREFIX", "GapTerms", "ShadowRun", "gap_terms", "make_shadow_loop",
           "shadow_initial_state", "shadow_outputs", "shadow_run"]

PREFIX = "shadow_"


def shadow_outputs(shadow: str) -> tuple[tuple[str, int], ...]:
    """Signals the shadow chain of ``shadow`` publishes (base name, size): ``w`` and the
    controller's own outputs."""
    return (("w", 6),) + registry.get(shadow).outputs


def _shadow_chain(shadow: str, settings: Settings, case: Case, loop_name: str):
    """Blocks, connections, output sources and initialisers of the shadow controller.

    The registry's chain of ``shadow`` with every block renamed ``shadow_*`` and every
    shared signal read from the primary loop's outputs.
    """
    return build_chain(registry.get(shadow), settings, case,
                       lambda base: f"{loop_name}.{base}", prefix=PREFIX)


def make_shadow_loop(controller: str, settings: Settings, case: Case, *,
                     name: str | None = None) -> ct.InterconnectedSystem:
    """The primary closed loop of ``controller`` plus the other law in its shadow.

    Parameters
    ----------
    controller : the law that acts on the plant, one with a ``shadow``
        (``registry.shadow_pairs()``: ``"indi"``, ``"ndi_ndo"``).
    settings, case : as for ``diagrams.loops.make_loop``.

    Returns
    -------
    ct.InterconnectedSystem
        Inputs: ``v_wind`` (3), ``d_ext`` (6), ``n_acc`` (3), ``n_gyro`` (3), as the loops.
        Outputs: every output of the primary loop, plus ``shadow_w`` (6), the wrench the
        other controller commands on the same state and measurements, and its internal
        signals (``shadow_d_hat``, ``shadow_Omega_dot_meas`` for an NDO shadow;
        ``shadow_acc_f``, ``shadow_Omega_dot_f``, ``shadow_w_f`` for an INDI shadow).
    """
    registry.get(controller)
    pairs = registry.shadow_pairs()
    if controller not in pairs:
        raise ValueError(f"controller {controller!r} has no shadow law; laws with one: "
                         f"{', '.join(pairs)}")
    shadow = pairs[controller]
    registry.get(shadow)
    if settings.vehicle.state_estimation is not None:
        raise ValueError("state_estimation must be off for a shadow loop: the shadow law "
                         "reads the primary loop's outputs, whose state is the true one, "
                         "got Settings.vehicle.state_estimation on")
    loop = make_loop(controller, settings, case)
    blocks, connections, sources, _ = _shadow_chain(shadow, settings, case, loop.name)
    outlist, names = [], []
    for base, n in loop_outputs(controller):
        outlist.append(f"{loop.name}.{base}")
        names += vec(base, n)
    for base, n in shadow_outputs(shadow):
        source = sources[base]
        outlist += source if isinstance(source, list) else [source]
        names += vec(PREFIX + base, n)
    inplist = [f"{loop.name}.{base}" for base in ("v_wind", "d_ext", "n_acc", "n_gyro",
                                                    "n_pose")]
    return ct.interconnect([loop] + blocks, connections=connections, inplist=inplist,
                           outlist=outlist, inputs=EXOGENOUS_INPUTS, outputs=names,
                           dt=settings.sample_time, name=name or f"{controller}_shadow",
                           check_unused=True)


def shadow_initial_state(diagram: ct.InterconnectedSystem, settings: Settings, case: Case,
                         v_wind_0, n_acc_0, n_gyro_0) -> np.ndarray:
    """Initial state of a ``make_shadow_loop`` diagram (S6, S10).

    The primary loop starts as in ``loop_initial_state``; the shadow blocks start from
    the same first samples as the blocks they copy (filters from their first input,
    the observer from 0).
    """
    s = first_samples(settings, case, v_wind_0, n_acc_0, n_gyro_0)
    loops = [b for b in diagram.syslist if isinstance(b, ct.InterconnectedSystem)]
    names = {b.name for b in diagram.syslist} - {b.name for b in loops}
    inits = None
    shadows = tuple(dict.fromkeys(registry.shadow_pairs().values()))
    for shadow in shadows:
        blocks, _, _, candidate = _shadow_chain(shadow, settings, case, "primary")
        if {b.name for b in blocks} == names:
            inits = candidate
    if inits is None:
        raise ValueError(f"diagram {diagram.name!r} holds no shadow chain of "
                         f"{', '.join(shadows)}")
    parts = []
    for block in diagram.syslist:
        if block.name in inits:
            parts.append(np.asarray(inits[block.name](s, settings), float)
                         .reshape(block.nstates))
        elif block.nstates and block in loops:  # the primary loop
            parts.append(loop_initial_state(block, settings, case, v_wind_0, n_acc_0,
                                            n_gyro_0))
    return np.concatenate(parts)


# ------------------------------------------------------------------ gap terms
def _low_pass_sequence(x: np.ndarray, phi: float) -> np.ndarray:
    """S6 low-pass of a whole sequence (n, m), state initialised with ``x[0]``."""
    y = np.empty_like(x)
    prev = x[0].copy()
    for k in range(x.shape[0]):
        low_pass_step(prev, x[k], phi, y[k])
        prev = y[k]
    return y


def _observer_sequence(r: np.ndarray, decay: np.ndarray) -> np.ndarray:
    """S9 observer over a residual sequence (n, 6), ``d_hat_-1 = 0``."""
    d = np.empty_like(r)
    prev = np.zeros(6)
    for k in range(r.shape[0]):
        observer_step(prev, r[k], decay, d[k])
        prev = d[k]
    return d


def _residuals(acc, omega, omega_dot, R, w, settings: Settings) -> np.ndarray:
    """``ndo_residual`` row by row.

    [m_n (acc + g e3) - R F; J_n omega_dot + omega x J_n omega - tau].
    """
    p = settings.platform
    m_n, J_n, g = float(p.mass), p.inertia_matrix, float(p.gravity)
    r = np.empty((R.shape[0], 6))
    for k in range(R.shape[0]):
        ndo_residual(acc[k], omega[k], omega_dot[k], R[k], w[k], m_n, J_n, g, r[k])
    return r


def _to_body(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``blkdiag(R_k^T, I3) x_k`` row by row (world force -> body force; torque unchanged)."""
    Rm = R.reshape(-1, 3, 3)
    out = x.copy()
    out[:, :3] = np.einsum("kji,kj->ki", Rm, x[:, :3])
    return out


def _to_world(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``blkdiag(R_k, I3) x_k`` row by row."""
    Rm = R.reshape(-1, 3, 3)
    out = x.copy()
    out[:, :3] = np.einsum("kij,kj->ki", Rm, x[:, :3])
    return out


@dataclass
class GapTerms:
    """The exact discrete gap ``w_NDO,k - w_INDI,k`` and its parts (all (n_steps, 6)).

    Residual-space terms are ``[force (world) N; torque (body) N m]``, the units of the
    observer estimate ``d_hat``; ``S_k = blkdiag(R_k^T, I3)`` maps them to the wrench.

    Attributes
    ----------
    r_raw : the raw residual of S9 (what the observer filters).
    r_indi : INDI's implicit disturbance estimate, the S9 residual formed from INDI's
        filtered pair ``(ydot_f, w_f)`` with the model terms at the state.
    d_hat : the observer estimate.
    gap : ``S_k (r_indi - d_hat)``, the exact gap in wrench space.
    filter_difference : ``LPF_phi(r_raw) - d_hat``: two first-order filters of the same raw
        residual (INDI's low-pass vs the observer).
    rotation : ``LPF(R F_b) - R_k LPF(F_b)``: the force filter acts on the body force while
        the accelerometer filter acts on a world-frame signal.
    gyro_variation : ``g(Omega_meas,k) - LPF(g(Omega_meas))_k``, ``g(W) = W x J_n W``.
    gyro_measurement : ``g(Omega_k) - g(Omega_meas,k)`` (model term at the true rate).
    sync : ``blkdiag(R_k, I)(LPF(w_applied)_k - w_f,k)``: zero when synchronised; the lag of
        the filter on the applied wrench when ``w_f = w_k-1``.
    """

    r_raw: np.ndarray
    r_indi: np.ndarray
    d_hat: np.ndarray
    gap: np.ndarray
    filter_difference: np.ndarray
    rotation: np.ndarray
    gyro_variation: np.ndarray
    gyro_measurement: np.ndarray
    sync: np.ndarray
    R: np.ndarray = field(repr=False)
    d_hat_replay: np.ndarray = field(repr=False)

    PARTS = ("filter_difference", "rotation", "gyro_variation", "gyro_measurement", "sync")

    @property
    def residual_sum(self) -> np.ndarray:
        """Sum of the parts; equals ``r_indi - d_hat`` exactly (in exact arithmetic)."""
        return sum(getattr(self, name) for name in self.PARTS)

    def in_wrench(self, name: str) -> np.ndarray:
        """A residual-space part mapped to the wrench, ``S_k x_k``."""
        return _to_body(self.R, getattr(self, name))


def gap_terms(signals: dict[str, np.ndarray], settings: Settings) -> GapTerms:
    """Evaluate the exact gap and its decomposition from recorded signals (S8, S9).

    Parameters
    ----------
    signals : dict of (n_steps, n) arrays, from step 0, with ``R``, ``Omega``,
        ``Omega_meas``, ``acc_meas``, ``w_applied`` (= ``w_k-1``), INDI's ``acc_f``,
        ``Omega_dot_f``, ``w_f``, and the observer's ``d_hat``, ``Omega_dot_meas``
        (a ``ShadowRun`` provides them whichever controller flew).
    settings : the settings of the run (filters, observer, platform, options).

    Returns
    -------
    GapTerms
    """
    Ts = settings.sample_time
    P = settings.platform
    J_n = P.inertia_matrix
    R, w_prev = signals["R"], signals["w_applied"]
    omega_model = signals["Omega_meas"] if settings.options.noisy_state_feedback \
        else signals["Omega"]
    # INDI's implicit estimate: the S9 residual of the filtered, synchronised pair
    r_indi = _residuals(signals["acc_f"], omega_model, signals["Omega_dot_f"], R,
                        signals["w_f"], settings)
    d_hat = signals["d_hat"]
    gap = _to_body(R, r_indi - d_hat)
    r_raw = _residuals(signals["acc_meas"], signals["Omega_meas"], signals["Omega_dot_meas"],
                       R, w_prev, settings)
    phi_t = filter_pole(settings.filters.translational_cutoff_hz, Ts)
    phi_r = filter_pole(settings.filters.rotational_cutoff_hz, Ts)
    lpf_r = np.hstack([_low_pass_sequence(r_raw[:, :3], phi_t),
                       _low_pass_sequence(r_raw[:, 3:], phi_r)])
    # the wrench filtered as S8 synchronised would (whatever the run's option)
    w_sync = np.hstack([_low_pass_sequence(w_prev[:, :3], phi_t),
                        _low_pass_sequence(w_prev[:, 3:], phi_r)])
    RF = _to_world(R, w_prev)[:, :3]
    rotation = np.zeros_like(r_raw)
    rotation[:, :3] = _low_pass_sequence(RF, phi_t) - _to_world(R, w_sync)[:, :3]
    g_meas = np.cross(signals["Omega_meas"], signals["Omega_meas"] @ J_n.T)
    g_model = np.cross(omega_model, omega_model @ J_n.T)
    gyro_variation = np.zeros_like(r_raw)
    gyro_variation[:, 3:] = g_meas - _low_pass_sequence(g_meas, phi_r)
    gyro_measurement = np.zeros_like(r_raw)
    gyro_measurement[:, 3:] = g_model - g_meas
    sync = _to_world(R, w_sync - signals["w_f"])
    terms = GapTerms(r_raw=r_raw, r_indi=r_indi, d_hat=d_hat, gap=gap,
                     filter_difference=lpf_r - d_hat, rotation=rotation,
                     gyro_variation=gyro_variation, gyro_measurement=gyro_measurement,
                     sync=sync, R=R,
                     d_hat_replay=_observer_sequence(r_raw, observer_decay(settings.observer,
                                                                           Ts)))
    return terms


# ------------------------------------------------------------------ the run
@dataclass
class ShadowRun:
    """A run of one controller with the other evaluated in its shadow.

    Attributes
    ----------
    run : the primary run; ``run.signals`` also holds the ``shadow_*`` signals.
    w_indi, w_ndo : (n_steps, 6) the two wrenches on the same state and measurements.
    gap : (n_steps, 6) the simulated difference ``w_ndo - w_indi``.
    terms : the exact gap evaluated from the recorded signals (``gap_terms``).
    """

    run: Run
    w_indi: np.ndarray
    w_ndo: np.ndarray
    gap: np.ndarray
    terms: GapTerms

    def relative_error(self) -> float:
        """``max |terms.gap - gap| / max |gap|`` (inf-norms over the run)."""
        scale = float(np.max(np.abs(self.gap)))
        return float(np.max(np.abs(self.terms.gap - self.gap))) / scale if scale else 0.0


def _side_signals(controller: str, sig: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The signals ``gap_terms`` needs, whichever law flew."""
    out = {k: sig[k] for k in ("R", "Omega", "Omega_meas", "acc_meas", "w_applied")}
    indi, ndo = PAPER_CONTROLLERS
    indi_side = ("acc_f", "Omega_dot_f", "w_f")
    ndo_side = ("d_hat", "Omega_dot_meas")
    for key in indi_side:
        out[key] = sig[key] if controller == indi else sig[PREFIX + key]
    for key in ndo_side:
        out[key] = sig[key] if controller == ndo else sig[PREFIX + key]
    return out


def shadow_run(controller: str, case: Case, settings: Settings, *, seed: int = 0,
               case_index: int = 0, rep: int = 0, n_steps: int | None = None) -> ShadowRun:
    """Simulate ``controller`` on a case and evaluate the other law in its shadow.

    Same realisation as ``diagrams.simulate.simulate_control`` with the same arguments
    (the shadow never acts on the plant, so the primary signals are identical).

    Parameters
    ----------
    controller : one law of the paper's pair (``PAPER_CONTROLLERS``), the law that flies;
        the other must be its ``shadow``.
    case, settings : the scenario and the model settings.
    seed, case_index, rep : the realisation's random streams (S11).
    n_steps : number of control steps (default ``settings.n_steps``).

    Returns
    -------
    ShadowRun
    """
    indi, ndo = PAPER_CONTROLLERS
    if controller not in PAPER_CONTROLLERS or registry.shadow_pairs().get(controller) not in (
            indi, ndo):
        raise ValueError(f"controller must be one of the paper's pair {indi}, {ndo} with the "
                         f"other in its shadow (the gap is theirs), got {controller!r}")
    diagram = make_shadow_loop(controller, settings, case)
    run = simulate_diagram(diagram, shadow_initial_state, controller, case, settings, seed=seed,
                           case_index=case_index, rep=rep, n_steps=n_steps)
    sig = run.signals
    w_indi = sig["w"] if controller == indi else sig[PREFIX + "w"]
    w_ndo = sig["w"] if controller == ndo else sig[PREFIX + "w"]
    terms = gap_terms(_side_signals(controller, sig), settings)
    return ShadowRun(run=run, w_indi=w_indi, w_ndo=w_ndo, gap=w_ndo - w_indi, terms=terms)
