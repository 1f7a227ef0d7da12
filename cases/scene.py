"""Scene files: load a TOML scene, validate every key, and describe it as plain data.

The contract is ../shared/CASE_FORMAT.md. Every error is a ``SceneError`` whose
message names the key (as a dotted path, e.g. ``farfield.left.q``) and says what
is allowed. No code is ever evaluated from a scene: values are read with
``tomllib`` and checked one by one.

Keys this project adds to the contract (all optional):

- ``[farfield]``: ``limiter`` ("minmod", "vanleer", "mc", "superbee"; default "vanleer",
  or "mc" with dispersion),
  ``flux`` ("hll", "hllc", "central-upwind", "rusanov"; default "hll"),
  ``order`` (SSP Runge-Kutta order 1, 2, 3; default 2), ``dry_depth``
  (m, default 1e-10: cells at or below it are dry, with zero velocity).
- ``[farfield.dispersion]``: ``solver`` "banded" (default) or "fipy" (the same
  elliptic operator assembled with FiPy: an independent check, slow); ``taper``
  (m, default ten initial depths at the side; 0: none): the dispersive source is
  ramped to zero over this length towards open, level, discharge and coupled
  sides, whose shallow-water Riemann invariants would otherwise reflect part of
  a dispersive wave (``waves1d.dispersion.DispersionSGN``).
- ``[farfield.breaking]``: ``eta_over_h`` (default 0.8) and ``slope`` (default
  0.577): the dispersive terms are dropped where (eta - level)/h or |d eta/dx|
  exceeds them (``waves1d.dispersion.BreakingEtaOverH``).
- ``[reference]``: what the run is compared with, written to ``summary.json``:
  ``analytic`` one of ``bump``, ``ritter``, ``stoker``, ``lake_at_rest``,
  ``runup_synolakis``, ``solitary`` (the exact SGN solitary wave translated),
  ``airy`` (phase speed and amplitude of a sine wave between the first two
  gauges); or ``data`` one of ``beji_battjes_1993`` (gauges over the bar),
  ``synolakis_1987_runup`` (laboratory maximum runup), ``koshizuka_oka_1996``
  (surge front of a collapsing column, near field); ``norm`` "L1"
  (default) or "max".
"""
import copy
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import MAX_ABS, MIN_POSITIVE, SceneError, number, table
from .nearfield import validate_nearfield

SCENES_DIR = Path(__file__).resolve().parent / "scenes"


# ---------------------------------------------------------------------------
# small checkers
# ---------------------------------------------------------------------------

# Every number of a scene is finite and at most MAX_ABS in magnitude (m, s), and a
# quantity that must be > 0 is at least MIN_POSITIVE: far beyond any physical scene,
# and the products the models and ``wavecouple check`` form (depth^3, omega^2, ...)
# stay finite and non-zero.
# size guards, checked before anything is allocated
MAX_CELLS = 5_000_000        # far-field cells (about CELL_BYTES each: state, stages, fluxes, terms)
CELL_BYTES = 160
MAX_SNAPSHOTS = 100_000      # output.every: snapshots of a run
MAX_GAUGES = 1_000
MAX_GAUGE_VALUES = 50_000_000  # gauges x samples (8 bytes each: 400 MB)


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_coordinate(v):
    """A finite number of magnitude at most MAX_ABS."""
    return _is_number(v) and math.isfinite(v) and abs(v) <= MAX_ABS


def _number(d, key, path, default=None, required=False, positive=False,
            nonnegative=False, integer=False):
    return number(d, key, path, default, ("a number > 0" if positive else "a number") if required else None,
                  positive=positive, nonnegative=nonnegative, integer=integer)


def _table(d, path, allowed, name=None):
    """Check that d is a table whose keys are all in ``allowed``."""
    return table(d, path, allowed, name or path.rstrip(".") or "scene")


def _choice(d, key, path, choices, default=None):
    if key not in d:
        if default is None:
            raise SceneError(f"{path}{key}: required, one of {', '.join(map(repr, choices))}")
        return default
    v = d[key]
    if v not in choices:
        raise SceneError(f"{path}{key} = {v!r}: allowed {', '.join(map(repr, choices))}")
    return v


def _extent(d, key, path):
    v = d.get(key)
    if v is None:
        raise SceneError(f"{path}{key}: required, [x_start, x_end] in m")
    if not isinstance(v, list) or len(v) != 2 or not all(_is_coordinate(a) for a in v):
        raise SceneError(f"{path}{key} = {v!r}: must be [x_start, x_end], two finite numbers "
                         f"of magnitude at most {MAX_ABS:g}")
    if not v[1] > v[0]:
        raise SceneError(f"{path}{key} = {v!r}: x_end must be greater than x_start")
    return float(v[0]), float(v[1])


