"""Analytic reference solutions for the 1D shallow-water far field.

Every function here is a closed-form (or root-found) solution that a headline
case is compared against. All quantities are SI (m, s), x runs along the
channel, z is up, and the gravity g is a parameter (default 9.81 m/s^2).
Inputs are numpy arrays of x (or scalars); outputs are numpy arrays.

Equations
---------
Steady frictionless flow over a bed z_b(x) with unit discharge q (m^2/s)
conserves the Bernoulli head between hydraulic jumps,

    E = q^2 / (2 g h^2) + h + z_b,                                   (1)

and across a jump conserves the momentum function (per unit width, divided
by the density and g),

    M(h) = q^2 / (g h) + h^2 / 2.                                    (2)

For a given specific energy e = E - z_b, (1) has a subcritical root
h > h_c and a supercritical root h < h_c, with the critical depth
h_c = (q^2 / g)^(1/3) where e reaches its minimum 3 h_c / 2 and the Froude
number Fr = q / (h sqrt(g h)) is 1.

Dam breaks (Ritter 1892, Stoker 1957) are self-similar in xi = (x - x_dam)/t.
The left rarefaction keeps the Riemann invariant u + 2 sqrt(g h) = 2 c_l,

    h = (2 c_l - xi)^2 / (9 g),   u = 2 (xi + c_l) / 3,              (3)

and a shock of speed S between (h_1, u_1) and (h_2, u_2) obeys the
Rankine-Hugoniot conditions

    S (h_2 - h_1) = h_2 u_2 - h_1 u_1,
    S (h_2 u_2 - h_1 u_1) = (h_2 u_2^2 + g h_2^2 / 2) - (h_1 u_1^2 + g h_1^2 / 2).   (4)

References
----------
- Goutal, N., Maurel, F. (1997). Proceedings of the 2nd workshop on dam-break
  wave simulation. EDF-DER report HE-43/97/016/B. (The bump test cases.)
- MacDonald, I., Baines, M. J., Nichols, N. K., Samuels, P. G. (1997). Analytic
  benchmark solutions for open-channel flows. J. Hydraul. Eng. 123(11),
  1041-1045. doi:10.1061/(ASCE)0733-9429(1997)123:11(1041).
- Delestre, O., Lucas, C., Ksinant, P.-A., Darboux, F., Laguerre, C., Vo, T.N.T.,
  James, F., Cordier, S. (2013). SWASHES: a compilation of shallow water
  analytic solutions for hydraulic and environmental studies. Int. J. Numer.
  Meth. Fluids 72(3), 269-300. doi:10.1002/fld.3741.
- Ritter, A. (1892). Die Fortpflanzung der Wasserwellen. Zeitschrift des
  Vereines Deutscher Ingenieure 36(33), 947-954.
- Stoker, J. J. (1957). Water Waves: The Mathematical Theory with
  Applications. Interscience, New York.
- Serre, F. (1953). Contribution a l'etude des ecoulements permanents et
  variables dans les canaux. La Houille Blanche 8(3), 374-388.
  doi:10.1051/lhb/1953034.
- Su, C. H., Gardner, C. S. (1969). Korteweg-de Vries equation and
  generalizations. III. J. Math. Phys. 10(3), 536-539. doi:10.1063/1.1664873.
- Synolakis, C. E. (1987). The runup of solitary waves. J. Fluid Mech. 185,
  523-545. doi:10.1017/S002211208700329X.
- Synolakis, C. E., Bernard, E. N., Titov, V. V., Kanoglu, U., Gonzalez, F. I.
  (2008). Validation and verification of tsunami numerical models. Pure Appl.
  Geophys. 165, 2197-2228. doi:10.1007/s00024-004-0427-y. (NTHMP benchmarks.)
"""
import os
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "bump_bed", "bump_regime", "bump_steady", "bump_shock_position",
    "ritter", "stoker", "stoker_middle_state",
    "sgn_solitary",
    "synolakis_runup", "load_bp1_profiles", "load_bp1_gauges",
    "l1_error",
]

GRAVITY = 9.81
BUMP_REGIMES = ("subcritical", "transcritical", "shock")

