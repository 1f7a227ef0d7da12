"""Pointwise numerics of the shallow-water equations: fluxes, limiters, invariants.

Saint-Venant equations in conservative form, q = (h, hu):

    d_t h  + d_x (hu)                 = 0
    d_t hu + d_x (hu^2 + g h^2 / 2)   = -g h d_x z_b  (- friction)

Every function here is a small inline numba scalar helper: the loops in
``kernels.py`` call them and the unit tests call them directly.

Fluxes (codes passed to the kernels as plain ints, never as module flags):

=====  ================  =====================================================
code   name              reference
=====  ================  =====================================================
0      ``hll``           Harten, Lax & van Leer (1983), wave speeds of Davis
                         (1988) with the dry-bed speeds u -/+ 2c of Toro
                         (2001, Shock-capturing methods for free-surface
                         shallow flows, ch. 10)
1      ``central-upwind`` Kurganov & Petrova (2007), Commun. Math. Sci. 5,
                         doi:10.4310/CMS.2007.v5.n1.a6: the same formula with
                         the one-sided speeds clamped through zero, which is
                         algebraically HLL; kept as a name
2      ``rusanov``       local Lax-Friedrichs, one speed max(|u|+c) both ways
=====  ================  =====================================================

In one dimension without passive scalars HLLC reduces to HLL (the contact
wave carries nothing), so ``hllc`` is accepted as a name for code 0.

Limiters (MUSCL slopes from the two one-sided differences a, b):

=====  ============  ============================================
code   name          slope
=====  ============  ============================================
0      ``minmod``    minmod(a, b)
1      ``vanleer``   (a b + |a b|) / (a + b)       (van Leer 1974)
2      ``mc``        minmod(2a, 2b, (a + b)/2)    (van Leer 1977)
3      ``superbee``  Roe (1985)
=====  ============  ============================================

Every one of them keeps a face value between the neighbouring cell averages,
so a reconstructed depth is never negative. A negative code gives zero slopes
(the first-order Godunov scheme).
"""
import math

from numba import njit

FLUXES = {"hll": 0, "hllc": 0, "central-upwind": 1, "rusanov": 2}
LIMITERS = {"minmod": 0, "vanleer": 1, "mc": 2, "superbee": 3}


@njit(cache=True, inline="always")
def limited_slope(a, b, limiter):
    """Limited slope (per cell) from the backward difference a and forward difference b.

    Written without branches on the data (selects only) so that the loops that
    call it vectorise.
    """
    if limiter < 0:
        return 0.0  # first order (piecewise-constant reconstruction)
    sgn = 0.5 * (math.copysign(1.0, a) + math.copysign(1.0, b))
    aa = abs(a)
    bb = abs(b)
    lo = aa if aa < bb else bb
    if limiter == 0:
        return sgn * lo
    if limiter == 1:
        s = aa + bb
        return sgn * (2.0 * aa * bb / (s if s > 0.0 else 1.0))
    if limiter == 2:
        m = 2.0 * lo
        c = 0.5 * (aa + bb)
        return sgn * (m if m < c else c)
    # superbee: max(min(2|a|, |b|), min(|a|, 2|b|))
    m1 = 2.0 * aa if 2.0 * aa < bb else bb
    m2 = aa if aa < 2.0 * bb else 2.0 * bb
    return sgn * (m1 if m1 > m2 else m2)


@njit(cache=True, inline="always")
def physical_flux(h, u, g):
    """Exact flux F(q) = (hu, hu^2 + g h^2/2) of the state (h, u)."""
    hu = h * u
    return hu, hu * u + 0.5 * g * h * h


@njit(cache=True, inline="always")
def wave_speeds(h_l, u_l, h_r, u_r, g):
    """Davis (1988) bounds s_l <= s_r of the Riemann fan, dry sides after Toro (2001).

    A dry side (h = 0) contributes no speed of its own; the wet side's
    rarefaction into the dry bed travels at u -/+ 2c.
    """
    c_l = math.sqrt(g * h_l)
    c_r = math.sqrt(g * h_r)
    wet_l = h_l > 0.0
    wet_r = h_r > 0.0
    a = u_l - c_l if wet_l else u_r - 2.0 * c_r
    b = u_r - c_r if wet_r else u_l - c_l
    c = u_l + c_l if wet_l else u_r + c_r
    d = u_r + c_r if wet_r else u_l + 2.0 * c_l
    return (a if a < b else b), (c if c > d else d)


