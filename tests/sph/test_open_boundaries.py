"""Open boundaries of the near field (issue 5): the boundary state, the buffer, the ledger (fast).

Coarse channels (dx = 4-5 cm, a few hundred particles, a second or two of
flow) so the file runs in well under a minute once compiled; the acceptance
runs are in ``test_open_validation_slow.py`` and
``benchmarks/sph_open_validation.py``.
"""
import math

import numpy as np
import pytest

from cases.nearfield import build_nearfield
from cases.scene import load_scene
from sph import (DensityDiffusionFourtakas, KernelGradientCorrection, OpenBoundary,
                 ViscosityArtificial, WCSPH2D)
from sph import kernels as K
from sph import openbc as OB
from sph.model import lattice_volume_scale

G = 9.81


def channel(left, right, depth=0.2, u=0.5, dx=0.04, length=1.2):
    return WCSPH2D(0.0, length, dx, bed=0.0, surface=depth, velocity=u,
                   viscosity=ViscosityArtificial(0.1), density_diffusion=DensityDiffusionFourtakas(0.1),
                   kernel_gradient_correction=KernelGradientCorrection(), wall_viscosity=False,
                   left=left, right=right)


def run_to(m, t_end):
    while m.time < t_end - 1e-12:
        m.step(min(m.max_dt(), t_end - m.time))
        m.check()


# ---------------------------------------------------------------- boundary state (layer 1)
@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_subcritical_inflow_follows_the_talks_table(side):
    # Given a discharge side with inflow q and an inside state (h_i, u_i);
    # Then u_b = q / h_b and the outgoing invariant is kept: u_n + 2 sqrt(g h) equal inside and at the boundary
    h_i, u_i = 0.5, -side * 0.4
    q = -side * 0.25
    hb, ub, reg = OB.boundary_state(OB.DISCHARGE, OB.RIEMANN, side, h_i, u_i, 0.0,
                                    np.array([q, math.nan, 0, 0, 0, 0, 0, 0.0]), 0.0, G)
    assert reg == OB.SUBCRITICAL_INFLOW
    assert hb * ub == pytest.approx(q, rel=1e-12)
    w_i, _ = OB.invariants(h_i, side * u_i, G)
    w_b, _ = OB.invariants(hb, side * ub, G)
    assert w_b == pytest.approx(w_i, rel=1e-12)
    # the table's formula: h = (sqrt(h_i) + (u_i - u)/(2 sqrt g))^2 written for the outward frame
    assert hb == pytest.approx((math.sqrt(h_i) + side * (u_i - ub) / (2 * math.sqrt(G))) ** 2, rel=1e-12)


@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_subcritical_outflow_level_and_supercritical_regimes(side):
    # Given a level side with outflow: depth imposed, u from the outgoing invariant
    hb, ub, reg = OB.boundary_state(OB.LEVEL, OB.RIEMANN, side, 0.55, side * 0.5, 0.0,
                                    np.array([0.5, 0, 0, 0, 0, 0, 0, 0.0]), 0.0, G)
    assert reg == OB.SUBCRITICAL_OUTFLOW and hb == 0.5
    assert side * ub == pytest.approx(0.5 + 2 * math.sqrt(G) * (math.sqrt(0.55) - math.sqrt(0.5)))
    # supercritical outflow takes both from inside; supercritical inflow imposes both (discharge + level)
    assert OB.boundary_state(OB.LEVEL, OB.RIEMANN, side, 0.1, side * 2.0, 0.0, np.zeros(8), 0.0, G) \
        == (0.1, side * 2.0, OB.SUPERCRITICAL_OUTFLOW)
    hb, ub, reg = OB.boundary_state(OB.DISCHARGE, OB.RIEMANN, side, 0.1, -side * 2.0, 0.0,
                                    np.array([-side * 0.3, 0.1, 0, 0, 0, 0, 0, 0.0]), 0.0, G)
    assert reg == OB.SUPERCRITICAL_INFLOW and hb == pytest.approx(0.1) and ub == pytest.approx(-side * 3.0)


