"""The breaking switch of the artificial viscosity (``sph.ViscosityBreaking``): the breaker
marker it sets and remembers, the viscosity it scales, its scene keys."""
import math

import numpy as np
import pytest

from cases.nearfield import validate_nearfield
from cases.scene import SceneError
from sph import ViscosityArtificial, ViscosityBreaking
from sph import kernels as K

from ._lattice import lattice_blob

G = 9.81
LEVEL = 0.5   # still level over the flat bed z_b = 0: still depth 0.5 m, sqrt(g d) = 2.215 m/s


def blob(viscosity, field, dx=0.01):
    """A square lattice of fluid far from every wall (centre z = 1 m above a flat bed at 0),
    moving as ``field(x, z)``."""
    return lattice_blob(field, viscosity, half=15, dx=dx, gravity=G)


def by_pid(m, row):
    f = m.fluid()
    S = m.particles.S
    order = np.argsort(m.particles.pid[f])
    return S[row, f][order], S[K.U, f][order]


def test_the_marker_flags_water_that_outruns_the_long_wave_and_then_fades():
    # Given a lattice whose left half moves at 3 m/s (above sqrt(g d) = 2.215 m/s of the still
    # depth 0.5 m under it) and right half at 1 m/s, onset 1, a memory of 1e-6 s
    sw = ViscosityBreaking(alpha=0.02, alpha_broken=0.1, onset=1.0, memory=1e-6, level=LEVEL)
    m = blob(sw, lambda x, z: (np.where(x < 0, 3.0, 1.0), 0.0 * z))
    # When one step of 1e-7 s has run
    m.step(1e-7)
    # Then exactly the fast particles are broken (B = 1), the slow ones not (B = 0, as every
    # particle starts); the criterion sits between 1 and 3 m/s at this depth
    b, u = by_pid(m, K.NUT)
    assert np.all(b[u > 2.5] == 1.0) and np.all(b[u < 1.5] == 0.0)
    assert np.sum(u > 2.5) > 400
    # When the fast half is slowed to 1 m/s and another step of 1e-7 s runs
    P = m.particles
    f = m.fluid()
    assert f.size == 961
    P.S[K.U, f] = np.minimum(P.S[K.U, f], 1.0)
    P.S[K.U1, f] = np.minimum(P.S[K.U1, f], 1.0)
    m.step(1e-7)
    # Then their marker has decayed by exp(-dt / memory) = exp(-0.1), to round-off
    b2, _ = by_pid(m, K.NUT)
    broken = b > 0.5
    np.testing.assert_allclose(b2[broken], math.exp(-0.1), rtol=1e-12)
    assert np.all(b2[~broken] == 0.0)


def test_the_onset_is_measured_from_the_still_depth_under_the_particle():
    # Given the same lattice at 2 m/s everywhere: under the still level 0.5 m, sqrt(g d) =
    # 2.215 m/s, so unbroken at onset 1; at onset 0.85 (1.88 m/s) broken
    for onset, broken in ((1.0, 0.0), (0.85, 1.0)):
        sw = ViscosityBreaking(alpha=0.02, alpha_broken=0.1, onset=onset, level=LEVEL)
        m = blob(sw, lambda x, z: (np.full(x.shape, 2.0), 0.0 * z))
        m.step(1e-7)
        b, _ = by_pid(m, K.NUT)
        assert np.all(b == broken), onset


def converging(x, z):
    # a converging flow, curved so that the interior's viscous sums do not cancel: pairs
    # along x approach, so the artificial term acts
    return -0.3 * x + 5.0 * x * x, 0.1 * z - 5.0 * z * z


@pytest.mark.parametrize("marker, alpha_equal", [(0.0, 0.02), (1.0, 0.1), (0.5, 0.06)])
def test_the_pairs_viscosity_is_alpha_raised_by_the_mean_marker(marker, alpha_equal):
    # Given the breaking switch (alpha 0.02, alpha_broken 0.1) with every particle's marker
    # preset to B, and the plain artificial viscosity at alpha + (0.1 - alpha) B
    sw = blob(ViscosityBreaking(alpha=0.02, alpha_broken=0.1, level=LEVEL), converging)
    P = sw.particles
    P.S[K.NUT, :P.n_used][P.kind[:P.n_used] == K.FLUID] = marker
    ref = blob(ViscosityArtificial(alpha_equal), converging)
    # When both take one step of 1e-7 s
    sw.step(1e-7)
    ref.step(1e-7)
    # Then their viscous accelerations (rows ADX, ADZ) agree to round-off: the switch is the
    # artificial term with the pair's alpha + (alpha_broken - alpha) (B_a + B_b) / 2
    b, _ = by_pid(sw, K.NUT)
    # slow water: the markers held, decayed by exp(-1e-7 s / 1 s)
    assert b.size == 961
    np.testing.assert_allclose(b, marker * math.exp(-1e-7), rtol=1e-12)
    for row in (K.ADX, K.ADZ):
        a, _ = by_pid(sw, row)
        r, _ = by_pid(ref, row)
        assert np.sum(np.abs(r) > 1e-3 * np.max(np.abs(r))) > 600  # the interior too, not the rim alone
        np.testing.assert_allclose(a, r, rtol=1e-12, atol=1e-12 * np.max(np.abs(r)))


BASE = {"x": [0.0, 1.0], "dx": 0.01, "left": {"type": "wall"}, "right": {"type": "wall"}}


def test_the_switch_reaches_the_scene_with_its_defaults():
    spec = validate_nearfield({**BASE, "viscosity": {"model": "breaking", "alpha_broken": 0.1}})
    assert spec["viscosity"] == {"model": "breaking", "alpha": 0.02, "alpha_broken": 0.1,
                                 "onset": 1.0, "memory": 1.0}


@pytest.mark.parametrize("visc, words", [
    ({"model": "breaking"}, ["nearfield.viscosity.alpha_broken", "required"]),
    ({"model": "breaking", "alpha_broken": 0.1, "alpha": 0.0}, ["nearfield.viscosity.alpha", "> 0"]),
    ({"model": "breaking", "alpha_broken": 0.1, "onset": 0}, ["nearfield.viscosity.onset", "> 0"]),
    ({"model": "breaking", "alpha_broken": 0.1, "memory": -1.0}, ["nearfield.viscosity.memory", "> 0"]),
    ({"model": "breaking", "alpha_broken": 0.1, "length": 0.01},
     ["nearfield.viscosity.length", "mixing_length", "alpha_broken"]),
    ({"model": "artificial", "onset": 1.0}, ["nearfield.viscosity.onset", "breaking"]),
])
def test_bad_switch_keys_are_named(visc, words):
    with pytest.raises(SceneError) as e:
        validate_nearfield({**BASE, "viscosity": visc})
    for w in words:
        assert w in str(e.value)


def test_the_term_refuses_a_zero_alpha_and_names_it():
    with pytest.raises(ValueError, match="viscosity.alpha"):
        ViscosityBreaking(alpha=0.0, alpha_broken=0.1)
