"""Validation records: each headline case's figures, as data, and ``wavecouple validate``.

A record (``cases/records/CASE.json``) holds what a validation computed, where
and when: the case, its tier, the scene and overrides it ran, each figure's
value with the tolerance within which a rerun must reproduce it (its
``tolerance``, absolute, with where that tolerance comes from) and its
reference (a laboratory, analytic or published value, the acceptance it is
held to, and whether the value meets it), the wall time, the commit and the
machine (processor, instruction sets, numerical libraries, threads).

    wavecouple validate [--tier fast|full] [--case NAME ...] [--out DIR]
    wavecouple validate --write [...]          # rerun and write the records
    wavecouple validate --case NAME --run-dir DIR [--write]   # score a run folder
    wavecouple validate --docs                 # regenerate the docs' tables from the records

A rerun prints one row per figure (case, figure, record, now, reference,
pass) and exits 1 when a figure moved beyond its record's tolerance (or a run
failed), 0 otherwise. ``pass`` is the regression check; ``ref`` says whether
the figure meets its reference's acceptance. The ``fast`` tier (the far
field's benchmarks and the README's main job, the flagship at its shipped
resolution) runs in CI; ``full`` adds the SPH and coupled validations, which
take from minutes to more than an hour each.

Tolerances. The far field is deterministic and not chaotic: a rerun on
another processor agrees to round-off, so its figures carry a relative
tolerance of 1e-6. A breaking SPH flow is chaotic: a perturbation of the
initial lattice by 1e-6 dx moves the flagship's runup by the ensemble spread
that ``flagship_ensemble`` records, so its figures carry a tolerance of three
ensemble standard deviations; where no ensemble exists a figure's tolerance
says what it was taken from.
"""
import json
import math
import os
import re
import sys
import tempfile
import time as wallclock
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from .provenance import commit, machine

RECORDS_DIR = Path(__file__).resolve().parent / "records"
TIERS = ("fast", "full")
FAR_RTOL = 1e-6  # the far field's figures: deterministic, round-off across machines


class ValidationError(Exception):
    pass


@dataclass
class Reference:
    """What a figure is held to: ``kind`` "max" (|value| <= bound), "below" (value <= bound),
    "relative" (|value / target - 1| <= bound) or "report" (no acceptance: shown beside the value)."""
    kind: str
    bound: float = None
    target: float = None
    source: str = ""

    def meets(self, v):
        if v is None or not math.isfinite(v):
            return False
        if self.kind == "max":
            return bool(abs(v) <= self.bound)
        if self.kind == "below":
            return bool(v <= self.bound)
        if self.kind == "relative":
            return bool(abs(v / self.target - 1.0) <= self.bound)
        return None

    def text(self):
        if self.kind == "max":
            return f"abs(x) <= {self.bound:.3g}"
        if self.kind == "below":
            return f"x <= {self.bound:.3g}"
        if self.kind == "relative":
            return f"{self.target:.4g} +- {100 * self.bound:.3g} %"
        return "report"

    def as_dict(self):
        return {"kind": self.kind, "bound": self.bound, "target": self.target,
                "source": self.source}


@dataclass
class Figure:
    name: str
    reference: Reference
    rtol: float = FAR_RTOL       # tolerance relative to the recorded value ...
    atol: float = 0.0            # ... or absolute, the larger of the two
    tolerance_source: str = "far field: deterministic, round-off across machines"
    unit: str = ""

    spread: object = None        # f(name, values) -> tolerance from an ensemble's spread, or None

    def tolerance(self, recorded, values=None):
        if self.spread is not None:
            t = self.spread(self.name, values or {})
            if t is not None:
                return t
        return max(self.rtol * abs(recorded), self.atol)


@dataclass
class Case:
    name: str
    tier: str
    description: str
    scene: str
    figures: list
    evaluate: object               # f(run_dir or None, workdir) -> {figure: value}
    overrides: list = field(default_factory=list)
    runs_scene: bool = True        # the case's figures come from one run folder of `scene`
    reads_study: bool = False      # --run-dir: a study folder (an ensemble) instead
    cost: str = ""


# ---------------------------------------------------------------------------
# the cases
# ---------------------------------------------------------------------------

def _run(case, workdir):
    """Run the case's scene into ``workdir`` (as ``wavecouple run`` does); return the summary."""
    from .runloop import run_scene
    from .scene import load_scene
    s = run_scene(load_scene(case.scene, case.overrides), workdir, progress=False)
    if s["status"] != "completed":
        raise ValidationError(f"{case.name}: the run {s['status']}: {s.get('reason')}")
    return s


def _error(summary, key):
    v = summary.get("error", {}).get(key)
    if v is None:
        raise ValidationError(f"the run's summary has no error figure {key!r}")
    return float(v)


def _from_error(*keys):
    """A case evaluation that reads figures from the run's summary['error'] (the scene's [reference])."""
    def evaluate(run_dir, summary):
        return {k: _error(summary, k) for k in keys}
    return evaluate


