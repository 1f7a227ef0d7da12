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
from sph.buffers import lattice_volume_scale

G = 9.81


def channel(left, right, depth=0.2, u=0.5, dx=0.04, length=1.2):
    return WCSPH2D(0.0, length, dx, bed=0.0, surface=depth, velocity=u,
                   viscosity=ViscosityArtificial(0.1), density_diffusion=DensityDiffusionFourtakas(0.1),
                   kernel_gradient_correction=KernelGradientCorrection(), wall_viscosity=False,
                   left=left, right=right)


def _params(*lead):
    """A side's parameter vector (the far field's layout, ``OB.N_PARAMS``) starting with ``lead``."""
    p = np.zeros(OB.N_PARAMS)
    p[:len(lead)] = lead
    return p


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
                                    _params(q, math.nan), 0.0, G)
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
                                    _params(0.5), 0.0, G)
    assert reg == OB.SUBCRITICAL_OUTFLOW and hb == 0.5
    assert side * ub == pytest.approx(0.5 + 2 * math.sqrt(G) * (math.sqrt(0.55) - math.sqrt(0.5)))
    # supercritical outflow takes both from inside; supercritical inflow imposes both (discharge + level)
    assert OB.boundary_state(OB.LEVEL, OB.RIEMANN, side, 0.1, side * 2.0, 0.0, _params(), 0.0, G) \
        == (0.1, side * 2.0, OB.SUPERCRITICAL_OUTFLOW)
    hb, ub, reg = OB.boundary_state(OB.DISCHARGE, OB.RIEMANN, side, 0.1, -side * 2.0, 0.0,
                                    _params(-side * 0.3, 0.1), 0.0, G)
    assert reg == OB.SUPERCRITICAL_INFLOW and hb == pytest.approx(0.1) and ub == pytest.approx(-side * 3.0)


def test_open_side_at_rest_keeps_the_still_state_and_imposed_method_differs():
    # Given an open side whose inside equals the still state; Then the boundary state is that state
    p = _params(0.3, 0.0)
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
    # the few mm the fluid's own kernel surface sits above its pressure surface (buffers.OpenSides.set_buffers)
    S = P.S
    n = P.n_used
    buf = np.flatnonzero((P.kind[:n] == K.BUFFER) & (S[K.X, :n] < 0))
    assert np.allclose(S[K.U, buf], m.sides.ub[0])
    assert np.all(np.isfinite(m.sides.dsurf)) and np.all(np.abs(m.sides.dsurf) < 0.3 * m.dx)
    p = np.maximum(m.rho0 * G * (m.sides.hb[0] - m.sides.dsurf[0] - S[K.Z, buf]), 0)
    assert np.allclose(S[K.P, buf], p, rtol=1e-9, atol=1e-6)
    # and the stream stays close to uniform
    c = m.columns(np.array([0.3, 0.6, 0.9]))
    assert np.all(np.abs(c.depth - 0.2) < 0.02) and np.all(np.abs(c.u - 0.5) < 0.1)


def test_boundary_measurement_follows_the_column_rule_and_reads_the_surface_offset():
    # Given a coarse open channel after a few tenths of a second of flow
    m = channel(OpenBoundary("discharge", q=0.1), OpenBoundary("level", level=0.2))
    run_to(m, 0.3)
    P = m.particles
    c = m.columns(m.sides.xm)
    # When the numba measurement reads both measuring lines unrelaxed (weight 1), on the full
    # line and on the line capped at twice the depth plus two kernel supports
    for cap in (np.full(2, 10.0), 2.0 * np.maximum(m.sides.hi, m.sides.hb) + 4.0 * m.h):
        hi, ui, ds = np.zeros(2), np.zeros(2), np.full(2, np.nan)
        K.open_measure(m.sides.flags, (m.sides.xm, m.sides.zbm, cap), m.z_ceiling, m.column_dz, P.S, P.kind,
                       m.grid.cells(), (m.h, m.mass, m.rho0, m.g), (m.x_start, m.x_end), np.ones(2),
                       (hi, ui, ds), True, (np.zeros(2, dtype=np.bool_), np.ones(2), np.zeros(2)))
        # Then it is exactly the rule of columns (rho > 0.5 rho0, velocity averaged over the water)
        assert np.array_equal(hi, c.depth) and np.array_equal(ui, c.u)
        # and the kernel-sum surface sits above the fluid's hydrostatic pressure surface by an
        # offset the buffers' pressure takes off: unrelaxed and in the start-up transient it is
        # noisy (here 4 and 15 mm), under half a dx; relaxed, a few mm (the channel test)
        assert np.all(np.isfinite(ds)) and np.all(np.abs(ds) < 0.5 * m.dx)


