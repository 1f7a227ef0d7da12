"""Headline far-field scenes against their references (the acceptance figures of the foundation).

Each test runs a shipped scene through the same run loop as ``wavecouple run``
and reads the error that ``cases.validation`` writes into the summary.
Tolerances are the project's acceptance figures; where they come from is said
at each test (published figures of TELEMAC, CelerisAi, SWASHES).
"""
import json
import math

import numpy as np
import pytest

from cases import references as ref
from cases.build import build
from cases.runloop import run_scene
from cases.scene import SceneError, load_scene, shipped_scenes


def run(tmp_path, name, **overrides):
    scene = load_scene(name, list(overrides.items()))
    out = tmp_path / name
    summary = run_scene(scene, out, progress=False)
    assert summary["status"] == "completed", summary["reason"]
    return scene, summary


def test_goutal_subcritical_l1_and_second_order(tmp_path):
    # Given the subcritical bump at 250 and 500 cells (dx = 10 cm, 5 cm), run to a steady state
    _, s500 = run(tmp_path, "goutal_subcritical")
    _, s250 = run(tmp_path, "goutal_subcritical", **{"farfield.cells": 250})
    e500 = s500["error"]["L1_h"]
    e250 = s250["error"]["L1_h"]
    # Then L1(h) <= 0.1 mm at 500 cells (acceptance figure) and the error falls
    # at least 3x on halving dx (second order gives 4x; 3x leaves room for the
    # first-order bed kinks at the bump ends). Measured: 3.4e-5 -> 7.8e-6 m.
    assert e500 <= 1e-4
    assert e250 / e500 >= 3.0


def test_goutal_transcritical_l1(tmp_path):
    # Given the transcritical bump without shock at 500 cells; then L1(h) <= 0.2 mm (acceptance)
    _, s = run(tmp_path, "goutal_transcritical")
    assert s["error"]["L1_h"] <= 2e-4


def test_goutal_shock_l1_and_position(tmp_path):
    # Given the bump with a stationary shock at 500 cells
    _, s = run(tmp_path, "goutal_shock")
    err = s["error"]
    # Then L1(h) <= 0.5 mm with the jump included, and the jump lies within one
    # cell of the analytic 11.666 m (acceptance figures)
    assert err["L1_h"] <= 5e-4
    assert abs(err["shock_x_exact"] - 11.6656) < 2e-3
    assert abs(err["shock_offset_cells"]) <= 1.0


def test_talk_bump_subcritical_surface_dip(tmp_path):
    # Given the founding talk's 10 m channel (q = 0.25, outlet 0.5 m)
    scene, s = run(tmp_path, "bump_talk_subcritical")
    # Then the surface over the crest is about 0.469 m (the talk's figure, Bernoulli)
    import xarray as xr
    with xr.open_dataset(tmp_path / "bump_talk_subcritical" / "farfield.nc", decode_times=False) as ds:
        eta = ds["eta"].isel(time=-1).interp(x=5.0).item()
    exact = float(ref.bump_steady(np.array([5.0]), 0.25, 0.5, center=5.0, x_end=10.0)[0]) + 0.2
    assert abs(exact - 0.469) < 1e-3
    assert abs(eta - exact) < 5e-4  # about 1e-4 m measured at dx = 5 cm
    assert s["error"]["L1_h"] <= 1e-4


def test_talk_bump_shock_position(tmp_path):
    # Given the talk's channel with the stationary shock (q = 0.18, outlet 0.33 m)
    _, s = run(tmp_path, "bump_talk_shock")
    # Then the jump is within one cell of x = 6.666 m
    assert abs(s["error"]["shock_x_exact"] - 6.6656) < 2e-3
    assert abs(s["error"]["shock_offset_cells"]) <= 1.0


def test_ritter_l1_volume_positivity(tmp_path):
    # Given Ritter's dam break at dx = 5 cm, t = 1.2 s
    _, s = run(tmp_path, "dam_break_ritter")
    led = s["ledger"]["farfield"]
    # Then L1(h) <= 2 mm (acceptance; TELEMAC publishes 7.2 mm), the volume is
    # constant to 1e-12 (walls: no flux), and no stage ever produced a depth below
    # round-off before clipping (so h >= 0 in every stage, not only in the output)
    assert s["error"]["L1_h"] <= 2e-3
    assert abs(led["volume_end"] - led["volume_start"]) <= 1e-12 * led["volume_start"]
    assert led["most_negative_stage_depth"] >= -1e-12
    assert abs(led["clipped_roundoff"]) <= 1e-12 * led["volume_start"]


