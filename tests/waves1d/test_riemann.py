"""Layer 1: the pointwise numerics of waves1d against exact values.

The njit scalar helpers of ``waves1d.riemann`` and ``waves1d.kernels`` are
called directly (numba dispatchers are callable from Python). Each test is
written Given / When / Then and every tolerance says where it comes from;
``EPS`` is the double-precision machine epsilon (2.2e-16).
"""
import math
from fractions import Fraction

import numpy as np
import pytest

from waves1d import kernels as K
from waves1d import riemann as R


def _params(*lead):
    """A side's parameter vector (``K.N_PARAMS``, the kernels' layout) starting with ``lead``."""
    p = np.zeros(K.N_PARAMS)
    p[:len(lead)] = lead
    return p

G = 9.81
EPS = np.finfo(float).eps
FLUX_CODES = sorted(set(R.FLUXES.values()))  # 0 hll, 1 central-upwind, 2 rusanov
LIMITER_CODES = dict(R.LIMITERS)

# Wet states (h, u) covering rest, sub- and supercritical flow both ways.
WET_STATES = [(1.0, 0.0), (2.0, 0.7), (0.5, -1.3), (0.3, 10.0), (0.3, -10.0),
              (1e-3, 0.05), (7.5, -2.0)]


# ---------------------------------------------------------------------------
# Numerical flux
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("flux", FLUX_CODES)
@pytest.mark.parametrize("h, u", WET_STATES)
def test_flux_of_equal_states_is_the_physical_flux(flux, h, u):
    # Given two equal wet states
    # When the numerical flux is evaluated between them
    fh, fq, s = R.numerical_flux(h, u, h, u, G, flux)
    # Then it is the exact flux F(q) = (hu, hu^2 + g h^2 / 2) (consistency), and the
    # speed bound covers |u| + c. Tolerance: the HLL formula (s_r F - s_l F)/(s_r - s_l)
    # costs a few roundings of quantities of size |F|, so 8 EPS relative.
    fh_ex, fq_ex = R.physical_flux(h, u, G)
    assert fh_ex == h * u and fq_ex == h * u * u + 0.5 * G * h * h
    scale_h = abs(fh_ex) + h * math.sqrt(G * h)
    scale_q = abs(fq_ex)
    assert abs(fh - fh_ex) <= 8 * EPS * scale_h
    assert abs(fq - fq_ex) <= 8 * EPS * scale_q
    assert s >= abs(u) + math.sqrt(G * h) * (1 - 4 * EPS)


@pytest.mark.parametrize("flux", [0, 1])
def test_supercritical_flux_is_upwind(flux):
    # Given a supercritical jump with both states moving to +x faster than c
    h_l, u_l, h_r, u_r = 0.3, 10.0, 0.35, 9.0
    # When the HLL / central-upwind flux is evaluated (all wave speeds >= 0, so the
    # one-sided speed s_l is clamped to 0)
    fh, fq, _ = R.numerical_flux(h_l, u_l, h_r, u_r, G, flux)
    # Then it is the left state's physical flux: with s_l = 0 the formula collapses to
    # s_r F_l / s_r, 4 roundings
    fh_ex, fq_ex = R.physical_flux(h_l, u_l, G)
    assert abs(fh - fh_ex) <= 4 * EPS * abs(fh_ex)
    assert abs(fq - fq_ex) <= 4 * EPS * abs(fq_ex)


@pytest.mark.parametrize("flux", FLUX_CODES)
@pytest.mark.parametrize("u_l, u_r", [(0.0, 0.0), (3.0, -2.0), (-1.0, 5.0)])
def test_two_dry_sides_give_zero_flux(flux, u_l, u_r):
    # Given two dry sides (whatever velocity they carry)
    # When the flux is evaluated
    # Then nothing crosses the face: both fluxes exactly zero; the speed reported
    # (only a time-step bound) is no larger than the velocities carried
    fh, fq, s = R.numerical_flux(0.0, u_l, 0.0, u_r, G, flux)
    assert fh == 0.0 and fq == 0.0
    assert 0.0 <= s <= max(abs(u_l), abs(u_r))


