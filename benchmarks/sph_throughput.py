#!/usr/bin/env python
"""Throughput of the near-field model ``sph.WCSPH2D`` (numba, prange).

Case: the dam break of ``cases/scenes/sph_dam_break.toml`` (a column a wide and
2a high in a 4a tank, walls and bed of boundary particles), with the scene's
terms: artificial viscosity alpha = 0.02, Fourtakas density diffusion
delta = 0.1, kernel-gradient correction; dx = a sqrt(2 / N) for N fluid
particles (a = 1 m, N = 20,000 at dx = 1 cm).

Reports:

1. fluid particle-steps per second on 1 and 2 threads at N = 20,000 (one pair
   loop, i.e. one force evaluation, per step; wall pass and sort included);
2. the same at N = 10k, 40k, 160k (2 threads): cost per particle-step relative to 20k;
3. the cost of each optional term at 20k (the scene's set minus one term;
   "none" has no optional term at all: what an absent term costs is nothing),
   and the near field's default numerics (``cases.nearfield.NUMERICS_DEFAULTS``,
   what a scene that names no term gets) against that bare WCSPH step, in
   interleaved repeats (target: at most 30 % more time per step);
4. set-up (particle generation) and the first step (compilation, or loading
   the numba cache) reported apart from the timed steps;
5. bytes per particle: every array the model owns, divided by its capacity;
6. the parts of a step at 20k on 1 and 2 threads: the wall pass
   (``kernels.wall_pressure``), the pair loop with the update
   (``kernels.force_and_update``, with and without the refresh of the
   kernel-gradient correction, done every ``kgc.every`` steps), the sort
   (``kernels.sort_by_cell``: serial counting, parallel scatter), each timed alone on the same state.

Method: dt fixed at max_dt() of the state after the first step; the timed
region is a bare loop of ``step(dt)`` with the garbage collector off, about
``--target`` seconds, repeated; best and median are printed. Timings on a
machine shared with other jobs are noisy: look at the best figure, and at the
load average printed with it.

    python benchmarks/sph_throughput.py            # about 3 minutes
    python benchmarks/sph_throughput.py --quick    # about 40 s
    python benchmarks/sph_throughput.py --defaults [--threads 1]   # section 3 alone, term by term
"""
import argparse
import gc
import math
import os
import statistics
import time

T_START = time.perf_counter()

import numba  # noqa: E402
import numpy as np  # noqa: E402

import sph  # noqa: E402
from sph import (DensityDiffusionFourtakas, KernelGradientCorrection, ViscosityArtificial,  # noqa: E402
                 WCSPH2D)

A = 1.0
T_IMPORT = time.perf_counter() - T_START

TERMS = {
    "viscosity": lambda: ViscosityArtificial(0.02),
    "density_diffusion": lambda: DensityDiffusionFourtakas(0.1),
    "kernel_gradient_correction": lambda: KernelGradientCorrection(),
}


def build(n_fluid, drop=None, all_off=False, terms=None, backend="cpu"):
    dx = A * np.sqrt(2.0 / n_fluid)
    dx = 4.0 * A / round(4.0 * A / dx)  # whole columns
    kw = {} if all_off else {k: f() for k, f in TERMS.items() if k != drop}
    kw.update({k: f() for k, f in (terms or {}).items()})
    t0 = time.perf_counter()
    m = WCSPH2D(0.0, 4.0 * A, dx, surface=lambda x: np.where(x < A, 2.0 * A, -1.0), top=3.0 * A,
                wall_viscosity=False, backend=backend, **kw)
    setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    m.step(m.max_dt())
    first = time.perf_counter() - t0
    return m, setup, first


def measure(m, target, repeats):
    dt = m.max_dt()
    t0 = time.perf_counter()
    m.step(dt)
    per_step = max(time.perf_counter() - t0, 1e-4)
    n = max(5, int(target / per_step))
    rates = []
    gc.disable()
    try:
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(n):
                m.step(dt)
            rates.append(n * m.n_fluid / (time.perf_counter() - t0))
    finally:
        gc.enable()
    return max(rates), statistics.median(rates)


def parts(m, repeats):
    """Best time (s) of each part of a step, each called alone on the same state."""
    P = m.particles
    dt = m.max_dt()

    def force(update):
        m._pair_loop(dt, 2.0 * dt, False, update)

    fns = {"wall pass": m._wall_pressure, "pair loop": lambda: force(False),
           "pair loop + KGC refresh": lambda: force(True), "sort": lambda: m._sort(P.n_used)}
    best = dict.fromkeys(fns, math.inf)
    gc.disable()
    try:
        for _ in range(3 * repeats):
            for k, fn in fns.items():
                t0 = time.perf_counter()
                for _ in range(10):
                    fn()
                best[k] = min(best[k], (time.perf_counter() - t0) / 10)
    finally:
        gc.enable()
    m._sort(P.n_used)
    return best


