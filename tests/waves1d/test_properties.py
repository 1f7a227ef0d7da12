"""Layer 2: physical properties of the far-field scheme, over its numerical choices.

Lake at rest to round-off (wet/dry included), volume to round-off in a closed
basin, positivity, "off means off" for friction, the friction decay of a
uniform flow, the open-domain volume ledger and second-order convergence.
Given / When / Then; every tolerance says where it comes from.

Limiter, flux and order are run-time integers of the kernels, so sweeping them
costs no compilation; only friction on/off compiles a second specialisation.
"""
import itertools
import math

import numpy as np
import pytest

from waves1d import Discharge, FrictionManning, Level, Open, ShallowWater1D, Wall, Wave

G = 9.81
LIMITERS = ["minmod", "vanleer", "mc", "superbee"]
FLUXES = ["hll", "central-upwind", "rusanov"]
ORDERS = [1, 2, 3]
SCHEMES = list(itertools.product(LIMITERS, FLUXES, ORDERS))


def run_steps(model, steps, check=None):
    """Advance ``steps`` CFL steps, calling ``check(model)`` after each."""
    for _ in range(steps):
        model.step(model.max_dt())
        if check is not None:
            check(model)


def run_to(model, t_end, check=None):
    while model.time < t_end - 1e-12:
        model.step(min(model.max_dt(), t_end - model.time))
        if check is not None:
            check(model)


# ---------------------------------------------------------------------------
# Lake at rest
# ---------------------------------------------------------------------------

LEVEL = 1.0


def bumpy_bed_with_island_and_beach(x):
    """Bed on [0, 10] m: bumps, an island at x = 5.5 whose top (1.3 m) pierces the
    surface (level 1 m), and a beach rising from x = 8 that dries before x = 8.5."""
    return (0.25 * np.exp(-((x - 2.0) / 0.4) ** 2) + 0.1 * np.sin(3.0 * x) ** 2
            + 1.3 * np.exp(-((x - 5.5) / 0.5) ** 2) + np.where(x > 8.0, 0.6 * (x - 8.0), 0.0))


def lake_at_rest(mirror, left, right, **scheme):
    """Lake at level 1 m over the bumpy bed; ``mirror`` puts the beach on the left."""
    bed = (lambda x: bumpy_bed_with_island_and_beach(10.0 - x)) if mirror else bumpy_bed_with_island_and_beach
    model = ShallowWater1D(0.0, 10.0, 100, bed=bed, left=left, right=right, **scheme)
    model.set_state(np.maximum(LEVEL - model.bed, 0.0), 0.0)
    return model


def boundary_sets(mirror):
    """Boundary pairs: the deep side gets open/level/wall, the beach side wall/open/level."""
    deep = [Open(), Level(LEVEL), Wall()]
    shallow = [Wall(), Open(), Level(LEVEL)]
    pairs = list(zip(deep, shallow))
    return [(b, a) for a, b in pairs] if mirror else pairs


@pytest.mark.parametrize("limiter, flux, order", SCHEMES)
def test_lake_at_rest_with_island_and_beach(limiter, flux, order):
    for mirror in (False, True):
        for left, right in boundary_sets(mirror):
            # Given a lake at rest over a bumpy bed with a dry island piercing the surface
            # and a shoreline on a beach, with open / level / wall boundaries
            model = lake_at_rest(mirror, left, right, limiter=limiter, flux=flux, order=order)
            dry = model.h == 0.0
            assert dry.sum() >= 8 and (~dry).sum() >= 50  # the setup has wet and dry parts
            # When it runs 200 CFL steps
            run_steps(model, 200)
            # Then it stays at rest to round-off: |u| and |eta - level| <= 1e-10 (the
            # project's requirement; hydrostatic reconstruction makes the still state a
            # discrete steady state, measured ~1e-13), and dry cells stay dry
            wet = model.h > 0.0
            label = f"{type(left).__name__}/{type(right).__name__} mirror={mirror}"
            assert np.max(np.abs(model.u)) <= 1e-10, label
            assert np.max(np.abs(model.eta[wet] - LEVEL)) <= 1e-10, label
            assert np.array_equal(model.h == 0.0, dry), label


