"""Antuono's density diffusion (``nearfield.density_diffusion.model = "antuono"``).

d rho_a/dt += 2 delta h c0 sum_b (rho_b - rho_a + (G_a + G_b) . x_ab / 2) F_ab V_b with
G the renormalised density gradient of the previous step (Antuono et al. 2010).
References: the term evaluated independently with a k-d tree, its exact
vanishing on a linear density field (the free surface included, where
Fourtakas' hydrostatic difference does not vanish), and the packing it
removes: under the kernel-gradient correction Fourtakas' term carries density
from the interior into the surface layer and the interior particles close up
while their density stays put.
"""
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from cases.nearfield import validate_nearfield
from cases.scene import SceneError
from sph import (DensityDiffusionAntuono, DensityDiffusionFourtakas, KernelGradientCorrection,
                 ViscosityArtificial, WCSPH2D)
from sph import kernels as K


def _by_pid(m, rows):
    P = m.particles
    f = m.fluid()
    return {int(P.pid[s]): tuple(P.S[r, s] for r in rows) for s in f}


def test_one_step_matches_an_independent_evaluation():
    # Given a random moving blob (no walls, no gravity) with Antuono's term and the
    # kernel-gradient correction, after one step (which fills G)
    n = 400
    m = WCSPH2D(0.0, 2.0, 0.02, surface=None, sound_speed=20.0, gravity=0.0, spare_capacity=n,
                top=2.0, viscosity=ViscosityArtificial(0.05),
                density_diffusion=DensityDiffusionAntuono(0.1),
                kernel_gradient_correction=KernelGradientCorrection())
    rng = np.random.default_rng(7)
    m.particles.add(K.FLUID, 1.0 + 0.2 * rng.uniform(-1, 1, n), 1.0 + 0.2 * rng.uniform(-1, 1, n),
                    u=rng.normal(0, 0.3, n), w=rng.normal(0, 0.3, n),
                    rho=1000.0 * (1 + 0.01 * rng.uniform(-1, 1, n)))
    m.step(1e-4)
    rows = (K.X, K.Z, K.RHO, K.GRX, K.GRZ, K.LXX, K.LXZ, K.LZZ)
    state = _by_pid(m, rows)
    pids = np.array(sorted(state))
    x, z, rho, gx, gz, lxx, lxz, lzz = (np.array([state[p][k] for p in pids]) for k in range(8))
    assert np.max(np.hypot(gx, gz)) > 10.0  # G is filled and not small (1 % density noise)
    h, mass, c0, delta = m.h, m.mass, m.c0, 0.1
    fc = 35.0 / (4.0 * math.pi * h ** 4)
    tree = cKDTree(np.c_[x, z])
    dd_ref, g_ref = {}, {}
    for i, p in enumerate(pids):
        nb = np.array([j for j in tree.query_ball_point([x[i], z[i]], 2 * h) if j != i])
        rx, rz = x[i] - x[nb], z[i] - z[nb]
        F = fc * (1 - np.hypot(rx, rz) / (2 * h)) ** 3
        vol = mass / rho[nb]
        drho = rho[nb] - rho[i]
        sx, sz = -np.sum(drho * F * vol * rx), -np.sum(drho * F * vol * rz)
        g_ref[p] = (lxx[i] * sx + lxz[i] * sz, lxz[i] * sx + lzz[i] * sz)
        psi = drho + 0.5 * ((gx[i] + gx[nb]) * rx + (gz[i] + gz[nb]) * rz)
        dd_ref[p] = 2 * delta * h * c0 * np.sum(psi * F * vol)
    # When it takes a second step
    m.step(1e-4)
    # Then the stored diffusion rate and the new G match the evaluation to round-off
    after = _by_pid(m, (K.DD, K.GRX, K.GRZ))
    size_dd = max(abs(v) for v in dd_ref.values())
    size_g = max(math.hypot(*v) for v in g_ref.values())
    assert size_dd > 1.0
    assert max(abs(after[p][0] - dd_ref[p]) for p in pids) < 1e-9 * size_dd
    assert max(abs(after[p][1] - g_ref[p][0]) for p in pids) < 1e-9 * size_g
    assert max(abs(after[p][2] - g_ref[p][1]) for p in pids) < 1e-9 * size_g


def _linear_field_rates(diffusion):
    m = WCSPH2D(0.0, 0.4, 0.01, bed=0.0, surface=0.12, sound_speed=20.0,
                viscosity=ViscosityArtificial(0.02), density_diffusion=diffusion,
                kernel_gradient_correction=KernelGradientCorrection(every=1))
    P = m.particles
    f = m.fluid()
    # a linear density field that is not hydrostatic: G = (3, -40) kg/m^4
    P.S[K.RHO, f] = 1000.0 + 3.0 * P.S[K.X, f] - 40.0 * (P.S[K.Z, f] - 0.12)
    P.S[K.RHO1, f] = P.S[K.RHO, f]
    # L (refreshed every step here; every 8 steps in the scenes) and G settle on the new
    # densities in four steps (L to 1e-12 by then); the particles do not move
    for _ in range(6):
        m.step(1e-9)
    f = m.fluid()
    x, z, dd = P.S[K.X, f], P.S[K.Z, f], P.S[K.DD, f]
    top = np.array([z[np.abs(x - xa) < 0.5 * m.dx].max() for xa in x])
    # away from the walls' extrapolated densities (two kernel supports), the surface included
    far = (x > 4 * m.h) & (x < 0.4 - 4 * m.h) & (z > 4 * m.h)
    return dd[far], (top - z)[far] < 0.5 * m.dx


