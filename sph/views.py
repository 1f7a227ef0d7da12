"""What the near field shows: water volume, ledger entries, free-surface columns, gauges, snapshots.

A mixin of ``WCSPH2D``: the readings of the model protocol (``diagnostics``,
``columns``, ``eta_at``, ``eta_volume_at``, ``to_dataset``, ``describe``) from
the particles, the neighbour grid and the open sides' ledger.
"""
from collections import namedtuple

import numpy as np

from . import kernels as K
from .buffers import lattice_volume_scale
from .terms import Wall

Columns = namedtuple("Columns", "x eta depth u")


class Views:
    """The protocol's readings of a ``WCSPH2D`` (mixin)."""


    def fluid(self):
        """Slots (in the sorted state) of the fluid particles."""
        return self.grid.fluid_idx[:self.n_fluid][self.particles.kind[self.grid.fluid_idx[:self.n_fluid]] == K.FLUID]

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
            **self.sides.diagnostics(a),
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
                         P.S, P.kind, self.grid.cells(), self.h, self.mass, self.rho0,
                         (self.x_start, self.x_end, isinstance(self.left, Wall), isinstance(self.right, Wall)),
                         eta, depth, u)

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
        g = self.grid
        K.volume_columns(xs, scales, P.S, P.kind, g.cell_start, g.x0, g.z0, g.inv_cs, g.ncx, g.ncz,
                         self.h, self.mass, self.rho0, out)
        out += self.bed_at(xs)
        return out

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
                **self.sides.dataset_vars(),
                **({"pnu": ("particle", per_particle(K.NUT), {
                    "units": "m2 s-1", "long_name": "particle kinematic viscosity (mixing-length model)"})}
                   if self.terms.eddy is not None else {}),
                **({"pbroken": ("particle", per_particle(K.NUT), {
                    "units": "1", "long_name": "particle breaker marker (breaking switch: 1 broken "
                    "this step, decaying after)"})} if self.terms.brk is not None else {}),
            },
            coords={"xs": xs, "particle": part, "time": self.time},
        )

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
            "buffer_columns": self.buffer_layers if self.sides.sides else 0,
            "layers": self.layers,
            "terms": terms,
            "left": self.left.describe(),
            "right": self.right.describe(),
        }

