"""Fuzzed corpus of malformed scenes (issue 7, item 4 "Bad input").

Hypothesis starts from the valid scenes shipped in ``cases/scenes/`` that have
a ``[farfield]`` table and breaks them 1 to 3 times: deletes keys (required
ones half of the time), adds unknown keys (typos, keys of other tables, any
text) to any table, puts a wrong type in any value (string, bool, list, table,
date, huge / NaN / inf / subnormal float, negative, zero), sets any key of the
contract to any value, inverts, collapses or overflows extents (and the bed
points), gives zero, negative, too few, too many or fractional cells and a dx
that does not divide, moves the dam, the gauges, the solitary crest, a bump
and a wave crest outside the domain, and makes the initial and boundary data
impossible (a level at or below the bed, a dry or half-dry domain, a dam with
missing levels, an amplitude above twice the depth, a wave table without or
with a wrong ``kind``, a coupling type where the other model is absent).

Each scene is written as TOML by the small writer below (checked by reading
it back), loaded with ``cases.scene.load_scene``, built with
``cases.build.build`` and described the way ``wavecouple check`` does
(describe, first step, effects report). The only acceptable outcomes are

- success (and then the first step is > 0 and a far field is finite), or
- a one-line ``SceneError`` whose message starts with a dotted key of the
  contract (../shared/CASE_FORMAT.md plus the keys the project documents) and
  says what is allowed (for an unknown key: the table it is in).

Anything else (KeyError, TypeError, a ValueError that is not a SceneError,
ZeroDivisionError, OverflowError, numba errors...) fails the test: for the
user it is a traceback. A sample also goes through ``python -m cases check
FILE``: exit status 2 exactly where the in-process outcome is a SceneError,
else 0, never a traceback.

``[nearfield]`` mutations (the shipped SPH scenes, and far-field scenes cut in
two with an SPH region beyond x_c; with all the mutations above plus coupled
regions overlapping, disjoint, swapped or mistyped at the join, a model
deleted, any near-field key set to any value) run only once ``[nearfield]`` is
validated by ``cases.scene.validate`` (``cases/nearfield.py`` wired in);
otherwise those tests are skipped.

A valid scene too large to allocate quickly here (over 2,000,000 cells or
about 100,000 particles) is validated but not built.

Default run: 1,000 far-field scenes and 300 near-field ones in-process, 20 + 5
through the CLI, about 40 s on 2 cores. ``-m slow``: 10,000 + 3,000.
"""
import concurrent.futures
import copy
import datetime
import math
import os
import re
import subprocess
import sys
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, event, given, settings
from hypothesis import strategies as st

from cases.build import build
from cases.effects import report
from cases.scene import SCENES_DIR, SceneError, load_scene, validate

# ---------------------------------------------------------------------------
# the keys of the contract (CASE_FORMAT.md) and the ones the project documents
# ---------------------------------------------------------------------------

BOUNDARY_KEYS = ["type", "q", "level", "wave", "wave.kind", "wave.amplitude", "wave.crest",
                 "wave.period"]
NEARFIELD_KEYS = ["x", "dx", "top", "density", "viscosity", "viscosity.model",
                  "viscosity.alpha", "viscosity.beta", "viscosity.nu", "viscosity.length", "viscosity.rate",
                  "viscosity.alpha_broken", "viscosity.onset", "viscosity.memory",
                  "density_diffusion",
                  "density_diffusion.model", "density_diffusion.delta", "smoothing_ratio",
                  "kernel_gradient_correction", "kernel_gradient_correction.det_min",
                  "sound_speed", "cfl", "layers", "buffer_layers", "slip", "column_spacing", "settle",
                  "friction", "friction.model", "friction.n", "backend"]
CONTRACT_KEYS = (
    ["name", "description", "duration", "gravity",
     "bed", "bed.points", "bed.bumps", "bed.bumps.center", "bed.bumps.half_width",
     "bed.bumps.height",
     "initial", "initial.level", "initial.velocity", "initial.dam", "initial.dam.x",
     "initial.dam.left_level", "initial.dam.right_level", "initial.solitary",
     "initial.solitary.amplitude", "initial.solitary.crest",
     "farfield", "farfield.x", "farfield.cells", "farfield.dx", "farfield.cfl",
     "farfield.limiter", "farfield.flux", "farfield.order", "farfield.dry_depth",
     "farfield.dispersion", "farfield.dispersion.model", "farfield.dispersion.alpha",
     "farfield.dispersion.solver", "farfield.dispersion.taper", "farfield.friction", "farfield.friction.model",
     "farfield.friction.n", "farfield.breaking", "farfield.breaking.eta_over_h",
     "farfield.breaking.slope",
     "nearfield",
     "output", "output.every", "output.gauges", "output.gauge_every", "output.wet_depth",
     "reference", "reference.analytic", "reference.data", "reference.norm"]
    + [f"{m}.{s}" for m in ("farfield", "nearfield") for s in ("left", "right")]
    + [f"{m}.{s}.{k}" for m in ("farfield", "nearfield") for s in ("left", "right")
       for k in BOUNDARY_KEYS]
    # what an open side of the near field adds (cases/nearfield.py)
    + [f"nearfield.{s}.{k}" for s in ("left", "right") for k in ("method", "filter_time", "mass_time",
                                                                  "profile", "measure", "datum",
                                                                  "measure_distance", "surface_offset")]
    + [f"nearfield.{k}" for k in NEARFIELD_KEYS]
    # what a far-field wave side adds (the mean-flux control, the start-up ramp, its still level)
    + [f"farfield.{s}.{k}" for s in ("left", "right") for k in ("zero_mean_flux", "ramp", "level")]
    + [f"nearfield.{s}.ramp" for s in ("left", "right")]
    + [f"farfield.{s}.ramp" for s in ("left", "right")]
    + ["output.time_origin"]
)
KNOWN = set(CONTRACT_KEYS)
KEY_NAMES = sorted({k.split(".")[-1] for k in CONTRACT_KEYS})
# leaf keys a mutation may add or overwrite (the list-valued bumps through bed.bumps[0])
# (the top-level `nearfield` key itself, with any value, is the scene's own business)
FAR_SETTABLE = [k for k in CONTRACT_KEYS if not k.startswith("nearfield")] + ["nearfield"]
NEAR_SETTABLE = [k for k in CONTRACT_KEYS if k.startswith("nearfield")]

