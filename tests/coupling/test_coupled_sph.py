"""The far field coupled with the SPH near field: scenes, the exchange, the ledger.

Fast versions of the coupled scenes (coarse particles, short runs); the full
figures of issue 6 (reflection, interface depth agreement, the flagship's
runup) are measured by ``benchmarks/coupled_validation.py`` and the slow tests.
"""
import math

import numpy as np
import pytest

from cases.build import build, prepare
from cases.scene import UNSET, SceneError, load_scene, validate
from coupling.coupler import Coupler

SCENE = "coupled_solitary"


def small(extra=()):
    """The coupled solitary scene on a 1 m SPH region (dx = 1 cm), built unsettled: a few thousand particles."""
    return load_scene(SCENE, overrides=[("nearfield.x", [0.0, 1.0]), *extra])


def test_coupled_scene_builds_a_coupler_with_the_sph_near_field():
    # Given the shipped coupled scene; then it builds a Coupler whose near field is SPH
    # with its coupled side open (a buffer zone), the far field's side external
    m = build(small())
    assert isinstance(m, Coupler)
    assert m.far.name == "farfield" and m.near.name == "nearfield"
    assert m.near.left.kind == "external" and m.far.right.name == "external"
    assert (m.far_side, m.near_side) == (1, 0)
    # and the near field starts from still water: the wave starts in the far field
    h, u = m.near.interface_state(0)
    assert h == pytest.approx(0.15, abs=0.25 * m.near.dx) and u == 0.0
    assert float(np.max(m.far.eta)) == pytest.approx(0.015, rel=1e-3)


def test_the_coupled_sides_surface_offset_is_held_with_the_dispersive_profile_unless_set():
    # Given the coupled scene with each profile, the offset unset ("auto") or set
    held = {}
    for profile in ("uniform", "dispersive"):
        for mode in ("auto", "follow", "hold"):
            m = build(small([("nearfield.left.profile", profile),
                             ("nearfield.left.surface_offset", mode)]))
            held[profile, mode] = bool(m.near.sides.dsurf_hold[0])
    # Then "auto" holds it under the profile that carries the non-hydrostatic pressure and
    # follows it under the depth-uniform, hydrostatic buffer; a set value is kept either way
    assert held == {("uniform", "auto"): False, ("uniform", "follow"): False, ("uniform", "hold"): True,
                    ("dispersive", "auto"): True, ("dispersive", "follow"): False,
                    ("dispersive", "hold"): True}


def test_a_settled_coupled_near_field_starts_at_the_far_fields_time_from_still_water():
    # Given the coupled scene with a quarter second of settling
    sc = small([("nearfield.settle", 0.25)])
    m = prepare(build(sc), sc)
    # Then the near field restarted its clock with the far field's, its ledger from the
    # settled state, and the interface state it sends is that of still water
    assert m.near.time == m.far.time == m.time == 0.0 and m.near.settled == 0.25
    h, u = m._near_avg
    assert h == pytest.approx(0.15, abs=0.1 * m.near.dx) and abs(u) < 0.002
    assert m.near.diagnostics()["boundary_flux_left"] == 0.0


@pytest.mark.parametrize("over, fragment", [
    ([("nearfield.left", {"type": "wall"})], "nearfield.left.type = 'wall'"),
    ([("nearfield.right", {"type": "farfield"})], "nearfield.right.type = 'farfield'"),
    ([("nearfield.left", {"type": "nearfield"})], "nearfield.left.type = 'nearfield'"),
    ([("nearfield.left", {"type": "farfield", "measure": "depth"})], "nearfield.left.measure = 'depth'"),
    ([("nearfield.left", {"type": "farfield", "measure_distance": 0.0})],
     "nearfield.left.measure_distance = 0.0: must be > 0"),
    ([("nearfield.left", {"type": "farfield", "measure_distance": 1.5})], "measure_distance"),
    ([("initial.solitary", {"amplitude": 0.015, "crest": -0.1})], "initial.solitary.crest"),
    ([("initial.solitary", {"amplitude": 0.015, "crest": 0.5})], "initial.solitary.crest"),
])
def test_coupled_scene_errors_name_the_key(over, fragment):
    # Given a coupled scene with a side or a wave that cannot be coupled; then a
    # SceneError names the key and what is allowed
    with pytest.raises(SceneError) as e:
        build(small(over))
    assert fragment in str(e.value)


