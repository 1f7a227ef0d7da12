"""Far field: 1D finite-volume shallow-water model (well-balanced, positivity-preserving).

Knows nothing of SPH. See ``model.ShallowWater1D``.
"""
from pathlib import Path as _Path

from ._cache import refresh_stale_cache as _refresh

_refresh(_Path(__file__).resolve().parent)

from .dispersion import BreakingEtaOverH, DispersionSGN
from .model import BlowUp, ShallowWater1D
from .terms import Discharge, External, FrictionManning, Level, Open, Wall, Wave

__all__ = ["BlowUp", "ShallowWater1D", "BreakingEtaOverH", "DispersionSGN", "Discharge", "External", "FrictionManning",
           "Level", "Open", "Wall", "Wave"]
