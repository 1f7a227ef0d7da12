"""Numba kernels of the far field: one finite-volume stage, boundaries, a full SSP-RK step.

Scheme (per stage, one fused pass over the faces):

1. MUSCL reconstruction with a limiter of the depth h, the surface
   eta = h + z_b and the velocity u = hu/h; a dry cell (h <= h_dry) is
   reconstructed at first order with u = 0. The bed at a face is
   z = eta - h of the same side.
2. Hydrostatic reconstruction (Audusse, Bouchut, Bristeau, Klein & Perthame
   2004, SIAM J. Sci. Comput. 25, doi:10.1137/S1064827503431090): at the face
   z* = max(z_l, z_r), h*_{l,r} = max(0, eta_{l,r} - z*). The flux F(q*_l, q*_r)
   is corrected on each side by g/2 (h_side^2 - h*_side^2) and each cell gets the
   centred second-order bed source -g h_i (d eta_i - d h_i) / dx. Lake at rest,
   shorelines included, is an exact steady state; h stays >= 0 under the CFL
   condition max|s| dt / dx <= 1/2 per stage.
3. Numerical flux of ``riemann.py`` (HLL by default).
4. Optional Manning friction, semi-implicit, split after the Runge-Kutta
   stages: hu <- hu / (1 + dt g n^2 |u| / h^(4/3)) with |u| and h of the new
   state (first order in time, like friction applied stage by stage, and
   unconditionally stable); with ``manning_n=None`` numba compiles a
   specialisation without it (absent costs nothing). Kept out of the stage
   so that the stage's update pass stays vectorised (the power is scalar).

Time integration: strong-stability-preserving Runge-Kutta in Shu-Osher form
(Gottlieb, Shu & Tadmor 2001, SIAM Rev. 43, doi:10.1137/S003614450036757X),
order 1 (Euler), 2 (Heun) or 3. The mass crossing each boundary is accumulated
with the scheme's effective weights, so the ledger closes to round-off.

Layout: q[0] = h, q[1] = hu on ``n + 2 NG`` cells, NG = 2 ghost cells per side.
"""
import math

import numpy as np
from numba import njit

from .riemann import (REGIME_NAMES, SUBCRITICAL_INFLOW, SUBCRITICAL_OUTFLOW, SUPERCRITICAL_INFLOW,
                      SUPERCRITICAL_OUTFLOW, depth_from_discharge, invariants,
                      limited_slope, numerical_flux, regime,
                      state_from_invariants)

from .layout import (BOUNDARY_KINDS, DISCHARGE, EXTERNAL, H, HU, LEVEL, NG, OPEN,
                     WALL, WAVE)
from .dispersion import sgn_source
# Wave kinds for WAVE boundaries: params = [kind, amplitude, crest|period, h0, ...]
SOLITARY, SINE, CNOIDAL = 0, 1, 2
N_HARMONICS = 12  # cnoidal waves: Fourier harmonics kept of eta(t)
N_PARAMS = 12 + 2 * N_HARMONICS
# the last slots of a WAVE side's params: a velocity offset into the domain (m/s) added to the
# incident wave, which the model sets once a period to hold the side's mean inflow at zero
# (``zero_mean_flux``), the volume come in at the last such update (m^2) and the next one's time;
# before them the duration of the wave's start-up ramp (s; 0: none, ``Wave.ramp``)
P_UOFF = N_PARAMS - 1
P_VPREV = N_PARAMS - 2
P_TNEXT = N_PARAMS - 3
P_RAMP = N_PARAMS - 4

# Shu-Osher coefficients: stage k computes  q_k = a_k q_0 + b_k (q_{k-1} + dt L(q_{k-1}))
# at time t + c_k dt; w_k is the weight of stage k's fluxes in the full step.