def test_stoker_l1(tmp_path):
    # Given Stoker's wet dam break (h_r/h_l = 0.2) at dx = 5 cm, t = 1.5 s
    _, s = run(tmp_path, "dam_break_stoker")
    # Then L1(h) <= 1.5 mm (acceptance; CelerisAi publishes 1.85 mm)
    assert s["error"]["L1_h"] <= 1.5e-3


def test_lake_at_rest_with_island(tmp_path):
    # Given still water around a dry island and against a beach, for 20 s
    _, s = run(tmp_path, "lake_at_rest_island")
    # Then |u| and |eta - level| stay <= 1e-10 (acceptance; round-off is ~1e-15)
    assert s["error"]["max_abs_u"] <= 1e-10
    assert s["error"]["max_abs_eta_minus_level"] <= 1e-10


def test_bp1_runup(tmp_path):
    # Given NTHMP BP1 (H/d = 0.019 on a 1:19.85 beach), shoreline where h > 1 mm
    _, s = run(tmp_path, "solitary_runup_bp1")
    # Then the maximum runup is within 5 % of the analytic 0.091 d (acceptance)
    assert abs(s["runup_max"] / 0.091 - 1.0) <= 0.05
    assert abs(s["error"]["runup_relative_error"]) <= 0.05


def test_bp1_profiles_against_analytic(tmp_path):
    # Given BP1, compare the surface at t/tau = 35..70 with the analytic profiles
    try:
        prof = ref.load_bp1_profiles()
    except FileNotFoundError:
        pytest.skip("shared data not available")
    # snapshots every 5 tau, tau = sqrt(d/g)
    tau = math.sqrt(1.0 / 9.81)
    scene = load_scene("solitary_runup_bp1", [("output.every", 5 * tau), ("duration", 70 * tau)])
    s = run_scene(scene, tmp_path / "bp1", progress=False)
    import xarray as xr
    with xr.open_dataset(tmp_path / "bp1" / "farfield.nc", decode_times=False) as ds:
        errs = []
        for k, tt in enumerate(prof["t_over_tau"]):
            snap = ds.isel(time=int(round(tt / 5)))
            assert abs(float(snap["time"]) / tau - tt) < 1e-6
            x_ref = -prof["x_over_d"]  # reference: shoreline 0, seaward +; here seaward is -x
            eta_ref = prof["eta_over_d"][k]
            eta = np.interp(x_ref, ds["x"].values, snap["eta"].values)
            h = np.interp(x_ref, ds["x"].values, snap["h"].values)
            ok = np.isfinite(eta_ref) & (h > 1e-3) & (x_ref < -0.5)
            errs.append(np.max(np.abs(eta[ok] - eta_ref[ok])))
    # Then offshore of the swash zone the surface matches the analytic solution
    # to within 15 % of the wave height at every time (measured 2 to 4 %, 8 % at
    # t/tau = 70 during the rundown:
    # the SGN initial wave and the linear theory of the reference differ a little)
    print('BP1 max |eta - analytic| / H per profile:', [round(e / 0.019, 3) for e in errs])
    assert max(errs) <= 0.15 * 0.019


def test_open_domain_ledger_closes(tmp_path):
    # Given the subcritical bump (discharge in, level out) over a shortened run
    _, s = run(tmp_path, "goutal_subcritical", duration=20.0)
    led = s["ledger"]["farfield"]
    # Then volume change minus net boundary inflow is <= 1e-10 relative (acceptance)
    assert abs(led["defect_relative"]) <= 1e-10
    assert led["inflow"]["left"] > 0


