"""Scenes that name no near-field numerics run stably with the tool's defaults.

A matrix of minimal scenes, each written as a user would write it from the
scene reference (``docs/scene_format.md``) with no ``viscosity``,
``density_diffusion``, ``kernel_gradient_correction`` or ``sound_speed``: the
defaults of ``cases.nearfield.NUMERICS_DEFAULTS`` and the sound speed derived
from the scene's expected speeds (``cases.nearfield.expected_speed``).
Cases: a still tank, a dam break onto a wet and onto a dry bed, the founding
talk's bump sub- and transcritical (discharge in, level out), a pulse leaving
through an open, a level and a discharge side, a solitary wave from the far
field into SPH, and a breaking solitary wave on the flagship's beach, at two
depths and two or three resolutions (particles per depth). Each runs to its
end through the run loop (``cases.runloop.run_scene``), and asserts:

- it completed: no blow-up (the run loop stops a run whose particles leave the
  density range or the domain and says so in ``summary.json``);
- the particle ledger closes: the near field's volume (particles counted,
  dx^2 each) changed by exactly what crossed its sides (relative defect
  <= 1e-9: round-off of a sum of counts);
- the sound speed held: the fastest particle of the run under 0.2 c0 (Mach 0.2,
  the refusal limit of a scene's own sound speed: above it the density varies
  by more than 4 %);
- in the still tank, where the water should be at rest, the 99th percentile
  of the particle speed over the last second under 5 % of sqrt(g H): a
  growing noise or a blow-up reaches tens of percent; the settled lattice of
  10 particles per depth measured 3.2 % (printed with ``-s``), the shipped
  tank's 50 per depth 0.95 % (its validation record holds it to 1 %).

The fast subset (one resolution, one depth of a few cases) runs in the
default suite; all with ``python -m pytest -m stability tests/stability``.
"""
import json
import math

import netCDF4
import numpy as np
import pytest

from cases.analyses.coupled import flagship_at_depth
from cases.runloop import run_scene
from cases.scene import validate

pytestmark = pytest.mark.stability
G = 9.81


def _scene(name, duration, bed, initial, nearfield, farfield=None, every=None):
    raw = {"name": name, "duration": duration, "bed": bed, "initial": initial,
           "nearfield": nearfield, "output": {"every": every or duration / 4, "gauges": []}}
    if farfield is not None:
        raw["farfield"] = farfield
    return validate(raw, name)


def still_tank(H, ppd):
    dx = H / ppd
    return _scene("tank", 3.0, {"points": [[0.0, 0.0], [2 * H, 0.0]]}, {"level": H},
                  {"x": [0.0, 2 * H], "dx": dx, "left": {"type": "wall"}, "right": {"type": "wall"}},
                  every=0.25)


def dam_break(H, ppd, wet):
    dx = H / ppd
    L = 5 * H
    return _scene("dam", 2.0 * math.sqrt(H / G) * 4, {"points": [[0.0, 0.0], [L, 0.0]]},
                  {"level": 0.0, "dam": {"x": 2 * H, "left_level": H,
                                         "right_level": 0.2 * H if wet else 0.0}},
                  {"x": [0.0, L], "dx": dx, "top": 2 * H, "left": {"type": "wall"},
                   "right": {"type": "wall"}})


def bump(H, ppd, regime):
    # the talk's bump scaled to the depth H: 0.4 H high, 8 H long, in a 20 H channel;
    # subcritical q = 0.1 H sqrt(g H) (Froude 0.1 upstream), transcritical 0.18 / 0.33 of
    # the talk's shock case scaled (a jump downstream of the crest)
    dx = H / ppd
    L = 20 * H
    if regime == "sub":
        q, out = 0.35 * H * math.sqrt(G * H), H
    else:
        q, out = 0.6 * H * math.sqrt(G * H), 0.66 * H
    return _scene("bump", 4.0 * L / math.sqrt(G * H) / 4, {"points": [[0.0, 0.0], [L, 0.0]],
                  "bumps": [{"center": L / 2, "half_width": 4 * H, "height": 0.4 * H}]},
                  {"level": out, "velocity": q / out},
                  {"x": [0.0, L], "dx": dx, "slip": "free-slip",
                   "left": {"type": "discharge", "q": q}, "right": {"type": "level", "level": out}})


def pulse(H, ppd, side):
    dx = H / ppd
    L = 20 * H
    right = {"open": {"type": "open"}, "level": {"type": "level", "level": H},
             "discharge": {"type": "discharge", "q": 0.0}}[side]
    return _scene("pulse", 1.5 * L / math.sqrt(G * H), {"points": [[0.0, 0.0], [L, 0.0]]},
                  {"level": H},
                  {"x": [0.0, L], "dx": dx, "slip": "free-slip",
                   "left": {"type": "wave", "wave": {"kind": "solitary", "amplitude": 0.1 * H,
                                                     "crest": -10 * H}},
                   "right": right})


