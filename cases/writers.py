"""Output writers: netCDF snapshot series, gauge series and the run summary.

Writers never compute physics: they take what models hand them
(``to_dataset()``, diagnostics) and put it on disk. Snapshot files are written
record by record along an unlimited ``time`` dimension and synced after each
record, so an interrupted run leaves a valid file up to its last snapshot.
"""
import json
import math
import os
from pathlib import Path

import netCDF4
import numpy as np

def time_attrs(origin="1970-01-01 00:00:00"):
    """CF attributes of ``time``: seconds since ``origin`` (``output.time_origin``, UTC), t = 0 at the start.

    CF 1.8 (section 4.4) wants a time coordinate's units as "<unit> since
    <date>"; a simulated experiment has no date of its own, so its origin is the
    scene's (default the Unix epoch). xarray decodes such a coordinate to dates;
    ``xarray.open_dataset(path, decode_times=False)`` keeps the seconds.
    """
    return {"units": f"seconds since {origin}", "calendar": "proleptic_gregorian",
            "long_name": "simulated time from the start of the run", "standard_name": "time",
            "axis": "T"}


def _history():
    """CF's history attribute: when and by what the file was written."""
    from datetime import datetime, timezone
    return f"{datetime.now(timezone.utc).isoformat(timespec='seconds')} written by wavecouple"


class SeriesWriter:
    """A netCDF file of snapshots: coordinates from the first dataset, one record per append."""

    def __init__(self, path, first, title, attrs=None, time_origin="1970-01-01 00:00:00"):
        self.path = Path(path)
        self.nc = netCDF4.Dataset(self.path, "w", format="NETCDF4")
        self.nc.Conventions = "CF-1.8"
        self.nc.title = title
        self.nc.source = "wavecouple"
        self.nc.history = _history()
        for k, v in (attrs or {}).items():
            setattr(self.nc, k, v)
        self.nc.createDimension("time", None)
        t = self.nc.createVariable("time", "f8", ("time",))
        t.setncatts(time_attrs(time_origin))
        for name, coord in first.coords.items():
            if name == "time" or coord.ndim != 1:
                continue
            dim = coord.dims[0]
            if dim not in self.nc.dimensions:
                self.nc.createDimension(dim, coord.size)
            v = self.nc.createVariable(name, "f8", (dim,))
            v.setncatts(dict(coord.attrs))
            v[:] = coord.values
        self.timed = []
        for name, var in first.data_vars.items():
            static = "time" not in var.attrs.get("varies_with", "time")
            dims = tuple(var.dims) if static else ("time",) + tuple(var.dims)
            v = self.nc.createVariable(name, "f8", dims, zlib=True, complevel=1,
                                       fill_value=np.nan if not static else None)
            attrs = {k: val for k, val in var.attrs.items() if k != "varies_with"}
            v.setncatts(attrs)
            if static:
                v[:] = var.values
            else:
                self.timed.append(name)
        self.records = 0
        self.nc.sync()

    @classmethod
    def reopen(cls, path, records):
        """Continue a series file after its first ``records`` records (a resumed run)."""
        self = cls.__new__(cls)
        self.path = Path(path)
        self.nc = netCDF4.Dataset(self.path, "a")
        self.timed = [name for name, v in self.nc.variables.items()
                      if v.dimensions[:1] == ("time",) and name != "time"]
        self.records = int(records)
        return self

    def append(self, ds):
        k = self.records
        self.nc["time"][k] = float(ds["time"])
        for name in self.timed:
            self.nc[name][k, ...] = ds[name].values
        self.records += 1
        self.nc.sync()

    def close(self):
        if self.nc is not None:
            self.nc.close()
            self.nc = None


