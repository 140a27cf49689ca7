"""``run_experiment``: spec → grid on Dask (or serially) → cached rows → tables and figures."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from taopdp.experiments.grid import GridResult, run_grid
from taopdp.experiments.outputs import write_grid_outputs
from taopdp.experiments.spec import GridSpec
from taopdp.monitoring.estimation import dataset_from_spec


def default_output(spec: GridSpec) -> Path:
    return Path("results") / spec.name


def run_experiment(
    spec: GridSpec,
    output: str | Path | None = None,
    *,
    cache_dir: str | Path | None = None,
    fresh: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    serial: bool = False,
    figures: bool = True,
    client=None,
    on_start: Callable[[int, int], None] | None = None,
    on_result: Callable[[dict[str, Any], int, int], None] | None = None,
    before_write: Callable[[GridResult], None] | None = None,
) -> tuple[GridResult, dict[str, Path]]:
    """Run ``spec`` (resuming from the cache) and write its outputs to ``output``.

    The cache defaults to ``OUTPUT/cache``; ``fresh`` deletes it first. ``before_write`` (if given)
    sees the result before any output is written and may refuse it by raising. Returns the grid
    result and the paths written.
    """
    from taopdp.instance import load_instance

    out = Path(output) if output is not None else default_output(spec)
    cache = Path(cache_dir) if cache_dir is not None else out / "cache"
    if fresh and cache.is_dir():
        shutil.rmtree(cache)
    from taopdp.library import resolve

    instance = load_instance(resolve(spec.instance))
    gt = dataset_from_spec(spec.dataset, instance)
    result = run_grid(spec.runs(), instance, gt, cache_dir=cache, client=client, scheduler=scheduler,
                      workers=workers, serial=serial, on_start=on_start, on_result=on_result)
    if before_write is not None:
        before_write(result)
    paths = write_grid_outputs(result, out, spec, figures_too=figures)
    return result, paths
