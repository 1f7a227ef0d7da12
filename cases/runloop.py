"""The one run loop: owns time, output, progress and the handling of failures.

It drives any model of the protocol of DESIGN.md (``time``, ``max_dt()``,
``step(dt)``, ``diagnostics()``, ``to_dataset()``); a model that also offers
``eta_at(xs, out)`` feeds gauges (and ``eta_volume_at(xs, out)``, the SPH
particles' water-volume reading, their ``eta_volume``), ``runup_rules()`` the
runup (the highest shoreline by each rule, the primary first), and ``check()`` a blow-up test after every step.

Snapshots fall exactly on multiples of ``output.every`` (the step is shortened
to land on them). SIGINT and SIGTERM end the run after the current step; the
files then hold every snapshot so far and ``summary.json`` says
``"status": "interrupted"``; ``wavecouple run --resume DIR`` continues it from
the checkpoint written with the last snapshot, to the same final state as an
uninterrupted run. A numerical blow-up stops the run with a message naming
time, place and quantity (``"status": "failed"``); nothing non-finite is
written.
"""
import json
import math
import os
import signal
import sys
import time as wallclock
from pathlib import Path

import numpy as np

from .build import build, prepare
from .provenance import commit, machine
from .writers import GaugeRecorder, SeriesWriter, write_gauges, write_summary, write_summary_in_place


class Interrupted(Exception):
    pass


def _components(model):
    """{name: model} of a model made of parts (the Coupler), else {model.name: model}."""
    return getattr(model, "components", None) or {model.name: model}


def _datasets(model):
    ds = model.to_dataset()
    return ds if isinstance(ds, dict) else {model.name: ds}


def _has_shoreline(model, scene):
    """True when a model (or a part of it) starts with a wet-dry transition (a beach, an island)."""
    if not hasattr(model, "runup_rules") or scene.initial.level is None:
        return False
    for m in _components(model).values():
        if hasattr(m, "has_shoreline"):
            if m.has_shoreline(scene.initial.level):
                return True
            continue
        if not (hasattr(m, "h") and hasattr(m, "bed")):
            continue
        wet = m.h > scene.output.wet_depth
        if float(np.max(m.bed)) > scene.initial.level and np.any(wet) and np.any(~wet):
            return True
    return False


CHECKPOINT = "checkpoint.npz"
SCENE_COPY = "scene.json"
# the files a run writes in its folder (and the plots of it): what --overwrite replaces
RUN_FILES = ("summary.json", SCENE_COPY, CHECKPOINT, "farfield.nc", "nearfield.nc", "coupled.nc",
             "gauges.nc")


