"""Far field: 1D finite-volume shallow-water model (well-balanced, positivity-preserving).

Knows nothing of SPH. See ``model.ShallowWater1D``.
"""
from .model import BlowUp, ShallowWater1D
from .terms import Discharge, External, FrictionManning, Level, Open, Wall, Wave

__all__ = ["BlowUp", "ShallowWater1D", "Discharge", "External", "FrictionManning",
           "Level", "Open", "Wall", "Wave"]
