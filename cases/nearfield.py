"""The ``[nearfield]`` table of a scene: validation and building of the SPH model.

Keys of the contract (../shared/CASE_FORMAT.md):

| key | meaning |
| --- | --- |
| ``x`` | ``[x_start, x_end]`` of the fluid region (m) |
| ``dx`` | particle spacing (m, > 0, dividing the length into whole columns) |
| ``top`` | optional ceiling above the highest bed point (m): the height of the side walls; default twice the largest initial depth plus the wall layers |
| ``density`` | optional reference density rho0, default 1000 kg/m^3 |
| ``viscosity`` | default ``{model = "artificial", alpha = 0.01}`` when the scene names none; ``"none"`` turns it off (with a warning); otherwise ``{model = "artificial", alpha = 0.01}`` (Monaghan 1992; the default model; ``beta``, default 0: its quadratic term beta mu^2, which acts where neighbours approach fast, as at a breaker's jet and bore front, and hardly in smooth flow) or ``{model = "laminar", nu = 1e-6}`` (Morris et al. 1997, m^2/s) or ``{model = "mixing_length", length, alpha = 0, nu = 1e-6, rate = "strain"}`` (an eddy viscosity nu + length^2 abs(S) from each particle's strain rate, Prandtl's mixing length / Smagorinsky 1963 with length in m, or with ``rate = "vorticity"`` nu + length^2 abs(omega) from its vorticity (Baldwin & Lomax 1978: none in irrotational wave motion), plus the artificial term at alpha: ``sph.ViscosityMixingLength``) or ``{model = "breaking", alpha = 0.02, alpha_broken, onset = 1.0, memory = 1.0}`` (the artificial term at alpha, at alpha_broken on water that has broken: a particle whose speed reaches onset sqrt(g d), d the still depth under it, carries a breaker marker that fades over ``memory`` seconds: ``sph.ViscosityBreaking``); absent: no viscous term |
| ``density_diffusion`` | default ``{model = "fourtakas", delta = 0.1}`` when the scene names none; ``"none"`` turns it off (with a warning); otherwise ``{model = "fourtakas", delta = 0.1}`` (delta-SPH without its hydrostatic part, Fourtakas et al. 2019; the default model), ``{model = "antuono", delta = 0.1}`` (without the pair's renormalised density gradients, Antuono et al. 2010: no packing under the kernel-gradient correction) or ``{model = "molteni", delta = 0.1}`` (Molteni & Colagrossi 2009); absent: none |
| ``left``, ``right`` | ``{type = "wall"}``, ``{type = "open"}``, ``{type = "discharge", q, level, ramp}``, ``{type = "level", level}``, ``{type = "wave", wave = {kind = "solitary", amplitude, crest} or {kind = "sine" or "cnoidal", amplitude, period}, ramp}``: the far field's tables; an open side has a buffer zone of particles outside the region |

Keys an open side adds (optional): ``method = "riemann"`` (default: the founding
talk's Riemann-invariant boundary state) or ``"imposed"`` (fixed velocity at a
discharge/wave side, fixed depth at a level/open side: the talk's first
attempt, for comparison); ``filter_time`` (s) over which the measured inside
state is relaxed (default 2h / sqrt(g H)); ``measure_distance`` (m) from
the boundary to that state's measuring line (default 5h at a ``farfield``
side read by the kernel sum, where 2h read the fluid the buffer disturbs and
pumped regular-wave crests up by 10-17 %; 2h at the others, and by volume,
where a solitary wave reflects 2.2 % at 2h, 3.1 % at 5h; see ``sph.OpenBoundary``); ``mass_time`` (s, default off):
integral action that makes the boundary-state flux the buffer books follow
what its particles carry (see ``sph.terms.OpenBoundary``; on in the shock
bump, whose outlet otherwise books 2.7 % more than its particles carry).

Keys this project adds (all optional):

| key | meaning |
| --- | --- |
| ``smoothing_ratio`` | h / dx of the Wendland C2 kernel (support 2h), default 1.3, allowed [1, 3] |
| ``kernel_gradient_correction`` | ``{}`` or ``{det_min = 0.3}``: Bonet & Lok (1999) correction of the pressure gradient; removes the +2.5 % hydrostatic bias of h = 1.3 dx; on with ``det_min = 0.3`` when the scene names none, ``"none"`` turns it off (with a warning) |
| ``sound_speed`` | c0 (m/s); default 10 x the largest speed the scene implies (``expected_speed``: sqrt(g H) over the deepest water, a dam's free fall, inflow and critical speeds, a wave's phase speed); a value under 5 x that speed is refused |
| ``cfl`` | Courant number of dt <= cfl h / (c0 + max abs v), default 0.2, allowed (0, 0.3] (the leapfrog's acoustic limit is about 0.25) |
| ``layers`` | rows of boundary particles behind walls and under the bed, default ceil(2h/dx) |
| ``buffer_layers`` | columns (of dx) of an open or coupled side's buffer zone, allowed 1-40; default ``layers``, or ceil(8h/dx) (11 at h = 1.3 dx) where a side is coupled (``farfield``): under waves the buffer's particles swing with the flow, and a buffer one kernel support wide let the fluid lag its velocity by 7 % (``sph.WCSPH2D``) |
| ``perturbation`` | ``{jitter = 1e-6, seed = 0}``: moves every fluid particle of the initial lattice by a uniform random offset of at most ``jitter`` dx in x and z (jitter in (0, 0.1], seed an integer >= 0): one member of an ensemble (``wavecouple study SCENE --ensemble N``); absent: the lattice as it is |
| ``friction`` | ``{model = "manning", n = 0.01}``: Manning's bed stress rho g n^2 abs(V) V / h^(1/3) per column of dx (V its mean velocity), carried by its particles within dx of the bed (``sph.BedFrictionManning``; n in s/m^(1/3), Chow 1959: glass 0.010, smooth cement 0.011), the far field's law; absent: no friction term |
| ``backend`` | ``"cpu"`` (default: numba on the machine's cores) or ``"cuda"``: the step (sort, walls, pair loop) on a CUDA device through numba-cuda (``pip install "wavecouple[cuda]"``; ``sph.device``), the particles kept there between steps (open sides, gauges and runup rules read them on the CPU each step); ``check`` says whether a device is present, and a run that asks for one where there is none stops before it starts |
| ``slip`` | ``"free-slip"`` (default: the walls take no part in the viscous term) or ``"no-slip"`` (walls at rest in it: with the artificial viscosity, numerical friction of about alpha c0 h / 8) |
| ``column_spacing`` | spacing of the surface-sampling columns ``xs`` in ``nearfield.nc`` (m), default dx, at least dx / 4 |
| ``settle`` | seconds of settling before t = 0 (``WCSPH2D.settle``: velocities damped, open and coupled sides held at the still state; the clock, counters and ledger then restart), default 0; the released lattice otherwise sloshes by a fraction of a millimetre, which an open or coupled side sends out as waves; still water only (no dam, no initial velocity, no SPH solitary wave, no ``wave`` side) |

The scene's ``[bed]`` gives z_b(x), ``[initial]`` the water: ``level`` or a
``dam`` (``left_level`` for x < x_dam, ``right_level`` beyond; at or below the
bed is dry) and ``velocity``; ``gravity`` is g. ``initial.solitary`` adds the
solitary wave in an SPH-only scene, with the Serre-Green-Naghdi vertical
structure (u(z), w(z), the non-hydrostatic pressure: see ``_surface``; a
depth-uniform, hydrostatic start would shed part of the wave's height at
once); in a coupled scene the wave starts in the far field and the near field
starts still.

A ``farfield`` side is the coupled one: an open side whose entering invariant
the coupler sets from the far field (``method`` and ``filter_time`` as above).
``profile = "uniform"`` (default: the buffer carries the depth-uniform
velocity and the hydrostatic pressure) or ``"dispersive"`` (the vertical
profile of the far field's Serre-Green-Naghdi kinematics: u(z) with its
quadratic correction, w(z) linear in z, the non-hydrostatic pressure; the
buffer's columns are advected by the depth mean, so that a column sheared by
u(z) never puts a created particle on top of another). ``measure =
"kernel"`` (default: the inside state sent to the far field is read from the
kernel-sum density, as the free-surface columns) or ``"volume"`` (from the
particles' own water; see ``sph.WCSPH2D.interface_state``). ``datum =
"reading"`` (default: the two models' interface depths are exchanged as each
reads them) or ``"rest"`` (referred to their difference in the still water
at t = 0, ``coupling.Coupler``: on a slope the far field's boundary cell reads
its depth half a cell from the interface, which "reading" takes for a level
step). ``surface_offset``: the buffer's pressure surface stands below its
depth by the kernel-sum surface less the pressure surface the fluid shows on
the measuring line; ``"follow"`` relaxes it with the measurement (under a
crest that takes the fluid's non-hydrostatic deficit off the uniform
buffer's hydrostatic pressure), ``"hold"`` keeps it as it stands at t = 0,
after the settle, and ``"auto"`` (default) holds it with the dispersive
profile, which carries that pressure itself (followed, it would count twice),
and follows it with the uniform one; see ``sph.OpenBoundary``.
"""
import math

