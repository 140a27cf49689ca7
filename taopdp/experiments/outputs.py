"""Files written for a finished grid (``docs/experiments.md`` lists them)."""

from __future__ import annotations

import io
import json
import logging
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from taopdp.analysis import figures, tables
from taopdp.experiments.grid import GridResult, rows_arrays
from taopdp.experiments.spec import GridSpec
from taopdp.instance import atomic_write_text

log = logging.getLogger("taopdp.experiments")


def edge_table(result: GridResult) -> pd.DataFrame:
    """Long table ``policy, coverage_pct, edge, mae``: per-edge MAE, mean over scenarios/seeds/backends."""
    if not result.rows:
        return pd.DataFrame(columns=["policy", "coverage_pct", "edge", "mae"])
    arr = rows_arrays(result)["mae_edge"]
    t = result.table()
    df = pd.DataFrame(arr, columns=list(result.edge_ids))
    df["policy"], df["coverage_pct"] = t["policy"].to_numpy(), t["coverage_pct"].to_numpy()
    g = df.groupby(["policy", "coverage_pct"], sort=False).mean()
    out = g.reset_index().melt(id_vars=["policy", "coverage_pct"], var_name="edge", value_name="mae")
    return out


def flight_table(result: GridResult) -> pd.DataFrame:
    """Long table ``policy, coverage_pct, flight, mae``: network MAE per flight, mean over scenarios."""
    if not result.rows:
        return pd.DataFrame(columns=["policy", "coverage_pct", "flight", "mae"])
    arr = rows_arrays(result)["mae_flight"]
    t = result.table()
    df = pd.DataFrame(arr)
    df["policy"], df["coverage_pct"] = t["policy"].to_numpy(), t["coverage_pct"].to_numpy()
    g = df.groupby(["policy", "coverage_pct"], sort=False).mean()
    out = g.reset_index().melt(id_vars=["policy", "coverage_pct"], var_name="flight", value_name="mae")
    out["flight"] = out["flight"].astype(int)
    return out.sort_values(["policy", "coverage_pct", "flight"], kind="stable").reset_index(drop=True)


def _csv(df: pd.DataFrame) -> str:
    buf = io.StringIO()
    df.to_csv(buf, index=False)
    return buf.getvalue()


def write_parquet(df: pd.DataFrame, path: Path) -> Path | None:
    """Parquet via pyarrow (written to a temporary file and renamed); ``None`` without pyarrow."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        log.warning("pyarrow is not installed: %s not written (pip install pyarrow)", path)
        return None
    tmp = path.with_name(f".{path.name}.tmp")
    df.to_parquet(tmp, index=False)
    tmp.replace(path)
    return path


def write_grid_outputs(result: GridResult, outdir: str | Path, spec: GridSpec | None = None,
                       figures_too: bool = True) -> dict[str, Path]:
    """Write tables (CSV, Parquet, Markdown), long per-edge / per-flight tables, figures, grid.json."""
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    table = result.table()

    def text(name: str, key: str, content: str) -> None:
        atomic_write_text(out / name, content)
        paths[key] = out / name

    text("results.csv", "results_csv", _csv(table))
    pq = write_parquet(table, out / "results.parquet")
    if pq:
        paths["results_parquet"] = pq
    title = f"Average MAE for Four Models under Different Conditions ({spec.name if spec else 'grid'})"
    piv = tables.mae_table(table)
    if not piv.empty:
        text("table.md", "table_md", tables.table_markdown(piv, title))
        text("table.csv", "table_csv", tables.table_csv(piv))
        text("summary.csv", "summary_csv", _csv(tables.summary(table)))
    paper = None
    if spec is not None and spec.paper and not piv.empty:
        paper = tables.paper_frame(spec.paper, [round(100 * c, 6) for c in spec.coverages])
        text("table-vs-paper.md", "paper_md",
             tables.comparison_markdown(piv, paper, title + ": here (paper)"))
        text("table-vs-paper.csv", "paper_csv", tables.comparison_csv(piv, paper))
    edges = edge_table(result)
    flights = flight_table(result)
    text("mae-edge.csv", "mae_edge_csv", _csv(edges))
    text("mae-flight.csv", "mae_flight_csv", _csv(flights))
    meta: dict[str, Any] = {
        "format": "taopdp-grid",
        "version": 1,
        "spec": _spec_dict(spec) if spec else None,
        "runs": len(result.runs),
        "finished": len(result.rows),
        "executed": result.executed,
        "cached": result.cached,
        "wall_time_s": result.wall_time,
        "runs_per_minute": result.runs_per_minute if result.executed else None,
        "workers": result.workers,
        # of every finished run, cached or not: what the grid costs on one worker
        "run_wall_time_sum_s": float(table["wall_time"].sum()) if not table.empty else 0.0,
        "failures": [{"run": asdict(r), "error": msg} for r, msg in result.failures],
    }
    text("grid.json", "grid_json", json.dumps(meta, indent=1, default=str) + "\n")
    if figures_too and not table.empty:
        paths["bar_png"] = figures.plot_bar(piv, out / "mae-bar.png", paper)
        paths["scenario_png"] = figures.plot_scenarios(table, out / "mae-scenario.png")
        paths["edge_png"] = figures.plot_edges(edges, out / "mae-edge.png")
        cov0 = float(np.min(table["coverage_pct"]))
        paths["iteration_png"] = figures.plot_iterations(flights, out / "mae-iteration.png", cov0)
    return paths


def _spec_dict(spec: GridSpec) -> dict[str, Any]:
    d = asdict(spec)
    d["scenarios"] = [{"name": s.name, "start_s": s.start} for s in spec.scenarios]
    return d
