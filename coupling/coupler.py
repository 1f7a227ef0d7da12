"""The Coupler: a far field and a near field exchanging Riemann invariants at one x.

The Coupler is itself a model of the common protocol (``time``, ``max_dt()``,
``step(dt)``, ``diagnostics()``, ``to_dataset()``), so the one run loop drives
it like any other model. Each side model must offer, at its interface side
(0 = left, 1 = right):

- ``interface_state(side)`` -> (h, u): the depth and depth-mean velocity just
  inside the interface (the far field's boundary cell; the near field's
  column measured about one kernel support inside its fluid);
- ``set_external(side, w_in, h_ext, u_ext)``: the invariant entering through
  that side, in the outward frame of ``coupling.invariants`` (w_in = u_n - 2c
  with u_n the outward normal velocity), and the full outside state for
  supercritical inflow.

Exchange, per far-field step [t, t + Dt] (the order is part of the method):

1. The far field is given the invariant that travels from the near field into
   it, built from the near field's interface state averaged over the previous
   far step (held constant over the far step: a lag of one far step). Then
   the far field steps to t + Dt.
2. The near field subcycles: n = ceil(Dt / near.max_dt()) equal substeps.
   With ``profile = "dispersive"`` the near field's buffer also gets the
   vertical profile of the far field's kinematics, (u_x, u_xx, Gamma =
   u_x^2 - u_xt - u u_xx) at the interface, interpolated the same way between
   the two ends of the far step; "uniform" (default) keeps the buffer
   depth-uniform and hydrostatic. u_xt comes from the shallow-water momentum
   equation, u_t = -u u_x - g eta_x (the far field's dispersive source is
   tapered to zero at the interface), so Gamma = 2 u_x^2 + g eta_xx: spatial
   derivatives only, each from a least-squares quadratic over about a depth
   of cells (``interface_kinematics``). The buffer's surface offset is then
   held (``sph.OpenBoundary.surface_offset``, unless set): followed, it
   takes the fluid's non-hydrostatic deficit off the pressure a second time.
   For each, the invariant that travels from the far field into the near field
   is interpolated linearly in time between its values at t and at t + Dt
   (the far field already knows both); the near field steps.
3. What the near field sends back, its interface state, is averaged over the
   substeps (weighted by their length) and used at step 1 of the next far step.

Both models build their boundary state from the same pair of invariants, so
depth and velocity agree at the interface up to the exchange's time lag; in
supercritical flow each model's boundary switches to imposing the full outside
state or to extrapolating, by the founding talk's table (DESIGN.md).

Ledger: the volume per unit width of each model (the near field's buffer
zone water included: its particles and the boundary flux owed to it, so that
the near field's inventory changes by its boundary-state flux particle by
particle), what crossed the outer boundaries, what each model booked through
the interface (their sum is the coupling's own defect, ``interface_mismatch``;
``interface_into_near_fluid`` is the particle count that became fluid), the gross volume through the
interface (``interface_throughput``, the sum of |what crossed| per far step),
and the defect (total change minus net outer inflow) in ``diagnostics()``.

Reflux (conservative coupling, as Berger & Colella 1989 correct a coarse grid's
flux by the fine grid's): the SPH buffer books the boundary-state flux but
particles come whole; its account of the difference is bounded by one column,
and what the bound writes off (``buffer_account_clipped``: booked water the
particles did not carry, or carried water that was not booked) would be
created or destroyed. After each far step the coupler hands the new write-off
back to the far field (``add_volume``: spread over the cells within
``reflux_width`` of the interface, booked as inflow there; released at the
rate owed / ``reflux_time``, 1 s by default, so that it leaves as a long wave
of negligible height instead of a bump), so the coupled inventory changes
only by the outer boundaries' flux, the exchange lag and what is still owed
(``interface_reflux_owed``). ``interface_refluxed`` is the total placed;
``reflux=False`` turns it off.
"""
import math
import time as wallclock

import numpy as np

