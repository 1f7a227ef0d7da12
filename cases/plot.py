"""``wavecouple plot DIR``: PNGs of a run folder (surface snapshots with the bed, gauges)."""
import json
from pathlib import Path

import numpy as np


def plot_run(run_dir, max_curves=8):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import xarray as xr

    run = Path(run_dir)
    if not run.is_dir():
        raise FileNotFoundError(f"{run}: no such run folder")
    summary = {}
    if (run / "summary.json").exists():
        summary = json.loads((run / "summary.json").read_text())
    name = summary.get("name", run.name)
    written = []
    far = run / "farfield.nc"
    if far.exists():
        with xr.open_dataset(far) as ds:
            x = ds["x"].values
            zb = ds["zb"].values
            eta = ds["eta"].values
            h = ds["h"].values
            t = ds["time"].values
            n = t.size
            pick = np.unique(np.linspace(0, n - 1, min(max_curves, n)).round().astype(int))
            fig, ax = plt.subplots(figsize=(10, 4.5))
            base = min(float(zb.min()), float(np.nanmin(eta)))
            ax.fill_between(x, base - 0.05 * abs(base) - 0.01, zb, color="0.75", label="bed")
            cmap = plt.get_cmap("viridis")
            for j, k in enumerate(pick):
                e = np.where(h[k] > 1e-6, eta[k], np.nan)
                ax.plot(x, e, color=cmap(j / max(1, len(pick) - 1)), lw=1.2, label=f"t = {t[k]:.3g} s")
            ax.set_xlabel("x (m)")
            ax.set_ylabel("elevation (m)")
            ax.set_title(f"{name}: free surface")
            ax.legend(fontsize=8, ncol=2, loc="best")
            fig.tight_layout()
            p = run / "surface.png"
            fig.savefig(p, dpi=120)
            plt.close(fig)
            written.append(p)

            if n > 2:
                fig, ax = plt.subplots(figsize=(8, 5))
                wet_eta = np.where(h > 1e-6, eta, np.nan)
                m = ax.pcolormesh(x, t, wet_eta - np.nanmedian(wet_eta[0]), shading="auto",
                                  cmap="RdBu_r")
                fig.colorbar(m, ax=ax, label="eta - median initial level (m)")
                ax.set_xlabel("x (m)")
                ax.set_ylabel("t (s)")
                ax.set_title(f"{name}: surface in space and time")
                fig.tight_layout()
                p = run / "surface_xt.png"
                fig.savefig(p, dpi=120)
                plt.close(fig)
                written.append(p)
    gauges = run / "gauges.nc"
    if gauges.exists():
        with xr.open_dataset(gauges) as ds:
            fig, ax = plt.subplots(figsize=(10, 4))
            for k in range(ds.sizes["gauge"]):
                ax.plot(ds["time"].values, ds["eta"].values[:, k], lw=1,
                        label=f"x = {float(ds['x'][k]):g} m")
            ax.set_xlabel("t (s)")
            ax.set_ylabel("eta (m)")
            ax.set_title(f"{name}: gauges")
            ax.legend(fontsize=8)
            fig.tight_layout()
            p = run / "gauges.png"
            fig.savefig(p, dpi=120)
            plt.close(fig)
            written.append(p)
    if not written:
        raise FileNotFoundError(f"{run}: no farfield.nc or gauges.nc to plot")
    return written
