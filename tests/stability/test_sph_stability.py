"""Hard near-field (SPH) cases that must stay numerically stable (issue 7: stability suite).

Every case steps ``sph.WCSPH2D`` with ``max_dt()`` and, after EVERY step, asserts

- finite values and density within the model's range (``model.check()``: x, z,
  u, w, rho finite; every fluid density in ``density_range`` = [0.8, 1.25] rho0;
  no fluid centre more than dx/2 past a side wall or below the bed);
- particles inside the domain (numpy, here): fluid inside [x_start, x_end]
  (wall sides: within dx/2 past the wall surface, the tolerance of
  ``check()``; open sides: exactly inside, the buffer update converts any
  fluid past the boundary), buffer particles in their zone (0, layers dx]
  outside their side, and every fluid and buffer centre above the bed minus
  dx/2 (``BED_TOL``: a centre sits dx/2 above the bed at rest; the first
  bed-particle row is dx/2 below it, so -dx/2 is the bed particles' own row);
- bounded counts: slots in use never above the capacity, and the count of
  fluid plus buffer particles within the bounds each case states;
- a closed ledger. Particles: created - deleted == change in the fluid +
  buffer count, exactly; volume (particles counted, dx^2 each) minus what
  crossed each side (conversions) == 0 exactly; and against the boundary-state
  flux int u_b h_b dt of each open side within two particle columns of the
  deepest boundary depth (``FLUX_COLUMNS``; its origin: creation follows that
  flux column by column, the unseeded remainder is held below one column, and
  the buffer's top band adds or removes a particle where its depth changes, so
  the particle count lags the flux by about one buffer column);
- energy never above what entered, at every step. The energy counted is
  E = sum dx^2 (|v|^2/2 + g (z - z_b,min) + e(rho)) over the fluid (per unit
  width, divided by rho0), e the elastic energy the Tait equation of state
  stores in compression (``energies``): a weakly-compressible tank at rest
  holds g^2 H^3 W / (6 c0^2) of it and returns it as motion (the dam break
  below turns 95 % of it into mechanical energy in its first steps), so the
  mechanical energy alone may rise by that much and no more. Closed tanks:
  E(t) - E(0) <= ``CLOSED_ENERGY_TOL`` of the potential energy above the
  lowest bed point, and the mechanical part's rise <= e(0) + the same. The
  tolerance's origin is the kernel-gradient correction, whose corrected
  pressure force is not the gradient of a discrete energy: measured, it adds
  1.1e-4 of that energy in the first 7 steps of the dam break (4e-6 without
  it). Open sides: E(t) - E(0) <= what crossed the boundaries, measured
  exactly as each converted particle's own energy (buffer -> fluid in,
  fluid -> buffer out, or out and at once freed by the buffer's top band; the
  leaving particle's state is read from the step's unsorted output before the
  buffer update overwrites it), plus the pressure work on the boundary,
  int u_in g (h_p^2 + h_i^2) / 4 dt: the symmetric pair force
  sum (p_a/rho_a^2 + p_b/rho_b^2) grad W puts the mean of the two sides'
  pressures on the interface, the buffer's hydrostatic one (depth h_p of its
  pressure surface) and the inside's (the measured depth h_i). Tolerance
  ``OPEN_ENERGY_TOL`` of the gross energy that entered: that pressure is an
  estimate (the buffer's hydrostatic pressure alone left the bore of the
  supercritical case 1.8-4.3 % above what entered; with the mean, 0.7 %; a
  uniform supercritical stream closes to 2e-6).

The fast subset runs by default (a few seconds each at H/dx = 10); the long
versions are `stability` and `slow`. Run them all with
``python -m pytest -m stability tests/stability``; the numbers each case
reaches are printed with ``-s``.
"""
import math
import time

import numpy as np
import pytest

from sph import (BlowUp, DensityDiffusionFourtakas, KernelGradientCorrection, OpenBoundary,
                 ViscosityArtificial, WCSPH2D)
from sph import kernels as K

pytestmark = pytest.mark.stability

