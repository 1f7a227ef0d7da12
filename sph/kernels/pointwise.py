"""Pointwise helpers of the near field's kernels: the Wendland C2 kernel, the Tait equation of state, the cell of a point, the correction matrix's inverse, the bed table, the state check.

See ``sph.kernels`` for the equations and the layout.
"""
import math

from numba import njit

from ..layout import (
    WALL, X, Z, U, W, RHO, OK, NOT_FINITE, LEFT_WALL, RIGHT_WALL, BED, DENSITY, GAMMA)


# ---------------------------------------------------------------- pointwise helpers
@njit(cache=True)
def kernel_w(r, h):
    """Wendland C2 kernel in 2D, W(r) = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1), q = r/h < 2 (1/m^2)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return 7.0 / (4.0 * math.pi * h * h) * t2 * t2 * (2.0 * q + 1.0)


@njit(cache=True)
def kernel_f(r, h):
    """F(r) = -(1/r) dW/dr = 35/(4 pi h^4) (1 - q/2)^3 >= 0, so grad_a W_ab = -x_ab F (1/m^4)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return 35.0 / (4.0 * math.pi * h ** 4) * t * t * t


@njit(cache=True)
def tait_pressure(rho, rho0, b):
    """Tait equation of state p = B ((rho/rho0)^7 - 1) (Pa)."""
    s = rho / rho0
    s2 = s * s
    s3 = s2 * s
    return b * (s3 * s3 * s - 1.0)


@njit(cache=True)
def tait_density(p, rho0, b):
    """Inverse of ``tait_pressure``: rho = rho0 (p/B + 1)^(1/7) (kg/m^3)."""
    return rho0 * (p / b + 1.0) ** (1.0 / GAMMA)


@njit(cache=True)
def cell_of(x, z, gx0, gz0, inv_cs, ncx, ncz):
    """Cell (ix, iz) of a point, clamped to the grid (clamping only adds candidates)."""
    ix = int(math.floor((x - gx0) * inv_cs))
    iz = int(math.floor((z - gz0) * inv_cs))
    ix = 0 if ix < 0 else (ncx - 1 if ix >= ncx else ix)
    iz = 0 if iz < 0 else (ncz - 1 if iz >= ncz else iz)
    return ix, iz


@njit(cache=True)
def invert_moment(mxx, mxz, mzz, det_min):
    """Inverse (lxx, lxz, lzz) of the symmetric 2x2 moment matrix, or identity when det < det_min."""
    det = mxx * mzz - mxz * mxz
    if not det > det_min:
        return 1.0, 0.0, 1.0
    inv = 1.0 / det
    return mzz * inv, -mxz * inv, mxx * inv


# ---------------------------------------------------------------- checks
@njit(cache=True)
def bed_and_slope(x, bed_x0, bed_dx, bed_z):
    """(z_b(x), dz_b/dx): linear between the tabulated points, constant (slope 0) beyond."""
    r = (x - bed_x0) / bed_dx
    n = bed_z.shape[0]
    if r <= 0.0:
        return bed_z[0], 0.0
    if r >= n - 1:
        return bed_z[n - 1], 0.0
    i = int(r)
    f = r - i
    return (1.0 - f) * bed_z[i] + f * bed_z[i + 1], (bed_z[i + 1] - bed_z[i]) / bed_dx


@njit(cache=True)
def bed_at(x, bed_x0, bed_dx, bed_z):
    """Bed elevation z_b(x), linear between the tabulated points, constant beyond."""
    return bed_and_slope(x, bed_x0, bed_dx, bed_z)[0]


@njit(cache=True)
def check_state(S, kind, n_used, x_left, x_right, wall_left, wall_right, bed_x0, bed_dx, bed_z,
                tol, rho_lo, rho_hi):
    """First fluid particle that is not finite, beyond a wall or the bed, or out of density range.

    Returns (index, code) with code in OK, NOT_FINITE, LEFT_WALL, RIGHT_WALL,
    BED, DENSITY; (-1, OK) when all is well. A particle counts as beyond a
    wall when its centre lies more than ``tol`` past the wall surface.
    """
    for a in range(n_used):
        if kind[a] == WALL:
            continue
        xa = S[X, a]
        za = S[Z, a]
        if not (math.isfinite(xa) and math.isfinite(za) and math.isfinite(S[U, a])
                and math.isfinite(S[W, a]) and math.isfinite(S[RHO, a])):
            return a, NOT_FINITE
        if wall_left and xa < x_left - tol:
            return a, LEFT_WALL
        if wall_right and xa > x_right + tol:
            return a, RIGHT_WALL
        if za < bed_at(xa, bed_x0, bed_dx, bed_z) - tol:
            return a, BED
        r = S[RHO, a]
        if r < rho_lo or r > rho_hi:
            return a, DENSITY
    return -1, OK
