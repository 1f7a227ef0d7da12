"""Optional physics terms and boundary descriptions of the far field.

A term is a small class holding its parameters; a model built with the term
set to ``None`` never evaluates it (the kernels are compiled without it).
"""
import math
from dataclasses import dataclass

import numpy as np

from .kernels import (CNOIDAL, DISCHARGE, EXTERNAL, LEVEL, N_HARMONICS, N_PARAMS, OPEN, P_RAMP,
                      P_TNEXT, SINE, SOLITARY, WALL, WAVE)


@dataclass(frozen=True)
class FrictionManning:
    """Manning bed friction, semi-implicit.

    Momentum source  S = -g n^2 |u| u / h^(1/3)  (hu equation), applied after
    the Runge-Kutta stages as hu <- hu / (1 + dt g n^2 |u| / h^(4/3)) with the
    new state's u and h: first order in time, unconditionally stable, never
    reverses the flow.

    Parameters: n, Manning coefficient (s m^-1/3); 0.01 to 0.03 for laboratory
    flumes and natural channels (Chow 1959, Open-channel hydraulics, table 5-6).
    Cost: one power and one division per wet cell and step (measured: about
    +50 % of a shallow-water step at 1e5 cells; ``benchmarks/effects.py``).
    """

    n: float

    def __post_init__(self):
        if not (self.n >= 0.0 and math.isfinite(self.n)):
            raise ValueError(f"friction n = {self.n!r}: must be a finite number >= 0")


# ---------------------------------------------------------------------------
# Boundaries. Each knows its kernel code and fills its parameter vector once
# the model knows the depth and bed at that side.
# ---------------------------------------------------------------------------

class Boundary:
    """Base class: ``kind`` is the kernel code, ``parameters`` the data it reads."""

    kind = WALL
    name = "wall"

    def parameters(self, side, x_b, zb_b, h_b, u_b, g):
        """Parameter vector for the kernels (side = -1 left, +1 right)."""
        return np.zeros(N_PARAMS)

    def describe(self):
        return self.name


class Wall(Boundary):
    """Solid reflecting wall: ghost cells mirror the interior, no mass crosses."""


class Open(Boundary):
    """Lets waves leave: the incoming invariant is that of the still state at t = 0."""

    kind = OPEN
    name = "open"

    def parameters(self, side, x_b, zb_b, h_b, u_b, g):
        p = np.zeros(N_PARAMS)
        p[0] = h_b
        p[1] = u_b
        return p


@dataclass
class Discharge(Boundary):
    """Imposed unit discharge q (m^2/s, positive towards +x).

    Subcritical: the depth follows from q and the outgoing invariant.
    ``ramp`` (s; 0: none) starts the inflow smoothly, q (1 - cos(pi t / ramp)) / 2
    until t = ramp, as a pump is run up: a channel between a discharge and a
    level side is a quarter-wave resonator (it reflects +1 and -1) that only
    friction damps, and a sudden q rings it; a ramp of 1.5 of its periods
    excites none of its modes (the half-sine of dq/dt has no spectrum at the odd
    harmonics of 1 / period).
    Supercritical inflow: when ``level`` (surface elevation, m) is given and
    (q, level) is supercritical, both depth and velocity are imposed, unless
    the water inside is deeper than the conjugate depth of that state (the
    hydraulic jump is then pushed onto the inlet, which is drowned and treated
    as subcritical).
    """

    q: float
    level: float = float("nan")
    ramp: float = 0.0
    kind = DISCHARGE
    name = "discharge"

    def __post_init__(self):
        if not (self.ramp >= 0.0 and math.isfinite(self.ramp)):
            raise ValueError(f"ramp = {self.ramp!r}: must be a finite duration >= 0 (s)")

    def parameters(self, side, x_b, zb_b, h_b, u_b, g):
        p = np.zeros(N_PARAMS)
        p[0] = self.q
        p[1] = self.level
        p[P_RAMP] = self.ramp
        return p

    def describe(self):
        extra = "" if math.isnan(self.level) else f", level {self.level:g} m if supercritical"
        if self.ramp > 0.0:
            extra += f"; ramped up over {self.ramp:g} s"
        return f"discharge q = {self.q:g} m^2/s{extra}"


@dataclass
class Level(Boundary):
    """Imposed surface elevation (m) while the flow there is subcritical."""

    level: float
    kind = LEVEL
    name = "level"

    def parameters(self, side, x_b, zb_b, h_b, u_b, g):
        p = np.zeros(N_PARAMS)
        p[0] = self.level
        return p

    def describe(self):
        return f"level {self.level:g} m"


