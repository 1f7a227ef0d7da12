"""Optional physics terms of the near field, and its side boundaries.

A term is a small frozen class holding its parameters. A model built with a
term set to ``None`` never evaluates it: the pair loop receives ``None`` for
that argument and numba compiles a specialisation without the branch
(DESIGN.md, "only the effects a scene calls for"). Each costs a few flops per
pair when present; ``benchmarks/sph_throughput.py`` measures it.

| term | what | reference | cost | suits |
| --- | --- | --- | --- | --- |
| ``ViscosityArtificial(alpha, beta)`` | Pi_ab = (-alpha c0 mu_ab + beta mu_ab^2) / rho_bar on approaching pairs | Monaghan 1992 | ~10 flops/pair (+3 with beta) | violent flows (dam break): stabilises, alpha 0.01-0.1; beta: breakers |
| ``ViscosityLaminar(nu)`` | Morris et al. 1997 laminar stress, nu in m^2/s | Morris, Fox & Zhu 1997 | ~12 flops/pair, adds the limit dt <= 0.125 h^2/nu | physical viscosity, low Reynolds numbers |
| ``ViscosityMixingLength(length, alpha, nu)`` | nu_a = nu + length^2 abs(S_a) per particle (the strain rate's norm, lagged a step) in the Morris operator, plus the artificial term at alpha | Prandtl 1925; Smagorinsky 1963; Dalrymple & Rogers 2006 | ~25 flops/pair, 1 state row, adds dt <= 0.125 h^2 / max nu | breaking waves: the viscosity where the flow shears (a roller, a bore), little in a shoaling wave |
| ``ViscosityBreaking(alpha, alpha_broken, onset, memory)`` | the artificial term at alpha, raised to alpha_broken on particles that have broken: abs(u_a) >= onset sqrt(g d) (d the still depth under the particle), remembered along the path with an e-folding time ``memory`` | kinematic breaking criterion (e.g. Perlin, Choi & Tian 2013); the breaker's Lagrangian marker: a roller's turbulence carried with the water | ~12 flops/pair, 1 state row | breaking waves: a low alpha keeps the shoaling wave, the broken water loses its energy |
| ``DensityDiffusionMolteni(delta)`` | delta-SPH, 2 delta h c0 sum (rho_b - rho_a) F V_b | Molteni & Colagrossi 2009 | ~6 flops/pair | smooth pressure; biased at rest (diffuses the hydrostatic density gradient) |
| ``DensityDiffusionFourtakas(delta)`` | the same minus the hydrostatic density difference of the pair | Fourtakas et al. 2019 | ~8 flops/pair | the default: unbiased in hydrostatics |
| ``DensityDiffusionAntuono(delta)`` | the same minus the pair's renormalised density gradients (lagged a step) | Antuono et al. 2010 | ~14 flops/pair, 2 state rows | unbiased on any linear density field, at the free surface too: no packing with the kernel-gradient correction |
| ``KernelGradientCorrection()`` | pressure gradient with grad W corrected by the lattice moment matrix, lagged one step | Bonet & Lok 1999 | ~15 flops/pair | removes the ~2.5 % hydrostatic bias of Wendland C2 at h = 1.3 dx |
| ``BedFrictionManning(n)`` | Manning's bed stress rho g n^2 abs(V) V / h^(1/3) per column of dx (V its mean velocity), semi-implicit, carried by the particles within dx of the bed, after the update (``kernels.friction``) | Manning 1891; Chow 1959 for n | one pass over the particles, no pair work | a rough or thin-film swash (the far field's friction on the same bed) |
"""
import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np


def _check(name, value, lo=0.0, strict=False):
    ok = math.isfinite(value) and (value > lo if strict else value >= lo)
    if not ok:
        raise ValueError(f"{name} = {value!r}: must be a finite number {'>' if strict else '>='} {lo:g}")