def test_a_held_surface_offset_follows_through_the_settle_and_then_stays():
    # Given two channels, alike but for the left side's surface offset ("follow" / "hold"),
    # water leaving through the left side (the right one discharging -0.05 m^2/s into it)
    ms = {}
    for mode in ("follow", "hold"):
        m = channel(OpenBoundary("open", surface_offset=mode), OpenBoundary("discharge", q=-0.05), u=0.0)
        # When each settles 0.2 s
        m.settle(0.2)
        ms[mode] = (m, m.sides.dsurf.copy())
    # Then through the settle the held offset followed the measurement as the other did, bit
    # for bit (the first measurement, taken whole, is not what it ends at)
    assert np.array_equal(ms["follow"][1], ms["hold"][1], equal_nan=True)
    assert np.isfinite(ms["hold"][1][0])
    # When both then run 0.6 s of flow
    for m, _ in ms.values():
        run_to(m, 0.6)
    # Then the held offset is the settled one exactly and the buffer's pressure uses it, while
    # the followed one moved with the flow
    m, d_settled = ms["hold"]
    assert m.sides.dsurf[0] == d_settled[0]
    assert ms["follow"][0].sides.dsurf[0] != ms["follow"][1][0]
    P = m.particles
    n = P.n_used
    buf = np.flatnonzero((P.kind[:n] == K.BUFFER) & (P.S[K.X, :n] < 0))
    p = np.maximum(m.rho0 * G * (m.sides.hb[0] - d_settled[0] - P.S[K.Z, buf]), 0)
    assert np.allclose(P.S[K.P, buf], p, rtol=1e-9, atol=1e-6)
    # and a value that is neither is refused, naming what is allowed
    with pytest.raises(ValueError, match="surface_offset = 'fixed': allowed 'follow', 'hold'"):
        OpenBoundary("open", surface_offset="fixed")


def _step_on_beside(a, state, steps):
    """A fresh channel loaded from ``state``; both it and ``a`` step on ``steps`` steps of 2e-4 s and
    must then hold the same particles (the first 8 rows) and diagnostics, bit for bit. Returns it."""
    b = channel(OpenBoundary("discharge", q=0.1), OpenBoundary("open"))
    b.load_state(state)
    for m in (a, b):
        for _ in range(steps):
            m.step(2e-4)
    n = a.particles.n_used
    assert b.particles.n_used == n
    assert np.array_equal(a.particles.S[:8, :n], b.particles.S[:8, :n])
    assert a.diagnostics() == b.diagnostics()
    return b


def test_checkpoint_of_an_open_channel_resumes_bit_for_bit():
    # Given two identical channels, one saved after 100 steps and loaded into a fresh model
    a = channel(OpenBoundary("discharge", q=0.1), OpenBoundary("open"))
    for _ in range(100):
        a.step(a.max_dt())
    state = {k: np.array(v, copy=True) for k, v in a.state_dict().items()}
    # When both step on, Then they stay the same model, bit for bit
    _step_on_beside(a, state, 60)