@njit(cache=True)
def ssp_coefficients(order):
    """(a, b, c, w) of the SSP Runge-Kutta scheme of order 1, 2 or 3 in Shu-Osher form."""
    if order == 1:
        return np.array([0.0]), np.array([1.0]), np.array([0.0]), np.array([1.0])
    if order == 2:
        return (np.array([0.0, 0.5]), np.array([1.0, 0.5]), np.array([0.0, 1.0]),
                np.array([0.5, 0.5]))
    # a_3 = 1 - fl(2/3) is exact (Sterbenz), so a_3 + b_3 == 1 exactly; with
    # a_3 = fl(1/3) the sum is 1 - 2^-54 and a closed basin loses that fraction
    # of its volume every step.
    b3 = 2.0 / 3.0
    return (np.array([0.0, 0.75, 1.0 - b3]), np.array([1.0, 0.25, b3]),
            np.array([0.0, 1.0, 0.5]), np.array([0.25 * b3, 0.25 * b3, b3]))


# Ledger slots
# L_MOST_NEGATIVE: the most negative depth any stage produced before clipping
# (0 when none did): round-off only, or the step would have been retried.
# L_E_LEFT / L_E_RIGHT: energy brought in through each side, the face mass flux
# times the Bernoulli head u^2/2 + g (h + z_b) of the boundary (ghost) state.
L_IN_LEFT, L_IN_RIGHT, L_CLIPPED, L_MOM_LEFT, L_MOM_RIGHT, L_MOST_NEGATIVE = 0, 1, 2, 3, 4, 5
L_E_LEFT, L_E_RIGHT = 6, 7
N_LEDGER = 8


@njit(cache=True, inline="always")
def cell_velocity(h, hu, h_dry):
    """Velocity u = hu/h of a wet cell, 0 in a dry one (h <= h_dry)."""
    return hu / h if h > h_dry else 0.0


N_SCRATCH = 9  # u, eta, slopes of h, eta, u; face fluxes F_h, F_hu (left side), F_hu (right side); speeds


