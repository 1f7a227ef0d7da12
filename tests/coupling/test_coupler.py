"""The Coupler on two far-field models: the exchange itself, independent of SPH.

A solitary wave crosses the interface between two shallow-water models; the
same wave in one undivided model is the reference. This checks the exchange
order, the invariant signs on both sides, the subcycling (the near model uses
a finer grid, so smaller steps) and the ledger across the interface.
"""
import numpy as np
import pytest

from cases.references import sgn_solitary
from coupling.coupler import Coupler
from waves1d import External, Open, ShallowWater1D

G = 9.81
H0, A = 1.0, 0.1


def initial(m):
    eta, u = sgn_solitary(m.x, A, H0, 30.0, g=G)
    m.set_state(H0 + eta, u)


def run(model, t_end):
    peak_far = 0.0
    while model.time < t_end - 1e-12:
        model.step(min(model.max_dt(), t_end - model.time))
    return model


@pytest.mark.parametrize("near_cells", [400, 1600])
def test_solitary_wave_crosses_the_interface(near_cells):
    # Given a far field on [0, 100] m (400 cells) and a near field on [100, 200] m,
    # coupled at x = 100 m, and the same wave in one undivided model on [0, 200] m
    far = ShallowWater1D(0, 100, 400, gravity=G, left=Open(), right=External())
    near = ShallowWater1D(100, 200, near_cells, gravity=G, left=External(), right=Open())
    initial(far)
    near.set_state(np.full(near_cells, H0))
    c = Coupler(far, near, far_side=1, near_side=0, gravity=G)
    whole = ShallowWater1D(0, 200, 800, gravity=G, left=Open(), right=Open())
    initial(whole)
    d0 = c.diagnostics()
    # When the wave has crossed the interface (t = 35 s: crest near x = 140 m)
    t_end = 35.0
    run(c, t_end)
    run(whole, t_end)
    # Then almost nothing is reflected back into the far field: the largest
    # surface elevation left in [0, 90] m is <= 3 % of the incident amplitude
    # (the acceptance figure of the coupled model; measured 0.07 % on the same grid,
    # 0.05 % with the 4x finer near grid; the ledger mismatch is 6e-5 of the throughput)
    in_far = far.x < 90.0
    reflected = float(np.max(np.abs(far.eta[in_far] - H0))) / A
    assert reflected <= 0.03, reflected
    # and the transmitted wave matches the undivided model's: same grids, crest
    # height within 2 %; a finer near grid damps the steepening wave less, so its
    # crest lies between the undivided coarse and fine runs' (each within 2 %)
    crest_near = float(np.max(near.eta - H0))
    crest_whole = float(np.max(whole.eta[whole.x > 100] - H0))
    if near_cells == 400:
        assert abs(crest_near / crest_whole - 1) <= 0.02, (crest_near, crest_whole)
    else:
        fine = ShallowWater1D(0, 200, 2 * near_cells, gravity=G, left=Open(), right=Open())
        initial(fine)
        run(fine, t_end)
        crest_fine = float(np.max(fine.eta[fine.x > 100] - H0))
        assert 0.98 * crest_whole <= crest_near <= 1.02 * crest_fine, \
            (crest_whole, crest_near, crest_fine)
    # and the near field was subcycled when its grid is finer
    if near_cells > 400:
        assert c.substeps >= 3 * c.steps
    # and the ledger closes: what left the far field through the interface entered
    # the near field, within 0.5 % of the interface throughput
    d1 = c.diagnostics()
    through = abs(d1["interface_into_near"] - d0["interface_into_near"])
    assert through > 0.5 * 0.1 * 2 * np.sqrt(4 * H0**3 / (3 * A)) * 0.5  # a good part of the wave mass
    mismatch = (d1["interface_mismatch"] - d0["interface_mismatch"])
    assert abs(mismatch) <= 0.005 * through, (mismatch, through)


