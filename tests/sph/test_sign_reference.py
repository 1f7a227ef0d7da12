"""The reference of the SPH sign test (issue 5): what an exact level side does to the pulse.

The SPH sign test (``test_open_validation_slow.py``) sends a solitary pulse
a = 0.1 h into a level side and reads the returned depression at a gauge 5 m
away. A 1D level side holds h exactly (reflection -1 at the side), so the
same pulse in the dispersive far field (SGN) shows what the path alone does
to the coefficient: the depression is no permanent form and disperses into a
train, so its peak falls while its volume stays. This is why the SPH test
reads the coefficient at that gauge by volume.
"""

from cases.analyses import sph_open as V


def test_returned_depression_keeps_its_volume_not_its_peak():
    # Given the sign test's pulse and windows in the SGN far field (dx = 2 cm here; 1 cm gives
    # the same to 0.003), once against an exact level side and once against a wall
    lev = V.pulse_sgn("level", 800)
    wall = V.pulse_sgn("wall", 800)
    # Then the wall returns the pulse whole, by peak and by volume (measured +0.999, +0.995)
    assert 0.98 <= wall["coefficient"] <= 1.02 and 0.97 <= wall["coefficient_volume"] <= 1.02
    # And the level side's depression keeps its volume within 10 % of -1 at x = 3 m
    # (measured -0.948: what leaves the window), and its peak 1 m from the side
    # (measured -0.952)
    assert -1.02 <= lev["coefficient_volume"] <= -0.9
    assert -1.02 <= lev["coefficient_near_raw"] <= -0.9
    # But its peak at x = 3 m has fallen by dispersion alone to about -0.8 (measured -0.794):
    # a peak there would charge the boundary with 20 % it does not cause
    assert -0.85 <= lev["coefficient"] <= -0.7
