"""Layer 3: the far-field boundaries with transients, on both sides.

A steady flow cannot see a sign error in a boundary (DESIGN.md), so each kind
is hit by a travelling pulse from inside, on the left and on the right, and the
reflected amplitude is compared with linear theory: open and wave absorb (0),
a wall and a zero discharge reflect +1, an imposed level (pressure-release
end) reflects -1. Then: a steady channel from a discharge inlet to a level
outlet, a level outlet that must stop imposing the level when the flow there
is supercritical, and the waves a ``wave`` boundary generates.
Given / When / Then; every tolerance says where it comes from.
"""
import math

import numpy as np
import pytest

from waves1d import Discharge, Level, Open, ShallowWater1D, Wall, Wave

G = 9.81
H0 = 1.0
C0 = math.sqrt(G * H0)

# ---------------------------------------------------------------------------
# Reflection of a small simple-wave pulse
# ---------------------------------------------------------------------------
# Gaussian hump a/h0 = 0.01, half-width 0.5 m, with u = +/- 2 (sqrt(g h) - sqrt(g h0)) so
# that it is a simple wave: it travels one way only. Domain 20 m, dx = 0.05 m; the pulse
# starts 10 m from the boundary it is sent to and is observed at T = 20 m / c0, when its
# reflection is back at the centre and the incident pulse has met the boundary. It would
# break after ~18 s; T = 6.4 s.
AMP = 0.01
SIGMA = 0.5
LENGTH = 20.0
CELLS = 400
T_REFLECT = 2.0 * 10.0 / C0


def _pulse(x, centre, direction):
    h = H0 + AMP * np.exp(-((x - centre) / SIGMA) ** 2)
    return h, direction * 2.0 * (np.sqrt(G * h) - C0)


def _run(left, right, x_end, cells, centre, direction, t_end):
    # the scheme is pinned so that the measured figures quoted below stay those of this test
    model = ShallowWater1D(0.0, x_end, cells, bed=0.0, left=left, right=right,
                           limiter="vanleer", flux="hll", order=2)
    model.set_state(*_pulse(model.x, centre, direction))
    while model.time < t_end - 1e-12:
        model.step(min(model.max_dt(), t_end - model.time))
    return model


@pytest.fixture(scope="module")
def free_amplitude():
    """Peak of the same pulse after the same 20 m of travel, in a domain it does not leave:
    the numerical damping of the pulse (about 16 % at 10 cells per half-width) cancels
    in the reflection coefficient."""
    model = _run(Open(), Open(), 2.0 * LENGTH, 2 * CELLS, 10.0, +1.0, T_REFLECT)
    return float(np.max(model.eta - H0))


def _boundary(kind, side):
    if kind == "wall":
        return Wall()
    if kind == "open":
        return Open()
    if kind == "level":
        return Level(H0)
    if kind == "discharge":
        return Discharge(0.0)
    # a wave boundary whose solitary wave (1 mm) is 10 km away: it only absorbs
    return Wave("solitary", 1e-3, crest=-1e4 if side == "left" else LENGTH + 1e4)


def reflected(kind, side):
    """Signed reflected extremum / free amplitude, and the model at T_REFLECT."""
    if side == "right":
        model = _run(Open(), _boundary(kind, side), LENGTH, CELLS, 10.0, +1.0, T_REFLECT)
    else:
        model = _run(_boundary(kind, side), Open(), LENGTH, CELLS, 10.0, -1.0, T_REFLECT)
    e = model.eta - H0
    i = int(np.argmax(np.abs(e)))
    return e[i], model


