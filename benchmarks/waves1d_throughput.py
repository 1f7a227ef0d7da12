#!/usr/bin/env python
"""Throughput of the far-field model ``waves1d.ShallowWater1D`` (numba, one core).

Measures, on a wet channel (1000 m long, still level 1 m, a smooth Gaussian bed
bump 0.3 m high, a right-going 0.1 m Gaussian simple-wave pulse heading for
it; open left boundary, wall on the right):

1. cell-updates per second (cells x steps / wall seconds spent in
   ``model.step`` calls) at 1e3, 1e4, 1e5, 1e6 cells, SSP-RK2 (default);
2. SSP-RK3 and Manning friction at 1e5 cells, interleaved with the default
   model so that drift of the machine hits both alike;
3. the fixed cost of one step: time per step from 10 to 10 000 cells and a
   fit time = fixed + per_cell * cells;
4. the overhead of the run loop (``cases.runloop.run_scene``) per step on a
   1000-cell scene without gauges.

Method: every model is warmed (one ``step`` first: compiles or loads the numba
cache); dt is fixed per model at 0.5 * max_dt() of the initial state, so every
repeat and every step does the same work; the state is reset (``set_state``)
before each repeat, outside the timed region; the timed region is a bare
Python loop ``for _ in range(n): step(dt)`` with the garbage collector off.
Each figure is reported as the best and the median of the repeats. The
number of steps per measurement is chosen so that one measurement takes about
``--target`` seconds.

The kernels are single-threaded (``@njit`` without ``parallel``/``prange``), so
every figure is per core and NUMBA_NUM_THREADS has no effect on them.

    python benchmarks/waves1d_throughput.py           # full, about a minute
    python benchmarks/waves1d_throughput.py --quick   # about 10 s
"""
import argparse
import gc
import math
import os
import platform
import re
import statistics
import sys
import tempfile
import time

import numpy as np

T_START = time.perf_counter()

import numba  # noqa: E402

from waves1d import FrictionManning, Open, ShallowWater1D, Wall  # noqa: E402
from waves1d import kernels as K  # noqa: E402

LENGTH = 1000.0
LEVEL = 1.0
G = 9.81


# --------------------------------------------------------------------------- problem
def bed(x):
    """Smooth bed: a Gaussian bump 0.3 m high centred at x = 600 m."""
    return 0.3 * np.exp(-((x - 600.0) / 50.0) ** 2)


def initial_state(x):
    """Still water at LEVEL plus a 0.1 m Gaussian pulse at x = 250 m travelling towards +x.

    Right-going simple wave of the shallow-water equations: u = 2 (sqrt(g h) - sqrt(g h0)).
    """
    h0 = LEVEL - bed(x)
    eta = 0.1 * np.exp(-((x - 250.0) / 30.0) ** 2)
    h = h0 + eta
    u = 2.0 * (np.sqrt(G * h) - np.sqrt(G * h0))
    return h, u


class Case:
    """A model in its initial state, with the fixed dt = 0.5 * max_dt() of that state."""

    def __init__(self, cells, label=None, **kw):
        self.cells = int(cells)
        self.label = label or f"{cells:g}"
        self.model = ShallowWater1D(0.0, LENGTH, self.cells, bed=bed, gravity=G,
                                    left=Open(), right=Wall(), **kw)
        self.h, self.u = initial_state(self.model.x)
        self.reset()
        self.dt = 0.5 * self.model.max_dt()
        self.model.step(self.dt)  # warm: compile or load the numba cache
        self.reset()

    def reset(self):
        self.model.set_state(self.h, self.u)

    def time_steps(self, nsteps):
        """Wall seconds of nsteps model.step(dt) calls from the initial state."""
        self.reset()
        step, dt = self.model.step, self.dt
        gc.disable()
        try:
            c0 = time.thread_time()
            t0 = time.perf_counter()
            for _ in range(nsteps):
                step(dt)
            wall = time.perf_counter() - t0
            self.last_cpu = time.thread_time() - c0
            return wall
        finally:
            gc.enable()

    def calibrate(self, target):
        """Number of steps for one measurement of about ``target`` seconds."""
        n = 1
        while True:
            t = self.time_steps(n)
            if t > 0.05 * target or n >= 1 << 24:
                break
            n *= 4
        return max(1, int(math.ceil(n * target / t)))


