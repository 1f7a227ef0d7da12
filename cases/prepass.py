"""The far field's pre-pass: where a scene's waves break, and where its SPH region belongs.

Before a coupled run (``nearfield.x = "auto"``) and in ``wavecouple check``, the
scene's far field is run alone over the whole domain: from the seaward end of
the scene to its landward end, with the scene's outer sides, its initial state,
Serre-Green-Naghdi dispersion (the scene's, else ``DEFAULT_DISPERSION``) and the
breaking switch (the scene's, else the default), at the far field's resolution
(at most ``MAX_CELLS`` cells), to the scene's duration: seconds. Along x it
records the wave height H = max eta - min eta, where and when the breaking
switch fires, the largest Froude number where it fires (a bore's), friction's
share of the momentum balance and the furthest runup.

The verdict and the region:

- A wave breaks where the far field's breaking switch fires
  (``waves1d.dispersion.BreakingEtaOverH``: eta/h > 0.8 or a front steeper
  than 30 degrees) seaward of the swash: a cell whose still depth is below a
  quarter of the far field's runup height does not count (there the swash
  alone meets eta/h > 0.8). The height index alone would also mark a surging
  wave (H/d grows without bound towards any shoreline).
- The break point x_b: the most seaward of the switch's cell and the cells
  seaward of it where the height reaches ``BREAKING_INDEX`` = 0.78 of the still
  depth (McCowan 1894: the highest solitary wave; Munk 1949, the breaking index
  of waves on a beach): where the crest first became as high as a wave can be.
- No breaking: no near field needed (the far field alone carries the waves and
  their runup).
- Breaking at x_b of still depth d_b: the near field starts ``MARGIN_DEPTHS`` d_b
  seaward of x_b (the front steepens over a few depths before it breaks, and
  the SGN far field must hand it over before it does) and ends where the scene
  says, or ``nearfield.x = "auto"``: at the landward end of the far field's
  swash plus as much again (capped at the end of the bed).
- Its cost, an estimate: the fluid particles of the still water in the region
  (depth / dx^2) and its bed's (``BED_WEIGHT`` each) times the steps (CFL 0.2,
  the sound speed the tool derives) over the measured throughput
  ``SPH_THROUGHPUT`` (``benchmarks/sph_throughput.py --defaults``).
"""
import copy
import json
import math
import time
from collections import namedtuple
from dataclasses import dataclass, field

import numpy as np

from .errors import SceneError

BREAKING_INDEX = 0.78
MARGIN_DEPTHS = 3.0
MAX_CELLS = 4000
# at most this many cell-updates (about 10 s on one core): a longer scene's pre-pass covers its start
MAX_CELL_STEPS = 2e8
DEFAULT_DISPERSION = {"model": "sgn", "alpha": 1.153}
FRICTION_SHARE = 0.1  # friction "matters" where it is this share of the momentum balance
# fluid particle-steps per second with the default near-field terms, one thread
# (benchmarks/sph_throughput.py --defaults on an AMD EPYC core: 2.96e6)
SPH_THROUGHPUT = 3.0e6
# a bed particle's cost per step against a fluid one's (the flagship profiled on one thread:
# 0.56 us per fluid particle in the pair loop, 0.13 us per wall particle in the wall pass and
# 0.05 us per particle in the sort)
BED_WEIGHT = 0.3
# and a step's fixed cost with an open or coupled side (the same profile: the side's update
# 0.23 ms, the coupler's exchange 0.03 ms)
SPH_STEP_FIXED = 3e-4
FAR_SIDE_KEYS = {"type", "q", "level", "ramp", "wave"}


@dataclass
class PrePass:
    """What the pre-pass saw along x (cell centres ``x``) and its verdict."""
    x: np.ndarray
    depth: np.ndarray          # still depth (m; 0 above the still level)
    height: np.ndarray         # H = max eta - min eta over the run, wet times (m)
    switch_time: np.ndarray    # first time the breaking switch fired in the cell (s; NaN: never)
    froude: np.ndarray         # largest |u| / sqrt(g h) where and when the switch fired
    friction_share: np.ndarray  # int |tau_f| dt / int (|tau_f| + |g h eta_x|) dt (NaN: no friction)
    runup: float               # highest wet bed (m)
    runup_x: float             # its x
    shoreline_x: float         # the still shoreline (NaN: none)
    kh: np.ndarray             # local kh of the scene's first wave (NaN: no wave known)
    dx: float
    wall_seconds: float
    seaward: int               # -1: the sea is at the left (waves travel towards +x), +1 at the right
    level: float               # the still level (m)
    t_end: float               # the time it reached: the scene's duration, or less (MAX_CELL_STEPS)
    breaking: dict = field(default_factory=dict)  # x, t, depth, how; empty: no breaking


