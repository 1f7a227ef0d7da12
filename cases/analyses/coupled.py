"""Figures of the coupled model: reflection at the interface, depth agreement, ledger, flagship.

Cases (``python benchmarks/coupled_validation.py CASE [options]``, or ``python -m cases.analyses.coupled``):

- ``solitary``: the scene ``coupled_solitary`` (a/h = 0.1 on 0.15 m, SGN far
  field on [-6, 0] m, SPH on [0, 2] m ending in an open side). Three runs:
  the coupled scene; the same scene without the wave (the SPH region's own
  still-water noise as the far field sees it); the far field alone on
  [-6, 8] m (no interface: the reference). Reflected amplitude: the largest
  |eta_coupled - eta_reference - eta_still| at the far-field gauge x = -1.5 m
  after the incident wave has passed it (t > 3.2 s, before anything from the
  SPH region's far end can come back), over the incident amplitude; also
  without subtracting the still-water run. RMS(h_SPH - h_far) at the
  interface while the wave crosses (h_far: the far field's boundary cell;
  h_SPH: the depth the boundary measures 2h inside the SPH region, relaxed
  over its filter time, and the instantaneous SPH column at x_b + dx/2, the
  surface at the interface itself), and the ledger: the
  volume each model booked through the interface, their mismatch against the
  gross throughput. ``--dx`` sets the SPH spacing (default the scene's), ``--filter-time``
  the SPH side's measurement filter (default the scene's).
- ``regular``: the scene ``coupled_regular_waves`` (kh = 0.5) and the far
  field alone on [-8, 11] m: the amplitude of the forcing harmonic at each
  gauge over t = 9..13.5 s (after the wave front, before the SPH region's open
  end can answer), and the reflection from the two far-field gauges
  (Goda & Suzuki 1976 separation with the model's own wavenumber).
- ``flagship RUN_DIR [FULL_RUN_DIR]``: reads the run folders of
  ``flagship_solitary_breaking`` (and of ``flagship_full_sph``) written by
  ``wavecouple run`` and prints runup against the laboratory, the ledger, the
  coupling overhead and the subcycling ratio, and the runup and wall time
  against the full-SPH reference.
- ``flagship_depths``: the flagship's wave (H/d = 0.3) and beach at still
  depths d = 0.15 and 0.20 m (Synolakis' laboratory ran both), scaled by
  Froude similarity from the shipped scene (``flagship_at_depth``), with the
  near field's default numerics, at 20 and 30 particles per depth (dx = d /
  ppd in both models): R/d by each runup rule against the laboratory's.
- ``breaking_slope RUN_DIR [--periods N]``: reads a run folder of
  ``coupled_breaking_slope`` (Hansen & Svendsen 1979, test 031041) and prints
  the wave height and setup at the gauges on the data's x over the last N
  periods (default 10: the flume's long-wave seiche has a period of ~10 wave
  periods, which fewer do not average out; the scene runs 70 s for them), the
  spread of the per-period mean levels, the largest height error in the surf
  zone, and where the SPH region's water stands (``water_budget``: particle
  volume against the kernel-sum surface, bin by bin).

Prints figures; asserts nothing.
"""
import argparse
import json
import math
import sys
import time
from collections import namedtuple
from pathlib import Path

import numpy as np


def _run(scene, t_end, record):
    from cases.build import build, prepare
    m = prepare(build(scene), scene)
    m.diag0 = m.diagnostics()
    rec = []
    t0 = time.perf_counter()
    while m.time < t_end - 1e-12:
        m.step(min(m.max_dt(), t_end - m.time))
        rec.append(record(m))
    return m, np.array(rec), time.perf_counter() - t0


# one record of ``solitary``: time, the far-field gauge, both interface depths, the throughput, the SPH column
Sample = namedtuple("Sample", "t eta_gauge h_far h_near throughput h_column")


