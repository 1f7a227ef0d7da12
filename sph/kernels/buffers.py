"""The open sides' work between steps: measuring lines, conversions, creations and deletions, the buffers' state.

See ``sph.kernels`` for the equations and the layout.
"""
import math

import numpy as np
from numba import njit

from ..layout import FLUID, BUFFER, FREE, X, Z, U, W, RHO, U1, W1, RHO1, ADX, ADZ, DD, P, PR, IRHO
from .pointwise import tait_density
from .sampling import _sample_line, column_pressure_surface, volume_line


# ---------------------------------------------------------------- open boundaries: between steps
ROOM_MIN = 0.75  # open_convert creates a particle only where none lies within 0.75 dx (a lattice's nearest: 1 dx)


@njit(cache=True)
def _add_if_room(xn, zn, s, S, kind, near, n_near, add_x, add_z, add_side, a0, n_add, room2, acc, d2):
    """List a new particle of side s at (xn, zn) and take its volume d2 from ``acc[s]``, unless a
    FLUID or BUFFER particle of ``near[:n_near]`` or one listed since ``a0`` lies within
    sqrt(room2) of it (``open_convert``). Returns the new count of listed particles."""
    for t in range(n_near):
        a = near[t]
        if kind[a] != FLUID and kind[a] != BUFFER:  # freed in this call
            continue
        ex = S[X, a] - xn
        ez = S[Z, a] - zn
        if ex * ex + ez * ez < room2:
            return n_add
    for j in range(a0, n_add):
        ex = add_x[j] - xn
        ez = add_z[j] - zn
        if ex * ex + ez * ez < room2:
            return n_add
    add_x[n_add] = xn
    add_z[n_add] = zn
    add_side[n_add] = s
    acc[s] -= d2
    return n_add + 1