def cnoidal_series(height, period, depth, g, harmonics=N_HARMONICS):
    """First-order (KdV) cnoidal wave of crest-to-trough ``height`` and ``period`` on ``depth``.

    eta = eta_t + H cn^2(2 K(m) (x / L - t / T) | m) with the trough
    eta_t = H ((1 - E/K) / m - 1) (zero mean), L = 4 K sqrt(m d^3 / (3 H)),
    c = sqrt(g d) (1 + H / (m d) (1 - m / 2 - 3 E / (2 K))) and T = L / c fixing
    the elliptic parameter m (Korteweg & de Vries 1895; Wiegel 1960, J. Fluid
    Mech. 7, doi:10.1017/S0022112060000037; Svendsen 2006, Introduction to
    Nearshore Hydrodynamics, ch. 6). Returns (m, L, c, coefficients): the cos
    and sin coefficients of eta(t) at a fixed x for harmonics 1..``harmonics``,
    phased so that eta rises through 0 at t = 0 (a start from still water
    without a jump). Raises ValueError where no cnoidal wave has that period
    (the first-order celerity must stay positive).
    """
    from scipy.optimize import brentq
    from scipy.special import ellipe, ellipj, ellipk
    H, T, d = float(height), float(period), float(depth)
    if not (math.isfinite(H) and math.isfinite(T) and math.isfinite(d) and H > 1e-12 * d > 0.0
            and T > 0.0):
        raise ValueError(f"no cnoidal wave of height {H:g} m and period {T:g} s on {d:g} m of "
                         f"water (each must be positive and finite, the height above 1e-12 of "
                         f"the depth)")

    def props(m):
        K, E = ellipk(m), ellipe(m)
        L = 4.0 * K * math.sqrt(m * d ** 3 / (3.0 * H))
        c = math.sqrt(g * d) * (1.0 + H / (m * d) * (1.0 - 0.5 * m - 1.5 * E / K))
        return K, E, L, c

    def f(m):
        _, _, L, c = props(m)
        return L / c - T if c > 0.0 else -T

    lo, hi = 1e-9, 1.0 - 1e-15
    with np.errstate(all="ignore"):
        ok = f(lo) * f(hi) < 0.0
        if ok:
            m = brentq(f, lo, hi, xtol=1e-15, rtol=1e-14, maxiter=500)
            K, E, L, c = props(m)
            ok = math.isfinite(L) and c > 0.0
    if not ok:
        raise ValueError(f"no first-order cnoidal wave of height {H:g} m and period {T:g} s "
                         f"on {d:g} m of water (a cnoidal wave needs a long period: kh below ~1)")
    n = 1024
    theta = np.arange(n) / n  # t / T at fixed x
    _, cn, _, _ = ellipj(2.0 * K * (-theta), m)
    eta = H * ((1.0 - E / K) / m - 1.0) + H * cn ** 2
    # phase: eta rises through zero at t = 0
    k0 = int(np.argmin(np.where(np.diff(np.r_[eta, eta[0]]) > 0.0, np.abs(eta), np.inf)))
    eta = np.roll(eta, -k0)
    spec = 2.0 * np.fft.rfft(eta)[1:harmonics + 1] / n
    coef = np.empty(2 * harmonics)
    coef[0::2], coef[1::2] = spec.real, -spec.imag  # eta = sum a_n cos(n w t) + b_n sin(n w t)
    return m, L, c, coef