MIRROR_PAIRS = [((1.0, 0.2), (0.6, -0.4)), ((2.0, 0.0), (0.0, 0.0)),   # dam break into dry bed
                ((0.0, 0.0), (1.5, -0.3)), ((0.3, 10.0), (0.9, 1.0)),
                ((0.8, -3.0), (0.2, 4.0)), ((1.0, 0.0), (1.0, 0.0))]


@pytest.mark.parametrize("flux", FLUX_CODES)
@pytest.mark.parametrize("left, right", MIRROR_PAIRS)
def test_mirror_states_give_mirrored_flux(flux, left, right):
    # Given a face with states (h_l, u_l | h_r, u_r) and its mirror image x -> -x,
    # i.e. (h_r, -u_r | h_l, -u_l)
    (h_l, u_l), (h_r, u_r) = left, right
    fh, fq, s = R.numerical_flux(h_l, u_l, h_r, u_r, G, flux)
    fh_m, fq_m, s_m = R.numerical_flux(h_r, -u_r, h_l, -u_l, G, flux)
    # Then the mass flux changes sign and the momentum flux and speed do not.
    # Tolerance: the mirrored evaluation is the same arithmetic with negated
    # operands, exact in IEEE arithmetic; 4 EPS of the flux scale leaves room for
    # a compiler's operation contraction.
    scale = max(h_l, h_r) * (max(abs(u_l), abs(u_r)) + math.sqrt(G * max(h_l, h_r)))
    assert abs(fh + fh_m) <= 4 * EPS * scale
    assert abs(fq - fq_m) <= 4 * EPS * scale * (1 + max(abs(u_l), abs(u_r)))
    assert s == s_m


@pytest.mark.parametrize("flux", FLUX_CODES)
def test_dam_break_into_dry_bed_pushes_water_downstream(flux):
    # Given still water on the left and a dry bed on the right
    # When the flux is evaluated
    fh, fq, s = R.numerical_flux(1.0, 0.0, 0.0, 0.0, G, flux)
    # Then mass moves to +x and the speed bound is the dry-front speed 2c (Toro 2001)
    # for HLL and central-upwind, max(|s_l|, |s_r|) = 2c also for Rusanov
    c = math.sqrt(G)
    assert fh > 0.0 and fq > 0.0
    assert s == pytest.approx(2 * c, rel=4 * EPS)


# ---------------------------------------------------------------------------
# Limiters
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(LIMITER_CODES))
@pytest.mark.parametrize("a, b", [(1.0, -2.0), (-0.5, 0.3), (0.0, 1.0), (2.0, 0.0), (0.0, 0.0)])
def test_limiters_vanish_at_extrema(name, a, b):
    # Given one-sided differences of opposite sign or one of them zero (a local extremum)
    # When the slope is limited
    # Then it is exactly zero (TVD: no new extremum)
    assert R.limited_slope(a, b, LIMITER_CODES[name]) == 0.0


@pytest.mark.parametrize("name", sorted(LIMITER_CODES))
def test_limiters_bounded_symmetric_and_exact_for_linear_data(name):
    # Given many random pairs of same-sign differences
    code = LIMITER_CODES[name]
    rng = np.random.default_rng(1)
    a = rng.uniform(1e-3, 1.0, 500) * rng.choice([-1.0, 1.0], 500)
    b = np.abs(rng.lognormal(0.0, 1.5, 500)) * np.sign(a)
    for ai, bi in zip(a, b):
        s = R.limited_slope(ai, bi, code)
        # Then the slope has the sign of the data and lies in Sweby's (1984) second-order
        # TVD region min(|a|, |b|) <= |s| <= 2 min(|a|, |b|): the upper bound keeps face
        # values between neighbouring averages (so h >= 0 at faces), the lower one is
        # minmod. 2 EPS for the rounding of (a + b)/2 and of 2ab/(a + b)
        assert s * ai > 0.0
        assert abs(s) <= 2.0 * min(abs(ai), abs(bi)) * (1 + 2 * EPS)
        assert abs(s) >= min(abs(ai), abs(bi)) * (1 - 2 * EPS)
        # symmetric in (a, b) and odd (same arithmetic reordered: 2 EPS)
        assert R.limited_slope(bi, ai, code) == pytest.approx(s, rel=2 * EPS)
        assert R.limited_slope(-ai, -bi, code) == -s
    # And linear data (a == b) is reproduced exactly: the source of second-order accuracy
    for v in (0.37, -2.5, 1e-8):
        assert R.limited_slope(v, v, code) == v