@njit(cache=True)
def stage(h, hu, zb, q0, out, coef, dt, grid, scheme, face_flux, scratch, source):
    """One Shu-Osher stage: q_out = a q0 + b (q + dt L(q)) on the interior cells.

    ``q0`` = (h0, hu0), ``out`` = (h_out, hu_out), ``coef`` = (a, b), ``grid`` = (dx, g,
    h_dry), ``scheme`` = (limiter, flux).

    Three passes, each branch-free on the data and indexed with non-negative
    offsets from the loop counter so that LLVM vectorises them: cell values and
    limited slopes; fluxes at the faces; the update. ``scratch`` is a
    (N_SCRATCH, n_tot) array. ``face_flux[0:2]`` receive the mass flux through
    the left and right boundary faces, ``face_flux[2:4]`` the momentum flux,
    ``face_flux[4]`` the volume added by clipping round-off negative depths to
    zero, ``face_flux[5]`` the most negative depth before clipping. Returns the
    largest wave speed met at a face. ``source`` is None or an extra momentum
    source per cell (m^2/s^2, e.g. the dispersive term), added explicitly.
    """
    h0, hu0 = q0
    h_out, hu_out = out
    a, b = coef
    dx, g, h_dry = grid
    limiter, flux = scheme
    n_tot = h.shape[0]
    u = scratch[0]
    e = scratch[1]
    sh = scratch[2]
    se = scratch[3]
    su = scratch[4]
    f_h = scratch[5]
    f_ql = scratch[6]
    f_qr = scratch[7]
    speed = scratch[8]
    # pass 1: velocity, surface; slopes (first order in dry cells)
    for i in range(n_tot):
        hi = h[i]
        wet = hi > h_dry
        u[i] = hu[i] / (hi if wet else 1.0) if wet else 0.0
        e[i] = hi + zb[i]
    for k in range(n_tot - 2):
        wet = 1.0 if h[k + 1] > h_dry else 0.0
        sh[k + 1] = wet * limited_slope(h[k + 1] - h[k], h[k + 2] - h[k + 1], limiter)
        se[k + 1] = wet * limited_slope(e[k + 1] - e[k], e[k + 2] - e[k + 1], limiter)
        su[k + 1] = wet * limited_slope(u[k + 1] - u[k], u[k + 2] - u[k + 1], limiter)
    # pass 2: face j = k + NG between cells j-1 = k + 1 and j = k + 2
    for k in range(n_tot - 2 * NG + 1):
        hf_l = h[k + 1] + 0.5 * sh[k + 1]
        ef_l = e[k + 1] + 0.5 * se[k + 1]
        uf_l = u[k + 1] + 0.5 * su[k + 1]
        hf_r = h[k + 2] - 0.5 * sh[k + 2]
        ef_r = e[k + 2] - 0.5 * se[k + 2]
        uf_r = u[k + 2] - 0.5 * su[k + 2]
        z_l = ef_l - hf_l
        z_r = ef_r - hf_r
        z_face = z_l if z_l > z_r else z_r
        hs_l = ef_l - z_face
        hs_l = hs_l if hs_l > 0.0 else 0.0
        hs_r = ef_r - z_face
        hs_r = hs_r if hs_r > 0.0 else 0.0
        fh, fq, sp = numerical_flux(hs_l, uf_l, hs_r, uf_r, g, flux)
        f_h[k + 2] = fh
        f_ql[k + 2] = fq + 0.5 * g * (hf_l * hf_l - hs_l * hs_l)
        f_qr[k + 2] = fq + 0.5 * g * (hf_r * hf_r - hs_r * hs_r)
        speed[k + 2] = sp
    # pass 3: update of interior cell i = k + NG (left face k + 2, right face k + 3)
    inv_dx = 1.0 / dx
    bdt = b * dt * inv_dx
    for k in range(n_tot - 2 * NG):
        i = k + 2
        # a + b = 1 exactly (ssp_coefficients): a q0 + b q is written q0 + b (q - q0)
        # so that rounding acts on the increment; the form a q0 + b q drifts a
        # closed basin's volume by ~5e-18 per SSP-RK3 step (1e-12 after 2e5 steps)
        hn = h0[i] + b * (h[i] - h0[i]) + bdt * (f_h[i] - f_h[i + 1])
        qn = (hu0[i] + b * (hu[i] - hu0[i])
              + bdt * (f_qr[i] - f_ql[i + 1] - g * h[i] * (se[i] - sh[i])))
        if source is not None:
            qn += b * dt * source[i]
        h_out[i] = hn
        hu_out[i] = 0.0 if hn <= h_dry else qn
    # round-off negative depths: clip and book the volume; speeds
    clipped = 0.0
    most_negative = 0.0
    s_max = 0.0
    for i in range(NG, n_tot - NG):
        hn = h_out[i]
        if hn < 0.0:
            if hn < most_negative:
                most_negative = hn
            clipped -= hn * dx
            h_out[i] = 0.0
    for j in range(NG, n_tot - NG + 1):
        if speed[j] > s_max:
            s_max = speed[j]
    face_flux[0] = f_h[NG]
    face_flux[1] = f_h[n_tot - NG]
    face_flux[2] = f_qr[NG]
    face_flux[3] = f_ql[n_tot - NG]
    face_flux[4] = clipped
    face_flux[5] = most_negative
    return s_max


@njit(cache=True)
def incident_wave(params, t, g):
    """Surface elevation and depth-mean velocity (eta, u) of the incident wave at the boundary.

    params = [kind, amplitude, crest | period, h0, x_boundary, direction, ...]
    Solitary: the exact Serre-Green-Naghdi solitary wave (Serre 1953; Rayleigh
    1876), eta = a sech^2(k (x - x_crest - c t)), c = sqrt(g (h0 + a)),
    k = sqrt(3 a / (4 h0^2 (h0 + a))), u = c eta / (h0 + eta), travelling in
    ``direction`` (+1 towards +x). Sine: eta = a sin(2 pi t / T) with, when
    params[6] holds the model's linear phase speed c_p at that period (a
    dispersive model), the linear velocity u = c_p eta / h0, or else the
    shallow-water simple wave u = 2 (sqrt(g (h0 + eta)) - sqrt(g h0)).
    Cnoidal: eta(t) from its Fourier harmonics (``terms.cnoidal_series``),
    u = c eta / (h0 + eta) with the cnoidal celerity c.
    The incoming invariant built from a velocity that does not match the
    model's own dispersion makes the boundary see part of its own wave as
    reflected: the generated amplitude then comes out 2 c0 / (c0 + c_p)
    times too large (19 % at kh = 2). params[P_UOFF], a velocity into the
    domain, is added to u (the model's mean-flux control; 0 by default).
    With params[P_RAMP] = T_r > 0 the wave (eta and u, not the offset) is
    multiplied by (1 - cos(pi t / T_r)) / 2 until t = T_r (``Wave.ramp``).
    """
    eta, u = _incident(params, t, g)
    r = ramp_factor(params[P_RAMP], t)
    return eta * r, u * r + params[5] * params[P_UOFF]