import numpy as np

from .errors import SceneError, key_text, number, table

ALLOWED = {"x", "dx", "top", "density", "viscosity", "density_diffusion", "left", "right",
           "smoothing_ratio", "kernel_gradient_correction", "sound_speed", "cfl", "layers",
           "slip", "column_spacing", "settle", "buffer_layers", "perturbation", "auto_margin",
           "friction", "backend"}
OPEN_TYPES = ("open", "discharge", "level", "wave")
COUPLED_TYPES = ("farfield", "nearfield")
_OPEN_KEYS = {"type", "method", "filter_time", "mass_time", "measure_distance"}
SIDE_KEYS = {"wall": {"type"}, "open": _OPEN_KEYS,
             "discharge": _OPEN_KEYS | {"q", "level", "ramp"},
             "level": _OPEN_KEYS | {"level"},
             "wave": _OPEN_KEYS | {"wave", "ramp"},
             "farfield": _OPEN_KEYS | {"profile", "measure", "datum", "surface_offset"}}
MAX_PARTICLES = 5_000_000
# a coupled side's choices: the allowed values (the first is the default) and what each does
_COUPLED_CHOICES = {
    "measure": {"kernel": "the kernel-sum density, rho > 0.5 rho0",
                "volume": "the particles' own water"},
    "datum": {"reading": "the two models' interface depths exchanged as read",
              "rest": "referred to their difference in the still water at t = 0"},
    "profile": {"uniform": "depth-uniform velocity, hydrostatic pressure",
                "dispersive": "the vertical profile of the far field's Serre-Green-Naghdi kinematics"},
    "surface_offset": {"auto": "held with the dispersive profile, followed with the uniform one",
                       "hold": "the buffer's pressure offset of t = 0 (after the settle) held",
                       "follow": "the offset relaxed with the measurement"},
}


def _num(d, key, default=None, positive=False, lo=None, hi=None, integer=False):
    return number(d, key, "nearfield.", default, positive=positive, lo=lo, hi=hi, integer=integer)


# The stabilisation WCSPH cannot run without, on where a scene names none (the same values
# for every scene; a scene turns one off with KEY = "none"): Monaghan's (1992) artificial
# viscosity at DualSPHysics' default alpha = 0.01 (Crespo et al. 2015, doi:10.1016/
# j.cpc.2014.10.004), Fourtakas et al.'s (2019, doi:10.1016/j.compfluid.2019.06.009) density
# diffusion at delta = 0.1 (Molteni & Colagrossi's 2009 value), and Bonet & Lok's (1999)
# kernel-gradient correction, without which the pressure at rest is 2.5 % above hydrostatic at
# h = 1.3 dx.
NUMERICS_DEFAULTS = {
    "viscosity": {"model": "artificial", "alpha": 0.01},
    "density_diffusion": {"model": "fourtakas", "delta": 0.1},
    "kernel_gradient_correction": {"det_min": 0.3},
}
NUMERICS_OFF_WARNING = {
    "viscosity": "without viscosity the particles' velocity noise grows unchecked",
    "density_diffusion": "without density diffusion the pressure field grows noisy",
    "kernel_gradient_correction": "without the kernel-gradient correction the pressure at rest "
                                  "stands about 2.5 % above hydrostatic",
}