def measure(cases, nsteps, repeats):
    """Seconds per measurement of each case, repeats interleaved across cases."""
    out = [[] for _ in cases]
    for _ in range(repeats):
        for k, c in enumerate(cases):
            out[k].append((c.time_steps(nsteps), c.last_cpu))
    return out


class Result:
    def __init__(self, case, nsteps, seconds):
        self.case = case
        self.cells = case.cells
        self.nsteps = nsteps
        self.seconds = [w for w, _ in seconds]
        self.best_s, best_cpu = min(seconds)
        self.median_s = statistics.median(self.seconds)
        # CPU time / wall time of the best repeat: below ~97% the process was preempted
        self.cpu_share = best_cpu / self.best_s

    @property
    def best_rate(self):  # cell-updates per second
        return self.cells * self.nsteps / self.best_s

    @property
    def median_rate(self):
        return self.cells * self.nsteps / self.median_s

    @property
    def best_step_us(self):
        return 1e6 * self.best_s / self.nsteps

    @property
    def median_step_us(self):
        return 1e6 * self.median_s / self.nsteps

    @property
    def best_ns_per_cell(self):
        return 1e9 * self.best_s / (self.nsteps * self.cells)

    def line(self):
        return (f"{self.case.label:>16s} {self.nsteps:>8d} {self.best_rate / 1e6:>9.2f} "
                f"{self.median_rate / 1e6:>9.2f} {self.best_step_us:>12.2f} "
                f"{self.median_step_us:>12.2f} {self.best_ns_per_cell:>8.2f} {self.cpu_share:>5.0%}")


HEADER = (f"{'case':>16s} {'steps':>8s} {'best':>9s} {'median':>9s} {'best':>12s} "
          f"{'median':>12s} {'best':>8s} {'cpu/':>5s}\n"
          f"{'':>16s} {'':>8s} {'Mcell-updates/s':>19s} {'us/step':>25s} {'ns/cell':>8s} {'wall':>5s}")


def check_runs(cases):
    """Positivity retries and a finite, non-negative state after the timed runs."""
    notes = []
    for c in cases:
        m = c.model
        try:
            m.check()
            ok = "ok"
        except Exception as e:  # report, never stop the benchmark
            ok = f"FAILED: {e}"
        notes.append(f"{c.label}: retries {m.retries}, state {ok}")
    return notes


# --------------------------------------------------------------------------- machine
def load_line(when):
    """Load average, with a warning when other work competes for the cores."""
    try:
        one, five, _ = os.getloadavg()
    except OSError:
        return f"load average {when}: unknown"
    cores = os.cpu_count() or 1
    warn = ("  (busy: other processes share the cores; the cpu/wall column tells whether a "
            "measurement was preempted)" if one > cores - 0.5 else "")
    return f"load average {when}: {one:.2f} (1 min), {five:.2f} (5 min) on {cores} cores{warn}"


def code_version():
    """Commit of the waves1d being measured, and whether its files differ from it."""
    import subprocess
    root = os.path.dirname(os.path.dirname(os.path.abspath(K.__file__)))
    try:
        head = subprocess.run(["git", "-C", root, "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", root, "status", "--porcelain", "--", "waves1d"],
                               capture_output=True, text=True, timeout=10).stdout.split("\n")
    except (OSError, subprocess.SubprocessError):
        return f"{root} (no git)"
    dirty = [ln[3:] for ln in dirty if ln.strip()]
    return (f"{root} at {head or '?'}"
            + (f", waves1d modified: {' '.join(dirty)}" if dirty else ", waves1d as committed"))


