"""Acceptance figures of the SPH open boundaries; prints them, asserts nothing.

    python benchmarks/sph_open_validation.py CASE [dx] [duration]   (or python -m cases.analyses.sph_open)

CASE: uniform, bump_subcritical, bump_shock, pulse_open, pulse_level,
pulse_discharge, pulse_wall (the pulse scene with a plain wall on the right:
the reference of the level and discharge coefficients), pulse_sgn_level,
pulse_sgn_wall (the same pulse in the SGN far field: what dispersion alone does), pulse_open_imposed,
pulse_level_imposed, pulse_discharge_imposed, throughput. Each drives the shipped scene's model
directly (the run loop would write files we do not need) and prints one JSON
line. Costs: see each scene file's header.
"""
import json
import math
import sys
import time
from collections import namedtuple

import numpy as np

from cases.nearfield import build_nearfield
from cases.references import bump_steady
from cases.scene import load_scene
from sph import kernels as K

G = 9.81


def _model(name, dx=None, duration=None, extra=()):
    over = list(extra)
    if dx is not None:
        over.append(("nearfield.dx", dx))
    if duration is not None:
        over.append(("duration", duration))
    sc = load_scene(name, over)
    return sc, build_nearfield(sc)


def _run(m, t_end, every=None, cb=None):
    nxt = m.time
    while m.time < t_end - 1e-12:
        m.step(min(m.max_dt(), t_end - m.time))
        if m.steps % 20 == 0:
            m.check()
        if cb is not None and m.time >= nxt:
            cb(m)
            nxt += every


def _pairs(m):
    from scipy.spatial import cKDTree
    P = m.particles
    n = P.n_used
    sel = (P.kind[:n] == K.FLUID) | (P.kind[:n] == K.BUFFER)
    pts = np.c_[P.S[K.X, :n][sel], P.S[K.Z, :n][sel]]
    d, _ = cKDTree(pts).query(pts, k=2)
    return d[:, 1] / m.dx


def _ledger(m, d0):
    d = m.diagnostics()
    P = m.particles
    n_mov = d["particles_fluid"] + d["particles_buffer"]
    n_mov0 = d0["particles_fluid"] + d0["particles_buffer"]
    out = {"created_minus_deleted": P.created - P.deleted - (d0["particles_created"] - d0["particles_deleted"]),
           "count_change": n_mov - n_mov0,
           "defect": d["volume"] - d0["volume"] - d["inflow_left"] - d["inflow_right"]}
    for s in ("left", "right"):
        crossed, flux = d[f"inflow_{s}"], d[f"boundary_flux_{s}"]
        out[s] = {"by_particles": crossed, "boundary_state_flux": flux,
                  "relative": (crossed - flux) / max(abs(flux), 1e-300),
                  "account_clipped": d.get(f"buffer_account_clipped_{s}", 0.0)}
    out["regimes"] = m.regimes()
    return out


def uniform(dx=0.02, duration=24.0):
    sc, m = _model("sph_uniform_channel", dx, duration)
    t_settle = 4.0
    rec = {"t": [], "vol": [], "eta_in": []}
    xs = m.xs
    inlet = (xs > 0) & (xs < 0.2)

    def cb(mm):
        if mm.time < t_settle:
            return
        c = mm.columns(xs)
        rec["t"].append(mm.time)
        rec["vol"].append(float(np.sum(c.depth) * (xs[1] - xs[0])))
        rec["eta_in"].append(c.eta[inlet])
    d0 = m.diagnostics()
    _run(m, sc.duration, 0.05, cb)
    vol = np.array(rec["vol"])
    eta_in = np.mean(np.array(rec["eta_in"]), axis=0)
    r = _pairs(m)
    return {"case": "uniform", "dx": m.dx, "volume_first_last_s": [float(vol[:20].mean()), float(vol[-20:].mean())],
            "volume_drift": float(vol[-20:].mean() / vol[:20].mean() - 1.0),
            "volume_range": float((vol.max() - vol.min()) / vol.mean()),
            "pair_min_dx": float(r.min()), "pair_p1_dx": float(np.percentile(r, 1)),
            "inlet_eta_mean_minus_level_over_dx": float((eta_in.mean() - 0.2) / m.dx),
            "inlet_eta_range_over_dx": float((eta_in.max() - eta_in.min()) / m.dx),
            "ledger": _ledger(m, d0), "steps": m.steps}


