"""The near field's step on a CUDA device, through numba.cuda (``WCSPH2D(backend="cuda")``).

What runs on the device: the neighbour sort, the wall pass, the pair loop with every term
and the update, the bed friction, the step's statistics. The per-particle code is the CPU
kernels' own: a device thread runs ``kernels.pairs.force_and_update`` over its one moving
particle, ``kernels.walls.wall_gather`` over its one wall particle and
``kernels.friction.friction_apply`` over its one particle, compiled a second time (with
every ``@njit`` helper they call) as CUDA device functions (``device_twin``), so the two
backends cannot drift apart. Each term pattern compiles its own pair kernel, the terms
frozen into it (an absent term is a None constant, its branch pruned as on the CPU).

The sort is a counting sort as the CPU's: cells counted with atomics, an inclusive scan
(``CudaBackend.scan``), each particle placed in its cell, then each cell's particles put
back in their order of the work arrays, so the sorted order is the CPU's, not the
atomics': the pair sums run in the same order on both. The bed friction's column sums
are atomics (their order, and so their last bit, is the device's).

Particles stay on the device between steps. The host copies (``Particles.S``, ...,
``CellGrid.fluid_idx``, ...) are ``Mirrored``: the first read of one after a device step
copies that array back, and the next device step copies it up again (a host reader may
have written). So everything that reads particles on the host (the open sides' buffers,
gauges, the runup rules, snapshots, checkpoints) works unchanged. The state check runs
on the device (``CudaBackend.state_ok``: 8 bytes a step come back). A scene with open or
coupled sides, gauges or a shoreline copies the arrays those read across every step; one
with walls only (bed friction included) at its snapshots' times.

Tested without a GPU under numba's CUDA simulator (``NUMBA_ENABLE_CUDASIM=1``:
``tests/sph/test_device.py`` runs the same small scenes on both backends) and, where the
CUDA toolkit's NVVM is installed, by compiling every kernel to PTX.
"""
import math
import types

import numba
import numpy as np
from numba import cuda
from numba.core.registry import CPUDispatcher

from .layout import FLUID, FREE, WALL, P, PR, IRHO, RHO, U, W, X, Z, NUT
from .kernels.friction import COUNT, NBED, SU, SW_, TOP, friction_apply
from .kernels.pointwise import bed_at
from .kernels.pairs import force_and_update
from .kernels.pointwise import cell_of, check_state, tait_pressure
from .kernels.walls import wall_gather
from .terms import PairTerms

SIMULATED = bool(numba.config.ENABLE_CUDASIM)
# threads per block (the simulator runs each thread as a Python thread: small blocks)
TPB = 32 if SIMULATED else 128
# entries a thread of the prefix sum adds serially (``CudaBackend.scan``: chunks, then their totals)
CHUNK = 64


class DeviceUnavailable(RuntimeError):
    """A CUDA backend was asked for on a machine without a usable device."""


def device_status():
    """(usable, what): whether numba.cuda sees a device here, and which (or why not)."""
    try:
        if not cuda.is_available():
            return False, "no CUDA device or driver on this machine (numba.cuda.is_available() is False)"
        if SIMULATED:
            return True, "numba's CUDA simulator (NUMBA_ENABLE_CUDASIM=1)"
        dev = cuda.get_current_device()
        name = dev.name.decode() if isinstance(dev.name, bytes) else str(dev.name)
        return True, f"{name} (compute capability {dev.compute_capability[0]}.{dev.compute_capability[1]})"
    except Exception as e:  # a broken driver or toolkit: say what numba said
        return False, f"numba.cuda failed: {type(e).__name__}: {e}"


_TWINS = {}


def device_twin(fn):
    """The CUDA device function of an ``@njit`` function: its Python code compiled for the
    device, every ``@njit`` helper it calls replaced by that helper's twin."""
    if fn in _TWINS:
        return _TWINS[fn]
    py = fn.py_func
    env = dict(py.__globals__)
    for name in py.__code__.co_names:
        obj = env.get(name)
        if isinstance(obj, CPUDispatcher):
            env[name] = device_twin(obj)
        elif obj is numba.prange:  # a thread's share of a parallel loop runs serially
            env[name] = range
    clone = types.FunctionType(py.__code__, env, py.__name__, py.__defaults__, py.__closure__)
    _TWINS[fn] = twin = cuda.jit(device=True)(clone)
    return twin