# brentq tolerances: xtol absolute in metres (well below round-off of any depth
# we use), rtol the tightest scipy allows (4 machine epsilons).
_XTOL = 1e-15
_RTOL = 4.0 * np.finfo(float).eps
# How far the specific energy may sit below the critical value 3 h_c / 2 and
# still be taken as critical (relative, a few round-offs of E).
_CRITICAL_SLACK = 1e-12


# --------------------------------------------------------------------------
# Steady flow over a parabolic bump (Goutal & Maurel 1997)
# --------------------------------------------------------------------------

def bump_bed(x, center=10.0, half_width=2.0, height=0.2):
    """Bed of the Goutal & Maurel (1997) bump, z_b (m).

    z_b = height (1 - ((x - center) / half_width)^2) for |x - center| < half_width,
    0 elsewhere. The standard case is center 10 m, half_width 2 m, height 0.2 m
    in a 25 m channel; the SPHERIC talk uses center 5 m in a 10 m channel.
    """
    s = (np.asarray(x, dtype=float) - center) / half_width
    return np.where(np.abs(s) < 1.0, height * (1.0 - s * s), 0.0)


def _critical_depth(q, g):
    """h_c = (q^2 / g)^(1/3) (m): the depth where Fr = 1 for unit discharge q."""
    return (q * q / g) ** (1.0 / 3.0)


def _momentum_function(h, q, g):
    """M = q^2 / (g h) + h^2 / 2 (m^2), eq. (2): equal on both sides of a jump."""
    return q * q / (g * h) + 0.5 * h * h


def _depth_at_energy(e, q, g, branch):
    """The root h of q^2 / (2 g h^2) + h = e on one branch (scalar).

    branch "subcritical" brackets [h_c, e], "supercritical" brackets
    [q / sqrt(2 g e), h_c]; both ends have residuals of opposite sign
    whenever e >= 3 h_c / 2. An e below that by no more than round-off is
    taken as critical (returns h_c); further below there is no real depth.
    """
    if q == 0.0:
        return e if branch == "subcritical" else 0.0
    hc = _critical_depth(q, g)
    deficit = 1.5 * hc - e      # residual of the Bernoulli equation at h = h_c
    if deficit >= 0.0:
        if deficit <= _CRITICAL_SLACK * max(e, hc):
            return hc
        raise ValueError(
            f"specific energy {e:.6g} m is below the critical value {1.5 * hc:.6g} m "
            f"for q = {q:.6g} m^2/s: no steady depth exists there")

    def residual(h):
        return q * q / (2.0 * g * h * h) + h - e

    if branch == "subcritical":
        return brentq(residual, hc, e, xtol=_XTOL, rtol=_RTOL, maxiter=200)
    return brentq(residual, q / np.sqrt(2.0 * g * e), hc, xtol=_XTOL, rtol=_RTOL, maxiter=200)


def _depths_at_energy(e, q, g, branch):
    """Vectorised _depth_at_energy; solves once per distinct e (flat reaches repeat)."""
    e = np.asarray(e, dtype=float)
    values, inverse = np.unique(e.ravel(), return_inverse=True)
    roots = np.array([_depth_at_energy(v, q, g, branch) for v in values])
    return roots[inverse].reshape(e.shape)


def _outlet_head(q, h_out, g, zb_out):
    """Bernoulli head E (m) set by the outlet depth h_out over bed zb_out."""
    return q * q / (2.0 * g * h_out * h_out) + h_out + zb_out


