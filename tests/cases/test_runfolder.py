"""The run folder of ../shared/CASE_FORMAT.md, as users and their scripts read it.

farfield.nc, gauges.nc and summary.json of tiny runs (50-100 cells) are opened
with xarray / json and checked against the contract: names, dimensions,
`units` and `long_name` on every variable, snapshot times on exact multiples
of `output.every`, gauges reading the surface, the conservation ledger, the
runup only where a shoreline exists, at most 10,000 gauge rows. Then the
ways a run can end early: SIGINT and SIGTERM (in a subprocess: the run stops
after the current step, the files hold every snapshot so far and summary.json
says "interrupted" and why) and a numerical blow-up (NaN injected at step
10: "failed", with time, place and quantity, and nothing non-finite written).
Given / When / Then. About 15 s, most of it in the two subprocesses.
"""
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from cases.build import build
from cases.runloop import run_scene
from cases.scene import load_scene
from cases.writers import GaugeRecorder

BASIN = """\
# Dam break in a closed 10 m basin of 100 cells (dx = 0.1 m: centres at 0.05 + 0.1 k).
duration = {duration}

[initial]
level = 1.0
dam = {{x = 5.0, left_level = 1.0, right_level = 0.5}}

[farfield]
x = [0.0, 10.0]
cells = {cells}
left = {{type = "wall"}}
right = {{type = "wall"}}

[output]
every = {every}
{extra}
"""


def scene_file(tmp_path, name="basin", duration=0.5, every=0.1, cells=100,
               extra="gauges = [4.05, 6.0]"):
    p = tmp_path / f"{name}.toml"
    p.write_text(BASIN.format(duration=duration, every=every, cells=cells, extra=extra))
    return p


def read_summary(path):
    """summary.json as strict JSON: NaN or Infinity would not be JSON."""
    def reject(token):
        raise AssertionError(f"summary.json holds {token}")
    return json.loads(path.read_text(), parse_constant=reject)


@pytest.fixture(scope="module")
def basin(tmp_path_factory):
    """The run folder of the 0.5 s dam break with gauges at x = 4.05 (a centre) and 6.0."""
    tmp = tmp_path_factory.mktemp("basin")
    scene = load_scene(scene_file(tmp))
    out = tmp / "run"
    returned = run_scene(scene, out, progress=False)
    return scene, out, returned


# ---------------------------------------------------------------------------
# farfield.nc
# ---------------------------------------------------------------------------

def test_farfield_nc_has_the_contract_variables(basin):
    # Given the run folder of a far-field scene
    scene, out, _ = basin
    # When farfield.nc is opened with xarray
    with xr.open_dataset(out / "farfield.nc", decode_times=False) as ds:
        # Then it has coords time and x, h/u/eta(time, x) and zb(x)
        assert set(ds.coords) >= {"time", "x"}
        for name in ("h", "u", "eta"):
            assert ds[name].dims == ("time", "x"), name
        assert ds["zb"].dims == ("x",)
        # and every variable, coordinates included, has units and long_name
        for name in list(ds.data_vars) + list(ds.coords):
            attrs = ds[name].attrs
            assert attrs.get("units"), f"{name} has no units"
            assert attrs.get("long_name"), f"{name} has no long_name"
        assert ds["time"].attrs["units"] == "seconds since 1970-01-01 00:00:00"
        assert ds["x"].attrs["units"] == "m"
        assert ds.attrs.get("Conventions", "").startswith("CF")


def test_farfield_nc_holds_the_state_at_the_cell_centres(basin):
    # Given the run folder of the dam break
    scene, out, _ = basin
    with xr.open_dataset(out / "farfield.nc", decode_times=False) as ds:
        x = ds["x"].values
        # Then x are the 100 cell centres, zb the (flat) bed there, eta = h + zb
        np.testing.assert_allclose(x, 0.05 + 0.1 * np.arange(100), rtol=0, atol=1e-12)
        np.testing.assert_array_equal(ds["zb"].values, scene.bed(x))
        np.testing.assert_allclose(ds["eta"].values, ds["h"].values + ds["zb"].values,
                                   rtol=0, atol=1e-14)
        # and the first snapshot is the initial dam
        h0 = ds["h"].isel(time=0).values
        np.testing.assert_array_equal(h0, np.where(x < 5.0, 1.0, 0.5))
        assert np.all(ds["u"].isel(time=0).values == 0.0)
        assert np.all(np.isfinite(ds["h"].values)) and np.all(ds["h"].values >= 0.0)