def prepare_run_folder(out, overwrite=False):
    """Refuse a run folder that cannot take a new run; with ``overwrite``, clear the old run's files.

    A path that is a file, or under one, and a folder that cannot be written are refused; so is a
    folder that holds another run (its summary.json or checkpoint) unless ``overwrite``: a new run
    would mix its files with the old ones, or delete the old run's checkpoint.
    """
    from .scene import SceneError
    out = Path(out)
    for p in [out, *out.parents]:
        if p.exists() and not p.is_dir():
            raise SceneError(f"--out {out}: {p} is a file, not a folder; give a folder")
    held = [f for f in ("summary.json", CHECKPOINT) if (out / f).exists()]
    if held and not overwrite:
        status = ""
        try:
            status = f", status {json.loads((out / 'summary.json').read_text()).get('status')!r}"
        except (OSError, ValueError, AttributeError):
            pass
        hint = (f", or --resume {out} to continue it from its checkpoint"
                if (out / CHECKPOINT).exists() else "")
        raise SceneError(f"--out {out}: holds a run ({', '.join(held)}{status}); give --overwrite to "
                         f"replace it{hint}, or another folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".wavecouple-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise SceneError(f"--out {out}: cannot write there ({e.strerror or e})") from None
    if overwrite:
        for f in RUN_FILES:
            (out / f).unlink(missing_ok=True)
        for f in out.glob("*.png"):
            f.unlink()
    return out


def _numerics(scene, model):
    """{"nearfield_numerics": ...} for a scene with a near field: the values used and who chose them."""
    if scene.nearfield is None:
        return {}
    from .nearfield import numerics_summary, settings
    near = _components(model).get("nearfield", model)
    return {"nearfield_numerics": numerics_summary(settings(scene), near, scene)}


def provenance():
    """The commit (and whether the checkout had local changes) and the machine of this run."""
    head, dirty = commit()
    return {"commit": head, "dirty": dirty, "machine": machine()}


def _write_checkpoint(out, model, loop, gauges):
    """Everything needed to continue the run exactly: model state, loop state, gauges."""
    arrays = {f"model.{k}": np.asarray(v) for k, v in model.state_dict().items()}
    if gauges is not None:
        arrays.update({f"gauges.{k}": np.asarray(v) for k, v in gauges.state_dict().items()})
    arrays["loop"] = np.array(json.dumps(loop))
    tmp = out / (CHECKPOINT + ".tmp.npz")
    try:
        np.savez(tmp, **arrays)
        os.replace(tmp, out / CHECKPOINT)
    except BaseException:
        tmp.unlink(missing_ok=True)  # a full disk: no half checkpoint left behind
        raise


def _read_checkpoint(out):
    with np.load(out / CHECKPOINT, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    loop = json.loads(str(data.pop("loop")))
    model_state = {k[6:]: v for k, v in data.items() if k.startswith("model.")}
    gauge_state = {k[7:]: v for k, v in data.items() if k.startswith("gauges.")}
    return loop, model_state, gauge_state


def resume_run(out_dir, progress=None, _stop_after=None):
    """Continue the interrupted run in out_dir from its last checkpoint (``--resume``).

    ``_stop_after`` (tests only): as in ``run_scene``.
    """
    from .scene import SceneError, validate
    out = Path(out_dir)
    if not (out / CHECKPOINT).exists() or not (out / SCENE_COPY).exists():
        raise SceneError(f"--resume {out}: no checkpoint in this folder (a run folder written "
                         f"by `wavecouple run` holds {CHECKPOINT} and {SCENE_COPY})")
    try:
        saved = json.loads((out / SCENE_COPY).read_text())
        raw, name, source = saved["raw"], saved["name"], saved["source"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise SceneError(f"--resume {out}: {SCENE_COPY} is damaged ({type(e).__name__}: {e}); the "
                         f"run cannot be continued, run the scene again") from None
    try:
        scene = validate(raw, name=name, source=source)
    except SceneError as e:
        raise SceneError(f"--resume {out}: {SCENE_COPY} holds a scene this version refuses: {e}") from None
    read = {}
    for f, reader in ((CHECKPOINT, lambda: _read_checkpoint(out)),
                      ("summary.json", lambda: _read_summary_dict(out / "summary.json"))):
        try:
            read[f] = reader()
        except Exception as e:  # noqa: BLE001 - any damage: name the file, no traceback
            raise SceneError(f"--resume {out}: {f} is damaged ({type(e).__name__}: {e}); the run "
                             f"cannot be continued, run the scene again") from None
    for name in read["summary.json"].get("models", {}):
        _check_series(out, f"{name}.nc")
    return run_scene(scene, out, progress=progress, resume=True, _stop_after=_stop_after)


def _check_series(out, f):
    """Refuse a run folder whose snapshot file is missing or unreadable (it would be appended to)."""
    from .scene import SceneError
    import netCDF4
    path = out / f
    if not path.is_file():
        raise SceneError(f"--resume {out}: {f} is missing; the run cannot be continued, run the scene again")
    try:
        with netCDF4.Dataset(path) as ds:
            ds.variables["time"][:]
    except Exception as e:  # noqa: BLE001 - any damage: name the file
        raise SceneError(f"--resume {out}: {f} is damaged ({type(e).__name__}: {e}); the run cannot "
                         f"be continued, run the scene again") from None


def _read_summary_dict(path):
    s = json.loads(Path(path).read_text())
    if not isinstance(s, dict) or "status" not in s:
        raise ValueError("not a run's summary (no status)")
    return s


def run_scene(scene, out_dir, progress=None, model=None, resume=False, _stop_after=None):
    """Run a validated scene, writing the run folder; return the summary dict.

    At every snapshot a checkpoint (model state, loop state, gauges) is written
    beside the output; ``resume=True`` continues from it, appending to the
    same files, so that an interrupted and resumed run ends in the same state
    as an uninterrupted one. ``_stop_after`` (tests only) interrupts the run
    after that many steps, as a signal would.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t_build = wallclock.perf_counter()
    if model is None:
        model = build(scene)
        if not resume:
            prepare(model, scene)
    build_seconds = wallclock.perf_counter() - t_build
    duration = scene.duration
    every = scene.output.every
    n_snap = int(math.floor(duration / every + 1e-9))
    snap_times = [k * every for k in range(n_snap + 1)]
    if duration - snap_times[-1] > 1e-9 * duration:
        snap_times.append(duration)

    gauges = (GaugeRecorder(scene.output.gauges, volume=hasattr(model, "eta_volume_at"))
              if scene.output.gauges else None)
    shoreline = _has_shoreline(model, scene)
    wet_depth = scene.output.wet_depth
    if resume:
        try:
            loop, model_state, gauge_state = _read_checkpoint(out)
            model.load_state(model_state)
            if gauges is not None:
                gauges.load_state(gauge_state)
            summary = _read_summary_dict(out / "summary.json")
            diag0 = loop["diag0"]
            shoreline = loop["shoreline"]
            writers = {name: SeriesWriter.reopen(out / f"{name}.nc", loop["snapshots"])
                       for name in _components(model)}
        except Exception as e:  # noqa: BLE001 - a damaged folder: name it, no traceback
            from .scene import SceneError
            raise SceneError(f"--resume {out}: the folder does not match its checkpoint "
                             f"({type(e).__name__}: {e}); run the scene again") from None
        summary["status"], summary["reason"] = "running", None
        summary["resumed"] = summary.get("resumed", 0) + 1
    else:
        summary = {
            "name": scene.name,
            "scene": scene.source,
            "status": "running",
            "reason": None,
            "duration": duration,
            "models": {name: m.describe() for name, m in _components(model).items()},
            "provenance": provenance(),
            **_numerics(scene, model),
            # nearfield.x = "auto": the region the far field's pre-pass chose and why
            **({"nearfield_region": scene.region} if scene.region is not None else {}),
            "wall_seconds": {},
            "steps": {},
        }
        diag0 = model.diagnostics()
        writers, writing = {}, SCENE_COPY
        try:
            (out / SCENE_COPY).write_text(json.dumps(
                {"name": scene.name, "source": scene.source, "raw": scene.raw}, indent=1,
                default=str))  # a TOML date-time (output.time_origin) as its ISO text
            (out / CHECKPOINT).unlink(missing_ok=True)
            writing = "summary.json"
            write_summary(out / "summary.json", summary)
            for name, ds in _datasets(model).items():
                writing = f"{name}.nc"
                writers[name] = SeriesWriter(out / writing, ds, title=f"wavecouple {name}: {scene.name}",
                                             attrs={"scene": scene.name},
                                             time_origin=scene.output.time_origin)
        except OSError as e:  # a full or read-only disk before the first step: no run to keep
            for w in writers.values():
                try:
                    w.close()
                except OSError:
                    pass
            for f in RUN_FILES:
                (out / f).unlink(missing_ok=True)
            raise OSError(e.errno, f"{e.strerror or e}; the run did not start", str(out / writing)) from None
        loop = {"next_snap": 0, "runup": {}, "diag0": diag0,
                "shoreline": shoreline, "snapshots": 0, "step_seconds": 0.0, "wall": 0.0}
    # the shoreline's highest bed by each of the model's rules (runup_rules, the primary first):
    # {rule: [elevation, time]}, updated after every step
    rules = model.runup_rules() if shoreline else {}
    runup = loop["runup"]
    for name, rule in rules.items():
        if name not in runup:
            runup[name] = [rule(wet_depth), model.time]
    has_check = hasattr(model, "check")

    stop = {"signal": None}

    def on_signal(signum, frame):
        stop["signal"] = signal.Signals(signum).name

    old = {}
    for s in (signal.SIGINT, signal.SIGTERM):
        try:
            old[s] = signal.signal(s, on_signal)
        except ValueError:  # not the main thread
            pass

    if progress is None:
        progress = sys.stderr.isatty()
    bar = None
    shown = model.time
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=duration, initial=model.time, unit="s", desc=scene.name, leave=True,
                   bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s [{elapsed}<{remaining}]")

    status, reason = "completed", None
    t0 = wallclock.perf_counter()
    step_seconds = 0.0
    steps_here = 0

    def snapshot(next_snap):
        for name, ds in _datasets(model).items():
            writers[name].append(ds)
        loop.update(next_snap=next_snap, runup=runup,
                    snapshots=next(iter(writers.values())).records,
                    wall=wall0 + wallclock.perf_counter() - t0,
                    step_seconds=loop["step_seconds0"] + step_seconds)
        _write_checkpoint(out, model, loop, gauges)

    loop["step_seconds0"] = loop["step_seconds"]
    wall0 = loop.get("wall", 0.0)
    try:
        if not resume:
            if gauges is not None:
                gauges.record(model.time, model, force=True)
            snapshot(1)
        next_snap = loop["next_snap"]
        while next_snap < len(snap_times):
            if stop["signal"] is not None:
                raise Interrupted(f"interrupted by {stop['signal']} at t = {model.time:.6g} s")
            target = snap_times[next_snap]
            dt = model.max_dt()
            remaining = target - model.time
            if dt == math.inf:
                dt = remaining  # nothing moves (no wave speed anywhere): on to the snapshot
            if not dt > 0.0 or not math.isfinite(dt):
                raise FloatingPointError(f"time step {dt!r} at t = {model.time:.6g} s")
            last = dt >= remaining * (1.0 - 1e-12)
            if last:
                dt = remaining
            elif dt > 0.5 * remaining:
                dt = 0.5 * remaining  # two even steps rather than one long and one tiny
            ts = wallclock.perf_counter()
            model.step(dt)
            step_seconds += wallclock.perf_counter() - ts
            steps_here += 1
            if last:
                model.time = target  # land exactly on the snapshot time
            if has_check:
                model.check()
            if gauges is not None:
                gauges.record(model.time, model)
            for name, rule in rules.items():
                z = rule(wet_depth)
                if z > runup[name][0]:
                    runup[name] = [z, model.time]
            if last:
                next_snap += 1
                snapshot(next_snap)
            if bar is not None and (last or model.time - shown > 0.01 * duration):
                bar.update(model.time - shown)
                shown = model.time
            if _stop_after is not None and steps_here >= _stop_after:
                stop["signal"] = "test stop"
    except Interrupted as e:
        status, reason = "interrupted", str(e) + "; continue with wavecouple run --resume DIR"
    except KeyboardInterrupt:
        status, reason = "interrupted", f"interrupted at t = {model.time:.6g} s"
    except OSError as e:  # a full or read-only disk: the files hold the run up to the last snapshot
        status = "failed"
        reason = (f"OSError: the run folder could not be written ({e.strerror or e}); its files hold "
                  f"the run up to the snapshot at t = {snap_times[max(loop['next_snap'] - 1, 0)]:.6g} s")
    except Exception as e:  # a blow-up or any other failure: keep what was written
        status, reason = "failed", f"{type(e).__name__}: {e}"
        for attr in ("time", "x", "quantity"):
            if getattr(e, attr, None) is not None:
                summary.setdefault("failure", {})[attr] = getattr(e, attr)
    finally:
        wall = wall0 + wallclock.perf_counter() - t0
        step_total = loop["step_seconds0"] + step_seconds
        for s, h in old.items():
            signal.signal(s, h)
        if bar is not None:
            bar.close()
        # the files' last writes: one that fails (a full or read-only disk) is named in the reason,
        # the others are still written, and a gauge file never stays half written
        unwritten = []
        for name, w in writers.items():
            try:
                w.close()
            except OSError as e:
                unwritten.append(f"{name}.nc not closed ({e.strerror or e})")
        if gauges is not None:
            try:
                write_gauges(out / "gauges.nc", gauges, scene.output.gauge_every,
                             time_origin=scene.output.time_origin)
            except OSError as e:
                (out / "gauges.nc").unlink(missing_ok=True)
                unwritten.append(f"gauges.nc not written ({e.strerror or e})")
        if unwritten:
            if status == "completed":
                status = "failed"
            reason = "; ".join(([reason] if reason else []) + unwritten)
        diag1 = model.diagnostics()
        summary["status"] = status
        summary["reason"] = reason
        summary["time_reached"] = model.time
        summary["snapshots"] = next(iter(writers.values())).records
        summary["wall_seconds"] = {"total": wall + build_seconds, "build": build_seconds,
                                   model.name: step_total, "output": wall - step_total}
        parts = _components(model)
        summary["steps"] = {}
        for name, m in parts.items():
            summary["steps"][name] = getattr(m, "steps", None)
            if hasattr(m, "retries"):
                summary["steps"][f"{name}_positivity_retries"] = m.retries
            if len(parts) > 1 and hasattr(m, "step_seconds"):
                summary["wall_seconds"][name] = m.step_seconds
        if len(parts) > 1:
            summary["steps"][model.name] = getattr(model, "steps", None)
            summary["steps"]["substeps"] = getattr(model, "substeps", None)
            if hasattr(model, "overhead"):
                summary["coupling_overhead"] = model.overhead()
        summary["ledger"] = {model.name: ledger(diag0, diag1)}
        if len(parts) > 1:
            for name in parts:
                summary["ledger"][name] = ledger(diag0[name], diag1[name])
        near = next((m for m in parts.values() if hasattr(m, "speed_max")), None)
        if near is not None:
            summary["nearfield_speed"] = {"max": near.speed_max, "sound_speed": near.c0,
                                          "mach_max": near.speed_max / near.c0}
        regimes = {name: m.regimes() for name, m in parts.items() if hasattr(m, "regimes")}
        if regimes:
            summary["boundary_regimes"] = regimes
        if rules:
            primary = next(iter(rules))
            by_rule = {name: {"max": z - scene.initial.level, "time": t}
                       for name, (z, t) in runup.items()}
            summary["runup_max"] = by_rule[primary]["max"]
            summary["runup_time"] = by_rule[primary]["time"]
            summary["runup_rule"] = primary
            summary["runup_by_rule"] = by_rule
            summary["runup_wet_depth"] = wet_depth
        if scene.reference is not None and status == "completed":
            from .validation import evaluate
            series = None
            if gauges is not None:
                series = (gauges.xs,) + gauges.series(scene.output.gauge_every)
            try:
                summary["error"] = evaluate(scene, model, summary, series, out)
            except Exception as e:  # noqa: BLE001 - reference data missing or unreadable: the run stands
                summary["error"] = {"unavailable": f"{type(e).__name__}: {e}"}
        if status == "completed":
            (out / CHECKPOINT).unlink(missing_ok=True)
        try:
            write_summary(out / "summary.json", summary)
        except OSError as e:
            summary["reason"] = (f"{summary['reason']}; summary.json: only the status could be written "
                                 f"({e.strerror or e})")
            write_summary_in_place(out / "summary.json", summary)
    return summary


def ledger(d0, d1):
    """Volume ledger of one model: inventory change minus net inflow, absolute and relative."""
    inflow = {"left": d1["inflow_left"] - d0["inflow_left"],
              "right": d1["inflow_right"] - d0["inflow_right"]}
    clipped = d1.get("clipped", 0.0) - d0.get("clipped", 0.0)
    change = d1["volume"] - d0["volume"]
    defect = change - inflow["left"] - inflow["right"] - clipped
    scale = max(abs(d0["volume"]), abs(inflow["left"]) + abs(inflow["right"]), 1e-300)
    extra = {k: d1[k] - d0.get(k, 0.0) for k in d1 if k.startswith("interface_")}
    return {"volume_start": d0["volume"], "volume_end": d1["volume"], "inflow": inflow, **extra,
            "clipped_roundoff": clipped, "defect": defect, "defect_relative": defect / scale,
            "most_negative_stage_depth": d1.get("most_negative_stage_depth", 0.0),
            "energy_start": d0.get("energy"), "energy_end": d1.get("energy"),
            # near field: the boundary-state flux (integral of u_b h_b) beside the
            # volume that crossed by particle count, and the particle counts
            **{k: d1[k] - d0.get(k, 0.0) for k in d1
               if k.startswith("boundary_flux_") or k.startswith("particles_created")
               or k.startswith("particles_deleted") or k.startswith("particles_in_")
               or k.startswith("particles_out_")},
            **{f"{k}_end": d1[k] for k in ("particles_fluid", "particles_buffer") if k in d1},
            "energy_in": (d1.get("energy_in_left", 0.0) - d0.get("energy_in_left", 0.0)
                          + d1.get("energy_in_right", 0.0) - d0.get("energy_in_right", 0.0)),
            "units": "m^2 (volume per unit width)"}
