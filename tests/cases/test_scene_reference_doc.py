"""docs/scene_format.md, the scene reference users get, documents every key the validator accepts.

The keys are read from the validator's own source: every string in the key sets it checks a
table against (the sets passed to ``_table`` and the module-level key sets of ``cases.scene``
and ``cases.nearfield``), and the keys of each near-field term model. Each must appear in the
reference as a code span (`key`); and each key a reference table lists in its first column must
be one the validator accepts (no documented key that does not exist).
"""
import ast
import re
from pathlib import Path

import cases.nearfield as N
import cases.scene as S

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "scene_format.md").read_text()
def accepted_keys():
    """Every string of a set literal of strings in the two validators (the key sets they check
    tables against), the near-field sides' and term models' keys."""
    keys = set()
    for mod in (S, N):
        tree = ast.parse(Path(mod.__file__).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Set) and node.elts and all(
                    isinstance(e, ast.Constant) and isinstance(e.value, str) for e in node.elts):
                keys |= {e.value for e in node.elts}
    for side in N.SIDE_KEYS.values():
        keys |= set(side)
    for params, _ in N.VISCOSITY_MODELS.values():
        keys |= set(params)
    keys |= set(N._COUPLED_CHOICES)
    return keys


def test_every_accepted_key_is_in_the_scene_reference():
    keys = accepted_keys()
    assert {"duration", "dx", "viscosity", "measure_distance", "alpha_broken", "zero_mean_flux"} <= keys
    missing = sorted(k for k in keys if f"`{k}`" not in DOC)
    assert not missing, f"keys the validator accepts but docs/scene_format.md does not document: {missing}"


def test_every_key_the_reference_tables_list_exists():
    keys = accepted_keys()
    # the scene's tables: not the runup rules' and ensembles' (summary figures), not the run folder's
    scene_part = DOC[:DOC.index("## Runup")] + DOC[DOC.index("## `[reference]`"):DOC.index("## Command line")]
    listed = set(re.findall(r"^\| `([a-z_]+)` \|", scene_part, flags=re.M))
    assert len(listed) > 40
    # rows whose first column is a value (a model or kind name), not a key
    values = set(N.VISCOSITY_MODELS) | {"fourtakas", "antuono", "molteni", "sine", "solitary",
                                        "cnoidal", "wall", "open", "discharge", "level", "wave",
                                        "farfield", "nearfield", "sgn", "manning"}
    unknown = sorted(k for k in listed - keys - values)
    assert not unknown, f"docs/scene_format.md lists keys the validator does not accept: {unknown}"