def test_negative_limiter_code_is_first_order():
    # Given the code the model passes for order 1 (first-order Godunov), any data
    # Then the slope is zero (piecewise-constant reconstruction)
    for a, b in ((1.0, 2.0), (-3.0, -1.0), (1.0, -1.0)):
        assert R.limited_slope(a, b, -1) == 0.0


@pytest.mark.parametrize("name, a, b, expected", [
    ("minmod", 1.0, 2.0, 1.0), ("minmod", 2.0, 1.0, 1.0), ("minmod", -3.0, -1.0, -1.0),
    ("minmod", -0.25, -4.0, -0.25),
    ("vanleer", 1.0, 3.0, 1.5), ("vanleer", -2.0, -2.0, -2.0),
    ("mc", 1.0, 2.0, 1.5), ("mc", 1.0, 10.0, 2.0), ("mc", -4.0, -1.0, -2.0),
    ("superbee", 1.0, 3.0, 2.0), ("superbee", 1.0, 1.5, 1.5), ("superbee", -1.0, -4.0, -2.0),
])
def test_limiter_exact_values(name, a, b, expected):
    # Given hand-computed values of the limiter formulas of riemann.py (all exact in binary)
    # Then the kernel returns them exactly
    assert R.limited_slope(a, b, LIMITER_CODES[name]) == expected


# ---------------------------------------------------------------------------
# Riemann invariants
# ---------------------------------------------------------------------------

def test_invariants_round_trip():
    # Given random wet states (h in [1e-3, 10] m, u_n in [-8, 8] m/s)
    rng = np.random.default_rng(2)
    for h, un in zip(rng.uniform(1e-3, 10.0, 1000), rng.uniform(-8.0, 8.0, 1000)):
        # When they are turned into (w_out, w_in) and back
        w_out, w_in = R.invariants(h, un, G)
        h2, un2 = R.state_from_invariants(w_out, w_in, G)
        # Then the state comes back to 1e-14 (a sqrt, a square and three sums: a few EPS;
        # the velocity error is measured against |u_n| + 2c, the size of the invariants)
        c = math.sqrt(G * h)
        assert abs(h2 - h) <= 1e-14 * h
        assert abs(un2 - un) <= 1e-14 * (abs(un) + 2 * c)


def test_invariants_definitions_and_dry_pair():
    # Given a state, its invariants are u_n +/- 2 sqrt(g h)
    w_out, w_in = R.invariants(4.0 / G, 1.0, G)  # c = 2
    assert (w_out, w_in) == pytest.approx((5.0, -3.0), rel=2 * EPS)
    # A dry state has both invariants equal to u_n
    assert R.invariants(0.0, 0.7, G) == (0.7, 0.7)
    # A pair with w_out <= w_in (a cavitating rarefaction) is dry, with the mean velocity
    assert R.state_from_invariants(1.0, 3.0, G) == (0.0, 2.0)
    assert R.state_from_invariants(1.0, 1.0, G) == (0.0, 1.0)


def _residual(q_n, w, h):
    return q_n / h + 2.0 * math.sqrt(G * h) - w


