"""The near-field model: 2D vertical-plane weakly-compressible SPH in a tank with a bed.

Implements the model protocol of DESIGN.md (``name``, ``time``, ``max_dt()``,
``step(dt)``, ``diagnostics()``, ``to_dataset()``, ``describe()``, ``check()``)
plus ``eta_at(xs, out)`` for gauges and ``columns(xs)`` (free surface, depth and
depth-mean velocity on vertical lines: what the coupling measures). Numerics
and references are in ``kernels.py``; storage in ``particles.py``; optional
terms in ``terms.py``.

Geometry. The fluid region is ``x_start <= x <= x_end`` above the bed z_b(x).
Particles start on a lattice of spacing dx: column i at x_i = x_start + (i + 1/2) dx,
fluid at eta_0(x_i) - (j + 1/2) dx down to z_b(x_i) + dx/4 (a flat surface over
any bed; on a flat bed of whole rows, z_b + (j + 1/2) dx), bed particles at
z_b(x_i) - (k + 1/2) dx, k < layers, under the fluid region and under the side
walls, and ``layers`` columns of wall particles at x_start - (k + 1/2) dx and
x_end + (k + 1/2) dx up to the ceiling (``top`` above the highest bed point).
``layers`` = ceil(2h/dx) fills the kernel support behind every wall. Bed
particles are stacked vertically under each column, so a bed of slope s has
boundary layers (layers dx)/sqrt(1 + s^2) thick normal to it: enough up to
slopes of about 1:2.
"""
import math
from collections import namedtuple
from time import perf_counter as _clock

import numba
import numpy as np

from . import kernels as K
from .particles import Particles
from . import openbc as OB
from waves1d import terms as far_terms
from .terms import (DensityDiffusionAntuono, DensityDiffusionFourtakas, DensityDiffusionMolteni,
                    KernelGradientCorrection,
                    OpenBoundary, ViscosityArtificial, ViscosityBreaking, ViscosityLaminar,
                    ViscosityMixingLength, Wall)

Columns = namedtuple("Columns", "x eta depth u")

# the depth runup rule's threshold, in particle spacings (WCSPH2D.highest_depth_bed): a
# continuous film one particle thick
RUNUP_LAYERS = 1.0


class BlowUp(RuntimeError):
    """A numerical failure, with the time, place and quantity that went wrong."""

    def __init__(self, message, time=None, x=None, quantity=None, z=None):
        super().__init__(message)
        self.time = time
        self.x = x
        self.z = z
        self.quantity = quantity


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


