"""Tests of cases.scene: validation of scene files against ../shared/CASE_FORMAT.md.

Every invalid scene must raise a ``SceneError`` whose message names the
offending key as a dotted path and says what is allowed; defaults must be the
documented ones; ``--set`` overrides must parse TOML values and replace
``cells`` by ``dx`` (and back). Given / When / Then. No model is run: about
a second.
"""
import copy

import pytest

from cases.build import build
from cases.scene import (SceneError, apply_overrides, load_scene, parse_override,
                         shipped_scenes, validate)


def base():
    """A minimal valid scene: a 10 m closed basin of still water, 50 cells."""
    return {
        "duration": 0.5,
        "initial": {"level": 1.0},
        "farfield": {"x": [0.0, 10.0], "cells": 50,
                     "left": {"type": "wall"}, "right": {"type": "wall"}},
    }


def setkey(raw, dotted, value):
    d = raw
    parts = dotted.split(".")
    for p in parts[:-1]:
        d = d.setdefault(p, {})
    d[parts[-1]] = value
    return raw


def delkey(raw, dotted):
    d = raw
    parts = dotted.split(".")
    for p in parts[:-1]:
        d = d[p]
    del d[parts[-1]]
    return raw


def error_of(raw):
    with pytest.raises(SceneError) as info:
        validate(raw)
    return str(info.value)


def assert_names(message, *fragments):
    for f in fragments:
        assert f in message, f"{f!r} not in the message {message!r}"


# ---------------------------------------------------------------------------
# the minimal scene is valid, with the documented defaults
# ---------------------------------------------------------------------------

def test_minimal_scene_is_valid_with_documented_defaults():
    # Given a scene with only duration, initial.level and a far field
    # When it is validated
    scene = validate(base())
    # Then the documented defaults apply
    assert scene.gravity == 9.81
    assert scene.output.every == pytest.approx(0.5 / 100)
    assert scene.output.wet_depth == 0.001
    assert scene.output.gauges == []
    assert scene.output.gauge_every is None
    assert scene.initial.velocity == 0.0
    assert scene.initial.dam is None and scene.initial.solitary is None
    assert scene.farfield.cells == 50 and scene.farfield.dx == pytest.approx(0.2)
    assert scene.farfield.flux == "hll"
    # the limiter left to the model is van Leer's for plain shallow water
    assert scene.farfield.limiter in (None, "vanleer")
    assert build(scene).limiter == "vanleer"
    assert scene.farfield.order == 2 and 0.0 < scene.farfield.cfl <= 0.5
    assert scene.farfield.dispersion is None and scene.farfield.friction is None
    assert scene.farfield.breaking is None and scene.reference is None
    # and the default bed is flat at z = 0
    assert list(scene.bed([0.0, 3.0, 10.0])) == [0.0, 0.0, 0.0]


def test_load_scene_takes_the_name_from_the_file_stem(tmp_path):
    # Given a scene file without a `name` key
    p = tmp_path / "my_basin.toml"
    p.write_text('duration = 2.0\n[initial]\nlevel = 1.0\n'
                 '[farfield]\nx = [0.0, 10.0]\ncells = 50\n'
                 'left = {type = "wall"}\nright = {type = "wall"}\n')
    # When it is loaded
    scene = load_scene(p)
    # Then its name is the stem, its source the path, and the defaults hold
    assert scene.name == "my_basin"
    assert scene.source == str(p)
    assert scene.gravity == 9.81
    assert scene.output.every == pytest.approx(0.02)
    assert scene.output.wet_depth == 0.001


def test_an_explicit_name_wins_over_the_file_stem(tmp_path):
    # Given a scene file with name = "other"
    p = tmp_path / "stem.toml"
    p.write_text('name = "other"\nduration = 2.0\n[initial]\nlevel = 1.0\n'
                 '[farfield]\nx = [0.0, 10.0]\ncells = 50\n'
                 'left = {type = "wall"}\nright = {type = "wall"}\n')
    # When it is loaded, Then the name is the key's
    assert load_scene(p).name == "other"


def test_dx_gives_the_number_of_cells():
    # Given dx = 0.25 m over 10 m instead of cells
    raw = base()
    delkey(raw, "farfield.cells")
    setkey(raw, "farfield.dx", 0.25)
    # When validated, Then there are 40 cells of 0.25 m
    far = validate(raw).farfield
    assert far.cells == 40 and far.dx == pytest.approx(0.25)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_every_documented_order_is_accepted(order):
    # Given farfield.order in 1, 2, 3, When validated, Then it is kept
    assert validate(setkey(base(), "farfield.order", order)).farfield.order == order