# a steady run's model, columns, time-mean surface, depth and discharge, ledger, wall seconds
Steady = namedtuple("Steady", "model xs eta depth q ledger wall")


def _steady(name, dx, duration, t_avg, start=None, extra=()):
    """Run scene ``name`` and average the columns over the last ``t_avg`` s.

    ``start`` = (surface(x), velocity(x)) replaces the scene's [initial] (the
    scene format has no steady start; ``cases.nearfield._surface`` is patched
    for the build only).
    """
    if start is None:
        sc, m = _model(name, dx, duration, extra)
    else:
        from unittest import mock
        import cases.nearfield as NF
        # cases.nearfield._surface(scene, density) -> (surface, velocity, kinematics)
        with mock.patch.object(NF, "_surface", lambda scene, density=1000.0: (*start, None)):
            sc, m = _model(name, dx, duration, extra)
    xs = m.xs
    acc = {"n": 0, "eta": 0.0, "q": 0.0}
    probe = {"t": [], "eta_1m": []}

    def cb(mm):
        c = mm.columns(xs)
        probe["t"].append(mm.time)
        probe["eta_1m"].append(float(np.interp(1.0, xs, c.eta)))
        if mm.time < sc.duration - t_avg:
            return
        acc["n"] += 1
        acc["eta"] = acc["eta"] + c.eta
        acc["q"] = acc["q"] + c.depth * c.u
    d0 = m.diagnostics()
    t0 = time.perf_counter()
    _run(m, sc.duration, 0.05, cb)
    eta = acc["eta"] / acc["n"]
    q = acc["q"] / acc["n"]
    m.probe = {k: np.array(v) for k, v in probe.items()}
    return Steady(m, xs, eta, eta - m.bed_at(xs), q, _ledger(m, d0), time.perf_counter() - t0)


def bump_subcritical(dx=0.025, duration=30.0, steady_start=1.0, t_avg=5.0, alpha=None):
    """Subcritical bump; ``steady_start`` 1: start from the analytic shallow-water state.

    The inlet (discharge: reflects +1) and the outlet (level: -1) make the
    channel a quarter-wave resonator (period 4 L / sqrt(g h) ~ 18-20 s) that
    nothing but viscosity damps. From the scene's start (level 0.5 m at
    0.5 m/s: the bump's 0.2 m displaced, 0.15 m^2/s over the crest) the
    seiche is still +-12 mm at x = 1 m after 20-30 s, and a 5 s average
    catches a quarter period of it: measured (dx = 2.5 cm) +10 mm upstream,
    +2 mm at the level outlet (its node), max 3.06 %, mean +1.46 %. From the
    analytic state (eta = z_b + h_ref, u = q / h_ref) only the lattice's own
    settling is left to ring.
    """
    ref_fn = (lambda x: bump_steady(np.asarray(x, float), 0.25, 0.5, G, center=5.0, half_width=2.0,
                                    height=0.2, x_end=10.0, regime="subcritical"))
    start = None
    if steady_start:
        bed = load_scene("sph_bump_subcritical").bed
        start = (lambda x: bed(np.asarray(x, float)) + ref_fn(x), lambda x: 0.25 / ref_fn(x))
    extra = [] if alpha is None else [("nearfield.viscosity", {"model": "artificial", "alpha": float(alpha)})]
    m, xs, eta, h, q, led, wall = _steady("sph_bump_subcritical", dx, duration, t_avg, start, extra)
    ref = ref_fn(xs)
    away = (xs > 4 * m.h) & (xs < 10.0 - 4 * m.h)
    err = (h - ref)[away] / ref[away]
    tp, e1 = m.probe["t"], m.probe["eta_1m"]
    late = tp >= duration - t_avg
    return {"case": "bump_subcritical", "dx": m.dx, "duration": duration, "steady_start": bool(steady_start),
            "t_avg": t_avg, "alpha": m.terms.alpha,
            "max_rel_depth_error": float(np.max(np.abs(err))), "mean_rel_depth_error": float(np.mean(err)),
            "x_of_max_error": float(xs[away][np.argmax(np.abs(err))]),
            "crest_eta": float(np.interp(5.0, xs, eta)), "crest_eta_ref": float(np.interp(5.0, xs, ref + m.bed_at(xs))),
            "q_mean": float(np.mean(q[away])), "q_max_dev": float(np.max(np.abs(q[away] / 0.25 - 1))),
            "q_max_dev_from_mean": float(np.max(np.abs(q[away] / np.mean(q[away]) - 1))),
            "seiche_eta_1m_range_avg_window": float(np.ptp(e1[late])),
            "seiche_eta_1m_range_after_5s": float(np.ptp(e1[tp >= 5.0])),
            "dsurf": [float(v) for v in m.sides.dsurf],
            "ledger": led, "wall_s": wall, "steps": m.steps}


