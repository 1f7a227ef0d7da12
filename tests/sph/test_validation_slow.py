"""Layer 3: the acceptance runs of issue 4 at full resolution (``pytest -m slow``, minutes each).

Still tank: H = 0.5 m, dx = H/50, 5 s (about 4 minutes on one core).
Dam break: the shipped scene, a = 1 m column, dx = a/100, 20,000 particles,
to T = t sqrt(2g/a) = 3.3 (about 5 minutes on 2 cores). The figures come from
``cases.analyses.sph_tank``, which the validation records use too.
"""
import pytest

from cases.analyses import sph_tank


@pytest.mark.slow
def test_still_tank_full_resolution_acceptance():
    # Given the shipped still tank (H = 0.5 m, dx = H/50), run 5 s
    r = sph_tank.still_tank()
    # Then (acceptance of issue 4): near-bed pressure within 1 % of hydrostatic over the
    # last second, the 99th percentile speed below 1 % of sqrt(g H) after the first second,
    # the surface flat within dx/2, and the particle count constant
    assert abs(r["bed_pressure_over_hydrostatic_minus_1"]) < 0.01, r
    assert r["speed_p99_over_sqrt_gH"] < 0.01, r
    assert r["surface_range_over_dx"] < 0.5, r
    assert r["fluid_count_change"] == 0, r


@pytest.mark.slow
def test_dam_break_front_against_koshizuka_oka_and_martin_moyce():
    # Given the shipped dam break (free-slip walls, the front = the foremost fluid particle)
    r = sph_tank.dam_break_front()
    # Then the front position follows Koshizuka & Oka's own MPS solution of the same
    # collapse within 5 % over 0.5 < T <= 3 (the 5 %), and the front speed dZ/dT over
    # 1.5 <= Z <= 3.8 matches Martin & Moyce (n^2 = 2, a = 2.25 in) within 5 % (their gate
    # delays the start, so speed, not position)
    assert r["front_max_relative_error_mps"] < 0.05, r
    assert abs(r["front_speed_relative_error_martin_moyce"]) < 0.05, r
    # And the front is connected water, not spray: the leading edge by the model's
    # free-surface rule (rho > 0.5 rho0 on columns) lies within 2 dx of the foremost particle
    assert r["water_edge_behind_front_max_over_dx"] < 2.0, r
    # And with the time origin fitted (the gate's release delay), the front position
    # follows Martin & Moyce within 5 % over their points up to Z = 3.9
    assert r["front_max_relative_error_martin_moyce_fitted"] < 0.05, r
    assert 0.1 < r["martin_moyce_time_shift"] < 0.5, r
    # Against Koshizuka & Oka's *experiment* the front runs 9-22 % ahead for 0.7 < T < 3.1:
    # that experiment's front speed over 1.5 <= Z <= 3.6 (1.05) disagrees with Martin &
    # Moyce (1.28) and the MPS (1.32) by 20 %, so it is reported, not asserted.
