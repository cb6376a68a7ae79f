"""The results of a sweep, rebuilt from its point files: results.csv, results.json, a plot."""
from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from ...bus.plots import has_value, legend_outside, mark_without_value, save_figure
from ...master import atomic_write_text, json_text
from ...bus.metrics import GROWTH_RATE, current_names

RESULT_COLUMNS = ("status", "verdict", "mode", "marginal", GROWTH_RATE.name, "frequency_hz",
                  "c_nms_per_rad",
                  "k_nm_per_rad", "v_crit_kmh", "kind", "wall_s", "worker", "joint_check",
                  "run_warning", "sandbox",
                  "step_check", "step_fine", "error", "key")


def collect(spec, out: Path) -> list[dict]:
    """One row per point of ``spec`` that has a point file, in the sweep's order."""
    from .file import point_key, sha256_of
    shas = {p: sha256_of(p) for p in {pt["joint"] for pt in spec.points}}
    if spec.analysis == "gust":
        shas[spec.vehicle_fmu] = sha256_of(spec.vehicle_fmu)
    from ..kernel import unique_labels
    joints = sorted({pt["joint"] for pt in spec.points})
    labels = dict(zip(joints, unique_labels(joints)))
    rows = []
    for point in spec.points:
        path = out / "points" / f"{point_key(spec, point, shas)}.json"
        try:
            rec = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        row = {"joint": labels[point["joint"]], "fmu": point["joint"],
               "fmu_sha256": shas[point["joint"]], "load": point["load"],
               "speed_kmh": point["speed_kmh"]}
        row.update({f"joint.{k}": v for k, v in point["params"].items()})
        rec = current_names(rec)                           # a point of an older version
        row.update({k: rec.get(k) for k in RESULT_COLUMNS})
        row["sandbox"] = "; ".join(rec.get("sandbox_notices") or []) or None   # refusals
        rows.append(row)
    return rows


def _write_parquet(rows, cols, path: Path) -> None:
    """``results.parquet`` (typed columns, for sweeps of many points) where pyarrow is
    installed (``buscosim[parquet]``); the CSV and JSON hold the same rows."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return
    import pandas as pd
    from ...master import atomic_path
    frame = pd.DataFrame([{k: r.get(k) for k in cols} for r in rows], columns=cols)
    for k in cols:        # a parameter column may mix numbers and texts ("60 degC")
        if frame[k].dtype == object and frame[k].map(type).nunique() > 1:
            frame[k] = frame[k].map(lambda v: None if v is None else str(v))
    with atomic_path(path) as tmp:
        frame.to_parquet(tmp, index=False)


def write_results(spec, out: Path) -> list[dict]:
    rows = collect(spec, out)
    params = sorted({k for r in rows for k in r if k.startswith("joint.")})
    cols = ["joint", "fmu", "fmu_sha256", "load", "speed_kmh", *params, *RESULT_COLUMNS]
    buf = io.StringIO()
    w = csv.DictWriter(buf, cols, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: "" if r.get(k) is None else r.get(k) for k in cols})
    atomic_write_text(out / "results.csv", buf.getvalue())
    atomic_write_text(out / "results.json", json_text(rows, indent=1) + "\n")
    _write_parquet(rows, cols, out / "results.parquet")
    from ..provenance import fmu_record, invocation
    fmus = sorted({pt["joint"] for pt in spec.points}) + (
        [spec.vehicle_fmu] if spec.analysis == "gust" else [])
    atomic_write_text(out / "inputs.json", json_text(
        {"sweep_file": str(spec.source), "fmus": [fmu_record(p) for p in fmus],
         **invocation()}, indent=2) + "\n")
    if rows and spec.analysis != "noop":
        _plot(spec, rows, params, out / "results.png")
    return rows


def _plot(spec, rows, params, path) -> None:
    """σ (gust), c (linearize) or V_crit (critical-speed) over speed, one line per series."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    key, label = {"gust": (GROWTH_RATE.name, GROWTH_RATE.label),
                  "linearize": ("c_nms_per_rad", "c_eq [N m s/rad]"),
                  "critical-speed": ("v_crit_kmh", "V_crit [km/h]")}[spec.analysis]
    series: dict = {}
    for r in rows:
        if not has_value(r.get(key)):
            continue
        name = ", ".join([r["joint"], r["load"]] + [f"{p.split('.', 1)[1]}={r[p]}" for p in params
                                                     if p in r])
        series.setdefault(name, []).append((r["speed_kmh"], float(r[key])))
    fig, ax = plt.subplots(figsize=(8, 5), dpi=100)
    colors = plt.cm.tab20(range(20))
    for i, (name, pts) in enumerate(series.items()):
        pts.sort()
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-" if i < 20 else "s--", ms=3,
                lw=1, label=name, color=colors[i % 20])
    if spec.analysis == "gust":
        ax.axhspan(ax.get_ylim()[0], 0, color="#e8f5e9", zorder=0)
        ax.axhline(0, color="k", lw=0.8)
        ax.text(0.01, 0.02, "shaded: stable (σ < 0)", transform=ax.transAxes, fontsize=7)
    mark_without_value(ax, [(r["speed_kmh"], r.get("verdict") or (
        "failed" if r.get("status") != "ok" else "undetermined"))
        for r in rows if not has_value(r.get(key))])
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel(label)
    ax.set_title(f"sweep {Path(spec.source).name}: {spec.analysis}", fontsize=10)
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        legend_outside(ax, fontsize=6)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)

