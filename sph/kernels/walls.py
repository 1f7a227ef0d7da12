"""Walls and bed: the boundary particles' pressure extrapolated from the fluid (Adami, Hu & Adams 2012).

See ``sph.kernels`` for the equations and the layout.
"""
import math

import numpy as np
from numba import njit, prange

from ..layout import FLUID, BUFFER, NV_WORK, X, Z, RHO, P, PR, IRHO
from .pointwise import cell_of, kernel_w, tait_density


# ---------------------------------------------------------------- walls (Adami et al. 2012)
@njit(cache=True)
def wall_pressure(S, kind, pid, grid, walls, consts, work, buffers, moving, col_wet):
    """Pressure and density of every wall particle, extrapolated from the fluid (Adami et al. 2012).

    ``grid`` = ``grid.CellGrid.cells()``, ``walls`` = (wall_idx, nw), ``consts`` = (h, g,
    rho0, b_eos), ``work`` = (SW, kind_w, pid_w), ``buffers`` = (buf_walls, mid),
    ``moving`` = (fluid_idx, nf).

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
    wet_columns(S[X], moving, grid, col_wet)
    wall_gather(S, kind, pid, grid, walls, consts, work, buffers, col_wet)


@njit(cache=True)
def wet_columns(x, moving, grid, col_wet):
    """``col_wet`` (ncx + 1) of ``wall_pressure``: the cell columns holding a moving particle, cumulated."""
    fluid_idx, nf = moving
    gx0, inv_cs, ncx = grid[1], grid[3], grid[4]
    for c in range(ncx + 1):
        col_wet[c] = 0
    for t in range(nf):
        ix = int(math.floor((x[fluid_idx[t]] - gx0) * inv_cs))
        col_wet[1 + (0 if ix < 0 else (ncx - 1 if ix >= ncx else ix))] = 1
    for c in range(ncx):
        col_wet[c + 1] += col_wet[c]


@njit(cache=True, parallel=True)
def wall_gather(S, kind, pid, grid, walls, consts, work, buffers, col_wet):
    """The gather of ``wall_pressure`` over the wall particles ``walls`` = (wall_idx, nw) (a
    device thread runs it for one: ``sph.device``), given ``wet_columns``' col_wet."""
    cell_start, gx0, gz0, inv_cs, ncx, ncz, reach = grid
    wall_idx, nw = walls
    h, g, rho0, b_eos = consts
    SW, kind_w, pid_w = work
    buf_walls, mid = buffers
    supp2 = 4.0 * h * h
    x = S[X]
    z = S[Z]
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