def _side(d):
    return {k: v for k, v in d.items() if k in FAR_SIDE_KEYS}


# the whole domain a pre-pass covers: its ends, its outer sides' tables, the far field's table or None
Domain = namedtuple("Domain", "x0 x1 left right far")


def domain(raw):
    """The ``Domain`` of a raw scene: the whole domain a pre-pass covers, its outer sides and the far
    field's settings to start from."""
    far = raw.get("farfield") if isinstance(raw.get("farfield"), dict) else None
    near = raw.get("nearfield") if isinstance(raw.get("nearfield"), dict) else None
    bed = raw.get("bed", {}).get("points") if isinstance(raw.get("bed"), dict) else None
    bed_end = float(bed[-1][0]) if isinstance(bed, list) and bed and isinstance(bed[-1], list) else None
    if far is not None and near is not None:
        fx, nx = far["x"], near["x"]
        if fx[0] != "auto" and nx[1] != "auto" and nx[0] != "auto" and float(fx[0]) > float(nx[0]):
            # the mirror image: the near field on the left
            return Domain(float(nx[0]), float(fx[1]), _side(near["left"]), _side(far["right"]), far)
        end = bed_end if nx[1] == "auto" else float(nx[1])
        if end is None:
            raise SceneError('nearfield.x = [..., "auto"]: needs bed.points to say where the domain ends')
        return Domain(float(fx[0]), end, _side(far["left"]), _side(near["right"]), far)
    if far is not None:
        return Domain(float(far["x"][0]), float(far["x"][1]), _side(far["left"]), _side(far["right"]), far)
    return Domain(float(near["x"][0]), float(near["x"][1]), _side(near.get("left", {"type": "wall"})),
                  _side(near.get("right", {"type": "wall"})), None)


def prepass_raw(raw):
    """The raw far-field-only scene of the pre-pass (see the module docstring)."""
    x0, x1, left, right, far = domain(raw)
    out = {k: copy.deepcopy(v) for k, v in raw.items() if k not in ("farfield", "nearfield", "reference",
                                                                     "output")}
    ff = {k: copy.deepcopy(v) for k, v in (far or {}).items()
          if k in ("cfl", "dispersion", "friction", "breaking", "limiter", "flux", "order", "dry_depth")}
    if far is not None and "dx" in far:
        dx = float(far["dx"])
    elif far is not None:
        dx = (float(far["x"][1]) - float(far["x"][0])) / float(far["cells"])
    else:
        dx = float(raw["nearfield"]["dx"])
    dx = max(dx, (x1 - x0) / MAX_CELLS)
    ff.update(x=[x0, x1], dx=dx, left=left, right=right)
    ff.setdefault("dispersion", dict(DEFAULT_DISPERSION))
    ff.setdefault("breaking", {})
    out["farfield"] = ff
    out["output"] = {"every": raw.get("duration", 1.0)}
    return out


_LAST = {}  # the last pre-pass, keyed by its scene: placing an "auto" region and reporting on it run one


def run_prepass(raw, name="prepass"):
    """Run the pre-pass of a raw scene; a ``PrePass`` (the last one is kept: the same pre-pass scene
    is not run twice in a row, e.g. by ``wavecouple check`` on a scene it placed)."""
    work = prepass_raw(raw)
    key = json.dumps(work, sort_keys=True, default=repr)
    if key not in _LAST:
        _LAST.clear()
        _LAST[key] = _run_prepass(work, name)
    return _LAST[key]