# weak compressibility: c0 >= MACH_FACTOR x the largest expected speed and x sqrt(g H), so that the
# density varies by about 1 % (Monaghan 1994; Morris, Fox & Zhu 1997, eq. 2.9 with delta = 0.01)
MACH_FACTOR = 10.0
# below this multiple of the expected speed (Mach > 0.2: density errors above 4 %, the
# pressure field's noise of the same order) a scene's own sound speed is refused
MACH_REFUSE = 5.0
BREAKING_RATIO = 0.8  # eta / h at breaking: the far field's default criterion (Kennedy et al. 2000)


def expected_speed(scene, spec):
    """The largest speed the near field should expect, from the scene alone: (u, what).

    Candidates, each from the scene's own numbers (the largest wins):
    - sqrt(2 g H) over the deepest initial water H of the region: Morris, Fox
      & Zhu (1997)'s body-force condition c0^2 >= g H / delta with delta =
      0.5 %, the hydrostatic compression g H / c0^2 at c0 = 10 sqrt(2 g H)
      (at delta = 1 %, c0 = 10 sqrt(g H), the shipped still tank's bed
      pressure read 1.1 % above hydrostatic, at 0.5 % 0.49 %); it is also
      the free-fall speed over that depth, at least the shallow-water wave
      speed sqrt(g H) of any disturbance of the water;
    - a dam in the region: on a dry bed, the front speed of Ritter's solution,
      2 sqrt(g H) (H the upper level above the bed: the shallow-water front is
      the fastest water; the fastest particle of the stability matrix's dam
      break at 20 per depth reached 1.55 times it); on a wet bed, free fall of
      its water, sqrt(2 g dH), dH its upper level above the lower;
    - an initial velocity |u0|;
    - a discharge side: its inflow q / h and the critical speed (g q)^(1/3)
      that a flow over an obstacle reaches at its crest;
    - a wave (a near-field wave side, an SPH solitary wave, the far field's
      solitary wave or wave sides): its phase speed sqrt(g (d + a)); one that
      starts deeper than the region's deepest water H enters it at
      sqrt(g (H + a_H)), its amplitude shoaled by Green's law
      a_H = a (d / H)^(1/4) up to the breaking limit 0.8 H (the far field's
      default breaking criterion). A crest's particle speed reaches the phase
      speed at breaking (u = c a / (d + a) for a solitary wave, u / c -> 1);
      where the region holds a shoreline, the swash of that wave's bore
      collapsing on it, 2 sqrt(g a) (Shen & Meyer 1963; its ballistic runup
      u^2 / 2g = 2 a bounds a solitary wave's runup on a beach).
    """
    g = scene.gravity
    x0, x1 = spec["x"]
    xs = np.linspace(x0, x1, 801)
    still = _still_surface(scene)
    depth = float(np.max(np.maximum(still(xs) - scene.bed(xs), 0.0)))
    cand = [(math.sqrt(2.0 * g * depth), f"the hydrostatic bound sqrt(2 g H) over the deepest water "
                                          f"H = {depth:.3g} m")]
    ini = scene.initial
    dam = ini.dam
    if dam is not None and x0 < dam.x < x1:
        zb = float(scene.bed(np.array([dam.x]))[0])
        hi, lo = max(dam.left_level, dam.right_level), min(dam.left_level, dam.right_level)
        fall = hi - max(lo, zb)
        if fall > 0 and lo <= zb:
            # a dry bed downstream: the front runs at Ritter's 2 sqrt(g H) (faster than free fall)
            cand.append((2.0 * math.sqrt(g * fall), f"the dam-break front on a dry bed, 2 sqrt(g H) over "
                                                    f"H = {fall:.3g} m (Ritter 1892)"))
        elif fall > 0:
            cand.append((math.sqrt(2.0 * g * fall), f"free fall of the dam's water over {fall:.3g} m, "
                                                     f"sqrt(2 g dH)"))
    if float(ini.velocity) != 0.0:
        cand.append((abs(float(ini.velocity)), "the initial velocity"))

    def still_depth(x):
        return float(still(np.array([x]))[0] - scene.bed(np.array([x]))[0])

    waves = []
    for side in ("left", "right"):
        b = spec[side]
        if b == "wall":
            continue
        xb = x0 if side == "left" else x1
        hb = still_depth(xb)
        if b["type"] == "discharge" and b["q"]:
            q = abs(float(b["q"]))
            if hb > 0:
                cand.append((q / hb, f"the {side} inflow q / h"))
            cand.append(((g * q) ** (1.0 / 3.0), f"the critical speed (g q)^(1/3) of the {side} inflow"))
        elif b["type"] == "wave":
            waves.append((float(b["wave"]["amplitude"]), hb, f"the {side} side's wave"))
    if ini.solitary is not None:
        waves.append((ini.solitary.amplitude, still_depth(ini.solitary.crest), "the solitary wave"))
    far = scene.farfield
    if far is not None:
        for side, xb in (("left", far.x[0]), ("right", far.x[1])):
            bs = getattr(far, side)
            if bs.type == "wave" and bs.wave is not None:
                waves.append((float(bs.wave["amplitude"]), still_depth(xb), f"the far field's {side} wave"))
    wet = still(xs) > scene.bed(xs)
    shore = bool(np.any(wet) and not np.all(wet))
    for a, d, what in waves:
        if d > depth > 0:
            # shoaled to the region's deepest water by Green's law, at most the breaking limit
            a_h = min(a * (d / depth) ** 0.25, BREAKING_RATIO * depth)
            cand.append((math.sqrt(g * (depth + a_h)),
                         f"{what}'s phase speed sqrt(g (H + a_H)) where it enters, a = {a:.3g} m from "
                         f"d = {d:.3g} m shoaled to a_H = {a_h:.3g} m (Green's law, at most "
                         f"{BREAKING_RATIO:g} H)"))
        elif d > 0:
            cand.append((math.sqrt(g * (d + a)), f"{what}'s phase speed sqrt(g (d + a)), "
                                                 f"d = {d:.3g} m, a = {a:.3g} m"))
        else:
            continue
        if shore:
            a_s = a_h if d > depth > 0 else a
            cand.append((2.0 * math.sqrt(g * a_s),
                         f"{what}'s swash: a bore of its height {a_s:.3g} m collapsing at the "
                         f"shoreline, 2 sqrt(g a) (Shen & Meyer 1963)"))
    return max(cand, key=lambda c: c[0])