def solitary(dx=None, gauge=-1.5, t_end=5.0, extra=(), save=None):
    from cases.scene import UNSET, load_scene
    over = ([] if dx is None else [("nearfield.dx", dx)]) + list(extra)
    a, h0 = 0.015, 0.15

    def rec_coupled(m):
        hf, _ = m.far.interface_state(1)
        hn, _ = m.near.interface_state(0)
        # the SPH surface at the interface itself (the column at x_b + dx/2, instantaneous)
        hc = float(m.near.columns(np.array([m.near.x_start + 0.5 * m.near.dx])).depth[0])
        return Sample(m.time, float(m.far.eta_at(np.array([gauge]))[0]), hf, hn, m.throughput, hc)
    sc = load_scene("coupled_solitary", overrides=over)
    m, c, wall = _run(sc, t_end, rec_coupled)
    d = m.diagnostics()
    _, s, _ = _run(load_scene("coupled_solitary", overrides=over + [("initial.solitary", UNSET)]),
                   t_end, rec_coupled)
    ref_scene = load_scene("coupled_solitary", overrides=[
        ("farfield.x", [-6.0, 8.0]), ("farfield.right", {"type": "open"}), ("nearfield", UNSET),
        ("bed.points", [[-6.0, -h0], [8.0, -h0]])])
    _, r, _ = _run(ref_scene, t_end, lambda mm: (mm.time, float(mm.eta_at(np.array([gauge]))[0])))
    if save:
        np.savez(save, coupled=c, still=s, reference=r)
    t = c[:, 0]
    ref = np.interp(t, r[:, 0], r[:, 1])
    still = np.interp(t, s[:, 0], s[:, 1])
    after = t > 3.2
    raw = float(np.max(np.abs(c[after, 1] - ref[after]))) / a
    net = float(np.max(np.abs(c[after, 1] - ref[after] - still[after]))) / a
    noise = float(np.max(np.abs(s[:, 1]))) / a
    wave = (c[:, 2] - h0) > 0.05 * a
    rms = float(np.sqrt(np.mean((c[wave, 2] - c[wave, 3]) ** 2)))
    rms_col = float(np.sqrt(np.mean((c[wave, 2] - c[wave, 5]) ** 2)))
    print(f"coupled_solitary (SPH dx = {m.near.dx:g} m, {m.near.n_fluid0} fluid particles, "
          f"{m.substeps / m.steps:.1f} substeps per far step, {wall:.0f} s):")
    print(f"  reflected / incident at x = {gauge:g} m: {net:.4f} (still-water noise subtracted), "
          f"{raw:.4f} raw; still-water noise alone {noise:.4f}")
    print(f"  RMS(h_SPH - h_far) at the interface while the wave crosses: {1000 * rms:.3f} mm = "
          f"{rms / m.near.dx:.3f} dx = {rms / a:.3f} H (SPH: the boundary's relaxed measurement 2h "
          f"inside); {1000 * rms_col:.3f} mm = {rms_col / m.near.dx:.3f} dx = {rms_col / a:.3f} H "
          f"(SPH: its column at x_b + dx/2, instantaneous)")
    print(f"  ledger: into near {d['interface_into_near']:.6g} m^2, into far {d['interface_into_far']:.6g}, "
          f"mismatch {d['interface_mismatch']:.3g} = {d['interface_mismatch'] / d['interface_throughput']:.4f} "
          f"of the throughput {d['interface_throughput']:.4g} m^2 "
          f"({d['interface_mismatch'] / m.near.dx ** 2:.2f} particle volumes)")
    ov = m.overhead()
    print(f"  coupling overhead: exchange {ov['exchange']:.3g} s + sampling {ov['sampling']:.3g} s "
          f"= {(ov['exchange'] + ov['sampling']) / ov['near_steps']:.4f} of the SPH time")
    return {"reflected_raw": raw, "reflected_net": net, "still_noise": noise, "rms": rms,
            "rms_over_dx": rms / m.near.dx, "rms_over_a": rms / a}


SOLITARY_CASES = ((0.1, 20), (0.1, 30), (0.3, 20), (0.3, 30))


def solitary_into_sph(a_over_h=0.1, ppd=20, depth=0.15, x_gauge=3.0, extra=()):
    """A solitary wave from the SGN far field 3 m into SPH, defaults only: crest, reflection, ledger.

    The scene ``coupled_solitary`` with its SPH region lengthened to [0, x_gauge + 1.5] m (open at
    its end), both models at dx = depth / ppd, the wave a_over_h * depth with its crest 3.5 m
    before the interface. The reference is the far field alone on [-6, x_gauge + 9] m. Figures:
    the crest's height at x_gauge (the highest SPH surface there, kernel sum and the particles'
    volume, each zeroed on its own reading of the still water in the first second) against the
    reference's; the reflected amplitude at x = -1.5 m once the incident wave
    has passed (the coupled surface less the reference's, largest after the reference's surface
    there has fallen below 1 % of a) over a; the coupled ledger's defect over the interface
    throughput. Ends three solitary half-widths after the crest passes x_gauge.
    """
    from cases.runloop import ledger
    from cases.scene import UNSET, load_scene
    g = 9.81
    a = a_over_h * depth
    dx = depth / ppd
    crest0, x_far = -3.5, -1.5
    x1 = x_gauge + 1.5
    c = math.sqrt(g * (depth + a))
    k = math.sqrt(3.0 * a / (4.0 * depth ** 2 * (depth + a)))
    t_end = (x_gauge - crest0) / c + 3.0 / (k * c)
    base = [("bed.points", [[-6.0, -depth], [x1, -depth]]),
            ("initial.solitary", {"amplitude": a, "crest": crest0}),
            ("farfield.dx", dx), ("output.gauges", []), ("duration", t_end)]
    sc = load_scene("coupled_solitary", base + [("nearfield.x", [0.0, x1]), ("nearfield.dx", dx)]
                    + list(extra))
    xg = np.array([x_gauge])
    xf = np.array([x_far])
    m, rec, wall = _run(sc, t_end, lambda mm: (mm.time, float(mm.far.eta_at(xf)[0]),
                                                float(mm.near.eta_at(xg)[0]),
                                                float(mm.near.eta_volume_at(xg)[0])))
    d = m.diagnostics()
    ref_sc = load_scene("coupled_solitary", base + [
        ("farfield.x", [-6.0, x_gauge + 9.0]), ("farfield.right", {"type": "open"}), ("nearfield", UNSET),
        ("bed.points", [[-6.0, -depth], [x_gauge + 9.0, -depth]])])
    _, r, _ = _run(ref_sc, t_end, lambda mm: (mm.time, float(mm.eta_at(xf)[0]), float(mm.eta_at(xg)[0])))
    t = rec[:, 0]
    ref_far = np.interp(t, r[:, 0], r[:, 1])
    passed = (t > r[np.argmax(r[:, 1]), 0]) & (ref_far < 0.01 * a)
    reflected = float(np.max(np.abs(rec[passed, 1] - ref_far[passed]))) / a
    crest_ref = float(np.max(r[:, 2]))
    # the SPH gauge zeroed as a flume's is: its reading of the still water before the wave
    # arrives (the first second), which the lattice and the surface rule offset by part of a dx
    still = t < 1.0
    zero_k, zero_v = float(np.mean(rec[still, 2])), float(np.mean(rec[still, 3]))
    rec[:, 2] -= zero_k
    rec[:, 3] -= zero_v
    led = ledger(m.diag0, d)
    out = {"a_over_h": a_over_h, "ppd": ppd, "dx": dx, "t_end": t_end,
           "gauge_zero_kernel": zero_k, "gauge_zero_volume": zero_v,
           "crest_ref": crest_ref, "crest_kernel": float(np.max(rec[:, 2])),
           "crest_volume": float(np.max(rec[:, 3])),
           "crest_error_kernel": float(np.max(rec[:, 2])) / crest_ref - 1.0,
           "crest_error_volume": float(np.max(rec[:, 3])) / crest_ref - 1.0,
           "reflected": reflected,
           "interface_throughput": d["interface_throughput"],
           "interface_mismatch": d["interface_mismatch"],
           "mismatch_over_throughput": d["interface_mismatch"] / d["interface_throughput"],
           "defect": led["defect"], "defect_over_throughput": led["defect"] / d["interface_throughput"],
           "mach_max": m.near.speed_max / m.near.c0, "fluid_particles": m.near.n_fluid0,
           "wall_s": wall}
    print(json.dumps(out), flush=True)
    return out


