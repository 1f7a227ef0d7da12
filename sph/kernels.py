"""Numba kernels of the near field: 2D vertical-plane weakly-compressible SPH (WCSPH).

Equations (x along the channel, z up; a = particle, b = neighbour; x_ab = x_a - x_b,
v_ab = v_a - v_b, r = |x_ab|, every particle has the same mass m = rho0 dx^2):

- Kernel: Wendland C2 in 2D (Wendland 1995, Adv. Comput. Math. 4,
  doi:10.1007/BF02123482), support 2h:
  W(q) = 7/(4 pi h^2) (1 - q/2)^4 (2 q + 1), q = r/h < 2. Its gradient is
  grad_a W_ab = -x_ab F_ab with F_ab = -(1/r) dW/dr = 35/(4 pi h^4) (1 - q/2)^3 >= 0
  (``kernel_f``), so no division by r is needed.
- Equation of state: Tait, p = B ((rho/rho0)^7 - 1), B = rho0 c0^2 / 7
  (Monaghan 1994, J. Comput. Phys. 110, doi:10.1006/jcph.1994.1034).
- Continuity: d rho_a/dt = sum_b m v_ab . grad_a W_ab = -m sum_b F_ab (v_ab . x_ab).
- Density diffusion (delta-SPH, optional): + 2 delta h c0 m sum_b (rho_b - rho_a - rho^H_ba) F_ab / rho_b
  over fluid neighbours (Molteni & Colagrossi 2009, Comput. Phys. Commun. 180,
  doi:10.1016/j.cpc.2008.12.004). rho^H_ba = rho0 g (z_a - z_b) / c0^2 is the
  hydrostatic density difference of the pair (Fourtakas, Vacondio, Rogers 2019,
  Int. J. Numer. Meth. Fluids 92?, and Fourtakas et al. 2019 Comput. Fluids 190,
  doi:10.1016/j.compfluid.2019.06.009), linearised in rho0 g dz / B (error below
  1e-4 of the term at h = 1.3 dx); 0 for the plain Molteni term. Antuono's form
  (Antuono, Colagrossi, Marrone & Molteni 2010, Comput. Phys. Commun. 181,
  doi:10.1016/j.cpc.2009.11.002) replaces rho^H_ba by the renormalised
  gradients, -(G_a + G_b) . x_ab / 2 with G_a = sum_b (rho_b - rho_a) L_a grad_a W_ab V_b
  over all neighbours (walls included), taken in the previous step's pair loop
  (rows GRX, GRZ): the term vanishes on any linear density field, at the free
  surface too; buffer particles carry the hydrostatic G = (0, -rho0 g / c0^2).
- Momentum: dv_a/dt = m sum_b (p_a/rho_a^2 + p_b/rho_b^2) F_ab L_ab x_ab + g
  + viscous terms, L_ab = (L_a + L_b)/2 the optional kernel-gradient correction
  (Bonet & Lok 1999, Comput. Methods Appl. Mech. Engrg. 180,
  doi:10.1016/S0045-7825(99)00051-1), L_a = (sum_b V_b F_ab x_ab x_ab^T)^-1,
  evaluated in a previous step's pair loop (one pair loop per step); wall
  particles carry the value of a perfect lattice. The pair force stays
  antisymmetric, so momentum is conserved and the bed carries the weight.
- Artificial viscosity (optional; Monaghan 1992, Annu. Rev. Astron. Astrophys. 30,
  doi:10.1146/annurev.aa.30.090192.002551): Pi_ab = -alpha c0 h mu_ab / rho_bar,
  mu_ab = v_ab.x_ab / (r^2 + 0.01 h^2) where v_ab.x_ab < 0; adds m Pi_ab F_ab x_ab.
- Laminar viscosity (optional; Morris, Fox & Zhu 1997, J. Comput. Phys. 136,
  doi:10.1006/jcph.1997.5776): adds -m nu (1/rho_a + 1/rho_b) r^2 F_ab / (r^2 + 0.01 h^2) v_ab.
- Mixing-length eddy viscosity (optional; Prandtl's mixing length, the form of
  Smagorinsky 1963 with the length set by the user, as the SPS closure of
  Dalrymple & Rogers 2006, Coastal Eng. 53, doi:10.1016/j.coastaleng.2005.10.004,
  with l = C_s dx): each particle's nu_a = nu0 + l^2 |S_a|, |S| = sqrt(2 S_ij S_ij)
  of the velocity gradient sum_b V_b (v_b - v_a) grad_a W_ab (corrected by L_a
  when the kernel-gradient correction is on), taken in the pair loop and used
  in the next step's (row NUT); the Morris operator with mu_a + mu_b =
  rho_a nu_a + rho_b nu_b adds -m (nu_a / rho_b + nu_b / rho_a) r^2 F_ab / (r^2 + 0.01 h^2) v_ab
  (a wall or buffer neighbour counts with nu_a).
- Walls and bed: boundary particles with the pressure extrapolated from the fluid
  (Adami, Hu & Adams 2012, J. Comput. Phys. 231, doi:10.1016/j.jcp.2012.05.005),
  p_w = (sum_f p_f W_wf + sum_f rho_f (g . x_wf) W_wf) / sum_f W_wf, g = (0, -g),
  clipped at 0 (a wall never pulls the fluid), and rho_w from the inverse EOS.
  Walls are at rest: the viscous terms see their zero velocity (no-slip) unless
  ``wall_viscosity`` is False (free slip).

Time integration: the three-level Verlet / leapfrog scheme used by SPHysics
(Gomez-Gesteira et al. 2012, Comput. Geosci. 48, doi:10.1016/j.cageo.2012.02.029)
with ONE pair loop per step:
  v^{n+1} = v^{n-1} + (dt_{n-1} + dt_n) (A_c^n + A_d^{n-1}),
  rho^{n+1} = rho^{n-1} + (dt_{n-1} + dt_n) (D_c^n + D_d^{n-1}),
  x^{n+1} = x^n + dt v^n + dt^2/2 A^n,
where _c are the conservative terms (pressure, gravity, velocity divergence)
at level n and _d the dissipative ones (viscosity, density diffusion) lagged to
level n-1. A leapfrog with the dissipative terms at level n is unstable
(the DuFort-Frankel trap: this blew up at Courant 0.25 here); lagged, they
act as a forward-Euler step over 2 dt on each branch, which is stable. Every
``euler_every`` steps (and whenever dt changes by more than 20 %) an Euler step
v^{n+1} = v^n + dt A^n couples the two leapfrog branches (its computational mode).

Neighbours: a cell-linked list of cells of side 2h, rebuilt each step by a
stable counting sort; all particle arrays are kept sorted by cell (row-major,
x fastest), so the three cells of a row are one contiguous index range. Pair
loops are in gather form (each particle writes only its own sums) and run with
``prange``. No fastmath: the conservation tests compare sums to round-off.

Open-boundary buffer particles (kind BUFFER) are neighbours of the fluid but
not integrated: the pair loop moves them by dt times their imposed velocity
and leaves the rest to ``model``'s between-step update (``openbc`` gives the
state they carry; ``open_measure``, ``open_convert`` and ``open_set_buffers``
at the end of this file do its per-step work).

Layout: state ``S[NV_STATE, capacity]`` (rows below, sorted), work
``SW[NV_WORK, capacity]`` (the next state, unsorted), ``kind`` and ``pid``
(persistent particle number) for both.
"""
import math

