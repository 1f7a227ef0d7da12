"""Tests of cases.references: the analytic solutions satisfy the equations they claim to.

Each test checks a property that the solution must have (a conserved head, a
jump condition, a Riemann invariant, a volume) rather than re-evaluating the
same formula; published figures are quoted where they exist. Runtime: about
a second.
"""
import numpy as np
import pytest
from scipy.integrate import trapezoid

from cases import references as ref

G = 9.81


def bernoulli_head(h, q, zb, g=G):
    """E = q^2 / (2 g h^2) + h + z_b (m)."""
    return q * q / (2.0 * g * h * h) + h + zb


def momentum_function(h, q, g=G):
    """M = q^2 / (g h) + h^2 / 2 (m^2)."""
    return q * q / (g * h) + 0.5 * h * h


def froude(h, q, g=G):
    return q / (h * np.sqrt(g * h))


# Grid on the standard 25 m Goutal & Maurel channel, dense enough to land
# points on the bump but small enough to keep the per-point brentq fast.
X_CHANNEL = np.linspace(0.0, 25.0, 501)


# --------------------------------------------------------------------------
# Bump
# --------------------------------------------------------------------------

@pytest.mark.parametrize("q, h_out, expected", [
    (4.42, 2.0, "subcritical"),
    (1.53, 0.66, "transcritical"),
    (0.18, 0.33, "shock"),
    (1.53, None, "transcritical"),
])
def test_bump_regime_detects_the_three_goutal_maurel_cases(q, h_out, expected):
    # Given the discharges and outlet depths of Goutal & Maurel (1997)
    # When the regime is detected
    # Then it is the one the benchmark names (SWASHES, Delestre et al. 2013)
    assert ref.bump_regime(q, h_out) == expected


def test_subcritical_bump_keeps_the_bernoulli_head_of_the_outlet():
    # Given the subcritical case q = 4.42 m^2/s, h_out = 2 m
    q, h_out = 4.42, 2.0
    # When the depth is solved along the channel
    h = ref.bump_steady(X_CHANNEL, q, h_out)
    zb = ref.bump_bed(X_CHANNEL)
    # Then the head equals the outlet head to 1e-12 m (brentq converges to
    # ~1e-15 m in h and dE/dh = 1 - Fr^2 is O(1): round-off, with margin)
    head = bernoulli_head(h, q, zb)
    assert np.max(np.abs(head - bernoulli_head(h_out, q, 0.0))) < 1e-12
    # and the flow is subcritical everywhere, shallowest at the crest
    assert np.all(froude(h, q) < 1.0)
    assert np.argmin(h) == np.argmin(np.abs(X_CHANNEL - 10.0))
    assert h[-1] == pytest.approx(h_out, abs=1e-12)


def test_transcritical_bump_is_critical_at_the_crest_and_changes_branch_there():
    # Given the transcritical case q = 1.53 m^2/s (outlet 0.66 m too weak to control)
    q = 1.53
    x = np.append(X_CHANNEL, 10.0)
    # When the depth is solved
    h = ref.bump_steady(x, q, 0.66)
    zb = ref.bump_bed(x)
    # Then Fr = 1 at the crest within 1e-8 (the crest depth is h_c to round-off)
    assert froude(h[-1], q) == pytest.approx(1.0, abs=1e-8)
    # and the head is the critical head 3 h_c / 2 + 0.2 m everywhere, to 1e-12 m
    # (an error dh near the double root changes E only by O(dh^2))
    hc = (q * q / G) ** (1.0 / 3.0)
    assert np.max(np.abs(bernoulli_head(h, q, zb) - (1.5 * hc + 0.2))) < 1e-12
    # and the flow is subcritical upstream, supercritical downstream
    assert np.all(froude(h[x < 9.9], q) < 1.0)
    assert np.all(froude(h[x > 10.1], q) > 1.0)
    # and the outlet depth plays no part
    np.testing.assert_array_equal(h, ref.bump_steady(x, q, None))


def test_shock_position_matches_the_published_value():
    # Given q = 0.18 m^2/s, h_out = 0.33 m on the standard bump (crest at 10 m)
    # When the jump is located
    x_jump = ref.bump_shock_position(0.18, 0.33)
    # Then it is at 11.6656 m (Goutal & Maurel 1997; MacDonald et al. 1997;
    # SWASHES, doi:10.1002/fld.3741) within 2 mm, the precision the brief
    # quotes for reading the published figure
    assert x_jump == pytest.approx(11.666, abs=2e-3)
    # and the SPHERIC-talk channel (crest at 5 m) shifts it by exactly 5 m
    x_talk = ref.bump_shock_position(0.18, 0.33, center=5.0)
    assert x_talk == pytest.approx(6.666, abs=2e-3)
    assert x_talk == pytest.approx(x_jump - 5.0, abs=1e-10)