@njit(cache=True)
def open_convert(S, kind, pid, n_used, free, sides, account, counts, adds, band, room=ROOM_MIN, u_b=None):
    """Conversions, deletions and creations of the open sides (``buffers.OpenSides.update`` steps 3-5).

    ``free`` = (free_ids, n_free), ``sides`` = (is_open, x_b, mid, wb, dx, layers, zb_b, h_b),
    ``account`` = (acc, acc_clip), ``counts`` = (n_in, n_out), ``adds`` = (add_x, add_z,
    add_side), ``band`` = (band_lo, band_hi); the arrays among them are updated.

    For each open side s (0 left, 1 right; outward normal sgn = -1, +1; d = sgn (x - x_b)
    the distance outside): FLUID with d > 0 becomes BUFFER (``n_out``); BUFFER of the
    side (left of ``mid``: left) with d <= 0 becomes FLUID (``n_in``); BUFFER beyond
    d > wb is freed (its volume back into ``acc``). Then, in bins of dx from the
    boundary, a top particle above z_b + h_b + band_hi dx is freed, one below
    z_b + h_b - band_lo dx gets a new particle dx above it (``model`` passes 1/2 and 3/2); and while the outermost buffer column has moved
    a whole dx in, a column is seeded behind it from the bed up holding the
    accumulated flux (whole particles, at most ceil(h_b/dx) + 1). The account is
    bounded by one column (|acc| <= h_b dx + dx^2); what the bound writes off is
    added to ``acc_clip[s]`` (m^2, positive: booked inflow the particles did not
    carry) so the ledger can show it. Freed slots are
    marked FREE and their numbers pushed on ``free_ids``; new particles are only
    listed (``add_x``, ``add_z``, ``add_side``) for the caller to create.

    While the side flows in (``u_b`` given, -sgn u_b > 0), a particle is only
    created where there is room for it: none of the fluid or buffer particles
    near the boundary (nor one created before it in this call) lies within
    ``room`` dx of it; otherwise it is skipped and its volume stays in the
    account (seeded later, in a column with room). ``u_b`` None: the check on
    both ways. While the side flows out the buffer's particles leave through
    its outer edge, and the check held the buffer's column below h_b: a pulse
    leaving through an ``open`` side (dx = 2 cm) reflected -0.104 with it
    (room 0.6 dx: -0.105) against +0.089 without (the goal: within 0.1). Without the
    check a bin whose top particle lies low while the next bin's particles,
    displaced by half a dx, fill the space above it got a particle on top of
    them: on Hansen & Svendsen (dx = 1 cm, 12 s) 20 of 34 top-rule creations
    landed within 0.7 dx of a particle (14 within 0.5 dx, the closest 0.07 dx),
    and a crest's inflow stacked nine of them 0.5 dx from a displaced column.
    Such a particle starts with the buffer's hydrostatic density, so the
    continuity density never shows the packing: a blob 20 % denser than the
    lattice (kernel number density 1.2) drifted into the fluid and the region
    kept that water below a kernel-sum surface that did not show it.
    Returns (n_free, n_removed, n_add).
    """
    free_ids, n_free = free
    is_open, x_b, mid, wb, dx, layers, zb_b, h_b = sides
    acc, acc_clip = account
    n_in, n_out = counts
    add_x, add_z, add_side = adds
    band_lo, band_hi = band
    d2 = dx * dx
    room2 = (room * dx) ** 2
    n_rm = 0
    n_add = 0
    top_k = np.empty(layers, dtype=np.int64)
    top_z = np.empty(layers)
    near = np.empty(n_used, dtype=np.int64)  # fluid and buffer within a dx (plus room) of the buffer
    for s in range(2):
        if not is_open[s]:
            continue
        sgn = -1.0 if s == 0 else 1.0
        xb = x_b[s]
        dmax = -math.inf
        n_near = 0
        add0 = n_add
        # the room check only while the side flows in (u_b inward): see the docstring
        room2_s = room2 if u_b is None or -sgn * u_b[s] > 0.0 else 0.0
        for b in range(layers):
            top_k[b] = -1
            top_z[b] = -math.inf
        for a in range(n_used):
            ka = kind[a]
            if ka != FLUID and ka != BUFFER:
                continue
            xa = S[X, a]
            d = sgn * (xa - xb)
            if d > -(1.0 + room) * dx:
                near[n_near] = a
                n_near += 1
            if ka == FLUID:
                if d > 0.0:
                    kind[a] = BUFFER
                    n_out[s] += 1
                    ka = BUFFER
                else:
                    continue
            mine = (xa < mid) if s == 0 else (xa >= mid)
            if not mine:
                continue
            if d <= 0.0:
                kind[a] = FLUID
                n_in[s] += 1
                continue
            if d > wb:
                free_ids[n_free] = pid[a]
                n_free += 1
                kind[a] = FREE
                pid[a] = -1
                n_rm += 1
                acc[s] += d2
                continue
            if d > dmax:
                dmax = d
            b = int(math.floor(d / dx))
            if b < 0:
                b = 0
            if b > layers - 1:
                b = layers - 1
            if S[Z, a] > top_z[b]:
                top_z[b] = S[Z, a]
                top_k[b] = a
        eta_b = zb_b[s] + h_b[s]
        for b in range(layers):
            k = top_k[b]
            if k < 0:
                continue
            if top_z[b] > eta_b + band_hi * dx:
                free_ids[n_free] = pid[k]
                n_free += 1
                kind[k] = FREE
                pid[k] = -1
                n_rm += 1
                acc[s] += d2
            elif top_z[b] < eta_b - band_lo * dx and n_add < add_x.shape[0]:
                n_add = _add_if_room(S[X, k], top_z[b] + dx, s, S, kind, near, n_near, add_x, add_z,
                                     add_side, add0, n_add, room2_s, acc, d2)
        if dmax == -math.inf:
            dmax = -0.5 * dx
        hb = h_b[s]
        nmax = int(math.ceil(hb / dx)) + 1
        while dmax + 1.5 * dx <= wb + 1e-6 * dx:
            dmax += dx
            nc = int(math.floor(acc[s] / d2 + 0.5))
            nc = min(max(nc, 0), nmax, add_x.shape[0] - n_add)
            for j in range(nc):
                n_add = _add_if_room(xb + sgn * dmax, zb_b[s] + (j + 0.5) * dx, s, S, kind, near, n_near,
                                     add_x, add_z, add_side, add0, n_add, room2_s, acc, d2)
        lim = hb * dx + d2
        clipped = min(max(acc[s], -lim), lim)
        acc_clip[s] += acc[s] - clipped
        acc[s] = clipped
    return n_free, n_rm, n_add