class WCSPH2D:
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
    left, right : Wall or OpenBoundary
        Side boundaries. An open side has no wall: a buffer zone ``layers``
        columns wide (>= 2h) lies outside the fluid region (see ``_open_update``).
    top : float or None
        Ceiling above the highest bed point (m): height of the side walls;
        default twice the largest initial depth plus the wall layers.
    layers : int or None
        Rows of boundary particles; default ceil(2 h / dx).
    buffer_layers : int or None
        Columns of dx in an open side's buffer zone. Default: ``layers`` (one
        kernel support), or ceil(8 h / dx) (four supports) when a side is
        ``external`` (coupled). Under waves the buffer's particles swing by the
        flow's excursion (on ``coupled_regular_waves`` 2.7 dx each way) and
        its outer columns are seeded from the account as they come in: a
        buffer one support wide let the fluid next to it lag the buffer's
        velocity by 7 % (first harmonic, dx = 1 cm), its particles delivered
        3.6 % less than u_b h0 and the SPH wave stood 8 % / 15 % below the far
        field alone's at 0.5 / 1.5 m; 6 / 12 columns: lag 1.5 / 0.8 %; 11:
        -2.2 / -7.9 % and reflection 2.0 % instead of 2.9 %
        (``benchmarks/coupled_validation.py regular --buffer-layers``).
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
                 column_spacing=None, cell_reach=2, kinematics=None, buffer_layers=None):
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
        self.wall_viscosity = bool(wall_viscosity)
        self.density_range = (float(density_range[0]), float(density_range[1]))
        self.euler_every = int(euler_every)
        self.layers = int(layers) if layers is not None else int(math.ceil(2.0 * self.h / dx - 1e-9))
        # the open sides' buffer zone, columns of dx: see the class docstring (buffer_layers)
        if buffer_layers is None:
            coupled = any(isinstance(b, OpenBoundary) and b.kind == "external" for b in (self.left, self.right))
            buffer_layers = max(self.layers, int(math.ceil(8.0 * self.h / dx - 1e-9))) if coupled else self.layers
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
        xc = x_start + (np.arange(ncol) + 0.5) * dx
        zb_c = np.asarray(bed_fn(xc), float)
        if surface is None:
            eta0 = np.full(ncol, -np.inf)
        elif callable(surface):
            eta0 = np.asarray(surface(xc), float)
        else:
            eta0 = np.full(ncol, float(surface))
        eta0 = np.where(np.isfinite(eta0), eta0, -np.inf)
        # rows hang from the surface, z = eta_0 - (j + 1/2) dx, down to a quarter dx above the
        # bed: a flat initial surface over any bed (rows stacked on a sloping bed would
        # leave it jagged by up to dx and start waves at once)
        nrow = np.floor((eta0 - zb_c) / dx + 0.25 + 1e-9)
        nrow = np.where(nrow > 0, nrow, 0).astype(np.int64)
        fx = np.repeat(xc, nrow)
        fz = np.concatenate([eta0[i] - (np.arange(nrow[i]) + 0.5) * dx for i in range(ncol)]) \
            if ncol else np.zeros(0)
        feta = np.repeat(eta0, nrow)
        depth_max = float(np.max(np.where(nrow > 0, eta0 - zb_c, 0.0))) if np.any(nrow > 0) else 0.0
        self.depth_max = depth_max
        zb_top = float(np.max(zb_c))
        zb_all = np.asarray(bed_fn(np.array([x_start, x_end])), float)
        zb_top = max(zb_top, float(np.max(zb_all)))
        self.top = float(top) if top is not None else max(2.0 * depth_max, 4.0 * self.h) + L * dx
        self.z_ceiling = zb_top + self.top
        # bed particles under the region and the side walls
        ib = np.arange(-L, ncol + L)
        bx = x_start + (ib + 0.5) * dx
        bzb = np.asarray(bed_fn(np.clip(bx, x_start, x_end)), float)
        wx = np.repeat(bx, L)
        wz = (bzb[:, None] - (np.arange(L)[None, :] + 0.5) * dx).ravel()
        walls_x = [wx]
        walls_z = [wz]
        for s_, (side_x, sgn, zb_side) in enumerate(((x_start, -1.0, float(bzb[L])),
                                                      (x_end, 1.0, float(bzb[L + ncol - 1])))):
            if self._open[s_]:
                continue
            nz = int(math.floor((self.z_ceiling - zb_side) / dx))
            zz = zb_side + (np.arange(nz) + 0.5) * dx
            for k in range(L):
                walls_x.append(np.full(nz, side_x + sgn * (k + 0.5) * dx))
                walls_z.append(zz)
        wx = np.concatenate(walls_x)
        wz = np.concatenate(walls_z)
        # bed table for check() and columns: the bed at the bed-particle columns
        self._bed_x0 = float(bx[0])
        self._bed_dx = dx
        self._bed_z = np.ascontiguousarray(bzb)
        # the shoreline rules walk landward: towards the side whose bed is higher
        self._landward = 1 if bzb[-1] >= bzb[0] else -1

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
        n_f, n_w = fx.size, wx.size
        # open sides: initial buffer columns at x_b + s (k + 1/2) dx, k < layers, rows hanging
        # from the initial surface at the boundary like the fluid's; room for the region
        # to fill up to the ceiling and for the buffers to follow any depth
        bux, buz, bueta = [], [], []
        for s_, (xb, sgn) in enumerate(((x_start, -1.0), (x_end, 1.0))):
            if not self._open[s_]:
                continue
            zb_b = float(bed_fn(np.array([xb]))[0])
            e_b = float(eta0[0] if s_ == 0 else eta0[-1]) if ncol else -np.inf
            nr = int(np.floor((e_b - zb_b) / dx + 0.25 + 1e-9)) if np.isfinite(e_b) else 0
            for k in range(self.buffer_layers):
                for j in range(max(nr, 0)):
                    bux.append(xb + sgn * (k + 0.5) * dx)
                    buz.append(e_b - (j + 0.5) * dx)
                    bueta.append(e_b)
        bux, buz, bueta = np.array(bux), np.array(buz), np.array(bueta)
        if any(self._open):
            nz_all = int(math.ceil((self.z_ceiling - float(np.min(zb_c))) / dx)) + 2
            spare_capacity = max(int(spare_capacity), (ncol + 2 * max(L, self.buffer_layers) + 4) * nz_all)
        self.particles = Particles(n_f + n_w + bux.size + int(spare_capacity))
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
        P.add(K.WALL, wx, wz, u=0.0, w=0.0, rho=self.rho0)
        if bux.size:
            p_b = self.rho0 * self.g * (bueta - buz)
            P.add(K.BUFFER, bux, buz, u=np.asarray(vel_fn(bux), float), w=0.0,
                  rho=self.rho0 * (p_b / self.b_eos + 1.0) ** (1.0 / K.GAMMA))
        self.n_fluid0 = n_f
        self._vscale_cache = {}  # eta_volume_at: the lattice normalisation per gauge set
        self._init_open(vel_fn, eta0, zb_c)
        # a side measuring by volume reads the lattice's whole rows, not the initial surface:
        # their offset at t = 0 on the measuring line is taken off every reading (see
        # kernels.volume_line), so that still water reads its own depth
        self._vol_offset = np.zeros(2)
        for s_ in range(2):
            if self._by_volume[s_] and ncol:
                xm = self._ob_xm[s_]
                w = volume_weights(xm, xc, self.h)
                h_lattice = float(np.sum(w * nrow)) * dx * dx * self._vol_scale[s_]
                h_surface = float(np.interp(xm, xc, np.where(nrow > 0, eta0 - zb_c, 0.0)))
                self._vol_offset[s_] = h_lattice - h_surface

        # ---------------------------------------------------------- cell grid (cells of side 2h / reach)
        self._reach = int(cell_reach)
        cs = 2.0 * self.h / self._reach
        gx0 = x_start - L * dx - cs
        gx1 = x_end + L * dx + cs
        gz0 = float(np.min(wz)) - cs
        gz1 = self.z_ceiling + cs
        self._gx0, self._gz0, self._inv_cs = gx0, gz0, 1.0 / cs
        self._ncx = int(math.ceil((gx1 - gx0) / cs))
        self._ncz = int(math.ceil((gz1 - gz0) / cs))
        cap = P.capacity
        # per cell column, the highest bed in it plus the contact distance: a particle above
        # it skips the wall contact safeguard's bed lookup (kernels.force_and_update)
        xn = self._bed_x0 + self._bed_dx * np.arange(self._bed_z.size)
        xe = gx0 + cs * np.arange(self._ncx + 1)  # column edges; the bed is linear between nodes
        zb_e = np.interp(xe, xn, self._bed_z)
        top = np.maximum(zb_e[:-1], zb_e[1:])
        col = np.clip(np.floor((xn - gx0) / cs).astype(np.int64), 0, self._ncx - 1)
        np.maximum.at(top, col, self._bed_z)
        self._contact_top = top + self.wall_contact
        self._cell_start = np.zeros(self._ncx * self._ncz + 2, dtype=np.int64)
        self._perm = np.zeros(cap, dtype=np.int64)
        self._cellw = np.zeros(cap, dtype=np.int64)
        self._col_wet = np.zeros(self._ncx + 1, dtype=np.int64)
        self._n_sorts = 0  # sorts so far: what the runup rules' shared candidates are keyed on
        self._shore = None
        self._fluid_idx = np.zeros(cap, dtype=np.int64)
        self._wall_idx = np.zeros(cap, dtype=np.int64)
        self._stats = np.zeros((2, cap))
        self.n_fluid = 0
        self.n_wall = 0

        # ---------------------------------------------------------- term arguments (None = absent)
        self._alpha = (viscosity.alpha if isinstance(viscosity, (ViscosityArtificial, ViscosityBreaking))
                       or (isinstance(viscosity, ViscosityMixingLength) and viscosity.alpha > 0.0)
                       else None)
        # the mixing-length viscosity's (l^2, nu0, 1 from the vorticity / 0 from the strain
        # rate); its per-particle nu in row NUT
        self._eddy = ((viscosity.length ** 2, viscosity.nu,
                       1.0 if viscosity.rate == "vorticity" else 0.0)
                      if isinstance(viscosity, ViscosityMixingLength) else None)
        self._numax = viscosity.nu if self._eddy is not None else 0.0
        # the breaking switch's (r, onset^2 g, still level, least depth dx, memory); each
        # particle's breaker marker in row NUT (0: unbroken, as every new particle starts)
        self._brk = None
        if isinstance(viscosity, ViscosityBreaking):
            level = viscosity.level
            if level is None:
                wet0 = eta0 > zb_c
                level = float(np.max(eta0[wet0])) if np.any(wet0) else 0.0
            self._brk = (0.5 * (viscosity.alpha_broken / viscosity.alpha - 1.0),
                         viscosity.onset ** 2 * self.g, float(level), dx, viscosity.memory)
        # the quadratic term's coefficient 2 beta h^2 (kernels.force_and_update); None: not compiled
        self._beta_coef = (2.0 * viscosity.beta * self.h ** 2
                           if isinstance(viscosity, ViscosityArtificial) and viscosity.beta > 0.0 else None)
        self._nu = viscosity.nu if isinstance(viscosity, ViscosityLaminar) else None
        self._delta = density_diffusion.delta if density_diffusion is not None else None
        # rho0 g / c0^2: Fourtakas' hydrostatic difference per metre, or, for Antuono's
        # renormalised gradients (rows GRX, GRZ), the buffer's hydrostatic gradient
        dg = self.rho0 * self.g / self.c0 ** 2
        self._hydro_dg = dg if density_diffusion is not None and density_diffusion.hydrostatic else None
        self._renorm = dg if density_diffusion is not None and density_diffusion.renormalised else None
        self._kgc = self.kgc.det_min if self.kgc is not None else None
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
        self._sort_from_state()
        if self.kgc is not None:
            self._initial_correction()

    # ------------------------------------------------------------------ open boundaries
    def _init_open(self, vel_fn, eta0, zb_c):
        """Per-side open-boundary data: kind, parameters, boundary state, ledger counters."""
        self._ob_kind = np.zeros(2, dtype=np.int64)
        self._ob_method = np.zeros(2, dtype=np.int64)
        self._ob_params = np.zeros((2, OB.N_PARAMS))
        self._ob_tau = np.zeros(2)
        self._mass_tau = np.zeros(2)  # flux-consistency nudge of the buffer velocity (s; 0: off)
        self._vcorr = np.zeros(2)     # its inward velocity correction (m/s)
        self._ob_zb = np.zeros(2)
        self._ob_xb = np.array([self.x_start, self.x_end])
        # state: h_b, u_b (imposed), h_i, u_i (measured, relaxed)
        self._hb = np.zeros(2)
        self._ub = np.zeros(2)
        self._hi = np.zeros(2)
        self._ui = np.zeros(2)
        # kernel-sum surface minus the fluid's hydrostatic pressure surface on the measuring
        # line (relaxed; NaN until the first measurement): the buffer's pressure is offset by it
        self._dsurf = np.full(2, np.nan)
        # vertical profile of the buffer kinematics (u_x, u_xx, Gamma) per side; 0: depth-uniform
        self._prof = np.zeros((2, 3))
        self.measure_seconds = 0.0  # wall time of the boundary measurement (what a coupler samples)
        self.dsurf_time = 0.0  # > 0: relax the offset over this time instead (s); 0: the filter time
        self._dsurf_hold = np.zeros(2, dtype=np.bool_)  # OpenBoundary.surface_offset = "hold"
        self._settling = False  # inside WCSPH2D.settle: a held offset still follows
        self._regime = np.full(2, -1, dtype=np.int64)
        self._regime_counts = np.zeros((2, 4), dtype=np.int64)
        self._flux = np.zeros(2)      # int u_in h_b dt, the boundary-state inflow (m^2)
        self._acc = np.zeros(2)       # flux not yet seeded into the buffer (m^2)
        self._acc_clip = np.zeros(2)  # booked flux the bounded account wrote off (m^2)
        self._n_in = np.zeros(2, dtype=np.int64)   # buffer -> fluid conversions
        self._n_out = np.zeros(2, dtype=np.int64)  # fluid -> buffer conversions
        for s_, b in enumerate((self.left, self.right)):
            if not self._open[s_]:
                continue
            sgn = -1.0 if s_ == 0 else 1.0
            xb = self._ob_xb[s_]
            zb_b = float(self._bed_fn(np.array([xb]))[0])
            e_b = float(eta0[0] if s_ == 0 else eta0[-1]) if eta0.size else -np.inf
            h0 = max(e_b - zb_b, 0.0) if np.isfinite(e_b) else 0.0
            u0 = float(vel_fn(np.array([xb]))[0]) if h0 > 0.0 else 0.0
            # the far field's boundary data (waves1d.terms): the same parameter vector and
            # incident waves (solitary, sine, cnoidal, the ramp) as a far-field side
            if b.kind == "open":
                data = far_terms.Open()
            elif b.kind == "discharge":
                data = far_terms.Discharge(b.q, b.level, ramp=getattr(b, "ramp", 0.0))
            elif b.kind == "level":
                data = far_terms.Level(b.level)
            elif b.kind == "external":
                data = far_terms.External()  # until a coupler sets it: the water at t = 0
            else:
                w = b.wave
                data = far_terms.Wave(w["kind"], w["amplitude"], crest=w.get("crest", math.nan),
                               period=w.get("period", math.nan), ramp=w.get("ramp", 0.0))
            p = data.parameters(sgn, xb, zb_b, h0, u0, self.g)
            self._ob_kind[s_] = OB.KIND_CODES[b.kind]
            self._ob_method[s_] = OB.METHODS[b.method]
            self._ob_params[s_] = p
            self._ob_zb[s_] = zb_b
            self._ob_tau[s_] = (b.filter_time if b.filter_time is not None
                                else 2.0 * self.h / math.sqrt(self.g * max(h0, self.dx)))
            self._mass_tau[s_] = getattr(b, "mass_time", None) or 0.0
            self._dsurf_hold[s_] = getattr(b, "surface_offset", None) == "hold"
            self._hi[s_], self._ui[s_] = h0, u0
            hb, ub, reg = OB.boundary_state(self._ob_kind[s_], self._ob_method[s_], sgn, h0, u0, zb_b,
                                            p, 0.0, self.g)
            self._hb[s_], self._ub[s_], self._regime[s_] = hb, ub, reg
        self._open_flags = np.array(self._open, dtype=np.bool_)
        # a side with measure = "volume" reads its inside state from the particles' volume
        # (kernels.volume_line), the others from the kernel-sum surface
        self._by_volume = np.array([self._open[s_] and getattr(b, "measure", "kernel") == "volume"
                                    for s_, b in enumerate((self.left, self.right))], dtype=np.bool_)
        # the buffer's top band (step 4 of _open_update): add below eta_b - 3dx/2, remove above eta_b + dx/2
        self._band = (1.5, 0.5)
        self._open_sides = [s_ for s_ in range(2) if self._open[s_]]
        self._ob_wgt = np.zeros(2)
        # the measuring lines (OpenBoundary.measure_distance: 5h inside a coupled side read
        # by the kernel sum, one kernel support inside the others) and the bed under them
        dist = np.zeros(2)
        for s_, b in enumerate((self.left, self.right)):
            if self._open[s_]:
                d = b.measure_distance
                coupled_kernel = b.kind == "external" and b.measure == "kernel"
                dist[s_] = d if d is not None else (5.0 if coupled_kernel else 2.0) * self.h
        half = 0.5 * (self.x_end - self.x_start)
        if max(dist) >= half:
            # the scene loader's rule too (cases/nearfield.py), which names the key
            raise ValueError(f"measure_distance = {max(dist):g} m: the measuring line must lie in "
                             f"its side's half of the region (< {half:g} m)")
        self._ob_xm = np.array([self.x_start + dist[0], self.x_end - dist[1]])
        self._ob_zbm = np.array([K.bed_at(x, self._bed_x0, self._bed_dx, self._bed_z) for x in self._ob_xm])
        # the still depth on the line (see _h_inside), until the first measurement
        self._hi = np.where(self._hi > 0.0, np.maximum(self._hi - (self._ob_zbm - self._ob_zb), 0.0), 0.0)
        self._vol_scale = np.array([lattice_volume_scale(x, self.x_start, self.dx, self.h)
                                    for x in self._ob_xm])
        self._x_mid = 0.5 * (self.x_start + self.x_end)
        self._buf_walls = np.ones(2, dtype=np.bool_)
        # room for the particles one update may create: a top particle per bin and the
        # seeded columns (at most ceil(h_b / dx) + 1 each) of both sides, for depths up
        # to the ceiling
        n_col = int(math.ceil((self.z_ceiling - min(self._ob_zb)) / self.dx)) + 2
        n_add = 2 * self.buffer_layers * (n_col + 1)
        self._add_x = np.zeros(n_add)
        self._add_z = np.zeros(n_add)
        self._add_side = np.zeros(n_add, dtype=np.int64)
        if any(self._open):
            self._set_buffers(range(2), self._buffer_sides())

    def _buffer_sides(self):
        """Slots of the buffer particles of each side (left of the middle of the region: left)."""
        P = self.particles
        n = P.n_used
        buf = P.kind[:n] == K.BUFFER
        left = P.S[K.X, :n] < 0.5 * (self.x_start + self.x_end)
        return np.flatnonzero(buf & left), np.flatnonzero(buf & ~left)

    def _buffer_surface(self, s_):
        """Surface of the buffer's hydrostatic pressure: z_b + h_b - delta (see ``_set_buffers``)."""
        d = self._dsurf[s_]
        return self._ob_zb[s_] + self._hb[s_] - (d if math.isfinite(d) else 0.0)

    def _set_buffers(self, sides, slots):
        """Buffer particles carry u_b (depth-uniform), w = 0 and the hydrostatic p of the boundary depth.

        p = rho0 g (z_b + h_b - delta - z) (clipped at 0), rho from the inverse
        Tait EOS, so the pressure the fluid sees is the one its own EOS would
        give. delta is what the fluid itself shows on the measuring line: its
        kernel-sum surface (the measured depth h_i) minus the surface of its
        hydrostatic pressure (``kernels.column_pressure_surface``), a few mm that
        depend on the resolution (measured in settled still tanks: +3.1 mm at
        dx = 4 cm, +6.9 mm at 5 cm, -1.0 mm at 2 cm). Without it a buffer of
        depth h_b holds the fluid next to it at a kernel depth h_b + delta:
        the measured h_i reads high by delta, and the Riemann u_b (which grows
        with sqrt(h_i) - sqrt(h_b)) runs 2-3 % fast at an outflow side. Measured
        with it (``benchmarks/sph_open_validation.py``, dx = 2 cm): the uniform
        channel's outlet passes 0.4 % fewer particles than int u_b h_b (2.2-2.9 %
        without), its volume drifts -0.09 % (-1.05 %), and a pulse leaving
        through an ``open`` side reflects -0.06 (+0.38 without, dx = 4 cm).
        """
        S = self.particles.S
        for s_ in sides:
            if not self._open[s_]:
                continue
            k = slots[s_]
            eta_b = self._buffer_surface(s_)
            p = np.maximum(self.rho0 * self.g * (eta_b - S[K.Z, k]), 0.0)
            rho = self.rho0 * (p / self.b_eos + 1.0) ** (1.0 / K.GAMMA)
            S[K.U, k] = self._ub[s_]
            S[K.U1, k] = self._ub[s_]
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

    def _open_update(self, dt):
        """Between steps, at every open side: measure, set the boundary state, convert, create, delete.

        1. Flux: the buffer carried (h_b, u_b) during the step: int u_in h_b dt
           (u_in = -s u_b the inward velocity) is the boundary-state inflow.
        2. Measurement on the vertical line one kernel support (2h) inside the
           fluid (``kernels.open_measure``, the rule of ``columns``: rho > 0.5 rho0),
           relaxed over ``filter_time``, with the offset of the fluid's kernel-sum
           surface above its pressure surface (see ``_set_buffers``); then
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
        creations go through ``Particles.add``. (In numpy they cost ~0.35 ms a
        step, 1.47x the closed tank per particle-step at dx = 2 cm; now ~1.15x.)
        """
        P = self.particles
        S = P.S
        dx = self.dx
        wb = self.buffer_layers * dx
        for s_ in range(2):
            if self._open[s_]:
                sgn = -1.0 if s_ == 0 else 1.0
                f = -sgn * self._ub[s_] * self._hb[s_] * dt
                self._flux[s_] += f
                self._acc[s_] += f
        sides = self._open_sides
        wgt = self._ob_wgt
        for s_ in sides:
            tau = self._ob_tau[s_]
            wgt[s_] = 1.0 - math.exp(-dt / tau) if tau > 0.0 else 1.0
        d_old = self._dsurf.copy()
        t_m = _clock()
        self._measure_lines(wgt, self._hi, self._ui, self._dsurf, True)
        self.measure_seconds += _clock() - t_m
        # optionally (dsurf_time > 0) the surface offset (see _set_buffers) is relaxed over
        # dsurf_time instead of the measurement's filter time; tried against the coupled
        # interface's reflection (no change) and it moved the shock bump's jump by -0.15 m:
        # off by default
        for s_ in sides:
            if not math.isfinite(d_old[s_]):
                continue
            if self._dsurf_hold[s_] and not self._settling:
                self._dsurf[s_] = d_old[s_]
            elif wgt[s_] > 0.0 and self.dsurf_time > 0.0:
                wd = 1.0 - math.exp(-dt / self.dsurf_time)
                self._dsurf[s_] = d_old[s_] + (wd / wgt[s_]) * (self._dsurf[s_] - d_old[s_])
        for s_ in sides:
            sgn = -1.0 if s_ == 0 else 1.0
            hb, ub, reg = OB.boundary_state(self._ob_kind[s_], self._ob_method[s_], sgn, self._h_inside(s_),
                                            self._ui[s_], self._ob_zb[s_], self._ob_params[s_],
                                            self.time, self.g)
            if self._mass_tau[s_] > 0.0 and reg <= OB.SUBCRITICAL_OUTFLOW:
                ub -= sgn * self._vcorr[s_]
            self._hb[s_], self._ub[s_], self._regime[s_] = hb, ub, reg
            self._regime_counts[s_, reg] += 1
        clip0 = self._acc_clip.copy()
        n_free, n_rm, n_add = K.open_convert(
            S, P.kind, P.pid, P.n_used, P.free_ids, P.n_free_ids, self._open_flags, self._ob_xb,
            self._x_mid, wb, dx, self.buffer_layers, self._ob_zb, self._hb, self._acc, self._n_in,
            self._n_out, self._add_x, self._add_z, self._add_side, self._band[0], self._band[1],
            self._acc_clip, K.ROOM_MIN, self._ub)
        for s_ in sides:
            tau = self._mass_tau[s_]
            if tau > 0.0:
                # integral action on the write-off: booked inflow the particles did not carry
                # (dC > 0) lowers the inward velocity by dC / (h_b tau); leaks over 10 tau
                d_c = self._acc_clip[s_] - clip0[s_]
                self._vcorr[s_] = ((self._vcorr[s_] - d_c / (max(self._hb[s_], dx) * tau))
                                   * math.exp(-dt / (10.0 * tau)))
        if n_rm:
            P.n_free_ids = n_free
            P.deleted += n_rm
            P.dirty = True
        eta_p = np.array([self._buffer_surface(0), self._buffer_surface(1)])
        K.open_set_buffers(S, P.kind, P.n_used, self._open_flags, self._x_mid, eta_p, self._ub,
                           self.rho0, self.g, self.b_eos, self._ob_zb, self._hb, self._prof)
        if n_add:
            for s_ in sides:
                sel = self._add_side[:n_add] == s_
                if not np.any(sel):
                    continue
                az = self._add_z[:n_add][sel]
                pb = np.maximum(self.rho0 * self.g * (eta_p[s_] - az), 0.0)
                rho = self.rho0 * (pb / self.b_eos + 1.0) ** (1.0 / K.GAMMA)
                sl = P.add(K.BUFFER, self._add_x[:n_add][sel], az, u=self._ub[s_], w=0.0, rho=rho)
                P.S[K.LXX, sl] = self._l_lattice
                P.S[K.LZZ, sl] = self._l_lattice

    def account_clipped(self, side):
        """Booked boundary flux (m^2) side's bounded buffer account wrote off so far (see ``kernels.open_convert``)."""
        return float(self._acc_clip[side])

    def interface_state(self, side):
        """(h, u) measured on the line inside ``side`` (0 left, 1 right): what a coupler reads.

        The line sits ``OpenBoundary.measure_distance`` inside (default 5h at a
        coupled side read by the kernel sum, else 2h); h is referred to the
        boundary's bed (``_h_inside``).

        The depth and depth-mean velocity of ``_open_update``'s step 2, relaxed
        over ``filter_time``: the state whose outgoing invariant the boundary
        takes from inside. By default (``measure = "kernel"``) from the
        kernel-sum density (> 0.5 rho0 on the vertical line, velocity averaged
        over the water column); with ``measure = "volume"`` from the particles'
        own water (``kernels.volume_line``: what they carry within 2h of the
        line, less the lattice's offset at t = 0). Measured on
        ``coupled_solitary`` (a/h = 0.1, dx = h/15): the kernel-sum crest reads
        about 5 % of a high, and the outgoing invariant built from it swung by
        0.005-0.011 m/s (0.2-0.45 % of 2 sqrt(g h)) as the wave passed, which
        the far field took for a reflected wave (5.5 % of a reflected; by
        volume 3.6 %, and 2.2 % with the near field settled first). But by
        volume the fluid piled up against a coupled buffer under the crests of
        the regular waves (``coupled_regular_waves``: 41 particles in the first
        dx where 17 belong, the buffer down to one column, 35 % reflected; the
        breaking slope drained 10 % of its SPH water and a particle crossed the
        bed at t = 30 s; the non-breaking runup -7.4 % against -6.2 %): not the
        default.
        """
        if not self._open[side]:
            raise ValueError(f"side {side} is a wall, not an open (coupled) side")
        return self._h_inside(side), float(self._ui[side])

    def reading_now(self, side):
        """The depth the measuring line of ``side`` reads in the present state, unfiltered, state untouched.

        As ``interface_state``'s h (referred to the boundary's bed) but measured
        now with weight 1 into scratch arrays; a coupler takes it at rest for
        its datum (``coupling.Coupler``, ``datum = "rest"``).
        """
        if not self._open[side]:
            raise ValueError(f"side {side} is a wall, not an open (coupled) side")
        if self.particles.dirty:
            self._sort_from_state()
        h_i = self._hi.copy()
        self._measure_lines(np.ones(2), h_i, self._ui.copy(), self._dsurf.copy(), False)
        return self._h_inside(side, float(h_i[side]))

    def _measure_lines(self, wgt, h_i, u_i, dsurf, use_dsurf):
        """``kernels.open_measure`` on every open side's measuring line into (h_i, u_i, dsurf)."""
        P = self.particles
        z_cap = 2.0 * np.maximum(self._hi, self._hb) + 4.0 * self.h
        K.open_measure(self._open_flags, self._ob_xm, self._ob_zbm, z_cap, self.z_ceiling,
                       self.column_dz, P.S, P.kind, self._cell_start, *self._grid(), self.h, self.mass,
                       self.rho0, self.g, self.x_start, self.x_end, wgt, h_i, u_i, dsurf, use_dsurf,
                       self._by_volume, self._vol_scale, self._vol_offset)

    def _h_inside(self, side, h=None):
        """The measured inside depth referred to the boundary's bed: the surface is what carries over.

        The line sits ``measure_distance`` inside, where a sloping bed stands
        zbm - z_b higher than at the boundary; its depth taken for the
        boundary's made still water flow in (on Hansen & Svendsen's 1:34.25
        slope at dx = 1 cm, 2h inside: 0.8 mm less depth on the line, 3 mm/s of
        inflow until the SPH region stood 0.8 mm high). A dry line stays dry.
        ``h``: a depth read on the line other than the filtered one (``reading_now``).
        """
        if h is None:
            h = float(self._hi[side])
        if h <= 0.0:
            return 0.0
        return max(h + float(self._ob_zbm[side] - self._ob_zb[side]), 0.0)

    def hold_surface_offset_unless_set(self, side):
        """Hold ``side``'s surface offset (``OpenBoundary.surface_offset``) if the scene left it unset.

        What a ``coupling.Coupler`` with the dispersive profile asks of its near side.
        """
        b = (self.left, self.right)[side]
        if self._open[side] and getattr(b, "surface_offset", None) is None:
            self._dsurf_hold[side] = True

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
            self._prof[side] = profile
        if self._ob_kind[side] != OB.EXTERNAL:
            raise ValueError(f"side {side} is not an external (coupled) side")
        self._ob_params[side, 0] = w_in
        self._ob_params[side, 1] = h_ext
        self._ob_params[side, 2] = u_ext

    def regimes(self):
        """Steps spent in each boundary regime, per open side (walls report nothing)."""
        out = {}
        for s_, side in enumerate(("left", "right")):
            if self._open[s_]:
                out[side] = {OB.REGIME_NAMES[r]: int(self._regime_counts[s_, r])
                             for r in range(4) if self._regime_counts[s_, r]}
        return out

    # ------------------------------------------------------------------ internals
    def _grid(self):
        return self._gx0, self._gz0, self._inv_cs, self._ncx, self._ncz, self._reach

    def _sort(self, n_slots):
        P = self.particles
        n_used, nf, nw = K.sort_by_cell(P.SW, P.kind_w, P.pid_w, n_slots, P.S, P.kind, P.pid,
                                        self._cell_start, self._perm, self._cellw,
                                        self._fluid_idx, self._wall_idx, self._gx0, self._gz0,
                                        self._inv_cs, self._ncx, self._ncz, self.rho0, self.b_eos)
        P.n_used = n_used
        P.dirty = False
        self.n_fluid, self.n_wall = nf, nw
        self._n_sorts += 1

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
        # an open side's buffer counts for the walls unless it imposes supercritical inflow
        self._buf_walls[:] = self._regime != OB.SUPERCRITICAL_INFLOW
        K.wall_pressure(P.S, P.kind, P.pid, self._cell_start, self._wall_idx, self.n_wall,
                        *self._grid(), self.h, self.g, self.rho0, self.b_eos, P.SW, P.kind_w, P.pid_w,
                        self._buf_walls, self._x_mid, self._fluid_idx, self.n_fluid, self._col_wet)

    def contact_args(self):
        """The wall contact safeguard's arguments of ``kernels.force_and_update``."""
        return (self.wall_contact, self._contact_top, self._bed_x0, self._bed_dx, self._bed_z,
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
        K.force_and_update(P.S, P.kind, P.pid, self._cell_start, self._fluid_idx, self.n_fluid,
                           self._wall_idx, self.n_wall, P.SW, P.kind_w, P.pid_w, self._stats,
                           *self._grid(), self.h, self.mass, self.g, self.c0, 0.0, 0.0, True,
                           None, None, None, None, self._kgc, True, self.wall_viscosity,
                           *self.contact_args())
        f = self._fluid_idx[:self.n_fluid]
        for row in (K.LXX, K.LXZ, K.LZZ):
            P.S[row, f] = P.SW[row, f]

    # ------------------------------------------------------------------ protocol
    def max_dt(self):
        """Largest stable step: CFL, force and viscous limits (see the class docstring)."""
        dt = self.cfl * self.h / (self.c0 + self._vmax)
        if self._amax > 0.0:
            dt = min(dt, 0.25 * math.sqrt(self.h / self._amax))
        if self._nu is not None and self._nu > 0.0:
            dt = min(dt, 0.125 * self.h * self.h / self._nu)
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
        threaded = numba.get_num_threads() > 1
        if threaded:
            chunksize = numba.set_parallel_chunksize(1)
        K.force_and_update(P.S, P.kind, P.pid, self._cell_start, self._fluid_idx, self.n_fluid,
                           self._wall_idx, self.n_wall, P.SW, P.kind_w, P.pid_w, self._stats,
                           *self._grid(), self.h, self.mass, self.g, self.c0, dt, span, euler,
                           self._alpha, self._nu, self._delta, self._hydro_dg, self._kgc,
                           kgc_update, self.wall_viscosity, *self.contact_args(), self._beta_coef,
                           self._renorm, self._eddy, self._brk)
        if threaded:
            numba.set_parallel_chunksize(chunksize)
        self._sort(P.n_used)
        self._update_numax()
        self._vmax, self._amax = K.max_stats(self._stats, self.n_fluid)
        self.speed_max = max(self.speed_max, self._vmax)
        self._since_euler = 0 if euler else self._since_euler + 1
        self._dt_prev = dt
        self.time += dt
        self.steps += 1
        if self._open[0] or self._open[1]:
            self._open_update(dt)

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
        if any(self._ob_kind[s_] == OB.WAVE for s_ in self._open_sides):
            raise ValueError("settle: a wave side generates its wave from t = 0; settle a model "
                             "with wall, open, discharge, level or external sides only")
        tau = 0.1 * duration if damping_time is None else float(damping_time)
        S = self.particles.S
        self._settling = True
        try:
            while self.time < duration - 1e-12:
                dt = min(self.max_dt(), duration - self.time)
                self.step(dt)
                f = self.fluid()
                k = math.exp(-dt / tau)
                for row in (K.U, K.W, K.U1, K.W1):
                    S[row, f] *= k
        finally:
            self._settling = False
        P = self.particles
        self.time = 0.0
        self.steps = 0
        self._since_euler = 0
        self._dt_prev = None
        self._vmax = float(np.max(np.abs(S[K.U, self.fluid()]))) if self.n_fluid else 0.0
        self._flux[:] = 0.0
        self._n_in[:] = 0
        self._n_out[:] = 0
        self._regime_counts[:] = 0
        P.created = 0
        P.deleted = 0
        self.settled = duration

    def state_dict(self):
        """The full state, for a checkpoint: resuming from it continues bit for bit."""
        P = self.particles
        n = P.n_used
        return {"S": P.S[:K.NV_WORK, :n], "kind": P.kind[:n], "pid": P.pid[:n],
                "free_ids": P.free_ids[:P.n_free_ids],
                "counts": np.array([n, P.created, P.deleted, self.steps, self._since_euler, int(P.dirty)]),
                "open": np.concatenate([self._hb, self._ub, self._hi, self._ui, self._flux, self._acc,
                                        self._dsurf, self._acc_clip, self._vcorr]),
                "open_counts": np.concatenate([self._regime, self._regime_counts.ravel(), self._n_in,
                                               self._n_out]),
                "scalars": np.array([self.time, np.nan if self._dt_prev is None else self._dt_prev,
                                     self._vmax, self._amax, self.speed_max])}

    def _update_numax(self):
        """The largest particle viscosity of the mixing-length model (its step limit)."""
        if self._eddy is not None:
            P = self.particles
            self._numax = float(np.max(P.S[K.NUT, :P.n_used], initial=self._eddy[1]))

    def load_state(self, state):
        P = self.particles
        counts = [int(v) for v in state["counts"]]
        n, created, deleted, steps, since = counts[:5]
        dirty = bool(counts[5]) if len(counts) > 5 else True
        rows = state["S"].shape[0]
        if n > P.capacity or rows not in (K.NV_WORK, K.NUT, K.GRX):
            raise ValueError(f"checkpoint has {n} particles; this model holds {P.capacity}")
        # a checkpoint from before the density-gradient rows (GRX, GRZ) loads with G = 0: the
        # first step after it then diffuses as Molteni's term; one from before the viscosity
        # row (NUT) with nu = 0 for a step
        P.S[:rows, :n] = state["S"]
        P.S[rows:K.NV_WORK, :n] = 0.0
        P.kind[:n] = state["kind"]
        P.kind[n:] = K.FREE
        P.pid[:n] = state["pid"]
        P.pid[n:] = -1
        nf = state["free_ids"].size
        P.free_ids[:nf] = state["free_ids"]
        P.n_free_ids = nf
        P.n_used, P.created, P.deleted = n, created, deleted
        self.steps, self._since_euler = steps, since
        sc = [float(v) for v in state["scalars"]]
        t, dtp, vmax, amax = sc[:4]
        self.time, self._vmax, self._amax = t, vmax, amax
        self.speed_max = sc[4] if len(sc) > 4 else vmax
        self._update_numax()
        self._dt_prev = None if math.isnan(dtp) else dtp
        if "open" in state:
            o = np.asarray(state["open"], float).reshape(-1, 2)
            self._hb[:], self._ub[:], self._hi[:], self._ui[:], self._flux[:], self._acc[:] = o[:6]
            self._dsurf[:] = o[6] if o.shape[0] > 6 else np.nan
            self._acc_clip[:] = o[7] if o.shape[0] > 7 else 0.0
            if o.shape[0] > 8:
                self._vcorr[:] = o[8]
            c = np.asarray(state["open_counts"], np.int64)
            self._regime[:] = c[:2]
            self._regime_counts[:] = c[2:10].reshape(2, 4)
            self._n_in[:], self._n_out[:] = c[10:12], c[12:14]
        self._sort_from_state()
        if any(self._open) and not dirty:
            # the saved model's buffers hold the hydrostatic p of _set_buffers, not the p the
            # sort derives from their density: restore them (and the walls that see them)
            eta_p = np.array([self._buffer_surface(0), self._buffer_surface(1)])
            K.open_set_buffers(P.S, P.kind, P.n_used, self._open_flags, self._x_mid, eta_p, self._ub,
                               self.rho0, self.g, self.b_eos, self._ob_zb, self._hb, self._prof)
            self._wall_pressure()

    def check(self):
        """Raise BlowUp naming time, place and quantity: NaN, a particle through a wall or the bed, density out of range."""
        P = self.particles
        lo, hi = self.density_range
        i, code = K.check_state(P.S, P.kind, P.n_used, self.x_start, self.x_end, not self._open[0],
                                not self._open[1],
                                self._bed_x0, self._bed_dx, self._bed_z, 0.5 * self.dx,
                                lo * self.rho0, hi * self.rho0)
        if code == K.OK:
            return
        x, z = float(P.S[K.X, i]), float(P.S[K.Z, i])
        quantity = {K.NOT_FINITE: "state", K.LEFT_WALL: "x", K.RIGHT_WALL: "x", K.BED: "z",
                    K.DENSITY: "rho"}[code]
        detail = {
            K.NOT_FINITE: f"x = {x!r}, z = {z!r}, u = {P.S[K.U, i]!r}, w = {P.S[K.W, i]!r}, "
                          f"rho = {P.S[K.RHO, i]!r}",
            K.LEFT_WALL: f"x = {x:.6g} m < x_start = {self.x_start:g} m",
            K.RIGHT_WALL: f"x = {x:.6g} m > x_end = {self.x_end:g} m",
            K.BED: f"z = {z:.6g} m below the bed z_b = "
                   f"{K.bed_at(x, self._bed_x0, self._bed_dx, self._bed_z):.6g} m",
            K.DENSITY: f"rho = {P.S[K.RHO, i]:.6g} kg/m^3 outside [{lo * self.rho0:g}, {hi * self.rho0:g}]",
        }[code]
        raise BlowUp(f"near field blew up at t = {self.time:.6g} s, x = {x:.6g} m, z = {z:.6g} m: "
                     f"particle {int(P.pid[i])} {K.CHECK_NAMES[code]} ({detail})",
                     time=self.time, x=x, z=z, quantity=quantity)

    # ------------------------------------------------------------------ views
    def fluid(self):
        """Slots (in the sorted state) of the fluid particles."""
        return self._fluid_idx[:self.n_fluid][self.particles.kind[self._fluid_idx[:self.n_fluid]] == K.FLUID]

    def pressure(self):
        """Pressures of all slots in use, walls extrapolated now (Pa)."""
        self._wall_pressure()
        return self.particles.S[K.P, :self.particles.n_used]

    def volume(self):
        """Water volume per unit width (m^2): fluid particle count x dx^2.

        Each particle carries the area dx^2 of its lattice cell at rest (its
        mass is rho0 dx^2), so this is the volume at the reference density;
        it is exact for the ledger (particles are counted, not measured) and
        differs from the compressed volume sum m/rho by the ~0.1 % of weak
        compressibility.
        """
        return self.particles.count(K.FLUID) * self.dx * self.dx

    def diagnostics(self):
        P = self.particles
        f = self.fluid()
        S = P.S
        u, w, z = S[K.U, f], S[K.W, f], S[K.Z, f]
        a = self.dx * self.dx  # m / rho0
        return {
            "volume": self.volume(),
            "momentum": float(np.sum(u) * a),
            "momentum_z": float(np.sum(w) * a),
            "energy": float(np.sum(0.5 * (u * u + w * w) + self.g * z) * a),
            "energy_kinetic": float(np.sum(0.5 * (u * u + w * w)) * a),
            "inflow_left": float(self._n_in[0] - self._n_out[0]) * a,
            "inflow_right": float(self._n_in[1] - self._n_out[1]) * a,
            # water the buffer zones hold: their particles and the boundary flux owed to them
            # (``acc``): boundary flux = change of fluid + buffer storage, particle by particle
            "buffer_storage": float(P.count(K.BUFFER) * a + np.sum(self._acc)),
            # booked boundary flux the buffer's bounded account wrote off (not carried by
            # particles): boundary flux = change of fluid + buffer storage + this
            "buffer_account_clipped": float(np.sum(self._acc_clip)),
            "buffer_account_clipped_left": float(self._acc_clip[0]),
            "buffer_account_clipped_right": float(self._acc_clip[1]),
            "boundary_flux_left": float(self._flux[0]),
            "boundary_flux_right": float(self._flux[1]),
            "particles_in_left": int(self._n_in[0]),
            "particles_out_left": int(self._n_out[0]),
            "particles_in_right": int(self._n_in[1]),
            "particles_out_right": int(self._n_out[1]),
            "particles_fluid": P.count(K.FLUID),
            "particles_wall": P.count(K.WALL),
            "particles_buffer": P.count(K.BUFFER),
            "particles_free": P.capacity - P.n_used + int(np.count_nonzero(P.kind[:P.n_used] == K.FREE)),
            "particles_created": P.created,
            "particles_deleted": P.deleted,
        }

    def columns(self, xs, dz=None):
        """Free surface eta, depth and depth-mean velocity on vertical lines at xs (see ``kernels.sample_columns``)."""
        xs = np.ascontiguousarray(np.atleast_1d(np.asarray(xs, float)))
        eta = np.empty(xs.shape)
        depth = np.empty(xs.shape)
        u = np.empty(xs.shape)
        self._columns_into(xs, eta, depth, u, dz)
        return Columns(xs, eta, depth, u)

    def _columns_into(self, xs, eta, depth, u, dz=None):
        P = self.particles
        zb = np.array([K.bed_at(x, self._bed_x0, self._bed_dx, self._bed_z) for x in xs]) \
            if xs.size < 8 else np.interp(xs, self._bed_x0 + self._bed_dx * np.arange(self._bed_z.size),
                                          self._bed_z)
        K.sample_columns(xs, zb, self.z_ceiling, self.column_dz if dz is None else float(dz),
                         P.S, P.kind, self._cell_start, *self._grid(), self.h, self.mass, self.rho0,
                         self.x_start, self.x_end, isinstance(self.left, Wall),
                         isinstance(self.right, Wall), eta, depth, u)

    def eta_at(self, xs, out=None):
        """Free-surface elevation at xs (m), from the particles (gauges)."""
        xs = np.ascontiguousarray(np.atleast_1d(np.asarray(xs, float)))
        if out is None:
            out = np.empty(xs.shape)
        depth = np.empty(xs.shape)
        u = np.empty(xs.shape)
        self._columns_into(xs, out, depth, u)
        return out

    def eta_volume_at(self, xs, out=None):
        """Water-column surface at xs from the particles' volume: bed + sum_b dx^2 W1(x - x_b) (m).

        The second gauge reading (``gauges.nc`` ``eta_volume``): the depth the
        fluid particles carry within a kernel support 2h of the line
        (``kernels.volume_line``, each particle its lattice volume dx^2), where
        ``eta_at`` reads the kernel-sum surface (rho > 0.5 rho0). The two
        differ where the particles are packed closer than dx (the volume reads
        higher: water the surface does not show) or spread apart (the surface
        reads higher: disordered, aerated water behind a breaker, where a
        resistance gauge, which measures the immersed water, reads low too).
        On the lattice of t = 0 it reads whole rows (the initial surface less
        up to a row); buffer and wall particles are not counted, so a line within
        2h of an open side or a wall reads low.
        """
        xs = np.ascontiguousarray(np.atleast_1d(np.asarray(xs, float)))
        if out is None:
            out = np.empty(xs.shape)
        key = xs.tobytes()
        scales = self._vscale_cache.get(key)
        if scales is None:
            scales = np.array([lattice_volume_scale(x, self.x_start, self.dx, self.h) for x in xs])
            if len(self._vscale_cache) > 8:
                self._vscale_cache.clear()
            self._vscale_cache[key] = scales
        P = self.particles
        gx0, gz0, inv_cs, ncx, ncz, _ = self._grid()
        K.volume_columns(xs, scales, P.S, P.kind, self._cell_start, gx0, gz0, inv_cs, ncx, ncz,
                         self.h, self.mass, self.rho0, out)
        out += self.bed_at(xs)
        return out

    def has_shoreline(self, level):
        """True when the bed rises above the still level ``level`` inside the region and water is there."""
        zb = self.bed_at(self.xs)
        return bool(np.max(zb) > level and np.min(zb) < level and self.n_fluid0 > 0)

    def runup_rules(self):
        """{rule: f(wet_depth) -> bed elevation (m)} of the shoreline, the primary rule first.

        ``depth`` (``highest_depth_bed``): the end of the continuous film of
        water at least ``RUNUP_LAYERS`` dx deep, a figure that converges with dx;
        ``pair`` (``highest_wet_bed``) and ``film`` (``highest_film_bed``):
        the most landward near-bed particle with one / four neighbours, which
        follow the swash's leading particles.
        """
        return {"depth": self.highest_depth_bed, "pair": self.highest_wet_bed,
                "film": self.highest_film_bed}

    def highest_depth_bed(self, wet_depth=None, layers=None):
        """Bed elevation (m) at the shoreline where the particles' water is ``layers`` dx deep.

        The fluid particles are counted in columns of width dx on the
        lattice's columns; a column's water depth is dx^2 times the particles
        in it and its two neighbours, over 3 dx (the particles' own water, as
        a resistance gauge reads it). Walking landward from the sea side (the
        side whose bed is lower), the shoreline is the last column of the run
        of columns whose depth is at least ``layers`` dx (default
        ``RUNUP_LAYERS`` = 1: a continuous film one particle thick, the
        thinnest water the particles represent without gaps). A detached drop
        does not move it, nor do leading particles ahead of a gap in the film
        (two particles over three otherwise dry columns read 0.67 dx); as
        dx -> 0 the threshold -> 0 and the reading tends to the shoreline of
        the continuum. The bed is read at the column's centre (resolution dx
        along the bed). ``wet_depth``, the far field's threshold, is not used.
        Returns -inf when the sea-side column is dry.
        """
        layers = RUNUP_LAYERS if layers is None else float(layers)
        ncol = self._bed_z.size - 2 * self.layers
        f = self.fluid()
        col = np.floor((self.particles.S[K.X, f] - self.x_start) / self.dx).astype(np.int64)
        counts = np.bincount(col[(col >= 0) & (col < ncol)], minlength=ncol).astype(float)
        window = counts.copy()
        window[1:] += counts[:-1]
        window[:-1] += counts[1:]
        wet = window * (self.dx / 3.0) >= layers * self.dx - 1e-12 * self.dx
        order = np.arange(ncol) if self._landward > 0 else np.arange(ncol)[::-1]
        wet = wet[order]
        if not wet[0]:
            return -math.inf
        dry = np.flatnonzero(~wet)
        last = order[(dry[0] if dry.size else ncol) - 1]
        return float(self.bed_at(np.array([self.x_start + (last + 0.5) * self.dx]))[0])

    def highest_wet_bed(self, wet_depth=None):
        """Bed elevation (m) at the most landward water: the runup of the particles.

        A fluid particle wets the bed under it when its centre lies within 2 dx
        of the bed (one particle is the thinnest layer SPH can hold, dx thick)
        and it is not alone: another fluid particle lies within 1.5 dx
        (isolated drops of spray do not count). ``wet_depth``, the far field's
        threshold, has no meaning at the particle scale and is ignored.
        """
        return self._highest_bed(2, 1.5, 16)

    def highest_film_bed(self, wet_depth=None):
        """Bed elevation (m) under the most landward film: five fluid particles within 3 dx.

        The same rule as ``highest_wet_bed`` with a cluster instead of a pair:
        a particle within 2 dx of the bed with at least four others within
        3 dx. A breaking swash sends pairs of particles up to 1 cm of elevation
        ahead of its film (the flagship at dx = 5 mm); this reading of the
        runup varies by 2 % where the pair's varies by 13 % (measured on five
        interface positions, read from snapshots 0.1 s apart).
        """
        return self._highest_bed(5, 3.0, 64)

    def _shore_candidates(self):
        """(x, z, z_b, order) of the fluid, order = the near-bed particles by bed elevation, highest first.

        Both runup rules read it after the same step: computed once per
        state (keyed on the sort count and the step).
        """
        key = (self._n_sorts, self.steps)
        if self._shore is None or self._shore[0] != key:
            f = self.fluid()
            S = self.particles.S
            x, z = S[K.X, f], S[K.Z, f]
            zb = self.bed_at(x)
            near = np.flatnonzero(z - zb < 2.0 * self.dx)
            self._shore = (key, (x, z, zb, near[np.argsort(zb[near])[::-1]]))
        return self._shore[1]

    def _highest_bed(self, count, radius, candidates):
        """Highest bed under a near-bed fluid particle with ``count`` particles within ``radius`` dx."""
        x, z, zb, order = self._shore_candidates()
        if order.size == 0:
            return -math.inf
        r = radius * self.dx
        # the neighbours counted lie within r in x of a candidate: a slice of the fluid, not all of it
        xc = x[order[:candidates]]
        sub = np.flatnonzero((x >= xc.min() - r) & (x <= xc.max() + r))
        xs, zs = x[sub], z[sub]
        for k in order[:candidates]:
            d2 = (xs - x[k]) ** 2 + (zs - z[k]) ** 2
            if np.count_nonzero(d2 <= r * r) >= count:  # itself and count - 1 more
                return float(zb[k])
        return float(zb[order[min(candidates, order.size) - 1]])

    def bed_at(self, xs):
        return np.interp(xs, self._bed_x0 + self._bed_dx * np.arange(self._bed_z.size), self._bed_z)

    def to_dataset(self):
        import xarray as xr
        P = self.particles
        n = P.n_used
        cap = P.capacity
        self._wall_pressure()
        col = self.columns(self.xs)
        used = P.kind[:n] != K.FREE
        ids = P.pid[:n][used]

        def per_particle(row):
            out = np.full(cap, np.nan)
            out[ids] = P.S[row, :n][used]
            return out

        kind = np.full(cap, np.nan)
        kind[ids] = P.kind[:n][used]
        xs = xr.DataArray(self.xs, dims="xs", attrs={"units": "m", "axis": "X",
                                                     "long_name": "surface sampling column"})
        part = xr.DataArray(np.arange(cap), dims="particle",
                            attrs={"long_name": "particle number (slot identity; NaN where unused)"})
        return xr.Dataset(
            {
                "eta": ("xs", col.eta, {"units": "m", "long_name": "free-surface elevation from the particles "
                                                                   "(SPH density > 0.5 rho0)"}),
                "h": ("xs", col.depth, {"units": "m", "long_name": "water depth on the column"}),
                "u": ("xs", col.u, {"units": "m s-1", "long_name": "depth-mean horizontal velocity on the column"}),
                "zb": ("xs", self.bed_at(self.xs), {"units": "m", "long_name": "bed elevation",
                                                    "varies_with": "space"}),
                "px": ("particle", per_particle(K.X), {"units": "m", "long_name": "particle x position"}),
                "pz": ("particle", per_particle(K.Z), {"units": "m", "long_name": "particle z position"}),
                "pu": ("particle", per_particle(K.U), {"units": "m s-1", "long_name": "particle x velocity"}),
                "pw": ("particle", per_particle(K.W), {"units": "m s-1", "long_name": "particle z velocity"}),
                "pp": ("particle", per_particle(K.P), {"units": "Pa", "long_name": "particle pressure"}),
                "pkind": ("particle", kind, {"units": "1", "long_name": "particle kind",
                                             "flag_values": np.array([0.0, 1.0, 2.0]),
                                             "flag_meanings": "fluid wall buffer"}),
                **self._boundary_vars(),
                **({"pnu": ("particle", per_particle(K.NUT), {
                    "units": "m2 s-1", "long_name": "particle kinematic viscosity (mixing-length model)"})}
                   if self._eddy is not None else {}),
                **({"pbroken": ("particle", per_particle(K.NUT), {
                    "units": "1", "long_name": "particle breaker marker (breaking switch: 1 broken "
                    "this step, decaying after)"})} if self._brk is not None else {}),
            },
            coords={"xs": xs, "particle": part, "time": self.time},
        )

    def _boundary_vars(self):
        """Per open side: the regime used now, and the boundary state (h_b, u_b) and measured (h_i, u_i)."""
        out = {}
        for s_, side in enumerate(("left", "right")):
            if not self._open[s_]:
                continue
            out[f"regime_{side}"] = ((), float(self._regime[s_]), {
                "units": "1", "long_name": f"boundary regime at the {side} side",
                "flag_values": np.array([0.0, 1.0, 2.0, 3.0]),
                "flag_meanings": "subcritical_inflow subcritical_outflow "
                                                           "supercritical_inflow supercritical_outflow"})
            out[f"h_b_{side}"] = ((), float(self._hb[s_]), {"units": "m", "long_name":
                                  f"boundary depth imposed in the {side} buffer"})
            out[f"u_b_{side}"] = ((), float(self._ub[s_]), {"units": "m s-1", "long_name":
                                  f"boundary velocity imposed in the {side} buffer"})
            out[f"h_i_{side}"] = ((), float(self._hi[s_]), {"units": "m", "long_name":
                                  f"depth measured on the {side} side's measuring line"})
            out[f"u_i_{side}"] = ((), float(self._ui[s_]), {"units": "m s-1", "long_name":
                                  f"depth-mean velocity measured on the {side} side's measuring line"})
        return out

    def describe(self):
        terms = ["WCSPH: Wendland C2, Tait EOS, continuity, gravity"]
        for t in (self.viscosity, self.density_diffusion, self.kgc):
            if t is not None:
                terms.append(t.describe())
        return {
            "dx": self.dx,
            "h": self.h,
            "smoothing_ratio": self.smoothing_ratio,
            "sound_speed": self.c0,
            "cfl": self.cfl,
            "integrator": f"Verlet leapfrog, dissipative terms lagged, Euler step every {self.euler_every}",
            "particles": {"fluid": self.n_fluid0, "wall": self.n_wall, "capacity": self.particles.capacity},
            "buffer_columns": self.buffer_layers if any(self._open) else 0,
            "layers": self.layers,
            "terms": terms,
            "left": self.left.describe(),
            "right": self.right.describe(),
        }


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
