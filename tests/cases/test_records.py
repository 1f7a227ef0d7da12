"""The validation records: well formed, the docs generated from them, a regression caught.

Given / When / Then; the records themselves are written by ``wavecouple validate --write``.
"""
import json
import math

import pytest

from cases import records as R
from cases.cli import main


def test_every_record_belongs_to_a_case_and_says_where_it_was_computed():
    # Given the shipped records
    paths = sorted(R.RECORDS_DIR.glob("*.json"))
    assert paths, "no validation records shipped"
    for p in paths:
        r = json.loads(p.read_text())
        # Then each names a registered case, holds exactly that case's figures, each with a value,
        # a tolerance and the reference it is held to, and the commit, machine and wall time
        case = R.CASE_BY_NAME[r["case"]]
        assert p.stem == case.name and r["tier"] == case.tier and r["scene"] == case.scene
        assert set(r["figures"]) == {f.name for f in case.figures}, p
        for name, f in r["figures"].items():
            assert isinstance(f["value"], float) and math.isfinite(f["value"]), (p, name)
            assert f["tolerance"] >= 0.0 and f["tolerance_source"]
            assert f["reference"]["kind"] in ("max", "below", "relative", "report")
        assert r["wall_seconds"] > 0 and r["written"]
        for key in ("processor", "isa", "numpy", "numba", "llvmlite", "blas", "numba_threads"):
            assert key in r["machine"], (p, key)


def test_the_readme_and_validation_page_are_generated_from_the_records():
    # Given the shipped records and the README's generated block
    root = R.RECORDS_DIR.parents[1]
    readme = (root / "README.md").read_text()
    a = readme.index(R.README_START) + len(R.README_START)
    b = readme.index(R.README_END)
    records = R.all_records()
    # Then the README's table and docs/validation.md are exactly what the records generate
    # (`wavecouple validate --docs`): no figure is typed by hand
    assert readme[a:b].strip() == R.summary_table(records).strip()
    assert (root / "docs" / "validation.md").read_text() == R.docs_page(records) + "\n"


def test_a_reference_says_whether_a_value_meets_it():
    rel = R.Reference("relative", 0.10, 0.5353)
    assert rel.meets(0.5353 * 1.099) and not rel.meets(0.5353 * 1.101) and not rel.meets(math.nan)
    mx = R.Reference("max", 0.01)
    assert mx.meets(-0.0099) and not mx.meets(0.0101)
    below = R.Reference("below", 0.0)  # one-sided: any value at or under the bound
    assert below.meets(-5.0) and below.meets(0.0) and not below.meets(1e-9) and not below.meets(math.nan)
    assert below.text() == "x <= 0"
    assert R.Reference("report").meets(3.0) is None


def test_validate_reproduces_a_record_and_catches_a_moved_figure(tmp_path, capsys):
    # Given a fast far-field case written into a records folder of its own
    case = R.CASE_BY_NAME["lake_at_rest_island"]
    rows, failures = R.validate([case], out=tmp_path / "runs", write=True,
                                records_dir=tmp_path / "records")
    assert not failures
    # When it is rerun: the figure is reproduced within the record's tolerance
    rows, failures = R.validate([case], out=tmp_path / "runs2", records_dir=tmp_path / "records")
    assert not failures and all(r["pass"] for r in rows)
    # When the record is tampered with beyond its tolerance (1e-12 m/s)
    p = R.record_path(case.name, tmp_path / "records")
    rec = json.loads(p.read_text())
    rec["figures"]["max_abs_u"]["value"] += 2e-12
    p.write_text(json.dumps(rec))
    rows, failures = R.validate([case], out=tmp_path / "runs3", records_dir=tmp_path / "records")
    # Then the rerun reports a regression that names the case and the figure
    assert [r["pass"] for r in rows] == [False]
    assert failures and "lake_at_rest_island" in failures[0] and "max_abs_u" in failures[0]


def test_validate_command_refuses_an_unknown_case_and_a_run_dir_of_another_scene(tmp_path, capsys):
    assert main(["validate", "--case", "no_such_case"]) == 2
    assert "--case no_such_case: unknown" in capsys.readouterr().err
    (tmp_path / "x").mkdir()
    assert main(["validate", "--case", "goutal_subcritical", "--run-dir", str(tmp_path / "x")]) == 2
    assert "no summary.json" in capsys.readouterr().err
    assert main(["validate", "--run-dir", str(tmp_path / "x")]) == 2


def test_the_fast_tier_holds_the_readme_main_job():
    # Given the README's first command (the flagship at its shipped resolution)
    fast = [c for c in R.select("fast")]
    # Then the fast tier that CI runs includes it, as shipped (no overrides)
    flag = [c for c in fast if c.scene == "flagship_solitary_breaking" and c.runs_scene]
    assert flag and flag[0].overrides == []
    with pytest.raises(R.ValidationError, match="--tier"):
        R.select("medium")


def test_the_record_cases_name_the_analyses_own_cases():
    # The records module keeps the bump pairs and solitary cases without importing the analyses
    # (which import the models); they must be the analyses' own
    from cases import records
    from cases.analyses.coupled import SOLITARY_CASES
    from cases.analyses.sph_open import BUMP_PAIRS
    assert records.BUMP_PAIRS == BUMP_PAIRS
    assert records.SOLITARY_TAGS == tuple((round(10 * a), ppd) for a, ppd in SOLITARY_CASES)
