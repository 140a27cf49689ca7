"""Running a grid of runs: serially, on an embedded Dask ``LocalCluster``, or on any Dask scheduler.

Every run is :func:`taopdp.monitoring.driver.run_policy` for one :class:`~taopdp.experiments.spec.RunSpec`.
Its result row (MAE, timings, per-flight / per-interval / per-edge MAE) is cached on disk under the
run key — a hash of everything the run depends on: instance, ground-truth content, policy with its
parameters, coverage, seed, backend, flights, start, and the time limit per solve when the spec
sets one — one JSON line per finished run in the cache's
:class:`~taopdp.checkpoint.Checkpoint` file, appended by the client as each run completes. A re-run,
or a grid interrupted and started again, only executes the runs whose row is missing. The key does
not hold the backend's code: each row records the backend's version and settings
(:func:`backend_stamp`), and a cached row made by another one is reported
(:attr:`GridResult.stale`), not silently taken for the current backend's.

The instance and the ground truth are sent to the workers once (``client.scatter(...,
broadcast=True)``) and every task refers to them, so a task carries only its small ``RunSpec``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import signal
import socket
import threading
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from taopdp.checkpoint import Checkpoint
from taopdp.errors import TaopdpError
from taopdp.experiments.spec import RunSpec, SpecError
from taopdp.instance import Instance, instance_to_dict
from taopdp.plan import SolveOptions
from taopdp.simulation.dataset import GroundTruth

log = logging.getLogger("taopdp.experiments")

ROW_FORMAT = "taopdp-grid-run"
CACHE_FORMAT = "taopdp-grid-cache"
#: Bump when the meaning of a cached row changes (invalidates every cache).
KEY_VERSION = 1

#: Columns of the tidy results table, in order.
COLUMNS = ["scenario", "start_s", "start_h", "policy", "coverage", "coverage_pct", "seed", "backend",
           "flights", "mae", "solver_time", "wall_time", "driver_time", "observed_fraction",
           "n_flights_flown", "run_key"]
#: Columns that depend on the machine (excluded when comparing two executions of a grid).
TIMING_COLUMNS = ["solver_time", "wall_time", "driver_time"]


class GridError(TaopdpError):
    """A grid cannot run as specified (dataset too short, unknown policy, scheduler unreachable…)."""


# ---------------------------------------------------------------------------------------------
# run keys and the cache
# ---------------------------------------------------------------------------------------------


def _sha(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()


def run_key(run: RunSpec, instance_hash: str, dataset_hash: str, policy_dict: dict[str, Any]) -> str:
    """Hash (24 hex digits) of the run's inputs; equal inputs → equal key, on any machine.

    The time limit enters only when set, so the runs at the backends' default limits keep the keys
    of the caches written before the spec had a ``time_limit``."""
    limit = {} if run.time_limit is None else {"time_limit": round(float(run.time_limit), 6)}
    return _sha(limit | {
        "v": KEY_VERSION,
        "instance": instance_hash,
        "dataset": dataset_hash,
        "policy": policy_dict,
        "coverage": round(float(run.coverage), 12),
        "seed": int(run.seed),
        "backend": run.backend,
        "flights": int(run.flights),
        "start": round(float(run.start), 6),
    })[:24]


class ResultCache:
    """The result rows of finished runs: ``runs.jsonl`` in ``directory`` (created on first write).

    One :class:`~taopdp.checkpoint.Checkpoint` line per run, appended and fsynced when the run's
    result arrives; a torn last line (the client killed mid-write) is dropped, so that run is
    repeated. The file's header holds :data:`ROW_FORMAT` and :data:`KEY_VERSION`; run keys make
    the rows of any number of grids share one cache.
    """

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self._log = Checkpoint(
            self.directory / "runs.jsonl", CACHE_FORMAT, {"row_format": ROW_FORMAT, "key_version": KEY_VERSION}
        )
        self._rows: dict[str, dict[str, Any]] | None = None

    @property
    def file(self) -> Path:
        return self._log.path

    def _loaded(self) -> dict[str, dict[str, Any]]:
        if self._rows is None:
            self._rows = {}
            for row in self._log.replay():
                if row.get("format") != ROW_FORMAT or not isinstance(row.get("key"), str):
                    log.warning("ignoring a line of %s: not a result row", self.file)
                    continue
                self._rows[row["key"]] = row
        return self._rows

    def get(self, key: str) -> dict[str, Any] | None:
        return self._loaded().get(key)

    def put(self, key: str, row: dict[str, Any]) -> None:
        row = {**row, "key": key}
        self._log.append(row)
        self._loaded()[key] = row

    def __contains__(self, key: str) -> bool:
        return key in self._loaded()

    def keys(self) -> list[str]:
        return sorted(self._loaded())


def backend_stamp(name: str) -> dict[str, Any]:
    """The backend ``name`` as a result row records it: its version and the settings that change
    results (:meth:`~taopdp.backends.base.Backend.settings`)."""
    from taopdp.backends import get_backend

    be = get_backend(name)
    return {"name": name, "version": be.version(), "settings": be.settings()}


# ---------------------------------------------------------------------------------------------
# one run (executed on a worker)
# ---------------------------------------------------------------------------------------------


def execute_run(instance: Instance, gt: GroundTruth, run: RunSpec, key: str = "",
                options: SolveOptions | None = None) -> dict[str, Any]:
    """Run one cell and return its result row (JSON-serialisable; what the cache stores);
    ``options`` go to every solve (``None``: the driver's default, ``SolveOptions(seed=run.seed,
    threads=1)``), with the run's ``time_limit`` when it has one."""
    from taopdp.monitoring.driver import run_policy

    if run.time_limit is not None:
        options = replace(options or SolveOptions(seed=run.seed, threads=1), time_limit=run.time_limit)
    res = run_policy(instance, gt, run.policy, flights=run.flights, start=run.start, coverage=run.coverage,
                     seed=run.seed, backend=run.backend, policy_params=run.params_dict() or None,
                     options=options)
    return {
        "format": ROW_FORMAT,
        "version": 1,
        "key": key,
        "run": asdict(run) | {"policy_params": run.params_dict()},
        "backend_stamp": backend_stamp(run.backend),
        "mae": float(res.mae),
        "solver_time": float(res.solver_time),
        "wall_time": float(res.wall_time),
        "driver_time": float(res.driver_time),
        "observed_fraction": float(res.observed.mean()) if res.observed.size else 0.0,
        "n_flights_flown": len(res.flights),
        "mae_flight": [None if m is None or not math.isfinite(m) else float(m) for m in res.mae_flight],
        "mae_interval": [float(x) for x in res.mae_interval],
        "mae_edge": [float(x) for x in res.mae_edge],
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }


