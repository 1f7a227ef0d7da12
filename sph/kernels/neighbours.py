"""The neighbour list: a stable counting sort of the particles by cell, rebuilt every step.

See ``sph.kernels`` for the equations and the layout.
"""
from numba import njit, prange

from ..layout import WALL, FREE, X, Z, RHO, P, PR, IRHO
from .pointwise import cell_of, tait_pressure


# ---------------------------------------------------------------- neighbour list
@njit(cache=True, parallel=True)
def sort_by_cell(work, n_slots, state, lists, geom, eos):
    """Counting-sort the work arrays by cell into the state arrays; return (n_used, n_fluid, n_wall).

    ``work`` = (SW, kind_w, pid_w), ``state`` = (S, kind, pid), ``lists`` = (cell_start,
    perm, cellw, fluid_idx, wall_idx), ``geom`` = (x0, z0, 1 / cell side, ncx, ncz), ``eos``
    = (rho0, b_eos).

    Free slots go to a last, virtual cell and so end up after every particle
    in use: the free-slot list is the tail [n_used, capacity). ``cell_start``
    (ncx*ncz + 2) receives the start of each cell; fluid and buffer particles
    get their pressure from the EOS; ``fluid_idx`` lists fluid and buffer
    particles (the ones that move), ``wall_idx`` the wall particles, both in
    sorted order. The counting is serial (a prefix sum); the scatter of the
    rows (one row per thread) and the pressure pass run in parallel.
    """
    SW, kind_w, pid_w = work
    S, kind, pid = state
    cell_start, perm, cellw, fluid_idx, wall_idx = lists
    gx0, gz0, inv_cs, ncx, ncz = geom
    rho0, b_eos = eos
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