def test_coupled_run_through_the_run_loop(tmp_path):
    # Given the coupled far-far pair driven by the one run loop (as a scene's model)
    from cases.runloop import resume_run, run_scene
    from cases.scene import validate
    import xarray as xr
    raw = {"duration": 20.0, "initial": {"level": H0},
           "farfield": {"x": [0.0, 200.0], "cells": 400, "left": {"type": "open"},
                        "right": {"type": "open"}},
           "output": {"every": 2.0, "gauges": [50.0, 150.0]}}
    scene = validate(raw, name="coupled_pair")

    def make():
        far = ShallowWater1D(0, 100, 400, gravity=G, left=Open(), right=External())
        near = ShallowWater1D(100, 200, 800, gravity=G, left=External(), right=Open())
        near.name = "nearfield"
        initial(far)
        near.set_state(np.full(800, H0))
        return Coupler(far, near, gravity=G)
    s = run_scene(scene, tmp_path / "a", progress=False, model=make())
    # Then both models' files are written, the gauges read each model in its region,
    # and the summary has a ledger per model and one across the interface
    assert s["status"] == "completed", s["reason"]
    assert (tmp_path / "a" / "farfield.nc").exists() and (tmp_path / "a" / "nearfield.nc").exists()
    with xr.open_dataset(tmp_path / "a" / "gauges.nc", decode_times=False) as g:
        assert float(g["eta"].sel(gauge=1).max()) > 0.5 * A  # the wave reached x = 150 m
    led = s["ledger"]
    assert set(led) >= {"coupled", "farfield", "nearfield"}
    assert abs(led["coupled"]["interface_mismatch"]) <= 0.005 * abs(
        led["coupled"]["interface_into_near"])
    assert s["steps"]["substeps"] >= 1.8 * s["steps"]["coupled"]  # the near grid is 2x finer
    assert s["wall_seconds"]["farfield"] > 0 and s["wall_seconds"]["nearfield"] > 0
    # and an interrupted coupled run resumes to the same state
    cut = run_scene(scene, tmp_path / "b", progress=False, model=make(), _stop_after=40)
    assert cut["status"] == "interrupted"
    from cases import runloop
    done = runloop.run_scene(scene, tmp_path / "b", progress=False, model=make(), resume=True)
    with xr.open_dataset(tmp_path / "a" / "nearfield.nc", decode_times=False) as a, \
            xr.open_dataset(tmp_path / "b" / "nearfield.nc", decode_times=False) as b:
        np.testing.assert_array_equal(a["h"].values, b["h"].values)


class LeakyNear(ShallowWater1D):
    """A near field that, like the SPH buffer's bounded account, writes off booked water:
    after each step it takes ``leak`` (m^2) out of its boundary cell without booking it,
    and reports the total through ``account_clipped`` (the SPH model's accessor)."""

    leak = 2e-4

    def step(self, dt):
        super().step(dt)
        self.q[0, 2] -= self.leak / self.dx  # first interior cell (2 ghosts)
        self.lost = getattr(self, "lost", 0.0) + self.leak

    def account_clipped(self, side):
        return getattr(self, "lost", 0.0)

    def diagnostics(self):
        d = super().diagnostics()
        d["buffer_account_clipped_left"] = getattr(self, "lost", 0.0)
        return d


