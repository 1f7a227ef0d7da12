"""Accuracy-cost studies: run one scene over a set of variants, tabulate error against wall time.

    wavecouple study SCENE --vary KEY=V1,V2,... [--vary ...] [--set KEY=VALUE ...]
                     [--reference analytic|data|finest] [--metric NAME] [--out DIR]
                     [--workers N] [--scheduler ADDRESS]
    wavecouple study NAME [--vary ...]          # a study shipped in cases/studies/NAME.toml
    wavecouple study FILE.toml                  # a study file (it has a `scene` key)
    wavecouple study --list

The variants
------------
``--vary KEY=V1,V2,...`` gives one scene key (dotted, as for ``--set``) and the
values it takes; several ``--vary`` options give the cartesian product of their
lists, the first one varying slowest. Each value is a TOML value, read as
``--set`` reads one: ``400``, ``0.05``, ``"hll"`` or the bare word ``hll``,
``true``, ``[0.0, 10.0]``, ``{model = "sgn", alpha = 1.0}``. The values are
separated by the commas that lie outside braces, brackets and quotes, so an
inline table or an array is one value. The bare word ``unset`` removes the key
(write ``"unset"``, quoted, for the string itself). Shallow water against SGN::

    --vary 'farfield.dispersion=unset,{model = "sgn", alpha = 1.0}'

Setting ``farfield.cells`` or ``farfield.dx`` replaces the other (as ``--set``
does). ``--set KEY=VALUE`` and ``--unset KEY`` apply to every variant (before
the varied keys), e.g. a shorter ``duration``.

A study file (``cases/studies/*.toml``) holds the same::

    description = "..."
    scene = "dam_break_ritter"          # a shipped scene's name or a path (relative to the file)
    reference = "analytic"              # optional: analytic, data or finest
    metric = "L1_h"                     # optional
    set = {duration = 1.2}              # optional, applied to every variant
    unset = []                          # optional keys removed from every variant
    [vary]                              # key -> list of values; "unset" removes the key
    "farfield.cells" = [80, 160, 320, 640]
    "farfield.flux" = ["hll", "rusanov"]

In a study file the string ``"unset"`` in a ``vary`` list removes the key, and
a table under ``set`` is merged key by key into the scene's. ``--vary`` on the
command line replaces a study's list for that key (or adds a key); ``--set``,
``--reference`` and ``--metric`` override the study's.

Every variant is validated before anything runs: an invalid ``--vary`` (its
syntax, or a value the scene rejects) ends with exit status 2 and a message
naming the key. Exit status 1: a variant failed or the study was interrupted
(Ctrl-C: the table then holds the variants finished so far); 0: all completed.

Where they run
--------------
Each variant runs ``run_scene`` into its own run folder ``DIR/runs/<tag>/``
(``farfield.nc``, ``gauges.nc``, ``summary.json`` as ``wavecouple run`` writes
them), in a local process pool (``--workers N``, default ``os.cpu_count()``) or,
with ``--scheduler ADDRESS``, as tasks on a dask.distributed cluster (the
optional extra ``wavecouple[cluster]``; the workers need wavecouple installed
and write the run folders on their own file system, so give a shared DIR; the
table and the plot are written here). Before a variant is timed, its model is
built and stepped twice on a throwaway copy in the same process, so numba's
compilation (or cache loading) is not counted.

The error
---------
``--reference analytic`` or ``data``: the scene's ``[reference]`` figure of
each run (``summary['error']``); the primary figure depends on the reference
kind (``PRIMARY``): ``L1_h`` for ``bump``, ``ritter``, ``stoker`` (``max_h``
with ``norm = "max"``), ``max_error_over_a`` for ``solitary``,
``|phase_speed_error|`` for ``airy``, ``|runup_relative_error|`` for
``runup_synolakis``, ``max_abs_eta_minus_level`` for ``lake_at_rest``, the mean
over the gauges of ``rms_over_H`` for ``beji_battjes_1993`` and
``|relative_error|`` for ``synolakis_1987_runup``. ``--metric NAME`` picks any
numeric key of ``summary['error']`` instead (a dotted path reaches into tables,
e.g. ``gauges.WG5.rms_over_H``); the table holds its absolute value.

``--reference finest``: each run's final far-field surface eta(x) (the last
record of its ``farfield.nc``) is interpolated linearly onto the grid of the
finest variant and compared with it: L1 = sum |eta - eta_finest| dx / length,
in m. The finest variant is the one with the most cells (the last of those, if
several have as many), or the last variant when all have the same number of
cells; its own error is 0 and it is marked ``reference``.

Default: the scene's ``[reference]`` when it has one, else ``finest``.

The cost of a variant on the frontier's axis is its compute time: the wall
time of its time steps (every model and the coupling's exchange:
``wall_seconds.total - build - output`` of its summary), which does not
depend on how often it writes. The output time, the build time and the wall
time (total minus build) are reported beside it.

What it writes
--------------
``DIR/study.csv`` and ``DIR/study.nc`` (one row per variant: the tag, the
varied values as strings, status, error, compute, output, wall, build and
total seconds, the seconds in the models' own steps, steps, cells, whether
the variant is on the Pareto frontier or is the reference, its run folder),
and ``DIR/frontier.png``: error against compute time on log-log axes, each point
labelled, the Pareto frontier (no other variant is both faster and more
accurate) drawn through. The table is also printed as markdown.
"""
import csv
import itertools
import math
import os
import re
import sys
import time as wallclock
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .scene import UNSET, SceneError, apply_overrides, load_scene, parse_override, resolve, validate