def _runup(run_dir, summary):
    err = summary["error"]
    out = {"R_over_d": float(err["R_over_d"])}
    for rule in ("pair", "film"):
        if f"R_over_d_{rule}" in err:
            out[f"R_over_d_{rule}"] = float(err[f"R_over_d_{rule}"])
    led = summary["ledger"]["coupled"] if "coupled" in summary["ledger"] else None
    if led is not None and led.get("interface_throughput"):
        out["ledger_defect_over_throughput"] = led["defect"] / led["interface_throughput"]
    return out


def _runup_nonbreaking(run_dir, summary):
    err = summary["error"]
    out = {"runup_relative_error": float(err["runup_relative_error"])}
    for rule in ("pair", "film"):
        k = f"runup_relative_error_{rule}"
        if k in err:
            out[k] = float(err[k])
    return out


def _quiet(fn, *args, **kw):
    """Call an analysis without its printout (the records keep its returned figures)."""
    import contextlib
    import io
    with contextlib.redirect_stdout(io.StringIO()):
        return fn(*args, **kw)


def _breaking_slope(run_dir, summary):
    from .analyses.coupled import breaking_slope
    r = _quiet(breaking_slope, run_dir)
    rng = r["surf_setup_range_data"]
    return {"surf_H_volume_max_rel_error": r["surf_H_volume_max_rel_error"],
            "surf_setup_volume_rms_over_range": r["surf_setup_volume_rms_error"] / rng,
            "surf_H_max_rel_error": r["surf_H_max_rel_error"],
            "surf_setup_rms_over_range": r["surf_setup_rms_error"] / rng}


def _analysis(fn_path, keys, **kw):
    """A case that calls an analysis function (module:function) and keeps ``keys`` of its result."""
    def evaluate(run_dir, summary):
        import importlib
        mod, fn = fn_path.split(":")
        r = _quiet(getattr(importlib.import_module(mod), fn), **kw)
        return {k: float(r[k]) for k in keys}
    return evaluate


# the cases of cases.analyses.sph_open.BUMP_PAIRS and cases.analyses.coupled.SOLITARY_CASES (kept
# here too: this module is read without importing the analyses, which import the models)
BUMP_PAIRS = ((0.25, 0.5), (0.2, 0.45), (0.15, 0.5))
SOLITARY_TAGS = ((1, 20), (1, 30), (3, 20), (3, 30))  # (10 a/h, particles per depth)
ENSEMBLE_SPACINGS = (0.01, 0.00750469043152, 0.005)  # 7.5 mm: 4 m / 533 columns
ENSEMBLE_MEMBERS = 8


def _ensemble(run_dir, summary):
    """The flagship's ensemble: per dx, the mean and standard deviation of R/d by each rule.

    Runs the ensemble study into ``run_dir`` unless it already holds one (``--run-dir``: a
    folder written by ``wavecouple study flagship_solitary_breaking --ensemble 8 --vary
    nearfield.dx=...`` with these spacings).
    """
    from . import study as st
    workdir = Path(run_dir)
    if not (workdir / "ensemble.json").exists():
        study = st.ensemble_study("flagship_solitary_breaking", ENSEMBLE_MEMBERS,
                                  vary=[("nearfield.dx", list(ENSEMBLE_SPACINGS))])
        with open(os.devnull, "w") as quiet:
            result = st.run_study(study, workdir, log=quiet, plot=False)
        st.write_ensemble(st.ensemble_stats(result), workdir)
    stats = json.loads((workdir / "ensemble.json").read_text())
    if stats["scene"] != "flagship_solitary_breaking" or stats["keys"] != ["nearfield.dx"]:
        raise ValidationError(f"{workdir}: not the flagship's ensemble over nearfield.dx")
    out = {}
    for g in stats["groups"]:
        tag = f"dx{1000 * float(g['values']['nearfield.dx']):.1f}mm"
        if g["failed"] or g["completed"] != ENSEMBLE_MEMBERS:
            raise ValidationError(f"flagship_ensemble: {g['completed']} of {ENSEMBLE_MEMBERS} members "
                                  f"completed at {tag}")
        for rule in ("", "_pair", "_film"):
            f = g["figures"][f"error.R_over_d{rule}"]
            out[f"R_over_d{rule}_mean_{tag}"] = f["mean"]
            out[f"R_over_d{rule}_std_{tag}"] = f["std"]
    return out


def _study_provenance(study_dir):
    """The provenance of a study folder's runs (one commit and machine for all, else refused)."""
    provs = []
    for p in sorted(Path(study_dir).glob("runs/*/summary.json")):
        provs.append(json.loads(p.read_text()).get("provenance"))
    if not provs or any(p is None for p in provs):
        raise ValidationError(f"--run-dir {study_dir}: its runs do not all say which commit and "
                              f"machine ran them")
    if any(p["commit"] != provs[0]["commit"] or p["dirty"] != provs[0]["dirty"] for p in provs):
        raise ValidationError(f"--run-dir {study_dir}: its runs come from different checkouts")
    return provs[0]  # a checkout with local changes is carried into the record as such


LAB_RUNUP = Reference("relative", 0.10, 0.5353,
                      "Synolakis (1987) laboratory runs near H/d = 0.3 (mean of the three nearest, "
                      "R/d 0.551, 0.542, 0.513); NTHMP's 10 % for laboratory data")
