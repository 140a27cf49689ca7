"""Grids on Dask vs. serially, the per-run cache, resuming an interrupted grid."""

from __future__ import annotations

import json
import threading
import time
from collections import Counter

import pandas as pd
import pytest

from taopdp.experiments.grid import (
    COLUMNS,
    TIMING_COLUMNS,
    GridError,
    ResultCache,
    execute_run,
    plan_runs,
    run_grid,
)
from taopdp.experiments.spec import GridSpec, RunSpec, SpecError, scenario_starts

EXECUTIONS: Counter = Counter()
_LOCK = threading.Lock()
INFLIGHT = [0]


def counting_run(instance, gt, run, key=""):
    """``execute_run`` that counts its executions per run key (thread workers share this module)."""
    with _LOCK:
        INFLIGHT[0] += 1
    try:
        row = execute_run(instance, gt, run, key)
        with _LOCK:
            EXECUTIONS[key] += 1
        return row
    finally:
        with _LOCK:
            INFLIGHT[0] -= 1


class Stop(Exception):
    pass


def _stop_after(k):
    seen = []

    def cb(row, done, total):
        seen.append(row["key"])
        if len(seen) >= k:
            raise Stop(f"stopped after {k} runs")

    return cb


def _comparable(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=TIMING_COLUMNS).reset_index(drop=True)


def test_dask_table_equals_serial_table(small_spec, grid_instance, grid_gt, dask_client, tmp_path):
    runs = small_spec.runs()
    assert len(runs) == 8
    par = run_grid(runs, grid_instance, grid_gt, client=dask_client, cache_dir=tmp_path / "dask")
    ser = run_grid(runs, grid_instance, grid_gt, serial=True, cache_dir=tmp_path / "serial")
    assert par.executed == ser.executed == 8 and par.workers == 2
    a, b = par.table(), ser.table()
    assert list(a.columns) == COLUMNS and len(a) == 8
    pd.testing.assert_frame_equal(_comparable(a), _comparable(b))
    # grid order (scenario-major), not completion order
    assert list(a["scenario"]) == ["s00"] * 4 + ["s01"] * 4
    assert list(a["policy"][:4]) == ["ours", "ours", "otop-rv", "otop-rv"]
    # the per-edge / per-interval rows are identical too
    for ra, rb in zip(par.rows, ser.rows, strict=True):
        assert ra["mae_edge"] == rb["mae_edge"] and ra["mae_flight"] == rb["mae_flight"]
    # one cache line per run, under its key
    assert sorted(ResultCache(tmp_path / "dask").keys()) == sorted(par.keys)


def test_cached_rerun_executes_nothing(small_spec, grid_instance, grid_gt, tmp_path):
    runs = small_spec.runs()
    EXECUTIONS.clear()
    first = run_grid(runs, grid_instance, grid_gt, serial=True, cache_dir=tmp_path, run_fn=counting_run)
    again = run_grid(runs, grid_instance, grid_gt, serial=True, cache_dir=tmp_path, run_fn=counting_run)
    assert (again.executed, again.cached) == (0, 8)
    assert sum(EXECUTIONS.values()) == 8
    pd.testing.assert_frame_equal(first.table(), again.table())


def test_interrupted_serial_grid_resumes_each_run_once(small_spec, grid_instance, grid_gt, tmp_path):
    runs = small_spec.runs()
    EXECUTIONS.clear()
    with pytest.raises(Stop):
        run_grid(runs, grid_instance, grid_gt, serial=True, cache_dir=tmp_path, run_fn=counting_run,
                 on_result=_stop_after(3))
    assert len(ResultCache(tmp_path).keys()) == 3
    starts = []
    res = run_grid(runs, grid_instance, grid_gt, serial=True, cache_dir=tmp_path, run_fn=counting_run,
                   on_start=lambda total, cached: starts.append((total, cached)))
    assert starts == [(8, 3)]
    assert (res.executed, res.cached, len(res.rows)) == (5, 3, 8)
    assert Counter({k: 1 for k in res.keys}) == EXECUTIONS


def test_interrupted_dask_grid_resumes_without_repeating_finished_runs(small_spec, grid_instance, grid_gt,
                                                                       dask_client, tmp_path):
    runs = small_spec.runs()
    EXECUTIONS.clear()
    with pytest.raises(Stop):
        run_grid(runs, grid_instance, grid_gt, client=dask_client, cache_dir=tmp_path, run_fn=counting_run,
                 on_result=_stop_after(2))
    cached1 = set(ResultCache(tmp_path).keys())
    assert 2 <= len(cached1) < 8  # what finished before the stop is kept
    # Thread workers cannot be interrupted: let the cancelled runs still in flight end (their results
    # are discarded) before counting the restart's executions. Process workers are killed instead.
    deadline = time.monotonic() + 30
    while INFLIGHT[0] and time.monotonic() < deadline:
        time.sleep(0.02)
    first = Counter(EXECUTIONS)
    EXECUTIONS.clear()
    res = run_grid(runs, grid_instance, grid_gt, client=dask_client, cache_dir=tmp_path, run_fn=counting_run)
    assert res.cached == len(cached1) and res.executed == 8 - len(cached1)
    assert set(EXECUTIONS) == set(res.keys) - cached1  # no finished run is repeated
    assert all(n == 1 for n in EXECUTIONS.values())
    assert all(first[k] == 1 for k in cached1)
    assert len(res.rows) == 8 and len(set(res.table()["run_key"])) == 8