W_SURFACE_MAX, U_SPREAD_MAX, ACCEL_MAX = 0.3, 0.15, 0.5


@njit(cache=True)
def bounded_profile(u_x, u_xx, gam, h, g):
    """(u_x, u_xx, Gamma) clipped to |h u_x| <= 0.3 c, |h^2 u_xx / 2| <= 0.15 c, |h Gamma| <= g / 2.

    c = sqrt(g h); h <= 0 gives a depth-uniform, hydrostatic profile (zeros).
    See ``open_set_buffers``.
    """
    if h <= 0.0:
        return 0.0, 0.0, 0.0
    c = math.sqrt(g * h)
    lim = W_SURFACE_MAX * c / h
    u_x = min(max(u_x, -lim), lim)
    lim = 2.0 * U_SPREAD_MAX * c / (h * h)
    u_xx = min(max(u_xx, -lim), lim)
    lim = ACCEL_MAX * g / h
    gam = min(max(gam, -lim), lim)
    return u_x, u_xx, gam


@njit(cache=True)
def open_set_buffers(S, kind, n_used, is_open, mid, eta_p, u_b, rho0, g, b_eos, zb_b, h_b, prof):
    """Every BUFFER particle (left of ``mid``: the left side's) gets the boundary kinematics and pressure.

    Depth-uniform (``prof[s]`` = 0): u = u_b, w = 0, the hydrostatic p = rho0 g
    (eta_p - z). Either way a buffer particle is advected by the depth mean u_b
    (its U1 row): the bins of ``open_convert`` assume vertical columns, and a
    column sheared by u(z) put a created particle on top of one that had
    crossed into the next bin by 2e-7 m (a density of 1850 kg/m^3 next step). With the vertical profile of a dispersive (Serre-Green-Naghdi)
    far field, ``prof[s]`` = (u_x, u_xx, Gamma) at the boundary, zeta = z - z_b
    in [0, h_b] (flat-bed forms; Serre 1953, Green & Naghdi 1976):
    u = u_b + (h_b^2 / 6 - zeta^2 / 2) u_xx (depth mean u_b), w = -zeta u_x,
    p = rho0 g (eta_p - z) + rho0 (h_b^2 - zeta^2) / 2 Gamma with
    Gamma = u_x^2 - u_xt - u u_xx (minus the vertical acceleration over zeta).
    p clipped at 0; rho from the inverse Tait EOS; the lagged terms are zeroed.

    The profile is bounded (``bounded_profile``) by what a wave short of
    breaking can carry: the surface's vertical velocity |h u_x| <= 0.3 c, the
    spread of u over the depth |h^2 u_xx / 2| <= 0.15 c (c = sqrt(g h_b)), the
    vertical acceleration at the surface |h Gamma| <= g / 2 (a limiting crest's,
    Longuet-Higgins 1963): a safeguard against a far-field bore front, whose
    derivatives no weakly dispersive profile describes. A Serre solitary wave
    up to a/h = 0.4 stays inside the bounds (0.12 c, 0.086 c, 0.24 g).
    """
    bp = np.zeros((2, 3))  # the bounded profile of each side, once per call
    for s in range(2):
        bp[s, 0], bp[s, 1], bp[s, 2] = bounded_profile(prof[s, 0], prof[s, 1], prof[s, 2], h_b[s], g)
    for a in range(n_used):
        if kind[a] != BUFFER:
            continue
        s = 0 if S[X, a] < mid else 1
        if not is_open[s]:
            continue
        p = rho0 * g * (eta_p[s] - S[Z, a])
        ub = u_b[s]
        wb = 0.0
        if prof[s, 0] != 0.0 or prof[s, 1] != 0.0 or prof[s, 2] != 0.0:
            hb = h_b[s]
            zeta = min(max(S[Z, a] - zb_b[s], 0.0), hb)
            ub += (hb * hb / 6.0 - 0.5 * zeta * zeta) * bp[s, 1]
            wb = -zeta * bp[s, 0]
            p += rho0 * 0.5 * (hb * hb - zeta * zeta) * bp[s, 2]
        if p < 0.0:
            p = 0.0
        rho = tait_density(p, rho0, b_eos)
        S[U, a] = ub
        S[U1, a] = u_b[s]
        S[W, a] = wb
        S[W1, a] = wb
        S[RHO, a] = rho
        S[RHO1, a] = rho
        S[ADX, a] = 0.0
        S[ADZ, a] = 0.0
        S[DD, a] = 0.0
        S[P, a] = p
        S[PR, a] = p / (rho * rho)
        S[IRHO, a] = 1.0 / rho


