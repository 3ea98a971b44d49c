"""The controller registry: lookup, listing, and a law added from outside the package.

The toy law below follows docs/EXTENDING.md step by step and nothing else: a kernel and
a python-control block (step 1), a law step and a packing (step 2), one registry entry
(step 3). It is NDI fed by a force-only observer: ``d_F`` low-passes the raw force
residual ``m_n (a_meas + g e3) - R F_k-1`` with pole ``phi``; the torque estimate is 0.
"""

import control as ct
import numpy as np
import pytest

from indindo.blocks._jit import kernel
from indindo.blocks.ndo import ndi, ndi_law
from indindo.blocks.parameters import DEFAULT_SETTINGS, PAPER_CASES
from indindo.blocks.signals import signals, vec
from indindo.diagrams import registry
from indindo.diagrams.fast import Lane, run_lanes
from indindo.diagrams.loops import loop_outputs, make_loop
from indindo.diagrams.registry import (S_ACC_MEAS, S_NU, S_OMEGA_FB, S_R_FB, S_W_APPLIED, Chain,
                                       Controller, Part, law)
from indindo.diagrams.simulate import simulate_control

TOY_POLE = 0.95
N_AGREE = 300
RTOL = 1e-9


# ---- step 1: the math (kernel) and its python-control block
@kernel
def force_observer_step(d_prev, acc_meas, R, w_prev, mass_n, gravity, phi, d):
    """``d_k = phi d_k-1 + (1 - phi) r_F,k``, torque estimate 0 (d: (6,))."""
    for i in range(3):
        rf = R[3 * i] * w_prev[0] + R[3 * i + 1] * w_prev[1] + R[3 * i + 2] * w_prev[2]
        r = mass_n * acc_meas[i] - rf + (mass_n * gravity if i == 2 else 0.0)
        d[i] = phi * d_prev[i] + (1.0 - phi) * r
    for i in range(3, 6):
        d[i] = 0.0


def force_observer(mass_n, gravity, phi, sample_time, *, name="force_observer"):
    """States ``d_prev`` (3); inputs acc_meas (3), R (9), w_applied (6); output d_hat (6)."""

    def out_fn(t, x, u, params):
        d = np.empty(6)
        force_observer_step(x, u[0:3], u[3:12], u[12:18], mass_n, gravity, phi, d)
        return d

    return ct.nlsys(lambda t, x, u, params: out_fn(t, x, u, params)[:3], out_fn, name=name,
                    dt=sample_time, inputs=signals(("acc_meas", 3), ("R", 9), ("w_applied", 6)),
                    outputs=vec("d_hat", 6), states=vec("d_prev", 3))


# ---- step 2: the chain, the packing and the compiled law step
def toy_chain(settings, case):
    P, Ts = settings.platform, settings.sample_time
    parts = (
        Part(force_observer(float(P.mass), float(P.gravity), TOY_POLE, Ts),
             {"acc_meas": "acc_meas", "R": "R_fb", "w_applied": "w_applied"},
             lambda s, _: np.zeros(3)),
        Part(ndi(P, Ts), {"nu": "nu", "R": "R_fb", "Omega": "Omega_fb",
                          "d_hat": "force_observer.d_hat"}),
    )
    return Chain(parts, wrench="ndi.w", outputs={"d_hat": "force_observer.d_hat"})


def toy_pack(settings):
    P = settings.platform
    return float(P.mass), P.inertia_matrix, float(P.gravity), TOY_POLE


@law
def toy_step(xc, xc_next, s, p, w, out):
    mass_n, inertia_n, gravity, phi = p
    d = out[0:6]
    force_observer_step(xc[0:3], s[S_ACC_MEAS:S_ACC_MEAS + 3], s[S_R_FB:S_R_FB + 9],
                        s[S_W_APPLIED:S_W_APPLIED + 6], mass_n, gravity, phi, d)
    ndi_law(s[S_NU:S_NU + 6], s[S_R_FB:S_R_FB + 9], s[S_OMEGA_FB:S_OMEGA_FB + 3], d, mass_n,
            inertia_n, gravity, w)
    for i in range(3):
        xc_next[i] = d[i]


# ---- step 3: one entry
TOY = Controller(key="toy_force_observer", label="NDI+force observer", colour="tab:olive",
                 reads=("accelerometer", "applied wrench", "true velocity or rate"),
                 chain=toy_chain, outputs=(("d_hat", 6),), law_step=toy_step, pack=toy_pack,
                 description="NDI with a force-only low-pass observer (test law)")


