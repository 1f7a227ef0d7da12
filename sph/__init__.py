"""Near field: 2D vertical-plane weakly-compressible SPH with walls, a bed and free-surface output.

Knows nothing of waves1d. See ``model.WCSPH2D``; numerics in ``kernels.py``,
storage in ``particles.py``, optional terms in ``terms.py``.
"""
import os as _os

# Idle OpenMP threads sleep instead of spinning: on a machine shared with other
# processes a spinning worker takes the core the main thread needs for the
# serial parts of a step (measured: 2 threads ran 2x slower than 1 with a
# neighbouring job); on a quiet machine the cost is a few microseconds per
# parallel region. Set OMP_WAIT_POLICY yourself to override.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from .model import BlowUp, Columns, WCSPH2D, column_state
from .particles import CapacityError, Particles
from .terms import (DensityDiffusionAntuono, DensityDiffusionFourtakas, DensityDiffusionMolteni,
                    KernelGradientCorrection,
                    OpenBoundary, ViscosityArtificial, ViscosityBreaking, ViscosityLaminar, ViscosityMixingLength, Wall)

__all__ = ["BlowUp", "Columns", "WCSPH2D", "column_state", "CapacityError", "Particles",
           "DensityDiffusionAntuono", "DensityDiffusionFourtakas", "DensityDiffusionMolteni",
           "KernelGradientCorrection",
           "OpenBoundary", "ViscosityArtificial", "ViscosityBreaking", "ViscosityLaminar", "ViscosityMixingLength", "Wall"]
