"""Fuzzed corpus that reaches the time loop: mutated scenes run a few steps, stop, resume.

``test_fuzz.py`` breaks scenes and checks that the validation refuses them
cleanly; its scenes never run. Here the shipped scenes (the far-field, SPH and
coupled ones, and far-field scenes cut in two with an SPH region) are changed 1
to 3 times by mutations that mostly keep them valid: any number of the scene
scaled (0.3x to 3x), the numerical options set to each allowed choice (far
field: limiter, flux, order, dispersion, friction, breaking; near field: each
viscosity and density-diffusion model or "none", slip, kernel-gradient
correction, sound speed, CFL, smoothing ratio, buffer layers, an open side's
measuring), boundary types swapped among the allowed ones, a gauge moved, and
now and then one of ``test_fuzz``'s breaking mutations. The scenes are then
made small (coarse grids: at most 4,000 cells and about 6,000 particles) and
each runs through ``cases.runloop.run_scene`` for 1 to 12 steps into a fresh
folder; one in three is then resumed (``resume_run``, which reads the folder's
scene.json back) for a few more steps.

The only acceptable outcomes:

- a ``SceneError`` (load, build or resume) that names a key of the contract,
  on one line;
- a run whose summary.json says ``interrupted`` (the test's stop after its
  steps) or ``completed``, or ``failed`` with a reason that is a detected
  numerical blow-up (``BlowUp``: time, place and quantity) or the particle
  store's capacity (``CapacityError``), never another exception;
- and in every case a run folder whose netCDF files open, with a finite
  far-field state in every record written and summary.json no longer
  ``running``.

Default run: 60 scenes in-process and 6 through ``wavecouple run`` (about
1 minute on 2 cores). ``-m slow``: 3,000 scenes (about 2,000 of them reach the time loop).
"""
import copy
import json
import math
import subprocess
import sys
import tomllib

import netCDF4
import numpy as np
import pytest
from hypothesis import Phase, event, given, settings
from hypothesis import strategies as st

from test_fuzz import (BASES, FAR_MUTATIONS, FUZZ_SETTINGS, NEAR_MUTATIONS, _coupled_bases,
                       dumps, get, leaf_paths, names_key)
from cases.runloop import resume_run, run_scene
from cases.scene import SceneError, load_scene

RUN_BASES = {**BASES, **_coupled_bases()}
MAX_CELLS = 4_000
MAX_PARTICLES = 6_000

# the numerical options and what each may be set to (every allowed value, and "none")
FAR_CHOICES = {
    "limiter": ["minmod", "vanleer", "mc", "superbee"],
    "flux": ["hll", "hllc", "central-upwind", "rusanov"],
    "order": [1, 2, 3],
    "cfl": [0.1, 0.3, 0.45],
    "dispersion": [{"model": "sgn"}, {"model": "sgn", "alpha": 1.159}, None],
    "friction": [{"model": "manning", "n": 0.012}, {"model": "manning", "n": 0.05}, None],
    "breaking": [{}, {"eta_over_h": 0.6}, None],
}
NEAR_CHOICES = {
    "viscosity": [{"model": "artificial", "alpha": 0.02}, {"model": "artificial", "alpha": 0.01,
                                                          "beta": 0.5},
                  {"model": "laminar", "nu": 1e-4},
                  {"model": "mixing_length", "length": 0.02},
                  {"model": "mixing_length", "length": 0.02, "rate": "vorticity", "alpha": 0.01},
                  {"model": "breaking", "alpha": 0.02, "alpha_broken": 0.1}, "none", None],
    "density_diffusion": [{"model": "fourtakas"}, {"model": "antuono", "delta": 0.05},
                          {"model": "molteni"}, "none", None],
    "slip": ["free-slip", "no-slip"],
    "kernel_gradient_correction": [{}, "none"],
    "cfl": [0.1, 0.25],
    "smoothing_ratio": [1.0, 1.3, 2.0],
    "buffer_layers": [1, 4, 12],
    "sound_speed": [None],
}
OPEN_SIDE_CHOICES = {"method": ["riemann", "imposed"]}
COUPLED_SIDE_CHOICES = {"measure": ["kernel", "volume"], "datum": ["reading", "rest"],
                        "profile": ["uniform", "dispersive"], "surface_offset": ["auto", "hold", "follow"],
                        "method": ["riemann", "imposed"]}
SIDE_TYPES = {"farfield": ["wall", "open", {"type": "level", "level": None},
                           {"type": "discharge", "q": 0.05}],
              "nearfield": ["wall", "open", {"type": "level", "level": None},
                            {"type": "discharge", "q": 0.05}]}