import numpy as np
from numba import njit, prange

# particle kinds (one int8 per slot)
FLUID, WALL, BUFFER, FREE = 0, 1, 2, 3
KIND_NAMES = ("fluid", "wall", "buffer", "free")

# state rows; the first NV_WORK are carried from step to step
# (GRX, GRZ: the renormalised density gradient of the last step, Antuono's diffusion only)
# (NUT: the particle's kinematic viscosity of the last step, the mixing-length model only, or
#  its breaker marker B in [0, 1], the breaking switch's; 0 on a new particle)
X, Z, U, W, RHO, U1, W1, RHO1, ADX, ADZ, DD, LXX, LXZ, LZZ, GRX, GRZ, NUT = range(17)
NV_WORK = 17
P, PR, IRHO = 17, 18, 19  # pressure, p/rho^2 and 1/rho, derived each step
NV_STATE = 20

# check() codes
OK, NOT_FINITE, LEFT_WALL, RIGHT_WALL, BED, DENSITY = 0, 1, 2, 3, 4, 5
CHECK_NAMES = ("ok", "not finite", "crossed the left wall", "crossed the right wall",
               "crossed the bed", "density out of range")

GAMMA = 7.0


# ---------------------------------------------------------------- pointwise helpers
@njit(cache=True)
def kernel_w(r, h):
    """Wendland C2 kernel in 2D, W(r) = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1), q = r/h < 2 (1/m^2)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return 7.0 / (4.0 * math.pi * h * h) * t2 * t2 * (2.0 * q + 1.0)


@njit(cache=True)
def kernel_f(r, h):
    """F(r) = -(1/r) dW/dr = 35/(4 pi h^4) (1 - q/2)^3 >= 0, so grad_a W_ab = -x_ab F (1/m^4)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return 35.0 / (4.0 * math.pi * h ** 4) * t * t * t


