"""The far-field model: 1D shallow water (Saint-Venant) on a uniform grid.

Implements the model protocol of DESIGN.md (``time``, ``max_dt()``,
``step(dt)``, ``diagnostics()``, ``to_dataset()``). Numerics in
``kernels.py``; optional terms and boundaries in ``terms.py``.
"""
import math

import numpy as np

from . import kernels as K
from .riemann import FLUXES, LIMITERS, REGIME_NAMES
from .dispersion import N_DISP_SCRATCH, TAPER_ROW, BreakingEtaOverH, DispersionSGN, model_wavenumber
from .terms import Boundary, FrictionManning, Wall


class BlowUp(RuntimeError):
    """A numerical failure, with the time, place and quantity that went wrong."""

    def __init__(self, message, time=None, x=None, quantity=None):
        super().__init__(message)
        self.time = time
        self.x = x
        self.quantity = quantity


def quadratic_fit(x, y):
    """(c0, c1, c2) of the least-squares quadratic y ~ c0 + c1 x + c2 x^2, the same bits everywhere.

    The normal equations in the centred abscissa t = x - mean(x), with every
    sum taken by ``math.fsum`` (correctly rounded) and the 3 x 3 system solved
    by Cramer's rule: IEEE operations only, in a fixed order. A LAPACK
    least-squares solve (``numpy.linalg.lstsq``) gives last bits that depend on
    the BLAS kernel the processor selects (OpenBLAS picks one per CPU type),
    and a coupled breaking run amplifies a last-bit difference in the
    interface's profile to a different runup. Centring keeps the system's
    condition number near that of the Legendre basis (about 1e2 over 15
    points) instead of 1e6.
    """
    x = [float(v) for v in x]
    y = [float(v) for v in y]
    n = len(x)
    if n < 3:
        raise ValueError(f"quadratic_fit: {n} points; needs at least 3")
    xm = math.fsum(x) / n
    t = [v - xm for v in x]
    t2 = [v * v for v in t]
    s1, s2 = math.fsum(t), math.fsum(t2)
    s3, s4 = math.fsum(a * b for a, b in zip(t, t2)), math.fsum(v * v for v in t2)
    r0, r1, r2 = math.fsum(y), math.fsum(a * b for a, b in zip(t, y)), math.fsum(a * b for a, b in zip(t2, y))

    def det(a, b, c):  # columns a, b, c of a 3 x 3 matrix
        return (a[0] * (b[1] * c[2] - b[2] * c[1]) - b[0] * (a[1] * c[2] - a[2] * c[1])
                + c[0] * (a[1] * b[2] - a[2] * b[1]))

    col0, col1, col2, rhs = (n, s1, s2), (s1, s2, s3), (s2, s3, s4), (r0, r1, r2)
    d = det(col0, col1, col2)
    if d == 0.0:
        raise ValueError("quadratic_fit: the abscissae do not determine a quadratic")
    b0, b1, b2 = det(rhs, col1, col2) / d, det(col0, rhs, col2) / d, det(col0, col1, rhs) / d
    # back to powers of x: b0 + b1 (x - xm) + b2 (x - xm)^2
    return b0 - b1 * xm + b2 * xm * xm, b1 - 2.0 * b2 * xm, b2


