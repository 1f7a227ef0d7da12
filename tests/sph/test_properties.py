"""Layer 2: physics properties of the SPH model at coarse resolution (fast).

Tanks here are small (a few hundred to a thousand particles) so the whole file
runs in seconds once compiled; the full-resolution acceptance runs are in
``test_validation_slow.py``.
"""
import math

import numpy as np
import pytest

from sph import (BlowUp, DensityDiffusionFourtakas, DensityDiffusionMolteni,
                 DensityDiffusionAntuono, KernelGradientCorrection, ViscosityArtificial,
                 ViscosityLaminar, ViscosityMixingLength, WCSPH2D, column_state)
from sph import kernels as K

G = 9.81


def tank(depth=0.2, dx=0.01, width=0.4, **kw):
    terms = dict(viscosity=ViscosityArtificial(0.1), density_diffusion=DensityDiffusionFourtakas(0.1),
                 kernel_gradient_correction=KernelGradientCorrection())
    terms.update(kw)
    return WCSPH2D(0.0, width, dx, bed=0.0, surface=depth, **terms)


def run_to(m, t_end):
    while m.time < t_end - 1e-12:
        m.step(min(m.max_dt(), t_end - m.time))
        m.check()


def near_bed_ratio(m, depth):
    """sum p / sum rho0 g (H - z) over the two fluid rows next to the bed."""
    f = m.fluid()
    z = m.particles.S[K.Z, f]
    p = m.particles.S[K.P, f]
    sel = z < 2 * m.dx
    return p[sel].sum() / (m.rho0 * G * (depth - z[sel])).sum()


def test_still_tank_stays_hydrostatic_at_coarse_resolution():
    # Given a 0.2 m deep tank at H/dx = 20 with the scene defaults
    m = tank()
    n0 = m.particles.count(K.FLUID)
    # When it runs for 1 s, averaging the near-bed pressure over the last 0.2 s
    ratios = []
    while m.time < 1.0:
        m.step(m.max_dt())
        m.check()
        if m.time > 0.8:
            ratios.append(near_bed_ratio(m, 0.2))
    # Then the particle count is constant (nothing created or lost),
    # the bed pressure is hydrostatic within 1 % (the acceptance figure of the
    # issue, which holds at this resolution too: measured +0.5 %),
    # and the surface is flat within dx/2 on columns away from the walls
    assert m.particles.count(K.FLUID) == n0
    assert abs(np.mean(ratios) - 1.0) < 0.01
    xs = m.xs[(m.xs > 2 * m.h) & (m.xs < 0.4 - 2 * m.h)]
    eta = m.columns(xs).eta
    assert eta.max() - eta.min() < 0.5 * m.dx
    assert abs(eta.mean() - 0.2) < 0.5 * m.dx


def test_without_kernel_gradient_correction_the_bed_pressure_is_biased_high():
    # Given the same tank without the correction (Wendland C2, h = 1.3 dx)
    m = tank(kernel_gradient_correction=None)
    ratios = []
    while m.time < 0.6:
        m.step(m.max_dt())
        if m.time > 0.4:
            ratios.append(near_bed_ratio(m, 0.2))
    # Then the bed pressure is 1.5-4 % above hydrostatic: the lattice-moment
    # deficit of 2.5 % (test_kernels) plus the coarse near-bed rows; this is the
    # bias the correction removes (issue 4 reports +2.5 % at H/dx = 50)
    assert 1.015 < np.mean(ratios) < 1.04


def test_courant_0p25_stays_stable_with_lagged_dissipation():
    # Given the trap of issue 4 (a leapfrog with density diffusion blew up at
    # Courant 0.25), When the tank runs 0.5 s at cfl = 0.25,
    # Then check() never fails and the kinetic energy stays at the noise level
    # (below 1e-3 of the potential energy change a 1 % pressure error would make)
    m = tank(cfl=0.25, kernel_gradient_correction=None, viscosity=ViscosityArtificial(0.02))
    run_to(m, 0.5)
    d = m.diagnostics()
    assert d["energy_kinetic"] < 1e-3 * G * 0.2 * 0.2 * 0.4


