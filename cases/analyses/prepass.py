"""The pre-pass's figures (``cases.prepass``): its verdicts and places on the shipped scenes.

- The flagship: the interface it chooses against the hand-placed one (x = -1.5 m).
- Hansen & Svendsen's slope: its near field's start against the laboratory's break
  point (the largest measured wave height of test 031041, x = 9.15 m): negative is seaward.
- The non-breaking solitary waves on the flagship's beach (H/d = 0.019 and 0.0185, d = 1 m):
  the far field's runup against Synolakis's (1987) law R/d = 2.831 sqrt(cot beta) (H/d)^(5/4).
- Verdicts: breaking on the flagship, the solitary breaking runup and Hansen & Svendsen; none on
  the two non-breaking solitary waves and the regular waves on a flat bed.
"""
import math

import numpy as np

BREAKING = ("flagship_solitary_breaking", "solitary_runup_breaking", "coupled_breaking_slope")
NOT_BREAKING = ("solitary_runup_bp1", "coupled_runup_nonbreaking", "coupled_regular_waves")


def _run(name):
    from cases import prepass
    from cases.scene import load_scene
    scene = load_scene(name)
    pp = prepass.run_prepass(scene.raw, name=name)
    return scene, pp, prepass.suggest(pp, scene.raw)


def synolakis_runup(h_over_d, cot_beta=19.85):
    return 2.831 * math.sqrt(cot_beta) * h_over_d ** 1.25


def figures():
    from cases.references import load_hansen_svendsen
    out = {}
    wrong = 0
    seconds = []
    for name in BREAKING + NOT_BREAKING:
        scene, pp, s = _run(name)
        seconds.append(pp.wall_seconds)
        wrong += int(s["near_field"] != (name in BREAKING))
        if name == "flagship_solitary_breaking":
            out["flagship_interface_offset_m"] = s["x"][0] - scene.farfield.x[1]
        elif name == "coupled_breaking_slope":
            x, height, _ = load_hansen_svendsen("031041")
            out["hansen_svendsen_start_minus_lab_break_m"] = s["x"][0] - float(x[np.argmax(height)])
        elif name == "solitary_runup_bp1":
            out["bp1_runup_relative_error"] = pp.runup / synolakis_runup(0.019) - 1.0
        elif name == "coupled_runup_nonbreaking":
            out["nonbreaking_runup_relative_error"] = pp.runup / synolakis_runup(0.0185) - 1.0
    out["wrong_verdicts"] = float(wrong)
    out["prepass_seconds"] = seconds
    print(out)
    return out