def _blocks(n):
    return max((int(n) + TPB - 1) // TPB, 1)


def _frozen(v):
    """A term's value as a compile-time constant of a kernel: a float, a tuple of floats or None."""
    if v is None:
        return None
    if isinstance(v, np.ndarray):
        return tuple(float(e) for e in v)
    return float(v)


# ---------------------------------------------------------------- the kernels
_K = {}


def _kernels():
    """The pattern-independent kernels, compiled on first use."""
    if _K:
        return _K
    cell_d = device_twin(cell_of)
    tait_d = device_twin(tait_pressure)
    wall_d = device_twin(wall_gather)

    @cuda.jit
    def scan_chunks(a, n, sums):
        # each thread: the inclusive scan of its CHUNK entries, serially, their total to sums
        c = cuda.grid(1)
        i0 = c * CHUNK
        if i0 < n:
            acc = 0
            for i in range(i0, min(i0 + CHUNK, n)):
                acc += a[i]
                a[i] = acc
            sums[c] = acc

    @cuda.jit
    def scan_add(a, n, sums):
        i = cuda.grid(1)
        c = i // CHUNK
        if i < n and c > 0:
            a[i] += sums[c - 1]

    @cuda.jit
    def fill(a, n, v):
        i = cuda.grid(1)
        if i < n:
            a[i] = v

    @cuda.jit
    def count_cells(SW, kind_w, n_slots, cellw, counts, gsc):
        # counts[c + 1] += 1 for each slot of cell c (free slots: the virtual last cell)
        gx0, gz0, inv_cs, ncx, ncz = gsc
        i = cuda.grid(1)
        if i < n_slots:
            if kind_w[i] == FREE:
                c = ncx * ncz
            else:
                ix, iz = cell_d(SW[X, i], SW[Z, i], gx0, gz0, inv_cs, ncx, ncz)
                c = iz * ncx + ix
            cellw[i] = c
            cuda.atomic.add(counts, c + 1, 1)

    @cuda.jit
    def place(cellw, n_slots, cell_start, cursor, inv):
        i = cuda.grid(1)
        if i < n_slots:
            c = cellw[i]
            inv[cell_start[c] + cuda.atomic.add(cursor, c, 1)] = i
        # the slots of a cell in the atomics' order; order_cells puts them back in order

    @cuda.jit
    def order_cells(cell_start, ncell, inv):
        # one thread per cell: its slots in ascending order (a cell holds a few particles)
        c = cuda.grid(1)
        if c < ncell:
            s0 = cell_start[c]
            for k in range(s0 + 1, cell_start[c + 1]):
                v = inv[k]
                j = k - 1
                while j >= s0 and inv[j] > v:
                    inv[j + 1] = inv[j]
                    j -= 1
                inv[j + 1] = v

    @cuda.jit
    def scatter(SW, kind_w, pid_w, S, kind, pid, inv, n_slots, flags):
        # sorted slot k receives work slot inv[k]; flags[k] = 1 for a wall (the lists' scan)
        k = cuda.grid(1)
        if k < n_slots:
            i = inv[k]
            for v in range(SW.shape[0]):
                S[v, k] = SW[v, i]
            kind[k] = kind_w[i]
            pid[k] = pid_w[i]
            flags[k] = 1 if kind_w[i] == WALL else 0

    @cuda.jit
    def lists(kind, n_used, flags, fluid_idx, wall_idx):
        k = cuda.grid(1)
        if k < n_used:
            if kind[k] == WALL:
                wall_idx[flags[k] - 1] = k
            else:
                fluid_idx[k - flags[k]] = k

    @cuda.jit
    def pressure(S, fluid_idx, nf, rho0, b_eos):
        t = cuda.grid(1)
        if t < nf:
            k = fluid_idx[t]
            p = tait_d(S[RHO, k], rho0, b_eos)
            ir = 1.0 / S[RHO, k]
            S[P, k] = p
            S[PR, k] = p * ir * ir
            S[IRHO, k] = ir

    @cuda.jit
    def wet_columns(S, fluid_idx, nf, col_wet, gx0, inv_cs, ncx):
        t = cuda.grid(1)
        if t < nf:
            ix = int(math.floor((S[X, fluid_idx[t]] - gx0) * inv_cs))
            col_wet[1 + (0 if ix < 0 else (ncx - 1 if ix >= ncx else ix))] = 1

    @cuda.jit
    def walls(S, kind, pid, wall_idx, nw, cell_start, gsc, consts, SW, kind_w, pid_w, buffers, col_wet):
        # thread t: the CPU's gather (kernels.walls.wall_gather) over the one wall particle t
        t = cuda.grid(1)
        if t < nw:
            gx0, gz0, inv_cs, ncx, ncz, reach = gsc
            wall_d(S, kind, pid, (cell_start, gx0, gz0, inv_cs, ncx, ncz, reach), (wall_idx[t:t + 1], 1), consts,
                   (SW, kind_w, pid_w), buffers, col_wet)

    @cuda.jit
    def row_max(A, row0, row1, n, out):
        # out[r - row0] = max over t < n of A[r, t], for r in [row0, row1)
        t = cuda.grid(1)
        if t < n:
            for r in range(row0, row1):
                cuda.atomic.max(out, r - row0, A[r, t])

    bed_d = device_twin(bed_at)
    apply_d = device_twin(friction_apply)

    @cuda.jit
    def friction_zero(cols):
        i = cuda.grid(1)
        if i < cols.shape[1]:
            cols[TOP, i] = -math.inf
            for r in (SU, SW_, COUNT, NBED):
                cols[r, i] = 0.0

    @cuda.jit
    def friction_columns(S, kind, fluid_idx, nf, dx, x0, cols, bed_x0, bed_dx, bed_z):
        # kernels.friction.friction_columns with atomics (the sums' order is the atomics')
        t = cuda.grid(1)
        if t < nf:
            a = fluid_idx[t]
            if kind[a] == FLUID:
                xa = S[X, a]
                za = S[Z, a]
                inv = 1.0 / dx  # the column as the CPU's: times 1/dx, not over dx
                i = min(max(int((xa - x0) * inv), 0), cols.shape[1] - 1)
                cuda.atomic.max(cols, (TOP, i), za)
                cuda.atomic.add(cols, (SU, i), S[U, a])
                cuda.atomic.add(cols, (SW_, i), S[W, a])
                cuda.atomic.add(cols, (COUNT, i), 1.0)
                if za - bed_d(xa, bed_x0, bed_dx, bed_z) < dx:
                    cuda.atomic.add(cols, (NBED, i), 1.0)

    @cuda.jit
    def friction(S, kind, fluid_idx, nf, law, dx, x0, cols, bed_x0, bed_dx, bed_z):
        # thread t: the CPU's kernels.friction.friction_apply over the one moving particle t
        t = cuda.grid(1)
        if t < nf:
            apply_d(S, kind, (fluid_idx[t:t + 1], 1), law, dx, x0, cols, (bed_x0, bed_dx, bed_z))

    check_d = device_twin(check_state)

    @cuda.jit
    def first_bad(S, kind, n, limits, bed_z, bad):
        # thread t: the CPU's kernels.check_state over the one slot t; bad[0] = the lowest failing slot
        t = cuda.grid(1)
        if t < n:
            x_left, x_right, wall_left, wall_right, bed_x0, bed_dx, tol, rho_lo, rho_hi = limits
            if check_d(S[:, t:t + 1], kind[t:t + 1], 1, x_left, x_right, wall_left, wall_right, bed_x0, bed_dx,
                       bed_z, tol, rho_lo, rho_hi)[0] >= 0:
                cuda.atomic.min(bad, 0, t)

    _K.update(first_bad=first_bad, friction_zero=friction_zero, friction_columns=friction_columns, friction=friction,
              scan_chunks=scan_chunks, scan_add=scan_add, fill=fill, count_cells=count_cells, place=place,
              order_cells=order_cells, scatter=scatter, lists=lists, pressure=pressure,
              wet_columns=wet_columns, walls=walls, row_max=row_max)
    return _K


_STEP = {}


def step_kernel(terms, moment, walls):
    """The pair loop's kernel of one term pattern: ``terms`` (``PairTerms``) and the two flags
    frozen in, one thread per moving particle running ``kernels.pairs.force_and_update`` over it."""
    values = tuple(_frozen(v) for v in terms)
    key = (values, moment, walls)
    if key in _STEP:
        return _STEP[key]
    step_d = device_twin(force_and_update)
    alpha, nu, delta, hydro_dg, kgc, beta_coef, renorm, eddy, brk = values
    mom, wal = moment, walls

    @cuda.jit
    def pair_step(S, kind, pid, fluid_idx, nf, SW, kind_w, pid_w, stats, cell_start, gsc, consts, step,
                  contact_top, bed_z, cts):
        # thread t: the CPU's pair loop and update (kernels.pairs.force_and_update) over the one
        # moving particle t
        t = cuda.grid(1)
        if t < nf:
            gx0, gz0, inv_cs, ncx, ncz, reach = gsc
            contact, bed_x0, bed_dx, x_left, x_right = cts
            step_d(S, kind, pid, fluid_idx[t:t + 1], 1, SW, kind_w, pid_w, stats[:, t:t + 1],
                   (cell_start, gx0, gz0, inv_cs, ncx, ncz, reach), consts, step,
                   PairTerms(alpha, nu, delta, hydro_dg, kgc, beta_coef, renorm, eddy, brk), (mom, wal),
                   (contact, contact_top, bed_x0, bed_dx, bed_z, x_left, x_right))

    _STEP[key] = pair_step
    return pair_step


def _host(obj, name):
    """The host array behind ``obj``'s ``Mirrored`` attribute ``name``, without a copy back."""
    return obj.__dict__["_m_" + name]


class CudaBackend:
    """The device copies of a ``WCSPH2D``'s particles and grid, and its step's three passes."""

    PARTICLE_ARRAYS = ("S", "SW", "kind", "kind_w", "pid", "pid_w")
    GRID_ARRAYS = ("cell_start", "fluid_idx", "wall_idx", "col_wet")

    def __init__(self, model, compile_only=False):
        # compile_only: no device; host arrays stand in for the device's and every launch
        # records its kernel and argument types instead (``ptx``: the kernels compiled to
        # PTX where the toolkit's NVVM is installed but no GPU)
        self.compile_only = bool(compile_only)
        self.launches = {}
        ok, what = device_status() if not compile_only else (True, "compile only")
        if not ok:
            raise DeviceUnavailable(f"backend = \"cuda\": {what}; use backend = \"cpu\" (the default)")
        self.what = what
        self.model = model
        P, G = model.particles, model.grid
        self.owner = {**{n: P for n in self.PARTICLE_ARRAYS}, **{n: G for n in self.GRID_ARRAYS}}
        self.d = {n: self._to_device(_host(o, n)) for n, o in self.owner.items()}
        cap = P.capacity
        ncell = G.ncx * G.ncz
        for name, shape in (("cellw", cap), ("inv", cap), ("flags", cap), ("cursor", ncell + 1)):
            self.d[name] = self._empty(shape, np.int64)
        self.d["stats"] = self._empty((2, cap), np.float64)
        self.d["contact_top"] = self._to_device(np.ascontiguousarray(model._contact_top))
        self.d["bed_z"] = self._to_device(np.ascontiguousarray(model._bed_z, dtype=np.float64))
        self.d["fric_cols"] = self._to_device(model._fric_cols)
        self._sums = {}
        # the arrays whose current copy is the device's (a host read copies it back), and
        # those the host may have written since (the next device pass copies them up)
        self.on_device = set()
        self.host_written = set()
        P._device = self
        G._device = self
        self.k = _kernels()
        self.transfers = 0  # host <-> device copies of an array (each way counts one)

    # ------------------------------------------------------------ transfers, launches
    def _to_device(self, a):
        return np.array(a) if self.compile_only else cuda.to_device(a)

    def _empty(self, shape, dtype):
        return np.zeros(shape, dtype) if self.compile_only else cuda.device_array(shape, dtype)

    def _launch(self, kernel, n, *args):
        """Run ``kernel`` on n threads (blocks of TPB), or record its argument types (compile only)."""
        if self.compile_only:
            self.launches[(kernel, tuple(numba.typeof(a) for a in args))] = None
            return
        kernel[_blocks(n), TPB](*args)

    def ptx(self, cc=(8, 0)):
        """The PTX of every kernel launched so far (compile only): [(kernel name, PTX text)]."""
        return [(k.py_func.__name__, cuda.compile_ptx(k.py_func, sig, cc=cc)[0]) for k, sig in self.launches]

    def to_host(self, name):
        """Copy array ``name`` back to the host (a host reader asked for it)."""
        self.on_device.discard(name)
        self.host_written.add(name)
        if not self.compile_only:
            self.d[name].copy_to_host(_host(self.owner[name], name))
            self.transfers += 1

    def to_device(self):
        """Before a device pass: the arrays a host reader held go up again; then the device's
        copy of every mirrored array is the current one."""
        for name in self.host_written:
            if not self.compile_only:
                self.d[name].copy_to_device(_host(self.owner[name], name))
                self.transfers += 1
        self.host_written.clear()
        self.on_device.update(self.owner)

    def _scalar(self, name, i):
        if self.compile_only:
            return int(self.d[name][i])
        return int(self.d[name][i:i + 1].copy_to_host()[0])

    # ------------------------------------------------------------ the passes
    def scan(self, a, n):
        """Inclusive prefix sum of the device array ``a[:n]`` in place."""
        nc = (n + CHUNK - 1) // CHUNK
        sums = self._sums.get(nc)
        if sums is None:
            sums = self._sums[nc] = self._empty(nc, np.int64)
        self._launch(self.k["scan_chunks"], nc, a, n, sums)
        if nc > 1:
            self.scan(sums, nc)
            self._launch(self.k["scan_add"], n, a, n, sums)

    def sort(self, n_slots):
        """``kernels.sort_by_cell`` on the device: (n_fluid, n_wall); sets the particles' count."""
        self.to_device()
        m, d, k, go = self.model, self.d, self.k, self._launch
        G = m.grid
        ncell = G.ncx * G.ncz
        n = int(n_slots)
        go(k["fill"], ncell + 2, d["cell_start"], ncell + 2, 0)
        go(k["fill"], ncell + 1, d["cursor"], ncell + 1, 0)
        go(k["count_cells"], n, d["SW"], d["kind_w"], n, d["cellw"], d["cell_start"],
           (G.x0, G.z0, G.inv_cs, G.ncx, G.ncz))
        self.scan(d["cell_start"], ncell + 2)  # cell_start[c]: the start of cell c
        go(k["place"], n, d["cellw"], n, d["cell_start"], d["cursor"], d["inv"])
        go(k["order_cells"], ncell, d["cell_start"], ncell, d["inv"])
        go(k["scatter"], n, d["SW"], d["kind_w"], d["pid_w"], d["S"], d["kind"], d["pid"], d["inv"], n, d["flags"])
        n_used = self._scalar("cell_start", ncell)
        nw = 0
        if n_used:
            self.scan(d["flags"], n_used)
            nw = self._scalar("flags", n_used - 1) if not self.compile_only else m.n_wall
            go(k["lists"], n_used, d["kind"], n_used, d["flags"], d["fluid_idx"], d["wall_idx"])
        nf = n_used - nw
        go(k["pressure"], nf, d["S"], d["fluid_idx"], nf, m.rho0, m.b_eos)
        P = m.particles
        P.n_used = n_used
        P.dirty = False
        G.n_sorts += 1
        return nf, nw

    def wall_pressure(self, buf_walls, mid):
        """``kernels.wall_pressure`` on the device."""
        self.to_device()
        m, d, k, go = self.model, self.d, self.k, self._launch
        G = m.grid
        go(k["fill"], G.ncx + 1, d["col_wet"], G.ncx + 1, 0)
        go(k["wet_columns"], m.n_fluid, d["S"], d["fluid_idx"], m.n_fluid, d["col_wet"], G.x0, G.inv_cs, G.ncx)
        self.scan(d["col_wet"], G.ncx + 1)
        go(k["walls"], m.n_wall, d["S"], d["kind"], d["pid"], d["wall_idx"], m.n_wall, d["cell_start"],
           (G.x0, G.z0, G.inv_cs, G.ncx, G.ncz, G.reach), (m.h, m.g, m.rho0, m.b_eos), d["SW"], d["kind_w"],
           d["pid_w"], ((bool(buf_walls[0]), bool(buf_walls[1])), float(mid)), d["col_wet"])

    def pair_loop(self, terms, flags, consts, step, ct):
        """``kernels.force_and_update`` on the device (``ct`` a ``model.Contact``)."""
        self.to_device()
        m, d = self.model, self.d
        G = m.grid
        kern = step_kernel(terms, flags[0], flags[1])
        dt, span, euler = step
        step = (float(dt), float(span), bool(euler))
        self._launch(kern, m.n_fluid, d["S"], d["kind"], d["pid"], d["fluid_idx"], m.n_fluid, d["SW"],
                     d["kind_w"], d["pid_w"], d["stats"], d["cell_start"],
                     (G.x0, G.z0, G.inv_cs, G.ncx, G.ncz, G.reach), tuple(float(c) for c in consts), step,
                     d["contact_top"], d["bed_z"],
                     (float(ct.distance), float(ct.bed_x0), float(ct.bed_dx), float(ct.x_left), float(ct.x_right)))

    def bed_friction(self, dt, gn2):
        """``kernels.bed_friction`` on the device (its column sums by atomics: agree to round-off)."""
        self.to_device()
        m, d, k, go = self.model, self.d, self.k, self._launch
        cols = d["fric_cols"]
        bed = (float(m._bed_x0), float(m._bed_dx), d["bed_z"])
        go(k["friction_zero"], cols.shape[1], cols)
        go(k["friction_columns"], m.n_fluid, d["S"], d["kind"], d["fluid_idx"], m.n_fluid, m.dx, m.grid.x0, cols,
           *bed)
        go(k["friction"], m.n_fluid, d["S"], d["kind"], d["fluid_idx"], m.n_fluid, (float(dt), float(gn2)), m.dx,
           m.grid.x0, cols, *bed)

    def state_ok(self, limits):
        """``kernels.check_state`` on the device: True when every particle passes (nothing crosses to
        the host), False when one fails or the host holds the current state (the host check runs)."""
        if "S" not in self.on_device:
            return False
        n = self.model.particles.n_used
        bad = self._to_device(np.full(1, n, np.int64))
        x_left, x_right, wall_left, wall_right, bed_x0, bed_dx, _, tol, rho_lo, rho_hi = limits
        self._launch(self.k["first_bad"], n, self.d["S"], self.d["kind"], n,
                     (float(x_left), float(x_right), bool(wall_left), bool(wall_right), float(bed_x0),
                      float(bed_dx), float(tol), float(rho_lo), float(rho_hi)), self.d["bed_z"], bad)
        return not self.compile_only and int(bad.copy_to_host()[0]) == n

    def _row_max(self, A, rows, n):
        out = self._to_device(np.zeros(rows[1] - rows[0]))
        if n:
            self._launch(self.k["row_max"], n, A, rows[0], rows[1], n, out)
        return out if self.compile_only else out.copy_to_host()

    def max_stats(self, nf):
        """``kernels.max_stats``: (max |v|, max |dv/dt|) of the last step."""
        v2, a2 = self._row_max(self.d["stats"], (0, 2), nf)
        return math.sqrt(v2), math.sqrt(a2)

    def max_nut(self, n_used):
        """The largest NUT row of the slots in use (the mixing length's step limit)."""
        return float(self._row_max(self.d["S"], (NUT, NUT + 1), n_used)[0])
