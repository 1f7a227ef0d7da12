"""Running a study's variants: local processes or a dask cluster, each timed without its compilation (``cases.study``)."""
import math
import os
import sys
import time as wallclock
import tomllib
from pathlib import Path

import numpy as np

from ..scene import SceneError, apply_overrides, load_scene, resolve, validate
from .report import (_cells, _compute_output, _step_seconds, _steps, cost, final_surface, finest_index,
                     l1_against, numeric_keys, pareto, plot_frontier, primary_error, write_csv,
                     write_netcdf)
from .spec import REFERENCES, StudyError, format_value


def _warm_up(scene):
    """Compile (or load from numba's cache) what this variant runs, on a throwaway model,
    and write a throwaway netCDF file, so the timed run pays for neither."""
    import tempfile
    from ..build import build
    from ..writers import SeriesWriter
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


def run_variant(raw, name, source, run_dir):
    """Validate and run one variant into ``run_dir``; return (summary, final surface or None).

    Runs wherever it is called: a process-pool worker or a dask worker.
    """
    from ..runloop import run_scene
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