def test_a_wave_sides_still_level_reaches_the_model():
    # Given a wave side with a still level 1 mm below the initial level 1.0 m (bed at 0)
    raw = setkey(base(), "farfield.left", {"type": "wave", "level": 0.999,
                                           "wave": {"kind": "sine", "amplitude": 0.01, "period": 2.0}})
    # When built, Then the side generates about, and absorbs towards, that level's depth
    model = build(validate(raw))
    assert model.left.level == 0.999
    assert model._params[0, 3] == pytest.approx(0.999)
    assert "still level 0.999 m" in model.left.describe()


def test_cfl_of_one_is_accepted():
    # Given the upper end of (0, 1], When validated, Then it is kept
    assert validate(setkey(base(), "farfield.cfl", 1.0)).farfield.cfl == 1.0


def test_every_shipped_scene_validates():
    # Given the scenes shipped in cases/scenes/, When each is loaded, Then none raises
    names = shipped_scenes()
    assert "lake_at_rest_island" in names
    for name in names:
        assert load_scene(name).name == name


# ---------------------------------------------------------------------------
# invalid scenes: the message names the dotted key and what is allowed
# ---------------------------------------------------------------------------

def _no_duration(r):
    return delkey(r, "duration")


def _neither(r):
    return delkey(r, "farfield.cells")


def _dx(value):
    def f(r):
        delkey(r, "farfield.cells")
        return setkey(r, "farfield.dx", value)
    return f


def _set(key, value):
    return lambda r: setkey(r, key, value)


def _del(key):
    return lambda r: delkey(r, key)


