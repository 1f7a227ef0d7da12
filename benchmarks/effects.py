#!/usr/bin/env python
"""What each optional physics term costs: when absent, and when present.

"Absent costs nothing" is measured, not assumed: for every optional term the
scene without the term runs (1) on the project as it is and (2) on a copy of
the project whose kernels have the term's code path removed from the source
(every ``if NAME is not None:`` block on the term's argument names replaced by
its ``else`` branch, by an AST rewrite). The ratio (1)/(2) is the absent cost
(target <= 1.05). The present cost is the time with the term on over the time
with it off, on the project as it is. Each timing runs in its own subprocess
(fresh numba cache for the copies: compilation is excluded from the timing),
best of the repeats, interleaved.

    python benchmarks/effects.py [--repeats N] [--only far|near]

Prints its figures; asserts nothing.
"""
import argparse
import ast
import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("waves1d", "sph", "coupling", "cases")

# term: (files whose `if NAME is not None` blocks carry it, argument names, model, kwargs on)
FAR_TERMS = {
    "friction (Manning)": (["waves1d/kernels.py"], ["manning_n"], "far",
                           {"friction": "FrictionManning(0.02)"}),
    "dispersion (SGN)": (["waves1d/kernels.py"], ["alpha", "source"], "far",
                         {"dispersion": "DispersionSGN(1.153)"}),
    "breaking switch": (["waves1d/dispersion.py"], ["breaking"], "far-sgn",
                        {"breaking": "BreakingEtaOverH(0.8, 0.577, 0.0)"}),
}

TIMER = textwrap.dedent('''
    import gc, json, sys, time
    import numpy as np
    from waves1d import *
    kind, on, n, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    kwargs = {}
    if kind == "far-sgn":
        kwargs["dispersion"] = DispersionSGN(1.153)
    if on != "-":
        key, expr = on.split("=", 1)
        kwargs[key] = eval(expr)
    m = ShallowWater1D(0.0, 1000.0, n, bed=lambda x: 0.3 * np.exp(-((x - 600) / 50) ** 2),
                       left=Open(), right=Wall(), limiter="vanleer", **kwargs)
    h0 = np.maximum(1.0 - m.bed, 0.0) + 0.05 * np.exp(-((m.x - 300) / 30) ** 2)
    m.set_state(h0, 0.2)
    dt = 0.5 * m.max_dt()
    m.step(dt)
    steps = max(20, int(1e7 / n))
    best = 1e30
    for _ in range(repeats):
        m.set_state(h0, 0.2)
        gc.disable()
        t0 = time.perf_counter()
        for _ in range(steps):
            m.step(dt)
        best = min(best, (time.perf_counter() - t0) / steps)
        gc.enable()
    print(json.dumps({"seconds_per_step": best}))
''')


class StripTerm(ast.NodeTransformer):
    """Replace every ``if NAME is not None: A else: B`` on the given names by B."""

    def __init__(self, names):
        self.names = set(names)
        self.removed = 0

    def visit_If(self, node):
        self.generic_visit(node)
        t = node.test
        if (isinstance(t, ast.Compare) and isinstance(t.left, ast.Name)
                and t.left.id in self.names and len(t.ops) == 1
                and isinstance(t.ops[0], ast.IsNot)
                and isinstance(t.comparators[0], ast.Constant) and t.comparators[0].value is None):
            self.removed += 1
            return node.orelse or [ast.Pass()]
        return node


def stripped_copy(files, names, dest):
    """A copy of the project's packages with the term's code path removed from ``files``."""
    for pkg in PACKAGES:
        shutil.copytree(ROOT / pkg, dest / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    removed = 0
    for f in files:
        tree = ast.parse((ROOT / f).read_text())
        tr = StripTerm(names)
        tree = ast.fix_missing_locations(tr.visit(tree))
        (dest / f).write_text(ast.unparse(tree))
        removed += tr.removed
    return removed


def time_in(path, kind, on, n, repeats):
    env = dict(os.environ, PYTHONPATH=str(path))
    out = subprocess.run([sys.executable, "-c", TIMER, kind, on, str(n), str(repeats)], env=env,
                         capture_output=True, text=True, cwd=tempfile.gettempdir())
    if out.returncode:
        raise RuntimeError(out.stderr[-2000:])
    return json.loads(out.stdout.strip().splitlines()[-1])["seconds_per_step"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--cells", type=int, default=100_000)
    args = ap.parse_args()
    n = args.cells
    print(f"far field, {n} cells, SSP-RK2; seconds per step, best of {args.repeats}")
    print(f"| term | removed blocks | absent (as is) | absent (code removed) | absent ratio | "
          f"present | present / absent |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for term, (files, names, kind, on) in FAR_TERMS.items():
        with tempfile.TemporaryDirectory() as tmp:
            removed = stripped_copy(files, names, Path(tmp))
            as_is, cut = [], []
            for _ in range(2):
                as_is.append(time_in(ROOT, kind, "-", n, args.repeats))
                cut.append(time_in(tmp, kind, "-", n, args.repeats))
            key, expr = next(iter(on.items()))
            present = time_in(ROOT, kind, f"{key}={expr}", n, args.repeats)
        a, c = min(as_is), min(cut)
        print(f"| {term} | {removed} | {a * 1e3:.3f} ms | {c * 1e3:.3f} ms | {a / c:.3f} | "
              f"{present * 1e3:.3f} ms | {present / a:.2f} |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
