"""A far field that starts dry and fills from its sides: the discharge enters from the first step."""
import pytest

from cases.runloop import run_scene
from cases.scene import load_scene


def test_a_discharge_into_a_dry_channel_enters_at_its_rate(tmp_path):
    # Given the talk's bump channel dry at t = 0 (still level below the bed), fed by its
    # discharge side (q = 0.18 m^2/s) and its level side (0.33 m) for 2 s
    scene = load_scene("bump_talk_shock", [("initial.level", -0.1), ("duration", 2.0),
                                           ("output.every", 0.5)])
    s = run_scene(scene, tmp_path / "run", progress=False)
    # Then it completes, the inlet has let in q t (the discharge side imposes q whatever the
    # depth inside; within 1 %: the first steps, before the inflow's front leaves the first cell)
    assert s["status"] == "completed", s["reason"]
    led = s["ledger"]["farfield"]
    assert led["inflow"]["left"] == pytest.approx(0.18 * 2.0, rel=0.01)
    # and the water that came in is all there: the ledger balances to round-off
    assert led["volume_start"] == 0.0 and abs(led["defect"]) < 1e-12 * led["volume_end"]


def test_a_ramped_discharge_lets_in_half_its_rate_over_the_ramp(tmp_path):
    # Given the talk's bump channel (wet) whose discharge side ramps q = 0.18 m^2/s up over 1 s
    scene = load_scene("bump_talk_shock", [("farfield.left", {"type": "discharge", "q": 0.18, "ramp": 1.0}),
                                           ("duration", 1.0), ("output.every", 0.5)])
    s = run_scene(scene, tmp_path / "run", progress=False)
    # Then over the ramp it has let in q T / 2, the integral of (1 - cos(pi t / T)) / 2
    # (to the time step's quadrature: 0.1 %)
    assert s["ledger"]["farfield"]["inflow"]["left"] == pytest.approx(0.18 * 0.5, rel=1e-3)


def test_the_near_fields_discharge_side_ramps_as_the_far_fields():
    # Given the same ramped discharge in the far field's data and in an SPH side's
    import math
    from sph import openbc as OB
    from waves1d import kernels as FK
    from waves1d.terms import Discharge
    p = Discharge(0.25, ramp=4.0).parameters(-1.0, 0.0, 0.0, 0.5, 0.0, 9.81)
    for t in (0.0, 1.0, 2.0, 3.9, 5.0):
        # Then both give the boundary state of q (1 - cos(pi t / 4)) / 2, by either method
        r = 0.5 * (1.0 - math.cos(math.pi * t / 4.0)) if t < 4.0 else 1.0
        near = OB.boundary_state(OB.DISCHARGE, OB.RIEMANN, -1.0, 0.5, 0.1, 0.0, p, t, 9.81)
        assert near == FK.boundary_state(FK.DISCHARGE, -1.0, 0.5, 0.1, 0.0, p, t, 9.81)
        assert near[0] * near[1] == pytest.approx(0.25 * r, rel=1e-12, abs=1e-15)
        imposed = OB.boundary_state(OB.DISCHARGE, OB.IMPOSED, -1.0, 0.5, 0.1, 0.0, p, t, 9.81)
        assert imposed[1] == pytest.approx(0.25 * r / 0.5, rel=1e-12, abs=1e-15)