def _jump_position(q, e_out, g, center, half_width, height):
    """x of the stationary jump on the lee slope, or None if there is none.

    Upstream of the jump: the supercritical branch of the crest-controlled head
    E_c = 3 h_c / 2 + height. Downstream: the subcritical branch of the outlet
    head e_out < E_c, which exists only where e_out - z_b >= 3 h_c / 2, i.e. for
    x >= x_min on the lee slope. At x_min the subcritical depth is critical, so
    M_sup - M_sub > 0 there (M is least at h_c); M_sub and M_sup both grow
    downstream. A root of M_sup = M_sub on [x_min, center + half_width] is the
    jump; if M_sup still exceeds M_sub at the foot of the bump the jump is
    swept out of the channel (supercritical to the outlet).
    """
    hc = _critical_depth(q, g)
    e_crest = 1.5 * hc + height
    if e_out >= e_crest:
        return None                        # the outlet drowns the crest: subcritical
    margin = e_out - 1.5 * hc               # the largest z_b the outlet branch can cross
    if margin < 0.0:
        return None
    x_min = center + half_width * np.sqrt(max(0.0, 1.0 - margin / height))
    x_foot = center + half_width

    def momentum_gap(x):
        zb = float(bump_bed(x, center, half_width, height))
        h_sup = _depth_at_energy(e_crest - zb, q, g, "supercritical")
        h_sub = _depth_at_energy(e_out - zb, q, g, "subcritical")
        return _momentum_function(h_sup, q, g) - _momentum_function(h_sub, q, g)

    gap_foot = momentum_gap(x_foot)
    if gap_foot > 0.0:
        return None
    if gap_foot == 0.0:
        return x_foot
    return brentq(momentum_gap, x_min, x_foot, xtol=1e-13, rtol=_RTOL, maxiter=200)


def bump_regime(q, h_out, g=GRAVITY, center=10.0, half_width=2.0, height=0.2, x_end=25.0):
    """Which steady regime the bump flow takes: "subcritical", "transcritical" or "shock".

    The inflow is taken as subcritical (q imposed upstream, as in Goutal &
    Maurel 1997). If the outlet depth h_out (m, at x_end) is subcritical and its
    Bernoulli head E_out is at least the crest's critical head 3 h_c / 2 + height,
    the flow is subcritical everywhere. Otherwise the crest is critical; the
    flow is then "shock" if h_out is given, subcritical, and a jump fits on the
    lee slope (see ``bump_shock_position``), else "transcritical" (supercritical
    from the crest to the outlet, h_out unused).
    """
    return _bump_solution_type(q, h_out, g, center, half_width, height, x_end)[0]


def _bump_solution_type(q, h_out, g, center, half_width, height, x_end):
    """(regime, outlet head or None, jump x or None)."""
    if height <= 0.0:
        raise ValueError(f"height must be > 0 m, got {height}")
    if h_out is None:
        return "transcritical", None, None
    hc = _critical_depth(q, g)
    e_out = _outlet_head(q, h_out, g, float(bump_bed(x_end, center, half_width, height)))
    if h_out <= hc:
        return "transcritical", e_out, None
    if e_out >= 1.5 * hc + height:
        return "subcritical", e_out, None
    x_jump = _jump_position(q, e_out, g, center, half_width, height)
    if x_jump is None or x_jump > x_end:
        return "transcritical", e_out, None
    return "shock", e_out, x_jump


