"""Bed friction of the near field: Manning's law, the column's loss carried by the water next to the bed.

The bed stress of a depth h moving at the depth-mean velocity V over a bed of
Manning roughness n is tau_b = rho g n^2 |V| V / h^(1/3) (Manning's formula, as
the far field's ``waves1d.terms.FrictionManning``; Chow 1959, Open-Channel
Hydraulics, table 5-6 for n). SPH takes it per column of width dx: V the mean
velocity of the column's fluid particles, h the height of its highest particle
plus dx / 2 above the bed (at least dx). The column's mean velocity is updated
semi-implicitly, as the far field's, V' = V / (1 + dt g n^2 |V| / h^(4/3)), so
the column loses the shallow-water momentum and never reverses; that loss is
carried by the column's particles within dx of the bed (the bed's shear acts
on the water next to it; the viscosity carries it up), each changing its
velocity by (V' - V) N / N_bed (N particles in the column, N_bed next to the
bed), but never past rest along V. Both leapfrog levels (U, W and U1, W1)
take the change, so each branch loses the momentum of its own two steps.
"""
import math

from numba import njit

from ..layout import FLUID, U, U1, W, W1, X, Z
from .pointwise import bed_at

TOP, SU, SW_, COUNT, NBED = 0, 1, 2, 3, 4  # rows of the per-column work array


@njit(cache=True)
def bed_friction(S, kind, fluid_idx, n_fluid, dt, gn2, dx, x0, cols, bed_x0, bed_dx, bed_z):
    """Apply Manning bed friction (g n^2 = ``gn2``) over dt; ``cols``: work array (5, columns of dx from x0)."""
    bed = (bed_x0, bed_dx, bed_z)
    friction_columns(S, kind, (fluid_idx, n_fluid), dx, x0, cols, bed)
    friction_apply(S, kind, (fluid_idx, n_fluid), (dt, gn2), dx, x0, cols, bed)


@njit(cache=True)
def friction_columns(S, kind, moving, dx, x0, cols, bed):
    """Per column of dx from x0: its highest fluid particle, the sums of u and w, the count, the
    count within dx of the bed (``moving`` = (fluid_idx, n_fluid), ``bed`` the bed table)."""
    fluid_idx, n_fluid = moving
    bed_x0, bed_dx, bed_z = bed
    ncol = cols.shape[1]
    for i in range(ncol):
        cols[TOP, i] = -math.inf
        cols[SU, i] = 0.0
        cols[SW_, i] = 0.0
        cols[COUNT, i] = 0.0
        cols[NBED, i] = 0.0
    inv = 1.0 / dx
    for t in range(n_fluid):
        a = fluid_idx[t]
        if kind[a] != FLUID:
            continue
        xa = S[X, a]
        i = min(max(int((xa - x0) * inv), 0), ncol - 1)
        za = S[Z, a]
        if za > cols[TOP, i]:
            cols[TOP, i] = za
        cols[SU, i] += S[U, a]
        cols[SW_, i] += S[W, a]
        cols[COUNT, i] += 1.0
        if za - bed_at(xa, bed_x0, bed_dx, bed_z) < dx:
            cols[NBED, i] += 1.0


@njit(cache=True)
def friction_apply(S, kind, moving, law, dx, x0, cols, bed):
    """Each moving particle within dx of the bed takes its share of its column's loss
    (``law`` = (dt, g n^2); a device thread runs it for one particle: ``sph.device``)."""
    fluid_idx, n_fluid = moving
    dt, gn2 = law
    bed_x0, bed_dx, bed_z = bed
    ncol = cols.shape[1]
    inv = 1.0 / dx
    for t in range(n_fluid):
        a = fluid_idx[t]
        if kind[a] != FLUID:
            continue
        xa = S[X, a]
        zb = bed_at(xa, bed_x0, bed_dx, bed_z)
        if S[Z, a] - zb >= dx:
            continue
        i = min(max(int((xa - x0) * inv), 0), ncol - 1)
        n = cols[COUNT, i]
        vu = cols[SU, i] / n
        vw = cols[SW_, i] / n
        speed = math.sqrt(vu * vu + vw * vw)
        if speed == 0.0:
            continue
        depth = max(cols[TOP, i] + 0.5 * dx - zb, dx)
        # the column's semi-implicit loss, V' - V = -k V / (1 + k), carried by its N_bed particles
        k = dt * gn2 * speed / depth ** (4.0 / 3.0)
        loss = -k / (1.0 + k)
        du = loss * vu * n / cols[NBED, i]
        dw = loss * vw * n / cols[NBED, i]
        # never past rest along V: the particle's own velocity along the column's direction
        along = (S[U, a] * vu + S[W, a] * vw) / speed
        change = -(du * vu + dw * vw) / speed  # > 0
        if along <= 0.0:
            continue
        if change > along:
            du *= along / change
            dw *= along / change
        S[U, a] += du
        S[W, a] += dw
        S[U1, a] += du
        S[W1, a] += dw
