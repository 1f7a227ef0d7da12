"""The ``wavecouple`` command line (also ``python -m cases``).

    wavecouple run SCENE [--out DIR] [--set KEY=VALUE ...] [--unset KEY ...] [--no-progress]
    wavecouple run --resume DIR
    wavecouple check SCENE [--set KEY=VALUE ...]
    wavecouple plot DIR
    wavecouple scenes
    wavecouple study SCENE|STUDY [--vary KEY=V1,V2,... ...] [--reference analytic|data|finest]
                     [--metric NAME] [--out DIR] [--workers N] [--scheduler ADDRESS]
                     [--ensemble N [--jitter J]]
    wavecouple validate [--tier fast|full] [--case NAME ...] [--out DIR] [--write]
                        [--run-dir DIR] [--docs]

SCENE is a TOML file or the name of a scene shipped in cases/scenes/. Exit
status: 0 success, 1 a run that failed or was interrupted, 2 invalid input
(the message names the key and what is allowed; no traceback).
"""
import argparse
import signal
import sys
import threading
from pathlib import Path

from .scene import UNSET, SceneError, load_scene, parse_override, shipped_scenes, SCENES_DIR


RUNUP_RULES = {
    "wet": "the highest cell deeper than output.wet_depth",
    "depth": "the end of the particles' continuous film, 1 dx deep",
    "pair": "a near-bed particle with a neighbour",
    "film": "a near-bed particle with four neighbours",
}


def _load(args):
    overrides = [parse_override(s) for s in (args.set or [])]
    overrides += [(k, UNSET) for k in (getattr(args, "unset", None) or [])]
    return load_scene(args.scene, overrides)


def cmd_run(args):
    from .runloop import prepare_run_folder, resume_run, run_scene
    progress = False if args.no_progress else None
    if args.resume:
        if args.scene or args.set or args.unset or args.overwrite:
            raise SceneError("--resume DIR continues a run folder as it was: give no SCENE, "
                             "--set, --unset or --overwrite with it")
        out = Path(args.resume)
        summary = resume_run(out, progress=progress)
        scene_name, duration = summary["name"], summary["duration"]
    else:
        if not args.scene:
            raise SceneError("run: give a SCENE (a .toml file or a shipped scene's name), "
                             "or --resume DIR")
        scene = _load(args)
        if scene.nearfield is not None:
            from .nearfield import numerics_warnings, settings
            for w in numerics_warnings(settings(scene)):
                print(f"wavecouple: warning: {w}", file=sys.stderr)
        out = Path(args.out) if args.out else Path("runs") / scene.name
        prepare_run_folder(out, overwrite=args.overwrite)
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
    for rule, r in summary.get("runup_by_rule", {}).items():
        what = RUNUP_RULES.get(rule, rule)
        if r["time"] is not None:
            print(f"  maximum runup ({what}) {r['max']:.5g} m at t = {r['time']:.4g} s")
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
    parts = getattr(model, "components", None) or {model.name: model}
    for name, m in parts.items():
        d = m.describe()
        if name == "farfield":
            fx = scene.farfield.x
            print(f"  far field: x = [{fx[0]:g}, {fx[1]:g}] m, "
                  f"{d['cells']} cells of {d['dx']:.4g} m, CFL {d['cfl']:g}")
            print(f"    scheme: {d['scheme']}")
            n_units, unit = d["cells"], "cell-updates"
        else:
            x = scene.nearfield["x"]
            p = d["particles"]
            print(f"  near field (SPH): x = [{x[0]:g}, {x[1]:g}] m, dx = {d['dx']:g} m, "
                  f"h = {d['h']:.4g} m, {p['fluid']:,} fluid and {p['wall']:,} wall particles, "
                  f"c0 = {d['sound_speed']:.4g} m/s, CFL {d['cfl']:g}")
            print(f"    integrator: {d['integrator']}")
            n_units, unit = p["fluid"], "particle-steps"
        print(f"    terms: {', '.join(d['terms'])}")
        print(f"    left: {d['left']}; right: {d['right']}")
        dt = m.max_dt()
        if 0.0 < dt < float("inf"):
            steps = scene.duration / dt
            print(f"    first step {dt:.3g} s: about {steps:,.0f} steps, "
                  f"{steps * n_units:.3g} {unit}")
    if len(parts) > 1:
        sub = parts["farfield"].max_dt() / parts["nearfield"].max_dt()
        print(f"  coupled at x = {scene.farfield.x[1] if model.far_side == 1 else scene.farfield.x[0]:g} m: "
              f"about {sub:.3g} SPH substeps per far-field step")
    mem, out_bytes = _sizes(scene, parts)
    n_snap = int(scene.duration / scene.output.every + 1e-9) + 1
    print(f"  memory: about {mem / 1e6:,.3g} MB in the models; output at most {out_bytes / 1e6:,.3g} MB "
          f"over {n_snap:,} snapshots (before the netCDF files' compression)")
    if scene.output.gauges:
        print(f"  gauges at x = {', '.join(f'{g:g}' for g in scene.output.gauges)} m")
    if scene.reference:
        ref = scene.reference.get("analytic") or scene.reference.get("data")
        print(f"  reference: {ref} ({scene.reference['norm']})")
    print()
    for line in report(scene, model):
        print(line)
    if not getattr(args, "no_prepass", False):
        print()
        for line in _prepass_lines(scene):
            print(line)
    return 0