def test_lake_at_rest_with_friction():
    # Given the same lake with Manning friction (friction acts on u = 0: it must not create flow)
    model = ShallowWater1D(0.0, 10.0, 100, bed=bumpy_bed_with_island_and_beach,
                           left=Open(), right=Wall(), friction=FrictionManning(0.03))
    model.set_state(np.maximum(LEVEL - model.bed, 0.0), 0.0)
    run_steps(model, 200)
    # Then it stays at rest to round-off (same 1e-10 as above)
    assert np.max(np.abs(model.u)) <= 1e-10
    assert np.max(np.abs(model.eta[model.h > 0.0] - LEVEL)) <= 1e-10


# ---------------------------------------------------------------------------
# Volume in a closed basin
# ---------------------------------------------------------------------------

def basin_bed(x):
    return 0.3 * np.exp(-((x - 3.0) / 0.5) ** 2) + 0.2 * np.sin(2.0 * x) ** 2 + 0.1 * x


@pytest.mark.parametrize("limiter, flux, order", SCHEMES)
def test_closed_basin_conserves_volume_with_wet_dry_fronts(limiter, flux, order):
    # Given a closed basin (walls) with a bumpy sloping bed and a dam break onto dry bed
    model = ShallowWater1D(0.0, 10.0, 100, bed=basin_bed, limiter=limiter, flux=flux, order=order)
    model.set_state(np.where(model.x < 4.0, np.maximum(1.0 - model.bed, 0.0), 0.0), 0.0)
    dry0 = model.h == 0.0
    v0 = model.volume()
    # When it runs 400 CFL steps (the front runs up the slope and falls back)
    run_steps(model, 400)
    # Then the wet/dry front has moved, and the volume drift is <= 1e-12 relative
    # (the brief's figure; measured <= 1e-15: a few roundings per cell and step)
    assert np.any(dry0 & (model.h > 1e-3))
    assert abs(model.volume() - v0) / v0 <= 1e-12
    assert model.diagnostics()["clipped"] == 0.0


@pytest.mark.parametrize("order", ORDERS)
def test_closed_basin_volume_does_not_drift_over_many_steps(order):
    # Given a sloshing basin (walls, step in the surface over a wavy bed), coarse grid
    model = ShallowWater1D(0.0, 10.0, 40, bed=lambda x: 0.2 * np.sin(x) ** 2, order=order)
    model.set_state(np.where(model.x < 5.0, 1.0, 0.5) - model.bed, 0.0)
    v0 = model.volume()
    # When it runs 1e5 steps
    run_steps(model, 100_000)
    # Then the relative drift is <= 1e-13. Unbiased round-off grows like a random walk,
    # at most ~EPS sqrt(steps) = 7e-14 (measured <= 5e-15 for every order); a systematic
    # bias grows linearly and fails: Shu-Osher weights with a + b != 1 in binary
    # (fl(1/3) + fl(2/3) = 1 - 2^-54) give 5e-12 here, the form a q0 + b q of the
    # update with exact weights still 5e-13 (SSP-RK3).
    assert abs(model.volume() - v0) / v0 <= 1e-13


# ---------------------------------------------------------------------------
# Positivity
# ---------------------------------------------------------------------------

def assert_nonnegative(model):
    assert model.h.min() >= 0.0, f"h < 0 at t = {model.time}"


POSITIVITY = [(lim, fl, 2) for lim in LIMITERS for fl in FLUXES] + [("mc", "hll", 1), ("mc", "hll", 3),
                                                                     ("superbee", "rusanov", 3)]