@dataclass(frozen=True)
class ViscosityArtificial:
    """Monaghan (1992) artificial viscosity, doi:10.1146/annurev.aa.30.090192.002551.

    Pi_ab = (-alpha c0 mu_ab + beta mu_ab^2) / rho_bar_ab,
    mu_ab = h v_ab.x_ab / (r^2 + 0.01 h^2), on approaching pairs only
    (v_ab.x_ab < 0); dimensionless alpha and beta. The alpha term is a
    kinematic viscosity nu ~ alpha h c0 / 8 in 2D. The beta term (Monaghan
    1992's quadratic, von Neumann-Richtmyer term; 0 by default, and then not
    compiled) grows with the pair's approach speed |mu| ~ |v_ab|: beta |mu| / c0
    adds to alpha where neighbours close at ~1 m/s (a breaker's jet landing,
    a bore's front: +0.1 at beta = 2, c0 = 20 m/s) and ~1e-4 in a shoaling
    wave (|v_ab| ~ 1e-3 m/s between neighbours), so a low alpha keeps the
    wave and the breaker still loses its energy.
    """

    alpha: float = 0.01
    beta: float = 0.0

    def __post_init__(self):
        _check("viscosity.alpha", self.alpha)
        _check("viscosity.beta", self.beta)

    def describe(self):
        return (f"artificial viscosity (Monaghan 1992), alpha = {self.alpha:g}"
                + (f", beta = {self.beta:g}" if self.beta > 0.0 else ""))


@dataclass(frozen=True)
class ViscosityLaminar:
    """Laminar viscosity of Morris, Fox & Zhu (1997), doi:10.1006/jcph.1997.5776.

    dv_a/dt += sum_b m (mu_a + mu_b) x_ab.grad_a W_ab / (rho_a rho_b (r^2 + 0.01 h^2)) v_ab,
    mu = rho nu; nu in m^2/s (water: 1e-6).
    """

    nu: float = 1e-6

    def __post_init__(self):
        _check("viscosity.nu", self.nu)

    def describe(self):
        return f"laminar viscosity (Morris et al. 1997), nu = {self.nu:g} m^2/s"


@dataclass(frozen=True)
class ViscosityMixingLength:
    """An eddy viscosity from the strain rate: nu_a = nu + length^2 |S_a| (m^2/s).

    |S| = sqrt(2 S_ij S_ij) of the particle's velocity gradient (the SPH
    gradient, corrected when the kernel-gradient correction is on), taken in a
    step's pair loop and used in the next one's, through the laminar operator
    of Morris, Fox & Zhu (1997) with mu_a + mu_b = rho_a nu_a + rho_b nu_b.
    Prandtl's mixing length; with length = C_s dx (C_s ~ 0.1-0.2) it is the
    Smagorinsky (1963) closure that Dalrymple & Rogers (2006, Coastal Eng.
    53, doi:10.1016/j.coastaleng.2005.10.004) use for breaking waves in SPH.
    A surf zone's eddy viscosity, ~0.01 h sqrt(g h) (Svendsen 1987), is
    ~1e-3 m^2/s at h = 0.1 m; a roller's shear (~30 1/s) reaches it at
    length ~ 0.1 h (6 mm), while a shoaling wave's strain (~1 1/s) then gets
    30 times less: where artificial viscosity damps the wave everywhere, this
    damps it where it shears. ``alpha`` (default 0: not compiled) adds
    Monaghan's artificial term, ``nu`` (default water's 1e-6) the molecular
    viscosity. The explicit step then keeps dt <= 0.125 h^2 / max nu_a.

    ``rate = "vorticity"``: nu_a = nu + length^2 |omega_a| instead, omega =
    dw/dx - du/dz (the mixing-length form of Baldwin & Lomax 1978, AIAA
    78-257): a wave's irrotational orbital motion, which strains but does not
    rotate, then gets only the molecular nu, and the viscosity acts where the
    flow turns, in a breaker's roller and the bore behind it.
    """

    length: float
    alpha: float = 0.0
    nu: float = 1e-6
    rate: str = "strain"
    RATES = ("strain", "vorticity")  # the rates nu can follow, the first the default

    def __post_init__(self):
        _check("viscosity.length", self.length, strict=True)
        _check("viscosity.alpha", self.alpha)
        _check("viscosity.nu", self.nu)
        if self.rate not in self.RATES:
            raise ValueError(f"viscosity.rate = {self.rate!r}: allowed "
                             + ", ".join(repr(r) for r in self.RATES))

    def describe(self):
        rate = "|S|" if self.rate == "strain" else "|omega|"
        return (f"mixing-length viscosity, nu = {self.nu:g} + ({self.length:g} m)^2 {rate} m^2/s"
                + (f", artificial alpha = {self.alpha:g}" if self.alpha > 0.0 else ""))


