"""A full or read-only disk ends a run cleanly: the reason in summary.json, the files readable.

The disk is simulated by making the writers raise OSError(ENOSPC) where a
real full disk does (a snapshot's append, the gauge file, the summary's
atomic rewrite); measured on a 300 kB tmpfs the run ends the same way
(status "failed", 9 snapshots readable, no temporary file left).
"""
import errno
import json

import netCDF4
import pytest

import cases.runloop as RL
import cases.writers as W
from cases.runloop import run_scene
from cases.scene import load_scene

SCENE = [("duration", 0.2), ("output.every", 0.02), ("output.gauges", [4.0, 6.0])]


def _full(*a, **k):
    raise OSError(errno.ENOSPC, "No space left on device")


def _disk_full_at_snapshot(monkeypatch, records):
    """The disk fills when a snapshot file holds ``records`` records."""
    real = W.SeriesWriter.append

    def append(self, ds):
        if self.records == records:
            _full()
        real(self, ds)
    monkeypatch.setattr(W.SeriesWriter, "append", append)


def test_a_full_disk_at_a_snapshot_keeps_the_earlier_snapshots(tmp_path, monkeypatch):
    # Given a run whose fourth snapshot finds the disk full
    _disk_full_at_snapshot(monkeypatch, 3)
    out = tmp_path / "run"
    summary = run_scene(load_scene("dam_break_ritter", SCENE), out, progress=False)
    # Then it fails naming the disk and the last snapshot kept
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == summary["status"] == "failed"
    assert "No space left on device" in s["reason"] and "t = 0.04 s" in s["reason"]
    # and farfield.nc holds the three snapshots written, the gauges their series
    with netCDF4.Dataset(out / "farfield.nc") as nc:
        assert nc.dimensions["time"].size == 3
        assert list(nc["time"][:]) == pytest.approx([0.0, 0.02, 0.04])
    with netCDF4.Dataset(out / "gauges.nc") as nc:
        assert nc["time"][-1] > 0.04
    assert not list(out.glob("*.tmp*"))


def test_a_gauge_file_that_cannot_be_written_is_named_not_left_half_written(tmp_path, monkeypatch):
    # Given a run whose gauge file cannot be written at its end
    monkeypatch.setattr(RL, "write_gauges", lambda path, *a, **k: (path.write_bytes(b""), _full()))
    out = tmp_path / "run"
    run_scene(load_scene("dam_break_ritter", SCENE), out, progress=False)
    # Then the run, complete otherwise, says failed and why, and leaves no empty gauges.nc
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "gauges.nc not written (No space left on device)" in s["reason"]
    assert not (out / "gauges.nc").exists()
    with netCDF4.Dataset(out / "farfield.nc") as nc:
        assert nc.dimensions["time"].size == 11


def test_a_summary_that_cannot_be_rewritten_still_says_how_the_run_ended(tmp_path, monkeypatch):
    # Given a run on a disk that fills up during its last snapshot: the summary's atomic
    # rewrite (a new file) fails, its in-place rewrite does not
    _disk_full_at_snapshot(monkeypatch, 5)
    calls = []

    def write_summary(path, summary):
        calls.append(summary["status"])
        if len(calls) > 1:  # the start's summary is written; the end's is not
            _full()
        W.write_summary(path, summary)
    monkeypatch.setattr(RL, "write_summary", write_summary)
    out = tmp_path / "run"
    run_scene(load_scene("dam_break_ritter", SCENE), out, progress=False)
    # Then summary.json is no longer "running": status, reason and time reached are there
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "only the status could be written" in s["reason"]
    assert s["time_reached"] > 0.08
