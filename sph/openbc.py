"""Open boundaries of the near field: the shallow-water Riemann-invariant boundary state.

The founding talk (Kassiotis 2010, SPHERIC; DESIGN.md's table) chooses what an
SPH open boundary imposes from the Riemann invariants of the shallow-water
equations and the local Froude number. Conventions (the same as
``coupling.invariants``, stated there once; tests/coupling checks that these
numba helpers agree with it): at a side with outward normal s (-1 left, +1
right) the normal velocity is u_n = s u, c = sqrt(g h), and

    w_out = u_n + 2 c   leaves the domain through that side: taken from inside
    w_in  = u_n - 2 c   enters: set from the boundary data
    h = ((w_out - w_in) / 4)^2 / g,   u_n = (w_out + w_in) / 2.

Regime from the inside state: subcritical if |u| < c, inflow if u_n < 0.
Subcritical: one invariant from each side; supercritical outflow: both from
inside; supercritical inflow: both imposed.

Boundary kinds and their data (``params``, the same layout as the far field):

| kind | params | subcritical | supercritical inflow |
| --- | --- | --- | --- |
| OPEN | [h_still, u_still] | w_in of the still state | the still state |
| DISCHARGE | [q, level or NaN] | h from q and w_out (``depth_from_discharge``) | (level - z_b, q / h) when given |
| LEVEL | [level] | h = level - z_b, u_n = w_out - 2 sqrt(g h) | h imposed, u from inside |
| WAVE | ``waves1d.terms.Wave.parameters`` | w_in of still state + incident wave | the incident state |
| EXTERNAL | [w_in, h_ext, u_ext] (set by a coupler) | w_in as given | (h_ext, u_ext) |

``method`` IMPOSED is the talk's first attempt, kept for comparison: a
discharge or wave side imposes its velocity (q / h_data, or the incident wave's)
and extrapolates the depth from inside; a level or open side imposes its depth
(a hydrostatic pressure) and extrapolates the velocity; an external (coupled)
side imposes the outside velocity and extrapolates the depth.

The parameter vectors have the far field's layout (``waves1d.kernels.N_PARAMS``)
and a wave side's is built by the far field's ``waves1d.terms.Wave``, so that a
near-field wave side has the far field's solitary, sine and cnoidal waves and
its start-up ramp.
"""
import math

from numba import njit

# the shallow-water maths has one home, the far field's: the invariants, the regime, the
# depth of an imposed discharge (waves1d.riemann), the incident wave and the boundary state of
# the Riemann method (waves1d.kernels); this module adds the talk's imposed method only
from waves1d.kernels import (CNOIDAL, N_PARAMS, P_RAMP, SINE, SOLITARY, incident_wave,  # noqa: F401
                             ramp_factor, boundary_state as riemann_state)
from waves1d.layout import DISCHARGE, EXTERNAL, LEVEL, OPEN, WAVE
from waves1d.riemann import (REGIME_NAMES, SUBCRITICAL_INFLOW, SUBCRITICAL_OUTFLOW,  # noqa: F401
                             SUPERCRITICAL_INFLOW, SUPERCRITICAL_OUTFLOW, depth_from_discharge,
                             invariants, regime, state_from_invariants)

KIND_CODES = {"open": OPEN, "discharge": DISCHARGE, "level": LEVEL, "wave": WAVE,
              "external": EXTERNAL}
RIEMANN, IMPOSED = 0, 1
METHODS = {"riemann": RIEMANN, "imposed": IMPOSED}


@njit(cache=True)
def boundary_state(kind, method, side, h_i, u_i, zb_b, params, t, g):
    """(h_b, u_b, regime) imposed at an open side from the inside state (h_i, u_i) and its data.

    side = -1 (left) or +1 (right), the outward normal; u in the x direction.
    RIEMANN: the founding talk's table (module docstring), the far field's own
    ``waves1d.kernels.boundary_state``; IMPOSED: fixed velocity (discharge,
    wave) or fixed depth (level, open), the rest from inside.
    """
    if method != IMPOSED:
        return riemann_state(kind, side, h_i, u_i, zb_b, params, t, g)
    reg = regime(h_i, side * u_i, g)
    if kind == DISCHARGE:
        lev = params[1]
        hd = (lev - zb_b) if not math.isnan(lev) else h_i
        q = params[0] * ramp_factor(params[P_RAMP], t)
        return h_i, (q / hd if hd > 0.0 else 0.0), reg
    if kind == WAVE:
        eta_in, u_in = incident_wave(params, t, g)
        return h_i, u_in, reg
    if kind == LEVEL:
        return max(params[0] - zb_b, 0.0), u_i, reg
    if kind == EXTERNAL:
        return h_i, params[2], reg  # the outside velocity, the depth from inside
    return params[0], u_i, reg  # OPEN: the still depth
