"""The ``control`` engine: run a loop with ``ct.input_output_response``.

This is the slow reference (a Python loop inside python-control that evaluates
every block's output several times per step); the fast engine must agree with it.

Both engines return a ``Run``; ``Run.to_response()`` turns it into python-control's
``ct.TimeResponseData`` (``.plot()``, ``.to_pandas()``), and a run of this engine also
keeps the response python-control computed (``Run.response``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Callable

from indindo.blocks._lazy import control as ct
import numpy as np

from indindo.blocks.exogenous import exogenous_sequences, pose_noise_sequence
from indindo.blocks.parameters import Case, Settings

from .loops import make_loop, loop_initial_state

__all__ = ["DIVERGENCE_RADIUS", "Run", "split_signals", "divergence_time", "simulate_control",
           "simulate_diagram", "response_until_divergence", "respond_until_divergence"]

DIVERGENCE_RADIUS = 100.0  # |p| beyond this [m] marks a run as diverged (S12)


@dataclass
class Run:
    """One simulated run: time, named signals and an exit status.

    ``signals[name]`` is an (n_steps, n) array sampled at ``t``, e.g.
    ``signals["w"]`` the commanded wrench and ``signals["p"]`` the position.
    ``response`` is the ``ct.TimeResponseData`` python-control computed, for runs of
    the control engine (``simulate_control``), else None.
    """

    controller: str
    case: str
    rep: int
    t: np.ndarray
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    status: str = "completed"
    diverged_at: float | None = None
    response: ct.TimeResponseData | None = field(default=None, repr=False, compare=False)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    @property
    def title(self) -> str:
        """``"<controller>, case <case>, realisation <rep>"``: names the run in plots."""
        return f"{self.controller}, case {self.case}, realisation {self.rep}"

    def to_response(self, signals: Sequence[str] | None = None) -> ct.TimeResponseData:
        """The run as python-control's time response, one labelled output per element.

        Parameters
        ----------
        signals : base names to include, in this order (default: every signal, in the
            order of ``self.signals``).

        Returns
        -------
        ct.TimeResponseData
            Outputs labelled ``p[0], p[1], ...`` (one row per element of each signal),
            ``time = self.t``, title naming controller, case and realisation,
            ``sysname = "<controller>/<case>"``; ``success`` is False and ``message``
            the status when the run diverged. ``.plot()`` and ``.to_pandas()`` work.
        """
        names = list(self.signals) if signals is None else list(signals)
        unknown = [n for n in names if n not in self.signals]
        if unknown:
            raise ValueError(f"signals: no signal {unknown[0]!r} in this run "
                             f"(have {', '.join(self.signals)})")
        if not names:
            raise ValueError("signals: at least one signal name is needed, got none")
        t = np.asarray(self.t, dtype=float)
        rows, labels = [], []
        for name in names:
            data = np.asarray(self.signals[name], dtype=float)
            if data.ndim != 2 or data.shape[0] != t.size:
                raise ValueError(f"signals[{name!r}]: expected shape ({t.size}, n), "
                                 f"got {data.shape}")
            rows.append(data.T)
            labels += [f"{name}[{i}]" for i in range(data.shape[1])]
        return ct.TimeResponseData(
            t, np.vstack(rows), output_labels=labels, issiso=False, title=self.title,
            sysname=f"{self.controller}/{self.case}", success=self.diverged_at is None,
            message=self.status)


def split_signals(labels: list[str], data: np.ndarray) -> dict[str, np.ndarray]:
    """Group rows labelled ``base[i]`` of ``data`` (n_labels, n_steps) by base name."""
    data = np.array(data, dtype=float)  # a plain array, not python-control's NamedSignal
    groups: dict[str, list[int]] = {}
    for row, label in enumerate(labels):
        base = label.split("[", 1)[0]
        groups.setdefault(base, []).append(row)
    return {base: data[rows].T.copy() for base, rows in groups.items()}


def divergence_time(t: np.ndarray, position: np.ndarray, *other: np.ndarray) -> float | None:
    """First time a state is non-finite or ``|p| > 100 m``, or None (S12)."""
    bad = ~np.isfinite(position).all(axis=1) | (np.linalg.norm(
        np.nan_to_num(position, nan=np.inf), axis=1) > DIVERGENCE_RADIUS)
    for arr in other:
        bad |= ~np.isfinite(arr).all(axis=1)
    idx = np.flatnonzero(bad)
    return float(t[idx[0]]) if idx.size else None


def simulate_control(controller: str, case: Case, settings: Settings, *, seed: int = 0,
                     case_index: int = 0, rep: int = 0,
                     n_steps: int | None = None, d_ext: np.ndarray | None = None) -> Run:
    """Simulate one realisation of a case with python-control (the reference engine).

    Parameters
    ----------
    controller : "indi" or "ndi_ndo".
    case : the scenario (true parameters, wind, sensors).
    settings : the shared model settings.
    seed, case_index, rep : identify the realisation's random streams (S11).
    n_steps : number of control steps (default ``settings.n_steps``).
    d_ext : (n_steps, 6) external wrench ``[F; tau]`` held over each step (MODEL.md S3),
        default zero (``references.wrench_profile`` gives a hover's wrench steps).
    """
    loop = make_loop(controller, settings, case)
    return simulate_diagram(loop, loop_initial_state, controller, case, settings, seed=seed,
                            case_index=case_index, rep=rep, n_steps=n_steps, d_ext=d_ext)


def simulate_diagram(diagram: ct.InterconnectedSystem, initial_state: Callable, controller: str,
                     case: Case, settings: Settings, *, seed: int = 0, case_index: int = 0,
                     rep: int = 0, n_steps: int | None = None,
                     d_ext: np.ndarray | None = None) -> Run:
    """Run any diagram with the loops' exogenous inputs through ``ct.input_output_response``.

    ``initial_state(diagram, settings, case, v_wind_0, n_acc_0, n_gyro_0)`` gives X0
    (e.g. ``loop_initial_state``; with ``d_ext`` its first row is passed on as
    ``d_ext_0``); the outputs are grouped by base name into a ``Run``, whose ``response``
    is python-control's (see ``response_until_divergence``).
    """
    n = settings.n_steps if n_steps is None else int(n_steps)
    if n < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps!r}")
    Ts = settings.sample_time
    v_wind, n_acc, n_gyro = exogenous_sequences(case.wind, case.sensor, Ts, n, seed=seed,
                                                case_index=case_index, rep=rep)
    if d_ext is None:
        d = np.zeros((n, 6))
        x0 = initial_state(diagram, settings, case, v_wind[0], n_acc[0], n_gyro[0])
    else:
        d = np.asarray(d_ext, dtype=float)
        if d.shape != (n, 6):
            raise ValueError(f"d_ext must have shape ({n}, 6), got {d.shape}")
        x0 = initial_state(diagram, settings, case, v_wind[0], n_acc[0], n_gyro[0], d[0])
    t = np.arange(n) * Ts
    pose = pose_noise_sequence(settings.vehicle.state_estimation, n, seed=seed,
                               case_index=case_index, rep=rep)
    U = np.hstack([v_wind, d, n_acc, n_gyro, pose]).T
    response, t_div = response_until_divergence(diagram, t, U, x0)
    outputs = np.asarray(response.y, dtype=float)
    sig = split_signals(list(diagram.output_labels), outputs)
    run = Run(controller, case.name, rep, t[:outputs.shape[1]], sig, response=response)
    if t_div is not None:
        run.status, run.diverged_at = f"diverged at t={t_div:.4g} s", t_div
    return run


def _segment(diagram, t, U, x) -> ct.TimeResponseData:
    """python-control's response over ``len(t)`` consecutive steps from state ``x``."""
    if t.size == 1:  # input_output_response needs two time points: evaluate the one step
        y = np.asarray(diagram.output(t[0], x, U[:, 0]), dtype=float).reshape(-1, 1)
        return ct.TimeResponseData(
            t, y, states=np.asarray(x, dtype=float).reshape(-1, 1), inputs=U[:, :1],
            output_labels=list(diagram.output_labels), state_labels=list(diagram.state_labels),
            input_labels=list(diagram.input_labels), issiso=False, sysname=diagram.name)
    return ct.input_output_response(diagram, t, U, X0=x, return_x=True)


def _outputs(resp: ct.TimeResponseData) -> np.ndarray:
    return np.asarray(resp.y, dtype=float).reshape(resp.noutputs, -1)


def _concatenate(diagram, pieces: list[ct.TimeResponseData],
                 keep_last: int | None) -> ct.TimeResponseData:
    """One response from consecutive segments, the last cut to ``keep_last`` samples."""
    if len(pieces) == 1 and keep_last is None:
        return pieces[0]  # python-control's own object, untouched
    cut = [slice(None)] * (len(pieces) - 1) + [slice(keep_last)]

    def stack(attr, n):
        return np.hstack([np.asarray(getattr(r, attr), dtype=float).reshape(n, -1)[:, c]
                          for r, c in zip(pieces, cut)])

    time = np.hstack([np.asarray(r.time, dtype=float)[c] for r, c in zip(pieces, cut)])
    first = pieces[0]
    return ct.TimeResponseData(
        time, stack("y", diagram.noutputs), states=stack("x", diagram.nstates),
        inputs=stack("u", diagram.ninputs), output_labels=list(diagram.output_labels),
        state_labels=list(diagram.state_labels), input_labels=list(diagram.input_labels),
        issiso=False, title=first.title, sysname=first.sysname,
        success=all(r.success for r in pieces),
        message=f"{len(pieces)} consecutive segments of ct.input_output_response"
                + ("" if keep_last is None else ", cut at the divergence"))


def response_until_divergence(diagram: ct.InterconnectedSystem, t: np.ndarray,
                              U: np.ndarray, x0: np.ndarray, *,
                              chunk: int = 2000) -> tuple[ct.TimeResponseData, float | None]:
    """``ct.input_output_response`` in segments, stopping at a divergence (S12).

    The segments continue exactly where the previous one ended (the next state comes
    from ``diagram.dynamics``), so the samples equal one long response. A diverging run
    is cut at its first non-finite or out-of-box sample; when python-control cannot
    even evaluate the outputs (non-finite signals never settle: "algebraic loop
    detected"), the segment is halved down to the step that fails.

    Returns
    -------
    response : ct.TimeResponseData
        When the run fits one segment and does not diverge, the object
        ``ct.input_output_response`` returned. Otherwise the segments' responses joined
        into one (time, inputs, outputs and states, with the diagram's labels), cut after
        the divergence sample (inclusive); its ``message`` says so. A run that fails at
        its very first step gives an empty (zero-sample) response.
    t_div : time of the divergence, or None.
    """
    n, pieces, k, x = t.size, [], 0, np.asarray(x0, dtype=float)
    step = chunk
    t_div, keep_last = None, None
    with np.errstate(all="ignore"):
        while k < n:
            m = min(step, n - k)
            try:
                resp = _segment(diagram, t[k:k + m], U[:, k:k + m], x)
            except RuntimeError:  # signals no longer finite
                if m > 1:
                    step = max(1, m // 2)
                    continue
                t_div = float(t[k])
                break
            y = _outputs(resp)
            p = y[[diagram.output_labels.index(f"p[{i}]") for i in range(3)]].T
            bad = divergence_time(t[k:k + m], p, y.T)
            if bad is not None:
                keep_last = int(np.searchsorted(t[k:k + m], bad)) + 1
                pieces.append(resp)
                t_div = bad
                break
            pieces.append(resp)
            k += m
            if k < n:
                xs = np.asarray(resp.x, dtype=float).reshape(diagram.nstates, -1)
                x = np.asarray(diagram.dynamics(t[k - 1], xs[:, -1], U[:, k - 1]), dtype=float)
                if not np.all(np.isfinite(x)):
                    t_div = float(t[k])
                    break
            step = chunk
    if not pieces:
        empty = np.empty((0,))
        return ct.TimeResponseData(
            empty, np.empty((diagram.noutputs, 0)), output_labels=list(diagram.output_labels),
            issiso=False, sysname=diagram.name, success=False,
            message="no step could be evaluated"), t_div
    return _concatenate(diagram, pieces, keep_last), t_div


def respond_until_divergence(diagram: ct.InterconnectedSystem, t: np.ndarray, U: np.ndarray,
                             x0: np.ndarray, *,
                             chunk: int = 2000) -> tuple[np.ndarray, float | None]:
    """The outputs of ``response_until_divergence``.

    Returns
    -------
    outputs : (n_outputs, n_done) ndarray, the samples up to the divergence (inclusive).
    t_div : time of the divergence, or None.
    """
    response, t_div = response_until_divergence(diagram, t, U, x0, chunk=chunk)
    return _outputs(response), t_div