# the from-rest pairs (q m^2/s, outlet m): the founding talk's, one within 5 cm of head above
# critical over the crest (q = 0.2, outlet 0.45: E - E_c = 2.0 cm) and one far from it
# (q = 0.15, outlet 0.5: 10.7 cm); ``bump_head_margin`` prints each margin
BUMP_PAIRS = ((0.25, 0.5), (0.2, 0.45), (0.15, 0.5))
BUMP = {"center": 5.0, "half_width": 2.0, "height": 0.2, "x_end": 10.0}


def bump_head_margin(q, outlet):
    """Specific head at the outlet less the critical head over the crest (m); > 0: subcritical."""
    hc = (q * q / G) ** (1.0 / 3.0)
    return outlet + q * q / (2.0 * G * outlet ** 2) - (1.5 * hc + BUMP["height"])


def seiche_period(q, outlet, n=2001):
    """Round trip of the channel's quarter-wave mode on the analytic steady state (s).

    The discharge inlet reflects a long wave with +1, the level outlet with -1:
    the fundamental's period is two round trips, 2 * int_0^L [1/(c+u) + 1/(c-u)] dx,
    and its overtones are odd multiples of its frequency, so a mean over this
    period removes the whole seiche whatever its amplitude.
    """
    x = np.linspace(0.0, BUMP["x_end"], n)
    h = bump_steady(x, q, outlet, G, regime="subcritical", **BUMP)
    c, u = np.sqrt(G * h), q / h
    f = 1.0 / (c + u) + 1.0 / (c - u)
    return float(2.0 * np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))


def bump_from_rest(q=0.25, outlet=0.5, dx=0.025):
    """The talk's bump from still water at the outlet level, no term named: the time-mean surface.

    The shipped scene with only the pair changed (``left``: discharge q ramped up
    over 1.5 ``seiche_period``, ``right.level``, ``initial.level`` = outlet,
    ``initial.velocity`` = 0) and the near field's default numerics. A sudden q
    rings the channel: from rest the surface 1 m from the inlet swung between
    0.46 and 0.63 m for the whole run (q = 0.25, dx = 5 cm), and the mean over a
    period was 7 % off behind the crest. The (1 - cos) ramp's dq/dt is a
    half-sine of 1.5 periods, with no spectrum at the mode's frequency or its
    odd harmonics; the mean is then taken over the next whole period. Error:
    (h - h_ref) / h_ref away from the buffers (4 h).
    """
    T = seiche_period(q, outlet)
    ramp = 1.5 * T
    duration = ramp + T
    extra = [("nearfield.left", {"type": "discharge", "q": float(q), "ramp": ramp}),
             ("nearfield.right", {"type": "level", "level": float(outlet)}),
             ("initial.level", float(outlet)), ("initial.velocity", 0.0)]
    m, xs, eta, h, qm, led, wall = _steady("sph_bump_subcritical", dx, duration, T, None, extra)
    ref = bump_steady(xs, q, outlet, G, regime="subcritical", **BUMP)
    away = (xs > 4 * m.h) & (xs < BUMP["x_end"] - 4 * m.h)
    err = (h - ref)[away] / ref[away]
    tp, e1 = m.probe["t"], m.probe["eta_1m"]
    late = tp >= duration - T
    return {"case": "bump_from_rest", "q": q, "outlet": outlet, "dx": m.dx,
            "head_margin_m": bump_head_margin(q, outlet), "seiche_period_s": T, "ramp_s": ramp,
            "duration": duration, "sound_speed": m.c0, "max_rel_depth_error": float(np.max(np.abs(err))),
            "mean_rel_depth_error": float(np.mean(err)),
            "x_of_max_error": float(xs[away][np.argmax(np.abs(err))]),
            "crest_rel_depth_error": float(np.interp(BUMP["center"], xs[away], err)),
            "eta_1m_range_averaged": float(np.ptp(e1[late])),
            "q_mean_over_q": float(np.mean(qm[away]) / q), "ledger_defect": led["defect"],
            "wall_s": wall, "steps": m.steps}