@njit(cache=True, inline="always")
def numerical_flux(h_l, u_l, h_r, u_r, g, flux):
    """Numerical flux through a face between the left state (h_l, u_l) and the right (h_r, u_r).

    Returns (F_h, F_hu, s_max) where s_max = max |wave speed| bounds the time step.
    HLL is evaluated in the form of Kurganov & Petrova's central-upwind flux,
    with the one-sided speeds clamped through zero, s_l <= 0 <= s_r: for
    s_l >= 0 it returns F(q_l), for s_r <= 0 F(q_r), in between the HLL
    average, so the two names give the same flux. Two dry sides give zero.
    Branch-free (selects only) so that the face loop vectorises.
    """
    s_l, s_r = wave_speeds(h_l, u_l, h_r, u_r, g)
    if flux == 2:
        s_r = s_r if s_r > -s_l else -s_l
        s_l = -s_r
    s_l = s_l if s_l < 0.0 else 0.0
    s_r = s_r if s_r > 0.0 else 0.0
    fh_l, fq_l = physical_flux(h_l, u_l, g)
    fh_r, fq_r = physical_flux(h_r, u_r, g)
    d = s_r - s_l
    inv = 1.0 / (d if d > 0.0 else 1.0)
    ss = s_l * s_r
    fh = (s_r * fh_l - s_l * fh_r + ss * (h_r - h_l)) * inv
    fq = (s_r * fq_l - s_l * fq_r + ss * (fh_r - fh_l)) * inv
    return fh, fq, (s_r if s_r > -s_l else -s_l)


# ----------------------------------------------------------------------------
# Riemann invariants of the shallow-water equations, written for a boundary
# with outward unit normal s (s = -1 on the left side, +1 on the right side)
# and normal velocity u_n = s u:
#
#   w_out = u_n + 2 c   carried outward along dx/dt = s (u_n + c): known from inside
#   w_in  = u_n - 2 c   carried inward  along dx/dt = s (u_n - c): set from outside
#
# and back:  c = (w_out - w_in) / 4,  h = c^2 / g,  u_n = (w_out + w_in) / 2.
# The regime is decided by the inside Froude number |u|/c and the sign of u_n
# (u_n > 0: outflow). See the table of DESIGN.md (founding talk, Kassiotis 2010).
# ----------------------------------------------------------------------------

SUBCRITICAL_INFLOW = 0
SUBCRITICAL_OUTFLOW = 1
SUPERCRITICAL_INFLOW = 2
SUPERCRITICAL_OUTFLOW = 3
REGIME_NAMES = ("subcritical inflow", "subcritical outflow",
                "supercritical inflow", "supercritical outflow")


@njit(cache=True, inline="always")
def invariants(h, u_n, g):
    """(w_out, w_in) = (u_n + 2 sqrt(g h), u_n - 2 sqrt(g h))."""
    c = math.sqrt(g * max(h, 0.0))
    return u_n + 2.0 * c, u_n - 2.0 * c


@njit(cache=True, inline="always")
def state_from_invariants(w_out, w_in, g):
    """(h, u_n) from the pair of invariants; a pair with w_out <= w_in is a dry state."""
    c = 0.25 * (w_out - w_in)
    if c <= 0.0:
        return 0.0, 0.5 * (w_out + w_in)
    return c * c / g, 0.5 * (w_out + w_in)


@njit(cache=True, inline="always")
def regime(h, u_n, g):
    """Regime code of a boundary from the inside state (depth h, outward normal velocity u_n)."""
    c = math.sqrt(g * max(h, 0.0))
    if abs(u_n) < c:
        return SUBCRITICAL_OUTFLOW if u_n > 0.0 else SUBCRITICAL_INFLOW
    return SUPERCRITICAL_OUTFLOW if u_n > 0.0 else SUPERCRITICAL_INFLOW


@njit(cache=True)
def depth_from_discharge(q_n, w_out, g):
    """Depth h with q_n / h + 2 sqrt(g h) = w_out (imposed discharge, outgoing invariant).

    q_n is the outward normal unit discharge. For inflow (q_n <= 0) the left side
    is increasing in h and the root is unique. For outflow it has its minimum at
    the critical depth (q_n^2/g)^(1/3); the subcritical root (h above critical)
    is returned, or the critical depth where w_out is too small for any root.
    Newton iterations on sqrt(h), started from the side the root lies on.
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
    # f(s) = q_n / s^2 + 2 sqrt(g) s - w_out, s = sqrt(h)
    for _ in range(60):
        f = q_n / (s * s) + 2.0 * math.sqrt(g) * s - w_out
        df = -2.0 * q_n / (s * s * s) + 2.0 * math.sqrt(g)
        ds = f / df
        s_new = s - ds
        if s_new <= 0.0:
            s_new = 0.5 * s
        if abs(s_new - s) <= 1e-15 * s:
            s = s_new
            break
        s = s_new
    return s * s