def _run_prepass(work, name):
    from .build import build_farfield, initial_depth
    from .effects import airy_kh
    from .scene import validate
    scene = validate(work, name=name, source="pre-pass")
    t0 = time.perf_counter()
    m = build_farfield(scene)
    g = scene.gravity
    x = m.x
    n = x.size
    level = scene.initial.level if scene.initial.level is not None else 0.0
    zb = np.asarray(scene.bed(x), float)
    depth = initial_depth(scene, x)[0]  # the still water at t = 0 (a dam's two levels)
    wet_depth = scene.output.wet_depth
    brk = scene.farfield.breaking
    ratio, slope_max = brk["eta_over_h"], brk["slope"]
    n_f = scene.farfield.friction["n"] if scene.farfield.friction is not None else None
    eta_max = np.full(n, -np.inf)
    eta_min = np.full(n, np.inf)
    first = np.full(n, np.nan)
    froude = np.zeros(n)
    f_num = np.zeros(n)
    f_den = np.zeros(n)
    runup, runup_x = -math.inf, math.nan
    steps = 0
    while m.time < scene.duration - 1e-12 and steps * n < MAX_CELL_STEPS:
        dt = min(m.max_dt(), scene.duration - m.time)
        m.step(dt)
        steps += 1
        if steps % 100 == 0:
            m.check()  # a blow-up is reported (waves1d.BlowUp), not carried on as NaN
        h, eta, u = m.h, m.eta, m.u
        wet = h > wet_depth
        eta_max = np.where(wet, np.maximum(eta_max, eta), eta_max)
        eta_min = np.where(wet, np.minimum(eta_min, eta), eta_min)
        eta_x = np.gradient(eta, x)
        fire = wet & (depth > 0.0) & (((eta - level) > ratio * h) | (np.abs(eta_x) > slope_max))
        first = np.where(fire & np.isnan(first), m.time, first)
        fr = np.abs(u) / np.sqrt(g * np.maximum(h, wet_depth))
        froude = np.where(fire, np.maximum(froude, fr), froude)
        if n_f is not None:
            tau = g * n_f ** 2 * u * np.abs(u) / np.maximum(h, wet_depth) ** (1.0 / 3.0)
            f_num += np.where(wet, np.abs(tau), 0.0) * dt
            f_den += np.where(wet, np.abs(tau) + np.abs(g * h * eta_x), 0.0) * dt
        r = m.highest_wet_bed(wet_depth)
        if r > runup:
            runup = r
            wet_x = x[wet]
            runup_x = float(wet_x.max() if zb[-1] >= zb[0] else wet_x.min()) if wet_x.size else math.nan
    height = np.where(np.isfinite(eta_max) & np.isfinite(eta_min), eta_max - eta_min, 0.0)
    seaward = -1 if zb[-1] >= zb[0] else 1
    dry = np.flatnonzero(depth <= 0.0)
    shore = math.nan
    if dry.size and dry.size < n:
        i = dry[0] if seaward < 0 else dry[-1]
        shore = float(x[i])
    kh = _local_kh(scene, x, depth, height, airy_kh)
    pp = PrePass(x=x, depth=depth, height=height, switch_time=first, froude=froude,
                 friction_share=np.where(f_den > 0, f_num / np.where(f_den > 0, f_den, 1.0), np.nan)
                 if n_f is not None else np.full(n, np.nan),
                 runup=float(runup), runup_x=runup_x, shoreline_x=shore, kh=kh, dx=m.dx,
                 wall_seconds=time.perf_counter() - t0, seaward=seaward, level=level,
                 t_end=float(m.time))
    pp.breaking = _breaking(pp)
    return pp


def _local_kh(scene, x, depth, height, airy_kh):
    """kh of the scene's first wave on the local still depth (a solitary wave: of its local height)."""
    g = scene.gravity
    far = scene.farfield
    period = None
    for spec in (far.left, far.right):
        if spec.type == "wave" and spec.wave["kind"] in ("sine", "cnoidal"):
            period = spec.wave["period"]
            break
    out = np.full(x.size, np.nan)
    for i, d in enumerate(depth):
        if d <= 0.0:
            continue
        if period is not None:
            out[i] = airy_kh(period, d, g)
        elif scene.initial.solitary is not None or any(s.type == "wave" for s in (far.left, far.right)):
            a = max(height[i], 1e-9)
            k = math.sqrt(3.0 * a / (4.0 * d * d * (d + a)))
            out[i] = 2.0 * math.pi / (2.0 * math.atanh(0.95) / k) * d
    return out


def swash_depth(pp):
    """Still depth below which the swash alone meets the switch's eta/h > 0.8: a quarter of the runup height."""
    return max(pp.runup - pp.level, 0.0) / 4.0 if math.isfinite(pp.runup) else 0.0