def bump_steady(x, q, h_out, g=GRAVITY, center=10.0, half_width=2.0, height=0.2,
                x_end=25.0, regime=None):
    """Depth h(x) (m) of steady frictionless flow over the parabolic bump.

    Solves the Bernoulli equation (1) point by point with a bracketed root
    (scipy.optimize.brentq) on the branch the regime calls for:

    - "subcritical" (Goutal & Maurel: q = 4.42 m^2/s, h_out = 2 m): head from the
      outlet, E = q^2 / (2 g h_out^2) + h_out, subcritical branch everywhere.
    - "transcritical" (q = 1.53 m^2/s; h_out = 0.66 m cannot reach upstream):
      critical at the crest, E = 3 h_c / 2 + height; subcritical upstream of the
      crest, supercritical downstream. h_out is not used.
    - "shock" (q = 0.18 m^2/s, h_out = 0.33 m): as "transcritical" up to a
      stationary hydraulic jump where the momentum function (2) of the
      supercritical branch equals that of the subcritical branch of the outlet
      head; subcritical from there to the outlet. At x >= x_jump the
      subcritical value is returned, at x < x_jump the supercritical one.

    Parameters
    ----------
    x : array_like, positions along the channel (m).
    q : unit discharge (m^2/s), > 0.
    h_out : outlet depth (m) at x_end, or None (then the crest is critical and
        the flow supercritical downstream of it).
    g : gravity (m/s^2).
    center, half_width, height : the bump (m), see ``bump_bed``.
    x_end : where h_out is imposed (m).
    regime : None to detect it (``bump_regime``), or one of "subcritical",
        "transcritical", "shock" to insist on it (ValueError if impossible).

    References: Goutal & Maurel (1997); MacDonald et al. (1997),
    doi:10.1061/(ASCE)0733-9429(1997)123:11(1041); SWASHES, Delestre et al.
    (2013), doi:10.1002/fld.3741.
    """
    if q <= 0.0:
        raise ValueError(f"q must be > 0 m^2/s, got {q}")
    if regime is not None and regime not in BUMP_REGIMES:
        raise ValueError(f"regime must be None or one of {BUMP_REGIMES}, got {regime!r}")
    detected, e_out, x_jump = _bump_solution_type(q, h_out, g, center, half_width, height, x_end)
    if regime is None:
        regime = detected
    elif regime != detected and not (regime == "transcritical" and detected == "shock"):
        raise ValueError(
            f"regime {regime!r} is impossible for q = {q} m^2/s, h_out = {h_out} m "
            f"(the data give {detected!r})")

    x = np.asarray(x, dtype=float)
    zb = bump_bed(x, center, half_width, height)
    if regime == "subcritical":
        return _depths_at_energy(e_out - zb, q, g, "subcritical")

    hc = _critical_depth(q, g)
    e_crest = 1.5 * hc + height
    upstream = x < center
    h = np.empty_like(x)
    h[upstream] = _depths_at_energy(e_crest - zb[upstream], q, g, "subcritical")
    h[~upstream] = _depths_at_energy(e_crest - zb[~upstream], q, g, "supercritical")
    if regime == "shock":
        below = x >= x_jump
        h[below] = _depths_at_energy(e_out - zb[below], q, g, "subcritical")
    return h


def bump_shock_position(q, h_out, g=GRAVITY, center=10.0, half_width=2.0, height=0.2):
    """x (m) of the stationary hydraulic jump on the lee of the bump.

    The outlet (depth h_out, m) is taken on the flat bed. The jump is where the
    momentum function (2) of the supercritical branch of the crest-critical
    head equals that of the subcritical branch of the outlet head; found with
    brentq on the lee slope. For q = 0.18 m^2/s, h_out = 0.33 m, g = 9.81 m/s^2
    it is 1.6656 m downstream of the crest (11.6656 m for the standard bump
    centred at 10 m; 6.6656 m in the 10 m channel centred at 5 m).
    Raises ValueError when the data give no jump (subcritical flow, or a jump
    swept out of the channel).

    References: Goutal & Maurel (1997); SWASHES, Delestre et al. (2013),
    doi:10.1002/fld.3741.
    """
    hc = _critical_depth(q, g)
    if h_out <= hc:
        raise ValueError(f"h_out = {h_out} m is supercritical (h_c = {hc:.6g} m): no jump")
    x_jump = _jump_position(q, _outlet_head(q, h_out, g, 0.0), g, center, half_width, height)
    if x_jump is None:
        raise ValueError(f"no stationary jump on the bump for q = {q} m^2/s, h_out = {h_out} m")
    return x_jump


# --------------------------------------------------------------------------
# Dam breaks (Ritter 1892, Stoker 1957)
# --------------------------------------------------------------------------

def ritter(x, t, h_left, x_dam, g=GRAVITY):
    """Dam break onto a dry bed (Ritter 1892): (h, u) in m and m/s.

    With c_l = sqrt(g h_left) and xi = (x - x_dam) / t:

        xi <= -c_l:          h = h_left, u = 0
        -c_l < xi < 2 c_l:   h = (2 c_l - xi)^2 / (9 g), u = 2 (xi + c_l) / 3
        xi >= 2 c_l:         h = 0, u = 0  (dry; the front moves at 2 c_l)

    At t <= 0 the initial step (h_left for x < x_dam, dry beyond) is returned.
    Reference: Ritter (1892); SWASHES, Delestre et al. (2013),
    doi:10.1002/fld.3741.
    """
    x = np.asarray(x, dtype=float)
    if t <= 0.0:
        return np.where(x < x_dam, float(h_left), 0.0), np.zeros_like(x)
    c_l = np.sqrt(g * h_left)
    xi = (x - x_dam) / t
    fan = (xi > -c_l) & (xi < 2.0 * c_l)
    h = np.where(xi <= -c_l, float(h_left), 0.0)
    u = np.zeros_like(x)
    h[fan] = (2.0 * c_l - xi[fan]) ** 2 / (9.0 * g)
    u[fan] = 2.0 * (xi[fan] + c_l) / 3.0
    return h, u


