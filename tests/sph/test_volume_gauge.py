"""The gauges' second reading in the near field: the surface of the water the SPH particles carry."""
import numpy as np
import pytest
import xarray as xr

from cases.nearfield import build_nearfield
from cases.runloop import run_scene
from cases.scene import load_scene, validate
from cases.writers import GaugeRecorder
from sph import WCSPH2D, DensityDiffusionFourtakas, ViscosityArtificial
from sph import kernels as K


def tank(depth=0.2, dx=0.02, length=1.0):
    return WCSPH2D(0.0, length, dx, bed=0.0, surface=depth, viscosity=ViscosityArtificial(0.05),
                   density_diffusion=DensityDiffusionFourtakas(0.1), spare_capacity=16)


def test_still_water_of_whole_rows_reads_its_depth():
    # Given a still tank 0.2 m deep at dx = 2 cm: 10 whole rows over a flat bed
    m = tank()
    # When the volume reading is taken on lines more than a kernel support (2h) from the walls
    xs = np.linspace(0.1, 0.9, 17)
    eta_v = m.eta_volume_at(xs)
    # Then each line reads the water the rows carry, 10 dx^2 per dx of width = 0.2 m, to
    # round-off (the lattice normalisation of the 1D weight makes it exact on columns)
    np.testing.assert_allclose(eta_v, 0.2, rtol=0, atol=1e-12)


def test_packed_particles_show_in_the_volume_not_in_the_kernel_surface():
    # Given the still tank, and the same tank with 6 extra particles squeezed into the
    # columns around x = 0.5 m (between existing particles: packing, as an outflowing
    # trough packs an open boundary's buffer), at the same density
    m0, m1 = tank(), tank()
    P = m1.particles
    xs_new = np.full(6, 0.5)
    zs_new = 0.02 * (np.arange(6) + 1.0)  # on the lattice's row boundaries, between particles
    P.add(K.FLUID, xs_new, zs_new, u=0.0, w=0.0, rho=m1.rho0)
    m1._sort_from_state()
    xs = np.linspace(0.3, 0.7, 401)
    dxs = xs[1] - xs[0]
    # When both readings are integrated over x
    extra_volume = np.sum(m1.eta_volume_at(xs) - m0.eta_volume_at(xs)) * dxs
    extra_kernel = np.sum(m1.eta_at(xs) - m0.eta_at(xs)) * dxs
    # Then the volume reading holds the 6 particles' water, 6 dx^2 (within 1 %: the
    # trapezoid sum of a smooth 1D kernel over 401 points), where the kernel-sum surface,
    # which sees the packed column as water of the same height, shows under a fifth of it
    assert extra_volume == pytest.approx(6 * 0.02 ** 2, rel=0.01)
    assert abs(extra_kernel) < 0.2 * 6 * 0.02 ** 2


def test_gauge_recorder_keeps_the_volume_reading_through_a_checkpoint():
    # Given a recorder with the volume reading, fed by a model with both readings
    class Model:
        def __init__(self):
            self.k = 0

        def eta_at(self, xs, out):
            out[:] = self.k

        def eta_volume_at(self, xs, out):
            out[:] = -self.k

    model = Model()
    rec = GaugeRecorder([1.0, 2.0], max_rows=4, volume=True)
    for k in range(11):
        model.k = k
        rec.record(0.1 * k, model)
    # When its state goes through a checkpoint into a new recorder
    back = GaugeRecorder([1.0, 2.0], max_rows=4, volume=True)
    back.load_state(rec.state_dict())
    # Then both series come back the same, row for row (thinned alike, the last sample kept)
    for a, b in ((rec.series(), back.series()), (rec.series_volume(), back.series_volume())):
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
    t, v = back.series_volume()
    # (resampled to max_rows times: the reading, -k at t = 0.1 k, is linear in t)
    np.testing.assert_allclose(v[:, 0], -t / 0.1, rtol=0, atol=1e-9)
    assert t[-1] == pytest.approx(1.0)
    # and a checkpoint written before the volume reading existed resumes without it
    old = {k: v for k, v in rec.state_dict().items() if "volume" not in k}
    older = GaugeRecorder([1.0, 2.0], max_rows=4, volume=True)
    older.load_state(old)
    assert older.series_volume() is None
    np.testing.assert_array_equal(older.series()[1], rec.series()[1])


def test_gauges_nc_holds_both_readings_of_a_near_field_and_one_of_a_far_field(tmp_path):
    # Given a tiny SPH tank with a gauge, run through the one run loop
    raw = {"duration": 0.05, "initial": {"level": 0.1},
           "nearfield": {"x": [0.0, 0.4], "dx": 0.02, "left": {"type": "wall"},
                         "right": {"type": "wall"}, "viscosity": {"alpha": 0.1},
                         "density_diffusion": {}},
           "output": {"every": 0.025, "gauges": [0.2]}}
    sc = validate(raw, name="t")
    s = run_scene(sc, tmp_path / "sph", progress=False, model=build_nearfield(sc))
    assert s["status"] == "completed", s["reason"]
    # Then gauges.nc has eta and eta_volume; still water reads 0.1 m both ways
    # (the volume: 5 whole rows exactly at rest, within 1 mm as the lattice settles)
    with xr.open_dataset(tmp_path / "sph" / "gauges.nc", decode_times=False) as ds:
        assert ds.eta_volume.dims == ("time", "gauge") and ds.eta_volume.units == "m"
        assert np.all(np.abs(ds.eta_volume.values - 0.1) < 1e-3)
        assert np.all(np.abs(ds.eta.values - 0.1) < 0.01)
    # and a far-field scene's gauges.nc has eta only (the depth-averaged model has one reading)
    far = load_scene("dam_break_ritter")
    run_scene(far, tmp_path / "far", progress=False)
    with xr.open_dataset(tmp_path / "far" / "gauges.nc", decode_times=False) as ds:
        assert "eta" in ds and "eta_volume" not in ds


def test_a_coupled_run_reads_the_far_field_where_it_holds_x_and_the_particles_elsewhere():
    # Given the coupled breaking-slope scene as built (SGN far field to x = 7 m, SPH beyond)
    from cases.build import build
    m = build(load_scene("coupled_breaking_slope"))
    xs = np.array([2.0, 6.5, 8.0, 9.5])
    # When both readings are taken at rest
    eta = m.eta_at(xs)
    vol = m.eta_volume_at(xs)
    # Then in the far field they are one and the same surface
    np.testing.assert_array_equal(vol[:2], eta[:2])
    # and in the near field the volume reading is the particles' own (the lattice's whole
    # rows, within a row of the still level 0 m: the lowest row sits 0.25-0.5 dx above the
    # sloping bed, so a column holds up to a fraction of a row more or less than its depth;
    # at dx = 7.5 mm +1.1 mm at 8.0 m and -0.1 mm at 9.5 m; gauges take their setup from
    # their own still reading)
    np.testing.assert_array_equal(vol[2:], m.near.eta_volume_at(xs[2:]))
    assert np.all(np.abs(vol[2:]) < m.near.dx)
    # and a coupled pair without a particle model has no volume reading
    from coupling.coupler import Coupler
    from waves1d import External, Open, ShallowWater1D
    far = ShallowWater1D(0, 1, 10, left=Open(), right=External())
    near = ShallowWater1D(1, 2, 10, left=External(), right=Open())
    near.name = "nearfield"
    assert not hasattr(Coupler(far, near), "eta_volume_at")