@dataclass(frozen=True)
class ViscosityBreaking:
    """Monaghan's artificial viscosity with a breaking switch: alpha, alpha_broken where broken.

    Each fluid particle carries a breaker marker B (row NUT): 1 in a step whose
    new velocity meets the kinematic breaking criterion |u_a| >= onset
    sqrt(g d), d = level - z_b(x_a) the still depth under it (at least dx),
    otherwise the last step's B times exp(-dt / memory). A pair's artificial
    viscosity is alpha + (alpha_broken - alpha) (B_a + B_b) / 2. The
    criterion is the kinematic one of breaking (the crest's water overtakes the
    wave; Perlin, Choi & Tian 2013, Annu. Rev. Fluid Mech. 45,
    doi:10.1146/annurev-fluid-011212-140721, review it): in shallow water the
    long-wave speed sqrt(g d) stands for the crest speed. The marker travels with
    the particle: water that has gone through a roller keeps dissipating for
    ``memory`` seconds, the decay of a bore's turbulence behind its front, while
    the shoaling wave, whose particles move at ~0.2-0.6 sqrt(g d) on Hansen &
    Svendsen's slope, keeps the low alpha. ``level`` (m): the still level d is
    measured from; None: the initial surface's highest point in the region.
    """

    alpha: float = 0.02
    alpha_broken: float = 0.1
    onset: float = 1.0
    memory: float = 1.0
    level: float = None

    def __post_init__(self):
        _check("viscosity.alpha", self.alpha, strict=True)
        _check("viscosity.alpha_broken", self.alpha_broken)
        _check("viscosity.onset", self.onset, strict=True)
        _check("viscosity.memory", self.memory, strict=True)
        if self.level is not None and not math.isfinite(self.level):
            raise ValueError(f"viscosity.level = {self.level!r}: must be a finite number or None")

    def describe(self):
        return (f"artificial viscosity (Monaghan 1992), alpha = {self.alpha:g}, "
                f"{self.alpha_broken:g} on broken water (|u| >= {self.onset:g} sqrt(g d), "
                f"remembered {self.memory:g} s)")


@dataclass(frozen=True)
class _DensityDiffusion:
    """What the three delta-SPH terms share: the coefficient delta (~0.1), its check, the label.

    ``hydrostatic``: the pair's hydrostatic density difference is removed
    (Fourtakas); ``renormalised``: the pair's renormalised density gradients
    are (Antuono); neither: Molteni's plain term.
    """

    delta: float = 0.1
    hydrostatic = False
    renormalised = False
    _source = ""

    def __post_init__(self):
        _check("density_diffusion.delta", self.delta)

    def describe(self):
        return f"density diffusion ({self._source}), delta = {self.delta:g}"


@dataclass(frozen=True)
class DensityDiffusionMolteni(_DensityDiffusion):
    """delta-SPH density diffusion of Molteni & Colagrossi (2009), doi:10.1016/j.cpc.2008.12.004.

    d rho_a/dt += 2 delta h c0 sum_b (rho_b - rho_a) F_ab V_b (fluid neighbours),
    delta ~ 0.1. At rest it diffuses the hydrostatic density gradient (a small
    spurious flow near the surface); prefer ``DensityDiffusionFourtakas``.
    """

    _source = "Molteni & Colagrossi 2009"