STUDIES_DIR = Path(__file__).resolve().parent / "studies"
REFERENCES = ("analytic", "data", "finest")

# the primary error figure per reference kind (a key of summary["error"]; see primary_error)
PRIMARY = {
    "bump": "{norm}_h",
    "ritter": "{norm}_h",
    "stoker": "{norm}_h",
    "solitary": "max_error_over_a",
    "airy": "phase_speed_error",
    "runup_synolakis": "runup_relative_error",
    "lake_at_rest": "max_abs_eta_minus_level",
    "beji_battjes_1993": "mean_rms_over_H",
    "synolakis_1987_runup": "relative_error",
    "koshizuka_oka_1996": "front_max_relative_error",
}


SIGNED = ("phase_speed_error", "runup_relative_error", "relative_error")  # tabulated as |x|


class StudyError(SceneError):
    """Invalid study input (a SceneError, so the CLI exits with status 2)."""


# ---------------------------------------------------------------------------
# --vary syntax
# ---------------------------------------------------------------------------

def split_values(text, option="--vary"):
    """Split at the commas outside {}, [] and quotes."""
    parts, depth, quote, start, i = [], [], None, 0, 0
    close = {"{": "}", "[": "]"}
    while i < len(text):
        c = text[i]
        if quote:
            if c == "\\" and quote == '"':
                i += 2
                continue
            if c == quote:
                quote = None
        elif c in "\"'":
            quote = c
        elif c in close:
            depth.append(close[c])
        elif c in "}]":
            if not depth or depth[-1] != c:
                raise StudyError(f"{option} {text!r}: unbalanced {c!r} at character {i + 1}")
            depth.pop()
        elif c == "," and not depth:
            parts.append(text[start:i])
            start = i + 1
        i += 1
    if quote:
        raise StudyError(f"{option} {text!r}: unclosed quote {quote}")
    if depth:
        raise StudyError(f"{option} {text!r}: unclosed {'{' if depth[-1] == '}' else '['}")
    parts.append(text[start:])
    return parts


def parse_value(text, option="--vary"):
    """One TOML value; the bare word ``unset`` is ``UNSET``; other bare words are strings."""
    s = text.strip()
    if not s:
        raise StudyError(f"{option}: an empty value; write values as V1,V2,... "
                         f"(e.g. farfield.cells=100,200)")
    if s == "unset":
        return UNSET
    try:
        return tomllib.loads(f"v = {s}")["v"]
    except tomllib.TOMLDecodeError as e:
        if s[0] in "{[\"'" or s[-1] in "}]\"'":
            why = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(e))
            raise StudyError(f"{option}: {s!r} is not a TOML value ({why}); strings inside "
                             f"tables and arrays need quotes, e.g. {{model = \"sgn\"}}") from None
        if not re.fullmatch(r"[A-Za-z0-9_.+\-]+", s):
            raise StudyError(f"{option}: {s!r} is not a TOML value; quote a string "
                             f"(\"...\") or write a number, true/false, [...] or {{...}}") from None
        return s  # a bare word is a string, as for --set


def parse_vary(text):
    """``KEY=V1,V2,...`` -> (key, [values])."""
    if "=" not in text:
        raise StudyError(f"--vary {text!r}: expected KEY=V1,V2,..., "
                         f"e.g. --vary farfield.cells=100,200,400")
    key, values = text.split("=", 1)
    key = key.strip()
    if not key or any(not p or not re.fullmatch(r"[A-Za-z0-9_\-]+", p) for p in key.split(".")):
        raise StudyError(f"--vary {text!r}: KEY must be a dotted scene key such as farfield.cells")
    vals = [parse_value(v, f"--vary {key}") for v in split_values(values, f"--vary {key}")]
    _check_distinct(key, vals, "--vary")
    return key, vals


def _check_distinct(key, vals, option):
    seen = ["unset" if v is UNSET else _toml(v) for v in vals]
    dup = sorted({s for s in seen if seen.count(s) > 1})
    if dup:
        raise StudyError(f"{option} {key}: the value {dup[0]} is given more than once")


def format_value(v):
    """A value as TOML-ish text (``unset`` for UNSET, strings unquoted at the top level)."""
    if v is UNSET:
        return "unset"
    if isinstance(v, str):
        return _toml(v) if v == "unset" else v
    return _toml(v)