_INDEX = re.compile(r"\[\d+\]")
_UNKNOWN = re.compile(r"unknown key; allowed in \[([^\]]*)\]")


def names_key(message):
    """True if the message starts with a dotted key of the contract and says something about it.

    ``farfield.left.q = -1: ...``, ``bed.points[2]: ...``, ``initial: required ...`` or, for
    an unknown key, ``farfield.left.bogus: unknown key; allowed in [farfield.left]: ...``
    (the unknown key itself is whatever the user wrote, its table must be a key of the
    contract). ``scene: ...`` (the file as a whole) must name a top-level table.
    """
    m = _INDEX.sub("", message)
    unknown = _UNKNOWN.search(m)
    if unknown:
        label = unknown.group(1)
        if label == "scene":
            return True
        return label in KNOWN and m.startswith(label + ".")
    if ": unknown key" in m:  # TABLE.KEY: unknown key; ... (KEY is whatever the user wrote)
        return any(m.startswith(k + ".") for k in KNOWN)
    for key in sorted(KNOWN, key=len, reverse=True):
        if m.startswith(key) and m[len(key):len(key) + 1] in (":", " ", "="):
            rest = m[len(key):].lstrip(" =:")
            return len(rest) >= 5
    if m.startswith("scene:"):
        return any(f"[{k}]" in m or f"`{k}`" in m for k in KNOWN if "." not in k)
    return False


def test_names_key_oracle():
    assert names_key("farfield.left.q = -1.0: must be a number")
    assert names_key("bed.points[2] = [1]: must be [x, z], two finite numbers")
    assert names_key("bed.bumps[0].half_width = 0.0: must be > 0")
    assert names_key("farfield.left.zz: unknown key; allowed in [farfield.left]: type")
    assert names_key("a b: unknown key; allowed in [scene]: bed, duration")
    assert names_key("scene: needs a [farfield] table, a [nearfield] table, or both")
    assert names_key("nearfield.left.alpha: unknown key; a wall has only `type`")
    assert not names_key("bogus.left.alpha: unknown key; a wall has only `type`")
    assert not names_key("farfield.left.zz: unknown key; allowed in [bogus]: type")
    assert not names_key("boundary type 'x': not available")
    assert not names_key("cells = 3: need at least 4")
    assert not names_key("farfield.x:")


# ---------------------------------------------------------------------------
# a tiny TOML writer (basic strings, inline tables; no dependency)
# ---------------------------------------------------------------------------

_BARE = re.compile(r"[A-Za-z0-9_-]+")


def _toml_str(s):
    out = ['"']
    for ch in s:
        o = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif 0x20 <= o < 0x7F:
            out.append(ch)
        elif o <= 0xFFFF:
            out.append(f"\\u{o:04X}")
        else:
            out.append(f"\\U{o:08X}")
    out.append('"')
    return "".join(out)


def _toml_key(k):
    return k if _BARE.fullmatch(k) else _toml_str(k)


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, (datetime.datetime, datetime.date, datetime.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(a) for a in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(a)}" for k, a in v.items()) + "}"
    raise TypeError(f"no TOML for {v!r}")


def dumps(raw):
    """TOML text of a dict: top-level values, then one [table] per top-level table."""
    lines = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in raw.items()
             if not isinstance(v, dict)]
    for k, v in raw.items():
        if isinstance(v, dict):
            lines += ["", f"[{_toml_key(k)}]"]
            lines += [f"{_toml_key(a)} = {_toml_value(b)}" for a, b in v.items()]
    return "\n".join(lines) + "\n"


def _nan_free(v):
    """For comparing a round trip: NaN is not equal to itself."""
    if isinstance(v, float) and math.isnan(v):
        return "<nan>"
    if isinstance(v, list):
        return [_nan_free(a) for a in v]
    if isinstance(v, dict):
        return {k: _nan_free(a) for k, a in v.items()}
    return v