def test_momentum_function_is_continuous_across_the_jump():
    # Given the shock case and points a distance delta either side of the jump
    q, h_out = 0.18, 0.33
    x_jump = ref.bump_shock_position(q, h_out)
    delta = 1e-9
    h_up, h_down = ref.bump_steady([x_jump - delta, x_jump + delta], q, h_out)
    # When the momentum functions are compared
    gap = momentum_function(h_up, q) - momentum_function(h_down, q)
    # Then they agree within 1e-9 m^2: |dM/dx| < 0.1 m on either side of this
    # jump (measured: 0.013 and 0.043), so the offset delta costs < 1e-10
    assert abs(gap) < 1e-9
    # and the jump is admissible: depth rises, head is lost (h 0.076 -> 0.259 m)
    assert h_up < h_down
    assert froude(h_up, q) > 1.0 > froude(h_down, q)
    assert bernoulli_head(h_down, 0.18, 0.0) < bernoulli_head(h_up, 0.18, 0.0)


def test_shock_profile_follows_the_right_branch_on_each_side():
    # Given the shock case on the channel grid
    q, h_out = 0.18, 0.33
    h = ref.bump_steady(X_CHANNEL, q, h_out)
    zb = ref.bump_bed(X_CHANNEL)
    x_jump = ref.bump_shock_position(q, h_out)
    head = bernoulli_head(h, q, zb)
    hc = (q * q / G) ** (1.0 / 3.0)
    # Then upstream of the jump the head is the crest-critical head (1e-12 m, round-off)
    upstream = X_CHANNEL < x_jump
    assert np.max(np.abs(head[upstream] - (1.5 * hc + 0.2))) < 1e-12
    # and downstream it is the outlet head, reaching h_out at the outlet
    assert np.max(np.abs(head[~upstream] - bernoulli_head(h_out, q, 0.0))) < 1e-12
    assert h[-1] == pytest.approx(h_out, abs=1e-12)
    # and the flow is supercritical only between the crest and the jump
    supercritical = froude(h, q) > 1.0
    np.testing.assert_array_equal(supercritical, (X_CHANNEL > 10.0) & upstream)


def test_forcing_an_impossible_regime_is_an_error():
    # Given the transcritical data
    # When subcritical flow is demanded, Then a ValueError names the regime found
    with pytest.raises(ValueError, match="transcritical"):
        ref.bump_steady(X_CHANNEL, 1.53, 0.66, regime="subcritical")
    with pytest.raises(ValueError, match="regime"):
        ref.bump_steady(X_CHANNEL, 1.53, 0.66, regime="hydraulic")
    # and asking for a jump where the flow is subcritical is an error too
    with pytest.raises(ValueError):
        ref.bump_shock_position(4.42, 2.0)


def test_shock_case_can_be_forced_to_transcritical():
    # Given the shock data, When "transcritical" is forced, Then the jump is left out
    h = ref.bump_steady(X_CHANNEL, 0.18, 0.33, regime="transcritical")
    np.testing.assert_array_equal(h, ref.bump_steady(X_CHANNEL, 0.18, None))


# --------------------------------------------------------------------------
# Dam breaks
# --------------------------------------------------------------------------

