"""Numba kernels of the near field: 2D vertical-plane weakly-compressible SPH (WCSPH).

Equations (x along the channel, z up; a = particle, b = neighbour; x_ab = x_a - x_b,
v_ab = v_a - v_b, r = |x_ab|, every particle has the same mass m = rho0 dx^2):

- Kernel: Wendland C2 in 2D (Wendland 1995, Adv. Comput. Math. 4,
  doi:10.1007/BF02123482), support 2h:
  W(q) = 7/(4 pi h^2) (1 - q/2)^4 (2 q + 1), q = r/h < 2. Its gradient is
  grad_a W_ab = -x_ab F_ab with F_ab = -(1/r) dW/dr = 35/(4 pi h^4) (1 - q/2)^3 >= 0
  (``kernel_f``), so no division by r is needed.
- Equation of state: Tait, p = B ((rho/rho0)^7 - 1), B = rho0 c0^2 / 7
  (Monaghan 1994, J. Comput. Phys. 110, doi:10.1006/jcph.1994.1034).
- Continuity: d rho_a/dt = sum_b m v_ab . grad_a W_ab = -m sum_b F_ab (v_ab . x_ab).
- Density diffusion (delta-SPH, optional): + 2 delta h c0 m sum_b (rho_b - rho_a - rho^H_ba) F_ab / rho_b
  over fluid neighbours (Molteni & Colagrossi 2009, Comput. Phys. Commun. 180,
  doi:10.1016/j.cpc.2008.12.004). rho^H_ba = rho0 g (z_a - z_b) / c0^2 is the
  hydrostatic density difference of the pair (Fourtakas, Vacondio, Rogers 2019,
  Int. J. Numer. Meth. Fluids 92?, and Fourtakas et al. 2019 Comput. Fluids 190,
  doi:10.1016/j.compfluid.2019.06.009), linearised in rho0 g dz / B (error below
  1e-4 of the term at h = 1.3 dx); 0 for the plain Molteni term. Antuono's form
  (Antuono, Colagrossi, Marrone & Molteni 2010, Comput. Phys. Commun. 181,
  doi:10.1016/j.cpc.2009.11.002) replaces rho^H_ba by the renormalised
  gradients, -(G_a + G_b) . x_ab / 2 with G_a = sum_b (rho_b - rho_a) L_a grad_a W_ab V_b
  over all neighbours (walls included), taken in the previous step's pair loop
  (rows GRX, GRZ): the term vanishes on any linear density field, at the free
  surface too; buffer particles carry the hydrostatic G = (0, -rho0 g / c0^2).
- Momentum: dv_a/dt = m sum_b (p_a/rho_a^2 + p_b/rho_b^2) F_ab L_ab x_ab + g
  + viscous terms, L_ab = (L_a + L_b)/2 the optional kernel-gradient correction
  (Bonet & Lok 1999, Comput. Methods Appl. Mech. Engrg. 180,
  doi:10.1016/S0045-7825(99)00051-1), L_a = (sum_b V_b F_ab x_ab x_ab^T)^-1,
  evaluated in a previous step's pair loop (one pair loop per step); wall
  particles carry the value of a perfect lattice. The pair force stays
  antisymmetric, so momentum is conserved and the bed carries the weight.
- Artificial viscosity (optional; Monaghan 1992, Annu. Rev. Astron. Astrophys. 30,
  doi:10.1146/annurev.aa.30.090192.002551): Pi_ab = -alpha c0 h mu_ab / rho_bar,
  mu_ab = v_ab.x_ab / (r^2 + 0.01 h^2) where v_ab.x_ab < 0; adds m Pi_ab F_ab x_ab.
- Laminar viscosity (optional; Morris, Fox & Zhu 1997, J. Comput. Phys. 136,
  doi:10.1006/jcph.1997.5776): adds -m nu (1/rho_a + 1/rho_b) r^2 F_ab / (r^2 + 0.01 h^2) v_ab.
- Mixing-length eddy viscosity (optional; Prandtl's mixing length, the form of
  Smagorinsky 1963 with the length set by the user, as the SPS closure of
  Dalrymple & Rogers 2006, Coastal Eng. 53, doi:10.1016/j.coastaleng.2005.10.004,
  with l = C_s dx): each particle's nu_a = nu0 + l^2 |S_a|, |S| = sqrt(2 S_ij S_ij)
  of the velocity gradient sum_b V_b (v_b - v_a) grad_a W_ab (corrected by L_a
  when the kernel-gradient correction is on), taken in the pair loop and used
  in the next step's (row NUT); the Morris operator with mu_a + mu_b =
  rho_a nu_a + rho_b nu_b adds -m (nu_a / rho_b + nu_b / rho_a) r^2 F_ab / (r^2 + 0.01 h^2) v_ab
  (a wall or buffer neighbour counts with nu_a).
- Walls and bed: boundary particles with the pressure extrapolated from the fluid
  (Adami, Hu & Adams 2012, J. Comput. Phys. 231, doi:10.1016/j.jcp.2012.05.005),
  p_w = (sum_f p_f W_wf + sum_f rho_f (g . x_wf) W_wf) / sum_f W_wf, g = (0, -g),
  clipped at 0 (a wall never pulls the fluid), and rho_w from the inverse EOS.
  Walls are at rest: the viscous terms see their zero velocity (no-slip) unless
  ``wall_viscosity`` is False (free slip).

Time integration: the three-level Verlet / leapfrog scheme used by SPHysics
(Gomez-Gesteira et al. 2012, Comput. Geosci. 48, doi:10.1016/j.cageo.2012.02.029)
with ONE pair loop per step:
  v^{n+1} = v^{n-1} + (dt_{n-1} + dt_n) (A_c^n + A_d^{n-1}),
  rho^{n+1} = rho^{n-1} + (dt_{n-1} + dt_n) (D_c^n + D_d^{n-1}),
  x^{n+1} = x^n + dt v^n + dt^2/2 A^n,
where _c are the conservative terms (pressure, gravity, velocity divergence)
at level n and _d the dissipative ones (viscosity, density diffusion) lagged to
level n-1. A leapfrog with the dissipative terms at level n is unstable
(the DuFort-Frankel trap: this blew up at Courant 0.25 here); lagged, they
act as a forward-Euler step over 2 dt on each branch, which is stable. Every
``euler_every`` steps (and whenever dt changes by more than 20 %) an Euler step
v^{n+1} = v^n + dt A^n couples the two leapfrog branches (its computational mode).

Neighbours: a cell-linked list of cells of side 2h, rebuilt each step by a
stable counting sort; all particle arrays are kept sorted by cell (row-major,
x fastest), so the three cells of a row are one contiguous index range. Pair
loops are in gather form (each particle writes only its own sums) and run with
``prange``. No fastmath: the conservation tests compare sums to round-off.

Open-boundary buffer particles (kind BUFFER) are neighbours of the fluid but
not integrated: the pair loop moves them by dt times their imposed velocity
and leaves the rest to ``model``'s between-step update (``openbc`` gives the
state they carry; ``open_measure``, ``open_convert`` and ``open_set_buffers``
at the end of this file do its per-step work).

Layout: state ``S[NV_STATE, capacity]`` (rows below, sorted), work
``SW[NV_WORK, capacity]`` (the next state, unsorted), ``kind`` and ``pid``
(persistent particle number) for both.

Modules: ``pointwise`` (kernel, equation of state, cells, the bed table, the
state check), ``neighbours`` (the sort), ``walls`` (boundary pressure),
``pairs`` (the pair loop and the update), ``sampling`` (columns and volume
lines), ``buffers`` (the open sides' between-step work), ``friction`` (the
bed's Manning stress, after the update, on the particles next to the bed); the
layout (kinds, rows, codes) is ``sph.layout``. Everything is re-exported here.
"""
from ..layout import (
    FLUID, WALL, BUFFER, FREE, KIND_NAMES, NV_WORK, GRX, GRZ, NUT, X, Z, U, W, RHO, U1, W1, RHO1,
    ADX, ADZ, DD, LXX, LXZ, LZZ, P, PR, IRHO, NV_STATE, OK, NOT_FINITE, LEFT_WALL, RIGHT_WALL, BED,
    DENSITY, CHECK_NAMES, GAMMA)