def stoker_middle_state(h_left, h_right, g=GRAVITY):
    """Middle state of the wet-bed dam break: (h_m, u_m, shock_speed) in m, m/s, m/s.

    Both sides at rest, h_left > h_right > 0. The left rarefaction gives
    u_m = 2 (sqrt(g h_left) - sqrt(g h_m)); the right shock into still water
    gives, from (4), u_m = (h_m - h_right) sqrt(g (h_m + h_right) / (2 h_m h_right)).
    Their difference is positive at h_m = h_right and negative at h_m = h_left,
    so brentq finds h_m in between. The shock speed is S = h_m u_m / (h_m - h_right).
    Reference: Stoker (1957), ch. 10; SWASHES, Delestre et al. (2013),
    doi:10.1002/fld.3741.
    """
    if not h_left > h_right > 0.0:
        raise ValueError(f"need h_left > h_right > 0 m, got {h_left}, {h_right}")
    c_l = np.sqrt(g * h_left)

    def velocity_gap(h_m):
        rarefaction = 2.0 * (c_l - np.sqrt(g * h_m))
        shock = (h_m - h_right) * np.sqrt(0.5 * g * (h_m + h_right) / (h_m * h_right))
        return rarefaction - shock

    h_m = brentq(velocity_gap, h_right, h_left, xtol=_XTOL, rtol=_RTOL, maxiter=200)
    u_m = 2.0 * (c_l - np.sqrt(g * h_m))
    shock_speed = h_m * u_m / (h_m - h_right)
    return h_m, u_m, shock_speed


def stoker(x, t, h_left, h_right, x_dam, g=GRAVITY):
    """Wet-bed dam break (Stoker 1957): (h, u) in m and m/s.

    With c_l = sqrt(g h_left), c_m = sqrt(g h_m), xi = (x - x_dam) / t and the
    middle state from ``stoker_middle_state``:

        xi <= -c_l:               h = h_left, u = 0
        -c_l < xi < u_m - c_m:    rarefaction, eq. (3)
        u_m - c_m <= xi < S:      h = h_m, u = u_m
        xi >= S:                  h = h_right, u = 0

    h_right = 0 falls back to ``ritter``. At t <= 0 the initial step is returned.
    Reference: Stoker (1957); SWASHES, Delestre et al. (2013), doi:10.1002/fld.3741.
    """
    if h_right == 0.0:
        return ritter(x, t, h_left, x_dam, g)
    x = np.asarray(x, dtype=float)
    if t <= 0.0:
        return np.where(x < x_dam, float(h_left), float(h_right)), np.zeros_like(x)
    h_m, u_m, shock_speed = stoker_middle_state(h_left, h_right, g)
    c_l = np.sqrt(g * h_left)
    fan_end = u_m - np.sqrt(g * h_m)
    xi = (x - x_dam) / t
    h = np.where(xi <= -c_l, float(h_left), float(h_right))
    u = np.zeros_like(x)
    fan = (xi > -c_l) & (xi < fan_end)
    h[fan] = (2.0 * c_l - xi[fan]) ** 2 / (9.0 * g)
    u[fan] = 2.0 * (xi[fan] + c_l) / 3.0
    middle = (xi >= fan_end) & (xi < shock_speed)
    h[middle] = h_m
    u[middle] = u_m
    return h, u


# --------------------------------------------------------------------------
# Solitary wave of the Serre-Green-Naghdi equations
# --------------------------------------------------------------------------

