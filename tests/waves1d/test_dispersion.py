"""The Serre-Green-Naghdi dispersive term: operator, solitary wave, dispersion, boundaries.

Acceptance figures of the dispersive far field; each tolerance says where it
comes from. The long variants (finer grids) are marked slow.
"""
import math

import numpy as np
import pytest

from cases import references as ref
from waves1d import (DispersionSGN, Open, ShallowWater1D, Wall, Wave)
from waves1d.dispersion import dispersion_relation, model_wavenumber

G = 9.81


def airy_phase_speed_ratio(kh):
    return math.sqrt(math.tanh(kh) / kh)


@pytest.mark.parametrize("kh, alpha, expected", [(1.0, 1.153, -0.16), (2.0, 1.153, -0.78),
                                                  (3.0, 1.153, -0.68), (1.0, 1.0, -0.76),
                                                  (2.0, 1.0, -5.71)])
def test_linear_dispersion_relation_against_the_reference_table(kh, alpha, expected):
    # Given the linearised model's phase speed; then its error against Airy is the
    # tabulated one (../shared/data/dispersion_reference, two decimals in percent)
    err = 100 * (float(dispersion_relation(kh, alpha)) / airy_phase_speed_ratio(kh) - 1)
    assert abs(err - expected) < 0.006


def test_model_wavenumber_inverts_the_relation():
    # Given omega, the model's k satisfies omega = k sqrt(g h) c(kh)/c0 to 1e-12
    for omega in (0.5, 2.0, 5.0):
        k = model_wavenumber(omega, 1.0, G, 1.153)
        assert abs(k * math.sqrt(G) * float(dispersion_relation(k, 1.153)) - omega) < 1e-12


def solitary_error(cells, alpha=1.0, limiter=None):
    """Basilisk's soliton test: a/h = 0.21, h = 10 m, g = 10, 700 m channel, t = 29.2 s."""
    g, h0, a = 10.0, 10.0, 2.1
    m = ShallowWater1D(-200, 500, cells, gravity=g, left=Open(), right=Open(),
                       dispersion=DispersionSGN(alpha), limiter=limiter)
    eta, u = ref.sgn_solitary(m.x, a, h0, 0.0, g=g)
    m.set_state(h0 + eta, u)
    while m.time < 29.2:
        m.step(min(m.max_dt(), 29.2 - m.time))
    eta_e, _ = ref.sgn_solitary(m.x, a, h0, 0.0, t=29.2, g=g)
    return float(np.max(np.abs(m.eta - h0 - eta_e))) / a


def test_solitary_wave_keeps_its_shape_at_second_order():
    # Given the exact SGN solitary wave (alpha = 1) on 128 .. 1024 cells
    cells = np.array([128, 256, 512, 1024])
    errs = np.array([solitary_error(n) for n in cells])
    # Then at 512 cells max|eta - exact|/a <= 1.26 % (Basilisk's Green-Naghdi solver
    # on the same test; measured 1.13 %) and the error falls at second order
    # (least-squares order over the four grids >= 1.8; measured 1.91)
    assert errs[2] <= 0.0126
    order = -np.polyfit(np.log(cells), np.log(errs), 1)[0]
    assert order >= 1.8, (errs, order)


def sine_run(kh, per_wavelength=40, dispersion=True, a=0.005, alpha=1.153):
    """Phase speed between gauges 4 and 6 wavelengths from a sine generator, and amplitudes."""
    h0 = 1.0
    k = kh / h0
    L = 2 * math.pi / k
    w = math.sqrt(G * k * math.tanh(kh))
    T = 2 * math.pi / w
    n = 30 * per_wavelength
    m = ShallowWater1D(0, 30 * L, n, gravity=G, left=Wave("sine", a, period=T), right=Open(),
                       dispersion=DispersionSGN(alpha) if dispersion else None)
    m.set_state(np.full(n, h0))
    x1, x2 = 4 * L, 6 * L
    cg = 0.5 * (w / k) * (1 + 2 * kh / math.sinh(2 * kh))
    t_end = x2 / cg + 12 * T
    ts, es = [], []
    while m.time < t_end:
        m.step(min(m.max_dt(), t_end - m.time))
        ts.append(m.time)
        es.append(m.eta_at([x1, x2]) - h0)
    ts, es = np.array(ts), np.array(es)
    sel = ts > t_end - 6 * T
    tt = ts[sel]
    basis = np.column_stack([np.cos(w * tt), np.sin(w * tt), np.ones_like(tt)])
    z = []
    for j in range(2):
        c, *_ = np.linalg.lstsq(basis, es[sel, j], rcond=None)
        z.append(complex(c[0], -c[1]))
    dphi = (np.angle(z[0]) - np.angle(z[1])) % (2 * math.pi)
    mm = round((k * (x2 - x1) - dphi) / (2 * math.pi))
    k_num = (dphi + 2 * math.pi * mm) / (x2 - x1)
    return (w / k_num) / (w / k) - 1.0, abs(z[0]) / a, abs(z[1]) / a


