"""The mixing-length eddy viscosity (``sph.ViscosityMixingLength``): the strain rate it
reads, the viscosity it sets, the step limit, its scene keys."""
import numpy as np
import pytest

from cases.scene import SceneError
from cases.nearfield import validate_nearfield
from sph import KernelGradientCorrection, ViscosityMixingLength
from sph import kernels as K

from ._lattice import lattice_blob


def blob(field, length=0.01, nu=1e-6, kgc=True, dx=0.01, rate="strain"):
    """A square lattice of fluid far from every wall, without gravity, moving as ``field(x, z)``."""
    return lattice_blob(field, ViscosityMixingLength(length, nu=nu, rate=rate), dx=dx,
                        kernel_gradient_correction=KernelGradientCorrection() if kgc else None)


def interior_nu(m, margin):
    S = m.particles.S
    f = m.fluid()
    inside = (np.abs(S[K.X, f] - 1.0) < margin) & (np.abs(S[K.Z, f] - 1.0) < margin)
    return S[K.NUT, f][inside]


@pytest.mark.parametrize("kgc", [True, False])
@pytest.mark.parametrize("name, field, s_norm", [
    # simple shear u = g z: S_xz = g / 2, |S| = sqrt(2 S_ij S_ij) = g
    ("shear", lambda x, z: (0.5 * z, 0.0 * z), 0.5),
    # pure strain u = e x, w = -e z: |S| = sqrt(2 (e^2 + e^2)) = 2 e
    ("strain", lambda x, z: (0.3 * x, -0.3 * z), 0.6),
    # solid rotation u = -o z, w = o x: no strain, the molecular viscosity only
    ("rotation", lambda x, z: (-0.4 * z, 0.4 * x), 0.0),
])
def test_the_viscosity_follows_the_strain_rate_of_a_linear_flow(name, field, s_norm, kgc):
    # Given a lattice of fluid moving as a linear velocity field, mixing length 1 cm
    m = blob(field, kgc=kgc)
    # When two pair loops have run (the first fills the correction's matrix, the
    # second takes the viscosity with it, for the next step)
    m.step(1e-7)
    m.step(1e-7)
    # Then every particle more than a kernel support (2h = 2.6 dx) inside the
    # blob holds nu0 + l^2 |S| of the analytic strain rate: the SPH gradient of
    # a linear field on a lattice is exact with the kernel-gradient correction
    # (to round-off and the 2e-7 s of motion) and low by the lattice sum of the
    # kernel's second moment without it (Wendland C2 at h = 1.3 dx: 2.6 %, the
    # hydrostatic bias the correction removes; bound 3 %)
    nu = interior_nu(m, 0.2 - 3 * m.h)
    expect = 1e-6 + 1e-4 * s_norm
    tol = max(1e-10, 1e-4 * s_norm * (1e-6 if kgc else 0.03))
    assert nu.size > 100
    np.testing.assert_allclose(nu, expect, rtol=0, atol=tol)


@pytest.mark.parametrize("name, field, omega", [
    # simple shear u = g z: omega = dw/dx - du/dz = -g
    ("shear", lambda x, z: (0.5 * z, 0.0 * z), 0.5),
    # pure strain (irrotational, as a wave's orbital motion): no vorticity, nu0 only
    ("strain", lambda x, z: (0.3 * x, -0.3 * z), 0.0),
    # solid rotation u = -o z, w = o x: omega = 2 o
    ("rotation", lambda x, z: (-0.4 * z, 0.4 * x), 0.8),
])
def test_the_vorticity_rate_follows_the_vorticity_of_a_linear_flow(name, field, omega):
    # Given the same lattices with rate = "vorticity", When two pair loops have run
    m = blob(field, kgc=True, rate="vorticity")
    m.step(1e-7)
    m.step(1e-7)
    # Then the interior holds nu0 + l^2 |omega| of the analytic vorticity, to round-off (the
    # corrected SPH gradient of a linear field is exact): the pure strain, which the strain
    # rate gives 0.6 1/s, gets the molecular viscosity alone
    nu = interior_nu(m, 0.2 - 3 * m.h)
    assert nu.size > 100
    np.testing.assert_allclose(nu, 1e-6 + 1e-4 * omega, rtol=0, atol=max(1e-10, 1e-10 * omega))


