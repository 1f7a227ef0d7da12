"""A square lattice of fluid far from every wall, for tests of the pair loop's per-particle terms."""
import numpy as np

from sph import WCSPH2D
from sph import kernels as K


def lattice_blob(field, viscosity, half=20, dx=0.01, gravity=0.0, kernel_gradient_correction=None):
    """(2 half + 1)^2 fluid particles at spacing ``dx`` centred at (1, 1) m in a 2 m box (bed at
    z = 0), moving as ``field(x, z)`` relative to the centre; density rho0."""
    m = WCSPH2D(0.0, 2.0, dx, surface=None, sound_speed=20.0, gravity=gravity, spare_capacity=2000,
                top=2.0, viscosity=viscosity, kernel_gradient_correction=kernel_gradient_correction)
    g = np.arange(-half, half + 1) * dx
    x, z = np.meshgrid(1.0 + g, 1.0 + g)
    x, z = x.ravel(), z.ravel()
    u, w = field(x - 1.0, z - 1.0)
    m.particles.add(K.FLUID, x, z, u=u, w=w, rho=np.full(x.size, 1000.0))
    return m
