"""The pair loop and the update: every term's pair contribution, the wall contact safeguard, the step's statistics.

See ``sph.kernels`` for the equations and the layout.

The optional terms travel as one named structure (``sph.terms.PairTerms``: None where a term
is absent) to the one call of the pair sums, which take them as arguments: numba compiles a
function with a None argument without its branch, so an absent term costs nothing. Each
term's pair contribution is one block of that loop, in the order of ``PairTerms`` (as
functions of their own they were not inlined there, and the loop ran a third slower).
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from ..layout import (
    FLUID, WALL, BUFFER, NV_WORK, GRX, GRZ, NUT, X, Z, U, W, RHO, U1, W1, RHO1, ADX, ADZ, DD, LXX,
    LXZ, LZZ, PR, IRHO)
from .pointwise import bed_and_slope, cell_of, invert_moment

# the gather sums of one fluid particle (``_pair_sums``), without the kernel constant
PairSums = namedtuple("PairSums", "acx acz dc adx adz dd mxx mxz mzz scx scz gsx gsz vxx vxz vzx vzz")
# a fluid particle's two leapfrog velocities and its position update's acceleration (``_contact``)
Motion = namedtuple("Motion", "un wn ua wa ax az")


# ---------------------------------------------------------------- the pair loop
@njit(cache=True, error_model="numpy")
def _pair_sums(pa, cell, arrays, geom, alpha, nu, delta, hydro_dg, kgc, moment, walls, beta_coef,
               renorm, eddy, brk):
    """The gather sums of one fluid particle over its neighbours (``force_and_update``): a ``PairSums``.

    ``pa`` = (x, z, u, w, rho, 1/rho, p/rho^2, G_x, G_z, nu or B) of the particle, ``cell``
    = its (ix, iz), ``arrays`` = the rows (x, z, u, w, rho, p/rho^2, 1/rho, L_xx, L_xz,
    L_zz, G_x, G_z, nu or B) of every particle and their kinds, ``geom`` = (cell_start,
    ncx, ncz, reach, supp2, q2c, eta2, visc_coef); then the terms of ``sph.terms.PairTerms``
    one by one, None where absent (so that numba compiles each pattern without the
    branches of the absent ones: it prunes a branch on an argument that is None, not on a
    member of a structure), ``moment`` (1 or None) the correction's moment in this step and
    ``walls`` (1 or None) no-slip walls.

    Every sum is without the kernel constant 35/(4 pi h^4) (the caller multiplies): the
    pressure sum, the continuity sum, the lagged viscous and diffusive sums, the moment
    matrix of the correction and the correction's sum_b (...) F L_b x_ab, the density
    gradient's sum_b (rho_b - rho_a) F x_ab / rho_b (Antuono's diffusion), the velocity
    gradient's sums vxx = sum_b (u_a - u_b) F dx / rho_b, vxz (u, dz), vzx (w, dx), vzz
    (w, dz) over the neighbours the viscous terms see (the mixing length). Each term's
    contribution is one block below, in the order of ``PairTerms``. Candidates are the
    contiguous index ranges of 2 reach + 1 cells of each cell row; the index runs unsigned
    (numba then skips the negative-index wraparound of every array access).
    """
    xa, za, ua, wa, rhoa, irhoa, pra, gxa, gza, nua = pa
    ix, iz = cell
    x, z, u, w, rho, pr, irho, lxx, lxz, lzz, grx, grz, nut, kind = arrays
    cell_start, ncx, ncz, reach, supp2, q2c, eta2, visc_coef = geom
    acx = 0.0
    acz = 0.0
    dc = 0.0
    adx = 0.0
    adz = 0.0
    dd = 0.0
    mxx = 0.0
    mxz = 0.0
    mzz = 0.0
    scx = 0.0
    scz = 0.0
    gsx = 0.0
    gsz = 0.0
    vxx = 0.0
    vxz = 0.0
    vzx = 0.0
    vzz = 0.0
    c0_ = max(ix - reach, 0)
    c1_ = min(ix + reach, ncx - 1) + 1
    for jz in range(max(iz - reach, 0), min(iz + reach + 1, ncz)):
        row = jz * ncx
        b0 = np.uint64(cell_start[row + c0_])
        b1 = np.uint64(cell_start[row + c1_])
        for b in range(b0, b1):
            dx = xa - x[b]
            dz = za - z[b]
            r2 = dx * dx + dz * dz
            if r2 >= supp2:
                continue
            tq = 1.0 - math.sqrt(r2 * q2c)
            f = tq * tq * tq
            # pressure (and Bonet & Lok's correction: the neighbour's half, and the moment)
            fp = (pra + pr[b]) * f
            acx += fp * dx
            acz += fp * dz
            if kgc is not None:
                scx += fp * (lxx[b] * dx + lxz[b] * dz)
                scz += fp * (lxz[b] * dx + lzz[b] * dz)
                if moment is not None:
                    fv = f * irho[b]
                    mxx += fv * dx * dx
                    mxz += fv * dx * dz
                    mzz += fv * dz * dz
            # continuity
            dvx = ua - u[b]
            dvz = wa - w[b]
            vx = dvx * dx + dvz * dz
            dc -= f * vx
            # Monaghan's artificial viscosity (its quadratic term; the breaking switch's scaling)
            if alpha is not None:
                # branchless on the sign of v.x (about half the pairs approach: a branch on it
                # is mispredicted often); walls count unless free slip
                if walls is not None or kind[b] != WALL:
                    mu = min(vx, 0.0) / (r2 + eta2)
                    pi_ab = visc_coef * mu
                    if beta_coef is not None:
                        pi_ab += beta_coef * mu * mu
                    if brk is not None:
                        # the breaking switch: alpha + (alpha_broken - alpha) (B_a + B_b) / 2
                        pi_ab *= 1.0 + brk[0] * (nua + (nut[b] if kind[b] == FLUID else nua))
                    pi_ab *= f / (rhoa + rho[b])
                    adx += pi_ab * dx
                    adz += pi_ab * dz
            # Morris et al.'s laminar viscosity
            if nu is not None:
                if walls is not None or kind[b] != WALL:
                    lam = -nu * (irhoa + irho[b]) * r2 * f / (r2 + eta2)
                    adx += lam * dvx
                    adz += lam * dvz
            # the mixing length: its viscosity through Morris' operator, the velocity gradient
            if eddy is not None:
                if walls is not None or kind[b] != WALL:
                    nub = nut[b] if kind[b] == FLUID else nua
                    lam = -(nua * irho[b] + nub * irhoa) * r2 * f / (r2 + eta2)
                    adx += lam * dvx
                    adz += lam * dvz
                    fi = f * irho[b]
                    vxx += fi * dvx * dx
                    vxz += fi * dvx * dz
                    vzx += fi * dvz * dx
                    vzz += fi * dvz * dz
            # delta-SPH: Molteni's term, Fourtakas' hydrostatic or Antuono's renormalised correction
            if delta is not None:
                dr = rho[b] - rhoa
                if renorm is not None:
                    gv = dr * f * irho[b]
                    gsx += gv * dx
                    gsz += gv * dz
                if kind[b] != WALL:
                    if renorm is not None:
                        dr += 0.5 * ((gxa + grx[b]) * dx + (gza + grz[b]) * dz)
                    elif hydro_dg is not None:
                        dr -= hydro_dg * dz
                    dd += dr * f * irho[b]
    return PairSums(acx, acz, dc, adx, adz, dd, mxx, mxz, mzz, scx, scz, gsx, gsz, vxx, vxz, vzx, vzz)


@njit(cache=True)
def _contact(xa, za, mo, ct):
    """The wall contact safeguard of ``force_and_update``: both leapfrog levels and the
    position update's acceleration of ``mo`` (a ``Motion``) lose their component into the
    bed line or a side wall when closer than the contact distance; ``ct`` = (contact,
    contact_top, bed_x0, bed_dx, bed_z, x_left, x_right)."""
    contact, _, bed_x0, bed_dx, bed_z, x_left, x_right = ct
    un, wn, ua, wa, ax, az = mo
    zb, sl = bed_and_slope(xa, bed_x0, bed_dx, bed_z)
    if za - zb < contact:
        inv = 1.0 / math.sqrt(1.0 + sl * sl)
        nx = -sl * inv
        nz = inv
        vn = un * nx + wn * nz
        if vn < 0.0:
            un -= vn * nx
            wn -= vn * nz
        vn = ua * nx + wa * nz
        if vn < 0.0:
            ua -= vn * nx
            wa -= vn * nz
        vn = ax * nx + az * nz
        if vn < 0.0:
            ax -= vn * nx
            az -= vn * nz
    if xa - x_left < contact:
        un = max(un, 0.0)
        ua = max(ua, 0.0)
        ax = max(ax, 0.0)
    if x_right - xa < contact:
        un = min(un, 0.0)
        ua = min(ua, 0.0)
        ax = min(ax, 0.0)
    return Motion(un, wn, ua, wa, ax, az)


# ---------------------------------------------------------------- each term's part of the update
@njit(cache=True)
def _visc_coef(alpha, c0, h):
    return 0.0 if alpha is None else -alpha * c0 * h * 2.0


@njit(cache=True)
def _diff_coef(delta, h, c0, m):
    return 0.0 if delta is None else 2.0 * delta * h * c0 * m


@njit(cache=True)
def _marker_decay(brk, dt):
    return 1.0 if brk is None else math.exp(-dt / brk[4])


@njit(cache=True)
def _buffer_gradient(renorm, SW, a):
    """A buffer particle's renormalised density gradient: the hydrostatic one."""
    if renorm is not None:
        SW[GRX, a] = 0.0
        SW[GRZ, a] = -renorm


