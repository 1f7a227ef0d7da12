"""Tests of ``wavecouple study`` (cases.study): variants, errors, wall times, table and plot.

The studies are tiny (40-160 cells, a fraction of a second of simulated time);
one runs on a dask LocalCluster (skipped without dask.distributed).
Given / When / Then. About 20 s (30 s on a busy machine).
"""
import argparse
import csv
import json
import sys

import numpy as np
import pytest

from cases import study as st
from cases.cli import main
from cases.scene import UNSET, SceneError
from _helpers import assert_clean_error

# the Ritter dam break, short: the front travels 2 sqrt(g) t = 1.9 m in 0.3 s
RITTER = ["dam_break_ritter", "--set", "duration=0.3", "--set", "output.every=0.15"]

TINY = """\
description = "a tiny dam break without a [reference]"
duration = 0.2

[initial]
level = 1.0
dam = {x = 5.0, left_level = 1.0, right_level = 0.5}

[farfield]
x = [0.0, 10.0]
cells = 40
left = {type = "wall"}
right = {type = "wall"}

[output]
every = 0.1
"""


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# ---------------------------------------------------------------------------
# the --vary syntax
# ---------------------------------------------------------------------------

def test_vary_values_are_toml_values_split_at_top_level_commas():
    # Given a --vary whose values hold commas inside braces, brackets and quotes
    text = 'farfield.x=[0.0, 10.0],[0.0, 20.0]'
    # When parsed, Then each bracketed array is one value
    assert st.parse_vary(text) == ("farfield.x", [[0.0, 10.0], [0.0, 20.0]])
    # and inline tables and quoted strings keep their commas; bare words are strings
    key, vals = st.parse_vary('a.b={model = "sgn", alpha = 1.0},"x,y",hll,3,2.5,true')
    assert key == "a.b"
    assert vals == [{"model": "sgn", "alpha": 1.0}, "x,y", "hll", 3, 2.5, True]


def test_unset_removes_a_key_and_quoted_unset_is_a_string():
    # Given the bare word unset and the quoted string "unset"
    key, vals = st.parse_vary('farfield.dispersion=unset,{model = "sgn"},"unset"')
    # When parsed, Then the first is UNSET and the last the string
    assert vals[0] is UNSET
    assert vals[1] == {"model": "sgn"}
    assert vals[2] == "unset"
    # and it prints back as written
    assert [st.format_value(v) for v in vals[:2]] == ["unset", '{model = "sgn"}']


def test_variants_are_the_cartesian_product_first_key_slowest():
    # Given two varied keys
    s = st.Study(scene="dam_break_ritter",
                 vary=[("farfield.cells", [40, 80]), ("farfield.flux", ["hll", "rusanov", "hllc"])])
    # When the variants are listed
    v = s.variants()
    # Then there are 2 x 3, the first key varying slowest, with distinct tags
    assert len(v) == 6
    assert [x[2]["farfield.cells"] for x in v] == [40, 40, 40, 80, 80, 80]
    assert [x[2]["farfield.flux"] for x in v[:3]] == ["hll", "rusanov", "hllc"]
    assert len({x[0] for x in v}) == 6
    assert v[0][0] == "00_cells-40_flux-hll" and v[0][1] == "cells=40 flux=hll"


# ---------------------------------------------------------------------------
# a study from the command line
# ---------------------------------------------------------------------------