def _breaking(pp):
    """{x, depth, how, H_over_d, switch_x, switch_time} of the breaking, or {} (see the module docstring).

    The waves break where the far field's switch fires seaward of the swash: the
    index alone also marks a surging wave's runup (H/d grows without bound as
    d -> 0 at any shoreline), the switch's steep front does not. The region is
    placed from the most seaward of the switch's cell and the cells seaward of
    it where H/d reaches the index: where the crest first became as steep as
    a wave can be.
    """
    ok = pp.depth > swash_depth(pp)
    switch = np.flatnonzero(ok & np.isfinite(pp.switch_time))
    if switch.size == 0:
        return {}
    s_ = switch[0] if pp.seaward < 0 else switch[-1]
    index = np.flatnonzero(ok & (pp.height >= BREAKING_INDEX * pp.depth))
    index = index[index < s_] if pp.seaward < 0 else index[index > s_]
    i, how = s_, "the breaking switch fires"
    if index.size:
        i = index[0] if pp.seaward < 0 else index[-1]
        how = f"H/d reaches {BREAKING_INDEX:g} on its way to where the breaking switch fires"
    return {"x": float(pp.x[i]), "depth": float(pp.depth[i]), "how": how,
            "H_over_d": float(pp.height[i] / pp.depth[i]), "switch_x": float(pp.x[s_]),
            "switch_time": float(pp.switch_time[s_])}


def suggest(pp, raw, sound_speed=None):
    """{"near_field": bool, "x": [x0, x1] or None, "reason", "particles", "cost_seconds"}."""
    b = pp.breaking
    if not b:
        hd = pp.height / np.where(pp.depth > 0, pp.depth, np.inf)
        i = int(np.argmax(hd))
        runup = (f"; the far field's runup is {pp.runup:.4g} m" if math.isfinite(pp.shoreline_x)
                 else "")
        return {"near_field": False, "x": None, "particles": 0, "cost_seconds": 0.0,
                "reason": (f"no near field needed: the breaking switch does not fire seaward of the "
                           f"swash (the highest wave: H/d = {hd[i]:.3g} at x = {pp.x[i]:.4g} m){runup}")}
    near = raw.get("nearfield") if isinstance(raw.get("nearfield"), dict) else {}
    dx = float(near.get("dx", pp.dx))
    x0_dom, x1_dom = float(pp.x[0] - 0.5 * pp.dx), float(pp.x[-1] + 0.5 * pp.dx)
    depths = float(near.get("auto_margin", MARGIN_DEPTHS))
    margin = depths * b["depth"]
    given = near.get("x")
    if pp.seaward < 0:
        start = b["x"] - margin
        if isinstance(given, list) and len(given) == 2 and given[1] != "auto":
            end = float(given[1])
        else:
            end = _swash_end(pp, x1_dom)
        n = max(int(math.ceil((end - start) / dx - 1e-9)), 1)
        x_a, x_b = round(end - n * dx, 10), end
        if x_a <= x0_dom + 10 * pp.dx:
            return {"near_field": True, "x": None, "particles": 0, "cost_seconds": math.nan,
                    "reason": (f"waves break at x = {b['x']:.4g} m ({b['how']}), within "
                               f"{MARGIN_DEPTHS:g} depths of the domain's start {x0_dom:g} m: the "
                               f"near field would cover it all")}
    else:
        end = b["x"] + margin
        start = float(given[0]) if isinstance(given, list) and given[0] != "auto" else _swash_end(pp, x0_dom)
        n = max(int(math.ceil((end - start) / dx - 1e-9)), 1)
        x_a, x_b = start, round(start + n * dx, 10)
    # the still water's particles (whole rows, as the lattice fills them) and the steps at CFL 0.2
    # with the default smoothing length 1.3 dx and particle speeds up to c0 / 10; the bed's
    # particles (3 layers) count at BED_WEIGHT of a fluid particle (the wall pass and the sort)
    d = np.interp(np.arange(x_a + 0.5 * dx, x_b, dx), pp.x, pp.depth)
    particles = int(np.sum(np.floor(d / dx + 0.25)))
    cost = math.nan
    if sound_speed:
        dt = 0.2 * 1.3 * dx / (1.1 * sound_speed)
        work = particles + BED_WEIGHT * 3 * d.size
        cost = float(raw.get("duration", 0.0)) / dt * (SPH_STEP_FIXED + work / SPH_THROUGHPUT)
    reason = (f"waves break at x = {b['x']:.4g} m ({b['how']}; still depth {b['depth']:.3g} m, "
              f"H/d {b['H_over_d']:.3g}"
              + f"; the switch fires at x = {b['switch_x']:.4g} m, t = {b['switch_time']:.3g} s"
              + f"): a near field from {depths:g} depths seaward of it, x = [{x_a:.6g}, {x_b:.6g}] m")
    return {"near_field": True, "x": [x_a, x_b], "particles": particles, "cost_seconds": cost,
            "reason": reason}