def machine_info():
    lines = []
    model_name, mhz, flags = None, [], set()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, val = line.partition(":")
                key, val = key.strip(), val.strip()
                if key == "model name" and model_name is None:
                    model_name = val
                elif key == "cpu MHz":
                    mhz.append(float(val))
                elif key == "flags" and not flags:
                    flags = set(val.split())
    except OSError:
        pass
    lines.append(f"CPU model          : {model_name or platform.processor() or 'unknown'}")
    if mhz:
        lines.append(f"CPU MHz (cpuinfo)  : {min(mhz):.0f}..{max(mhz):.0f} over {len(mhz)} logical CPUs"
                     " (a VM reports its nominal clock)")
    fmax = "/sys/devices/system/cpu/cpu0/cpufreq/cpuinfo_max_freq"
    if os.path.exists(fmax):
        with open(fmax) as f:
            lines.append(f"CPU max freq       : {int(f.read()) / 1000:.0f} MHz")
    simd = [s for s in ("sse4_2", "avx", "avx2", "fma", "avx512f") if s in flags]
    lines.append(f"SIMD flags         : {' '.join(simd) or 'unknown'}")
    try:
        import llvmlite.binding as llvm
        lines.append(f"LLVM host CPU      : {llvm.get_host_cpu_name()}")
    except Exception:
        pass
    try:
        aff = len(os.sched_getaffinity(0))
    except AttributeError:
        aff = os.cpu_count()
    lines.append(f"cores              : {os.cpu_count()} logical, {aff} usable by this process")
    lines.append(f"python / numpy     : {platform.python_version()} / {np.__version__}")
    lines.append(f"numba              : {numba.__version__}, SVML: {numba.config.USING_SVML}")
    lines.append(f"code               : {code_version()}")
    kernels = [getattr(K, n) for n in dir(K) if hasattr(getattr(K, n), "targetoptions")]
    parallel = [k.__name__ for k in kernels if k.targetoptions.get("parallel")]
    lines.append(f"numba kernels      : {len(kernels)}, parallel: {', '.join(parallel) or 'none'} "
                 f"-> single-threaded: every figure is per core")
    lines.append(f"NUMBA_NUM_THREADS  : {numba.config.NUMBA_NUM_THREADS} (irrelevant: no prange)")
    return lines


# --------------------------------------------------------------------------- sections
def throughput(sizes, target, repeats):
    print("\n== 1. throughput, SSP-RK2, van Leer + HLL (defaults) ==")
    print(HEADER)
    results = []
    for n in sizes:
        c = Case(n, label=f"{n:.0e} cells")
        nsteps = c.calibrate(target)
        (secs,) = measure([c], nsteps, repeats)
        r = Result(c, nsteps, secs)
        results.append(r)
        print(r.line(), flush=True)
    for note in check_runs([r.case for r in results]):
        print("   ", note)
    return results


def _error_line(e):
    """First meaningful line of an exception (numba typing errors are long and coloured)."""
    text = re.sub(r"\x1b\[[0-9;]*m", "", str(e))
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    key = next((ln for ln in lines if "Unknown attribute" in ln or "Untyped" in ln), None)
    key = re.sub(r"Module\(<module '(\w+)'[^)]*\)", r"module \1", key or (lines[0] if lines else ""))
    return f"{type(e).__name__}: {key}"


