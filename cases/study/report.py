"""A study's report: each variant's error and cost, the Pareto frontier, the table, the plot, the ensemble's spread (``cases.study``)."""
import csv
import math
from pathlib import Path

import numpy as np

from .spec import ENSEMBLE_KEY


# the primary error figure per reference kind (a key of summary["error"]; see primary_error)
PRIMARY = {
    "bump": "{norm}_h",
    "ritter": "{norm}_h",
    "stoker": "{norm}_h",
    "solitary": "max_error_over_a",
    "airy": "phase_speed_error",
    "runup_synolakis": "runup_relative_error",
    "lake_at_rest": "max_abs_eta_minus_level",
    "beji_battjes_1993": "mean_rms_over_H",
    "synolakis_1987_runup": "relative_error",
    "koshizuka_oka_1996": "front_max_relative_error",
}


SIGNED = ("phase_speed_error", "runup_relative_error", "relative_error")  # tabulated as |x|


def final_surface(run_dir):
    """(x, eta, time) of the last record of a run folder's farfield.nc, or None."""
    path = Path(run_dir) / "farfield.nc"
    if not path.exists():
        return None
    import netCDF4
    with netCDF4.Dataset(path) as nc:
        n = nc.dimensions["time"].size
        if n == 0:
            return None
        return (np.asarray(nc["x"][:], float), np.asarray(nc["eta"][n - 1, :], float),
                float(nc["time"][n - 1]))


def _dig(d, path):
    for part in path.split("."):
        if not isinstance(d, dict) or part not in d:
            return None
        d = d[part]
    return d


def numeric_keys(err, prefix=""):
    out = []
    for k, v in err.items():
        if isinstance(v, dict):
            out += numeric_keys(v, f"{prefix}{k}.")
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out.append(f"{prefix}{k}")
    return out


def primary_error(err, metric=None):
    """(name, |value|) of the figure a study tabulates from ``summary['error']``."""
    if not err or "unavailable" in err:
        return metric or "error", math.nan
    name = metric
    if metric is None:
        metric = PRIMARY.get(err.get("reference"), "").format(norm=err.get("norm", "L1"))
        name = f"|{metric}|" if metric in SIGNED else metric
    if metric == "mean_rms_over_H" and isinstance(err.get("gauges"), dict):
        vals = [g["rms_over_H"] for g in err["gauges"].values()]
        return name, float(np.mean(vals)) if vals else math.nan
    v = _dig(err, metric)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return name, math.nan
    return name, abs(float(v))


def finest_index(cells):
    known = [c for c in cells if c is not None]
    if not known or len(set(known)) == 1:
        return len(cells) - 1
    top = max(known)
    return max(i for i, c in enumerate(cells) if c == top)


def l1_against(final, ref):
    """L1 of eta(x) interpolated onto the reference grid, against the reference's eta."""
    x, eta, _ = final
    xf, ef, _ = ref
    e = np.interp(xf, x, eta) - ef
    if xf.size > 1:
        w = np.gradient(xf)
        return float(np.sum(np.abs(e) * w) / np.sum(w))
    return float(np.abs(e[0]))


def _cells(summary):
    n = [m.get("cells", m.get("particles")) for m in summary.get("models", {}).values()]
    n = [c for c in n if isinstance(c, int)]
    return sum(n) if n else None


def _step_seconds(summary):
    ws = summary.get("wall_seconds", {})
    n = [ws[m] for m in summary.get("models", {}) if isinstance(ws.get(m), (int, float))]
    return float(sum(n)) if n else math.nan


def _compute_output(summary):
    """(compute, output) seconds of a run: its time steps and coupling, and its writing (NaN: unknown)."""
    ws = summary.get("wall_seconds", {})
    try:
        out = float(ws["output"])
        return float(ws["total"]) - float(ws["build"]) - out, out
    except (KeyError, TypeError, ValueError):
        return math.nan, math.nan


def cost(row):
    """The frontier's cost of a study row: its compute time, or its wall time where that is unknown."""
    c = row.get("compute_seconds", math.nan)
    return c if isinstance(c, (int, float)) and math.isfinite(c) else row["wall_seconds"]


def _steps(summary):
    n = [v for k, v in summary.get("steps", {}).items()
         if isinstance(v, int) and not isinstance(v, bool) and not k.endswith("_retries")]
    return sum(n) if n else None


def pareto(walls, errors):
    """Indices on the Pareto frontier (no other point both faster and more accurate)."""
    ok = [i for i in range(len(walls))
          if math.isfinite(walls[i]) and math.isfinite(errors[i]) and errors[i] > 0]
    ok.sort(key=lambda i: (walls[i], errors[i]))
    front, best = [], math.inf
    for i in ok:
        if errors[i] < best:
            front.append(i)
            best = errors[i]
    return front


COLUMNS = ("status", "error", "compute_seconds", "output_seconds", "wall_seconds", "build_seconds",
           "total_seconds", "step_seconds",
           "steps", "cells", "frontier", "reference", "run_dir")