def bump_pairs(dx=0.025, pairs=BUMP_PAIRS, workers=2):
    """``bump_from_rest`` at each pair, ``workers`` at a time (one process and thread each)."""
    from . import run_parallel
    runs = run_parallel(bump_from_rest, [(q, o, dx) for q, o in pairs], workers)
    out = {"runs": runs}
    for (q, outlet), r in zip(pairs, runs):
        out[f"max_rel_depth_error_q{round(100 * q)}_h{round(100 * outlet)}"] = r["max_rel_depth_error"]
        print(json.dumps(r, default=float), flush=True)
    return out


def jump_positions(xs, eta):
    """(steepest rise, mid-height crossing) of a hydraulic jump in x in (5.2, 9.5) m.

    Steepest rise: the largest gradient of the 5-column running mean of eta; it
    marks the jump's toe, where a resolved jump rises fastest, and moves
    upstream as the resolution sharpens the toe. Mid-height: where eta first
    rises through halfway between its lowest value before the jump (the
    supercritical stream) and its highest after it (the subcritical side),
    the estimator of a smeared discontinuity's position (for the shallow-water
    solution both are the shock's x).
    """
    sel = (xs > 5.2) & (xs < 9.5)
    k = np.convolve(eta, np.ones(5) / 5, mode="same")
    grad = np.gradient(k, xs)
    x_steep = float(xs[sel][np.argmax(grad[sel])])
    i0 = np.flatnonzero(sel)[0]
    i_lo = i0 + int(np.argmin(np.where(sel & (xs < x_steep + 1e-12), k, np.inf)[i0:]))
    after = sel & (xs > xs[i_lo])
    mid = 0.5 * (k[i_lo] + np.max(k[after]))
    j = i_lo + int(np.argmax(k[i_lo:] >= mid))
    x_mid = float(np.interp(mid, [k[j - 1], k[j]], [xs[j - 1], xs[j]]))
    return x_steep, x_mid


def bump_shock(dx=0.02, duration=40.0, save=False):
    """The shock bump's steady jump; ``save``: also write its mean surface to bump_shock_dx*.npz."""
    m, xs, eta, h, q, led, wall = _steady("sph_bump_shock", dx, duration, 5.0)
    x_jump, x_mid = jump_positions(xs, eta)
    if save:
        np.savez(f"bump_shock_dx{dx:g}.npz", xs=xs, eta=eta, q=q)
    ref = bump_steady(xs, 0.18, 0.33, G, center=5.0, half_width=2.0, height=0.2, x_end=10.0,
                      regime="shock")
    away = (xs > 4 * m.h) & (xs < 10.0 - 4 * m.h)
    return {"case": "bump_shock", "dx": m.dx, "duration": duration, "x_jump": x_jump,
            "x_jump_error": x_jump - 6.666, "x_jump_mid_height": x_mid,
            "x_jump_mid_height_error": x_mid - 6.666, "q_mean": float(np.mean(q[away])),
            "depth_rel_error_median": float(np.median(np.abs(h - ref)[away] / ref[away])),
            "depth_rel_error_upstream_mean": _mean_rel(h, ref, (xs > 0.5) & (xs < 3.0)),
            "depth_rel_error_downstream_mean": _mean_rel(h, ref, (xs > 7.5) & (xs < 9.5)),
            "eta_outlet_line": float(np.interp(10.0 - 2 * m.h, xs, eta)),
            "dsurf": [float(v) for v in m.sides.dsurf], "h_measured": [float(v) for v in m.sides.hi],
            "u_measured": [float(v) for v in m.sides.ui], "h_b": [float(v) for v in m.sides.hb],
            "u_b": [float(v) for v in m.sides.ub],
            "ledger": led, "wall_s": wall, "steps": m.steps}


def _mean_rel(h, ref, sel):
    return float(np.mean((h - ref)[sel] / ref[sel]))


