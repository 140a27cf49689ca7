"""Files of a finished run: the run JSON, the two MAE CSVs, and where the checkpoint and PNGs go.

The run JSON is strict JSON (:mod:`taopdp.strict_json`): an MAE that does not exist (a flight or
interval without ground truth) is ``null`` and the reason is written beside it (``mae_reason``).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

from taopdp.instance import atomic_write_text
from taopdp.monitoring.records import RunResult
from taopdp.output_paths import check_file
from taopdp.strict_json import dumps

#: Why an MAE is ``null`` in the run JSON (and empty in the CSVs).
NO_TRUTH = "no interval with ground truth"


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
        "mae_map_png": stem.parent / f"{stem.name}-mae-map.png",
    }


def check_output_paths(output: str | Path, *, plots: bool = True) -> None:
    """Refuse (one line, :class:`~taopdp.output_paths.OutputPathError`) an ``--output`` of ``run``
    whose files cannot be written, before any flight is flown. ``-`` is refused: a run writes
    several files beside its JSON."""
    check_file(output, "--output")
    for key, p in output_paths(output).items():
        if plots or not key.endswith("_png"):
            check_file(p, f"--output ({key.replace('_', ' ')} file)")


def _num(x: float | None) -> str:
    return "" if x is None or not math.isfinite(x) else f"{x:.6f}"


def run_json(result: RunResult) -> dict[str, Any]:
    """:meth:`RunResult.to_dict` with every missing MAE ``null`` and its reason beside it."""
    d = result.to_dict()
    summary = d["summary"]
    if summary.get("mae") is None or not math.isfinite(summary["mae"]):
        summary["mae"], summary["mae_reason"] = None, NO_TRUTH
    if any(m is None or not math.isfinite(m) for m in d["mae_flight"]):
        d["mae_flight_reason"] = f"null: flight with {NO_TRUTH} in its window"
    if any(not math.isfinite(m) for m in d["mae_interval"]):
        d["mae_interval_reason"] = f"null: {NO_TRUTH} for that interval"
    for f in d["flights"]:
        if f.get("mae") is None or not math.isfinite(f["mae"]):
            f["mae"], f["mae_reason"] = None, NO_TRUTH
    return d


def write_outputs(result: RunResult, output: str | Path) -> dict[str, Path]:
    """Write the run JSON (strict) and the two MAE CSVs (atomically; a missing MAE is an empty cell);
    return their paths."""
    paths = output_paths(output)
    atomic_write_text(paths["json"], dumps(run_json(result), indent=1) + "\n")
    buf = io.StringIO()
    wr = csv.writer(buf)
    wr.writerow(["interval", "t_start_s", "mae", "observed_fraction"])
    for n, (t, m) in enumerate(zip(result.interval_start, result.mae_interval, strict=True)):
        wr.writerow([n, f"{t:g}", _num(m), f"{result.observed[:, n].mean():.6f}"])
    atomic_write_text(paths["mae_interval"], buf.getvalue())
    buf = io.StringIO()
    wr = csv.writer(buf)
    wr.writerow(["edge", "mae", "observed_intervals"])
    for e, m, o in zip(result.edge_ids, result.mae_edge, result.observed.sum(axis=1), strict=True):
        wr.writerow([e, _num(m), int(o)])
    atomic_write_text(paths["mae_edge"], buf.getvalue())
    return paths

