"""Which effects a scene calls for, read from its numbers (``wavecouple check``).

From the waves a scene generates (an initial solitary wave, a wave boundary)
and its bathymetry, compute the dimensionless numbers that decide which terms
matter and say which the scene has, lacks (and what that costs) or could drop:

- kh (k from the linear dispersion relation of Airy, omega^2 = g k tanh(kh)):
  the phase speed of plain shallow water, sqrt(g h), is too fast by
  sqrt(kh / tanh(kh)) - 1 (14.6 % at kh = 1).
- a/h, the nonlinearity, and the Ursell number U = a L^2 / h^3 (> ~ 26 : the
  wave steepens and nonlinear shallow-water behaviour dominates; << 1 : linear).
- the Froude number u / sqrt(g h) of the imposed flows.
- breaking: a/h > 0.78 (McCowan 1894) at the shallowest wet point after
  Green's-law shoaling a ~ h^(-1/4); for a solitary wave on a plane beach
  of slope 1:cot, breaking when H/d > 0.8183 cot^(-10/9) (Synolakis 1987,
  J. Fluid Mech. 185, doi:10.1017/S002211208700329X).
"""
import math

import numpy as np


def airy_kh(period, depth, g):
    """kh from omega^2 = g k tanh(k h) (Newton from the shallow-water guess)."""
    omega = 2.0 * math.pi / period
    k = omega / math.sqrt(g * depth)
    for _ in range(50):
        f = g * k * math.tanh(k * depth) - omega ** 2
        # sech^2(kh) underflows to 0 in deep water (cosh overflows beyond kh ~ 710)
        sech2 = 1.0 / math.cosh(k * depth) ** 2 if k * depth < 300.0 else 0.0
        df = g * math.tanh(k * depth) + g * k * depth * sech2
        k_new = k - f / df
        if abs(k_new - k) < 1e-14 * k:
            k = k_new
            break
        k = k_new
    return k * depth


def swe_phase_error(kh):
    """Relative phase-speed error of plain shallow water against Airy at kh."""
    return math.sqrt(kh / math.tanh(kh)) - 1.0 if kh > 0 else 0.0


def _waves(scene):
    """(label, amplitude, kh at the generation depth, depth, wavelength) of each wave."""
    g = scene.gravity
    out = []
    ini = scene.initial
    far = scene.farfield
    if ini.solitary is not None:
        d = ini.level_at(ini.solitary.crest) - float(scene.bed(ini.solitary.crest))
        a = ini.solitary.amplitude
        k = math.sqrt(3 * a / (4 * d ** 2 * (d + a)))
        # effective wavelength of a solitary wave: the width holding 95 % of its mass
        lam = 2 * math.atanh(0.95) / k
        out.append(("initial solitary wave", a, 2 * math.pi / lam * d, d, lam))
    if far is not None:
        for side in ("left", "right"):
            spec = getattr(far, side)
            if spec.type != "wave":
                continue
            xb = far.x[0] if side == "left" else far.x[1]
            d = ini.level_at(xb) - float(scene.bed(xb))
            a = spec.wave["amplitude"]
            if spec.wave["kind"] in ("sine", "cnoidal"):
                kh = airy_kh(spec.wave["period"], d, g)
                lam = 2 * math.pi * d / kh
            else:
                k = math.sqrt(3 * a / (4 * d ** 2 * (d + a)))
                lam = 2 * math.atanh(0.95) / k
                kh = 2 * math.pi / lam * d
            out.append((f"{side} wave boundary ({spec.wave['kind']})", a, kh, d, lam))
    return out


def report(scene, model):
    """Lines of text: the numbers, and the terms needed, lacking or droppable (each model of the scene)."""
    if scene.farfield is None:
        return report_nearfield(scene, model)
    if scene.nearfield is not None:  # coupled: both models' reports
        return _report_farfield(scene, model.far) + [""] + report_nearfield(scene, model.near)
    return _report_farfield(scene, model)