G = 9.81
BED_TOL = 0.5        # dx below the bed: the tolerance of check() and of the particles-inside test
FLUX_COLUMNS = 2.0   # particle columns (of the deepest boundary depth) between count and boundary flux
CLOSED_ENERGY_TOL = 2e-4   # of the potential energy above the lowest bed point (see the module docstring)
OPEN_ENERGY_TOL = 0.02     # of the energy that entered through the boundaries


def terms(alpha=0.1):
    """The terms violent flows need: artificial viscosity, delta-SPH (Fourtakas), kernel-gradient correction."""
    return dict(viscosity=ViscosityArtificial(alpha), density_diffusion=DensityDiffusionFourtakas(0.1),
                kernel_gradient_correction=KernelGradientCorrection())


def energies(m, S, idx, z_ref):
    """(mechanical, elastic) energy / rho0 of the particles idx of state S (m^4/s^2 per unit width).

    Mechanical: sum dx^2 (|v|^2/2 + g (z - z_ref)). Elastic: sum dx^2 e(rho), e = int_rho0^rho p / rho^2 drho
    = (B / rho0) (s^6/6 + 1/s - 7/6), s = rho / rho0, what the Tait equation of state stores in
    compression (~ c0^2 (s - 1)^2 / 2 per unit mass).
    """
    a = m.dx * m.dx
    s = S[K.RHO, idx] / m.rho0
    mech = np.sum(0.5 * (S[K.U, idx] ** 2 + S[K.W, idx] ** 2) + m.g * (S[K.Z, idx] - z_ref))
    el = m.b_eos / m.rho0 * np.sum(s ** 6 / 6.0 + 1.0 / s - 7.0 / 6.0)
    return float(mech) * a, float(el) * a


