#!/usr/bin/env python
"""Figures of the coupled model (issue 6): reflection at the interface, depth agreement, ledger, flagship.

Cases (``python benchmarks/coupled_validation.py CASE [options]``):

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
  gross throughput. ``--dx`` sets the SPH spacing (default the scene's 1 cm), ``--filter-time``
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
- ``breaking_slope RUN_DIR [--periods N]``: reads a run folder of
  ``coupled_breaking_slope`` (Hansen & Svendsen 1979, test 031041) and prints
  the wave height and setup at the gauges on the data's x over the last N
  periods (default 6), the spread of the per-period mean levels (the flume's
  long-wave seiche, period ~10 wave periods: N = 10 averages it out, which
  needs a run of about 70 s), and the largest height error in the surf zone.

Prints figures; asserts nothing.
"""
import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np


def _run(scene, t_end, record):
    from cases.build import build, prepare
    m = prepare(build(scene), scene)
    rec = []
    t0 = time.perf_counter()
    while m.time < t_end - 1e-12:
        m.step(min(m.max_dt(), t_end - m.time))
        rec.append(record(m))
    return m, np.array(rec), time.perf_counter() - t0


def solitary(dx=None, gauge=-1.5, t_end=5.0, extra=(), save=None):
    from cases.scene import UNSET, load_scene
    over = ([] if dx is None else [("nearfield.dx", dx)]) + list(extra)
    a, h0 = 0.015, 0.15

    def rec_coupled(m):
        hf, _ = m.far.interface_state(1)
        hn, _ = m.near.interface_state(0)
        # the SPH surface at the interface itself (the column at x_b + dx/2, instantaneous)
        hc = float(m.near.columns(np.array([m.near.x_start + 0.5 * m.near.dx])).depth[0])
        return m.time, float(m.far.eta_at(np.array([gauge]))[0]), hf, hn, m.throughput, hc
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
    m, c, wall = _run(sc, window[1], lambda mm: (mm.time, *mm.eta_at(xs)))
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


def breaking_slope(run_dir, periods=6, period=3.33, surf_from=9.3, still=3.0):
    """Wave height and setup of a ``coupled_breaking_slope`` run against Hansen & Svendsen (1979).

    From the run folder's gauges.nc: at each gauge, over the last ``periods``
    whole wave periods, H = the mean over those periods of (max - min) of eta,
    setup = the mean of eta; compared at the gauges that sit on the data's x
    (surf zone: x >= ``surf_from``, past the break point near 9.15 m).
    """
    import xarray as xr
    from cases.references import load_hansen_svendsen
    xd, Hd, Sd = load_hansen_svendsen()
    with xr.open_dataset(Path(run_dir) / "gauges.nc") as ds:
        t = ds.time.values
        eta = ds.eta.values
        xg = ds.x.values
    t1 = t[-1]
    out = {"run": str(run_dir), "periods": periods, "t_end": float(t1), "gauges": []}
    for j, x in enumerate(xg):
        k = int(np.argmin(np.abs(xd - x)))
        if abs(xd[k] - x) > 1e-3:
            continue
        hs, ms = [], []
        for p in range(periods):
            sel = (t > t1 - (p + 1) * period) & (t <= t1 - p * period)
            hs.append(float(np.ptp(eta[sel, j])))
            ms.append(float(np.mean(eta[sel, j])))
        sel = t > t1 - periods * period
        # the setup from the gauge's own still-water reading (t < still: before the first wave
        # reaches any gauge): SPH's kernel-sum surface stands ~0.3 dx above the still level
        zero = float(np.mean(eta[t < still, j]))
        H, S = float(np.mean(hs)), float(np.mean(eta[sel, j])) - zero
        # the spread of the per-period means: the flume's long-wave seiche (period ~30 s, several
        # mm at 7-10 m in a 40 s run) that the window's mean does not average out
        out["gauges"].append({"x": float(x), "H": H, "H_data": float(Hd[k]),
                              "H_rel_error": H / Hd[k] - 1.0, "setup": S, "setup_data": float(Sd[k]),
                              "H_spread": float(np.ptp(hs)), "setup_spread": float(np.ptp(ms)),
                              "still_reading": zero})
        print(f"x = {x:6.3f} m  H = {H:.4f} m (data {Hd[k]:.4f}, {100 * (H / Hd[k] - 1):+5.1f} %)  "
              f"setup {1000 * S:+6.2f} mm (data {1000 * Sd[k]:+6.2f}; per-period means spread "
              f"{1000 * np.ptp(ms):.1f} mm)")
    surf = [g for g in out["gauges"] if g["x"] >= surf_from]
    if surf:
        out["surf_H_max_rel_error"] = max(abs(g["H_rel_error"]) for g in surf)
        out["surf_setup_mean"] = float(np.mean([g["setup"] for g in surf]))
        out["surf_setup_mean_data"] = float(np.mean([g["setup_data"] for g in surf]))
        print(f"surf zone (x >= {surf_from} m): max |H error| {100 * out['surf_H_max_rel_error']:.1f} %; "
              f"mean setup {1000 * out['surf_setup_mean']:+.2f} mm (data {1000 * out['surf_setup_mean_data']:+.2f})")
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", choices=("solitary", "regular", "flagship", "breaking_slope"))
    p.add_argument("dirs", nargs="*")
    p.add_argument("--dx", type=float, default=None)
    p.add_argument("--profile", choices=("uniform", "dispersive"), default=None,
                   help="buffer kinematics at the coupled side (default: the scene's)")
    p.add_argument("--settle", type=float, default=None, help="solitary: nearfield.settle, s")
    p.add_argument("--save", default=None, help="solitary: write the gauge series to this .npz")
    p.add_argument("--filter-time", type=float, default=None,
                   help="the SPH side's measurement filter time, s (default: the scene's)")
    p.add_argument("--periods", type=int, default=6,
                   help="breaking_slope: the last N wave periods the statistics cover (default 6)")
    a = p.parse_args(argv)
    if a.case == "solitary":
        extra = [] if a.profile is None else [("nearfield.left.profile", a.profile)]
        if a.filter_time is not None:
            extra.append(("nearfield.left.filter_time", a.filter_time))
        if a.settle is not None:
            extra.append(("nearfield.settle", a.settle))
        solitary(a.dx, extra=extra, save=a.save)
    elif a.case == "regular":
        regular(extra=[] if a.filter_time is None else
                [("nearfield.left.filter_time", a.filter_time)])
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
