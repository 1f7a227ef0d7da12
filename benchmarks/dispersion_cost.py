#!/usr/bin/env python
"""What the dispersive term costs: SGN / SWE per cell-step, and banded / FiPy per step.

1. SGN / SWE cost per cell-step at 1e4 and 1e5 cells (each in its own
   subprocess, best of the repeats; the timer of ``effects.py``).
2. Banded (Thomas, in the numba step) against FiPy (the same operator
   assembled with FiPy's terms) per step at 1e3 cells.

What dispersion costs when absent is measured by ``effects.py`` (against a
copy of the kernels with the dispersive code path removed).
Prints its figures; asserts nothing.

    python benchmarks/dispersion_cost.py [--repeats N]
"""
import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from effects import ROOT, time_in  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    print("1. SGN / SWE cost per cell-step")
    for n in (10_000, 100_000):
        swe = time_in(ROOT, "far", "-", n, args.repeats)
        sgn = time_in(ROOT, "far-sgn", "-", n, args.repeats)
        print(f"   {n:>7} cells: SWE {swe / n * 1e9:6.1f} ns, SGN {sgn / n * 1e9:6.1f} ns per "
              f"cell-step: ratio {sgn / swe:.2f}")

    print("2. banded vs FiPy elliptic solve, 1000 cells, per step")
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