def test_open_side_at_rest_keeps_the_still_state_and_imposed_method_differs():
    # Given an open side whose inside equals the still state; Then the boundary state is that state
    p = np.array([0.3, 0.0, 0, 0, 0, 0, 0, 0.0])
    hb, ub, _ = OB.boundary_state(OB.OPEN, OB.RIEMANN, 1.0, 0.3, 0.0, 0.0, p, 0.0, G)
    assert hb == pytest.approx(0.3) and ub == pytest.approx(0.0, abs=1e-14)
    # and a raised inside level (a wave leaving) gives outflow velocity, where the imposed
    # method keeps the still depth and extrapolates the velocity
    hb, ub, _ = OB.boundary_state(OB.OPEN, OB.RIEMANN, 1.0, 0.33, 0.1, 0.0, p, 0.0, G)
    assert 0.3 < hb < 0.33 and ub > 0.1
    assert OB.boundary_state(OB.OPEN, OB.IMPOSED, 1.0, 0.33, 0.1, 0.0, p, 0.0, G)[:2] == (0.3, 0.1)


# ---------------------------------------------------------------- buffer and ledger (layer 2)
def test_uniform_channel_creates_and_deletes_and_the_ledger_closes_exactly():
    # Given a coarse uniform stream (h = 0.2 m, u = 0.5 m/s) between a discharge inlet and a level outlet
    m = channel(OpenBoundary("discharge", q=0.1), OpenBoundary("level", level=0.2))
    d0 = m.diagnostics()
    P = m.particles
    c0, e0 = P.created, P.deleted
    n0 = d0["particles_fluid"] + d0["particles_buffer"]
    # When it runs 1.5 s (more than a buffer width of flow: particles cross both sides)
    run_to(m, 1.5)
    d = m.diagnostics()
    # Then particles were created and deleted, created - deleted is the change in count exactly,
    # and the volume ledger (particles counted) closes to round-off
    assert P.created > c0 and P.deleted > e0
    assert (P.created - c0) - (P.deleted - e0) == d["particles_fluid"] + d["particles_buffer"] - n0
    assert d["particles_in_left"] > 0 and d["particles_out_right"] > 0
    assert d["volume"] - d0["volume"] - d["inflow_left"] - d["inflow_right"] == pytest.approx(0, abs=1e-12)
    # the inflow by particle count follows the boundary-state flux within two particle columns
    col = 0.2 * m.dx
    assert abs(d["inflow_left"] - d["boundary_flux_left"]) < 2 * col
    # freed slots are reused: numbers stay within the capacity and unique
    ids = P.pid[:P.n_used][P.kind[:P.n_used] != K.FREE]
    assert np.unique(ids).size == ids.size
    # the regimes are reported
    assert m.regimes() == {"left": {"subcritical inflow": m.steps}, "right": {"subcritical outflow": m.steps}}
    # buffer particles carry u_b and the hydrostatic pressure of the boundary depth, offset by
    # the few mm the fluid's own kernel surface sits above its pressure surface (model._set_buffers)
    S = P.S
    n = P.n_used
    buf = np.flatnonzero((P.kind[:n] == K.BUFFER) & (S[K.X, :n] < 0))
    assert np.allclose(S[K.U, buf], m._ub[0])
    assert np.all(np.isfinite(m._dsurf)) and np.all(np.abs(m._dsurf) < 0.3 * m.dx)
    p = np.maximum(m.rho0 * G * (m._hb[0] - m._dsurf[0] - S[K.Z, buf]), 0)
    assert np.allclose(S[K.P, buf], p, rtol=1e-9, atol=1e-6)
    # and the stream stays close to uniform
    c = m.columns(np.array([0.3, 0.6, 0.9]))
    assert np.all(np.abs(c.depth - 0.2) < 0.02) and np.all(np.abs(c.u - 0.5) < 0.1)