def coupled_solitary(H, ppd):
    dx = H / ppd
    return _scene("coupled_solitary", 30 * H / math.sqrt(G * H) + 1.0,
                  {"points": [[-40 * H, -H], [14 * H, -H]]},
                  {"level": 0.0, "solitary": {"amplitude": 0.2 * H, "crest": -20 * H}},
                  {"x": [0.0, 14 * H], "dx": dx, "left": {"type": "farfield"},
                   "right": {"type": "open"}},
                  farfield={"x": [-40 * H, 0.0], "dx": dx, "dispersion": {"model": "sgn"},
                            "left": {"type": "open"}, "right": {"type": "nearfield"}})


def _run(scene, tmp_path):
    summary = run_scene(scene, tmp_path)
    assert summary["status"] == "completed", (summary["status"], summary.get("reason"))
    near = summary["ledger"].get("nearfield", summary["ledger"].get(scene.name))
    assert abs(near["defect_relative"]) <= 1e-9, near
    speed = summary["nearfield_speed"]
    print(f"\n{scene.name}: c0 {speed['sound_speed']:.3g} m/s, fastest particle "
          f"{speed['max']:.3g} m/s, Mach {speed['mach_max']:.3g}")
    assert speed["mach_max"] <= 0.2, speed
    return summary


def _assert_coupled_ledger(summary):
    # the coupled ledger within 0.5 % of what crossed the interface
    led = summary["ledger"]["coupled"]
    assert abs(led["defect"]) <= 0.005 * led["interface_throughput"], led


FAST = dict(marks=())
SLOW = dict(marks=pytest.mark.slow)


def _grid(cases):
    return [pytest.param(*c[:-1], **c[-1]) for c in cases]


@pytest.mark.parametrize("H, ppd", _grid([(0.2, 10, FAST), (0.2, 20, SLOW), (0.5, 10, SLOW),
                                          (0.5, 20, SLOW)]))
def test_still_tank_stays_at_rest(tmp_path, H, ppd):
    scene = still_tank(H, ppd)
    _run(scene, tmp_path)
    with netCDF4.Dataset(tmp_path / "nearfield.nc") as ds:
        t = ds["time"][:]
        last = t >= t[-1] - 1.0 - 1e-9
        kind = np.asarray(ds["pkind"][last])
        speed = np.hypot(np.asarray(ds["pu"][last]), np.asarray(ds["pw"][last]))
    from sph import kernels as K
    p99 = float(np.percentile(speed[kind == K.FLUID], 99))
    print(f"  still tank H = {H} m, {ppd} per depth: p99 speed {p99 / math.sqrt(G * H):.3%} of sqrt(g H)")
    assert p99 <= 0.05 * math.sqrt(G * H)


@pytest.mark.parametrize("H, ppd, wet", _grid([(0.2, 10, False, FAST), (0.2, 10, True, FAST),
                                               (0.2, 20, False, SLOW), (0.2, 20, True, SLOW),
                                               (0.5, 10, False, SLOW), (0.5, 10, True, SLOW)]))
def test_dam_break(tmp_path, H, ppd, wet):
    _run(dam_break(H, ppd, wet), tmp_path)


@pytest.mark.parametrize("H, ppd, regime", _grid([(0.2, 10, "sub", FAST), (0.2, 10, "trans", SLOW),
                                                  (0.2, 20, "sub", SLOW), (0.2, 20, "trans", SLOW),
                                                  (0.4, 10, "sub", SLOW), (0.4, 10, "trans", SLOW)]))
def test_bump(tmp_path, H, ppd, regime):
    _run(bump(H, ppd, regime), tmp_path)


@pytest.mark.parametrize("H, ppd, side", _grid([(0.2, 10, "open", FAST), (0.2, 10, "level", SLOW),
                                                (0.2, 10, "discharge", SLOW), (0.2, 20, "open", SLOW),
                                                (0.4, 10, "open", SLOW), (0.4, 10, "level", SLOW),
                                                (0.4, 10, "discharge", SLOW)]))
def test_pulse_through_a_side(tmp_path, H, ppd, side):
    _run(pulse(H, ppd, side), tmp_path)


@pytest.mark.parametrize("H, ppd", _grid([(0.1, 10, FAST), (0.1, 20, SLOW), (0.15, 10, SLOW),
                                          (0.15, 20, SLOW)]))
def test_coupled_solitary(tmp_path, H, ppd):
    _assert_coupled_ledger(_run(coupled_solitary(H, ppd), tmp_path))


@pytest.mark.parametrize("d, ppd", _grid([(0.15, 10, SLOW), (0.15, 20, SLOW), (0.1, 10, SLOW),
                                          (0.1, 20, SLOW)]))
def test_coupled_breaking(tmp_path, d, ppd):
    _assert_coupled_ledger(_run(flagship_at_depth(d, ppd), tmp_path))