def row_to_record(row: dict[str, Any]) -> dict[str, Any]:
    """The tidy-table record (scalars only) of a result row."""
    r = row["run"]
    return {
        "scenario": r["scenario"],
        "start_s": float(r["start"]),
        "start_h": float(r["start"]) / 3600.0,
        "policy": r["policy"],
        "coverage": float(r["coverage"]),
        "coverage_pct": round(100.0 * float(r["coverage"]), 6),
        "seed": int(r["seed"]),
        "backend": r["backend"],
        "flights": int(r["flights"]),
        "mae": row["mae"],
        "solver_time": row["solver_time"],
        "wall_time": row["wall_time"],
        "driver_time": row["driver_time"],
        "observed_fraction": row["observed_fraction"],
        "n_flights_flown": row["n_flights_flown"],
        "run_key": row["key"],
    }


# ---------------------------------------------------------------------------------------------
# the grid
# ---------------------------------------------------------------------------------------------


@dataclass
class GridResult:
    """Rows of every run (in grid order) and how the grid went."""

    runs: list[RunSpec]
    keys: list[str]
    rows: list[dict[str, Any]]
    edge_ids: tuple[str, ...]
    executed: int
    cached: int
    wall_time: float
    workers: int
    failures: list[tuple[RunSpec, str]] = field(default_factory=list)
    #: keys of the cached rows whose backend had another version or settings than it has now
    #: (rows that record none, from older caches, are not counted)
    stale: list[str] = field(default_factory=list)

    @property
    def runs_per_minute(self) -> float:
        """Executed runs per minute of grid wall time (cached runs do not count)."""
        return 60.0 * self.executed / self.wall_time if self.wall_time > 0 else float("nan")

    def table(self):
        """Tidy :class:`pandas.DataFrame`, one row per finished run, columns :data:`COLUMNS`."""
        import pandas as pd

        return pd.DataFrame([row_to_record(r) for r in self.rows], columns=COLUMNS)