@pytest.mark.parametrize("reflux", [True, False])
def test_reflux_returns_the_near_write_off_to_the_far_field(reflux):
    # Given the far-far coupling above with a near field that writes off 2e-4 m^2 per step
    far = ShallowWater1D(0, 100, 400, gravity=G, left=Open(), right=External())
    near = LeakyNear(100, 200, 400, gravity=G, left=External(), right=Open())
    initial(far)
    near.set_state(np.full(400, H0))
    c = Coupler(far, near, far_side=1, near_side=0, gravity=G, reflux=reflux)
    d0 = c.diagnostics()
    run(c, 20.0)
    d = c.diagnostics()
    defect = (d["volume"] - d0["volume"]) - (d["inflow_left"] - d0["inflow_left"]) \
        - (d["inflow_right"] - d0["inflow_right"])
    lost = near.lost
    # Then with reflux the far field received exactly what the near field wrote off, booked
    # as inflow through its interface side (its own ledger exact to round-off), and the
    # coupled inventory changes only by the outer flux and the exchange lag
    far_defect = far.volume() - d0["volume_far"] - (far.diagnostics_inflow(0) + far.diagnostics_inflow(1))
    assert abs(far_defect) <= 1e-10
    # (the defect is the interface mismatch either way: what the two models booked)
    assert abs(defect - d["interface_mismatch"]) <= 1e-10, (defect, d["interface_mismatch"])
    if reflux:
        # (placed, or still owed: it is released over reflux_time)
        assert abs(d["interface_refluxed"] + d["interface_reflux_owed"] - lost) <= 1e-12
        assert d["interface_reflux_owed"] < 0.1 * lost
        # what is left is the exchange lag, a few % of the write-off here (0.127 m^2)
        assert abs(defect) <= 0.05 * lost, (defect, lost)
    else:
        # without it the write-off is the defect
        assert defect <= -0.95 * lost, (defect, lost)


@pytest.mark.parametrize("side", [0, 1])
def test_interface_kinematics_are_exact_on_quadratic_fields(side):
    # Given a far field whose cells hold a quadratic velocity and surface over a sloping bed
    m = ShallowWater1D(0.0, 2.0, 200, bed=lambda x: -1.0 + 0.05 * x, left=External(), right=External())
    x = m.x
    eta = 0.02 + 0.01 * x - 0.03 * x ** 2
    u = 0.1 - 0.2 * x + 0.4 * x ** 2
    m.set_state(eta - m.bed, u)
    # When the interface kinematics are read at the side
    ux, uxx, etaxx = m.interface_kinematics(side)
    # Then the least-squares quadratic returns the fields' own derivatives at the face
    xf = 0.0 if side == 0 else 2.0
    assert ux == pytest.approx(-0.2 + 0.8 * xf, abs=1e-9)
    assert uxx == pytest.approx(0.8, abs=1e-8)
    assert etaxx == pytest.approx(-0.06, abs=1e-8)


def _slope_pair(datum):
    """Still water on a 1:34.25 slope, two shallow-water models coupled at x = 7 m (dx = 2 cm each)."""
    from waves1d import Wall
    bed = lambda x: -0.36 + x / 34.25  # noqa: E731
    far = ShallowWater1D(0.0, 7.0, 350, bed=bed, gravity=G, left=Wall(), right=External())
    near = ShallowWater1D(7.0, 12.0, 250, bed=bed, gravity=G, left=External(), right=Wall())
    for m in (far, near):
        m.set_state(np.maximum(-bed(m.x), 0.0), 0.0)
    return far, near, Coupler(far, near, gravity=G, datum=datum)


def test_rest_datum_keeps_still_water_on_a_slope_still():
    # Given still water 0.156 m deep at the interface of two models on a 1:34.25 slope: each
    # reads its depth in its boundary cell, half a cell either side of the interface, so the
    # two readings of the same still level differ by dx / 34.25 = 0.58 mm
    moved = {}
    for datum in ("reading", "rest"):
        far, near, c = _slope_pair(datum)
        # When they run 5 s coupled
        while c.time < 5.0 - 1e-12:
            c.step(min(c.max_dt(), 5.0 - c.time))
        moved[datum] = max(np.max(np.abs(far.eta)), np.max(np.abs(near.eta[near.h > 1e-6])))
        if datum == "rest":
            # the offset is the difference of the two readings at rest
            assert c.depth_offset == pytest.approx(-1.0 / 34.25 * 0.02, rel=1e-9)
    # Then exchanged as read, the difference is taken for a level step and the water moves
    # (measured 0.47 mm within 5 s), while referred to their
    # difference at rest the water stays still to round-off (measured 2e-16 m)
    assert moved["reading"] > 1e-4, moved
    assert moved["rest"] < 1e-12, moved


