"""The Riemann invariants and their sign conventions, stated once in coupling.invariants."""
import math

import numpy as np
import pytest

from coupling import invariants as inv
from waves1d import riemann as far

G = 9.81


@pytest.mark.parametrize("h, u", [(1.0, 0.0), (0.3, 1.2), (2.0, -0.7), (0.05, 3.0)])
def test_round_trip(h, u):
    # Given a state; then (h, u) -> (R+, R-) -> (h, u) to round-off
    rp, rm = inv.riemann_invariants(h, u, G)
    assert rp - rm == pytest.approx(4 * math.sqrt(G * h), rel=1e-14)
    h2, u2 = inv.state_from_invariants(rp, rm, G)
    assert h2 == pytest.approx(h, rel=1e-13) and u2 == pytest.approx(u, abs=1e-14)


def test_dry_state():
    # Given R+ <= R-; then the state is dry
    assert inv.state_from_invariants(1.0, 2.0, G)[0] == 0.0


@pytest.mark.parametrize("side", [-1, 1])
@pytest.mark.parametrize("h, u", [(1.0, 0.4), (0.5, -0.9), (0.2, 2.5)])
def test_far_field_kernels_use_the_same_conventions(side, h, u):
    # Given the far-field kernel helpers (outward frame, numba) and these definitions;
    # then the outward pair, its inverse and the regime agree exactly
    rp, rm = inv.riemann_invariants(h, u, G)
    w_out, w_in = inv.outward(rp, rm, side)
    k_out, k_in = far.invariants(h, side * u, G)
    assert (k_out, k_in) == pytest.approx((w_out, w_in), abs=1e-14)
    hb, unb = far.state_from_invariants(w_out, w_in, G)
    assert hb == pytest.approx(h, rel=1e-13) and side * unb == pytest.approx(u, abs=1e-14)
    assert far.regime(h, side * u, G) == inv.regime(h, u, G, side)
    assert inv.from_outward(*inv.outward(rp, rm, side), side) == pytest.approx((rp, rm))


def test_regimes_follow_the_talks_table():
    # Given a right-hand side (outward +x): flow towards +x leaves, towards -x enters
    assert inv.regime(1.0, 0.5, G, +1) == inv.SUBCRITICAL_OUTFLOW
    assert inv.regime(1.0, -0.5, G, +1) == inv.SUBCRITICAL_INFLOW
    assert inv.regime(0.1, 2.0, G, +1) == inv.SUPERCRITICAL_OUTFLOW
    assert inv.regime(0.1, -2.0, G, +1) == inv.SUPERCRITICAL_INFLOW
    # and on a left-hand side the same flows are mirrored
    assert inv.regime(1.0, 0.5, G, -1) == inv.SUBCRITICAL_INFLOW
    assert inv.regime(0.1, -2.0, G, -1) == inv.SUPERCRITICAL_OUTFLOW
    assert inv.froude(1.0, math.sqrt(G), G) == pytest.approx(1.0)


@pytest.mark.parametrize("side", [-1, 1])
@pytest.mark.parametrize("h, u", [(1.0, 0.4), (0.5, -0.9), (0.2, 2.5), (0.3, -2.2)])
def test_near_field_open_boundary_helpers_use_the_same_conventions(side, h, u):
    # Given the near field's numba helpers (sph.openbc, outward frame) and these definitions;
    # then the outward pair, its inverse and the regime agree exactly
    from sph import openbc as near
    rp, rm = inv.riemann_invariants(h, u, G)
    w_out, w_in = inv.outward(rp, rm, side)
    assert near.invariants(h, side * u, G) == pytest.approx((w_out, w_in), abs=1e-14)
    hb, unb = near.state_from_invariants(w_out, w_in, G)
    assert hb == pytest.approx(h, rel=1e-13) and side * unb == pytest.approx(u, abs=1e-14)
    assert near.regime(h, side * u, G) == inv.regime(h, u, G, side)
    assert near.REGIME_NAMES == inv.REGIMES


@pytest.mark.parametrize("side", [-1.0, 1.0])
@pytest.mark.parametrize("inside, outside", [
    ((0.15, 0.02), (0.16, 0.05)),     # subcritical, wave coming in
    ((0.15, -0.3), (0.14, -0.2)),     # subcritical, the other direction
    ((0.05, 2.0), (0.06, 1.8)),       # supercritical towards +x
    ((0.05, -2.0), (0.06, -1.8)),     # supercritical towards -x
])
def test_coupled_sides_of_both_models_build_the_same_boundary_state(side, inside, outside):
    # Given the same inside state and the same outside state at a coupled side of the
    # far field (waves1d EXTERNAL) and of the near field (sph EXTERNAL), the outside
    # passed as the coupler passes it (its entering invariant in the outward frame);
    # then both build the same boundary state and regime: h and u agree at the interface
    from sph import openbc as near
    from waves1d import kernels as fk
    from waves1d.layout import EXTERNAL as FAR_EXTERNAL
    h_o, u_o = outside
    rp, rm = inv.riemann_invariants(h_o, u_o, G)
    _, w_in = inv.outward(rp, rm, side)
    p_far = np.zeros(fk.N_PARAMS)
    p_far[:3] = w_in, h_o, u_o
    p_near = np.zeros(near.N_PARAMS)
    p_near[:3] = w_in, h_o, u_o
    f = fk.boundary_state(FAR_EXTERNAL, side, inside[0], inside[1], 0.0, p_far, 0.0, G)
    n = near.boundary_state(near.EXTERNAL, near.RIEMANN, side, inside[0], inside[1], 0.0, p_near,
                            0.0, G)
    assert n == pytest.approx(f, rel=1e-13, abs=1e-14)
    # and the state is the talk's: subcritical takes one invariant from each side,
    # supercritical inflow the outside state whole, supercritical outflow the inside
    reg = inv.regime(inside[0], inside[1], G, side)
    if reg == inv.SUPERCRITICAL_INFLOW:
        assert n[:2] == pytest.approx(outside)
    elif reg == inv.SUPERCRITICAL_OUTFLOW:
        assert n[:2] == pytest.approx(inside)
    else:
        w_out, _ = inv.outward(*inv.riemann_invariants(*inside, G), side)
        hb, ub = inv.state_from_invariants(*inv.from_outward(w_out, w_in, side), G)
        assert n[:2] == pytest.approx((hb, ub), rel=1e-12)
