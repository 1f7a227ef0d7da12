"""Sampling the particles on vertical lines: the free surface, depth and depth-mean velocity (kernel sum), and the particles' own volume.

See ``sph.kernels`` for the equations and the layout.
"""
import math

from numba import njit, prange

from ..layout import FLUID, WALL, X, Z, U, P, IRHO
from .pointwise import cell_of, kernel_w


# ---------------------------------------------------------------- columns (free surface, depth, velocity)
@njit(cache=True)
def _column_point(xc, zc, S, kind, grid, h, m, walls):
    """SPH density sum_b m W and Shepard sums (sum V W, sum V u W) of the fluid at (xc, zc).

    ``grid`` = (cell_start, x0, z0, 1 / cell side, ncx, ncz, reach) (``grid.CellGrid.cells``),
    ``walls`` = (x_left, x_right, mirror_left, mirror_right).

    Fluid particles within 2h of a side wall are mirrored across it (a vertical
    wall is a plane of symmetry), so the sum is complete up to the wall.
    """
    cell_start, gx0, gz0, inv_cs, ncx, ncz, reach = grid
    x_left, x_right, mirror_left, mirror_right = walls
    supp2 = 4.0 * h * h
    srho = 0.0
    sv = 0.0
    su = 0.0
    x = S[X]
    z = S[Z]
    near_l = mirror_left and xc - x_left < 2.0 * h
    near_r = mirror_right and x_right - xc < 2.0 * h
    ix, iz = cell_of(xc, zc, gx0, gz0, inv_cs, ncx, ncz)
    for jz in range(max(iz - reach, 0), min(iz + reach + 1, ncz)):
        row = jz * ncx
        b0 = cell_start[row + max(ix - reach, 0)]
        b1 = cell_start[row + min(ix + reach, ncx - 1) + 1]
        for b in range(b0, b1):
            if kind[b] == WALL:
                continue
            dz = zc - z[b]
            for img in range(3):
                if img == 0:
                    dx = xc - x[b]
                elif img == 1:
                    if not near_l:
                        continue
                    dx = xc - (2.0 * x_left - x[b])
                else:
                    if not near_r:
                        continue
                    dx = xc - (2.0 * x_right - x[b])
                r2 = dx * dx + dz * dz
                if r2 >= supp2:
                    continue
                wk = kernel_w(math.sqrt(r2), h)
                srho += m * wk
                vb = m * S[IRHO, b] * wk
                sv += vb
                su += vb * S[U, b]
    return srho, sv, su


@njit(cache=True)
def _sample_line(xs_k, zb_k, z_top, dz, S, kind, grid, h, m, rho0, walls):
    """(eta, depth, u) on the vertical line x = xs_k from the bed zb_k up to z_top (``sample_columns``)."""
    thr = 0.5 * rho0
    xc = xs_k
    z0 = zb_k
    n = int(math.ceil((z_top - z0) / dz)) + 1
    if n < 2:
        n = 2
    depth = 0.0
    integ = 0.0
    eta = math.nan
    seg_lo = math.nan
    u_lo = 0.0
    first_seg = True
    r_prev, sv, su = _column_point(xc, z0, S, kind, grid, h, m, walls)
    u_prev = su / sv if sv > 0.0 else 0.0
    if r_prev > thr:
        seg_lo = z0
        u_lo = u_prev
    for j in range(1, n):
        zc = z0 + j * dz
        rr, sv, su = _column_point(xc, zc, S, kind, grid, h, m, walls)
        uu = su / sv if sv > 0.0 else 0.0
        wet0 = r_prev > thr
        wet1 = rr > thr
        zl = zc - dz
        if wet0 and wet1:
            integ += 0.5 * (u_prev + uu) * dz
        elif wet0 != wet1:
            f = (thr - r_prev) / (rr - r_prev)
            zx = zl + f * dz
            ux = u_prev + f * (uu - u_prev)
            if wet0:  # wet -> dry going up: a surface
                integ += 0.5 * (u_prev + ux) * (zx - zl)
                lo = seg_lo
                if first_seg and lo - z0 < h:
                    integ += u_lo * (lo - z0)
                    lo = z0
                depth += zx - lo
                first_seg = False
                eta = zx
            else:  # dry -> wet: the bottom of a segment
                integ += 0.5 * (ux + uu) * (zc - zx)
                seg_lo = zx
                u_lo = ux
        r_prev = rr
        u_prev = uu
    if r_prev > thr:  # wet up to the top of the line
        lo = seg_lo
        if first_seg and lo - z0 < h:
            integ += u_lo * (lo - z0)
            lo = z0
        depth += z0 + (n - 1) * dz - lo
        eta = z0 + (n - 1) * dz
    if math.isnan(eta):
        return z0, 0.0, 0.0
    return eta, depth, (integ / depth if depth > 0.0 else 0.0)