@pytest.mark.parametrize("limiter, flux, order", POSITIVITY)
def test_dry_bed_dam_break_keeps_depth_nonnegative(limiter, flux, order):
    # Given a dam break onto a dry, slightly wavy bed in a closed channel
    model = ShallowWater1D(0.0, 10.0, 100, bed=lambda x: 0.05 * np.sin(3.0 * x) ** 2,
                           limiter=limiter, flux=flux, order=order)
    model.set_state(np.where(model.x < 3.0, 1.0 - model.bed, 0.0), 0.0)
    v0 = model.volume()
    # When it runs until the front has hit the far wall (front speed 2 sqrt(g h) = 6.3 m/s)
    # Then h >= 0 after every step (exactly: clipping only removes round-off)
    run_to(model, 2.0, assert_nonnegative)
    assert model.h[-1] > 0.0
    assert abs(model.volume() - v0) / v0 <= 1e-12  # as in the closed-basin test


@pytest.mark.parametrize("limiter", LIMITERS)
def test_runup_on_a_slope_keeps_depth_nonnegative(limiter):
    # Given a simple-wave hump (a = 0.1 m on h0 = 0.5 m) running towards a 1:10 beach
    def bed(x):
        return np.where(x > 10.0, 0.1 * (x - 10.0), 0.0)

    model = ShallowWater1D(0.0, 20.0, 200, bed=bed, left=Open(), right=Wall(), limiter=limiter)
    h0 = 0.5
    eta = 0.1 * np.exp(-((model.x - 5.0) / 1.0) ** 2)
    h = np.maximum(h0 + eta - model.bed, 0.0)
    u = np.where(model.bed < h0, 2.0 * (np.sqrt(G * h) - np.sqrt(G * np.maximum(h0 - model.bed, 0.0))), 0.0)
    model.set_state(h, u)
    shore = [model.highest_wet_bed(1e-4)]
    # When the wave runs up and down the beach
    # Then h >= 0 after every step
    run_to(model, 15.0, lambda m: (assert_nonnegative(m), shore.append(m.highest_wet_bed(1e-4))))
    # and the shoreline really moved up and back down (measured: up to 0.78-0.82 m, down to
    # 0.46 m, by limiter)
    assert max(shore) > h0 + 0.1
    assert min(shore) < h0


def test_too_large_step_is_retried_and_keeps_depth_nonnegative():
    # Given a dry-bed dam break a few steps after the start
    model = ShallowWater1D(0.0, 10.0, 100, bed=0.0)
    model.set_state(np.where(model.x < 3.0, 1.0, 0.0), 0.0)
    run_steps(model, 10)
    v0 = model.volume()
    t0 = model.time
    dt = 50.0 * model.max_dt()
    # When a step 50 times the stable one is forced
    model.step(dt)
    # Then the kernel's negative-depth check fired (the step was split), depth is >= 0,
    # the full dt was taken and volume is kept (1e-12, as in the closed basin)
    assert model.retries > 0
    assert model.h.min() >= 0.0
    assert model.time == pytest.approx(t0 + dt, rel=1e-14)
    assert abs(model.volume() - v0) / v0 <= 1e-12


# ---------------------------------------------------------------------------
# Friction
# ---------------------------------------------------------------------------

def _dam_break_on_beach(friction, order):
    model = ShallowWater1D(0.0, 10.0, 100,
                           bed=lambda x: 0.1 * np.sin(2.0 * x) ** 2 + np.where(x > 7.0, 0.4 * (x - 7.0), 0.0),
                           friction=friction, order=order, left=Open(), right=Wall())
    model.set_state(np.where(model.x < 3.0, 1.0 - model.bed, np.maximum(0.4 - model.bed, 0.0)), 0.0)
    run_steps(model, 300)
    return model


@pytest.mark.parametrize("order", ORDERS)
def test_zero_friction_is_bitwise_no_friction(order):
    # Given the same wet/dry dam break without friction and with Manning n = 0
    without = _dam_break_on_beach(None, order)
    with_zero = _dam_break_on_beach(FrictionManning(0.0), order)
    # Then the results are bitwise equal ("off means off": n = 0 divides by exactly 1.0)
    assert np.array_equal(without.q, with_zero.q)
    assert without.time == with_zero.time