@njit(cache=True, inline="always")
def ramp_factor(t_r, t):
    """(1 - cos(pi t / t_r)) / 2 until t = t_r, then 1 (t_r <= 0: 1): a boundary's smooth start."""
    if t_r > 0.0 and t < t_r:
        return 0.5 * (1.0 - math.cos(math.pi * max(t, 0.0) / t_r))
    return 1.0


@njit(cache=True)
def _incident(params, t, g):
    """``incident_wave`` without the mean-flux offset."""
    kind = int(params[0])
    a = params[1]
    h0 = params[3]
    direction = params[5]
    if kind == SOLITARY:
        c = math.sqrt(g * (h0 + a))
        k = math.sqrt(3.0 * a / (4.0 * h0 * h0 * (h0 + a)))
        xi = direction * (params[4] - params[2]) - c * t
        arg = k * xi
        if abs(arg) > 300.0:
            return 0.0, 0.0
        sech = 1.0 / math.cosh(arg)
        eta = a * sech * sech
        return eta, direction * c * eta / (h0 + eta)
    if kind == CNOIDAL:
        # params[8 + 2 (n - 1)], params[9 + 2 (n - 1)]: cos and sin coefficients of harmonic n
        # of the wave's eta(t) (``terms.cnoidal_series``), params[6] its celerity, params[7] the
        # number of harmonics; u from the permanent wave's mass balance, as for the solitary wave
        w = 2.0 * math.pi * t / params[2]
        eta = 0.0
        for n in range(int(params[7])):
            eta += params[8 + 2 * n] * math.cos((n + 1) * w) + params[9 + 2 * n] * math.sin((n + 1) * w)
        return eta, direction * params[6] * eta / (h0 + eta)
    eta = a * math.sin(2.0 * math.pi * t / params[2])
    if params[6] > 0.0:
        return eta, direction * params[6] * eta / h0
    return eta, direction * 2.0 * (math.sqrt(g * max(h0 + eta, 0.0)) - math.sqrt(g * h0))


