"""Near field: 2D vertical-plane weakly-compressible SPH with walls, a bed and free-surface output.

Knows nothing of waves1d. See ``model.WCSPH2D``; numerics in ``kernels.py``,
storage in ``particles.py``, optional terms in ``terms.py``.
"""
from .model import BlowUp, Columns, WCSPH2D, column_state
from .particles import CapacityError, Particles
from .terms import (DensityDiffusionFourtakas, DensityDiffusionMolteni, KernelGradientCorrection,
                    ViscosityArtificial, ViscosityLaminar, Wall)

__all__ = ["BlowUp", "Columns", "WCSPH2D", "column_state", "CapacityError", "Particles",
           "DensityDiffusionFourtakas", "DensityDiffusionMolteni", "KernelGradientCorrection",
           "ViscosityArtificial", "ViscosityLaminar", "Wall"]