def solitary_cases(cases=SOLITARY_CASES, workers=2):
    """``solitary_into_sph`` at each (a/h, particles per depth), ``workers`` at a time (one process
    and thread each): {figure_a<10 a/h>_<ppd>ppd: value}."""
    from . import run_parallel
    runs = run_parallel(solitary_into_sph, cases, workers)
    out = {}
    for (a_over_h, ppd), r in zip(cases, runs):
        tag = f"a{round(10 * a_over_h)}_{ppd}ppd"
        for f in ("crest_error_kernel", "crest_error_volume", "reflected", "defect_over_throughput"):
            out[f"{f}_{tag}"] = r[f]
    return out


def regular(window=(9.0, 13.5), extra=()):
    """Regular waves through the interface: amplitudes in SPH against the far field alone, reflection."""
    from cases.scene import UNSET, load_scene
    from cases.validation import _harmonic
    from waves1d.dispersion import model_wavenumber
    sc = load_scene("coupled_regular_waves", overrides=list(extra))
    xs = np.array(sc.output.gauges)
    wave = sc.farfield.left.wave
    omega = 2 * math.pi / wave["period"]
    h0 = 0.15
    m, c, wall = _run(sc, window[1], lambda mm: (mm.time, *mm.eta_at(xs), mm.near.sides.dsurf[0]))
    ref_sc = load_scene("coupled_regular_waves", overrides=[
        ("farfield.x", [-8.0, 11.0]), ("farfield.right", {"type": "open"}), ("nearfield", UNSET),
        ("bed.points", [[-8.0, -h0], [11.0, -h0]])])
    _, r, _ = _run(ref_sc, window[1], lambda mm: (mm.time, *mm.eta_at(xs)))
    amp = []
    for rec in (c, r):
        sel = (rec[:, 0] >= window[0]) & (rec[:, 0] <= window[1])
        amp.append([_harmonic(rec[sel, 0], rec[sel, 1 + k], omega) for k in range(xs.size)])
    print(f"coupled_regular_waves (kh = 0.5, a = {wave['amplitude']:g} m, SPH dx = {m.near.dx:g} m, "
          f"{wall:.0f} s):")
    sel = (c[:, 0] >= window[0]) & (c[:, 0] <= window[1])
    held = "held" if m.near.sides.dsurf_hold[0] else "followed"
    print(f"  the coupled side's surface offset (surface_offset "
          f"{sc.nearfield['left'].get('surface_offset', 'auto')!r}: {held}): {1e3 * c[0, -1]:+.2f} mm at "
          f"the first step, mean {1e3 * np.mean(c[sel, -1]):+.2f} mm over t = {window[0]:g}-{window[1]:g} s")
    for k, x in enumerate(xs):
        print(f"  x = {x:+.2f} m: amplitude coupled {abs(amp[0][k]):.5f} m, far field alone "
              f"{abs(amp[1][k]):.5f} m: {abs(amp[0][k]) / abs(amp[1][k]) - 1:+.3f}")
    k_m = model_wavenumber(omega, h0, sc.gravity, sc.farfield.dispersion["alpha"])
    x1, x2 = xs[0], xs[1]
    a = np.array([[np.exp(-1j * k_m * x1), np.exp(1j * k_m * x1)],
                  [np.exp(-1j * k_m * x2), np.exp(1j * k_m * x2)]])
    inc, refl = np.linalg.solve(a, np.array([amp[0][0], amp[0][1]]))
    inc_r, refl_r = np.linalg.solve(a, np.array([amp[1][0], amp[1][1]]))
    print(f"  two-gauge separation at x = {x1:g}, {x2:g} m: reflection {abs(refl) / abs(inc):.4f} "
          f"(the far field alone: {abs(refl_r) / abs(inc_r):.4f})")


