"""The near field's model: 2D vertical-plane weakly-compressible SPH in a tank with a bed.

Implements the model protocol of DESIGN.md (``name``, ``time``, ``max_dt()``,
``step(dt)``, ``diagnostics()``, ``to_dataset()``, ``describe()``, ``check()``)
plus ``eta_at(xs, out)`` for gauges and ``columns(xs)`` (free surface, depth and
depth-mean velocity on vertical lines: what the coupling measures). ``WCSPH2D``
wires the parts and integrates; the parts live apart:

    layout.py                kinds, state rows, check codes
    kernels/                 the numba kernels, by concern (their equations in kernels/__init__.py)
    particles.py             storage: a struct of arrays with free lists
    lattice.py               the initial particles as plain data
    grid.py                  the neighbour grid and the sort
    buffers.py               the open sides: buffer zones, boundary state, ledger
    views.py, runup.py       readings: diagnostics, columns, gauges, snapshots; the shoreline
    terms.py                 the optional terms and the sides' descriptions

Geometry. The fluid region is ``x_start <= x <= x_end`` above the bed z_b(x),
filled on a lattice of spacing dx (``lattice.py``); ``layers`` = ceil(2h/dx)
rows of bed particles and columns of wall particles fill the kernel support
behind every wall. Bed particles are stacked vertically under each column, so
a bed of slope s has boundary layers (layers dx)/sqrt(1 + s^2) thick normal to
it: enough up to slopes of about 1:2.
"""
import math
from collections import namedtuple

import numba
import numpy as np

from . import kernels as K
from . import openbc as OB
from .buffers import OpenSides, lattice_volume_scale, volume_weights  # noqa: F401 (re-exported)
from .grid import CellGrid
from .lattice import build_lattice, default_buffer_layers, default_layers
from .particles import Particles
from .runup import RUNUP_LAYERS, Shoreline  # noqa: F401 (re-exported)
from .terms import (BedFrictionManning, DensityDiffusionAntuono, DensityDiffusionFourtakas, DensityDiffusionMolteni,
                    KernelGradientCorrection,
                    OpenBoundary, ViscosityArtificial, ViscosityBreaking, ViscosityLaminar,
                    ViscosityMixingLength, Wall, PairTerms, pair_terms)
from .views import Columns, Views  # noqa: F401 (re-exported)
from .checkpoint import BlowUp, Checkpoints, legacy_state  # noqa: F401 (re-exported)


# the wall contact safeguard as the pair loop takes it (``kernels.force_and_update``)
Contact = namedtuple("Contact", "distance column_top bed_x0 bed_dx bed_z x_left x_right")