def test_measuring_lines_default_to_5h_inside_a_coupled_side_and_2h_inside_an_open_one():
    m = build(small([("nearfield.left", {"type": "farfield"})]))  # read by the kernel sum
    nb = m.near
    assert nb.sides.xm[0] == pytest.approx(nb.x_start + 5.0 * nb.h)
    assert nb.sides.xm[1] == pytest.approx(nb.x_end - 2.0 * nb.h)
    nb = build(small([("nearfield.left", {"type": "farfield", "measure": "volume"})])).near  # by volume: 2h
    assert nb.sides.xm[0] == pytest.approx(nb.x_start + 2.0 * nb.h)
    m = build(small([("nearfield.left", {"type": "farfield", "measure_distance": 0.03})]))
    assert m.near.sides.xm[0] == pytest.approx(m.near.x_start + 0.03)


def test_farfield_side_without_a_far_field_is_an_error():
    raw = {"duration": 1.0, "initial": {"level": 0.1},
           "nearfield": {"x": [0.0, 1.0], "dx": 0.02, "left": {"type": "farfield"},
                         "right": {"type": "wall"}}}
    with pytest.raises(SceneError, match="nearfield.left.type = 'farfield': the scene has no"):
        validate(raw)


def step_to(m, t_end, record=None):
    while m.time < t_end - 1e-12:
        m.step(min(m.max_dt(), t_end - m.time))
        m.check()
        if record is not None:
            record(m)


def test_still_water_stays_still_across_the_interface():
    # Given still water 0.15 m deep over the coupled pair (no wave), SPH at dx = 1 cm
    m = build(small([("initial.solitary", UNSET)]))
    d0 = m.diagnostics()
    worst = [0.0, 0.0]

    def record(mm):
        worst[0] = max(worst[0], float(np.max(np.abs(mm.far.eta))))
        worst[1] = max(worst[1], abs(mm.near.interface_state(0)[1]))
    # When it runs 1 s (about 1.6 long-wave crossings of the SPH region)
    step_to(m, 1.0, record)
    d1 = m.diagnostics()
    dx = m.near.dx
    # Then the far field stays flat within a tenth of a particle spacing (SPH's
    # lattice settles by a fraction of dx; measured 0.37 mm over 5 s on the 2 m
    # region at dx = 1 cm; 2.7 mm at dx = 2 cm, 7 particles deep) and the
    # interface velocity stays below 1 % of sqrt(g h)
    assert worst[0] <= 0.1 * dx, worst
    assert worst[1] <= 0.01 * math.sqrt(9.81 * 0.15), worst
    # and the volume each model books through the interface agrees within one particle
    mismatch = d1["interface_mismatch"] - d0["interface_mismatch"]
    assert abs(mismatch) <= dx * dx, mismatch
    # and the near field was subcycled
    assert m.substeps >= 5 * m.steps