@njit(cache=True, parallel=True)
def sample_columns(xs, zb, z_top, dz, S, kind, grid, h, m, rho0, walls, out_eta, out_depth, out_u):
    """Free surface, depth and depth-mean velocity on vertical lines x = xs[k].

    ``grid`` and ``walls`` as in ``_column_point``.

    Along each line from the bed zb[k] to z_top the SPH density
    rho(z) = sum_b m W(x - x_b) of the fluid is sampled every dz; water is where
    rho > 0.5 rho0 (the founding talk's rule: at a flat free surface the kernel
    sum is half the bulk value), each wet/dry crossing located by linear
    interpolation between samples. eta is the highest crossing, depth the total
    wet length (the lowest wet segment extended down to the bed when it starts
    within h of it), u the wet-length average of the Shepard-interpolated
    velocity. A dry line gives eta = zb, depth 0, u = 0.
    """
    for k in prange(xs.shape[0]):
        out_eta[k], out_depth[k], out_u[k] = _sample_line(xs[k], zb[k], z_top, dz, S, kind, grid, h, m,
                                                          rho0, walls)


@njit(cache=True)
def column_pressure_surface(xc, zb, depth, S, kind, grid, h, m, rho0, g):
    """The surface the fluid's pressure implies on the line x = xc: mean of z + p(z) / (rho0 g).

    p(z) is the Shepard interpolation sum_b V_b p_b W / sum_b V_b W of the FLUID
    particles at z = zb + f depth, f = 0.3, 0.4, ..., 0.7 (the middle of the
    column, where neither the bed nor the surface truncates the support much
    and the two truncation biases of Shepard's p nearly cancel). NaN where the
    column is dry. The open boundaries compare it with the kernel-sum surface
    (``sample_columns``): their difference is how much the SPH free surface sits
    above the hydrostatic surface of the fluid's own pressure.
    """
    if not depth > 0.0:
        return math.nan
    cell_start, gx0, gz0, inv_cs, ncx, ncz, reach = grid
    supp2 = 4.0 * h * h
    x = S[X]
    z = S[Z]
    acc = 0.0
    nacc = 0
    for q in range(5):
        zc = zb + (0.3 + 0.1 * q) * depth
        sv = 0.0
        sp = 0.0
        ix, iz = cell_of(xc, zc, gx0, gz0, inv_cs, ncx, ncz)
        for jz in range(max(iz - reach, 0), min(iz + reach + 1, ncz)):
            row = jz * ncx
            b0 = cell_start[row + max(ix - reach, 0)]
            b1 = cell_start[row + min(ix + reach, ncx - 1) + 1]
            for b in range(b0, b1):
                if kind[b] != FLUID:
                    continue
                dx = xc - x[b]
                dz = zc - z[b]
                r2 = dx * dx + dz * dz
                if r2 >= supp2:
                    continue
                vb = m * S[IRHO, b] * kernel_w(math.sqrt(r2), h)
                sv += vb
                sp += vb * S[P, b]
        if sv > 0.0:
            acc += zc + sp / sv / (rho0 * g)
            nacc += 1
    return acc / nacc if nacc else math.nan