def _toml(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return str(v)


def _slug(text):
    return re.sub(r"[^A-Za-z0-9.+\-]+", "-", text).strip("-") or "x"


# ---------------------------------------------------------------------------
# a study
# ---------------------------------------------------------------------------

@dataclass
class Study:
    scene: str
    vary: list                      # [(key, [values])]
    fixed: list = field(default_factory=list)   # [(key, value or UNSET)] for every variant
    reference: str = None
    metric: str = None
    name: str = None
    description: str = ""
    source: str = None

    def variants(self):
        """[(tag, label, {key: value}, overrides)] in product order (first key slowest)."""
        keys = [k for k, _ in self.vary]
        lasts = [k.split(".")[-1] for k in keys]
        short = [k.split(".")[-1] if lasts.count(k.split(".")[-1]) == 1 else k for k in keys]
        out = []
        combos = list(itertools.product(*[vals for _, vals in self.vary]))
        width = max(2, len(str(len(combos) - 1)))
        for i, combo in enumerate(combos):
            values = dict(zip(keys, combo))
            label = " ".join(f"{s}={format_value(v)}" for s, v in zip(short, combo))
            tag = f"{i:0{width}d}_" + "_".join(f"{_slug(s)}-{_slug(format_value(v))}"
                                              for s, v in zip(short, combo))
            out.append((tag[:120], label, values, list(self.fixed) + list(zip(keys, combo))))
        return out


def _flatten(d, prefix="", leaf=lambda v: not isinstance(v, dict)):
    out = []
    for k, v in d.items():
        key = f"{prefix}{k}"
        if leaf(v):
            out.append((key, v))
        else:
            out.extend(_flatten(v, key + ".", leaf))
    return out


STUDY_KEYS = {"scene", "description", "vary", "set", "unset", "reference", "metric", "name"}


def is_study_file(path):
    try:
        raw = tomllib.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False
    return isinstance(raw.get("scene"), str) and "vary" in raw


def shipped_studies():
    return sorted(p.stem for p in STUDIES_DIR.glob("*.toml"))


def resolve_study(name):
    """Path of a study (shipped name or study file), or None when ``name`` is a scene."""
    p = Path(name)
    if p.is_file():
        return p if is_study_file(p) else None
    shipped = STUDIES_DIR / f"{p.stem}.toml"
    if p.parent == Path(".") and p.suffix in ("", ".toml") and shipped.exists():
        return shipped
    return None


def load_study(path):
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise StudyError(f"{path}: not valid TOML: {e}") from None
    unknown = sorted(set(raw) - STUDY_KEYS)
    if unknown:
        raise StudyError(f"{path}: {unknown[0]}: unknown key; allowed in a study: "
                         f"{', '.join(sorted(STUDY_KEYS))}")
    scene = raw.get("scene")
    if not isinstance(scene, str) or not scene:
        raise StudyError(f"{path}: scene: required, a shipped scene's name or a scene file")
    sp = Path(scene)
    if sp.suffix == ".toml" and not sp.is_absolute() and (path.parent / sp).exists():
        scene = str(path.parent / sp)
    vary_raw = raw.get("vary")
    if not isinstance(vary_raw, dict) or not vary_raw:
        raise StudyError(f"{path}: vary: required, a table of KEY = [V1, V2, ...]")
    vary = []
    for key, vals in _flatten(vary_raw, leaf=lambda v: not isinstance(v, dict)):
        if not isinstance(vals, list) or not vals:
            raise StudyError(f"{path}: vary.{key} = {vals!r}: must be a non-empty list of values")
        vals = [UNSET if v == "unset" else v for v in vals]
        _check_distinct(key, vals, f"{path}: vary")
        vary.append((key, vals))
    fixed = []
    s = raw.get("set", {})
    if not isinstance(s, dict):
        raise StudyError(f"{path}: set: must be a table of KEY = VALUE")
    fixed += _flatten(s)
    u = raw.get("unset", [])
    if not isinstance(u, list) or not all(isinstance(k, str) for k in u):
        raise StudyError(f"{path}: unset: must be a list of dotted keys")
    fixed += [(k, UNSET) for k in u]
    ref = raw.get("reference")
    if ref is not None and ref not in REFERENCES:
        raise StudyError(f"{path}: reference = {ref!r}: allowed {', '.join(REFERENCES)}")
    metric = raw.get("metric")
    if metric is not None and not isinstance(metric, str):
        raise StudyError(f"{path}: metric = {metric!r}: must be a key of the run's error")
    return Study(scene=scene, vary=vary, fixed=fixed, reference=ref, metric=metric,
                 name=raw.get("name", path.stem), description=raw.get("description", ""),
                 source=str(path))


# ---------------------------------------------------------------------------
# running one variant (in a worker process)
# ---------------------------------------------------------------------------

def _warm_up(scene):
    """Compile (or load from numba's cache) what this variant runs, on a throwaway model,
    and write a throwaway netCDF file, so the timed run pays for neither."""
    import tempfile
    from .build import build
    from .writers import SeriesWriter
    try:
        model = build(scene)
        with tempfile.TemporaryDirectory(prefix="wavecouple-warmup-") as tmp:
            w = SeriesWriter(Path(tmp) / "warmup.nc", model.to_dataset(), title="warm-up")
            w.append(model.to_dataset())
            for _ in range(2):
                dt = model.max_dt()
                if not (dt > 0 and math.isfinite(dt)):
                    break
                model.step(min(dt, 0.25 * scene.duration))
                if hasattr(model, "check"):
                    model.check()
                if scene.output.gauges and hasattr(model, "eta_at"):
                    model.eta_at(np.asarray(scene.output.gauges, float),
                                 np.empty(len(scene.output.gauges)))
            w.append(model.to_dataset())
            w.close()
    except Exception:  # the timed run reports whatever goes wrong
        pass


def final_surface(run_dir):
    """(x, eta, time) of the last record of a run folder's farfield.nc, or None."""
    path = Path(run_dir) / "farfield.nc"
    if not path.exists():
        return None
    import netCDF4
    with netCDF4.Dataset(path) as nc:
        n = nc.dimensions["time"].size
        if n == 0:
            return None
        return (np.asarray(nc["x"][:], float), np.asarray(nc["eta"][n - 1, :], float),
                float(nc["time"][n - 1]))


def run_variant(raw, name, source, run_dir):
    """Validate and run one variant into ``run_dir``; return (summary, final surface or None).

    Runs wherever it is called: a process-pool worker or a dask worker.
    """
    from .runloop import run_scene
    t0 = wallclock.perf_counter()
    try:
        scene = validate(raw, name=name, source=source)
        _warm_up(scene)
        summary = run_scene(scene, run_dir, progress=False)
    except Exception as e:  # a build failure: a row with status "failed"
        summary = {"name": name, "status": "failed", "reason": f"{type(e).__name__}: {e}",
                   "wall_seconds": {"total": wallclock.perf_counter() - t0, "build": 0.0},
                   "steps": {}, "models": {}}
    try:
        final = final_surface(run_dir)
    except Exception:
        final = None
    return summary, final


# ---------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------

def _dig(d, path):
    for part in path.split("."):
        if not isinstance(d, dict) or part not in d:
            return None
        d = d[part]
    return d


def numeric_keys(err, prefix=""):
    out = []
    for k, v in err.items():
        if isinstance(v, dict):
            out += numeric_keys(v, f"{prefix}{k}.")
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out.append(f"{prefix}{k}")
    return out


def primary_error(err, metric=None):
    """(name, |value|) of the figure a study tabulates from ``summary['error']``."""
    if not err or "unavailable" in err:
        return metric or "error", math.nan
    name = metric
    if metric is None:
        metric = PRIMARY.get(err.get("reference"), "").format(norm=err.get("norm", "L1"))
        name = f"|{metric}|" if metric in SIGNED else metric
    if metric == "mean_rms_over_H" and isinstance(err.get("gauges"), dict):
        vals = [g["rms_over_H"] for g in err["gauges"].values()]
        return name, float(np.mean(vals)) if vals else math.nan
    v = _dig(err, metric)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return name, math.nan
    return name, abs(float(v))


def finest_index(cells):
    known = [c for c in cells if c is not None]
    if not known or len(set(known)) == 1:
        return len(cells) - 1
    top = max(known)
    return max(i for i, c in enumerate(cells) if c == top)


def l1_against(final, ref):
    """L1 of eta(x) interpolated onto the reference grid, against the reference's eta."""
    x, eta, _ = final
    xf, ef, _ = ref
    e = np.interp(xf, x, eta) - ef
    if xf.size > 1:
        w = np.gradient(xf)
        return float(np.sum(np.abs(e) * w) / np.sum(w))
    return float(np.abs(e[0]))


# ---------------------------------------------------------------------------
# the study
# ---------------------------------------------------------------------------

def _cells(summary):
    n = [m.get("cells", m.get("particles")) for m in summary.get("models", {}).values()]
    n = [c for c in n if isinstance(c, int)]
    return sum(n) if n else None


def _step_seconds(summary):
    ws = summary.get("wall_seconds", {})
    n = [ws[m] for m in summary.get("models", {}) if isinstance(ws.get(m), (int, float))]
    return float(sum(n)) if n else math.nan


def _compute_output(summary):
    """(compute, output) seconds of a run: its time steps and coupling, and its writing (NaN: unknown)."""
    ws = summary.get("wall_seconds", {})
    try:
        out = float(ws["output"])
        return float(ws["total"]) - float(ws["build"]) - out, out
    except (KeyError, TypeError, ValueError):
        return math.nan, math.nan


def cost(row):
    """The frontier's cost of a study row: its compute time, or its wall time where that is unknown."""
    c = row.get("compute_seconds", math.nan)
    return c if isinstance(c, (int, float)) and math.isfinite(c) else row["wall_seconds"]


def _steps(summary):
    n = [v for k, v in summary.get("steps", {}).items()
         if isinstance(v, int) and not isinstance(v, bool) and not k.endswith("_retries")]
    return sum(n) if n else None


def pareto(walls, errors):
    """Indices on the Pareto frontier (no other point both faster and more accurate)."""
    ok = [i for i in range(len(walls))
          if math.isfinite(walls[i]) and math.isfinite(errors[i]) and errors[i] > 0]
    ok.sort(key=lambda i: (walls[i], errors[i]))
    front, best = [], math.inf
    for i in ok:
        if errors[i] < best:
            front.append(i)
            best = errors[i]
    return front


def prepare(study, reference=None, metric=None):
    """Validate every variant here, before anything runs.

    Returns (base scene, reference, [(tag, label, values, raw scene dict)], scene path).
    """
    base = load_scene(study.scene, study.fixed)
    reference = reference or study.reference
    metric = metric or study.metric
    if reference is None:
        reference = "finest" if base.reference is None else \
            ("analytic" if "analytic" in base.reference else "data")
    if reference not in REFERENCES:
        raise StudyError(f"--reference {reference!r}: allowed {', '.join(REFERENCES)}")
    if reference in ("analytic", "data"):
        if base.reference is None:
            raise StudyError(f"--reference {reference}: scene {base.name!r} has no [reference] "
                             f"table; use --reference finest")
        if reference not in base.reference:
            have = "analytic" if "analytic" in base.reference else "data"
            raise StudyError(f"--reference {reference}: scene {base.name!r} has a {have} reference "
                             f"({base.reference[have]!r}); use --reference {have} or finest")
    if metric is not None and reference == "finest":
        raise StudyError(f"--metric {metric}: applies to the scene's [reference] figures; "
                         f"--reference finest always uses the L1 of eta against the finest variant")
    path = resolve(study.scene)
    raws = {}
    variants = []
    for tag, label, values, overrides in study.variants():
        # the key "scene" swaps the scene itself (e.g. coupled against full SPH)
        name = values.get("scene", study.scene)
        if not isinstance(name, str):
            raise StudyError(f"variant {label}: scene = {name!r}: must be a scene name or path")
        overrides = [(k, v) for k, v in overrides if k != "scene"]
        try:
            vpath = resolve(name)
        except SceneError as e:
            raise StudyError(f"variant {label}: scene: {e}") from None
        if vpath not in raws:
            raws[vpath] = tomllib.loads(vpath.read_text())
        try:
            raw = apply_overrides(raws[vpath], overrides)
            validate(raw, name=vpath.stem, source=str(vpath))
        except SceneError as e:
            raise StudyError(f"variant {label}: {e}") from None
        variants.append((tag, label, values, raw, vpath))
    return base, reference, variants, path


def dask_client(scheduler):
    """A dask.distributed Client for an address (or a cluster object); clear errors."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise StudyError("--scheduler: needs dask.distributed, which is not installed; "
                         "pip install 'wavecouple[cluster]' (or 'dask[distributed]')") from None
    try:
        return Client(scheduler, timeout="15s") if isinstance(scheduler, str) else Client(scheduler)
    except (OSError, TimeoutError) as e:
        raise StudyError(f"--scheduler {scheduler}: cannot reach the dask scheduler "
                         f"({e})") from None


def _run_all(tasks, workers, client):
    """Run (raw, name, source, run_dir) tasks; yield (index, (summary, final)) as they finish."""
    if client is not None:
        from dask.distributed import as_completed
        try:
            futs = {client.submit(run_variant, *t, pure=False): i for i, t in enumerate(tasks)}
            for fut in as_completed(futs):
                i = futs[fut]
                try:
                    yield i, fut.result()
                except Exception as e:
                    yield i, ({"status": "failed", "reason": f"{type(e).__name__}: {e}",
                               "wall_seconds": {}, "steps": {}, "models": {}}, None)
        finally:
            client.close()
        return
    from concurrent.futures import ProcessPoolExecutor, as_completed as done
    import multiprocessing
    # workers fork from a fresh server process, not from this one: a process that has run the
    # SPH kernels holds numba's OpenMP threads, and OpenMP aborts a child forked from it
    # ("fork() called from a process already using GNU OpenMP"); the server imports the run
    # loop, netCDF4 and xarray once, and every worker inherits them
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["netCDF4", "xarray", "cases.runloop"])
    workers = max(1, min(workers or os.cpu_count() or 1, len(tasks)))
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    try:
        futs = {pool.submit(run_variant, *t): i for i, t in enumerate(tasks)}
        for fut in done(futs):
            i = futs[fut]
            try:
                yield i, fut.result()
            except Exception as e:  # a worker that died
                yield i, ({"status": "failed", "reason": f"{type(e).__name__}: {e}",
                           "wall_seconds": {}, "steps": {}, "models": {}}, None)
    finally:  # on an interrupt: drop the variants not started, wait for the running ones
        pool.shutdown(wait=True, cancel_futures=True)


def run_study(study, out_dir, reference=None, metric=None, workers=None, scheduler=None,
              log=None, plot=True):
    """Run every variant of ``study``; write the table and the plot into ``out_dir``.

    Returns a dict: study, scene, reference, reference_kind, metric, keys, rows, out.
    """
    log = sys.stderr if log is None else log
    base, reference, variants, path = prepare(study, reference, metric)
    metric = metric or study.metric
    out = Path(out_dir).resolve()
    client = dask_client(scheduler) if scheduler is not None else None
    (out / "runs").mkdir(parents=True, exist_ok=True)
    tasks = [(raw, vpath.stem, str(vpath), str(out / "runs" / tag))
             for tag, _, _, raw, vpath in variants]
    where = f"dask scheduler {scheduler}" if scheduler is not None else \
        f"{max(1, min(workers or os.cpu_count() or 1, len(tasks)))} local processes"
    print(f"study {study.name}: {len(tasks)} variants of {base.name} on {where}", file=log,
          flush=True)
    results = [None] * len(tasks)
    try:
        for k, (i, res) in enumerate(_run_all(tasks, workers, client), 1):
            results[i] = res
            print(f"  [{k}/{len(tasks)}] {variants[i][0]}: {res[0].get('status')}", file=log,
                  flush=True)
    except KeyboardInterrupt:
        print(f"study {study.name}: interrupted; the table holds the variants finished so far",
              file=log, flush=True)
    results = [r if r is not None else
               ({"status": "interrupted",
                 "reason": "the study was interrupted before this variant finished",
                 "wall_seconds": {}, "steps": {}, "models": {}}, None) for r in results]

    rows = []
    for (tag, label, values, _, _), (summary, final) in zip(variants, results):
        ws = summary.get("wall_seconds", {})
        total = ws.get("total", math.nan)
        build = ws.get("build", math.nan)
        compute, output = _compute_output(summary)
        rows.append({
            "variant": tag, "label": label,
            "values": {k: format_value(v) for k, v in values.items()},
            "status": summary.get("status", "failed"), "reason": summary.get("reason"),
            "error": math.nan, "compute_seconds": compute, "output_seconds": output,
            "wall_seconds": total - build, "build_seconds": build,
            "total_seconds": total, "step_seconds": _step_seconds(summary),
            "steps": _steps(summary), "cells": _cells(summary),
            "run_dir": str(out / "runs" / tag), "reference": False, "frontier": False,
            "_final": final, "_error": summary.get("error"),
        })

    problem = None
    if reference == "finest":
        metric_name = "L1_eta_vs_finest"
        f = finest_index([r["cells"] for r in rows])
        ref_final = rows[f]["_final"]
        if rows[f]["status"] != "completed":
            print(f"study {study.name}: the finest variant {rows[f]['variant']} did not complete; "
                  f"no errors", file=log)
        elif ref_final is None:
            print(f"study {study.name}: the scene has no far field whose final surface the "
                  f"variants could be compared on; no errors", file=log)
        else:
            rows[f]["reference"] = True
            for r in rows:
                if r["status"] == "completed" and r["_final"] is not None:
                    r["error"] = l1_against(r["_final"], ref_final)
    else:
        names = set()
        for r in rows:
            if r["status"] == "completed":
                name, v = primary_error(r["_error"], metric)
                names.add(name)
                r["error"] = v
        metric_name = metric or (names.pop() if len(names) == 1 else "error")
        done = [r for r in rows if r["status"] == "completed"]
        if metric is not None and done and not any(math.isfinite(r["error"]) for r in done):
            have = sorted({k for r in done if r["_error"] for k in numeric_keys(r["_error"])})
            problem = (f"--metric {metric}: not a numeric key of the runs' error; "
                       f"available: {', '.join(have) or 'none'}")

    front = pareto([cost(r) for r in rows], [r["error"] for r in rows])
    for i in front:
        rows[i]["frontier"] = True
    result = {"study": study.name, "scene": base.name, "reference": reference,
              "reference_kind": (None if reference == "finest" else
                                 base.reference.get("analytic") or base.reference.get("data")),
              "metric": metric_name, "keys": [k for k, _ in study.vary], "rows": rows,
              "out": str(out), "description": study.description}
    write_csv(result, out / "study.csv")
    write_netcdf(result, out / "study.nc")
    if plot:
        plot_frontier(result, out / "frontier.png")
    if problem:  # after writing: the runs are kept, the table says which figures exist
        raise StudyError(problem)
    return result


# ---------------------------------------------------------------------------
# outputs
# ---------------------------------------------------------------------------

COLUMNS = ("status", "error", "compute_seconds", "output_seconds", "wall_seconds", "build_seconds",
           "total_seconds", "step_seconds",
           "steps", "cells", "frontier", "reference", "run_dir")


def write_csv(result, path):
    keys = result["keys"]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant"] + keys + ["metric"] + list(COLUMNS))
        for r in result["rows"]:
            w.writerow([r["variant"]] + [r["values"][k] for k in keys] + [result["metric"]]
                       + ["" if r[c] is None else r[c] for c in COLUMNS])


def write_netcdf(result, path):
    import xarray as xr
    rows = result["rows"]
    n = len(rows)
    data = {}
    for j, k in enumerate(result["keys"]):
        data[k] = ("variant", np.array([r["values"][k] for r in rows], dtype=object),
                   {"long_name": f"value of the scene key {k} (TOML text; 'unset' = removed)"})
    data["status"] = ("variant", np.array([r["status"] for r in rows], dtype=object),
                      {"long_name": "run status"})
    data["error"] = ("variant", np.array([r["error"] for r in rows], float),
                     {"long_name": f"error against the reference: {result['metric']}"})
    for c, what in (("compute_seconds", "wall time of the time steps and the coupling (the frontier's cost)"),
                    ("output_seconds", "wall time of writing the output"),
                    ("wall_seconds", "wall time of the run (total minus build)"),
                    ("build_seconds", "wall time of building the model"),
                    ("total_seconds", "total wall time"),
                    ("step_seconds", "wall time in the models' time steps (no output)")):
        data[c] = ("variant", np.array([r[c] for r in rows], float),
                   {"units": "s", "long_name": what})
    for c, what in (("steps", "time steps taken"), ("cells", "cells (far field)")):
        data[c] = ("variant", np.array([-1 if r[c] is None else r[c] for r in rows], np.int64),
                   {"long_name": f"{what} (-1: unknown)"})
    data["frontier"] = ("variant", np.array([int(r["frontier"]) for r in rows], np.int8),
                        {"long_name": "1 where the variant is on the Pareto frontier"})
    data["is_reference"] = ("variant", np.array([int(r["reference"]) for r in rows], np.int8),
                            {"long_name": "1 for the finest variant, the others' reference"})
    data["label"] = ("variant", np.array([r["label"] for r in rows], dtype=object), {})
    ds = xr.Dataset(data, coords={"variant": np.array([r["variant"] for r in rows], dtype=object)},
                    attrs={"title": f"wavecouple study {result['study']}", "source": "wavecouple",
                           "scene": result["scene"], "reference": result["reference"],
                           "reference_kind": result["reference_kind"] or "",
                           "metric": result["metric"], "varied_keys": ", ".join(result["keys"])})
    ds.to_netcdf(path)
    return n


def _fmt(v, spec=".3g"):
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if not math.isfinite(v) else format(v, spec)
    return str(v)


def markdown(result):
    keys = result["keys"]
    head = keys + [result["metric"], "compute s", "output s", "build s", "steps", "cells", "status",
                   "frontier"]
    lines = ["| " + " | ".join(h.replace("|", "\\|") for h in head) + " |",
             "|" + "---|" * len(head)]
    for r in result["rows"]:
        err = "0 (reference)" if r["reference"] else _fmt(r["error"])
        cells = [r["values"][k] for k in keys] + [
            err, _fmt(cost(r)), _fmt(r.get("output_seconds")), _fmt(r["build_seconds"]), _fmt(r["steps"]),
            _fmt(r["cells"]), r["status"], "*" if r["frontier"] else ""]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines)


def plot_frontier(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["rows"]
    keys = result["keys"]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    good = [r for r in rows if math.isfinite(r["error"]) and r["error"] > 0
            and math.isfinite(cost(r)) and cost(r) > 0]
    # one curve per combination of the keys after the first (e.g. one per flux)
    groups = {}
    for r in good:
        groups.setdefault(tuple(r["values"][k] for k in keys[1:]), []).append(r)
    cmap = plt.get_cmap("tab10")
    for j, (g, rs) in enumerate(groups.items()):
        name = ", ".join(f"{k.split('.')[-1]}={v}" for k, v in zip(keys[1:], g)) or None
        ax.plot([cost(r) for r in rs], [r["error"] for r in rs], "o-", lw=0.8,
                ms=6, color=cmap(j % 10), alpha=0.85, label=name)
    for r in good:  # the legend names the group, the point its value of the first key
        text = r["label"] if len(keys) < 2 else \
            f"{keys[0].split('.')[-1]}={r['values'][keys[0]]}"
        ax.annotate(text, (cost(r), r["error"]), textcoords="offset points",
                    xytext=(5, 4), fontsize=7)
    front = sorted((r for r in rows if r["frontier"]), key=cost)
    if front:
        fx, fy = [cost(r) for r in front], [r["error"] for r in front]
        ax.step(fx, fy, where="post", color="k", lw=1.4, ls="--", zorder=1)
        ax.plot(fx, fy, "o", ms=11, mfc="none", mec="k", mew=1.4, zorder=3,
                label="Pareto frontier (no variant faster and more accurate)")
    for r in rows:
        if r["reference"]:
            ax.text(0.99, 0.01, f"reference: {r['label']}", transform=ax.transAxes,
                    ha="right", va="bottom", fontsize=8)
    if good:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.margins(x=0.12, y=0.08)
    else:
        ax.text(0.5, 0.5, "no variant with a finite, positive error", transform=ax.transAxes,
                ha="center")
    ax.set_xlabel("compute time of the run: its time steps, no output (s)")
    ax.set_ylabel(f"error: {result['metric']}")
    ref = result["reference_kind"] or "finest variant"
    name = result["study"] if result["study"] == result["scene"] else \
        f"{result['study']} ({result['scene']})"
    ax.set_title(f"{name}: error against compute time, vs {ref}", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    if any(lab.get_label() and not lab.get_label().startswith("_") for lab in ax.lines):
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------
# command line glue (cases.cli.cmd_study calls this)
# ---------------------------------------------------------------------------

def study_from_args(args):
    """The Study that ``wavecouple study`` arguments describe."""
    vary = [parse_vary(v) for v in (args.vary or [])]
    keys = [k for k, _ in vary]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise StudyError(f"--vary {dup[0]}: given more than once; "
                         f"list all its values in one --vary")
    fixed = [parse_override(s) for s in (args.set or [])]
    fixed += [(k, UNSET) for k in (args.unset or [])]
    path = resolve_study(args.scene)
    if path is not None:
        study = load_study(path)
        given = dict(vary)
        study.vary = [(k, given.pop(k, v)) for k, v in study.vary] + list(given.items())
        study.fixed = study.fixed + fixed
        return study
    ensemble = getattr(args, "ensemble", None)
    if ensemble is not None:
        return ensemble_study(args.scene, ensemble, getattr(args, "jitter", None) or JITTER,
                              vary=vary, fixed=fixed)
    if not vary:
        shipped = ", ".join(shipped_studies())
        raise StudyError(f"study {args.scene!r}: not a shipped study or a study file, and no "
                         f"--vary given; give --vary KEY=V1,V2,... or a study (shipped: {shipped})")
    scene = load_scene(args.scene, fixed)  # the scene itself must be valid
    return Study(scene=args.scene, vary=vary, fixed=fixed, name=scene.name)


# ---------------------------------------------------------------------------
# ensembles: the run-to-run spread of a chaotic figure
# ---------------------------------------------------------------------------

JITTER = 1e-6  # an ensemble member's lattice jitter, in dx: a perturbation of round-off size
ENSEMBLE_KEY = "nearfield.perturbation"


def ensemble_study(scene, members, jitter=JITTER, vary=(), fixed=()):
    """A Study of ``members`` runs of ``scene`` that differ by a lattice jitter only.

    Member k (1..members) sets ``nearfield.perturbation = {jitter, seed = k}``:
    every fluid particle moves by at most ``jitter`` dx. The perturbation key
    varies fastest, after any ``vary`` keys, so that each combination of those
    (e.g. three particle spacings) is one ensemble.
    """
    if isinstance(members, bool) or not isinstance(members, int) or not 2 <= members <= 1000:
        raise StudyError(f"--ensemble {members!r}: the number of members, an integer 2-1000")
    if not (isinstance(jitter, (int, float)) and 0.0 < jitter <= 0.1):
        raise StudyError(f"--jitter {jitter!r}: a fraction of dx in (0, 0.1]")
    if any(k == ENSEMBLE_KEY for k, _ in vary):
        raise StudyError(f"--vary {ENSEMBLE_KEY}: set by --ensemble; give one or the other")
    base = load_scene(scene, list(fixed))
    if base.nearfield is None:
        raise StudyError(f"--ensemble: scene {base.name!r} has no [nearfield]; an ensemble "
                         f"perturbs the SPH particles' initial lattice (a far field alone is "
                         f"deterministic and gives one answer)")
    seeds = [{"jitter": float(jitter), "seed": k} for k in range(1, members + 1)]
    return Study(scene=scene, vary=list(vary) + [(ENSEMBLE_KEY, seeds)], fixed=list(fixed),
                 name=f"{base.name}_ensemble{members}")


def summary_figures(summary):
    """{figure: value} of a run's summary: the runup by each rule, the reference's numeric figures, cost."""
    out = {}
    for rule, r in summary.get("runup_by_rule", {}).items():
        out[f"runup.{rule}"] = r["max"]
    err = summary.get("error") or {}
    if "unavailable" not in err:
        for k in numeric_keys(err):
            out[f"error.{k}"] = float(_dig(err, k))
    led = summary.get("ledger", {})
    for name, l in led.items():
        if isinstance(l, dict) and "defect_relative" in l:
            out[f"ledger.{name}.defect_relative"] = l["defect_relative"]
    ws = summary.get("wall_seconds", {})
    if "total" in ws:
        out["wall_seconds"] = ws["total"]
    return out


def spread(values):
    """{n, mean, std (sample, n - 1), min, max, values} of a list of numbers."""
    v = np.asarray(values, float)
    return {"n": int(v.size), "mean": float(np.mean(v)),
            "std": float(np.std(v, ddof=1)) if v.size > 1 else 0.0,
            "min": float(np.min(v)), "max": float(np.max(v)), "values": v.tolist()}


def ensemble_stats(result):
    """Per combination of the keys other than the perturbation: the spread of every figure."""
    keys = [k for k in result["keys"] if k != ENSEMBLE_KEY]
    groups = {}
    for r in result["rows"]:
        g = groups.setdefault(tuple(r["values"][k] for k in keys), {"members": [], "failed": 0})
        path = Path(r["run_dir"]) / "summary.json"
        if r["status"] != "completed" or not path.exists():
            g["failed"] += 1
            continue
        import json
        g["members"].append(summary_figures(json.loads(path.read_text())))
    out = []
    for values, g in groups.items():
        names = []
        for m in g["members"]:
            names += [n for n in m if n not in names]
        figs = {n: spread([m[n] for m in g["members"] if n in m]) for n in names}
        out.append({"values": dict(zip(keys, values)), "completed": len(g["members"]),
                    "failed": g["failed"], "figures": figs})
    return {"study": result["study"], "scene": result["scene"], "keys": keys, "groups": out}


def ensemble_markdown(stats, pattern=("runup.", "error.R_over_d", "error.relative_error",
                                      "error.runup_relative_error", "wall_seconds")):
    head = stats["keys"] + ["figure", "n", "mean", "std", "min", "max"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for g in stats["groups"]:
        for name, f in g["figures"].items():
            if not any(name.startswith(p) for p in pattern):
                continue
            lines.append("| " + " | ".join([str(g["values"][k]) for k in stats["keys"]] + [
                name, str(f["n"]), _fmt(f["mean"], ".4g"), _fmt(f["std"], ".2g"),
                _fmt(f["min"], ".4g"), _fmt(f["max"], ".4g")]) + " |")
    return "\n".join(lines)


def write_ensemble(stats, out_dir):
    """DIR/ensemble.json and DIR/ensemble.png (each runup rule's members, mean and +-1 std)."""
    import json
    out = Path(out_dir)
    (out / "ensemble.json").write_text(json.dumps(stats, indent=1))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = []
    for g in stats["groups"]:
        names += [n for n in g["figures"] if (n.startswith("runup.") or n.startswith("error.R_over_d"))
                  and n not in names]
    names = names or ["wall_seconds"]
    fig, axes = plt.subplots(1, len(names), figsize=(3.2 * len(names) + 1, 4.2), squeeze=False)
    labels = [", ".join(f"{k.split('.')[-1]}={v}" for k, v in g["values"].items()) or "members"
              for g in stats["groups"]]
    for ax, name in zip(axes[0], names):
        for i, g in enumerate(stats["groups"]):
            f = g["figures"].get(name)
            if f is None:
                continue
            ax.plot(np.full(f["n"], i) + np.linspace(-0.15, 0.15, f["n"]), f["values"], "o",
                    ms=4, alpha=0.6, color="C0")
            ax.errorbar(i + 0.3, f["mean"], yerr=f["std"], fmt="s", color="k", capsize=4)
        ax.set_xticks(range(len(labels)))
        ax.set_xticklabels(labels, rotation=30, ha="right", fontsize=7)
        ax.set_title(name, fontsize=9)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{stats['study']}: members (dots), mean +- 1 std (squares)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "ensemble.png", dpi=120)
    plt.close(fig)
    return out / "ensemble.json", out / "ensemble.png"