@njit(cache=True)
def open_measure(is_open, line, z_ceiling, dz, S, kind, grid, consts, x_sides, wgt, out, use_dsurf, vol):
    """The inside state of each open side on its measuring line x = xm[s], relaxed by weight wgt[s].

    ``line`` = (xm, zbm, z_cap), ``grid`` = ``grid.CellGrid.cells()``, ``consts`` = (h, m,
    rho0, g), ``x_sides`` = (x_left, x_right), ``out`` = (h_i, u_i, dsurf) (updated),
    ``vol`` = (by_volume, vol_scale, vol_offset).

    Depth and depth-mean velocity as ``sample_columns`` (rho > 0.5 rho0), the line
    from the bed zbm[s] up to zbm[s] + z_cap[s] (the full line to the ceiling when
    the water reaches that high; water detached above it is not counted):
    h_i += wgt (depth - h_i), the same for u_i; and the offset kernel-sum surface
    minus pressure surface (``column_pressure_surface``) into dsurf (taken whole
    at the first measurement, NaN before) when ``use_dsurf``. Where
    ``by_volume[s]``, h_i and u_i follow the particles' volume on the line
    instead (``volume_line``, less the lattice's offset ``vol_offset[s]`` at
    t = 0), and the offset is that surface's (z_b + h by volume) above the
    pressure surface.
    """
    xm, zbm, z_cap = line
    cell_start, gx0, gz0, inv_cs, ncx, ncz, reach = grid
    h, m, rho0, g = consts
    h_i, u_i, dsurf = out
    by_volume, vol_scale, vol_offset = vol
    walls = (x_sides[0], x_sides[1], not is_open[0], not is_open[1])
    for s in range(2):
        if not is_open[s]:
            continue
        zt = min(z_ceiling, zbm[s] + z_cap[s])
        w = wgt[s]
        if by_volume[s]:
            depth, u = volume_line(xm[s], zbm[s] - 2.0 * h, zt, S, kind, cell_start, gx0, gz0,
                                   inv_cs, ncx, ncz, h, m, rho0, vol_scale[s])
            depth -= vol_offset[s]
            eta = zbm[s] + depth
        else:
            eta, depth, u = _sample_line(xm[s], zbm[s], zt, dz, S, kind, grid, h, m, rho0, walls)
            if zt < z_ceiling and eta > zt - 2.0 * dz:
                eta, depth, u = _sample_line(xm[s], zbm[s], z_ceiling, dz, S, kind, grid, h, m, rho0, walls)
        h_i[s] += w * (depth - h_i[s])
        u_i[s] += w * (u - u_i[s])
        if use_dsurf and depth > 0.0:
            eta_p = column_pressure_surface(xm[s], zbm[s], depth, S, kind, grid, h, m, rho0, g)
            if math.isfinite(eta_p):
                raw = eta - eta_p
                if math.isfinite(dsurf[s]):
                    dsurf[s] += w * (raw - dsurf[s])
                else:
                    dsurf[s] = raw