def _swash_end(pp, limit):
    """The landward end of the far field's swash plus as much again beyond the still shoreline."""
    if not (math.isfinite(pp.runup_x) and math.isfinite(pp.shoreline_x)):
        return limit
    end = pp.runup_x + (pp.runup_x - pp.shoreline_x)
    return min(end, limit) if pp.seaward < 0 else max(end, limit)


def table(pp, rows=14):
    """Lines of a markdown table along x: still depth, H, H/d, kh, the switch, Froude, friction."""
    wet = np.flatnonzero(pp.depth > 0.0)
    if wet.size == 0:
        return []
    idx = sorted(set(np.linspace(wet[0], wet[-1], rows).round().astype(int).tolist()))
    b = pp.breaking
    if b:
        idx = sorted(set(idx) | {int(np.argmin(np.abs(pp.x - b[k]))) for k in ("x", "switch_x")})
    lines = ["| x (m) | still depth (m) | H (m) | H/d | kh | breaking switch | Froude there | friction share |",
             "|---|---|---|---|---|---|---|---|"]
    for i in idx:
        d = pp.depth[i]
        t = pp.switch_time[i]
        fs = pp.friction_share[i]
        mark = " (breaks)" if b and abs(pp.x[i] - b["x"]) < 0.5 * pp.dx else \
            " (switch)" if b and abs(pp.x[i] - b["switch_x"]) < 0.5 * pp.dx else ""
        lines.append(f"| {pp.x[i]:.4g}{mark} | {d:.3g} | {pp.height[i]:.3g} | {pp.height[i] / d:.3g} | "
                     f"{'' if not math.isfinite(pp.kh[i]) else format(pp.kh[i], '.3g')} | "
                     f"{'' if not math.isfinite(t) else f't = {t:.3g} s'} | "
                     f"{format(pp.froude[i], '.3g') if math.isfinite(t) else ''} | "
                     f"{'' if not math.isfinite(fs) else format(fs, '.2f')} |")
    return lines


def report(pp, suggestion):
    """The lines ``wavecouple check`` prints."""
    lines = [f"far-field pre-pass (SGN with the breaking switch, {pp.x.size} cells of {pp.dx:.4g} m, "
             f"t = 0 to {pp.t_end:.4g} s, {pp.wall_seconds:.2g} s):"]
    lines += ["  " + ln for ln in table(pp)]
    fr = pp.friction_share
    if np.any(np.isfinite(fr)):
        big = pp.x[np.isfinite(fr) & (fr > FRICTION_SHARE)]
        lines.append("  friction: " + (f"over {100 * FRICTION_SHARE:g} % of the momentum balance on "
                                       f"x = [{big.min():.4g}, {big.max():.4g}] m" if big.size else
                                       f"under {100 * FRICTION_SHARE:g} % of the momentum balance everywhere"))
    else:
        lines.append("  friction: none in the scene")
    disp = pp.x[np.isfinite(pp.kh) & (pp.kh > 0.25)]
    if np.any(np.isfinite(pp.kh)):
        lines.append("  dispersion: " + (f"kh > 0.25 (shallow water's phase error over 1 %) on x = "
                                         f"[{disp.min():.4g}, {disp.max():.4g}] m" if disp.size else
                                         "kh <= 0.25 everywhere: shallow water's phase error under 1 %"))
    if math.isfinite(pp.shoreline_x):
        lines.append(f"  runup of the far field: {pp.runup:.4g} m at x = {pp.runup_x:.4g} m")
    fired = np.isfinite(pp.switch_time) & (pp.depth > swash_depth(pp))
    if fired.any():
        i = int(np.argmax(np.where(fired, pp.froude, -1.0)))
        lines.append(f"  highest bore Froude number (where the switch fired, seaward of the swash): "
                     f"{pp.froude[i]:.3g} at x = {pp.x[i]:.4g} m")
    lines.append("  suggestion: " + suggestion["reason"])
    if suggestion["near_field"] and suggestion["x"] is not None:
        cost = suggestion["cost_seconds"]
        lines.append(f"    about {suggestion['particles']:,} fluid particles"
                     + (f", about {cost / 60:.2g} min of SPH on one core" if math.isfinite(cost) else ""))
    return lines