def model_bytes(m):
    arrays = [m.grid.cell_start, m.grid.perm, m.grid.cellw, m.grid.fluid_idx, m.grid.wall_idx, m._stats]
    return m.particles.nbytes() + sum(a.nbytes for a in arrays)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--target", type=float, default=None, help="seconds per measurement")
    ap.add_argument("--defaults", action="store_true",
                    help="only the default numerics against the bare step, term by term (section 3)")
    ap.add_argument("--threads", type=int, default=None, help="--defaults: threads (default all)")
    args = ap.parse_args()
    if args.defaults:
        return defaults_only(args.target or 1.0, 5, args.threads)
    target = args.target or (0.5 if args.quick else 2.0)
    repeats = 2 if args.quick else 3
    print(f"sph throughput: numba {numba.__version__}, threading layer after first run, "
          f"{os.cpu_count()} CPUs, OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}")
    print(f"import sph: {T_IMPORT:.2f} s")
    print(f"load average at start: {os.getloadavg()[0]:.2f}")

    m, setup, first = build(20_000)
    print(f"\n20k dam break: {m.n_fluid} fluid + {m.n_wall} wall particles, dx = {m.dx:.4g} m, "
          f"c0 = {m.c0:.3g} m/s; set-up {setup:.2f} s, first step (compile or cache load) {first:.2f} s")
    print(f"threading layer: {numba.threading_layer()}")
    base = {}
    for threads in (1, 2):
        numba.set_num_threads(threads)
        best, med = measure(m, target, repeats)
        base[threads] = best
        print(f"  {threads} thread{'s' if threads > 1 else ' '}: {best / 1e6:6.2f} M fluid particle-steps/s "
              f"(median {med / 1e6:.2f})  [load {os.getloadavg()[0]:.2f}]")
    print(f"  bytes per particle: {model_bytes(m) / m.particles.capacity:.0f}")
    print(f"  parts of a step (each alone, best of {3 * repeats}; KGC refresh every {m.kgc_every} steps):")
    for threads in (1, 2):
        numba.set_num_threads(threads)
        b = parts(m, repeats)
        print(f"    {threads} thread{'s' if threads > 1 else ' '}: " + ", ".join(f"{k} {v * 1e3:.2f} ms"
                                                                      for k, v in b.items())
              + f"  [load {os.getloadavg()[0]:.2f}]")
    numba.set_num_threads(2)

    print("\nscaling (2 threads): cost per particle-step relative to 20k")
    sizes = (10_000, 40_000) if args.quick else (10_000, 40_000, 160_000)
    for n in sizes:
        mm, setup, first = build(n)
        best, med = measure(mm, target, repeats)
        print(f"  N = {mm.n_fluid:7d}: {best / 1e6:6.2f} M/s, relative cost {base[2] / best:5.2f}; "
              f"set-up {setup:.2f} s, first step {first:.2f} s, "
              f"{model_bytes(mm) / mm.particles.capacity:.0f} B/particle  [load {os.getloadavg()[0]:.2f}]")
        del mm

    print("\nterm costs at 20k (2 threads): the scene's terms minus one")
    for drop in list(TERMS) + ["none"]:
        mm, _, _ = build(20_000, drop=None if drop == "none" else drop, all_off=drop == "none")
        best, med = measure(mm, target, repeats)
        label = "no optional term" if drop == "none" else f"without {drop}"
        print(f"  {label:36s}: {best / 1e6:6.2f} M/s (all terms: {base[2] / 1e6:.2f})")
        del mm

    from cases.nearfield import NUMERICS_DEFAULTS as D
    defaults = {"viscosity": lambda: ViscosityArtificial(D["viscosity"]["alpha"]),
                "density_diffusion": lambda: DensityDiffusionFourtakas(D["density_diffusion"]["delta"]),
                "kernel_gradient_correction":
                    lambda: KernelGradientCorrection(D["kernel_gradient_correction"]["det_min"])}
    print("\nthe default numerics against the bare WCSPH step at 20k (2 threads, interleaved):")
    bare, dflt = [], []
    for _ in range(repeats):
        for rates, terms in ((bare, {}), (dflt, defaults)):
            mm, _, _ = build(20_000, all_off=True, terms=terms)
            rates.append(measure(mm, target, 1)[0])
            del mm
    print(f"  bare: {max(bare) / 1e6:6.2f} M/s, defaults ({', '.join(D)}): {max(dflt) / 1e6:6.2f} M/s: "
          f"the defaults add {max(bare) / max(dflt) - 1:+.1%} to a step")


def _default_terms():
    from cases.nearfield import NUMERICS_DEFAULTS as D
    return {"viscosity": lambda: ViscosityArtificial(D["viscosity"]["alpha"]),
            "density_diffusion": lambda: DensityDiffusionFourtakas(D["density_diffusion"]["delta"]),
            "kernel_gradient_correction":
                lambda: KernelGradientCorrection(D["kernel_gradient_correction"]["det_min"])}


def defaults_only(target, repeats, threads=None):
    """The default numerics added one by one to the bare step at 20k, interleaved repeats."""
    if threads:
        numba.set_num_threads(threads)
    terms = _default_terms()
    names = list(terms)
    steps = [("bare", {})] + [(" + ".join(names[:k + 1]), {n: terms[n] for n in names[:k + 1]})
                              for k in range(len(names))]
    models = {label: build(20_000, all_off=True, terms=t)[0] for label, t in steps}
    rates = {label: [] for label, _ in steps}
    for _ in range(repeats):
        for label, _ in steps:
            rates[label].append(measure(models[label], target, 1)[0])
    bare = max(rates["bare"])
    print(f"default numerics at 20k ({numba.get_num_threads()} threads, best of {repeats} interleaved, "
          f"load {os.getloadavg()[0]:.2f}):")
    for label, _ in steps:
        best = max(rates[label])
        print(f"  {label:60s} {best / 1e6:6.2f} M/s: {bare / best - 1:+.1%} against the bare step")


if __name__ == "__main__":
    main()