@njit(cache=True)
def _corrected(kgc, la, acx, acz, scx, scz):
    """The pressure sum with (L_a + L_b)/2: (L_a sum_b (...) F x_ab + sum_b (...) F L_b x_ab) / 2."""
    if kgc is None:
        return acx, acz
    axx, axz, azz = la
    cx = 0.5 * (axx * acx + axz * acz + scx)
    return cx, 0.5 * (axz * acx + azz * acz + scz)


@njit(cache=True)
def _write_gradient(renorm, SW, a, fcm, la, gsx, gsz):
    """The renormalised density gradient G_a (L_a as of this step), for the next step (0 without it)."""
    if renorm is not None:
        axx, axz, azz = la
        gsx *= -fcm
        gsz *= -fcm
        SW[GRX, a] = axx * gsx + axz * gsz
        SW[GRZ, a] = axz * gsx + azz * gsz
    else:
        SW[GRX, a] = 0.0
        SW[GRZ, a] = 0.0


@njit(cache=True)
def _write_marker(eddy, brk, SW, S, a, fcm, la, vg, un, xa, bed, decay):
    """Row NUT for the next step: the mixing length's nu_a, the breaking switch's marker B_a, or carried."""
    if eddy is not None:
        # the velocity gradient grad v_a (corrected by L_a) and the strain rate's
        # norm |S| = sqrt(2 S_ij S_ij), into this particle's viscosity for the next step
        axx, axz, azz = la
        vxx, vxz, vzx, vzz = vg
        gxx = fcm * (vxx * axx + vxz * axz)
        gxz = fcm * (vxx * axz + vxz * azz)
        gzx = fcm * (vzx * axx + vzz * axz)
        gzz = fcm * (vzx * axz + vzz * azz)
        if eddy[2] > 0.0:
            # the vorticity's magnitude |dw/dx - du/dz| instead
            s_norm = abs(gzx - gxz)
        else:
            sxz = 0.5 * (gxz + gzx)
            s_norm = math.sqrt(2.0 * (gxx * gxx + gzz * gzz + 2.0 * sxz * sxz))
        SW[NUT, a] = eddy[1] + eddy[0] * s_norm
    elif brk is not None:
        # the kinematic breaking criterion (the particle outruns the long-wave
        # speed of the still depth under it), remembered along the particle's path
        d_loc = max(brk[2] - bed_and_slope(xa, bed[0], bed[1], bed[2])[0], brk[3])
        if un * un >= brk[1] * d_loc:
            SW[NUT, a] = 1.0
        else:
            SW[NUT, a] = S[NUT, a] * decay
    else:
        SW[NUT, a] = S[NUT, a]