def write_csv(result, path):
    keys = result["keys"]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant"] + keys + ["metric"] + list(COLUMNS))
        for r in result["rows"]:
            w.writerow([r["variant"]] + [r["values"][k] for k in keys] + [result["metric"]]
                       + ["" if r[c] is None else r[c] for c in COLUMNS])


def write_netcdf(result, path):
    import xarray as xr
    rows = result["rows"]
    n = len(rows)
    data = {}
    for j, k in enumerate(result["keys"]):
        data[k] = ("variant", np.array([r["values"][k] for r in rows], dtype=object),
                   {"long_name": f"value of the scene key {k} (TOML text; 'unset' = removed)"})
    data["status"] = ("variant", np.array([r["status"] for r in rows], dtype=object),
                      {"long_name": "run status"})
    data["error"] = ("variant", np.array([r["error"] for r in rows], float),
                     {"long_name": f"error against the reference: {result['metric']}"})
    for c, what in (("compute_seconds", "wall time of the time steps and the coupling (the frontier's cost)"),
                    ("output_seconds", "wall time of writing the output"),
                    ("wall_seconds", "wall time of the run (total minus build)"),
                    ("build_seconds", "wall time of building the model"),
                    ("total_seconds", "total wall time"),
                    ("step_seconds", "wall time in the models' time steps (no output)")):
        data[c] = ("variant", np.array([r[c] for r in rows], float),
                   {"units": "s", "long_name": what})
    for c, what in (("steps", "time steps taken"), ("cells", "cells (far field)")):
        data[c] = ("variant", np.array([-1 if r[c] is None else r[c] for r in rows], np.int64),
                   {"long_name": f"{what} (-1: unknown)"})
    data["frontier"] = ("variant", np.array([int(r["frontier"]) for r in rows], np.int8),
                        {"long_name": "1 where the variant is on the Pareto frontier"})
    data["is_reference"] = ("variant", np.array([int(r["reference"]) for r in rows], np.int8),
                            {"long_name": "1 for the finest variant, the others' reference"})
    data["label"] = ("variant", np.array([r["label"] for r in rows], dtype=object), {})
    ds = xr.Dataset(data, coords={"variant": np.array([r["variant"] for r in rows], dtype=object)},
                    attrs={"title": f"wavecouple study {result['study']}", "source": "wavecouple",
                           "scene": result["scene"], "reference": result["reference"],
                           "reference_kind": result["reference_kind"] or "",
                           "metric": result["metric"], "varied_keys": ", ".join(result["keys"])})
    ds.to_netcdf(path)
    return n


def _fmt(v, spec=".3g"):
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if not math.isfinite(v) else format(v, spec)
    return str(v)


def markdown(result):
    keys = result["keys"]
    head = keys + [result["metric"], "compute s", "output s", "build s", "steps", "cells", "status",
                   "frontier"]
    lines = ["| " + " | ".join(h.replace("|", "\\|") for h in head) + " |",
             "|" + "---|" * len(head)]
    for r in result["rows"]:
        err = "0 (reference)" if r["reference"] else _fmt(r["error"])
        cells = [r["values"][k] for k in keys] + [
            err, _fmt(cost(r)), _fmt(r.get("output_seconds")), _fmt(r["build_seconds"]), _fmt(r["steps"]),
            _fmt(r["cells"]), r["status"], "*" if r["frontier"] else ""]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines)


