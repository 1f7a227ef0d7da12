"""The near field's open sides as one system: buffer zones, their boundary state and ledger.

An open side (``terms.OpenBoundary``) has no wall: a buffer zone of particles
``buffer_layers`` columns wide lies outside the fluid region. Between steps
(``OpenSides.update``) each side measures the fluid on a vertical line inside,
takes its boundary state (h_b, u_b) from the shallow-water Riemann invariants
(``openbc.boundary_state``), converts particles that cross the boundary, keeps
the buffer's water column at the boundary depth and seeds inflow particle by
particle from the booked flux. Per side it keeps: the boundary data (kind,
method, parameter vector), the state (h_b, u_b imposed; h_i, u_i measured), the
surface offset delta (``set_buffers``), the regime and its counts, and the
ledger (boundary-state flux, the account not yet seeded, the part written off,
conversions in and out).
"""
import math
from time import perf_counter as _clock

import numpy as np

from . import kernels as K
from . import openbc as OB
from waves1d import terms as far_terms

SIDES = ("left", "right")


def volume_weights(xc, x_cols, h):
    """The 1D Wendland C2 weights W1(xc - x) of ``kernels.volume_line`` (support 2h, unit integral) at x_cols."""
    R = 2.0 * h
    q = np.abs(xc - np.asarray(x_cols, float)) / R
    return np.where(q < 1.0, (1.0 - q) ** 3 * (3.0 * q + 1.0), 0.0) / (0.8 * R)


def lattice_volume_scale(xc, x_start, dx, h):
    """1 / sum_k W1(xc - x_k) dx over particle columns x_k = x_start + (k + 1/2) dx (``kernels.volume_line``)."""
    R = 2.0 * h
    k = np.arange(math.floor((xc - R - x_start) / dx) - 1, math.ceil((xc + R - x_start) / dx) + 2)
    return 1.0 / float(np.sum(volume_weights(xc, x_start + (k + 0.5) * dx, h)) * dx)


def far_side_data(b):
    """The far field's boundary data (``waves1d.terms``) of an ``OpenBoundary``: one parameter layout for both models."""
    if b.kind == "open":
        return far_terms.Open()
    if b.kind == "discharge":
        return far_terms.Discharge(b.q, b.level, ramp=getattr(b, "ramp", 0.0))
    if b.kind == "level":
        return far_terms.Level(b.level)
    if b.kind == "external":
        return far_terms.External()  # until a coupler sets it: the water at t = 0
    w = b.wave
    return far_terms.Wave(w["kind"], w["amplitude"], crest=w.get("crest", math.nan),
                          period=w.get("period", math.nan), ramp=w.get("ramp", 0.0))