@pytest.fixture(scope="module")
def toy():
    registry.register(TOY)
    yield TOY.key
    registry.unregister(TOY.key)


def _rel_err(a, b):
    scale = np.maximum(np.abs(a), np.abs(b))
    return np.max(np.abs(a - b) / np.where(scale > 1e-12, scale, 1.0))


@pytest.fixture(scope="module")
def toy_runs(toy):
    case = PAPER_CASES[5]  # combined stress: wind, mismatch, noisy biased sensors
    control = simulate_control(toy, case, DEFAULT_SETTINGS, case_index=5, n_steps=N_AGREE)
    # the toy law lives in this test module, which the lane blocks' compile child cannot
    # import: asked to step in blocks (one lane is below a block's worth on a wide-vector
    # CPU, so the request is explicit), the fast engine steps it lane by lane and says so
    lane = Lane(toy, case, case_index=5, record=True)
    with pytest.warns(RuntimeWarning, match="lane blocks unavailable, stepping lane by lane"):
        fast = run_lanes([lane], DEFAULT_SETTINGS, n_steps=N_AGREE, lane_blocks=True).runs[0]
    return control, fast


@pytest.mark.parametrize("signal", ["w", "p", "R", "d_hat"])
def test_toy_law_agrees_between_engines(toy_runs, signal):
    control_run, fast_run = toy_runs
    assert _rel_err(control_run[signal], fast_run[signal]) <= RTOL


def test_toy_law_estimate_is_its_recurrence(toy_runs):
    # d_k = phi d_k-1 + (1 - phi) r_F,k from the recorded signals, d_-1 = 0
    run = toy_runs[1]
    R = run["R"].reshape(-1, 3, 3)
    m_n, g = DEFAULT_SETTINGS.platform.mass, DEFAULT_SETTINGS.platform.gravity
    r = m_n * (run["acc_meas"] + g * np.array([0, 0, 1.0])) - np.einsum(
        "kij,kj->ki", R, run["w_applied"][:, :3])
    d, expected = np.zeros(3), np.empty_like(r)
    for k in range(r.shape[0]):
        d = expected[k] = TOY_POLE * d + (1 - TOY_POLE) * r[k]
    np.testing.assert_allclose(run["d_hat"][:, :3], expected, rtol=0, atol=1e-10)


def test_toy_loop_has_the_common_outputs_and_its_own(toy):
    loop = make_loop(toy, DEFAULT_SETTINGS, PAPER_CASES[0])
    assert list(loop.output_labels) == signals(*loop_outputs(toy))


def test_toy_lane_is_paired_with_the_reference(toy):
    lanes = [Lane("indi", PAPER_CASES[1], 1, 0), Lane(toy, PAPER_CASES[1], 1, 0)]
    assert list(run_lanes(lanes, DEFAULT_SETTINGS, n_steps=20).pair_rms_dw) == [(0, 1)]


def test_registered_toy_is_listed_last(toy):
    assert registry.keys()[-1] == toy


def test_builtin_laws_are_listed_first():
    assert registry.keys()[:3] == ("indi", "ndi_ndo", "ndi")


def test_unknown_key_error_lists_the_known_ones():
    known = ", ".join(registry.keys())
    with pytest.raises(ValueError, match=f"^unknown controller 'foo'; known: {known}$"):
        registry.get("foo")


def test_key_already_registered_is_rejected():
    with pytest.raises(ValueError, match="'indi' is already registered"):
        registry.register(registry.get("indi"))


def test_unknown_read_signal_is_rejected():
    with pytest.raises(ValueError, match="reads of 'bad' must be among"):
        Controller(key="bad", label="bad", colour="k", reads=("lidar",), chain=toy_chain,
                   outputs=(), law_step=toy_step, pack=toy_pack)


def test_law_step_must_be_compiled():
    with pytest.raises(ValueError, match="law_step of 'bad' must be a module-level numba"):
        Controller(key="bad", label="bad", colour="k", reads=(), chain=toy_chain,
                   outputs=(), law_step=toy_step.py_func, pack=toy_pack)


def test_parse_controllers_checks_every_key():
    with pytest.raises(ValueError, match="unknown controller 'pid'"):
        registry.parse_controllers("indi,pid")


def test_parse_controllers_keeps_the_order():
    assert registry.parse_controllers("ndi, indi") == ("ndi", "indi")
