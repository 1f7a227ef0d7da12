"""Errors of a finished run against the reference its scene declares ([reference]).

``evaluate(scene, model, summary)`` returns a dict for ``summary.json``:

- ``bump``: steady flow over the scene's single bump (Bernoulli, critical flow
  at the crest and the conjugate-depth jump where they apply), with q from the
  discharge side and the outlet depth from the level side: L1(h) or max|h - h_exact|,
  and for a shock the jump position (steepest descent of h downstream of the crest).
- ``ritter`` / ``stoker``: the dam-break solutions at the final time from [initial.dam].
- ``lake_at_rest``: max |u| and max |eta - level| over wet cells.
- ``runup_synolakis``: the run's maximum runup against 2.831 sqrt(cot) (H/d)^(5/4) d.
- ``solitary``: max |eta - eta_exact| / a for the initial SGN solitary wave
  translated at its speed sqrt(g (d + a)) (exact for SGN with alpha = 1).
- ``airy``: for a sine wave boundary and two gauges, the phase speed from the
  phase difference of the forcing harmonic between the gauges over the last
  periods, against Airy's omega^2 = g k tanh(kh), and the amplitude at each gauge.
- data ``beji_battjes_1993``: per-gauge RMS error over the laboratory window
  (t = 33..39 s), normalised by the incident wave height, after one time shift
  fitted on WG4 and applied to all gauges.
- data ``synolakis_1987_runup``: the maximum runup against the laboratory R/d
  of the runs nearest the scene's H/d.

L1 is the mean absolute error over the channel, sum |e| dx / length (m).
"""
import math
from pathlib import Path

import numpy as np

from . import references as ref


def _extents(scene):
    return [tuple(e) for e in (scene.farfield.x if scene.farfield is not None else None,
                               scene.nearfield["x"] if scene.nearfield is not None else None)
            if e is not None]


def _norm(err, dx, length, norm):
    if norm == "max":
        return float(np.max(np.abs(err)))
    return float(np.sum(np.abs(err)) * dx / length)


def bump_reference(scene, x):
    far = scene.farfield
    if len(scene.bed.bumps) != 1:
        raise ValueError("reference 'bump' needs exactly one bed bump")
    b = scene.bed.bumps[0]
    sides = {far.left.type: far.left, far.right.type: far.right}
    if "discharge" not in sides:
        raise ValueError("reference 'bump' needs a discharge side")
    q = abs(sides["discharge"].q)
    h_out = None
    if "level" in sides:
        h_out = sides["level"].level - float(scene.bed(far.x[1]))
    return ref.bump_steady(x, q, h_out, g=scene.gravity, center=b.center,
                           half_width=b.half_width, height=b.height, x_end=far.x[1]), q, h_out, b