INVALID = [
    # (id, change to the base scene, fragments the message must contain)
    ("missing duration", _no_duration, ["duration", "required", "number"]),
    ("zero duration", _set("duration", 0.0), ["duration", "> 0"]),
    ("unknown top-level key", _set("durration", 1.0),
     ["durration", "unknown key", "duration", "farfield"]),
    ("unknown farfield key", _set("farfield.celss", 10),
     ["farfield.celss", "unknown key", "[farfield]", "cells", "dx"]),
    ("both cells and dx", _set("farfield.dx", 0.2), ["farfield", "exactly one", "cells", "dx"]),
    ("neither cells nor dx", _neither, ["farfield", "exactly one", "cells", "dx"]),
    ("cells < 4", _set("farfield.cells", 3), ["farfield.cells", ">= 4"]),
    ("cells zero", _set("farfield.cells", 0), ["farfield.cells", ">= 4"]),
    ("cells a float", _set("farfield.cells", 100.0), ["farfield.cells", "integer"]),
    ("cells a bool", _set("farfield.cells", True), ["farfield.cells", "integer"]),
    ("cells a string", _set("farfield.cells", "100"), ["farfield.cells", "integer"]),
    ("negative dx", _dx(-0.1), ["farfield.dx", "> 0"]),
    ("zero dx", _dx(0.0), ["farfield.dx", "> 0"]),
    ("dx not dividing the length", _dx(0.3), ["farfield.dx", "whole cells"]),
    ("dx giving < 4 cells", _dx(5.0), ["farfield.dx", "at least 4"]),
    ("inverted extent", _set("farfield.x", [5.0, 1.0]),
     ["farfield.x", "x_end must be greater than x_start"]),
    ("equal extent", _set("farfield.x", [1.0, 1.0]), ["farfield.x", "x_end must be greater"]),
    ("extent of one number", _set("farfield.x", [1.0]), ["farfield.x", "[x_start, x_end]"]),
    ("extent of three numbers", _set("farfield.x", [0.0, 1.0, 2.0]),
     ["farfield.x", "[x_start, x_end]"]),
    ("extent a number", _set("farfield.x", 10.0), ["farfield.x", "[x_start, x_end]"]),
    ("extent with a string", _set("farfield.x", [0.0, "ten"]),
     ["farfield.x", "[x_start, x_end]"]),
    ("missing extent", _del("farfield.x"), ["farfield.x", "required"]),
    ("bed points not increasing", _set("bed.points", [[0.0, 0.0], [5.0, 1.0], [3.0, 0.0]]),
     ["bed.points", "strictly increasing"]),
    ("bed points repeated x", _set("bed.points", [[0.0, 0.0], [0.0, 1.0]]),
     ["bed.points", "strictly increasing"]),
    ("bed point not a pair", _set("bed.points", [[0.0, 0.0], [1.0]]),
     ["bed.points[1]", "[x, z]"]),
    ("bump with zero half width",
     _set("bed.bumps", [{"center": 5.0, "half_width": 0.0, "height": 0.2}]),
     ["bed.bumps[0].half_width", "> 0"]),
    ("bump with an unknown key",
     _set("bed.bumps", [{"center": 5.0, "half_width": 1.0, "height": 0.2, "width": 1}]),
     ["bed.bumps[0].width", "unknown key", "half_width"]),
    ("dam outside the domain", _set("initial.dam", {"x": 20.0, "left_level": 1.0,
                                                    "right_level": 0.5}),
     ["initial.dam.x", "inside the domain"]),
    ("dam on the domain's end", _set("initial.dam", {"x": 0.0, "left_level": 1.0,
                                                     "right_level": 0.5}),
     ["initial.dam.x", "inside the domain"]),
    ("gauge beyond the right end", _set("output.gauges", [2.0, 11.0]),
     ["output.gauges[1]", "outside the domain"]),
    ("gauge beyond the left end", _set("output.gauges", [-0.5]),
     ["output.gauges[0]", "outside the domain"]),
    ("gauges not numbers", _set("output.gauges", ["a"]), ["output.gauges", "x positions"]),
    ("unknown output key", _set("output.snapshots", 10),
     ["output.snapshots", "unknown key", "every", "gauges"]),
    ("negative every", _set("output.every", -1.0), ["output.every", "> 0"]),
    ("negative wet_depth", _set("output.wet_depth", -1.0), ["output.wet_depth", "> 0"]),
    ("boundary of unknown type", _set("farfield.left", {"type": "sponge"}),
     ["farfield.left.type", "sponge", "'wall'", "'open'", "'discharge'", "'level'", "'wave'"]),
    ("boundary without type", _set("farfield.right", {}), ["farfield.right.type", "required",
                                                           "'wall'"]),
    ("missing boundary", _del("farfield.right"), ["farfield.right", "required", "wall"]),
    ("extra key on a wall", _set("farfield.left", {"type": "wall", "q": 1.0}),
     ["farfield.left.q", "unknown key"]),
    ("discharge without q", _set("farfield.left", {"type": "discharge"}),
     ["farfield.left.q", "required", "number"]),
    ("level at the bed", _set("farfield.right", {"type": "level", "level": 0.0}),
     ["farfield.right.level", "at or below the bed"]),
    ("level below the bed", _set("farfield.right", {"type": "level", "level": -0.2}),
     ["farfield.right.level", "at or below the bed"]),
    ("level without level", _set("farfield.right", {"type": "level"}),
     ["farfield.right.level", "required"]),
    ("wave without kind", _set("farfield.left", {"type": "wave",
                                                 "wave": {"amplitude": 0.1, "crest": -5.0}}),
     ["farfield.left.wave.kind", "required", "'solitary'", "'sine'"]),
    ("wave of kind stokes", _set("farfield.left", {"type": "wave",
                                                   "wave": {"kind": "stokes",
                                                            "amplitude": 0.1, "period": 2.0}}),
     ["farfield.left.wave.kind", "stokes", "'solitary'", "'sine'", "'cnoidal'"]),
    ("cnoidal wave too short for its depth", _set("farfield.left", {"type": "wave",
                                                                    "wave": {"kind": "cnoidal",
                                                                             "amplitude": 0.1,
                                                                             "period": 0.5}}),
     ["farfield.left.wave", "cnoidal", "period"]),
    ("wave without its table", _set("farfield.left", {"type": "wave"}),
     ["farfield.left.wave", "required", "solitary", "sine"]),
    ("sine wave without period", _set("farfield.left", {"type": "wave",
                                                        "wave": {"kind": "sine",
                                                                 "amplitude": 0.1}}),
     ["farfield.left.wave.period", "required"]),
    ("negative wave ramp", _set("farfield.left", {"type": "wave", "ramp": -1.0,
                                                  "wave": {"kind": "sine", "amplitude": 0.1,
                                                           "period": 2.0}}),
     ["farfield.left.ramp", ">= 0"]),
    ("ramp on a solitary wave", _set("farfield.left", {"type": "wave", "ramp": 2.0,
                                                       "wave": {"kind": "solitary", "amplitude": 0.1,
                                                                "crest": -5.0}}),
     ["farfield.left.ramp", "periodic wave"]),
    ("wave side's still level below the bed", _set("farfield.left", {"type": "wave", "level": -50.0,
                                                                   "wave": {"kind": "sine",
                                                                            "amplitude": 0.1,
                                                                            "period": 2.0}}),
     ["farfield.left.level", "below the bed"]),
    ("wave side's still level a string", _set("farfield.left", {"type": "wave", "level": "low",
                                                              "wave": {"kind": "sine",
                                                                       "amplitude": 0.1,
                                                                       "period": 2.0}}),
     ["farfield.left.level", "number"]),
    ("breaking without dispersion", _set("farfield.breaking", {}),
     ["farfield.breaking", "farfield.dispersion"]),
    ("cfl above one", _set("farfield.cfl", 1.5), ["farfield.cfl", "(0, 1]"]),
    ("cfl zero", _set("farfield.cfl", 0.0), ["farfield.cfl", "> 0"]),
    ("order 4", _set("farfield.order", 4), ["farfield.order", "1, 2, 3"]),
    ("order 0", _set("farfield.order", 0), ["farfield.order", "1, 2, 3"]),
    ("limiter foo", _set("farfield.limiter", "foo"),
     ["farfield.limiter", "foo", "'minmod'", "'vanleer'", "'mc'", "'superbee'"]),
    ("flux foo", _set("farfield.flux", "foo"), ["farfield.flux", "'hll'", "'hllc'"]),
    ("friction without n", _set("farfield.friction", {"model": "manning"}),
     ["farfield.friction.n", "required"]),
    ("friction of unknown model", _set("farfield.friction", {"model": "chezy", "n": 0.01}),
     ["farfield.friction.model", "'manning'"]),
    ("dispersion of unknown model", _set("farfield.dispersion", {"model": "kdv"}),
     ["farfield.dispersion.model", "'sgn'"]),
    ("reference analytic foo", _set("reference", {"analytic": "foo"}),
     ["reference.analytic", "foo", "'ritter'", "'stoker'", "'bump'"]),
    ("reference norm foo", _set("reference", {"analytic": "ritter", "norm": "L3"}),
     ["reference.norm", "'L1'", "'max'"]),
    ("missing initial", _del("initial"), ["initial", "required", "level"]),
    ("initial level a string", _set("initial.level", "high"), ["initial.level", "number"]),
    ("gravity negative", _set("gravity", -9.81), ["gravity", "> 0"]),
    ("no model at all", _del("farfield"), ["farfield", "nearfield"]),
    ("a basin dry everywhere that no side fills", _set("initial.level", -0.5),
     ["initial.level", "dry everywhere", "no side brings water in"]),
]