from .invariants import outward, riemann_invariants


class Coupler:
    """Couple ``far`` and ``near`` through the interface at far's ``far_side`` / near's ``near_side``.

    far_side = 1 (the far field's right end) with near_side = 0 (the near
    field's left end) is the usual layout: waves come from the far field on
    the left into the near field on the right. The mirror image works the same.
    """

    name = "coupled"

    def __init__(self, far, near, far_side=1, near_side=0, gravity=9.81, max_substeps=100000,
                 profile="uniform", reflux=True, reflux_width=None, reflux_time=1.0, datum="reading"):
        if far_side == near_side:
            raise ValueError("the interface is the far field's right side and the near field's "
                             "left side, or the mirror image")
        self.far = far
        self.near = near
        self.far_side = int(far_side)
        self.near_side = int(near_side)
        self.g = float(gravity)
        self.max_substeps = int(max_substeps)
        if profile not in ("uniform", "dispersive"):
            raise ValueError(f"profile = {profile!r}: allowed 'uniform', 'dispersive'")
        self.profile = profile
        # the dispersive profile carries the non-hydrostatic pressure itself: the near field's
        # surface offset (sph.OpenBoundary.surface_offset), unless set, is held, not followed
        if profile == "dispersive" and hasattr(near, "hold_surface_offset_unless_set"):
            near.hold_surface_offset_unless_set(near_side)
        if datum not in ("reading", "rest"):
            raise ValueError(f"datum = {datum!r}: allowed 'reading', 'rest'")
        self.datum = datum
        self._set_datum()
        self.time = far.time
        self.steps = 0
        self.substeps = 0
        self.throughput = 0.0  # gross volume through the interface, sum of |per far step|
        self._kin = None  # the far field's (u_x, u_xx, Gamma) at the interface after the last far step
        self.exchange_seconds = 0.0
        self._near_avg = near.interface_state(self.near_side)
        self.reflux = bool(reflux) and hasattr(far, "add_volume") and hasattr(near, "account_clipped")
        if reflux_width is None:
            h_i = max(far.interface_state(self.far_side)[0], 0.0)
            reflux_width = max(20 * getattr(far, "dx", 0.0), 2.0 * h_i)
        self.reflux_width = float(reflux_width)
        self.reflux_time = float(reflux_time)
        self.refluxed = 0.0          # volume handed back to the far field (m^2)
        self._reflux_owed = 0.0      # written off, not yet placed (m^2)
        self.components = {far.name: far, near.name: near}
        far.step_seconds = 0.0
        near.step_seconds = 0.0

    def _set_datum(self):
        """The near field's interface depth less the far field's, both at rest (``datum = "rest"``).

        The two models read the same still water differently: the far field's
        boundary cell sits half a cell from the interface (on a slope, its
        depth is dx/2 times the slope deeper: 0.29 mm on Hansen & Svendsen's
        1:34.25 at dx = 2 cm), and an SPH lattice settling under its own
        weight reads less on its measuring line than the fresh lattice does
        (the fresh one reads the still depth within 0.01 mm; at dx = 1 cm on
        that slope it sank 1.3 mm within 0.1 s unsettled, and a 1 s settle
        leaves an offset of -0.60 mm). Exchanging the readings as they are
        ("reading") takes the difference for a level step. With "rest" the
        near field's depth enters the far field less the offset and the far
        field's enters the near field plus it: still water stays still. Taken
        at construction from states that must be at rest at the interface
        (every coupled scene: the wave starts in the far field), retaken by
        ``settle_near``, kept in checkpoints.
        """
        self.depth_offset = 0.0
        if self.datum == "rest":
            reading = getattr(self.near, "reading_now", None)
            h_n = (reading(self.near_side) if reading is not None
                   else self.near.interface_state(self.near_side)[0])
            h_f = self.far.interface_state(self.far_side)[0]
            if h_n > 0.0 and h_f > 0.0:
                self.depth_offset = float(h_n - h_f)

    def settle_near(self, duration):
        """Settle the near field (``WCSPH2D.settle``) against the far field's present interface state, held.

        Before the run: the near field's lattice relaxes for ``duration`` (s)
        with its coupled side given the far field's state at t = 0 (still
        water where the wave starts away from the interface), so that its
        start-up sloshing is not sent into the far field; the near field's
        clock and ledger then restart and the coupler's averaged state is the
        settled one.
        """
        self.near.set_external(self.near_side, *self._into(self.far.interface_state(self.far_side),
                                                           self.near_side))
        self.near.settle(duration)
        self.near.time = self.time
        self._set_datum()
        self._near_avg = self.near.interface_state(self.near_side)

    # sides as outward normals: left = -1, right = +1
    @staticmethod
    def _normal(side):
        return -1 if side == 0 else 1

    def _into(self, state, receiver_side):
        """The outward-frame incoming invariant at ``receiver_side`` built from the other model's state.

        The depth is carried into the receiver's datum (``depth_offset``: 0
        unless ``datum = "rest"``): plus the offset into the near field, minus
        it into the far field.
        """
        h, u = state
        if self.depth_offset != 0.0 and h > 0.0:
            sgn = 1.0 if receiver_side == self.near_side else -1.0
            h = max(h + sgn * self.depth_offset, 0.0)
        r_plus, r_minus = riemann_invariants(h, u, self.g)
        _, w_in = outward(r_plus, r_minus, self._normal(receiver_side))
        return w_in, h, u

    def max_dt(self):
        return self.far.max_dt()

    def _profile_now(self):
        """(u_x, u_xx, Gamma) of the far field at the interface now (see the module docstring, step 2)."""
        u_x, u_xx, eta_xx = self.far.interface_kinematics(self.far_side)
        return np.array([u_x, u_xx, 2.0 * u_x * u_x + self.g * eta_xx])

    def step(self, dt):
        t0 = self.time
        far_then = self.far.interface_state(self.far_side)
        # 1. far field, with the near field's averaged invariant held over its step
        self.far.set_external(self.far_side, *self._into(self._near_avg, self.far_side))
        before = self.far.diagnostics_inflow(self.far_side) if hasattr(
            self.far, "diagnostics_inflow") else None
        ts = wallclock.perf_counter()
        self.far.step(dt)
        self.far.step_seconds += wallclock.perf_counter() - ts
        if before is not None:
            self.throughput += abs(self.far.diagnostics_inflow(self.far_side) - before)
        far_now = self.far.interface_state(self.far_side)
        prof0 = prof1 = None
        if self.profile == "dispersive":
            kin1 = self._profile_now()
            prof0 = self._kin if self._kin is not None else kin1
            prof1 = kin1
            self._kin = kin1
        # 2. near field subcycles, the far field's invariant interpolated in time
        w0, h0, u0 = self._into(far_then, self.near_side)
        w1, h1, u1 = self._into(far_now, self.near_side)
        n = max(1, math.ceil(dt / max(self.near.max_dt(), dt / self.max_substeps) - 1e-9))
        sub = dt / n
        acc_h = acc_u = 0.0
        clip0 = self.near.account_clipped(self.near_side) if self.reflux else 0.0
        ts = wallclock.perf_counter()
        inner = 0.0
        for k in range(n):
            f = (k + 0.5) / n
            if prof0 is None:
                self.near.set_external(self.near_side, (1 - f) * w0 + f * w1, (1 - f) * h0 + f * h1,
                                       (1 - f) * u0 + f * u1)
            else:
                self.near.set_external(self.near_side, (1 - f) * w0 + f * w1, (1 - f) * h0 + f * h1,
                                       (1 - f) * u0 + f * u1, profile=(1 - f) * prof0 + f * prof1)
            tk = wallclock.perf_counter()
            self.near.step(sub)
            inner += wallclock.perf_counter() - tk
            h, u = self.near.interface_state(self.near_side)
            acc_h += h * sub
            acc_u += u * sub
        loop = wallclock.perf_counter() - ts
        self.near.step_seconds += loop
        # the exchange itself: interpolation, set_external, interface_state, averaging
        self.exchange_seconds += loop - inner
        # 3. what the near field sends back: its interface state over the far step
        self._near_avg = (acc_h / dt, acc_u / dt)
        # 4. reflux: the near buffer's new write-off back into the far field
        if self.reflux:
            owed = self._reflux_owed + (self.near.account_clipped(self.near_side) - clip0)
            if owed != 0.0:
                # released over reflux_time: a volume dumped at once would leave as a
                # pair of surface bumps ~V / (2 width); released at a rate S it leaves
                # as a long wave ~S / (2 c)
                put = owed * min(1.0, dt / self.reflux_time) if self.reflux_time > 0 else owed
                left = self.far.add_volume(self.far_side, put, self.reflux_width)
                self.refluxed += put - left
                self._reflux_owed = owed - put + left
        self.time = t0 + dt
        self.far.time = self.time
        self.near.time = self.time
        self.steps += 1
        self.substeps += n

    def check(self):
        for m in (self.far, self.near):
            if hasattr(m, "check"):
                m.check()

    def diagnostics(self):
        df = self.far.diagnostics()
        dn = self.near.diagnostics()
        side_name = ("left", "right")
        far_iface = df[f"inflow_{side_name[self.far_side]}"]
        near_iface = dn[f"inflow_{side_name[self.near_side]}"]
        # the near field's buffer zone holds water on its way in or out (particles and the
        # flux owed to it): the coupled inventory counts it, and what the near field booked
        # through the interface is its boundary-state flux (buffer and fluid together)
        storage = dn.get("buffer_storage", 0.0)
        # booked by the near field: its boundary-state flux less what its bounded account wrote off
        near_state = (dn.get(f"boundary_flux_{side_name[self.near_side]}", near_iface)
                      - dn.get(f"buffer_account_clipped_{side_name[self.near_side]}", 0.0))
        # outer boundaries: the far field's other side and the near field's other side
        outer_far = df[f"inflow_{side_name[1 - self.far_side]}"]
        other = side_name[1 - self.near_side]
        # the near field's other side: its boundary-state flux, less what its bounded account wrote
        # off there (booked, never carried by particles), as at the interface
        outer_near = (dn.get(f"boundary_flux_{other}", dn[f"inflow_{other}"])
                      - dn.get(f"buffer_account_clipped_{other}", 0.0))
        left, right = (outer_far, outer_near) if self.far_side == 1 else (outer_near, outer_far)
        return {
            # written off by the near field, not yet placed in the far field (see reflux)
            "volume": df["volume"] + dn["volume"] + storage + self._reflux_owed,
            "volume_far": df["volume"],
            "volume_near": dn["volume"],
            "volume_near_buffer": storage,
            "momentum": df.get("momentum", 0.0) + dn.get("momentum", 0.0),
            "energy": df.get("energy", 0.0) + dn.get("energy", 0.0),
            "inflow_left": left,
            "inflow_right": right,
            # through the interface, as each model booked it (into the far field,
            # into the near field): their sum is the coupling's own mass defect
            "interface_into_far": far_iface,
            "interface_into_near": near_state,
            "interface_into_near_fluid": near_iface,
            "interface_mismatch": far_iface + near_state + self._reflux_owed,
            "interface_throughput": self.throughput,
            "interface_refluxed": self.refluxed,
            "interface_reflux_owed": self._reflux_owed,
            "clipped": df.get("clipped", 0.0) + dn.get("clipped", 0.0),
            self.far.name: df,
            self.near.name: dn,
        }

    def runup_rules(self):
        """The near field's shoreline rules, each read over both models (the higher shoreline)."""
        far = self.far.runup_rules() if hasattr(self.far, "runup_rules") else {}
        near = self.near.runup_rules() if hasattr(self.near, "runup_rules") else {}
        if not near:
            return far
        far_wet = list(far.values())[0] if far else None

        def both(rule):
            if far_wet is None:
                return rule
            return lambda wet_depth: max(rule(wet_depth), far_wet(wet_depth))
        return {name: both(rule) for name, rule in near.items()}

    def highest_wet_bed(self, wet_depth):
        return list(self.runup_rules().values())[0](wet_depth)

    def state_dict(self):
        out = {f"far.{k}": v for k, v in self.far.state_dict().items()}
        out.update({f"near.{k}": v for k, v in self.near.state_dict().items()})
        out["coupler"] = np.array([self.time, self._near_avg[0], self._near_avg[1], self.steps,
                                   self.substeps, self.far.step_seconds, self.near.step_seconds,
                                   self.throughput] + (list(self._kin[:2]) if self._kin is not None
                                                       else [np.nan, np.nan])
                                  + [self.refluxed, self._reflux_owed]
                                  + [self._kin[2] if self._kin is not None else np.nan]
                                  + [self.depth_offset])
        return out

    def load_state(self, state):
        self.far.load_state({k[4:]: v for k, v in state.items() if k.startswith("far.")})
        self.near.load_state({k[5:]: v for k, v in state.items() if k.startswith("near.")})
        c = state["coupler"]
        t, h, u, steps, sub, fs, ns = c[:7]
        self.throughput = float(c[7]) if len(c) > 7 else 0.0
        self._kin = None
        if len(c) > 12 and np.isfinite(c[8]):
            self._kin = np.array([c[8], c[9], c[12]], float)
        if len(c) > 11:
            self.refluxed, self._reflux_owed = float(c[10]), float(c[11])
        # the datum taken at the start (after the settle, which a resumed run does not repeat);
        # a checkpoint from before the datum had none
        self.depth_offset = float(c[13]) if len(c) > 13 else 0.0
        self.time, self._near_avg = float(t), (float(h), float(u))
        self.steps, self.substeps = int(steps), int(sub)
        self.far.step_seconds, self.near.step_seconds = float(fs), float(ns)

    def eta_at(self, xs, out=None):
        """Surface at gauges: from the model whose region holds each x."""
        return self._gauges(xs, out, self.near.eta_at)

    @property
    def eta_volume_at(self):
        """The gauges' water-volume reading (xs, out=None): the far field's surface, or the SPH
        particles' volume (``WCSPH2D.eta_volume_at``) where the near field holds x. Absent
        (AttributeError, so ``hasattr`` is False) when the near field has no such reading."""
        near_reading = self.near.eta_volume_at  # AttributeError: no volume reading
        return lambda xs, out=None: self._gauges(xs, out, near_reading)

    def _gauges(self, xs, out, near_reading):
        xs = np.asarray(xs, float)
        out = np.empty(xs.shape) if out is None else out
        far_x = (self.far.x_start, self.far.x_end)
        in_far = (xs >= far_x[0]) & (xs <= far_x[1])
        if np.any(in_far):
            out[in_far] = self.far.eta_at(xs[in_far])
        if np.any(~in_far):
            out[~in_far] = near_reading(xs[~in_far])
        return out

    def to_dataset(self):
        return {name: m.to_dataset() for name, m in self.components.items()}

    def overhead(self):
        """Wall time of the coupling itself (s): the exchange in the substep loop and the near field's boundary sampling."""
        return {"exchange": self.exchange_seconds,
                "sampling": float(getattr(getattr(self.near, "sides", None), "measure_seconds", 0.0)),
                "near_steps": self.near.step_seconds,
                "substeps_per_step": self.substeps / self.steps if self.steps else None}

    def describe(self):
        return {"far": self.far.describe(), "near": self.near.describe(),
                "interface": {"far_side": self.far_side, "near_side": self.near_side},
                "exchange": "far first with the near field's averaged invariant (lag one far "
                            "step); near subcycled with the far invariant interpolated in time"}