# A single flagship run's R/d is one draw of a chaotic statistic: its tolerance is three
# standard deviations of the 8-member ensemble at the shipped dx = 5 mm (the flagship_ensemble
# record, members differing by a lattice jitter of 1e-6 dx); without that record, 0.06.
_SPH = "SPH, breaking: 3 standard deviations of the flagship_ensemble record at dx = 5 mm"


def _ensemble_sigma(name, values):
    rec = load_record("flagship_ensemble")
    if rec is None:
        return None
    rule = re.sub(r"_d\d+cm_\d+ppd$", "", name)  # flagship_depths: R_over_d{rule}_d15cm_30ppd
    f = rec["figures"].get(f"{rule}_std_dx5.0mm")
    return None if f is None else 3.0 * f["value"]


def _mean_tolerance(name, values):
    """An ensemble mean: three standard errors, 3 std / sqrt(members)."""
    std = values.get(name.replace("_mean_", "_std_"))
    return None if std is None else 3.0 * std / math.sqrt(ENSEMBLE_MEMBERS)


def _std_tolerance(name, values):
    """An ensemble's standard deviation: 0.8 of itself (three standard errors of a sample
    standard deviation from 8 members, 1 / sqrt(2 (n - 1)) = 0.27 each)."""
    std = values.get(name)
    return None if std is None else 0.8 * std


def _flagship_figures():
    out = []
    for name, what in (("R_over_d", "depth rule (2 dx of water)"), ("R_over_d_pair", "pair rule"),
                       ("R_over_d_film", "film rule")):
        out.append(Figure(name, LAB_RUNUP if name == "R_over_d" else
                          Reference("relative", 0.10, 0.5353, LAB_RUNUP.source + f"; {what}"),
                          rtol=0.0, atol=0.06, tolerance_source=_SPH, spread=_ensemble_sigma))
    out.append(Figure("ledger_defect_over_throughput",
                      Reference("max", 0.005, source="the design's ledger: 0.5 % of the interface throughput"),
                      rtol=0.0, atol=1e-3, tolerance_source="SPH: the ledger's own bound / 5"))
    return out


def _far(name, scene, key, ref, tier="fast", overrides=(), cost="seconds"):
    return Case(name, tier, f"{scene}: {key}", scene, [Figure(key, ref)], _from_error(key),
                overrides=list(overrides), cost=cost)


