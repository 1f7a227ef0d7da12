"""Exports of a run folder for other tools: the near field's particles as a VTK series.

``export_vtk(run_dir, out_dir=None)`` writes one VTK unstructured grid
(``.vtu``, written by meshio) of vertex cells per near-field snapshot, with
the point data velocity (u, 0, w), speed, pressure and kind (0 fluid, 1
wall, 2 buffer, as in ``nearfield.nc``), and a ParaView collection
``particles.pvd`` that gives each file its time: ParaView opens the .pvd as
one animated series (DualSPHysics and PySPH write the same kind of files).
The particles lie in the x-z plane (y = 0). ``nearfield.nc`` pads a
snapshot's missing particles with NaN; they are left out.
"""
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np


def export_vtk(run_dir, out_dir=None):
    """Write DIR/vtk/particles_NNNN.vtu and particles.pvd from DIR/nearfield.nc; return the .pvd path."""
    import meshio
    import netCDF4
    run_dir = Path(run_dir)
    src = run_dir / "nearfield.nc"
    if not src.is_file():
        raise FileNotFoundError(f"{run_dir}: no nearfield.nc (the run has no near field to export)")
    out = Path(out_dir) if out_dir is not None else run_dir / "vtk"
    out.mkdir(parents=True, exist_ok=True)
    entries = []
    with netCDF4.Dataset(src) as ds:
        t = np.asarray(ds["time"][:], float)
        for k, tk in enumerate(t):
            px = np.asarray(ds["px"][k], float)
            keep = np.isfinite(px)
            x = px[keep]
            z = np.asarray(ds["pz"][k], float)[keep]
            u = np.asarray(ds["pu"][k], float)[keep]
            w = np.asarray(ds["pw"][k], float)[keep]
            p = np.asarray(ds["pp"][k], float)[keep]
            kind = np.asarray(ds["pkind"][k], float)[keep].astype(np.int32)
            points = np.column_stack([x, np.zeros_like(x), z])
            cells = [("vertex", np.arange(x.size, dtype=np.int64).reshape(-1, 1))]
            mesh = meshio.Mesh(points, cells, point_data={
                "velocity": np.column_stack([u, np.zeros_like(u), w]),
                "speed": np.hypot(u, w), "pressure": p, "kind": kind})
            name = f"particles_{k:04d}.vtu"
            mesh.write(out / name, binary=True)
            entries.append((float(tk), name))
    pvd = out / "particles.pvd"
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
    lines += [f'    <DataSet timestep={quoteattr(repr(tk))} group="" part="0" file={quoteattr(name)}/>'
              for tk, name in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    pvd.write_text("\n".join(lines))
    return pvd
