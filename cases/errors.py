"""The error every module of the application layer raises for bad input."""


class SceneError(ValueError):
    """An invalid scene: the message names the key and what is allowed."""


import json as _json
import math as _math
import re as _re

# bounds every number of a scene meets: beyond, the models' arithmetic overflows or underflows
MAX_ABS = 1e15
MIN_POSITIVE = 1e-12


def number(d, key, path, default=None, required=None, positive=False, nonnegative=False, lo=None,
           hi=None, integer=False):
    """The number ``d[key]`` checked, as float (int with ``integer``); ``default`` where it is absent.

    The one checker of the scene's numbers: a SceneError names ``path`` + ``key`` (``path`` the
    dotted prefix, "" at the top), the value and what is allowed. ``required``: the text of the
    error when the key is absent (it is then required), e.g. "a number > 0".
    """
    name = f"{path}{key}"
    if key not in d:
        if required:
            raise SceneError(f"{name}: required, {required}")
        return default
    v = d[key]
    if integer and (isinstance(v, bool) or not isinstance(v, int)):
        raise SceneError(f"{name} = {v!r}: must be an integer")
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise SceneError(f"{name} = {v!r}: must be a number")
    if not _math.isfinite(v):
        raise SceneError(f"{name} = {v!r}: must be finite")
    if positive and not v > 0:
        raise SceneError(f"{name} = {v!r}: must be > 0")
    if nonnegative and not v >= 0:
        raise SceneError(f"{name} = {v!r}: must be >= 0")
    if lo is not None and not v >= lo:
        raise SceneError(f"{name} = {v!r}: must be >= {lo:g}")
    if hi is not None and not v <= hi:
        raise SceneError(f"{name} = {v!r}: must be <= {hi:g}")
    if abs(v) > MAX_ABS:
        raise SceneError(f"{name} = {v!r}: must be at most {MAX_ABS:g} in magnitude")
    if positive and v < MIN_POSITIVE:
        raise SceneError(f"{name} = {v!r}: must be at least {MIN_POSITIVE:g}")
    return int(v) if integer else float(v)


def key_text(k):
    """A key as the user wrote it, quoted (TOML-style) when it is not a bare key."""
    return k if _re.fullmatch(r"[A-Za-z0-9_-]+", k) else _json.dumps(k)


def table(d, path, allowed, label, not_a_table=None):
    """``d`` checked to be a table whose keys are all in ``allowed``; SceneError otherwise.

    ``path``: the dotted prefix of its keys ("" at the top), ``label``: its name in messages,
    ``not_a_table``: the message when it is not a table (default: "LABEL: must be a table, got ...").
    """
    if not isinstance(d, dict):
        raise SceneError(not_a_table or f"{label}: must be a table, got {type(d).__name__} {d!r}")
    unknown = sorted(set(d) - set(allowed))
    if unknown:
        raise SceneError(f"{path}{key_text(unknown[0])}: unknown key; allowed in [{label}]: {', '.join(sorted(allowed))}")
    return d
