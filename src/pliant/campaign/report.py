"""A campaign's results: the Parquet table (read, write), the per-controller summary, ``report.md`` and its plots.

Summary per controller (runs without an error): collision rate with the perceived obstacles, the 5th percentile and
median of the min true clearance [m], the share of runs with an undetected body whose peak (transient) or steady
(quasi-static) force passed its ISO/TS 15066 limit and the largest peak ratio, the task success rate, the median
completion time [s] of the successful runs, the median path deviation [m], DMP pause time [s] and faults.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from pliant.errors import ConfigError

TABLE = "results.parquet"


def write_table(rows: list[dict[str, Any]], path: str | Path) -> Path:
    """Write the rows as a Parquet table (columns: the union of the rows' keys, in first-seen order)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns: dict[str, list[Any]] = {}
    for row in rows:
        for k in row:
            columns.setdefault(k, [])
    for row in rows:
        for k, col in columns.items():
            col.append(row.get(k))
    out = Path(path)
    tmp = out.with_suffix(".parquet.tmp")
    pq.write_table(pa.table(columns), tmp)
    tmp.replace(out)  # a reader (or --resume after a crash) never sees half a table
    return out


def read_table(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a Parquet table. Raises ConfigError when it cannot be read."""
    import pyarrow.parquet as pq

    try:
        return list(pq.read_table(path).to_pylist())
    except (OSError, ValueError) as exc:
        raise ConfigError(f"results table {path}: expected a Parquet file, got {exc}") from None


def _col(rows: list[dict[str, Any]], key: str) -> np.ndarray:
    return np.array([np.nan if r.get(key) is None else r[key] for r in rows], dtype=float)


def summarise(rows: list[dict[str, Any]], controllers: list[str] | None = None) -> list[dict[str, Any]]:
    """One summary row per controller (see the module docstring)."""
    names = controllers or list(dict.fromkeys(r["controller"] for r in rows))
    out = []
    for name in names:
        mine = [r for r in rows if r["controller"] == name]
        ok = [r for r in mine if not r.get("error")]
        clear = _col(ok, "min_clearance")
        clear = clear[np.isfinite(clear)]
        body = [r for r in ok if r.get("undetected_region")]
        peak_ratio = _col(body, "peak_force_ratio")
        steady_ratio = _col(body, "steady_force_ratio")
        success = [r for r in ok if r.get("success")]
        out.append(
            {
                "controller": name,
                "runs": len(mine),
                "errors": len(mine) - len(ok),
                "collision_rate": float(np.mean([bool(r["collision"]) for r in ok])) if ok else math.nan,
                "clearance_p5": float(np.percentile(clear, 5)) if clear.size else math.nan,
                "clearance_median": float(np.median(clear)) if clear.size else math.nan,
                "with_body": len(body),
                "over_transient": float(np.mean(np.nan_to_num(peak_ratio) > 1.0)) if body else math.nan,
                "over_quasi_static": float(np.mean(np.nan_to_num(steady_ratio) > 1.0)) if body else math.nan,
                "max_peak_ratio": float(np.nanmax(peak_ratio)) if np.isfinite(peak_ratio).any() else math.nan,
                "success_rate": len(success) / len(ok) if ok else math.nan,
                "completion_median": float(np.nanmedian(_col(success, "completion_time"))) if success else math.nan,
                "deviation_median": float(np.nanmedian(_col(ok, "path_deviation"))) if ok else math.nan,
                "pause_median": float(np.nanmedian(_col(ok, "pause_time"))) if ok else math.nan,
                "faults": int(np.nansum(_col(ok, "faults"))) if ok else 0,
            }
        )
    return out


def _fmt(v: Any, digits: int = 3) -> str:
    if isinstance(v, float):
        return "–" if math.isnan(v) else f"{v:.{digits}g}"
    return str(v)


def summary_markdown(summary: list[dict[str, Any]], labels: dict[str, str] | None = None) -> str:
    """The summary as a markdown table."""
    head = (
        "| controller | runs | errors | collision rate | clearance p5 / median [m] | body runs | peak > limit | "
        "steady > limit | max peak / limit | success | completion median [s] | path deviation [m] | paused [s] |"
    )
    lines = [head, "|" + "---|" * 13]
    for s in summary:
        name = (labels or {}).get(s["controller"], s["controller"])
        lines.append(
            f"| {name} | {s['runs']} | {s['errors']} | {_fmt(s['collision_rate'])} | "
            f"{_fmt(s['clearance_p5'])} / {_fmt(s['clearance_median'])} | {s['with_body']} | "
            f"{_fmt(s['over_transient'])} | {_fmt(s['over_quasi_static'])} | {_fmt(s['max_peak_ratio'])} | "
            f"{_fmt(s['success_rate'])} | {_fmt(s['completion_median'])} | {_fmt(s['deviation_median'])} | "
            f"{_fmt(s['pause_median'])} |"
        )
    return "\n".join(lines)


def _binned_rate(rows: list[dict[str, Any]], key: str, edges: np.ndarray) -> np.ndarray:
    x = _col(rows, key)
    hit = np.array([bool(r["collision"]) for r in rows], dtype=float)
    out = np.full(len(edges) - 1, np.nan)
    for k in range(len(edges) - 1):
        sel = (x >= edges[k]) & (x < edges[k + 1]) if k < len(edges) - 2 else (x >= edges[k]) & (x <= edges[k + 1])
        if sel.any():
            out[k] = hit[sel].mean()
    return out


def plot_report(rows: list[dict[str, Any]], folder: str | Path) -> list[Path]:
    """The report's four figures (PNG) in ``folder``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    ok = [r for r in rows if not r.get("error")]
    names = list(dict.fromkeys(r["controller"] for r in ok))
    files = []

    fig, ax = plt.subplots(figsize=(7, 3.5))
    data = [np.clip(_col([r for r in ok if r["controller"] == n], "min_clearance"), -0.3, 0.5) for n in names]
    ax.boxplot([d[np.isfinite(d)] for d in data], tick_labels=names)
    ax.axhline(0.0, color="C3", lw=0.8)
    ax.set(ylabel="min true clearance [m]", title="clearance to perceived obstacles per controller")
    files.append(_save(fig, out / "clearance.png"))

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5), sharey=True)
    for key, ax, edges, label in (
        ("max_obstacle_speed", axes[0], np.linspace(0.1, 1.0, 6), "fastest obstacle [m/s]"),
        ("latency", axes[1], np.linspace(0.0, 0.2, 6), "perception latency [s]"),
    ):
        mid = 0.5 * (edges[1:] + edges[:-1])
        for n in names:
            ax.plot(mid, _binned_rate([r for r in ok if r["controller"] == n], key, edges), "o-", label=n)
        ax.set(xlabel=label)
    axes[0].set(ylabel="collision rate [-]")
    axes[0].legend(fontsize=7)
    files.append(_save(fig, out / "collision_rate.png"))

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for k, n in enumerate(names):
        r = _col([x for x in ok if x["controller"] == n and x.get("undetected_region")], "peak_force_ratio")
        ax.plot(np.full(r.size, k) + np.linspace(-0.2, 0.2, r.size), r, ".", alpha=0.6)
    ax.axhline(1.0, color="C3", lw=0.8, label="ISO/TS 15066 transient limit")
    ax.set_xticks(range(len(names)), names)
    ax.set(ylabel="peak force / limit [-]", title="undetected bodies")
    ax.legend(fontsize=7)
    files.append(_save(fig, out / "peak_force.png"))

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for n in names:
        mine = [r for r in ok if r["controller"] == n]
        ct = np.sort(_col([r for r in mine if r["success"]], "completion_time"))
        if mine:
            ax.step(ct, np.arange(1, ct.size + 1) / len(mine), where="post", label=n)
    ax.set(xlabel="completion time [s]", ylabel="share of trials done [-]", title="success vs completion time")
    ax.legend(fontsize=7)
    files.append(_save(fig, out / "success.png"))
    return files


def _save(fig: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def write_report(rows: list[dict[str, Any]], folder: str | Path, header: str, labels: dict[str, str]) -> Path:
    """``report.md`` with the summary table and the figures, in ``folder``."""
    out = Path(folder)
    figures = plot_report(rows, out / "figures")
    text = [header, "", summary_markdown(summarise(rows), labels), ""]
    text += [f"![{f.stem}](figures/{f.name})" for f in figures]
    errors = [r for r in rows if r.get("error")]
    if errors:
        text += ["", "Failed runs:", ""] + [f"- trial {r['trial']} {r['controller']}: {r['error']}" for r in errors]
    path = out / "report.md"
    path.write_text("\n".join(text) + "\n")
    return path