def sgn_solitary(x, amplitude, depth, crest, t=0.0, g=GRAVITY):
    """Exact solitary wave of the Serre-Green-Naghdi equations, moving towards +x.

        eta = a sech^2(k (x - crest - c t)),
        c = sqrt(g (h + a)),  k = sqrt(3 a / (4 h^2 (h + a))),
        u = c eta / (h + eta)

    with a = amplitude (m), h = depth (m, still water), crest the crest
    position at t = 0 (m). Returns (eta, u) in m and m/s. The velocity makes
    the mass flux (h + eta) u = c eta, so the profile translates unchanged;
    the profile solves (eta')^2 = 3 eta^2 (a - eta) / (h^2 (h + a)).
    References: Serre (1953), doi:10.1051/lhb/1953034; Su & Gardner (1969),
    doi:10.1063/1.1664873.
    """
    a, h = float(amplitude), float(depth)
    c = np.sqrt(g * (h + a))
    k = np.sqrt(3.0 * a / (4.0 * h * h * (h + a)))
    eta = a / np.cosh(k * (np.asarray(x, dtype=float) - crest - c * t)) ** 2
    return eta, c * eta / (h + eta)


# --------------------------------------------------------------------------
# NTHMP benchmark problem 1: solitary wave run-up on a plane beach
# --------------------------------------------------------------------------

_BP1_FOLDER = Path("solitary_runup_synolakis_1987") / "analytic_bp1"
_BP1_PROFILES = "canonical_profiles.txt"
_BP1_GAUGES = "canonical_ts.txt"


def synolakis_runup(H_over_d, cot_beta):
    """Maximum run-up of a non-breaking solitary wave on a plane beach, R/d.

        R / d = 2.831 sqrt(cot beta) (H / d)^(5/4)

    H/d: wave height over offshore depth; cot_beta: beach slope 1 : cot_beta.
    For BP1 (H/d = 0.019, cot beta = 19.85) this gives 0.0890.
    Reference: Synolakis (1987), doi:10.1017/S002211208700329X;
    NTHMP benchmark 1, Synolakis et al. (2008), doi:10.1007/s00024-004-0427-y.
    """
    return 2.831 * np.sqrt(np.asarray(cot_beta, dtype=float)) * np.asarray(H_over_d, dtype=float) ** 1.25


def _bp1_file(name, path):
    """Locate a BP1 file: an explicit path (file or folder), else
    $WAVECOUPLE_DATA/<BP1 folder>/name, else <repo>/../shared/data/<BP1 folder>/name."""
    if path is not None:
        candidates = [Path(path)]
        if Path(path).is_dir():
            candidates = [Path(path) / name, Path(path) / _BP1_FOLDER / name]
    else:
        candidates = []
        if os.environ.get("WAVECOUPLE_DATA"):
            candidates.append(Path(os.environ["WAVECOUPLE_DATA"]) / _BP1_FOLDER / name)
        candidates.append(Path(__file__).resolve().parents[2] / "shared" / "data" / _BP1_FOLDER / name)
        candidates.append(Path(__file__).resolve().parent / "data" / _BP1_FOLDER / name)
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    tried = ", ".join(str(c) for c in candidates)
    raise FileNotFoundError(
        f"BP1 analytic data {name!r} not found (tried {tried}); set WAVECOUPLE_DATA to the "
        f"data folder that holds {_BP1_FOLDER}, or pass path=")