def sound_speed(scene, spec, speed=None):
    """(c0, source): the scene's ``sound_speed``, or MACH_FACTOR x its expected speed
    (``speed``: the (u, what) of ``expected_speed``, when already computed)."""
    u, what = speed or expected_speed(scene, spec)
    if spec["sound_speed"] is not None:
        return float(spec["sound_speed"]), "scene"
    return MACH_FACTOR * u, f"derived: {MACH_FACTOR:g} x {u:.3g} m/s, {what}"


def checked_sound_speed(scene, spec):
    """The sound speed a run uses; SceneError where the scene's own is too low for its speeds
    (under MACH_REFUSE x) or the derived one beyond what the equation of state holds (1e4 m/s)."""
    u, what = expected_speed(scene, spec)
    c0, _ = sound_speed(scene, spec, (u, what))
    if spec["sound_speed"] is not None and c0 < MACH_REFUSE * u:
        raise SceneError(f"nearfield.sound_speed = {c0:g}: under {MACH_REFUSE:g} x the largest expected "
                         f"speed {u:.3g} m/s ({what}; Mach {u / c0:.2g}); set nearfield.sound_speed >= "
                         f"{MACH_FACTOR * u:.3g} or remove it (derived: {MACH_FACTOR:g} x that speed)")
    if not c0 <= 1e4:
        raise SceneError(f"nearfield: the largest speed this scene implies, {u:.3g} m/s ({what}), needs "
                         f"a sound speed of {c0:.3g} m/s; at most 1e4 m/s is supported (check the "
                         f"scene's velocities, discharges and waves)")
    return c0


def numerics_summary(spec, model, scene=None):
    """{key: {"value", "source"}} of the near field's numerics: what ran and who chose it."""
    out = {k: {"value": spec[k], "source": src} for k, src in spec["numerics"].items()}
    out["sound_speed"] = {"value": model.c0, "source": (sound_speed(scene, spec)[1] if scene is not None
                                                         else "scene" if spec["sound_speed"] is not None
                                                         else "derived")}
    out["smoothing_length"] = {"value": model.h, "source": f"smoothing_ratio {spec['smoothing_ratio']:g} dx"}
    out["cfl"] = {"value": spec["cfl"], "source": "scene or default 0.2"}
    if model._device is not None:
        out["backend"] = {"value": "cuda", "source": model._device.what}
    else:
        out["backend"] = {"value": "cpu", "source": f"numba, {numba_threads()} thread(s)"}
    return out


def numba_threads():
    import numba
    return numba.get_num_threads()


def numerics_warnings(spec):
    """Lines warning about the stabilisation a scene turned off ("none")."""
    return [f"nearfield.{k} = \"none\": {NUMERICS_OFF_WARNING[k]}"
            for k, v in spec.get("numerics", {}).items() if v == "off"]


def _subtable(d, key, allowed):
    off = " or the string \"none\" (off)" if key in NUMERICS_DEFAULTS else ""
    return table(d[key], f"nearfield.{key}.", allowed, f"nearfield.{key}",
                 not_a_table=f"nearfield.{key} = {d[key]!r}: must be a table (an empty table {{}} turns "
                             f"the term on with its defaults){off}")


REQUIRED = object()
# each viscosity model's keys with their defaults (REQUIRED: no default; None: optional, kept
# only where given; a tuple: the words allowed, the first the default), and what its error
# messages say it takes
VISCOSITY_MODELS = {
    "artificial": ({"alpha": 0.01, "beta": None}, "alpha (and beta)"),
    "laminar": ({"nu": 1e-6}, "nu (m^2/s)"),
    "mixing_length": ({"length": REQUIRED, "alpha": 0.0, "nu": 1e-6,
                       # sph.ViscosityMixingLength.RATES (not imported here: the scene
                       # loader stays free of numba)
                       "rate": ("strain", "vorticity")},
                      "length (m), alpha, nu and rate"),
    "breaking": ({"alpha": 0.02, "alpha_broken": REQUIRED, "onset": 1.0, "memory": 1.0},
                 "alpha, alpha_broken, onset and memory (s)"),
}


# the viscosity keys that must be > 0 (the others >= 0): the breaking switch's base alpha
# (alpha_broken is read as its multiple), the criterion's speed ratio and the marker's memory (s)
POSITIVE_TERMS = {("breaking", "alpha"), ("breaking", "onset"), ("breaking", "memory")}
REQUIRED_HINTS = {"length": "the mixing length in m, e.g. 0.1 of the breaking depth",
                  "alpha_broken": "the artificial viscosity's alpha on broken water, e.g. 0.1"}


def _term_number(t, path, key, default, positive=False):
    return number(t, key, f"{path}.", default, positive=positive, nonnegative=True)


def settings(scene):
    """The validated ``[nearfield]`` settings of a loaded scene (``Scene.near``; validated once)."""
    if scene.near is None and scene.nearfield is not None:
        scene.near = validate_nearfield(scene.nearfield)
    return scene.near