@pytest.mark.parametrize("order", ORDERS)
def test_friction_decays_a_uniform_flow_as_manning_predicts(order):
    # Given a uniform flow h = 1 m, u = 1 m/s in a 2 km channel (dx = 10 m) with Manning n = 0.03
    n, h0, u0, t_end = 0.03, 1.0, 1.0, 100.0
    model = ShallowWater1D(0.0, 2000.0, 200, bed=0.0, left=Open(), right=Open(),
                           friction=FrictionManning(n), order=order)
    model.set_state(h0, u0)
    steps = []
    # When it runs 100 s
    run_to(model, t_end, lambda m: steps.append(m.time))
    dt_max = float(np.max(np.diff([0.0] + steps)))
    # Then in the middle (which the boundary disturbances, travelling at most at
    # u + c = 4.1 m/s from the left and c - u >= 2.1 m/s from the right, have not reached
    # by 500 m, more than the numerical-diffusion tails of the first-order scheme)
    # the depth is still uniform and the velocity follows du/dt = -g n^2 u^2 / h^(4/3):
    # 1/u = 1/u0 + k t with k = g n^2 / h^(4/3)
    mid = (model.x > 900.0) & (model.x < 1100.0)
    k = G * n * n / h0 ** (4.0 / 3.0)
    u_exact = u0 / (1.0 + k * u0 * t_end)
    assert np.ptp(model.h[mid]) == 0.0
    err = abs(model.u[mid].mean() - u_exact) / u_exact
    if order == 1:
        # Euler with the semi-implicit factor 1 / (1 + dt k |u|) is exact for this ODE:
        # 1/u_{n+1} = 1/u_n + k dt. Round-off over ~90 steps: 1e-12 (measured 2e-16).
        assert err <= 1e-12
    else:
        # In the multi-stage schemes the friction factor is applied stage by stage,
        # which is first order in k u dt (local error ~ (k u dt)^2 / 4 for SSP-RK2).
        # Bound: 0.5 k u0 dt_max = 3.6e-3; measured 1.6e-3 (RK2), 1.4e-3 (RK3).
        assert err <= 0.5 * k * u0 * dt_max
    assert model.u[mid].mean() < u0


# ---------------------------------------------------------------------------
# Volume ledger of an open domain
# ---------------------------------------------------------------------------

LEDGER_BOUNDARIES = {
    "discharge-in/level-out": (lambda: Discharge(0.5), lambda: Level(0.8)),
    "level-out/discharge-in": (lambda: Level(0.8), lambda: Discharge(-0.5)),
    "wave/open": (lambda: Wave("sine", 0.05, period=2.0), lambda: Open()),
}


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("flux", FLUXES)
@pytest.mark.parametrize("boundaries", sorted(LEDGER_BOUNDARIES))
def test_volume_ledger_closes_in_an_open_domain(boundaries, flux, order):
    # Given an open channel over a bump, with water entering and leaving
    make_left, make_right = LEDGER_BOUNDARIES[boundaries]
    model = ShallowWater1D(0.0, 10.0, 100, bed=lambda x: 0.2 * np.exp(-((x - 5.0) / 1.0) ** 2),
                           left=make_left(), right=make_right(), flux=flux, order=order)
    model.set_state(1.0 - model.bed, 0.0)
    d0 = model.diagnostics()
    # When it runs 1000 steps
    run_steps(model, 1000)
    d1 = model.diagnostics()
    # Then volume change = inflow left + inflow right + clipped, to 1e-10 of the volume
    # (the brief's figure; the boundary fluxes are booked with the stage weights, so it
    # closes to round-off: measured ~1e-15)
    change = d1["volume"] - d0["volume"]
    booked = (d1["inflow_left"] - d0["inflow_left"]) + (d1["inflow_right"] - d0["inflow_right"])
    defect = change - booked - (d1["clipped"] - d0["clipped"])
    assert abs(change) > 1e-3 * d0["volume"] or boundaries == "wave/open"  # something did flow
    assert abs(defect) / d0["volume"] <= 1e-10


# ---------------------------------------------------------------------------
# Convergence
# ---------------------------------------------------------------------------

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)


def _cell_average(f, x_left, dx):
    return sum(w * f(x_left + 0.5 * dx * (1.0 + xi)) for xi, w in zip(_GAUSS_X, _GAUSS_W)) * 0.5