class GaugeRecorder:
    """Surface elevation at fixed x, sampled every step, memory bounded.

    Rows are kept every ``stride`` steps; when the buffer fills, every other row
    is dropped and the stride doubles, so at least ``max_rows / 2`` rows of the
    whole run are always kept. ``resample`` then writes at most ``max_rows``.
    The latest sample is always kept too (even between strides), so the
    series ends at the last time recorded. With ``volume=True`` a second
    reading is kept beside eta, row for row: the model's ``eta_volume_at``
    (SPH: the surface of the water the particles carry, see
    ``sph.WCSPH2D.eta_volume_at``).
    """

    def __init__(self, xs, max_rows=10_000, volume=False):
        self.xs = np.asarray(xs, float)
        self.max_rows = max_rows
        self.capacity = 4 * max_rows
        self.t = np.empty(self.capacity)
        self.eta = np.empty((self.capacity, self.xs.size))
        self.vol = np.empty((self.capacity, self.xs.size)) if volume else None
        self.n = 0
        self.stride = 1
        self.calls = 0
        self._buf = np.empty(self.xs.size)
        self._buf_vol = np.empty(self.xs.size)
        self._pending = None  # time of the latest sample when it fell between strides

    def _read(self, model):
        model.eta_at(self.xs, self._buf)
        if self.vol is not None:
            model.eta_volume_at(self.xs, self._buf_vol)

    def record(self, t, model, force=False):
        self.calls += 1
        if not force and (self.calls - 1) % self.stride:
            self._read(model)
            self._pending = t
            return
        self._pending = None
        if self.n == self.capacity:
            half = self.capacity // 2
            self.t[:half] = self.t[0:self.capacity:2]
            self.eta[:half] = self.eta[0:self.capacity:2]
            if self.vol is not None:
                self.vol[:half] = self.vol[0:self.capacity:2]
            self.n = half
            self.stride *= 2
        self._read(model)
        self.t[self.n] = t
        self.eta[self.n] = self._buf
        if self.vol is not None:
            self.vol[self.n] = self._buf_vol
        self.n += 1

    def state_dict(self):
        """Buffers and counters, for a checkpoint."""
        d = {"t": self.t[:self.n], "eta": self.eta[:self.n],
             "counters": np.array([self.n, self.stride, self.calls]),
             "pending": np.array([np.nan if self._pending is None else self._pending]),
             "buf": self._buf}
        if self.vol is not None:
            d["eta_volume"] = self.vol[:self.n]
            d["buf_volume"] = self._buf_vol
        return d

    def load_state(self, state):
        n, self.stride, self.calls = (int(v) for v in state["counters"])
        self.n = n
        self.t[:n] = state["t"]
        self.eta[:n] = state["eta"]
        p = float(state["pending"][0])
        self._pending = None if np.isnan(p) else p
        self._buf[:] = state["buf"]
        if self.vol is not None:
            if "eta_volume" in state:
                self.vol[:n] = state["eta_volume"]
                self._buf_vol[:] = state["buf_volume"]
            else:  # a checkpoint written before the volume reading: the run goes on without it
                self.vol = None

    def series(self, every=None):
        """(t, eta): the kept rows, resampled every ``every`` s or to at most ``max_rows``."""
        return self._series(self.eta, self._buf, every)

    def series_volume(self, every=None):
        """(t, eta_volume) as ``series``, or None without the volume reading."""
        if self.vol is None:
            return None
        return self._series(self.vol, self._buf_vol, every)

    def _series(self, rows, buf, every):
        t = self.t[:self.n]
        eta = rows[:self.n]
        if self._pending is not None:
            t = np.append(t, self._pending)
            eta = np.vstack([eta, buf[None, :]])
        if t.size == 0:
            return t, eta
        if every is not None:
            times = np.arange(0.0, t[-1] + 1e-9 * max(1.0, t[-1]), every)
        elif t.size > self.max_rows:
            times = np.linspace(t[0], t[-1], self.max_rows)
        else:
            return t.copy(), eta.copy()
        out = np.empty((times.size, self.xs.size))
        for k in range(self.xs.size):
            out[:, k] = np.interp(times, t, eta[:, k])
        return times, out


def write_gauges(path, recorder, every=None, model_of_gauge=None, time_origin="1970-01-01 00:00:00"):
    t, eta = recorder.series(every)
    with netCDF4.Dataset(path, "w", format="NETCDF4") as nc:
        nc.Conventions = "CF-1.8"
        nc.title = "wavecouple surface-elevation gauges"
        nc.source = "wavecouple"
        nc.history = _history()
        nc.createDimension("time", t.size)
        nc.createDimension("gauge", recorder.xs.size)
        v = nc.createVariable("time", "f8", ("time",))
        v.setncatts(time_attrs(time_origin))
        v[:] = t
        v = nc.createVariable("gauge", "i4", ("gauge",))
        v.setncatts({"long_name": "gauge number"})
        v[:] = np.arange(recorder.xs.size)
        v = nc.createVariable("x", "f8", ("gauge",))
        v.setncatts({"units": "m", "long_name": "gauge position"})
        v[:] = recorder.xs
        v = nc.createVariable("eta", "f8", ("time", "gauge"))
        v.setncatts({"units": "m", "long_name": "free-surface elevation at the gauge"})
        v[:] = eta
        vol = recorder.series_volume(every)
        if vol is not None:
            v = nc.createVariable("eta_volume", "f8", ("time", "gauge"))
            v.setncatts({"units": "m", "long_name": "surface of the water column's volume at the gauge: "
                         "the far field's surface, or in the near field the bed plus the depth the "
                         "SPH particles carry within 2h of the gauge (dx^2 each)"})
            v[:] = vol[1]
        if model_of_gauge is not None:
            nc.createVariable("model", str, ("gauge",))[:] = np.array(model_of_gauge, dtype=object)


def _clean(obj):
    """JSON-safe copy: numpy scalars to Python, non-finite floats to None."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    return obj


def write_summary(path, summary):
    """Write summary.json atomically (a reader never sees half a file)."""
    path = Path(path)
    tmp = path.with_suffix(".json.tmp")
    try:
        tmp.write_text(json.dumps(_clean(summary), indent=2) + "\n")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_summary_in_place(path, summary):
    """On a full disk: the status, reason and time reached over the summary written at the start.

    The start's summary.json holds more than these keys, so rewriting its own
    bytes needs no new space on the disk. Raises OSError when even that fails.
    """
    keep = {k: summary.get(k) for k in ("name", "scene", "status", "reason", "time_reached",
                                          "duration", "snapshots")}
    text = json.dumps(_clean(keep), indent=1) + "\n"
    with open(path, "r+") as f:
        if len(text) > os.fstat(f.fileno()).st_size:
            keep["reason"] = str(keep["reason"])[:200]
            text = json.dumps(_clean(keep)) + "\n"
        f.seek(0)
        f.write(text)
        f.truncate()