# Expected coefficients from linear theory and the tolerances of the brief:
#   wall, discharge q = 0: u = 0 at the end, R = +1 (3 %; measured +1.0045 wall,
#     +0.9993 discharge, the same on both sides to 1e-10)
#   level: h = h0 at the end, R = -1 (3 %; measured -0.9947 on both sides)
#   open, wave: the incoming invariant is that of still water, which is exactly the
#     one a simple wave carries: R = 0 (< 2 %; measured R = -3e-5 on both sides)
EXPECTED = {"wall": 1.0, "discharge": 1.0, "level": -1.0, "open": 0.0, "wave": 0.0}


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("kind", sorted(EXPECTED))
def test_reflection_of_a_small_pulse(kind, side, free_amplitude):
    # Given a small simple-wave pulse travelling towards a `kind` boundary on `side`
    # When it has reached the boundary and what reflects has come back 10 m
    extremum, model = reflected(kind, side)
    r = extremum / free_amplitude
    # Then the reflection coefficient is that of linear theory
    if EXPECTED[kind] == 0.0:
        assert abs(r) < 0.02, f"{kind} {side}: R = {r:.4g}"
    else:
        assert r == pytest.approx(EXPECTED[kind], abs=0.03), f"{kind} {side}: R = {r:.4g}"
        # and the reflection is where a wave reflected at the end should be (the centre,
        # to within the half-width: the nonlinear speed-up is 1.5 a/h0 ~ 1.5 %)
        x_peak = model.x[int(np.argmax(np.abs(model.eta - H0)))]
        assert abs(x_peak - 10.0) < SIGMA
    # And the incident pulse has gone through the opposite boundary's side untouched:
    # nothing above round-off is left travelling the wrong way in the open far half
    far = model.x > 15.0 if side == "left" else model.x < 5.0
    assert np.max(np.abs(model.eta[far] - H0)) < 0.02 * AMP


@pytest.mark.parametrize("kind", sorted(EXPECTED))
def test_left_and_right_boundaries_are_mirror_images(kind):
    # Given the same experiment sent to the right boundary and, mirrored, to the left one
    _, right = reflected(kind, "right")
    _, left = reflected(kind, "left")
    # Then the left run is the mirror image of the right one: eta(x) = eta(L - x) and
    # u(x) = -u(L - x). Tolerance 1e-12: the mirrored arithmetic differs only in rounding
    # (~900 steps); a sign error in one side's boundary would show at the 1e-3 level.
    assert np.max(np.abs(left.eta[::-1] - right.eta)) <= 1e-12
    assert np.max(np.abs(left.u[::-1] + right.u)) <= 1e-12


@pytest.mark.parametrize("u0", [0.5, -0.5, 5.0, -5.0])
def test_open_boundaries_pass_a_uniform_current(u0):
    # Given a uniform current (Fr = 0.16 or 1.6, either direction) between two open
    # boundaries, whose still state is the state at t = 0, i.e. that current. (A wave
    # boundary is not tested here: its incident wave is defined on still water, and
    # on a current it pulls the flow towards rest, as its docstring's "still depth" says.)
    model = ShallowWater1D(0.0, 10.0, 50, bed=0.0, left=Open(), right=Open())
    model.set_state(H0, u0)
    # When it runs 5 s
    while model.time < 5.0:
        model.step(model.max_dt())
    # Then nothing changes: the boundary states are the current itself, whatever the side
    # and the regime (inflow on one side, outflow on the other). Round-off only: 1e-12.
    assert np.max(np.abs(model.h - H0)) <= 1e-12
    assert np.max(np.abs(model.u - u0)) <= 1e-12


# ---------------------------------------------------------------------------
# Steady channel flow through discharge inlet and level outlet
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("inlet_side", ["left", "right"])
def test_steady_subcritical_channel_from_discharge_to_level(inlet_side):
    # Given still water 1 m deep in a flat 10 m channel, a discharge inlet of q = 1 m^2/s
    # (Fr = 0.32 once established) and a level outlet at 1 m on the other side
    q, level = 1.0, 1.0
    sign = 1.0 if inlet_side == "left" else -1.0
    inlet, outlet = Discharge(sign * q), Level(level)
    left, right = (inlet, outlet) if inlet_side == "left" else (outlet, inlet)
    model = ShallowWater1D(0.0, 10.0, 25, bed=0.0, left=left, right=right)
    model.set_state(level, 0.0)
    # When it runs 250 s. The start-up bore bounces between the ends; per round trip
    # (7 s) its amplitude is multiplied by the discharge end's linear reflection
    # (c - u)/(c + u) = 0.52 and by -1 at the level end: 35 trips leave ~1e-10.
    while model.time < 250.0:
        model.step(model.max_dt())
    # Then the discharge is uniform and equal to the imposed one, to 1e-8 (the brief's
    # figure; measured 2e-11), and the depth is the outlet depth everywhere (the steady
    # uniform flow of a flat frictionless channel), to 1e-8
    assert np.max(np.abs(model.hu - sign * q)) <= 1e-8
    assert np.max(np.abs(model.h - level)) <= 1e-8
    outlet_cell = -1 if inlet_side == "left" else 0
    assert model.eta[outlet_cell] == pytest.approx(level, abs=1e-8)
    regimes = model.regimes()
    assert set(regimes[inlet_side]) <= {"subcritical inflow"}
    outlet_side = "right" if inlet_side == "left" else "left"
    assert regimes[outlet_side]["subcritical outflow"] > 0