def flagship(run_dir, full_dir=None):
    s = json.loads((Path(run_dir) / "summary.json").read_text())
    err = s.get("error", {})
    print(f"{s['name']}: {s['status']}, wall {s['wall_seconds']['total']:.0f} s "
          f"(far {s['wall_seconds'].get('farfield', 0):.1f} s, near {s['wall_seconds'].get('nearfield', 0):.1f} s)")
    if "R_over_d" in err:
        print(f"  runup R/d = {err['R_over_d']:.4f}, laboratory {err['R_over_d_lab']:.4f}: "
              f"{100 * err['relative_error']:+.1f} %")
    led = s["ledger"]["coupled"]
    thr = led.get("interface_throughput")
    if thr:
        print(f"  ledger: defect {led['defect']:.3g} m^2 = {led['defect'] / thr:.4f} of the interface "
              f"throughput {thr:.4g} m^2; mismatch {led['interface_mismatch']:.3g}")
    ov = s.get("coupling_overhead")
    if ov:
        print(f"  coupling overhead {(ov['exchange'] + ov['sampling']) / ov['near_steps']:.4f} of the SPH "
              f"time; {ov['substeps_per_step']:.2f} SPH substeps per far-field step")
    if full_dir:
        f = json.loads((Path(full_dir) / "summary.json").read_text())
        rf = f["runup_max"]
        print(f"  full SPH ({f['status']}): runup {rf:.5g} m vs coupled {s['runup_max']:.5g} m: "
              f"{100 * (s['runup_max'] / rf - 1):+.1f} %; wall {f['wall_seconds']['total']:.0f} s = "
              f"{f['wall_seconds']['total'] / s['wall_seconds']['total']:.1f}x the coupled run")


FLAGSHIP_DEPTHS = ((0.15, 20), (0.15, 30), (0.20, 20), (0.20, 30))


def flagship_at_depth(d, ppd, extra=()):
    """The flagship (solitary wave H/d = 0.3 on a 1:19.85 beach) at still depth d, dx = d / ppd in both
    models: its lengths scaled by d / 0.15 m (whole cells), its duration by sqrt(d / 0.15 m)."""
    from cases.scene import load_scene
    s = d / 0.15
    dx = d / ppd
    xi = -1.5 * s
    x0 = xi - round((xi + 8.0 * s) / dx) * dx
    x1 = xi + round((2.5 * s - xi) / dx) * dx
    return load_scene("flagship_solitary_breaking", [
        ("nearfield.dx", dx), ("farfield.dx", dx),
        ("bed.points", [[x0, -d], [-2.9775 * s, -d], [5.0 * s, 0.2518891688 * s]]),
        ("initial.solitary", {"amplitude": 0.3 * d, "crest": -3.66633 * s}),
        ("farfield.x", [x0, xi]), ("nearfield.x", [xi, x1]), ("nearfield.top", 0.2 * s),
        ("output.gauges", []), ("duration", 6.0 * math.sqrt(s)), *extra])


def flagship_depths(cases=FLAGSHIP_DEPTHS, workdir=None):
    """R/d by each rule of ``flagship_at_depth`` runs: {"R_over_d{rule}_d{cm}cm_{ppd}ppd": value}."""
    import tempfile
    from pathlib import Path
    from cases.runloop import run_scene
    out = {}
    with tempfile.TemporaryDirectory(prefix="flagship-depths-") as tmp:
        for d, ppd in cases:
            scene = flagship_at_depth(d, ppd)
            run = Path(workdir or tmp) / f"d{round(d * 100)}cm_{ppd}ppd"
            s = run_scene(scene, run, progress=False)
            if s["status"] != "completed":
                raise RuntimeError(f"flagship at d = {d} m, {ppd} per depth: {s['status']}: {s.get('reason')}")
            err = s["error"]
            for rule in ("", "_pair", "_film"):
                key = f"R_over_d{rule}_d{round(d * 100)}cm_{ppd}ppd"
                out[key] = float(err[f"R_over_d{rule}"])
            print(f"d = {d} m, {ppd} per depth: R/d {err['R_over_d']:.4f} (depth rule), pair "
                  f"{err['R_over_d_pair']:.4f}, film {err['R_over_d_film']:.4f}; laboratory "
                  f"{err['R_over_d_lab']:.4f}; Mach {s['nearfield_speed']['mach_max']:.3g}, "
                  f"{s['wall_seconds']['total']:.0f} s", flush=True)
    return out