@pytest.mark.parametrize("change, fragments", [c[1:] for c in INVALID],
                         ids=[c[0] for c in INVALID])
def test_invalid_scene_names_the_key_and_what_is_allowed(change, fragments):
    # Given the minimal valid scene with one thing wrong
    raw = change(base())
    # When it is validated
    message = error_of(raw)
    # Then the SceneError names the dotted key and what is allowed
    assert_names(message, *fragments)


def test_scene_error_is_a_value_error():
    # Given an invalid scene, When validated, Then the error is also a ValueError
    with pytest.raises(ValueError):
        validate(delkey(base(), "duration"))


def test_validation_does_not_change_the_raw_dict():
    # Given a raw scene
    raw = base()
    before = copy.deepcopy(raw)
    # When it is validated, Then the dict is untouched
    validate(raw)
    assert raw == before


# ---------------------------------------------------------------------------
# scene files
# ---------------------------------------------------------------------------

def test_a_file_that_is_not_toml_is_a_scene_error(tmp_path):
    # Given a file of garbage
    p = tmp_path / "garbage.toml"
    p.write_text("duration = = 3\n[[[farfield\n")
    # When it is loaded
    with pytest.raises(SceneError) as info:
        load_scene(p)
    # Then the message names the file and says it is not valid TOML
    assert_names(str(info.value), str(p), "not valid TOML")


def test_a_binary_file_is_a_scene_error(tmp_path):
    # Given a file that is not text
    p = tmp_path / "binary.toml"
    p.write_bytes(b"\xff\xfe\x00\x81duration")
    # When it is loaded, Then a SceneError (not a UnicodeDecodeError) names the file
    with pytest.raises(SceneError) as info:
        load_scene(p)
    assert str(p) in str(info.value)


def test_an_invalid_key_in_a_file_is_named(tmp_path):
    # Given a file with farfield.cells = 2
    p = tmp_path / "few.toml"
    p.write_text('duration = 1.0\n[initial]\nlevel = 1.0\n'
                 '[farfield]\nx = [0.0, 10.0]\ncells = 2\n'
                 'left = {type = "wall"}\nright = {type = "wall"}\n')
    # When loaded, Then the message names farfield.cells
    with pytest.raises(SceneError, match=r"farfield\.cells"):
        load_scene(p)


