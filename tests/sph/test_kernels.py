"""Layer 1: the pointwise helpers and the neighbour sort against exact values."""
import math

import numpy as np
import pytest
from scipy import integrate

from sph import kernels as K
from sph.particles import CapacityError, Particles


@pytest.mark.parametrize("h", [0.013, 1.0])
def test_wendland_c2_integrates_to_one(h):
    # Given the 2D Wendland C2 kernel, When integrated over its support 2h,
    # Then the integral is 1 (its normalisation 7/(4 pi h^2)); quadrature to 1e-10
    val, _ = integrate.quad(lambda r: K.kernel_w(r, h) * 2.0 * math.pi * r, 0.0, 2.0 * h,
                            epsabs=1e-13, epsrel=1e-13)
    assert abs(val - 1.0) < 1e-10


def test_kernel_f_is_minus_dw_dr_over_r():
    # Given the kernel, When F(r) is compared with -(1/r) dW/dr by central differences,
    # Then they agree to the O(eps^2) of the difference (1e-7 relative)
    h = 0.02
    for r in np.linspace(0.05, 1.95, 20) * h:
        eps = 1e-6 * h
        dwdr = (K.kernel_w(r + eps, h) - K.kernel_w(r - eps, h)) / (2 * eps)
        assert K.kernel_f(r, h) == pytest.approx(-dwdr / r, rel=1e-7)
    # and both vanish at and beyond the support
    assert K.kernel_w(2.0 * h, h) == 0.0 and K.kernel_f(2.5 * h, h) == 0.0


def test_tait_round_trip_and_zero_at_rest():
    # Given the Tait EOS, Then p(rho0) = 0 exactly and rho(p(rho)) = rho to round-off
    rho0, c0 = 1000.0, 31.3
    b = rho0 * c0 ** 2 / 7.0
    assert K.tait_pressure(rho0, rho0, b) == 0.0
    for rho in (990.0, 1000.5, 1013.0):
        assert K.tait_density(K.tait_pressure(rho, rho0, b), rho0, b) == pytest.approx(rho, rel=1e-13)
    # and its slope at rho0 is c0^2 (the sound speed it is built from), to O(drho)
    d = 1e-3
    slope = (K.tait_pressure(rho0 + d, rho0, b) - K.tait_pressure(rho0 - d, rho0, b)) / (2 * d)
    assert slope == pytest.approx(c0 ** 2, rel=1e-8)


def test_lattice_moment_deficit_at_h_1p3():
    # Given a square lattice of spacing dx and h = 1.3 dx, When the discrete first
    # moment sum_b V_b F x_ab x_ab^T is formed, Then it is about 0.975 I: the
    # deficit behind the +2.5 % hydrostatic bias the issue reports, which the
    # kernel-gradient correction removes (measured 0.9754; exact integration gives 1)
    dx = 1.0
    h = 1.3 * dx
    mxx = 0.0
    for i in range(-4, 5):
        for j in range(-4, 5):
            r = math.hypot(i, j) * dx
            mxx += dx * dx * K.kernel_f(r, h) * (i * dx) ** 2
    assert 0.96 < mxx < 0.99
    # at h = 2 dx the lattice sum is within 0.1 % of 1 (why a larger h also removes the bias)
    h = 2.0 * dx
    m2 = sum(dx * dx * K.kernel_f(math.hypot(i, j), h) * i * i for i in range(-5, 6) for j in range(-5, 6))
    assert abs(m2 - 1.0) < 1e-3


def test_invert_moment():
    # Given a symmetric matrix, Then the inverse times the matrix is I to round-off;
    # below det_min the identity is returned (a truncated support is not corrected)
    l1, l2, l3 = K.invert_moment(0.9, 0.1, 0.5, 0.3)
    assert 0.9 * l1 + 0.1 * l2 == pytest.approx(1.0, abs=1e-14)
    assert 0.9 * l2 + 0.1 * l3 == pytest.approx(0.0, abs=1e-14)
    assert K.invert_moment(0.5, 0.0, 0.5, 0.3) == (1.0, 0.0, 1.0)