class OpenSides:
    """Both sides' open-boundary state of a ``WCSPH2D`` ``model`` (a wall side is inactive here).

    Built after the model's particles, grid and bed table; ``eta0``, ``xc``,
    ``zb_c``, ``nrow``: the initial surface, the column centres, the bed and the
    fluid rows of the lattice; ``vel_fn``: the initial velocity u_0(x).
    """

    def __init__(self, model, vel_fn, eta0, xc, zb_c, nrow):
        m = self.m = model
        self.boundaries = (m.left, m.right)
        self.open = list(model._open)
        self.flags = np.array(self.open, dtype=np.bool_)
        self.sides = [s_ for s_ in range(2) if self.open[s_]]
        self.layers = m.buffer_layers
        self.kind = np.zeros(2, dtype=np.int64)
        self.method = np.zeros(2, dtype=np.int64)
        self.params = np.zeros((2, OB.N_PARAMS))
        self.tau = np.zeros(2)       # the measurement's filter time (s)
        self.mass_tau = np.zeros(2)  # flux-consistency nudge of the buffer velocity (s; 0: off)
        self.vcorr = np.zeros(2)     # its inward velocity correction (m/s)
        self.zb = np.zeros(2)        # the bed at the boundary
        self.xb = np.array([m.x_start, m.x_end])
        self.hb, self.ub = np.zeros(2), np.zeros(2)  # the boundary state, imposed
        self.hi, self.ui = np.zeros(2), np.zeros(2)  # the inside state, measured and relaxed
        # kernel-sum surface minus the fluid's hydrostatic pressure surface on the measuring
        # line (relaxed; NaN until the first measurement): the buffer's pressure is offset by it
        self.dsurf = np.full(2, np.nan)
        # vertical profile of the buffer kinematics (u_x, u_xx, Gamma) per side; 0: depth-uniform
        self.prof = np.zeros((2, 3))
        self.measure_seconds = 0.0  # wall time of the boundary measurement (what a coupler samples)
        self.dsurf_time = 0.0  # > 0: relax the offset over this time instead (s); 0: the filter time
        self.dsurf_hold = np.zeros(2, dtype=np.bool_)  # OpenBoundary.surface_offset = "hold"
        self.settling = False  # inside WCSPH2D.settle: a held offset still follows
        self.regime = np.full(2, -1, dtype=np.int64)
        self.regime_counts = np.zeros((2, 4), dtype=np.int64)
        self.flux = np.zeros(2)      # int u_in h_b dt, the boundary-state inflow (m^2)
        self.acc = np.zeros(2)       # flux not yet seeded into the buffer (m^2)
        self.acc_clip = np.zeros(2)  # booked flux the bounded account wrote off (m^2)
        self.n_in = np.zeros(2, dtype=np.int64)   # buffer -> fluid conversions
        self.n_out = np.zeros(2, dtype=np.int64)  # fluid -> buffer conversions
        for s_ in self.sides:
            b = self.boundaries[s_]
            sgn = -1.0 if s_ == 0 else 1.0
            xb = self.xb[s_]
            zb_b = float(m._bed_fn(np.array([xb]))[0])
            e_b = float(eta0[0] if s_ == 0 else eta0[-1]) if eta0.size else -np.inf
            h0 = max(e_b - zb_b, 0.0) if np.isfinite(e_b) else 0.0
            u0 = float(vel_fn(np.array([xb]))[0]) if h0 > 0.0 else 0.0
            p = far_side_data(b).parameters(sgn, xb, zb_b, h0, u0, m.g)
            self.kind[s_] = OB.KIND_CODES[b.kind]
            self.method[s_] = OB.METHODS[b.method]
            self.params[s_] = p
            self.zb[s_] = zb_b
            self.tau[s_] = (b.filter_time if b.filter_time is not None
                            else 2.0 * m.h / math.sqrt(m.g * max(h0, m.dx)))
            self.mass_tau[s_] = getattr(b, "mass_time", None) or 0.0
            self.dsurf_hold[s_] = getattr(b, "surface_offset", None) == "hold"
            self.hi[s_], self.ui[s_] = h0, u0
            self.hb[s_], self.ub[s_], self.regime[s_] = OB.boundary_state(
                self.kind[s_], self.method[s_], sgn, h0, u0, zb_b, p, 0.0, m.g)
        # a side with measure = "volume" reads its inside state from the particles' volume
        # (kernels.volume_line), the others from the kernel-sum surface
        self.by_volume = np.array([self.open[s_] and getattr(b, "measure", "kernel") == "volume"
                                   for s_, b in enumerate(self.boundaries)], dtype=np.bool_)
        # the buffer's top band (step 4 of update): add below eta_b - 3dx/2, remove above eta_b + dx/2
        self.band = (1.5, 0.5)
        self.wgt = np.zeros(2)
        # the measuring lines (OpenBoundary.measure_distance: 5h inside a coupled side read
        # by the kernel sum, one kernel support inside the others) and the bed under them
        dist = np.zeros(2)
        for s_ in self.sides:
            b = self.boundaries[s_]
            coupled_kernel = b.kind == "external" and b.measure == "kernel"
            dist[s_] = b.measure_distance if b.measure_distance is not None else \
                (5.0 if coupled_kernel else 2.0) * m.h
        half = 0.5 * (m.x_end - m.x_start)
        if max(dist) >= half:
            # the scene loader's rule too (cases/nearfield.py), which names the key
            raise ValueError(f"measure_distance = {max(dist):g} m: the measuring line must lie in "
                             f"its side's half of the region (< {half:g} m)")
        self.xm = np.array([m.x_start + dist[0], m.x_end - dist[1]])
        self.zbm = np.array([K.bed_at(x, m._bed_x0, m._bed_dx, m._bed_z) for x in self.xm])
        # the still depth on the line (see h_inside), until the first measurement
        self.hi = np.where(self.hi > 0.0, np.maximum(self.hi - (self.zbm - self.zb), 0.0), 0.0)
        self.vol_scale = np.array([lattice_volume_scale(x, m.x_start, m.dx, m.h) for x in self.xm])
        self.x_mid = 0.5 * (m.x_start + m.x_end)
        self.buf_walls = np.ones(2, dtype=np.bool_)
        # room for the particles one update may create: a top particle per bin and the
        # seeded columns (at most ceil(h_b / dx) + 1 each) of both sides, for depths up
        # to the ceiling
        n_col = int(math.ceil((m.z_ceiling - min(self.zb)) / m.dx)) + 2
        n_add = 2 * self.layers * (n_col + 1)
        self.add_x, self.add_z = np.zeros(n_add), np.zeros(n_add)
        self.add_side = np.zeros(n_add, dtype=np.int64)
        if self.sides:
            self.set_buffers(range(2), self.buffer_slots())
        # a side measuring by volume reads the lattice's whole rows, not the initial surface:
        # their offset at t = 0 on the measuring line is taken off every reading (see
        # kernels.volume_line), so that still water reads its own depth
        self.vol_offset = np.zeros(2)
        for s_ in range(2):
            if self.by_volume[s_] and xc.size:
                w = volume_weights(self.xm[s_], xc, m.h)
                h_lattice = float(np.sum(w * nrow)) * m.dx * m.dx * self.vol_scale[s_]
                h_surface = float(np.interp(self.xm[s_], xc, np.where(nrow > 0, eta0 - zb_c, 0.0)))
                self.vol_offset[s_] = h_lattice - h_surface

    # ------------------------------------------------------------------ buffers
    def buffer_slots(self):
        """Slots of the buffer particles of each side (left of the middle of the region: left)."""
        P = self.m.particles
        n = P.n_used
        buf = P.kind[:n] == K.BUFFER
        left = P.S[K.X, :n] < self.x_mid
        return np.flatnonzero(buf & left), np.flatnonzero(buf & ~left)

    def buffer_surface(self, s_):
        """Surface of the buffer's hydrostatic pressure: z_b + h_b - delta (see ``set_buffers``)."""
        d = self.dsurf[s_]
        return self.zb[s_] + self.hb[s_] - (d if math.isfinite(d) else 0.0)

    def set_buffers(self, sides, slots):
        """Buffer particles carry u_b (depth-uniform), w = 0 and the hydrostatic p of the boundary depth.

        p = rho0 g (z_b + h_b - delta - z) (clipped at 0), rho from the inverse
        Tait EOS, so the pressure the fluid sees is the one its own EOS would
        give. delta is what the fluid itself shows on the measuring line: its
        kernel-sum surface (the measured depth h_i) minus the surface of its
        hydrostatic pressure (``kernels.column_pressure_surface``), a few mm that
        depend on the resolution (settled still tanks: +3.1 mm at dx = 4 cm,
        +6.9 mm at 5 cm, -1.0 mm at 2 cm). Without it a buffer of depth h_b
        holds the fluid next to it at a kernel depth h_b + delta: the measured
        h_i reads high by delta, and the Riemann u_b (which grows with
        sqrt(h_i) - sqrt(h_b)) runs 2-3 % fast at an outflow side. With it
        (``benchmarks/sph_open_validation.py``, dx = 2 cm): the uniform
        channel's outlet passes 0.4 % fewer particles than int u_b h_b (2.2-2.9 %
        without), its volume drifts -0.09 % (-1.05 %), and a pulse leaving
        through an ``open`` side reflects -0.06 (+0.38 without, dx = 4 cm).
        """
        m = self.m
        S = m.particles.S
        for s_ in sides:
            if not self.open[s_]:
                continue
            k = slots[s_]
            p = np.maximum(m.rho0 * m.g * (self.buffer_surface(s_) - S[K.Z, k]), 0.0)
            rho = m.rho0 * (p / m.b_eos + 1.0) ** (1.0 / K.GAMMA)
            S[K.U, k] = self.ub[s_]
            S[K.U1, k] = self.ub[s_]
            S[K.W, k] = 0.0
            S[K.W1, k] = 0.0
            S[K.RHO, k] = rho
            S[K.RHO1, k] = rho
            S[K.ADX, k] = 0.0
            S[K.ADZ, k] = 0.0
            S[K.DD, k] = 0.0
            S[K.P, k] = p
            S[K.PR, k] = p / (rho * rho)
            S[K.IRHO, k] = 1.0 / rho

    def restore_buffers(self):
        """Give the buffers the hydrostatic state of ``set_buffers`` again (after loading a state)."""
        m = self.m
        eta_p = np.array([self.buffer_surface(0), self.buffer_surface(1)])
        K.open_set_buffers(m.particles.S, m.particles.kind, m.particles.n_used, self.flags, self.x_mid,
                           eta_p, self.ub, m.rho0, m.g, m.b_eos, self.zb, self.hb, self.prof)
        return eta_p

    def update(self, dt):
        """Between steps, at every open side: measure, set the boundary state, convert, create, delete.

        1. Flux: the buffer carried (h_b, u_b) during the step: int u_in h_b dt
           (u_in = -s u_b the inward velocity) is the boundary-state inflow.
        2. Measurement on the measuring line inside the fluid
           (``kernels.open_measure``, the rule of ``columns``: rho > 0.5 rho0),
           relaxed over ``filter_time``, with the offset of the fluid's kernel-sum
           surface above its pressure surface (see ``set_buffers``); then
           (h_b, u_b, regime) from ``openbc.boundary_state``.
        3. Conversions: fluid past the boundary becomes buffer; buffer inside
           the region becomes fluid; buffer past the outer edge (``layers`` dx
           out) is freed. Invariant: the fluid region holds only FLUID.
        4. The buffer's water column follows the boundary depth, bin by bin
           (bins of dx from the boundary): a top particle above
           eta_b + dx/2 is removed, one below eta_b - 3dx/2 gets a particle
           dx above it (the band is one particle wide so that columns seeded
           with floor or ceil(h_b/dx) particles are left alone), where there is
           room for it while the side flows in (no particle within
           ``kernels.ROOM_MIN`` = 0.75 dx; else its volume stays in the account).
        5. Inflow: where the outermost buffer column has moved a whole dx in
           from the outer edge, a new column is seeded behind it, from the bed
           up, holding the accumulated flux not yet seeded (rounded to whole
           particles; the remainder stays in the account). Creation thus
           follows int u_in h_b dt particle by particle instead of adding
           whole rows (which is off by up to half a row in discharge).
        6. Buffer particles get u_b, w = 0 and the hydrostatic pressure.

        Steps 2-6 run in numba (``kernels.open_measure``, ``open_convert``,
        ``open_set_buffers``): one pass over the slots per step; only the rare
        creations go through ``Particles.add``.
        """
        m = self.m
        P = m.particles
        dx = m.dx
        for s_ in self.sides:
            sgn = -1.0 if s_ == 0 else 1.0
            f = -sgn * self.ub[s_] * self.hb[s_] * dt
            self.flux[s_] += f
            self.acc[s_] += f
        wgt = self.wgt
        for s_ in self.sides:
            tau = self.tau[s_]
            wgt[s_] = 1.0 - math.exp(-dt / tau) if tau > 0.0 else 1.0
        d_old = self.dsurf.copy()
        t_m = _clock()
        self.measure_lines(wgt, self.hi, self.ui, self.dsurf, True)
        self.measure_seconds += _clock() - t_m
        # optionally (dsurf_time > 0) the surface offset (see set_buffers) is relaxed over
        # dsurf_time instead of the measurement's filter time; tried against the coupled
        # interface's reflection (no change) and it moved the shock bump's jump by -0.15 m:
        # off by default
        for s_ in self.sides:
            if not math.isfinite(d_old[s_]):
                continue
            if self.dsurf_hold[s_] and not self.settling:
                self.dsurf[s_] = d_old[s_]
            elif wgt[s_] > 0.0 and self.dsurf_time > 0.0:
                wd = 1.0 - math.exp(-dt / self.dsurf_time)
                self.dsurf[s_] = d_old[s_] + (wd / wgt[s_]) * (self.dsurf[s_] - d_old[s_])
        for s_ in self.sides:
            sgn = -1.0 if s_ == 0 else 1.0
            hb, ub, reg = OB.boundary_state(self.kind[s_], self.method[s_], sgn, self.h_inside(s_),
                                            self.ui[s_], self.zb[s_], self.params[s_], m.time, m.g)
            if self.mass_tau[s_] > 0.0 and reg <= OB.SUBCRITICAL_OUTFLOW:
                ub -= sgn * self.vcorr[s_]
            self.hb[s_], self.ub[s_], self.regime[s_] = hb, ub, reg
            self.regime_counts[s_, reg] += 1
        clip0 = self.acc_clip.copy()
        n_free, n_rm, n_add = K.open_convert(
            P.S, P.kind, P.pid, P.n_used, (P.free_ids, P.n_free_ids),
            (self.flags, self.xb, self.x_mid, self.layers * dx, dx, self.layers, self.zb, self.hb),
            (self.acc, self.acc_clip), (self.n_in, self.n_out), (self.add_x, self.add_z, self.add_side),
            (self.band[0], self.band[1]), K.ROOM_MIN, self.ub)
        for s_ in self.sides:
            tau = self.mass_tau[s_]
            if tau > 0.0:
                # integral action on the write-off: booked inflow the particles did not carry
                # (dC > 0) lowers the inward velocity by dC / (h_b tau); leaks over 10 tau
                d_c = self.acc_clip[s_] - clip0[s_]
                self.vcorr[s_] = ((self.vcorr[s_] - d_c / (max(self.hb[s_], dx) * tau))
                                  * math.exp(-dt / (10.0 * tau)))
        if n_rm:
            P.n_free_ids = n_free
            P.deleted += n_rm
            P.dirty = True
        eta_p = self.restore_buffers()
        if n_add:
            for s_ in self.sides:
                sel = self.add_side[:n_add] == s_
                if not np.any(sel):
                    continue
                az = self.add_z[:n_add][sel]
                pb = np.maximum(m.rho0 * m.g * (eta_p[s_] - az), 0.0)
                rho = m.rho0 * (pb / m.b_eos + 1.0) ** (1.0 / K.GAMMA)
                sl = P.add(K.BUFFER, self.add_x[:n_add][sel], az, u=self.ub[s_], w=0.0, rho=rho)
                P.S[K.LXX, sl] = m._l_lattice
                P.S[K.LZZ, sl] = m._l_lattice

    # ------------------------------------------------------------------ measurement
    def measure_lines(self, wgt, h_i, u_i, dsurf, use_dsurf):
        """``kernels.open_measure`` on every open side's measuring line into (h_i, u_i, dsurf)."""
        m = self.m
        P = m.particles
        z_cap = 2.0 * np.maximum(self.hi, self.hb) + 4.0 * m.h
        K.open_measure(self.flags, (self.xm, self.zbm, z_cap), m.z_ceiling, m.column_dz, P.S, P.kind,
                       m.grid.cells(), (m.h, m.mass, m.rho0, m.g), (m.x_start, m.x_end), wgt,
                       (h_i, u_i, dsurf), use_dsurf, (self.by_volume, self.vol_scale, self.vol_offset))

    def h_inside(self, side, h=None):
        """The measured inside depth referred to the boundary's bed: the surface is what carries over.

        The line sits ``measure_distance`` inside, where a sloping bed stands
        zbm - z_b higher than at the boundary; its depth taken for the
        boundary's made still water flow in (on Hansen & Svendsen's 1:34.25
        slope at dx = 1 cm, 2h inside: 0.8 mm less depth on the line, 3 mm/s of
        inflow until the SPH region stood 0.8 mm high). A dry line stays dry.
        ``h``: a depth read on the line other than the filtered one (``reading_now``).
        """
        if h is None:
            h = float(self.hi[side])
        if h <= 0.0:
            return 0.0
        return max(h + float(self.zbm[side] - self.zb[side]), 0.0)

    def require_open(self, side):
        if not self.open[side]:
            raise ValueError(f"side {side} is a wall, not an open (coupled) side")

    def interface_state(self, side):
        """(h, u) measured on the line inside ``side`` (0 left, 1 right): what a coupler reads.

        The line sits ``OpenBoundary.measure_distance`` inside (default 5h at a
        coupled side read by the kernel sum, else 2h); h is referred to the
        boundary's bed (``h_inside``): the depth and depth-mean velocity of the
        update's step 2, relaxed over ``filter_time``, whose outgoing invariant
        the boundary takes from inside. By default (``measure = "kernel"``)
        from the kernel-sum density (> 0.5 rho0 on the vertical line, velocity
        averaged over the water column); with ``measure = "volume"`` from the
        particles' own water (``kernels.volume_line``, less the lattice's
        offset at t = 0). The kernel-sum crest of a solitary wave reads a few %
        of a high (a/h = 0.1, dx = h/15: 5 %); by volume the fluid can pile up
        against a coupled buffer under steep crests: not the default.
        """
        self.require_open(side)
        return self.h_inside(side), float(self.ui[side])

    def reading_now(self, side):
        """The depth the measuring line of ``side`` reads now, unfiltered, state untouched.

        As ``interface_state``'s h but measured with weight 1 into scratch
        arrays; a coupler takes it at rest for its datum (``coupling.Coupler``,
        ``datum = "rest"``).
        """
        self.require_open(side)
        if self.m.particles.dirty:
            self.m._sort_from_state()
        h_i = self.hi.copy()
        self.measure_lines(np.ones(2), h_i, self.ui.copy(), self.dsurf.copy(), False)
        return self.h_inside(side, float(h_i[side]))

    def set_external(self, side, w_in, h_ext, u_ext, profile=None):
        """Data of an ``external`` side (0 left, 1 right), set by a coupler before each step.

        ``w_in`` = u_n - 2 sqrt(g h) of the outside state in the outward frame of
        ``coupling.invariants`` (u_n = s u, s = -1 left, +1 right): the invariant
        that enters through the side; (h_ext, u_ext) the outside state, imposed
        whole in supercritical inflow. ``profile`` = (u_x, u_xx, Gamma): the
        vertical profile of a dispersive far field for the buffer particles
        (``kernels.open_set_buffers``); None keeps them depth-uniform and hydrostatic.
        """
        if profile is not None:
            self.prof[side] = profile
        if self.kind[side] != OB.EXTERNAL:
            raise ValueError(f"side {side} is not an external (coupled) side")
        self.params[side, 0] = w_in
        self.params[side, 1] = h_ext
        self.params[side, 2] = u_ext

    def hold_surface_offset_unless_set(self, side):
        """Hold ``side``'s surface offset (``OpenBoundary.surface_offset``) if the scene left it unset."""
        if self.open[side] and getattr(self.boundaries[side], "surface_offset", None) is None:
            self.dsurf_hold[side] = True

    # ------------------------------------------------------------------ ledger and output
    def regimes(self):
        """Steps spent in each boundary regime, per open side."""
        return {SIDES[s_]: {OB.REGIME_NAMES[r]: int(self.regime_counts[s_, r])
                            for r in range(4) if self.regime_counts[s_, r]} for s_ in self.sides}

    def restart_ledger(self):
        """Counters back to zero (the run starts here: ``WCSPH2D.settle``)."""
        self.flux[:] = 0.0
        self.n_in[:] = 0
        self.n_out[:] = 0
        self.regime_counts[:] = 0

    def diagnostics(self, a):
        """The ledger's entries; ``a`` = dx^2, the water of one particle (m^2)."""
        m = self.m
        out = {"inflow_left": float(self.n_in[0] - self.n_out[0]) * a,
               "inflow_right": float(self.n_in[1] - self.n_out[1]) * a,
               # water the buffer zones hold: their particles and the boundary flux owed to them
               # (``acc``): boundary flux = change of fluid + buffer storage, particle by particle
               "buffer_storage": float(m.particles.count(K.BUFFER) * a + np.sum(self.acc)),
               # booked boundary flux the buffer's bounded account wrote off (not carried by
               # particles): boundary flux = change of fluid + buffer storage + this
               "buffer_account_clipped": float(np.sum(self.acc_clip))}
        for s_, side in enumerate(SIDES):
            out[f"buffer_account_clipped_{side}"] = float(self.acc_clip[s_])
        for s_, side in enumerate(SIDES):
            out[f"boundary_flux_{side}"] = float(self.flux[s_])
        for s_, side in enumerate(SIDES):
            out[f"particles_in_{side}"] = int(self.n_in[s_])
            out[f"particles_out_{side}"] = int(self.n_out[s_])
        return out

    def dataset_vars(self):
        """Per open side: the regime used now, and the boundary state (h_b, u_b) and measured (h_i, u_i)."""
        out = {}
        for s_ in self.sides:
            side = SIDES[s_]
            out[f"regime_{side}"] = ((), float(self.regime[s_]), {
                "units": "1", "long_name": f"boundary regime at the {side} side",
                "flag_values": np.array([0.0, 1.0, 2.0, 3.0]),
                "flag_meanings": "subcritical_inflow subcritical_outflow "
                                 "supercritical_inflow supercritical_outflow"})
            for name, v, units, what in (
                    ("h_b", self.hb, "m", f"boundary depth imposed in the {side} buffer"),
                    ("u_b", self.ub, "m s-1", f"boundary velocity imposed in the {side} buffer"),
                    ("h_i", self.hi, "m", f"depth measured on the {side} side's measuring line"),
                    ("u_i", self.ui, "m s-1",
                     f"depth-mean velocity measured on the {side} side's measuring line")):
                out[f"{name}_{side}"] = ((), float(v[s_]), {"units": units, "long_name": what})
        return out

    # ------------------------------------------------------------------ checkpoints
    STATE = ("hb", "ub", "hi", "ui", "flux", "acc", "dsurf", "acc_clip", "vcorr", "regime",
             "regime_counts", "n_in", "n_out")

    def state(self):
        """Named per-side arrays (``open.<name>`` in a checkpoint)."""
        return {f"open.{k}": getattr(self, k).copy() for k in self.STATE}

    def load(self, state):
        """From ``state``; one written with the old concatenated layout ("open", "open_counts") too."""
        if "open" in state:
            state = legacy_open_state(state)
        for k in self.STATE:
            key = f"open.{k}"
            if key in state:
                getattr(self, k)[...] = np.asarray(state[key]).reshape(getattr(self, k).shape)


def legacy_open_state(state):
    """The named fields of a checkpoint whose open-side state was two concatenated arrays."""
    o = np.asarray(state["open"], float).reshape(-1, 2)
    out = dict(zip(("hb", "ub", "hi", "ui", "flux", "acc"), o[:6]))
    out["dsurf"] = o[6] if o.shape[0] > 6 else np.full(2, np.nan)
    out["acc_clip"] = o[7] if o.shape[0] > 7 else np.zeros(2)
    if o.shape[0] > 8:
        out["vcorr"] = o[8]
    c = np.asarray(state["open_counts"], np.int64)
    out.update(regime=c[:2], regime_counts=c[2:10].reshape(2, 4), n_in=c[10:12], n_out=c[12:14])
    return {f"open.{k}": v for k, v in out.items()}