TERMS = {
    "bare": {},
    "artificial+fourtakas": dict(viscosity=ViscosityArtificial(0.1),
                                 density_diffusion=DensityDiffusionFourtakas(0.1)),
    "laminar+molteni+kgc": dict(viscosity=ViscosityLaminar(1e-3),
                                density_diffusion=DensityDiffusionMolteni(0.1),
                                kernel_gradient_correction=KernelGradientCorrection()),
    "mixing_length+antuono+kgc": dict(viscosity=ViscosityMixingLength(0.02, alpha=0.02),
                                      density_diffusion=DensityDiffusionAntuono(0.1),
                                      kernel_gradient_correction=KernelGradientCorrection()),
}


@pytest.mark.parametrize("name", list(TERMS))
def test_pair_forces_conserve_momentum_to_round_off(name):
    # Given a random blob of moving fluid far from every wall, without gravity
    dx = 0.02
    m = WCSPH2D(0.0, 2.0, dx, surface=None, sound_speed=20.0, gravity=0.0, spare_capacity=400,
                top=2.0, **TERMS[name])
    rng = np.random.default_rng(4)
    n = 400
    x = 1.0 + 0.2 * rng.uniform(-1, 1, n)
    z = 1.0 + 0.2 * rng.uniform(-1, 1, n)
    u = rng.normal(0, 0.5, n)
    w = rng.normal(0, 0.5, n)
    u -= u.mean()
    w -= w.mean()
    rho = 1000.0 * (1 + 0.01 * rng.uniform(-1, 1, n))
    m.particles.add(K.FLUID, x, z, u=u, w=w, rho=rho)
    # When it takes a few steps (Euler first, then leapfrog)
    for _ in range(5):
        m.step(1e-4)
    # Then total momentum is unchanged to round-off: every pair force is
    # antisymmetric (pressure, both viscosities, the symmetrised correction);
    # scale: sum |m u| ~ 400 * 0.4, round-off ~ 1e-16 per operation
    S = m.particles.S
    f = m.fluid()
    assert abs(np.sum(S[K.U, f])) < 1e-11
    assert abs(np.sum(S[K.W, f])) < 1e-11
    # and mass (the particle count) is exact
    assert m.particles.count(K.FLUID) == n


def test_an_absent_term_and_a_zero_term_give_bitwise_the_same_run():
    # Given the same tank without viscosity and with alpha = 0 (and delta = 0 diffusion)
    a = tank(viscosity=None, density_diffusion=None, kernel_gradient_correction=None)
    b = tank(viscosity=ViscosityArtificial(0.0), density_diffusion=DensityDiffusionFourtakas(0.0),
             kernel_gradient_correction=None)
    # When both take the same 30 steps
    for _ in range(30):
        dt = a.max_dt()
        a.step(dt)
        b.step(dt)
    # Then every state array is bitwise equal: the absent term changes nothing
    # but the compiled code (absent costs nothing, measured in the benchmark)
    n = a.particles.n_used
    assert np.array_equal(a.particles.S[:K.NV_WORK, :n], b.particles.S[:K.NV_WORK, :n])


def test_check_names_time_place_and_quantity():
    # Given a tank, When a particle is put below the bed, Then BlowUp names t, x, z and "z"
    m = tank(depth=0.1, width=0.2, dx=0.02)
    m.step(m.max_dt())
    f = m.fluid()
    S = m.particles.S
    k = f[3]
    z_old = S[K.Z, k]
    S[K.Z, k] = -0.05
    with pytest.raises(BlowUp) as e:
        m.check()
    assert e.value.quantity == "z" and e.value.time == m.time
    assert "below the bed" in str(e.value) and f"x = {S[K.X, k]:.6g}" in str(e.value)
    S[K.Z, k] = z_old
    # a NaN
    S[K.U, k] = np.nan
    with pytest.raises(BlowUp, match="not finite"):
        m.check()
    S[K.U, k] = 0.0
    # through the right wall
    S[K.X, k] = 0.25
    with pytest.raises(BlowUp, match="right wall") as e:
        m.check()
    assert e.value.quantity == "x"
    S[K.X, k] = 0.1
    # a density out of range
    S[K.RHO, k] = 1500.0
    with pytest.raises(BlowUp, match="density out of range") as e:
        m.check()
    assert e.value.quantity == "rho"