def validate_nearfield(d):
    """Check the raw ``[nearfield]`` table; return a plain dict of validated settings.

    Every error is a ``SceneError`` naming the dotted key and what is allowed.
    """
    if not isinstance(d, dict):
        raise SceneError(f"nearfield: must be a table, got {d!r}")
    unknown = sorted(set(d) - ALLOWED)
    if unknown:
        raise SceneError(f"nearfield.{key_text(unknown[0])}: unknown key; allowed in [nearfield]: "
                         f"{', '.join(sorted(ALLOWED))}")
    x = d.get("x")
    if (not isinstance(x, list) or len(x) != 2
            or not all(isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a)
                       for a in x)):
        raise SceneError(f"nearfield.x = {x!r}: required, [x_start, x_end], two numbers")
    if not x[1] > x[0]:
        raise SceneError(f"nearfield.x = {x!r}: x_end must be greater than x_start")
    if "dx" not in d:
        raise SceneError("nearfield.dx: required, the particle spacing (m, > 0)")
    dx = _num(d, "dx", positive=True)
    length = x[1] - x[0]
    if not length / dx <= MAX_PARTICLES:  # every column holds at least one bed particle
        raise SceneError(f"nearfield.dx = {dx:g}: gives {length / dx:.3g} columns over {length:g} m; "
                         f"at most {MAX_PARTICLES:,} particles are supported")
    ncol = int(round(length / dx))
    if ncol < 1 or abs(ncol * dx - length) > 1e-6 * dx:
        ncol = max(ncol, 1)
        raise SceneError(f"nearfield.dx = {dx:g}: does not divide the length {length:g} m into "
                         f"whole columns (nearest: {length / ncol:.12g} m, {ncol} columns)")
    spec = {
        "x": (float(x[0]), float(x[1])),
        "dx": dx,
        "top": _num(d, "top", positive=True),
        # bounded far above any liquid (mercury 13,546 kg/m^3) and any weakly-compressible
        # sound speed (~10 u_max; water's own 1,480 m/s): beyond, rho0 c0^2 overflows
        "density": _num(d, "density", 1000.0, positive=True, hi=1e5),
        "smoothing_ratio": _num(d, "smoothing_ratio", 1.3, lo=1.0, hi=3.0),
        "sound_speed": _num(d, "sound_speed", positive=True, hi=1e4),
        "cfl": _num(d, "cfl", 0.2, positive=True, hi=0.3),
        "layers": _num(d, "layers", integer=True, lo=1, hi=10),
        "buffer_layers": _num(d, "buffer_layers", integer=True, lo=1, hi=40),
        # at most four columns per particle spacing: finer columns read the same particles
        "column_spacing": _num(d, "column_spacing", positive=True, lo=0.25 * dx),
        "settle": _num(d, "settle", 0.0, lo=0.0, hi=60.0),
        # x = "auto": still depths (at the break point) between the break and the near field's start
        "auto_margin": _num(d, "auto_margin", 3.0, lo=0.5, hi=50.0),
        "viscosity": None,
        "density_diffusion": None,
        "kernel_gradient_correction": None,
        # free-slip: at laboratory scales the bed's viscous boundary layer, sqrt(nu t) ~ 1 mm over
        # seconds, is thinner than a particle spacing, and a no-slip wall in the artificial viscosity
        # (nu ~ alpha c0 h / 8, about 100 nu_water) would be numerical bed friction
        "slip": "free-slip",
    }
    spec["backend"] = d.get("backend", "cpu")
    if spec["backend"] not in ("cpu", "cuda"):
        raise SceneError(f"nearfield.backend = {spec['backend']!r}: allowed \"cpu\", \"cuda\"")
    spec["perturbation"] = None
    if "perturbation" in d:
        t = _subtable(d, "perturbation", {"jitter", "seed"})
        jitter = _term_number(t, "nearfield.perturbation", "jitter", 1e-6, positive=True)
        if jitter > 0.1:
            raise SceneError(f"nearfield.perturbation.jitter = {jitter!r}: at most 0.1 (a fraction "
                             f"of dx; an ensemble's perturbations are of round-off size, 1e-6)")
        seed = t.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 63:
            raise SceneError(f"nearfield.perturbation.seed = {seed!r}: must be an integer >= 0")
        spec["perturbation"] = {"jitter": jitter, "seed": seed}
    if "slip" in d:
        if d["slip"] not in ("no-slip", "free-slip"):
            raise SceneError(f"nearfield.slip = {d['slip']!r}: allowed 'no-slip', 'free-slip'")
        spec["slip"] = d["slip"]
    # the numerical stabilisation WCSPH needs: on with NUMERICS_DEFAULTS where the scene names
    # none, off where it says "none" (with a warning from check and run)
    d = dict(d)
    spec["numerics"] = {}
    for key, default in NUMERICS_DEFAULTS.items():
        if key not in d:
            d[key] = dict(default)
            spec["numerics"][key] = "default"
        elif d[key] == "none":
            del d[key]
            spec["numerics"][key] = "off"
        else:
            spec["numerics"][key] = "scene"
    if "viscosity" in d:
        t = _subtable(d, "viscosity", {"model", *(k for keys, _ in VISCOSITY_MODELS.values()
                                                   for k in keys)})
        model = t.get("model", "artificial")
        if not isinstance(model, str) or model not in VISCOSITY_MODELS:
            raise SceneError(f"nearfield.viscosity.model = {model!r}: allowed "
                             + ", ".join(repr(m) for m in VISCOSITY_MODELS))
        keys, takes = VISCOSITY_MODELS[model]
        for key in t:
            if key != "model" and key not in keys:
                owner = next(m for m, (k, _) in VISCOSITY_MODELS.items() if key in k)
                raise SceneError(f"nearfield.viscosity.{key}: belongs to model = \"{owner}\"; "
                                 f"model = {model!r} takes {takes}")
        spec["viscosity"] = {"model": model}
        for key, default in keys.items():
            if default is REQUIRED:
                if key not in t:
                    raise SceneError(f"nearfield.viscosity.{key}: required by model = "
                                     f"\"{model}\" ({REQUIRED_HINTS[key]})")
                spec["viscosity"][key] = _term_number(t, "nearfield.viscosity", key, None,
                                                      positive=True)
            elif isinstance(default, tuple):
                # a choice among words, the first the default
                v = t.get(key, default[0])
                if v not in default:
                    raise SceneError(f"nearfield.viscosity.{key} = {v!r}: allowed "
                                     + ", ".join(repr(c) for c in default))
                spec["viscosity"][key] = v
            elif default is not None or key in t:
                # beta (default None) is kept only where given: its term is compiled out at 0
                spec["viscosity"][key] = _term_number(t, "nearfield.viscosity", key,
                                                      0.0 if default is None else default,
                                                      positive=(model, key) in POSITIVE_TERMS)
    if "density_diffusion" in d:
        t = _subtable(d, "density_diffusion", {"model", "delta"})
        model = t.get("model", "fourtakas")
        if model not in ("fourtakas", "antuono", "molteni"):
            raise SceneError(f"nearfield.density_diffusion.model = {model!r}: allowed 'fourtakas', "
                             f"'antuono', 'molteni'")
        spec["density_diffusion"] = {"model": model, "delta": _term_number(
            t, "nearfield.density_diffusion", "delta", 0.1)}
    if "kernel_gradient_correction" in d:
        t = _subtable(d, "kernel_gradient_correction", {"det_min"})
        spec["kernel_gradient_correction"] = {"det_min": _term_number(
            t, "nearfield.kernel_gradient_correction", "det_min", 0.3, positive=True)}
    spec["friction"] = None
    if "friction" in d:
        t = _subtable(d, "friction", {"model", "n"})
        if t.get("model", "manning") != "manning":
            raise SceneError(f"nearfield.friction.model = {t['model']!r}: allowed 'manning'")
        if "n" not in t:
            raise SceneError("nearfield.friction.n: required, Manning's n (s/m^(1/3), e.g. 0.01 "
                             "for glass or smooth cement)")
        spec["friction"] = {"model": "manning",
                            "n": _term_number(t, "nearfield.friction", "n", None)}
    for side in ("left", "right"):
        b = d.get(side)
        path = f"nearfield.{side}"
        if b is None:
            raise SceneError(f"{path}: required boundary table, {{type = \"wall\"}}")
        if not isinstance(b, dict):
            raise SceneError(f"{path} = {b!r}: must be a table such as {{type = \"wall\"}}")
        kind = b.get("type")
        if kind == "nearfield":
            raise SceneError(f"{path}.type = 'nearfield': a [nearfield] side coupled to the far "
                             f"field is of type 'farfield'")
        if not isinstance(kind, str) or kind not in SIDE_KEYS:
            raise SceneError(f"{path}.type = {kind!r}: allowed {', '.join(map(repr, SIDE_KEYS))}")
        extra = sorted(set(b) - SIDE_KEYS[kind])
        if extra:
            raise SceneError(f"{path}.{key_text(extra[0])}: unknown key; allowed in a {kind} side: "
                             f"{', '.join(sorted(SIDE_KEYS[kind]))}")
        spec[side] = _side(b, path, kind)
    return spec