def breaking_slope(run_dir, periods=10, period=3.33, surf_from=9.3, still=0.2):
    """Wave height and setup of a ``coupled_breaking_slope`` run against Hansen & Svendsen (1979).

    From the run folder's gauges.nc: at each gauge, over the last ``periods``
    whole wave periods, H = the mean over those periods of (max - min) of eta,
    setup = the mean of eta less the gauge's own still reading (t < ``still``;
    the particles'-water reading inside SPH: less the lattice's mean still
    level, ``lattice_still_level``);
    compared at the gauges that sit on the data's x (surf zone: x >= ``surf_from``,
    past the break point near 9.15 m). Both readings of an SPH gauge when the
    file has them: ``eta``, the kernel-sum surface, and ``eta_volume``, the
    water the particles carry (``sph.WCSPH2D.eta_volume_at``).
    """
    import xarray as xr
    from cases.references import load_hansen_svendsen
    xd, Hd, Sd = load_hansen_svendsen()
    with xr.open_dataset(Path(run_dir) / "gauges.nc", decode_times=False) as ds:
        t = ds.time.values
        readings = {"": ds.eta.values}
        if "eta_volume" in ds:
            readings["_volume"] = ds.eta_volume.values
        xg = ds.x.values
    from cases.scene import validate
    scene = validate(json.loads((Path(run_dir) / "scene.json").read_text())["raw"])
    near = _near_snapshots(Path(run_dir) / "nearfield.nc")
    zeros = {}
    if "_volume" in readings:
        zeros["_volume"] = lattice_still_level(near, scene, xg)
    t1 = t[-1]
    if t1 < periods * period + still:
        print(f"note: the run ends at t = {t1:.1f} s; {periods} periods reach back to "
              f"t = {t1 - periods * period:.1f} s, before the waves are established")
    out = {"run": str(run_dir), "periods": periods, "t_end": float(t1), "gauges": []}
    sel = t > t1 - periods * period
    for j, x in enumerate(xg):
        k = int(np.argmin(np.abs(xd - x)))
        if abs(xd[k] - x) > 1e-3:
            continue
        g = {"x": float(x), "H_data": float(Hd[k]), "setup_data": float(Sd[k])}
        for tag, eta in readings.items():
            hs, ms = [], []
            for p in range(periods):
                w = (t > t1 - (p + 1) * period) & (t <= t1 - p * period)
                hs.append(float(np.ptp(eta[w, j])))
                ms.append(float(np.mean(eta[w, j])))
            # the setup from the gauge's own still-water reading (t < still, 0.2 s: the state
            # at rest before the models have exchanged anything): SPH's kernel-sum surface
            # stands ~0.1 dx below the still level (-0.9 mm at dx = 7.5 mm, -1.2 mm at 1 cm),
            # the volume reading of the lattice up to a row from it. Not a longer window: in
            # the first seconds the coupled start-up draws the far field's level near the
            # interface down by 0.4-0.5 mm (t < 3 s took that for the still level and read
            # the far field's setup 0.2-0.5 mm high)
            zero = float(np.mean(eta[t < still, j]))
            if tag in zeros and zeros[tag] is not None and zeros[tag]["lo"] <= x <= zeros[tag]["hi"]:
                # the volume reading inside SPH: from the lattice's mean still level instead
                # (lattice_still_level): its own still reading carries the lattice's column
                # pattern, which the waves' mixing erases
                zero = zeros[tag]["level"]
            H, S = float(np.mean(hs)), float(np.mean(eta[sel, j])) - zero
            # the spread of the per-period means: the flume's long-wave seiche (period ~33 s)
            g.update({f"H{tag}": H, f"H{tag}_rel_error": H / Hd[k] - 1.0, f"setup{tag}": S,
                      f"H{tag}_spread": float(np.ptp(hs)), f"setup{tag}_spread": float(np.ptp(ms)),
                      f"H{tag}_period_min": float(np.min(hs)), f"H{tag}_period_max": float(np.max(hs)),
                      f"still_reading{tag}": zero})
        out["gauges"].append(g)
        line = (f"x = {x:6.3f} m  H = {g['H']:.4f} m (data {Hd[k]:.4f}, {100 * g['H_rel_error']:+5.1f} %)  "
                f"setup {1000 * g['setup']:+6.2f} mm (data {1000 * Sd[k]:+6.2f}; per-period means "
                f"spread {1000 * g['setup_spread']:.1f} mm)")
        if "_volume" in readings:
            # the per-period range tells a wandering break point (periods on both sides of the
            # data) from a systematic one (every period on one side)
            line += (f"  | by volume: H {g['H_volume']:.4f} m ({100 * g['H_volume_rel_error']:+5.1f} %; "
                     f"per period {g['H_volume_period_min']:.4f}-{g['H_volume_period_max']:.4f}), "
                     f"setup {1000 * g['setup_volume']:+6.2f} mm")
        print(line)
    surf = [g for g in out["gauges"] if g["x"] >= surf_from]
    if surf:
        for tag in readings:
            out[f"surf_H{tag}_max_rel_error"] = max(abs(g[f"H{tag}_rel_error"]) for g in surf)
            out[f"surf_setup{tag}_mean"] = float(np.mean([g[f"setup{tag}"] for g in surf]))
            out[f"surf_setup{tag}_max_abs_error"] = max(abs(g[f"setup{tag}"] - g["setup_data"])
                                                        for g in surf)
            out[f"surf_setup{tag}_rms_error"] = float(np.sqrt(np.mean(
                [(g[f"setup{tag}"] - g["setup_data"]) ** 2 for g in surf])))
            out[f"surf_setup{tag}_max_spread"] = max(g[f"setup{tag}_spread"] for g in surf)
        out["surf_setup_mean_data"] = float(np.mean([g["setup_data"] for g in surf]))
        # the setup's scale: the data's range over the surf zone (set-down at the break to
        # setup at the last gauge, 3.7 mm), against which a relative error of the setup reads
        out["surf_setup_range_data"] = float(np.ptp([g["setup_data"] for g in surf]))
        for tag in readings:
            name = "kernel-sum surface" if tag == "" else "particle volume"
            print(f"surf zone (x >= {surf_from} m), {name}: max |H error| "
                  f"{100 * out[f'surf_H{tag}_max_rel_error']:.1f} %; mean setup "
                  f"{1000 * out[f'surf_setup{tag}_mean']:+.2f} mm (data "
                  f"{1000 * out['surf_setup_mean_data']:+.2f}), max |setup error| "
                  f"{1000 * out[f'surf_setup{tag}_max_abs_error']:.2f} mm, RMS "
                  f"{1000 * out[f'surf_setup{tag}_rms_error']:.2f} mm = "
                  f"{100 * out[f'surf_setup{tag}_rms_error'] / out['surf_setup_range_data']:.0f} % "
                  f"of the data's range {1000 * out['surf_setup_range_data']:.2f} mm (max "
                  f"{100 * out[f'surf_setup{tag}_max_abs_error'] / out['surf_setup_range_data']:.0f} %); "
                  f"per-period means spread up to {1000 * out[f'surf_setup{tag}_max_spread']:.1f} mm")
    if near is not None:
        dx = float(scene.nearfield["dx"])
        out["water_budget"] = water_budget(near, dx, t1 - periods * period, still)
        if zeros.get("_volume") is not None:
            out["setup_profile"] = setup_profile(near, scene, t1 - periods * period,
                                                 zeros["_volume"], xd, Sd)
        out["flume"] = flume_budget(run_dir, scene, out, t1 - periods * period, surf_from)
        out["overturning"] = overturning(near, dx, t1 - periods * period)
    return out


