"""Serre-Green-Naghdi dispersive source for the shallow-water far field.

Hyperbolic/elliptic splitting of Bonneton, Chazel, Lannes, Marche & Tissier
(2011, J. Comput. Phys. 230, doi:10.1016/j.jcp.2010.11.015), in the form
used by Popinet (2015, J. Comput. Phys. 302, doi:10.1016/j.jcp.2015.09.009):
the Saint-Venant momentum equation gets the source

    d_t (hu) = ... + h (g/alpha d_x eta - D)

where D solves the tridiagonal (in 1D) elliptic problem

    -alpha/3 d_x(h^3 d_x D) + h [alpha (d_x eta d_x z_b + h/2 d_xx z_b) + 1] D = b,
    b = h [g/alpha d_x eta - 2 R1(c) + R2(d)],   c = (d_x u)^2,  d = u^2 d_xx z_b,
    R1 w = -h [h/3 d_x w + w (d_x h + d_x z_b / 2)],
    R2 w = h/2 d_x w + w (d_x z_b + d_x h).

Linearised over a flat bed this gives omega^2 = g h k^2 (1 + (alpha - 1)(kh)^2/3)
/ (1 + alpha (kh)^2/3): alpha = 1 is the classical SGN / Serre system (exact
solitary waves, phase speed within 1 % of Airy to kh ~ 1.1), alpha = 1.153
keeps it within 1 % much deeper (Bonneton et al. 2011; error -0.78 % at kh = 2).

Discretisation: centred differences on the cell centres, h^3 at a face as the
cube of the mean depth. The source is applied only in cells whose two
neighbours are wet (shorelines keep the lake at rest exactly), and not in
cells flagged as breaking. At open and wave sides the operator reads values
linearly extrapolated from the interior, not the Riemann-invariant ghost
state (which carries the imposed incoming invariant and would inflate a
generated wave), and D is extrapolated linearly. At walls the mirrored ghosts
are the right images (u odd, eta even) and D is odd.

Cost: one tridiagonal solve (Thomas algorithm, O(n)) and about 60 flops per
cell per Runge-Kutta stage.
"""
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .layout import NG, WALL

N_DISP_SCRATCH = 11
TAPER_ROW = 10  # scratch row of the per-cell weight of the source (1: full SGN, 0: Saint-Venant)


@dataclass(frozen=True)
class DispersionSGN:
    """Serre-Green-Naghdi dispersion with the improved-dispersion parameter alpha.

    alpha: 1 for the classical equations (exact solitary waves), 1.153 (default)
    for phase speeds within 1 % of Airy up to kh ~ 4 (Bonneton et al. 2011).
    solver: "banded" (default: tridiagonal Thomas solve inside the numba step)
    or "fipy" (the same operator assembled with FiPy, ``dispersion_fipy.py``:
    an independent check, much slower).
    taper: length (m) over which the dispersive source is ramped to zero
    towards every open, level, discharge or coupled (external) side, as
    w = sin^2(pi d / (2 L)) at distance d < L from the side (``TAPER_ROW``);
    None (default): ten times the initial depth at that side; 0: no taper.
    The Riemann-invariant boundary is that of the shallow-water equations:
    a wave that reaches it still dispersive does not satisfy its relation
    between depth and velocity and is partly reflected (a solitary wave
    a/h = 0.1 leaving through an open side reflects 3.6-6.4 % of its
    amplitude without the taper; 0.33 % with L = 6.7 h, 0.16 % with 10 h:
    ``tests/waves1d/test_dispersion.py``). Over the taper the wave travels
    as a shallow-water wave, so the ramp should be short against the
    distance over which it would steepen: measured on ``coupled_regular_waves``
    at a = 0.025 m (H/h = 0.33, kh = 0.5), the default 10 h (1.5 m) turns the
    crests into bores before the interface and SPH receives them as a jump of
    35 mm in 0.1 s, which throws a jet up next to its buffer (SPH crests 35-69 %
    above the far field alone's within 0.5 m of the interface); with
    taper = 2 h (0.3 m) they are within -7 / +8 %. Wave (generating) sides have no
    taper: their incoming invariant already uses the model's own phase speed.
    """

    alpha: float = 1.153
    solver: str = "banded"
    taper: float = None

    def __post_init__(self):
        if not (self.alpha > 0 and math.isfinite(self.alpha)):
            raise ValueError(f"dispersion alpha = {self.alpha!r}: must be a finite number > 0")
        if self.taper is not None and not (self.taper >= 0 and math.isfinite(self.taper)):
            raise ValueError(f"dispersion taper = {self.taper!r}: must be a finite length >= 0 (m)")
        if self.solver not in ("banded", "fipy"):
            raise ValueError(f"dispersion solver = {self.solver!r}: allowed 'banded', 'fipy'")