def _prepass_lines(scene):
    """The far field's pre-pass over the whole domain and its suggestion (``cases.prepass``)."""
    from waves1d import BlowUp
    from . import prepass
    from .nearfield import settings, sound_speed
    if scene.region is not None:
        head = [f"near field placed by the pre-pass (nearfield.x = \"auto\"): {scene.region['reason']}"]
    else:
        head = []
    try:
        pp = prepass.run_prepass(scene.raw, name=scene.name)
    except (SceneError, BlowUp, ValueError) as e:
        return head + [f"far-field pre-pass: not run ({e})"]
    c0 = sound_speed(scene, settings(scene))[0] if scene.nearfield is not None else \
        prepass.estimated_sound_speed(scene.raw)
    return head + prepass.report(pp, prepass.suggest(pp, scene.raw, c0))


def _sizes(scene, parts):
    """(bytes the models hold, bytes the run folder's snapshots will take), estimated before running."""
    from .scene import CELL_BYTES
    mem = out = 0
    n_snap = int(scene.duration / scene.output.every + 1e-9) + 1
    for name, m in parts.items():
        if name == "farfield":
            cells = m.describe()["cells"]
            mem += cells * CELL_BYTES
            out += n_snap * cells * 3 * 8  # h, u, eta per snapshot
        else:
            P = m.particles
            mem += P.nbytes()
            out += n_snap * (P.capacity * 6 * 8 + len(m.xs) * 3 * 8)  # particles' rows, columns
    return mem, out


def cmd_plot(args):
    from .plot import plot_run
    written = plot_run(args.dir)
    for p in written:
        print(p)
    return 0


def cmd_export(args):
    from .export import export_vtk
    try:
        import meshio  # noqa: F401
    except ImportError:
        raise SceneError("export --vtk needs meshio: pip install meshio (or the test extra)") from None
    pvd = export_vtk(args.dir, args.out)
    print(f"written: {pvd} (open it in ParaView) and its {len(list(pvd.parent.glob('particles_*.vtu')))} "
          f".vtu files")
    return 0


def cmd_scenes(args):
    import tomllib
    for name in shipped_scenes():
        raw = tomllib.loads((SCENES_DIR / f"{name}.toml").read_text())
        first = raw.get("description", "").strip().splitlines()
        print(f"{name:32s} {first[0] if first else ''}")
    return 0