CASES = [
    _far("goutal_subcritical", "goutal_subcritical", "L1_h",
         Reference("max", 1e-4, source="Goutal & Maurel (1997) analytic; L1(h) <= 0.1 mm")),
    _far("goutal_transcritical", "goutal_transcritical", "L1_h",
         Reference("max", 2e-4, source="Goutal & Maurel (1997) analytic; L1(h) <= 0.2 mm")),
    Case("goutal_shock", "fast", "goutal_shock: L1(h) and the jump's position", "goutal_shock",
         [Figure("L1_h", Reference("max", 5e-4, source="Goutal & Maurel (1997) analytic; <= 0.5 mm")),
          Figure("shock_offset_cells", Reference("max", 1.0, source="jump within 1 cell of 11.666 m"))],
         _from_error("L1_h", "shock_offset_cells"), cost="seconds"),
    _far("bump_talk_shock", "bump_talk_shock", "shock_offset_cells",
         Reference("max", 1.0, source="the founding talk's bump: jump within 1 cell of 6.666 m")),
    _far("dam_break_ritter", "dam_break_ritter", "L1_h",
         Reference("max", 2e-3, source="Ritter (1892) analytic; L1(h) <= 2 mm (TELEMAC 7.2's figure)")),
    _far("dam_break_stoker", "dam_break_stoker", "L1_h",
         Reference("max", 1.5e-3, source="Stoker (1957) analytic; L1(h) <= 1.5 mm (CelerisAi's figure)")),
    Case("lake_at_rest_island", "fast", "lake_at_rest_island: max_abs_u", "lake_at_rest_island",
         [Figure("max_abs_u", Reference("max", 1e-10, source="well-balanced: at rest to round-off"),
                 rtol=0.0, atol=1e-12, tolerance_source="round-off itself: 1e-12 m/s")],
         _from_error("max_abs_u"), cost="seconds"),
    _far("solitary_runup_bp1", "solitary_runup_bp1", "runup_relative_error",
         Reference("max", 0.05, source="Synolakis (1987) analytic runup, NTHMP BP1")),
    _far("solitary_sgn", "solitary_sgn", "max_error_over_a",
         Reference("max", 0.0126, source="exact SGN solitary wave; Basilisk's 1.26 %")),
    _far("dispersion_kh1", "dispersion_kh1", "phase_speed_error",
         Reference("max", 0.01, source="Airy phase speed at kh = 1")),
    _far("dispersion_kh2", "dispersion_kh2", "phase_speed_error",
         Reference("max", 0.015, source="Airy phase speed at kh = 2")),
    _far("dispersion_kh3", "dispersion_kh3", "phase_speed_error",
         Reference("max", 0.015, source="Airy phase speed at kh = 3")),
    _far("solitary_runup_breaking", "solitary_runup_breaking", "relative_error",
         Reference("max", 0.10, source="Synolakis (1987) laboratory R/d at H/d = 0.3 (far field "
                   "alone, Manning n = 0.01)")),
    Case("prepass", "fast", "the far field's pre-pass (where waves break, where the near field goes) "
         "on six shipped scenes", "flagship_solitary_breaking",
         [Figure("flagship_interface_offset_m", Reference(
             "max", 0.25, source="the hand-placed flagship interface x = -1.5 m, within 0.25 m"),
             rtol=0.0, atol=0.0051, tolerance_source="one cell of the pre-pass (5 mm)"),
          Figure("hansen_svendsen_start_minus_lab_break_m", Reference(
              "below", 0.0, source="Hansen & Svendsen (1979) 031041: seaward of the break point x = 9.15 m"),
              rtol=0.0, atol=0.021, tolerance_source="one cell of the pre-pass (2 cm)"),
          Figure("bp1_runup_relative_error", Reference(
              "max", 0.05, source="Synolakis (1987) runup law, H/d = 0.019 (far field alone)")),
          Figure("nonbreaking_runup_relative_error", Reference(
              "max", 0.05, source="Synolakis (1987) runup law, H/d = 0.0185 (far field alone)")),
          Figure("wrong_verdicts", Reference(
              "max", 0.0, source="breaking on 3 scenes (flagship, breaking runup, Hansen & Svendsen), "
              "no near field needed on 3 (two non-breaking solitary waves, regular waves on a flat bed)"),
              rtol=0.0, atol=0.0, tolerance_source="a count")],
         _analysis("cases.analyses.prepass:figures", (
             "flagship_interface_offset_m", "hansen_svendsen_start_minus_lab_break_m",
             "bp1_runup_relative_error", "nonbreaking_runup_relative_error", "wrong_verdicts")),
         runs_scene=False, cost="about 30 seconds"),
    Case("flagship", "fast", "the README's main job: the coupled flagship's runup at its shipped "
         "resolution (dx = 5 mm)", "flagship_solitary_breaking", _flagship_figures(), _runup,
         cost="about 2.5 minutes on 2 cores"),
    Case("flagship_ensemble", "full", "the flagship's runup over 8 members per dx (lattice jitter "
         "1e-6 dx) at dx = 10, 7.5 and 5 mm: mean and standard deviation by each rule",
         "flagship_solitary_breaking",
         [Figure(f"R_over_d{rule}_{stat}_dx{d}mm",
                 LAB_RUNUP if stat == "mean" else Reference("report"), rtol=0.0, atol=0.0,
                 spread=_mean_tolerance if stat == "mean" else _std_tolerance,
                 tolerance_source=("3 standard errors of the mean, 3 std / sqrt 8" if stat == "mean"
                                   else "0.8 std: 3 standard errors of a sample standard deviation "
                                   "from 8 members"))
          for d in ("10.0", "7.5", "5.0") for rule in ("", "_pair", "_film")
          for stat in ("mean", "std")],
         _ensemble, runs_scene=False, reads_study=True, cost="about 30 minutes on 2 cores"),
    Case("flagship_depths", "full", "the flagship's wave and beach at d = 0.15 and 0.20 m, Froude-scaled, "
         "the near field's default numerics, 20 and 30 particles per depth: R/d against the laboratory",
         "flagship_solitary_breaking",
         [Figure(f"R_over_d{rule}_d{round(d * 100)}cm_{ppd}ppd",
                 LAB_RUNUP if not rule else Reference("relative", 0.10, 0.5353,
                                                      LAB_RUNUP.source + f"; {rule[1:]} rule"),
                 rtol=0.0, atol=0.06, tolerance_source=_SPH, spread=_ensemble_sigma)
          for d, ppd in ((0.15, 20), (0.15, 30), (0.20, 20), (0.20, 30)) for rule in ("", "_pair", "_film")],
         _analysis("cases.analyses.coupled:flagship_depths", tuple(
             f"R_over_d{rule}_d{round(d * 100)}cm_{ppd}ppd" for d, ppd in
             ((0.15, 20), (0.15, 30), (0.20, 20), (0.20, 30)) for rule in ("", "_pair", "_film"))),
         runs_scene=False, cost="about 12 minutes on one core"),
    Case("coupled_runup_nonbreaking", "full", "the same beach at H/d = 0.0185: runup against the "
         "analytic value", "coupled_runup_nonbreaking",
         [Figure(f"runup_relative_error{rule}", Reference(
             "max", 0.05, source="Synolakis (1987) analytic runup 2.831 sqrt(cot beta) (H/d)^(5/4) d"
             + (f"; {rule[1:]} rule" if rule else "; depth rule")), rtol=0.0, atol=0.01,
             tolerance_source="SPH, non-breaking: 1 % of the runup (no ensemble)")
          for rule in ("", "_pair", "_film")],
         _runup_nonbreaking, cost="about 20 minutes on one core"),
    Case("coupled_breaking_slope", "full", "regular waves breaking on a 1:34.25 slope: surf-zone wave "
         "height and setup against Hansen & Svendsen (1979)", "coupled_breaking_slope",
         [Figure("surf_H_volume_max_rel_error", Reference("max", 0.15, source="Hansen & Svendsen "
                 "(1979) test 031041, x >= 9.3 m, particles' water"), rtol=0.0, atol=0.02,
                 tolerance_source="SPH, breaking: 2 points (no ensemble; the per-window spread is 0.5 points)"),
          Figure("surf_setup_volume_rms_over_range", Reference("max", 0.15, source="RMS setup error over "
                 "the data's range, particles' water"), rtol=0.0, atol=0.03,
                 tolerance_source="SPH, breaking: 3 points (no ensemble; shorter windows read 4-7 points more)"),
          Figure("surf_H_max_rel_error", Reference("report", source="kernel-sum surface"), rtol=0.0,
                 atol=0.03, tolerance_source="SPH, breaking: 3 points (no ensemble)"),
          Figure("surf_setup_rms_over_range", Reference("report", source="kernel-sum surface"),
                 rtol=0.0, atol=0.05, tolerance_source="SPH, breaking: 5 points (no ensemble)")],
         _breaking_slope, cost="about 85 minutes on one core"),
    Case("sph_still_tank", "full", "SPH still tank (H = 0.5 m, dx = H/50, 5 s): hydrostatic bed "
         "pressure and spurious speed", "sph_still_tank",
         [Figure("bed_pressure_over_hydrostatic_minus_1", Reference("max", 0.01, source="hydrostatic"),
                 rtol=0.0, atol=5e-4, tolerance_source="SPH at rest: a tenth of a percent's half"),
          Figure("speed_p99_over_sqrt_gH", Reference("max", 0.01, source="at rest: 1 % of sqrt(g H), "
                 "its largest after the first second"),
                 rtol=0.2, atol=0.0, tolerance_source="SPH noise: 20 % of its level"),
          Figure("speed_p99_last_second_over_sqrt_gH", Reference("max", 0.01, source="at rest: 1 % of "
                 "sqrt(g H) over the last second"),
                 rtol=0.2, atol=0.0, tolerance_source="SPH noise: 20 % of its level")],
         _analysis("cases.analyses.sph_tank:still_tank",
                   ("bed_pressure_over_hydrostatic_minus_1", "speed_p99_over_sqrt_gH",
                    "speed_p99_last_second_over_sqrt_gH")),
         runs_scene=False, cost="about 4 minutes on 2 cores"),
    Case("sph_dam_break", "full", "SPH dam break (a = 1 m, dx = a/100): surge front against "
         "Koshizuka & Oka's MPS and Martin & Moyce", "sph_dam_break",
         [Figure("front_max_relative_error_mps", Reference("max", 0.05, source="Koshizuka & Oka (1996) "
                 "MPS, 0.5 < T <= 3"), rtol=0.0, atol=0.005, tolerance_source="SPH front: half a point"),
          Figure("front_speed_relative_error_martin_moyce", Reference("max", 0.05, source="Martin & "
                 "Moyce (1952), dZ/dT over 1.5 <= Z <= 3.8"), rtol=0.0, atol=0.005,
                 tolerance_source="SPH front: half a point")],
         _analysis("cases.analyses.sph_tank:dam_break_front",
                   ("front_max_relative_error_mps", "front_speed_relative_error_martin_moyce")),
         runs_scene=False, cost="about 5 minutes on 2 cores"),
    Case("sph_bump_subcritical", "full", "SPH subcritical bump between a discharge inlet and a level "
         "outlet (dx = 2.5 cm): depth against the analytic steady state", "sph_bump_subcritical",
         [Figure("max_rel_depth_error", Reference("max", 0.03, source="analytic shallow-water steady "
                 "state, q = 0.25, outlet 0.5 m"), rtol=0.0, atol=0.003,
                 tolerance_source="SPH steady flow: 0.3 points")],
         _analysis("cases.analyses.sph_open:bump_subcritical", ("max_rel_depth_error",)),
         runs_scene=False, cost="about 8 minutes on one core"),
    Case("sph_bump_from_rest", "full", "the talk's bump from still water, no term named, at three "
         "subcritical pairs (dx = 2.5 cm; q ramped up over 1.5 seiche periods): the surface's mean "
         "over the next period against the analytic steady state", "sph_bump_subcritical",
         [Figure(f"max_rel_depth_error_q{round(100 * q)}_h{round(100 * o)}",
                 Reference("max", 0.03, source=f"analytic shallow-water steady state, q = {q}, outlet "
                           f"{o} m, away from the buffers"), rtol=0.0, atol=0.003,
                 tolerance_source="SPH steady flow: 0.3 points")
          for q, o in BUMP_PAIRS],
         _analysis("cases.analyses.sph_open:bump_pairs", tuple(
             f"max_rel_depth_error_q{round(100 * q)}_h{round(100 * o)}" for q, o in BUMP_PAIRS)),
         runs_scene=False, cost="about 40 minutes on 2 cores"),
    Case("sph_bump_shock", "full", "SPH bump with a stationary hydraulic jump (q = 0.18, outlet "
         "0.33 m, dx = 2 cm, 40 s): the jump's position", "sph_bump_shock",
         [Figure(name, Reference("max", 0.3, source="analytic shallow-water jump at 6.666 m; "
                 "within 0.3 m"), rtol=0.0, atol=0.04,
                 tolerance_source="SPH, a turbulent jump: two particle spacings")
          for name in ("x_jump_error", "x_jump_mid_height_error")],
         _analysis("cases.analyses.sph_open:bump_shock", ("x_jump_error", "x_jump_mid_height_error")),
         runs_scene=False, cost="about 17 minutes on one core"),
    Case("sph_uniform_channel", "full", "SPH uniform channel between open sides (dx = 2 cm, 24 s): "
         "volume drift", "sph_uniform_channel",
         [Figure("volume_drift", Reference("max", 0.01, source="<= 1 % over 5 flow-through times"),
                 rtol=0.0, atol=0.002, tolerance_source="SPH open flow: 0.2 points")],
         _analysis("cases.analyses.sph_open:uniform", ("volume_drift",)),
         runs_scene=False, cost="a few minutes on 2 cores"),
    Case("coupled_solitary_into_sph", "full", "solitary waves a/h = 0.1 and 0.3 from the SGN far field "
         "3 m into SPH at 20 and 30 particles per depth, defaults only: crest, reflection, ledger",
         "coupled_solitary",
         [Figure(f"{f}_a{a}_{ppd}ppd", Reference("max", bound, source=src), rtol=0.0, atol=tol,
                 tolerance_source=tsrc)
          for a, ppd in SOLITARY_TAGS
          for f, bound, src, tol, tsrc in (
              ("crest_error_kernel", 0.03, "crest 3 m into SPH within 3 % of the far field alone's "
               "(kernel-sum surface, the gauge zeroed on the still water)", 0.005,
               "SPH, non-breaking: half a point"),
              ("crest_error_volume", 0.03, "the same from the particles' volume", 0.005,
               "SPH, non-breaking: half a point"),
              ("reflected", 0.03, "<= 3 % of the incident amplitude", 0.003,
               "SPH, non-breaking: 0.3 points"),
              ("defect_over_throughput", 0.005, "coupled ledger within 0.5 % of the interface "
               "throughput", 0.001, "SPH: 0.1 points"))],
         _analysis("cases.analyses.coupled:solitary_cases", tuple(
             f"{f}_a{a}_{ppd}ppd" for a, ppd in SOLITARY_TAGS
             for f in ("crest_error_kernel", "crest_error_volume", "reflected", "defect_over_throughput"))),
         runs_scene=False, cost="about 35 minutes on 2 cores"),
    Case("coupled_solitary", "full", "a solitary wave a/h = 0.1 through the interface: reflection "
         "and interface depth agreement", "coupled_solitary",
         [Figure("reflected_raw", Reference("max", 0.03, source="<= 3 % of the incident amplitude "
                 "(DualSPHysics' open boundaries: < 5 %, Verbrugghe et al. 2019)"), rtol=0.0, atol=0.003,
                 tolerance_source="SPH, non-breaking: 0.3 points"),
          Figure("rms_over_dx", Reference("max", 0.5, source="RMS(h_SPH - h_far) <= 0.5 dx"), rtol=0.0,
                 atol=0.02, tolerance_source="SPH, non-breaking")],
         _analysis("cases.analyses.coupled:solitary", ("reflected_raw", "rms_over_dx")),
         runs_scene=False, cost="about 4 minutes on one core"),
]
CASE_BY_NAME = {c.name: c for c in CASES}