@dataclass(frozen=True)
class DensityDiffusionFourtakas(_DensityDiffusion):
    """delta-SPH with the hydrostatic part removed (Fourtakas et al. 2019, doi:10.1016/j.compfluid.2019.06.009).

    d rho_a/dt += 2 delta h c0 sum_b (rho_b - rho_a - rho0 g (z_a - z_b)/c0^2) F_ab V_b:
    the term vanishes on the hydrostatic state, so a tank at rest stays at rest.
    """

    hydrostatic = True
    _source = "Fourtakas et al. 2019, hydrostatic-corrected"


@dataclass(frozen=True)
class DensityDiffusionAntuono(_DensityDiffusion):
    """delta-SPH with renormalised density gradients (Antuono, Colagrossi, Marrone & Molteni 2010,
    Comput. Phys. Commun. 181, doi:10.1016/j.cpc.2009.11.002).

    d rho_a/dt += 2 delta h c0 sum_b (rho_b - rho_a + (G_a + G_b) . x_ab / 2) F_ab V_b,
    G_a = sum_b (rho_b - rho_a) L_a grad_a W_ab V_b the density gradient renormalised
    by the kernel-gradient correction's L_a (the identity without it), taken in
    the previous step's pair loop. The term vanishes on every linear density
    field, at the free surface as well, where Fourtakas' hydrostatic
    difference does not match the equilibrium of the corrected pressure force:
    with the kernel-gradient correction that mismatch drives a steady flux of
    density from the interior into the surface layer, and the interior packs
    (the particles move closer than their density says) at the rate the flux
    takes density away. Costs two more state rows and ~6 flops per pair more
    than Fourtakas' term.
    """

    renormalised = True
    _source = "Antuono et al. 2010, renormalised gradients"


@dataclass(frozen=True)
class KernelGradientCorrection:
    """Kernel-gradient correction of the pressure gradient (Bonet & Lok 1999, doi:10.1016/S0045-7825(99)00051-1).

    grad W is replaced by L_ab grad W in the pressure term, L_ab = (L_a + L_b)/2
    (antisymmetric pair force: momentum conserved, the bed carries exactly the
    weight), L_a = (sum_b V_b F_ab x_ab x_ab^T)^-1 the inverse of the discrete
    first moment, which is the identity for exact integration and about 0.975 I
    on a square lattice at h = 1.3 dx: that deficit is the +2.5 % hydrostatic
    bias it removes. Wall particles carry the perfect-lattice value. L_a comes
    from a previous step's pair loop, refreshed every ``every`` steps (positions
    move < 0.05 dx per step), so the correction costs no extra pair loop. Where
    det(moment) < ``det_min`` (a badly truncated support, e.g. spray) L = I.
    (Applying L_a alone to the particle's sum is cheaper but not antisymmetric:
    measured, it left the bed pressure 2 % low in the still tank.)
    """

    det_min: float = 0.3
    every: int = 8

    def __post_init__(self):
        _check("kernel_gradient_correction.det_min", self.det_min, strict=True)
        if not (isinstance(self.every, int) and self.every >= 1):
            raise ValueError(f"kernel_gradient_correction.every = {self.every!r}: must be an integer >= 1")

    def describe(self):
        return f"kernel-gradient correction (Bonet & Lok 1999), det_min = {self.det_min:g}"


@dataclass(frozen=True)
class BedFrictionManning:
    """Manning bed friction on the water next to the bed: the far field's law on the same bed.

    tau_b = rho g n^2 |V| V / h^(1/3), n in s/m^(1/3) (Chow 1959, Open-Channel
    Hydraulics, table 5-6: glass 0.010, smooth cement 0.011, concrete 0.013),
    per column of width dx (V its mean velocity, h its depth), the column's loss
    carried by its fluid particles within one particle spacing of the bed
    (``kernels.friction``). Without it there is no friction term: a thin swash then
    decelerates under gravity and the artificial viscosity alone.
    """

    n: float

    def __post_init__(self):
        _check("friction.n", self.n)

    def describe(self):
        return f"Manning bed friction, n = {self.n:g} s/m^(1/3)"