def variants(cells, target, repeats):
    print(f"\n== 2. RK3 and friction at {cells:.0e} cells (repeats interleaved with the default) ==")
    specs = [("RK2 default", {}),
             ("RK2 friction=None", {"friction": None}),
             ("RK2 Manning n=0", {"friction": FrictionManning(0.0)}),
             ("RK2 Manning .02", {"friction": FrictionManning(0.02)}),
             ("RK3", {"order": 3}),
             ("RK3 Manning .02", {"order": 3, "friction": FrictionManning(0.02)})]
    cases, failed = [], {}
    for label, kw in specs:
        try:
            cases.append(Case(cells, label=label, **kw))
        except Exception as e:  # report and go on: a benchmark never stops on one variant
            failed[label] = _error_line(e)
    base = cases[0]
    nsteps = base.calibrate(target)
    secs = measure(cases, nsteps, repeats)
    results = [Result(c, nsteps, s) for c, s in zip(cases, secs)]
    print(HEADER + f" {'vs RK2 (best)':>14s}")
    b = results[0]
    for r in results:
        print(r.line() + f" {r.best_s / b.best_s:>13.3f}x", flush=True)
    for label, err in failed.items():
        print(f"{label:>16s}  NOT MEASURED, the model does not run: {err}")
    for note in check_runs(cases):
        print("   ", note)
    return results, failed


def fixed_cost(sizes, target, repeats):
    print("\n== 3. fixed cost of one step (SSP-RK2) ==")
    print(f"{'cells':>8s} {'steps':>8s} {'best us/step':>13s} {'median us/step':>15s} "
          f"{'fit us/step':>12s} {'resid':>7s} {'cpu/wall':>8s}")
    rows = []
    for n in sizes:
        c = Case(n, label=f"{n}")
        nsteps = c.calibrate(target)
        (secs,) = measure([c], nsteps, repeats)
        rows.append(Result(c, nsteps, secs))
    x = np.array([r.cells for r in rows], float)
    y = np.array([r.best_step_us for r in rows])
    # least squares on relative residuals (weights 1/t), so 10 cells counts as much as 10 000
    w = 1.0 / y
    A = np.vstack([np.ones_like(x), x]).T * w[:, None]
    (fixed_us, per_cell_us), *_ = np.linalg.lstsq(A, y * w, rcond=None)
    fit = fixed_us + per_cell_us * x
    for r, f in zip(rows, fit):
        print(f"{r.cells:>8d} {r.nsteps:>8d} {r.best_step_us:>13.3f} {r.median_step_us:>15.3f} "
              f"{f:>12.3f} {(r.best_step_us - f) / f:>+7.1%} {r.cpu_share:>8.0%}")
    # where the fixed cost goes: the numba kernel called directly vs through model.step.
    # The arguments are those model.step passes, caught once by a stand-in, so this
    # follows any change of the kernel's signature.
    c = rows[0].case
    m = c.model
    caught = {}
    real = K.ssp_step

    def spy(*args):
        caught["args"] = args
        return real(*args)

    c.reset()
    K.ssp_step = spy
    try:
        m.step(c.dt)
    finally:
        K.ssp_step = real
    print(f"fit over {sizes[0]}..{sizes[-1]} cells: fixed = {fixed_us:.2f} us/step, "
          f"per cell = {1e3 * per_cell_us:.2f} ns/cell/step")
    direct_us = float("nan")
    if "args" not in caught:
        print("(model.step does not call kernels.ssp_step: direct-call timing skipped)")
        return rows, fixed_us, per_cell_us, direct_us
    args = caught["args"]
    n_direct = rows[0].nsteps
    direct = []
    for _ in range(repeats):
        c.reset()
        gc.disable()
        t0 = time.perf_counter()
        for _ in range(n_direct):
            real(*args)
        direct.append(time.perf_counter() - t0)
        gc.enable()
    c.reset()
    direct_us = 1e6 * min(direct) / n_direct
    print(f"at {rows[0].cells} cells: kernels.ssp_step called directly {direct_us:.2f} us/step, "
          f"model.step {rows[0].best_step_us:.2f} us/step "
          f"(Python method around it: {rows[0].best_step_us - direct_us:.2f} us)")
    return rows, fixed_us, per_cell_us, direct_us