# ---------------------------------------------------------------------------
# records
# ---------------------------------------------------------------------------

def record_path(name, directory=None):
    return Path(directory or RECORDS_DIR) / f"{name}.json"


def load_record(name, directory=None):
    p = record_path(name, directory)
    if not p.exists():
        return None
    return json.loads(p.read_text())


def make_record(case, values, wall, prov=None):
    """The record of ``values``; ``prov``: the run folder's own provenance (commit, machine), when
    the figures were read from a run folder, else this checkout's and this machine's."""
    if prov is None:
        head, dirty = commit()
        prov = {"commit": head, "dirty": dirty, "machine": machine()}
    figs = {}
    for f in case.figures:
        v = values.get(f.name)
        v = None if v is None else float(v)  # numpy scalars from an analysis: plain JSON numbers
        figs[f.name] = {"value": v, "tolerance": f.tolerance(v, values) if v is not None else None,
                        "tolerance_source": f.tolerance_source,
                        "reference": f.reference.as_dict(), "acceptance": f.reference.text(),
                        "meets_reference": f.reference.meets(v) if v is not None else False}
    return {"case": case.name, "tier": case.tier, "description": case.description,
            "scene": case.scene, "overrides": [[k, v] for k, v in case.overrides],
            "figures": figs, "wall_seconds": wall, "commit": prov["commit"], "dirty": prov["dirty"],
            "machine": prov["machine"], "written": datetime.now(timezone.utc).isoformat(timespec="seconds")}


