"""Files of a finished run: the run JSON, the two MAE CSVs, and where the checkpoint and PNGs go."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from taopdp.instance import atomic_write_text
from taopdp.monitoring.records import RunResult


def output_paths(output: str | Path) -> dict[str, Path]:
    """``run.json`` → ``run.json``, ``run-mae-interval.csv``, ``run-mae-edge.csv``,
    ``run.checkpoint.jsonl``, ``run-routes.png``, ``run-mae.png``."""
    p = Path(output)
    stem = p.with_suffix("") if p.suffix == ".json" else p
    return {
        "json": p if p.suffix == ".json" else p.with_suffix(".json"),
        "mae_interval": stem.parent / f"{stem.name}-mae-interval.csv",
        "mae_edge": stem.parent / f"{stem.name}-mae-edge.csv",
        "checkpoint": stem.parent / f"{stem.name}.checkpoint.jsonl",
        "routes_png": stem.parent / f"{stem.name}-routes.png",
        "mae_png": stem.parent / f"{stem.name}-mae.png",
    }


def write_outputs(result: RunResult, output: str | Path) -> dict[str, Path]:
    """Write the run JSON and the two MAE CSVs (atomically); return their paths."""
    paths = output_paths(output)
    atomic_write_text(paths["json"], json.dumps(result.to_dict(), indent=1) + "\n")
    buf = io.StringIO()
    wr = csv.writer(buf)
    wr.writerow(["interval", "t_start_s", "mae", "observed_fraction"])
    for n, (t, m) in enumerate(zip(result.interval_start, result.mae_interval, strict=True)):
        wr.writerow([n, f"{t:g}", f"{m:.6f}", f"{result.observed[:, n].mean():.6f}"])
    atomic_write_text(paths["mae_interval"], buf.getvalue())
    buf = io.StringIO()
    wr = csv.writer(buf)
    wr.writerow(["edge", "mae", "observed_intervals"])
    for e, m, o in zip(result.edge_ids, result.mae_edge, result.observed.sum(axis=1), strict=True):
        wr.writerow([e, f"{m:.6f}", int(o)])
    atomic_write_text(paths["mae_edge"], buf.getvalue())
    return paths