def plan_runs(runs: Sequence[RunSpec], instance: Instance, gt: GroundTruth) -> list[str]:
    """Check the runs against instance and dataset and return their keys (grid order)."""
    from taopdp.monitoring.estimation import fingerprint
    from taopdp.monitoring.policies import get_policy

    if not runs:
        raise GridError("the grid has no runs")
    periods = {g.period for g in instance.gv_schedules}
    if len(periods) != 1:
        raise GridError(f"instance {instance.name!r} needs GV schedules with one common period")
    period = periods.pop()
    duration = gt.duration
    inst_hash = _sha(instance_to_dict(instance))
    data_hash = fingerprint(gt)
    policies: dict[tuple, dict[str, Any]] = {}
    keys = []
    for run in runs:
        end = run.start + run.flights * period
        if end > duration + 1e-6:
            raise GridError(
                f"scenario {run.scenario!r} (start {run.start / 60:g} min, {run.flights} flights of "
                f"{period / 60:g} min) ends at {end / 3600:g} h but the dataset covers "
                f"{duration / 3600:g} h; "
                "use fewer scenarios, a smaller spacing or fewer flights")
        pk = (run.policy, run.policy_params)
        if pk not in policies:
            policies[pk] = get_policy(run.policy, **run.params_dict()).to_dict()
        keys.append(run_key(run, inst_hash, data_hash, policies[pk]))
    from taopdp.backends import get_backend

    for name in sorted({r.backend for r in runs}):
        try:
            be = get_backend(name)
        except (KeyError, ValueError, ImportError) as exc:
            raise GridError(f"unknown or unavailable backend {name!r} ({exc})") from None
        if not be.available():
            raise GridError(f"backend {name!r} is not available here")
    return keys


def run_grid(
    runs: Sequence[RunSpec],
    instance: Instance,
    gt: GroundTruth,
    *,
    cache_dir: str | Path | None = None,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    processes: bool = True,
    serial: bool = False,
    on_start: Callable[[int, int], None] | None = None,
    on_result: Callable[[dict[str, Any], int, int], None] | None = None,
    run_fn: Callable[..., dict[str, Any]] = execute_run,
) -> GridResult:
    """Execute every run not yet in the cache and return all rows.

    Parameters
    ----------
    runs
        The grid (e.g. ``GridSpec.runs()``).
    cache_dir
        Directory of the per-run result files (no caching when ``None``).
    client
        An existing :class:`distributed.Client` (the caller owns it).
    scheduler
        Address of a running Dask scheduler (``tcp://host:8786``); its workers need taopdp installed.
    workers
        Workers of the embedded ``LocalCluster`` (default: the machine's cores), one thread each.
    processes
        ``LocalCluster`` workers as processes (default) or threads in this process.
    serial
        Run in this process one after the other, without Dask.
    on_start
        Called as ``on_start(total, cached)`` before the first run is submitted.
    on_result
        Called as ``on_result(row, done, total)`` after each executed run is cached (``done``
        includes cached runs). An exception raised here stops the grid resumably: the results of
        runs that finished meanwhile are cached, the others cancelled, and the exception re-raised.
    run_fn
        The function executed per run (``execute_run``; tests pass a counting wrapper).
    """
    t0 = time.perf_counter()
    runs = list(runs)
    keys = plan_runs(runs, instance, gt)
    if len(set(keys)) != len(keys):
        raise SpecError("the grid contains the same run twice")
    cache = ResultCache(cache_dir) if cache_dir is not None else None
    rows: dict[str, dict[str, Any]] = {}
    if cache is not None:
        for k in keys:
            row = cache.get(k)
            if row is not None:
                rows[k] = row
    n_cached = len(rows)
    stamps = {name: backend_stamp(name) for name in {r.backend for r in runs}}
    stale = [k for r, k in zip(runs, keys, strict=True)
             if k in rows and rows[k].get("backend_stamp", stamps[r.backend]) != stamps[r.backend]]
    if stale:
        log.warning("%d cached run(s) were made by another version or settings of their backend", len(stale))
    todo = [(r, k) for r, k in zip(runs, keys, strict=True) if k not in rows]
    total = len(runs)
    if on_start:
        on_start(total, n_cached)
    failures: list[tuple[RunSpec, str]] = []
    executed = 0

    def finish(run: RunSpec, key: str, row: dict[str, Any]) -> None:
        nonlocal executed
        row["key"] = key
        if cache is not None:
            cache.put(key, row)
        rows[key] = row
        executed += 1

    n_workers = 1
    if serial or not todo:
        for run, key in todo:
            try:
                row = run_fn(instance, gt, run, key)
            except TaopdpError as exc:
                failures.append((run, str(exc)))
                log.warning("run %s failed: %s", key, exc)
                continue
            finish(run, key, row)
            if on_result:
                on_result(row, n_cached + executed, total)
    else:
        n_workers = _run_dask(todo, instance, gt, client, scheduler, workers, processes, run_fn, finish,
                              failures, lambda row: on_result(row, n_cached + executed, total)
                              if on_result else None)
    ordered = [rows[k] for k in keys if k in rows]
    edge_ids = tuple(e.id for e in instance.network.edges)
    return GridResult(runs, keys, ordered, edge_ids, executed, n_cached, time.perf_counter() - t0,
                      n_workers, failures, stale)


