"""Lissajous reference (MODEL.md S7): position, its analytic derivatives; R_r = I, Omega_r = 0."""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel
from ._lazy import control as ct
from .parameters import Lissajous
from .signals import signals

__all__ = ["REFERENCE_OUTPUTS", "lissajous", "reference_arrays", "reference"]

REFERENCE_OUTPUTS = signals(("p_r", 3), ("v_r", 3), ("a_r", 3), ("R_r", 9), ("Omega_r", 3),
                            ("Omega_r_dot", 3))


@kernel
def lissajous(t, amplitude_x, amplitude_y, frequency_x, frequency_y, phase_x, altitude, out):
    """``out = [p_r, v_r, a_r, R_r (row-major), Omega_r, Omega_r_dot]`` (24,) at time t (S7).

    ``p_r = [A_x sin(a_x t + delta_x), A_y sin(a_y t), z0]``.
    """
    sx, cx = math.sin(frequency_x * t + phase_x), math.cos(frequency_x * t + phase_x)
    sy, cy = math.sin(frequency_y * t), math.cos(frequency_y * t)
    for i in range(24):
        out[i] = 0.0
    out[0] = amplitude_x * sx
    out[1] = amplitude_y * sy
    out[2] = altitude
    out[3] = amplitude_x * frequency_x * cx
    out[4] = amplitude_y * frequency_y * cy
    out[6] = -amplitude_x * frequency_x * frequency_x * sx
    out[7] = -amplitude_y * frequency_y * frequency_y * sy
    out[9] = 1.0
    out[13] = 1.0
    out[17] = 1.0


def reference_arrays(ref: Lissajous) -> tuple[float, ...]:
    """The kernel's parameters in order."""
    return (ref.amplitude_x, ref.amplitude_y, ref.frequency_x, ref.frequency_y, ref.phase_x,
            ref.altitude)


def reference(ref: Lissajous, sample_time: float, *,
              name: str = "reference") -> ct.NonlinearIOSystem:
    """Source block (no inputs, no state) of the Lissajous reference (S7).

    Outputs: ``p_r, v_r, a_r`` [m, m/s, m/s^2], ``R_r`` (9), ``Omega_r``, ``Omega_r_dot``.
    """
    args = reference_arrays(ref)

    def output(t, x, u, params):
        y = np.empty(24)
        lissajous(float(t), *args, y)
        return y

    return ct.nlsys(None, output, name=name, dt=sample_time, inputs=[],
                    outputs=REFERENCE_OUTPUTS)