def test_a_ritter_study_writes_the_table_and_the_errors_fall_with_dx(tmp_path, capsys):
    # Given the Ritter dam break at 40, 80 and 160 cells, shortened
    out = tmp_path / "study"
    # When the study runs in a local pool of two processes
    rc = main(["study"] + RITTER + ["--vary", "farfield.cells=40,80,160", "--out", str(out),
                                    "--workers", "2"])
    # Then it exits 0 and the CSV has one row per variant, all completed
    assert rc == 0
    rows = read_csv(out / "study.csv")
    assert [r["farfield.cells"] for r in rows] == ["40", "80", "160"]
    assert all(r["status"] == "completed" for r in rows)
    assert [int(r["cells"]) for r in rows] == [40, 80, 160]
    assert all(int(r["steps"]) > 0 for r in rows)
    # and the error (L1_h against Ritter) falls with each halving of dx, about first order
    err = [float(r["error"]) for r in rows]
    assert rows[0]["metric"] == "L1_h"
    assert err[0] > err[1] > err[2] > 0
    assert 1.5 < err[0] / err[1] < 3.0
    # and the wall time is total minus build, the compute time (the frontier's cost) that less
    # the output, reported beside them
    for r in rows:
        assert float(r["wall_seconds"]) == pytest.approx(
            float(r["total_seconds"]) - float(r["build_seconds"]))
        assert float(r["compute_seconds"]) + float(r["output_seconds"]) == pytest.approx(
            float(r["wall_seconds"]))
        assert 0 < float(r["compute_seconds"]) < float(r["wall_seconds"])
    front = st.pareto([float(r["compute_seconds"]) for r in rows], err)
    assert [r["frontier"] == "True" for r in rows] == [i in front for i in range(3)]
    # and each variant has its own run folder with the summary the error came from
    for r in rows:
        summary = json.loads((out / "runs" / r["variant"] / "summary.json").read_text())
        assert summary["error"]["L1_h"] == pytest.approx(float(r["error"]))
    # and study.nc holds the same rows, the plot is a PNG
    import xarray as xr
    with xr.open_dataset(out / "study.nc", decode_times=False) as ds:
        assert ds.sizes["variant"] == 3
        assert list(ds["farfield.cells"].values) == ["40", "80", "160"]
        np.testing.assert_allclose(ds["error"].values, err)
        assert ds.attrs["metric"] == "L1_h" and ds.attrs["reference_kind"] == "ritter"
    png = (out / "frontier.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    # and stdout has the markdown table, one line per variant
    text = capsys.readouterr().out
    table = [ln for ln in text.splitlines() if ln.startswith("| ")]
    assert table[0].startswith("| farfield.cells | L1_h | compute s | output s | build s")
    assert len(table) == 1 + 3


def test_swe_against_sgn_with_unset(tmp_path, capsys):
    # Given the solitary wave, coarse and short, without and with dispersion
    out = tmp_path / "sol"
    rc = main(["study", "solitary_sgn", "--set", "duration=2.0", "--set", "output.every=2.0",
               "--set", "farfield.cells=128",
               "--vary", 'farfield.dispersion=unset,{model = "sgn", alpha = 1.0}',
               "--out", str(out), "--workers", "1"])
    # When it has run, Then the two variants ran shallow water and SGN respectively
    assert rc == 0
    rows = read_csv(out / "study.csv")
    assert [r["farfield.dispersion"] for r in rows] == ["unset", '{model = "sgn", alpha = 1.0}']
    terms = [json.loads((out / "runs" / r["variant"] / "summary.json").read_text())
             ["models"]["farfield"]["terms"] for r in rows]
    assert not any("Serre" in t for t in terms[0])
    assert any("Serre" in t for t in terms[1])
    # and SGN keeps the solitary wave better (max |eta - exact| / a)
    assert rows[0]["metric"] == "max_error_over_a"
    assert float(rows[1]["error"]) < float(rows[0]["error"])


def test_finest_reference_is_the_default_without_a_reference(tmp_path):
    # Given a scene without [reference], at 40 and 80 cells
    scene = tmp_path / "tiny.toml"
    scene.write_text(TINY)
    out = tmp_path / "s"
    # When studied without --reference
    rc = main(["study", str(scene), "--vary", "farfield.cells=80,40", "--out", str(out),
               "--workers", "1"])
    # Then the finest (80 cells, listed first) is the reference with error 0
    assert rc == 0
    rows = read_csv(out / "study.csv")
    assert rows[0]["reference"] == "True" and float(rows[0]["error"]) == 0.0
    assert rows[1]["reference"] == "False" and float(rows[1]["error"]) > 0.0
    assert rows[0]["metric"] == "L1_eta_vs_finest"
    # and the error is the L1 of the final eta interpolated onto the finest grid
    fine = st.final_surface(rows[0]["run_dir"])
    coarse = st.final_surface(rows[1]["run_dir"])
    e = np.interp(fine[0], coarse[0], coarse[1]) - fine[1]
    assert float(rows[1]["error"]) == pytest.approx(np.mean(np.abs(e)))


def test_a_metric_picks_another_error_key(tmp_path):
    # Given the short Ritter study, When asked for L1_u instead of L1_h
    out = tmp_path / "u"
    rc = main(["study"] + RITTER + ["--vary", "farfield.cells=40", "--metric", "L1_u",
                                    "--out", str(out), "--workers", "1"])
    # Then the table holds the run's L1_u
    assert rc == 0
    row = read_csv(out / "study.csv")[0]
    summary = json.loads((out / "runs" / row["variant"] / "summary.json").read_text())
    assert row["metric"] == "L1_u"
    assert float(row["error"]) == pytest.approx(abs(summary["error"]["L1_u"]))


def test_an_unknown_metric_exits_2_listing_the_keys(tmp_path, capsys):
    # Given the short Ritter study, When asked for a metric its runs do not have
    out = tmp_path / "m"
    rc = main(["study"] + RITTER + ["--vary", "farfield.cells=40", "--metric", "nope",
                                    "--out", str(out), "--workers", "1"])
    # Then exit status 2, the message lists the keys there are, and the table is kept
    assert rc == 2
    err = capsys.readouterr().err
    assert "wavecouple: error: --metric nope" in err and "Traceback" not in err
    assert "L1_h" in err and "L1_u" in err
    assert (out / "study.csv").is_file()


# ---------------------------------------------------------------------------
# invalid input: exit status 2, one message, nothing run
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("vary, fragment", [
    ("farfield.cells", "KEY=V1,V2"),
    ("farfield.cells=", "empty value"),
    ("farfield.cells=40,,80", "empty value"),
    ("farfield.dispersion={model = \"sgn\"", "unclosed"),
    ("farfield.cells=40]", "unbalanced"),
    ("farfield.cells=40,40", "more than once"),
    ("farfield.cells=40,abc", "farfield.cells"),
    ("farfield.limiter=minmod,nope", "farfield.limiter"),
    ("farfield.nonsense=1,2", "nonsense"),
    ("initial.velocity=unset", "no such key"),
])
def test_a_bad_vary_exits_2_with_a_clear_message(tmp_path, capsys, vary, fragment):
    # Given a bad --vary
    out = tmp_path / "bad"
    # When the study is started
    rc = main(["study"] + RITTER + ["--vary", vary, "--out", str(out)])
    # Then exit status 2, the message says what is wrong, and nothing ran
    assert rc == 2
    assert_clean_error(capsys.readouterr(), fragment)
    assert not (out / "runs").exists()


def test_the_same_key_twice_exits_2(tmp_path, capsys):
    # Given two --vary of one key, When started, Then exit 2 naming the key
    rc = main(["study"] + RITTER + ["--vary", "farfield.cells=40", "--vary", "farfield.cells=80",
                                    "--out", str(tmp_path / "o")])
    assert rc == 2
    assert_clean_error(capsys.readouterr(), "farfield.cells", "more than once")


def test_a_scene_without_vary_or_a_reference_mismatch_exits_2(tmp_path, capsys):
    # Given a scene and no --vary, When started, Then exit 2 listing the shipped studies
    assert main(["study", "dam_break_ritter", "--out", str(tmp_path / "o")]) == 2
    assert_clean_error(capsys.readouterr(), "--vary", "ritter_cells_flux")
    # Given a scene with an analytic reference, When asked for data, Then exit 2
    assert main(["study"] + RITTER + ["--vary", "farfield.cells=40", "--reference", "data",
                                      "--out", str(tmp_path / "o")]) == 2
    assert_clean_error(capsys.readouterr(), "analytic reference", "--reference analytic")


def test_a_missing_dask_is_a_clear_error(tmp_path, capsys, monkeypatch):
    # Given an environment where dask.distributed cannot be imported
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    monkeypatch.setitem(sys.modules, "distributed", None)
    # When a study is sent to a scheduler
    rc = main(["study"] + RITTER + ["--vary", "farfield.cells=40", "--scheduler",
                                    "tcp://127.0.0.1:1", "--out", str(tmp_path / "o")])
    # Then exit status 2 and the message says what to install
    assert rc == 2
    assert_clean_error(capsys.readouterr(), "dask", "wavecouple[cluster]")


# ---------------------------------------------------------------------------
# shipped studies, errors, the frontier
# ---------------------------------------------------------------------------

def test_the_shipped_studies_are_valid_in_every_variant():
    # Given the studies shipped in cases/studies/
    names = st.shipped_studies()
    for must in ("bump_cells", "ritter_cells_flux", "stoker_cells_flux", "solitary_cells_model",
                 "bar_cells_model"):
        assert must in names
    for name in names:
        # When each is loaded and its variants validated (nothing runs)
        study = st.load_study(st.STUDIES_DIR / f"{name}.toml")
        base, reference, variants, _ = st.prepare(study)
        # Then every variant is a valid scene and the reference is the scene's own
        assert len(variants) >= 2
        assert reference in ("analytic", "data")
        assert study.description


def test_study_list_names_the_shipped_studies(capsys):
    # Given the shipped studies, When listed, Then each is named with its description
    assert main(["study", "--list"]) == 0
    out = capsys.readouterr().out
    for name in st.shipped_studies():
        assert name in out
    assert "Ritter" in out


def test_a_shipped_study_by_name_takes_a_vary_override():
    # Given the shipped Ritter study and a shorter list of cells on the command line
    args = argparse.Namespace(scene="ritter_cells_flux", vary=["farfield.cells=40,80"],
                              set=["duration=0.3"], unset=None)
    # When the study is assembled
    study = st.study_from_args(args)
    # Then the command line replaces that key's list and keeps the others
    assert dict(study.vary)["farfield.cells"] == [40, 80]
    assert dict(study.vary)["farfield.flux"] == ["hll", "hllc", "central-upwind", "rusanov"]
    assert ("duration", 0.3) in study.fixed
    assert len(study.variants()) == 8


def test_the_primary_error_per_reference_kind():
    # Given error dicts as validation.evaluate writes them, Then the primary figure is picked
    assert st.primary_error({"reference": "ritter", "norm": "L1", "L1_h": 0.1, "L1_u": 2.0}) \
        == ("L1_h", 0.1)
    assert st.primary_error({"reference": "bump", "norm": "max", "max_h": 0.2}) == ("max_h", 0.2)
    assert st.primary_error({"reference": "airy", "phase_speed_error": -0.03}) == \
        ("|phase_speed_error|", 0.03)
    assert st.primary_error({"reference": "solitary", "max_error_over_a": 0.01})[1] == 0.01
    runup = {"reference": "runup_synolakis", "runup_relative_error": -0.2}
    assert st.primary_error(runup) == ("|runup_relative_error|", 0.2)
    assert st.primary_error({"reference": "synolakis_1987_runup", "relative_error": -0.1})[1] == 0.1
    bb = {"reference": "beji_battjes_1993",
          "gauges": {"WG4": {"rms_over_H": 0.1}, "WG5": {"rms_over_H": 0.3}}}
    assert st.primary_error(bb) == ("mean_rms_over_H", pytest.approx(0.2))
    # and --metric reaches any numeric key, dotted into tables
    assert st.primary_error(bb, "gauges.WG5.rms_over_H") == ("gauges.WG5.rms_over_H", 0.3)
    assert np.isnan(st.primary_error(bb, "nothing")[1])


def test_the_pareto_frontier():
    # Given (wall, error) points, When the frontier is taken
    walls = [1.0, 2.0, 3.0, 0.5, 4.0, 2.5]
    errors = [0.1, 0.05, 0.2, 0.3, 0.01, float("nan")]
    # Then it holds the points no other point beats in both, fastest first
    assert st.pareto(walls, errors) == [3, 0, 1, 4]


def test_the_finest_variant():
    # Given cell counts, Then the finest is the last with the most cells, or the last variant
    assert st.finest_index([40, 160, 80]) == 1
    assert st.finest_index([40, 160, 160, 80]) == 2
    assert st.finest_index([100, 100, 100]) == 2


# ---------------------------------------------------------------------------
# beyond one machine
# ---------------------------------------------------------------------------

def test_a_study_on_a_dask_local_cluster(tmp_path, capsys):
    # Given a dask LocalCluster of two worker processes
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        out = tmp_path / "dask"
        # When the Ritter study is sent to its scheduler
        rc = main(["study"] + RITTER + ["--vary", "farfield.cells=40,80",
                                        "--scheduler", cluster.scheduler_address,
                                        "--out", str(out)])
    # Then it completes with the same rows as a local run would give
    assert rc == 0
    rows = read_csv(out / "study.csv")
    assert [r["status"] for r in rows] == ["completed", "completed"]
    err = [float(r["error"]) for r in rows]
    assert err[0] > err[1] > 0
    assert "dask scheduler" in capsys.readouterr().err
    assert (out / "frontier.png").is_file() and (out / "study.nc").is_file()


def test_a_study_varies_the_interface_and_the_scene_itself():
    # Given the shipped flagship studies over the interface position and over the scene
    # (coupled against full SPH)
    study = st.load_study(st.STUDIES_DIR / "flagship_interface.toml")
    _, _, variants, _ = st.prepare(study)
    # Then 'interface' moves both regions' meeting x together
    for (_, _, values, raw, _), x in zip(variants, (-2.0, -1.75, -1.4)):
        assert raw["farfield"]["x"][1] == x and raw["nearfield"]["x"][0] == x
    study = st.load_study(st.STUDIES_DIR / "flagship_coupled_vs_full.toml")
    _, _, variants, _ = st.prepare(study)
    # and 'scene' swaps the scene, the fixed keys applied to each
    assert [v[4].stem for v in variants] == ["flagship_solitary_breaking", "flagship_full_sph"]
    assert "farfield" not in variants[1][3] and variants[1][3]["nearfield"]["dx"] == 0.01
    # and an interface outside the coupled pair, or on an uncoupled scene, is a clear error
    bad = st.Study(scene="flagship_solitary_breaking", vary=[("interface", [-9.0, -1.5])])
    with pytest.raises(st.StudyError, match="interface=-9: must lie inside"):
        st.prepare(bad)
    bad = st.Study(scene="dam_break_ritter", vary=[("interface", [1.0, 2.0])])
    with pytest.raises(st.StudyError, match="only for a coupled scene"):
        st.prepare(bad)
    bad = st.Study(scene="flagship_solitary_breaking", vary=[("scene", ["no_such_scene", 3])])
    with pytest.raises(st.StudyError, match="no_such_scene"):
        st.prepare(bad)


def test_an_ensemble_reports_the_spread_of_every_figure(tmp_path, capsys):
    # Given the shipped sloping SPH beach, shortened to 0.05 s, as an ensemble of 3 members at
    # two particle spacings (lattice jitter 1e-6 dx, seeds 1..3)
    out = tmp_path / "ens"
    rc = main(["study", "sph_sloping_beach", "--ensemble", "3", "--set", "duration=0.05",
               "--vary", "nearfield.dx=0.025,0.0125", "--workers", "1", "--out", str(out)])
    printed = capsys.readouterr().out
    assert rc == 0
    stats = json.loads((out / "ensemble.json").read_text())
    # Then there is one ensemble per spacing, of 3 completed members each
    assert [g["values"] for g in stats["groups"]] == [{"nearfield.dx": "0.025"},
                                                      {"nearfield.dx": "0.0125"}]
    for g in stats["groups"]:
        assert g["completed"] == 3 and g["failed"] == 0
        # and every runup rule has its n, mean, sample standard deviation and range, the mean
        # and std those of the members' own summaries
        for rule in ("depth", "pair", "film"):
            f = g["figures"][f"runup.{rule}"]
            assert f["n"] == 3 and f["min"] <= f["mean"] <= f["max"]
            assert f["mean"] == pytest.approx(np.mean(f["values"]), rel=1e-12)
            assert f["std"] == pytest.approx(np.std(f["values"], ddof=1), rel=1e-9, abs=1e-15)
    members = sorted((out / "runs").glob("*/summary.json"))
    assert len(members) == 6
    s = json.loads(members[0].read_text())
    assert stats["groups"][0]["figures"]["runup.depth"]["values"][0] == s["runup_by_rule"]["depth"]["max"]
    assert (out / "ensemble.png").stat().st_size > 0
    assert "runup.depth" in printed and "| nearfield.dx | figure | n | mean | std | min | max |" in printed


def test_an_ensemble_needs_a_near_field_and_sane_counts(tmp_path, capsys):
    assert main(["study", "dam_break_ritter", "--ensemble", "4", "--out", str(tmp_path)]) == 2
    assert "has no [nearfield]" in capsys.readouterr().err
    assert main(["study", "sph_sloping_beach", "--ensemble", "1", "--out", str(tmp_path)]) == 2
    assert "--ensemble 1" in capsys.readouterr().err
    assert main(["study", "sph_sloping_beach", "--ensemble", "2", "--jitter", "0.5",
                 "--out", str(tmp_path)]) == 2
    assert "--jitter 0.5" in capsys.readouterr().err
    assert main(["study", "sph_sloping_beach", "--jitter", "1e-6", "--out", str(tmp_path)]) == 2
    assert "--jitter" in capsys.readouterr().err