def _side_number(b, path, key, required=False, positive=False):
    return number(b, key, f"{path}.", math.nan, "for this boundary type" if required else None,
                  positive=positive)


def _side(b, path, kind):
    """One validated side: "wall" or a dict of the open boundary's settings."""
    if kind == "wall":
        return "wall"
    out = {"type": kind, "method": b.get("method", "riemann"), "q": math.nan, "level": math.nan,
           "wave": None, "filter_time": None, "mass_time": None, "measure": "kernel",
           "measure_distance": None}
    if kind == "farfield":
        for key, allowed in _COUPLED_CHOICES.items():
            out[key] = b.get(key, next(iter(allowed)))
            if not isinstance(out[key], str) or out[key] not in allowed:
                raise SceneError(f"{path}.{key} = {out[key]!r}: allowed " + " or ".join(
                    f"'{v}' ({what})" for v, what in allowed.items()))
    if out["method"] not in ("riemann", "imposed"):
        raise SceneError(f"{path}.method = {out['method']!r}: allowed 'riemann', 'imposed'")
    if "filter_time" in b:
        ft = _side_number(b, path, "filter_time")
        if ft < 0:
            raise SceneError(f"{path}.filter_time = {ft!r}: must be >= 0")
        out["filter_time"] = ft
    if "measure_distance" in b:
        md = _side_number(b, path, "measure_distance", positive=True)
        out["measure_distance"] = md
    if "mass_time" in b:
        mt = _side_number(b, path, "mass_time")
        if mt < 0:
            raise SceneError(f"{path}.mass_time = {mt!r}: must be >= 0 (s; 0: off)")
        out["mass_time"] = mt
    out["ramp"] = 0.0
    if kind == "discharge":
        out["q"] = _side_number(b, path, "q", required=True)
        out["level"] = _side_number(b, path, "level")
        if "ramp" in b:
            out["ramp"] = _side_number(b, path, "ramp")
            if not out["ramp"] >= 0.0:
                raise SceneError(f"{path}.ramp = {out['ramp']!r}: a start-up time >= 0 (s)")
    elif kind == "level":
        out["level"] = _side_number(b, path, "level", required=True)
    elif kind == "wave":
        w = b.get("wave")
        wp = f"{path}.wave"
        if not isinstance(w, dict):
            raise SceneError(f"{wp}: required, {{kind = \"solitary\", amplitude, crest}} or "
                             f"{{kind = \"sine\" or \"cnoidal\", amplitude, period}}")
        wk = w.get("kind")
        keys = {"solitary": {"kind", "amplitude", "crest"}, "sine": {"kind", "amplitude", "period"},
                "cnoidal": {"kind", "amplitude", "period"}}
        if not isinstance(wk, str) or wk not in keys:
            raise SceneError(f"{wp}.kind = {wk!r}: allowed 'solitary', 'sine', 'cnoidal'")
        extra = sorted(set(w) - keys[wk])
        if extra:
            raise SceneError(f"{wp}.{key_text(extra[0])}: unknown key; allowed: {', '.join(sorted(keys[wk]))}")
        wave = {"kind": wk, "amplitude": _side_number(w, wp, "amplitude", required=True, positive=True)}
        if wk == "solitary":
            wave["crest"] = _side_number(w, wp, "crest", required=True)
        else:
            wave["period"] = _side_number(w, wp, "period", required=True, positive=True)
        if "ramp" in b:
            r = _side_number(b, path, "ramp")
            if not r >= 0.0 or (r > 0.0 and wk == "solitary"):
                raise SceneError(f"{path}.ramp = {r!r}: a start-up time >= 0 (s), for a periodic wave "
                                 f"(sine or cnoidal) only")
            wave["ramp"] = r
        out["wave"] = wave
    return out


def _still_surface(scene):
    """Still-water surface eta_0(x) from [initial] (level, or the dam's two levels)."""
    ini = scene.initial
    if ini.dam is not None:
        dam = ini.dam
        return lambda x: np.where(np.asarray(x) < dam.x, dam.left_level, dam.right_level)
    level = ini.level
    return lambda x: np.full(np.shape(x), level, dtype=float)


