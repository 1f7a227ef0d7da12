"""Layer 3: the acceptance runs of issue 4 at full resolution (``pytest -m slow``, minutes each).

Still tank: H = 0.5 m, dx = H/50, 5 s (about 4 minutes on one core).
Dam break: the shipped scene, a = 1 m column, dx = a/100, 20,000 particles,
to T = t sqrt(2g/a) = 3.3 (about 5 minutes on 2 cores).
"""
import math
from pathlib import Path

import numpy as np
import pytest

from cases.nearfield import build_nearfield
from cases.scene import load_scene
from sph import kernels as K

DATA = Path(__file__).resolve().parents[3] / "shared" / "data" / "dam_break_fronts"
G = 9.81


@pytest.mark.slow
def test_still_tank_full_resolution_acceptance():
    # Given the shipped still tank (H = 0.5 m, dx = H/50, KGC, alpha = 0.1, Fourtakas delta = 0.1)
    scene = load_scene("sph_still_tank")
    m = build_nearfield(scene)
    H = 0.5
    n0 = m.particles.count(K.FLUID)
    ratios, u99, flat = [], [], []
    xs = m.xs[(m.xs > 2 * m.h) & (m.xs < 1.0 - 2 * m.h)]
    # When it runs 5 s, sampling every 10 steps
    while m.time < 5.0 - 1e-12:
        m.step(min(m.max_dt(), 5.0 - m.time))
        m.check()
        if m.steps % 10:
            continue
        f = m.fluid()
        S = m.particles.S
        z = S[K.Z, f]
        if m.time > 4.0:
            sel = z < 2 * m.dx
            ratios.append(S[K.P, f][sel].sum() / (m.rho0 * G * (H - z[sel])).sum())
        if m.time > 1.0:
            u99.append(np.percentile(np.hypot(S[K.U, f], S[K.W, f]), 99))
            if m.steps % 500 == 0:
                eta = m.columns(xs).eta
                flat.append(eta.max() - eta.min())
    # Then (acceptance of issue 4): near-bed pressure within 1 % of hydrostatic over the
    # last second (measured +0.46 %), the 99th percentile speed below 1 % of sqrt(g H) after
    # the first second (measured 0.64 %), the surface flat within dx/2 (measured 0.08 dx),
    # and the particle count constant
    assert abs(np.mean(ratios) - 1.0) < 0.01
    assert max(u99) < 0.01 * math.sqrt(G * H)
    assert max(flat) < 0.5 * m.dx
    assert m.particles.count(K.FLUID) == n0


def _front_run():
    """(T, Z) of the foremost fluid particle every 20 steps, and (T, Z_particle, Z_water) every 400.

    Z_water is the leading edge of connected water by the model's own
    free-surface rule (``columns``: water where the SPH density exceeds 0.5 rho0),
    on columns dx/2 apart over the last 0.5 a behind the foremost particle.
    """
    scene = load_scene("sph_dam_break")
    m = build_nearfield(scene)
    a = 1.0
    ts = math.sqrt(2 * G / a)
    out, water = [], []
    while m.time * ts < 3.3:
        m.step(m.max_dt())
        m.check()
        if m.steps % 20 == 0:
            xf = m.particles.S[K.X, m.fluid()].max()
            out.append((m.time * ts, xf / a))
            if m.steps % 400 == 0:
                xs = np.arange(xf - 0.5 * a, min(xf + 2 * m.h, 4.0 * a), 0.5 * m.dx)
                wet = xs[m.columns(xs).depth > 0.0]
                water.append((m.time * ts, xf / a, (wet.max() if wet.size else np.nan) / a))
    return np.array(out), np.array(water)


@pytest.mark.slow
def test_dam_break_front_against_koshizuka_oka_and_martin_moyce():
    # Given the shipped dam break (free-slip walls, the front = the foremost fluid particle)
    front, water = _front_run()
    # Then the front position follows Koshizuka & Oka's own MPS solution of the
    # same collapse within 5 % over its range T <= 3 (the 5 %; measured
    # 2.5 % at T = 0.6, below 1 % after T = 0.8), and the front
    # speed dZ/dT over 1.5 <= Z <= 3.8 matches Martin & Moyce (n^2 = 2, a = 2.25 in)
    # within 5 % (their gate delays the start, so speed, not position).
    mps = np.loadtxt(DATA / "pysph_ko_mps_data.txt")
    sel = (mps[:, 0] > 0.5) & (mps[:, 0] <= 3.0)
    z = np.interp(mps[sel, 0], front[:, 0], front[:, 1])
    assert np.max(np.abs(z / mps[sel, 1] - 1.0)) < 0.05
    mm = np.loadtxt(DATA / "pysph_mm_data_2.txt")
    s_mm = np.polyfit(*mm[(mm[:, 1] >= 1.5) & (mm[:, 1] <= 3.8)].T, 1)[0]
    fr = front[(front[:, 1] >= 1.5) & (front[:, 1] <= 3.8)]
    s_sim = np.polyfit(fr[:, 0], fr[:, 1], 1)[0]
    assert abs(s_sim / s_mm - 1.0) < 0.05
    # And the front is connected water, not spray: the leading edge by the model's
    # free-surface rule (rho > 0.5 rho0 on columns) lies within 2 dx of the foremost
    # particle (measured: within 0.3 % of Z, i.e. < 1 dx, at every sample)
    assert np.all(np.abs(water[:, 2] - water[:, 1]) < 2 * 0.01)
    # And with the time origin fitted (the release delay of the gate), the front
    # position follows Martin & Moyce within 5 % over their points up to Z = 3.9 (the
    # issue's 5 %; measured 1.4 % with dT = 0.295, i.e. 16 ms at their a = 2.25 in)
    sel = mm[:, 1] <= 3.9
    shifts = np.arange(0.0, 0.6, 0.005)
    errs = [np.max(np.abs(np.interp(mm[sel, 0] - s, *front.T) / mm[sel, 1] - 1.0)) for s in shifts]
    k = int(np.argmin(errs))
    assert errs[k] < 0.05 and 0.1 < shifts[k] < 0.5
    # Against Koshizuka & Oka's *experiment* (pysph_ko_data.txt, frames 1/30 s apart
    # at a = 14.6 cm) the front runs 9-22 % ahead for 0.7 < T < 3.1, measured; the
    # same in dx = a/50 (within 1.5 % of dx = a/100), with a no-slip bed and water's
    # viscosity (within 0.5 %), or no-slip with the artificial viscosity acting on the
    # bed (3 % slower): the gap is not numerical. That experiment's front speed over
    # 1.5 <= Z <= 3.6 is 1.05, against 1.28 for Martin & Moyce, 1.32 for the MPS and
    # 1.23 here, so no time origin brings it within 5 % (best: 9 % at dT = 0.27).
    # dualsphysics_EXP_X-DamTipPosition_Koshizuka_Oka1996.txt, labelled Koshizuka &
    # Oka, is Martin & Moyce's data as Koshizuka & Oka plotted it (within 3 % of
    # pysph_mm_data_1/2). See the closing note of issue 4. Printed, not asserted.
    ko = np.loadtxt(DATA / "pysph_ko_data.txt")
    print("T, Z_KO experiment, Z_sim:", [(t, zk, round(float(np.interp(t, *front.T)), 3))
                                         for t, zk in ko])
    print(f"Martin & Moyce with the time origin fitted: dT = {shifts[k]:.3f}, max error "
          f"{errs[k] * 100:.1f} %")