@njit(cache=True)
def _write_correction(kgc, moment, SW, a, fm, mom, la):
    """The correction L_a for the next step: refreshed from this step's moment, carried, or I."""
    if kgc is not None:
        if moment is not None:
            l1, l2, l3 = invert_moment(mom[0] * fm, mom[1] * fm, mom[2] * fm, kgc)
            SW[LXX, a] = l1
            SW[LXZ, a] = l2
            SW[LZZ, a] = l3
        else:
            SW[LXX, a] = la[0]
            SW[LXZ, a] = la[1]
            SW[LZZ, a] = la[2]
    else:
        SW[LXX, a] = 1.0
        SW[LXZ, a] = 0.0
        SW[LZZ, a] = 1.0


# ---------------------------------------------------------------- the step
@njit(cache=True, parallel=True, error_model="numpy")
def force_and_update(S, kind, pid, fluid_idx, nf, SW, kind_w, pid_w, stats, grid, consts, step,
                     terms, flags, ct):
    """One pair loop over the fluid (gather form) and the Verlet update, written to the work arrays.

    ``grid`` = (cell_start, x0, z0, 1 / cell side, ncx, ncz, reach) (``grid.CellGrid.cells``),
    ``consts`` = (h, m, g, c0), ``step`` = (dt, dt_span, euler), ``terms`` a
    ``sph.terms.PairTerms`` (None where a term is absent), ``flags`` = (moment, walls),
    ``ct`` = (contact, contact_top, bed_x0, bed_dx, bed_z, x_left, x_right) of the wall
    contact safeguard.

    Wall contact safeguard (``contact`` > 0, m; the model passes dx/5): a fluid
    particle closer than ``contact`` to the bed line z_b(x) (``bed_x0``,
    ``bed_dx``, ``bed_z`` as in ``bed_at``; vertical distance) or to a side
    wall at ``x_left`` / ``x_right`` loses the velocity component into it, at
    both leapfrog levels (an inelastic no-penetration contact: it removes
    energy, never adds it; a repulsive force c0^2 / contact (1 - d/contact)^2
    launched the thin swash films of a beach). The fluid's lowest row sits
    dx/2 above a flat bed (0.25 dx and more on a lattice cut by a slope), so a
    settled flow never comes that close (bit for bit the same with and
    without: tests/sph/test_properties.py); the thin swash of a beach does. It
    acts where the wall particles' pressure, extrapolated from the fluid
    (Adami et al. 2012), fails to hold a particle (the acceleration's part of
    the position update, 0.5 dt^2 a, loses its component into the wall too:
    without it a swash particle pressed down for a few hundred steps sank half
    a dx below the bed), as in a void of low pressure at the foot of an open
    or coupled buffer at low viscosity. ``contact_top[ix]``: the highest bed in
    cell column ix plus ``contact``; a particle above it skips the bed lookup.

    The terms (``sph.terms.pair_terms``): ``alpha`` artificial viscosity
    (``beta_coef`` = 2 beta h^2: its quadratic term), ``nu`` laminar kinematic
    viscosity (m^2/s), ``delta`` density diffusion, ``hydro_dg`` = rho0 g / c0^2
    for the hydrostatic correction of the diffusion (Fourtakas), ``renorm`` =
    rho0 g / c0^2 for Antuono's renormalised-gradient correction instead (the
    buffer's hydrostatic gradient; rows GRX, GRZ), ``eddy`` = (l^2, nu0, w) the
    mixing-length viscosity nu_a = nu0 + l^2 |S_a| (w = 0) or nu0 + l^2
    |omega_a| (w = 1; row NUT: the last step's, used in this step's viscous
    sums; this step's rate written for the next), ``brk`` = (r, kappa^2 g,
    level, d_min, memory) the breaking switch of the artificial viscosity (row
    NUT holds each particle's breaker marker B: 1 where |u_a| >= kappa sqrt(g
    max(level - z_b(x_a), d_min)), else the last step's B times exp(-dt /
    memory); the pair's alpha scaled by 1 + r (B_a + B_b), r = (alpha_broken /
    alpha - 1) / 2), ``kgc`` the kernel-gradient correction (its determinant
    threshold). ``euler`` selects the Euler step, ``dt_span`` = dt_{n-1} + dt_n
    the leapfrog span. ``stats[0, t]``, ``stats[1, t]`` receive |v|^2 and
    |dv/dt|^2 of the t-th fluid particle after the update.

    The fluid is cut into chunks of 64 particles run in parallel; the caller
    hands them out dynamically (``numba.set_parallel_chunksize(1)``), so a
    thread slowed by another process does not hold the other back.
    ``moment`` (1 or None): recompute the correction's moment matrix in this
    step (else carry L over; None without the correction); ``walls`` (1 or
    None): the walls are at rest in the viscous terms (no slip; None: free
    slip). Both are flags of the compiled code, as the terms are: this function
    and its pair sums are compiled once per pattern; error_model="numpy": a
    float division never raises (no division here can be by zero: r^2 + 0.01
    h^2 > 0, rho > 0), which drops a test per pair.
    """
    cell_start, gx0, gz0, inv_cs, ncx, ncz, reach = grid
    h, m, g, c0 = consts
    dt, dt_span, euler = step
    moment, walls = flags
    contact, contact_top, bed_x0, bed_dx, bed_z, x_left, x_right = ct
    bed = (bed_x0, bed_dx, bed_z)
    supp2 = 4.0 * h * h
    q2c = 0.25 / (h * h)
    eta2 = 0.01 * h * h
    fc = 35.0 / (4.0 * math.pi * h ** 4)
    x = S[X]
    z = S[Z]
    u = S[U]
    w = S[W]
    rho = S[RHO]
    pr = S[PR]
    irho = S[IRHO]
    lxx = S[LXX]
    lxz = S[LXZ]
    lzz = S[LZZ]
    grx = S[GRX]
    grz = S[GRZ]
    nut = S[NUT]
    arrays = (x, z, u, w, rho, pr, irho, lxx, lxz, lzz, grx, grz, nut, kind)
    diff_coef = _diff_coef(terms.delta, h, c0, m)
    geom = (cell_start, ncx, ncz, reach, supp2, q2c, eta2, _visc_coef(terms.alpha, c0, h))
    fcm = fc * m
    decay = _marker_decay(terms.brk, dt)
    chunk = 64
    n_chunks = (nf + chunk - 1) // chunk
    for ch in prange(n_chunks):
        for t in range(ch * chunk, min(nf, (ch + 1) * chunk)):
            a = fluid_idx[t]
            if kind[a] == BUFFER:
                # open-boundary buffer: moves with its column's velocity (U1: the
                # depth mean u_b, so columns stay vertical under a vertical profile; U is
                # the velocity its neighbours see), its density (hydrostatic) is set
                # between steps; it is a neighbour only
                for v in range(NV_WORK):
                    SW[v, a] = S[v, a]
                SW[X, a] = x[a] + dt * S[U1, a]
                _buffer_gradient(terms.renorm, SW, a)
                kind_w[a] = kind[a]
                pid_w[a] = pid[a]
                stats[0, t] = u[a] * u[a]
                stats[1, t] = 0.0
                continue
            xa = x[a]
            za = z[a]
            ua = u[a]
            wa = w[a]
            rhoa = rho[a]
            ix, iz = cell_of(xa, za, gx0, gz0, inv_cs, ncx, ncz)
            s = _pair_sums((xa, za, ua, wa, rhoa, irho[a], pr[a], S[GRX, a], S[GRZ, a], nut[a]), (ix, iz),
                           arrays, geom, terms.alpha, terms.nu, terms.delta, terms.hydro_dg, terms.kgc,
                           moment, walls, terms.beta_coef, terms.renorm, terms.eddy, terms.brk)
            la = (lxx[a], lxz[a], lzz[a])
            acx, acz = _corrected(terms.kgc, la, s.acx, s.acz, s.scx, s.scz)
            # totals
            acx = fcm * acx
            acz = fcm * acz - g
            dc = fcm * s.dc
            adx = fcm * s.adx
            adz = fcm * s.adz
            dd = fc * diff_coef * s.dd
            if euler:
                ax_t = acx + adx
                az_t = acz + adz
                dr_t = dc + dd
                un = ua + dt * ax_t
                wn = wa + dt * az_t
                rn = rhoa + dt * dr_t
            else:
                ax_t = acx + S[ADX, a]
                az_t = acz + S[ADZ, a]
                dr_t = dc + S[DD, a]
                un = S[U1, a] + dt_span * ax_t
                wn = S[W1, a] + dt_span * az_t
                rn = S[RHO1, a] + dt_span * dr_t
            if contact > 0.0 and (za < contact_top[ix] or xa - x_left < contact
                                  or x_right - xa < contact):
                un, wn, ua, wa, ax_t, az_t = _contact(xa, za, Motion(un, wn, ua, wa, ax_t, az_t), ct)
            SW[X, a] = xa + dt * ua + 0.5 * dt * dt * ax_t
            SW[Z, a] = za + dt * wa + 0.5 * dt * dt * az_t
            SW[U, a] = un
            SW[W, a] = wn
            SW[RHO, a] = rn
            SW[U1, a] = ua
            SW[W1, a] = wa
            SW[RHO1, a] = rhoa
            SW[ADX, a] = adx
            SW[ADZ, a] = adz
            SW[DD, a] = dd
            _write_gradient(terms.renorm, SW, a, fcm, la, s.gsx, s.gsz)
            _write_marker(terms.eddy, terms.brk, SW, S, a, fcm, la, (s.vxx, s.vxz, s.vzx, s.vzz), un, xa,
                          bed, decay)
            _write_correction(terms.kgc, moment, SW, a, fcm, (s.mxx, s.mxz, s.mzz), la)
            kind_w[a] = kind[a]
            pid_w[a] = pid[a]
            stats[0, t] = un * un + wn * wn
            stats[1, t] = ax_t * ax_t + az_t * az_t


@njit(cache=True)
def max_stats(stats, nf):
    """(max |v|, max |dv/dt|) over the fluid particles of the last step."""
    v2 = 0.0
    a2 = 0.0
    for t in range(nf):
        if stats[0, t] > v2:
            v2 = stats[0, t]
        if stats[1, t] > a2:
            a2 = stats[1, t]
    return math.sqrt(v2), math.sqrt(a2)