def test_still_water_on_a_slope_stays_still_across_the_interface():
    # Given still water over a bed that rises 1:10 through the SPH region (0.15 m deep at
    # the interface, 0.05 m at the open right end), the coupled side read by the kernel sum
    # (the default): its measuring line (5h = 6.5 cm inside) stands on a bed 6.5 mm higher
    # than the boundary's
    m = build(small([("initial.solitary", UNSET), ("nearfield.left", {"type": "farfield"}),
                     ("bed.points", [[-6.0, -0.15], [0.0, -0.15], [1.0, -0.05]])]))
    worst, late = [0.0], []

    def record(mm):
        worst[0] = max(worst[0], float(np.max(np.abs(mm.far.eta))))
        if mm.time > 0.5:
            late.append(mm.near.interface_state(0)[1])
    # When it runs 1 s
    step_to(m, 1.0, record)
    # Then the boundary state is still: the line's depth referred to the boundary's bed (its
    # depth taken for the boundary's drove a steady inflow of c dh / (2 h) = 2.5 cm/s, 2 % of
    # sqrt(g h), and drew the far field down by 3 mm, measured); the far field flat within a
    # tenth of dx as on the flat bed, the mean interface velocity of the last 0.5 s below
    # 0.5 % of sqrt(g h) (the released lattice on the slope swings it by ~0.3 %)
    assert worst[0] <= 0.1 * m.near.dx, worst
    assert abs(np.mean(late)) <= 0.005 * math.sqrt(9.81 * 0.15), np.mean(late)


def test_solitary_wave_enters_the_sph_region():
    # Given a solitary wave a/h = 0.1 in the far field heading for the interface
    m = build(small())
    peak = {"far_b": 0.0, "near_b": 0.0, "near_in": 0.0}
    t_h = []

    def record(mm):
        hf, _ = mm.far.interface_state(1)
        hn, _ = mm.near.interface_state(0)
        t_h.append((mm.time, hf, hn))
        peak["near_in"] = max(peak["near_in"], float(mm.near.eta_at(np.array([0.5]))[0]))
    # When its crest crosses the interface and reaches x = 0.5 m in the SPH region (t = 3.2 s)
    d0 = m.diagnostics()
    step_to(m, 3.2, record)
    d1 = m.diagnostics()
    t, hf, hn = np.array(t_h).T
    a = 0.015
    # Then the depth on the two sides of the interface agrees while the wave crosses:
    # RMS(h_SPH - h_far) <= 0.15 dx (the SPH depth is measured 2h inside and relaxed over
    # 2h / sqrt(g h): on the wave's faces that lags the far field by up to 1.6 mm at
    # dx = 1 cm; measured RMS 0.088 dx on the 2 m region)
    wave = (hf - 0.15) > 0.05 * a
    rms = float(np.sqrt(np.mean((hf[wave] - hn[wave]) ** 2)))
    assert rms <= 0.15 * m.near.dx, rms
    # and the crest arrives in the SPH region with its height (within 10 %: the
    # particles' surface is resolved to a fraction of dx = 0.67 a)
    assert peak["near_in"] == pytest.approx(a, rel=0.10), peak
    # and what left the far field through the interface entered the near field: the
    # near field's inventory (fluid and buffer-zone water) changes by exactly its
    # boundary-state flux, particle by particle (round-off), and the two models'
    # bookings differ by <= 0.5 % of the gross throughput (issue 6's ledger figure;
    # the exchange's time lag; measured 0.1 % on the flagship)
    n0, n1 = d0["nearfield"], d1["nearfield"]
    booked = sum(n1[f"boundary_flux_{k}"] - n0[f"boundary_flux_{k}"] for k in ("left", "right"))
    change = n1["volume"] - n0["volume"] + n1["buffer_storage"] - n0["buffer_storage"]
    assert booked == pytest.approx(change, abs=1e-12)
    into_near = d1["interface_into_near"] - d0["interface_into_near"]
    into_far = d1["interface_into_far"] - d0["interface_into_far"]
    wave_volume = 2.0 * a / math.sqrt(3.0 * a / (4 * 0.15 ** 2 * 0.165))  # int a sech^2(kx) dx
    assert into_near > 0.5 * wave_volume
    through = d1["interface_throughput"] - d0["interface_throughput"]
    assert abs(into_near + into_far) <= 0.005 * through, (into_near, into_far, through)
    # and the coupled ledger closes with it: total change = what crossed the outer sides
    outer = (d1["inflow_left"] - d0["inflow_left"]) + (d1["inflow_right"] - d0["inflow_right"])
    defect = d1["volume"] - d0["volume"] - outer
    assert abs(defect - (into_near + into_far)) <= 1e-12
