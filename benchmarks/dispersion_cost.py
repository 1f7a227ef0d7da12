#!/usr/bin/env python
"""What the dispersive term costs, and what it costs when absent.

1. Absent means absent: plain shallow-water throughput (``dispersion=None``)
   of this tree against the same model at a git revision from before the
   dispersive code path existed (default 2b1ac79), each timed in its own
   subprocess on the same problem, interleaved, best of the repeats.
2. SGN / SWE cost per cell-step at 1e4 and 1e5 cells.
3. Banded (Thomas, in the numba step) against FiPy (the same operator
   assembled with FiPy's terms) per step at 1e3 cells.

Prints its figures; asserts nothing.

    python benchmarks/dispersion_cost.py [--baseline REV] [--repeats N]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

TIMER = textwrap.dedent('''
    import gc, json, sys, time
    import numpy as np
    from waves1d import Open, ShallowWater1D, Wall
    kwargs = {}
    if sys.argv[2] == "sgn":
        from waves1d import DispersionSGN
        kwargs["dispersion"] = DispersionSGN(1.153)
    n = int(sys.argv[1])
    m = ShallowWater1D(0.0, 1000.0, n, bed=lambda x: 0.3 * np.exp(-((x - 600) / 50) ** 2),
                       left=Open(), right=Wall(), limiter="vanleer", **kwargs)
    h0 = np.maximum(1.0 - m.bed, 0.0) + 0.05 * np.exp(-((m.x - 300) / 30) ** 2)
    m.set_state(h0)
    dt = 0.5 * m.max_dt()
    m.step(dt)
    steps = max(20, int(2e7 / n))
    best = 1e30
    for _ in range(int(sys.argv[3])):
        m.set_state(h0)
        gc.disable()
        t0 = time.perf_counter()
        for _ in range(steps):
            m.step(dt)
        best = min(best, (time.perf_counter() - t0) / steps)
        gc.enable()
    print(json.dumps({"seconds_per_step": best, "cells": n}))
''')


def time_in(path, cells, model, repeats):
    env = dict(os.environ, PYTHONPATH=str(path))
    out = subprocess.run([sys.executable, "-c", TIMER, str(cells), model, str(repeats)],
                         env=env, capture_output=True, text=True, check=True, cwd=tempfile.gettempdir())
    return json.loads(out.stdout.strip().splitlines()[-1])["seconds_per_step"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", default="2b1ac79", help="revision without the dispersive code path")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    print("1. absent means absent: SWE step at 1e5 cells, this tree vs", args.baseline)
    with tempfile.TemporaryDirectory() as tmp:
        wt = Path(tmp) / "baseline"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(wt), args.baseline],
                       check=True, capture_output=True)
        try:
            now, base = [], []
            for _ in range(3):  # interleaved: machine drift hits both alike
                base.append(time_in(wt, 100_000, "swe", args.repeats))
                now.append(time_in(ROOT, 100_000, "swe", args.repeats))
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)],
                           check=False, capture_output=True)
    b, t = min(base), min(now)
    print(f"   baseline {1e5 / b / 1e6:6.2f} Mcell-updates/s, this tree {1e5 / t / 1e6:6.2f}: "
          f"ratio (this / baseline time) {t / b:.3f}")

    print("2. SGN / SWE cost per cell-step")
    for n in (10_000, 100_000):
        swe = time_in(ROOT, n, "swe", args.repeats)
        sgn = time_in(ROOT, n, "sgn", args.repeats)
        print(f"   {n:>7} cells: SWE {swe / n * 1e9:6.1f} ns, SGN {sgn / n * 1e9:6.1f} ns per cell-step: "
              f"ratio {sgn / swe:.2f}")

    print("3. banded vs FiPy elliptic solve, 1000 cells, per step")
    import numpy as np
    from waves1d import DispersionSGN, Open, ShallowWater1D
    res = {}
    for solver, steps in (("banded", 2000), ("fipy", 20)):
        m = ShallowWater1D(0.0, 1000.0, 1000, bed=-1.0, left=Open(), right=Open(),
                           dispersion=DispersionSGN(1.153, solver=solver))
        m.set_state(1.0 + 0.05 * np.exp(-((m.x - 300) / 30) ** 2))
        dt = 0.5 * m.max_dt()
        m.step(dt)
        t0 = time.perf_counter()
        for _ in range(steps):
            m.step(dt)
        res[solver] = (time.perf_counter() - t0) / steps
    print(f"   banded {res['banded'] * 1e6:8.1f} us/step, FiPy {res['fipy'] * 1e6:10.1f} us/step: "
          f"FiPy / banded = {res['fipy'] / res['banded']:.0f}")


if __name__ == "__main__":
    main()