def test_ritter_conserves_volume_and_its_front_moves_at_twice_the_wave_speed():
    # Given a 1 m reservoir behind a dam at 20 m in a 50 m dry channel, at t = 3 s
    h_left, x_dam, t = 1.0, 20.0, 3.0
    c_l = np.sqrt(G * h_left)
    x = np.linspace(0.0, 50.0, 200001)
    # When the Ritter solution is evaluated
    h, u = ref.ritter(x, t, h_left, x_dam)
    # Then the volume is h_left x_dam within 1e-6 relative: the trapezoid error
    # at the two kinks is ~ |jump in dh/dx| dx^2 ~ 1e-9 m^2, far below that
    volume = trapezoid(h, x)
    assert volume == pytest.approx(h_left * x_dam, rel=1e-6)
    # and the front is at x_dam + 2 c_l t: wet just behind, dry just ahead
    front = x_dam + 2.0 * c_l * t
    h_near, u_near = ref.ritter([front - 1e-6, front + 1e-6], t, h_left, x_dam)
    assert 0.0 < h_near[0] < 1e-12          # h ~ (dx)^2 / (9 g t^2) vanishes at the tip
    assert h_near[1] == 0.0 and u_near[1] == 0.0
    assert u_near[0] == pytest.approx(2.0 * c_l, rel=1e-6)
    # and the rarefaction head has reached x_dam - c_l t, the still water intact behind
    assert np.all(h[x <= x_dam - c_l * t] == h_left)
    # and u + 2 sqrt(g h) = 2 c_l through the fan (round-off)
    fan = (x > x_dam - c_l * t) & (x < front)
    np.testing.assert_allclose(u[fan] + 2.0 * np.sqrt(G * h[fan]), 2.0 * c_l, rtol=1e-12)
    # and the depth at the dam site is the classical 4 h_left / 9
    h_dam, u_dam = ref.ritter([x_dam], t, h_left, x_dam)
    assert h_dam[0] == pytest.approx(4.0 / 9.0 * h_left, rel=1e-14)
    assert u_dam[0] == pytest.approx(2.0 / 3.0 * c_l, rel=1e-14)


def test_stoker_middle_state_satisfies_rankine_hugoniot_and_the_rarefaction():
    # Given h_left = 1 m, h_right = 0.2 m
    h_l, h_r = 1.0, 0.2
    # When the middle state is solved
    h_m, u_m, s = ref.stoker_middle_state(h_l, h_r, G)
    # Then mass and momentum jump conditions hold across the shock to 1e-10
    # (relative to the fluxes, O(1); brentq converges to round-off)
    mass = s * (h_m - h_r) - h_m * u_m
    momentum = s * h_m * u_m - (h_m * u_m ** 2 + 0.5 * G * h_m ** 2 - 0.5 * G * h_r ** 2)
    assert abs(mass) < 1e-10
    assert abs(momentum) < 1e-10
    # and the left invariant carries through: u_m + 2 c_m = 2 c_l (round-off)
    assert u_m + 2.0 * np.sqrt(G * h_m) == pytest.approx(2.0 * np.sqrt(G * h_l), rel=1e-13)
    # and it is the root in (c_r, c_l) of the SWASHES sextic in c_m
    # (Delestre et al. 2013, doi:10.1002/fld.3741):
    # -8 g h_r c_m^2 (sqrt(g h_l) - c_m)^2 + (c_m^2 - g h_r)^2 (c_m^2 + g h_r) = 0,
    # found here independently with numpy.roots (accuracy ~1e-13; 1e-10 margin)
    c_l, cr2 = np.sqrt(G * h_l), G * h_r
    p_cm2 = np.polynomial.Polynomial([0.0, 0.0, 1.0])
    p = (-8.0 * cr2 * p_cm2 * np.polynomial.Polynomial([c_l, -1.0]) ** 2
         + (p_cm2 - cr2) ** 2 * (p_cm2 + cr2))
    roots = p.roots()
    real = roots[np.abs(roots.imag) < 1e-9].real
    c_m = real[(real > np.sqrt(cr2)) & (real < c_l)]
    assert c_m.size == 1
    assert h_m == pytest.approx(c_m[0] ** 2 / G, rel=1e-10)
    # and the figures (recorded for the report): h_m = 0.50787 m, u_m = 1.80001 m/s, S = 2.96933 m/s
    assert (h_m, u_m, s) == pytest.approx((0.507871, 1.800007, 2.969331), abs=2e-6)


def test_stoker_profile_is_continuous_through_the_fan_and_constant_in_the_middle():
    # Given the h_l = 1 m, h_r = 0.2 m dam break at 5 m, at t = 1 s
    h_l, h_r, x_dam, t = 1.0, 0.2, 5.0, 1.0
    h_m, u_m, s = ref.stoker_middle_state(h_l, h_r, G)
    c_l, c_m = np.sqrt(G * h_l), np.sqrt(G * h_m)
    x = np.linspace(0.0, 10.0, 2001)
    # When the profile is evaluated
    h, u = ref.stoker(x, t, h_l, h_r, x_dam)
    xi = (x - x_dam) / t
    # Then the four regions carry their states
    assert np.all(h[xi <= -c_l] == h_l) and np.all(u[xi <= -c_l] == 0.0)
    middle = (xi >= u_m - c_m) & (xi < s)
    assert middle.any() and np.all(h[middle] == h_m) and np.all(u[middle] == u_m)
    assert np.all(h[xi >= s] == h_r) and np.all(u[xi >= s] == 0.0)
    # and u + 2 c = 2 c_l through the rarefaction (round-off)
    fan = (xi > -c_l) & (xi < u_m - c_m)
    np.testing.assert_allclose(u[fan] + 2.0 * np.sqrt(G * h[fan]), 2.0 * c_l, rtol=1e-12)
    # and the fan meets the middle state without a jump (fan formula at its tail, round-off)
    h_tail, _ = ref.stoker([x_dam + (u_m - c_m) * t - 1e-12], t, h_l, h_r, x_dam)
    assert h_tail[0] == pytest.approx(h_m, rel=1e-9)


