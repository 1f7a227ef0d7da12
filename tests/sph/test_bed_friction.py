"""Manning bed friction in the near field: the shallow-water law on a sliding sheet, a term that is
off costs nothing and changes nothing, the update never reverses the flow, the scene key."""
import numpy as np
import pytest

import sph
from cases.nearfield import validate_nearfield
from cases.scene import SceneError
from sph import kernels as K

G = 9.81


def _sheet(friction, depth=0.03, u0=0.5, dx=0.01):
    """A sheet of water ``depth`` deep sliding at u0 over a flat bed in a 2 m tank."""
    return sph.WCSPH2D(0.0, 2.0, dx, bed=0.0, surface=depth, velocity=u0,
                       viscosity=sph.ViscosityArtificial(0.01),
                       density_diffusion=sph.DensityDiffusionFourtakas(0.1),
                       kernel_gradient_correction=sph.KernelGradientCorrection(), friction=friction)


def _run(m, t_end):
    while m.time < t_end - 1e-12:
        m.step(min(m.max_dt(), t_end - m.time))
    m.check()


def _middle_mean_u(m):
    # the middle 0.4 m: the wall's rarefaction (speed u + sqrt(g h) ~ 1.05 m/s) reaches 0.32 m by t = 0.3 s
    f = m.fluid()
    x = m.particles.S[K.X, f]
    sel = (x > 0.8) & (x < 1.2)
    return float(m.particles.S[K.U, f][sel].mean())


def test_a_sliding_sheet_loses_the_shallow_water_manning_momentum():
    # Given a sheet h = 3 cm deep sliding at 0.5 m/s, When it slides 0.3 s with Manning n = 0.03
    # and without friction, Then the friction's loss of depth-mean velocity (the difference of the
    # two runs) is the shallow-water law's, u0 - u0 / (1 + k u0 t), k = g n^2 / h^(4/3): 0.062 m/s
    # (12 % of u0). Tolerance 15 %: the frictionless bed of boundary particles slows the sheet
    # too (by 0.025 m/s here, its bottom row most), and Manning's V^2 then acts on the slower flow
    # (measured: 0.055 m/s, 11 % under the law)
    n, h, u0, t = 0.03, 0.03, 0.5, 0.3
    runs = []
    for friction in (None, sph.BedFrictionManning(n)):
        m = _sheet(friction, h, u0)
        _run(m, t)
        runs.append(_middle_mean_u(m))
    k = G * n * n / h ** (4.0 / 3.0)
    law = u0 - u0 / (1.0 + k * u0 * t)
    assert runs[0] - runs[1] == pytest.approx(law, rel=0.15)


def test_an_absent_friction_term_is_never_evaluated():
    # Given a model without friction, Then it holds no friction coefficient and no work array of
    # the friction's size (the step skips the pass)
    m = _sheet(None)
    assert m._gn2 is None and m._fric_cols.size <= 5


def test_the_update_touches_only_the_bottom_row_and_never_reverses_the_flow():
    # Given a column of particles on a flat bed, When one friction update of an enormous step is
    # applied, Then the particles within dx of the bed slow towards zero without reversing, and
    # the rows above keep their velocity
    m = _sheet(sph.BedFrictionManning(0.05), depth=0.05)
    P = m.particles
    f = m.fluid()
    before = P.S[K.U, f].copy()
    K.bed_friction(P.S, P.kind, m.grid.fluid_idx, m.n_fluid, 1e6, m._gn2, m.dx, m.grid.x0,
                   m._fric_cols, m._bed_x0, m._bed_dx, m._bed_z)
    z = P.S[K.Z, f]
    bottom = z < m.dx
    assert bottom.any() and (~bottom).any()
    assert np.all(P.S[K.U, f][bottom] >= 0.0) and np.all(P.S[K.U, f][bottom] < 1e-3 * before[bottom])
    assert np.array_equal(P.S[K.U, f][~bottom], before[~bottom])


BASE = {"x": [0.0, 0.4], "dx": 0.02, "left": {"type": "wall"}, "right": {"type": "wall"}}


@pytest.mark.parametrize("friction, message", [
    ({"model": "chezy", "n": 0.01}, "nearfield.friction.model = 'chezy': allowed 'manning'"),
    ({"model": "manning"}, "nearfield.friction.n: required"),
    ({"n": -0.01}, "nearfield.friction.n = -0.01: must be >= 0"),
    ({"n": 0.01, "ks": 1e-3}, "nearfield.friction.ks: unknown key"),
    (0.01, "nearfield.friction = 0.01: must be a table"),
])
def test_a_bad_friction_table_names_the_key(friction, message):
    with pytest.raises(SceneError) as e:
        validate_nearfield({**BASE, "friction": friction})
    assert message in str(e.value)


def test_the_friction_key_is_read():
    assert validate_nearfield(BASE)["friction"] is None
    assert validate_nearfield({**BASE, "friction": {"n": 0.012}})["friction"] == {"model": "manning", "n": 0.012}


def test_check_reports_the_beds_friction_and_warns_when_one_model_lacks_it():
    # Given the flagship (Manning n = 0.01 in both models), When its effects are reported, Then
    # the near field's friction is named; with it removed from the near field only, a warning
    # says that the two models share one bed
    from cases.build import build
    from cases.effects import report
    from cases.scene import UNSET, load_scene
    scene = load_scene("flagship_solitary_breaking", [("nearfield.dx", 0.02), ("farfield.dx", 0.02)])
    text = "\n".join(report(scene, build(scene)))
    assert "bed friction: Manning n = 0.01" in text and "one model only" not in text
    scene = load_scene("flagship_solitary_breaking", [("nearfield.dx", 0.02), ("farfield.dx", 0.02),
                                                      ("nearfield.friction", UNSET)])
    text = "\n".join(report(scene, build(scene)))
    assert "bed friction: absent" in text
    assert "WARNING: friction named in one model only ([farfield.friction])" in text
