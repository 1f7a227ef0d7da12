"""Particle storage: a struct of arrays with a fixed capacity, a kind per slot, and free lists.

Layout (see ``layout.py`` for the row names)::

    S[NV_STATE, capacity]   the state, sorted by cell: x, z, u, w, rho, the level n-1
                            (u1, w1, rho1), the lagged dissipative terms (adx, adz, dd),
                            the kernel-gradient correction (lxx, lxz, lzz), p, p/rho^2
    SW[NV_WORK, capacity]   the next state written by the pair loop (unsorted)
    kind, kind_w (int8)     FLUID, WALL, BUFFER, FREE per slot
    pid, pid_w (int32)      persistent particle number (the ``particle`` coordinate of the output)

Invariants (checked by the tests):

- Between steps ``S`` holds every particle in use in its first ``n_used`` slots,
  sorted by cell; slots ``[n_used, capacity)`` are free. Nothing is ever
  reallocated: creating a particle writes slot ``n_used`` (the head of the free
  tail) and deleting one marks its slot FREE; the next sort moves free slots to
  the tail again. ``dirty`` says a sort is due before the next pair loop.
- Particle numbers: every number in ``[0, capacity)`` is either carried by
  exactly one slot in use or on the stack ``free_ids[:n_free_ids]`` (the
  founding talk's "trash"); a deleted particle's number is reused by the next
  creation.
- Conversions between kinds (fluid <-> buffer) are a change of
  ``kind[k]`` in place and need no sort; ``created`` and ``deleted`` count
  every creation and deletion since construction, for the ledger.

The open sides (``buffers.OpenSides``) use exactly this: buffer particles are
kind BUFFER (they move with imposed values; the pair loop treats them as
fluid neighbours, not as targets), inflow creates particles with ``add`` and
outflow frees them, all between steps, so the pair loop and the sort never
see a size change.
"""
import numpy as np

from . import kernels as K


class Mirrored:
    """An array attribute of ``Particles`` or ``CellGrid`` whose current copy a device may hold.

    Reading it while the device holds its current copy copies that array back first
    (``CudaBackend.to_host``; the next device pass copies it up again, since a reader
    may write); with no device it is a plain attribute.
    """

    def __set_name__(self, owner, name):
        self.name = name
        self.key = "_m_" + name

    def __get__(self, obj, objtype=None):
        if obj is None:
            return self
        dev = obj.__dict__.get("_device")
        if dev is not None and self.name in dev.on_device:
            dev.to_host(self.name)
        return obj.__dict__[self.key]

    def __set__(self, obj, value):
        obj.__dict__[self.key] = value


class CapacityError(RuntimeError):
    """More particles requested than the fixed capacity holds."""