@pytest.mark.parametrize("h_true", [1e-2, 0.3, 1.0, 2.0, 8.0])
@pytest.mark.parametrize("q_n", [-5.0, -1.0, -1e-3, 0.0])
def test_depth_from_discharge_inflow(q_n, h_true):
    # Given an inflow discharge (q_n <= 0, outward normal) and the outgoing invariant
    # of a known depth
    w = q_n / h_true + 2.0 * math.sqrt(G * h_true)
    # When the boundary depth is solved for
    h = R.depth_from_discharge(q_n, w, G)
    # Then it satisfies q_n / h + 2 sqrt(g h) = w to 1e-12 of |w| (Newton converged to a
    # few EPS; 1e-12 is the brief's figure) and is the unique root
    assert abs(_residual(q_n, w, h)) <= 1e-12 * max(abs(w), 1.0)
    assert h == pytest.approx(h_true, rel=1e-10)


@pytest.mark.parametrize("q_n", [1e-3, 0.5, 4.42])
@pytest.mark.parametrize("froude", [0.05, 0.5, 0.9])
def test_depth_from_discharge_subcritical_outflow(q_n, froude):
    # Given a subcritical outflow state of Froude number < 1
    h_true = (q_n / (froude * math.sqrt(G))) ** (2.0 / 3.0)
    w = q_n / h_true + 2.0 * math.sqrt(G * h_true)
    # When the depth is solved for
    h = R.depth_from_discharge(q_n, w, G)
    # Then the equation holds to 1e-12 and the subcritical root (above critical depth) is
    # returned. Near Fr = 1 the two roots merge and the root is ill-conditioned:
    # dh ~ residual / f'(h), f' -> 0, so the depth is compared to 1e-6 only there.
    h_c = (q_n * q_n / G) ** (1.0 / 3.0)
    assert abs(_residual(q_n, w, h)) <= 1e-12 * abs(w)
    assert h >= h_c
    assert h == pytest.approx(h_true, rel=1e-6 if froude > 0.8 else 1e-10)


@pytest.mark.parametrize("q_n", [0.1, 1.0, 3.0])
def test_depth_from_discharge_without_root_returns_critical_depth(q_n):
    # Given an outflow discharge and an outgoing invariant below the minimum
    # 3 sqrt(g h_c) of q_n / h + 2 sqrt(g h) (no depth can carry it)
    h_c = (q_n * q_n / G) ** (1.0 / 3.0)
    w = 0.9 * 3.0 * math.sqrt(G * h_c)
    # Then the critical depth is returned (exactly the formula of the kernel)
    assert R.depth_from_discharge(q_n, w, G) == h_c
    # and at the minimum itself as well
    assert R.depth_from_discharge(q_n, q_n / h_c + 2.0 * math.sqrt(G * h_c), G) == h_c


def test_depth_from_discharge_zero_discharge():
    # Given q = 0: h = (w / 2)^2 / g, and dry when w <= 0
    assert R.depth_from_discharge(0.0, 2.0 * math.sqrt(G * 1.5), G) == pytest.approx(1.5, rel=4 * EPS)
    assert R.depth_from_discharge(0.0, -1.0, G) == 0.0


@pytest.mark.parametrize("h, u_n, expected", [
    (1.0, 0.5, R.SUBCRITICAL_OUTFLOW), (1.0, -0.5, R.SUBCRITICAL_INFLOW),
    (1.0, 0.0, R.SUBCRITICAL_INFLOW),      # at rest counts as (subcritical) inflow
    (1.0, 5.0, R.SUPERCRITICAL_OUTFLOW), (1.0, -5.0, R.SUPERCRITICAL_INFLOW),
    (0.3, 10.0, R.SUPERCRITICAL_OUTFLOW),
    (0.0, 0.0, R.SUPERCRITICAL_INFLOW),    # dry: c = 0, so any flow is "supercritical"
    (0.0, 0.1, R.SUPERCRITICAL_OUTFLOW),
])
def test_regime_codes(h, u_n, expected):
    # Given the inside state of a boundary, the regime follows |u_n| < c and the sign of u_n
    assert R.regime(h, u_n, G) == expected
    assert R.REGIME_NAMES[R.SUPERCRITICAL_OUTFLOW] == "supercritical outflow"


