"""The pair loop and the update: every term's pair contribution, the wall contact safeguard, the step's statistics.

See ``sph.kernels`` for the equations and the layout.
"""
import math

import numpy as np
from numba import njit, prange

from ..layout import (
    FLUID, WALL, BUFFER, NV_WORK, GRX, GRZ, NUT, X, Z, U, W, RHO, U1, W1, RHO1, ADX, ADZ, DD, LXX,
    LXZ, LZZ, PR, IRHO)
from .pointwise import bed_and_slope, cell_of, invert_moment


# ---------------------------------------------------------------- the pair loop and the update
@njit(cache=True, error_model="numpy")
def _pair_sums(xa, za, ua, wa, rhoa, irhoa, pra, ix, iz, x, z, u, w, rho, pr, irho, lxx, lxz, lzz,
               kind, cell_start, ncx, ncz, reach, supp2, q2c, eta2, visc_coef, alpha, nu, delta,
               hydro_dg, kgc_det_min, moment, wall_visc, beta_coef, renorm, grx, grz, gxa, gza,
               eddy, nut, nua, brk):
    """The gather sums of one fluid particle over its neighbours (``force_and_update``).

    Returns (acx, acz, dc, adx, adz, dd, mxx, mxz, mzz, scx, scz, gsx, gsz,
    vxx, vxz, vzx, vzz), every sum
    without the kernel constant 35/(4 pi h^4) (the caller multiplies): the
    pressure sum, the continuity sum, the lagged viscous and diffusive sums,
    the moment matrix of the correction (only when ``moment``) and the
    correction's sum_b (...) F L_b x_ab, the density gradient's sum_b (rho_b - rho_a)
    F x_ab / rho_b (only when ``renorm``: Antuono's diffusion, whose neighbour
    gradients are ``grx``, ``grz`` and own ``gxa``, ``gza``; the moment only when ``moment`` is
    not None; walls see the viscous terms only when ``wall_visc`` is not
    None; ``eddy`` not None: the mixing-length viscosity, with the neighbours'
    viscosities ``nut`` and the particle's ``nua``, and the velocity gradient's
    sums vxx = sum_b (u_a - u_b) F dx / rho_b, vxz (u, dz), vzx (w, dx), vzz (w, dz)
    over the neighbours the viscous terms see; ``brk`` not None: the breaking
    switch, the artificial term scaled by 1 + brk[0] (B_a + B_b), the neighbours'
    breaker markers B in ``nut`` and the particle's in ``nua``): None or not at each call site, so every combination compiles to
    its own loop without those branches. Candidates are the contiguous index
    ranges of 2 reach + 1 cells of each cell row; the index runs unsigned
    (numba then skips the negative-index wraparound of every array access).
    """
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
            fp = (pra + pr[b]) * f
            acx += fp * dx
            acz += fp * dz
            if kgc_det_min is not None:
                scx += fp * (lxx[b] * dx + lxz[b] * dz)
                scz += fp * (lxz[b] * dx + lzz[b] * dz)
                if moment is not None:
                    fv = f * irho[b]
                    mxx += fv * dx * dx
                    mxz += fv * dx * dz
                    mzz += fv * dz * dz
            dvx = ua - u[b]
            dvz = wa - w[b]
            vx = dvx * dx + dvz * dz
            dc -= f * vx
            if alpha is not None:
                # branchless on the sign of v.x (about half the pairs approach: a branch on it
                # is mispredicted often); walls count unless free slip
                if wall_visc is not None or kind[b] != WALL:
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
            if nu is not None:
                if wall_visc is not None or kind[b] != WALL:
                    lam = -nu * (irhoa + irho[b]) * r2 * f / (r2 + eta2)
                    adx += lam * dvx
                    adz += lam * dvz
            if eddy is not None:
                if wall_visc is not None or kind[b] != WALL:
                    nub = nut[b] if kind[b] == FLUID else nua
                    lam = -(nua * irho[b] + nub * irhoa) * r2 * f / (r2 + eta2)
                    adx += lam * dvx
                    adz += lam * dvz
                    fi = f * irho[b]
                    vxx += fi * dvx * dx
                    vxz += fi * dvx * dz
                    vzx += fi * dvz * dx
                    vzz += fi * dvz * dz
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
    return acx, acz, dc, adx, adz, dd, mxx, mxz, mzz, scx, scz, gsx, gsz, vxx, vxz, vzx, vzz