@pytest.mark.parametrize("inlet_side", ["left", "right"])
def test_supercritical_outflow_does_not_impose_the_level(inlet_side):
    # Given a supercritical flow q = 3 m^2/s, h = 0.3 m (u = 10 m/s, Fr = 5.8) entering
    # through a discharge boundary (with its depth given for supercritical inflow) and
    # leaving through a level boundary at 1.0 m
    q, h, level = 3.0, 0.3, 1.0
    sign = 1.0 if inlet_side == "left" else -1.0
    inlet, outlet = Discharge(sign * q, level=h), Level(level)
    left, right = (inlet, outlet) if inlet_side == "left" else (outlet, inlet)
    model = ShallowWater1D(0.0, 10.0, 50, bed=0.0, left=left, right=right)
    model.set_state(h, sign * q / h)
    # When it runs 5 s (the water crosses the channel five times)
    while model.time < 5.0:
        model.step(model.max_dt())
    # Then the level is never imposed: the flow stays uniform and supercritical (no
    # hydraulic jump travels in from the outlet). Uniform to round-off of the flux of
    # equal states (1e-12), Fr > 1 everywhere
    assert np.max(np.abs(model.h - h)) <= 1e-12
    assert np.max(np.abs(model.hu - sign * q)) <= 1e-12
    assert np.min(np.abs(model.u) / np.sqrt(G * model.h)) > 1.0
    # and the regime counts say so: the outlet spent every stage in supercritical outflow,
    # the inlet in supercritical inflow
    outlet_side = "right" if inlet_side == "left" else "left"
    regimes = model.regimes()
    assert list(regimes[outlet_side]) == ["supercritical outflow"]
    assert list(regimes[inlet_side]) == ["supercritical inflow"]


# ---------------------------------------------------------------------------
# Wave generation
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("side", ["left", "right"])
def test_sine_wave_boundary_generates_the_requested_amplitude(side):
    # Given still water 1 m deep in a 400 m channel (dx = 1 m), a sine wave boundary with
    # a = 0.01 m, T = 25 s (wavelength 78 m, kh = 0.08: shallow water, 78 cells per
    # wavelength) on `side` and an open boundary on the other
    a, period, length = 0.01, 25.0, 400.0
    generator = Wave("sine", a, period=period)
    left, right = (generator, Open()) if side == "left" else (Open(), generator)
    model = ShallowWater1D(0.0, length, 400, bed=0.0, left=left, right=right)
    model.set_state(H0, 0.0)
    x_gauge = 100.0 if side == "left" else length - 100.0
    arrival = 100.0 / C0
    times, etas = [], []
    # When it runs until two periods after the first crest has reached a gauge 100 m away
    # (reflections from the far end would come back only after (300 + 200) m / c0 = 160 s)
    while model.time < arrival + 3.0 * period:
        model.step(model.max_dt())
        times.append(model.time)
        etas.append(model.eta_at([x_gauge])[0] - H0)
    times, etas = np.array(times), np.array(etas)
    window = (times > arrival + period) & (times < arrival + 3.0 * period)
    # Then crest and trough have the requested amplitude within 5 % (the brief's figure;
    # measured 0.976 a for both, on both sides, the loss being the scheme's damping over 100 m)
    assert np.max(etas[window]) == pytest.approx(a, rel=0.05)
    assert -np.min(etas[window]) == pytest.approx(a, rel=0.05)