# ---------------------------------------------------------------------------
# Boundary states: the outgoing invariant is always kept (both sides)
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_boundary_states_keep_the_outgoing_invariant(side):
    # Given a subcritical inside state moving outwards (u_n = 0.4 m/s, c = 3.1 m/s)
    h_i, u_i = 1.0, side * 0.4
    w_out = side * u_i + 2.0 * math.sqrt(G * h_i)
    cases = {
        K.OPEN: _params(1.2, 0.0),
        K.DISCHARGE: _params(side * 0.3, np.nan),
        K.LEVEL: _params(0.9),
    }
    for kind, params in cases.items():
        # When the boundary state is built
        hb, ub, reg = K.boundary_state(kind, side, h_i, u_i, 0.0, params, 0.0, G)
        # Then it carries the inside outgoing invariant (few EPS of w_out) ...
        assert reg == R.SUBCRITICAL_OUTFLOW
        assert side * ub + 2.0 * math.sqrt(G * hb) == pytest.approx(w_out, rel=1e-14)
        # ... and the imposed quantity (depth of open's still state comes from both invariants)
        if kind == K.DISCHARGE:
            assert hb * ub == pytest.approx(side * 0.3, rel=1e-14)
        if kind == K.LEVEL:
            assert hb == 0.9
        if kind == K.OPEN:
            _, w_in = R.invariants(1.2, 0.0, G)
            assert side * ub - 2.0 * math.sqrt(G * hb) == pytest.approx(w_in, rel=1e-14)


@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_supercritical_outflow_takes_everything_from_inside(side):
    # Given a supercritical outflow (u_n = 10 m/s, c = 1.7 m/s) at a level boundary
    params = _params(1.0)
    hb, ub, reg = K.boundary_state(K.LEVEL, side, 0.3, side * 10.0, 0.0, params, 0.0, G)
    # Then the level is not imposed: the boundary state is the inside state
    assert reg == R.SUPERCRITICAL_OUTFLOW
    assert (hb, ub) == (0.3, side * 10.0)


# ---------------------------------------------------------------------------
# Incident waves
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_incident_solitary_wave_is_a_sech2(direction):
    # Given a solitary wave a = 0.2 m on h0 = 1 m, crest at x = -20 (or +20) at t = 0,
    # travelling towards the boundary at x_b = 0
    a, h0, crest, x_b = 0.2, 1.0, -20.0 * direction, 0.0
    params = np.zeros(K.N_PARAMS)  # the layout of kernels.incident_wave, no mean-flux offset
    params[:6] = [K.SOLITARY, a, crest, h0, x_b, direction]
    c = math.sqrt(G * (h0 + a))
    k = math.sqrt(3.0 * a / (4.0 * h0 ** 2 * (h0 + a)))
    for t in np.linspace(0.0, 12.0, 49):
        eta, u = K.incident_wave(params, t, G)
        # Then eta(x_b, t) = a sech^2(k (x_b - x_crest - direction c t)) (Rayleigh 1876, with
        # the SGN phase speed c = sqrt(g (h0 + a))) and u = c eta / (h0 + eta); 1e-13 for
        # the cosh of an argument up to ~4 in a different association
        eta_ex = a / math.cosh(k * (x_b - crest - direction * c * t)) ** 2
        assert eta == pytest.approx(eta_ex, rel=1e-13, abs=1e-300)
        assert u == pytest.approx(direction * c * eta_ex / (h0 + eta_ex), rel=1e-13, abs=1e-300)
    # And the crest passes the boundary at t = 20 / c with the full amplitude
    eta, _ = K.incident_wave(params, 20.0 / c, G)
    assert eta == pytest.approx(a, rel=1e-15)


