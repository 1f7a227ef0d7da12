"""A second, independent assembly of the SGN elliptic operator, with FiPy.

The banded backend (``dispersion.sgn_assemble`` + Thomas) writes the matrix
of

    -alpha/3 d_x(h^3 d_x D) + c D = b,   c = h [alpha (d_x eta d_x z_b + h/2 d_xx z_b) + 1]

row by row. Here the same operator is built from FiPy's finite-volume terms
(Guyer, Wheeler & Warren 2009, Comput. Sci. Eng. 11, doi:10.1109/MCSE.2009.52):
``ImplicitSourceTerm(c) - DiffusionTerm(alpha/3 h_f^3)`` on a ``Grid1D`` with
h_f the mean depth at each face, and solved by FiPy's sparse solver. Only
the right-hand side b (which is not part of the operator) is shared.

Boundary conditions: at a wall D = 0 on the wall face (the odd image of the
banded backend); elsewhere FiPy's natural zero-flux condition d_x D = 0 (the
banded backend extrapolates D linearly there: the two differ only within a
few depths of an open side). Cells without two wet neighbours are pinned to
D = 0 by a large implicit source.

Cost: the assembly and sparse solve go through Python and SciPy, one per
Runge-Kutta stage: use it to check the banded solver, not for production.
"""
import numpy as np

from .layout import NG, WALL


class FiPyOperator:
    """Builds and solves the SGN elliptic problem on the interior cells with FiPy."""

    def __init__(self, cells, dx, alpha, kinds):
        from fipy import CellVariable, Grid1D
        self.mesh = Grid1D(nx=cells, dx=dx)
        self.cells = cells
        self.dx = dx
        self.alpha = alpha
        self.kinds = kinds
        self.D = CellVariable(mesh=self.mesh, value=0.0)
        if kinds[0] == WALL:
            self.D.constrain(0.0, self.mesh.facesLeft)
        if kinds[1] == WALL:
            self.D.constrain(0.0, self.mesh.facesRight)

    def solve(self, h, zb, b, h_dry):
        """D on all cells (ghosts 0) for depth h, bed zb and right-hand side b.

        h and zb include ghost cells, extrapolated at open sides as the banded
        backend reads them (``dispersion.sgn_assemble`` rows 0 and 3).
        """
        from fipy import CellVariable, DiffusionTerm, FaceVariable, ImplicitSourceTerm
        n = self.cells
        sl = slice(NG, NG + n)
        hc = h[sl]
        hf = np.empty(n + 1)
        hf[1:-1] = 0.5 * (hc[:-1] + hc[1:])
        hf[0] = 0.5 * (h[NG - 1] + h[NG])
        hf[-1] = 0.5 * (h[NG + n] + h[NG + n - 1])
        gamma = FaceVariable(mesh=self.mesh, value=self.alpha / 3.0 * hf ** 3)
        eta = h + zb
        dx = self.dx
        zx = (zb[NG + 1:NG + n + 1] - zb[NG - 1:NG + n - 1]) / (2 * dx)
        zxx = (zb[NG + 1:NG + n + 1] - 2 * zb[sl] + zb[NG - 1:NG + n - 1]) / dx ** 2
        ex = (eta[NG + 1:NG + n + 1] - eta[NG - 1:NG + n - 1]) / (2 * dx)
        c = hc * (self.alpha * (ex * zx + 0.5 * hc * zxx) + 1.0)
        wet3 = (h[NG - 1:NG + n - 1] > h_dry) & (hc > h_dry) & (h[NG + 1:NG + n + 1] > h_dry)
        c = np.where(wet3, c, 1e30)
        rhs = np.where(wet3, b[sl], 0.0)
        eq = (ImplicitSourceTerm(coeff=CellVariable(mesh=self.mesh, value=c))
              == DiffusionTerm(coeff=gamma) + CellVariable(mesh=self.mesh, value=rhs))
        eq.solve(var=self.D)
        out = np.zeros_like(h)
        out[sl] = np.asarray(self.D.value)
        return out