@njit(cache=True)
def tait_pressure(rho, rho0, b):
    """Tait equation of state p = B ((rho/rho0)^7 - 1) (Pa)."""
    s = rho / rho0
    s2 = s * s
    s3 = s2 * s
    return b * (s3 * s3 * s - 1.0)


@njit(cache=True)
def tait_density(p, rho0, b):
    """Inverse of ``tait_pressure``: rho = rho0 (p/B + 1)^(1/7) (kg/m^3)."""
    return rho0 * (p / b + 1.0) ** (1.0 / GAMMA)


@njit(cache=True)
def cell_of(x, z, gx0, gz0, inv_cs, ncx, ncz):
    """Cell (ix, iz) of a point, clamped to the grid (clamping only adds candidates)."""
    ix = int(math.floor((x - gx0) * inv_cs))
    iz = int(math.floor((z - gz0) * inv_cs))
    ix = 0 if ix < 0 else (ncx - 1 if ix >= ncx else ix)
    iz = 0 if iz < 0 else (ncz - 1 if iz >= ncz else iz)
    return ix, iz


@njit(cache=True)
def invert_moment(mxx, mxz, mzz, det_min):
    """Inverse (lxx, lxz, lzz) of the symmetric 2x2 moment matrix, or identity when det < det_min."""
    det = mxx * mzz - mxz * mxz
    if not det > det_min:
        return 1.0, 0.0, 1.0
    inv = 1.0 / det
    return mzz * inv, -mxz * inv, mxx * inv


# ---------------------------------------------------------------- neighbour list
@njit(cache=True, parallel=True)
def sort_by_cell(SW, kind_w, pid_w, n_slots, S, kind, pid, cell_start, perm, cellw,
                 fluid_idx, wall_idx, gx0, gz0, inv_cs, ncx, ncz, rho0, b_eos):
    """Counting-sort the work arrays by cell into the state arrays; return (n_used, n_fluid, n_wall).

    Free slots go to a last, virtual cell and so end up after every particle
    in use: the free-slot list is the tail [n_used, capacity). ``cell_start``
    (ncx*ncz + 2) receives the start of each cell; fluid and buffer particles
    get their pressure from the EOS; ``fluid_idx`` lists fluid and buffer
    particles (the ones that move), ``wall_idx`` the wall particles, both in
    sorted order. The counting is serial (a prefix sum); the scatter of the
    rows (one row per thread) and the pressure pass run in parallel.
    """
    ncell = ncx * ncz
    for c in prange(ncell + 2):
        cell_start[c] = 0
    for i in prange(n_slots):
        if kind_w[i] == FREE:
            cellw[i] = ncell
        else:
            ix, iz = cell_of(SW[X, i], SW[Z, i], gx0, gz0, inv_cs, ncx, ncz)
            cellw[i] = iz * ncx + ix
    for i in range(n_slots):
        cell_start[cellw[i]] += 1
    for c in range(ncell):  # inclusive prefix: cell_start[c] = the end of cell c
        cell_start[c + 1] += cell_start[c]
    # destination of each i, stable: from the end of its cell backwards, which leaves
    # cell_start[c] at the start of cell c (no cursor array)
    for i in range(n_slots - 1, -1, -1):
        c = cellw[i]
        cell_start[c] -= 1
        perm[i] = cell_start[c]
    nv = SW.shape[0]
    for v in prange(nv + 1):
        if v < nv:
            for i in range(n_slots):
                S[v, perm[i]] = SW[v, i]
        else:
            for i in range(n_slots):
                k = perm[i]
                kind[k] = kind_w[i]
                pid[k] = pid_w[i]
    n_used = cell_start[ncell]
    nf = 0
    nw = 0
    for k in range(n_used):
        if kind[k] == WALL:
            wall_idx[nw] = k
            nw += 1
        else:
            fluid_idx[nf] = k
            nf += 1
    for t in prange(nf):
        k = fluid_idx[t]
        p = tait_pressure(S[RHO, k], rho0, b_eos)
        ir = 1.0 / S[RHO, k]
        S[P, k] = p
        S[PR, k] = p * ir * ir
        S[IRHO, k] = ir
    cell_start[ncell + 1] = n_slots
    return n_used, nf, nw