# ---------------------------------------------------------------------------
# the scene as plain data
# ---------------------------------------------------------------------------

@dataclass
class Bump:
    center: float
    half_width: float
    height: float


@dataclass
class Bed:
    """z_b(x): piecewise-linear points (held constant beyond the ends) plus parabolic bumps."""

    points: list
    bumps: list = field(default_factory=list)

    def __call__(self, x):
        x = np.asarray(x, float)
        px = np.array([p[0] for p in self.points])
        pz = np.array([p[1] for p in self.points])
        z = np.interp(x, px, pz)
        for b in self.bumps:
            r = (x - b.center) / b.half_width
            z = z + np.where(np.abs(r) < 1.0, b.height * (1.0 - r * r), 0.0)
        return z

    def max(self, x_start, x_end):
        xs = np.concatenate([np.linspace(x_start, x_end, 2001),
                             [p[0] for p in self.points if x_start <= p[0] <= x_end],
                             [b.center for b in self.bumps]])
        return float(np.max(self(xs)))


@dataclass
class Dam:
    x: float
    left_level: float
    right_level: float


@dataclass
class Solitary:
    amplitude: float
    crest: float


@dataclass
class Initial:
    level: float
    velocity: float = 0.0
    dam: Dam = None
    solitary: Solitary = None

    def level_at(self, x):
        """Still-water surface at x at t = 0: the dam's level on its side of x_dam, else ``level``."""
        if self.dam is not None:
            return self.dam.left_level if x < self.dam.x else self.dam.right_level
        return self.level


@dataclass
class BoundarySpec:
    type: str
    q: float = None
    level: float = None
    wave: dict = None
    ramp: float = None  # a discharge side's start-up time (s)

    def describe(self):
        if self.type == "discharge":
            s = f"discharge q = {self.q:g} m^2/s"
            s += f" (level {self.level:g} m if supercritical)" if self.level is not None else ""
            return s + (f", ramped up over {self.ramp:g} s" if self.ramp else "")
        if self.type == "level":
            return f"level {self.level:g} m"
        if self.type == "wave":
            w = self.wave
            if w["kind"] == "solitary":
                return f"wave: solitary, amplitude {w['amplitude']:g} m, crest at {w['crest']:g} m"
            return f"wave: {w['kind']}, amplitude {w['amplitude']:g} m, period {w['period']:g} s"
        return self.type


@dataclass
class FarfieldSpec:
    x: tuple
    cells: int
    cfl: float
    left: BoundarySpec
    right: BoundarySpec
    dispersion: dict = None
    friction: dict = None
    breaking: dict = None
    limiter: str = None
    flux: str = "hll"
    order: int = 2
    dry_depth: float = 1e-10

    @property
    def dx(self):
        return (self.x[1] - self.x[0]) / self.cells


@dataclass
class Output:
    every: float
    gauges: list
    gauge_every: float = None
    wet_depth: float = 0.001
    time_origin: str = "1970-01-01 00:00:00"


@dataclass
class Scene:
    name: str
    description: str
    duration: float
    gravity: float
    bed: Bed
    initial: Initial
    farfield: FarfieldSpec
    nearfield: dict      # the [nearfield] table as written
    output: Output
    reference: dict = None
    source: str = None
    raw: dict = None
    # the [nearfield] table validated, with every default filled in (``nearfield.validate_nearfield``):
    # computed once, at load, and read by everything after it (``nearfield.settings``)
    near: dict = None
    # nearfield.x = "auto": the region the far field's pre-pass chose and why (``cases.prepass``)
    region: dict = None


TOP_KEYS = {"name", "description", "duration", "gravity", "bed", "initial",
            "farfield", "nearfield", "output", "reference"}
FARFIELD_KEYS = {"x", "cells", "dx", "cfl", "dispersion", "friction", "breaking",
                 "left", "right", "limiter", "flux", "order", "dry_depth"}
BOUNDARY_TYPES = ("wall", "open", "discharge", "level", "wave", "farfield", "nearfield")
LIMITERS = ("minmod", "vanleer", "mc", "superbee")
FLUXES = ("hll", "hllc", "central-upwind", "rusanov")
ANALYTIC = ("bump", "ritter", "stoker", "lake_at_rest", "runup_synolakis", "solitary", "airy")
DATA = ("beji_battjes_1993", "synolakis_1987_runup", "koshizuka_oka_1996")


