"""A study's specification: the variants of a scene, from the command line or a study file (``cases.study``)."""
import itertools
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path


from ..scene import UNSET, SceneError, load_scene, parse_override


STUDIES_DIR = Path(__file__).resolve().parent.parent / "studies"


REFERENCES = ("analytic", "data", "finest")


class StudyError(SceneError):
    """Invalid study input (a SceneError, so the CLI exits with status 2)."""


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