def evaluate_case(case, workdir, run_dir=None):
    """Run (or, with ``run_dir``, read) the case; return ({figure: value}, wall seconds, provenance).

    The provenance is the run folder's (its summary's) with ``run_dir``, else None (this run's).
    """
    t0 = wallclock.perf_counter()
    workdir = Path(workdir)
    prov = None
    if run_dir is not None and case.reads_study:
        values = case.evaluate(run_dir, None)
        prov = _study_provenance(run_dir)
        wall = sum(json.loads(p.read_text())["wall_seconds"]["total"]
                   for p in Path(run_dir).glob("runs/*/summary.json"))
        return values, wall, prov
    if run_dir is not None:
        if not case.runs_scene:
            raise ValidationError(f"--run-dir: case {case.name!r} runs its own analysis, not one "
                                  f"run folder; rerun it without --run-dir")
        run_dir = Path(run_dir)
        summary = _summary_of(case, run_dir)
        wall = summary["wall_seconds"]["total"]
        prov = summary.get("provenance")
        if prov is None:
            raise ValidationError(f"--run-dir {run_dir}: its summary.json does not say which commit "
                                  f"and machine ran it; rerun the case")
    elif case.runs_scene:
        run_dir = workdir / case.name
        summary = _run(case, run_dir)
        wall = None
    else:
        run_dir = workdir / case.name
        run_dir.mkdir(parents=True, exist_ok=True)
        summary = None
        wall = None
    values = case.evaluate(run_dir, summary)
    if wall is None:
        wall = wallclock.perf_counter() - t0
    return values, wall, prov