def _bed(d, x_min):
    if d is None:
        return Bed(points=[[x_min, 0.0]])
    _table(d, "bed.", {"points", "bumps"}, "bed")
    pts = d.get("points", [[x_min, 0.0]])
    if not isinstance(pts, list) or not pts:
        raise SceneError(f"bed.points = {pts!r}: must be a non-empty list of [x, z] pairs")
    for k, p in enumerate(pts):
        if not isinstance(p, list) or len(p) != 2 or not all(_is_coordinate(a) for a in p):
            raise SceneError(f"bed.points[{k}] = {p!r}: must be [x, z], two finite numbers "
                             f"of magnitude at most {MAX_ABS:g}")
    xs = [p[0] for p in pts]
    if any(b <= a for a, b in zip(xs, xs[1:])):
        raise SceneError(f"bed.points: x must be strictly increasing, got x = {xs}")
    bumps = []
    raw_bumps = d.get("bumps", [])
    if not isinstance(raw_bumps, list):
        raise SceneError("bed.bumps: must be a list of {center, half_width, height} tables")
    for k, b in enumerate(raw_bumps):
        path = f"bed.bumps[{k}]."
        _table(b, path, {"center", "half_width", "height"}, f"bed.bumps[{k}]")
        bumps.append(Bump(_number(b, "center", path, required=True),
                          _number(b, "half_width", path, required=True, positive=True),
                          _number(b, "height", path, required=True)))
    return Bed(points=[[float(a), float(b)] for a, b in pts], bumps=bumps)


def _initial(d, extent):
    if d is None:
        raise SceneError("initial: required table with at least `level` (still-water surface, m)")
    _table(d, "initial.", {"level", "velocity", "dam", "solitary"}, "initial")
    level = _number(d, "level", "initial.", required="dam" not in d)
    velocity = _number(d, "velocity", "initial.", default=0.0)
    dam = sol = None
    if "dam" in d:
        t = _table(d["dam"], "initial.dam.", {"x", "left_level", "right_level"}, "initial.dam")
        dam = Dam(_number(t, "x", "initial.dam.", required=True),
                  _number(t, "left_level", "initial.dam.", required=True),
                  _number(t, "right_level", "initial.dam.", required=True))
        if extent is not None and not extent[0] < dam.x < extent[1]:
            raise SceneError(f"initial.dam.x = {dam.x:g}: must lie inside the domain "
                             f"({extent[0]:g}, {extent[1]:g})")
        if level is None:
            level = dam.right_level
    if "solitary" in d:
        t = _table(d["solitary"], "initial.solitary.", {"amplitude", "crest"}, "initial.solitary")
        sol = Solitary(_number(t, "amplitude", "initial.solitary.", required=True, positive=True),
                       _number(t, "crest", "initial.solitary.", required=True))
        if extent is not None and not extent[0] <= sol.crest <= extent[1]:
            raise SceneError(f"initial.solitary.crest = {sol.crest:g}: must lie inside the domain "
                             f"[{extent[0]:g}, {extent[1]:g}]")
    return Initial(level=level, velocity=velocity, dam=dam, solitary=sol)


