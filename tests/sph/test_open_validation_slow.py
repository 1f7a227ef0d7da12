"""Layer 3: the acceptance runs of issue 5 (``pytest -m slow``; minutes to tens of minutes each on 2 cores).

Each test drives one case of ``benchmarks/sph_open_validation.py`` at the
resolution named in it and checks the issue's acceptance figure; the scene
files' headers give the costs.
"""

import pytest

from cases.analyses import sph_open as V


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
    # from the analytic shallow-water state (the scene's level start leaves a seiche between the
    # discharge inlet and the level outlet that biases the 5 s average: see the scene header);
    # issue 5: within 3 % of the local depth, discharge uniform within 3 % (measured 1.0 %, 0.65 %)
    r = V.bump_subcritical(0.025, 30.0)
    assert r["max_rel_depth_error"] <= 0.03 and r["q_max_dev_from_mean"] <= 0.03


@pytest.mark.slow
def test_shock_bump_acceptance():
    # issue 5: the jump within 0.3 m of 6.666 m, by its toe (the steepest rise; measured 6.55 m
    # with the scene's eddy viscosity nu = 0.01 m^2/s) and by its mid-height
    # crossing (6.59 m); the outlet's particles follow its boundary-state flux within 1 %
    # (measured 0.23 %)
    r = V.bump_shock(0.02, 40.0)
    assert abs(r["x_jump_error"]) <= 0.3 and abs(r["x_jump_mid_height_error"]) <= 0.3
    assert abs(r["ledger"]["right"]["relative"]) <= 0.01


@pytest.mark.slow
def test_pulse_open_side_lets_it_out():
    r = V.pulse("open", "riemann", 0.02, 12.0)
    assert -0.1 <= r["coefficient"] <= 0.1          # issue 5: an open side reflects <= 10 %


@pytest.fixture(scope="module")
def pulse_wall():
    """The same pulse against a plain wall in place of the side: what the path costs.

    A wall reflects +1 exactly (no water crosses it); in SPH the pulse still
    loses on its way from a gauge to the boundary and back (dx = 2 cm, alpha = 0.02,
    measured: peak +0.920 at x = 3 m, a 10 m round trip, +0.959 on the
    split at x = 7 m, 2 m; by volume +1.013 at x = 3 m). The level and discharge sides'
    coefficients are measured relative to it.
    """
    return V.pulse("wall", "riemann", 0.02, 12.0)


@pytest.mark.slow
@pytest.mark.parametrize("kind, sign", [("level", -1.0), ("discharge", 1.0)])
def test_pulse_sign_acceptance(kind, sign, pulse_wall):
    # issue 5: a level side reflects inverted (-1: it holds h), a discharge q = 0 side upright
    # (+1: it holds u = 0, a wall), each |coefficient| within 10 % of 1. Each coefficient is
    # divided by the wall's in the same geometry, so that the pulse's own loss on the path to
    # the boundary and back (which a wall shows too) is not charged to the boundary:
    # - at x = 3 m (the scene's gauge, 5 m from the side) by volume: the reflected pulse's
    #   integral over its window against the incident one's. Not the peak: a returned
    #   depression is no permanent form and disperses on the way back; the SGN far field with
    #   an exact level side in the same geometry gives -0.79 by peak there, -0.95 by volume
    #   (test_sign_reference.py); SPH measured -0.825 by peak, i.e. -0.896 relative (printed)
    #   and -0.931 by volume, i.e. -0.919 relative;
    # - at x = 7 m (1 m from the side) by peak on the characteristic split (the SGN model:
    #   -0.95 raw there; SPH -0.882, i.e. -0.920 relative).
    r = V.pulse(kind, "riemann", 0.02, 12.0)
    print(kind, {k: r[k] for k in ("coefficient", "coefficient_volume", "coefficient_near")},
          "wall", {k: pulse_wall[k] for k in ("coefficient", "coefficient_volume", "coefficient_near")})
    assert pulse_wall["coefficient_volume"] > 0.0 and pulse_wall["coefficient_near"] > 0.0
    for key in ("coefficient_volume", "coefficient_near"):
        c = r[key] / pulse_wall[key]
        assert 0.9 <= sign * c <= 1.1, (key, r[key], pulse_wall[key])