def _pulse_windows(t):
    """Masks of the sign test's windows at the gauges x = 3 m and x = 7 m: (incident, reflected) each.

    x = 3 m: the incident crest passes at 5 m / c (c = sqrt(g (h + a))), its tail
    2.5 m later plus 1.7 s; the reflection from there to 15 m / c + 1.5 s.
    x = 7 m: incident up to 0.5 s after its crest (from -2 m) passes, reflected the 3 s after.
    """
    c = math.sqrt(G * 0.22)
    t_split = (5.0 + 2.5) / c + 1.7
    t7 = 9.0 / c + 0.5
    return (t < t_split, (t >= t_split) & (t <= 15.0 / c + 1.5), t < t7, (t >= t7) & (t <= t7 + 3.0))


def _peak_ratio(e, inc, late):
    """The largest |e| of the ``late`` window, signed, over the incident window's peak."""
    r = e[late]
    return float(r[np.argmax(np.abs(r))] / np.max(e[inc]))


def _volume_ratio(t, e, inc, late):
    """The integral of e over the ``late`` window over that over the incident one."""
    wt = np.gradient(t)
    return float(np.sum((e * wt)[late]) / np.sum((e * wt)[inc]))


def pulse(kind, method="riemann", dx=0.02, duration=12.0, alpha=None, series=False):
    """Sign test: a solitary pulse a = 0.1 h from the left leaves through the right side ``kind``.

    ``kind`` "wall": the discharge scene with a plain wall on the right, the
    reference that the path from the gauges to the boundary and back costs.
    """
    extra = [("nearfield.right.method", method)] if method != "riemann" else []
    if kind == "wall":
        extra = [("nearfield.right", {"type": "wall"})]
    if alpha is not None:
        extra.append(("nearfield.viscosity", {"model": "artificial", "alpha": float(alpha)}))
    sc, m = _model(f"sph_pulse_{'discharge' if kind == 'wall' else kind}", dx, duration, extra)
    ts, es, us = [], [], []

    near = []

    def cb(mm):
        col = mm.columns(np.array([3.0, 7.0]))
        ts.append(mm.time)
        es.append(float(col.eta[0]))
        us.append(float(col.u[0]))
        near.append((float(col.eta[1]) - 0.2, float(col.u[1])))
    d0 = m.diagnostics()
    _run(m, sc.duration, 0.02, cb)
    t, e, u = np.array(ts), np.array(es) - 0.2, np.array(us)
    inc3, late3, inc7, late7 = _pulse_windows(t)
    inc = float(np.max(e[inc3]))
    ref = _peak_ratio(e, inc3, late3) * inc
    # by volume: the reflected pulse's integral over the same windows. A level side returns a
    # depression, which is no permanent form: it disperses into a train and its peak falls on
    # the way back (the SGN far field with an exact level side, same geometry: peak coefficient
    # -0.79 at x = 3 m, -0.95 at x = 7 m, volume -0.95), while its volume stays
    vol = _volume_ratio(t, e, inc3, late3)
    # the same windows on the linear characteristic split of the gauge, eta = eta_+ + eta_-,
    # eta_+- = (eta +- h0 u / c0) / 2: the left-going part alone is the reflection, free of
    # what the raw surface also holds there (the generator's trailing right-going waves,
    # a slow drift of the mean level), which at dx = 4 cm is 10-15 % of the incident peak
    c0 = math.sqrt(G * 0.2)
    e_p, e_m = 0.5 * (e + 0.2 * u / c0), 0.5 * (e - 0.2 * u / c0)
    inc_s = float(np.max(e_p[inc3]))
    late_m = e_m[late3]
    ref_s = float(late_m[np.argmax(np.abs(late_m))])
    # the same split at x = 7 m, 1 m from the boundary: the pulse's attenuation on the 10 m
    # round trip to x = 3 m (about 12 % at dx = 2 cm: a wall there gives ~0.88) drops out
    e7, u7 = np.array(near).T
    n_p, n_m = 0.5 * (e7 + 0.2 * u7 / c0), 0.5 * (e7 - 0.2 * u7 / c0)
    inc_n = float(np.max(n_p[inc7]))
    late_n = n_m[late7]
    ref_n = float(late_n[np.argmax(np.abs(late_n))])
    return {"case": f"pulse_{kind}", "method": method, "dx": m.dx, "incident": inc, "reflected": ref,
            "coefficient": ref / inc, "coefficient_volume": vol, "incident_split": inc_s, "reflected_split": ref_s,
            "coefficient_split": ref_s / inc_s, "incident_near": inc_n, "reflected_near": ref_n,
            "coefficient_near": ref_n / inc_n, "ledger": _ledger(m, d0), "steps": m.steps,
            **({"series": {"t": t, "eta3": e, "u3": u, "eta7": e7, "u7": u7}} if series else {})}