def _boundary(d, path, model):
    if d is None:
        raise SceneError(f"{path.rstrip('.')}: required boundary table, "
                         f"e.g. {{type = \"wall\"}}; types: {', '.join(BOUNDARY_TYPES)}")
    if not isinstance(d, dict):
        raise SceneError(f"{path.rstrip('.')}: must be a table such as {{type = \"wall\"}}, got {d!r}")
    kind = _choice(d, "type", path, BOUNDARY_TYPES)
    allowed = {"wall": {"type"}, "open": {"type"}, "discharge": {"type", "q", "level", "ramp"},
               "level": {"type", "level"},
               "wave": ({"type", "wave", "zero_mean_flux", "ramp", "level"} if model == "farfield"
                        else {"type", "wave", "ramp"}),
               "farfield": {"type"}, "nearfield": {"type"}}[kind]
    _table(d, path, allowed, path.rstrip("."))
    spec = BoundarySpec(type=kind)
    if kind == "discharge":
        spec.q = _number(d, "q", path, required=True)
        spec.level = _number(d, "level", path)
        spec.ramp = _number(d, "ramp", path, nonnegative=True)
    elif kind == "level":
        spec.level = _number(d, "level", path, required=True)
    elif kind == "wave":
        w = d.get("wave")
        wp = path + "wave."
        if not isinstance(w, dict):
            raise SceneError(f"{wp.rstrip('.')}: required, {{kind = \"solitary\", amplitude, crest}} "
                             f"or {{kind = \"sine\", amplitude, period}} or {{kind = \"cnoidal\", amplitude, period}}")
        wk = _choice(w, "kind", wp, ("solitary", "sine", "cnoidal"))
        if wk == "solitary":
            _table(w, wp, {"kind", "amplitude", "crest"}, wp.rstrip("."))
            spec.wave = {"kind": wk, "amplitude": _number(w, "amplitude", wp, required=True, positive=True),
                         "crest": _number(w, "crest", wp, required=True)}
        else:
            _table(w, wp, {"kind", "amplitude", "period"}, wp.rstrip("."))
            spec.wave = {"kind": wk, "amplitude": _number(w, "amplitude", wp, required=True, positive=True),
                         "period": _number(w, "period", wp, required=True, positive=True)}
        if "zero_mean_flux" in d:
            z = d["zero_mean_flux"]
            if not isinstance(z, bool):
                raise SceneError(f"{path}zero_mean_flux = {z!r}: must be true or false (hold the wave "
                                 f"side's mean inflow at zero, as a piston wavemaker does)")
            if z and wk == "solitary":
                raise SceneError(f"{path}zero_mean_flux = true: only for a periodic wave (sine or "
                                 f"cnoidal); a solitary wave brings its volume in")
            spec.wave["zero_mean_flux"] = z
        if "ramp" in d:
            r = _number(d, "ramp", path, nonnegative=True)
            if r > 0 and wk == "solitary":
                raise SceneError(f"{path}ramp = {r!r}: only for a periodic wave (sine or cnoidal); "
                                 f"a solitary wave enters whole")
            spec.wave["ramp"] = r
        if "level" in d:
            spec.wave["level"] = _number(d, "level", path)
    elif kind in ("farfield", "nearfield"):
        expected = "nearfield" if model == "farfield" else "farfield"
        if kind != expected:
            raise SceneError(f"{path}type = {kind!r}: a [{model}] side coupled to the other model "
                             f"has type {expected!r}")
    return spec


def _farfield(d):
    _table(d, "farfield.", FARFIELD_KEYS, "farfield")
    x = _extent(d, "x", "farfield.")
    if ("cells" in d) == ("dx" in d):
        raise SceneError("farfield: give exactly one of `cells` (integer >= 4) or `dx` (m, > 0)")
    if "cells" in d:
        cells = _number(d, "cells", "farfield.", integer=True)
        if cells < 4:
            raise SceneError(f"farfield.cells = {cells}: must be an integer >= 4")
    else:
        dx = _number(d, "dx", "farfield.", positive=True)
        cells = int(round((x[1] - x[0]) / dx))
        if cells < 4:
            raise SceneError(f"farfield.dx = {dx:g}: gives {cells} cells over "
                             f"{x[1] - x[0]:g} m; need at least 4")
        if abs(cells * dx - (x[1] - x[0])) > 1e-6 * dx * cells:
            raise SceneError(f"farfield.dx = {dx:g}: does not divide the length {x[1] - x[0]:g} m "
                             f"into whole cells (nearest: {(x[1] - x[0]) / cells:g} m)")
    given = "cells" if "cells" in d else "dx"
    if cells > MAX_CELLS:
        raise SceneError(f"farfield.{given} = {d[given]!r}: gives {cells:,} cells (about "
                         f"{cells * CELL_BYTES / 1e9:.3g} GB); at most {MAX_CELLS:,} are supported")
    if not (x[1] - x[0]) / cells >= MIN_POSITIVE:
        raise SceneError(f"farfield.{given} = {d[given]!r}: cells of {(x[1] - x[0]) / cells:g} m over "
                         f"farfield.x = {list(x)}; a cell must be at least {MIN_POSITIVE:g} m")
    cfl = _number(d, "cfl", "farfield.", default=0.45, positive=True)
    if cfl > 1.0:
        raise SceneError(f"farfield.cfl = {cfl:g}: must be in (0, 1]; positivity holds up to 0.5")
    order = _number(d, "order", "farfield.", default=2, integer=True)
    if order not in (1, 2, 3):
        raise SceneError(f"farfield.order = {order}: allowed 1, 2, 3 (SSP Runge-Kutta)")
    spec = FarfieldSpec(
        x=x, cells=cells, cfl=cfl,
        left=_boundary(d.get("left"), "farfield.left.", "farfield"),
        right=_boundary(d.get("right"), "farfield.right.", "farfield"),
        limiter=_choice(d, "limiter", "farfield.", LIMITERS) if "limiter" in d else None,
        flux=_choice(d, "flux", "farfield.", FLUXES, default="hll"),
        order=order,
        dry_depth=_number(d, "dry_depth", "farfield.", default=1e-10, positive=True),
    )
    if "friction" in d:
        f = _table(d["friction"], "farfield.friction.", {"model", "n"}, "farfield.friction")
        _choice(f, "model", "farfield.friction.", ("manning",), default="manning")
        spec.friction = {"model": "manning",
                         "n": _number(f, "n", "farfield.friction.", required=True, nonnegative=True)}
    if "dispersion" in d:
        f = _table(d["dispersion"], "farfield.dispersion.", {"model", "alpha", "solver", "taper"},
                   "farfield.dispersion")
        model = _choice(f, "model", "farfield.dispersion.", ("sgn",), default="sgn")
        spec.dispersion = {"model": model,
                           "alpha": _number(f, "alpha", "farfield.dispersion.", default=1.153,
                                            positive=True),
                           "solver": _choice(f, "solver", "farfield.dispersion.",
                                             ("banded", "fipy"), default="banded"),
                           "taper": _number(f, "taper", "farfield.dispersion.", nonnegative=True)}
    if "breaking" in d:
        if "dispersion" not in d:
            raise SceneError("farfield.breaking: needs farfield.dispersion (breaking switches the "
                             "dispersive terms off; plain shallow water breaks as a bore by itself)")
        b = _table(d["breaking"], "farfield.breaking.", {"eta_over_h", "slope"}, "farfield.breaking")
        spec.breaking = {"eta_over_h": _number(b, "eta_over_h", "farfield.breaking.", default=0.8,
                                               positive=True),
                         "slope": _number(b, "slope", "farfield.breaking.", default=0.577,
                                          positive=True)}
    return spec