def cmd_study(args):
    from . import study as st
    if args.list:
        for name in st.shipped_studies():
            s = st.load_study(st.STUDIES_DIR / f"{name}.toml")
            first = s.description.strip().splitlines()
            print(f"{name:28s} {first[0] if first else ''}")
        return 0
    if args.scene is None:
        raise SceneError("study: give a scene (with --vary) or a shipped study; "
                         "`wavecouple study --list` lists the shipped studies")
    if args.workers is not None and args.workers < 1:
        raise SceneError(f"--workers {args.workers}: must be an integer >= 1")
    if args.jitter is not None and args.ensemble is None:
        raise SceneError("--jitter: applies to an ensemble; give --ensemble N with it")
    study = st.study_from_args(args)
    out = Path(args.out) if args.out else Path("studies") / study.name
    result = st.run_study(study, out, reference=args.reference, metric=args.metric,
                          workers=args.workers, scheduler=args.scheduler)
    kind = result["reference_kind"] or "the finest variant"
    print(f"study {result['study']}: scene {result['scene']}, error {result['metric']} "
          f"against {kind}; compute s = the time steps, no output or build")
    print()
    print(st.markdown(result))
    print()
    print(f"written: {out}/study.csv, {out}/study.nc, {out}/frontier.png; runs in {out}/runs/")
    if args.ensemble is not None:
        stats = st.ensemble_stats(result)
        js, png = st.write_ensemble(stats, out)
        print()
        print(f"ensemble: {args.ensemble} members per combination, lattice jitter "
              f"{args.jitter or st.JITTER:g} dx")
        print(st.ensemble_markdown(stats))
        print(f"written: {js}, {png}")
    bad = [r for r in result["rows"] if r["status"] != "completed"]
    for r in bad:
        print(f"  {r['variant']}: {r['status']}: {r['reason']}", file=sys.stderr)
    return 1 if bad else 0