class Watch:
    """Steps a model to t_end and asserts the invariants of the module docstring after every step."""

    def __init__(self, m, count_bounds):
        self.m = m
        P = m.particles
        self.count_bounds = count_bounds
        d = m.diagnostics()
        self.d0 = d
        self.n0 = self.count()
        self.created0, self.deleted0 = P.created, P.deleted
        # potential energy above the lowest bed point: the energies of the ledger are measured
        # from it (the volume ledger is exact, so the reference cancels in E(t) - E(0) - entered;
        # it only sets the scale of the tolerances)
        self.zb_min = float(np.min(m._bed_z))
        self.mech0, self.el0 = energies(m, P.S, m.fluid(), self.zb_min)
        self.pe_scale = d["energy"] - d["volume"] * G * self.zb_min
        self.open = any(m._open)
        self.kind_of = np.full(P.capacity, -1, dtype=np.int64)
        self.slot_w = np.full(P.capacity, -1, dtype=np.int64)
        self.e_in = np.zeros(2)      # advected in by conversions, per side (m^4/s^2: energy / rho0)
        self.e_out = np.zeros(2)
        self.w_p = np.zeros(2)       # work of the buffer's hydrostatic pressure, per side
        self.flux = np.zeros(2)      # int u_in h_b dt, recomputed here
        self.n_in = np.zeros(2, dtype=np.int64)
        self.n_out = np.zeros(2, dtype=np.int64)
        self.excess = -math.inf      # max over time of E_total - E_total(0) - (what entered)
        self.excess_mech = -math.inf  # max over time of E_mech - E_mech(0) - (what entered)
        self.entered_max = 0.0
        self.count_range = [self.n0, self.n0]
        self.rho_range = [math.inf, -math.inf]
        self.bed_clear = math.inf    # min over time of (z - z_b) / dx, fluid and buffer
        self.hb_max = float(np.max(m.sides.hb)) if self.open else 0.0
        self.vmax = 0.0
        self.zmax = -math.inf        # highest fluid centre over time
        self.steps = 0
        self.wall = 0.0

    def count(self):
        P = self.m.particles
        k = P.kind[:P.n_used]
        return int(np.count_nonzero((k == K.FLUID) | (k == K.BUFFER)))

    def run(self, t_end):
        m = self.m
        P = m.particles
        t0 = time.perf_counter()
        while m.time < t_end - 1e-12:
            dt = min(m.max_dt(), t_end - m.time)
            if self.open:
                n = P.n_used
                self.kind_of[:] = -1
                used = P.kind[:n] != K.FREE
                self.kind_of[P.pid[:n][used]] = P.kind[:n][used]
                for s in range(2):
                    if m._open[s]:
                        sgn = -1.0 if s == 0 else 1.0
                        u_in = -sgn * m.sides.ub[s]
                        hp = max(m.sides.buffer_surface(s) - m.sides.zb[s], 0.0)
                        self.flux[s] += u_in * m.sides.hb[s] * dt
                        # the symmetric pair force sum (p_a/rho_a^2 + p_b/rho_b^2) grad W puts the
                        # mean of the two sides' pressures on the boundary: the buffer's hydrostatic
                        # one (depth hp) and the inside's (the measured depth h_i)
                        self.w_p[s] += u_in * 0.25 * G * (hp * hp + m.sides.hi[s] ** 2) * dt
            n_slots = P.n_used
            m.step(dt)
            self.steps += 1
            m.check()
            self._after(n_slots)
        self.wall += time.perf_counter() - t0
        return self

    def _after(self, n_slots):
        m = self.m
        P = m.particles
        S = P.S
        dx = m.dx
        n = P.n_used
        assert n <= P.capacity
        kind = P.kind[:n]
        x, z = S[K.X, :n], S[K.Z, :n]
        fl = kind == K.FLUID
        bu = kind == K.BUFFER
        moving = fl | bu
        # inside the domain
        lo = m.x_start - (0.0 if m._open[0] else BED_TOL * dx)
        hi = m.x_end + (0.0 if m._open[1] else BED_TOL * dx)
        xf = x[fl]
        assert xf.size == 0 or (xf.min() >= lo and xf.max() <= hi), (m.time, xf.min(), xf.max())
        if np.any(bu):
            wb = m.layers * dx * (1 + 1e-9)
            xb = x[bu]
            left = xb < m.sides.x_mid
            d = np.where(left, m.x_start - xb, xb - m.x_end)
            assert np.all(d > 0.0) and np.all(d <= wb), (m.time, d.min(), d.max())
        zb = np.interp(x[moving], m._bed_x0 + m._bed_dx * np.arange(m._bed_z.size), m._bed_z)
        clear = (z[moving] - zb) / dx
        if clear.size:
            self.bed_clear = min(self.bed_clear, float(clear.min()))
            assert clear.min() >= -BED_TOL, (m.time, clear.min())
        # densities (check() has asserted the range; record it)
        rf = S[K.RHO, :n][fl]
        if rf.size:
            self.rho_range[0] = min(self.rho_range[0], float(rf.min()))
            self.rho_range[1] = max(self.rho_range[1], float(rf.max()))
            self.vmax = max(self.vmax, m._vmax)
            self.zmax = max(self.zmax, float(z[fl].max()))
        # counts
        c = int(np.count_nonzero(moving))
        self.count_range[0] = min(self.count_range[0], c)
        self.count_range[1] = max(self.count_range[1], c)
        lo_c, hi_c = self.count_bounds
        assert lo_c <= c <= hi_c, (m.time, c, self.count_bounds)
        assert (P.created - self.created0) - (P.deleted - self.deleted0) == c - self.n0
        # energy
        mech, el = energies(m, S, np.flatnonzero(fl), self.zb_min)
        if self.open:
            self._conversions(n, n_slots)
            self.hb_max = max(self.hb_max, float(np.max(m.sides.hb)))
            entered = float(np.sum(self.e_in - self.e_out + self.w_p))
            self.entered_max = max(self.entered_max, float(np.sum(self.e_in + np.maximum(self.w_p, 0))))
        else:
            entered = 0.0
        self.excess = max(self.excess, mech + el - self.mech0 - self.el0 - entered)
        self.excess_mech = max(self.excess_mech, mech - self.mech0 - entered)

    def _conversions(self, n, n_slots):
        """Energy carried across each open side by the particles converted in the last update.

        In: a particle number that was BUFFER before the step and is FLUID now (its
        energy is the buffer's values it carries). Out: a number that was FLUID and is
        not now (converted to buffer, or converted and at once freed by the buffer's
        top band); it carries what the pair loop gave it, read from the step's
        unsorted output ``SW`` (the buffer update has overwritten ``S``).
        """
        m = self.m
        P = m.particles
        S, SW = P.S, P.SW
        used = P.kind[:n] != K.FREE
        slot = np.full(P.capacity, -1, dtype=np.int64)
        slot[P.pid[:n][used]] = np.flatnonzero(used)
        now = np.full(P.capacity, -1, dtype=np.int64)
        now[P.pid[:n][used]] = P.kind[:n][used]
        self.slot_w[:] = -1
        wused = P.kind_w[:n_slots] != K.FREE
        self.slot_w[P.pid_w[:n_slots][wused]] = np.flatnonzero(wused)
        came_in = slot[np.flatnonzero((self.kind_of == K.BUFFER) & (now == K.FLUID))]
        went_out = self.slot_w[np.flatnonzero((self.kind_of == K.FLUID) & (now != K.FLUID))]
        for s in range(2):
            if not m._open[s]:
                continue
            side_in = came_in[(S[K.X, came_in] < m.sides.x_mid) == (s == 0)]
            side_out = went_out[(SW[K.X, went_out] < m.sides.x_mid) == (s == 0)]
            self.n_in[s] += side_in.size
            self.n_out[s] += side_out.size
            if side_in.size:
                self.e_in[s] += sum(energies(m, S, side_in, self.zb_min))
            if side_out.size:
                self.e_out[s] += sum(energies(m, SW, side_out, self.zb_min))

    # ------------------------------------------------------------ final ledger
    def ledger(self):
        m = self.m
        d = m.diagnostics()
        out = {"steps": self.steps, "wall_s": round(self.wall, 2), "t": m.time,
               "count_range": tuple(self.count_range), "capacity": m.particles.capacity,
               "rho_range": (round(self.rho_range[0] / m.rho0, 5), round(self.rho_range[1] / m.rho0, 5)),
               "bed_clearance_dx": round(self.bed_clear, 3), "vmax": round(self.vmax, 3),
               "zmax": round(self.zmax, 4),
               "c0": m.c0, "energy_start": self.mech0, "energy_end": energies(m, m.particles.S, m.fluid(), self.zb_min)[0],
               "elastic_start": self.el0, "energy_excess": self.excess,
               "mechanical_excess": self.excess_mech,
               "created": m.particles.created - self.created0, "deleted": m.particles.deleted - self.deleted0}
        dv = d["volume"] - self.d0["volume"]
        out["volume_defect"] = dv - d["inflow_left"] - d["inflow_right"]
        if self.open:
            out["flux"] = self.flux.tolist()
            out["inflow_counted"] = [d["inflow_left"], d["inflow_right"]]
            out["count_minus_flux"] = [d["inflow_left"] - d["boundary_flux_left"],
                                       d["inflow_right"] - d["boundary_flux_right"]]
            out["energy_in"] = self.e_in.tolist()
            out["energy_out"] = self.e_out.tolist()
            out["pressure_work"] = self.w_p.tolist()
            out["excess_over_entered"] = self.excess / max(self.entered_max, 1e-300)
            out["regimes"] = m.regimes()
        else:
            out["excess_over_pe"] = self.excess / self.pe_scale
            out["mechanical_excess_over_elastic0"] = self.excess_mech / self.el0
        return out

    def assert_closed(self):
        """The final ledger assertions; returns the ledger (printed with -s)."""
        m = self.m
        led = self.ledger()
        d = m.diagnostics()
        assert led["volume_defect"] == pytest.approx(0.0, abs=1e-12)
        if self.open:
            # my recount of the conversions and of the boundary flux agrees with the model's
            assert self.n_in.tolist() == [d["particles_in_left"], d["particles_in_right"]]
            assert self.n_out.tolist() == [d["particles_out_left"], d["particles_out_right"]]
            assert np.allclose(self.flux, [d["boundary_flux_left"], d["boundary_flux_right"]],
                               rtol=1e-12, atol=1e-15)
            col = FLUX_COLUMNS * max(self.hb_max, m.dx) * m.dx
            for s in range(2):
                if m._open[s]:
                    assert abs(led["count_minus_flux"][s]) <= col, (s, led["count_minus_flux"], col)
            assert self.excess <= OPEN_ENERGY_TOL * self.entered_max, led
        else:
            assert m.particles.created == self.created0 and m.particles.deleted == self.deleted0
            assert self.excess <= CLOSED_ENERGY_TOL * self.pe_scale, led
            # the mechanical energy can only grow by what the compression held at the start
            assert self.excess_mech <= self.el0 + CLOSED_ENERGY_TOL * self.pe_scale, led
        print(f"\n{led}")
        return led


