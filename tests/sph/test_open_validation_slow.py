"""Layer 3: the acceptance runs of issue 5 (``pytest -m slow``; minutes to tens of minutes each on 2 cores).

Each test drives one case of ``benchmarks/sph_open_validation.py`` at the
resolution named in it and checks the issue's acceptance figure; the scene
files' headers give the costs.
"""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import sph_open_validation as V  # noqa: E402


@pytest.mark.slow
def test_uniform_channel_acceptance():
    r = V.uniform(0.02, 24.0)
    assert abs(r["volume_drift"]) <= 0.01          # issue 5: <= 1 % over 5 flow-through times
    assert r["pair_min_dx"] >= 0.25 and r["pair_p1_dx"] >= 0.5
    assert r["inlet_eta_range_over_dx"] <= 1.0      # flat within dx
    led = r["ledger"]
    assert led["created_minus_deleted"] == led["count_change"]
    for s in ("left", "right"):                     # within 1 % of the throughput
        assert abs(led[s]["relative"]) <= 0.01


@pytest.mark.slow
def test_subcritical_bump_acceptance():
    r = V.bump_subcritical(0.025, 30.0)
    assert r["max_rel_depth_error"] <= 0.03 and r["q_max_dev_from_mean"] <= 0.03


@pytest.mark.slow
def test_shock_bump_acceptance():
    r = V.bump_shock(0.02, 40.0)
    assert abs(r["x_jump_error"]) <= 0.3


@pytest.mark.slow
@pytest.mark.parametrize("kind, lo, hi", [("open", -0.1, 0.1), ("level", -1.1, -0.9),
                                          ("discharge", 0.9, 1.1)])
def test_pulse_sign_acceptance(kind, lo, hi):
    r = V.pulse(kind, "riemann", 0.02, 12.0)
    assert lo <= r["coefficient"] <= hi