def test_snapshots_fall_on_exact_multiples_of_every(basin):
    # Given duration 0.5 s and every 0.1 s
    scene, out, summary = basin
    with xr.open_dataset(out / "farfield.nc", decode_times=False) as ds:
        t = ds["time"].values
    # Then there are duration / every + 1 = 6 snapshots at k * every exactly
    every = scene.output.every
    n = round(scene.duration / every) + 1
    assert t.size == n == 6
    np.testing.assert_array_equal(t, [k * every for k in range(n)])
    assert summary["snapshots"] == n
    assert summary["time_reached"] == scene.duration


def test_a_duration_that_is_not_a_multiple_of_every_ends_with_a_snapshot_at_the_end(tmp_path):
    # Given duration 0.25 s and every 0.1 s
    scene = load_scene(scene_file(tmp_path, duration=0.25, every=0.1, cells=50, extra=""))
    # When run
    run_scene(scene, tmp_path / "run", progress=False)
    # Then the snapshots are at 0, 0.1, 0.2 and at the end, 0.25
    with xr.open_dataset(tmp_path / "run" / "farfield.nc", decode_times=False) as ds:
        np.testing.assert_array_equal(ds["time"].values, [0.0, 0.1, 0.2, 0.25])


def test_default_every_gives_100_snapshot_intervals(tmp_path):
    # Given a scene without output.every
    p = tmp_path / "default.toml"
    p.write_text(BASIN.format(duration=0.2, every=0.1, cells=50, extra="")
                 .replace("every = 0.1\n", ""))
    scene = load_scene(p)
    # When run, Then there are 101 snapshots on multiples of duration / 100
    run_scene(scene, tmp_path / "run", progress=False)
    with xr.open_dataset(tmp_path / "run" / "farfield.nc", decode_times=False) as ds:
        t = ds["time"].values
    assert t.size == 101
    np.testing.assert_allclose(t, 0.002 * np.arange(101), rtol=0, atol=1e-15)


# ---------------------------------------------------------------------------
# gauges.nc
# ---------------------------------------------------------------------------

def test_gauges_nc_has_the_contract_variables(basin):
    # Given the run folder of a scene with two gauges
    scene, out, _ = basin
    with xr.open_dataset(out / "gauges.nc", decode_times=False) as ds:
        # Then it has coords time and gauge, x(gauge) and eta(time, gauge)
        assert set(ds.coords) >= {"time", "gauge"}
        assert ds["x"].dims == ("gauge",)
        assert ds["eta"].dims == ("time", "gauge")
        np.testing.assert_array_equal(ds["x"].values, [4.05, 6.0])
        assert ds.sizes["gauge"] == 2
        for name in ("time", "x", "eta"):
            assert ds[name].attrs.get("units") and ds[name].attrs.get("long_name"), name
        assert ds["gauge"].attrs.get("long_name")
        # and the series runs from t = 0 to the end, increasing, finite
        t = ds["time"].values
        assert t[0] == 0.0 and t[-1] == pytest.approx(scene.duration, abs=1e-12)
        assert np.all(np.diff(t) > 0)
        assert np.all(np.isfinite(ds["eta"].values))