# ---------------------------------------------------------------- walls (Adami et al. 2012)
@njit(cache=True, parallel=True)
def wall_pressure(S, kind, pid, cell_start, wall_idx, nw, gx0, gz0, inv_cs, ncx, ncz, reach, h, g,
                  rho0, b_eos, SW, kind_w, pid_w, buf_walls, mid, fluid_idx, nf, col_wet):
    """Pressure and density of every wall particle, extrapolated from the fluid (Adami et al. 2012).

    The buffer particles of an open side count as fluid here where
    ``buf_walls[side]`` is set (the model sets it in subcritical flow, where the
    buffer's hydrostatic column continues the fluid's) and not otherwise (in
    supercritical inflow the buffer's state can differ wholly from the water
    next to it: a 2 m/s jet into still water raises a water-hammer pressure
    rho c0 u there that a bed averaged with the jet's hydrostatic pressure does
    not hold up). Buffer particles left of ``mid`` belong to the left side.
    Walls do not move: each is also copied unchanged into the work arrays
    (``SW``, ``kind_w``, ``pid_w``) that the pair loop fills for the fluid.
    A wall whose cell columns (2 reach + 1 of them) hold no moving particle
    (``fluid_idx[:nf]``) is dry without its gather: ``col_wet`` (ncx + 1) counts
    the wet columns cumulatively. On a beach most of the bed is dry most of
    the time (the coupled flagship's first 2 s, before the wave reaches the beach: the wall
    pass 8.5 -> 6.8 s of 58 s, one thread).
    """
    supp2 = 4.0 * h * h
    x = S[X]
    z = S[Z]
    for c in range(ncx + 1):
        col_wet[c] = 0
    for t in range(nf):
        ix = int(math.floor((x[fluid_idx[t]] - gx0) * inv_cs))
        col_wet[1 + (0 if ix < 0 else (ncx - 1 if ix >= ncx else ix))] = 1
    for c in range(ncx):
        col_wet[c + 1] += col_wet[c]
    for t in prange(nw):
        a = wall_idx[t]
        xa = x[a]
        za = z[a]
        ix, iz = cell_of(xa, za, gx0, gz0, inv_cs, ncx, ncz)
        sw = 0.0
        sp = 0.0
        wet = col_wet[min(ix + reach, ncx - 1) + 1] > col_wet[max(ix - reach, 0)]
        for jz in range(max(iz - reach, 0), min(iz + reach + 1, ncz) if wet else 0):
            row = jz * ncx
            b0 = np.uint64(cell_start[row + max(ix - reach, 0)])
            b1 = np.uint64(cell_start[row + min(ix + reach, ncx - 1) + 1])
            for b in range(b0, b1):
                kb = kind[b]
                if kb != FLUID:
                    if kb != BUFFER:
                        continue
                    if not buf_walls[0 if x[b] < mid else 1]:
                        continue
                dx = xa - x[b]
                dz = za - z[b]
                r2 = dx * dx + dz * dz
                if r2 >= supp2:
                    continue
                wk = kernel_w(math.sqrt(r2), h)
                sw += wk
                sp += (S[P, b] + S[RHO, b] * g * (z[b] - za)) * wk
        pw = sp / sw if sw > 0.0 else 0.0
        if pw > 0.0:
            rw = tait_density(pw, rho0, b_eos)
        else:  # dry or in tension: rho0 exactly, without the fractional power
            pw = 0.0
            rw = rho0
        S[P, a] = pw
        S[RHO, a] = rw
        S[PR, a] = pw / (rw * rw)
        S[IRHO, a] = 1.0 / rw
        for v in range(NV_WORK):
            SW[v, a] = S[v, a]
        kind_w[a] = kind[a]
        pid_w[a] = pid[a]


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
                     alpha, nu, delta, hydro_dg, kgc_det_min, kgc_update, wall_viscosity,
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
    ``kgc_update``: recompute the correction's moment matrix in this step
    (else carry L over). The pair sums are ``_pair_sums``, compiled once per
    (kgc_update, wall_viscosity) pattern; error_model="numpy": a float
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
    moment = kgc_det_min is not None and kgc_update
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
                # open-boundary buffer (issue 5): moves with its column's velocity (U1: the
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
            if moment:
                if wall_viscosity:
                    sums = _pair_sums(xa, za, ua, wa, rhoa, irho[a], pr[a], ix, iz, x, z, u, w, rho, pr,
                                      irho, lxx, lxz, lzz, kind, cell_start, ncx, ncz, reach, supp2,
                                      q2c, eta2, visc_coef, alpha, nu, delta, hydro_dg, kgc_det_min,
                                      1, 1, beta_coef, renorm, grx, grz,
                                      S[GRX, a], S[GRZ, a], eddy, nut, nut[a], brk)
                else:
                    sums = _pair_sums(xa, za, ua, wa, rhoa, irho[a], pr[a], ix, iz, x, z, u, w, rho, pr,
                                      irho, lxx, lxz, lzz, kind, cell_start, ncx, ncz, reach, supp2,
                                      q2c, eta2, visc_coef, alpha, nu, delta, hydro_dg, kgc_det_min,
                                      1, None, beta_coef, renorm, grx, grz,
                                      S[GRX, a], S[GRZ, a], eddy, nut, nut[a], brk)
            else:
                if wall_viscosity:
                    sums = _pair_sums(xa, za, ua, wa, rhoa, irho[a], pr[a], ix, iz, x, z, u, w, rho, pr,
                                      irho, lxx, lxz, lzz, kind, cell_start, ncx, ncz, reach, supp2,
                                      q2c, eta2, visc_coef, alpha, nu, delta, hydro_dg, kgc_det_min,
                                      None, 1, beta_coef, renorm, grx, grz,
                                      S[GRX, a], S[GRZ, a], eddy, nut, nut[a], brk)
                else:
                    sums = _pair_sums(xa, za, ua, wa, rhoa, irho[a], pr[a], ix, iz, x, z, u, w, rho, pr,
                                      irho, lxx, lxz, lzz, kind, cell_start, ncx, ncz, reach, supp2,
                                      q2c, eta2, visc_coef, alpha, nu, delta, hydro_dg, kgc_det_min,
                                      None, None, beta_coef, renorm, grx, grz,
                                      S[GRX, a], S[GRZ, a], eddy, nut, nut[a], brk)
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
                if moment:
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