@njit(cache=True)
def boundary_state(kind, side, h_i, u_i, zb_b, params, t, g):
    """Depth and velocity (h_b, u_b) imposed at one boundary, and the regime used.

    side = -1 (left) or +1 (right): the outward normal. Every open kind goes
    through the same Riemann-invariant mechanism (DESIGN.md, founding talk):
    the outgoing invariant w_out = u_n + 2c comes from the inside cell, the
    incoming w_in = u_n - 2c from the boundary data; supercritical outflow
    takes both from inside, supercritical inflow imposes both.
    """
    un_i = side * u_i
    w_out, _ = invariants(h_i, un_i, g)
    reg = regime(h_i, un_i, g)
    if reg == SUPERCRITICAL_OUTFLOW and kind != EXTERNAL:
        return h_i, u_i, reg
    if kind == OPEN:
        # params = [h_still, u_still]
        h_s = params[0]
        un_s = side * params[1]
        if reg == SUPERCRITICAL_INFLOW:
            return h_s, params[1], reg
        _, w_in = invariants(h_s, un_s, g)
        hb, unb = state_from_invariants(w_out, w_in, g)
        return hb, side * unb, reg
    if kind == DISCHARGE:
        # params = [q, level (NaN: none)], q ramped up over params[P_RAMP] (``Discharge.ramp``)
        q = params[0] * ramp_factor(params[P_RAMP], t)
        q_n = side * q
        lev = params[1]
        if q_n < 0.0 and not math.isnan(lev):
            # inflow data (q, level): when they are supercritical both characteristics
            # enter and both are imposed, unless the water inside is deeper than the
            # conjugate depth of the data (Belanger): the jump is then pushed onto
            # the inlet, which is drowned and subcritical.
            hd = max(lev - zb_b, 0.0)
            if hd > 0.0:
                ud = q / hd
                fr2 = ud * ud / (g * hd)
                conjugate = 0.5 * hd * (math.sqrt(1.0 + 8.0 * fr2) - 1.0)
                drowned = reg <= SUBCRITICAL_OUTFLOW and h_i > conjugate
                if fr2 > 1.0 and not drowned:
                    return hd, ud, SUPERCRITICAL_INFLOW
        if reg == SUPERCRITICAL_INFLOW and not math.isnan(lev):
            hb = max(lev - zb_b, 0.0)
            return hb, (q / hb if hb > 0.0 else 0.0), reg
        hb = depth_from_discharge(q_n, w_out, g)
        return hb, (q / hb if hb > 0.0 else 0.0), reg
    if kind == LEVEL:
        # params = [level]
        hb = max(params[0] - zb_b, 0.0)
        if reg == SUPERCRITICAL_INFLOW:
            return hb, u_i, reg
        unb = w_out - 2.0 * math.sqrt(g * hb)
        return hb, side * unb, reg
    if kind == WAVE:
        eta_in, u_in = incident_wave(params, t, g)
        h_in = max(params[3] + eta_in, 0.0)
        if reg == SUPERCRITICAL_INFLOW:
            return h_in, u_in, reg
        _, w_in = invariants(h_in, side * u_in, g)
        hb, unb = state_from_invariants(w_out, w_in, g)
        return hb, side * unb, reg
    if kind == EXTERNAL:
        # params = [w_in, h_ext, u_ext]: the incoming invariant set by a coupler,
        # and the full outside state for supercritical inflow.
        if reg == SUPERCRITICAL_OUTFLOW:
            return h_i, u_i, reg
        if reg == SUPERCRITICAL_INFLOW:
            return params[1], params[2], reg
        hb, unb = state_from_invariants(w_out, params[0], g)
        return hb, side * unb, reg
    return h_i, -u_i, reg  # not reached (walls are mirrored in fill_ghosts)


@njit(cache=True)
def fill_ghosts(h, hu, zb, kinds, params, t, g, h_dry, regimes):
    """Fill the NG ghost cells of both sides from the boundary kinds and data.

    Walls mirror the interior (h, -hu, z_b): the mass flux through the wall face
    is then exactly zero. Other kinds set both ghost cells to the boundary
    state of ``boundary_state`` over the bed of the last interior cell.
    """
    n_tot = h.shape[0]
    for s in range(2):
        side = -1.0 if s == 0 else 1.0
        i_in = NG if s == 0 else n_tot - NG - 1
        kind = kinds[s]
        if kind == WALL:
            for k in range(NG):
                src = i_in + k if s == 0 else i_in - k
                dst = i_in - 1 - k if s == 0 else i_in + 1 + k
                h[dst] = h[src]
                hu[dst] = -hu[src]
                zb[dst] = zb[src]
            regimes[s] = -1
            continue
        u_i = cell_velocity(h[i_in], hu[i_in], h_dry)
        hb, ub, reg = boundary_state(kind, side, h[i_in], u_i, zb[i_in], params[s], t, g)
        regimes[s] = reg
        for k in range(NG):
            dst = i_in - 1 - k if s == 0 else i_in + 1 + k
            h[dst] = hb
            hu[dst] = hb * ub
            zb[dst] = zb[i_in]