def runloop_overhead(cells, steps_target, repeats):
    """Per-step overhead of cases.runloop.run_scene besides model.step."""
    from cases.runloop import run_scene
    from cases.scene import validate

    print(f"\n== 4. run loop overhead (cases.runloop.run_scene, {cells} cells, no gauges) ==")
    dx = LENGTH / cells
    dt_est = 0.45 * dx / (math.sqrt(G * 1.1) + 0.3)  # default cfl 0.45

    def scene(duration):
        raw = {"name": "bench_runloop", "duration": duration,
               "bed": {"points": [[0.0, 0.0], [LENGTH, 0.0]],
                       "bumps": [{"center": 600.0, "half_width": 100.0, "height": 0.3}]},
               "initial": {"level": LEVEL, "solitary": {"amplitude": 0.05, "crest": 250.0}},
               "farfield": {"x": [0.0, LENGTH], "cells": cells,
                            "left": {"type": "open"}, "right": {"type": "wall"}},
               "output": {"every": duration}}  # two snapshots: t = 0 and the end
        return validate(raw, name="bench_runloop")

    d1 = steps_target * dt_est
    durations = (d1, 2.0 * d1)
    best = {}
    with tempfile.TemporaryDirectory() as tmp:
        run_scene(scene(10 * dt_est), os.path.join(tmp, "warm"), progress=False)  # imports, caches
        for _ in range(repeats):
            for d in durations:
                s = run_scene(scene(d), os.path.join(tmp, f"run{d:g}"), progress=False)
                ws = s["wall_seconds"]
                rec = (s["steps"]["farfield"], ws["total"], ws["build"], ws["farfield"], ws["output"],
                       s["status"])
                if d not in best or rec[1] < best[d][1]:
                    best[d] = rec
    print(f"{'duration s':>10s} {'steps':>7s} {'total s':>8s} {'build s':>8s} {'step s':>8s} "
          f"{'other s':>8s} {'step us':>8s} {'other us':>9s} {'total us':>9s}  (per step; best of "
          f"{repeats})")
    for d in durations:
        n, tot, bld, stp, oth, status = best[d]
        print(f"{d:>10.1f} {n:>7d} {tot:>8.4f} {bld:>8.4f} {stp:>8.4f} {oth:>8.4f} "
              f"{1e6 * stp / n:>8.2f} {1e6 * oth / n:>9.2f} {1e6 * tot / n:>9.2f}  {status}")
    (n1, _, _, s1, o1, _), (n2, _, _, s2, o2, _) = best[durations[0]], best[durations[1]]
    marginal = 1e6 * (o2 - o1) / (n2 - n1)
    print(f"marginal loop overhead per step (other(2D) - other(D)) / (steps(2D) - steps(D)) = "
          f"{marginal:.2f} us  [max_dt, check, time bookkeeping]; the rest of 'other' is the two "
          f"snapshot writes and setup, {1e3 * (o1 - marginal * 1e-6 * n1):.1f} ms per run")
    return best, durations, marginal