class Particles:
    """Fixed-capacity particle arrays (see the module docstring for the invariants)."""

    S, SW, kind, kind_w, pid, pid_w = (Mirrored() for _ in range(6))
    _device = None  # a device backend holding the current copy (``sph.device``), or None

    def __init__(self, capacity):
        capacity = int(capacity)
        if capacity < 1:
            raise ValueError(f"capacity = {capacity}: must be >= 1")
        self.capacity = capacity
        self.S = np.zeros((K.NV_STATE, capacity))
        self.SW = np.zeros((K.NV_WORK, capacity))
        self.S[K.LXX] = 1.0
        self.S[K.LZZ] = 1.0
        self.kind = np.full(capacity, K.FREE, dtype=np.int8)
        self.kind_w = np.full(capacity, K.FREE, dtype=np.int8)
        self.pid = np.full(capacity, -1, dtype=np.int32)
        self.pid_w = np.full(capacity, -1, dtype=np.int32)
        # stack of unused particle numbers, the lowest on top
        self.free_ids = np.arange(capacity - 1, -1, -1, dtype=np.int32)
        self.n_free_ids = capacity
        self.n_used = 0
        self.created = 0
        self.deleted = 0
        self.dirty = False

    # ---------------------------------------------------------------- creation / deletion
    def add(self, kind, x, z, u=0.0, w=0.0, rho=1000.0):
        """Create particles of one kind (arrays or scalars); return their slots. Never reallocates."""
        x = np.atleast_1d(np.asarray(x, float))
        n = x.size
        if self.n_used + n > self.capacity and n <= self.n_free_ids:
            self.compact()
        if self.n_used + n > self.capacity or n > self.n_free_ids:
            raise CapacityError(f"cannot create {n} particles: {self.n_used} of {self.capacity} "
                                f"slots in use")
        sl = slice(self.n_used, self.n_used + n)
        S = self.S
        S[K.X, sl] = x
        S[K.Z, sl] = z
        S[K.U, sl] = u
        S[K.W, sl] = w
        S[K.RHO, sl] = rho
        S[K.U1, sl] = S[K.U, sl]
        S[K.W1, sl] = S[K.W, sl]
        S[K.RHO1, sl] = S[K.RHO, sl]
        S[K.ADX, sl] = 0.0
        S[K.ADZ, sl] = 0.0
        S[K.DD, sl] = 0.0
        S[K.LXX, sl] = 1.0
        S[K.LXZ, sl] = 0.0
        S[K.LZZ, sl] = 1.0
        S[K.GRX, sl] = 0.0
        S[K.GRZ, sl] = 0.0
        S[K.NUT, sl] = 0.0
        S[K.P, sl] = 0.0
        S[K.PR, sl] = 0.0
        S[K.IRHO, sl] = 1.0 / S[K.RHO, sl]
        self.kind[sl] = kind
        top = self.n_free_ids
        self.pid[sl] = self.free_ids[top - n:top][::-1]
        self.n_free_ids -= n
        self.n_used += n
        self.created += n
        self.dirty = True
        return np.arange(sl.start, sl.stop)

    def remove(self, slots):
        """Delete the particles in ``slots``: mark them FREE, return their numbers to the stack."""
        slots = np.atleast_1d(np.asarray(slots, dtype=np.int64))
        if np.any(self.kind[slots] == K.FREE):
            raise ValueError("remove: a slot is already free")
        ids = self.pid[slots]
        n = ids.size
        self.free_ids[self.n_free_ids:self.n_free_ids + n] = ids[::-1]
        self.n_free_ids += n
        self.kind[slots] = K.FREE
        self.pid[slots] = -1
        self.deleted += n
        self.dirty = True

    def compact(self):
        """Move the slots freed since the last sort to the tail (stable; the model re-sorts anyway)."""
        n = self.n_used
        keep = np.flatnonzero(self.kind[:n] != K.FREE)
        m = keep.size
        self.S[:, :m] = self.S[:, keep]
        self.kind[:m] = self.kind[keep]
        self.pid[:m] = self.pid[keep]
        self.kind[m:n] = K.FREE
        self.pid[m:n] = -1
        self.n_used = m
        self.dirty = True

    # ---------------------------------------------------------------- views
    def state(self):
        """The slots in use as named arrays and counters (a checkpoint's particle part)."""
        n = self.n_used
        return {"S": self.S[:K.NV_WORK, :n], "kind": self.kind[:n], "pid": self.pid[:n],
                "free_ids": self.free_ids[:self.n_free_ids], "n_used": n, "created": self.created,
                "deleted": self.deleted, "dirty": int(self.dirty)}

    def load(self, state):
        """Back to ``state()``'s slots. A state written before the density-gradient rows (GRX, GRZ)
        loads with G = 0 (the first step after it diffuses as Molteni's term), one from before the
        viscosity row (NUT) with nu = 0 for a step."""
        n = int(state["n_used"])
        rows = state["S"].shape[0]
        if n > self.capacity or rows not in (K.NV_WORK, K.NUT, K.GRX):
            raise ValueError(f"checkpoint has {n} particles; this model holds {self.capacity}")
        self.S[:rows, :n] = state["S"]
        self.S[rows:K.NV_WORK, :n] = 0.0
        self.kind[:n] = state["kind"]
        self.kind[n:] = K.FREE
        self.pid[:n] = state["pid"]
        self.pid[n:] = -1
        nf = state["free_ids"].size
        self.free_ids[:nf] = state["free_ids"]
        self.n_free_ids = nf
        self.n_used, self.created, self.deleted = n, int(state["created"]), int(state["deleted"])

    def count(self, kind):
        return int(np.count_nonzero(self.kind[:self.n_used] == kind))

    def in_use(self):
        """Boolean mask of the slots [0, n_used) that hold a particle."""
        return self.kind[:self.n_used] != K.FREE

    def nbytes(self):
        """Bytes held by the particle arrays (the state, the work copy, kinds, numbers)."""
        return sum(a.nbytes for a in (self.S, self.SW, self.kind, self.kind_w, self.pid,
                                      self.pid_w, self.free_ids))