# ---------------------------------------------------------------- still tank, 20 s
@pytest.mark.parametrize("ratio, duration", [(10, 5.0), pytest.param(10, 20.0, marks=pytest.mark.slow),
                                             pytest.param(20, 20.0, marks=pytest.mark.slow)])
def test_still_tank_for_20_s(ratio, duration):
    # Given still water H = 0.5 m deep in a 1 m tank with walls, H/dx = ratio
    H = 0.5
    m = WCSPH2D(0.0, 1.0, H / ratio, bed=0.0, surface=H, **terms())
    n0 = m.particles.count(K.FLUID)
    # When it runs 20 s (5 s in the fast subset); the count may not change at all
    w = Watch(m, (n0, n0)).run(duration)
    led = w.assert_closed()
    # Then it is still at rest: the fastest particle below 2 % of sqrt(g H) at the end (the
    # settling of the lattice peaks higher, in the first second), density within 1 %
    assert m._vmax <= 0.02 * math.sqrt(G * H)
    assert 0.99 <= led["rho_range"][0] and led["rho_range"][1] <= 1.01


# ---------------------------------------------------------------- supercritical inflow
# At dx = 1 cm this case once sent the bottom fluid particle of the first column (x = 0.005 m)
# through the bed at t = 0.022 s: the impulsive 2 m/s inflow raises a water-hammer pressure
# (rho c0 u ~ 50 kPa) in the still water next to the buffer, and the bed's wall particles,
# extrapolating their pressure from the buffer's hydrostatic particles too, were left at
# ~1/3 of it: the fluid particle was pushed into the bed. Walls now extrapolate from fluid only.


