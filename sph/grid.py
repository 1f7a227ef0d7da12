"""The neighbour grid of the near field: cells, the counting sort's arrays, the slot lists.

Cells have side 2h / reach and a particle looks ``reach`` cells each way (``kernels``:
the particle arrays are kept sorted by cell, row-major, x fastest). The grid covers the
region, its wall layers and the ceiling, one cell of margin all round.
"""
import math
from collections import namedtuple

import numpy as np

from . import kernels as K
from .particles import Mirrored


# the grid as the kernels take it: the cell starts, the origin, 1 / cell side, the cells in x and z,
# the cells a particle looks each way
Cells = namedtuple("Cells", "cell_start x0 z0 inv_cs ncx ncz reach")


class CellGrid:
    """Cells over [x_lo, x_hi] x [z_lo, z_hi] (m) for a smoothing length h; room for ``capacity`` slots."""

    cell_start, fluid_idx, wall_idx, col_wet = (Mirrored() for _ in range(4))
    _device = None  # a device backend holding the current copy (``sph.device``), or None

    def __init__(self, x_lo, x_hi, z_lo, z_hi, h, reach, capacity):
        self.reach = int(reach)
        cs = 2.0 * h / self.reach
        self.cs = cs
        self.x0, self.z0, self.inv_cs = x_lo - cs, z_lo - cs, 1.0 / cs
        self.ncx = int(math.ceil((x_hi + cs - self.x0) / cs))
        self.ncz = int(math.ceil((z_hi + cs - self.z0) / cs))
        self.cell_start = np.zeros(self.ncx * self.ncz + 2, dtype=np.int64)
        self.perm = np.zeros(capacity, dtype=np.int64)
        self.cellw = np.zeros(capacity, dtype=np.int64)
        self.fluid_idx = np.zeros(capacity, dtype=np.int64)
        self.wall_idx = np.zeros(capacity, dtype=np.int64)
        self.col_wet = np.zeros(self.ncx + 1, dtype=np.int64)  # the wall pass's wet cell columns
        self.n_sorts = 0  # sorts so far: what the runup rules' shared candidates are keyed on

    def cells(self):
        """The grid as the kernels take it (``Cells``)."""
        return Cells(self.cell_start, self.x0, self.z0, self.inv_cs, self.ncx, self.ncz, self.reach)

    def column_tops(self, bed_x0, bed_dx, bed_z):
        """Per cell column, the highest bed in it (the bed linear between the table's nodes)."""
        cs = self.cs
        xn = bed_x0 + bed_dx * np.arange(bed_z.size)
        zb_e = np.interp(self.x0 + cs * np.arange(self.ncx + 1), xn, bed_z)  # at the column edges
        top = np.maximum(zb_e[:-1], zb_e[1:])
        col = np.clip(np.floor((xn - self.x0) / cs).astype(np.int64), 0, self.ncx - 1)
        np.maximum.at(top, col, bed_z)
        return top

    def sort(self, P, n_slots, rho0, b_eos):
        """``kernels.sort_by_cell`` of the work arrays into ``P``'s state: (fluid slots, wall slots)."""
        n_used, nf, nw = K.sort_by_cell((P.SW, P.kind_w, P.pid_w), n_slots, (P.S, P.kind, P.pid),
                                        (self.cell_start, self.perm, self.cellw, self.fluid_idx, self.wall_idx),
                                        (self.x0, self.z0, self.inv_cs, self.ncx, self.ncz), (rho0, b_eos))
        P.n_used = n_used
        P.dirty = False
        self.n_sorts += 1
        return nf, nw