def test_boundary_measurement_follows_the_column_rule_and_reads_the_surface_offset():
    # Given a coarse open channel after a few tenths of a second of flow
    m = channel(OpenBoundary("discharge", q=0.1), OpenBoundary("level", level=0.2))
    run_to(m, 0.3)
    P = m.particles
    c = m.columns(m._ob_xm)
    # When the numba measurement reads both measuring lines unrelaxed (weight 1), on the full
    # line and on the line capped at twice the depth plus two kernel supports
    for cap in (np.full(2, 10.0), 2.0 * np.maximum(m._hi, m._hb) + 4.0 * m.h):
        hi, ui, ds = np.zeros(2), np.zeros(2), np.full(2, np.nan)
        K.open_measure(m._open_flags, m._ob_xm, m._ob_zbm, cap, m.z_ceiling, m.column_dz, P.S, P.kind,
                       m._cell_start, *m._grid(), m.h, m.mass, m.rho0, m.g, m.x_start, m.x_end,
                       np.ones(2), hi, ui, ds, True, np.zeros(2, dtype=np.bool_), np.ones(2), np.zeros(2))
        # Then it is exactly the rule of columns (rho > 0.5 rho0, velocity averaged over the water)
        assert np.array_equal(hi, c.depth) and np.array_equal(ui, c.u)
        # and the kernel-sum surface sits above the fluid's hydrostatic pressure surface by an
        # offset the buffers' pressure takes off: unrelaxed and in the start-up transient it is
        # noisy (here 4 and 15 mm), under half a dx; relaxed, a few mm (the channel test)
        assert np.all(np.isfinite(ds)) and np.all(np.abs(ds) < 0.5 * m.dx)


def test_checkpoint_of_an_open_channel_resumes_bit_for_bit():
    # Given two identical channels, one saved after 100 steps and loaded into a fresh model
    a = channel(OpenBoundary("discharge", q=0.1), OpenBoundary("open"))
    for _ in range(100):
        a.step(a.max_dt())
    state = {k: np.array(v, copy=True) for k, v in a.state_dict().items()}
    b = channel(OpenBoundary("discharge", q=0.1), OpenBoundary("open"))
    b.load_state(state)
    for m in (a, b):
        for _ in range(60):
            m.step(2e-4)
    n = a.particles.n_used
    assert b.particles.n_used == n
    assert np.array_equal(a.particles.S[:8, :n], b.particles.S[:8, :n])
    assert a.diagnostics() == b.diagnostics()


def test_open_scenes_validate_build_and_report_regimes(tmp_path):
    # Given each shipped open-boundary scene at dx = 5 cm, built; Then buffers exist on the open sides
    for name in ("sph_uniform_channel", "sph_bump_subcritical", "sph_bump_shock", "sph_pulse_open",
                 "sph_pulse_level", "sph_pulse_discharge"):
        sc = load_scene(name, [("nearfield.dx", 0.05), ("duration", 0.02)])
        m = build_nearfield(sc)
        assert m.diagnostics()["particles_buffer"] > 0, name
    # and one runs through the run loop with regime(time) in nearfield.nc and counts in the summary
    import netCDF4
    from cases.runloop import run_scene
    sc = load_scene("sph_pulse_open", [("nearfield.dx", 0.05), ("duration", 0.1), ("output.every", 0.05)])
    s = run_scene(sc, tmp_path, progress=False, model=build_nearfield(sc))
    assert s["status"] == "completed", s["reason"]
    assert s["ledger"]["nearfield"]["defect"] == pytest.approx(0.0, abs=1e-12)
    assert set(s["boundary_regimes"]["nearfield"]) == {"left", "right"}
    with netCDF4.Dataset(tmp_path / "nearfield.nc") as nc:
        assert nc["regime_right"].dimensions == ("time",) and nc["h_b_left"].units == "m"


def test_volume_measurement_reads_the_particles_water_and_its_mean_velocity():
    # Given a still lattice 0.2 m deep (dx = 4 cm: 5 rows) carrying u = 0.5 m/s and a
    # coupled (external) side that measures by the particles' volume
    m = channel(OpenBoundary("external", measure="volume"), OpenBoundary("open"))
    P = m.particles
    assert m._by_volume.tolist() == [True, False]
    # When the volume line is read in the middle of the channel, from the bed up
    xc = 0.5 * (m.x_start + m.x_end) + 0.013
    scale = lattice_volume_scale(xc, m.x_start, m.dx, m.h)
    hv, uv = K.volume_line(xc, -2.0 * m.h, 1.0, P.S, P.kind, m._cell_start, *m._grid()[:5], m.h,
                           m.mass, m.rho0, scale)
    # Then the depth is the water the particles carry, dx^2 per particle: the lattice's 5
    # rows, 5 dx = 0.2 m, to round-off (the weak compression not counted)
    assert hv == pytest.approx(0.2, rel=1e-12)
    # and the depth-mean velocity is the lattice's
    assert uv == pytest.approx(0.5, rel=1e-12)