def reference_problem(scene):
    """Why the scene's [reference] cannot be scored on it (one line naming the key), or None.

    Checked when the scene is read, before anything runs: each reference needs the model it
    scores, the initial state and sides it is the solution of, and its gauges where it reads them.
    """
    r = scene.reference
    kind = r.get("analytic") or r.get("data")
    key = f"reference.{'analytic' if 'analytic' in r else 'data'} = {kind!r}"
    far, near, ini = scene.farfield, scene.nearfield, scene.initial
    dam = ini.dam

    def dry_right():
        return dam.right_level <= float(scene.bed(np.array([dam.x]))[0])

    def shoreline():
        xs = np.linspace(min(e[0] for e in _extents(scene)), max(e[1] for e in _extents(scene)), 2001)
        wet = ini.level - scene.bed(xs) > 0 if dam is None else None
        return wet is not None and bool(np.any(wet) and not np.all(wet))

    needs_far = kind in ("bump", "ritter", "stoker", "lake_at_rest", "solitary", "airy",
                         "beji_battjes_1993")
    if needs_far and far is None:
        return f"{key}: scores the far field, and this scene has no [farfield]"
    if kind in ("ritter", "stoker") and dam is None:
        return f"{key}: the dam-break solution needs initial.dam"
    if kind == "ritter" and not dry_right():
        return (f"{key}: Ritter's solution is the dry-bed dam break; initial.dam.right_level = "
                f"{dam.right_level:g} leaves water downstream (use analytic = \"stoker\")")
    if kind == "stoker" and dry_right():
        return (f"{key}: Stoker's solution is the wet-bed dam break; the downstream side is dry "
                f"(use analytic = \"ritter\")")
    if kind == "bump":
        if len(scene.bed.bumps) != 1:
            return f"{key}: needs exactly one bed bump (bed.bumps), found {len(scene.bed.bumps)}"
        if "discharge" not in (far.left.type, far.right.type):
            return f"{key}: needs a discharge side in [farfield] (the steady state's q)"
    if kind in ("solitary", "runup_synolakis", "synolakis_1987_runup") and ini.solitary is None:
        return f"{key}: needs initial.solitary (the wave it scores)"
    if kind in ("runup_synolakis", "synolakis_1987_runup") and not shoreline():
        return f"{key}: scores a runup, and the still water meets no beach in the scene"
    if kind == "airy":
        if "wave" not in (far.left.type, far.right.type) or \
                (far.left.wave or far.right.wave or {}).get("kind") != "sine":
            return f"{key}: needs a sine wave side in [farfield]"
        if len(scene.output.gauges) < 2:
            return f"{key}: reads the phase speed between two gauges; output.gauges has " \
                   f"{len(scene.output.gauges)}"
    if kind == "koshizuka_oka_1996":
        if near is None or dam is None or not near["x"][0] < dam.x < near["x"][1] or not dry_right():
            return f"{key}: scores the surge front of a dam break on a dry bed inside [nearfield]"
    if kind == "beji_battjes_1993":
        if "wave" not in (far.left.type, far.right.type):
            return f"{key}: needs the wave side of the flume in [farfield]"
        data = ref.load_beji_battjes()
        gx = np.asarray(scene.output.gauges, float)
        for n in sorted(data, key=lambda n: data[n]["x"]):
            x = data[n]["x"]
            if gx.size == 0 or np.min(np.abs(gx - x)) > far.dx:
                return (f"output.gauges: {key} reads gauge {n} at x = {x:g} m, and no gauge stands "
                        f"within a cell ({far.dx:g} m) of it; add {x:g}")
    return None


def evaluate(scene, model, summary, series=None, out_dir=None):
    """Error against the scene's reference; ``series`` = (xs, t, eta) of the gauges or None.

    ``out_dir`` is the run folder (references that read the snapshots, e.g. the
    near field's surge front).
    """
    if "data" in scene.reference:
        return evaluate_data(scene, model, summary, series, out_dir)
    kind = scene.reference["analytic"]
    norm = scene.reference["norm"]
    model = getattr(model, "far", model)  # a coupled run: the far field's fields
    far = scene.farfield
    length = far.x[1] - far.x[0]
    x = model.x
    dx = model.dx
    g = scene.gravity
    out = {"reference": kind, "norm": norm, "time": model.time}
    if kind == "bump":
        h_ex, q, h_out, b = bump_reference(scene, x)
        out[f"{norm}_h"] = _norm(model.h - h_ex, dx, length, norm)
        if h_out is not None:
            try:
                xs = ref.bump_shock_position(q, h_out, g=g, center=b.center,
                                             half_width=b.half_width, height=b.height)
            except ValueError:
                xs = None
            if xs is not None and b.center < xs < far.x[1]:
                down = x > b.center
                i = int(np.argmax(np.where(down[1:], np.diff(model.h), -np.inf)))
                x_num = 0.5 * (x[i] + x[i + 1])
                out["shock_x"] = x_num
                out["shock_x_exact"] = xs
                out["shock_offset_cells"] = (x_num - xs) / dx
    elif kind in ("ritter", "stoker"):
        dam = scene.initial.dam
        hl = dam.left_level - float(scene.bed(dam.x))
        if kind == "ritter":
            h_ex, u_ex = ref.ritter(x, model.time, hl, dam.x, g=g)
        else:
            hr = dam.right_level - float(scene.bed(dam.x))
            h_ex, u_ex = ref.stoker(x, model.time, hl, hr, dam.x, g=g)
        out[f"{norm}_h"] = _norm(model.h - h_ex, dx, length, norm)
        out[f"{norm}_u"] = _norm(np.where(h_ex > 1e-3, model.u - u_ex, 0.0), dx, length, norm)
    elif kind == "lake_at_rest":
        wet = model.h > far.dry_depth
        out["max_abs_u"] = float(np.max(np.abs(model.u)))
        out["max_abs_eta_minus_level"] = float(np.max(np.abs(np.where(
            wet, model.eta - scene.initial.level, 0.0))))
    elif kind in ("solitary", "airy"):
        out.update(evaluate_analytic_extra(scene, model, kind, series))
    elif kind == "runup_synolakis":
        sol = scene.initial.solitary
        d = scene.initial.level - float(scene.bed(sol.crest))
        # the beach slope from the scene's bed (the far field, the near field or both)
        x0 = min(e[0] for e in _extents(scene))
        x1 = max(e[1] for e in _extents(scene))
        xs = np.linspace(x0, x1, 20001)
        slope = float(np.max(np.abs(np.diff(scene.bed(xs))))) / (xs[1] - xs[0])
        r_ex = ref.synolakis_runup(sol.amplitude / d, 1.0 / slope) * d
        out["runup_exact"] = r_ex
        out["cot_beta"] = 1.0 / slope
        if "runup_max" in summary:
            out["runup_max"] = summary["runup_max"]
            out["runup_relative_error"] = summary["runup_max"] / r_ex - 1.0
            for rule, r in _other_rules(summary):
                out[f"runup_relative_error_{rule}"] = r / r_ex - 1.0
    return out