def _surface(scene, density=1000.0):
    """Initial surface eta_0(x), velocity u_0(x) and kinematics from [initial], solitary wave included.

    The solitary wave (``initial.solitary``) is the far field's exact SGN
    profile with its vertical structure (Serre 1953; the same profile a
    dispersive far field gives a coupled buffer, ``kernels.open_set_buffers``):
    with U = c eta / (d + eta) the depth-mean velocity, zeta = z - z_b and
    h = eta - z_b, u = U + (h^2 / 6 - zeta^2 / 2) U_xx, w = -zeta U_x (flat bed)
    and the non-hydrostatic pressure rho0 (h^2 - zeta^2) / 2 Gamma,
    Gamma = U_x^2 + (c - U) U_xx (the wave travels at c: U_t = -c U_x). The
    third value returned is None without a solitary wave, else that
    ``kinematics(x, z)`` for the particles.
    """
    still = _still_surface(scene)
    u0 = float(scene.initial.velocity)
    sol = scene.initial.solitary
    if sol is None:
        return still, u0, None
    from waves1d.terms import solitary_wave  # the far field's (numba: imported where needed)
    d = float(scene.initial.level_at(sol.crest) - scene.bed(np.array([sol.crest]))[0])
    if not d > 0.0:
        raise SceneError(f"initial.solitary.crest = {sol.crest:g}: the bed is dry there")
    if sol.amplitude > 2.0 * d:
        raise SceneError(f"initial.solitary.amplitude = {sol.amplitude:g}: more than twice "
                         f"the still depth {d:g} m at the crest")
    g = scene.gravity
    c = math.sqrt(g * (d + sol.amplitude))
    # central differences for U_x, U_xx: a step 1e-4 of the wave's length scale
    step = 1e-4 * math.sqrt(4.0 * d ** 2 * (d + sol.amplitude) / (3.0 * sol.amplitude))

    def surface(x):
        x = np.asarray(x, float)
        eta, _ = solitary_wave(x, sol.amplitude, d, sol.crest, g)
        s0 = still(x)
        wet = s0 > scene.bed(x)
        return np.where(wet, s0 + eta, s0)

    def velocity(x):
        x = np.asarray(x, float)
        _, us = solitary_wave(x, sol.amplitude, d, sol.crest, g)
        wet = still(x) > scene.bed(x)
        return np.where(wet, u0 + us, 0.0)

    def kinematics(x, z):
        x = np.asarray(x, float)
        z = np.asarray(z, float)
        um, u, up = (solitary_wave(x + o, sol.amplitude, d, sol.crest, g)[1] for o in (-step, 0.0, step))
        u_x = (up - um) / (2.0 * step)
        u_xx = (up - 2.0 * u + um) / step ** 2
        zb = scene.bed(x)
        h = np.maximum(surface(x) - zb, 0.0)
        zeta = np.clip(z - zb, 0.0, h)
        gamma = u_x ** 2 + (c - u) * u_xx
        wet = still(x) > zb
        uz = np.where(wet, u0 + u + (h * h / 6.0 - 0.5 * zeta * zeta) * u_xx, 0.0)
        wz = np.where(wet, -zeta * u_x, 0.0)
        p_nh = np.where(wet, density * 0.5 * (h * h - zeta * zeta) * gamma, 0.0)
        return uz, wz, p_nh

    return surface, velocity, kinematics