def test_a_checkpoint_of_the_older_unnamed_layout_still_loads():
    # Given the state of a stepped open channel, written in the layout checkpoints had before
    # their fields were named: counters and scalars as two arrays, the open sides' as two more
    a = channel(OpenBoundary("discharge", q=0.1), OpenBoundary("open"))
    for _ in range(50):
        a.step(a.max_dt())
    st = {k: np.array(v, copy=True) for k, v in a.state_dict().items()}
    old = {k: st[k] for k in ("S", "kind", "pid", "free_ids")}
    old["counts"] = np.array([st["n_used"], st["created"], st["deleted"], st["steps"], st["since_euler"],
                              st["dirty"]])
    old["scalars"] = np.array([st["time"], st["dt_prev"], st["vmax"], st["amax"], st["speed_max"]])
    old["open"] = np.concatenate([st[f"open.{k}"] for k in ("hb", "ub", "hi", "ui", "flux", "acc", "dsurf",
                                                             "acc_clip", "vcorr")])
    old["open_counts"] = np.concatenate([st["open.regime"], st["open.regime_counts"].ravel(),
                                         st["open.n_in"], st["open.n_out"]])
    # When it is loaded into a fresh model and both step on
    b = _step_on_beside(a, old, 40)
    # Then they stay the same model, bit for bit
    assert b.time == a.time and b.steps == a.steps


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
    assert m.sides.by_volume.tolist() == [True, False]
    # When the volume line is read in the middle of the channel, from the bed up
    xc = 0.5 * (m.x_start + m.x_end) + 0.013
    scale = lattice_volume_scale(xc, m.x_start, m.dx, m.h)
    hv, uv = K.volume_line(xc, -2.0 * m.h, 1.0, P.S, P.kind, *m.grid.cells()[:6], m.h,
                           m.mass, m.rho0, scale)
    # Then the depth is the water the particles carry, dx^2 per particle: the lattice's 5
    # rows, 5 dx = 0.2 m, to round-off (the weak compression not counted)
    assert hv == pytest.approx(0.2, rel=1e-12)
    # and the depth-mean velocity is the lattice's
    assert uv == pytest.approx(0.5, rel=1e-12)


# ---------------------------------------------------------------- the dispersive buffer profile
def _serre_solitary_kinematics(ratio, h0=0.15, n=40001):
    """(depth, u_x, u_xx, Gamma) along a Serre solitary wave a/h0 = ratio (Rayleigh 1876's form).

    eta = a sech^2(k x), k = sqrt(3 a / (4 h0^2 (h0 + a))), u = c eta / (h0 + eta),
    c = sqrt(g (h0 + a)); Gamma = 2 u_x^2 + g eta_xx, the coupler's shallow-water form.
    Derivatives by central differences on a grid 1/2000 of the wave's length.
    """
    a = ratio * h0
    k = math.sqrt(3.0 * a / (4.0 * h0 * h0 * (h0 + a)))
    c = math.sqrt(G * (h0 + a))
    x = np.linspace(-6.0 / k, 6.0 / k, n)
    dx = x[1] - x[0]
    eta = a / np.cosh(k * x) ** 2
    u = c * eta / (h0 + eta)
    u_x = np.gradient(u, dx)
    return h0 + eta, u_x, np.gradient(u_x, dx), 2.0 * u_x ** 2 + G * np.gradient(np.gradient(eta, dx), dx)


@pytest.mark.parametrize("ratio", [0.1, 0.2, 0.3, 0.4])
def test_the_profile_bound_leaves_a_solitary_wave_short_of_breaking_alone(ratio):
    # the bounds (0.3 c, 0.15 c, g / 2) sit above what a Serre solitary wave carries up to
    # a/h = 0.4 (0.12 c, 0.086 c, 0.24 g): they only act on what such a profile cannot describe
    depth, u_x, u_xx, gam = _serre_solitary_kinematics(ratio)
    for j in range(0, depth.size, 97):
        got = K.bounded_profile(u_x[j], u_xx[j], gam[j], depth[j], G)
        assert got == (u_x[j], u_xx[j], gam[j])


