#!/usr/bin/env python
"""Run the headline far-field scenes and print their errors against the references.

Prints a markdown table (scene, reference, figure, acceptance, wall time) for
the README. Asserts nothing; the tests assert the acceptance figures.

    python benchmarks/farfield_validation.py
"""
import sys
import tempfile
from pathlib import Path

from cases.runloop import run_scene
from cases.scene import UNSET, load_scene

ROWS = [
    ("goutal_subcritical", [], "L1_h", "L1(h) <= 0.1 mm", 1e3, "mm"),
    ("goutal_subcritical", [("farfield.cells", 250)], "L1_h", "(250 cells: >= 3x the 500-cell error)", 1e3, "mm"),
    ("goutal_transcritical", [], "L1_h", "L1(h) <= 0.2 mm", 1e3, "mm"),
    ("goutal_shock", [], "L1_h", "L1(h) <= 0.5 mm", 1e3, "mm"),
    ("goutal_shock", [], "shock_offset_cells", "jump within 1 cell of 11.666 m", 1, "cells"),
    ("bump_talk_subcritical", [], "L1_h", "(talk's 10 m channel)", 1e3, "mm"),
    ("bump_talk_shock", [], "shock_offset_cells", "jump within 1 cell of 6.666 m", 1, "cells"),
    ("dam_break_ritter", [], "L1_h", "L1(h) <= 2 mm (TELEMAC 7.2)", 1e3, "mm"),
    ("dam_break_stoker", [], "L1_h", "L1(h) <= 1.5 mm (CelerisAi 1.85)", 1e3, "mm"),
    ("lake_at_rest_island", [], "max_abs_u", "|u| <= 1e-10", 1, "m/s"),
    ("solitary_runup_bp1", [], "runup_relative_error", "runup within 5 % of analytic 0.091 d (vs 2.831 formula here)", 100, "%"),
    ("solitary_sgn", [], "max_error_over_a", "max|eta-exact|/a <= 1.26 % (Basilisk)", 100, "%"),
    ("dispersion_kh1", [], "phase_speed_error", "phase speed within 1 % of Airy", 100, "%"),
    ("dispersion_kh1", [("farfield.dispersion", UNSET)], "phase_speed_error", "(no dispersion: +14.6 %)", 100, "%"),
    ("dispersion_kh2", [], "phase_speed_error", "within 1.5 %", 100, "%"),
    ("dispersion_kh3", [], "phase_speed_error", "within 1.5 %", 100, "%"),
    ("solitary_runup_breaking", [], "relative_error", "R/d vs laboratory (report)", 100, "%"),
    ("solitary_runup_breaking", [("farfield.friction", UNSET)], "relative_error",
     "(no friction: thin swash tongue)", 100, "%"),
]


def main():
    print("| scene | variant | figure | value | acceptance | wall s |")
    print("| --- | --- | --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory() as tmp:
        cache = {}
        for name, over, key, accept, scale, unit in ROWS:
            tag = (name, repr(over))
            if tag not in cache:
                scene = load_scene(name, over)
                cache[tag] = run_scene(scene, Path(tmp) / f"{name}{len(cache)}", progress=False)
            s = cache[tag]
            err = s.get("error", {})
            value = err.get(key)
            variant = ", ".join(f"{k}={'unset' if v is UNSET else v}" for k, v in over) or "default"
            shown = "n/a" if value is None else f"{value * scale:.3g} {unit}"
            print(f"| {name} | {variant} | {key} | {shown} | {accept} | "
                  f"{s['wall_seconds']['total']:.2f} |")
            sys.stdout.flush()


if __name__ == "__main__":
    main()