def _report_farfield(scene, model):
    lines = ["effects this scene calls for:"]
    far = scene.farfield
    h = model.h
    wet = h > scene.output.wet_depth
    has_disp = far.dispersion is not None
    has_fric = far.friction is not None
    needs_disp = False
    waves = _waves(scene)
    if not waves:
        lines.append("  no waves are generated (no solitary wave, no wave boundary): "
                     "dispersion would change nothing")
    slope = _beach_slope(scene, model)
    # shallowest point on the waves' path: over a bar or shelf, not in the swash
    h_min = float(h[wet].min()) if np.any(wet) and slope is None else None
    breaks = False
    for label, a, kh, d, lam in waves:
        err = swe_phase_error(kh)
        ursell = a * lam ** 2 / d ** 3
        lines.append(f"  {label}: a = {a:g} m on h = {d:g} m: a/h = {a / d:.3g}, kh = {kh:.3g}, "
                     f"wavelength {lam:.3g} m, Ursell {ursell:.3g}")
        if h_min is not None and h_min < d:
            kh_s = kh * (h_min / d) ** 0.5  # shallow-water scaling of k h at fixed period
            a_s = a * (d / h_min) ** 0.25  # Green's law
            lines.append(f"    at the shallowest point (h = {h_min:.3g} m): kh ~ {kh_s:.3g}, "
                         f"a/h ~ {a_s / h_min:.3g} (Green's law)")
            if a_s / h_min > 0.78:
                breaks = True
                lines.append("    breaks there: a/h > 0.78 (McCowan 1894)")
        if err > 0.01:
            needs_disp = True
            lines.append(f"    dispersion matters: shallow water makes the phase speed "
                         f"{100 * err:.3g} % too fast at kh = {kh:.3g}")
        else:
            lines.append(f"    shallow water is within {100 * err:.2g} % of the Airy phase speed")
        if ursell > 26 and a / d > 0.05:
            lines.append("    strongly nonlinear (Ursell > 26): the wave steepens; "
                         "a nonlinear model is required")
        if a / d > 0.78:
            breaks = True
            lines.append(f"    a/h = {a / d:.3g} > 0.78: the wave breaks at once (McCowan 1894)")
        if slope is not None:
            if "solitary" in label:
                crit = 0.8183 * slope ** (-10.0 / 9.0)
                if a / d > crit:
                    breaks = True
                    lines.append(f"    beach 1:{slope:.4g}: breaks on the beach (H/d = {a / d:.3g} > "
                                 f"{crit:.3g}, Synolakis 1987)")
                else:
                    lines.append(f"    beach 1:{slope:.4g}: does not break (H/d = {a / d:.3g} <= "
                                 f"{crit:.3g}, Synolakis 1987); analytic runup R/d = "
                                 f"{2.831 * math.sqrt(slope) * (a / d) ** 1.25:.3g}")
            else:
                xi = (1.0 / slope) / math.sqrt(2 * a / lam)  # surf similarity (Battjes 1974)
                breaks = breaks or xi < 2.3
                lines.append(f"    beach 1:{slope:.4g}: surf similarity {xi:.3g} "
                             f"({'breaks' if xi < 2.3 else 'surges without breaking'}, Battjes 1974)")
    dam = scene.initial.dam
    if dam is not None and dam.left_level != dam.right_level:
        breaks = True
        lines.append(f"  dam break at x = {dam.x:g} m: a bore forms (a breaking front)")
    fr = _froude(scene, model)
    if fr is not None:
        lines.append(f"  imposed flow: Froude number {fr:.3g} at the boundary "
                     f"({'supercritical' if fr > 1 else 'subcritical'})")
    lines.append("terms:")
    if has_disp:
        lines.append("  dispersion: present" + ("" if needs_disp else
                     " but could be dropped: the waves are long enough for shallow water"))
    else:
        lines.append("  dispersion: absent" + (" - LACKING: see the phase-speed error above; "
                     "add [farfield.dispersion]" if needs_disp else " (not needed)"))
    if has_fric:
        lines.append(f"  friction: Manning n = {far.friction['n']:g}"
                     + (" (n = 0: the term costs time for no change; drop it)"
                        if far.friction["n"] == 0 else ""))
    else:
        lines.append("  friction: absent (never evaluated); add [farfield.friction] for bed losses")
    if far.breaking is not None:
        lines.append("  breaking: switch present" + ("" if breaks else
                     " but no wave breaks here: it could be dropped"))
    elif has_disp and breaks:
        lines.append("  breaking: LACKING - the wave breaks (or a bore forms) and the dispersive terms "
                     "will keep acting in it, with spikes and energy gain at the front; add "
                     "[farfield.breaking]")
    else:
        lines.append("  breaking: no switch" + (" (plain shallow water breaks as a bore by itself)"
                                                 if breaks else " (no wave breaks)"))
    return lines + _farfield_numerics(scene)