def is_auto(raw):
    near = raw.get("nearfield") if isinstance(raw.get("nearfield"), dict) else None
    x = near.get("x") if near is not None else None
    return x == "auto" or (isinstance(x, list) and "auto" in x)


def resolve_auto(raw):
    """A raw scene with ``nearfield.x = "auto"`` (or ["auto", x_end]) placed by the pre-pass: (raw, region)."""
    near, far = raw.get("nearfield"), raw.get("farfield")
    x = near["x"]
    if not isinstance(far, dict):
        raise SceneError('nearfield.x = "auto": needs a [farfield] to carry the waves to the near field')
    if x == "auto":
        x = ["auto", "auto"]
        near = dict(near, x=x)
    if not (isinstance(x, list) and len(x) == 2 and x[0] == "auto"):
        raise SceneError(f'nearfield.x = {near["x"]!r}: allowed "auto", ["auto", x_end] or [x_start, x_end]')
    depths = near.get("auto_margin", MARGIN_DEPTHS)
    if isinstance(depths, bool) or not isinstance(depths, (int, float)) or not 0.5 <= depths <= 50.0:
        raise SceneError(f"nearfield.auto_margin = {depths!r}: must be a number from 0.5 to 50 "
                         f"(still depths at the break point)")
    fx = far.get("x")
    if not (isinstance(fx, list) and len(fx) == 2 and fx[1] == "auto"):
        raise SceneError(f'farfield.x = {fx!r}: with nearfield.x = "auto" the interface is the '
                         f'tool\'s: write farfield.x = [x_start, "auto"]')
    if "dx" not in far:
        raise SceneError('farfield: with nearfield.x = "auto" give farfield.dx (the cells follow the interface)')
    work = dict(raw, nearfield=near)
    from waves1d import BlowUp
    try:
        pp = run_prepass(work)
    except BlowUp as e:
        raise SceneError(f'nearfield.x = "auto": the far field\'s pre-pass blew up ({e}); give '
                         f'nearfield.x and farfield.x') from None
    s = suggest(pp, work, estimated_sound_speed(work))
    if not s["near_field"]:
        raise SceneError(f'nearfield.x = "auto": {s["reason"]}; remove [nearfield] (and set '
                         f'farfield.x and its right side) to run the far field alone')
    if s["x"] is None:
        raise SceneError(f'nearfield.x = "auto": {s["reason"]}; give nearfield.x and farfield.x')
    x_a, x_b = s["x"]
    out = copy.deepcopy(raw)
    out["nearfield"]["x"] = [x_a, x_b]
    out["farfield"]["x"] = [fx[0], x_a]
    region = {"x": [x_a, x_b], "reason": s["reason"], "particles": s["particles"],
              "cost_seconds": s["cost_seconds"], "prepass_seconds": pp.wall_seconds,
              "breaking": pp.breaking, "margin_depths": float(near.get("auto_margin", MARGIN_DEPTHS)),
              "breaking_index": BREAKING_INDEX}
    return out, region


def estimated_sound_speed(raw):
    """An estimate of the sound speed the tool would derive for a near field (for the cost):
    10 x the larger of the free-fall speed over the deepest still water and a solitary wave's
    phase speed there (``cases.nearfield.expected_speed`` has the full rule)."""
    g = float(raw.get("gravity", 9.81))
    ini = raw.get("initial", {}) if isinstance(raw.get("initial"), dict) else {}
    sol = ini.get("solitary")
    level = float(ini.get("level", 0.0))
    pts = raw.get("bed", {}).get("points", [[0.0, 0.0]]) if isinstance(raw.get("bed"), dict) else [[0.0, 0.0]]
    d0 = max(level - min(float(p[1]) for p in pts), 0.0)
    a = float(sol["amplitude"]) if isinstance(sol, dict) else 0.0
    return 10.0 * max(math.sqrt(2.0 * g * d0), math.sqrt(g * (d0 + a)))