@njit(cache=True)
def _contact(xa, za, un, wn, ua, wa, ax, az, contact, bed_x0, bed_dx, bed_z, x_left, x_right):
    """The wall contact safeguard of ``force_and_update``: both leapfrog levels and the
    position update's acceleration (ax, az) lose their component into the bed line or a
    side wall when closer than ``contact``."""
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
    return un, wn, ua, wa, ax, az


@njit(cache=True, parallel=True, error_model="numpy")
def force_and_update(S, kind, pid, cell_start, fluid_idx, nf, wall_idx, nw, SW, kind_w, pid_w,
                     stats, gx0, gz0, inv_cs, ncx, ncz, reach, h, m, g, c0, dt, dt_span, euler,
                     alpha, nu, delta, hydro_dg, kgc_det_min, moment, wall_visc,
                     contact, contact_top, bed_x0, bed_dx, bed_z, x_left, x_right, beta_coef=None,
                     renorm=None, eddy=None, brk=None):
    """One pair loop over the fluid (gather form) and the Verlet update, written to the work arrays.

    Wall contact safeguard (``contact`` > 0, m; the model passes dx/5): a fluid
    particle closer than ``contact`` to the bed line z_b(x) (``bed_x0``,
    ``bed_dx``, ``bed_z`` as in ``bed_at``; vertical distance) or to a side
    wall at ``x_left`` / ``x_right`` loses the velocity component into it, at
    both leapfrog levels (an inelastic no-penetration contact: it removes
    energy, never adds it; a repulsive force c0^2 / contact (1 - d/contact)^2
    was tried and launched the thin swash films of a beach). The fluid's
    lowest row sits dx/2 above a flat bed (0.25 dx and more on a lattice cut
    by a slope), so a settled flow never comes that close (bit for bit the
    same with and without: tests/sph/test_properties.py); the thin swash of
    a beach does (the flagship's runup R/d 0.511 -> 0.525). It acts where the
    wall particles' pressure, extrapolated from the fluid (Adami et al.
    2012), fails to hold a particle (the acceleration's part of the position
    update, 0.5 dt^2 a, loses its component into the wall too: without it a
    swash particle on Hansen & Svendsen's beach, pressed down for a few hundred
    steps, sank half a dx below the bed),
    as in a void of low pressure at the foot of an open or coupled buffer at
    low viscosity, through which particles otherwise sank into the bed.
    ``contact_top[ix]``: the highest bed in cell column ix plus ``contact``;
    a particle above it skips the bed lookup.

    Optional terms are None (absent: compiled out) or their parameter:
    ``alpha`` artificial viscosity (``beta_coef`` = 2 beta h^2: its quadratic
    term), ``nu`` laminar kinematic viscosity (m^2/s),
    ``delta`` density diffusion, ``hydro_dg`` = rho0 g / c0^2 for the
    hydrostatic correction of the diffusion (Fourtakas), ``renorm`` = rho0 g / c0^2
    for Antuono's renormalised-gradient correction instead (the buffer's
    hydrostatic gradient; rows GRX, GRZ), ``eddy`` = (l^2, nu0, w) the mixing-length
    viscosity nu_a = nu0 + l^2 |S_a| (w = 0) or nu0 + l^2 |omega_a| (w = 1; row
    NUT: the last step's, used in this step's viscous sums; this step's rate
    written for the next), ``brk`` = (r, kappa^2 g, level, d_min, memory) the
    breaking switch of the artificial viscosity (row NUT holds each particle's
    breaker marker B: 1 where |u_a| >= kappa sqrt(g max(level - z_b(x_a), d_min)),
    else the last step's B times exp(-dt / memory); the pair's alpha scaled by
    1 + r (B_a + B_b), r = (alpha_broken / alpha - 1) / 2), ``kgc_det_min`` the kernel-gradient
    correction (its determinant threshold). ``euler`` selects the Euler step,
    ``dt_span`` = dt_{n-1} + dt_n the leapfrog span. Wall particles are copied
    unchanged. ``stats[0, t]``, ``stats[1, t]`` receive |v|^2 and |dv/dt|^2 of
    the t-th fluid particle after the update.

    The fluid is cut into chunks of 64 particles run in parallel; the caller
    hands them out dynamically (``numba.set_parallel_chunksize(1)``), so a
    thread slowed by another process does not hold the other back.
    ``moment`` (1 or None): recompute the correction's moment matrix in this
    step (else carry L over; None without the correction); ``wall_visc`` (1 or
    None): the walls are at rest in the viscous terms (no slip; None: free
    slip). Both are flags of the compiled code, as the terms are: this
    function and its pair sums ``_pair_sums`` are compiled once per pattern
    and called from one place; error_model="numpy": a float
    division never raises (no division here can be by zero: r^2 + 0.01 h^2 > 0,
    rho > 0), which drops a test per pair.
    """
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
    diff_coef = 0.0
    if delta is not None:
        diff_coef = 2.0 * delta * h * c0 * m
    visc_coef = 0.0
    if alpha is not None:
        visc_coef = -alpha * c0 * h * 2.0
    fcm = fc * m
    decay = 1.0
    if brk is not None:
        decay = math.exp(-dt / brk[4])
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
                if renorm is not None:
                    SW[GRX, a] = 0.0
                    SW[GRZ, a] = -renorm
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
            sums = _pair_sums(xa, za, ua, wa, rhoa, irho[a], pr[a], ix, iz, x, z, u, w, rho, pr, irho,
                              lxx, lxz, lzz, kind, cell_start, ncx, ncz, reach, supp2, q2c, eta2,
                              visc_coef, alpha, nu, delta, hydro_dg, kgc_det_min, moment, wall_visc,
                              beta_coef, renorm, grx, grz, S[GRX, a], S[GRZ, a], eddy, nut, nut[a], brk)
            acx, acz, dc, adx, adz, dd, mxx, mxz, mzz, scx, scz, gsx, gsz, vxx, vxz, vzx, vzz = sums
            axx = lxx[a]
            axz = lxz[a]
            azz = lzz[a]
            if kgc_det_min is not None:
                # sum_b (...) F (L_a + L_b)/2 x_ab = (L_a sum_b (...) F x_ab + sum_b (...) F L_b x_ab) / 2
                cx = 0.5 * (axx * acx + axz * acz + scx)
                acz = 0.5 * (axz * acx + azz * acz + scz)
                acx = cx
            # totals
            acx = fcm * acx
            acz = fcm * acz - g
            dc = fcm * dc
            adx = fcm * adx
            adz = fcm * adz
            dd = fc * diff_coef * dd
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
                un, wn, ua, wa, ax_t, az_t = _contact(xa, za, un, wn, ua, wa, ax_t, az_t, contact,
                                                      bed_x0, bed_dx, bed_z, x_left, x_right)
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
            if renorm is not None:
                # the renormalised density gradient G_a (L_a as of this step), for the next step
                gsx *= -fcm
                gsz *= -fcm
                SW[GRX, a] = axx * gsx + axz * gsz
                SW[GRZ, a] = axz * gsx + azz * gsz
            else:
                SW[GRX, a] = 0.0
                SW[GRZ, a] = 0.0
            if eddy is not None:
                # the velocity gradient grad v_a (corrected by L_a) and the strain rate's
                # norm |S| = sqrt(2 S_ij S_ij), into this particle's viscosity for the next step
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
                d_loc = max(brk[2] - bed_and_slope(xa, bed_x0, bed_dx, bed_z)[0], brk[3])
                if un * un >= brk[1] * d_loc:
                    SW[NUT, a] = 1.0
                else:
                    SW[NUT, a] = S[NUT, a] * decay
            else:
                SW[NUT, a] = S[NUT, a]
            if kgc_det_min is not None:
                if moment is not None:
                    fm = fc * m
                    l1, l2, l3 = invert_moment(mxx * fm, mxz * fm, mzz * fm, kgc_det_min)
                    SW[LXX, a] = l1
                    SW[LXZ, a] = l2
                    SW[LZZ, a] = l3
                else:
                    SW[LXX, a] = axx
                    SW[LXZ, a] = axz
                    SW[LZZ, a] = azz
            else:
                SW[LXX, a] = 1.0
                SW[LXZ, a] = 0.0
                SW[LZZ, a] = 1.0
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