@pytest.mark.parametrize("kh, tol", [(1.0, 0.01), (2.0, 0.015), (3.0, 0.015)])
def test_phase_speed_against_airy_at_40_cells_per_wavelength(kh, tol):
    # Given sine waves at kh with alpha = 1.153, 40 cells per wavelength;
    # then the phase speed between two gauges is within 1 % of Airy at kh = 1 and
    # 1.5 % at kh = 2, 3 (acceptance; measured +0.29, -0.30, +0.31 %)
    err, _, _ = sine_run(kh)
    assert abs(err) <= tol


def test_shallow_water_alone_shows_its_phase_error():
    # Given the same kh = 1 waves without dispersion; then the shallow-water phase
    # speed is sqrt(kh/tanh(kh)) - 1 = +14.6 % too fast (measured +14.7 %)
    err, _, _ = sine_run(1.0, dispersion=False)
    assert abs(err - 0.1459) < 0.01


@pytest.mark.parametrize("per_wavelength", [40, 80])
def test_generated_amplitude_at_two_resolutions(per_wavelength):
    # Given a sine wave boundary at kh = 1 (dispersive, the model's own phase
    # speed in the incoming invariant); then the amplitude 4 wavelengths from the
    # generator is within 3 % of the target at both resolutions (acceptance;
    # measured 0.989 and 1.009; the rest is the scheme's damping, about 1 % per
    # wavelength at 40 cells per wavelength)
    _, a1, _ = sine_run(1.0, per_wavelength)
    assert abs(a1 - 1.0) <= 0.03


@pytest.mark.slow
@pytest.mark.parametrize("kh", [1.0, 2.0, 3.0])
def test_phase_speed_converges_to_the_models_relation(kh):
    # Given 40 and 80 cells per wavelength; then the measured error moves towards
    # the model's own error against Airy (measured: kh = 1: +0.29 -> -0.07 %,
    # model -0.16 %; kh = 2: -0.26 -> -1.09 %, model -0.78 %; kh = 3: +0.40 -> -0.81 %,
    # model -0.68 %)
    model = float(dispersion_relation(kh, 1.153)) / airy_phase_speed_ratio(kh) - 1
    e40, _, _ = sine_run(kh, 40)
    e80, _, _ = sine_run(kh, 80)
    assert abs(e80 - model) < abs(e40 - model)


def test_fipy_backend_assembles_the_same_operator():
    # Given a solitary wave over a bump between walls, stepped with the banded and
    # the FiPy assembly of the elliptic operator
    def make(solver):
        m = ShallowWater1D(-100, 200, 128, gravity=10, left=Wall(), right=Wall(),
                           bed=lambda x: -10 + 0.5 * np.exp(-((x - 50) / 20) ** 2),
                           dispersion=DispersionSGN(1.153, solver=solver))
        eta, u = ref.sgn_solitary(m.x, 2.1, 10, 0.0, g=10)
        m.set_state(-m.bed + eta, u)
        return m
    a, b = make("banded"), make("fipy")
    dt = a.max_dt()
    for _ in range(10):
        a.step(dt)
        b.step(dt)
    # Then the states agree to round-off (both are direct solves of the same
    # matrix: measured 1e-14 in h)
    assert np.max(np.abs(a.h - b.h)) < 1e-11
    assert np.max(np.abs(a.hu - b.hu)) < 1e-10


def test_lake_at_rest_with_dispersion_and_a_shoreline():
    # Given still water over a bumpy bed that emerges at a beach, with SGN on
    bed = lambda x: -0.5 + 0.2 * np.exp(-(x - 3) ** 2) + np.where(x > 7, (x - 7) * 0.3, 0)
    m = ShallowWater1D(0, 10, 200, bed=bed, left=Open(), right=Wall(),
                       dispersion=DispersionSGN(1.153))
    m.set_state(np.maximum(0.0 - m.bed, 0.0))
    while m.time < 5.0:
        m.step(min(m.max_dt(), 5.0 - m.time))
    wet = m.h > 0
    # Then it stays at rest to round-off (the source vanishes: eta_x = 0, u = 0,
    # and it is off next to dry cells; the project's 1e-10)
    assert np.max(np.abs(m.u)) <= 1e-10
    assert np.max(np.abs(m.eta[wet])) <= 1e-10