def _summary_of(case, run_dir):
    """The summary of a finished run folder of the case's scene (refused otherwise)."""
    from .scene import load_scene
    p = run_dir / "summary.json"
    if not p.exists():
        raise ValidationError(f"--run-dir {run_dir}: no summary.json (not a run folder)")
    s = json.loads(p.read_text())
    if s.get("status") != "completed":
        raise ValidationError(f"--run-dir {run_dir}: the run is {s.get('status')!r}, not completed")
    saved = json.loads((run_dir / "scene.json").read_text())
    want = load_scene(case.scene, case.overrides).raw
    if saved["raw"] != want:
        raise ValidationError(f"--run-dir {run_dir}: its scene differs from case {case.name!r}'s "
                              f"({case.scene} with {case.overrides or 'no overrides'})")
    return s


def select(tier=None, names=None):
    if names:
        unknown = [n for n in names if n not in CASE_BY_NAME]
        if unknown:
            raise ValidationError(f"--case {unknown[0]}: unknown; cases: {', '.join(CASE_BY_NAME)}")
        return [CASE_BY_NAME[n] for n in names]
    tier = tier or "fast"
    if tier not in TIERS:
        raise ValidationError(f"--tier {tier!r}: allowed {', '.join(TIERS)}")
    return [c for c in CASES if c.tier == "fast" or tier == "full"]


def compare(case, values, record):
    """Rows (case, figure, record, now, tolerance, reference text, pass, meets reference)."""
    rows = []
    for f in case.figures:
        now = values.get(f.name)
        rec = None if record is None else record["figures"].get(f.name, {})
        old = None if rec is None else rec.get("value")
        tol = None if rec is None else rec.get("tolerance")
        if old is None or now is None or tol is None:
            ok = None
        else:
            ok = bool(abs(now - old) <= tol)
        rows.append({"case": case.name, "figure": f.name, "record": old, "now": now,
                     "tolerance": tol, "reference": f.reference.text(), "pass": ok,
                     "meets_reference": f.reference.meets(now) if now is not None else False})
    return rows


def _fmt(v):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "NO"
    return f"{v:.4g}"


def table(rows):
    head = ("case", "figure", "record", "now", "tolerance", "reference", "ref", "pass")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        ok = "no record" if r["pass"] is None else ("pass" if r["pass"] else "REGRESSION")
        lines.append("| " + " | ".join([r["case"], r["figure"], _fmt(r["record"]), _fmt(r["now"]),
                                        _fmt(r["tolerance"]), r["reference"],
                                        _fmt(r["meets_reference"]) if r["meets_reference"] is not None
                                        else "-", ok]) + " |")
    return "\n".join(lines)


def prov_commit(prov):
    """The commit a record written now would name: the run folder's, else this checkout's."""
    return prov["commit"] if prov is not None else commit()[0]


def validate(cases, out=None, write=False, run_dir=None, records_dir=None, log=sys.stderr):
    """Rerun ``cases``; return (rows, failures). Writes records with ``write``."""
    rows, failures = [], []
    tmp = None
    if out is None:
        tmp = tempfile.TemporaryDirectory(prefix="wavecouple-validate-")
        out = tmp.name
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        for case in cases:
            print(f"validate {case.name} ({case.tier}; {case.cost}) ...", file=log, flush=True)
            record = load_record(case.name, records_dir)
            try:
                values, wall, prov = evaluate_case(case, out, run_dir)
            except ValidationError as e:
                if run_dir is not None:  # the folder given is not this case's: invalid input
                    raise
                failures.append(f"{case.name}: {e}")
                rows += compare(case, {}, record)
                continue
            print(f"  {wall:.0f} s", file=log, flush=True)
            case_rows = compare(case, values, record)
            rows += case_rows
            now = json.dumps(make_record(case, values, wall, prov), indent=1) + "\n"
            (out / f"{case.name}.now.json").write_text(now)
            if write:
                # the record it replaces (from another commit), kept as "previous": the docs show what
                # the rewrite moved; a rewrite at the same commit keeps the previous it had
                previous = None if record is None else (
                    {"commit": record.get("commit"), "written": record.get("written"),
                     "figures": {k: f["value"] for k, f in record["figures"].items()}}
                    if record.get("commit") != prov_commit(prov) else record.get("previous"))
                if previous:
                    now = json.dumps({**json.loads(now), "previous": previous}, indent=1) + "\n"
                p = record_path(case.name, records_dir)
                p.parent.mkdir(parents=True, exist_ok=True)
                p.write_text(now)
            elif any(r["pass"] is False for r in case_rows):
                failures.append(f"{case.name}: " + ", ".join(
                    f"{r['figure']} {_fmt(r['now'])} against the record's {_fmt(r['record'])} "
                    f"+- {_fmt(r['tolerance'])}" for r in case_rows if r["pass"] is False))
    finally:
        if tmp is not None:
            tmp.cleanup()
    return rows, failures