def _output(d, duration, extent):
    d = {} if d is None else d
    _table(d, "output.", {"every", "gauges", "gauge_every", "wet_depth", "time_origin"}, "output")
    every = _number(d, "every", "output.", default=duration / 100.0, positive=True)
    if every > duration:
        every = duration
    gauges = d.get("gauges", [])
    if not isinstance(gauges, list) or not all(_is_number(g) and math.isfinite(g) for g in gauges):
        raise SceneError(f"output.gauges = {gauges!r}: must be a list of x positions (m)")
    if extent is not None:
        for k, g in enumerate(gauges):
            if not extent[0] <= g <= extent[1]:
                raise SceneError(f"output.gauges[{k}] = {g:g}: outside the domain "
                                 f"[{extent[0]:g}, {extent[1]:g}]")
    if len(set(gauges)) != len(gauges):
        raise SceneError(f"output.gauges = {gauges!r}: positions must be distinct")
    if duration / every > MAX_SNAPSHOTS:
        raise SceneError(f"output.every = {every:g}: {duration / every:.3g} snapshots over {duration:g} s; "
                         f"at most {MAX_SNAPSHOTS:,} (set output.every >= {duration / MAX_SNAPSHOTS:.3g})")
    if len(gauges) > MAX_GAUGES:
        raise SceneError(f"output.gauges: {len(gauges):,} gauges; at most {MAX_GAUGES:,}")
    gauge_every = _number(d, "gauge_every", "output.", positive=True)
    if gauge_every is not None and max(len(gauges), 1) * duration / gauge_every > MAX_GAUGE_VALUES:
        raise SceneError(f"output.gauge_every = {gauge_every:g}: {duration / gauge_every:.3g} samples of "
                         f"{len(gauges)} gauges; at most {MAX_GAUGE_VALUES:,} values (set "
                         f"output.gauge_every >= {max(len(gauges), 1) * duration / MAX_GAUGE_VALUES:.3g})")
    return Output(every=every, gauges=[float(g) for g in gauges],
                  gauge_every=gauge_every,
                  wet_depth=_number(d, "wet_depth", "output.", default=0.001, positive=True),
                  time_origin=_time_origin(d.get("time_origin", Output.time_origin)))


def _time_origin(v):
    """output.time_origin: the date and time of t = 0, as 'YYYY-MM-DD HH:MM:SS' (UTC)."""
    from datetime import date, datetime, timezone
    if isinstance(v, datetime):
        t = v
    elif isinstance(v, date):
        t = datetime(v.year, v.month, v.day)
    else:
        try:
            t = datetime.fromisoformat(str(v)) if isinstance(v, str) else None
        except ValueError:
            t = None
    if t is None:
        raise SceneError(f"output.time_origin = {v!r}: must be an ISO 8601 date or date and time, "
                         "e.g. \"2024-01-15T06:00:00\" (UTC unless an offset is given)")
    if t.tzinfo is not None:
        t = t.astimezone(timezone.utc).replace(tzinfo=None)
    return t.strftime("%Y-%m-%d %H:%M:%S")


