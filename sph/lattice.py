"""The initial particle lattice of the near field, as plain data.

Column i of the fluid region lies at x_i = x_start + (i + 1/2) dx. Its fluid rows hang
from the initial surface, z = eta_0(x_i) - (j + 1/2) dx, down to a quarter dx above the
bed: a flat initial surface over any bed (rows stacked on a sloping bed would leave it
jagged by up to dx and start waves at once). Bed particles lie at z_b(x) - (k + 1/2) dx,
k < layers, under the region and under the side walls; a wall side has ``layers`` columns
at x_start - (k + 1/2) dx (x_end + ...) up to the ceiling; an open side has instead
``buffer_layers`` columns of buffer particles outside the region, rows hanging from the
initial surface at the boundary like the fluid's.
"""
import math
from dataclasses import dataclass

import numpy as np


@dataclass
class Lattice:
    """Positions of the initial particles and the tables derived with them (SI units)."""
    xc: np.ndarray       # the fluid region's column centres
    zb_c: np.ndarray     # the bed under them
    eta0: np.ndarray     # the initial surface on them (-inf: dry)
    nrow: np.ndarray     # fluid rows per column
    fluid_x: np.ndarray
    fluid_z: np.ndarray
    fluid_eta: np.ndarray  # the surface above each fluid particle (its hydrostatic pressure)
    wall_x: np.ndarray
    wall_z: np.ndarray
    buffer_x: np.ndarray
    buffer_z: np.ndarray
    buffer_eta: np.ndarray
    depth_max: float     # the largest initial depth
    top: float           # the ceiling above the highest bed point
    z_ceiling: float
    bed_x0: float        # the bed table: z at bed_x0 + k bed_dx, the bed-particle columns
    bed_dx: float
    bed_z: np.ndarray
    landward: int        # +1 when the bed rises to the right (the shoreline rules walk that way)


def default_layers(h, dx):
    """Rows of boundary particles that fill one kernel support (2h) behind a wall: ceil(2h / dx)."""
    return int(math.ceil(2.0 * h / dx - 1e-9))


def default_buffer_layers(h, dx, layers, coupled):
    """Columns of an open side's buffer zone: ``layers`` (one support), or at a coupled side
    ceil(8h / dx) (four supports: under waves its particles swing with the flow; see
    ``WCSPH2D``'s ``buffer_layers``)."""
    return max(layers, int(math.ceil(8.0 * h / dx - 1e-9))) if coupled else layers


def default_top(depth_max, h, layers, dx):
    """The ceiling above the highest bed point: twice the largest initial depth (at least 4h), plus
    the wall layers."""
    return max(2.0 * depth_max, 4.0 * h) + layers * dx


def initial_surface(surface, xc):
    """eta_0 on the columns xc from a callable, a constant or None (dry); NaN is dry (-inf)."""
    if surface is None:
        eta0 = np.full(xc.size, -np.inf)
    elif callable(surface):
        eta0 = np.asarray(surface(xc), float)
    else:
        eta0 = np.full(xc.size, float(surface))
    return np.where(np.isfinite(eta0), eta0, -np.inf)


def rows_below(eta, zb, dx):
    """Whole rows of dx hanging from the surface eta down to a quarter dx above the bed zb."""
    n = np.floor((np.asarray(eta) - zb) / dx + 0.25 + 1e-9)
    return np.where(n > 0, n, 0).astype(np.int64)


def build_lattice(x_start, x_end, dx, ncol, bed_fn, surface, layers, top, h, open_sides, buffer_layers):
    """The lattice of the class docstring of ``WCSPH2D``; ``open_sides`` = (left open, right open)."""
    L = layers
    xc = x_start + (np.arange(ncol) + 0.5) * dx
    zb_c = np.asarray(bed_fn(xc), float)
    eta0 = initial_surface(surface, xc)
    nrow = rows_below(eta0, zb_c, dx)
    fx = np.repeat(xc, nrow)
    fz = np.concatenate([eta0[i] - (np.arange(nrow[i]) + 0.5) * dx for i in range(ncol)]) \
        if ncol else np.zeros(0)
    feta = np.repeat(eta0, nrow)
    depth_max = float(np.max(np.where(nrow > 0, eta0 - zb_c, 0.0))) if np.any(nrow > 0) else 0.0
    zb_top = max(float(np.max(zb_c)), float(np.max(np.asarray(bed_fn(np.array([x_start, x_end])), float))))
    top = float(top) if top is not None else default_top(depth_max, h, L, dx)
    z_ceiling = zb_top + top
    # bed particles under the region and the side walls
    ib = np.arange(-L, ncol + L)
    bx = x_start + (ib + 0.5) * dx
    bzb = np.asarray(bed_fn(np.clip(bx, x_start, x_end)), float)
    walls_x = [np.repeat(bx, L)]
    walls_z = [(bzb[:, None] - (np.arange(L)[None, :] + 0.5) * dx).ravel()]
    for s_, (side_x, sgn, zb_side) in enumerate(((x_start, -1.0, float(bzb[L])),
                                                  (x_end, 1.0, float(bzb[L + ncol - 1])))):
        if open_sides[s_]:
            continue
        nz = int(math.floor((z_ceiling - zb_side) / dx))
        zz = zb_side + (np.arange(nz) + 0.5) * dx
        for k in range(L):
            walls_x.append(np.full(nz, side_x + sgn * (k + 0.5) * dx))
            walls_z.append(zz)
    bux, buz, bueta = [], [], []
    for s_, (xb, sgn) in enumerate(((x_start, -1.0), (x_end, 1.0))):
        if not open_sides[s_]:
            continue
        zb_b = float(bed_fn(np.array([xb]))[0])
        e_b = float(eta0[0] if s_ == 0 else eta0[-1]) if ncol else -np.inf
        nr = int(rows_below(e_b, zb_b, dx)) if np.isfinite(e_b) else 0
        for k in range(buffer_layers):
            for j in range(nr):
                bux.append(xb + sgn * (k + 0.5) * dx)
                buz.append(e_b - (j + 0.5) * dx)
                bueta.append(e_b)
    return Lattice(xc=xc, zb_c=zb_c, eta0=eta0, nrow=nrow, fluid_x=fx, fluid_z=fz, fluid_eta=feta,
                   wall_x=np.concatenate(walls_x), wall_z=np.concatenate(walls_z),
                   buffer_x=np.array(bux), buffer_z=np.array(buz), buffer_eta=np.array(bueta),
                   depth_max=depth_max, top=top, z_ceiling=z_ceiling, bed_x0=float(bx[0]), bed_dx=dx,
                   bed_z=np.ascontiguousarray(bzb), landward=1 if bzb[-1] >= bzb[0] else -1)
