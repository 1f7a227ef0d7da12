"""Hard far-field cases that must stay numerically stable (issue: stability suite).

Each asserts finite values, h >= 0 in every stage (no depth below round-off
before clipping), energy never above what entered (the scheme only
dissipates), and a closed volume ledger. The long variants are also `slow`.
Run all of them with `python -m pytest -m stability`.
"""
import math

import numpy as np
import pytest

from cases.runloop import run_scene
from cases.scene import validate

pytestmark = pytest.mark.stability


def scene(**parts):
    raw = {"duration": 10.0, "initial": {"level": 0.0},
           "farfield": {"x": [0.0, 20.0], "cells": 200, "left": {"type": "wall"},
                        "right": {"type": "wall"}},
           "output": {"every": 1.0}}
    for key, value in parts.items():
        d = raw
        path = key.split("__")
        for p in path[:-1]:
            d = d.setdefault(p, {})
        d[path[-1]] = value
    return validate(raw, name="stability")


def assert_stable(s, tmp_path, energy_tolerance=1e-9):
    assert s["status"] == "completed", s["reason"]
    led = s["ledger"]["farfield"]
    assert led["most_negative_stage_depth"] >= -1e-12
    assert abs(led["defect_relative"]) <= 1e-10
    # energy never above what entered (relative to the energy scale of the run)
    scale = max(abs(led["energy_start"]), abs(led["energy_end"]), 1e-300)
    assert led["energy_end"] - led["energy_start"] - led["energy_in"] <= energy_tolerance * scale
    import xarray as xr
    with xr.open_dataset(tmp_path / "farfield.nc", decode_times=False) as ds:
        h = ds["h"].values
        assert np.all(np.isfinite(h)) and np.all(np.isfinite(ds["u"].values))
        assert h.min() >= 0.0
        return ds["h"].values, ds["u"].values, ds["x"].values


def test_dry_bed_dam_break_over_a_bump(tmp_path):
    # Given a dam break onto a dry bed that must climb over a bump and fall back
    s = scene(bed={"points": [[0.0, 0.0]], "bumps": [{"center": 13.0, "half_width": 2.0,
                                                      "height": 0.5}]},
              initial={"dam": {"x": 5.0, "left_level": 1.0, "right_level": 0.0}})
    out = run_scene(s, tmp_path, progress=False)
    # Then it stays finite and positive, conserves volume and only dissipates energy
    assert_stable(out, tmp_path)


@pytest.mark.parametrize("cfl", [0.5, 0.9, 1.0])
def test_cfl_at_the_edge_of_stability(tmp_path, cfl):
    # Given the dry-bed dam break at the largest Courant numbers allowed (positivity
    # of the second-order scheme is proven up to 0.5; above, steps that would make a
    # depth negative are retried in halves)
    s = scene(initial={"dam": {"x": 8.0, "left_level": 1.0, "right_level": 0.0}},
              farfield={"x": [0.0, 20.0], "cells": 200, "cfl": cfl,
                        "left": {"type": "wall"}, "right": {"type": "wall"}}, duration=3.0)
    out = run_scene(s, tmp_path, progress=False)
    # Then no stage goes below round-off and the ledger stays closed
    assert_stable(out, tmp_path)


def test_depths_of_a_micron(tmp_path):
    # Given a film 1e-6 m deep on a slope, with a 1e-6 m dam in it
    s = scene(bed={"points": [[0.0, 0.0], [20.0, -0.01]]},
              initial={"dam": {"x": 10.0, "left_level": -0.0049, "right_level": -0.005 + 1e-6}},
              farfield={"x": [0.0, 20.0], "cells": 400, "left": {"type": "wall"},
                        "right": {"type": "open"}}, duration=20.0)
    out = run_scene(s, tmp_path, progress=False)
    h, u, _ = assert_stable(out, tmp_path)
    # Then velocities stay physical: below the free-fall speed over the bed drop
    # sqrt(2 g dz) = 0.44 m/s (thin films must not race)
    assert np.max(np.abs(u)) <= math.sqrt(2 * 9.81 * 0.01)


def test_inflow_switched_on_suddenly(tmp_path):
    # Given still water and, at t = 0, a discharge of 2 m^2/s switched on at the left
    s = scene(initial={"level": 1.0},
              farfield={"x": [0.0, 20.0], "cells": 200, "left": {"type": "discharge", "q": 2.0},
                        "right": {"type": "level", "level": 1.0}}, duration=20.0)
    out = run_scene(s, tmp_path, progress=False)
    # Then the bore it starts is stable, the ledger closed, energy <= what entered
    assert_stable(out, tmp_path)
    assert out["ledger"]["farfield"]["inflow"]["left"] > 0


def test_supercritical_inflow(tmp_path):
    # Given supercritical inflow (q = 3 m^2/s at 0.3 m depth: Froude 5.8) into still water
    s = scene(initial={"level": 0.5},
              farfield={"x": [0.0, 20.0], "cells": 200,
                        "left": {"type": "discharge", "q": 3.0, "level": 0.3},
                        "right": {"type": "open"}}, duration=15.0)
    out = run_scene(s, tmp_path, progress=False)
    assert_stable(out, tmp_path)
    # Then the inlet imposed both depth and velocity (the regime switched)
    assert "supercritical inflow" in out["boundary_regimes"]["farfield"]["left"]


@pytest.mark.parametrize("duration", [400.0, pytest.param(2000.0, marks=pytest.mark.slow)])
def test_stationary_shock_held_for_a_long_time(tmp_path, duration):
    # Given the transcritical bump with its stationary hydraulic jump, run long
    from cases.scene import load_scene
    s = load_scene("bump_talk_shock", [("duration", duration), ("output.every", duration / 10)])
    out = run_scene(s, tmp_path, progress=False)
    h, _, x = assert_stable(out, tmp_path)
    # Then the jump stays put over the second half of the run (within one cell)
    dx = x[1] - x[0]
    pos = []
    for k in range(5, h.shape[0]):
        down = x > 5.0
        i = int(np.argmax(np.where(down[1:], np.diff(h[k]), -np.inf)))
        pos.append(x[i])
    assert max(pos) - min(pos) <= dx + 1e-12
    assert abs(out["error"]["shock_offset_cells"]) <= 1.0


def test_breaking_sgn_solitary_on_a_steep_beach(tmp_path):
    # Given a large SGN solitary wave (H/d = 0.6) breaking on a 1:10 beach with the switch
    s = scene(bed={"points": [[0.0, -1.0], [15.0, -1.0], [27.0, 0.2]]},
              initial={"level": 0.0, "solitary": {"amplitude": 0.6, "crest": 7.0}},
              farfield={"x": [0.0, 27.0], "cells": 540, "dispersion": {"alpha": 1.153},
                        "breaking": {}, "left": {"type": "open"}, "right": {"type": "wall"}},
              duration=12.0)
    out = run_scene(s, tmp_path, progress=False)
    assert_stable(out, tmp_path)