def build_nearfield(scene):
    """The SPH near field of a validated scene, in its initial state."""
    from sph.lattice import default_buffer_layers, default_layers, default_top
    from sph import (BedFrictionManning, DensityDiffusionAntuono, DensityDiffusionFourtakas,
                     DensityDiffusionMolteni, KernelGradientCorrection,
                     OpenBoundary, ViscosityArtificial, ViscosityBreaking, ViscosityLaminar,
                     ViscosityMixingLength, WCSPH2D)

    spec = settings(scene)
    x0, x1 = spec["x"]
    dx = spec["dx"]
    if scene.farfield is not None:
        # coupled: the near field starts from the still state; a wave starts in the far field
        surface, velocity, kinematics = _still_surface(scene), float(scene.initial.velocity), None
    else:
        surface, velocity, kinematics = _surface(scene, spec["density"])
    xc = x0 + (np.arange(int(round((x1 - x0) / dx))) + 0.5) * dx
    depth = np.maximum(surface(xc) - scene.bed(xc), 0.0)
    n_est = int(np.sum(np.floor(depth / dx + 1e-9)))
    if n_est == 0 and spec["sound_speed"] is None:
        raise SceneError("nearfield: no water in the region at t = 0 (check initial.level / initial.dam "
                         "against the bed); give nearfield.sound_speed to run a dry tank")
    c0 = checked_sound_speed(scene, spec)
    if n_est > MAX_PARTICLES:
        raise SceneError(f"nearfield.dx = {dx:g}: about {n_est:,} fluid particles; at most "
                         f"{MAX_PARTICLES:,} are supported")
    # the side walls rise from the bed to the ceiling (the highest bed point plus `top`)
    zb = scene.bed(np.concatenate([xc, [x0, x1]]))
    layers = spec["layers"] or default_layers(spec["smoothing_ratio"] * dx, dx)
    top = spec["top"] if spec["top"] is not None else default_top(float(np.max(depth)),
                                                                   spec["smoothing_ratio"] * dx, layers, dx)
    water_top = float(np.max(np.where(depth > 0, surface(xc), -np.inf))) if np.any(depth > 0) else None
    if spec["top"] is not None and water_top is not None and not water_top < float(np.max(zb)) + top:
        raise SceneError(f"nearfield.top = {top:g}: the ceiling ({float(np.max(zb)) + top:g} m) is at or "
                         f"below the initial water surface ({water_top:g} m); set nearfield.top > "
                         f"{water_top - float(np.max(zb)):.3g} (the walls must hold the water)")
    n_wall = 2.0 * layers * (float(np.max(zb) - np.min(zb)) + top) / dx
    if not n_wall <= MAX_PARTICLES:
        raise SceneError(f"nearfield.top = {top:g}: side walls of about {n_wall:.3g} particles "
                         f"(ceiling {top:g} m above the highest bed point, spacing {dx:g} m); at "
                         f"most {MAX_PARTICLES:,} particles are supported")
    visc = None
    v = spec["viscosity"]
    if v is not None:
        if v["model"] == "artificial":
            visc = ViscosityArtificial(v["alpha"], v.get("beta", 0.0))
        elif v["model"] == "mixing_length":
            visc = ViscosityMixingLength(v["length"], v["alpha"], v["nu"], v["rate"])
        elif v["model"] == "breaking":
            # the criterion's still level: the model's default, the initial surface's highest
            # wet point in the region
            visc = ViscosityBreaking(v["alpha"], v["alpha_broken"], v["onset"], v["memory"])
        else:
            visc = ViscosityLaminar(v["nu"])
    diff = None
    dd = spec["density_diffusion"]
    if dd is not None:
        diff = {"fourtakas": DensityDiffusionFourtakas, "antuono": DensityDiffusionAntuono,
                "molteni": DensityDiffusionMolteni}[dd["model"]](dd["delta"])
    kgc = None
    if spec["kernel_gradient_correction"] is not None:
        kgc = KernelGradientCorrection(spec["kernel_gradient_correction"]["det_min"])
    sides = []
    n_open = sum(spec[side] != "wall" for side in ("left", "right"))
    # the buffer's width as the model will take it (sph.WCSPH2D: buffer_layers)
    coupled = any(spec[side] != "wall" and spec[side]["type"] == "farfield" for side in ("left", "right"))
    buffer_cols = spec["buffer_layers"] or default_buffer_layers(spec["smoothing_ratio"] * dx, dx, layers,
                                                                  coupled)
    if n_open and n_open * buffer_cols * dx >= x1 - x0:
        raise SceneError(f"nearfield.buffer_layers = {buffer_cols}: {n_open} buffer zone(s) of "
                         f"{buffer_cols * dx:g} m fill the {x1 - x0:g} m region; set "
                         f"nearfield.buffer_layers < {(x1 - x0) / (n_open * dx):.0f} or widen "
                         f"nearfield.x")
    for side in ("left", "right"):
        b = spec[side]
        if b == "wall":
            sides.append(None)
            continue
        xb = x0 if side == "left" else x1
        md = b["measure_distance"]
        if md is not None and not md < 0.5 * (x1 - x0):
            raise SceneError(f"nearfield.{side}.measure_distance = {md:g}: the measuring line must lie "
                             f"in the side's half of the region (< {0.5 * (x1 - x0):g} m)")
        h_b = float(np.max(surface(np.array([xb])) - scene.bed(np.array([xb]))))
        if b["type"] in ("level", "wave") and not (h_b > 0 or b["type"] == "level"):
            raise SceneError(f"nearfield.{side}: the boundary at x = {xb:g} is dry at t = 0; a wave "
                             f"side needs its still depth")
        if b["type"] == "wave" and b["wave"]["kind"] == "cnoidal":
            from waves1d.terms import cnoidal_series
            try:
                cnoidal_series(2.0 * b["wave"]["amplitude"], b["wave"]["period"], h_b, scene.gravity)
            except ValueError as e:
                raise SceneError(f"nearfield.{side}.wave: {e}; use kind = \"sine\" or a longer "
                                 f"period") from None
        if b["type"] == "level" and not b["level"] > float(scene.bed(np.array([xb]))[0]):
            raise SceneError(f"nearfield.{side}.level = {b['level']:g}: at or below the bed at "
                             f"x = {xb:g}; an imposed level must leave water at the boundary")
        # the boundary state is read from the particles over a kernel support (2h): with less
        # water than that at an open or coupled side the reading is the lattice's, not the flow's
        h_side = max(h_b, (b["level"] - float(scene.bed(np.array([xb]))[0]))
                     if b["type"] == "level" else h_b)
        support = 2.0 * spec["smoothing_ratio"] * dx
        if 0.0 < h_side < support:
            raise SceneError(f"nearfield.dx = {dx:g}: the {b['type']} side at x = {xb:g} has "
                             f"{h_side:.3g} m of water, under one kernel support (2h = {support:.3g} m); "
                             f"set nearfield.dx <= {h_side / (2.0 * spec['smoothing_ratio']):.3g} "
                             f"(or move the side where the water is deeper)")
        sides.append(OpenBoundary("external" if b["type"] == "farfield" else b["type"],
                                  q=b["q"], level=b["level"], wave=b["wave"], ramp=b["ramp"],
                                  method=b["method"], filter_time=b["filter_time"],
                                  mass_time=b["mass_time"], measure=b["measure"],
                                  measure_distance=b["measure_distance"],
                                  surface_offset=(None if b.get("surface_offset", "auto") == "auto"
                                                  else b["surface_offset"])))
    if spec["settle"] > 0.0:
        ini = scene.initial
        moving = ("solitary wave" if ini.solitary is not None and scene.farfield is None else
                  "dam" if ini.dam is not None and x0 - dx < ini.dam.x < x1 + dx else
                  "velocity" if float(ini.velocity) != 0.0 else None)
        if moving:
            raise SceneError(f"nearfield.settle = {spec['settle']:g}: not with an initial {moving} "
                             f"in the near field (settling damps every velocity; allowed: still water)")
        for side in ("left", "right"):
            if spec[side] != "wall" and spec[side]["type"] == "wave":
                raise SceneError(f"nearfield.settle = {spec['settle']:g}: not with a wave side "
                                 f"(nearfield.{side}), which generates its wave from t = 0")
    if spec["backend"] == "cuda":
        from sph.device import device_status
        ok, what = device_status()
        if not ok:
            raise SceneError(f"nearfield.backend = \"cuda\": {what}; allowed here: \"cpu\" (the default)")
    model = WCSPH2D(x0, x1, dx, bed=scene.bed, left=sides[0], right=sides[1], surface=surface, velocity=velocity,
                   gravity=scene.gravity, density=spec["density"], sound_speed=c0,
                   smoothing_ratio=spec["smoothing_ratio"], cfl=spec["cfl"], viscosity=visc,
                   density_diffusion=diff, kernel_gradient_correction=kgc, top=spec["top"],
                   layers=spec["layers"], wall_viscosity=spec["slip"] == "no-slip",
                   column_spacing=spec["column_spacing"], kinematics=kinematics,
                   buffer_layers=spec["buffer_layers"],
                   friction=(BedFrictionManning(spec["friction"]["n"])
                             if spec["friction"] is not None else None), backend=spec["backend"])
    if spec["perturbation"] is not None:
        model.perturb(spec["perturbation"]["jitter"], spec["perturbation"]["seed"])
    return model