# ---------------------------------------------------------------------------
# the valid scenes the corpus starts from
# ---------------------------------------------------------------------------

BASES = {p.stem: tomllib.loads(p.read_text()) for p in sorted(SCENES_DIR.glob("*.toml"))}
FAR_BASES = sorted(n for n, r in BASES.items() if "farfield" in r)


def _info(raw):
    """Extent, bed at the ends, still level: what the semantic mutations aim at."""
    try:
        scene = validate(copy.deepcopy(raw))
        bed, level = scene.bed, scene.initial.level
    except SceneError:  # a coupled base while the coupler is not available
        scene, level = None, raw.get("initial", {}).get("level", 0.0)
        bed = lambda x: np.zeros_like(x)  # noqa: E731
    xs = [raw[m]["x"] for m in ("farfield", "nearfield") if m in raw]
    e = (min(a for a, _ in xs), max(b for _, b in xs))
    xs = np.linspace(e[0], e[1], 401)
    zb = bed(xs)
    return {"extent": e, "zb": (float(zb[0]), float(zb[-1])),
            "zb_min": float(zb.min()), "zb_max": float(zb.max()), "level": level,
            "depth": (level - float(zb[0]), level - float(zb[-1]))}


INFO = {n: _info(BASES[n]) for n in BASES}


def _nearfield_wired():
    """True once cases.scene.validate checks the keys of [nearfield] (cases/nearfield.py)."""
    probe = {"duration": 1.0, "initial": {"level": 0.5},
             "nearfield": {"x": [0.0, 1.0], "dx": 0.1, "left": {"type": "wall"},
                           "right": {"type": "wall"}, "fuzz_probe_key": 1}}
    try:
        validate(probe)
    except SceneError as e:
        return "fuzz_probe_key" in str(e)
    return False


NEARFIELD_WIRED = _nearfield_wired()


def _coupled_bases():
    """Far-field scenes cut in two: the far field up to x_c, an SPH near field beyond."""
    out = {}
    for name in ("dam_break_stoker", "lake_at_rest_island", "solitary_sgn"):
        raw = copy.deepcopy(BASES[name])
        x0, x1 = raw["farfield"]["x"]
        xc = x0 + 0.75 * (x1 - x0)
        far = raw["farfield"]
        far["x"] = [x0, xc]
        far.pop("dx", None)
        far["cells"] = 200
        far["right"] = {"type": "nearfield"}
        raw["nearfield"] = {"x": [xc, x1], "dx": (x1 - xc) / 100, "left": {"type": "farfield"},
                            "right": {"type": "wall"}}
        raw.get("output", {}).pop("gauges", None)
        out[f"{name}+nearfield"] = raw
    return out


# ---------------------------------------------------------------------------
# values
# ---------------------------------------------------------------------------

SPECIAL_NUMBERS = st.sampled_from([
    0, 0.0, -0.0, -1, -1.0, -1e-9, 1e-300, 5e-324, 3, 4, 0.5, 1e20, 1e200, 1e308, -1e308,
    sys.float_info.max, -sys.float_info.max, math.nan, math.inf, -math.inf,
    2 ** 63 - 1, -2 ** 63, 50_000_001])
DATES = st.sampled_from([datetime.date(2024, 1, 1), datetime.datetime(2024, 1, 1, 12, 30),
                         datetime.time(12, 30, 0)])
STRINGS = st.one_of(st.text(max_size=8),
                    st.sampled_from(["", " ", "wall", "open", "1.0", "nan", "inf", "sgn",
                                     "manning", "solitary", "sine", "hll", "mc", "L1", "stoker",
                                     "farfield", "nearfield", "discharge", "level", "wave"]))
SMALL_FLOATS = st.floats(-50, 50, allow_nan=False)
WRONG = st.one_of(
    STRINGS, st.booleans(), SPECIAL_NUMBERS, DATES,
    st.builds(list), st.builds(lambda: [[]]), st.builds(dict),  # fresh: mutations may fill them
    st.lists(st.one_of(SMALL_FLOATS, st.integers(-5, 5), st.text(max_size=3), st.booleans()),
             max_size=4),
    st.lists(st.lists(SMALL_FLOATS, max_size=3), max_size=3),
    st.dictionaries(st.sampled_from(["type", "x", "kind", "amplitude", "a"]),
                    st.one_of(st.integers(-3, 3), st.just("wall")), max_size=2),
)
PLAUSIBLE = st.one_of(SMALL_FLOATS, st.integers(-10, 1000))
ANY_VALUE = st.one_of(PLAUSIBLE, WRONG)
NEW_KEYS = st.one_of(st.sampled_from(KEY_NAMES + ["bogus", "Type", "cell", "levle", "x_end",
                                                  "farfeld", "near_field", "amplitud"]),
                     st.text(min_size=1, max_size=8))


# ---------------------------------------------------------------------------
# paths into the raw scene
# ---------------------------------------------------------------------------

def _items(obj):
    if isinstance(obj, dict):
        return obj.items()
    return enumerate(obj) if isinstance(obj, list) else ()