def pulse_sgn(kind, cells=1600):
    """The sign test's pulse in the dispersive far field (SGN, alpha = 1.159): what the side implies.

    Same depth, pulse, gauges and windows as ``pulse``; the channel runs from
    x = -8 m (open) to the side ``kind`` ("level" or "wall") at x = 8 m, dx = 1 cm.
    A 1D level side holds h exactly, so its coefficient by volume is the
    reference -1 less what leaves the window, and its peak coefficient shows
    what dispersion alone does to a returned depression on the way to a gauge.
    """
    from cases.build import build_farfield
    from cases.scene import validate
    right = {"type": "level", "level": 0.2} if kind == "level" else {"type": "wall"}
    sc = validate({"duration": 12.0, "bed": {"points": [[-8.0, 0.0]]},
                   "initial": {"level": 0.2, "solitary": {"amplitude": 0.02, "crest": -2.0}},
                   "farfield": {"x": [-8.0, 8.0], "cells": int(cells),
                                "dispersion": {"model": "sgn", "alpha": 1.159},
                                "left": {"type": "open"}, "right": right}},
                  name=f"pulse_sgn_{kind}")
    m = build_farfield(sc)
    ts, e3, e7 = [], [], []
    while m.time < sc.duration - 1e-12:
        m.step(min(m.max_dt(), sc.duration - m.time))
        e = m.eta_at(np.array([3.0, 7.0]))
        ts.append(m.time)
        e3.append(float(e[0]) - 0.2)
        e7.append(float(e[1]) - 0.2)
    t, e, e7 = np.array(ts), np.array(e3), np.array(e7)
    inc3, late3, inc7, late7 = _pulse_windows(t)
    return {"case": f"pulse_sgn_{kind}", "cells": int(cells),
            "coefficient": _peak_ratio(e, inc3, late3),
            "coefficient_volume": _volume_ratio(t, e, inc3, late3),
            "coefficient_near_raw": _peak_ratio(e7, inc7, late7)}


def throughput(dx=0.02, steps=600):
    steps = int(steps)
    out = {"case": "throughput", "dx": dx}
    for label, extra in (("open", []), ("closed", [("nearfield.left", {"type": "wall"}),
                                                   ("nearfield.right", {"type": "wall"})])):
        sc, m = _model("sph_uniform_channel", dx, None, extra)
        for _ in range(50):
            m.step(m.max_dt())
        t0 = time.perf_counter()
        for _ in range(steps):
            m.step(m.max_dt())
        dt = time.perf_counter() - t0
        n = m.diagnostics()["particles_fluid"]
        out[label] = {"s_per_step": dt / steps, "fluid": n, "us_per_fluid_particle_step": 1e6 * dt / steps / n}
    out["open_over_closed"] = out["open"]["us_per_fluid_particle_step"] / out["closed"]["us_per_fluid_particle_step"]
    return out


CASES = {"uniform": uniform, "bump_subcritical": bump_subcritical, "bump_from_rest": bump_from_rest,
         "bump_pairs": bump_pairs,
         "bump_shock": lambda *a: bump_shock(*a, save=True), "throughput": throughput}
CASES["pulse_wall"] = lambda *a: pulse("wall", "riemann", *a)
CASES["pulse_sgn_level"] = lambda *a: pulse_sgn("level", *map(int, a))
CASES["pulse_sgn_wall"] = lambda *a: pulse_sgn("wall", *map(int, a))
for _k in ("open", "level", "discharge"):
    CASES[f"pulse_{_k}"] = (lambda k: lambda *a: pulse(k, "riemann", *a))(_k)
    CASES[f"pulse_{_k}_imposed"] = (lambda k: lambda *a: pulse(k, "imposed", *a))(_k)

def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in CASES:
        sys.exit(f"give a case: {', '.join(CASES)}")
    args = [float(a) for a in argv[1:]]
    t0 = time.perf_counter()
    res = CASES[argv[0]](*args)
    res["wall_total_s"] = time.perf_counter() - t0
    print(json.dumps(res, default=float))


if __name__ == "__main__":
    main()