def _reference(d):
    if d is None:
        return None
    _table(d, "reference.", {"analytic", "data", "norm"}, "reference")
    if ("analytic" in d) == ("data" in d):
        raise SceneError("reference: give exactly one of `analytic` (one of "
                         f"{', '.join(ANALYTIC)}) or `data` (one of {', '.join(DATA)})")
    out = {"norm": _choice(d, "norm", "reference.", ("L1", "max"), default="L1")}
    if "analytic" in d:
        out["analytic"] = _choice(d, "analytic", "reference.", ANALYTIC)
    else:
        out["data"] = _choice(d, "data", "reference.", DATA)
    return out


NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,99}")


def validate(raw, name="scene", source=None):
    """Validate a scene given as a dict (as read from TOML); return a ``Scene``."""
    if not isinstance(raw, dict):
        raise SceneError("scene: must be a TOML table")
    _table(raw, "", TOP_KEYS, "scene")
    nm = raw.get("name", name)
    if not isinstance(nm, str) or not nm.strip():
        raise SceneError(f"name = {nm!r}: must be a non-empty string")
    if not NAME_RE.fullmatch(nm) or ".." in nm:
        raise SceneError(f"name = {nm[:120]!r}: must be a plain name (it names the default run folder "
                         f"runs/NAME): 1 to 100 letters, digits, '_', '-', '.' or '+', starting with a "
                         f"letter or digit, no '..'")
    region = None
    if isinstance(raw.get("nearfield"), dict):
        from .prepass import is_auto, resolve_auto  # the pre-pass builds and runs a far field
        if is_auto(raw):
            raw, region = resolve_auto(raw)
    desc = raw.get("description", "")
    if not isinstance(desc, str):
        raise SceneError(f"description = {desc!r}: must be a string")
    duration = _number(raw, "duration", "", required=True, positive=True)
    gravity = _number(raw, "gravity", "", default=9.81, positive=True)
    if "farfield" not in raw and "nearfield" not in raw:
        raise SceneError("scene: needs a [farfield] table, a [nearfield] table, or both")
    far = _farfield(raw["farfield"]) if "farfield" in raw else None
    near = raw.get("nearfield")
    if near is not None:
        _table(near, "nearfield.", set(near) if isinstance(near, dict) else (), "nearfield")
        _extent(near, "x", "nearfield.")
        near_settings = validate_nearfield(near)
        if far is None:
            for side in ("left", "right"):
                if near[side].get("type") == "farfield":
                    raise SceneError(f"nearfield.{side}.type = 'farfield': the scene has no "
                                     f"[farfield] to couple to; add one, or use wall, open, "
                                     f"discharge, level or wave")
    extents = [e for e in (far.x if far else None,
                           tuple(near["x"]) if near else None) if e is not None]
    extent = (min(e[0] for e in extents), max(e[1] for e in extents))
    bed = _bed(raw.get("bed"), extent[0])
    initial = _initial(raw.get("initial"), extent)
    output = _output(raw.get("output"), duration, extent)
    if far is not None:
        _check_boundary_data(far, bed, initial, near, gravity)
        _check_some_water(far, bed, initial, near)
    if far is not None and near is not None:
        _check_coupling(far, near)
    scene = Scene(name=nm, description=desc, duration=duration, gravity=gravity, bed=bed,
                  initial=initial, farfield=far, nearfield=near, output=output,
                  reference=_reference(raw.get("reference")), source=source, raw=raw,
                  near=near_settings if near is not None else None, region=region)
    if scene.reference is not None:
        from .validation import reference_problem  # here: its references import scipy
        problem = reference_problem(scene)
        if problem:
            raise SceneError(problem)
    return scene


def _check_some_water(far, bed, initial, near):
    """Refuse a far field with no water at t = 0 that no side fills: nothing would ever move."""
    feeds = {"discharge", "level", "wave", "nearfield"}
    if far.left.type in feeds or far.right.type in feeds or initial.solitary is not None:
        return
    xs = far.x[0] + (np.arange(far.cells) + 0.5) * far.dx
    zb = bed(xs)
    wet = np.array([initial.level_at(x) for x in xs]) - zb > far.dry_depth
    if not wet.any():
        key = "initial.dam" if initial.dam is not None else "initial.level"
        raise SceneError(f"{key}: the far field is dry everywhere at t = 0 (bed {zb.min():.4g} to "
                         f"{zb.max():.4g} m) and no side brings water in (discharge, level or wave); "
                         f"nothing would move: raise the level or give an inflow side")


