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
        with xr.open_dataset(far, decode_times=False) as ds:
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
    near = run / "nearfield.nc"
    if near.exists():
        written += _plot_nearfield(near, run, name, max_curves)
    if far.exists() and near.exists():
        written.append(_plot_coupled(far, near, run, name, summary, max_curves))
    gauges = run / "gauges.nc"
    if gauges.exists():
        with xr.open_dataset(gauges, decode_times=False) as ds:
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
        raise FileNotFoundError(f"{run}: no farfield.nc, nearfield.nc or gauges.nc to plot")
    return written


def _plot_nearfield(path, run, name, max_curves):
    """Surface from the particles at the snapshot times, and particle snapshots coloured by pressure."""
    import matplotlib.pyplot as plt
    import xarray as xr
    written = []
    with xr.open_dataset(path, decode_times=False) as ds:
        t = ds["time"].values
        xs = ds["xs"].values
        n = t.size
        pick = np.unique(np.linspace(0, n - 1, min(max_curves, n)).round().astype(int))
        fig, ax = plt.subplots(figsize=(10, 4.5))
        zb = ds["zb"].values if "zb" in ds else np.zeros_like(xs)
        ax.fill_between(xs, zb.min() - 0.05 * max(1e-3, np.ptp(zb)), zb, color="0.75", label="bed")
        cmap = plt.get_cmap("viridis")
        for j, k in enumerate(pick):
            ax.plot(xs, ds["eta"].values[k], color=cmap(j / max(1, len(pick) - 1)), lw=1.2,
                    label=f"t = {t[k]:.3g} s")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("elevation (m)")
        ax.set_title(f"{name}: free surface from the particles (rho > 0.5 rho0)")
        ax.legend(fontsize=8, ncol=2)
        fig.tight_layout()
        p = run / "nearfield_surface.png"
        fig.savefig(p, dpi=120)
        plt.close(fig)
        written.append(p)
        snaps = np.unique(np.linspace(0, n - 1, min(4, n)).round().astype(int))
        px_all, pz_all = ds["px"].values, ds["pz"].values
        xr_ = np.nanmax(px_all) - np.nanmin(px_all)
        zr_ = np.nanmax(pz_all) - np.nanmin(pz_all)
        aspect = min(max(zr_ / max(xr_, 1e-9), 0.15), 1.0)
        ncol = 2 if aspect > 0.5 and len(snaps) > 1 else 1
        nrow = int(np.ceil(len(snaps) / ncol))
        fig, axs = plt.subplots(nrow, ncol, figsize=(10, 10 / ncol * aspect * nrow + 0.8),
                                squeeze=False)
        for ax in axs.flat[len(snaps):]:
            ax.set_visible(False)
        kind = ds["pkind"].values if "pkind" in ds else None
        for ax, k in zip(axs.flat, snaps):
            px, pz, pp = ds["px"].values[k], ds["pz"].values[k], ds["pp"].values[k]
            ok = np.isfinite(px)
            fluid = ok if kind is None else ok & (kind[k] == 0)
            other = ok & ~fluid
            ax.scatter(px[other], pz[other], s=1, c="0.5")
            sc = ax.scatter(px[fluid], pz[fluid], s=1, c=pp[fluid], cmap="coolwarm")
            ax.set_aspect("equal")
            ax.set_title(f"t = {t[k]:.3g} s", fontsize=9)
            fig.colorbar(sc, ax=ax, label="p (Pa)")
        for ax in axs[-1]:
            ax.set_xlabel("x (m)")
        fig.tight_layout()
        p = run / "particles.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)
    return written


def _plot_coupled(far_path, near_path, run, name, summary, max_curves):
    """Both models' surfaces on one axis at the same snapshot times, the interface marked, the runup."""
    import matplotlib.pyplot as plt
    import xarray as xr
    with xr.open_dataset(far_path, decode_times=False) as f, xr.open_dataset(near_path, decode_times=False) as nf:
        t = f["time"].values
        n = min(t.size, nf["time"].size)
        pick = np.unique(np.linspace(0, n - 1, min(max_curves, n)).round().astype(int))
        x, zb, eta, h = f["x"].values, f["zb"].values, f["eta"].values, f["h"].values
        xs, zs, es = nf["xs"].values, nf["zb"].values, nf["eta"].values
        fig, ax = plt.subplots(figsize=(11, 4.5))
        xa = np.concatenate([x, xs])
        za = np.concatenate([zb, zs])
        order = np.argsort(xa)
        base = float(np.min(za))
        ax.fill_between(xa[order], base - 0.1 * abs(base) - 0.01, za[order], color="0.75", label="bed")
        cmap = plt.get_cmap("viridis")
        for j, k in enumerate(pick):
            c = cmap(j / max(1, len(pick) - 1))
            ax.plot(x, np.where(h[k] > 1e-6, eta[k], np.nan), color=c, lw=1.2,
                    label=f"t = {t[k]:.3g} s")
            wet = es[k] > zs + 1e-9
            ax.plot(xs, np.where(wet, es[k], np.nan), color=c, lw=1.2, ls="--")
        xi = x[-1] + 0.5 * (x[1] - x[0]) if xs[0] >= x[-1] else x[0] - 0.5 * (x[1] - x[0])
        ax.axvline(xi, color="k", lw=0.8, ls=":")
        ax.text(xi, ax.get_ylim()[1], " interface", va="top", fontsize=8)
        title = f"{name}: far field (solid) and SPH near field (dashed)"
        if "runup_max" in summary:
            title += f"; maximum runup {summary['runup_max']:.4g} m"
            err = summary.get("error", {})
            if "R_over_d_lab" in err:
                title += f" (R/d = {err['R_over_d']:.3g}, laboratory {err['R_over_d_lab']:.3g})"
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("elevation (m)")
        ax.legend(fontsize=8, ncol=2, loc="lower left")
        fig.tight_layout()
        p = run / "coupled_surface.png"
        fig.savefig(p, dpi=120)
        plt.close(fig)
    return p