class Wall:
    """A solid side: ``layers`` rows of boundary particles behind the fluid region's end."""

    name = "wall"

    def describe(self):
        return "wall"


class OpenBoundary:
    """An open side: a buffer zone of particles outside the region and its boundary state.

    The system itself is ``buffers.OpenSides``; this holds a side's settings.

    kind
        "open": the still state at t = 0 enters, waves leave; "discharge": ``q``
        (m^2/s towards +x), ``level`` (m) for supercritical inflow, ``ramp`` (s):
        q (1 - cos(pi t / ramp)) / 2 while t < ramp; "level": ``level`` (m);
        "wave": ``wave`` = {"kind": "solitary", "amplitude", "crest"} or
        {"kind": "sine" or "cnoidal", "amplitude", "period", "ramp" (s)}, the
        far field's waves (``waves1d.terms.Wave``); "external": the coupled side,
        whose entering invariant (and outside state in supercritical inflow) a
        coupler sets through ``WCSPH2D.set_external`` before every step.
    method
        "riemann" (default): the founding talk's table (``openbc.boundary_state``);
        "imposed": the velocity fixed at a discharge or wave side, the depth at
        a level or open side, the rest extrapolated (the talk's first method,
        kept for comparison).
    filter_time
        s; the measured inside state is relaxed over this time (exponential
        average; 0: none). Default 2h / sqrt(g H), the time a long wave takes
        to cross one kernel support: it smooths the particle noise of the
        measured depth and leaves waves longer than a few supports untouched.
    mass_time
        s, optional: integral action that makes the flux the buffer books follow
        what its particles carry in subcritical flow (each volume dC its bounded
        account writes off lowers the inward velocity by dC / (h_b mass_time);
        the correction leaks away over 10 mass_time). None or 0: off.
    measure
        How the inside state is read: "kernel" (default: the kernel-sum density,
        water where rho > 0.5 rho0, the rule of the free-surface columns) or
        "volume" (the particles' own water, ``kernels.volume_line``). See
        ``WCSPH2D.interface_state``.
    measure_distance
        m, optional: how far inside the region the measuring line sits. Default
        5h at an external (coupled) side read by the kernel sum, 2h (one kernel
        support) elsewhere: at 2h a coupled side reads the fluid its own buffer
        disturbs (``benchmarks/coupled_validation.py regular`` shows both).
    surface_offset
        The buffer's pressure surface stands delta below its depth, delta being
        the kernel-sum surface less the pressure surface the fluid shows on the
        measuring line (``buffers.OpenSides.set_buffers``). "follow" relaxes
        delta with the measurement; "hold" keeps its value of t = 0 (after
        ``WCSPH2D.settle``, through which it follows); None (default): "follow",
        unless a ``coupling.Coupler`` with ``profile = "dispersive"`` drives the
        side, which then holds it: that profile carries the non-hydrostatic
        pressure under a crest itself, which a followed delta would count twice.
    """

    name = "open"

    def __init__(self, kind, q=math.nan, level=math.nan, wave=None, method="riemann",
                 filter_time=None, mass_time=None, measure="kernel", measure_distance=None,
                 surface_offset=None, ramp=0.0):
        if kind not in ("open", "discharge", "level", "wave", "external"):
            raise ValueError(f"open boundary kind = {kind!r}: allowed 'open', 'discharge', 'level', "
                             f"'wave', 'external'")
        if method not in ("riemann", "imposed"):
            raise ValueError(f"method = {method!r}: allowed 'riemann', 'imposed'")
        if measure not in ("kernel", "volume"):
            raise ValueError(f"measure = {measure!r}: allowed 'kernel', 'volume'")
        self.measure = measure
        if surface_offset not in (None, "follow", "hold"):
            raise ValueError(f"surface_offset = {surface_offset!r}: allowed 'follow', 'hold'")
        self.surface_offset = surface_offset
        if kind == "discharge" and not math.isfinite(q):
            raise ValueError("a discharge side needs a finite q (m^2/s)")
        if kind == "level" and not math.isfinite(level):
            raise ValueError("a level side needs a finite level (m)")
        if kind == "wave" and (not isinstance(wave, dict)
                               or wave.get("kind") not in ("solitary", "sine", "cnoidal")):
            raise ValueError("a wave side needs wave = {kind = 'solitary'|'sine'|'cnoidal', ...}")
        if filter_time is not None:
            _check("filter_time", filter_time)
        self.kind, self.q, self.level, self.wave = kind, float(q), float(level), wave
        self.ramp = float(ramp)  # a discharge side's start-up time (s), ``waves1d.terms.Discharge``
        self.method = method
        self.filter_time = filter_time
        if mass_time is not None:
            _check("mass_time", mass_time)
        self.mass_time = mass_time
        if measure_distance is not None:
            _check("measure_distance", measure_distance, strict=True)
        self.measure_distance = measure_distance

    def describe(self):
        extra = {"open": "", "discharge": f", q = {self.q:g} m^2/s"
                 + ("" if math.isnan(self.level) else f", level {self.level:g} m if supercritical")
                 + (f", ramped up over {self.ramp:g} s" if self.ramp > 0.0 else ""),
                 "level": f", level {self.level:g} m", "wave": f", wave {self.wave}",
                 "external": ": coupled, invariant set by the coupler"}[self.kind]
        return f"{self.kind}{extra} (buffer zone, {self.method} boundary state)"


