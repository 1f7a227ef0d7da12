"""The run folder's netCDF files pass the IOOS compliance checker's CF 1.8 suite with no error.

The checker (https://github.com/ioos/compliance-checker, in the test extra)
sorts what it finds into errors (high priority: the file breaks a "must" of
the conventions) and warnings (medium and low: recommendations, such as the
dimension order of the gauges' eta(time, gauge)). Errors fail the test.
"""
import json

import pytest

from cases.runloop import run_scene
from cases.scene import load_scene

pytest.importorskip("compliance_checker")

# short runs of a far-field, a near-field and a coupled scene: the files' structure does not
# depend on how long they ran
RUNS = {"farfield": ("dam_break_ritter", [("duration", 0.05)]),
        "nearfield": ("sph_still_tank", [("duration", 0.002), ("output.every", 0.001)]),
        "coupled": ("coupled_solitary", [("duration", 0.004), ("output.every", 0.002)])}


def _errors(path, tmp_path):
    from compliance_checker.runner import CheckSuite, ComplianceChecker
    CheckSuite.load_all_available_checkers()
    report = tmp_path / f"{path.stem}.json"
    ComplianceChecker.run_checker(str(path), ["cf:1.8"], 0, "normal", output_filename=str(report),
                                  output_format="json")
    result = json.loads(report.read_text())["cf:1.8"]
    return [f"{item['name']}: {msg}" for item in result["high_priorities"] for msg in item["msgs"]]


@pytest.mark.parametrize("kind", sorted(RUNS))
def test_run_folder_files_have_no_cf_error(kind, tmp_path):
    # Given the run folder of a short far-field, near-field or coupled run
    name, over = RUNS[kind]
    out = tmp_path / kind
    run_scene(load_scene(name, over), out)
    files = sorted(out.glob("*.nc"))
    assert files, "the run wrote no netCDF file"
    # When the compliance checker runs its CF 1.8 suite on each file
    # Then it reports no error
    for f in files:
        assert _errors(f, tmp_path) == [], f.name


def test_time_is_seconds_since_the_scene_origin(tmp_path):
    # Given a far-field run whose scene sets output.time_origin
    import netCDF4
    import numpy as np
    import xarray as xr
    out = tmp_path / "run"
    run_scene(load_scene("dam_break_ritter", [("duration", 0.05), ("output.every", 0.01),
                                              ("output.time_origin", "2024-01-15T06:00:00")]), out)
    # When its time coordinate is read raw and decoded
    with netCDF4.Dataset(out / "farfield.nc") as nc:
        units, raw = nc["time"].units, np.asarray(nc["time"][:])
    with xr.open_dataset(out / "farfield.nc") as ds:
        decoded = ds["time"].values
    # Then the raw values are the simulated seconds and decode to the origin plus them
    assert units == "seconds since 2024-01-15 06:00:00"
    assert raw[0] == 0.0 and abs(raw[-1] - 0.05) < 1e-12
    assert decoded[0] == np.datetime64("2024-01-15T06:00:00")
    assert abs((decoded[-1] - decoded[0]) / np.timedelta64(1, "ms") - 50.0) < 1e-6