def plot_frontier(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["rows"]
    keys = result["keys"]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    good = [r for r in rows if math.isfinite(r["error"]) and r["error"] > 0
            and math.isfinite(cost(r)) and cost(r) > 0]
    # one curve per combination of the keys after the first (e.g. one per flux)
    groups = {}
    for r in good:
        groups.setdefault(tuple(r["values"][k] for k in keys[1:]), []).append(r)
    cmap = plt.get_cmap("tab10")
    for j, (g, rs) in enumerate(groups.items()):
        name = ", ".join(f"{k.split('.')[-1]}={v}" for k, v in zip(keys[1:], g)) or None
        ax.plot([cost(r) for r in rs], [r["error"] for r in rs], "o-", lw=0.8,
                ms=6, color=cmap(j % 10), alpha=0.85, label=name)
    for r in good:  # the legend names the group, the point its value of the first key
        text = r["label"] if len(keys) < 2 else \
            f"{keys[0].split('.')[-1]}={r['values'][keys[0]]}"
        ax.annotate(text, (cost(r), r["error"]), textcoords="offset points",
                    xytext=(5, 4), fontsize=7)
    front = sorted((r for r in rows if r["frontier"]), key=cost)
    if front:
        fx, fy = [cost(r) for r in front], [r["error"] for r in front]
        ax.step(fx, fy, where="post", color="k", lw=1.4, ls="--", zorder=1)
        ax.plot(fx, fy, "o", ms=11, mfc="none", mec="k", mew=1.4, zorder=3,
                label="Pareto frontier (no variant faster and more accurate)")
    for r in rows:
        if r["reference"]:
            ax.text(0.99, 0.01, f"reference: {r['label']}", transform=ax.transAxes,
                    ha="right", va="bottom", fontsize=8)
    if good:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.margins(x=0.12, y=0.08)
    else:
        ax.text(0.5, 0.5, "no variant with a finite, positive error", transform=ax.transAxes,
                ha="center")
    ax.set_xlabel("compute time of the run: its time steps, no output (s)")
    ax.set_ylabel(f"error: {result['metric']}")
    ref = result["reference_kind"] or "finest variant"
    name = result["study"] if result["study"] == result["scene"] else \
        f"{result['study']} ({result['scene']})"
    ax.set_title(f"{name}: error against compute time, vs {ref}", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    if any(lab.get_label() and not lab.get_label().startswith("_") for lab in ax.lines):
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def summary_figures(summary):
    """{figure: value} of a run's summary: the runup by each rule, the reference's numeric figures, cost."""
    out = {}
    for rule, r in summary.get("runup_by_rule", {}).items():
        out[f"runup.{rule}"] = r["max"]
    err = summary.get("error") or {}
    if "unavailable" not in err:
        for k in numeric_keys(err):
            out[f"error.{k}"] = float(_dig(err, k))
    led = summary.get("ledger", {})
    for name, l in led.items():
        if isinstance(l, dict) and "defect_relative" in l:
            out[f"ledger.{name}.defect_relative"] = l["defect_relative"]
    ws = summary.get("wall_seconds", {})
    if "total" in ws:
        out["wall_seconds"] = ws["total"]
    return out


def spread(values):
    """{n, mean, std (sample, n - 1), min, max, values} of a list of numbers."""
    v = np.asarray(values, float)
    return {"n": int(v.size), "mean": float(np.mean(v)),
            "std": float(np.std(v, ddof=1)) if v.size > 1 else 0.0,
            "min": float(np.min(v)), "max": float(np.max(v)), "values": v.tolist()}


def ensemble_stats(result):
    """Per combination of the keys other than the perturbation: the spread of every figure."""
    keys = [k for k in result["keys"] if k != ENSEMBLE_KEY]
    groups = {}
    for r in result["rows"]:
        g = groups.setdefault(tuple(r["values"][k] for k in keys), {"members": [], "failed": 0})
        path = Path(r["run_dir"]) / "summary.json"
        if r["status"] != "completed" or not path.exists():
            g["failed"] += 1
            continue
        import json
        g["members"].append(summary_figures(json.loads(path.read_text())))
    out = []
    for values, g in groups.items():
        names = []
        for m in g["members"]:
            names += [n for n in m if n not in names]
        figs = {n: spread([m[n] for m in g["members"] if n in m]) for n in names}
        out.append({"values": dict(zip(keys, values)), "completed": len(g["members"]),
                    "failed": g["failed"], "figures": figs})
    return {"study": result["study"], "scene": result["scene"], "keys": keys, "groups": out}


def ensemble_markdown(stats, pattern=("runup.", "error.R_over_d", "error.relative_error",
                                      "error.runup_relative_error", "wall_seconds")):
    head = stats["keys"] + ["figure", "n", "mean", "std", "min", "max"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for g in stats["groups"]:
        for name, f in g["figures"].items():
            if not any(name.startswith(p) for p in pattern):
                continue
            lines.append("| " + " | ".join([str(g["values"][k]) for k in stats["keys"]] + [
                name, str(f["n"]), _fmt(f["mean"], ".4g"), _fmt(f["std"], ".2g"),
                _fmt(f["min"], ".4g"), _fmt(f["max"], ".4g")]) + " |")
    return "\n".join(lines)


def write_ensemble(stats, out_dir):
    """DIR/ensemble.json and DIR/ensemble.png (each runup rule's members, mean and +-1 std)."""
    import json
    out = Path(out_dir)
    (out / "ensemble.json").write_text(json.dumps(stats, indent=1))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = []
    for g in stats["groups"]:
        names += [n for n in g["figures"] if (n.startswith("runup.") or n.startswith("error.R_over_d"))
                  and n not in names]
    names = names or ["wall_seconds"]
    fig, axes = plt.subplots(1, len(names), figsize=(3.2 * len(names) + 1, 4.2), squeeze=False)
    labels = [", ".join(f"{k.split('.')[-1]}={v}" for k, v in g["values"].items()) or "members"
              for g in stats["groups"]]
    for ax, name in zip(axes[0], names):
        for i, g in enumerate(stats["groups"]):
            f = g["figures"].get(name)
            if f is None:
                continue
            ax.plot(np.full(f["n"], i) + np.linspace(-0.15, 0.15, f["n"]), f["values"], "o",
                    ms=4, alpha=0.6, color="C0")
            ax.errorbar(i + 0.3, f["mean"], yerr=f["std"], fmt="s", color="k", capsize=4)
        ax.set_xticks(range(len(labels)))
        ax.set_xticklabels(labels, rotation=30, ha="right", fontsize=7)
        ax.set_title(name, fontsize=9)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{stats['study']}: members (dots), mean +- 1 std (squares)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "ensemble.png", dpi=120)
    plt.close(fig)
    return out / "ensemble.json", out / "ensemble.png"