# --------------------------------------------------------------------------- main
def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="short run, about 10 s")
    p.add_argument("--target", type=float, default=None,
                   help="seconds per measurement (default 0.6, quick 0.08)")
    p.add_argument("--repeats", type=int, default=None, help="repeats (default 5, quick 3)")
    a = p.parse_args(argv)
    target = a.target if a.target is not None else (0.08 if a.quick else 0.6)
    repeats = a.repeats if a.repeats is not None else (3 if a.quick else 5)
    small_target = target / 3.0

    print("waves1d throughput benchmark" + (" (--quick)" if a.quick else ""))
    for line in machine_info():
        print(line)
    print(f"problem: {LENGTH:g} m channel, level {LEVEL:g} m, Gaussian bed bump 0.3 m, 0.1 m pulse, "
          f"open left / wall right; dt = 0.5 max_dt(t=0) fixed; {repeats} repeats of ~{target:g} s "
          f"({small_target:.2g} s for section 3)")
    print(f"import + numba cache load: {time.perf_counter() - T_START:.2f} s")
    print(load_line("at start"))

    thr = throughput([1_000, 10_000, 100_000, 1_000_000], target, repeats)
    var, var_failed = variants(100_000, target, repeats)
    fc_rows, fixed_us, per_cell_us, direct_us = fixed_cost(
        [10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000], small_target, repeats)
    rl_best, rl_d, rl_marginal = runloop_overhead(1000, 400 if a.quick else 2000,
                                                  2 if a.quick else 3)

    # ------------------------------------------------------------------ summary
    print("\n== summary (one core; best and median of the repeats) ==")
    print(f"{'cells':>9s} {'best Mcell-updates/s':>21s} {'median':>8s} {'best us/step':>13s} "
          f"{'ns/cell-update':>15s}")
    for r in thr:
        print(f"{r.cells:>9.0e} {r.best_rate / 1e6:>21.2f} {r.median_rate / 1e6:>8.2f} "
              f"{r.best_step_us:>13.2f} {r.best_ns_per_cell:>15.2f}")
    b = var[0]
    print(f"at {b.cells:.0e} cells, best us/step and cost relative to RK2 default:")
    for r in var:
        print(f"  {r.case.label:<18s} {r.best_step_us:>10.1f} us  {r.best_rate / 1e6:>6.2f} Mcell-upd/s"
              f"  {r.best_s / b.best_s:>6.3f}x")
    fr = {r.case.label: r for r in var}

    def rel(label):
        if label in fr:
            return f"{100 * (fr[label].best_s / b.best_s - 1):+.1f}%"
        return "not measured (model fails: " + var_failed.get(label, "?") + ")"

    print(f"  Manning friction term, n=0.02 : {rel('RK2 Manning .02')}")
    print(f"  Manning n=0 (term evaluated)  : {rel('RK2 Manning n=0')}")
    print(f"  friction=None vs default      : {rel('RK2 friction=None')} (same specialisation: "
          f"absent costs nothing; the spread is the noise floor)")
    if "RK3" in fr:
        print(f"  RK3 / RK2 = {fr['RK3'].best_s / b.best_s:.3f} (3 stages vs 2: 1.5 expected)")
    r1k = next(r for r in thr if r.cells == 1000)
    print(f"fixed cost per step   : {fixed_us:.2f} us (fit over 10..10000 cells); "
          f"ssp_step called directly at 10 cells {direct_us:.2f} us")
    print(f"per-cell cost per step: {1e3 * per_cell_us:.2f} ns "
          f"(= {1.0 / per_cell_us:.1f} Mcell-updates/s asymptotic, in cache)")
    print(f"time per step, 10 / 100 / 1000 cells: "
          + " / ".join(f"{r.best_step_us:.2f}" for r in fc_rows if r.cells in (10, 100, 1000))
          + f" us (section 3); 1000 cells in section 1: {r1k.best_step_us:.2f} us")
    n1, tot1, _, stp1, oth1, _ = rl_best[rl_d[1]]
    print(f"run loop, 1000 cells  : {1e6 * tot1 / n1:.2f} us/step total, {1e6 * stp1 / n1:.2f} in "
          f"model.step, marginal loop overhead {rl_marginal:.2f} us/step")
    shares = [r.cpu_share for r in thr + var + fc_rows]
    print(f"cpu/wall of the best repeats: {min(shares):.0%}..{max(shares):.0%}"
          + ("  WARNING: below 95%: the process was preempted, figures are pessimistic"
             if min(shares) < 0.95 else " (not preempted)"))
    print(f"benchmark wall time   : {time.perf_counter() - T_START:.1f} s "
          f"(process CPU {time.process_time():.1f} s)")
    print(load_line("at end"))


if __name__ == "__main__":
    sys.exit(main())
