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
    scene = load_scene("sph_dam_break")
    m = build_nearfield(scene)
    a = 1.0
    ts = math.sqrt(2 * G / a)
    out = []
    while m.time * ts < 3.3:
        m.step(m.max_dt())
        m.check()
        if m.steps % 20 == 0:
            out.append((m.time * ts, m.particles.S[K.X, m.fluid()].max() / a))
    return np.array(out)


@pytest.mark.slow
def test_dam_break_front_against_koshizuka_oka_and_martin_moyce():
    # Given the shipped dam break (free-slip walls, the front = the foremost fluid particle)
    front = _front_run()
    # Then the front position follows Koshizuka & Oka's own MPS solution of the
    # same collapse within 5 % over its range T <= 3 (the 5 %), and the front
    # speed dZ/dT over 1.5 <= Z <= 3.8 matches Martin & Moyce (n^2 = 2, a = 2.25 in)
    # within 5 % (their gate delays the start, so speed, not position).
    # Against Koshizuka & Oka's *experiment* the front runs 10-20 % ahead for
    # 0.8 < T < 2.7 (measured; the experiment's release is not instantaneous):
    # see the closing note of issue 4. That comparison is printed, not asserted.
    mps = np.loadtxt(DATA / "pysph_ko_mps_data.txt")
    sel = (mps[:, 0] > 0.5) & (mps[:, 0] <= 3.0)
    z = np.interp(mps[sel, 0], front[:, 0], front[:, 1])
    assert np.max(np.abs(z / mps[sel, 1] - 1.0)) < 0.05
    mm = np.loadtxt(DATA / "pysph_mm_data_2.txt")
    s_mm = np.polyfit(*mm[(mm[:, 1] >= 1.5) & (mm[:, 1] <= 3.8)].T, 1)[0]
    fr = front[(front[:, 1] >= 1.5) & (front[:, 1] <= 3.8)]
    s_sim = np.polyfit(fr[:, 0], fr[:, 1], 1)[0]
    assert abs(s_sim / s_mm - 1.0) < 0.05
    ko = np.loadtxt(DATA / "pysph_ko_data.txt")
    print("T, Z_KO experiment, Z_sim, rel:", [(t, zk, round(float(np.interp(t, *front.T)), 3))
                                              for t, zk in ko])
