"""An SPH open boundary through a change of regime during a run (the founding talk's Riemann
boundary chooses what it imposes by the inside state's regime: Froude number and flow direction).

A 2 m channel, 0.2 m deep, starts flowing towards the left at 0.3 m/s; the left side is a
discharge inlet q = 0.06 m^2/s (+0.3 m/s into the channel), the right a level outlet at 0.2 m.
The left boundary first sees water leaving (subcritical outflow) until the inlet's flow reaches
it, then inflow; the right one sees the reverse. Asserted after every step: the particle ledger
closes exactly (volume change = particles created minus deleted, dx^2 each, through each side),
and at the end each side has switched regime, as the flow has reversed.
"""
import numpy as np

from cases.build import build
from cases.scene import validate
from sph import openbc as OB
from sph import kernels as K

RAW = {"name": "regime", "duration": 1.5, "bed": {"points": [[0.0, 0.0], [2.0, 0.0]]},
       "initial": {"level": 0.2, "velocity": -0.3},
       "nearfield": {"x": [0.0, 2.0], "dx": 0.02, "left": {"type": "discharge", "q": 0.06},
                     "right": {"type": "level", "level": 0.2}},
       "output": {"every": 0.1, "gauges": []}}


def test_open_sides_switch_regime_with_the_flow_and_the_ledger_closes_across():
    scene = validate(RAW, "regime")
    m = build(scene)
    a = m.dx * m.dx
    d0 = m.diagnostics()
    P = m.particles
    n0, c0, del0 = P.count(K.FLUID) + P.count(K.BUFFER), P.created, P.deleted
    seq = {0: [], 1: []}
    while m.time < scene.duration - 1e-12:
        m.step(min(m.max_dt(), scene.duration - m.time))
        m.check()
        for s in (0, 1):
            seq[s].append(int(m.sides.regime[s]))
        d = m.diagnostics()
        # the volume changed by exactly what crossed each side, particle by particle
        crossed = (d["inflow_left"] - d0["inflow_left"]) + (d["inflow_right"] - d0["inflow_right"])
        assert abs((d["volume"] - d0["volume"]) - crossed) <= 1e-12 * d0["volume"]
        # and no particle appears or vanishes but by the buffers' creation and deletion
        P = m.particles
        assert P.count(K.FLUID) + P.count(K.BUFFER) - n0 == (P.created - c0) - (P.deleted - del0)
    out, inn = OB.REGIME_NAMES.index("subcritical outflow"), OB.REGIME_NAMES.index("subcritical inflow")
    # the left side starts with water leaving and ends with the inlet's flow entering; the right
    # the reverse: each switched during the run
    assert seq[0][0] == out and seq[0][-1] == inn, (seq[0][0], seq[0][-1])
    assert seq[1][0] == inn and seq[1][-1] == out, (seq[1][0], seq[1][-1])
    # switching settles: a few flips at most while the flow reverses, not a chatter every step
    flips = [int(np.count_nonzero(np.diff(seq[s]))) for s in (0, 1)]
    assert 1 <= flips[0] <= 10 and 1 <= flips[1] <= 10, flips
    # the run's regime report counts both regimes on each side
    reg = m.regimes()
    assert set(reg["left"]) == set(reg["right"]) == {"subcritical inflow", "subcritical outflow"}