@pytest.mark.parametrize("side", ["left", "right"])
def test_solitary_wave_boundary_generates_the_requested_amplitude(side):
    # Given still water 1 m deep, a solitary wave boundary a = 0.1 m (a/h = 0.1, half-width
    # 1/k = 3.8 m) whose crest starts 15 m outside the domain, and a coarse grid dx = 0.25 m
    a, length = 0.1, 60.0
    if side == "left":
        generator = Wave("solitary", a, crest=-15.0)
        left, right, gauges = generator, Open(), [2.0, 5.0]
    else:
        generator = Wave("solitary", a, crest=length + 15.0)
        left, right, gauges = Open(), generator, [length - 2.0, length - 5.0]
    model = ShallowWater1D(0.0, length, 240, bed=0.0, left=left, right=right)
    model.set_state(H0, 0.0)
    peak = np.zeros(len(gauges))
    # When the crest has entered and passed the gauges close to the boundary (the SWE
    # steepen a solitary wave, so it is measured early: the crest is at 5 m at t = 6.1 s)
    while model.time < 12.0:
        model.step(model.max_dt())
        peak = np.maximum(peak, model.eta_at(gauges) - H0)
    # Then the peak elevation at the gauges is the solitary amplitude within 5 % (the brief's
    # figure; measured 0.981 a at 2 m and 0.976 a at 5 m on both sides: the SWE boundary
    # builds its depth from the incoming invariant of the SGN wave, ~1 % low at the crest,
    # and the scheme damps the crest a little more on the way)
    assert peak == pytest.approx([a, a], rel=0.05)