def leaf_paths(obj, prefix=()):
    """Every value below obj: dict entries and list items, as tuples of keys and indices."""
    items = _items(obj)
    for k, v in items:
        yield prefix + (k,)
        yield from leaf_paths(v, prefix + (k,))


def table_paths(obj, prefix=()):
    if isinstance(obj, dict):
        yield prefix
    items = _items(obj)
    for k, v in items:
        yield from table_paths(v, prefix + (k,))


def get(obj, path):
    for p in path:
        obj = obj[p]
    return obj


def fmt(path):
    return "".join(f"[{p}]" if isinstance(p, int) else (f".{p}" if i else p)
                   for i, p in enumerate(path)) or "<scene>"


def table_at(raw, dotted, create=True):
    """The table at a dotted path, created if missing; None where a non-table is in the way."""
    d = raw
    for p in dotted.split("."):
        if p == "bumps" and d is raw.get("bed"):
            if not isinstance(d.get("bumps"), list) or not d["bumps"]:
                if not create:
                    return None
                d["bumps"] = [{"center": 0.0, "half_width": 1.0, "height": 0.1}]
            d = d["bumps"][0]
            if not isinstance(d, dict):
                return None
            continue
        if p not in d:
            if not create:
                return None
            d[p] = {}
        d = d[p]
        if not isinstance(d, dict):
            return None
    return d


def set_key(raw, dotted, value):
    parent, _, key = dotted.rpartition(".")
    d = table_at(raw, parent) if parent else raw
    if d is not None:
        d[key] = value
        return True
    return False


# ---------------------------------------------------------------------------
# mutations: each takes (draw, raw, info) and returns a label (or None: not applicable)
# ---------------------------------------------------------------------------

REQUIRED_NAMES = {"duration", "initial", "level", "x", "cells", "dx", "left", "right", "type",
                  "kind", "amplitude", "crest", "period", "q", "left_level", "right_level",
                  "center", "half_width", "height", "points", "farfield", "n"}


def m_delete(draw, raw, info):
    paths = list(leaf_paths(raw))
    required = [p for p in paths if p[-1] in REQUIRED_NAMES]
    pool = required if required and draw(st.booleans()) else paths
    if not pool:
        return None
    path = draw(st.sampled_from(pool))
    parent = get(raw, path[:-1])
    del parent[path[-1]]
    return f"delete {fmt(path)}"


def m_unknown_key(draw, raw, info):
    tables = list(table_paths(raw))
    path = draw(st.sampled_from(tables))
    key = draw(NEW_KEYS)
    get(raw, path)[key] = draw(ANY_VALUE)
    return f"add {fmt(path + (key,))}"


def m_wrong_type(draw, raw, info):
    paths = list(leaf_paths(raw))
    if not paths:
        return None
    path = draw(st.sampled_from(paths))
    get(raw, path[:-1])[path[-1]] = draw(WRONG)
    return f"wrong type at {fmt(path)}"


def m_bad_number(draw, raw, info):
    paths = [p for p in leaf_paths(raw)
             if isinstance(get(raw, p), (int, float)) and not isinstance(get(raw, p), bool)]
    if not paths:
        return None
    path = draw(st.sampled_from(paths))
    v = get(raw, path)
    new = draw(st.one_of(st.just(-v), st.just(0), st.just(0.0), st.just(v * 1e6), st.just(v * 1e-6),
                         st.just(v + 1e-9), SPECIAL_NUMBERS, st.floats(), st.integers()))
    if isinstance(new, int) and not -2 ** 63 <= new < 2 ** 63:
        new = float(new)
    get(raw, path[:-1])[path[-1]] = new
    return f"number at {fmt(path)}"


def m_extent(draw, raw, info):
    """Inverted, empty, degenerate or overflowing extents; a bed going backwards."""
    x0, x1 = info["extent"]
    target = draw(st.sampled_from(["farfield.x", "bed.points", "bed.bumps"]
                                  + (["nearfield.x"] if NEARFIELD_WIRED else [])))
    if target == "bed.points":
        bed = table_at(raw, "bed")
        if bed is None:
            return None
        pts = bed.get("points", [[x0, 0.0]])
        pts = pts if isinstance(pts, list) else [[x0, 0.0]]
        bed["points"] = draw(st.sampled_from([
            list(reversed(pts)), pts + pts[-1:], [], [[x0]], [[x0, 0.0, 1.0]],
            [[x1, 0.0], [x0, 1.0]], [[x0, 0.0], [x0, 1.0]], [[x0, -1e308], [x1, 1e308]],
            [[-1e308, 0.0], [1e308, 1.0]], [[x0, math.nan]], [x0, 0.0]]))
        return f"bed.points = {bed['points']!r}"
    if target == "bed.bumps":
        bump = table_at(raw, "bed.bumps")
        if bump is None:
            return None
        key = draw(st.sampled_from(["half_width", "height", "center"]))
        bump[key] = draw(st.one_of(st.sampled_from([0.0, -1.0, 1e308, -1e308, 1e-300]),
                                   SPECIAL_NUMBERS))
        return f"bed.bumps[0].{key} = {bump[key]!r}"
    model = target.split(".")[0]
    t = table_at(raw, model, create=False)
    if t is None:
        return None
    a, b = x0, x1
    nx = t.get("x")
    if (model == "nearfield" and isinstance(nx, list) and len(nx) == 2
            and all(isinstance(v, float) and math.isfinite(v) for v in nx)):
        a, b = nx
    t["x"] = draw(st.sampled_from([
        [b, a], [a, a], [a], [a, b, b + 1], [], [a, str(b)], [a, math.inf], [math.nan, b],
        [-1e308, 1e308], [-sys.float_info.max, sys.float_info.max], [a, a + 1e-12],
        [a, a + 1e-300], [True, b], [[a], [b]]]))
    return f"{target} = {t['x']!r}"