def test_a_gauge_at_a_cell_centre_reads_eta_there(basin):
    # Given gauges at x = 4.05 (cell 40's centre) and 6.0 (between centres 5.95 and 6.05)
    scene, out, _ = basin
    with xr.open_dataset(out / "farfield.nc", decode_times=False) as far, xr.open_dataset(out / "gauges.nc", decode_times=False) as g:
        tg = g["time"].values
        for k, ts in enumerate(far["time"].values):
            # When the gauge series is read at each snapshot time (every step is recorded)
            j = int(np.argmin(np.abs(tg - ts)))
            assert abs(tg[j] - ts) <= 1e-12
            eta = far["eta"].isel(time=k).values
            # Then gauge 0 reads eta of cell 40, gauge 1 the mean of cells 59 and 60
            assert g["eta"].values[j, 0] == pytest.approx(eta[40], abs=1e-12)
            assert g["eta"].values[j, 1] == pytest.approx(0.5 * (eta[59] + eta[60]), abs=1e-12)
        # and the dam-break waves (rarefaction, bore) have reached both gauges by the end
        eta_g = g["eta"].values
        assert np.all(np.abs(eta_g[-1] - eta_g[0]) > 1e-3)


def test_gauge_every_resamples_the_series(tmp_path):
    # Given gauge_every = 0.05 s over 0.5 s, snapshots every 0.1 s
    scene = load_scene(scene_file(tmp_path, extra="gauges = [2.05, 5.05]\ngauge_every = 0.05"))
    out = tmp_path / "run"
    # When run
    run_scene(scene, out, progress=False)
    with xr.open_dataset(out / "gauges.nc", decode_times=False) as g, xr.open_dataset(out / "farfield.nc", decode_times=False) as far:
        t = g["time"].values
        # Then there are 11 rows at multiples of 0.05 s, from 0 to the end
        assert t.size == 11
        np.testing.assert_allclose(t, 0.05 * np.arange(11), rtol=0, atol=1e-12)
        # and at the snapshot times (steps land on them) the gauges read the cells
        for k in range(far.sizes["time"]):
            eta = far["eta"].isel(time=k).values
            np.testing.assert_allclose(g["eta"].values[2 * k], [eta[20], eta[50]],
                                       rtol=0, atol=1e-12)


def test_a_long_run_writes_at_most_10000_gauge_rows_up_to_the_end(tmp_path):
    # Given a coarse basin run for about 52,000 steps (more than the recorder's 40,000 rows)
    scene = load_scene(scene_file(tmp_path, duration=1500.0, every=500.0, cells=50,
                                  extra="gauges = [1.0, 9.0]"))
    out = tmp_path / "run"
    # When run
    summary = run_scene(scene, out, progress=False)
    assert summary["steps"]["farfield"] > 40_000
    # Then gauges.nc has at most 10,000 rows, from t = 0 to the very end
    with xr.open_dataset(out / "gauges.nc", decode_times=False) as g:
        t = g["time"].values
        assert 5_000 <= t.size <= 10_000
        assert t[0] == 0.0
        assert t[-1] == pytest.approx(scene.duration, abs=1e-9)
        assert np.all(np.diff(t) > 0) and np.all(np.isfinite(g["eta"].values))
    # and the snapshots are on the multiples of every
    with xr.open_dataset(out / "farfield.nc", decode_times=False) as ds:
        np.testing.assert_array_equal(ds["time"].values, [0.0, 500.0, 1000.0, 1500.0])


class LinearSurface:
    """A fake model for GaugeRecorder: eta(x, t) = 2 t + x, so linear interpolation is exact."""

    def __init__(self):
        self.t = 0.0

    def eta_at(self, xs, out):
        out[:] = 2.0 * self.t + xs


def test_gauge_recorder_is_memory_bounded_and_keeps_first_and_last_time():
    # Given a recorder of two gauges and a fake model
    rec = GaugeRecorder([0.0, 1.0])
    model = LinearSurface()
    times = 0.01 * np.arange(100_000)
    # When it records 100,000 steps (the first forced, as the run loop does)
    for k, t in enumerate(times):
        model.t = t
        rec.record(t, model, force=(k == 0))
        # Then it never keeps more than 40,000 rows, nor fewer than 5,000 after the first
        assert rec.n <= 40_000
    assert rec.t.size <= 40_000 and rec.n >= 5_000
    # and series() returns at most 10,000 rows covering the first and the last time
    t, eta = rec.series()
    assert t.size <= 10_000 and eta.shape == (t.size, 2)
    assert t[0] == times[0]
    assert t[-1] == times[-1]
    assert np.all(np.diff(t) > 0)
    np.testing.assert_allclose(eta, 2.0 * t[:, None] + np.array([0.0, 1.0]), rtol=0, atol=1e-9)