def _simple_wave(cells, limiter, order, t_end=1.0):
    """Right-going simple wave: a monotone tanh rise of 0.1 m on h0 = 1 m, width 1 m,
    u = 2 (sqrt(g h) - sqrt(g h0)). It would break at t ~ 4 s (first crossing of the
    characteristics); at t = 1 s it is smooth. Cell averages by 5-point Gauss; a fixed
    dt = t_end / n with Courant number <= 0.4 so every grid ends exactly at t_end."""
    h0, amp, width, x0 = 1.0, 0.1, 1.0, -2.0

    def h_exact(x):
        return h0 + 0.5 * amp * (1.0 + np.tanh((x - x0) / width))

    def hu_exact(x):
        h = h_exact(x)
        return h * 2.0 * (np.sqrt(G * h) - np.sqrt(G * h0))

    model = ShallowWater1D(-8.0, 8.0, cells, bed=0.0, left=Open(), right=Open(),
                           limiter=limiter, order=order)
    x_left = model.x - 0.5 * model.dx
    h = _cell_average(h_exact, x_left, model.dx)
    hu = _cell_average(hu_exact, x_left, model.dx)
    model.set_state(h, hu / h)
    steps = int(math.ceil(t_end / (0.4 * model.dx / 4.0)))  # max |u| + c < 4 m/s
    for _ in range(steps):
        model.step(t_end / steps)
    return model


@pytest.mark.parametrize("limiter, order", [("mc", 2), ("vanleer", 2), ("mc", 3)])
def test_second_order_convergence_on_a_smooth_simple_wave(limiter, order):
    # Given a smooth, monotone simple wave (no extrema, so the limiter never clips)
    # and a reference on a grid 8 times finer than the finest tested
    reference = _simple_wave(6400, limiter, order)
    errors = []
    for cells in (200, 400, 800):
        model = _simple_wave(cells, limiter, order)
        ratio = 6400 // cells
        h_ref = reference.h.reshape(cells, ratio).mean(axis=1)
        errors.append(np.sum(np.abs(model.h - h_ref)) * model.dx)
    observed = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # Then the L1 error falls at second order: observed order > 1.8 on both refinements.
    # Measured 2.01-2.02 (mc, orders 2 and 3), 2.00-2.02 (vanleer); 1.8 leaves room for the reference's
    # own error (1/64 of the 800-cell error) and pre-asymptotic terms, and still fails for
    # a scheme degraded to first order (order ~1).
    assert np.all(observed > 1.8), (errors, observed)


def test_add_volume_books_what_it_places_and_keeps_cells_wet():
    # Given a lake at rest, 0.1 m deep, 100 cells of 1 cm, open on the right
    from waves1d import Open, ShallowWater1D
    m = ShallowWater1D(0.0, 1.0, 100, right=Open())
    m.set_state(np.full(100, 0.1), 0.2)
    v0, in0 = m.volume(), m.diagnostics_inflow(1)
    # When 1e-4 m^2 is put within 0.2 m of the right side (the coupler's reflux)
    left = m.add_volume(1, 1e-4, 0.2)
    # Then all of it is placed, only in the last 20 cells, weighted towards the side,
    # booked as inflow through that side, and the velocity is kept
    assert left == 0.0
    assert abs(m.volume() - v0 - 1e-4) <= 1e-15
    assert abs(m.diagnostics_inflow(1) - in0 - 1e-4) <= 1e-15
    dh = m.h - 0.1
    assert np.all(dh[:80] == 0.0) and np.all(dh[80:] > 0.0) and dh[-1] > dh[80]
    assert np.allclose(m.u, 0.2, rtol=0, atol=1e-15)
    # and a removal larger than half the water there takes at most half of each cell,
    # returning the rest
    big = -0.5
    left = m.add_volume(1, big, 0.2)
    assert left < 0.0 and np.all(m.h >= 0.05 - 1e-12)
    assert abs((m.volume() - v0 - 1e-4) - (big - left)) <= 1e-12