# ---------------------------------------------------------------------------
# the docs' tables, from the records
# ---------------------------------------------------------------------------

README_START = "<!-- validation-records:start (generated by `wavecouple validate --docs`) -->"
README_END = "<!-- validation-records:end -->"


def all_records(records_dir=None):
    out = []
    for case in CASES:
        r = load_record(case.name, records_dir)
        if r is not None:
            out.append((case, r))
    return out


def summary_table(records):
    """The README's table: one row per figure with an acceptance (an ensemble's mean with its std)."""
    lines = ["| case | figure | value | acceptance | meets | wall s | tier |",
             "|---|---|---|---|---|---|---|"]
    for case, r in records:
        figs = r["figures"]
        for name, f in figs.items():
            if f["reference"]["kind"] == "report":
                continue
            value = _fmt(f["value"])
            std = figs.get(name.replace("_mean_", "_std_")) if "_mean_" in name else None
            if std is not None:
                value += f" +- {_fmt(std['value'])}"
            lines.append(f"| {case.name} | {name} | {value} | {f['acceptance']} | "
                         f"{_fmt(f['meets_reference'])} | {_fmt(r['wall_seconds'])} | {case.tier} |")
    return "\n".join(lines)


def docs_page(records):
    """docs/validation.md: every record in full, with where and when it was computed."""
    out = ["# Validation records", "",
           "Generated by `wavecouple validate --docs` from `cases/records/*.json`; each record is",
           "written by `wavecouple validate --case NAME --write`, which reruns its case. A rerun",
           "(`wavecouple validate --tier fast|full`) fails where a figure leaves its tolerance.",
           "Do not edit this page by hand.", ""]
    changes = changes_table(records)
    if changes:
        out += ["## What the last rewrite of each record moved", "",
                "Where a record was rewritten (`--write`) at another commit, the figures of the record it",
                "replaced beside its own (the record's git log says why it moved).", "", changes, ""]
    for case, r in records:
        m = r["machine"]
        out += [f"## {case.name}", "", r["description"], "",
                f"Scene `{r['scene']}`" + (f" with {r['overrides']}" if r["overrides"] else "") +
                f"; tier {r['tier']}; {r['wall_seconds']:.0f} s wall; commit "
                f"{(r['commit'] or 'unknown')[:10]}{' (with local changes)' if r['dirty'] else ''}; "
                f"{r['written']}.", "",
                f"Computed on {m['processor']} ({m['cores']} cores; {', '.join(m['isa'])}), "
                f"Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}, llvmlite "
                f"{m['llvmlite']}, {m['blas']}, {m['numba_threads']} numba threads.", "",
                "| figure | value | tolerance | acceptance | meets | reference | tolerance from |",
                "|---|---|---|---|---|---|---|"]
        for name, f in r["figures"].items():
            out.append(f"| {name} | {_fmt(f['value'])} | {_fmt(f['tolerance'])} | {f['acceptance']} | "
                       f"{_fmt(f['meets_reference']) if f['meets_reference'] is not None else '-'} | "
                       f"{f['reference']['source']} | {f['tolerance_source']} |")
        out.append("")
    return "\n".join(out)


def changes_table(records):
    """Each rewritten record's figures before and after its last rewrite (the record it replaced)."""
    lines = ["| case | figure | before | after | before's commit | after's commit |",
             "|---|---|---|---|---|---|"]
    for case, r in records:
        prev = r.get("previous")
        if not prev:
            continue
        for name, f in r["figures"].items():
            lines.append(f"| {case.name} | {name} | {_fmt(prev['figures'].get(name))} | {_fmt(f['value'])} | "
                         f"{(prev['commit'] or 'unknown')[:10]} | {(r['commit'] or 'unknown')[:10]} |")
    return "\n".join(lines) if len(lines) > 2 else ""


def write_docs(root=None, records_dir=None):
    """Regenerate docs/validation.md and the README's table between its markers; return the paths."""
    root = Path(root or Path(__file__).resolve().parents[1])
    records = all_records(records_dir)
    page = root / "docs" / "validation.md"
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(docs_page(records) + "\n")
    written = [page]
    readme = root / "README.md"
    if readme.exists():
        text = readme.read_text()
        if README_START in text and README_END in text:
            a = text.index(README_START) + len(README_START)
            b = text.index(README_END)
            readme.write_text(text[:a] + "\n" + summary_table(records) + "\n" + text[b:])
            written.append(readme)
    return written