def load_bp1_profiles(path=None):
    """Synolakis (1987) analytic free-surface profiles of NTHMP BP1 (H/d = 0.019).

    Reads canonical_profiles.txt: four header lines, then a line of column
    names ("x/d", "t/tau=35", ...), then tab-separated rows of x/d followed by
    eta/d at each time; NaN marks dry land. Everything is non-dimensional:
    x/d, eta/d and t/tau with tau = sqrt(d / g). In the reference the initial
    shoreline is at x = 0 and x/d increases seaward (negative x/d is the dry
    beach), the opposite of a channel whose offshore end is at x = 0. The
    values are returned as stored: the file also has one NaN offshore
    (t/tau = 55, x/d = 14.9), a missing value rather than dry land.

    Returns {"x_over_d": (n_x,), "t_over_tau": (n_t,), "eta_over_d": (n_t, n_x)}.
    path: the file, or a folder holding it; default as in ``load_bp1_gauges``.
    Reference: Synolakis (1987), doi:10.1017/S002211208700329X; NTHMP BP1.
    """
    file = _bp1_file(_BP1_PROFILES, path)
    lines = file.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith("x/d"))
    times = np.array([float(name.split("=")[1]) for name in lines[start].split()[1:]])
    rows = [line.split() for line in lines[start + 1:] if line.strip()]
    table = np.array(rows, dtype=float)
    if table.shape[1] != times.size + 1:
        raise ValueError(f"{file}: expected {times.size + 1} columns, got {table.shape[1]}")
    return {"x_over_d": table[:, 0], "t_over_tau": times, "eta_over_d": table[:, 1:].T.copy()}


def load_bp1_gauges(path=None):
    """Synolakis (1987) analytic gauge records of NTHMP BP1 (H/d = 0.019).

    Reads canonical_ts.txt: four header lines, then column names
    "t/tau, x/d=0.25, t/tau, x/d=9.95", then tab-separated pairs of columns
    (the second pair is shorter; its cells are empty at the end). eta/d
    against t/tau with tau = sqrt(d / g); x/d as in ``load_bp1_profiles``
    (shoreline at 0, increasing seaward).

    Returns {"x/d=0.25": (t_over_tau, eta_over_d), "x/d=9.95": (...)}.
    path: the file, or a folder holding it. By default the file is looked for
    under $WAVECOUPLE_DATA (if set), then under <repo>/../shared/data, in
    solitary_runup_synolakis_1987/analytic_bp1; FileNotFoundError otherwise.
    Reference: Synolakis (1987), doi:10.1017/S002211208700329X; NTHMP BP1.
    """
    file = _bp1_file(_BP1_GAUGES, path)
    lines = file.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith("t/tau"))
    names = [name.strip() for name in lines[start].split("\t")]
    columns = [[] for _ in names]
    for line in lines[start + 1:]:
        for j, cell in enumerate(line.split("\t")[:len(names)]):
            if cell.strip():
                columns[j].append(float(cell))
    gauges = {}
    for j in range(0, len(names) - 1, 2):
        t, eta = np.array(columns[j]), np.array(columns[j + 1])
        if t.size != eta.size:
            raise ValueError(f"{file}: column {names[j + 1]!r} has {eta.size} values for {t.size} times")
        gauges[names[j + 1]] = (t, eta)
    return gauges


# --------------------------------------------------------------------------
# Error norm
# --------------------------------------------------------------------------

def l1_error(x_or_dx, numeric, exact, length=None):
    """Mean absolute error, sum |numeric - exact| dx / length (units of the quantity).

    x_or_dx: a scalar cell width dx (m), or the cell-centre positions x (m),
    whose widths are then taken halfway to the neighbours (the end cells a full
    spacing wide; on a uniform grid every width is dx). length defaults to the
    sum of the widths, so the result is the mean |error| over the grid. NaN in
    either array propagates (mask dry cells before calling).
    """
    numeric = np.asarray(numeric, dtype=float)
    exact = np.asarray(exact, dtype=float)
    if numeric.shape != exact.shape:
        raise ValueError(f"numeric {numeric.shape} and exact {exact.shape} differ in shape")
    if np.ndim(x_or_dx) == 0:
        widths = np.full(numeric.shape, float(x_or_dx))
    else:
        x = np.asarray(x_or_dx, dtype=float)
        if x.shape != numeric.shape or x.ndim != 1:
            raise ValueError(f"x {x.shape} must be 1D and match numeric {numeric.shape}")
        if x.size == 1:
            raise ValueError("one point has no width: pass dx instead of x")
        widths = np.empty_like(x)
        widths[1:-1] = 0.5 * (x[2:] - x[:-2])
        widths[0] = x[1] - x[0]
        widths[-1] = x[-1] - x[-2]
    if length is None:
        length = widths.sum()
    return float(np.sum(np.abs(numeric - exact) * widths) / length)


