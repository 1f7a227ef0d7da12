"""Errors of a finished run against the reference its scene declares ([reference]).

``evaluate(scene, model, summary)`` returns a dict for ``summary.json``:

- ``bump``: steady flow over the scene's single bump (Bernoulli, critical flow
  at the crest and the conjugate-depth jump where they apply), with q from the
  discharge side and the outlet depth from the level side: L1(h) or max|h - h_exact|,
  and for a shock the jump position (steepest descent of h downstream of the crest).
- ``ritter`` / ``stoker``: the dam-break solutions at the final time from [initial.dam].
- ``lake_at_rest``: max |u| and max |eta - level| over wet cells.
- ``runup_synolakis``: the run's maximum runup against 2.831 sqrt(cot) (H/d)^(5/4) d.

L1 is the mean absolute error over the channel, sum |e| dx / length (m).
"""
import math

import numpy as np

from . import references as ref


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


def evaluate(scene, model, summary):
    kind = scene.reference["analytic"]
    norm = scene.reference["norm"]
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
    elif kind == "runup_synolakis":
        sol = scene.initial.solitary
        d = scene.initial.level - float(scene.bed(sol.crest))
        zb = model.bed
        slope = float(np.max(np.abs(np.diff(zb)))) / dx
        r_ex = ref.synolakis_runup(sol.amplitude / d, 1.0 / slope) * d
        out["runup_exact"] = r_ex
        out["cot_beta"] = 1.0 / slope
        if "runup_max" in summary:
            out["runup_max"] = summary["runup_max"]
            out["runup_relative_error"] = summary["runup_max"] / r_ex - 1.0
    return out