def test_the_profile_bound_clips_a_bore_front_to_its_limits():
    h = 0.16
    c = math.sqrt(G * h)
    # a 35 mm jump over two 1 cm cells: derivatives a hundred times a solitary wave's
    for sgn in (1.0, -1.0):
        u_x, u_xx, gam = K.bounded_profile(sgn * 20.0, sgn * 2000.0, -sgn * 400.0, h, G)
        assert u_x == pytest.approx(sgn * 0.3 * c / h)
        assert u_xx == pytest.approx(sgn * 2.0 * 0.15 * c / h ** 2)
        assert gam == pytest.approx(-sgn * 0.5 * G / h)
    assert K.bounded_profile(1.0, 1.0, 1.0, 0.0, G) == (0.0, 0.0, 0.0)


def test_buffer_columns_carry_the_profile_and_move_with_the_depth_mean():
    # one buffer column at the left side, depth h_b, bed at z = 0: the profile of
    # kernels.open_set_buffers against its formulas (Serre 1953; Green & Naghdi 1976)
    dx, h_b, u_b, rho0, b_eos = 0.01, 0.15, 0.2, 1000.0, 1000.0 * 20.0 ** 2 / K.GAMMA
    nz = 15
    S = np.zeros((K.NV_STATE, nz))
    S[K.X] = -0.005
    S[K.Z] = (np.arange(nz) + 0.5) * dx
    kind = np.full(nz, K.BUFFER, dtype=np.int8)  # the dtype of Particles.kind
    prof = np.array([[-0.5, 3.0, -6.0], [0.0, 0.0, 0.0]])
    K.open_set_buffers(S, kind, nz,
                       np.array([True, False]), 1.0, np.array([h_b, 0.0]), np.array([u_b, 0.0]),
                       rho0, G, b_eos, np.array([0.0, 0.0]), np.array([h_b, 0.0]), prof)
    zeta = S[K.Z]
    u_x, u_xx, gam = K.bounded_profile(*prof[0], h_b, G)
    assert (u_x, u_xx, gam) == tuple(prof[0])  # inside the bounds: used as given
    np.testing.assert_allclose(S[K.U], u_b + (h_b ** 2 / 6 - zeta ** 2 / 2) * u_xx, rtol=0, atol=1e-15)
    # depth mean u_b: the midpoint sum of zeta^2 misses h^3/3 by h dx^2/12
    assert np.mean(S[K.U]) == pytest.approx(u_b + dx ** 2 / 24 * u_xx, abs=1e-12)
    np.testing.assert_allclose(S[K.W], -zeta * u_x, rtol=0, atol=1e-15)
    p = rho0 * G * (h_b - zeta) + rho0 * (h_b ** 2 - zeta ** 2) / 2 * gam
    np.testing.assert_allclose(S[K.P], p, rtol=1e-12)
    np.testing.assert_allclose(S[K.RHO], rho0 * (p / b_eos + 1.0) ** (1.0 / K.GAMMA), rtol=1e-12)
    # advected by the depth mean: the column stays vertical (open_convert's bins)
    np.testing.assert_array_equal(S[K.U1], u_b)


def _buffer_update(columns, h_b, dx, room, u_b=None):
    """``kernels.open_convert`` on a left side (boundary x = 0, 3 bins outside) holding
    ``columns`` [(d, n)]: n particles from the bed (z = 0) up at distance d outside."""
    xs, zs = [], []
    for d, n in columns:
        xs += [-d] * n
        zs += [(j + 0.5) * dx for j in range(n)]
    n = len(xs)
    S = np.zeros((K.NV_STATE, n))
    S[K.X], S[K.Z] = xs, zs
    kind = np.full(n, K.BUFFER, dtype=np.int8)
    pid = np.arange(n, dtype=np.int64)
    free_ids = np.zeros(n + 8, dtype=np.int64)
    acc = np.zeros(2)
    add_x, add_z, add_side = np.zeros(8), np.zeros(8), np.zeros(8, dtype=np.int64)
    n_free, n_rm, n_add = K.open_convert(
        S, kind, pid, n, (free_ids, 0),
        (np.array([True, False]), np.array([0.0, 1.0]), 0.5, 3 * dx, dx, 3, np.zeros(2), np.array([h_b, 0.0])),
        (acc, np.zeros(2)), (np.zeros(2, dtype=np.int64), np.zeros(2, dtype=np.int64)),
        (add_x, add_z, add_side), (1.5, 0.5), room, None if u_b is None else np.array([u_b, 0.0]))
    return n_rm, [(add_x[j], add_z[j]) for j in range(n_add)], acc[0]