def test_cnoidal_series_is_the_first_order_cnoidal_wave():
    # Given the Hansen & Svendsen (1979) wave 031041: H = 0.041 m, T = 3.33 s on 0.36 m
    from waves1d.terms import cnoidal_series
    m, L, c, coef = cnoidal_series(0.041, 3.33, 0.36, G)
    w = 2.0 * math.pi * np.linspace(0.0, 1.0, 4001)
    eta = sum(coef[2 * n] * np.cos((n + 1) * w) + coef[2 * n + 1] * np.sin((n + 1) * w)
              for n in range(coef.size // 2))
    # Then its period is L / c, its height H and its mean 0 to the series' truncation
    # (12 harmonics: 1e-8 m), it rises through 0 at t = 0, and its crest stands well above
    # H / 2 (m = 0.911, Ursell H L^2 / h^3 = 34: a cnoidal, not a sine wave; crest 0.64 H)
    assert L / c == pytest.approx(3.33, rel=1e-10)
    assert np.ptp(eta) == pytest.approx(0.041, rel=1e-4)
    assert abs(np.mean(eta[:-1])) < 1e-6 and abs(eta[0]) < 1e-4 and eta[5] > eta[0]
    assert 0.6 < eta.max() / 0.041 < 0.7 and 0.85 < m < 0.95
    # And for a small height it tends to the linear wave: celerity within 0.5 % of Airy's
    # (KdV's dispersion, 1 - (kh)^2 / 6, against tanh: kh = 0.37 here; 2.3 % below sqrt(g h)),
    # elevation close to a sine
    m, L, c, coef = cnoidal_series(0.0005, 3.33, 0.36, G)
    from scipy.optimize import brentq
    omega = 2.0 * math.pi / 3.33
    k = brentq(lambda k: G * k * math.tanh(k * 0.36) - omega ** 2, 1e-6, 100.0)
    assert c == pytest.approx(omega / k, rel=0.005)
    assert abs(coef[1]) == pytest.approx(0.00025, rel=0.02) and abs(coef[3]) < 0.05 * abs(coef[1])


def test_cnoidal_wave_boundary_generates_a_permanent_wave():
    # Given still water 0.36 m deep over a flat bed, 30 m long (dx = 4 cm), the SGN far field,
    # a cnoidal wave boundary H = 0.041 m, T = 3.33 s on the left (Ursell 34) and an open
    # side on the right
    from waves1d import DispersionSGN
    h0, H, T = 0.36, 0.041, 3.33
    heights = {}
    for kind in ("cnoidal", "sine"):
        model = ShallowWater1D(0.0, 30.0, 750, bed=-h0, left=Wave(kind, H / 2, period=T),
                               right=Open(), dispersion=DispersionSGN(1.153))
        model.set_state(h0, 0.0)
        gauges = np.array([3.0, 9.0, 15.0])
        ts, es = [], []
        # When it runs 20 s (the front passes the last gauge at about 10 s)
        while model.time < 20.0:
            model.step(model.max_dt())
            ts.append(model.time)
            es.append(model.eta_at(gauges))
        t, e = np.array(ts), np.array(es)
        # wave height per period over the last 2 periods
        heights[kind] = [np.mean([np.ptp(e[(t > 20.0 - (p + 1) * T) & (t <= 20.0 - p * T), j])
                                  for p in range(2)]) for j in range(3)]
    # Then the cnoidal wave keeps its height along the channel within 5 % of H (measured
    # 0.0412-0.0416 m), where a sine forcing of the same height, which is no permanent wave at
    # this Ursell number, changes by more along the way (its free harmonics beat with the
    # bound ones: measured 0.0413 -> 0.0466 m, +13 %)
    hc = np.array(heights["cnoidal"])
    assert np.all(np.abs(hc / H - 1.0) < 0.05), hc
    hs = np.array(heights["sine"])
    assert np.ptp(hs) > 2.0 * np.ptp(hc), (hs, hc)


def test_zero_mean_flux_wave_side_stops_carrying_water_in():
    # Given still water 0.36 m deep, 12 m long (dx = 4 cm), the SGN far field, a cnoidal wave
    # side H = 0.041 m, T = 3.33 s on the left (Hansen & Svendsen's wave) and an open right end,
    # with and without the zero-mean-flux control
    from waves1d import DispersionSGN
    from waves1d import kernels as WK
    h0, H, T = 0.36, 0.041, 3.33
    came_in, heights = {}, {}
    for z in (False, True):
        model = ShallowWater1D(0.0, 12.0, 300, bed=-h0, right=Open(),
                               left=Wave("cnoidal", H / 2, period=T, zero_mean_flux=z),
                               dispersion=DispersionSGN(1.153))
        model.set_state(h0, 0.0)
        vs, ts, es = [], [], []
        # When it runs 16 periods, the volume come in read at each whole period (the same phase)
        for n in range(1, 17):
            while model.time < n * T - 1e-9:
                model.step(min(model.max_dt(), n * T - model.time))
                ts.append(model.time)
                es.append(model.eta_at(np.array([6.0]))[0])
            vs.append(model.ledger[WK.L_IN_LEFT])
        t, e = np.array(ts), np.array(es)
        came_in[z] = np.array(vs)
        heights[z] = np.mean([np.ptp(e[(t > 16 * T - (p + 1) * T) & (t <= 16 * T - p * T)])
                              for p in range(3)])
    # Then without the control the side carries in about a third of the train's mass flux
    # g H^2 / (8 c) every period (measured 1.2e-3 m^2 per period, 0.020 m^2 over 16: what the
    # open right end drains: 0.0233 m^2 out over the same time, 0.0034 m^2 more, all of it by
    # the 4th period; from the 8th on the domain's volume is steady to 2e-7 m^2);
    # with it the volume come in returns to zero: below 1e-3 m^2 (a twentieth of the uncontrolled
    # total; measured |V| <= 7e-4 m^2 after the 10th period), and the wave height at x = 6 m
    # is the same within 2 % (measured 0.0416 m with and without: the offset is a return
    # current of 1.8 mm/s)
    assert came_in[False][-1] > 0.015 and np.all(np.diff(came_in[False][3:]) > 0.0)
    assert np.all(np.abs(came_in[True][9:]) < 1e-3), came_in[True]
    assert abs(heights[True] / heights[False] - 1.0) < 0.02, heights


def test_a_wave_sides_still_level_draws_a_closed_flume_down_to_it():
    # Given a flume 0.36 m deep and 12 m long (dx = 4 cm) closed by a wall on the right, the
    # SGN far field and Hansen & Svendsen's cnoidal wave (H = 0.041 m, T = 3.33 s) generated on
    # the left about the initial level, or about a still level 0.7 mm below it (``level``: the
    # reservoir behind the absorbing side)
    from waves1d import DispersionSGN
    h0, H, T, dz = 0.36, 0.041, 3.33, -7e-4
    volume, height = {}, {}
    for level in (float("nan"), dz):
        model = ShallowWater1D(0.0, 12.0, 300, bed=-h0, right=Wall(),
                               left=Wave("cnoidal", H / 2, period=T, level=level),
                               dispersion=DispersionSGN(1.153))
        model.set_state(h0, 0.0)
        vs, es, ts = [], [], []
        # When it runs 12 periods (the change's long wave crosses the flume and back in 13 s
        # and leaves through the absorbing side), the volume read over the last four
        while model.time < 12 * T - 1e-9:
            model.step(min(model.max_dt(), 12 * T - model.time))
            if model.time > 8 * T:
                vs.append(model.volume())
                es.append(model.eta_at(np.array([6.0]))[0])
                ts.append(model.time)
        volume[level == dz] = np.mean(vs)
        height[level == dz] = np.ptp(es)
    # Then the flume holds the level's change over its length less (dz L = -8.4e-3 m^2), within
    # 3 % (the wave's mean state shifts by dz / h0 = 0.2 %; the standing wave the wall makes
    # leaves the same phase at each sample in both runs), and the wave is the same within 1 %
    assert (volume[True] - volume[False]) / (dz * 12.0) == pytest.approx(1.0, abs=0.03), volume
    assert height[True] / height[False] == pytest.approx(1.0, abs=0.01), height


def test_a_wave_sides_level_must_leave_water_and_be_finite():
    with pytest.raises(ValueError, match="level"):
        Wave("sine", 0.01, period=2.0, level=float("inf"))
    model = ShallowWater1D(0.0, 10.0, 50, bed=-0.3, right=Wall(),
                           left=Wave("sine", 0.01, period=2.0, level=-0.4))
    with pytest.raises(ValueError, match="below the bed"):
        model.set_state(0.3, 0.0)


def test_wave_ramp_starts_the_train_without_a_mass_pulse():
    # Given still water 0.36 m deep, 12 m long (dx = 4 cm), the SGN far field and Hansen &
    # Svendsen's cnoidal wave (H = 0.041 m, T = 3.33 s) on the left, an open right end, the
    # wave switched on at full height or ramped up over two periods
    from waves1d import DispersionSGN
    from waves1d import kernels as WK
    h0, H, T = 0.36, 0.041, 3.33
    first, heights = {}, {}
    for ramp in (0.0, 2 * T):
        model = ShallowWater1D(0.0, 12.0, 300, bed=-h0, right=Open(),
                               left=Wave("cnoidal", H / 2, period=T, ramp=ramp),
                               dispersion=DispersionSGN(1.153))
        model.set_state(h0, 0.0)
        ts, es, peak = [], [], 0.0
        # When it runs 8 periods, with the largest volume come in over the first two
        while model.time < 8 * T - 1e-9:
            model.step(min(model.max_dt(), 8 * T - model.time))
            if model.time <= 2 * T:
                peak = max(peak, model.ledger[WK.L_IN_LEFT])
            ts.append(model.time)
            es.append(model.eta_at(np.array([4.0]))[0])
        t, e = np.array(ts), np.array(es)
        first[ramp] = peak
        heights[ramp] = np.mean([np.ptp(e[(t > 8 * T - (p + 1) * T) & (t <= 8 * T - p * T)])
                                 for p in range(2)])
    # Then the ramped side lets in less than half the unramped first crest's volume (the
    # crest that comes in without its trough: measured 0.0155 against 0.0407 m^2 come in at
    # most), and once ramped up the train is the same: its height at x = 4 m within 1 %
    # (measured 0.041570 and 0.041572 m)
    assert first[2 * T] < 0.5 * first[0.0], first
    assert abs(heights[2 * T] / heights[0.0] - 1.0) < 0.01, heights


def test_wave_ramp_is_checked():
    # Given a ramp that is negative, not finite, or on a solitary wave, the Wave side says
    # what is wrong
    with pytest.raises(ValueError, match="ramp"):
        Wave("sine", 0.01, period=2.0, ramp=-1.0)
    with pytest.raises(ValueError, match="ramp"):
        Wave("sine", 0.01, period=2.0, ramp=float("inf"))
    with pytest.raises(ValueError, match="ramp: only for a periodic wave"):
        Wave("solitary", 0.01, crest=-5.0, ramp=2.0)


def test_a_checkpoint_from_before_the_ramp_slot_loads_its_mean_flux_control():
    # Given a model with a zero-mean-flux wave side that has run two periods (its control
    # has set an offset), saved in the layout before the ramp's slot (one column fewer)
    from waves1d import kernels as WK
    h0, T = 0.36, 3.33
    def fresh():
        m = ShallowWater1D(0.0, 12.0, 60, bed=-h0, right=Open(),
                           left=Wave("sine", 0.02, period=T, zero_mean_flux=True))
        m.set_state(h0, 0.0)
        return m
    model = fresh()
    while model.time < 2 * T + 0.1:
        model.step(model.max_dt())
    state = model.state_dict()
    old = dict(state, params=np.delete(state["params"], WK.P_RAMP, axis=1))
    # When a fresh model loads it
    other = fresh()
    other.load_state(old)
    # Then the offset, the volume at the last update and the next update's time are where the
    # control left them, with no ramp
    assert model._params[0, WK.P_UOFF] != 0.0
    np.testing.assert_array_equal(other._params, model._params)
    assert other._params[0, WK.P_RAMP] == 0.0


def _per_period_means(control, cells=410, periods=21, gauges=(4.0, 8.0, 9.5)):
    """Hansen & Svendsen's flume in the far field alone (SGN with the breaking switch, the
    1:34.25 beach from x = 0 to its wall at 14.5 m, 6 m of flat bed before it) driven by
    their cnoidal wave on the left; the mean level of each period at the gauges (m)."""
    from waves1d import BreakingEtaOverH, DispersionSGN
    h0, H, T = 0.36, 0.041, 3.33
    bed = lambda x: np.where(x < 0.0, -h0, -h0 + x / 34.25)  # noqa: E731
    model = ShallowWater1D(-6.0, 14.5, cells, bed=bed, right=Wall(),
                           left=Wave("cnoidal", H / 2, period=T, zero_mean_flux=control),
                           dispersion=DispersionSGN(1.153), breaking=BreakingEtaOverH())
    model.set_state(np.maximum(-bed(model.x), 0.0), 0.0)
    means = []
    for n in range(1, periods + 1):
        acc, steps = 0.0, 0
        while model.time < n * T - 1e-9:
            model.step(min(model.max_dt(), n * T - model.time))
            acc = acc + model.eta_at(np.array(gauges))
            steps += 1
        means.append(acc / steps)
    return np.array(means)


def test_wave_side_lets_the_flume_seiche_out_and_the_mean_flux_control_holds_it_in():
    # Given Hansen & Svendsen's flume in the far field alone (dx = 5 cm), the waves switched
    # on at full height at t = 0 (the first crest's mass pulse starts a long wave that runs up
    # the beach and back: the flume's closed-basin mode has a period of 2 x (6 m / sqrt(g h0)
    # + 2 x 12.33 m / sqrt(g h0)) ~ 33 s, ten wave periods)
    # When it runs 21 periods (70 s), with and without the zero-mean-flux control
    free = _per_period_means(False)
    held = _per_period_means(True)
    # Then the plain generating-absorbing side lets the long wave out, as its outgoing
    # invariant should: over the last 6 periods the per-period mean level at each gauge stays
    # within 0.5 mm (measured 0.25-0.27 mm; at dx = 2 cm 0.15-0.24 mm), a steady setup
    # profile; the control, which drives the volume come in back to zero every period, makes
    # the side a wall for the long wave, which rings on: its spread is over 3x the free
    # side's (measured 1.0 / 1.9 / 2.7 mm; at dx = 2 cm 1.2 / 2.3 / 1.8 mm, and 3-5 mm run
    # to 100 s)
    s_free, s_held = np.ptp(free[-6:], axis=0), np.ptp(held[-6:], axis=0)
    assert np.all(s_free < 5e-4), s_free
    assert s_held.max() > 3.0 * s_free.max(), (s_held, s_free)