def test_columns_give_surface_depth_and_mean_velocity_of_a_uniform_layer():
    # Given a 0.2 m layer moving at 0.3 m/s on its initial lattice
    m = tank(velocity=0.3)
    c = column_state(m, [0.1, 0.2, 0.3, 0.02])
    # Then the surface and depth are the level within dx/10 (the kernel sum is
    # half its bulk value at a flat surface, exactly so on a lattice: measured 0.01 dx),
    # the depth-mean velocity is 0.3 m/s to round-off (Shepard interpolation of
    # a uniform field is exact), and a column within 2h of a wall is complete
    # (the fluid is mirrored across it)
    assert np.all(np.abs(c.eta - 0.2) < 0.1 * m.dx)
    assert np.all(np.abs(c.depth - 0.2) < 0.1 * m.dx)
    assert np.allclose(c.u, 0.3, rtol=1e-12)
    # and a dry column reads the bed, zero depth
    m2 = WCSPH2D(0.0, 0.4, 0.01, surface=lambda x: np.where(x < 0.2, 0.1, -1.0))
    c2 = m2.columns([0.35])
    assert c2.depth[0] == 0.0 and c2.eta[0] == 0.0


def test_to_dataset_marks_unused_slots_nan_and_has_units():
    # Given a tank with 7 spare slots
    m = tank(depth=0.1, width=0.2, dx=0.02, spare_capacity=7)
    ds = m.to_dataset()
    # Then px has NaN exactly in the unused slots, every variable has units and long_name
    assert int(np.isnan(ds["px"].values).sum()) == 7
    for name, v in ds.data_vars.items():
        assert "units" in v.attrs and "long_name" in v.attrs, name
    assert ds["eta"].dims == ("xs",) and ds["px"].dims == ("particle",)
    assert ds["zb"].attrs["varies_with"] == "space"
    # and the particle numbers are a stable identity: after steps (which re-sort
    # the slots), particle k is still the same particle (it moved less than dx)
    x0 = ds["px"].values.copy()
    for _ in range(20):
        m.step(m.max_dt())
    x1 = m.to_dataset()["px"].values
    used = ~np.isnan(x0)
    assert np.all(np.abs(x1[used] - x0[used]) < 0.1 * m.dx)


def test_sloping_bed_keeps_every_particle_above_the_bed():
    # Given still water 0.15 m deep over a 1:5 beach with a shoreline at x = 1.25 m (dx = 1 cm)
    def bed(x):
        return np.interp(x, [0.0, 0.5, 1.5], [0.0, 0.0, 0.2])
    m = WCSPH2D(0.0, 1.5, 0.01, bed=bed, surface=0.15, top=0.2,
                viscosity=ViscosityArtificial(0.1), density_diffusion=DensityDiffusionFourtakas(0.1),
                kernel_gradient_correction=KernelGradientCorrection())
    n0 = m.particles.count(K.FLUID)
    x_shore0 = m.particles.S[K.X, m.fluid()].max()
    # When it runs 1 s (check() after every step fails on any particle below the bed)
    run_to(m, 1.0)
    # Then no particle ever crossed the bed, the count is constant and the lake
    # stays near rest: the 99th percentile speed below 2 % of sqrt(g H): the flat
    # tank at this resolution holds 1 % (acceptance), and the kink at the toe of
    # the slope, where the fastest particles sit, is allowed twice that (measured 1.0 %)
    f = m.fluid()
    S = m.particles.S
    assert np.all(S[K.Z, f] >= m.bed_at(S[K.X, f]))
    assert m.particles.count(K.FLUID) == n0
    sp = np.hypot(S[K.U, f], S[K.W, f])
    assert np.percentile(sp, 99) < 0.02 * math.sqrt(G * 0.15)
    # and the shoreline (the most landward fluid particle) creeps less than dx
    assert abs(S[K.X, f].max() - x_shore0) < m.dx