def _farfield_numerics(scene):
    """The far field's numerics, each with who chose it (the scene or the default) and why."""
    far = scene.farfield
    given = set((scene.raw or {}).get("farfield", {}))

    def src(key):
        return "the scene's" if key in given else f"the default; farfield.{key}"
    limiter = far.limiter or "vanleer"
    rk = {1: "forward Euler", 2: "SSP-RK2", 3: "SSP-RK3"}[far.order]
    lines = ["numerics (far field; the defaults are the same for every scene):",
             f"  CFL {far.cfl:g} ({src('cfl')}): dt = CFL dx / max(|u| + sqrt(g h)); the hydrostatic "
             f"reconstruction keeps depths positive up to 0.5",
             f"  reconstruction: MUSCL, {limiter} limiter ({src('limiter')}), second order in smooth "
             f"flow, no new extrema at fronts; hydrostatic reconstruction at the bed (Audusse et al. "
             f"2004: well-balanced, lake at rest to round-off)",
             f"  flux: {far.flux} ({src('flux')}); time: {rk}, order {far.order} ({src('order')})",
             f"  dry depth {far.dry_depth:g} m ({src('dry_depth')}): below it a cell is dry"]
    if far.dispersion is not None:
        lines.append(f"  dispersion solver: {far.dispersion.get('solver', 'banded')} (the elliptic "
                     f"step of the SGN terms)")
    return lines


def _beach_slope(scene, model):
    """cot(beta) of the steepest plane rising to the shoreline, or None without a shoreline."""
    h = model.h
    wet = h > scene.output.wet_depth
    if not (np.any(wet) and np.any(~wet)):
        return None
    zb = model.bed
    dz = np.diff(zb) / model.dx
    i = int(np.argmax(np.abs(dz))) if dz.size else 0
    s = abs(dz[i]) if dz.size else 0.0
    return 1.0 / s if s > 0 else None


def _froude(scene, model):
    far = scene.farfield
    g = scene.gravity
    best = None
    for side in ("left", "right"):
        spec = getattr(far, side)
        if spec.type != "discharge":
            continue
        xb = far.x[0] if side == "left" else far.x[1]
        d = scene.initial.level_at(xb) - float(scene.bed(xb)) if spec.level is None else \
            spec.level - float(scene.bed(xb))
        if d > 0:
            fr = abs(spec.q) / d / math.sqrt(g * d)  # d * sqrt(g d) underflows for tiny d
            best = fr if best is None else max(best, fr)
    return best


NU_WATER = 1.0e-6  # kinematic viscosity of water at 20 C (m^2/s)


