"""The [nearfield] table: validation messages, building, and a coarse run through the run loop."""
import json
import math

import netCDF4
import numpy as np
import pytest

from cases.nearfield import build_nearfield, validate_nearfield
from cases.build import prepare
from cases.runloop import run_scene
from cases.scene import UNSET, SceneError, load_scene, validate
from sph import WCSPH2D
from sph import kernels as K

BASE = {"x": [0.0, 0.4], "dx": 0.02, "left": {"type": "wall"}, "right": {"type": "wall"}}


def with_(**kw):
    d = dict(BASE)
    d.update(kw)
    return d


@pytest.mark.parametrize("table, message", [
    (with_(dx=-1), "nearfield.dx = -1: must be > 0"),
    (with_(dx=0.03), "nearfield.dx = 0.03: does not divide the length"),
    (with_(colour="blue"), "nearfield.colour: unknown key"),
    (with_(right={"type": "level"}), "nearfield.right.level: required"),
    (with_(left={"type": "discharge", "level": 0.3}), "nearfield.left.q: required"),
    (with_(left={"type": "open", "q": 1.0}), "nearfield.left.q: unknown key; allowed in a open side"),
    (with_(left={"type": "open", "method": "magic"}), "nearfield.left.method = 'magic'"),
    (with_(left={"type": "wave", "wave": {"kind": "sine", "amplitude": 0.01}}),
     "nearfield.left.wave.period: required"),
    (with_(right={"type": "sluice"}), "nearfield.right.type = 'sluice': allowed 'wall'"),
    (with_(viscosity={"model": "eddy"}), "nearfield.viscosity.model = 'eddy'"),
    (with_(viscosity={"alpha": -0.1}), "nearfield.viscosity.alpha = -0.1: must be >= 0"),
    (with_(viscosity={"model": "laminar", "alpha": 0.1}), "nearfield.viscosity.alpha: belongs to"),
    (with_(density_diffusion=0.1), "nearfield.density_diffusion = 0.1: must be a table"),
    (with_(density_diffusion={"delta": 0.1, "beta": 2}), "nearfield.density_diffusion.beta: unknown key"),
    (with_(cfl=0.5), "nearfield.cfl = 0.5: must be <= 0.3"),
    (with_(smoothing_ratio=0.5), "nearfield.smoothing_ratio = 0.5: must be >= 1"),
    (with_(slip="sticky"), "nearfield.slip = 'sticky'"),
    # found by the fuzzed corpus: rho0 c0^2 overflowed a float deep in the model
    (with_(sound_speed=1e200), "nearfield.sound_speed = 1e+200: must be <= 10000"),
    (with_(density=1e300), "nearfield.density = 1e+300: must be <= 100000"),
    ({"dx": 0.02, "left": {"type": "wall"}, "right": {"type": "wall"}}, "nearfield.x"),
])
def test_invalid_nearfield_tables_name_the_key(table, message):
    # Given an invalid [nearfield] table, When validated, Then the SceneError names the dotted key
    with pytest.raises(SceneError) as e:
        validate_nearfield(table)
    assert message in str(e.value)


def test_the_suggested_spacing_is_accepted_as_printed():
    # Given a spacing that does not divide 7.5 m (0.0065: 1153.8 columns), When validated,
    # Then the error suggests the nearest one that does, with enough digits that the printed
    # value passes the 1e-6 dx check (at 6 digits, 0.00652174 m failed it: 1150 columns)
    with pytest.raises(SceneError) as e:
        validate_nearfield(with_(x=[7.0, 14.5], dx=0.0065))
    message = str(e.value)
    assert "1154 columns" in message
    suggested = float(message.split("nearest: ")[1].split(" m")[0])
    assert validate_nearfield(with_(x=[7.0, 14.5], dx=suggested))["dx"] == suggested
    assert abs(7.5 / suggested - 1154) < 1e-6


def test_defaults_and_terms_are_read():
    # Given an empty viscosity table and a molteni diffusion, Then the documented defaults apply
    spec = validate_nearfield(with_(viscosity={}, density_diffusion={"model": "molteni"},
                                    kernel_gradient_correction={}))
    assert spec["viscosity"] == {"model": "artificial", "alpha": 0.01}
    assert spec["density_diffusion"] == {"model": "molteni", "delta": 0.1}
    assert spec["kernel_gradient_correction"] == {"det_min": 0.3}
    assert spec["cfl"] == 0.2 and spec["smoothing_ratio"] == 1.3 and spec["density"] == 1000.0


