"""Optional physics terms and boundary descriptions of the far field.

A term is a small class holding its parameters; a model built with the term
set to ``None`` never evaluates it (the kernels are compiled without it).
"""
import math
from dataclasses import dataclass

import numpy as np

from .kernels import (DISCHARGE, EXTERNAL, LEVEL, N_PARAMS, OPEN, SINE,
                      SOLITARY, WALL, WAVE)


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
    Supercritical inflow: when ``level`` (surface elevation, m) is given and
    (q, level) is supercritical, both depth and velocity are imposed, unless
    the water inside is deeper than the conjugate depth of that state (the
    hydraulic jump is then pushed onto the inlet, which is drowned and treated
    as subcritical).
    """

    q: float
    level: float = float("nan")
    kind = DISCHARGE
    name = "discharge"

    def parameters(self, side, x_b, zb_b, h_b, u_b, g):
        p = np.zeros(N_PARAMS)
        p[0] = self.q
        p[1] = self.level
        return p

    def describe(self):
        extra = "" if math.isnan(self.level) else f", level {self.level:g} m if supercritical"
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


@dataclass
class Wave(Boundary):
    """Generating-absorbing wave boundary: the incoming invariant carries the incident wave.

    ``wave_kind`` "solitary" (amplitude, crest: the crest position at t = 0,
    usually outside the domain) or "sine" (amplitude, period). The still depth
    is the depth at the boundary at t = 0. Reflected waves leave through the
    outgoing invariant.
    """

    wave_kind: str
    amplitude: float
    crest: float = float("nan")
    period: float = float("nan")
    kind = WAVE
    name = "wave"

    def parameters(self, side, x_b, zb_b, h_b, u_b, g):
        p = np.zeros(N_PARAMS)
        if self.wave_kind == "solitary":
            p[0] = SOLITARY
            p[2] = self.crest
        else:
            p[0] = SINE
            p[2] = self.period
        p[1] = self.amplitude
        p[3] = h_b
        p[4] = x_b
        p[5] = -side  # the incident wave travels into the domain
        return p

    def describe(self):
        if self.wave_kind == "solitary":
            return f"wave: solitary, amplitude {self.amplitude:g} m, crest at x = {self.crest:g} m at t = 0"
        return f"wave: sine, amplitude {self.amplitude:g} m, period {self.period:g} s"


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