def report_nearfield(scene, model):
    """The near field's numbers: Mach number, resolution of the depth, Reynolds numbers, bed friction.

    Says which effects the scene's numbers call for and which terms could be
    dropped: the sound speed against the largest expected speed (weak
    compressibility needs c0 >= 10 u_max), the Reynolds number of the flow
    with water's viscosity and with the numerical (artificial) viscosity
    alpha c0 h / 8 (2D, Monaghan 1992), which tells whether the
    dissipation is physical or numerical, and what a no-slip bed does with it.
    """
    d = model.describe()
    zb = scene.bed
    x0, x1 = scene.nearfield["x"]
    xs = np.linspace(x0, x1, 401)
    if scene.initial.dam is not None:
        lev = max(scene.initial.dam.left_level, scene.initial.dam.right_level)
    else:
        lev = scene.initial.level
    depth = float(np.max(np.maximum(lev - zb(xs), 0.0)))
    from .nearfield import MACH_FACTOR, expected_speed, numerics_warnings, settings, sound_speed
    spec = settings(scene)
    u_max, what = expected_speed(scene, spec)
    c0 = d["sound_speed"]
    lines = ["effects this scene calls for (near field):"]
    lines.append(f"  deepest water {depth:.3g} m = {depth / d['dx']:.3g} particle spacings "
                 f"({'coarse: fewer than 10 across the depth' if depth < 10 * d['dx'] else 'resolved'})")
    if u_max > 0:
        mach = u_max / c0
        ok = c0 >= MACH_FACTOR * u_max * (1 - 1e-12)
        lines.append(f"  largest expected speed {u_max:.3g} m/s ({what}); c0 = {c0:.3g} m/s = "
                     f"{c0 / u_max:.3g} u_max: " + (
                         "weakly compressible (>= 10)" if ok else
                         f"TOO LOW (< 10 u_max: density errors ~Ma^2 = {100 * mach ** 2:.2g} %); "
                         f"set nearfield.sound_speed >= {10 * u_max:.3g}"))
        lines.append(f"  Mach number {mach:.3g} (density varies by about Ma^2 = {100 * mach ** 2:.2g} %)")
        re_phys = u_max * depth / NU_WATER
        lines.append(f"  Reynolds number U H / nu_water = {re_phys:.3g}: "
                     + ("turbulent at this speed: SPH resolves the large eddies only"
                        if re_phys > 1e4 else "laminar to transitional"))
        visc = spec["viscosity"] or {}
        slip = spec["slip"]
        if visc.get("model") == "artificial":
            nu_art = float(visc.get("alpha", 0.0)) * c0 * d["h"] / 8.0
            if nu_art > 0:
                re_num = u_max * depth / nu_art
                lines.append(f"  numerical viscosity alpha c0 h / 8 = {nu_art:.3g} m^2/s = "
                             f"{nu_art / NU_WATER:.3g} nu_water: numerical Reynolds number {re_num:.3g}")
                beta = float(visc.get("beta", 0.0))
                if beta > 0:
                    lines.append(f"  quadratic term beta = {beta:g}: adds beta |v_ab| / c0 to alpha where "
                                 f"neighbours approach at |v_ab| (+{beta / c0:.3g} per m/s: a breaker's "
                                 f"jet and bore front), about nothing in smooth flow")
                if slip == "no-slip":
                    lines.append("  no-slip walls: this viscosity acts as bed friction on thin "
                                 "swash (runup falls as alpha grows); slip = \"free-slip\" "
                                 "for frictionless comparisons")
        elif visc.get("model") == "breaking":
            from .nearfield import VISCOSITY_MODELS
            v = {**VISCOSITY_MODELS["breaking"][0], **visc}
            a0, a1, onset, memory = (float(v[k]) for k in ("alpha", "alpha_broken", "onset", "memory"))
            lines.append(f"  artificial viscosity with a breaking switch: alpha c0 h / 8 = "
                         f"{a0 * c0 * d['h'] / 8.0:.3g} m^2/s, {a1 * c0 * d['h'] / 8.0:.3g} m^2/s "
                         f"(alpha {a1:g}) on water that has broken (|u| >= {onset:g} sqrt(g d), the "
                         f"still depth d under it), for an e-folding {memory:g} s after")
        elif visc.get("model") == "laminar":
            nu = float(visc.get("nu", NU_WATER))
            lines.append(f"  laminar viscosity nu = {nu:.3g} m^2/s ({nu / NU_WATER:.3g} nu_water)")
        elif visc.get("model") == "mixing_length":
            ell = float(visc["length"])
            shear = u_max / max(depth, 1e-9)
            rate = "|omega|" if visc.get("rate") == "vorticity" else "|S|"
            lines.append(f"  mixing-length viscosity nu + ({ell:.3g} m)^2 {rate}: {ell ** 2 * shear:.3g} m^2/s "
                         f"at the flow's shear u_max / depth = {shear:.3g} 1/s, "
                         f"{ell ** 2 * 10 * shear:.3g} m^2/s where it shears ten times faster "
                         f"(a roller, a bore's front)")
            if rate == "|omega|":
                lines.append("  from the vorticity: irrotational wave motion gets the molecular "
                             "nu only")
            nu_art = float(visc.get("alpha", 0.0)) * c0 * d["h"] / 8.0
            if nu_art > 0:
                lines.append(f"  with artificial viscosity alpha c0 h / 8 = {nu_art:.3g} m^2/s")
    fric = spec.get("friction")
    far_fric = scene.farfield.friction if scene.farfield is not None else None
    if fric is not None:
        lines.append(f"  bed friction: Manning n = {fric['n']:g} on the particles next to the bed"
                     + (" (n = 0: the term costs a pass for no change; drop it)" if fric["n"] == 0 else ""))
    else:
        lines.append("  bed friction: absent (a frictionless bed; never evaluated); add "
                     "[nearfield.friction] for bed losses on a thin swash")
    if scene.farfield is not None and (fric is None) != (far_fric is None):
        lines.append("  WARNING: friction named in one model only ([" + ("farfield" if fric is None else
                     "nearfield") + ".friction]): the two models share one bed; name it in both")
    elif fric is not None and far_fric is not None and fric["n"] != far_fric["n"]:
        lines.append(f"  WARNING: Manning n differs between the far field ({far_fric['n']:g}) and the "
                     f"near field ({fric['n']:g}) on one bed")
    from sph.device import device_status
    ok, what = device_status()
    if spec.get("backend", "cpu") == "cuda":  # present: building the model found it (cases.nearfield)
        lines.append(f"  backend: cuda on {what}")
    else:
        lines.append("  backend: cpu (numba on this machine's cores); "
                     + (f"a CUDA device is here, {what}: nearfield.backend = \"cuda\" runs on it" if ok
                        else "no CUDA device here"))
    lines.append("numerics (the stabilisation WCSPH needs; the defaults are the same for every scene):")
    for key, src in spec["numerics"].items():
        what = key.replace("_", " ")
        if src == "off":
            lines.append(f"  {what}: OFF (nearfield.{key} = \"none\")")
        else:
            lines.append(f"  {what}: {_table(spec[key])}" + (
                " (the default; set nearfield." + key + " to choose, \"none\" to turn off)"
                if src == "default" else " (the scene's)"))
    src = sound_speed(scene, spec)[1]
    lines.append(f"  sound speed: {d['sound_speed']:.4g} m/s (" + ("the scene's" if src == "scene" else src)
                 + "; set nearfield.sound_speed to choose)")
    lines.append(f"  smoothing length: h = {d['h']:.4g} m ({spec['smoothing_ratio']:g} dx, Wendland C2, "
                 f"support 2h; nearfield.smoothing_ratio)")
    lines.append(f"  time step: dt <= {spec['cfl']:g} h / (c0 + max |v|) = "
                 f"{spec['cfl'] * d['h'] / d['sound_speed']:.3g} s at rest (acoustic Courant "
                 f"condition, nearfield.cfl), and 0.25 sqrt(h / max |a|)")
    for w in numerics_warnings(spec):
        lines.append(f"  WARNING: {w}")
    lines.append("  surface tension: not needed (Weber number >> 1 at these scales; not modelled)")
    return lines


def _table(t):
    return "{" + ", ".join(f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {v:g}"
                           for k, v in t.items()) + "}"

