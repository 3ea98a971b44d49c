"""The platform: the tilted-rotor hexarotor's mass, inertia and rotors (paper Table I,
MODEL.md S2).

Every block and option that reads the platform imports it from here (the rotor geometry
of ``blocks.allocation``, the rotor limits of ``blocks.vehicle``);
``blocks.parameters`` gathers it with the other parameters into a ``Settings``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .validators import Vec3, finite, integer, nonnegative, positive

__all__ = ["Platform"]


@dataclass(frozen=True)
class Platform:
    """Tilted-rotor hexarotor (paper Table I, MODEL.md S2)."""

    mass: float = 0.935                          # m_n [kg]
    inertia: Vec3 = (1.49e-3, 1.71e-3, 2.77e-3)  # diag(J_n) [kg m^2]
    n_rotors: int = 6                            # N
    arm_length: float = 0.155                    # l [m]
    thrust_coefficient: float = 6.7e-5           # c_f [N / (rad/s)^2]
    torque_coefficient: float = 1.0e-6           # c_t [N m / (rad/s)^2]
    radial_tilt_deg: float = 26.0                # alpha, alternating sign per rotor
    tangential_tilt_deg: float = 14.0            # beta
    gravity: float = 9.81                        # g [m/s^2] (S1)

    def __post_init__(self):
        w = "Platform"
        positive(w, "mass", self.mass)
        positive(w, "inertia", self.inertia, (3,))
        integer(w, "n_rotors", self.n_rotors, 1)
        positive(w, "arm_length", self.arm_length)
        positive(w, "thrust_coefficient", self.thrust_coefficient)
        nonnegative(w, "torque_coefficient", self.torque_coefficient)
        finite(w, "radial_tilt_deg", self.radial_tilt_deg)
        finite(w, "tangential_tilt_deg", self.tangential_tilt_deg)
        positive(w, "gravity", self.gravity)

    @property
    def inertia_matrix(self) -> np.ndarray:
        """J_n as a (3, 3) array [kg m^2]."""
        return np.diag(np.asarray(self.inertia, dtype=float))

    @property
    def hover_wrench(self) -> np.ndarray:
        """w_hover = [0, 0, m_n g, 0, 0, 0] (S10)."""
        return np.array([0.0, 0.0, self.mass * self.gravity, 0.0, 0.0, 0.0])