class ShallowWater1D:
    """Well-balanced, positivity-preserving finite-volume shallow-water model.

    Parameters
    ----------
    x_start, x_end : float
        Extent of the channel (m).
    cells : int
        Number of cells (uniform spacing dx = (x_end - x_start) / cells).
    bed : callable or array
        Bed elevation z_b (m): a function of x (vectorised) or the values at the
        cell centres.
    gravity : float
        g (m/s^2).
    cfl : float
        Courant number max(|u| + c) dt / dx. Positivity of the second-order
        scheme holds up to 0.5 (Audusse et al. 2004); default 0.45.
    left, right : Boundary
        Boundary descriptions from ``terms.py`` (default: walls).
    friction : FrictionManning or None
        Manning friction; None means the term is never evaluated.
    limiter, flux : str
        Names from ``riemann.LIMITERS`` and ``riemann.FLUXES``. The default
        limiter (None) is van Leer's for shallow water: on the Goutal & Maurel
        bump it reaches a true steady state converging at second order, where
        the more compressive MC limiter settles into a small limit cycle; and
        MC with dispersion, where it damps a kh = 1 wave half as much per
        wavelength (measured: 0.5 % against 1 % at 40 cells per wavelength).
    order : int
        SSP Runge-Kutta order (1, 2 or 3). Order 1 is the first-order Godunov
        scheme (forward Euler with piecewise-constant cells: forward Euler on
        the MUSCL reconstruction is unstable for smooth flows).
    dry_depth : float
        Depth (m) at or below which a cell is dry: its velocity is zero.
    dispersion : DispersionSGN or None
        Serre-Green-Naghdi dispersive terms (``dispersion.py``); None means
        plain shallow water, compiled without the dispersive code.
    breaking : BreakingEtaOverH or None
        Breaking switch for the dispersive terms (needs ``dispersion``).
    """

    name = "farfield"

    def __init__(self, x_start, x_end, cells, bed=0.0, gravity=9.81, cfl=0.45,
                 left=None, right=None, friction=None, limiter=None,
                 flux="hll", order=2, dry_depth=1e-10, dispersion=None, breaking=None):
        if not x_end > x_start:
            raise ValueError(f"x = [{x_start}, {x_end}]: x_end must exceed x_start")
        if int(cells) < 4:
            raise ValueError(f"cells = {cells}: need at least 4")
        if limiter is None:
            limiter = "mc" if dispersion is not None else "vanleer"
        if limiter not in LIMITERS:
            raise ValueError(f"limiter {limiter!r}: allowed {sorted(LIMITERS)}")
        if flux not in FLUXES:
            raise ValueError(f"flux {flux!r}: allowed {sorted(FLUXES)}")
        if order not in (1, 2, 3):
            raise ValueError(f"order {order!r}: allowed 1, 2, 3")
        if friction is not None and not isinstance(friction, FrictionManning):
            raise TypeError("friction must be a FrictionManning or None")
        if dispersion is not None and not isinstance(dispersion, DispersionSGN):
            raise TypeError("dispersion must be a DispersionSGN or None")
        if breaking is not None and dispersion is None:
            raise ValueError("breaking needs dispersion: plain shallow water breaks as a bore by itself")
        self.x_start = float(x_start)
        self.x_end = float(x_end)
        self.cells = int(cells)
        self.dx = (self.x_end - self.x_start) / self.cells
        self.g = float(gravity)
        self.cfl = float(cfl)
        self.left = left if left is not None else Wall()
        self.right = right if right is not None else Wall()
        self.friction = friction
        self.limiter = limiter
        self.flux = flux
        self.order = int(order)
        self.dry_depth = float(dry_depth)
        self.negative_tolerance = 1e-12

        n_tot = self.cells + 2 * K.NG
        self.x = self.x_start + (np.arange(self.cells) + 0.5) * self.dx
        self.q = np.zeros((2, n_tot))
        self.zb = np.zeros(n_tot)
        zb = bed(self.x) if callable(bed) else np.broadcast_to(np.asarray(bed, float), self.x.shape)
        self.zb[K.NG:K.NG + self.cells] = zb
        self.zb[:K.NG] = zb[0]
        self.zb[K.NG + self.cells:] = zb[-1]
        self._work = np.zeros((3, 2, n_tot))
        self._scratch = np.zeros((K.N_SCRATCH, n_tot))
        self.ledger = np.zeros(K.N_LEDGER)
        self.regime_counts = np.zeros((2, 4), dtype=np.int64)
        self._kinds = np.array([self.left.kind, self.right.kind], dtype=np.int64)
        self._params = np.zeros((2, K.N_PARAMS))
        self._limiter = LIMITERS[limiter] if self.order > 1 else -1
        self._flux = FLUXES[flux]
        self._manning = None if friction is None else float(friction.n)
        self.dispersion = dispersion
        self.breaking = breaking
        self._alpha = None if dispersion is None else float(dispersion.alpha)
        self._breaking = None if breaking is None else float(breaking.ratio)
        self._break_level = 0.0 if breaking is None else float(breaking.level)
        self._break_slope = np.inf if breaking is None else float(breaking.slope)
        self._fipy_backend = dispersion is not None and dispersion.solver == "fipy"
        self._fipy = None
        n_d = n_tot if dispersion is not None else 1
        self._dscratch = np.zeros((N_DISP_SCRATCH, n_d))
        self._dscratch[TAPER_ROW] = 1.0
        self._dsrc = np.zeros(n_d)
        self.time = 0.0
        self.steps = 0
        self.retries = 0
        self._speed = 0.0
        self._eta_buf = np.zeros(1)

    # ------------------------------------------------------------------ state
    @property
    def interior(self):
        return slice(K.NG, K.NG + self.cells)

    @property
    def h(self):
        return self.q[K.H, self.interior]

    @property
    def hu(self):
        return self.q[K.HU, self.interior]

    @property
    def bed(self):
        return self.zb[self.interior]

    @property
    def u(self):
        h = self.h
        return np.where(h > self.dry_depth, self.hu / np.where(h > self.dry_depth, h, 1.0), 0.0)

    @property
    def eta(self):
        return self.h + self.bed

    def set_state(self, h, u=0.0, time=0.0):
        """Set depth h (m) and depth-mean velocity u (m/s) at the cell centres."""
        h = np.broadcast_to(np.asarray(h, float), self.x.shape)
        u = np.broadcast_to(np.asarray(u, float), self.x.shape)
        if np.any(~np.isfinite(h)) or np.any(h < 0):
            raise ValueError("initial depth must be finite and >= 0")
        self.q[K.H, self.interior] = h
        self.q[K.HU, self.interior] = np.where(h > self.dry_depth, h * u, 0.0)
        self.time = float(time)
        self._init_boundaries()
        self._fill_taper()
        self._fill_ghosts()
        self._speed = K.max_wave_speed(self.q[0], self.q[1], self.dry_depth) * math.sqrt(self.g)

    def _fill_taper(self):
        """Weights of the dispersive source near open sides (see ``DispersionSGN.taper``)."""
        if self.dispersion is None:
            return
        w = np.ones(self.cells)
        for s, (bnd, i) in enumerate(((self.left, 0), (self.right, self.cells - 1))):
            if bnd.kind not in (K.OPEN, K.EXTERNAL, K.LEVEL, K.DISCHARGE):
                continue
            length = self.dispersion.taper
            if length is None:
                length = 10.0 * float(self.h[i])
            if not length > 0.0:
                continue
            d = (self.x - self.x_start) if s == 0 else (self.x_end - self.x)
            w *= np.where(d < length, np.sin(0.5 * np.pi * np.clip(d / length, 0.0, 1.0)) ** 2, 1.0)
        self._dscratch[TAPER_ROW, K.NG:K.NG + self.cells] = w

    def _init_boundaries(self):
        """Boundary parameter vectors from the state at the boundary cells."""
        for s, (bnd, i) in enumerate(((self.left, 0), (self.right, self.cells - 1))):
            side = -1.0 if s == 0 else 1.0
            x_b = self.x_start if s == 0 else self.x_end
            self._params[s] = bnd.parameters(side, x_b, self.bed[i], self.h[i], self.u[i], self.g)
            if bnd.kind == K.WAVE and int(self._params[s, 0]) == K.SINE and self.dispersion is not None:
                omega = 2.0 * math.pi / self._params[s, 2]
                k = model_wavenumber(omega, self._params[s, 3], self.g, self.dispersion.alpha)
                self._params[s, 6] = omega / k

    def _fill_ghosts(self):
        regimes = np.zeros(2, dtype=np.int64)
        K.fill_ghosts(self.q[0], self.q[1], self.zb, self._kinds, self._params,
                      self.time, self.g, self.dry_depth, regimes)

    def interface_state(self, side):
        """(h, u) of the boundary cell at ``side`` (0 left, 1 right): what a coupler reads."""
        i = 0 if side == 0 else self.cells - 1
        h = float(self.h[i])
        return h, (float(self.hu[i]) / h if h > self.dry_depth else 0.0)

    def interface_kinematics(self, side, width=None):
        """(u_x, u_xx, eta_xx) at the face of ``side`` (0 left, 1 right), from a least-squares quadratic.

        What a coupler needs for the vertical profile of the dispersive
        (Serre-Green-Naghdi) kinematics in the near field's buffer. The
        quadratic is fitted to the cell values of u and eta over ``width`` (m)
        next to the side (default: the depth there, at least 4 cells), and
        evaluated at the face: a one-sided 4-point difference of the cell
        values amplifies their grid-scale noise by 1 / dx^2 (at dx = 1 cm its
        u_xx swung by +-10 s^-1 m^-1 on a solitary wave of u_xx ~ 2, and the
        coupled run failed).
        """
        n = self.cells
        if n < 4:
            return 0.0, 0.0, 0.0
        h_face = float(self.h[0 if side == 0 else n - 1])
        if width is None:
            width = h_face
        m = int(min(n, max(4, round(width / self.dx))))
        idx = np.arange(m) if side == 0 else n - 1 - np.arange(m)
        h = self.h[idx]
        wet = h > self.dry_depth
        if np.count_nonzero(wet) < 4 or not wet[0]:
            return 0.0, 0.0, 0.0
        u = np.where(wet, self.hu[idx] / np.maximum(h, self.dry_depth), 0.0)
        eta = h + self.bed[idx]
        xi = (np.arange(m) + 0.5) * self.dx  # distance inwards from the face
        cu = quadratic_fit(xi[wet], u[wet])
        ce = quadratic_fit(xi[wet], eta[wet])
        sgn = 1.0 if side == 0 else -1.0  # d/dxi = sgn d/dx
        return float(sgn * cu[1]), float(2.0 * cu[2]), float(2.0 * ce[2])

    def set_external(self, side, w_in, h_ext, u_ext, profile=None):
        """Data of an ``External`` side (0 left, 1 right): incoming invariant and outside state."""
        self._params[side, 0] = w_in
        self._params[side, 1] = h_ext
        self._params[side, 2] = u_ext

    def add_volume(self, side, volume, width):
        """Put ``volume`` (m^2, negative: take it) into the wet cells within ``width`` (m) of ``side``.

        For a conservative coupling (the coupler's reflux): the volume is spread
        with weights falling linearly from the boundary cell to zero at
        ``width``, the velocity of each cell kept, and booked as inflow through
        ``side`` so the far field's own ledger stays exact. A removal takes at
        most half of any cell's water; what could not be placed is returned
        (m^2), for the caller to carry to the next call.
        """
        n = max(1, min(self.cells, int(math.ceil(width / self.dx))))
        idx = np.arange(n) if side == 0 else np.arange(self.cells - 1, self.cells - 1 - n, -1)
        h = self.h
        wgt = (1.0 - np.arange(n) / n) * (h[idx] > self.dry_depth)
        if volume == 0.0 or wgt.sum() <= 0.0:
            return float(volume)
        dh = volume * wgt / (wgt.sum() * self.dx)
        if volume < 0.0:
            scale = min(1.0, float(np.min(np.where(dh < 0.0, 0.5 * h[idx] / np.maximum(-dh, 1e-300),
                                                   np.inf))))
            dh = dh * scale
        placed = float(np.sum(dh) * self.dx)
        cells = idx + K.NG
        u = self.q[K.HU, cells] / np.maximum(self.q[K.H, cells], 1e-300)
        self.q[K.H, cells] += dh
        self.q[K.HU, cells] = u * self.q[K.H, cells]
        self.ledger[K.L_IN_LEFT if side == 0 else K.L_IN_RIGHT] += placed
        return float(volume - placed)

    # --------------------------------------------------------------- protocol
    def max_dt(self):
        """Largest stable step: cfl * dx / max(|u| + c) over cells and faces."""
        if self._speed <= 0.0:
            return math.inf
        return self.cfl * self.dx / self._speed

    def _ssp_step_fipy(self, dt):
        """The SSP-RK step of ``kernels.ssp_step`` driven from Python, with FiPy solving for D."""
        from . import dispersion as Dm
        if self._fipy is None:
            from .dispersion_fipy import FiPyOperator
            self._fipy = FiPyOperator(self.cells, self.dx, self._alpha, self._kinds)
        a_c, b_c, c_c, w_c = K.ssp_coefficients(self.order)
        work, q = self._work, self.q
        work[0] = q
        regimes = np.zeros(2, dtype=np.int64)
        face_flux = np.zeros(6)
        acc = np.zeros(K.N_LEDGER)
        s_max, src = 0.0, 0
        for st in range(self.order):
            hh, qq = work[src, 0], work[src, 1]
            K.fill_ghosts(hh, qq, self.zb, self._kinds, self._params, self.time + c_c[st] * dt,
                          self.g, self.dry_depth, regimes)
            for side in range(2):
                if regimes[side] >= 0:
                    self.regime_counts[side, regimes[side]] += 1
            ds = self._dscratch
            Dm.sgn_assemble(hh, qq, self.zb, self.dx, self.g, self.dry_depth, self._kinds,
                            self._alpha, ds)
            d = self._fipy.solve(ds[0], ds[3], ds[6], self.dry_depth)
            Dm.sgn_apply(hh, self.dx, self.g, self.dry_depth, self._alpha, self._breaking,
                         self._break_level, self._break_slope, ds, d, self._dsrc)
            dst = 1 + (st % 2)
            last = st == self.order - 1
            out = q if last else work[dst]
            sp = K.stage(hh, qq, self.zb, (work[0, 0], work[0, 1]), (out[0], out[1]), (a_c[st], b_c[st]),
                         dt, (self.dx, self.g, self.dry_depth), (self._limiter, self._flux), face_flux,
                         self._scratch, self._dsrc)
            s_max = max(s_max, sp)
            if face_flux[5] < -self.negative_tolerance:
                q[:] = work[0]
                return -1.0
            for slot, f, sign in ((K.L_IN_LEFT, 0, 1), (K.L_IN_RIGHT, 1, -1),
                                  (K.L_MOM_LEFT, 2, 1), (K.L_MOM_RIGHT, 3, -1)):
                acc[slot] += sign * dt * w_c[st] * face_flux[f]
            acc[K.L_CLIPPED] += face_flux[4]
            acc[K.L_E_LEFT] += dt * w_c[st] * face_flux[0] * K.boundary_head(
                hh, qq, self.zb, K.NG - 1, self.g, self.dry_depth)
            acc[K.L_E_RIGHT] -= dt * w_c[st] * face_flux[1] * K.boundary_head(
                hh, qq, self.zb, hh.shape[0] - K.NG, self.g, self.dry_depth)
            src = dst
        if self._manning is not None:
            K.apply_friction(q[0], q[1], dt, self.g, self._manning, self.dry_depth)
        K.fill_ghosts(q[0], q[1], self.zb, self._kinds, self._params, self.time + dt, self.g,
                      self.dry_depth, regimes)
        keep = np.arange(K.N_LEDGER) != K.L_MOST_NEGATIVE
        self.ledger[keep] += acc[keep]
        return s_max

    def _hold_mean_flux(self):
        """Periodic wave sides with ``zero_mean_flux``: once a period, the offset that zeroes their mean inflow.

        At each whole period n (t = n T, the same phase of the wave, so that
        the volume the wave itself carries in and out cancels), V_n, the
        volume come in through the side so far, gives the net inflow of the
        last period dV = V_n - V_(n-1); the incident velocity's offset into
        the domain becomes u_off -= (dV + V_n / 2) / (2 h0 T): an integral
        control of the period's net inflow with a proportional return of the
        volume already in (a change of the incoming invariant moves the
        boundary velocity by half as much; the gains are halved once more so
        that a closed flume's seiche does not ring: with full gains the
        volume of a 12 m flume swung by +-0.007 m^2 after the wave reflected).
        """
        for s, bnd in enumerate((self.left, self.right)):
            if bnd.kind != K.WAVE or not bnd.zero_mean_flux:
                continue
            p = self._params[s]  # P_TNEXT starts at one period (Wave.parameters)
            if self.time + 1e-12 < p[K.P_TNEXT]:
                continue
            v = self.diagnostics_inflow(s)
            p[K.P_UOFF] -= 0.5 * (v - p[K.P_VPREV] + 0.5 * v) / (p[3] * p[2])
            p[K.P_VPREV] = v
            p[K.P_TNEXT] += p[2]

    def step(self, dt, _depth=0):
        """Advance by dt (s). A step that would break positivity is split in halves."""
        if _depth == 0:
            self._hold_mean_flux()
        if self._fipy_backend:
            s = self._ssp_step_fipy(dt)
        else:
            s = K.ssp_step(self.q, self.zb, self._work, self._scratch, dt, self.time,
                           (self.dx, self.g, self.dry_depth), (self.order, self._limiter, self._flux),
                           (self._kinds, self._params), self._manning, (self.ledger, self.regime_counts),
                           self.negative_tolerance, self._alpha, self._breaking,
                           (self._break_level, self._break_slope), (self._dscratch, self._dsrc))
        if s < 0.0:
            if _depth >= 20:
                raise BlowUp(f"far field: depth negative at t = {self.time:.6g} s even with "
                             f"dt = {dt:.3g} s", time=self.time, quantity="h")
            self.retries += 1
            self.step(0.5 * dt, _depth + 1)
            self.step(0.5 * dt, _depth + 1)
            return
        self.time += dt
        self.steps += 1
        self._speed = s

    def state_dict(self):
        """The full state, for a checkpoint: resuming from it continues bit for bit."""
        return {"q": self.q, "zb": self.zb, "params": self._params, "ledger": self.ledger,
                "regime_counts": self.regime_counts,
                "scalars": np.array([self.time, self._speed, self.steps, self.retries])}

    def load_state(self, state):
        if state["q"].shape != self.q.shape:
            raise ValueError(f"checkpoint has {state['q'].shape[1] - 2 * K.NG} cells, the scene "
                             f"{self.cells}")
        self.q[:] = state["q"]
        self.zb[:] = state["zb"]
        p = np.asarray(state["params"])
        self._params[:] = 0.0
        if p.shape[1] == K.N_PARAMS - 1:
            # checkpoints from before the start-up ramp's slot (P_RAMP): no ramp, the three
            # mean-flux slots last
            self._params[:, :K.P_RAMP] = p[:, :K.P_RAMP]
            self._params[:, K.P_RAMP + 1:] = p[:, K.P_RAMP:]
        else:
            self._params[:, :p.shape[1]] = p  # checkpoints from before the cnoidal harmonics: 8 columns
        self.ledger[:] = state["ledger"]
        self.regime_counts[:] = state["regime_counts"]
        t, speed, steps, retries = state["scalars"]
        self.time, self._speed = float(t), float(speed)
        self.steps, self.retries = int(steps), int(retries)

    def check(self):
        """Raise BlowUp naming time, place and quantity if the state is not finite or h < 0."""
        i = K.check_finite(self.q[0], self.q[1])
        if i >= 0:
            x = self.x[i - K.NG]
            hv, qv = self.q[0, i], self.q[1, i]
            what = "h" if not math.isfinite(hv) or hv < 0 else "hu"
            raise BlowUp(f"far field blew up at t = {self.time:.6g} s, x = {x:.6g} m: "
                         f"{what} = {hv if what == 'h' else qv!r}",
                         time=self.time, x=float(x), quantity=what)

    def volume(self):
        """Water volume per unit width (m^2)."""
        return float(np.sum(self.h) * self.dx)

    def diagnostics_inflow(self, side):
        """Volume (m^2) that entered through ``side`` (0 left, 1 right) so far: the ledger's slot, cheaply."""
        return float(self.ledger[K.L_IN_LEFT if side == 0 else K.L_IN_RIGHT])

    def diagnostics(self):
        h = self.h
        u = self.u
        zb = self.bed
        return {
            "volume": self.volume(),
            "momentum": float(np.sum(self.hu) * self.dx),
            "energy": float(np.sum(0.5 * h * u * u + 0.5 * self.g * h * h + self.g * h * zb) * self.dx),
            "inflow_left": float(self.ledger[K.L_IN_LEFT]),
            "inflow_right": float(self.ledger[K.L_IN_RIGHT]),
            "clipped": float(self.ledger[K.L_CLIPPED]),
            "most_negative_stage_depth": float(self.ledger[K.L_MOST_NEGATIVE]),
            "energy_in_left": float(self.ledger[K.L_E_LEFT]),
            "energy_in_right": float(self.ledger[K.L_E_RIGHT]),
        }

    def regimes(self):
        """Stages spent in each boundary regime, per side (walls report nothing)."""
        out = {}
        for s, side in enumerate(("left", "right")):
            if self._kinds[s] == K.WALL:
                continue
            out[side] = {REGIME_NAMES[r]: int(self.regime_counts[s, r])
                         for r in range(4) if self.regime_counts[s, r]}
        return out

    def eta_at(self, xs, out=None):
        """Surface elevation at positions xs (linear between cell centres)."""
        xs = np.asarray(xs, float)
        if out is None:
            out = np.empty(xs.shape)
        K.interpolate_eta(self.q[0], self.zb, self.x[0], self.dx, xs, out)
        return out

    def highest_wet_bed(self, wet_depth):
        """Bed elevation (m) of the highest cell deeper than ``wet_depth`` (m)."""
        return K.highest_wet_bed(self.q[0], self.zb, wet_depth)

    def runup_rules(self):
        """{rule: f(wet_depth) -> bed elevation}: one rule, the highest wet cell."""
        return {"wet": self.highest_wet_bed}

    def to_dataset(self):
        import xarray as xr
        x = xr.DataArray(self.x, dims="x", attrs={"units": "m", "long_name": "cell centre",
                                                  "axis": "X"})
        return xr.Dataset(
            {
                "h": ("x", self.h.copy(), {"units": "m", "long_name": "water depth"}),
                "u": ("x", self.u, {"units": "m s-1", "long_name": "depth-mean velocity"}),
                "eta": ("x", self.eta, {"units": "m", "long_name": "free-surface elevation"}),
                "zb": ("x", self.bed.copy(), {"units": "m", "long_name": "bed elevation",
                                               "varies_with": "space"}),
            },
            coords={"x": x, "time": self.time},
        )

    def describe(self):
        terms = ["shallow water (Saint-Venant)"]
        if self.dispersion is not None:
            terms.append(f"Serre-Green-Naghdi dispersion alpha = {self.dispersion.alpha:g}")
        if self.breaking is not None:
            terms.append(f"breaking switch (eta/h > {self.breaking.ratio:g} or slope > "
                         f"{self.breaking.slope:g})")
        if self.friction is not None:
            terms.append(f"Manning friction n = {self.friction.n:g}")
        return {
            "cells": self.cells,
            "dx": self.dx,
            "scheme": f"MUSCL-{self.limiter} + hydrostatic reconstruction + {self.flux}, SSP-RK{self.order}",
            "cfl": self.cfl,
            "terms": terms,
            "left": self.left.describe(),
            "right": self.right.describe(),
        }