def overturning(near, dx, t_from, x0=8.8, x1=10.2, width=0.01, gap=3.0):
    """How often and how wide the breaker's jet encloses air, from the near field's snapshots.

    In each snapshot after ``t_from`` and each vertical column of ``width`` over
    [x0, x1): the fluid particles' heights sorted, a column is overturned where
    two consecutive ones lie more than ``gap`` dx apart with at least two
    particles above the gap (water over air: a plunging jet or its cavity).
    Prints and returns the number of snapshots with an overturned column, the
    widest such snapshot (columns) and the x range; None without ``pz``.
    """
    if near.get("pz") is None:
        return None
    idx = np.where(near["t"] > t_from)[0]
    hits, widest, xs = 0, 0, []
    for i in idx:
        px, pz, kind = near["px"][i], near["pz"][i], near["kind"][i]
        f = (kind == 0) & (px >= x0) & (px < x1)
        col = np.floor((px[f] - x0) / width).astype(int)
        z = pz[f]
        order = np.lexsort((z, col))  # by column, then height: each column a contiguous run
        col, z = col[order], z[order]
        cols, first = np.unique(col, return_index=True)
        over = [int(c) for c, zz in zip(cols, np.split(z, first[1:]))
                if (j := np.flatnonzero(np.diff(zz) > gap * dx)).size and zz.size - 1 - j[-1] >= 2]
        if over:
            hits += 1
            widest = max(widest, len(over))
            xs.extend(x0 + (c + 0.5) * width for c in over)
    res = {"snapshots": int(idx.size), "with_air": hits, "widest_columns": widest,
           "x_min": min(xs) if xs else None, "x_max": max(xs) if xs else None}
    where = f" at {res['x_min']:.3f}-{res['x_max']:.3f} m (column centres)" if xs else ""
    print(f"overturning over {x0}-{x1} m: {hits} of {idx.size} snapshots after t = {t_from:.1f} s "
          f"show water over an air gap > {gap:g} dx in {100 * width:g} cm columns, at most "
          f"{widest} columns wide{where}")
    return res


def _still_depth(scene, xs):
    """The still water's depth (m) at xs: the scene's initial level above its bed, >= 0."""
    return np.maximum(np.array([scene.initial.level_at(v) for v in xs]) - scene.bed(xs), 0.0)


def _near_snapshots(near_nc):
    """The near field's snapshots (time, px, pz, pkind, eta, xs) from ``near_nc``, read once; None without the file."""
    import xarray as xr
    if not Path(near_nc).exists():
        return None
    with xr.open_dataset(near_nc, decode_times=False) as ds:
        return {"t": ds.time.values, "px": ds.px.values, "kind": ds.pkind.values,
                "pz": ds.pz.values if "pz" in ds else None,
                "eta": ds.eta.values, "xs": ds.xs.values}


def lattice_still_level(near, scene, xg, margin=0.25):
    """The zero of the particles'-water gauge reading (``eta_volume``) inside the SPH region.

    The SPH lattice holds whole rows of dx^2 per column, each column short of
    its still depth by a fraction of a row that varies with where the sloping bed
    cuts it: a gauge's still reading (t < 0.2 s) on Hansen & Svendsen's slope
    lies anywhere in -3.0 ... -0.6 mm at dx = 7.5 mm, gauge to gauge. The waves
    mix that pattern out: over the last 10 periods the readings at 9.00 / 9.15 m
    stand -2.85 / -2.94 mm against still readings of -0.64 / -2.60 mm. The
    level the waves ride on is the lattice's mean: its particles' water, N dx^2
    between the first SPH gauge less ``margin`` and the last plus it, against
    the still water's area there (the scene's bed and initial level), per unit
    length (-1.9 mm, about a quarter row, on that slope). ``near``: the run's
    ``_near_snapshots``; ``scene``: its validated scene. Returns {"level", "lo",
    "hi"} (m) or None without the near field's file or a gauge in it.
    """
    if near is None:
        return None
    x0, x1 = scene.nearfield["x"]
    dx = float(scene.nearfield["dx"])
    inside = [x for x in xg if x0 + margin < x < x1 - margin]
    if not inside:
        return None
    lo, hi = min(inside) - margin, max(inside) + margin
    px, kind = near["px"][0], near["kind"][0]
    n = int(np.sum((kind == 0) & (px >= lo) & (px < hi)))
    area = float(np.mean(_still_depth(scene, np.linspace(lo, hi, 20001))) * (hi - lo))
    level = (n * dx * dx - area) / (hi - lo)
    print(f"particles'-water reading's zero inside SPH ({lo:.2f}-{hi:.2f} m): the lattice's mean "
          f"still level {1000 * level:+.2f} mm ({n} particles against the still water's "
          f"{area / dx ** 2:.0f} dx^2)")
    return {"level": level, "lo": lo, "hi": hi}


def _mean_fluid_counts(px, kind, idx, edges):
    """Fluid particles per bin of ``edges``, averaged over the snapshots ``idx`` of (px, kind)."""
    c = np.zeros(edges.size - 1)
    for i in idx:
        c += np.histogram(px[i][kind[i] == 0], edges)[0]
    return c / idx.size


