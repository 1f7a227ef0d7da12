"""Tests of the ``wavecouple`` command line (cases.cli), in-process and as ``python -m cases``.

Exit status: 0 success, 1 a run that failed or was interrupted, 2 invalid
input with a one-line message ``wavecouple: error: ...`` naming the key and no
traceback. Scenes are tiny (50-100 cells, under a second of simulated time).
Given / When / Then. About 10 s, most of it in the two subprocesses.
"""
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import cases.runloop
from cases.build import build
from cases.cli import main
from cases.scene import shipped_scenes
from _helpers import assert_clean_error

TINY = """\
# A dam break in a closed 10 m basin.
description = "tiny dam break for the CLI tests"
duration = 0.3

[initial]
level = 1.0
dam = {{x = 5.0, left_level = 1.0, right_level = 0.5}}

[farfield]
x = [0.0, 10.0]
cells = 100
left = {{type = "wall"}}
right = {{type = "wall"}}

[output]
every = 0.1
{gauges}
"""


def write_scene(tmp_path, name="tiny", gauges=(2.05, 7.0)):
    p = tmp_path / f"{name}.toml"
    g = f"gauges = [{', '.join(map(str, gauges))}]" if gauges else ""
    p.write_text(TINY.format(gauges=g))
    return p


def bad_scene(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(TINY.format(gauges="").replace("cells = 100", "cells = 2"))
    return p


# ---------------------------------------------------------------------------
# run
# ---------------------------------------------------------------------------

def test_run_writes_the_run_folder(tmp_path, capsys):
    # Given a tiny scene with gauges
    scene = write_scene(tmp_path)
    out = tmp_path / "run"
    # When it is run
    rc = main(["run", str(scene), "--out", str(out), "--no-progress"])
    # Then it exits 0, says it completed, and writes farfield.nc, gauges.nc, summary.json
    assert rc == 0
    captured = capsys.readouterr()
    assert "tiny: completed" in captured.out
    assert "ledger" in captured.out
    assert (out / "farfield.nc").is_file()
    assert (out / "gauges.nc").is_file()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["name"] == "tiny" and summary["status"] == "completed"
    # and nothing a model of the scene does not have
    assert not (out / "nearfield.nc").exists()


def test_run_without_gauges_writes_no_gauge_file(tmp_path):
    # Given a tiny scene without gauges
    scene = write_scene(tmp_path, gauges=())
    out = tmp_path / "run"
    # When run, Then there is no gauges.nc but the other files are there
    assert main(["run", str(scene), "--out", str(out), "--no-progress"]) == 0
    assert (out / "farfield.nc").is_file() and (out / "summary.json").is_file()
    assert not (out / "gauges.nc").exists()


def test_run_defaults_to_runs_name(tmp_path, monkeypatch):
    # Given a working directory and no --out
    scene = write_scene(tmp_path)
    monkeypatch.chdir(tmp_path)
    # When run, Then the folder is runs/NAME
    assert main(["run", str(scene), "--no-progress"]) == 0
    assert (tmp_path / "runs" / "tiny" / "summary.json").is_file()


def test_run_of_a_shipped_scene_with_coarse_overrides(tmp_path, monkeypatch):
    # Given the shipped lake at rest, made short and coarse with --set
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "lake"
    # When run by name
    rc = main(["run", "lake_at_rest_island", "--out", str(out), "--no-progress",
               "--set", "duration=1.0", "--set", "farfield.cells=100"])
    # Then it completes with the overrides applied
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["name"] == "lake_at_rest_island"
    assert summary["status"] == "completed"
    assert summary["duration"] == 1.0 and summary["time_reached"] == 1.0
    assert summary["models"]["farfield"]["cells"] == 100
    # the beach gives a shoreline, so a runup, and still water stays still
    assert "runup_max" in summary
    assert abs(summary["ledger"]["farfield"]["defect_relative"]) <= 1e-10
    assert (out / "gauges.nc").is_file()


def test_a_failed_run_exits_1_with_the_reason(tmp_path, capsys, monkeypatch):
    # Given a model that produces NaN at its third step
    def poisoned(scene):
        model = build(scene)
        step = model.step

        def bad_step(dt, *a):
            step(dt, *a)
            if model.steps == 3:
                model.q[0, 10] = math.nan
        model.step = bad_step
        return model
    monkeypatch.setattr(cases.runloop, "build", poisoned)
    scene = write_scene(tmp_path)
    # When it is run from the command line
    rc = main(["run", str(scene), "--out", str(tmp_path / "run"), "--no-progress"])
    # Then the exit status is 1 and stderr gives the reason, without a traceback
    assert rc == 1
    captured = capsys.readouterr()
    assert "tiny: failed" in captured.out
    assert "reason:" in captured.err and "blew up" in captured.err
    assert "Traceback" not in captured.err


# ---------------------------------------------------------------------------
# invalid input: exit status 2, one message, no traceback
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("command", ["run", "check"])
def test_an_invalid_scene_exits_2_naming_the_key(tmp_path, capsys, command):
    # Given a scene with farfield.cells = 2
    scene = bad_scene(tmp_path)
    # When run or checked
    rc = main([command, str(scene)] + (["--out", str(tmp_path / "o")] if command == "run" else []))
    # Then exit status 2 and the message names the key and what is allowed
    assert rc == 2
    assert_clean_error(capsys.readouterr(), "farfield.cells", ">= 4")
    assert not (tmp_path / "o" / "summary.json").exists()


def test_an_unknown_shipped_scene_exits_2(tmp_path, capsys, monkeypatch):
    # Given a name that is not a file nor a shipped scene
    monkeypatch.chdir(tmp_path)
    # When run, Then exit status 2, the message names it and lists the shipped scenes
    assert main(["run", "no_such_scene", "--no-progress"]) == 2
    assert_clean_error(capsys.readouterr(), "no_such_scene", "dam_break_ritter")
    assert not (tmp_path / "runs").exists()


def test_a_scene_that_is_not_toml_exits_2(tmp_path, capsys):
    # Given a file of garbage
    p = tmp_path / "garbage.toml"
    p.write_text("this is [not toml\n")
    # When checked, Then exit status 2 and the message says why
    assert main(["check", str(p)]) == 2
    assert_clean_error(capsys.readouterr(), "not valid TOML")


@pytest.mark.parametrize("override, fragment", [
    ("farfield.cells", "KEY=VALUE"),
    ("farfield.cells=3", "farfield.cells"),
    ("farfield.limiter=foo", "farfield.limiter"),
])
def test_an_invalid_override_exits_2(tmp_path, capsys, override, fragment):
    # Given a valid scene and a bad --set
    scene = write_scene(tmp_path)
    # When checked with it, Then exit status 2 and the message names it
    assert main(["check", str(scene), "--set", override]) == 2
    assert_clean_error(capsys.readouterr(), fragment)


def test_plot_of_a_missing_folder_exits_2(tmp_path, capsys):
    # Given a folder that does not exist, When plotted, Then exit status 2
    assert main(["plot", str(tmp_path / "nowhere")]) == 2
    assert_clean_error(capsys.readouterr(), "nowhere")


# ---------------------------------------------------------------------------
# check, plot, scenes
# ---------------------------------------------------------------------------

def test_check_prints_the_grid_and_the_effects_report(tmp_path, capsys):
    # Given a tiny scene
    scene = write_scene(tmp_path)
    # When checked
    rc = main(["check", str(scene)])
    # Then exit 0, and the grid, boundaries, gauges and the effects report are printed
    assert rc == 0
    out = capsys.readouterr().out
    assert "scene 'tiny'" in out and "is valid" in out
    assert "tiny dam break for the CLI tests" in out
    assert "x = [0, 10] m, 100 cells of 0.1 m" in out
    assert "left: wall; right: wall" in out
    assert "gauges at x = 2.05, 7 m" in out
    assert "effects this scene calls for:" in out
    assert "terms:" in out
    # and nothing is run
    assert not (tmp_path / "runs").exists()


def test_check_applies_overrides(tmp_path, capsys):
    # Given a tiny scene, When checked with --set farfield.cells=50
    assert main(["check", str(write_scene(tmp_path)), "--set", "farfield.cells=50"]) == 0
    # Then the grid printed is the overridden one
    assert "50 cells of 0.2 m" in capsys.readouterr().out


def test_plot_writes_pngs(tmp_path, capsys):
    # Given the run folder of a tiny scene with gauges
    out = tmp_path / "run"
    assert main(["run", str(write_scene(tmp_path)), "--out", str(out), "--no-progress"]) == 0
    capsys.readouterr()
    # When plotted
    rc = main(["plot", str(out)])
    # Then surface.png and gauges.png are written and their paths printed
    assert rc == 0
    printed = capsys.readouterr().out
    for png in ("surface.png", "gauges.png"):
        assert (out / png).is_file() and (out / png).stat().st_size > 1000
        assert png in printed
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_without_gauges_writes_no_gauge_plot(tmp_path):
    # Given a run without gauges, When plotted, Then surface.png but no gauges.png
    out = tmp_path / "run"
    assert main(["run", str(write_scene(tmp_path, gauges=())), "--out", str(out),
                 "--no-progress"]) == 0
    assert main(["plot", str(out)]) == 0
    assert (out / "surface.png").is_file()
    assert not (out / "gauges.png").exists()


def test_scenes_lists_the_shipped_scenes(capsys):
    # Given the shipped scenes, When listed
    assert main(["scenes"]) == 0
    lines = capsys.readouterr().out.splitlines()
    # Then each appears once at the start of a line, with its description
    names = [line.split()[0] for line in lines if line.strip()]
    assert names == shipped_scenes()
    assert "lake_at_rest_island" in names
    ritter = next(line for line in lines if line.startswith("dam_break_ritter"))
    assert "Ritter" in ritter


def test_no_command_is_a_usage_error(capsys):
    # Given no sub-command, When parsed, Then argparse exits 2
    with pytest.raises(SystemExit) as info:
        main([])
    assert info.value.code == 2


# ---------------------------------------------------------------------------
# python -m cases: the real exit status and stderr
# ---------------------------------------------------------------------------

def _python_m_cases(args, cwd):
    env = dict(os.environ)
    env.pop("PYTHONWARNINGS", None)
    return subprocess.run([sys.executable, "-m", "cases", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


def test_python_m_cases_run_and_invalid_scene(tmp_path):
    # Given a tiny valid scene and an invalid one
    good = write_scene(tmp_path)
    bad = bad_scene(tmp_path)
    # When each is run as `python -m cases run`
    ok = _python_m_cases(["run", str(good), "--out", str(tmp_path / "run")], tmp_path)
    ko = _python_m_cases(["run", str(bad), "--out", str(tmp_path / "bad")], tmp_path)
    # Then the valid one exits 0 with its files and no traceback
    assert ok.returncode == 0, ok.stderr
    assert "Traceback" not in ok.stderr
    assert (tmp_path / "run" / "farfield.nc").is_file()
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["status"] == "completed"
    # and the invalid one exits 2 with one message naming the key, no traceback
    assert ko.returncode == 2
    assert ko.stderr.startswith("wavecouple: error:")
    assert "farfield.cells" in ko.stderr
    assert "Traceback" not in ko.stderr
    assert ko.stderr.count("\n") == 1


# ---------------------------------------------------------------------------
# run folders: a name is a name, a folder holding a run is not overwritten silently
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["../../../escaped", "/abs/path", "..", "a/b", "x" * 101, "nul\x00",
                                  " spaced"])
def test_a_scene_name_that_is_a_path_is_refused(tmp_path, capsys, name):
    # Given a scene whose name would put the default run folder runs/NAME elsewhere
    p = tmp_path / "s.toml"
    p.write_text(f"name = {json.dumps(name)}\n" + TINY.format(gauges=""))
    # When it is run without --out, Then it is refused naming the key, and nothing is written
    assert main(["run", str(p), "--no-progress"]) == 2
    assert_clean_error(capsys.readouterr(), "name = ", "plain name")
    assert not (tmp_path / "runs").exists()


def test_out_that_is_a_file_or_under_one_is_refused(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("x")
    for out in (f, f / "sub"):
        assert main(["run", str(write_scene(tmp_path)), "--out", str(out), "--no-progress"]) == 2
        assert_clean_error(capsys.readouterr(), "--out", "is a file")
    assert f.read_text() == "x"


def test_a_folder_holding_a_run_is_refused_unless_overwrite(tmp_path, capsys):
    # Given a run folder of a completed run
    out = tmp_path / "run"
    assert main(["run", str(write_scene(tmp_path)), "--out", str(out), "--no-progress"]) == 0
    stamp = (out / "summary.json").read_text()
    (out / "extra.png").write_text("old plot")
    capsys.readouterr()
    # When another run is pointed at it, Then it is refused, naming the folder and --overwrite,
    # and the old run is untouched
    assert main(["run", str(write_scene(tmp_path)), "--out", str(out), "--no-progress"]) == 2
    assert_clean_error(capsys.readouterr(), str(out), "--overwrite", "status 'completed'")
    assert (out / "summary.json").read_text() == stamp
    # and with --overwrite the old run's files (plots included) are replaced
    assert main(["run", str(write_scene(tmp_path)), "--out", str(out), "--no-progress",
                 "--overwrite"]) == 0
    assert not (out / "extra.png").exists()
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"


def test_an_interrupted_run_keeps_its_checkpoint_when_a_new_run_is_refused(tmp_path, capsys):
    # Given a run folder holding a checkpoint (an interrupted run)
    out = tmp_path / "run"
    out.mkdir()
    (out / "checkpoint.npz").write_bytes(b"ckpt")
    (out / "summary.json").write_text(json.dumps({"status": "interrupted"}))
    # When a new run is pointed at it, Then it is refused, pointing at --resume, checkpoint kept
    assert main(["run", str(write_scene(tmp_path)), "--out", str(out), "--no-progress"]) == 2
    assert_clean_error(capsys.readouterr(), "--resume", "checkpoint")
    assert (out / "checkpoint.npz").read_bytes() == b"ckpt"


def test_a_folder_that_cannot_be_written_is_refused(tmp_path, capsys):
    # a read-only folder (as a user; root writes into it), or /sys (no one creates folders there)
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    targets = [ro / "run"] if os.geteuid() != 0 else []
    targets.append("/sys/wavecouple-run-test")
    try:
        for out in targets:
            assert main(["run", str(write_scene(tmp_path)), "--out", str(out), "--no-progress"]) == 2
            assert_clean_error(capsys.readouterr(), "--out", "cannot write there")
    finally:
        ro.chmod(0o700)


@pytest.mark.parametrize("edit, fragments", [
    (("every = 0.1", "every = 1e-9"), ("output.every = 1e-09", "at most 100,000")),
    (("every = 0.1", "every = 0.1\ngauge_every = 1e-12\ngauges = [1.0]"),
     ("output.gauge_every = 1e-12", "at most 50,000,000")),
    (("cells = 100", "cells = 50000000"), ("farfield.cells = 50000000", "GB", "at most 5,000,000")),
    (("every = 0.1", "every = 0.1\ngauges = [" + ", ".join(f"{0.001 * k:.3f}" for k in range(1, 2001)) + "]"),
     ("output.gauges: 2,000 gauges", "at most 1,000")),
])
def test_sizes_are_refused_before_anything_is_allocated(tmp_path, capsys, edit, fragments):
    # Given a scene whose output or grid would need gigabytes
    p = tmp_path / "big.toml"
    p.write_text(TINY.format(gauges="").replace(*edit))
    # Then check refuses it at once, naming the key, the size and the limit
    assert main(["check", str(p)]) == 2
    assert_clean_error(capsys.readouterr(), *fragments)


@pytest.mark.parametrize("reference, fragments", [
    ('analytic = "solitary"', ("reference.analytic = 'solitary'", "initial.solitary")),
    ('analytic = "ritter"', ("Ritter", "right_level = 0.5", "stoker")),
    ('analytic = "airy"', ("reference.analytic = 'airy'", "sine wave side")),
    ('data = "koshizuka_oka_1996"', ("koshizuka_oka_1996", "[nearfield]")),
    ('data = "synolakis_1987_runup"', ("synolakis_1987_runup", "initial.solitary")),
])
def test_a_reference_that_does_not_fit_the_scene_is_refused_up_front(tmp_path, capsys, reference,
                                                                      fragments):
    # Given the tiny wet-bed dam break with a reference it is not the case of
    p = tmp_path / "ref.toml"
    p.write_text(TINY.format(gauges="") + f"\n[reference]\n{reference}\n")
    # Then check refuses it before anything runs, naming the key and what is missing
    assert main(["check", str(p)]) == 2
    assert_clean_error(capsys.readouterr(), *fragments)


def test_a_reference_reads_its_gauges_where_its_data_stands(capsys):
    # Given the Beji & Battjes bar with one gauge at 3 m, far from the laboratory's WG4-WG11
    assert main(["check", "bar_beji_battjes", "--set", "output.gauges=[3.0]"]) == 2
    # Then it is refused (not scored from the nearest gauge, however far), naming the gauge to add
    assert_clean_error(capsys.readouterr(), "output.gauges", "no gauge stands within a cell")


@pytest.mark.parametrize("how", ["SIGTERM", "SIGINT"])
def test_a_signal_before_the_time_loop_ends_cleanly(tmp_path, capsys, monkeypatch, how):
    # Given a run whose start-up (the near field's settle, here the far field's prepare) receives
    # a real SIGTERM, or the KeyboardInterrupt of a SIGINT, before the time loop starts
    import signal as sig

    def prepare(model, scene):
        if how == "SIGTERM":
            os.kill(os.getpid(), sig.SIGTERM)
        raise KeyboardInterrupt
    monkeypatch.setattr(cases.runloop, "prepare", prepare)
    rc = main(["run", str(write_scene(tmp_path)), "--out", str(tmp_path / "run"), "--no-progress"])
    # Then the command ends with status 130 and one line saying what stopped it, no traceback
    err = capsys.readouterr().err
    assert rc == 130 and f"stopped by {how}" in err and "Traceback" not in err
    # and SIGTERM's own handler is back as it was
    assert sig.getsignal(sig.SIGTERM) in (sig.SIG_DFL, sig.SIG_IGN, None) or \
        getattr(sig.getsignal(sig.SIGTERM), "__name__", "") != "_on_term"


def test_a_speed_beyond_any_sound_speed_is_refused(capsys):
    # Given the SPH bump started at 500 km/s (a fuzzed value): the derived c0 would be 5e6 m/s
    assert main(["check", "sph_bump_subcritical", "--set", "initial.velocity=5e5"]) == 2
    # Then it is refused naming the speed and where it came from, not a model's ValueError
    assert_clean_error(capsys.readouterr(), "5e+05 m/s (the initial velocity)", "at most 1e4")


def test_export_vtk_writes_a_series_that_reads_back(tmp_path, capsys):
    # Given a near-field run folder (a tiny SPH still tank, 3 snapshots)
    meshio = pytest.importorskip("meshio")
    import xml.etree.ElementTree as ET
    import netCDF4
    p = tmp_path / "tank.toml"
    p.write_text('name = "tank"\nduration = 0.02\n[bed]\npoints = [[0.0, 0.0], [0.2, 0.0]]\n'
                 '[initial]\nlevel = 0.1\n[nearfield]\nx = [0.0, 0.2]\ndx = 0.02\n'
                 'left = {type = "wall"}\nright = {type = "wall"}\n[output]\nevery = 0.01\n')
    out = tmp_path / "run"
    assert main(["run", str(p), "--out", str(out), "--no-progress"]) == 0
    # When it is exported
    assert main(["export", str(out), "--vtk"]) == 0
    # Then the .pvd lists one .vtu per snapshot with its time, and each reads back (meshio) with
    # the snapshot's particles, positions in the x-z plane and their pressure
    pvd = ET.parse(out / "vtk" / "particles.pvd").getroot()
    sets = pvd.find("Collection").findall("DataSet")
    with netCDF4.Dataset(out / "nearfield.nc") as ds:
        t = ds["time"][:]
        assert [float(d.get("timestep")) for d in sets] == pytest.approx(list(t))
        for k, d in enumerate(sets):
            m = meshio.read(out / "vtk" / d.get("file"))
            keep = np.isfinite(ds["px"][k])
            np.testing.assert_allclose(m.points[:, 0], ds["px"][k][keep])
            np.testing.assert_allclose(m.points[:, 2], ds["pz"][k][keep])
            np.testing.assert_allclose(m.point_data["pressure"], ds["pp"][k][keep])
            assert set(np.unique(m.point_data["kind"])) <= {0, 1, 2}
    # and a folder without a near field is refused by name
    far = tmp_path / "far"
    assert main(["run", str(write_scene(tmp_path)), "--out", str(far), "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["export", str(far), "--vtk"]) == 2
    assert_clean_error(capsys.readouterr(), "no nearfield.nc")


def test_the_flagships_particles_export_as_a_vtk_series_that_reads_back(tmp_path):
    # Given the first 10 ms of the flagship (coupled; about 5,000 particles, 3 snapshots)
    meshio = pytest.importorskip("meshio")
    import netCDF4
    out = tmp_path / "flagship"
    assert main(["run", "flagship_solitary_breaking", "--out", str(out), "--no-progress",
                 "--set", "duration=0.01", "--set", "output.every=0.005"]) == 0
    # When its particles are exported
    assert main(["export", str(out), "--vtk"]) == 0
    # Then every snapshot's .vtu reads back with all its particles, kinds and velocities
    files = sorted((out / "vtk").glob("particles_*.vtu"))
    with netCDF4.Dataset(out / "nearfield.nc") as ds:
        assert len(files) == ds.dimensions["time"].size == 3
        for k, f in enumerate(files):
            m = meshio.read(f)
            keep = np.isfinite(ds["px"][k])
            assert m.points.shape[0] == int(keep.sum()) > 4_000
            np.testing.assert_allclose(m.point_data["velocity"][:, 0], ds["pu"][k][keep])
            assert set(np.unique(m.point_data["kind"])) == {0, 1, 2}


@pytest.mark.parametrize("scene, sets, fragments", [
    ("bar_beji_battjes", ["farfield.left.wave.period=1e-12"],
     ("farfield.left.wave.period = 1e-12", "under 4 cells", "period >=")),
    ("sph_still_tank", ["nearfield.top=0.3"], ("nearfield.top = 0.3", "below the initial water surface")),
])
def test_physics_that_cannot_hold_is_refused(capsys, scene, sets, fragments):
    args = ["check", scene]
    for s in sets:
        args += ["--set", s]
    assert main(args) == 2
    assert_clean_error(capsys.readouterr(), *fragments)


def test_check_warns_of_dispersion_without_breaking_in_a_bore(capsys):
    # Given the Ritter dam break with the SGN terms and no breaking switch: the bore would carry
    # the dispersive terms (spikes, energy gain)
    assert main(["check", "dam_break_ritter", "--set", 'farfield.dispersion={model = "sgn"}']) == 0
    out = capsys.readouterr().out
    # Then check says a bore forms and the switch is lacking
    assert "a bore forms" in out and "breaking: LACKING" in out


def test_check_prints_the_memory_and_output_estimate(tmp_path, capsys):
    # Given the tiny far-field scene: 100 cells, 4 snapshots (every 0.1 s over 0.3 s)
    assert main(["check", str(write_scene(tmp_path))]) == 0
    out = capsys.readouterr().out
    # Then check states the models' memory and the snapshots' size: 100 cells x 160 B = 0.016 MB,
    # 4 snapshots x 100 cells x 3 variables x 8 B = 0.0096 MB
    assert "memory: about 0.016 MB in the models; output at most 0.0096 MB over 4 snapshots" in out
