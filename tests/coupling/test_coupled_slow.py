"""The coupled model's long validations (``python -m pytest -m slow tests/coupling``).

Each runs a shipped coupled scene through the one run loop, as
``wavecouple run`` does, and checks issue 6's acceptance figures.
"""
import pytest

from cases.analyses import coupled as CV
from cases.runloop import run_scene
from cases.scene import load_scene

pytestmark = pytest.mark.slow


def test_solitary_wave_crosses_the_interface_without_reflection():
    # Given the shipped coupled_solitary (a/h = 0.1, SPH dx = 1 cm, settled 1 s, its coupled
    # side read by the particles' volume, unfiltered), the same scene without the wave, and
    # the far field alone over the whole channel (about 4 minutes on one core)
    r = CV.solitary()
    # Then the wave reflected at the interface, seen 1.5 m out in the far field after the
    # incident wave has passed, is <= 3 % of the incident amplitude (issue 6; DualSPHysics'
    # open boundaries reach < 5 %, Verbrugghe et al. 2019; measured 2.2 %)
    assert r["reflected_raw"] <= 0.03, r
    # and the depth on the two sides of the interface agrees while the wave crosses:
    # RMS(h_SPH - h_far) <= 0.5 dx and <= 5 % of the wave height (measured 0.060 dx, 4.0 %)
    assert r["rms_over_dx"] <= 0.5 and r["rms_over_a"] <= 0.05, r


def test_flagship_runup_against_the_laboratory(tmp_path):
    # Given the flagship: a solitary wave H/d = 0.3 from the SGN far field, breaking
    # and running up the 1:19.85 beach in SPH (about 2.5 minutes on one core)
    s = run_scene(load_scene("flagship_solitary_breaking"), tmp_path, progress=False)
    assert s["status"] == "completed", s["reason"]
    # Then the maximum runup is within 10 % of the laboratory R/d (NTHMP's criterion
    # for laboratory data; the flagship's figures and their spread over lattice
    # perturbations are in the validation records flagship and flagship_ensemble)
    err = s["error"]
    assert abs(err["relative_error"]) <= 0.10, err
    # and the ledger across the interface closes within 0.5 % of the gross
    # interface throughput and a few particle volumes (issue 6; measured 0.07 %, 0.97
    # particle volume: the exchange lag; the SPH buffer's write-off, 11 particle volumes,
    # is refluxed into the far field, without which the defect was 0.81 %)
    led = s["ledger"]["coupled"]
    dx2 = 0.005 ** 2
    assert abs(led["defect"]) <= 0.005 * led["interface_throughput"] + 4 * dx2, led
    # and the coupling itself (exchange, sampling) costs <= 10 % of the SPH time
    ov = s["coupling_overhead"]
    assert (ov["exchange"] + ov["sampling"]) <= 0.10 * ov["near_steps"], ov
    assert ov["substeps_per_step"] > 5


def test_nonbreaking_runup_against_the_analytic_value(tmp_path):
    # Given the same beach at H/d = 0.0185 (d = 1 m), the wave carried by the shallow-water far
    # field (the analytic value's equations) and handed to SPH (dx = 3 mm) at a still depth of
    # 0.05 m (about 20 minutes on one core)
    s = run_scene(load_scene("coupled_runup_nonbreaking"), tmp_path, progress=False)
    assert s["status"] == "completed", s["reason"]
    # Then the maximum runup is within 5 % of 2.831 sqrt(cot beta) (H/d)^(5/4) d (issue 6;
    # measured -3.1 %; with an SGN far field, whose dispersion the analytic value leaves
    # out, -5.7 %; the SPH film's tip converges with dx)
    err = s["error"]
    assert abs(err["runup_relative_error"]) <= 0.05, err
    # and the particles' film (five within 3 dx) reaches as high within the same 5 % (measured
    # -3.5 %; with an SGN far field -6.2 %)
    assert abs(s["runup_by_rule"]["film"]["max"] / err["runup_exact"] - 1.0) <= 0.05, s