# ---------------------------------------------------------------- checks
@njit(cache=True)
def bed_and_slope(x, bed_x0, bed_dx, bed_z):
    """(z_b(x), dz_b/dx): linear between the tabulated points, constant (slope 0) beyond."""
    r = (x - bed_x0) / bed_dx
    n = bed_z.shape[0]
    if r <= 0.0:
        return bed_z[0], 0.0
    if r >= n - 1:
        return bed_z[n - 1], 0.0
    i = int(r)
    f = r - i
    return (1.0 - f) * bed_z[i] + f * bed_z[i + 1], (bed_z[i + 1] - bed_z[i]) / bed_dx


@njit(cache=True)
def bed_at(x, bed_x0, bed_dx, bed_z):
    """Bed elevation z_b(x), linear between the tabulated points, constant beyond."""
    return bed_and_slope(x, bed_x0, bed_dx, bed_z)[0]


@njit(cache=True)
def check_state(S, kind, n_used, x_left, x_right, wall_left, wall_right, bed_x0, bed_dx, bed_z,
                tol, rho_lo, rho_hi):
    """First fluid particle that is not finite, beyond a wall or the bed, or out of density range.

    Returns (index, code) with code in OK, NOT_FINITE, LEFT_WALL, RIGHT_WALL,
    BED, DENSITY; (-1, OK) when all is well. A particle counts as beyond a
    wall when its centre lies more than ``tol`` past the wall surface.
    """
    for a in range(n_used):
        if kind[a] == WALL:
            continue
        xa = S[X, a]
        za = S[Z, a]
        if not (math.isfinite(xa) and math.isfinite(za) and math.isfinite(S[U, a])
                and math.isfinite(S[W, a]) and math.isfinite(S[RHO, a])):
            return a, NOT_FINITE
        if wall_left and xa < x_left - tol:
            return a, LEFT_WALL
        if wall_right and xa > x_right + tol:
            return a, RIGHT_WALL
        if za < bed_at(xa, bed_x0, bed_dx, bed_z) - tol:
            return a, BED
        r = S[RHO, a]
        if r < rho_lo or r > rho_hi:
            return a, DENSITY
    return -1, OK


