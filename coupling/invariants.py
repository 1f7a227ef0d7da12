"""Riemann invariants of the shallow-water equations: the one statement of the sign conventions.

For the 1D shallow-water equations with depth h, depth-mean velocity u
(positive towards +x) and wave speed c = sqrt(g h), the Riemann invariants

    R+ = u + 2 c   constant along dx/dt = u + c   (carried towards +x in subcritical flow)
    R- = u - 2 c   constant along dx/dt = u - c   (carried towards -x in subcritical flow)

and back

    h = (R+ - R-)^2 / (16 g),    u = (R+ + R-) / 2.

At a boundary with outward unit normal s (s = +1 on a right-hand side, -1 on
a left-hand side) the normal velocity is u_n = s u, and the two invariants
written in the outward frame are

    w_out = u_n + 2 c   (the one leaving the domain through that side: known from inside)
    w_in  = u_n - 2 c   (the one entering: set from the outside data)

so that on a right side (w_out, w_in) = (R+, R-) and on a left side
(w_out, w_in) = (-R-, -R+). The regime at the boundary follows the founding
talk's table (DESIGN.md): subcritical if |u| < c, inflow if u_n < 0.

At the coupling interface the far field lies on one side and the near field
on the other; each model builds its boundary state from the same pair
(R+, R-): the invariant that travels from the far field into the near field
is taken from the far field, the one that travels back from the near field
(measured on a column about one kernel support inside its fluid).

``waves1d.riemann`` (far-field kernels) and the near field's open boundaries
implement the same formulas as numba helpers inside their own packages (the
package graph forbids them importing each other or this module); the tests in
tests/coupling check that all of them agree with these definitions.
"""
import math

SUBCRITICAL_INFLOW, SUBCRITICAL_OUTFLOW, SUPERCRITICAL_INFLOW, SUPERCRITICAL_OUTFLOW = 0, 1, 2, 3
REGIMES = ("subcritical inflow", "subcritical outflow", "supercritical inflow",
           "supercritical outflow")


def riemann_invariants(h, u, g):
    """(R+, R-) = (u + 2 sqrt(g h), u - 2 sqrt(g h)) of the state (h, u)."""
    c = math.sqrt(g * max(h, 0.0))
    return u + 2.0 * c, u - 2.0 * c


def state_from_invariants(r_plus, r_minus, g):
    """(h, u) = ((R+ - R-)^2 / (16 g), (R+ + R-) / 2); R+ <= R- is a dry state (h = 0)."""
    d = r_plus - r_minus
    h = d * d / (16.0 * g) if d > 0.0 else 0.0
    return h, 0.5 * (r_plus + r_minus)


def outward(r_plus, r_minus, side):
    """(w_out, w_in) in the frame of a boundary with outward normal side (+1 right, -1 left)."""
    if side > 0:
        return r_plus, r_minus
    return -r_minus, -r_plus


def from_outward(w_out, w_in, side):
    """Inverse of ``outward``: (R+, R-) from the outward-frame pair."""
    if side > 0:
        return w_out, w_in
    return -w_in, -w_out


def regime(h, u, g, side):
    """Regime code at a boundary with outward normal ``side`` for the inside state (h, u)."""
    c = math.sqrt(g * max(h, 0.0))
    u_n = side * u
    if abs(u_n) < c:
        return SUBCRITICAL_OUTFLOW if u_n > 0.0 else SUBCRITICAL_INFLOW
    return SUPERCRITICAL_OUTFLOW if u_n > 0.0 else SUPERCRITICAL_INFLOW


def froude(h, u, g):
    """|u| / sqrt(g h) (infinite for a dry state with motion, 0 at rest)."""
    c = math.sqrt(g * max(h, 0.0))
    if c == 0.0:
        return math.inf if u != 0.0 else 0.0
    return abs(u) / c