def test_the_stabilisation_is_on_by_default_and_none_turns_it_off(capsys):
    # Given a [nearfield] that names no stabilisation, When validated, Then the method's
    # documented defaults are on (cases.nearfield.NUMERICS_DEFAULTS, the same for every scene)
    from cases.nearfield import NUMERICS_DEFAULTS, numerics_warnings
    spec = validate_nearfield(BASE)
    assert spec["viscosity"] == NUMERICS_DEFAULTS["viscosity"] == {"model": "artificial", "alpha": 0.01}
    assert spec["density_diffusion"] == {"model": "fourtakas", "delta": 0.1}
    assert spec["kernel_gradient_correction"] == {"det_min": 0.3}
    assert set(spec["numerics"].values()) == {"default"} and numerics_warnings(spec) == []
    # and the model built from such a scene carries the three terms
    sc = validate({"duration": 0.05, "initial": {"level": 0.1}, "nearfield": dict(BASE)}, name="t")
    terms = " ".join(build_nearfield(sc).describe()["terms"])
    assert "artificial viscosity" in terms and "density diffusion" in terms and "correction" in terms
    # When a scene turns each off with "none", Then it runs without it and is warned, naming the key
    off = validate_nearfield(with_(viscosity="none", density_diffusion="none",
                                   kernel_gradient_correction="none"))
    assert off["viscosity"] is None and off["density_diffusion"] is None
    assert off["kernel_gradient_correction"] is None
    warnings = numerics_warnings(off)
    assert len(warnings) == 3 and all(w.startswith("nearfield.") and '"none"' in w for w in warnings)
    # and another word is refused, naming the key and the way to turn it off
    with pytest.raises(SceneError, match='nearfield.viscosity = .off.: must be a table.*"none"'):
        validate_nearfield(with_(viscosity="off"))


def scene(**near):
    raw = {"duration": 0.05, "initial": {"level": 0.1},
           "nearfield": with_(viscosity={"alpha": 0.1}, density_diffusion={}, **near),
           "output": {"every": 0.025, "gauges": [0.2]}}
    return validate(raw, name="t")


def test_build_gives_the_model_in_its_initial_state():
    # Given a scene with level 0.1 m over a flat bed at dx = 0.02, When built,
    # Then the model holds 5 rows x 20 columns of fluid at rest, c0 = 10 sqrt(2 g H)
    m = build_nearfield(scene())
    assert isinstance(m, WCSPH2D) and m.time == 0.0
    assert m.diagnostics()["particles_fluid"] == 100
    assert m.c0 == pytest.approx(10 * np.sqrt(2 * 9.81 * 0.1))


def test_a_dam_fills_only_its_left_side():
    raw = {"duration": 0.05, "initial": {"dam": {"x": 0.2, "left_level": 0.2, "right_level": 0.0}},
           "nearfield": BASE}
    m = build_nearfield(validate(raw, name="dam"))
    assert m.diagnostics()["particles_fluid"] == 10 * 10


def test_a_dry_region_is_an_error():
    raw = {"duration": 0.05, "initial": {"level": -1.0}, "nearfield": BASE}
    with pytest.raises(SceneError, match="no water"):
        build_nearfield(validate(raw, name="dry"))


def test_a_coarse_run_writes_the_run_folder(tmp_path):
    # Given a tiny tank through the one run loop, with a gauge inside the near field
    sc = scene()
    s = run_scene(sc, tmp_path, progress=False, model=build_nearfield(sc))
    # Then it completes; nearfield.nc has eta(time, xs) and particle snapshots
    # with units, the ledger closes exactly (particles are counted), gauges are written
    assert s["status"] == "completed", s["reason"]
    assert s["ledger"]["nearfield"]["defect"] == 0.0
    with netCDF4.Dataset(tmp_path / "nearfield.nc") as nc:
        assert nc["eta"].dimensions == ("time", "xs")
        assert nc["px"].dimensions == ("time", "particle")
        assert nc["pp"].units == "Pa" and nc["zb"].dimensions == ("xs",)
        assert nc["time"].size == 3
        eta = nc["eta"][:]
        assert np.all(np.abs(eta - 0.1) < 0.01)
    assert (tmp_path / "gauges.nc").exists()
    json.loads((tmp_path / "summary.json").read_text())


@pytest.mark.parametrize("name", ["sph_still_tank", "sph_sloping_beach", "sph_dam_break"])
def test_shipped_sph_scenes_run_coarse(tmp_path, name):
    # Given each shipped SPH scene at dx = 5 cm for 0.05 s, Then it runs and the count is constant
    sc = load_scene(name, [("nearfield.dx", 0.05), ("duration", 0.05), ("output.every", 0.025)])
    m = build_nearfield(sc)
    n0 = m.diagnostics()["particles_fluid"]
    s = run_scene(sc, tmp_path, progress=False, model=m)
    assert s["status"] == "completed", s["reason"]
    assert m.diagnostics()["particles_fluid"] == n0


def test_an_interrupted_and_resumed_run_ends_bit_for_bit_like_an_uninterrupted_one(tmp_path):
    # Given the tiny tank run straight through, and the same run stopped after 40 steps and resumed
    sc = scene()
    a = build_nearfield(sc)
    run_scene(sc, tmp_path / "a", progress=False, model=a)
    s = run_scene(sc, tmp_path / "b", progress=False, model=build_nearfield(sc), _stop_after=40)
    assert s["status"] == "interrupted"
    b = build_nearfield(sc)
    s = run_scene(sc, tmp_path / "b", progress=False, model=b, resume=True)
    # Then both end in the same state, bit for bit
    assert s["status"] == "completed", s["reason"]
    n = a.particles.n_used
    assert b.time == a.time and b.steps == a.steps
    assert np.array_equal(a.particles.S[:8, :n], b.particles.S[:8, :n])