# ---------------------------------------------------------------- columns (free surface, depth, velocity)
@njit(cache=True)
def _column_point(xc, zc, S, kind, cell_start, gx0, gz0, inv_cs, ncx, ncz, reach, h, m,
                  x_left, x_right, mirror_left, mirror_right):
    """SPH density sum_b m W and Shepard sums (sum V W, sum V u W) of the fluid at (xc, zc).

    Fluid particles within 2h of a side wall are mirrored across it (a vertical
    wall is a plane of symmetry), so the sum is complete up to the wall.
    """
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
def _sample_line(xs_k, zb_k, z_top, dz, S, kind, cell_start, gx0, gz0, inv_cs, ncx, ncz, reach, h, m,
                 rho0, x_left, x_right, mirror_left, mirror_right):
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
    r_prev, sv, su = _column_point(xc, z0, S, kind, cell_start, gx0, gz0, inv_cs, ncx, ncz,
                                   reach, h, m, x_left, x_right, mirror_left, mirror_right)
    u_prev = su / sv if sv > 0.0 else 0.0
    if r_prev > thr:
        seg_lo = z0
        u_lo = u_prev
    for j in range(1, n):
        zc = z0 + j * dz
        rr, sv, su = _column_point(xc, zc, S, kind, cell_start, gx0, gz0, inv_cs, ncx, ncz,
                                   reach, h, m, x_left, x_right, mirror_left, mirror_right)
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
def sample_columns(xs, zb, z_top, dz, S, kind, cell_start, gx0, gz0, inv_cs, ncx, ncz, reach, h, m,
                   rho0, x_left, x_right, mirror_left, mirror_right, out_eta, out_depth, out_u):
    """Free surface, depth and depth-mean velocity on vertical lines x = xs[k].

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
        out_eta[k], out_depth[k], out_u[k] = _sample_line(
            xs[k], zb[k], z_top, dz, S, kind, cell_start, gx0, gz0, inv_cs, ncx, ncz, reach, h, m,
            rho0, x_left, x_right, mirror_left, mirror_right)


@njit(cache=True)
def column_pressure_surface(xc, zb, depth, S, kind, cell_start, gx0, gz0, inv_cs, ncx, ncz, reach, h,
                            m, rho0, g):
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


# ---------------------------------------------------------------- open boundaries (issue 5): between steps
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
def open_convert(S, kind, pid, n_used, free_ids, n_free, is_open, x_b, mid, wb, dx, layers, zb_b, h_b,
                 acc, n_in, n_out, add_x, add_z, add_side, band_lo, band_hi, acc_clip, room=ROOM_MIN,
                 u_b=None):
    """Conversions, deletions and creations of the open sides (``model._open_update`` steps 3-5).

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
    (room 0.6 dx: -0.105) against +0.089 without (issue 5: within 0.1). Without the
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


@njit(cache=True)
def open_measure(is_open, xm, zbm, z_cap, z_ceiling, dz, S, kind, cell_start, gx0, gz0, inv_cs, ncx,
                 ncz, reach, h, m, rho0, g, x_left, x_right, wgt, h_i, u_i, dsurf, use_dsurf,
                 by_volume, vol_scale, vol_offset):
    """The inside state of each open side on its measuring line x = xm[s], relaxed by weight wgt[s].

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
            eta, depth, u = _sample_line(xm[s], zbm[s], zt, dz, S, kind, cell_start, gx0, gz0, inv_cs,
                                         ncx, ncz, reach, h, m, rho0, x_left, x_right, not is_open[0],
                                         not is_open[1])
            if zt < z_ceiling and eta > zt - 2.0 * dz:
                eta, depth, u = _sample_line(xm[s], zbm[s], z_ceiling, dz, S, kind, cell_start, gx0,
                                             gz0, inv_cs, ncx, ncz, reach, h, m, rho0, x_left, x_right,
                                             not is_open[0], not is_open[1])
        h_i[s] += w * (depth - h_i[s])
        u_i[s] += w * (u - u_i[s])
        if use_dsurf and depth > 0.0:
            eta_p = column_pressure_surface(xm[s], zbm[s], depth, S, kind, cell_start, gx0, gz0,
                                            inv_cs, ncx, ncz, reach, h, m, rho0, g)
            if math.isfinite(eta_p):
                raw = eta - eta_p
                if math.isfinite(dsurf[s]):
                    dsurf[s] += w * (raw - dsurf[s])
                else:
                    dsurf[s] = raw
