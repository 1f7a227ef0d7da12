#!/usr/bin/env python
"""The near field on a CUDA GPU (``nearfield.backend = "cuda"``, ``sph.device``) against the CPU.

Case: the dam break of ``benchmarks/sph_throughput.py`` (a column a wide and 2a high in
a 4a tank; artificial viscosity 0.02, Fourtakas diffusion 0.1, kernel-gradient
correction), at N = 20,000 and 200,000 fluid particles.

Reports, in one run on one machine:

1. the device numba.cuda sees;
2. fluid particle-steps per second on the CPU with 2 threads (the 2-core figure the
   acceptance compares with) and with every core, and on the GPU; the ratios;
3. agreement: the largest difference of the particles' positions after 20 steps from the
   same state on the two backends, in units of dx (round-off, grown by the flow);
4. bytes per particle on the device;
5. ``--flagship``: the coupled flagship scene at its shipped resolution with its near field
   on the device: wall time and its runup by each rule, beside the flagship's record
   (``cases/records/flagship.json``) and its ensemble's spread.

    python benchmarks/sph_gpu.py                 # sections 1-4, a few minutes on a GPU
    python benchmarks/sph_gpu.py --flagship      # and section 5
    NUMBA_ENABLE_CUDASIM=1 python benchmarks/sph_gpu.py --quick   # the script's own check, no GPU

Needs numba-cuda (``pip install "wavecouple[cuda]"``) and a GPU; without one it says so and
exits 0.
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from sph_throughput import build, measure  # noqa: E402

from sph import kernels as K  # noqa: E402
from sph.device import device_status  # noqa: E402


def rate(n, backend, threads, target, repeats):
    numba.set_num_threads(threads)
    m, setup, first = build(n, backend=backend)
    best, med = measure(m, target, repeats)
    return m, best, med, first


def agreement(n, steps):
    a, _, _ = build(n)
    b, _, _ = build(n, backend="cuda")
    for _ in range(steps):
        dt = a.max_dt()
        a.step(dt)
        b.step(dt)
    Pa, Pb = a.particles, b.particles
    if Pa.n_used != Pb.n_used or not np.array_equal(Pa.pid[:Pa.n_used], Pb.pid[:Pb.n_used]):
        return None
    d = np.abs(Pa.S[K.X:K.Z + 1, :Pa.n_used] - Pb.S[K.X:K.Z + 1, :Pb.n_used])
    return float(np.max(d)) / a.dx


def flagship():
    """The flagship run with its near field on the device, scored against its record by
    ``wavecouple validate --run-dir`` (the record's tolerance: its ensemble's spread)."""
    with tempfile.TemporaryDirectory() as d:
        run = [sys.executable, "-m", "cases", "run", "flagship_solitary_breaking", "--set",
               'nearfield.backend="cuda"', "--out", f"{d}/r", "--no-progress"]
        t0 = time.perf_counter()
        r = subprocess.run(run, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        print(f"\nflagship, near field on the device: exit {r.returncode}, {wall:.1f} s wall "
              f"(the record's CPU run: see its wall time below)")
        if r.returncode:
            print(r.stderr[-2000:])
            return
        subprocess.run([sys.executable, "-m", "cases", "validate", "--case", "flagship", "--run-dir", f"{d}/r"])
    rec = json.loads((pathlib.Path(__file__).resolve().parents[1] / "cases/records/flagship.json").read_text())
    print(f"  the record: {rec['wall_seconds']:.0f} s on {rec['machine'].get('processor', '?')}, "
          f"{rec['machine'].get('numba_threads', '?')} thread(s)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes (the script's own check)")
    ap.add_argument("--flagship", action="store_true", help="also the coupled flagship on the device")
    ap.add_argument("--target", type=float, default=3.0, help="seconds per timed repeat")
    args = ap.parse_args()
    ok, what = device_status()
    print(f"device: {what}")
    if not ok:
        print("no GPU here: nothing to measure")
        return 0
    cores = os.cpu_count() or 1
    sizes = (300, 1200) if args.quick else (20_000, 200_000)
    target = 0.2 if args.quick else args.target
    repeats = 1 if args.quick else 3
    print(f"CPU: {cores} cores; numba {numba.__version__}")
    print(f"{'N':>8} {'CPU 2 thr':>11} {'CPU all':>11} {'GPU':>11} {'GPU/2thr':>9} {'GPU/all':>8}  (M particle-steps/s)")
    for n in sizes:
        _, c2, _, _ = rate(n, "cpu", min(2, cores), target, repeats)
        _, call, _, _ = rate(n, "cpu", cores, target, repeats) if cores > 2 else (None, c2, None, None)
        m, g, _, first = rate(n, "cuda", 1, target, repeats)
        print(f"{m.n_fluid:>8} {c2 / 1e6:>11.3f} {call / 1e6:>11.3f} {g / 1e6:>11.3f} {g / c2:>9.1f} "
              f"{g / call:>8.1f}   (first GPU step, compilation included: {first:.1f} s)")
        d = m._device.d
        dev_bytes = sum(a.nbytes for a in d.values() if hasattr(a, "nbytes"))
        print(f"{'':>8} bytes per particle slot on the device: {dev_bytes / m.particles.capacity:.0f}")
    numba.set_num_threads(min(2, cores))
    diff = agreement(sizes[0], 5 if args.quick else 20)
    print(f"agreement after {5 if args.quick else 20} steps, N = {sizes[0]}: "
          + ("the slot order differs" if diff is None else f"max |x_cpu - x_gpu| = {diff:.2e} dx"))
    if args.flagship:
        flagship()
    return 0


if __name__ == "__main__":
    sys.exit(main())
