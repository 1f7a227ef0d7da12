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
