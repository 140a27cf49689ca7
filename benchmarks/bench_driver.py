"""20-flight Sioux Falls run (Algorithm 2) per policy with the exact ``enum`` backend.

Run: ``pytest benchmarks/bench_driver.py -o python_files='bench_*.py'``. Ground truth: seeded
synthetic flows on the instance's edges (:mod:`taopdp.monitoring.synthetic`, 150 intervals), so
the benchmark needs no SUMO dataset; set ``TAOPDP_BENCH_DATASET=path.npz`` to use a real one.
``extra_info`` splits each round's wall time into solver time (sum of the backend's
``Result.wall_time``) and driver overhead (the rest: weights, instance building, execution,
estimation, MAE). ``test_driver_20_flights_checkpointed`` adds the checkpoint (one appended,
fsynced JSON line per flight). Protocol and figures: docs/multi-flight.md.
"""

from __future__ import annotations

import pytest

from taopdp.monitoring.driver import run_policy

POLICIES = ["ours", "linear", "noinfo", "otop-rv"]


@pytest.fixture(scope="module")
def setting(sioux_gv_truth):
    return sioux_gv_truth


@pytest.mark.parametrize("policy", POLICIES)
def test_driver_20_flights(benchmark, setting, policy):
    inst, gt = setting
    runs = []

    def once():
        r = run_policy(inst, gt, policy, flights=20, start=0.0, coverage=0.0, seed=0, backend="enum")
        runs.append(r)
        return r

    res = benchmark.pedantic(once, rounds=3, iterations=1, warmup_rounds=1)
    timed = runs[1:]  # the warm-up round is not timed by pytest-benchmark
    benchmark.extra_info.update(
        mae=res.mae,
        flights=len(res.flights),
        solver_time_mean=sum(r.solver_time for r in timed) / len(timed),
        driver_time_mean=sum(r.driver_time for r in timed) / len(timed),
        wall_time_mean=sum(r.wall_time for r in timed) / len(timed),
    )
    assert len(res.flights) == 20


def test_driver_20_flights_checkpointed(benchmark, setting, tmp_path):
    """``ours`` with a checkpoint file (removed before each round: every flight is solved)."""
    inst, gt = setting
    ck = tmp_path / "run.checkpoint.jsonl"

    def once():
        ck.unlink(missing_ok=True)
        return run_policy(inst, gt, "ours", flights=20, backend="enum", checkpoint=ck)

    res = benchmark.pedantic(once, rounds=3, iterations=1, warmup_rounds=1)
    benchmark.extra_info.update(mae=res.mae, checkpoint_bytes=ck.stat().st_size)
    assert len(res.flights) == 20 and res.replayed == 0