def test_incident_wave_ramp_scales_eta_and_u_until_the_ramp_ends():
    # Given a sine wave a = 0.02 m, T = 2 s on h0 = 0.3 m with a 5 s start-up ramp
    # (params[P_RAMP]) and a mean-flux offset of 1 mm/s, against the same wave unramped
    a, T, h0, t_r, u_off = 0.02, 2.0, 0.3, 5.0, 1e-3
    plain = np.zeros(K.N_PARAMS)
    plain[:6] = [K.SINE, a, T, h0, 0.0, 1.0]
    plain[K.P_UOFF] = u_off
    ramped = plain.copy()
    ramped[K.P_RAMP] = t_r
    for t in np.linspace(0.0, 9.0, 37):
        e0, u0 = K.incident_wave(plain, t, G)
        e1, u1 = K.incident_wave(ramped, t, G)
        # Then eta and the wave's u are multiplied by (1 - cos(pi t / T_r)) / 2 until T_r and
        # are the same after it; the offset (the mean-flux control's) is not ramped
        r = 0.5 * (1.0 - math.cos(math.pi * t / t_r)) if t < t_r else 1.0
        assert e1 == pytest.approx(r * e0, rel=1e-14, abs=1e-300)
        assert u1 - u_off == pytest.approx(r * (u0 - u_off), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_incident_sine_wave_is_a_simple_wave(direction):
    # Given a sine wave of amplitude 0.05 m, period 4 s on h0 = 2 m
    a, period, h0 = 0.05, 4.0, 2.0
    params = np.zeros(K.N_PARAMS)  # the layout of kernels.incident_wave, no mean-flux offset
    params[:6] = [K.SINE, a, period, h0, 0.0, direction]
    for t in np.linspace(0.0, 8.0, 33):
        eta, u = K.incident_wave(params, t, G)
        # Then eta = a sin(2 pi t / T) and u is the shallow-water simple-wave velocity
        # 2 (sqrt(g h) - sqrt(g h0)) in the travel direction (same formulas: 4 EPS)
        eta_ex = a * math.sin(2.0 * math.pi * t / period)
        assert eta == pytest.approx(eta_ex, rel=4 * EPS, abs=4 * EPS * a)
        u_ex = direction * 2.0 * (math.sqrt(G * (h0 + eta_ex)) - math.sqrt(G * h0))
        assert u == pytest.approx(u_ex, rel=1e-12, abs=1e-15)


# ---------------------------------------------------------------------------
# SSP Runge-Kutta coefficients
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("order", [1, 2, 3])
def test_ssp_coefficients_consistent(order):
    a, b, c, w = K.ssp_coefficients(order)
    assert len(a) == len(b) == len(c) == len(w) == order
    # Then every stage is a convex combination with a + b = 1 *exactly* (checked in
    # rational arithmetic): otherwise a closed basin loses the fraction 1 - (a + b)
    # of its volume every step
    for ak, bk in zip(a, b):
        assert ak >= 0.0 and bk > 0.0
        assert Fraction(float(ak)) + Fraction(float(bk)) == 1
    # The flux weights sum to 1 (one rounding of 3/2 fl(2/3): 1 EPS) ...
    assert abs(float(np.sum(w)) - 1.0) <= EPS
    # ... and are those of the Shu-Osher form: stage k's L enters the result with
    # w_k = b_k * prod_{j > k} b_j (exact products of binary fractions here)
    for k in range(order):
        assert w[k] == b[k] * np.prod(b[k + 1:])
    # The stage times c_k are the time levels of each stage's input:
    # tau_0 = 0, tau_{k+1} = b_k (tau_k + 1), and the last stage ends at t + dt
    tau = 0.0
    for k in range(order):
        assert c[k] == pytest.approx(tau, abs=EPS)
        tau = b[k] * (tau + 1.0)
    assert tau == pytest.approx(1.0, abs=EPS)