def test_the_step_keeps_within_the_largest_viscositys_diffusion_limit():
    # Given a strongly sheared blob (|S| = 200 1/s) and a long mixing length (5 cm)
    m = blob(lambda x, z: (200.0 * z, 0.0 * z), length=0.05)
    dt0 = m.max_dt()
    m.step(1e-7)
    m.step(1e-7)
    # Then the next step is limited by 0.125 h^2 / max nu (Morris et al. 1997):
    # nu = 2.5e-3 * 200 = 0.5 m^2/s in the blob's interior
    np.testing.assert_allclose(interior_nu(m, 0.2 - 3 * m.h), 1e-6 + 0.05 ** 2 * 200.0, rtol=1e-6)
    nu_max = m.particles.S[K.NUT, m.fluid()].max()
    assert m.max_dt() == pytest.approx(min(dt0, 0.125 * m.h ** 2 / nu_max), rel=0.05)
    assert m.max_dt() < 0.5 * dt0


def test_a_checkpoint_carries_the_particles_viscosity():
    # Given a sheared blob after a step, When its state is loaded into a new model
    m = blob(lambda x, z: (0.5 * z, 0.0 * z))
    m.step(1e-6)
    other = blob(lambda x, z: (0.0 * z, 0.0 * z))
    other.load_state(m.state_dict())
    # Then the two step on identically (the viscosity row and its step limit travel)
    assert other.max_dt() == m.max_dt()
    m.step(1e-6)
    other.step(1e-6)
    n = m.particles.n_used
    assert np.array_equal(m.particles.S[:K.NV_WORK, :n], other.particles.S[:K.NV_WORK, :n])


BASE = {"x": [0.0, 1.0], "dx": 0.01, "left": {"type": "wall"}, "right": {"type": "wall"}}


@pytest.mark.parametrize("visc, message", [
    ({"model": "mixing_length"}, "nearfield.viscosity.length: required"),
    ({"model": "mixing_length", "length": 0.0}, "nearfield.viscosity.length = 0.0: must be > 0"),
    ({"model": "mixing_length", "length": 0.01, "beta": 1.0}, "nearfield.viscosity.beta: belongs to"),
    ({"model": "artificial", "length": 0.01}, "nearfield.viscosity.length: belongs to"),
    ({"model": "mixing_length", "length": "1 cm"}, "nearfield.viscosity.length = '1 cm'"),
    ({"model": "mixing_length", "length": 0.01, "rate": "shear"},
     "nearfield.viscosity.rate = 'shear': allowed 'strain', 'vorticity'"),
    ({"model": "artificial", "rate": "vorticity"}, "nearfield.viscosity.rate: belongs to"),
])
def test_the_mixing_length_keys_are_checked(visc, message):
    with pytest.raises(SceneError, match=message.replace("(", r"\(").replace(".", r"\.")):
        validate_nearfield(dict(BASE, viscosity=visc))


def test_the_mixing_length_keys_reach_the_model():
    spec = validate_nearfield(dict(BASE, viscosity={"model": "mixing_length", "length": 0.008,
                                                    "alpha": 0.02}))
    assert spec["viscosity"] == {"model": "mixing_length", "length": 0.008, "alpha": 0.02,
                                 "nu": 1e-6, "rate": "strain"}
    spec = validate_nearfield(dict(BASE, viscosity={"model": "mixing_length", "length": 0.02,
                                                    "rate": "vorticity"}))
    assert spec["viscosity"]["rate"] == "vorticity"
    with pytest.raises(ValueError, match="viscosity.length"):
        ViscosityMixingLength(-1.0)
    with pytest.raises(ValueError, match="viscosity.rate"):
        ViscosityMixingLength(0.01, rate="omega")