def test_stoker_onto_a_dry_bed_is_ritter():
    # Given h_right = 0, When Stoker is asked, Then it is Ritter's solution
    x = np.linspace(0.0, 10.0, 101)
    for a, b in zip(ref.stoker(x, 0.5, 1.0, 0.0, 5.0), ref.ritter(x, 0.5, 1.0, 5.0)):
        np.testing.assert_array_equal(a, b)


# --------------------------------------------------------------------------
# SGN solitary wave
# --------------------------------------------------------------------------

def test_sgn_solitary_mass_flux_and_translation():
    # Given a 0.1 m solitary wave in 1 m of water
    a, depth = 0.1, 1.0
    k = np.sqrt(3.0 * a / (4.0 * depth ** 2 * (depth + a)))
    c = np.sqrt(G * (depth + a))
    x = np.linspace(-40.0 / k, 40.0 / k, 20001)
    # When it is evaluated
    eta, u = ref.sgn_solitary(x, a, depth, crest=0.0)
    # Then its mass is the integral of a sech^2(k x), 2 a / k, within 1e-8
    # relative (the trapezoid rule is spectrally accurate for this smooth,
    # e^-80-truncated integrand: round-off only)
    assert trapezoid(eta, x) == pytest.approx(2.0 * a / k, rel=1e-8)
    # and the mass flux is c eta, so the wave translates unchanged (round-off)
    np.testing.assert_allclose((depth + eta) * u, c * eta, rtol=1e-14, atol=1e-16)
    eta_t, u_t = ref.sgn_solitary(x, a, depth, crest=0.0, t=2.0)
    eta_shift, u_shift = ref.sgn_solitary(x - 2.0 * c, a, depth, crest=0.0)
    np.testing.assert_allclose(eta_t, eta_shift, atol=1e-14)
    np.testing.assert_allclose(u_t, u_shift, atol=1e-14)
    assert eta.max() == pytest.approx(a, rel=1e-6)


def test_sgn_solitary_solves_the_serre_travelling_wave_equation():
    # Given the solitary wave and its central-difference slope
    a, depth = 0.2, 1.0
    x = np.linspace(-15.0, 15.0, 30001)
    eta, _ = ref.sgn_solitary(x, a, depth, crest=0.0)
    slope = np.gradient(eta, x)[1:-1]
    eta = eta[1:-1]
    # When the Serre ODE (eta')^2 = 3 eta^2 (a - eta) / (h^2 (h + a)) is evaluated
    rhs = 3.0 * eta ** 2 * (a - eta) / (depth ** 2 * (depth + a))
    # Then it holds within the central-difference truncation, dx^2 |eta'''| / 6
    # in eta' (dx = 1e-3 m, |eta'''| < 0.1 m^-2 here): 1e-8 in (eta')^2 has margin
    assert np.max(np.abs(slope ** 2 - rhs)) < 1e-8


# --------------------------------------------------------------------------
# BP1: solitary wave run-up (Synolakis 1987)
# --------------------------------------------------------------------------

def test_synolakis_runup_law_at_the_bp1_wave():
    # Given H/d = 0.019 on a 1:19.85 beach
    # When the run-up law is evaluated
    r = ref.synolakis_runup(0.019, 19.85)
    # Then R/d = 2.831 * 4.4553 * 0.0070538 = 0.0890 to 3 significant digits
    assert r == pytest.approx(0.0890, abs=5e-5)
    # and it is within 5 % of the 0.091 the NTHMP benchmark quotes for the
    # maximum run-up of the analytic solution (the law is its asymptotic form)
    assert r == pytest.approx(0.091, rel=0.05)


def _load_or_skip(loader):
    try:
        return loader()
    except FileNotFoundError as error:
        pytest.skip(f"BP1 data not available: {error}")


