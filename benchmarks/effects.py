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

Far field: a 1D channel of ``--cells`` cells, SSP-RK2, each term against the
plain shallow-water scene (the breaking switch against plain SGN).

Near field (SPH): the optional arguments of the one pair loop
``sph.kernels.force_and_update`` (``alpha`` artificial viscosity, ``nu``
laminar viscosity, ``eddy`` the mixing-length viscosity, ``delta`` / ``hydro_dg`` density diffusion,
``kgc_det_min`` kernel-gradient correction) are None when absent, and numba
compiles one specialisation per None pattern. The copy strips the term's
blocks from ``sph/kernels/pairs.py`` only; the model passes the same arguments to
both. Scene: a dam break (a ``--dx`` column 0.5 m wide and 1 m high released
in a 2 m tank, dx = 1 cm: 5,000 fluid particles), 40 warm-up steps so that
the flow is moving (the artificial viscosity acts on approaching pairs only),
then ``--steps`` steps at a fixed dt from the same saved state in every
repeat. The baseline of each term is the scene with the OTHER terms on
(artificial viscosity 0.05, Fourtakas delta-SPH 0.1, kernel-gradient
correction: the pattern a scene has when it drops that one term); the two
viscosities share one argument pattern and so one absent measurement each.
One numba thread by default (``--threads``): the machine this runs on is
shared, and one thread keeps the ratios steady; the pair loop is the same
code at any thread count.

    python benchmarks/effects.py [--repeats N] [--only far|near] [--dx DX] [--steps N]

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


# term: (argument names in sph/kernels/pairs.py, keyword, expression when on)
NEAR_FILES = ["sph/kernels/pairs.py"]
NEAR_ALL = {"viscosity": "ViscosityArtificial(0.05)",
            "density_diffusion": "DensityDiffusionFourtakas(0.1)",
            "kernel_gradient_correction": "KernelGradientCorrection()"}
NEAR_TERMS = {
    "viscosity (artificial)": (["alpha"], "viscosity", "ViscosityArtificial(0.05)"),
    "viscosity (laminar)": (["nu"], "viscosity", "ViscosityLaminar(1e-6)"),
    "viscosity (mixing length)": (["eddy"], "viscosity", "ViscosityMixingLength(0.01, alpha=0.01)"),
    "viscosity (breaking switch)": (["brk"], "viscosity", "ViscosityBreaking(0.02, 0.1)"),
    "density diffusion (Fourtakas)": (["delta", "hydro_dg"], "density_diffusion",
                                      "DensityDiffusionFourtakas(0.1)"),
    "density diffusion (Molteni)": (["delta", "hydro_dg"], "density_diffusion",
                                    "DensityDiffusionMolteni(0.1)"),
    "density diffusion (Antuono)": (["delta", "hydro_dg", "renorm"], "density_diffusion",
                                    "DensityDiffusionAntuono(0.1)"),
    "kernel-gradient correction": (["kgc_det_min"], "kernel_gradient_correction",
                                   "KernelGradientCorrection()"),
}

NEAR_TIMER = textwrap.dedent('''
    import gc, json, math, sys, time
    import numpy as np
    from sph import *
    kwargs = {k: eval(v) for k, v in json.loads(sys.argv[1]).items()}
    dx, steps, repeats = float(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
    H = 1.0
    m = WCSPH2D(0.0, 2.0, dx, bed=0.0, surface=lambda x: np.where(np.asarray(x) < 0.5, H, np.nan),
                top=1.5, **kwargs)
    dt = 0.2 * m.h / (m.c0 + math.sqrt(2 * m.g * H))
    for _ in range(40):
        m.step(dt)
    state = {k: np.array(v, copy=True) for k, v in m.state_dict().items()}
    best = 1e30
    for _ in range(repeats):
        m.load_state(state)
        m.step(dt)
        gc.disable()
        t0 = time.perf_counter()
        for _ in range(steps):
            m.step(dt)
        best = min(best, (time.perf_counter() - t0) / steps)
        gc.enable()
    print(json.dumps({"seconds_per_step": best, "fluid": int(m.n_fluid0)}))
''')


def time_near(path, kwargs, dx, steps, repeats, threads):
    """Best seconds per step of the SPH dam break built with ``kwargs`` ({keyword: expression})."""
    env = dict(os.environ, PYTHONPATH=str(path), NUMBA_NUM_THREADS=str(threads))
    out = subprocess.run([sys.executable, "-c", NEAR_TIMER, json.dumps(kwargs), str(dx), str(steps),
                          str(repeats)], env=env, capture_output=True, text=True,
                         cwd=tempfile.gettempdir())
    if out.returncode:
        raise RuntimeError(out.stderr[-2000:])
    return json.loads(out.stdout.strip().splitlines()[-1])


def near_table(args):
    print(f"near field (SPH dam break, dx = {args.dx:g} m, {args.threads} numba thread(s)); "
          f"seconds per step, best of {args.repeats} x {args.steps} steps")
    print("| term | removed blocks | absent (as is) | absent (code removed) | absent ratio | "
          "present | present / absent |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    copies = {}  # one stripped copy per set of names (its numba cache is then compiled once)
    with tempfile.TemporaryDirectory() as root:
        for term, (names, key, expr) in NEAR_TERMS.items():
            base = {k: v for k, v in NEAR_ALL.items() if k != key}
            if tuple(names) not in copies:
                tmp = Path(root) / f"copy{len(copies)}"
                tmp.mkdir()
                copies[tuple(names)] = (tmp, stripped_copy(NEAR_FILES, names, tmp))
            tmp, removed = copies[tuple(names)]
            if removed == 0:
                print(f"| {term} | 0 (no `if {names[0]} is not None` block found) | | | | | |")
                continue
            as_is, cut = [], []
            for _ in range(2):
                as_is.append(time_near(ROOT, base, args.dx, args.steps, args.repeats, args.threads)
                             ["seconds_per_step"])
                cut.append(time_near(tmp, base, args.dx, args.steps, args.repeats, args.threads)
                           ["seconds_per_step"])
            present = time_near(ROOT, dict(base, **{key: expr}), args.dx, args.steps, args.repeats,
                                args.threads)["seconds_per_step"]
            a, c = min(as_is), min(cut)
            print(f"| {term} | {removed} | {a * 1e3:.3f} ms | {c * 1e3:.3f} ms | {a / c:.3f} | "
                  f"{present * 1e3:.3f} ms | {present / a:.2f} |")
            sys.stdout.flush()



def far_table(args):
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--cells", type=int, default=100_000, help="far field: cells")
    ap.add_argument("--only", choices=("far", "near"), default=None)
    ap.add_argument("--dx", type=float, default=0.01, help="near field: particle spacing (m)")
    ap.add_argument("--steps", type=int, default=100, help="near field: steps per repeat")
    ap.add_argument("--threads", type=int, default=1, help="near field: numba threads")
    args = ap.parse_args()
    if args.only in (None, "far"):
        far_table(args)
    if args.only in (None, "near"):
        if args.only is None:
            print()
        near_table(args)


if __name__ == "__main__":
    main()