@pytest.mark.parametrize("calls", [1, 2, 9_999, 10_000, 10_001, 40_000, 40_001, 80_003])
def test_gauge_recorder_series_ends_at_the_last_record(calls):
    # Given a recorder fed `calls` records
    rec = GaugeRecorder([0.5])
    model = LinearSurface()
    for k in range(calls):
        model.t = 0.5 * k
        rec.record(model.t, model, force=(k == 0))
    # When the series is taken
    t, eta = rec.series()
    # Then it has min(calls, 10,000) rows from the first to the last time
    assert t.size == min(calls, 10_000)
    assert t[0] == 0.0 and t[-1] == 0.5 * (calls - 1)
    np.testing.assert_allclose(eta[:, 0], 2.0 * t + 0.5, rtol=0, atol=1e-9)


def test_gauge_recorder_short_series_is_returned_unchanged():
    # Given 50 records, fewer than max_rows
    rec = GaugeRecorder([0.0, 3.0])
    model = LinearSurface()
    for k in range(50):
        model.t = 0.1 * k
        rec.record(model.t, model)
    # When the series is taken without resampling, Then every record is there
    t, eta = rec.series()
    np.testing.assert_array_equal(t, 0.1 * np.arange(50))
    np.testing.assert_array_equal(eta[:, 1], 2.0 * t + 3.0)
    # and with every = 1.0 it is resampled on 0, 1, ..., 4
    t1, eta1 = rec.series(every=1.0)
    np.testing.assert_allclose(t1, np.arange(5.0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(eta1[:, 0], 2.0 * t1, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------
# summary.json
# ---------------------------------------------------------------------------

def test_summary_json_has_the_contract_fields(basin):
    # Given the run folder of the closed basin
    scene, out, returned = basin
    # When summary.json is read (as strict JSON)
    s = read_summary(out / "summary.json")
    # Then it has the name, status, wall seconds per model and step counts
    assert s["name"] == "basin"
    assert s["status"] == "completed" and s["reason"] is None
    assert s["wall_seconds"]["farfield"] > 0.0
    assert s["wall_seconds"]["total"] >= s["wall_seconds"]["farfield"]
    assert isinstance(s["steps"]["farfield"], int) and s["steps"]["farfield"] > 10
    assert s["models"]["farfield"]["cells"] == 100
    # and it is what run_scene returned
    assert s["steps"] == returned["steps"] and s["status"] == returned["status"]


def test_the_ledger_of_a_closed_basin_balances(basin):
    # Given walls on both sides: nothing crosses the boundaries
    _, out, _ = basin
    led = read_summary(out / "summary.json")["ledger"]["farfield"]
    # Then the ledger has start and end volumes, the inflows and the relative defect
    for key in ("volume_start", "volume_end", "inflow", "defect_relative"):
        assert key in led, key
    # the volume is that of the dam, 5 m * 1 m + 5 m * 0.5 m per unit width
    assert led["volume_start"] == pytest.approx(7.5, rel=1e-14)
    assert led["volume_end"] == pytest.approx(7.5, rel=1e-12)
    assert led["inflow"] == {"left": 0.0, "right": 0.0}
    assert abs(led["defect_relative"]) <= 1e-10


def test_no_runup_on_a_flat_bed(basin):
    # Given a dam break on a flat bed (no shoreline), Then summary.json has no runup
    _, out, _ = basin
    s = read_summary(out / "summary.json")
    assert "runup_max" not in s and "runup_time" not in s


def test_runup_is_reported_where_a_shoreline_exists(tmp_path):
    # Given still water on a 1:10 beach rising from z = -1 to z = 0.5 (shoreline at x = 6),
    # with wet_depth = 0.01 m
    p = tmp_path / "beach.toml"
    p.write_text('duration = 0.5\n[bed]\npoints = [[0.0, -1.0], [15.0, 0.5]]\n'
                 '[initial]\nlevel = 0.0\n'
                 '[farfield]\nx = [0.0, 15.0]\ncells = 150\n'
                 'left = {type = "wall"}\nright = {type = "wall"}\n'
                 '[output]\nevery = 0.25\nwet_depth = 0.01\n')
    scene = load_scene(p)
    # When run
    run_scene(scene, tmp_path / "run", progress=False)
    s = read_summary(tmp_path / "run" / "summary.json")
    # Then the runup is reported, with its time and wet depth: still water does not run up,
    # the highest wet centre lies within one cell (0.01 m of bed) below the level
    assert s["runup_wet_depth"] == 0.01
    assert -0.02 <= s["runup_max"] <= 0.0
    assert 0.0 <= s["runup_time"] <= 0.5
    assert abs(s["ledger"]["farfield"]["defect_relative"]) <= 1e-10


# ---------------------------------------------------------------------------
# interruption: SIGINT, SIGTERM
# ---------------------------------------------------------------------------

LONG = dict(duration=1.0e5, every=2.0, cells=2000, extra="gauges = [10.0, 60.0]")
LONG_BASIN = BASIN.replace("[0.0, 10.0]", "[0.0, 100.0]").replace("x = 5.0", "x = 50.0")

# The child marks a file once its run loop has taken 1000 steps: signal handlers
# are installed and numba has compiled (or loaded its cache).
CHILD = """\
import pathlib, sys
from cases.build import build
from cases.runloop import run_scene
from cases.scene import load_scene
scene = load_scene(sys.argv[1])
model = build(scene)
marker = pathlib.Path(sys.argv[3])
step = model.step
def counted(dt, *args):
    step(dt, *args)
    if model.steps == 1000:
        marker.write_text("stepping")
model.step = counted
print(run_scene(scene, sys.argv[2], progress=False, model=model)["status"], flush=True)
"""


def long_scene(tmp_path):
    p = tmp_path / "long.toml"
    p.write_text(LONG_BASIN.format(**LONG))
    return p


def wait_for(path, proc, seconds=120.0):
    deadline = time.monotonic() + seconds
    while not path.exists():
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the run ended before {path.name} appeared: rc {proc.returncode}\n{err}")
        if time.monotonic() > deadline:
            proc.kill()
            proc.communicate()
            pytest.fail(f"{path.name} did not appear within {seconds} s")
        time.sleep(0.05)


def check_interrupted_folder(out, signame, min_snapshots):
    s = read_summary(out / "summary.json")
    assert s["status"] == "interrupted"
    assert signame in s["reason"] and "t = " in s["reason"]
    assert 0.0 < s["time_reached"] < LONG["duration"]
    with xr.open_dataset(out / "farfield.nc", decode_times=False) as ds:
        t = ds["time"].values
        h = ds["h"].values
        assert t.size >= min_snapshots
        assert t.size == s["snapshots"]
        np.testing.assert_array_equal(t, LONG["every"] * np.arange(t.size))
        assert np.all(np.isfinite(h)) and np.all(h >= 0.0)
        assert np.all(np.isfinite(ds["u"].values)) and np.all(np.isfinite(ds["eta"].values))
    with xr.open_dataset(out / "gauges.nc", decode_times=False) as g:
        assert np.all(np.isfinite(g["eta"].values))
        assert g["time"].values[-1] == pytest.approx(s["time_reached"], abs=1e-9)
    # the ledger still balances for what was run
    assert abs(s["ledger"]["farfield"]["defect_relative"]) <= 1e-10
    return s


def test_sigint_ends_the_run_with_valid_files(tmp_path):
    # Given a long run (2000 cells, 1e5 s) in a subprocess, well into its run loop
    out = tmp_path / "run"
    marker = tmp_path / "stepping"
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(long_scene(tmp_path)), str(out),
                             str(marker)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    wait_for(marker, proc)
    time.sleep(1.0)
    # When it receives SIGINT
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    # Then it stops cleanly after the current step: no traceback, status interrupted
    assert proc.returncode == 0, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr
    assert stdout.strip() == "interrupted"
    # and the files hold every snapshot so far (at least the initial one and two more)
    check_interrupted_folder(out, "SIGINT", min_snapshots=3)


def test_sigterm_ends_a_cli_run_with_exit_status_1(tmp_path, basin):
    # Given numba's cache warm (the `basin` run compiled the same kernels), and
    # `python -m cases run` of the long scene, its farfield.nc open for 1.5 s
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "cases", "run", str(long_scene(tmp_path)),
                             "--out", str(out), "--no-progress"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"})
    wait_for(out / "farfield.nc", proc)
    time.sleep(1.5)
    # When it receives SIGTERM
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    # Then it exits 1 (interrupted), says why on stderr, with no traceback
    assert proc.returncode == 1, stderr
    assert "Traceback" not in stderr
    assert "interrupted" in stdout
    assert "reason: interrupted by SIGTERM" in stderr
    # and the run folder is valid up to the last snapshot
    check_interrupted_folder(out, "SIGTERM", min_snapshots=1)


def test_keyboard_interrupt_inside_a_step_is_an_interruption(tmp_path):
    # Given a model whose 10th step raises KeyboardInterrupt (a Ctrl-C inside compiled code)
    scene = load_scene(scene_file(tmp_path, every=0.02, extra=""))
    model = build(scene)
    step = model.step

    def step_then_ctrl_c(dt, *args):
        if model.steps == 9:
            raise KeyboardInterrupt
        step(dt, *args)
    model.step = step_then_ctrl_c
    # When run
    s = run_scene(scene, tmp_path / "run", progress=False, model=model)
    # Then it is interrupted, the reason gives the time, and the snapshots are valid
    assert s["status"] == "interrupted" and "t = " in s["reason"]
    assert read_summary(tmp_path / "run" / "summary.json")["status"] == "interrupted"
    with xr.open_dataset(tmp_path / "run" / "farfield.nc", decode_times=False) as ds:
        assert ds.sizes["time"] >= 2 and np.all(np.isfinite(ds["h"].values))


# ---------------------------------------------------------------------------
# a blow-up
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("row, quantity", [(0, "h"), (1, "hu")])
def test_a_blow_up_fails_naming_time_place_and_quantity(tmp_path, row, quantity):
    # Given the basin with snapshots every 0.02 s and gauges, and a model that gets a NaN
    # in cell 5 (centre x = 0.55 m) at its 10th step
    scene = load_scene(scene_file(tmp_path, every=0.02, extra="gauges = [2.05, 7.0]"))
    model = build(scene)
    step = model.step

    def poisoned_step(dt, *args):
        step(dt, *args)
        if model.steps == 10:
            state = model.h if row == 0 else model.hu
            state[5] = math.nan
            assert math.isnan((model.h if row == 0 else model.hu)[5])  # a view of the state
    model.step = poisoned_step
    out = tmp_path / "run"
    # When run
    s = run_scene(scene, out, progress=False, model=model)
    # Then the run failed, and the reason names the time, the place and the quantity
    assert s["status"] == "failed"
    t_fail = s["time_reached"]
    assert 0.0 < t_fail < scene.duration
    assert f"t = {t_fail:.6g} s" in s["reason"]
    assert "x = 0.55 m" in s["reason"]
    assert f": {quantity} = " in s["reason"] and "nan" in s["reason"]
    assert s["failure"]["x"] == pytest.approx(0.55)
    assert s["failure"]["quantity"] == quantity
    assert s["failure"]["time"] == t_fail
    # summary.json says the same, as strict JSON
    on_disk = read_summary(out / "summary.json")
    assert on_disk["status"] == "failed" and on_disk["reason"] == s["reason"]
    # and the files hold the snapshots before the failure, all finite
    with xr.open_dataset(out / "farfield.nc", decode_times=False) as ds:
        t = ds["time"].values
        assert t.size >= 3 and t.size == s["snapshots"]
        assert t[-1] < t_fail
        for name in ("h", "u", "eta"):
            assert np.all(np.isfinite(ds[name].values)), name
    with xr.open_dataset(out / "gauges.nc", decode_times=False) as g:
        assert np.all(np.isfinite(g["eta"].values))
        assert g["time"].values[-1] < t_fail