def m_scale(draw, raw, info):
    """Any number of the scene (not a name) times 0.3-3: levels, amplitudes, sizes, positions."""
    paths = [p for p in leaf_paths(raw)
             if isinstance(get(raw, p), (int, float)) and not isinstance(get(raw, p), bool)]
    if not paths:
        return None
    path = draw(st.sampled_from(paths))
    value = get(raw, path)
    factor = draw(st.sampled_from([0.3, 0.5, 0.9, 1.1, 2.0, 3.0]))
    new = value * factor
    if isinstance(value, int):
        new = max(1, int(round(new)))
    get(raw, path[:-1])[path[-1]] = new
    return f"scale {path} x {factor}"


def _model_table(draw, raw):
    """(name, table) of one of the scene's models, or (name, None) when it has none that is a table."""
    model = draw(st.sampled_from([m for m in ("farfield", "nearfield") if isinstance(raw.get(m), dict)]
                                 or ["farfield"]))
    t = raw.get(model)
    return model, (t if isinstance(t, dict) else None)


def m_choice(draw, raw, info):
    """A numerical option of either model set to one of its allowed values (None: removed)."""
    model, t = _model_table(draw, raw)
    if t is None:
        return None
    choices = FAR_CHOICES if model == "farfield" else NEAR_CHOICES
    key = draw(st.sampled_from(sorted(choices)))
    value = copy.deepcopy(draw(st.sampled_from(choices[key])))
    if value is None:
        t.pop(key, None)
    else:
        t[key] = value
    return f"{model}.{key} = {value!r}"


def m_side(draw, raw, info):
    """A side's type among the allowed ones, or an open or coupled side's option."""
    model, t = _model_table(draw, raw)
    if t is None:
        return None
    side = draw(st.sampled_from(["left", "right"]))
    cur = t.get(side)
    options = {"farfield": COUPLED_SIDE_CHOICES, "open": OPEN_SIDE_CHOICES, "level": OPEN_SIDE_CHOICES,
               "discharge": OPEN_SIDE_CHOICES}.get(cur.get("type")) if isinstance(cur, dict) else None
    if model == "nearfield" and options and draw(st.booleans()):
        key = draw(st.sampled_from(sorted(options)))
        cur[key] = draw(st.sampled_from(options[key]))
        return f"{model}.{side}.{key} = {cur[key]!r}"
    if isinstance(cur, dict) and cur.get("type") in ("farfield", "nearfield"):
        return None  # the coupled join stays (test_fuzz breaks it)
    new = copy.deepcopy(draw(st.sampled_from(SIDE_TYPES[model])))
    if isinstance(new, str):
        new = {"type": new}
    if "level" in new and new["level"] is None:
        new["level"] = info["level"]
    t[side] = new
    return f"{model}.{side} = {new!r}"


def m_break(draw, raw, info):
    """One of test_fuzz's breaking mutations (the scene is then usually refused)."""
    mutations = NEAR_MUTATIONS if "nearfield" in raw else FAR_MUTATIONS
    return draw(st.sampled_from(mutations))(draw, raw, info)


RUN_MUTATIONS = [m_scale, m_scale, m_choice, m_choice, m_side, m_break]


def _small(raw):
    """Coarsen the grids so that a few steps cost a fraction of a second."""
    far, near = raw.get("farfield"), raw.get("nearfield")
    if isinstance(far, dict):
        x = far.get("x")
        if isinstance(x, list) and len(x) == 2 and all(isinstance(a, (int, float))
                                                       and math.isfinite(a) for a in x):
            length = abs(x[1] - x[0])
            cells = far.get("cells")
            dx = far.get("dx")
            if isinstance(cells, int) and not isinstance(cells, bool) and cells > MAX_CELLS:
                far["cells"] = MAX_CELLS
            if isinstance(dx, (int, float)) and not isinstance(dx, bool) and 0 < dx < length / MAX_CELLS:
                far["dx"] = length / MAX_CELLS
    if isinstance(near, dict):
        x, dx = near.get("x"), near.get("dx")
        level = raw.get("initial", {}).get("level", 0.5) if isinstance(raw.get("initial"), dict) else 0.5
        if (isinstance(x, list) and len(x) == 2
                and all(isinstance(a, (int, float)) and math.isfinite(a) and abs(a) < 1e6 for a in x)
                and isinstance(dx, (int, float)) and not isinstance(dx, bool)
                and math.isfinite(dx) and dx > 0 and x[0] != x[1]):
            # area the particles fill: the region's length times a generous height
            height = 1.0
            if isinstance(level, (int, float)) and math.isfinite(level):
                height = max(1.0, abs(level) + 1.0)
            length = abs(x[1] - x[0])
            if length * height / dx ** 2 > MAX_PARTICLES:
                # the nearest spacing that divides the region into whole columns
                near["dx"] = length / max(1, math.floor(length / math.sqrt(length * height / MAX_PARTICLES)))
    return raw