def _other_rules(summary):
    """[(rule, runup)] of the shoreline rules besides the primary (the particles' pair and film)."""
    primary = summary.get("runup_rule")
    return [(k, v["max"]) for k, v in summary.get("runup_by_rule", {}).items() if k != primary]


def _harmonic(t, eta, omega):
    """Complex amplitude of the component at omega over the window t (least squares)."""
    a = np.column_stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(a, eta, rcond=None)
    return complex(coef[0], -coef[1])


def airy_phase_speed(scene, series, periods=6):
    """Phase speed and amplitudes of the forcing harmonic between the first two gauges."""
    from .effects import airy_kh
    far = scene.farfield
    spec = far.left if far.left.type == "wave" else far.right
    if spec.type != "wave" or spec.wave["kind"] != "sine":
        raise ValueError("reference 'airy' needs a sine wave boundary")
    xs, t, eta = series
    if len(xs) < 2:
        raise ValueError("reference 'airy' needs two gauges")
    period = spec.wave["period"]
    omega = 2 * math.pi / period
    xb = far.x[0] if spec is far.left else far.x[1]
    d = scene.initial.level - float(scene.bed(xb))
    kh = airy_kh(period, d, scene.gravity)
    k = kh / d
    sel = t >= t[-1] - periods * period
    z = [_harmonic(t[sel], eta[sel, j] - scene.initial.level, omega) for j in range(2)]
    dist = abs(xs[1] - xs[0])
    dphi = (np.angle(z[0]) - np.angle(z[1])) * (1 if xs[1] > xs[0] else -1)
    if spec is far.right:
        dphi = -dphi
    m = round((k * dist - dphi) / (2 * math.pi))
    k_num = (dphi + 2 * math.pi * m) / dist
    c_num = omega / k_num
    c_airy = omega / k
    a = spec.wave["amplitude"]
    return {"kh": kh, "phase_speed": c_num, "phase_speed_airy": c_airy,
            "phase_speed_error": c_num / c_airy - 1.0,
            "amplitude_ratio": [abs(zz) / a for zz in z]}


def evaluate_analytic_extra(scene, model, kind, series):
    if kind == "solitary":
        sol = scene.initial.solitary
        d = scene.initial.level - float(scene.bed(sol.crest))
        eta_ex, _ = ref.sgn_solitary(model.x, sol.amplitude, d, sol.crest, t=model.time,
                                     g=scene.gravity)
        err = model.eta - scene.initial.level - eta_ex
        return {"max_error_over_a": float(np.max(np.abs(err))) / sol.amplitude,
                "L1_eta": float(np.mean(np.abs(err)))}
    if kind == "airy":
        return airy_phase_speed(scene, series)
    raise ValueError(kind)