def test_wall_contact_safeguard_leaves_a_flow_in_order_alone():
    # Given the shipped sloping beach (its lattice cut by the bed, the closest particle 0.37 dx
    # above it) run twice from the same state, with the wall contact safeguard (dx/5) and without
    from cases.nearfield import build_nearfield
    from cases.scene import load_scene
    runs = []
    for contact in (None, 0.0):
        m = build_nearfield(load_scene("sph_sloping_beach"))
        if contact is not None:
            m.wall_contact = contact
        for _ in range(200):
            m.step(m.max_dt())
        runs.append(m.particles.S[:, :m.particles.n_used].copy())
    # Then the two runs are identical to the bit: the safeguard acts only where a particle comes
    # within dx/5 of the bed, which a settling flow never does
    assert np.array_equal(runs[0], runs[1])


def test_dry_walls_skip_their_gather_without_changing_any_wall_pressure():
    # Given the shipped sloping beach after 50 steps (a dry beach above the shoreline)
    from cases.nearfield import build_nearfield
    from cases.scene import load_scene
    m = build_nearfield(load_scene("sph_sloping_beach"))
    for _ in range(50):
        m.step(m.max_dt())
    P = m.particles
    n = P.n_used
    # When the wall pass runs as the model calls it (dry cell columns skipped) and once with
    # every slot listed as wet (each wall gathers over its whole neighbourhood)
    m._wall_pressure()
    fast = P.S[[K.P, K.RHO], :n].copy()
    every = np.arange(n, dtype=np.int64)
    K.wall_pressure(P.S, P.kind, P.pid, m.grid.cells(), (m.grid.wall_idx, m.n_wall),
                    (m.h, m.g, m.rho0, m.b_eos), (P.SW, P.kind_w, P.pid_w), (m.sides.buf_walls, m.sides.x_mid),
                    (every, n), m.grid.col_wet)
    # Then every wall's pressure and density are the same to the bit, and the dry walls (some
    # skipped: the beach above x = 1.6 m never wets) read p = 0, rho = rho0
    assert np.array_equal(fast, P.S[[K.P, K.RHO], :n])
    w = m.grid.wall_idx[:m.n_wall]
    dry = w[P.S[K.X, w] > 1.8]
    assert dry.size > 50 and np.all(P.S[K.P, dry] == 0.0) and np.all(P.S[K.RHO, dry] == m.rho0)


def test_film_runup_ignores_a_pair_that_the_wet_bed_rule_counts():
    # Given the shipped sloping beach (still level 0.2 m, 1:4, shoreline at x = 1.6 m) with a
    # pair of its fluid particles (two deep in the tank) moved onto the dry beach at x = 1.80 m
    # (bed 0.25 m), dx/2 above it
    from cases.nearfield import build_nearfield
    from cases.scene import load_scene
    m = build_nearfield(load_scene("sph_sloping_beach"))
    dx = m.dx
    film0, pair0 = m.highest_film_bed(), m.highest_wet_bed()
    xs = np.array([1.80, 1.80 + dx])
    f = m.fluid()
    pair = f[np.argsort(m.particles.S[K.Z, f])[:2]]
    m.particles.S[K.X, pair] = xs
    m.particles.S[K.Z, pair] = m.bed_at(xs) + 0.5 * dx
    m._sort_from_state()
    # Then the pair rule (the runup) reads the pair's bed, the film rule (five within 3 dx)
    # the still shoreline as before the pair: at most dx below the pair rule's still reading
    # (the lattice's top row stands dx/2 under the level; measured 0.19125 and 0.18875 m)
    assert abs(m.highest_wet_bed() - float(m.bed_at(xs[1:])[0])) < 1e-12
    film = m.highest_film_bed()
    assert film == film0 and pair0 - dx <= film <= pair0 and abs(film - 0.2) < 1.5 * dx