class WCSPH2D(Views, Shoreline, Checkpoints):
    """Weakly-compressible SPH in the vertical (x, z) plane, walls and a bed of boundary particles.

    Parameters
    ----------
    x_start, x_end : float
        Fluid region (m); ``(x_end - x_start) / particle_spacing`` must be whole.
    particle_spacing : float
        dx (m); every particle has mass rho0 dx^2 (per unit width).
    bed : callable or float
        z_b(x) (m), vectorised.
    surface : callable or float or None
        Initial surface elevation eta_0(x) (m), vectorised: fluid fills
        z_b < z < eta_0 (whole rows of dx); NaN or below the bed is dry.
    velocity : float or callable
        Initial horizontal velocity of the fluid (m/s), or u_0(x) vectorised
        (depth-uniform: e.g. a long wave's u = c eta / (h + eta)).
    kinematics : callable or None
        (u, w, p_nh) = kinematics(x, z) for the initial fluid particles, in place
        of ``velocity``'s depth-uniform u and w = 0: a wave's vertical structure
        (e.g. a Serre-Green-Naghdi solitary wave's) and its non-hydrostatic
        pressure p_nh (Pa), added to the hydrostatic one in the initial density.
    gravity, density : float
        g (m/s^2) and the reference density rho0 (kg/m^3).
    sound_speed : float or None
        c0 (m/s); default 10 sqrt(2 g H_max), H_max the largest initial depth:
        no particle can move faster than free fall from the highest surface,
        so the Mach number stays <= 0.1 and density varies by ~1 %.
    smoothing_ratio : float
        h / dx (Wendland C2 support is 2h); default 1.3.
    cfl : float
        dt <= cfl h / (c0 + max|v|); default 0.2. Also dt <= 0.25 sqrt(h / max|a|)
        and, with laminar viscosity, dt <= 0.125 h^2 / nu (Monaghan 1992;
        Morris et al. 1997; the mixing-length model: its largest nu of the
        last step).
    viscosity : ViscosityArtificial, ViscosityBreaking, ViscosityLaminar, ViscosityMixingLength or None
    density_diffusion : DensityDiffusionFourtakas, DensityDiffusionAntuono, DensityDiffusionMolteni or None
    kernel_gradient_correction : KernelGradientCorrection or None
    friction : BedFrictionManning or None
        Bed friction on the particles next to the bed (``kernels.friction``);
        None: a frictionless bed.
    left, right : Wall or OpenBoundary
        Side boundaries. An open side has no wall: a buffer zone ``layers``
        columns wide (>= 2h) lies outside the fluid region (see ``_open_update``).
    top : float or None
        Ceiling above the highest bed point (m): height of the side walls;
        default twice the largest initial depth plus the wall layers.
    layers : int or None
        Rows of boundary particles; default ceil(2 h / dx).
    buffer_layers : int or None
        Columns of dx in an open side's buffer zone (``buffers.OpenSides``).
        Default: ``layers`` (one kernel support), or ceil(8 h / dx) (four
        supports) when a side is ``external`` (coupled): under waves the
        buffer's particles swing by the flow's excursion and its outer columns
        are seeded as they come in, and a buffer one support wide lets the
        fluid next to it lag the buffer's velocity
        (``benchmarks/coupled_validation.py regular --buffer-layers`` measures it).
    wall_viscosity : bool
        True: walls are at rest in the viscous terms (no slip); False: free slip.
    density_range : (float, float)
        ``check()`` fails when a fluid density leaves [lo rho0, hi rho0];
        default (0.8, 1.25): a run with c0 >= 10 u_max stays within a few %.
    euler_every : int
        An Euler step every this many steps couples the leapfrog branches (40, as SPHysics).
    spare_capacity : int
        Extra free slots beyond the initial particles (for open boundaries).
    column_spacing : float or None
        Spacing of the surface-sampling columns ``xs`` of ``to_dataset`` (default dx).
    backend : "cpu" or "cuda"
        Where the step runs: numba on the CPU's cores, or a CUDA device through
        numba-cuda (``sph.device``: the particles stay there between steps; what
        reads them on the host copies them back first).
    cell_reach : int
        Cells of the neighbour list have side 2h / cell_reach and a particle
        looks ``cell_reach`` cells each way: 2 (cells of side h, 25 cells, about
        42 candidates for 21 neighbours at h = 1.3 dx) visits a third fewer
        candidates than 1 (cells of side 2h, 9 cells, about 61).
    """

    name = "nearfield"

    def __init__(self, x_start, x_end, particle_spacing, bed=0.0, surface=None, velocity=0.0,
                 gravity=9.81, density=1000.0, sound_speed=None, smoothing_ratio=1.3, cfl=0.2,
                 viscosity=None, density_diffusion=None, kernel_gradient_correction=None,
                 left=None, right=None, top=None, layers=None, wall_viscosity=True,
                 density_range=(0.8, 1.25), euler_every=40, spare_capacity=0,
                 column_spacing=None, cell_reach=2, kinematics=None, buffer_layers=None,
                 friction=None, backend="cpu"):
        x_start, x_end, dx = float(x_start), float(x_end), float(particle_spacing)
        if not x_end > x_start:
            raise ValueError(f"x = [{x_start}, {x_end}]: x_end must exceed x_start")
        if not dx > 0.0:
            raise ValueError(f"particle_spacing = {dx}: must be > 0")
        ncol = int(round((x_end - x_start) / dx))
        if ncol < 1 or abs(ncol * dx - (x_end - x_start)) > 1e-6 * dx:
            raise ValueError(f"particle_spacing = {dx:g} does not divide the length "
                             f"{x_end - x_start:g} m into whole columns")
        if viscosity is not None and not isinstance(viscosity, (ViscosityArtificial, ViscosityBreaking,
                                                                ViscosityLaminar, ViscosityMixingLength)):
            raise TypeError("viscosity must be ViscosityArtificial, ViscosityBreaking, ViscosityLaminar, "
                            "ViscosityMixingLength or None")
        if density_diffusion is not None and not isinstance(
                density_diffusion, (DensityDiffusionMolteni, DensityDiffusionFourtakas,
                                    DensityDiffusionAntuono)):
            raise TypeError("density_diffusion must be DensityDiffusionFourtakas, "
                            "DensityDiffusionAntuono, DensityDiffusionMolteni or None")
        if kernel_gradient_correction is not None and not isinstance(
                kernel_gradient_correction, KernelGradientCorrection):
            raise TypeError("kernel_gradient_correction must be KernelGradientCorrection or None")
        if friction is not None and not isinstance(friction, BedFrictionManning):
            raise TypeError("friction must be BedFrictionManning or None")
        if backend not in ("cpu", "cuda"):
            raise ValueError(f"backend = {backend!r}: must be 'cpu' or 'cuda'")
        if not smoothing_ratio > 0.0:
            raise ValueError(f"smoothing_ratio = {smoothing_ratio}: must be > 0")
        if not 0.0 < cfl <= 1.0:
            raise ValueError(f"cfl = {cfl}: must be in (0, 1]")
        self.left = left if left is not None else Wall()
        self.right = right if right is not None else Wall()
        for side, b in (("left", self.left), ("right", self.right)):
            if not isinstance(b, (Wall, OpenBoundary)):
                raise TypeError(f"{side}: must be Wall or OpenBoundary")
        self._open = [isinstance(b, OpenBoundary) for b in (self.left, self.right)]
        self.x_start, self.x_end, self.dx = x_start, x_end, dx
        self.g = float(gravity)
        self.rho0 = float(density)
        if not 0.0 < self.rho0 <= 1e5:
            raise ValueError(f"density = {density}: must be > 0 and <= 1e5 kg/m^3")
        self.h = float(smoothing_ratio) * dx
        self.smoothing_ratio = float(smoothing_ratio)
        self.cfl = float(cfl)
        self.viscosity = viscosity
        self.density_diffusion = density_diffusion
        self.kgc = kernel_gradient_correction
        self.friction = friction
        self.wall_viscosity = bool(wall_viscosity)
        self.density_range = (float(density_range[0]), float(density_range[1]))
        self.euler_every = int(euler_every)
        self.layers = int(layers) if layers is not None else default_layers(self.h, dx)
        # the open sides' buffer zone, columns of dx: see the class docstring (buffer_layers)
        if buffer_layers is None:
            coupled = any(isinstance(b, OpenBoundary) and b.kind == "external" for b in (self.left, self.right))
            buffer_layers = default_buffer_layers(self.h, dx, self.layers, coupled)
        if int(buffer_layers) < 1:
            raise ValueError(f"buffer_layers = {buffer_layers}: must be >= 1")
        self.buffer_layers = int(buffer_layers)
        # the wall contact safeguard (kernels.force_and_update): pushes a fluid particle off the
        # bed line or a side wall when closer than dx / 5; a settled flow never comes that
        # close (the lattice on the flagship's 1:19.85 beach starts 0.25 dx above the bed),
        # a thin swash does
        self.wall_contact = 0.2 * dx
        self.mass = self.rho0 * dx * dx
        bed_fn = bed if callable(bed) else (lambda x, _b=float(bed): np.full_like(np.asarray(x, float), _b))
        self._bed_fn = bed_fn
        vel_fn = velocity if callable(velocity) else (
            lambda x, _v=float(velocity): np.full_like(np.asarray(x, float), _v))

        # ---------------------------------------------------------- lattice
        L = self.layers
        lat = build_lattice(x_start, x_end, dx, ncol, bed_fn, surface, L, top, self.h, self._open,
                            self.buffer_layers)
        xc, zb_c, eta0, nrow = lat.xc, lat.zb_c, lat.eta0, lat.nrow
        fx, fz, feta = lat.fluid_x, lat.fluid_z, lat.fluid_eta
        self.depth_max = depth_max = lat.depth_max
        self.top, self.z_ceiling = lat.top, lat.z_ceiling
        # bed table for check() and columns: the bed at the bed-particle columns
        self._bed_x0, self._bed_dx, self._bed_z = lat.bed_x0, lat.bed_dx, lat.bed_z
        self._landward = lat.landward

        # ---------------------------------------------------------- sound speed, EOS
        if sound_speed is None:
            if depth_max <= 0.0:
                raise ValueError("sound_speed: no water at t = 0 to derive it from; give it")
            sound_speed = 10.0 * math.sqrt(2.0 * self.g * depth_max)
        self.c0 = float(sound_speed)
        if not 0.0 < self.c0 <= 1e4:
            # beyond, rho0 c0^2 (the equation of state's stiffness) overflows a float
            raise ValueError(f"sound_speed = {sound_speed}: must be > 0 and <= 1e4 m/s")
        self.b_eos = self.rho0 * self.c0 ** 2 / K.GAMMA

        # ---------------------------------------------------------- storage
        bux, buz, bueta = lat.buffer_x, lat.buffer_z, lat.buffer_eta
        n_f = fx.size
        # open sides: room for the region to fill up to the ceiling and for the buffers to
        # follow any depth
        if any(self._open):
            nz_all = int(math.ceil((self.z_ceiling - float(np.min(zb_c))) / dx)) + 2
            spare_capacity = max(int(spare_capacity), (ncol + 2 * max(L, self.buffer_layers) + 4) * nz_all)
        self.particles = Particles(n_f + lat.wall_x.size + bux.size + int(spare_capacity))
        P = self.particles
        p_h = self.rho0 * self.g * (feta - fz)
        if kinematics is None:
            u_f, w_f = np.asarray(vel_fn(fx), float), 0.0
        else:
            u_f, w_f, p_nh = (np.broadcast_to(np.asarray(a, float), fx.shape)
                              for a in kinematics(fx, fz))
            p_h = p_h + p_nh
        rho_f = self.rho0 * (np.maximum(p_h, 0.0) / self.b_eos + 1.0) ** (1.0 / K.GAMMA)
        P.add(K.FLUID, fx, fz, u=u_f, w=w_f, rho=rho_f)
        P.add(K.WALL, lat.wall_x, lat.wall_z, u=0.0, w=0.0, rho=self.rho0)
        if bux.size:
            p_b = self.rho0 * self.g * (bueta - buz)
            P.add(K.BUFFER, bux, buz, u=np.asarray(vel_fn(bux), float), w=0.0,
                  rho=self.rho0 * (p_b / self.b_eos + 1.0) ** (1.0 / K.GAMMA))
        self.n_fluid0 = n_f
        self._vscale_cache = {}  # eta_volume_at: the lattice normalisation per gauge set
        self.sides = OpenSides(self, vel_fn, eta0, xc, zb_c, nrow)

        # ---------------------------------------------------------- neighbour grid
        self.grid = CellGrid(x_start - L * dx, x_end + L * dx, float(np.min(lat.wall_z)), self.z_ceiling,
                             self.h, cell_reach, P.capacity)
        # per cell column, the highest bed in it plus the contact distance: a particle above
        # it skips the wall contact safeguard's bed lookup (kernels.force_and_update)
        self._contact_top = self.grid.column_tops(self._bed_x0, self._bed_dx, self._bed_z) + self.wall_contact
        # bed friction: g n^2, and its work array, columns of width dx over the grid's width
        self._gn2 = self.g * friction.n ** 2 if friction is not None else None
        self._fric_cols = np.zeros((5, int(math.ceil(self.grid.ncx * self.grid.cs / dx)) + 1
                                    if friction is not None else 1))
        self._shore = None
        self._stats = np.zeros((2, P.capacity))
        self.n_fluid = 0
        self.n_wall = 0

        # ---------------------------------------------------------- term arguments (None = absent)
        wet0 = eta0 > zb_c
        self.terms = pair_terms(viscosity, density_diffusion, kernel_gradient_correction, self.h, dx,
                                self.rho0, self.g, self.c0,
                                float(np.max(eta0[wet0])) if np.any(wet0) else 0.0)
        # the conservative part alone (the initial correction's pair loop): the correction only
        self._conservative = PairTerms(alpha=None, nu=None, delta=None, hydro_dg=None, kgc=self.terms.kgc,
                                       beta_coef=None, renorm=None, eddy=None, brk=None)
        self._numax = viscosity.nu if self.terms.eddy is not None else 0.0
        self.kgc_every = self.kgc.every if self.kgc is not None else 1
        if self.kgc is not None:
            lw = 1.0 / lattice_moment(self.h, dx)
            walls = P.kind[:P.n_used] != K.FLUID
            P.S[K.LXX, :P.n_used][walls] = lw
            P.S[K.LZZ, :P.n_used][walls] = lw
        self._l_lattice = 1.0 / lattice_moment(self.h, dx) if self.kgc is not None else 1.0

        # ---------------------------------------------------------- columns for the output
        spacing = float(column_spacing) if column_spacing is not None else dx
        ncs = max(int(round((x_end - x_start) / spacing)), 1)
        self.xs = x_start + (np.arange(ncs) + 0.5) * (x_end - x_start) / ncs
        self.column_dz = 0.25 * dx

        self.time = 0.0
        self.steps = 0
        self._dt_prev = None
        self._since_euler = 0
        self._vmax = float(np.max(np.abs(vel_fn(fx)))) if fx.size else 0.0
        # the largest particle speed of the run (its Mach number against c0 checks the sound speed)
        self.speed_max = self._vmax
        self._amax = self.g
        self._device = None
        self._sort_from_state()
        if self.kgc is not None:
            self._initial_correction()
        self.backend = backend
        if backend == "cuda":
            from .device import CudaBackend
            self._device = CudaBackend(self)

    # ------------------------------------------------------------------ open sides (buffers.py)
    def interface_state(self, side):
        """(h, u) measured on the line inside ``side`` (0 left, 1 right): what a coupler reads
        (``buffers.OpenSides.interface_state``)."""
        return self.sides.interface_state(side)

    def reading_now(self, side):
        """The depth the measuring line of ``side`` reads now, unfiltered (``buffers.OpenSides.reading_now``)."""
        return self.sides.reading_now(side)

    def set_external(self, side, w_in, h_ext, u_ext, profile=None):
        """Data of an ``external`` side, set by a coupler before each step (``buffers.OpenSides.set_external``)."""
        self.sides.set_external(side, w_in, h_ext, u_ext, profile)

    def hold_surface_offset_unless_set(self, side):
        """Hold ``side``'s surface offset unless the scene set it: what a dispersive coupler asks."""
        self.sides.hold_surface_offset_unless_set(side)

    def account_clipped(self, side):
        """Booked boundary flux (m^2) side's bounded buffer account wrote off so far (see ``kernels.open_convert``)."""
        return float(self.sides.acc_clip[side])

    def regimes(self):
        """Steps spent in each boundary regime, per open side (walls report nothing)."""
        return self.sides.regimes()

    # ------------------------------------------------------------------ internals
    def _sort(self, n_slots):
        if self._device is not None:
            self.n_fluid, self.n_wall = self._device.sort(n_slots)
            return
        self.n_fluid, self.n_wall = self.grid.sort(self.particles, n_slots, self.rho0, self.b_eos)

    def _sort_from_state(self):
        """Sort after particles were added or removed between steps."""
        P = self.particles
        n = P.n_used
        P.SW[:, :n] = P.S[:K.NV_WORK, :n]
        P.kind_w[:n] = P.kind[:n]
        P.pid_w[:n] = P.pid[:n]
        P.kind[:n] = K.FREE
        self._sort(n)
        self._wall_pressure()

    def _wall_pressure(self):
        P = self.particles
        g = self.grid
        # an open side's buffer counts for the walls unless it imposes supercritical inflow
        self.sides.buf_walls[:] = self.sides.regime != OB.SUPERCRITICAL_INFLOW
        if self._device is not None:
            self._device.wall_pressure(self.sides.buf_walls, self.sides.x_mid)
            return
        K.wall_pressure(P.S, P.kind, P.pid, g.cells(), (g.wall_idx, self.n_wall),
                        (self.h, self.g, self.rho0, self.b_eos), (P.SW, P.kind_w, P.pid_w),
                        (self.sides.buf_walls, self.sides.x_mid), (g.fluid_idx, self.n_fluid), g.col_wet)

    def _pair_loop(self, dt, span, euler, kgc_update, terms=True):
        """``kernels.force_and_update``: the one pair loop of a step (``terms`` False: the conservative part only)."""
        P = self.particles
        g = self.grid
        t = self.terms if terms else self._conservative
        # the correction's refresh and the no-slip walls are flags of the compiled code (1 or None)
        flags = (1 if t.kgc is not None and kgc_update else None, 1 if self.wall_viscosity else None)
        if self._device is not None:
            self._device.pair_loop(t, flags, (self.h, self.mass, self.g, self.c0), (dt, span, euler),
                                   self.contact_args())
            return
        K.force_and_update(P.S, P.kind, P.pid, g.fluid_idx, self.n_fluid, P.SW, P.kind_w, P.pid_w,
                           self._stats, g.cells(), (self.h, self.mass, self.g, self.c0), (dt, span, euler),
                           t, flags, self.contact_args())

    def contact_args(self):
        """The wall contact safeguard's arguments of ``kernels.force_and_update`` (``Contact``)."""
        return Contact(self.wall_contact, self._contact_top, self._bed_x0, self._bed_dx, self._bed_z,
                       self.x_start if not self._open[0] else -np.inf,
                       self.x_end if not self._open[1] else np.inf)

    def perturb(self, jitter, seed):
        """Move every fluid particle by a uniform random offset in [-jitter, jitter] dx, x and z.

        A member of an ensemble (``cases.study``, ``--ensemble``): offsets of
        1e-6 dx are perturbations at the level of round-off, and the spread of
        a figure over members with different ``seed`` is the run-to-run spread
        of a chaotic flow (a breaking swash) that one run cannot show. Done
        before the first step; the neighbour sort and the kernel-gradient
        correction are redone.
        """
        if self.steps:
            raise RuntimeError("perturb: only before the first step")
        rng = np.random.default_rng(int(seed))
        f = self.fluid()
        P = self.particles
        P.S[K.X, f] += float(jitter) * self.dx * rng.uniform(-1.0, 1.0, f.size)
        P.S[K.Z, f] += float(jitter) * self.dx * rng.uniform(-1.0, 1.0, f.size)
        self._sort_from_state()
        if self.kgc is not None:
            self._initial_correction()

    def _initial_correction(self):
        """One pair loop with dt = 0: fills the kernel-gradient correction of the initial state."""
        P = self.particles
        self._wall_pressure()
        self._pair_loop(0.0, 0.0, True, True, terms=False)
        f = self.grid.fluid_idx[:self.n_fluid]
        for row in (K.LXX, K.LXZ, K.LZZ):
            P.S[row, f] = P.SW[row, f]

    # ------------------------------------------------------------------ protocol
    def max_dt(self):
        """Largest stable step: CFL, force and viscous limits (see the class docstring)."""
        dt = self.cfl * self.h / (self.c0 + self._vmax)
        if self._amax > 0.0:
            dt = min(dt, 0.25 * math.sqrt(self.h / self._amax))
        nu = self.terms.nu
        if nu is not None and nu > 0.0:
            dt = min(dt, 0.125 * self.h * self.h / nu)
        if self._numax > 0.0:
            dt = min(dt, 0.125 * self.h * self.h / self._numax)
        return dt

    def step(self, dt):
        """Advance by dt (s): one wall pass, one pair loop with the update, one sort."""
        P = self.particles
        if P.dirty:
            self._sort_from_state()
        else:
            self._wall_pressure()
        dt = float(dt)
        prev = self._dt_prev
        euler = (prev is None or self._since_euler >= self.euler_every - 1
                 or not 0.8 <= dt / prev <= 1.25)
        span = dt if euler else prev + dt
        kgc_update = self.steps % self.kgc_every == 0
        threaded = numba.get_num_threads() > 1 and self._device is None
        if threaded:
            chunksize = numba.set_parallel_chunksize(1)
        self._pair_loop(dt, span, euler, kgc_update)
        if threaded:
            numba.set_parallel_chunksize(chunksize)
        self._sort(P.n_used)
        if self._gn2 is not None and self._device is not None:
            self._device.bed_friction(dt, self._gn2)
        elif self._gn2 is not None:
            K.bed_friction(P.S, P.kind, self.grid.fluid_idx, self.n_fluid, dt, self._gn2, self.dx,
                           self.grid.x0, self._fric_cols, self._bed_x0, self._bed_dx, self._bed_z)
        self._update_numax()
        self._vmax, self._amax = (K.max_stats(self._stats, self.n_fluid) if self._device is None
                                  else self._device.max_stats(self.n_fluid))
        self.speed_max = max(self.speed_max, self._vmax)
        self._since_euler = 0 if euler else self._since_euler + 1
        self._dt_prev = dt
        self.time += dt
        self.steps += 1
        if self.sides.sides:
            self.sides.update(dt)

    def settle(self, duration, damping_time=None):
        """Relax the initial lattice: step for ``duration`` (s) with the velocities damped, then restart the clock.

        The lattice of the initial state is close to, not at, equilibrium: its
        release sets the water sloshing by a fraction of a millimetre (a few
        % of dx), which an open or coupled side sends out as waves. Settling
        steps the model with every fluid velocity multiplied by
        exp(-dt / damping_time) after each step (default: a tenth of
        ``duration``), open sides holding their data of t = 0, then sets the
        time, the step and particle counters, the boundary fluxes and the
        regime counts back to zero: the run starts from the settled state and
        its ledger from the settled volume. Measured on the 2 m channel of
        ``coupled_solitary`` (dx = 1 cm, 0.15 m deep, coupled): the largest
        surface the still SPH region sends to the far-field gauge 1.5 m away
        falls from 0.021 to 0.015 of the wave's amplitude with 1 s of settling
        (scene key ``nearfield.settle``).
        """
        duration = float(duration)
        if not duration >= 0.0:
            raise ValueError(f"settle duration = {duration!r}: must be >= 0")
        if duration == 0.0:
            return
        if any(self.sides.kind[s_] == OB.WAVE for s_ in self.sides.sides):
            raise ValueError("settle: a wave side generates its wave from t = 0; settle a model "
                             "with wall, open, discharge, level or external sides only")
        tau = 0.1 * duration if damping_time is None else float(damping_time)
        self.sides.settling = True
        try:
            while self.time < duration - 1e-12:
                dt = min(self.max_dt(), duration - self.time)
                self.step(dt)
                f = self.fluid()
                k = math.exp(-dt / tau)
                S = self.particles.S  # read after the step (a device backend copies it back)
                for row in (K.U, K.W, K.U1, K.W1):
                    S[row, f] *= k
        finally:
            self.sides.settling = False
        P = self.particles
        S = P.S
        self.time = 0.0
        self.steps = 0
        self._since_euler = 0
        self._dt_prev = None
        self._vmax = float(np.max(np.abs(S[K.U, self.fluid()]))) if self.n_fluid else 0.0
        self.sides.restart_ledger()
        P.created = 0
        P.deleted = 0
        self.settled = duration

    def _update_numax(self):
        """The largest particle viscosity of the mixing-length model (its step limit)."""
        if self.terms.eddy is not None:
            P = self.particles
            if self._device is not None:
                self._numax = max(self._device.max_nut(P.n_used), float(self.terms.eddy[1]))
            else:
                self._numax = float(np.max(P.S[K.NUT, :P.n_used], initial=self.terms.eddy[1]))



def lattice_moment(h, dx):
    """Diagonal of the first moment sum_b dx^2 F(r_ab) x_ab x_ab^T on a perfect square lattice (1 if exact)."""
    n = int(math.ceil(2.0 * h / dx)) + 1
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1))
    r = np.hypot(i, j) * dx
    f = np.array([K.kernel_f(v, h) for v in r.ravel()]).reshape(r.shape)
    return float(np.sum(dx * dx * f * (i * dx) ** 2))


def column_state(model, xs, dz=None):
    """Free surface, depth and depth-mean velocity of ``model`` on vertical lines at xs.

    The measurement of DESIGN.md (the founding talk's rule): SPH density on the
    line, water where rho > 0.5 rho0, crossings interpolated, velocity averaged
    over the water column. Returns ``Columns(x, eta, depth, u)``.
    """
    return model.columns(xs, dz)