def test_an_unknown_scene_name_lists_the_shipped_scenes(tmp_path, monkeypatch):
    # Given a name that is neither a file nor a shipped scene
    monkeypatch.chdir(tmp_path)
    # When it is loaded
    with pytest.raises(SceneError) as info:
        load_scene("no_such_scene")
    # Then the message says so and lists the shipped scenes
    assert_names(str(info.value), "no_such_scene", "not a shipped scene", "lake_at_rest_island")


def test_a_shipped_scene_loads_by_name(tmp_path, monkeypatch):
    # Given a working directory without scene files
    monkeypatch.chdir(tmp_path)
    # When a shipped scene is loaded by its name
    scene = load_scene("dam_break_ritter")
    # Then it comes from cases/scenes/
    assert scene.name == "dam_break_ritter"
    assert scene.source.endswith("cases/scenes/dam_break_ritter.toml")


# ---------------------------------------------------------------------------
# --set overrides
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("text, key, value", [
    ("farfield.cells=400", "farfield.cells", 400),
    ("duration=1.0", "duration", 1.0),
    (" duration = 2.5 ", "duration", 2.5),
    ("name=my_run", "name", "my_run"),
    ('name="quoted run"', "name", "quoted run"),
    ("output.gauges=[1.0, 2.0]", "output.gauges", [1.0, 2.0]),
    ('farfield.left={type = "open"}', "farfield.left", {"type": "open"}),
    ("description=a=b", "description", "a=b"),
])
def test_parse_override_reads_a_toml_value(text, key, value):
    # Given KEY=VALUE, When parsed, Then the key is dotted and the value a TOML value
    k, v = parse_override(text)
    assert k == key
    assert v == value
    assert type(v) is type(value)


@pytest.mark.parametrize("text", ["farfield.cells", "=400", "farfield..cells=4", ".cells=4"])
def test_an_invalid_override_is_a_scene_error(text):
    # Given an override without '=' or with an empty key part
    # When parsed, Then a SceneError shows the text and the expected form
    with pytest.raises(SceneError) as info:
        parse_override(text)
    assert_names(str(info.value), "--set", repr(text))


def test_override_of_cells_replaces_dx():
    # Given a scene with dx
    raw = base()
    delkey(raw, "farfield.cells")
    setkey(raw, "farfield.dx", 0.25)
    # When farfield.cells=400 is applied
    new = apply_overrides(raw, [parse_override("farfield.cells=400")])
    # Then dx is gone, cells = 400, the scene validates, and the original is unchanged
    assert "dx" not in new["farfield"] and new["farfield"]["cells"] == 400
    assert validate(new).farfield.cells == 400
    assert raw["farfield"]["dx"] == 0.25 and "cells" not in raw["farfield"]


def test_override_of_dx_replaces_cells():
    # Given a scene with cells, When farfield.dx=0.5 is applied
    new = apply_overrides(base(), [parse_override("farfield.dx=0.5")])
    # Then cells is gone and the grid has 20 cells
    assert "cells" not in new["farfield"]
    assert validate(new).farfield.cells == 20


def test_override_creates_a_missing_table_and_sets_a_string():
    # Given a scene without [output] and without a name
    raw = base()
    # When output.every and name are overridden
    new = apply_overrides(raw, [parse_override("output.every=0.1"),
                                parse_override("name=coarse")])
    # Then both apply
    scene = validate(new)
    assert scene.output.every == 0.1 and scene.name == "coarse"


def test_override_through_a_value_that_is_not_a_table_is_a_scene_error():
    # Given duration, a number, When duration.x=1 is applied, Then a SceneError names it
    with pytest.raises(SceneError) as info:
        apply_overrides(base(), [parse_override("duration.x=1")])
    assert_names(str(info.value), "duration.x", "not a table")


def test_an_override_that_makes_the_scene_invalid_names_the_key(tmp_path):
    # Given a valid file, When loaded with farfield.cells=2
    p = tmp_path / "ok.toml"
    p.write_text('duration = 1.0\n[initial]\nlevel = 1.0\n'
                 '[farfield]\nx = [0.0, 10.0]\ndx = 0.1\n'
                 'left = {type = "wall"}\nright = {type = "wall"}\n')
    assert load_scene(p, [parse_override("farfield.cells=400")]).farfield.cells == 400
    # Then the SceneError names farfield.cells
    with pytest.raises(SceneError, match=r"farfield\.cells = 2"):
        load_scene(p, [parse_override("farfield.cells=2")])