def surge_front(scene, out_dir):
    """Front of a collapsing column from the particle snapshots: (T, Z, a).

    The front is the foremost fluid particle; a is the column width (dam x minus
    the left end), T = t sqrt(2 g / a), Z = (x_front - x_left) / a.
    """
    import xarray as xr
    x0 = scene.nearfield["x"][0]
    a = scene.initial.dam.x - x0
    with xr.open_dataset(Path(out_dir) / "nearfield.nc", decode_times=False) as ds:
        t = ds["time"].values
        fluid = ds["pkind"].values == 0
        front = np.nanmax(np.where(fluid, ds["px"].values, np.nan), axis=1)
    return t * math.sqrt(2 * scene.gravity / a), (front - x0) / a, a


def evaluate_data(scene, model, summary, series, out_dir=None):
    kind = scene.reference["data"]
    out = {"reference": kind}
    if kind == "koshizuka_oka_1996":
        T, Z, a = surge_front(scene, out_dir)
        tank = (scene.nearfield["x"][1] - scene.nearfield["x"][0]) / a
        exp, mps = ref.load_koshizuka_oka()
        for name, data in (("experiment", exp), ("mps", mps)):
            # over the measured range, while the front is clear of the far wall
            ok = (data[:, 0] >= max(T[0], 0.3)) & (data[:, 0] <= T[-1])
            z = np.interp(data[ok, 0], T, Z)
            ok2 = z < tank - 0.05
            rel = z[ok2] / data[ok, 1][ok2] - 1.0
            out[f"front_max_relative_error_{name}"] = float(np.max(np.abs(rel))) if rel.size else None
            out[f"front_mean_relative_error_{name}"] = float(np.mean(rel)) if rel.size else None
        out["front_max_relative_error"] = out["front_max_relative_error_experiment"]
        return out
    if kind == "synolakis_1987_runup":
        sol = scene.initial.solitary
        d = scene.initial.level - float(scene.bed(sol.crest))
        lab = ref.load_lab_runup()
        hd = sol.amplitude / d
        near = np.argsort(np.abs(lab[:, 0] - hd))[:3]
        r_lab = float(np.mean(lab[near, 1]))
        out.update({"H_over_d": hd, "R_over_d_lab": r_lab,
                    "R_over_d_lab_runs": lab[near, :2].tolist()})
        if "runup_max" in summary:
            out["R_over_d"] = summary["runup_max"] / d
            out["relative_error"] = summary["runup_max"] / d / r_lab - 1.0
            for rule, r in _other_rules(summary):
                out[f"R_over_d_{rule}"] = r / d
        return out
    if kind == "beji_battjes_1993":
        xs, t, eta = series
        data = ref.load_beji_battjes()
        level = scene.initial.level
        names = sorted(data, key=lambda n: data[n]["x"])
        # incident height: that of a sine with the measured RMS at WG4
        height = 2.0 * math.sqrt(2.0) * float(np.std(data[names[0]]["eta"]))
        # one time shift for all gauges, fitted on the first (WG4)
        g4 = names[0]
        j4 = int(np.argmin(np.abs(np.asarray(xs) - data[g4]["x"])))
        t4, e4 = data[g4]["t"], data[g4]["eta"]

        def rms(shift, j, td, ed):
            m = np.interp(td - shift, t, eta[:, j] - level)
            return float(np.sqrt(np.mean((m - ed) ** 2)))

        shifts = np.linspace(-1.0, 1.0, 2001)
        best = shifts[int(np.argmin([rms(s, j4, t4, e4) for s in shifts]))]
        table = {}
        for n in names:
            j = int(np.argmin(np.abs(np.asarray(xs) - data[n]["x"])))
            table[n] = {"x": data[n]["x"],
                        "rms_over_H": rms(best, j, data[n]["t"], data[n]["eta"]) / height}
        out.update({"time_shift": float(best), "incident_height": height, "gauges": table})
        return out
    raise ValueError(kind)