@dataclass
class Wave(Boundary):
    """Generating-absorbing wave boundary: the incoming invariant carries the incident wave.

    ``wave_kind`` "solitary" (amplitude, crest: the crest position at t = 0,
    usually outside the domain), "sine" (amplitude, period) or "cnoidal"
    (amplitude = half the crest-to-trough height, period; ``cnoidal_series``),
    the long nonlinear waves a sine forcing would split into harmonics. The still depth
    is the depth at the boundary at t = 0. Reflected waves leave through the
    outgoing invariant.

    The incident wave carries no net mass: its velocity is c eta / (h0 + eta)
    (cnoidal) or c eta / h0 (sine), so h u = c eta averages to zero over a
    period, as under a laboratory piston. What the side lets in or out beyond
    that is what leaves the domain through the outgoing invariant: reflected
    waves and long waves alike (a closed flume's seiche runs out through it;
    tests/waves1d/test_boundaries.py). With an open far end the side lets in,
    period after period, the water that end drains (a third of the train's
    mass flux g H^2 / (8 c) on 0.36 m: the open end's state is a simple wave,
    which carries it).

    ``zero_mean_flux`` (sine and cnoidal waves) holds the side's mean inflow at
    zero, as a non-absorbing piston's zero net stroke does: once a period the
    incident velocity gets an offset into the domain that cancels the last
    period's net inflow (``ShallowWater1D._hold_mean_flux``). The domain's
    water is then conserved, but the side is a wall for any wave longer than a
    few periods: a closed flume's long waves ring on (Hansen & Svendsen's
    flume: per-period mean levels swinging by 3-5 mm with its 33 s closed-basin
    period up to 100 s, where the plain side is steady within 0.1 mm from
    35 s). Use it to emulate a closed, non-absorbing flume, not to model a
    long one.

    ``ramp`` (s, periodic waves; 0: none) starts the wave smoothly, as a
    laboratory wavemaker does: the incident eta and u are multiplied by
    (1 - cos(pi t / ramp)) / 2 until t = ramp. A cnoidal wave switched on at
    full height sends its first crest in without the trough before it, a
    mass pulse that leaves a long wave sloshing in a closed flume.

    ``level`` (m, a surface elevation; NaN: the level at the side at t = 0)
    is the still level the side generates about and absorbs towards: the
    reservoir behind it. Set below the initial level, the side draws the
    domain down to it as the long wave of the change runs in and back out.
    An absorbing side is a reservoir where a laboratory flume is closed: the
    water a surf zone's setup stores comes in through it instead of from the
    flume, and the flume's mean level stands higher by that volume over its
    wet length; a closed flume of the same length is emulated by lowering
    ``level`` by it (coupled_breaking_slope).
    """

    wave_kind: str
    amplitude: float
    crest: float = float("nan")
    period: float = float("nan")
    zero_mean_flux: bool = False
    ramp: float = 0.0
    level: float = float("nan")
    kind = WAVE
    name = "wave"

    def __post_init__(self):
        if self.zero_mean_flux and self.wave_kind == "solitary":
            raise ValueError("zero_mean_flux: only for a periodic wave (sine or cnoidal); a solitary "
                             "wave brings its volume in")
        if not (self.ramp >= 0.0 and math.isfinite(self.ramp)):
            raise ValueError(f"ramp = {self.ramp!r}: must be a finite duration >= 0 (s)")
        if self.ramp > 0.0 and self.wave_kind == "solitary":
            raise ValueError("ramp: only for a periodic wave (sine or cnoidal); a solitary wave "
                             "enters whole")
        if math.isinf(self.level):
            raise ValueError(f"level = {self.level!r}: must be a finite surface elevation (m), or NaN "
                             f"for the level at the side at t = 0")

    def parameters(self, side, x_b, zb_b, h_b, u_b, g):
        p = np.zeros(N_PARAMS)
        if not math.isnan(self.level):
            if not self.level > zb_b:
                raise ValueError(f"level = {self.level!r}: below the bed at the wave side "
                                 f"(z_b = {zb_b:g} m); the side needs water to generate in")
            h_b = self.level - zb_b
        if self.wave_kind == "solitary":
            p[0] = SOLITARY
            p[2] = self.crest
        elif self.wave_kind == "cnoidal":
            p[0] = CNOIDAL
            p[2] = self.period
            _, _, c, coef = cnoidal_series(2.0 * self.amplitude, self.period, h_b, g)
            p[6] = c
            p[7] = N_HARMONICS
            p[8:8 + coef.size] = coef
        else:
            p[0] = SINE
            p[2] = self.period
        p[1] = self.amplitude
        p[3] = h_b
        p[4] = x_b
        p[5] = -side  # the incident wave travels into the domain
        if self.zero_mean_flux:
            p[P_TNEXT] = self.period  # the first update of the mean-flux control
        p[P_RAMP] = self.ramp
        return p

    def describe(self):
        held = "; mean inflow held at zero" if self.zero_mean_flux else ""
        if self.ramp > 0.0:
            held += f"; ramped up over {self.ramp:g} s"
        if not math.isnan(self.level):
            held += f"; still level {self.level:g} m"
        if self.wave_kind == "solitary":
            return (f"wave: solitary, amplitude {self.amplitude:g} m, crest at x = {self.crest:g} m "
                    f"at t = 0" + held)
        if self.wave_kind == "cnoidal":
            return (f"wave: cnoidal, height {2 * self.amplitude:g} m (amplitude {self.amplitude:g} m), "
                    f"period {self.period:g} s" + held)
        return f"wave: sine, amplitude {self.amplitude:g} m, period {self.period:g} s" + held


class External(Boundary):
    """Incoming invariant set from outside at every exchange (the coupler's side)."""

    kind = EXTERNAL
    name = "external"

    def parameters(self, side, x_b, zb_b, h_b, u_b, g):
        p = np.zeros(N_PARAMS)
        un = side * u_b
        p[0] = un - 2.0 * math.sqrt(g * h_b)
        p[1] = h_b
        p[2] = u_b
        return p


def solitary_wave(x, amplitude, depth, crest, g):
    """Exact Serre-Green-Naghdi solitary wave (eta, u) travelling towards +x (Serre 1953).

    eta = a sech^2(k (x - crest)), k = sqrt(3 a / (4 d^2 (d + a))),
    c = sqrt(g (d + a)), u = c eta / (d + eta) (mass flux of a permanent form).
    """
    k = math.sqrt(3.0 * amplitude / (4.0 * depth ** 2 * (depth + amplitude)))
    c = math.sqrt(g * (depth + amplitude))
    arg = np.clip(k * (x - crest), -300.0, 300.0)
    eta = amplitude / np.cosh(arg) ** 2
    return eta, c * eta / (depth + eta)