def test_depth_runup_reads_the_still_shoreline_and_ignores_detached_water():
    # Given the shipped sloping beach (still level 0.2 m, 1:4) at rest
    from cases.nearfield import build_nearfield
    from cases.scene import load_scene
    m = build_nearfield(load_scene("sph_sloping_beach"))
    dx = m.dx
    # Then the depth rule reads the bed where the still water is RUNUP_LAYERS = 1 dx deep: the
    # lattice holds floor(d / dx + 1/4) rows, so a three-column mean of 1 row stands where
    # d is 0.75-1.25 dx, read at a column centre (dx / 4 of bed along the 1:4 slope)
    z0 = m.highest_depth_bed()
    assert 0.2 - 1.5 * dx <= z0 <= 0.2 - 0.5 * dx, (z0, dx)
    # and with 2 dx of water asked for, a row lower
    assert 0.2 - 2.5 * dx <= m.highest_depth_bed(layers=2) <= 0.2 - 1.5 * dx
    # When a pair and a detached block of 3 x 3 particles (taken from the deep water) are put
    # on the dry beach, the pair touching the shoreline's water and the block 0.1 m beyond it
    f = m.fluid()
    deep = f[np.argsort(m.particles.S[K.Z, f])[:11]]
    x_shore = 1.6
    xs = np.r_[x_shore + 0.5 * dx, x_shore + 1.5 * dx,
               np.repeat(x_shore + 0.1 + dx * np.arange(3), 3)]
    zs = m.bed_at(xs) + 0.5 * dx + np.r_[0.0, 0.0, np.tile(dx * np.arange(3), 3)]
    m.particles.S[K.X, deep] = xs
    m.particles.S[K.Z, deep] = zs
    m._sort_from_state()
    # Then the depth rule does not move (the pair lies beyond the last columns of the still
    # water's film, under 0.75 dx deep; the block is not connected to the sea), while the pair
    # rule climbs onto the block
    assert m.highest_depth_bed() == z0
    assert m.highest_wet_bed() > 0.2 + 0.09 / 4


def test_ensemble_perturbation_moves_the_fluid_by_at_most_the_jitter():
    # Given the shipped sloping beach, as shipped and with nearfield.perturbation (two seeds)
    from cases.nearfield import build_nearfield
    from cases.scene import SceneError, load_scene
    base = build_nearfield(load_scene("sph_sloping_beach"))
    a, b = (build_nearfield(load_scene("sph_sloping_beach",
                                       [("nearfield.perturbation", {"jitter": 1e-6, "seed": s})]))
            for s in (1, 2))
    dx = base.dx

    def positions(m):
        f = m.fluid()
        order = np.argsort(m.particles.pid[f])
        return m.particles.S[K.X, f][order], m.particles.S[K.Z, f][order]
    x0, z0 = positions(base)
    for m in (a, b):
        x, z = positions(m)
        # Then every fluid particle moved, by at most 1e-6 dx in x and in z (plus round-off of x)
        d = np.maximum(np.abs(x - x0), np.abs(z - z0))
        assert np.all(d <= 1e-6 * dx * (1 + 1e-9) + 1e-15) and np.all(d > 0)
    # and two seeds give two members
    assert not np.array_equal(positions(a)[0], positions(b)[0])
    # and a jitter beyond a tenth of dx is refused, naming the key
    with pytest.raises(SceneError, match="nearfield.perturbation.jitter"):
        build_nearfield(load_scene("sph_sloping_beach", [("nearfield.perturbation", {"jitter": 0.5})]))