@dataclass(frozen=True)
class BreakingEtaOverH:
    """Breaking switch: the dispersive source is dropped where the wave breaks.

    A cell is breaking when, in it or in one of its two neighbours, the
    surface rises above the still level by more than ``ratio`` times the local
    depth, (eta - level) / h > ratio (FUNWAVE-TVD's criterion, Shi, Kirby,
    Harris, Geiman & Grilli 2012, Ocean Model. 43-44,
    doi:10.1016/j.ocemod.2011.12.004, ratio 0.8), or when the surface slope
    |d_x eta| exceeds ``slope`` (a steep front, Popinet 2015's switch; default
    0.577 = tan 30 deg). The front then travels as a shallow-water bore, which
    dissipates energy at the right rate. ``level`` is the still-water level (m).
    """

    ratio: float = 0.8
    slope: float = 0.577
    level: float = 0.0


@njit(cache=True)
def _extrapolate_ghosts(v, side_kind, n_tot):
    """Overwrite the two ghost values of v linearly from the interior on non-wall sides."""
    if side_kind[0] != WALL:
        v[NG - 1] = 2.0 * v[NG] - v[NG + 1]
        v[NG - 2] = 3.0 * v[NG] - 2.0 * v[NG + 1]
    if side_kind[1] != WALL:
        last = n_tot - NG - 1
        v[last + 1] = 2.0 * v[last] - v[last - 1]
        v[last + 2] = 3.0 * v[last] - 2.0 * v[last - 1]


@njit(cache=True)
def sgn_assemble(h, hu, zb, dx, g, h_dry, kinds, alpha, scratch):
    """Assemble the tridiagonal system of D and its right-hand side b in ``scratch``.

    Rows 6..9 of ``scratch`` receive rhs, diag, off_l, off_r; rows 0..3 the
    depth, surface, velocity and bed with the ghosts of open sides
    extrapolated. Rows of cells without two wet neighbours read D = 0. The
    boundary images of D (odd at walls, D_g = -D_1; linear extrapolation
    elsewhere, D_g = 2 D_1 - D_2) are folded into the first and last rows.
    """
    n_tot = h.shape[0]
    hh = scratch[0]
    ee = scratch[1]
    uu = scratch[2]
    zz = scratch[3]
    cc = scratch[4]
    dd = scratch[5]
    rhs = scratch[6]
    diag = scratch[7]
    off_l = scratch[8]
    off_r = scratch[9]
    for i in range(n_tot):
        hi = h[i]
        hh[i] = hi
        zz[i] = zb[i]
        uu[i] = hu[i] / hi if hi > h_dry else 0.0
    _extrapolate_ghosts(hh, kinds, n_tot)
    _extrapolate_ghosts(zz, kinds, n_tot)
    _extrapolate_ghosts(uu, kinds, n_tot)
    for i in range(n_tot):
        ee[i] = hh[i] + zz[i]
    inv2 = 0.5 / dx
    invsq = 1.0 / (dx * dx)
    # c = (d_x u)^2 and d = u^2 d_xx z_b at cells 1 .. n_tot - 2
    for i in range(1, n_tot - 1):
        ux = (uu[i + 1] - uu[i - 1]) * inv2
        cc[i] = ux * ux
        dd[i] = uu[i] * uu[i] * (zz[i + 1] - 2.0 * zz[i] + zz[i - 1]) * invsq
    first = NG
    last = n_tot - NG - 1
    for i in range(first, last + 1):
        wet3 = h[i - 1] > h_dry and h[i] > h_dry and h[i + 1] > h_dry
        if not wet3:
            diag[i] = 1.0
            off_l[i] = 0.0
            off_r[i] = 0.0
            rhs[i] = 0.0
            continue
        hc = hh[i]
        hx = (hh[i + 1] - hh[i - 1]) * inv2
        zx = (zz[i + 1] - zz[i - 1]) * inv2
        zxx = (zz[i + 1] - 2.0 * zz[i] + zz[i - 1]) * invsq
        ex = hx + zx
        cx = (cc[i + 1] - cc[i - 1]) * inv2
        dxd = (dd[i + 1] - dd[i - 1]) * inv2
        r1 = -hc * (hc / 3.0 * cx + cc[i] * (hx + 0.5 * zx))
        r2 = 0.5 * hc * dxd + dd[i] * (zx + hx)
        rhs[i] = hc * (g / alpha * ex - 2.0 * r1 + r2)
        hl = 0.5 * (hc + hh[i - 1])
        hr = 0.5 * (hc + hh[i + 1])
        hl3 = hl * hl * hl
        hr3 = hr * hr * hr
        a3 = alpha / 3.0 * invsq
        off_l[i] = -a3 * hl3
        off_r[i] = -a3 * hr3
        diag[i] = a3 * (hl3 + hr3) + hc * (alpha * (ex * zx + 0.5 * hc * zxx) + 1.0)
    if kinds[0] == WALL:
        diag[first] -= off_l[first]
    else:
        diag[first] += 2.0 * off_l[first]
        off_r[first] -= off_l[first]
    off_l[first] = 0.0
    if kinds[1] == WALL:
        diag[last] -= off_r[last]
    else:
        diag[last] += 2.0 * off_r[last]
        off_l[last] -= off_r[last]
    off_r[last] = 0.0


