"""The shoreline of the near field: where the particles' swash ends (the runup rules).

A mixin of ``WCSPH2D`` (it reads the particles, the bed table and the lattice's
columns). Three rules, the primary first (``runup_rules``): ``depth``, the end of
the continuous film at least ``RUNUP_LAYERS`` dx deep, which converges with dx;
``pair`` and ``film``, the most landward near-bed particle with one / four
neighbours, which follow the swash's leading particles.
"""
import math

import numpy as np

from . import kernels as K

# the depth runup rule's threshold, in particle spacings (Shoreline.highest_depth_bed): a
# continuous film one particle thick
RUNUP_LAYERS = 1.0


class Shoreline:
    """The runup rules of a ``WCSPH2D`` (mixin)."""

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
        key = (self.grid.n_sorts, self.steps)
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