def test_counting_sort_orders_by_cell_and_moves_free_slots_to_the_tail():
    # Given particles in random order with two free slots, When sorted by cell,
    # Then cells are non-decreasing, the free slots are last, every particle
    # number survives exactly once, and the cell starts bracket each cell
    rng = np.random.default_rng(1)
    P = Particles(60)
    P.add(K.FLUID, rng.uniform(0, 1, 40), rng.uniform(0, 1, 40))
    P.add(K.WALL, rng.uniform(0, 1, 10), rng.uniform(0, 1, 10))
    P.remove([3, 17])
    n = P.n_used
    P.SW[:, :n] = P.S[:K.NV_WORK, :n]
    P.kind_w[:n] = P.kind[:n]
    P.pid_w[:n] = P.pid[:n]
    ncx = ncz = 5
    cs = 0.2
    cell_start = np.zeros(ncx * ncz + 2, dtype=np.int64)
    cap = P.capacity
    ints = [np.zeros(cap, dtype=np.int64) for _ in range(4)]
    n_used, nf, nw = K.sort_by_cell((P.SW, P.kind_w, P.pid_w), n, (P.S, P.kind, P.pid),
                                    (cell_start, ints[0], ints[1], ints[2], ints[3]),
                                    (0.0, 0.0, 1.0 / cs, ncx, ncz), (1000.0, 1e5))
    assert n_used == 48 and nf == 38 and nw == 10
    assert np.all(P.kind[n_used:n] == K.FREE)
    cells = [K.cell_of(P.S[K.X, k], P.S[K.Z, k], 0.0, 0.0, 1.0 / cs, ncx, ncz) for k in range(n_used)]
    lin = [iz * ncx + ix for ix, iz in cells]
    assert lin == sorted(lin)
    for c in range(ncx * ncz):
        assert all(lin[k] == c for k in range(cell_start[c], cell_start[c + 1]))
    assert sorted(P.pid[:n_used]) == sorted(set(range(50)) - {3, 17})


def test_free_slot_list_reuses_numbers_and_never_reallocates():
    # Given a full store, When particles are deleted and created again,
    # Then the arrays are the same objects, numbers are reused, counts balance
    P = Particles(5)
    S_id = id(P.S)
    P.add(K.FLUID, np.arange(5.0), np.zeros(5))
    with pytest.raises(CapacityError):
        P.add(K.FLUID, [9.0], [0.0])
    P.remove([1])
    assert P.n_free_ids == 1 and P.free_ids[0] == 1
    slots = P.add(K.BUFFER, [7.0], [0.0])
    assert P.pid[slots[0]] == 1 and P.kind[slots[0]] == K.BUFFER
    assert id(P.S) == S_id
    assert P.created - P.deleted == 5


def test_wall_contact_removes_only_the_velocity_and_acceleration_into_the_bed_or_a_wall():
    # Given a bed line rising 1:2 over x in [0, 1] (z_b = x / 2), side walls at x = -1 and 3,
    # and the contact distance 2 mm
    bed_z = np.array([0.0, 0.5])
    ct = (0.002, np.zeros(1), 0.0, 1.0, bed_z, -1.0, 3.0)  # contact_top is not read here

    def contact(xa, za, *motion):
        return tuple(K._contact(xa, za, K.Motion(*motion), ct))

    n = np.array([-0.5, 1.0]) / math.sqrt(1.25)  # the bed's upward normal
    t = np.array([n[1], -n[0]])
    # When a particle 1 mm above the bed at x = 0.5 moves and is pushed into it (and along it)
    v = -0.3 * n + 0.2 * t
    a = -40.0 * n + 5.0 * t
    out = contact(0.5, 0.25 + 0.001, v[0], v[1], v[0], v[1], a[0], a[1])
    # Then both leapfrog levels and the position update's acceleration keep the tangential
    # part and lose the normal one
    for (p, q), along in (((out[0], out[1]), 0.2), ((out[2], out[3]), 0.2), ((out[4], out[5]), 5.0)):
        assert np.dot([p, q], n) == pytest.approx(0.0, abs=1e-13)
        assert np.dot([p, q], t) == pytest.approx(along, rel=1e-12)
    # And a particle leaving the bed, or farther than the contact distance, is left alone
    assert contact(0.5, 0.251, 0.0, 0.3, 0.0, 0.3, 0.0, 9.0) == (0.0, 0.3, 0.0, 0.3, 0.0, 9.0)
    assert (contact(0.5, 0.253, 0.0, -0.3, 0.0, -0.3, 0.0, -9.0)
            == (0.0, -0.3, 0.0, -0.3, 0.0, -9.0))
    # And next to a side wall only the velocity and acceleration into the wall go
    assert (contact(-0.999, 5.0, -0.4, 0.1, -0.4, 0.1, -2.0, 1.0)
            == (0.0, 0.1, 0.0, 0.1, 0.0, 1.0))
    assert (contact(2.999, 5.0, 0.4, 0.1, -0.4, 0.1, 3.0, 1.0)
            == (0.0, 0.1, -0.4, 0.1, 0.0, 1.0))