@st.composite
def runnable_scenes(draw):
    """(base name, what was done, raw scene, steps, resume steps or 0)."""
    from test_fuzz import _info
    name = draw(st.sampled_from(sorted(RUN_BASES)))
    raw = copy.deepcopy(RUN_BASES[name])
    info = _info(RUN_BASES[name])
    done = []
    for m in draw(st.lists(st.sampled_from(RUN_MUTATIONS), min_size=1, max_size=3)):
        label = m(draw, raw, info)
        if label:
            done.append(label)
    _small(raw)
    steps = draw(st.integers(1, 12))
    more = draw(st.sampled_from([0, 0, 3]))
    return name, done, raw, steps, more


ALLOWED_FAILURES = ("BlowUp: ", "CapacityError: ")


def _check_folder(out, summary):
    """The run folder is valid: its netCDF files open, the far field is finite, the status final."""
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] in ("completed", "interrupted", "failed"), s["status"]
    assert s["status"] == summary["status"]
    for f in sorted(out.glob("*.nc")):
        with netCDF4.Dataset(f) as nc:
            assert "time" in nc.variables, f.name
            n = nc.dimensions["time"].size
            assert n >= 1, f"{f.name}: no record"
            if f.name == "farfield.nc":
                for v in ("h", "u", "eta"):
                    a = np.asarray(nc[v][:n], float)
                    assert np.all(np.isfinite(a)), f"{f.name}:{v} holds a non-finite value"
    if s["status"] == "failed":
        assert s["reason"].startswith(ALLOWED_FAILURES), s["reason"]


def run_case(case, tmp_path):
    """Load, run a few steps, maybe resume; returns the outcome's label."""
    name, done, raw, steps, more = case
    text = dumps(raw)
    path = tmp_path / "scene.toml"
    path.write_text(text)
    out = tmp_path / "run"
    try:
        scene = load_scene(str(path))
        summary = run_scene(scene, out, progress=False, _stop_after=steps)
        _check_folder(out, summary)
        if more and summary["status"] == "interrupted":
            summary = resume_run(out, progress=False, _stop_after=more)
            _check_folder(out, summary)
            return f"resumed, {summary['status']}"
        return summary["status"] if summary["status"] != "failed" else summary["reason"].split(":")[0]
    except SceneError as e:
        msg = str(e)
        assert names_key(msg) or msg.startswith("--resume "), f"not naming a key: {msg!r}"
        assert "\n" not in msg, f"not one line: {msg!r}"
        return "SceneError"


def _outcome(case, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    try:
        label = run_case(case, tmp)
    except AssertionError:
        raise
    except Exception as e:  # noqa: BLE001 - the user would see a traceback: the defect to report
        name, done, raw, steps, more = case
        raise AssertionError(f"{type(e).__name__}: {e}\nbase {name} after {done}, {steps} steps "
                             f"(+{more})\n{dumps(raw)}") from e
    event(label)
    return label


@settings(max_examples=60, **FUZZ_SETTINGS)
@given(case=runnable_scenes())
def test_fuzzed_scenes_run_stop_and_resume_without_a_traceback(case, tmp_path_factory):
    # Given a shipped scene changed 1-3 times, made small
    # When it runs a few steps, stops, and is sometimes resumed
    # Then it is refused naming a key, or stops, completes or fails on a detected blow-up,
    # leaving a valid run folder; nothing else is raised
    _outcome(case, tmp_path_factory)


@pytest.mark.slow
@settings(max_examples=3000, **FUZZ_SETTINGS)
@given(case=runnable_scenes())
def test_fuzzed_scenes_run_slow(case, tmp_path_factory):
    _outcome(case, tmp_path_factory)


def test_fuzzed_runs_through_the_command_line(tmp_path):
    # Given 6 fuzzed scenes that validate, written to files
    corpus = []

    @settings(max_examples=200, phases=[Phase.generate], **FUZZ_SETTINGS)
    @given(case=runnable_scenes())
    def collect(case):
        if len(corpus) >= 6:
            return
        p = tmp_path / f"s{len(corpus)}.toml"
        p.write_text(dumps(case[2]))
        try:
            load_scene(str(p))
        except SceneError:
            return
        corpus.append(p)

    collect()
    assert len(corpus) == 6
    for p in corpus:
        # When each runs through `wavecouple run` for a tenth of its duration at most
        sc = tomllib.loads(p.read_text())
        duration = sc.get("duration", 1.0)
        r = subprocess.run([sys.executable, "-m", "cases", "run", str(p), "--out", str(tmp_path / p.stem),
                            "--set", f"duration={min(0.1 * duration, 0.02)}"],
                           capture_output=True, text=True, timeout=300)
        # Then it exits 0 (completed), 1 (a detected blow-up, said in one line) or 2 (refused),
        # never with a traceback, and leaves a valid folder
        where = f"{p.read_text()}\nstdout: {r.stdout}\nstderr: {r.stderr}"
        assert "Traceback" not in r.stderr + r.stdout, where
        assert r.returncode in (0, 1, 2), where
        if r.returncode != 2:
            summary = json.loads((tmp_path / p.stem / "summary.json").read_text())
            _check_folder(tmp_path / p.stem, summary)