def test_bp1_profiles_have_the_expected_shape():
    # Given the canonical analytic profiles in shared/data
    profiles = _load_or_skip(ref.load_bp1_profiles)
    # Then there are 8 times t/tau = 35..70 by 5 over x/d = -2..19.9 by 0.1
    np.testing.assert_array_equal(profiles["t_over_tau"], np.arange(35.0, 71.0, 5.0))
    x = profiles["x_over_d"]
    assert x.shape == (220,)
    assert x[0] == -2.0 and x[-1] == pytest.approx(19.9)
    np.testing.assert_allclose(np.diff(x), 0.1, atol=1e-9)
    assert profiles["eta_over_d"].shape == (8, 220)
    # and the dry beach (landward end) is NaN while the sea beyond the
    # run-down (x/d > 1) is wet, except one gap the file itself has at
    # t/tau = 55, x/d = 14.9 (a missing value, not dry land)
    eta = profiles["eta_over_d"]
    assert np.all(np.isnan(eta[:, 0]))
    offshore_nan = np.argwhere(np.isnan(eta[:, x > 1.0]))
    assert offshore_nan.shape == (1, 2)
    assert profiles["t_over_tau"][offshore_nan[0, 0]] == 55.0
    assert x[x > 1.0][offshore_nan[0, 1]] == pytest.approx(14.9)
    # and the highest water on the beach is near the run-up law's 0.089
    assert np.nanmax(profiles["eta_over_d"][:, x < 0.0]) == pytest.approx(0.0909, abs=1e-4)


def test_bp1_gauges_have_the_expected_shape():
    # Given the canonical analytic gauge records
    gauges = _load_or_skip(ref.load_bp1_gauges)
    # Then there are two series, near the shoreline and offshore
    assert set(gauges) == {"x/d=0.25", "x/d=9.95"}
    t, eta = gauges["x/d=0.25"]
    assert t.shape == eta.shape == (1200,)
    assert t[0] == pytest.approx(0.1) and t[-1] == pytest.approx(120.0)
    t, eta = gauges["x/d=9.95"]
    assert t.shape == eta.shape == (480,)
    assert t[0] == pytest.approx(0.25) and t[-1] == pytest.approx(120.0)
    assert np.all(np.diff(t) > 0.0)


def test_bp1_loaders_honour_the_environment_and_report_missing_files(tmp_path, monkeypatch):
    # Given an explicit folder without the files
    # When loading, Then FileNotFoundError names the file and the variable to set
    with pytest.raises(FileNotFoundError, match="WAVECOUPLE_DATA"):
        ref.load_bp1_profiles(path=tmp_path)
    # Given WAVECOUPLE_DATA pointing to a copy of the gauge file
    folder = tmp_path / "solitary_runup_synolakis_1987" / "analytic_bp1"
    folder.mkdir(parents=True)
    (folder / "canonical_ts.txt").write_text(
        "canonical_ts.txt\r\nheader\r\nheader\r\n\r\n"
        "t/tau\tx/d=0.25\tt/tau\tx/d=9.95\r\n"
        "0.10\t-1.0E-06\t0.25\t2.0E-05\r\n0.20\t-2.0E-06\t\t\r\n")
    monkeypatch.setenv("WAVECOUPLE_DATA", str(tmp_path))
    # When loading without a path, Then that copy is read
    gauges = ref.load_bp1_gauges()
    np.testing.assert_array_equal(gauges["x/d=0.25"][1], [-1.0e-6, -2.0e-6])
    np.testing.assert_array_equal(gauges["x/d=9.95"][0], [0.25])


# --------------------------------------------------------------------------
# Error norm
# --------------------------------------------------------------------------

def test_l1_error_is_the_mean_absolute_error():
    # Given a constant offset of 0.01 on a uniform grid of 1 m cells
    x = np.arange(10) + 0.5
    exact = np.sin(x)
    numeric = exact + 0.01
    # Then the L1 error is 0.01 whether dx or x is given (round-off)
    assert ref.l1_error(1.0, numeric, exact) == pytest.approx(0.01, rel=1e-12)
    assert ref.l1_error(x, numeric, exact) == pytest.approx(0.01, rel=1e-12)
    # and a given length rescales it (sum |e| dx = 0.1 m over 20 m)
    assert ref.l1_error(1.0, numeric, exact, length=20.0) == pytest.approx(0.005, rel=1e-12)
    # and on a non-uniform grid each point weighs by its width
    x_nonuniform = np.array([0.0, 1.0, 3.0])
    error = ref.l1_error(x_nonuniform, np.array([1.0, 0.0, 0.0]), np.zeros(3))
    assert error == pytest.approx(1.0 / (1.0 + 1.5 + 2.0), rel=1e-12)