@pytest.mark.parametrize("dx, outlet, duration", [
    (0.02, "open", 1.5), pytest.param(0.02, "open", 2.0, marks=pytest.mark.slow),
    pytest.param(0.02, "level", 2.0, marks=pytest.mark.slow),
    pytest.param(0.01, "open", 2.0, marks=pytest.mark.slow)])
def test_supercritical_inflow(dx, outlet, duration):
    # Given still water 0.15 m deep in a 2 m channel and, at t = 0, a supercritical discharge
    # inlet (q = 0.2 m^2/s at 0.1 m: u = 2 m/s, Froude 2.0; its conjugate depth 0.24 m is above
    # the still depth, so the inlet is not drowned), ending in an open or a level outlet
    h_in, u_in, h0 = 0.1, 2.0, 0.15
    right = OpenBoundary("open") if outlet == "open" else OpenBoundary("level", level=h0)
    m = WCSPH2D(0.0, 2.0, dx, bed=0.0, surface=h0, sound_speed=25.0, wall_viscosity=False,
                left=OpenBoundary("discharge", q=h_in * u_in, level=h_in), right=right, **terms())
    n0 = m.particles.count(K.FLUID) + m.particles.count(K.BUFFER)
    # When the bore it starts runs through the channel and out (it reaches the outlet at 1.1 s;
    # 1.5 s in the fast subset, 2 s); count bounds: between half the start and the channel
    # full to 0.5 m
    w = Watch(m, (n0 // 2, int(0.5 * 2.0 / dx ** 2))).run(duration)
    led = w.assert_closed()
    # Then the inlet imposed both depth and velocity throughout (the regime switched), and
    # particles entered and left
    assert led["regimes"]["left"] == {"supercritical inflow": w.steps}
    assert led["created"] > 0 and led["deleted"] > 0
    assert m.diagnostics()["particles_in_left"] > 0 and m.diagnostics()["particles_out_right"] > 0


# ---------------------------------------------------------------- solitary wave H/d = 0.6 breaking
def beach(d, slope, x_toe):
    """Flat bed at -d up to x_toe, then a plane beach of the given slope (still level 0)."""
    return lambda x: np.clip((np.asarray(x, float) - x_toe) * slope, 0.0, None) - d


@pytest.mark.parametrize("ratio, duration", [(8, 3.5), pytest.param(16, 5.0, marks=pytest.mark.slow)])
def test_solitary_wave_breaking_on_a_beach(ratio, duration):
    # Given a solitary wave H/d = 0.6 (d = 0.2 m) generated by a left wave side over 0.3 m of
    # flat bed, then a 1:10 beach up to the right wall at 4.3 m, 0.2 m above the still level
    # (shoreline at x = 2.3 m). Its slope parameter 1.52 s / sqrt(H/d) = 0.20 < 0.3: a
    # plunging breaker (Grilli, Svendsen & Subramanya 1997, doi:10.1061/(ASCE)0733-950X(1997)123:3(102))
    d, a = 0.2, 0.12
    dx = d / ratio
    k = math.sqrt(3 * a / (4 * d * d * (d + a)))
    crest = -4.0 / k                      # eta(x = 0, t = 0) = a sech^2(4) = 1.3e-3 a
    # c0 = 30 m/s >= 10 u_max: the fastest particle (the jet and run-up tongue) reaches 2.8 m/s
    # at dx = d/16 (measured at c0 = 25: 2.81 m/s, above c0/10; the breaker's phase speed
    # sqrt(g (d + a)) is 1.77 m/s and the tongue's sqrt(2 g R) about 2.4 m/s)
    m = WCSPH2D(0.0, 4.3, dx, bed=beach(d, 0.1, 0.3), surface=0.0, sound_speed=30.0,
                left=OpenBoundary("wave", wave={"kind": "solitary", "amplitude": a, "crest": crest}),
                right=None, **terms(alpha=0.1))
    n0 = m.particles.count(K.FLUID) + m.particles.count(K.BUFFER)
    # When it enters (the crest passes x = 0 at 4 / (k c) = 0.85 s), shoals, breaks and runs up
    # (3.5 s: the top of the run-up; 5 s: and back down); count bounds: the start +- twice the
    # wave's volume 4 a / k
    vol = 4 * a / k / dx ** 2
    w = Watch(m, (int(n0 - 2 * vol), int(n0 + 2 * vol))).run(duration)
    led = w.assert_closed()
    # Then the wave entered (particles created) and ran up the beach above the still level
    # by more than half its height, with the speeds of a breaker, below c0 / 10
    assert led["created"] > 0 and m.diagnostics()["particles_in_left"] > 0
    assert led["zmax"] > 0.5 * a
    assert 1.0 < led["vmax"] <= 0.1 * m.c0


# ---------------------------------------------------------------- dam break on a dry bed over a bump
@pytest.mark.parametrize("ratio, duration", [(20, 2.0), pytest.param(40, 3.0, marks=pytest.mark.slow)])
def test_dam_break_on_a_dry_bed_over_a_bump(ratio, duration):
    # Given a 0.5 m x 0.5 m column released onto the dry bed of a 2 m tank with a bump
    # 0.15 m high (0.3 m half-width) at x = 1.2 m
    H = 0.5
    bed = lambda x: 0.15 * np.clip(1 - ((np.asarray(x, float) - 1.2) / 0.3) ** 2, 0.0, None)
    m = WCSPH2D(0.0, 2.0, H / ratio, bed=bed, surface=lambda x: np.where(np.asarray(x) < 0.5, H, np.nan),
                top=1.0, **terms(alpha=0.05))
    n0 = m.particles.count(K.FLUID)
    # When it runs 2 s (over the bump, against the far wall and back; 3 s in the slow version)
    w = Watch(m, (n0, n0)).run(duration)
    led = w.assert_closed()
    # Then it lost energy (about half: the surges break), never gained any
    assert led["energy_end"] < led["energy_start"]