def test_the_buffer_creates_a_particle_only_where_there_is_room():
    # Given a buffer column (bin 0) whose top particle lies 5 dx below the boundary
    # surface, next to a full column of bin 1 that the flow has displaced to 0.52 dx from it
    dx, h_b = 0.01, 0.1
    low = (0.5 * dx, 5)
    displaced = [low, (1.02 * dx, 10), (2.5 * dx, 10)]
    # When the buffer's columns are updated with the room check (kernels.ROOM_MIN = 0.75 dx)
    n_rm, added, acc = _buffer_update(displaced, h_b, dx, K.ROOM_MIN)
    # Then no particle is put 0.52 dx from the displaced column (without the check one is:
    # the packing that Hansen & Svendsen's buffer fed into its fluid) and the account keeps
    # the water for a column with room, on both ways without u_b and while the side flows in
    assert n_rm == 0 and added == [] and acc == 0.0
    assert _buffer_update(displaced, h_b, dx, K.ROOM_MIN, u_b=0.2)[1:] == ([], 0.0)
    # while it flows out (u_b < 0 at a left side) the buffer's column follows h_b unchecked
    # (its particles leave through the outer edge; checked, an outgoing pulse reflected -0.104)
    _, added_out, _ = _buffer_update(displaced, h_b, dx, K.ROOM_MIN, u_b=-0.2)
    assert added_out == [(pytest.approx(-0.5 * dx), pytest.approx(5.5 * dx))]
    _, added0, acc0 = _buffer_update(displaced, h_b, dx, 0.0)
    assert added0 == [(pytest.approx(-0.5 * dx), pytest.approx(5.5 * dx))] and acc0 == pytest.approx(-dx * dx)
    # and with the next column a lattice dx away the bin's top rule adds its particle dx above
    _, added1, acc1 = _buffer_update([low, (1.5 * dx, 10), (2.5 * dx, 10)], h_b, dx, K.ROOM_MIN)
    assert added1 == [(pytest.approx(-0.5 * dx), pytest.approx(5.5 * dx))] and acc1 == pytest.approx(-dx * dx)


