"""The SPH still tank and dam break: their figures against hydrostatics and the surge-front data.

``still_tank()``: the shipped ``sph_still_tank`` (H = 0.5 m, dx = H/50) run 5 s:
the near-bed pressure over hydrostatic (last second), the 99th-percentile
speed over sqrt(g H) (its largest after the first second, and in the last
second), the surface's flatness in dx
and the fluid particle count's change.

``dam_break_front()``: the shipped ``sph_dam_break`` (a = 1 m, dx = a/100) to
T = t sqrt(2 g / a) = 3.3: the foremost fluid particle against Koshizuka &
Oka's MPS solution (max relative error over 0.5 < T <= 3), the front speed
dZ/dT over 1.5 <= Z <= 3.8 against Martin & Moyce's, the same with the time
origin fitted (their gate's release delay), and how far the leading edge of
connected water (the model's own rule, rho > 0.5 rho0 on columns) stands
behind the foremost particle.
"""
import math

import numpy as np

from cases.build import prepare
from cases.nearfield import build_nearfield
from cases.references import load_koshizuka_oka, load_martin_moyce
from cases.scene import load_scene
from sph import kernels as K


def still_tank(duration=5.0, extra=()):
    scene = load_scene("sph_still_tank", list(extra))
    m = prepare(build_nearfield(scene), scene)
    g = scene.gravity
    H = float(scene.initial.level - scene.bed(np.array([0.5]))[0])
    n0 = m.particles.count(K.FLUID)
    ratios, u99, u99_last, flat = [], [], [], []
    x0, x1 = scene.nearfield["x"]
    xs = m.xs[(m.xs > x0 + 2 * m.h) & (m.xs < x1 - 2 * m.h)]
    while m.time < duration - 1e-12:
        m.step(min(m.max_dt(), duration - m.time))
        m.check()
        if m.steps % 10:
            continue
        f = m.fluid()
        S = m.particles.S
        z = S[K.Z, f]
        if m.time > duration - 1.0:
            sel = z < 2 * m.dx
            ratios.append(S[K.P, f][sel].sum() / (m.rho0 * g * (H - z[sel])).sum())
        if m.time > 1.0:
            u99.append(np.percentile(np.hypot(S[K.U, f], S[K.W, f]), 99))
            if m.time > duration - 1.0:
                u99_last.append(u99[-1])
            if m.steps % 500 == 0:
                eta = m.columns(xs).eta
                flat.append(eta.max() - eta.min())
    return {"bed_pressure_over_hydrostatic_minus_1": float(np.mean(ratios) - 1.0),
            "speed_p99_over_sqrt_gH": float(max(u99) / math.sqrt(g * H)),
            "speed_p99_last_second_over_sqrt_gH": float(max(u99_last) / math.sqrt(g * H)),
            "surface_range_over_dx": float(max(flat) / m.dx),
            "fluid_count_change": int(m.particles.count(K.FLUID) - n0)}


def _front_run(T_end=3.3):
    scene = load_scene("sph_dam_break")
    m = build_nearfield(scene)
    a = 1.0
    ts = math.sqrt(2 * scene.gravity / a)
    out, water = [], []
    while m.time * ts < T_end:
        m.step(m.max_dt())
        m.check()
        if m.steps % 20 == 0:
            xf = m.particles.S[K.X, m.fluid()].max()
            out.append((m.time * ts, xf / a))
            if m.steps % 400 == 0:
                xs = np.arange(xf - 0.5 * a, min(xf + 2 * m.h, 4.0 * a), 0.5 * m.dx)
                wet = xs[m.columns(xs).depth > 0.0]
                water.append((m.time * ts, xf / a, (wet.max() if wet.size else np.nan) / a))
    return np.array(out), np.array(water), m.dx / a


def dam_break_front():
    front, water, dx_over_a = _front_run()
    _, mps = load_koshizuka_oka()
    sel = (mps[:, 0] > 0.5) & (mps[:, 0] <= 3.0)
    z = np.interp(mps[sel, 0], front[:, 0], front[:, 1])
    mm = load_martin_moyce()
    s_mm = np.polyfit(*mm[(mm[:, 1] >= 1.5) & (mm[:, 1] <= 3.8)].T, 1)[0]
    fr = front[(front[:, 1] >= 1.5) & (front[:, 1] <= 3.8)]
    s_sim = np.polyfit(fr[:, 0], fr[:, 1], 1)[0]
    sel_mm = mm[:, 1] <= 3.9
    shifts = np.arange(0.0, 0.6, 0.005)
    errs = [np.max(np.abs(np.interp(mm[sel_mm, 0] - s, *front.T) / mm[sel_mm, 1] - 1.0))
            for s in shifts]
    k = int(np.argmin(errs))
    return {"front_max_relative_error_mps": float(np.max(np.abs(z / mps[sel, 1] - 1.0))),
            "front_speed_relative_error_martin_moyce": float(s_sim / s_mm - 1.0),
            "front_max_relative_error_martin_moyce_fitted": float(errs[k]),
            "martin_moyce_time_shift": float(shifts[k]),
            "water_edge_behind_front_max_over_dx": float(
                np.nanmax(np.abs(water[:, 2] - water[:, 1])) / dx_over_a)}
