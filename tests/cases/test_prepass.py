"""The far field's pre-pass: where waves break, whether a near field is needed, where it goes.

References: the laboratory break point of Hansen & Svendsen (1979) test 031041
(the largest measured wave height, x = 9.15 m), Synolakis's (1987) runup law
for non-breaking solitary waves, R/d = 2.831 sqrt(cot beta) (H/d)^(5/4), and
the hand-placed interface of the flagship (x = -1.5 m, 0.2 m seaward of where
its wave reaches H/d = 0.8).
"""
import math
import subprocess
import sys

import numpy as np
import pytest

from cases import prepass
from cases.references import load_hansen_svendsen
from cases.scene import SceneError, load_scene


def _prepass(name):
    scene = load_scene(name)
    pp = prepass.run_prepass(scene.raw, name=name)
    return scene, pp, prepass.suggest(pp, scene.raw, 15.0)


def synolakis_runup(h_over_d, cot_beta):
    return 2.831 * math.sqrt(cot_beta) * h_over_d ** 1.25


def test_flagship_breaks_on_the_beach_and_the_region_starts_where_the_hand_put_it():
    scene, pp, s = _prepass("flagship_solitary_breaking")
    b = pp.breaking
    # the break point: where the crest first reaches the breaking index (one cell of 5 mm),
    # on the beach (still depth under the offshore 0.15 m), seaward of where the switch fires
    i = int(np.argmin(np.abs(pp.x - b["x"])))
    assert b["H_over_d"] == pytest.approx(prepass.BREAKING_INDEX, abs=0.01)
    assert pp.height[i - 1] / pp.depth[i - 1] < prepass.BREAKING_INDEX
    assert 0.0 < b["depth"] < 0.15 and b["x"] < b["switch_x"]
    # the suggested interface within 0.25 m of the shipped scene's (the acceptance)
    assert s["near_field"] and abs(s["x"][0] - scene.farfield.x[1]) < 0.25
    assert s["x"][1] == pytest.approx(scene.nearfield["x"][1])
    # whole particle columns between the two ends
    n = (s["x"][1] - s["x"][0]) / 0.005
    assert abs(n - round(n)) < 1e-6
    assert s["particles"] > 1000


def test_hansen_svendsen_region_starts_seaward_of_the_laboratory_break_point():
    _, pp, s = _prepass("coupled_breaking_slope")
    x, height, _ = load_hansen_svendsen("031041")
    x_break_lab = float(x[np.argmax(height)])  # 9.15 m
    assert pp.breaking and s["near_field"]
    assert s["x"][0] < x_break_lab
    # and the far field's own break lies within 1 m of the laboratory's
    assert abs(pp.breaking["switch_x"] - x_break_lab) < 1.0


@pytest.mark.parametrize("name, h_over_d", [("solitary_runup_bp1", 0.019),
                                             ("coupled_runup_nonbreaking", 0.0185)])
def test_non_breaking_runup_needs_no_near_field_and_the_far_field_runs_up_as_synolakis(name, h_over_d):
    _, pp, s = _prepass(name)
    assert not s["near_field"] and pp.breaking == {}
    assert "no near field needed" in s["reason"]
    # d = 1 m on the 1:19.85 beach; the acceptance: within 5 % of the analytic runup
    assert pp.runup / synolakis_runup(h_over_d, 19.85) - 1.0 == pytest.approx(0.0, abs=0.05)


def test_regular_waves_on_a_flat_bed_need_no_near_field():
    _, pp, s = _prepass("coupled_regular_waves")
    assert not s["near_field"] and "no near field needed" in s["reason"]
    assert not math.isfinite(pp.shoreline_x)  # and no runup is claimed


def test_nearfield_x_auto_places_the_interface_and_records_why():
    scene = load_scene("flagship_solitary_breaking", [("farfield.x", [-8.0, "auto"]),
                                                      ("nearfield.x", ["auto", 2.5])])
    hand = load_scene("flagship_solitary_breaking")
    x_i = scene.farfield.x[1]
    assert scene.nearfield["x"] == [x_i, 2.5]
    assert abs(x_i - hand.farfield.x[1]) < 0.25
    r = scene.region
    assert r["x"] == [x_i, 2.5] and "waves break at" in r["reason"]
    assert r["margin_depths"] == prepass.MARGIN_DEPTHS
    # the pre-pass costs a few seconds, under 5 % of the shipped coupled run (about 300 s)
    assert r["prepass_seconds"] < 60


def test_nearfield_x_auto_refuses_what_it_cannot_place():
    auto = [("nearfield.x", ["auto", 2.5])]
    with pytest.raises(SceneError, match=r'farfield\.x = \[-8\.0, -1\.5\]: with nearfield\.x = "auto"'):
        load_scene("flagship_solitary_breaking", auto)
    with pytest.raises(SceneError, match='nearfield.x = "auto": no near field needed'):
        load_scene("coupled_regular_waves", [("farfield.x", [-8.0, "auto"]), ("nearfield.x", ["auto", 3.0])])
    with pytest.raises(SceneError, match=r'nearfield\.x = \[1\.0, "auto"\]|nearfield\.x'):
        load_scene("flagship_solitary_breaking", [("farfield.x", [-8.0, "auto"]),
                                                  ("nearfield.x", [1.0, "auto"])])


def test_check_prints_the_table_along_x_and_the_suggestion():
    out = subprocess.run([sys.executable, "-m", "cases", "check", "solitary_runup_breaking"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "far-field pre-pass" in text and "| x (m) | still depth (m) |" in text
    assert "(breaks)" in text and "suggestion: waves break at x =" in text
    skipped = subprocess.run([sys.executable, "-m", "cases", "check", "solitary_runup_breaking",
                              "--no-prepass"], capture_output=True, text=True, timeout=300)
    assert skipped.returncode == 0 and "far-field pre-pass" not in skipped.stdout


def test_check_of_a_scene_the_pre_pass_placed_runs_the_pre_pass_once(monkeypatch, capsys):
    # Given the flagship with nearfield.x = ["auto", 2.5], When it is loaded and checked, Then
    # the pre-pass that placed the region is the one reported (one run, not two)
    from cases.cli import main
    runs = []
    real = prepass._run_prepass
    monkeypatch.setattr(prepass, "_run_prepass", lambda work, name: runs.append(name) or real(work, name))
    prepass._LAST.clear()
    assert main(["check", "flagship_solitary_breaking", "--set", 'farfield.x=[-8.0, "auto"]',
                 "--set", 'nearfield.x=["auto", 2.5]']) == 0
    assert "near field placed by the pre-pass" in capsys.readouterr().out
    assert len(runs) == 1