def setup_profile(near, scene, t_from, zero, xd, Sd, width=0.1):
    """The SPH region's mean water level in bins of ``width`` from the particles' water.

    Over the near field's snapshots (``near``, ``_near_snapshots``) after ``t_from``: the fluid particles in a
    bin, dx^2 each, per bin length, less the still water's mean depth there (the
    scene's bed and initial level) and less the lattice's mean still level
    (``zero``, ``lattice_still_level``) between ``zero["lo"]`` and ``zero["hi"]``.
    Many bins where the gauges are few: it tells a gauge's local reading from
    the profile's shape. Prints the profile against the data (``xd``, ``Sd``,
    interpolated) and where each rises through zero after its set-down minimum
    (the data: between 9.675 and 10.10 m on Hansen & Svendsen's slope).
    """
    dx = float(scene.nearfield["dx"])
    edges = np.arange(zero["lo"], zero["hi"] + 0.5 * width, width)
    late = np.where(near["t"] > t_from)[0]
    if late.size == 0:
        return {}
    n = _mean_fluid_counts(near["px"], near["kind"], late, edges)
    xs = np.linspace(edges[0], edges[-1], 40 * (edges.size - 1) + 1)
    d0 = _still_depth(scene, xs)
    still = np.array([np.mean(d0[(xs >= a) & (xs < b)]) for a, b in zip(edges[:-1], edges[1:])])
    mid = 0.5 * (edges[1:] + edges[:-1])
    level = n * dx * dx / width - still - zero["level"]
    data = np.interp(mid, xd, Sd, left=np.nan, right=np.nan)

    def rise(x, s):
        # the first upward zero crossing after the minimum, linearly interpolated
        ok = np.isfinite(s)
        x, s = x[ok], s[ok]
        k = int(np.argmin(s))
        for j in range(k, s.size - 1):
            if s[j] < 0.0 <= s[j + 1]:
                return float(x[j] - s[j] * (x[j + 1] - x[j]) / (s[j + 1] - s[j]))
        return float("nan")
    x_sph, x_data = rise(mid, level), rise(np.asarray(xd, float), np.asarray(Sd, float))
    print(f"SPH mean level by the particles' water after t = {t_from:.1f} s ({late.size} snapshots, "
          f"{width:g} m bins; mm, data interpolated):")
    print("  " + "  ".join(f"{x:.2f}: {1e3 * v:+.2f}" + (f"/{1e3 * d:+.2f}" if np.isfinite(d) else "")
                           for x, v, d in zip(mid, level, data)))
    print(f"  the setup rises through zero at x = {x_sph:.3f} m (data {x_data:.3f} m: "
          f"{x_sph - x_data:+.3f} m)")
    return {"x": mid.tolist(), "level": level.tolist(), "rise_x": x_sph, "rise_x_data": x_data}


def flume_budget(run_dir, scene, out, t_from, surf_from=9.3):
    """The coupled flume's water against a closed flume's, and the setup referred to one.

    Hansen & Svendsen's flume is closed: it holds its still water's volume, and
    the water its surf zone's setup stores comes from the rest of the flume. The
    coupled scene's wave side absorbs, a reservoir at its ``level``: the water
    stored comes in through it. The time-mean excess dV (far field: farfield.nc
    snapshots after ``t_from`` against t = 0; SPH: ``water_budget``'s particle
    count) over the wet length at rest L stands the whole flume dV / L higher
    than a closed flume of this length would (to first order: the waves see
    0.2 % more depth). Prints dV, dV / L and the surf zone's setup error with
    the levels lowered by it: what a run with the wave side's ``level`` lowered
    by dV / L should read (zero where the scene already does). ``scene``: the
    run's validated scene.
    """
    import xarray as xr
    with xr.open_dataset(Path(run_dir) / "farfield.nc", decode_times=False) as ds:
        t, h, x = ds.time.values, ds.h.values, ds.x.values
    late = t >= t_from
    if not np.any(late) or "water_budget" not in out or "gain" not in out["water_budget"]:
        return {}
    dxf = float(x[1] - x[0])
    d_far = float((np.mean(h[late], axis=0) - h[0]).sum() * dxf)
    d_near = float(out["water_budget"]["gain"])
    lo = min(scene.farfield.x[0], scene.nearfield["x"][0])
    hi = max(scene.farfield.x[1], scene.nearfield["x"][1])
    xs = np.linspace(lo, hi, 20001)
    level = np.array([scene.initial.level_at(v) for v in xs])
    wet = float(np.sum(level > scene.bed(xs)) * (xs[1] - xs[0]))
    shift = (d_far + d_near) / wet
    res = {"far_gain": d_far, "near_gain": d_near, "wet_length": wet, "level_above_closed": shift}
    print(f"flume's water after t = {t_from:.1f} s against rest: far field {d_far:+.4f} m^2, SPH "
          f"{d_near:+.4f} m^2, total {d_far + d_near:+.4f} m^2 over the wet length {wet:.2f} m: "
          f"{1000 * shift:+.2f} mm above a closed flume of this length")
    surf = [g for g in out["gauges"] if g["x"] >= surf_from]
    for tag, name in (("_volume", "particle volume"), ("", "kernel-sum surface")):
        if surf and f"setup{tag}" in surf[0]:
            err = np.array([g[f"setup{tag}"] - shift - g["setup_data"] for g in surf])
            rms = float(np.sqrt(np.mean(err ** 2)))
            res[f"surf_setup{tag}_rms_error_closed"] = rms
            print(f"  referred to the closed flume (levels {1000 * -shift:+.2f} mm), {name}: setup "
                  f"RMS error {1000 * rms:.2f} mm = {100 * rms / out['surf_setup_range_data']:.0f} % "
                  f"of the data's range, max {1000 * np.max(np.abs(err)):.2f} mm")
    return res