def _outside(x0, x1):
    return st.one_of(
        st.floats(max_value=x0, exclude_max=True), st.floats(min_value=x1, exclude_min=True),
        st.sampled_from([x0, x1, x0 - 1e-9, x1 + 1e-9, x0 - 1.0, x1 + 1.0, -1e308, 1e308,
                         math.inf, -math.inf, math.nan]))


def m_outside(draw, raw, info):
    """The dam, a gauge, the solitary crest (or a bump, a wave crest) outside the domain."""
    x0, x1 = info["extent"]
    target = draw(st.sampled_from(["dam", "solitary", "gauge", "bump", "wave"]))
    value = draw(_outside(x0, x1))
    level = info["level"] if info["level"] is not None else 0.0
    if target == "dam":
        ini = table_at(raw, "initial")
        if ini is None:
            return None
        dam = ini.get("dam")
        if not isinstance(dam, dict):
            dam = ini["dam"] = {"left_level": level + 0.1, "right_level": level}
        dam["x"] = value
    elif target == "solitary":
        ini = table_at(raw, "initial")
        if ini is None:
            return None
        sol = ini.get("solitary")
        if not isinstance(sol, dict):
            sol = ini["solitary"] = {"amplitude": 0.01}
        sol["crest"] = value
    elif target == "gauge":
        out = table_at(raw, "output")
        if out is None:
            return None
        g = out.get("gauges")
        g = list(g) if isinstance(g, list) else []
        if g and draw(st.booleans()):
            g[draw(st.integers(0, len(g) - 1))] = value
        else:
            g.append(value)
        out["gauges"] = g
    elif target == "bump":
        bump = table_at(raw, "bed.bumps")
        if bump is None:
            return None
        bump["center"] = value
    else:
        side = draw(st.sampled_from(["left", "right"]))
        b = table_at(raw, f"farfield.{side}")
        if b is None:
            return None
        b.clear()
        b.update(type="wave", wave={"kind": "solitary", "amplitude": 0.01, "crest": value})
    return f"{target} at {value!r}"


def m_boundary(draw, raw, info):
    """Impossible boundary data on one side of the far field."""
    side = draw(st.sampled_from(["left", "right"]))
    i = 0 if side == "left" else 1
    zb = info["zb"][i]
    x_b = info["extent"][i]
    depth = info["depth"][i] if info["level"] is not None else 1.0
    depth = depth if depth > 0 else 1.0
    below = draw(st.one_of(st.just(0.0), st.floats(0, 10), st.just(1e308)))
    amp = 2.0 * depth * draw(st.sampled_from([1.0 + 1e-9, 1.5, 10.0, 1e300]))
    crest = x_b - (10.0 if side == "left" else -10.0)
    new = draw(st.sampled_from([
        {"type": "level", "level": zb - below},
        {"type": "level"},
        {"type": "discharge", "q": 0.1, "level": zb - below},
        {"type": "discharge"},
        {"type": "discharge", "q": math.nan},
        {"type": "wave", "wave": {"kind": "solitary", "amplitude": amp, "crest": crest}},
        {"type": "wave", "wave": {"kind": "sine", "amplitude": amp, "period": 2.0}},
        {"type": "wave", "wave": {"kind": "sine", "amplitude": 0.01, "period": 0.0}},
        {"type": "wave", "wave": {"kind": "sine", "amplitude": 0.01, "period": 1e-300}},
        {"type": "wave", "wave": {"kind": "sine", "amplitude": 0.01, "period": 1e308}},
        {"type": "wave", "wave": {"kind": "solitary", "amplitude": 1e-300, "crest": crest}},
        {"type": "wave", "wave": {"amplitude": 0.01, "crest": crest}},
        {"type": "wave", "wave": {"kind": "cnoidal", "amplitude": 0.01, "period": 2.0}},
        {"type": "wave", "wave": {"kind": "cnoidal", "amplitude": amp, "period": 0.3}},
        {"type": "wave", "wave": {"kind": "cnoidal", "amplitude": 0.01, "period": 1e308}},
        {"type": "wave", "wave": {"kind": "cnoidal", "amplitude": 1e-300, "period": 5.0}},
        {"type": "wave", "wave": {"kind": "stokes", "amplitude": 0.01, "period": 2.0}},
        {"type": "wave", "wave": {"kind": "solitary", "amplitude": 0.01, "period": 2.0}},
        {"type": "wave", "wave": {"kind": "sine", "amplitude": 0.01, "crest": 0.0}},
        {"type": "wave", "wave": {"kind": "sine"}},
        {"type": "wave", "wave": "solitary"},
        {"type": "wave"},
        {"type": "wave", "amplitude": 0.01},
        {"type": "nearfield"},
        {"type": "farfield"},
        {"type": "walls"},
        {"type": "wall", "q": 1.0},
        {"type": "open", "level": 0.0},
        {"type": ["wall"]},
        {},
        {"q": 1.0},
    ]))
    far = table_at(raw, "farfield", create=False)
    if far is None:
        return None
    far[side] = copy.deepcopy(new)
    return f"farfield.{side} = {new!r}"


