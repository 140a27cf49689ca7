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
from taopdp.errors import TaopdpError
from taopdp.experiments.grid import GridResult, rows_arrays
from taopdp.experiments.spec import GridSpec
from taopdp.instance import atomic_write_text
from taopdp.strict_json import dumps

log = logging.getLogger("taopdp.experiments")

#: Columns of ``results.csv`` that are measured, not computed: left out when results are compared.
TIMING_COLUMNS = ("solver_time", "wall_time", "driver_time")


class OutputGuardError(TaopdpError):
    """An output folder that holds results this grid must not replace (without ``--force``)."""


def settings_dict(spec: GridSpec | dict[str, Any]) -> dict[str, Any]:
    """What decides a grid's results, independent of where it runs: every field of the spec
    (scenario starts, flights, policies and their parameters, coverages, seeds, backends, and any
    field added later, e.g. ``policy_coverages``) but its name, description and the paper's
    reference table; the instance, dataset and curve files by file name (their content enters the
    run cache's keys, and :func:`guard_results` compares the results). Empty fields are left out,
    so that a field added with an empty default keeps the hash of older grids."""
    d = _spec_dict(spec) if isinstance(spec, GridSpec) else dict(spec)

    def by_name(v: Any) -> Any:  # a file named by a path: by its name
        if isinstance(v, dict):
            return {k: by_name(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [by_name(x) for x in v]
        if isinstance(v, float):
            return round(v, 9)
        return Path(v).name if isinstance(v, str) and "/" in v and not v.startswith("synthetic") else v

    out: dict[str, Any] = {}
    for k, v in sorted(d.items()):
        if k in ("name", "description", "paper") or v in (None, "", [], (), {}):
            continue
        if k == "scenarios":
            v = [round(float(sc["start_s"]), 6) for sc in v]
        out[k] = by_name(v)
    return out


def settings_hash(spec: GridSpec | dict[str, Any]) -> str:
    """12 hex digits of the SHA-256 of :func:`settings_dict` (the folder name of a variant)."""
    import hashlib

    text = dumps(settings_dict(spec), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def recorded_settings(outdir: str | Path) -> str | None:
    """The settings hash of the grid whose ``grid.json`` is in ``outdir`` (``None``: no grid there)."""
    f = Path(outdir) / "grid.json"
    if not f.is_file():
        return None
    try:
        doc = json.loads(f.read_text())
        # from the recorded spec (the stored settings_hash is for reading: the rule may grow)
        return settings_hash(doc["spec"]) if doc.get("spec") else doc.get("settings_hash") or "unknown"
    except (OSError, ValueError, KeyError, TypeError):
        return "unreadable"


def guard_settings(outdir: str | Path, spec: GridSpec, *, force: bool, option: str = "--output") -> None:
    """Refuse to write ``spec``'s results over those of other settings in ``outdir`` (e.g. the
    shipped ``results/static`` after ``--flights 2``), unless ``force``. Called before any run."""
    rec = recorded_settings(outdir)
    mine = settings_hash(spec)
    if rec is None or rec == mine or force:
        return
    raise OutputGuardError(
        f"{option}: {outdir} holds the results of other settings (grid.json: settings {rec}, this grid: "
        f"{mine}); write elsewhere with -o DIR (e.g. {Path(outdir) / mine}) or pass --force to replace them")


def _comparable(df: pd.DataFrame) -> pd.DataFrame:
    cols = [c for c in df.columns if c not in TIMING_COLUMNS]
    out = df[cols].copy()
    for c in out.columns:
        if pd.api.types.is_float_dtype(out[c]):
            out[c] = out[c].round(9)
    return out.sort_values([c for c in ("run_key", "scenario", "policy", "coverage") if c in out.columns],
                           kind="stable").reset_index(drop=True)


def guard_results(outdir: str | Path, result: GridResult, *, force: bool, cache: str | Path | None = None) -> None:
    """Refuse to replace the results in ``outdir`` (same settings) by different ones, unless
    ``force``: the shipped reference results change only on purpose. Called before writing."""
    f = Path(outdir) / "results.csv"
    if force or not f.is_file():
        return
    try:
        old = pd.read_csv(f)
    except (OSError, ValueError):
        return
    new = result.table()
    a, b = _comparable(old), _comparable(new)
    same = list(a.columns) == list(b.columns) and a.shape == b.shape
    if same:
        same = bool(((a == b) | (a.isna() & b.isna())).all().all())
    if same:
        return
    where = f" (the runs are cached in {cache}: rerunning is quick)" if cache else ""
    raise OutputGuardError(
        f"--output: {outdir}: these results differ from the ones there ({len(new)} rows here, {len(old)} "
        f"there); nothing was written{where}; write them elsewhere with -o DIR or pass --force to replace them")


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


def flight_spread(result: GridResult, flights: pd.DataFrame) -> pd.DataFrame:
    """:func:`flight_table` with ``mae_sd``: the standard deviation of each flight's MAE over the
    runs of a policy and coverage (the spread band of the iteration figure)."""
    if not result.rows or flights.empty:
        return flights.assign(mae_sd=np.nan)
    t = result.table()
    df = pd.DataFrame(rows_arrays(result)["mae_flight"])
    df["policy"], df["coverage_pct"] = t["policy"].to_numpy(), t["coverage_pct"].to_numpy()
    sd = df.groupby(["policy", "coverage_pct"], sort=False).std(ddof=1).reset_index().melt(
        id_vars=["policy", "coverage_pct"], var_name="flight", value_name="mae_sd")
    sd["flight"] = sd["flight"].astype(int)
    return flights.merge(sd, on=["policy", "coverage_pct", "flight"], how="left")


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
        from taopdp.analysis.statistics import write_statistics

        for key, path in write_statistics(table, out, title).items():     # 95 % intervals, paired diffs
            paths[f"statistics_{key}"] = path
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
        "settings_hash": settings_hash(spec) if spec else None,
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
    text("grid.json", "grid_json", dumps(meta, indent=1, default=str) + "\n")
    if figures_too and not table.empty:
        paths["bar_png"] = figures.plot_bar(piv, out / "mae-bar.png", paper, err=figures.ci95(table))
        paths["scenario_png"] = figures.plot_scenarios(table, out / "mae-scenario.png")
        paths["edge_png"] = figures.plot_edges(edges, out / "mae-edge.png")
        cov0 = float(np.min(table["coverage_pct"]))
        paths["iteration_png"] = figures.plot_iterations(flight_spread(result, flights), out / "mae-iteration.png",
                                                         cov0)
    return paths


def _spec_dict(spec: GridSpec) -> dict[str, Any]:
    d = asdict(spec)
    # the paper's table is laid out on the grid's coverages; a coverage it does not give is null
    d["paper"] = {p: [None if v is None or v != v else v for v in vals] for p, vals in spec.paper.items()}
    d["scenarios"] = [{"name": s.name, "start_s": s.start} for s in spec.scenarios]
    return d