@njit(cache=True)
def max_wave_speed(h, hu, h_dry):
    """max(|u| + sqrt(g h)) / sqrt(g) over the cells and the ghosts, without the factor sqrt(g).

    The ghosts hold the boundary states, whose waves cross the first faces: a
    discharge entering a dry channel moves at the inflow's speed from the first step.
    """
    s = 0.0
    for i in range(h.shape[0]):
        hi = h[i]
        if hi > h_dry:
            v = abs(hu[i] / hi) + math.sqrt(hi)
            if v > s:
                s = v
    return s


@njit(cache=True)
def apply_friction(h, hu, dt, g, manning_n, h_dry):
    """Semi-implicit Manning friction over dt on the interior cells:
    hu <- hu / (1 + dt g n^2 |u| / h^(4/3)) (Chow 1959; never reverses the flow)."""
    gn2dt = g * manning_n * manning_n * dt
    for i in range(NG, h.shape[0] - NG):
        hi = h[i]
        if hi > h_dry:
            hu[i] = hu[i] / (1.0 + gn2dt * abs(hu[i]) / (hi * hi ** (4.0 / 3.0)))


@njit(cache=True, inline="always")
def boundary_head(h, hu, zb, i, g, h_dry):
    """Bernoulli head u^2/2 + g (h + z_b) (m^2/s^2) of cell i (a ghost: the boundary state)."""
    hi = h[i]
    u = hu[i] / hi if hi > h_dry else 0.0
    return 0.5 * u * u + g * (hi + zb[i])


@njit(cache=True)
def ssp_step(q, zb, work, scratch, dt, t, grid, scheme, sides, manning_n, books, negative_tolerance,
             alpha, breaking, switch, disp):
    """Advance q by one SSP-RK step of size dt in place; return the largest face wave speed met.

    ``grid`` = (dx, g, h_dry), ``scheme`` = (order, limiter, flux), ``sides`` = (kinds,
    params) of the boundaries, ``books`` = (ledger, regime_counts), ``switch`` = (level,
    slope_max) of the breaking switch, ``disp`` = (dscratch, dsrc); ``manning_n``,
    ``alpha`` and ``breaking`` are None where the term is absent (compiled out).

    That speed, over the stages of this step, sets the next step (``max_dt``).

    ``work`` is a (3, 2, n_tot) array holding q0 and the stages, ``scratch``
    the (N_SCRATCH, n_tot) scratch of ``stage``. The
    boundary mass and momentum fluxes, weighted as the scheme weights them, are
    added to ``ledger``; ``regime_counts[side, regime]`` counts the stages that
    used each regime. If any stage produced a depth below -negative_tolerance
    (the step was too large for positivity), q, ledger and counts are left
    untouched and -1 is returned: the caller retries with a smaller step.
    ``alpha`` is None (plain shallow water: the dispersive code is compiled
    out) or the SGN parameter; then ``breaking`` (None or the eta/h ratio),
    ``level``, ``slope_max`` configure the breaking switch, ``dscratch`` and
    ``dsrc`` are the scratch and source arrays of ``dispersion.sgn_source``.
    Depths between -negative_tolerance and 0 are round-off: they are set to 0
    and the volume so added is booked in ``ledger[L_CLIPPED]``.
    """
    dx, g, h_dry = grid
    order, limiter, flux = scheme
    kinds, params = sides
    ledger, regime_counts = books
    level, slope_max = switch
    dscratch, dsrc = disp
    a_c, b_c, c_c, w_c = ssp_coefficients(order)
    h0 = q[0]
    hu0 = q[1]
    n_tot = h0.shape[0]
    work[0, 0, :] = h0
    work[0, 1, :] = hu0
    regimes = np.empty(2, dtype=np.int64)
    face_flux = np.zeros(6)
    acc = np.zeros(N_LEDGER)
    counts = np.zeros((2, 4), dtype=np.int64)
    src = 0
    s_max = 0.0
    for st in range(order):
        hh = work[src, 0]
        qq = work[src, 1]
        fill_ghosts(hh, qq, zb, kinds, params, t + c_c[st] * dt, g, h_dry, regimes)
        for s in range(2):
            if regimes[s] >= 0:
                counts[s, regimes[s]] += 1
        # the last stage writes straight into q (q0 is kept in work[0])
        dst = 1 + (st % 2)
        out_h = h0 if st == order - 1 else work[dst, 0]
        out_q = hu0 if st == order - 1 else work[dst, 1]
        if alpha is not None:
            sgn_source(hh, qq, zb, dx, g, h_dry, kinds, alpha, breaking, level, slope_max,
                       dscratch, dsrc)
            sp = stage(hh, qq, zb, (work[0, 0], work[0, 1]), (out_h, out_q), (a_c[st], b_c[st]), dt,
                       (dx, g, h_dry), (limiter, flux), face_flux, scratch, dsrc)
        else:
            sp = stage(hh, qq, zb, (work[0, 0], work[0, 1]), (out_h, out_q), (a_c[st], b_c[st]), dt,
                       (dx, g, h_dry), (limiter, flux), face_flux, scratch, None)
        if sp > s_max:
            s_max = sp
        if face_flux[5] < -negative_tolerance:
            h0[:] = work[0, 0]
            hu0[:] = work[0, 1]
            return -1.0
        acc[L_IN_LEFT] += dt * w_c[st] * face_flux[0]
        acc[L_IN_RIGHT] -= dt * w_c[st] * face_flux[1]
        acc[L_MOM_LEFT] += dt * w_c[st] * face_flux[2]
        acc[L_MOM_RIGHT] -= dt * w_c[st] * face_flux[3]
        acc[L_CLIPPED] += face_flux[4]
        if face_flux[5] < acc[L_MOST_NEGATIVE]:
            acc[L_MOST_NEGATIVE] = face_flux[5]
        acc[L_E_LEFT] += dt * w_c[st] * face_flux[0] * boundary_head(hh, qq, zb, NG - 1, g, h_dry)
        acc[L_E_RIGHT] -= dt * w_c[st] * face_flux[1] * boundary_head(hh, qq, zb, n_tot - NG, g,
                                                                       h_dry)
        src = dst
    if manning_n is not None:
        apply_friction(h0, hu0, dt, g, manning_n, h_dry)
    fill_ghosts(h0, hu0, zb, kinds, params, t + dt, g, h_dry, regimes)
    for m in range(N_LEDGER):
        if m != L_MOST_NEGATIVE:
            ledger[m] += acc[m]
    if acc[L_MOST_NEGATIVE] < ledger[L_MOST_NEGATIVE]:
        ledger[L_MOST_NEGATIVE] = acc[L_MOST_NEGATIVE]
    for s in range(2):
        for r in range(4):
            regime_counts[s, r] += counts[s, r]
    return s_max