@pytest.mark.parametrize("name", shipped_scenes())
def test_every_shipped_scene_runs_coarse(tmp_path, name):
    # Given any shipped far-field scene at a coarse resolution for a short time
    scene = load_scene(name)
    if scene.farfield is None:
        pytest.skip("near-field scene: run by tests/sph")
    cells = max(40, scene.farfield.cells // 8)
    scene = load_scene(name, [("farfield.cells", cells), ("duration", min(scene.duration, 2.0)),
                              ("output.every", min(scene.duration, 2.0) / 4)])
    s = run_scene(scene, tmp_path / name, progress=False)
    # Then it completes with a closed ledger and finite output
    assert s["status"] == "completed", s["reason"]
    assert abs(s["ledger"]["farfield"]["defect_relative"]) <= 1e-10
    assert (tmp_path / name / "summary.json").exists()
    json.loads((tmp_path / name / "summary.json").read_text())


def test_bar_dispersive_model_follows_the_gauges_where_shallow_water_fails(tmp_path):
    # Given the Beji & Battjes bar with SGN (alpha = 1.153) and without dispersion
    _, sgn = run(tmp_path, "bar_beji_battjes")
    from cases.scene import UNSET
    scene = load_scene("bar_beji_battjes", [("farfield.dispersion", UNSET)])
    swe = run_scene(scene, tmp_path / "bar_swe", progress=False)
    a = sgn["error"]["gauges"]
    b = swe["error"]["gauges"]
    table = {n: (round(a[n]["rms_over_H"], 3), round(b[n]["rms_over_H"], 3)) for n in a}
    print("RMS / H (SGN, SWE):", table)
    # Then behind the bar (WG8-WG11), where the released higher harmonics travel at
    # their own phase speeds, SGN's error is below shallow water's at every gauge,
    # and at most 20 % of the incident height everywhere (measured SGN 0.04-0.19,
    # SWE 0.13-0.34 of H)
    for n in ("WG8", "WG9", "WG10", "WG11"):
        assert a[n]["rms_over_H"] < b[n]["rms_over_H"]
    assert max(v["rms_over_H"] for v in a.values()) <= 0.20
    assert sum(b[n]["rms_over_H"] for n in ("WG8", "WG9", "WG10")) > \
        1.8 * sum(a[n]["rms_over_H"] for n in ("WG8", "WG9", "WG10"))


def test_breaking_solitary_runup_is_stable(tmp_path):
    # Given a solitary wave H/d = 0.3 breaking on the 1:19.85 beach (SGN + switch),
    # without friction: the hardest variant (a thin swash tongue climbs the beach)
    from cases.scene import UNSET
    _, s = run(tmp_path, "solitary_runup_breaking", **{"farfield.friction": UNSET})
    led = s["ledger"]["farfield"]
    # Then the run completes with h >= 0 in every stage (no depth below round-off
    # before clipping), a closed volume ledger and finite output
    assert led["most_negative_stage_depth"] >= -1e-12
    assert abs(led["defect_relative"]) <= 1e-10
    import xarray as xr
    with xr.open_dataset(tmp_path / "solitary_runup_breaking" / "farfield.nc", decode_times=False) as ds:
        assert np.all(np.isfinite(ds["h"].values)) and float(ds["h"].min()) >= 0.0
    # and with the scene's Manning n = 0.01 the maximum runup is near the
    # laboratory R/d (0.535 for the three nearest runs; measured 0.526 with the
    # 1 mm wet depth; without friction the swash tongue climbs to R/d = 0.85)
    _, f = run(tmp_path, "solitary_runup_breaking")
    assert abs(f["error"]["relative_error"]) <= 0.2
    assert s["error"]["R_over_d"] > f["error"]["R_over_d"]


def test_effects_report_names_what_a_scene_lacks(tmp_path):
    # Given the kh = 1 dispersion scene without its dispersive term
    from cases.effects import report
    from cases.scene import UNSET
    scene = load_scene("dispersion_kh1", [("farfield.dispersion", UNSET)])
    text = "\n".join(report(scene, build(scene)))
    # Then the report gives kh and the shallow-water phase error (14.6 % at kh = 1)
    # and says the term is lacking
    assert "kh = 1" in text and "14.6 % too fast" in text
    assert "LACKING" in text
    # and for the breaking beach it sees breaking and the switch
    scene = load_scene("solitary_runup_breaking")
    text = "\n".join(report(scene, build(scene)))
    assert "breaks on the beach" in text and "switch present" in text


def test_sph_dam_break_front_against_koshizuka_oka(tmp_path):
    # Given the SPH collapse of a water column at a coarse dx = 4 cm (1,250 particles)
    _, s = run(tmp_path, "sph_dam_break", **{"nearfield.dx": 0.04, "output.every": 0.01})
    err = s["error"]
    print("front vs K&O:", {k: round(v, 4) for k, v in err.items() if isinstance(v, float)})
    # Then the surge front follows Koshizuka & Oka's MPS solution within 5 % over the
    # measured range (measured 3.4 %); against their experiment it runs ahead
    # (measured up to 21 %: the open issue of the near field, reported, not asserted)
    assert err["front_max_relative_error_mps"] <= 0.05


def test_nearfield_effects_report_checks_sound_speed_and_viscosity():
    # Given the SPH dam break (column 2 m high on a dry bed: Ritter's front 2 sqrt(g H) = 8.86 m/s)
    from cases.effects import report
    scene = load_scene("sph_dam_break", [("nearfield.dx", 0.1)])
    text = "\n".join(report(scene, build(scene)))
    # Then the report names the largest expected speed, the c0 ratio (the derived c0 is exactly
    # 10 u_max), and the numerical viscosity alpha c0 h / 8 against water's (alpha = 0.01, the
    # default, c0 = 88.6, h = 1.3 dx = 0.13: 0.0144 m^2/s)
    assert "8.86 m/s" in text and "weakly compressible" in text
    assert "alpha c0 h / 8 = 0.0144" in text
    # and a sound speed below 10 u_max is called too low, with the value to set
    scene = load_scene("sph_dam_break", [("nearfield.dx", 0.1), ("nearfield.sound_speed", 60.0)])
    text = "\n".join(report(scene, build(scene)))
    assert "TOO LOW" in text and "sound_speed >= 88.6" in text
    # and one under 5 u_max (Mach > 0.2) is refused before anything is built, naming the key
    scene = load_scene("sph_dam_break", [("nearfield.dx", 0.1), ("nearfield.sound_speed", 40.0)])
    with pytest.raises(SceneError, match=r"nearfield.sound_speed = 40: under 5 x .* 8.86 m/s"):
        build(scene)


def test_hansen_svendsen_far_field_brings_the_laboratory_wave_to_the_interface():
    # Given the shipped Hansen & Svendsen scene's far field on its own, its landward end cut
    # open at the interface (x = 7.0 m: no beach, nothing reflected), run 45 s (the wave train
    # is steady at the interface from ~20 s), H over the last 10 periods at the laboratory's
    # gauges seaward of the interface
    from cases.build import build_farfield
    from cases.scene import UNSET
    data = np.loadtxt(ref.data_file("breaking_slope_hansen_svendsen_1979/ht_setup_031041.txt"))
    xs, H_lab = data[data[:, 0] < 7.0, 0], data[data[:, 0] < 7.0, 1]
    scene = load_scene("coupled_breaking_slope", [("nearfield", UNSET),
                                                  ("farfield.right", {"type": "open"}),
                                                  ("output.gauges", [])])
    model = build_farfield(scene)
    T, t_end = 3.33, 45.0
    ts, es = [], []
    while model.time < t_end - 1e-9:
        model.step(min(model.max_dt(), t_end - model.time))
        if model.time > t_end - 10 * T - 0.1:
            ts.append(model.time)
            es.append(model.eta_at(xs))
    t, e = np.array(ts), np.array(es)
    H = np.mean([np.ptp(e[(t > t_end - (p + 1) * T) & (t <= t_end - p * T)], axis=0)
                 for p in range(10)], axis=0)
    err = H / H_lab - 1.0
    first = xs < 2.0
    # Then over the first 2 m of the slope (8 gauges, still depth 0.36-0.30 m) the generated
    # wave's mean H is the laboratory's within 1.5 % (the scene's amplitude is set to it: the
    # laboratory's H swings by +-2.5 % from gauge to gauge there, its toe gauge 0.0411 m the
    # highest; measured +0.1 %, and +3.7 % with the toe's H = 0.041 m generated instead)
    assert abs(err[first].mean()) < 0.015, err[first]
    # and the SGN far field shoals it as the laboratory measured up to the interface: mean H
    # over the 16 gauges at 2.2-6.8 m (still depth 0.30-0.16 m, H / h up to 0.34) within 3 %
    # (measured +1.4 %; single gauges -3 ... +7 %, the wave's free harmonics beating against
    # the bound ones as along the laboratory's gauges), every gauge within 10 %
    assert abs(err[~first].mean()) < 0.03, err[~first]
    assert np.all(np.abs(err) < 0.10), err
