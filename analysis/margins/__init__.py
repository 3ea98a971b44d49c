"""Loop margins at the plant input of every registered law, linearised at hover, and
their confirmation in simulation.

The loop state of a law (``analysis.linear``: the fast engine's central-difference
Jacobian, or ``ct.linearize`` of the python-control loop) holds the plant's wrench of the
last step ``w_held = F u_k-1`` (``blocks.plant``), which the laws read back as their
applied wrench ``w_applied``. The loop is broken at the plant input, in the six wrench
channels ``[F_x, F_y, F_z, tau_x, tau_y, tau_z]`` (force body = world at hover), at one of
two points (``BREAKS``):

* ``"effectiveness"``: the physical wrench only. The laws keep reading the wrench they
  commanded; the plant receives the loop input ``w_in``. Closed with ``w_in = K w_cmd``
  it is the plant whose true control effectiveness is ``K`` times the nominal one, the
  classic INDI robustness question, so its gain margin is the effectiveness ratio where
  the loop goes unstable. With the external-wrench input ``B_d`` (``d_ext``, the same
  body-wrench effect at hover) and the commanded wrench ``w_cmd = C_w x`` the broken
  loop is ``x+ = (A - B_d C_w) x + B_d w_in``.
* ``"actuator"``: the physical wrench and what the laws read of it (``w_held``), as a
  delay or a gain between the allocation and the rotors would act: its delay margin is
  what the command latency (``blocks.vehicle.Latency.command_samples``) is up against.
  ``B_a`` is ``B_d`` with the held external wrench's identity moved to ``w_held``.

``P(z)`` maps ``w_in`` to ``w_cmd``; the loop closes with ``w_in = w_cmd`` (positive
feedback), so the loop transfer in the usual negative-feedback sign is ``L = -P``, the
input sensitivity ``S = (I + L)^-1`` and ``T = I - S``. Per channel, the loop-at-a-time
``L_i`` has the five other channels closed. The margins come from its response on a
log grid up to Nyquist, which brackets every crossing; each gain crossover (``|L| = 1``)
and phase crossover (``Im L = 0``, ``Re L < 0``) is placed by Brent's method on the exact
response, and the phase crossover at Nyquist itself is added (a real ``L(-1) < 0`` is
where an inner loop leaves through ``z = -1``): the gain margin (the smallest factor above
1), the lower gain margin (the largest below 1), the phase margin, and the delay margin
``min_c PM_c / omega_c`` [s] and in samples of ``Ts``.
The disk margin at skew 0 is ``1 / max |S - 1/2|`` per channel, and for the MIMO loop
``ct.disk_margins`` when python-control has slycot, else the unstructured bound
``1 / max sigma_max(S - I/2)`` (a lower bound of the structured one, equal to it for a
diagonal loop).

python-control's ``disk_margins`` needs slycot for a MIMO loop (``ab13md``), its
``stability_margins`` does not; the channels' margins here use neither.

Simulation (fast engine, deterministic): the delay limit is the smallest command latency
in whole samples whose loop, started at the hover equilibrium moved by a small step,
grows (``deviation_growth``), searched from the linear prediction; the gain limit per
channel scales the physical wrench of that channel by a factor (emulated through the
external wrench, ``(K - 1) w_cmd`` each step, the force turned to the world frame with
the attitude of the step) and bisects on the factor (runs at the ends of a bracket
around the linear margin). The windy case holds the mean wind of a wind model with its
drag: the constant drag force and moment at hover enter as an external wrench, the drag
``-d v`` through the case.

Noise at the rotors: the stationary covariance of the linearised loop driven by the IMU's
white noise (``predicted_rotor_noise``: the H2 gain of every noise path to the command
times the sensor variance) against the sample std of the rotor commands of a noisy run
(``simulated_rotor_noise``).

Tracking under allocation errors (``tracking``): deterministic runs of the reference with
the plant's wrench ``(I + E) w_cmd``, per law bounded or diverged and what the error adds
to the tracking errors.

``summary`` computes every number as plain data; the section and ``data/margins.csv`` are
written by ``report.margins``, the command is ``indindo margins`` (``commands.margins``).
"""

from __future__ import annotations

from .loops import *  # noqa: F401,F403
from .loops import __all__ as _loops
from .checks import *  # noqa: F401,F403
from .checks import __all__ as _checks
from .maps import *  # noqa: F401,F403
from .maps import __all__ as _maps
from .tracking import *  # noqa: F401,F403
from .tracking import __all__ as _tracking
from .summary import *  # noqa: F401,F403
from .summary import __all__ as _summary

__all__ = [*_loops, *_checks, *_maps, *_tracking, *_summary]