PairTerms = namedtuple("PairTerms", "alpha nu delta hydro_dg kgc beta_coef renorm eddy brk")


def pair_terms(viscosity, density_diffusion, kgc, h, dx, rho0, g, c0, level0):
    """The optional terms as the pair loop takes them (``kernels.force_and_update``): None where absent.

    ``alpha`` the artificial viscosity (the breaking switch's and the mixing length's too, when
    they have one), ``nu`` the laminar viscosity, ``delta`` the density diffusion, ``hydro_dg``
    = rho0 g / c0^2 for Fourtakas' hydrostatic difference per metre, ``renorm`` the same for
    Antuono's renormalised gradients (the buffer's hydrostatic gradient), ``kgc`` the
    correction's determinant threshold, ``beta_coef`` = 2 beta h^2 of the quadratic
    viscosity, ``eddy`` = (l^2, nu0, 1 from the vorticity / 0 from the strain rate) of the
    mixing length (each particle's nu in row NUT), ``brk`` = (r, onset^2 g, still level,
    least depth dx, memory) of the breaking switch (each particle's breaker marker in row
    NUT); ``level0`` is the highest wet initial surface, the switch's default still level.
    """
    v = viscosity
    alpha = (v.alpha if isinstance(v, (ViscosityArtificial, ViscosityBreaking))
             or (isinstance(v, ViscosityMixingLength) and v.alpha > 0.0) else None)
    # eddy and brk are small arrays, not tuples: numba's parallel loop passes the terms to its
    # threads member by member, and takes a tuple inside them for an array of unknown shape
    eddy = (np.array([v.length ** 2, v.nu, 1.0 if v.rate == "vorticity" else 0.0])
            if isinstance(v, ViscosityMixingLength) else None)
    brk = None
    if isinstance(v, ViscosityBreaking):
        level = v.level if v.level is not None else level0
        brk = np.array([0.5 * (v.alpha_broken / v.alpha - 1.0), v.onset ** 2 * g, float(level), dx, v.memory])
    beta_coef = 2.0 * v.beta * h ** 2 if isinstance(v, ViscosityArtificial) and v.beta > 0.0 else None
    nu = v.nu if isinstance(v, ViscosityLaminar) else None
    dd = density_diffusion
    dg = rho0 * g / c0 ** 2
    return PairTerms(alpha=alpha, nu=nu, delta=dd.delta if dd is not None else None,
                     hydro_dg=dg if dd is not None and dd.hydrostatic else None,
                     kgc=kgc.det_min if kgc is not None else None, beta_coef=beta_coef,
                     renorm=dg if dd is not None and dd.renormalised else None, eddy=eddy, brk=brk)