def data_file(relative):
    """Path of a reference-data file, relative to the shared data folder.

    Looks under $WAVECOUPLE_DATA (if set), then under <repo>/../shared/data,
    then in the copies shipped in cases/data.
    """
    candidates = []
    if os.environ.get("WAVECOUPLE_DATA"):
        candidates.append(Path(os.environ["WAVECOUPLE_DATA"]) / relative)
    candidates.append(Path(__file__).resolve().parents[2] / "shared" / "data" / relative)
    candidates.append(Path(__file__).resolve().parent / "data" / relative)
    for c in candidates:
        if c.is_file():
            return c
    raise FileNotFoundError(f"reference data {relative!r} not found (tried "
                            f"{', '.join(map(str, candidates))}); set WAVECOUPLE_DATA")


def load_lab_runup():
    """Synolakis (1987) laboratory maximum runup on a 1:19.85 beach: array of (H/d, R/d, d_cm).

    77 runs; breaking for H/d > 0.045 (NTHMP benchmark 4 data).
    """
    return np.loadtxt(data_file("solitary_runup_synolakis_1987/lab_runup.txt"), comments="#")


BEJI_BATTJES_GAUGES = {"WG4": 10.5, "WG5": 12.5, "WG6": 13.5, "WG7": 14.5,
                       "WG8": 15.7, "WG9": 17.3, "WG10": 19.0, "WG11": 21.0}


def load_beji_battjes():
    """Beji & Battjes (1993) gauges over the submerged bar (non-breaking case, T = 2.02 s).

    Returns {name: {"x": m, "t": s (lab clock 33..39), "eta": m}}; the files give eta in cm.
    Beji & Battjes (1993), Coastal Eng. 19, doi:10.1016/0378-3839(93)90022-Z.
    """
    out = {}
    for name, x in BEJI_BATTJES_GAUGES.items():
        d = np.loadtxt(data_file(f"bar_beji_battjes_1993/gauge-{name[2:]}.txt"))
        out[name] = {"x": x, "t": d[:, 0], "eta": d[:, 1] / 100.0}
    return out


def load_koshizuka_oka():
    """Koshizuka & Oka (1996) collapsing water column, surge front: (experiment, MPS).

    Each an array of (T, Z): T = t sqrt(2 g / a), Z = x_front / a, a the column
    width (front measured from the wall behind the column). Koshizuka & Oka
    (1996), Nucl. Sci. Eng. 123, doi:10.13182/NSE96-A24205.
    """
    exp = np.loadtxt(data_file("dam_break_fronts/pysph_ko_data.txt"), comments="#")
    mps = np.loadtxt(data_file("dam_break_fronts/pysph_ko_mps_data.txt"), comments="#")
    return exp, mps


def load_martin_moyce():
    """Martin & Moyce (1952) collapsing column, n^2 = 2, a = 2.25 in: surge front (T, Z) as above.

    Martin, J. C. & Moyce, W. J. (1952), Phil. Trans. R. Soc. A 244,
    doi:10.1098/rsta.1952.0006 (plate 2; their gate release delays the start).
    """
    return np.loadtxt(data_file("dam_break_fronts/pysph_mm_data_2.txt"), comments="#")


def load_hansen_svendsen(test="031041"):
    """Hansen & Svendsen (1979) regular waves breaking on a 1:34.25 slope: (x, H, setup).

    Arrays of the distance from about the toe of the slope x (m), the measured
    wave height H (m) and the mean water level (setup, m) along the flume,
    h0 = 0.36 m offshore; test 031041: T = 3.33 s, H = 0.041 m at the toe,
    plunging, break point near x = 9.15 m (the largest H), still-water
    shoreline at x = 12.33 m. Hansen, J. B. & Svendsen, I. A. (1979), Regular
    waves in shoaling water: experimental data, Series Paper 21, ISVA,
    Technical University of Denmark (as tabulated by the FUNWAVE benchmarks).
    """
    d = np.loadtxt(data_file(f"breaking_slope_hansen_svendsen_1979/ht_setup_{test}.txt"))
    return d[:, 0], d[:, 1], d[:, 2]