def _check_boundary_data(far, bed, initial, near=None, gravity=9.81):
    for side, spec in (("left", far.left), ("right", far.right)):
        xb = far.x[0] if side == "left" else far.x[1]
        zb = float(bed(xb))
        path = f"farfield.{side}."
        level = spec.wave.get("level") if spec.type == "wave" else spec.level
        if level is not None and level <= zb:
            raise SceneError(f"{path}level = {level:g}: at or below the bed ({zb:g} m) at "
                             f"x = {xb:g}; a {spec.type} side's level must leave water at the "
                             f"boundary")
        if spec.type == "wave":
            h0 = (initial.level_at(xb) if level is None else level) - zb
            if h0 <= 0:
                raise SceneError(f"{path}wave: the boundary at x = {xb:g} is dry at t = 0 "
                                 f"(bed {zb:g} m, level {initial.level_at(xb)}); a wave needs water")
            if spec.wave["amplitude"] > 2.0 * h0:
                raise SceneError(f"{path}wave.amplitude = {spec.wave['amplitude']:g}: more than twice "
                                 f"the still depth {h0:g} m at the boundary")
            if spec.wave["kind"] in ("sine", "cnoidal"):
                # the wavelength is at most T sqrt(g h) (the phase speed never exceeds sqrt(g h)):
                # under 4 cells the grid cannot carry the forcing at all
                lam_max = spec.wave["period"] * math.sqrt(gravity * h0)
                if lam_max < 4.0 * far.dx:
                    raise SceneError(f"{path}wave.period = {spec.wave['period']:g}: its wavelength is at "
                                     f"most {lam_max:.3g} m, under 4 cells of {far.dx:g} m; the grid "
                                     f"cannot carry it (period >= {4.0 * far.dx / math.sqrt(gravity * h0):.3g} s "
                                     f"or a finer farfield.dx)")
            if spec.wave["kind"] == "cnoidal":
                from waves1d.terms import cnoidal_series
                try:
                    cnoidal_series(2.0 * spec.wave["amplitude"], spec.wave["period"], h0, gravity)
                except ValueError as e:
                    raise SceneError(f"{path}wave: {e}; use kind = \"sine\" or a longer "
                                     f"period") from None
        if spec.type == "nearfield" and near is None:
            raise SceneError(f"{path}type = 'nearfield': the scene has no [nearfield] to couple "
                             f"to; add one, or use wall, open, discharge, level or wave")


def _check_coupling(far, near):
    """A far field and a near field meet at one x, with that side of each typed for the other."""
    fx, nx = far.x, tuple(near["x"])
    tol = 1e-9 * max(abs(fx[1] - fx[0]), abs(nx[1] - nx[0]))
    if fx[0] < nx[1] - tol and nx[0] < fx[1] - tol:
        raise SceneError(f"farfield.x = {list(fx)} and nearfield.x = {list(nx)}: the regions "
                         f"overlap; they must meet at one x (farfield.x[1] == nearfield.x[0], or "
                         f"the mirror image)")
    if abs(fx[1] - nx[0]) <= tol:
        far_side, near_side = "right", "left"
    elif abs(nx[1] - fx[0]) <= tol:
        far_side, near_side = "left", "right"
    else:
        raise SceneError(f"farfield.x = {list(fx)} and nearfield.x = {list(nx)}: the regions are "
                         f"disjoint; they must meet at one x (farfield.x[1] == nearfield.x[0], "
                         f"or the mirror image)")
    if getattr(far, far_side).type != "nearfield":
        raise SceneError(f"farfield.{far_side}.type = {getattr(far, far_side).type!r}: the side "
                         f"that meets the near field must be of type 'nearfield'")
    other = "left" if far_side == "right" else "right"
    if getattr(far, other).type == "nearfield":
        raise SceneError(f"farfield.{other}.type = 'nearfield': only the side at the interface "
                         f"x = {fx[1] if far_side == 'right' else fx[0]:g} is coupled")
    side = near.get(near_side)
    kind = side.get("type") if isinstance(side, dict) else None
    if kind != "farfield":
        raise SceneError(f"nearfield.{near_side}.type = {kind!r}: the side that meets the far "
                         f"field must be of type 'farfield'")
    near_other = near.get("right" if near_side == "left" else "left")
    if isinstance(near_other, dict) and near_other.get("type") == "farfield":
        raise SceneError(f"nearfield.{'right' if near_side == 'left' else 'left'}.type = "
                         f"'farfield': only the side at the interface x = {nx[0] if near_side == 'left' else nx[1]:g} is coupled")
    return far_side, near_side


