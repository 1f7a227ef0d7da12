"""The near field's checkpoints and its state check: the model's parts that save, restore and vet its state.

``WCSPH2D`` inherits them (``Checkpoints``); a checkpoint is a dict of named arrays
(``state_dict``) from which ``load_state`` continues bit for bit.
"""
import math

import numpy as np

from . import kernels as K


class BlowUp(RuntimeError):
    """A numerical failure, with the time, place and quantity that went wrong."""

    def __init__(self, message, time=None, x=None, quantity=None, z=None):
        super().__init__(message)
        self.time = time
        self.x = x
        self.z = z
        self.quantity = quantity


class Checkpoints:
    """``state_dict`` / ``load_state`` and ``check`` of ``WCSPH2D``."""

    def state_dict(self):
        """The full state as named arrays, for a checkpoint: resuming from it continues bit for bit."""
        return {**self.particles.state(), "steps": self.steps, "since_euler": self._since_euler,
                "time": self.time, "dt_prev": np.nan if self._dt_prev is None else self._dt_prev,
                "vmax": self._vmax, "amax": self._amax, "speed_max": self.speed_max,
                **self.sides.state()}

    def load_state(self, state):
        """Continue from ``state_dict``'s arrays (or a checkpoint of the older layout, "counts" and "scalars")."""
        if "counts" in state:
            state = {**state, **legacy_state(state)}
        self.particles.load(state)
        self.steps, self._since_euler = int(state["steps"]), int(state["since_euler"])
        self.time, self._vmax, self._amax = float(state["time"]), float(state["vmax"]), float(state["amax"])
        self.speed_max = float(state.get("speed_max", self._vmax))
        self._update_numax()
        dtp = float(state["dt_prev"])
        self._dt_prev = None if math.isnan(dtp) else dtp
        self.sides.load(state)
        self._sort_from_state()
        if self.sides.sides and not bool(int(state.get("dirty", 1))):
            # the saved model's buffers hold the hydrostatic p of set_buffers, not the p the
            # sort derives from their density: restore them (and the walls that see them)
            self.sides.restore_buffers()
            self._wall_pressure()

    def check(self):
        """Raise BlowUp naming time, place and quantity: NaN, a particle through a wall or the bed, density out of range."""
        P = self.particles
        lo, hi = self.density_range
        args = (self.x_start, self.x_end, not self._open[0], not self._open[1], self._bed_x0, self._bed_dx,
                self._bed_z, 0.5 * self.dx, lo * self.rho0, hi * self.rho0)
        if self._device is not None and self._device.state_ok(args):
            return  # checked on the device; a failure is read and named on the host below
        i, code = K.check_state(P.S, P.kind, P.n_used, *args)
        if code == K.OK:
            return
        x, z = float(P.S[K.X, i]), float(P.S[K.Z, i])
        quantity = {K.NOT_FINITE: "state", K.LEFT_WALL: "x", K.RIGHT_WALL: "x", K.BED: "z",
                    K.DENSITY: "rho"}[code]
        detail = {
            K.NOT_FINITE: f"x = {x!r}, z = {z!r}, u = {P.S[K.U, i]!r}, w = {P.S[K.W, i]!r}, "
                          f"rho = {P.S[K.RHO, i]!r}",
            K.LEFT_WALL: f"x = {x:.6g} m < x_start = {self.x_start:g} m",
            K.RIGHT_WALL: f"x = {x:.6g} m > x_end = {self.x_end:g} m",
            K.BED: f"z = {z:.6g} m below the bed z_b = "
                   f"{K.bed_at(x, self._bed_x0, self._bed_dx, self._bed_z):.6g} m",
            K.DENSITY: f"rho = {P.S[K.RHO, i]:.6g} kg/m^3 outside [{lo * self.rho0:g}, {hi * self.rho0:g}]",
        }[code]
        raise BlowUp(f"near field blew up at t = {self.time:.6g} s, x = {x:.6g} m, z = {z:.6g} m: "
                     f"particle {int(P.pid[i])} {K.CHECK_NAMES[code]} ({detail})",
                     time=self.time, x=x, z=z, quantity=quantity)


def legacy_state(state):
    """The named scalars of a checkpoint whose counters and scalars were two unnamed arrays."""
    counts = [int(v) for v in state["counts"]]
    sc = [float(v) for v in state["scalars"]]
    out = dict(zip(("n_used", "created", "deleted", "steps", "since_euler"), counts[:5]))
    out["dirty"] = counts[5] if len(counts) > 5 else 1
    out.update(zip(("time", "dt_prev", "vmax", "amax"), sc[:4]))
    out["speed_max"] = sc[4] if len(sc) > 4 else sc[2]
    return out
