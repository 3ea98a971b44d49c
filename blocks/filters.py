"""First-order discrete low-pass filter and backward difference (MODEL.md S6)."""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel, small_kernel
from ._lazy import control as ct
from .signals import vec
from .validators import positive_argument

__all__ = ["filter_pole", "low_pass_step", "backward_difference", "low_pass", "differentiator"]


def filter_pole(cutoff_hz: float, sample_time: float) -> float:
    """``phi = exp(-2 pi f_c Ts)``; rejects ``f_c >= 1/(2 Ts)`` (S6).

    Raises
    ------
    ValueError
        For a non-positive or non-finite sample time or cut-off, or a cut-off at or
        above the Nyquist frequency.
    """
    positive_argument("sample_time", sample_time)
    positive_argument("cutoff_hz", cutoff_hz)
    nyquist = 1.0 / (2.0 * sample_time)
    if cutoff_hz >= nyquist:
        raise ValueError(f"cutoff_hz = {cutoff_hz!r} Hz must be below the Nyquist frequency "
                         f"1/(2 Ts) = {nyquist!r} Hz")
    return math.exp(-2.0 * math.pi * cutoff_hz * sample_time)


@small_kernel
def low_pass_step(previous, x, phi, out):
    """``y_k = phi y_k-1 + (1 - phi) x_k``, i.e. ``G(z) = (1-phi)/(1 - phi z^-1)`` (S6)."""
    for i in range(x.shape[0]):
        out[i] = phi * previous[i] + (1.0 - phi) * x[i]


@kernel
def backward_difference(previous, x, sample_time, out):
    """``(x_k - x_k-1) / Ts``: the ``z^-1`` operator turned into a derivative (S6)."""
    for i in range(x.shape[0]):
        out[i] = (x[i] - previous[i]) / sample_time


def low_pass(cutoff_hz: float, sample_time: float, n: int, *, name: str,
             input: str = "x", output: str = "y") -> ct.NonlinearIOSystem:
    """An n-channel first-order low-pass filter (S6).

    Inputs ``input[0..n-1]``; outputs ``output[0..n-1]`` (direct feedthrough);
    states ``y_prev[0..n-1]`` = the previous output. Initialise the state with the
    first input sample (``y_-1 = x_0``, S6).
    """
    phi = filter_pole(cutoff_hz, sample_time)

    def out_fn(t, s, x, params):
        y = np.empty(n)
        low_pass_step(s, x, phi, y)
        return y

    return ct.nlsys(out_fn, out_fn, name=name, dt=sample_time, inputs=vec(input, n),
                    outputs=vec(output, n), states=vec("y_prev", n))


def differentiator(sample_time: float, n: int, *, name: str, input: str = "x",
                   output: str = "dx") -> ct.NonlinearIOSystem:
    """Backward difference ``(x_k - x_k-1)/Ts`` with state ``x_prev`` (S6).

    Initialise the state with the first input sample (``x_-1 = x_0``): output 0 at k = 0.
    """
    positive_argument("sample_time", sample_time)

    def out_fn(t, s, x, params):
        y = np.empty(n)
        backward_difference(s, x, sample_time, y)
        return y

    return ct.nlsys(lambda t, s, x, params: np.array(x, dtype=float), out_fn, name=name,
                    dt=sample_time, inputs=vec(input, n), outputs=vec(output, n),
                    states=vec("x_prev", n))