def test_it_vanishes_on_a_linear_density_field_up_to_the_free_surface():
    # Given a still lattice under a free surface whose density is linear but not hydrostatic
    ant, surface = _linear_field_rates(DensityDiffusionAntuono(0.1))
    fou, _ = _linear_field_rates(DensityDiffusionFourtakas(0.1))
    assert surface.sum() >= 20
    # Then Fourtakas' term acts on it (36 kg/m^3/s at the surface row: the field is
    # not hydrostatic) and Antuono's does not, the surface row included, within
    # the round-off of the sums of densities ~1000 and the one-step lag of G
    # (measured: 4e-6 kg/m^3/s at most, 1e-7 of Fourtakas')
    assert np.max(np.abs(fou)) > 10.0
    assert np.max(np.abs(ant)) < 1e-6 * np.max(np.abs(fou))
    assert np.max(np.abs(ant[surface])) < 1e-6 * np.max(np.abs(fou))


def _packing(diffusion, t_end=4.0):
    """Interior sum density over continuity density in a sloshing channel, at t = 0 and t_end."""
    m = WCSPH2D(0.0, 1.0, 0.01, bed=0.0, surface=0.1, velocity=0.3,
                viscosity=ViscosityArtificial(0.02), density_diffusion=diffusion,
                kernel_gradient_correction=KernelGradientCorrection())

    def ratio():
        P = m.particles
        n = P.n_used
        used = P.kind[:n] != K.FREE
        xs, zs = P.S[K.X, :n][used], P.S[K.Z, :n][used]
        f = m.fluid()
        x, z, rho = P.S[K.X, f], P.S[K.Z, f], P.S[K.RHO, f]
        h = m.h
        top = np.array([z[np.abs(x - xa) < h].max() for xa in x])
        inner = np.where((z < top - 3 * h) & (z > 3 * h) & (x > 0.1) & (x < 0.9))[0]
        tree = cKDTree(np.c_[xs, zs])
        out = []
        for i in inner:
            nb = tree.query_ball_point([x[i], z[i]], 2 * h)
            q = np.hypot(xs[nb] - x[i], zs[nb] - z[i]) / h
            w = 7 / (4 * math.pi * h * h) * (1 - q / 2) ** 4 * (2 * q + 1)
            out.append(m.mass * w.sum() / rho[i])
        return np.mean(out)

    r0 = ratio()
    while m.time < t_end:
        m.step(m.max_dt())
    m.check()
    return r0, ratio()


@pytest.mark.parametrize("diffusion, lo, hi", [
    # measured: Fourtakas 1.0105 -> 1.0175 by 4 s (+0.70 %; 1.0183 by 8 s),
    # Antuono 1.0105 -> 1.0135 (+0.30 %), no diffusion 1.0105 -> 1.0096 (-0.09 %)
    (DensityDiffusionFourtakas(0.1), 0.0055, 0.02),
    (DensityDiffusionAntuono(0.1), -0.005, 0.0045),
])
def test_the_interior_does_not_pack_under_antuono(diffusion, lo, hi):
    # Given a 1 m channel of 0.1 m sloshing at 0.3 m/s under the kernel-gradient correction
    r0, r1 = _packing(diffusion)
    # Then over 4 s the interior particles' kernel sum density, against their own
    # density, grows by 0.7 % under Fourtakas' term (density carried into the
    # surface layer), by less than 0.45 % under Antuono's
    assert lo < r1 / r0 - 1.0 < hi


def test_scene_key_and_checkpoints_from_before_the_gradient_rows():
    base = {"x": [0.0, 1.0], "dx": 0.01, "left": {"type": "wall"}, "right": {"type": "wall"}}
    spec = validate_nearfield({**base, "density_diffusion": {"model": "antuono"}})
    assert spec["density_diffusion"] == {"model": "antuono", "delta": 0.1}
    with pytest.raises(SceneError, match=r"density_diffusion\.model = 'x': allowed 'fourtakas', "
                                         r"'antuono', 'molteni'"):
        validate_nearfield({**base, "density_diffusion": {"model": "x"}})
    # a checkpoint written before rows GRX, GRZ existed loads with G = 0
    m = WCSPH2D(0.0, 0.3, 0.01, bed=0.0, surface=0.1, density_diffusion=DensityDiffusionAntuono(0.1),
                kernel_gradient_correction=KernelGradientCorrection())
    m.step(m.max_dt())
    m.step(m.max_dt())
    state = m.state_dict()
    assert np.any(state["S"][K.GRZ] != 0.0)
    old = dict(state, S=state["S"][:K.GRX])
    m.load_state(old)
    n = m.particles.n_used
    assert np.all(m.particles.S[K.GRX:K.NV_WORK, :n] == 0.0)
    assert np.array_equal(m.particles.S[:K.GRX, :n], state["S"][:K.GRX])