def m_initial(draw, raw, info):
    """A dry or negative-depth domain, a dam with levels below the bed, an impossible wave."""
    ini = table_at(raw, "initial")
    if ini is None:
        return None
    lo, hi = info["zb_min"], info["zb_max"]
    x0, x1 = info["extent"]
    level = info["level"] if info["level"] is not None else hi
    depth = max(level - lo, 1e-3)
    kind = draw(st.sampled_from(["dry", "dam", "half-dry dam", "solitary", "velocity", "level"]))
    if kind == "dry":
        ini["level"] = lo - draw(st.sampled_from([0.0, 1e-9, 1.0, 1e308]))
        ini.pop("dam", None)
    elif kind == "dam":
        below = lo - draw(st.sampled_from([0.0, 1.0]))
        ini["dam"] = draw(st.sampled_from([
            {"x": 0.5 * (x0 + x1), "left_level": below, "right_level": below},
            {"x": 0.5 * (x0 + x1), "left_level": 1e308, "right_level": -1e308},
            {"x": 0.5 * (x0 + x1), "left_level": level},
            {"x": 0.5 * (x0 + x1)},
            {"left_level": level, "right_level": level},
            {"x": x0 + 1e-12 * (x1 - x0), "left_level": level + 1.0, "right_level": level},
        ]))
        if draw(st.booleans()):
            ini.pop("level", None)
    elif kind == "half-dry dam":
        # one side of the dam wet, the other at or below the bed; the still level, the
        # solitary crest and the wave boundaries on either side
        xd = draw(st.sampled_from([x0 + 0.3 * (x1 - x0), x0 + 0.7 * (x1 - x0)]))
        dry, wet = lo - draw(st.sampled_from([0.0, 0.5])), hi + draw(st.sampled_from([0.01, 1.0]))
        left, right = (dry, wet) if draw(st.booleans()) else (wet, dry)
        ini["dam"] = {"x": xd, "left_level": left, "right_level": right}
        choice = draw(st.sampled_from(["keep", "drop", "dry", "wet"]))
        if choice == "drop":
            ini.pop("level", None)
        elif choice != "keep":
            ini["level"] = dry if choice == "dry" else wet
        if draw(st.booleans()):
            crest = draw(st.sampled_from([x0 + 0.1 * (x1 - x0), x0 + 0.9 * (x1 - x0)]))
            ini["solitary"] = {"amplitude": draw(st.sampled_from([0.01, 0.1, 1.0])),
                               "crest": crest}
    elif kind == "solitary":
        crest = draw(st.sampled_from([0.5 * (x0 + x1), x0, x1, x0 + 0.1 * (x1 - x0)]))
        amp = draw(st.sampled_from([2.0 * depth * 1.01, 10.0 * depth, 1e300, 1e308, 5e-324,
                                    0.0, -0.1]))
        ini["solitary"] = {"amplitude": amp, "crest": crest}
    elif kind == "velocity":
        ini["velocity"] = draw(st.sampled_from([1e308, -1e308, 1e200, 1e20, math.nan]))
    else:
        ini["level"] = draw(st.sampled_from([1e308, -1e308, 1e200, sys.float_info.max]))
    return f"initial: {kind}"


def m_size(draw, raw, info):
    """Zero, negative, too few, too many or fractional cells; a dx that does not divide."""
    far = table_at(raw, "farfield", create=False)
    if far is None:
        return None
    x0, x1 = info["extent"]
    length = x1 - x0
    far.pop("cells", None)
    far.pop("dx", None)
    which = draw(st.sampled_from(["cells", "dx", "both", "neither"]))
    if which in ("cells", "both"):
        far["cells"] = draw(st.sampled_from([0, -4, 1, 3, 4, 5, 4.0, 100.5, 50_000_001,
                                             2 ** 63 - 1, -2 ** 63, math.nan, "100", True]))
    if which in ("dx", "both"):
        far["dx"] = draw(st.sampled_from([0.0, -0.1, length, length / 3, length / 3.5,
                                          length * 10, 1e-300, 5e-324, length / 50_000_001,
                                          math.inf, math.nan, 1e308, "0.1", [0.1]]))
    return f"farfield sizes: {which}"


def m_set_known(draw, raw, info, keys=FAR_SETTABLE):
    """Any key of the contract, at its place, with any value (adds optional tables too)."""
    key = draw(st.sampled_from(keys))
    value = draw(ANY_VALUE)
    if not set_key(raw, key, value):
        return None
    return f"set {key} = {value!r}"


