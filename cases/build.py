"""Build only the models and terms a scene asks for, in their initial state."""

import numpy as np

from waves1d import (BreakingEtaOverH, Discharge, DispersionSGN, External, FrictionManning,
                     Level, Open, ShallowWater1D, Wall, Wave)

from waves1d.terms import solitary_wave

from .errors import SceneError
from .nearfield import build_nearfield, settings
from .scene import _check_coupling


def initial_depth(scene, x):
    """Depth h (m) and velocity u (m/s) at positions x from [initial] (before any solitary wave)."""
    zb = scene.bed(x)
    ini = scene.initial
    if ini.dam is not None:
        level = np.where(x < ini.dam.x, ini.dam.left_level, ini.dam.right_level)
    else:
        level = np.full_like(x, ini.level)
    h = np.maximum(level - zb, 0.0)
    u = np.where(h > 0.0, ini.velocity, 0.0)
    return h, u


def _boundary(spec):
    if spec.type == "wall":
        return Wall()
    if spec.type == "open":
        return Open()
    if spec.type == "discharge":
        return Discharge(spec.q, float("nan") if spec.level is None else spec.level,
                         ramp=spec.ramp or 0.0)
    if spec.type == "level":
        return Level(spec.level)
    if spec.type == "nearfield":
        return External()
    if spec.type == "wave":
        w = spec.wave
        return Wave(w["kind"], w["amplitude"], crest=w.get("crest", float("nan")),
                    period=w.get("period", float("nan")), zero_mean_flux=w.get("zero_mean_flux", False),
                    ramp=w.get("ramp", 0.0), level=w.get("level", float("nan")))
    raise SceneError(f"boundary type {spec.type!r}: not available for the far field in this version")


def build_farfield(scene):
    far = scene.farfield
    dispersion = breaking = None
    if far.dispersion is not None:
        dispersion = DispersionSGN(far.dispersion["alpha"], far.dispersion["solver"],
                                   far.dispersion.get("taper"))
    if far.breaking is not None:
        level = scene.initial.level if scene.initial.level is not None else 0.0
        breaking = BreakingEtaOverH(far.breaking["eta_over_h"], far.breaking["slope"], level)
    friction = None
    if far.friction is not None:
        friction = FrictionManning(far.friction["n"])
    model = ShallowWater1D(far.x[0], far.x[1], far.cells, bed=scene.bed, gravity=scene.gravity,
                           cfl=far.cfl, left=_boundary(far.left), right=_boundary(far.right),
                           friction=friction, limiter=far.limiter, flux=far.flux,
                           order=far.order, dry_depth=far.dry_depth, dispersion=dispersion,
                           breaking=breaking)
    h, u = initial_depth(scene, model.x)
    for side, spec, i in (("left", far.left, 0), ("right", far.right, -1)):
        # the wave rides on the depth of the boundary cell: it must be wet
        if spec.type == "wave" and not spec.wave["amplitude"] <= 2.0 * h[i]:
            raise SceneError(f"farfield.{side}.wave.amplitude = {spec.wave['amplitude']:g}: more "
                             f"than twice the depth {h[i]:g} m of the boundary cell at "
                             f"x = {model.x[i]:g} at t = 0")
    sol = scene.initial.solitary
    if sol is not None:
        d = float(np.interp(sol.crest, model.x, h))
        # the depth of the cells around the crest, and the still depth exactly at it
        d_min = min(d, scene.initial.level_at(sol.crest) - float(scene.bed(sol.crest)))
        if d_min <= 0.0:
            raise SceneError(f"initial.solitary.crest = {sol.crest:g}: the bed is dry there")
        if sol.amplitude > 2.0 * d_min:
            raise SceneError(f"initial.solitary.amplitude = {sol.amplitude:g}: more than twice "
                             f"the still depth {d_min:g} m at the crest")
        eta, us = solitary_wave(model.x, sol.amplitude, d, sol.crest, scene.gravity)
        wet = h > 0.0
        u = np.where(wet, u + us, u)
        h = np.where(wet, h + eta, h)
    model.set_state(h, u)
    return model


def build_coupled(scene):
    """The far field and the near field of a coupled scene, joined by a ``coupling.Coupler``."""
    from coupling.coupler import Coupler
    far_side, near_side = _check_coupling(scene.farfield, scene.nearfield)
    sol = scene.initial.solitary
    if sol is not None:
        x0, x1 = scene.farfield.x
        if not x0 <= sol.crest <= x1:
            raise SceneError(f"initial.solitary.crest = {sol.crest:g}: in a coupled scene the "
                             f"wave starts in the far field, x in [{x0:g}, {x1:g}]")
    far = build_farfield(scene)
    near = build_nearfield(scene)
    if sol is not None:
        xi = scene.farfield.x[1] if far_side == "right" else scene.farfield.x[0]
        eta_i, _ = solitary_wave(np.array([xi]), sol.amplitude,
                                 max(float(scene.initial.level_at(sol.crest) - scene.bed(sol.crest)),
                                     1e-12), sol.crest, scene.gravity)
        if eta_i[0] > 1e-3 * sol.amplitude:
            raise SceneError(f"initial.solitary.crest = {sol.crest:g}: the wave reaches the "
                             f"interface x = {xi:g} at t = 0 ({eta_i[0]:.3g} m of "
                             f"{sol.amplitude:g}); start it further from the near field (its "
                             f"surface there must be below 0.1 % of the amplitude)")
    side = settings(scene)[near_side]
    return Coupler(far, near, far_side=1 if far_side == "right" else 0,
                   near_side=0 if near_side == "left" else 1, gravity=scene.gravity,
                   profile=side.get("profile", "uniform"), datum=side.get("datum", "reading"))


def prepare(model, scene):
    """What a fresh run does to the built model before t = 0: settle the near field (``nearfield.settle``).

    Kept out of ``build`` so that building (``wavecouple check``, the fuzz
    corpus, studies' set-up) stays instant; the run loop calls it on a fresh
    start (a resumed run's checkpoint holds the settled state).
    """
    if scene.nearfield is None:
        return model
    settle = settings(scene)["settle"]
    if settle > 0.0:
        if scene.farfield is not None:
            model.settle_near(settle)
        else:
            model.settle(settle)
    return model


def build(scene):
    """The model a scene runs: the far field, the near field, or the two coupled."""
    if scene.nearfield is not None and scene.farfield is not None:
        return build_coupled(scene)
    if scene.nearfield is not None:
            return build_nearfield(scene)
    return build_farfield(scene)
