"""The ``wavecouple`` command line (also ``python -m cases``).

    wavecouple run SCENE [--out DIR] [--set KEY=VALUE ...] [--unset KEY ...] [--no-progress]
    wavecouple run --resume DIR
    wavecouple check SCENE [--set KEY=VALUE ...]
    wavecouple plot DIR
    wavecouple scenes

SCENE is a TOML file or the name of a scene shipped in cases/scenes/. Exit
status: 0 success, 1 a run that failed or was interrupted, 2 invalid input
(the message names the key and what is allowed; no traceback).
"""
import argparse
import json
import sys
from pathlib import Path

from .scene import UNSET, SceneError, load_scene, parse_override, shipped_scenes, SCENES_DIR


def _load(args):
    overrides = [parse_override(s) for s in (args.set or [])]
    overrides += [(k, UNSET) for k in (getattr(args, "unset", None) or [])]
    return load_scene(args.scene, overrides)


def cmd_run(args):
    from .runloop import resume_run, run_scene
    progress = False if args.no_progress else None
    if args.resume:
        if args.scene or args.set or args.unset:
            raise SceneError("--resume DIR continues a run folder as it was: give no SCENE, "
                             "--set or --unset with it")
        out = Path(args.resume)
        summary = resume_run(out, progress=progress)
        scene_name, duration = summary["name"], summary["duration"]
    else:
        if not args.scene:
            raise SceneError("run: give a SCENE (a .toml file or a shipped scene's name), "
                             "or --resume DIR")
        scene = _load(args)
        out = Path(args.out) if args.out else Path("runs") / scene.name
        summary = run_scene(scene, out, progress=progress)
        scene_name, duration = scene.name, scene.duration
    status = summary["status"]
    print(f"{scene_name}: {status} at t = {summary['time_reached']:.6g} s of {duration:g} s "
          f"in {summary['wall_seconds']['total']:.2f} s wall; output in {out}/")
    if summary.get("reason"):
        print(f"  reason: {summary['reason']}", file=sys.stderr)
    for name, led in summary.get("ledger", {}).items():
        print(f"  {name} ledger: volume {led['volume_start']:.6g} -> {led['volume_end']:.6g} m^2, "
              f"relative defect {led['defect_relative']:.2e}")
    if "runup_max" in summary:
        print(f"  maximum runup {summary['runup_max']:.5g} m at t = {summary['runup_time']:.4g} s "
              f"(wet where h > {summary['runup_wet_depth']:g} m)")
    if "error" in summary:
        print("  against the reference: " + ", ".join(
            f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
            for k, v in summary["error"].items()))
    return 0 if status == "completed" else 1


def cmd_check(args):
    scene = _load(args)
    from .build import build
    from .effects import report
    model = build(scene)
    print(f"scene {scene.name!r} ({scene.source}) is valid")
    if scene.description:
        first = scene.description.strip().splitlines()[0]
        print(f"  {first}")
    print(f"  duration {scene.duration:g} s, gravity {scene.gravity:g} m/s^2, "
          f"snapshots every {scene.output.every:g} s")
    d = model.describe()
    print(f"  far field: x = [{scene.farfield.x[0]:g}, {scene.farfield.x[1]:g}] m, "
          f"{d['cells']} cells of {d['dx']:.4g} m, CFL {d['cfl']:g}")
    print(f"    scheme: {d['scheme']}")
    print(f"    terms: {', '.join(d['terms'])}")
    print(f"    left: {d['left']}; right: {d['right']}")
    dt = model.max_dt()
    if dt < float("inf"):
        steps = scene.duration / dt
        print(f"    first step {dt:.3g} s: about {steps:,.0f} steps, "
              f"{steps * d['cells']:.3g} cell-updates")
    if scene.output.gauges:
        print(f"  gauges at x = {', '.join(f'{g:g}' for g in scene.output.gauges)} m")
    if scene.reference:
        ref = scene.reference.get("analytic") or scene.reference.get("data")
        print(f"  reference: {ref} ({scene.reference['norm']})")
    print()
    for line in report(scene, model):
        print(line)
    return 0


def cmd_plot(args):
    from .plot import plot_run
    written = plot_run(args.dir)
    for p in written:
        print(p)
    return 0


def cmd_scenes(args):
    import tomllib
    for name in shipped_scenes():
        raw = tomllib.loads((SCENES_DIR / f"{name}.toml").read_text())
        first = raw.get("description", "").strip().splitlines()
        print(f"{name:32s} {first[0] if first else ''}")
    return 0


def parser():
    p = argparse.ArgumentParser(prog="wavecouple", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scene and write its run folder")
    r.add_argument("scene", nargs="?", help="scene file (.toml) or the name of a shipped scene")
    r.add_argument("--resume", metavar="DIR",
                   help="continue an interrupted run from the checkpoint in its folder")
    r.add_argument("--out", help="run folder (default runs/NAME)")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scene key, e.g. --set farfield.cells=1000")
    r.add_argument("--unset", action="append", metavar="KEY",
                   help="remove a scene key, e.g. --unset farfield.dispersion")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.set_defaults(func=cmd_run)
    c = sub.add_parser("check", help="validate a scene and print what would run, without running")
    c.add_argument("scene")
    c.add_argument("--set", action="append", metavar="KEY=VALUE")
    c.add_argument("--unset", action="append", metavar="KEY")
    c.set_defaults(func=cmd_check)
    pl = sub.add_parser("plot", help="write PNGs of a run folder")
    pl.add_argument("dir")
    pl.set_defaults(func=cmd_plot)
    s = sub.add_parser("scenes", help="list the scenes shipped in cases/scenes/")
    s.set_defaults(func=cmd_scenes)
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except SceneError as e:
        print(f"wavecouple: error: {e}", file=sys.stderr)
        return 2
    except FileNotFoundError as e:
        print(f"wavecouple: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
