"""Near field: 2D vertical-plane weakly-compressible SPH with walls, a bed and free-surface output.

See ``model.WCSPH2D`` (the parts are listed there); numerics in ``kernels/``,
storage in ``particles.py``, optional terms in ``terms.py``. Its open sides take
the shallow-water maths from the far field (``openbc``).
"""
import os as _os

# Idle OpenMP threads sleep instead of spinning: on a machine shared with other
# processes a spinning worker takes the core the main thread needs for the
# serial parts of a step (measured: 2 threads ran 2x slower than 1 with a
# neighbouring job); on a quiet machine the cost is a few microseconds per
# parallel region. Set OMP_WAIT_POLICY yourself to override.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from pathlib import Path as _Path

import waves1d as _waves1d
from waves1d._cache import KERNEL_FILES as _FAR_FILES, refresh_stale_cache as _refresh

# numba's cache=True keys a kernel on its own file: the near field's kernels call each other
# across the files of ``kernels/`` and call the far field's (``openbc``), so a change to any of
# them recompiles them all
_here = _Path(__file__).resolve().parent
_refresh(_here, ("layout.py", "openbc.py") + tuple(f"kernels/{m}.py" for m in (
    "__init__", "pointwise", "neighbours", "walls", "pairs", "sampling", "buffers", "friction")),
    also=[_Path(_waves1d.__file__).resolve().parent / f for f in _FAR_FILES])

from .model import BlowUp, Columns, WCSPH2D, column_state
from .particles import CapacityError, Particles
from .terms import (BedFrictionManning, DensityDiffusionAntuono, DensityDiffusionFourtakas, DensityDiffusionMolteni,
                    KernelGradientCorrection,
                    OpenBoundary, ViscosityArtificial, ViscosityBreaking, ViscosityLaminar, ViscosityMixingLength, Wall)

__all__ = ["BlowUp", "Columns", "WCSPH2D", "column_state", "CapacityError", "Particles", "BedFrictionManning",
           "DensityDiffusionAntuono", "DensityDiffusionFourtakas", "DensityDiffusionMolteni",
           "KernelGradientCorrection",
           "OpenBoundary", "ViscosityArtificial", "ViscosityBreaking", "ViscosityLaminar", "ViscosityMixingLength", "Wall"]