def test_datum_is_checked():
    # Given a datum that is not one of the two, the coupler and the scene loader say what is allowed
    far, near, _ = _slope_pair("reading")
    with pytest.raises(ValueError, match="datum = 'level': allowed 'reading', 'rest'"):
        Coupler(far, near, gravity=G, datum="level")
    from cases.nearfield import validate_nearfield
    from cases.scene import SceneError
    base = {"x": [7.0, 14.5], "dx": 0.01, "right": {"type": "wall"}}
    assert validate_nearfield({**base, "left": {"type": "farfield"}})["left"]["datum"] == "reading"
    assert validate_nearfield({**base, "left": {"type": "farfield", "datum": "rest"}})["left"][
        "datum"] == "rest"
    with pytest.raises(SceneError, match=r"nearfield\.left\.datum = 'still': allowed 'reading'"):
        validate_nearfield({**base, "left": {"type": "farfield", "datum": "still"}})
    # the coupled side's surface offset likewise ("auto" by default, "hold", "follow")
    assert validate_nearfield({**base, "left": {"type": "farfield"}})["left"]["surface_offset"] == "auto"
    assert validate_nearfield({**base, "left": {"type": "farfield", "surface_offset": "follow"}})[
        "left"]["surface_offset"] == "follow"
    # a value that is not a string is refused the same way (a list raised a TypeError before)
    for key in ("profile", "datum", "measure", "surface_offset"):
        with pytest.raises(SceneError, match=rf"nearfield\.left\.{key} = \[\]: allowed '"):
            validate_nearfield({**base, "left": {"type": "farfield", key: []}})
    with pytest.raises(SceneError, match=r"nearfield\.left\.surface_offset = 'fixed': allowed 'auto'"):
        validate_nearfield({**base, "left": {"type": "farfield", "surface_offset": "fixed"}})


def test_the_datum_is_kept_in_checkpoints():
    # Given a coupled pair whose datum differs from what a fresh build would take (as after a
    # settle, which a resumed run does not repeat), stepped a little
    far, near, c = _slope_pair("rest")
    c.depth_offset = -6.0e-4
    for _ in range(3):
        c.step(c.max_dt())
    state = c.state_dict()
    # When a fresh pair loads its checkpoint
    _, _, other = _slope_pair("rest")
    assert other.depth_offset != c.depth_offset
    other.load_state(state)
    # Then it exchanges with the saved datum, and a checkpoint from before the datum loads as
    # "reading" (no offset)
    assert other.depth_offset == c.depth_offset
    _, _, old = _slope_pair("rest")
    old.load_state(dict(state, coupler=state["coupler"][:13]))
    assert old.depth_offset == 0.0


def test_interface_fit_is_the_least_squares_quadratic_in_plain_arithmetic():
    # Given noisy cell values over the 15 cells next to a coupled face (the flagship's fit)
    from waves1d.model import quadratic_fit
    rng = np.random.default_rng(7)
    x = (np.arange(15) + 0.5) * 0.005
    y = 0.3 - 2.0 * x + 7.0 * x ** 2 + 1e-3 * rng.standard_normal(x.size)
    # When fitted with the project's fit and with numpy's (LAPACK) least squares
    c = quadratic_fit(x, y)
    ref = np.polynomial.polynomial.polyfit(x, y, 2)
    # Then they agree to the conditioning of the problem (relative 1e-9: the Vandermonde
    # system's condition number here is about 1e5, times round-off 1e-16, with margin)
    assert np.allclose(c, ref, rtol=1e-9, atol=1e-12), (c, ref)
    # and the fit is computed without BLAS: the same bits on every processor, so the same
    # call gives the same bits again, and a permutation of the points gives the same fit to
    # round-off (math.fsum is exact-then-rounded, independent of order)
    p = rng.permutation(x.size)
    assert quadratic_fit(x[p], y[p]) == c
    with pytest.raises(ValueError, match="at least 3"):
        quadratic_fit(x[:2], y[:2])