def test_an_sph_solitary_wave_starts_with_its_sgn_kinematics_and_keeps_its_height():
    # Given the full-SPH flagship's wave (H/d = 0.3 on d = 0.15 m) in a 3 m flat tank, dx = 1 cm
    # (no beach in it: its runup reference is removed, which the scene would otherwise refuse)
    sc = load_scene("flagship_full_sph", [("nearfield.x", [-5.5, -2.5]), ("nearfield.dx", 0.01),
                                          ("output.gauges", [-3.0]), ("reference", UNSET)])
    m = build_nearfield(sc)
    S, f = m.particles.S, m.fluid()
    x, z, w = S[K.X, f], S[K.Z, f], S[K.W, f]
    a, d, crest = 0.045, 0.15, -3.66633
    # Then the particles carry the Serre-Green-Naghdi vertical velocity w = -zeta U_x: rising
    # ahead of the crest, sinking behind it, largest at the surface (U_x = c eta_x d / (d + eta)^2)
    top = z > -0.01
    k = math.sqrt(3 * a / (4 * d * d * (d + a)))
    c = math.sqrt(9.81 * (d + a))
    eta = a / np.cosh(k * (x - crest)) ** 2
    eta_x = -2.0 * k * eta * np.tanh(k * (x - crest))
    w_exact = -(z + d) * c * d * eta_x / (d + eta) ** 2
    assert np.max(np.abs(w[top] - w_exact[top])) < 0.05 * np.max(np.abs(w_exact))
    # When it runs 0.3 s (2 m of travel would take 1 s)
    xs = np.arange(-5.0, -2.6, 0.01)
    peaks = []
    while m.time < 0.3:
        m.step(m.max_dt())
        if m.steps % 200 == 0 and m.time > 0.1:
            peaks.append(float(np.max(m.eta_at(xs))))
    # Then its crest stays within 5 % of the amplitude (measured 0.969-0.991 a; started
    # depth-uniform and hydrostatic, as before, the wave fell to 0.882 a by 0.2 s)
    assert min(peaks) >= 0.95 * a, peaks
    assert max(peaks) <= 1.03 * a, peaks


@pytest.mark.parametrize("over, message", [
    ([("nearfield.settle", -1.0)], "nearfield.settle = -1"),
    ([("nearfield.settle", "long")], "nearfield.settle"),
])
def test_settle_key_is_checked(over, message):
    with pytest.raises(SceneError, match=message):
        load_scene("sph_still_tank", over)


def test_settle_is_refused_where_it_would_damp_the_flow():
    # Given scenes whose flow starts at t = 0 (a dam, an SPH solitary wave, a wave side);
    # Then settling them is an error naming the key and the reason
    for name, extra in (("sph_dam_break", []), ("flagship_full_sph", [("nearfield.dx", 0.02)]),
                        ("sph_pulse_open", [])):
        sc = load_scene(name, [("nearfield.settle", 0.5), *extra])
        with pytest.raises(SceneError, match="nearfield.settle = 0.5: not with"):
            build_nearfield(sc)


def test_settled_still_tank_restarts_its_clock_and_keeps_its_water(tmp_path):
    # Given the still tank with half a second of settling, coarse
    sc = load_scene("sph_still_tank", [("nearfield.dx", 0.05), ("nearfield.settle", 0.5)])
    m = prepare(build_nearfield(sc), sc)
    # Then the model starts at t = 0 from the settled lattice, its water and count unchanged
    assert m.time == 0.0 and m.steps == 0 and m.settled == 0.5
    assert m.n_fluid == m.n_fluid0


def test_a_scene_that_cannot_work_is_refused_before_it_runs(tmp_path, capsys):
    from cases.cli import main
    # Given an open side with less water than one kernel support (2h = 2.6 dx = 5.2 cm at
    # dx = 2 cm) and one whose buffer zone is wider than the region
    shallow = {"duration": 0.05, "initial": {"level": 0.04},
               "nearfield": with_(right={"type": "open"})}
    wide = {"duration": 0.05, "initial": {"level": 0.2},
            "nearfield": with_(right={"type": "open"}, buffer_layers=20)}
    for raw, key, fragment in ((shallow, "nearfield.dx", "set nearfield.dx <= 0.0154"),
                               (wide, "nearfield.buffer_layers", "set nearfield.buffer_layers < 20")):
        # When built (as `wavecouple run` and `check` do)
        with pytest.raises(SceneError) as e:
            build_nearfield(validate(raw, name="t"))
        # Then the error names the key and the value to set
        assert str(e.value).startswith(key) and fragment in str(e.value), str(e.value)
    # and `wavecouple run` exits 2 with that one line, before writing anything
    path = tmp_path / "shallow.toml"
    path.write_text('duration = 0.05\n[initial]\nlevel = 0.04\n[nearfield]\nx = [0.0, 0.4]\n'
                    'dx = 0.02\nleft = {type = "wall"}\nright = {type = "open"}\n')
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    assert "nearfield.dx = 0.02" in capsys.readouterr().err
    assert not (tmp_path / "out" / "summary.json").exists()