def m_coupling(draw, raw, info):
    """With [farfield] and [nearfield]: regions overlapping, disjoint, or mistyped at the join."""
    far, near = raw.get("farfield"), raw.get("nearfield")
    if not (isinstance(far, dict) and isinstance(near, dict)):
        return None
    fx, nx = far.get("x"), near.get("x")
    if not all(isinstance(e, list) and len(e) == 2
               and all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in e)
               for e in (fx, nx)):
        return None
    gap = draw(st.sampled_from([-1.0, -1e-3, 1e-9, 1e-3, 1.0, -(nx[1] - nx[0]), 1e308]))
    kind = draw(st.sampled_from(["overlap", "disjoint", "swap", "both", "types", "inside"]))
    if kind == "overlap":
        near["x"] = [nx[0] - abs(gap), nx[1]]
    elif kind == "disjoint":
        near["x"] = [nx[0] + abs(gap), nx[1] + abs(gap)]
    elif kind == "swap" and "left" in far and "right" in far:
        far["right"], far["left"] = far["left"], far["right"]
    elif kind == "both":
        far["left"] = {"type": "nearfield"}
        near["right"] = {"type": "farfield"}
    elif kind == "types":
        side = draw(st.sampled_from(["left", "right"]))
        model = draw(st.sampled_from(["farfield", "nearfield"]))
        raw[model][side] = {"type": draw(st.sampled_from(["farfield", "nearfield", "wall",
                                                         "open"]))}
    else:
        near["x"] = [fx[0] + 0.25 * (fx[1] - fx[0]), fx[0] + 0.5 * (fx[1] - fx[0])]
    return f"coupling: {kind}"


def m_delete_model(draw, raw, info):
    model = draw(st.sampled_from(["farfield", "nearfield"]))
    raw.pop(model, None)
    return f"delete [{model}]"


FAR_MUTATIONS = [m_delete, m_unknown_key, m_wrong_type, m_bad_number, m_extent, m_outside,
                 m_boundary, m_initial, m_size, m_set_known]


def m_set_nearfield_key(draw, raw, info):
    return m_set_known(draw, raw, info, NEAR_SETTABLE)


NEAR_MUTATIONS = FAR_MUTATIONS + [m_coupling, m_coupling, m_delete_model, m_set_nearfield_key]


@st.composite
def mutated_scenes(draw, bases=None, mutations=None):
    """(base name, what was done, the raw scene) of a valid scene broken 1 to 3 times."""
    bases = bases or {n: BASES[n] for n in FAR_BASES}
    mutations = mutations or FAR_MUTATIONS
    name = draw(st.sampled_from(sorted(bases)))
    raw = copy.deepcopy(bases[name])
    info = INFO.get(name) or _info(bases[name])
    done = []
    for m in draw(st.lists(st.sampled_from(mutations), min_size=1, max_size=3)):
        label = m(draw, raw, info)
        if label:
            done.append(label)
    return name, done, raw


FAR_SCENES = mutated_scenes()
NEAR_SCENES = mutated_scenes(
    bases={**{n: BASES[n] for n in BASES if "nearfield" in BASES[n]}, **_coupled_bases()},
    mutations=NEAR_MUTATIONS)


# ---------------------------------------------------------------------------
# the oracle
# ---------------------------------------------------------------------------

# a valid scene larger than this is validated but not allocated (the test's time and memory)
MAX_BUILT_CELLS = 2_000_000
MAX_BUILT_PARTICLES = 100_000


def _particles_estimate(scene):
    """Generous count of the SPH particles (fluid and walls) of a validated scene."""
    near = scene.nearfield
    x0, x1 = near["x"]
    dx = near["dx"]
    xs = np.linspace(x0, x1, 201)
    zb = scene.bed(xs)
    ini = scene.initial
    levels = [ini.level] if ini.dam is None else [ini.dam.left_level, ini.dam.right_level]
    height = max(max(levels) - float(zb.min()), 0.0) + float(zb.max() - zb.min())
    height += near.get("top") or 0.0
    return (x1 - x0 + 20 * dx) / dx * (height / dx + 20)


def check_scene(raw, path, always_build=False):
    """Write, load, build and describe one scene; return "valid" or "SceneError".

    Any exception other than SceneError propagates and fails the test; a SceneError
    must name a key of the contract. A fuzzed scene too large to build quickly is
    only validated, unless ``always_build`` (the shipped scenes).
    """
    text = dumps(raw)
    assert _nan_free(tomllib.loads(text)) == _nan_free(raw), "the TOML writer lost something"
    path.write_text(text)
    try:
        scene = load_scene(str(path))
        if not always_build and scene.farfield is not None and \
                scene.farfield.cells > MAX_BUILT_CELLS:
            return "valid (too large to build here)"
        if not always_build and scene.nearfield is not None and \
                _particles_estimate(scene) > MAX_BUILT_PARTICLES:
            return "valid (too large to build here)"
        model = build(scene)
        # what `wavecouple check` computes besides
        model.describe()
        dt = model.max_dt()
        assert dt > 0, f"max_dt = {dt}"
        scene.duration / dt
        report(scene, model)
        if scene.farfield is not None and scene.nearfield is None:
            assert np.all(np.isfinite(model.x)) and math.isfinite(model.dx) and model.dx > 0
            assert np.all(np.isfinite(model.h)) and np.all(model.h >= 0)
            assert np.all(np.isfinite(model.hu))
    except SceneError as e:
        msg = str(e)
        assert names_key(msg), f"the error does not start with a key of the contract: {msg!r}"
        assert "\n" not in msg, f"not a one-line message: {msg!r}"
        return "SceneError"
    return "valid"


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