@njit(cache=True)
def volume_line(xc, z_lo, z_hi, S, kind, cell_start, gx0, gz0, inv_cs, ncx, ncz, h, m, rho0, scale=1.0):
    """(depth, u) at x = xc from the particles' own volume: h = sum_b V W1(xc - x_b), q = sum_b V u_b W1.

    V = m / rho0 = dx^2, each particle's share of the lattice: not m / rho_b,
    which the weak compressibility shrinks with depth (the hydrostatic
    pressure compresses a column 0.15 m deep by about 0.25 % at c0 = 17 m/s,
    0.4 mm, a depth the incompressible far field does not have).

    W1 is a one-dimensional Wendland C2 weight in x, (1 - r/R)^3 (3 r/R + 1) /
    (0.8 R) with R = 2h (unit integral), over every FLUID particle of the cell
    columns that R covers between z_lo and z_hi, times ``scale`` (the lattice's
    own normalisation: 1 / sum_k W1(xc - x_k) dx over the particle columns x_k,
    which the integral's 1 misses by 0.2 % at R = 2.6 dx): the depth is the water the particles
    carry, smoothed over about a kernel support in x, and u = q / h its
    depth-mean velocity. Unlike the kernel-sum surface (rho > 0.5 rho0, the
    rule of ``sample_columns``) it has no free-surface truncation to offset:
    on a solitary wave a/h = 0.1 (dx = h/15) the kernel-sum crest reads about
    5 % of a above the particles' volume, and (h, u) read by volume satisfy
    the right-going wave's relation, R- = u - 2 sqrt(g h) at its still value,
    within 0.001-0.004 m/s of it (an exact SGN solitary: 0.003 at the crest) where the
    kernel-sum surface is 0.005-0.011 m/s off (2 sqrt(g h) = 2.43 m/s).
    """
    R = 2.0 * h
    inv_r = 1.0 / R
    norm = scale / (0.8 * R)
    vol = m / rho0  # dx^2: the lattice volume, without the weak compression (see above)
    x = S[X]
    ix = int(math.floor((xc - gx0) * inv_cs))
    span = int(math.ceil(R * inv_cs)) + 1
    c0 = max(ix - span, 0)
    c1 = min(ix + span, ncx - 1)
    r0 = min(max(int(math.floor((z_lo - gz0) * inv_cs)), 0), ncz - 1)
    r1 = min(max(int(math.floor((z_hi - gz0) * inv_cs)), 0), ncz - 1)
    sh = 0.0
    sq = 0.0
    for jz in range(r0, r1 + 1):
        row = jz * ncx
        b0 = cell_start[row + c0]
        b1 = cell_start[row + c1 + 1]
        for b in range(b0, b1):
            if kind[b] != FLUID:
                continue
            q = abs(xc - x[b]) * inv_r
            if q >= 1.0:
                continue
            om = 1.0 - q
            v = om * om * om * (3.0 * q + 1.0) * norm
            sh += v
            sq += v * S[U, b]
    return sh * vol, (sq / sh if sh > 0.0 else 0.0)


@njit(cache=True)
def volume_columns(xs, scales, S, kind, cell_start, gx0, gz0, inv_cs, ncx, ncz, h, m, rho0, depth):
    """``volume_line`` at every x of ``xs`` over the grid's whole height: the particles' water depth.

    ``scales[k]``: the lattice normalisation of ``volume_line`` at xs[k]; the
    depths are written to ``depth`` (the gauges' volume reading, ``WCSPH2D.eta_volume_at``).
    """
    z_lo = gz0
    z_hi = gz0 + (ncz - 0.5) / inv_cs
    for k in range(xs.size):
        depth[k] = volume_line(xs[k], z_lo, z_hi, S, kind, cell_start, gx0, gz0, inv_cs, ncx, ncz,
                               h, m, rho0, scales[k])[0]