def _run_dask(todo, instance, gt, client, scheduler, workers, processes, run_fn, finish, failures,
              notify) -> int:
    from distributed import Client, LocalCluster, as_completed

    own_cluster = own_client = None
    try:
        if client is None:
            if scheduler:
                try:
                    own_client = client = Client(scheduler, timeout="10s")
                except (OSError, TimeoutError) as exc:
                    raise GridError(f"cannot reach the Dask scheduler at {scheduler!r} ({exc})") from None
            else:
                n = workers or os.cpu_count() or 1
                # CRITICAL: the shutdown races of a LocalCluster log harmless ERROR tracebacks (a worker's
                # heartbeat to the closed scheduler); a failing run still surfaces through its future.
                # Worker processes never see Ctrl-C: the client handles it. A Ctrl-C while the
                # cluster starts is raised once it is up, so that `finally` can close it.
                with _sigint_deferred():
                    own_cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                                               dashboard_address=None, silence_logs=logging.CRITICAL)
                    own_client = client = Client(own_cluster)
        n_workers = max(1, len(client.scheduler_info(n_workers=-1).get("workers", {})))
        # Instance and ground truth go to every worker once; each task carries only its RunSpec.
        # Fresh keys per call (hash=False, a token in the task keys): a grid stopped and restarted in the
        # same client must not pick up the cancelled tasks or released data of the previous call.
        inst_f, gt_f = client.scatter([instance, gt], broadcast=True, hash=False)
        token = uuid.uuid4().hex[:8]
        futures = {}
        for run, key in todo:
            fut = client.submit(run_fn, inst_f, gt_f, run, key, key=f"taopdp-run-{key}-{token}", pure=False)
            futures[fut] = (run, key)
        done: set = set()
        try:
            for fut in as_completed(list(futures)):
                done.add(fut)
                _collect(fut, futures[fut], finish, failures, notify)
        except BaseException:
            # Stopped (callback raised, Ctrl-C): keep what finished meanwhile, cancel the rest.
            for fut, (run, key) in futures.items():
                if fut not in done and fut.done() and fut.status == "finished":
                    _collect(fut, (run, key), finish, failures, None)
            client.cancel([f for f in futures if not f.done()])
            raise
        return n_workers
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


@contextmanager
def _sigint_deferred() -> Iterator[None]:
    """While the embedded cluster starts: workers that never see SIGINT, and a Ctrl-C held back.

    SIGINT is blocked in this thread (POSIX): the threads started meanwhile (Dask's event loop) and
    the worker processes they spawn inherit the blocked signal, now and on a restart. The resource
    tracker is started first, since its start unblocks SIGINT in the starting thread. Ctrl-C, which
    the terminal sends to the whole process group, then reaches only the client, which keeps the
    finished runs, cancels the others and closes the cluster (:func:`_run_dask`): no worker dies
    mid-solve with its own KeyboardInterrupt traceback (or CP-SAT's ``std::bad_function_call``).
    A Ctrl-C during the start is held back and raised as :class:`KeyboardInterrupt` once the
    cluster is up (so that it can be closed). Main thread only; elsewhere nothing changes.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    caught: list[int] = []
    old_handler = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if hasattr(signal, "pthread_sigmask") else None
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old_handler)
        if old_mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)
    if caught:
        raise KeyboardInterrupt


def _collect(fut, run_key_pair, finish, failures, notify) -> None:
    run, key = run_key_pair
    try:
        row = fut.result()
    except TaopdpError as exc:
        failures.append((run, str(exc)))
        log.warning("run %s failed: %s", key, exc)
        return
    finish(run, key, row)
    if notify:
        notify(row)


def rows_arrays(result: GridResult) -> dict[str, np.ndarray]:
    """Per-edge ``(R, E)`` and per-flight ``(R, F)`` MAE of the rows, in row order."""
    edge = np.array([r["mae_edge"] for r in result.rows], dtype=float).reshape(len(result.rows), -1)
    nf = max((len(r["mae_flight"]) for r in result.rows), default=0)
    flight = np.full((len(result.rows), nf), np.nan)
    for i, r in enumerate(result.rows):
        flight[i, : len(r["mae_flight"])] = [np.nan if m is None else m for m in r["mae_flight"]]
    return {"mae_edge": edge, "mae_flight": flight}