@njit(cache=True)
def interpolate_eta(h, zb, x0, dx, xs, out):
    """Surface elevation eta = h + z_b at positions xs, linear between cell centres.

    x0 is the centre of the first interior cell. Positions beyond the outer
    centres take the end value.
    """
    n = h.shape[0] - 2 * NG
    for k in range(xs.shape[0]):
        r = (xs[k] - x0) / dx
        if r <= 0.0:
            out[k] = h[NG] + zb[NG]
            continue
        if r >= n - 1:
            out[k] = h[NG + n - 1] + zb[NG + n - 1]
            continue
        i = int(r)
        f = r - i
        e0 = h[NG + i] + zb[NG + i]
        e1 = h[NG + i + 1] + zb[NG + i + 1]
        out[k] = (1.0 - f) * e0 + f * e1


@njit(cache=True)
def highest_wet_bed(h, zb, wet_depth):
    """Largest z_b over interior cells with h > wet_depth (-inf if none)."""
    z = -np.inf
    for i in range(NG, h.shape[0] - NG):
        if h[i] > wet_depth and zb[i] > z:
            z = zb[i]
    return z


@njit(cache=True)
def check_finite(h, hu):
    """Index of the first interior cell with a non-finite or negative value, or -1."""
    for i in range(NG, h.shape[0] - NG):
        if not (math.isfinite(h[i]) and math.isfinite(hu[i])) or h[i] < 0.0:
            return i
    return -1
