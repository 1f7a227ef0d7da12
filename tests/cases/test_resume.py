"""Interrupted runs reopen with xarray and resume to the same result as uninterrupted ones."""
import json

import numpy as np
import pytest
import xarray as xr

from cases.cli import main
from cases.runloop import CHECKPOINT, resume_run, run_scene
from cases.scene import load_scene


@pytest.mark.parametrize("name, stop", [("dam_break_ritter", 137), ("solitary_runup_bp1", 500)])
def test_resume_continues_bit_for_bit(tmp_path, name, stop):
    # Given a scene run straight through, and the same run stopped after `stop` steps
    scene = load_scene(name, [("farfield.cells", 200)] if name == "solitary_runup_bp1" else [])
    full = run_scene(scene, tmp_path / "full", progress=False)
    cut = run_scene(scene, tmp_path / "cut", progress=False, _stop_after=stop)
    assert cut["status"] == "interrupted" and "--resume" in cut["reason"]
    # Then the interrupted folder opens with xarray, holds finite snapshots so far
    with xr.open_dataset(tmp_path / "cut" / "farfield.nc", decode_times=False) as ds:
        n_cut = ds.sizes["time"]
        assert 1 <= n_cut < full["snapshots"]
        assert np.all(np.isfinite(ds["h"].values))
    assert (tmp_path / "cut" / CHECKPOINT).exists()
    # When it is resumed
    done = resume_run(tmp_path / "cut")
    # Then it completes with the same state as the uninterrupted run, bit for bit
    # (same steps, same time-step sequence: the checkpoint holds the full state)
    assert done["status"] == "completed" and done["resumed"] == 1
    assert done["steps"] == full["steps"]
    with xr.open_dataset(tmp_path / "full" / "farfield.nc", decode_times=False) as a, \
            xr.open_dataset(tmp_path / "cut" / "farfield.nc", decode_times=False) as b:
        assert a.sizes["time"] == b.sizes["time"]
        np.testing.assert_array_equal(a["h"].values, b["h"].values)
        np.testing.assert_array_equal(a["u"].values, b["u"].values)
        np.testing.assert_array_equal(a["time"].values, b["time"].values)
    with xr.open_dataset(tmp_path / "full" / "gauges.nc", decode_times=False) as a, \
            xr.open_dataset(tmp_path / "cut" / "gauges.nc", decode_times=False) as b:
        np.testing.assert_array_equal(a["eta"].values, b["eta"].values)
    assert done["ledger"] == full["ledger"]
    assert done.get("runup_max") == full.get("runup_max")
    assert not (tmp_path / "cut" / CHECKPOINT).exists()


def test_cli_resume(tmp_path, capsys):
    # Given an interrupted run folder
    scene = load_scene("dam_break_stoker")
    run_scene(scene, tmp_path / "r", progress=False, _stop_after=50)
    # When `wavecouple run --resume DIR` runs; then it completes (exit 0)
    assert main(["run", "--resume", str(tmp_path / "r"), "--no-progress"]) == 0
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["status"] == "completed"
    # and a folder without a checkpoint is an input error (exit 2), named
    assert main(["run", "--resume", str(tmp_path / "r"), "--no-progress"]) == 2
    assert "no checkpoint" in capsys.readouterr().err
    # and --resume with a scene is refused
    assert main(["run", "dam_break_stoker", "--resume", str(tmp_path / "r")]) == 2


def _damage(out, how):
    if how == "scene.json truncated":
        (out / "scene.json").write_text((out / "scene.json").read_text()[:40])
    elif how == "scene.json not a run's":
        (out / "scene.json").write_text(json.dumps({"hello": 1}))
    elif how == "scene.json refused":
        d = json.loads((out / "scene.json").read_text())
        d["raw"]["duration"] = -1.0
        (out / "scene.json").write_text(json.dumps(d))
    elif how == "checkpoint truncated":
        b = (out / CHECKPOINT).read_bytes()
        (out / CHECKPOINT).write_bytes(b[: len(b) // 2])
    elif how == "checkpoint garbage":
        (out / CHECKPOINT).write_bytes(b"\x00garbage" * 100)
    elif how == "summary.json missing":
        (out / "summary.json").unlink()
    elif how == "summary.json garbage":
        (out / "summary.json").write_text("[1, 2")
    elif how == "farfield.nc missing":
        (out / "farfield.nc").unlink()
    elif how == "farfield.nc garbage":
        (out / "farfield.nc").write_bytes(b"CDF\x01" + b"\x00" * 64)
    elif how == "checkpoint of another scene":
        other = run_scene(load_scene("dam_break_ritter"), out.parent / "other", progress=False,
                          _stop_after=20)
        assert other["status"] == "interrupted"
        (out / CHECKPOINT).write_bytes((out.parent / "other" / CHECKPOINT).read_bytes())


@pytest.mark.parametrize("how", ["scene.json truncated", "scene.json not a run's", "scene.json refused",
                                 "checkpoint truncated", "checkpoint garbage", "summary.json missing",
                                 "summary.json garbage", "farfield.nc missing", "farfield.nc garbage",
                                 "checkpoint of another scene"])
def test_resume_names_what_is_damaged(tmp_path, capsys, how):
    # Given an interrupted run folder, damaged one way
    out = tmp_path / "r"
    run_scene(load_scene("dam_break_stoker", [("farfield.cells", 64)]), out, progress=False,
              _stop_after=30)
    _damage(out, how)
    # When it is resumed, Then exit status 2 with one line naming the folder and what is wrong
    assert main(["run", "--resume", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wavecouple: error: --resume") and "Traceback" not in err, err
    assert str(out) in err