from .pointwise import (
    kernel_w, kernel_f, tait_pressure, tait_density, cell_of, invert_moment, bed_and_slope, bed_at,
    check_state)
from .neighbours import sort_by_cell
from .walls import wall_pressure
from .pairs import PairSums, Motion, _pair_sums, _contact, force_and_update, max_stats
from .sampling import (
    _column_point, _sample_line, sample_columns, column_pressure_surface, volume_line,
    volume_columns)
from .buffers import (
    _add_if_room, open_convert, bounded_profile, open_set_buffers, ROOM_MIN,
    open_measure)
from .friction import bed_friction

__all__ = ["FLUID", "WALL", "BUFFER", "FREE", "KIND_NAMES", "NV_WORK", "GRX", "GRZ", "NUT", "X",
           "Z", "U", "W", "RHO", "U1", "W1", "RHO1", "ADX", "ADZ", "DD", "LXX", "LXZ", "LZZ", "P",
           "PR", "IRHO", "NV_STATE", "OK", "NOT_FINITE", "LEFT_WALL", "RIGHT_WALL", "BED",
           "DENSITY", "CHECK_NAMES", "GAMMA", "kernel_w", "kernel_f", "tait_pressure",
           "tait_density", "cell_of", "invert_moment", "bed_and_slope", "bed_at", "check_state",
           "sort_by_cell", "wall_pressure", "PairSums", "Motion", "_pair_sums", "_contact", "force_and_update",
           "max_stats", "_column_point", "_sample_line", "sample_columns",
           "column_pressure_surface", "volume_line", "volume_columns", "_add_if_room",
           "open_convert", "bounded_profile", "open_set_buffers", "ROOM_MIN", "open_measure",
           "bed_friction"]
