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
| WAVE | [kind, a, crest or period, h0, x_b, direction, c_p] | w_in of still state + incident wave | the incident state |
| EXTERNAL | [w_in, h_ext, u_ext] (set by a coupler) | w_in as given | (h_ext, u_ext) |

``method`` IMPOSED is the talk's first attempt, kept for comparison: a
discharge or wave side imposes its velocity (q / h_data, or the incident wave's)
and extrapolates the depth from inside; a level or open side imposes its depth
(a hydrostatic pressure) and extrapolates the velocity; an external (coupled)
side imposes the outside velocity and extrapolates the depth.

Every function is a small pure numba scalar helper that the tests call directly.
"""
import math

from numba import njit

OPEN, DISCHARGE, LEVEL, WAVE, EXTERNAL = 1, 2, 3, 4, 5
KIND_CODES = {"open": OPEN, "discharge": DISCHARGE, "level": LEVEL, "wave": WAVE,
              "external": EXTERNAL}
RIEMANN, IMPOSED = 0, 1
METHODS = {"riemann": RIEMANN, "imposed": IMPOSED}
SOLITARY, SINE = 0, 1
N_PARAMS = 8

SUBCRITICAL_INFLOW, SUBCRITICAL_OUTFLOW, SUPERCRITICAL_INFLOW, SUPERCRITICAL_OUTFLOW = 0, 1, 2, 3
REGIME_NAMES = ("subcritical inflow", "subcritical outflow", "supercritical inflow",
                "supercritical outflow")


@njit(cache=True)
def invariants(h, u_n, g):
    """(w_out, w_in) = (u_n + 2 sqrt(g h), u_n - 2 sqrt(g h)), u_n the outward normal velocity."""
    c = math.sqrt(g * max(h, 0.0))
    return u_n + 2.0 * c, u_n - 2.0 * c


@njit(cache=True)
def state_from_invariants(w_out, w_in, g):
    """(h, u_n) from the outward-frame pair; w_out <= w_in is a dry state."""
    c = 0.25 * (w_out - w_in)
    if c <= 0.0:
        return 0.0, 0.5 * (w_out + w_in)
    return c * c / g, 0.5 * (w_out + w_in)


@njit(cache=True)
def regime(h, u_n, g):
    """Regime code from the inside state (depth h, outward normal velocity u_n)."""
    c = math.sqrt(g * max(h, 0.0))
    if abs(u_n) < c:
        return SUBCRITICAL_OUTFLOW if u_n > 0.0 else SUBCRITICAL_INFLOW
    return SUPERCRITICAL_OUTFLOW if u_n > 0.0 else SUPERCRITICAL_INFLOW


@njit(cache=True)
def depth_from_discharge(q_n, w_out, g):
    """Depth h with q_n / h + 2 sqrt(g h) = w_out (imposed outward discharge q_n, outgoing invariant).

    Inflow (q_n <= 0): the left side increases with h, one root. Outflow: the
    subcritical root (above the critical depth (q_n^2/g)^(1/3)), or the
    critical depth where w_out is too small for any root. Newton on sqrt(h).
    """
    if q_n > 0.0:
        h_c = (q_n * q_n / g) ** (1.0 / 3.0)
        f_c = q_n / h_c + 2.0 * math.sqrt(g * h_c)
        if w_out <= f_c:
            return h_c
        s = max(math.sqrt(h_c) * 1.5, w_out / (2.0 * math.sqrt(g)))
    else:
        if w_out <= 0.0 and q_n == 0.0:
            return 0.0
        s = max(w_out / (2.0 * math.sqrt(g)), 1e-3)
    for _ in range(60):
        f = q_n / (s * s) + 2.0 * math.sqrt(g) * s - w_out
        df = -2.0 * q_n / (s * s * s) + 2.0 * math.sqrt(g)
        s_new = s - f / df
        if s_new <= 0.0:
            s_new = 0.5 * s
        if abs(s_new - s) <= 1e-15 * s:
            s = s_new
            break
        s = s_new
    return s * s


@njit(cache=True)
def incident_wave(params, t, g):
    """(eta, u) of the incident wave at the boundary at time t (see the far field's same formula).

    Solitary: eta = a sech^2(k (direction (x_b - x_crest) - c t)), c = sqrt(g (h0 + a)),
    k = sqrt(3 a / (4 h0^2 (h0 + a))), u = direction c eta / (h0 + eta) (Rayleigh 1876).
    Sine: eta = a sin(2 pi t / T), u = direction 2 (sqrt(g (h0 + eta)) - sqrt(g h0))
    (shallow-water simple wave), or direction c_p eta / h0 when params[6] = c_p > 0.
    """
    kind = int(params[0])
    a = params[1]
    h0 = params[3]
    direction = params[5]
    if kind == SOLITARY:
        c = math.sqrt(g * (h0 + a))
        k = math.sqrt(3.0 * a / (4.0 * h0 * h0 * (h0 + a)))
        arg = k * (direction * (params[4] - params[2]) - c * t)
        if abs(arg) > 300.0:
            return 0.0, 0.0
        sech = 1.0 / math.cosh(arg)
        eta = a * sech * sech
        return eta, direction * c * eta / (h0 + eta)
    eta = a * math.sin(2.0 * math.pi * t / params[2])
    if params[6] > 0.0:
        return eta, direction * params[6] * eta / h0
    return eta, direction * 2.0 * (math.sqrt(g * max(h0 + eta, 0.0)) - math.sqrt(g * h0))


@njit(cache=True)
def boundary_state(kind, method, side, h_i, u_i, zb_b, params, t, g):
    """(h_b, u_b, regime) imposed at an open side from the inside state (h_i, u_i) and its data.

    side = -1 (left) or +1 (right), the outward normal; u in the x direction.
    RIEMANN: the founding talk's table (module docstring); IMPOSED: fixed
    velocity (discharge, wave) or fixed depth (level, open), the rest from inside.
    """
    un_i = side * u_i
    w_out, _ = invariants(h_i, un_i, g)
    reg = regime(h_i, un_i, g)
    if method == IMPOSED:
        if kind == DISCHARGE:
            lev = params[1]
            hd = (lev - zb_b) if not math.isnan(lev) else h_i
            return h_i, (params[0] / hd if hd > 0.0 else 0.0), reg
        if kind == WAVE:
            eta_in, u_in = incident_wave(params, t, g)
            return h_i, u_in, reg
        if kind == LEVEL:
            return max(params[0] - zb_b, 0.0), u_i, reg
        if kind == EXTERNAL:
            return h_i, params[2], reg  # the outside velocity, the depth from inside
        return params[0], u_i, reg  # OPEN: the still depth
    if reg == SUPERCRITICAL_OUTFLOW:
        return h_i, u_i, reg
    if kind == EXTERNAL:
        if reg == SUPERCRITICAL_INFLOW:
            return params[1], params[2], reg
        hb, unb = state_from_invariants(w_out, params[0], g)
        return hb, side * unb, reg
    if kind == OPEN:
        if reg == SUPERCRITICAL_INFLOW:
            return params[0], params[1], reg
        _, w_in = invariants(params[0], side * params[1], g)
        hb, unb = state_from_invariants(w_out, w_in, g)
        return hb, side * unb, reg
    if kind == DISCHARGE:
        q_n = side * params[0]
        lev = params[1]
        if q_n < 0.0 and not math.isnan(lev):
            # supercritical inflow data are imposed whole unless the inside is deeper than
            # their conjugate depth (Belanger): the jump then sits on a drowned inlet
            hd = max(lev - zb_b, 0.0)
            if hd > 0.0:
                ud = params[0] / hd
                fr2 = ud * ud / (g * hd)
                conjugate = 0.5 * hd * (math.sqrt(1.0 + 8.0 * fr2) - 1.0)
                drowned = reg <= SUBCRITICAL_OUTFLOW and h_i > conjugate
                if fr2 > 1.0 and not drowned:
                    return hd, ud, SUPERCRITICAL_INFLOW
        if reg == SUPERCRITICAL_INFLOW and not math.isnan(lev):
            hb = max(lev - zb_b, 0.0)
            return hb, (params[0] / hb if hb > 0.0 else 0.0), reg
        hb = depth_from_discharge(q_n, w_out, g)
        return hb, (params[0] / hb if hb > 0.0 else 0.0), reg
    if kind == LEVEL:
        hb = max(params[0] - zb_b, 0.0)
        if reg == SUPERCRITICAL_INFLOW:
            return hb, u_i, reg
        return hb, side * (w_out - 2.0 * math.sqrt(g * hb)), reg
    # WAVE
    eta_in, u_in = incident_wave(params, t, g)
    h_in = max(params[3] + eta_in, 0.0)
    if reg == SUPERCRITICAL_INFLOW:
        return h_in, u_in, reg
    _, w_in = invariants(h_in, side * u_in, g)
    hb, unb = state_from_invariants(w_out, w_in, g)
    return hb, side * unb, reg