def cmd_validate(args):
    from . import records as R
    try:
        if args.docs:
            for p in R.write_docs():
                print(f"written: {p}")
            return 0
        if args.run_dir and (not args.case or len(args.case) != 1):
            raise R.ValidationError("--run-dir DIR: give the one --case NAME whose scene ran there")
        cases = R.select(args.tier, args.case)
        rows, failures = R.validate(cases, out=args.out, write=args.write, run_dir=args.run_dir)
    except R.ValidationError as e:
        raise SceneError(str(e)) from None
    print(R.table(rows))
    if args.write:
        print(f"records written: {', '.join(c.name for c in cases)} in {R.RECORDS_DIR}/ "
              f"(regenerate the docs' tables with `wavecouple validate --docs`)")
    for f in failures:
        print(f"  {f}", file=sys.stderr)
    missing = [r for r in rows if r["pass"] is None and not args.write]
    if missing:
        print(f"  {len(missing)} figures have no record to compare with", file=sys.stderr)
    return 1 if failures else 0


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
    r.add_argument("--overwrite", action="store_true",
                   help="replace the run a folder already holds (its files and checkpoint)")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.set_defaults(func=cmd_run)
    c = sub.add_parser("check", help="validate a scene and print what would run, without running")
    c.add_argument("scene")
    c.add_argument("--set", action="append", metavar="KEY=VALUE")
    c.add_argument("--unset", action="append", metavar="KEY")
    c.add_argument("--no-prepass", action="store_true",
                   help="skip the far field's pre-pass (where waves break, where SPH belongs)")
    c.set_defaults(func=cmd_check)
    pl = sub.add_parser("plot", help="write PNGs of a run folder")
    pl.add_argument("dir")
    pl.set_defaults(func=cmd_plot)
    ex = sub.add_parser("export", help="write a run folder's particles as a VTK series (ParaView)")
    ex.add_argument("dir", help="run folder holding nearfield.nc")
    ex.add_argument("--vtk", action="store_true", required=True,
                    help="a .pvd collection of .vtu files, one per snapshot (needs meshio)")
    ex.add_argument("--out", help="folder of the files (default DIR/vtk)")
    ex.set_defaults(func=cmd_export)
    s = sub.add_parser("scenes", help="list the scenes shipped in cases/scenes/")
    s.set_defaults(func=cmd_scenes)
    st = sub.add_parser("study", help="run a scene over variants: error against wall time",
                        description="Run a scene over the cartesian product of the --vary lists "
                        "(or a study shipped in cases/studies/) and write the error against the "
                        "reference and the wall time of each variant: DIR/study.csv, DIR/study.nc, "
                        "DIR/frontier.png. See cases/study/__init__.py for the syntax.")
    st.add_argument("scene", nargs="?", help="scene (file or shipped name) or a study "
                    "(shipped name or a study .toml with a `scene` key)")
    st.add_argument("--vary", action="append", metavar="KEY=V1,V2,...",
                    help="values of a scene key, TOML values separated by commas outside "
                    "{}/[]/quotes; `unset` removes the key, e.g. --vary farfield.cells=100,200 "
                    "--vary 'farfield.dispersion=unset,{model = \"sgn\"}'")
    st.add_argument("--set", action="append", metavar="KEY=VALUE",
                    help="override a scene key in every variant")
    st.add_argument("--unset", action="append", metavar="KEY",
                    help="remove a scene key in every variant")
    st.add_argument("--reference", choices=("analytic", "data", "finest"),
                    help="the scene's [reference] (analytic or data; default when it has one) or "
                    "the finest variant (L1 of the final eta)")
    st.add_argument("--metric",
                    help="a key of summary['error'] to tabulate instead of the primary one")
    st.add_argument("--out", help="study folder (default studies/NAME)")
    st.add_argument("--workers", type=int, help="local processes (default: os.cpu_count())")
    st.add_argument("--scheduler", metavar="ADDRESS",
                    help="run on a dask.distributed cluster (e.g. tcp://host:8786); needs the "
                    "optional extra wavecouple[cluster]")
    st.add_argument("--ensemble", type=int, metavar="N",
                    help="N members that differ only by a jitter of the SPH lattice (seeds 1..N), "
                    "per combination of the --vary keys; prints and writes DIR/ensemble.json "
                    "(mean, std, range of every summary figure) and DIR/ensemble.png")
    st.add_argument("--jitter", type=float, metavar="J",
                    help="the ensemble's jitter in dx (default 1e-6: round-off size)")
    st.add_argument("--list", action="store_true", help="list the shipped studies")
    st.set_defaults(func=cmd_study)
    v = sub.add_parser("validate", help="rerun the validation records' cases and compare",
                       description="Rerun the headline cases and compare each figure with its "
                       "record (cases/records/CASE.json): prints case, figure, record, now, "
                       "tolerance, reference, whether the reference's acceptance is met, and "
                       "pass; exits 1 when a figure moved beyond its record's tolerance.")
    v.add_argument("--tier", choices=("fast", "full"), default=None,
                   help="fast (default: the far field's benchmarks and the flagship, minutes) or "
                   "full (every headline case, hours)")
    v.add_argument("--case", action="append", metavar="NAME", help="only this case (repeatable)")
    v.add_argument("--out", help="keep the runs in this folder (default: a temporary one)")
    v.add_argument("--write", action="store_true",
                   help="write the records from this rerun instead of comparing")
    v.add_argument("--run-dir", metavar="DIR",
                   help="score a finished run folder of the --case's scene instead of rerunning it")
    v.add_argument("--docs", action="store_true",
                   help="regenerate docs/validation.md and the README's table from the records")
    v.set_defaults(func=cmd_validate)
    return p


class Stopped(Exception):
    """SIGTERM outside a run's time loop (which stops at its next step and writes why)."""


def _on_term(signum, frame):
    raise Stopped(signal.Signals(signum).name)


def main(argv=None):
    args = parser().parse_args(argv)
    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, _on_term)
    try:
        return args.func(args)
    except (KeyboardInterrupt, Stopped) as e:
        # outside the time loop (start-up, the settle, the build): nothing half-written to keep
        name = e.args[0] if isinstance(e, Stopped) and e.args else "SIGINT"
        print(f"wavecouple: stopped by {name} before the time loop started or after it ended; "
              f"a run folder keeps what was written", file=sys.stderr)
        return 130
    except SceneError as e:
        print(f"wavecouple: error: {e}", file=sys.stderr)
        return 2
    except FileNotFoundError as e:
        print(f"wavecouple: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # a full or read-only disk before or after the time loop
        where = f": {e.filename}" if getattr(e, "filename", None) else ""
        print(f"wavecouple: error: could not write{where} ({e.strerror or e})", file=sys.stderr)
        return 1
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


if __name__ == "__main__":
    sys.exit(main())