@njit(cache=True)
def thomas(off_l, diag, off_r, rhs, out, first, last):
    """Solve the tridiagonal system on rows first..last (Thomas algorithm; diag and rhs are overwritten)."""
    for i in range(first + 1, last + 1):
        m = off_l[i] / diag[i - 1]
        diag[i] -= m * off_r[i - 1]
        rhs[i] -= m * rhs[i - 1]
    out[last] = rhs[last] / diag[last]
    for i in range(last - 1, first - 1, -1):
        out[i] = (rhs[i] - off_r[i] * out[i + 1]) / diag[i]


@njit(cache=True)
def sgn_apply(h, dx, g, h_dry, alpha, breaking, level, slope_max, scratch, d, src):
    """Source src = h (g/alpha d_x eta - D) from the solved D, where wet and not breaking.

    ``d`` may be the same array as ``src`` (each cell reads its own D first).
    """
    n_tot = h.shape[0]
    hh = scratch[0]
    ee = scratch[1]
    taper = scratch[TAPER_ROW]
    inv2 = 0.5 / dx
    first = NG
    last = n_tot - NG - 1
    for i in range(first, last + 1):
        di = d[i]
        wet3 = h[i - 1] > h_dry and h[i] > h_dry and h[i + 1] > h_dry
        if not wet3:
            src[i] = 0.0
            continue
        ex = (ee[i + 1] - ee[i - 1]) * inv2
        on = True
        if breaking is not None:
            for k in range(i - 1, i + 2):
                if hh[k] > h_dry and (ee[k] - level) > breaking * hh[k]:
                    on = False
                ek = (ee[min(k + 1, n_tot - 1)] - ee[max(k - 1, 0)]) * inv2
                if abs(ek) > slope_max:
                    on = False
        src[i] = taper[i] * hh[i] * (g / alpha * ex - di) if on else 0.0
    for i in range(first):
        src[i] = 0.0
        src[n_tot - 1 - i] = 0.0


@njit(cache=True)
def sgn_source(h, hu, zb, dx, g, h_dry, kinds, alpha, breaking, level, slope_max,
               scratch, src):
    """Dispersive momentum source src[i] = h (g/alpha d_x eta - D) (m^2/s^2).

    ``breaking`` is None (no switch) or the eta/h ratio; ``level`` the still
    level and ``slope_max`` the slope limit of the switch. ``scratch`` is a
    (N_DISP_SCRATCH, n_tot) array. Ghost cells of h, hu, zb must be filled.
    """
    sgn_assemble(h, hu, zb, dx, g, h_dry, kinds, alpha, scratch)
    n_tot = h.shape[0]
    thomas(scratch[8], scratch[7], scratch[9], scratch[6], src, NG, n_tot - NG - 1)
    sgn_apply(h, dx, g, h_dry, alpha, breaking, level, slope_max, scratch, src, src)


def dispersion_relation(kh, alpha):
    """Phase speed c / sqrt(g h) of the linearised model at kh (flat bed)."""
    k2 = np.asarray(kh, float) ** 2 / 3.0
    return np.sqrt((1.0 + (alpha - 1.0) * k2) / (1.0 + alpha * k2))


def model_wavenumber(omega, depth, g, alpha):
    """k with omega = k sqrt(g h) c(kh)/c0 for the linearised SGN model (Newton on kh)."""
    kh = omega * depth / math.sqrt(g * depth)
    for _ in range(100):
        f = kh * float(dispersion_relation(kh, alpha)) - omega * depth / math.sqrt(g * depth)
        eps = 1e-7 * max(kh, 1e-12)
        df = ((kh + eps) * float(dispersion_relation(kh + eps, alpha)) - kh * float(dispersion_relation(kh, alpha))) / eps
        step = f / df
        kh -= step
        if abs(step) < 1e-14 * kh:
            break
    return kh / depth