def water_budget(near, dx, t_from, still=3.0, width=0.5):
    """Where the SPH region's water stands: particle volume against the kernel-sum surface.

    In bins of ``width`` from the interface, the mean level rise over the
    snapshots after ``t_from`` relative to the mean of those before ``still``,
    once from the fluid particles' count (``dx``^2 each, per bin length) and once
    from the surface columns' eta (rho > 0.5 rho0). Where the two differ the
    particles are packed closer than dx (volume above the surface: water the
    surface, and so the coupled side's reading, does not show) or spread apart
    (surface above the volume: aerated, disordered water in the surf zone).
    ``near``: the run's ``_near_snapshots``.
    """
    t, px, kind, eta, xs = near["t"], near["px"], near["kind"], near["eta"], near["xs"]
    late = np.where(t >= t_from)[0]
    early = np.where(t < still)[0]
    if late.size == 0 or early.size == 0:
        return {}
    x0 = float(np.nanmin(xs)) - 0.5 * dx
    edges = np.arange(x0, float(np.nanmax(xs)) + width, width)

    d_vol = (_mean_fluid_counts(px, kind, late, edges)
             - _mean_fluid_counts(px, kind, early, edges)) * dx * dx / width
    rise = np.nanmean(eta[late], axis=0) - np.nanmean(eta[early], axis=0)
    d_eta = np.array([np.nanmean(rise[(xs >= a) & (xs < b)]) if np.any((xs >= a) & (xs < b))
                      else np.nan for a, b in zip(edges[:-1], edges[1:])])
    gain = float(np.sum(d_vol) * width)
    print(f"SPH water after t = {t_from:.1f} s against t < {still:g} s: {gain:+.4f} m^2 "
          f"({gain / (dx * dx):+.0f} particles); mean level rise per {width:g} m bin "
          f"(mm, particle volume / kernel surface):")
    print("  " + "  ".join(f"{a:.1f}: {1e3 * v:+.1f}/{1e3 * e:+.1f}"
                           for a, v, e in zip(edges[:-1], d_vol, d_eta)))
    return {"gain": gain, "bins": edges.tolist(), "volume_rise": d_vol.tolist(),
            "surface_rise": d_eta.tolist()}


# the scene key each optional command-line setting overrides
_OVERRIDE_KEYS = {"profile": "nearfield.left.profile", "filter_time": "nearfield.left.filter_time",
                  "settle": "nearfield.settle", "surface_offset": "nearfield.left.surface_offset",
                  "buffer_layers": "nearfield.buffer_layers"}


def _overrides(args, names):
    """Scene overrides (key, value) for the settings ``names`` given on the command line."""
    return [(_OVERRIDE_KEYS[n], getattr(args, n)) for n in names if getattr(args, n) is not None]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", choices=("solitary", "regular", "flagship", "flagship_depths", "breaking_slope"))
    p.add_argument("dirs", nargs="*")
    p.add_argument("--dx", type=float, default=None)
    p.add_argument("--profile", choices=("uniform", "dispersive"), default=None,
                   help="solitary, regular: buffer kinematics at the coupled side (default: the scene's)")
    p.add_argument("--surface-offset", choices=("follow", "hold"), default=None,
                   help="solitary, regular: the coupled side's surface_offset (default: the scene's)")
    p.add_argument("--settle", type=float, default=None, help="solitary: nearfield.settle, s")
    p.add_argument("--buffer-layers", type=int, default=None,
                   help="solitary, regular: nearfield.buffer_layers (default: the scene's)")
    p.add_argument("--save", default=None, help="solitary: write the gauge series to this .npz")
    p.add_argument("--filter-time", type=float, default=None,
                   help="the SPH side's measurement filter time, s (default: the scene's)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="solitary, regular: any other scene override, the value in TOML "
                        "(e.g. --set 'nearfield.viscosity={model=\"mixing_length\", length=0.01}')")
    p.add_argument("--periods", type=int, default=10,
                   help="breaking_slope: the last N wave periods the statistics cover (default 10: "
                        "one ~33 s seiche period of the flume)")
    a = p.parse_args(argv)
    from cases.scene import SceneError, parse_override  # the CLI's own --set parser
    try:
        sets = [parse_override(item) for item in a.set]
    except SceneError as e:
        sys.exit(str(e))
    if a.case == "solitary":
        solitary(a.dx, extra=_overrides(a, ("profile", "filter_time", "settle", "surface_offset",
                                            "buffer_layers")) + sets, save=a.save)
    elif a.case == "regular":
        regular(extra=_overrides(a, ("filter_time", "profile", "surface_offset", "buffer_layers")) + sets)
    elif a.case == "flagship_depths":
        flagship_depths(workdir=a.dirs[0] if a.dirs else None)
    elif a.case == "breaking_slope":
        if not a.dirs:
            sys.exit("breaking_slope: give the run folder of coupled_breaking_slope")
        if a.periods < 1:
            sys.exit(f"--periods {a.periods}: must be >= 1")
        breaking_slope(a.dirs[0], periods=a.periods)
    else:
        if not a.dirs:
            sys.exit("flagship: give the run folder of flagship_solitary_breaking (and of flagship_full_sph)")
        flagship(*a.dirs[:2])


if __name__ == "__main__":
    main()
