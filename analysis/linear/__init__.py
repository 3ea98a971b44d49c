"""Closed-loop linearisation about hover, mismatch stability map, disturbance responses.

The python-control loop of every registered law (``diagrams.loops.make_loop``) is
linearised with ``ct.linearize`` about hover with the reference held at a point
(Lissajous amplitudes 0). The equilibrium (``hover_equilibrium``) starts from the true
hover wrench ``m g e3`` held by the plant and each controller block at its own initial
state rule (``Part.init``) for a vehicle at rest; Newton steps on the loop state then
move the observers to their fixed point ``d_hat = (m_n - m) g e3`` under a mismatch (and
plain NDI, which has no observer, off the reference point); one update step leaves it
unchanged to rounding.

Discrete eigenvalues ``z`` map to continuous equivalents ``s = ln(z)/Ts``. Modes with
``|z| ~ 0`` have no such equivalent and are counted apart: the six directions off SO(3)
that the projection of S3 removes in one step, the held wind and external wrench, and
states that copy another one step late (the INDI differentiator's memory of the filtered
gyro, the held wrench, the observers' previous velocity, rate and attitude).

The stability map (spectral radius of the linearised step over mass and inertia
variation, the paper's pair) uses the Jacobian of the fast engine's step
(``diagrams.fast.fast_step``, central differences), which agrees with ``ct.linearize``
of the python-control loop (``mode_difference``: repeated poles compared as clusters).
A stability boundary is searched from the nominal down to a true mass or inertia of 1e-4
of the nominal, every variation where one can lie, the map's range included
(``stability_boundary``: a scan, then bisection); boundaries are checked by time
simulation (``fast.simulate_from``) on either side.

``summary`` computes every number as plain data; every sentence of the section with a
number or a verdict is computed from it (``report.linear``), the figures are
``report.linear_figures``, the command is ``indindo linear [--json FILE] [--out DIR]``
(``commands.linear``, with its progress on stderr).

Rooms: ``hover`` (the operating point and the linear models), ``modes`` (eigen-structure,
the outer loop's roots), ``stability`` (the map and its boundaries), ``responses``
(deterministic runs, disturbance responses), ``summary``.
"""

from __future__ import annotations

from .hover import *  # noqa: F401,F403
from .hover import __all__ as _hover
from .modes import *  # noqa: F401,F403
from .modes import __all__ as _modes
from .responses import *  # noqa: F401,F403
from .responses import __all__ as _responses
from .stability import *  # noqa: F401,F403
from .stability import __all__ as _stability
from .summary import *  # noqa: F401,F403
from .summary import __all__ as _summary

__all__ = [*_hover, *_modes, *_responses, *_stability, *_summary]