def test_preseeded_cache(small_spec, grid_instance, grid_gt, dask_client, tmp_path):
    runs = small_spec.runs()
    run_grid(runs[::2], grid_instance, grid_gt, serial=True, cache_dir=tmp_path)
    EXECUTIONS.clear()
    res = run_grid(runs, grid_instance, grid_gt, client=dask_client, cache_dir=tmp_path, run_fn=counting_run)
    assert (res.cached, res.executed) == (4, 4)
    assert set(EXECUTIONS) == set(res.keys[1::2])


def test_torn_last_cache_line_is_repeated(small_spec, grid_instance, grid_gt, tmp_path):
    """A client killed while appending a row leaves a torn last line: that run is repeated."""
    runs = small_spec.runs()[:2]
    res = run_grid(runs, grid_instance, grid_gt, serial=True, cache_dir=tmp_path)
    cache = ResultCache(tmp_path).file
    lines = cache.read_bytes().splitlines(keepends=True)
    assert len(lines) == 1 + 2  # the header, then one line per run, in completion order
    cache.write_bytes(b"".join(lines[:-1]) + lines[-1][:40])
    again = run_grid(runs, grid_instance, grid_gt, serial=True, cache_dir=tmp_path)
    assert (again.executed, again.cached) == (1, 1)
    rows = [json.loads(x) for x in cache.read_text().splitlines()[1:]]
    assert [r["key"] for r in rows] == res.keys  # the torn line was cut off, the repeat appended


def test_cache_grows_by_appending(small_spec, grid_instance, grid_gt, tmp_path):
    runs = small_spec.runs()
    run_grid(runs[:3], grid_instance, grid_gt, serial=True, cache_dir=tmp_path)
    before = ResultCache(tmp_path).file.read_bytes()
    run_grid(runs[:5], grid_instance, grid_gt, serial=True, cache_dir=tmp_path)
    after = ResultCache(tmp_path).file.read_bytes()
    assert after.startswith(before) and after.count(b"\n") == before.count(b"\n") + 2


def test_run_keys_follow_the_inputs(grid_instance, grid_gt):
    base = RunSpec("s00", 0.0, "ours", 0.0, 0, "enum", 2)
    variants = [base, RunSpec("s00", 0.0, "ours", 0.25, 0, "enum", 2),
                RunSpec("s00", 0.0, "ours", 0.0, 1, "enum", 2),
                RunSpec("s00", 600.0, "ours", 0.0, 0, "enum", 2),
                RunSpec("s00", 0.0, "linear", 0.0, 0, "enum", 2),
                RunSpec("s00", 0.0, "ours", 0.0, 0, "enum", 3),
                RunSpec("s00", 0.0, "ours", 0.0, 0, "enum", 2, (("curve", "linear"),))]
    keys = plan_runs(variants, grid_instance, grid_gt)
    assert len(set(keys)) == len(keys)
    assert plan_runs([base], grid_instance, grid_gt) == keys[:1]  # deterministic
    # the scenario name is a label, not an input
    assert plan_runs([RunSpec("other", 0.0, "ours", 0.0, 0, "enum", 2)], grid_instance, grid_gt) == keys[:1]


def test_grid_checks_the_dataset_horizon(grid_instance, grid_gt):
    # 40 intervals of 10 min = 400 min; 2 flights of 30 min from minute 360 end at 420
    with pytest.raises(GridError, match="dataset covers"):
        plan_runs([RunSpec("s", 360 * 60.0, "ours", 0.0, 0, "enum", 2)], grid_instance, grid_gt)


def test_duplicate_runs_and_unknown_policy(grid_instance, grid_gt):
    r = RunSpec("s", 0.0, "ours", 0.0, 0, "enum", 1)
    with pytest.raises(SpecError, match="same run twice"):
        run_grid([r, RunSpec("t", 0.0, "ours", 0.0, 0, "enum", 1)], grid_instance, grid_gt, serial=True)
    from taopdp.errors import TaopdpError

    with pytest.raises(TaopdpError, match="unknown policy"):
        plan_runs([RunSpec("s", 0.0, "nope", 0.0, 0, "enum", 1)], grid_instance, grid_gt)
    with pytest.raises(TaopdpError, match="unknown backend"):
        plan_runs([RunSpec("s", 0.0, "ours", 0.0, 0, "nope", 1)], grid_instance, grid_gt)


def test_failed_run_is_reported_not_cached(grid_instance, grid_gt, tmp_path):
    from taopdp.monitoring.errors import RunError

    def failing(instance, gt, run, key=""):
        if run.policy == "otop-rv":
            raise RunError("no plan")
        return execute_run(instance, gt, run, key)

    spec = GridSpec("f", "x", "y", scenario_starts(1, 0), flights=1, policies=("ours", "otop-rv"))
    res = run_grid(spec.runs(), grid_instance, grid_gt, serial=True, cache_dir=tmp_path, run_fn=failing)
    assert len(res.rows) == 1 and len(res.failures) == 1 and "no plan" in res.failures[0][1]
    assert len(ResultCache(tmp_path).keys()) == 1


def test_grid_on_a_scheduler_address(small_spec, grid_instance, grid_gt, dask_client, tmp_path):
    runs = small_spec.runs()[:3]
    res = run_grid(runs, grid_instance, grid_gt, scheduler=dask_client.scheduler.address, cache_dir=tmp_path)
    assert res.executed == 3 and res.workers == 2
    ser = run_grid(runs, grid_instance, grid_gt, serial=True)
    pd.testing.assert_frame_equal(_comparable(res.table()), _comparable(ser.table()))