FUZZ_SETTINGS = dict(deadline=None, database=None,
                     suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                            HealthCheck.data_too_large])


def _run_corpus(case, fuzz_dir):
    name, done, raw = case
    outcome = check_scene(raw, fuzz_dir / "scene.toml")
    event(outcome)
    event(f"base {name}")


# ---------------------------------------------------------------------------
# the tests
# ---------------------------------------------------------------------------

def test_shipped_far_field_scenes_round_trip_and_are_valid(fuzz_dir):
    # Given every shipped far-field scene, written back by the test's TOML writer
    for name in FAR_BASES:
        # Then it reads back identical, validates and builds
        assert check_scene(BASES[name], fuzz_dir / f"{name}.toml", always_build=True) == "valid", name


@settings(max_examples=1000, **FUZZ_SETTINGS)
@given(case=FAR_SCENES)
def test_fuzzed_scenes_fail_only_with_a_scene_error_naming_the_key(case, fuzz_dir):
    # Given a shipped scene broken by 1-3 random mutations
    # When it is loaded, built and described in-process
    # Then it is valid, or a SceneError names a key of the contract; nothing else is raised
    _run_corpus(case, fuzz_dir)


@pytest.mark.slow
@settings(max_examples=10_000, **FUZZ_SETTINGS)
@given(case=FAR_SCENES)
def test_fuzzed_scenes_slow_ten_thousand(case, fuzz_dir):
    _run_corpus(case, fuzz_dir)


def _check_cli(path):
    return subprocess.run([sys.executable, "-m", "cases", "check", str(path)],
                          capture_output=True, text=True, timeout=120)


def _sample(strategy, n, fuzz_dir, prefix):
    """n fuzzed scenes written to files, each with its in-process outcome (not too large)."""
    corpus = []

    @settings(max_examples=5 * n, phases=[Phase.generate], **FUZZ_SETTINGS)
    @given(case=strategy)
    def collect(case):
        if len(corpus) >= n:
            return
        p = fuzz_dir / f"{prefix}_{len(corpus):02d}.toml"
        outcome = check_scene(case[2], p)
        if "too large" not in outcome:
            corpus.append((p, case, outcome))

    collect()
    return corpus


def test_fuzzed_scenes_through_the_command_line(fuzz_dir):
    # Given 20 fuzzed scenes (and 5 near-field or coupled ones once [nearfield] is wired in)
    corpus = _sample(FAR_SCENES, 20, fuzz_dir, "cli_far")
    assert len(corpus) == 20
    if NEARFIELD_WIRED:
        corpus += _sample(NEAR_SCENES, 5, fuzz_dir, "cli_near")
    # When each goes through `python -m cases check FILE`
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
        results = list(pool.map(_check_cli, [p for p, _, _ in corpus]))
    # Then the exit status is 0 or 2 as in-process, with a one-line error naming the key
    # and no traceback
    for (p, (name, done, raw), outcome), r in zip(corpus, results):
        where = f"{name} after {done}:\n{p.read_text()}\nstdout: {r.stdout}\nstderr: {r.stderr}"
        assert "Traceback" not in r.stderr and "Traceback" not in r.stdout, where
        assert r.returncode == (2 if outcome == "SceneError" else 0), where
        if r.returncode == 2:
            assert r.stderr.startswith("wavecouple: error: "), where
            message = r.stderr[len("wavecouple: error: "):].strip()
            assert "\n" not in message and names_key(message), where


@pytest.mark.skipif(not NEARFIELD_WIRED,
                    reason="cases/nearfield.py is not wired into cases.scene.validate yet")
@settings(max_examples=300, **FUZZ_SETTINGS)
@given(case=NEAR_SCENES)
def test_fuzzed_nearfield_and_coupled_scenes(case, fuzz_dir):
    # Given an SPH-only or a coupled scene broken by 1-3 mutations (among them coupled
    # regions overlapping, disjoint, swapped or mistyped at the join)
    # When it is loaded, built and described in-process
    # Then it is valid, or a SceneError names a key of the contract; nothing else is raised
    _run_corpus(case, fuzz_dir)


@pytest.mark.slow
@pytest.mark.skipif(not NEARFIELD_WIRED,
                    reason="cases/nearfield.py is not wired into cases.scene.validate yet")
@settings(max_examples=3000, **FUZZ_SETTINGS)
@given(case=NEAR_SCENES)
def test_fuzzed_nearfield_and_coupled_scenes_slow(case, fuzz_dir):
    _run_corpus(case, fuzz_dir)