def resolve(scene):
    """Path of a scene given as a file path or as the name of a shipped scene."""
    p = Path(scene)
    if p.suffix == ".toml" and p.exists():
        return p
    if p.exists() and p.is_file():
        return p
    shipped = SCENES_DIR / (p.stem + ".toml")
    if p.parent == Path(".") and shipped.exists():
        return shipped
    names = ", ".join(shipped_scenes())
    raise SceneError(f"scene {scene!r}: no such file, and not a shipped scene (shipped: {names})")


def shipped_scenes():
    return sorted(p.stem for p in SCENES_DIR.glob("*.toml"))


def parse_override(text):
    """``KEY=VALUE`` with a dotted key and a TOML value (``farfield.cells=400``)."""
    if "=" not in text:
        raise SceneError(f"--set {text!r}: expected KEY=VALUE, e.g. farfield.cells=400")
    key, value = text.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise SceneError(f"--set {text!r}: KEY must be a dotted key such as farfield.cells")
    try:
        parsed = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value.strip()  # a bare word is a string
    return key, parsed


UNSET = object()  # an override value that removes the key (``--unset KEY``)


def _move_interface(raw, value):
    """``--set interface=X``: move the x where a coupled scene's two regions meet (both ends)."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        raise SceneError(f"--set interface={value!r}: must be a number (m)")
    far = raw.get("farfield") if isinstance(raw.get("farfield"), dict) else None
    near = raw.get("nearfield") if isinstance(raw.get("nearfield"), dict) else None
    fx = far.get("x") if far else None
    nx = near.get("x") if near else None
    ok = (isinstance(fx, list) and isinstance(nx, list) and len(fx) == 2 and len(nx) == 2)
    # (seaward region, its name, landward region, its name): far then near, or the mirror
    if ok and fx[1] == nx[0]:
        lo, lo_name, hi, hi_name = far, "far field", near, "near field"
    elif ok and fx[0] == nx[1]:
        lo, lo_name, hi, hi_name = near, "near field", far, "far field"
    else:
        raise SceneError("--set interface: only for a coupled scene whose farfield.x and "
                         "nearfield.x meet at one x")
    x0, x1 = lo["x"][0], hi["x"][1]
    if not x0 < value < x1:
        raise SceneError(f"--set interface={value:g}: must lie inside ({x0:g}, {x1:g}), "
                         f"between the {lo_name}'s start and the {hi_name}'s end")
    lo["x"] = [x0, float(value)]
    hi["x"] = [float(value), x1]


def apply_overrides(raw, overrides):
    """Apply (dotted key, value or UNSET) pairs to a copy of a raw scene dict.

    Besides the scene's own keys, ``interface`` moves the meeting x of a coupled
    scene (the far field's end and the near field's start, or the mirror).
    """
    raw = copy.deepcopy(raw)
    for key, value in overrides:
        if key == "interface" and value is not UNSET:
            _move_interface(raw, value)
            continue
        parts = key.split(".")
        if value is UNSET:
            d = raw
            for p in parts[:-1]:
                d = d.get(p, {}) if isinstance(d, dict) else {}
            if not isinstance(d, dict) or parts[-1] not in d:
                raise SceneError(f"--unset {key}: the scene has no such key")
            del d[parts[-1]]
            continue
        d = raw
        for p in parts[:-1]:
            if p not in d:
                d[p] = {}
            if not isinstance(d[p], dict):
                raise SceneError(f"--set {key}: {p} is not a table")
            d = d[p]
        if parts[-1] in ("cells", "dx") and parts[0] == "farfield":
            d.pop("cells", None)
            d.pop("dx", None)
        d[parts[-1]] = value
    return raw


def load_scene(scene, overrides=()):
    """Read and validate a scene file (or a shipped scene's name); ``overrides`` are (key, value) pairs."""
    path = resolve(scene)
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{path}: not valid TOML: {e}") from None
    except UnicodeDecodeError:
        raise SceneError(f"{path}: not a text file") from None
    raw = apply_overrides(raw, overrides)
    return validate(raw, name=path.stem, source=str(path))