def test_a_coupled_sides_buffer_is_wide_enough_that_the_fluid_keeps_its_velocity():
    # Given an SPH channel 0.15 m deep (dx = 1.5 cm) whose left side is coupled (external):
    # a coupler's incoming invariant of a linear wave, a = 0.02 m, T = 1.6 s (kh = 0.5),
    # ramped in over a period; the right side open
    h0, a, period, dx = 0.15, 0.02, 1.6, 0.015
    omega, c0 = 2.0 * math.pi / period, math.sqrt(G * h0)

    def run(buffer_layers=None):
        m = WCSPH2D(0.0, 1.8, dx, bed=-h0, surface=0.0, left=OpenBoundary("external"),
                    right=OpenBoundary("open"), viscosity=ViscosityArtificial(0.02),
                    density_diffusion=DensityDiffusionFourtakas(0.1),
                    kernel_gradient_correction=KernelGradientCorrection(), wall_viscosity=False,
                    buffer_layers=buffer_layers)
        P, rec = m.particles, []
        while m.time < 5.0 - 1e-12:
            h = h0 + min(1.0, m.time / period) * a * math.sin(omega * m.time)
            u = 2.0 * (math.sqrt(G * h) - c0)  # the right-going wave's state
            m.set_external(0, -(u + 2.0 * math.sqrt(G * h)), h, u)  # outward frame: -R+
            m.step(min(m.max_dt(), 5.0 - m.time))
            m.check()
            n = P.n_used
            first = (P.kind[:n] == K.FLUID) & (P.S[K.X, :n] < 2.0 * dx)
            rec.append((m.time, m.sides.ub[0], float(np.mean(P.S[K.U, :n][first])),
                        float(m.eta_at(np.array([0.3]))[0])))
        r = np.array(rec)
        last = r[:, 0] >= 5.0 - 2.0 * period
        basis = np.column_stack([np.cos(omega * r[last, 0]), np.sin(omega * r[last, 0]),
                                 np.ones(int(last.sum()))])
        amp = [float(np.hypot(*np.linalg.lstsq(basis, r[last, k], rcond=None)[0][:2])) for k in (1, 2, 3)]
        return m, amp
    # When it runs 5 s with the default buffer: four kernel supports (11 columns) at a
    # coupled side
    m, (u_b, u_fluid, eta) = run()
    assert m.buffer_layers == math.ceil(8.0 * m.h / dx - 1e-9) == 11
    # Then the fluid in the first 2 dx moves with the buffer: its velocity's first harmonic
    # within 3 % of u_b's (measured 0.992; a buffer one support wide, 3 columns, 0.911: its
    # fluid lagged the buffer and the wave entered 6 % low; dx = 1 cm on coupled_regular_waves:
    # 0.926 with 3 columns, 0.992 with 12)
    assert u_fluid / u_b >= 0.97, (u_fluid, u_b)
    # and the wave 0.3 m inside carries the discharge the buffer imposes: amplitude within
    # 6 % of linear theory's u_b h0 / c (c = omega / k, kh = 0.51; measured +3.8 %; one
    # support wide: -6.0 %; the 6 % allows the second harmonic a / h = 0.13 brings)
    k = omega / c0
    for _ in range(40):  # omega^2 = g k tanh(k h0), damped fixed point
        k = 0.5 * (k + omega ** 2 / (G * math.tanh(k * h0)))
    assert eta == pytest.approx(u_b * h0 / (omega / k), rel=0.06), (eta, u_b)
    # and an explicit width is taken as given
    assert WCSPH2D(0.0, 0.6, 0.03, bed=-h0, surface=0.0, left=OpenBoundary("external"),
                   buffer_layers=4).buffer_layers == 4
    with pytest.raises(ValueError, match="buffer_layers = 0"):
        WCSPH2D(0.0, 0.6, 0.03, bed=-h0, surface=0.0, left=OpenBoundary("open"), buffer_layers=0)


def test_a_near_field_wave_side_generates_the_far_fields_cnoidal_wave_with_its_ramp():
    # Given the SPH pulse scene with a cnoidal wave side ramped up over 2 s (kh about 0.3 on
    # 0.2 m) and the far field's own wave side of the same data
    from waves1d import kernels as FK
    from waves1d.terms import Wave
    wave = {"kind": "cnoidal", "amplitude": 0.01, "period": 3.0}
    sc = load_scene("sph_pulse_open", [("nearfield.left", {"type": "wave", "wave": wave, "ramp": 2.0}),
                                       ("nearfield.dx", 0.04), ("duration", 0.2)])
    m = build_nearfield(sc)
    far = Wave("cnoidal", 0.01, period=3.0, ramp=2.0).parameters(-1.0, 0.0, 0.0, 0.2, 0.0, G)
    # Then its parameters are the far field's, so its boundary state is too, at any time
    assert np.array_equal(m.sides.params[0], far)
    for t in (0.0, 0.7, 1.9, 2.5, 4.2):
        near = OB.boundary_state(OB.WAVE, OB.RIEMANN, -1.0, 0.2, 0.0, 0.0, m.sides.params[0], t, G)
        assert near == FK.boundary_state(FK.WAVE, -1.0, 0.2, 0.0, 0.0, far, t, G)
    # and the ramp holds the incident wave at zero at t = 0 and at half its height at t = 1 s
    eta0, _ = FK.incident_wave(far, 0.0, G)
    eta1, _ = FK.incident_wave(far, 1.0, G)
    plain = far.copy()
    plain[FK.P_RAMP] = 0.0
    assert eta0 == 0.0 and eta1 == pytest.approx(0.5 * FK.incident_wave(plain, 1.0, G)[0], rel=1e-12)
    # and the model runs with it
    run_to(m, 0.2)
