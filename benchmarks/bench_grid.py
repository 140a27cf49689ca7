"""Experiment-grid throughput (runs per minute) serially and on a Dask LocalCluster of 1 and 2 workers.

Run: ``pytest benchmarks/bench_grid.py -o python_files='bench_*.py'``. The grid: 2 scenarios × the
four policies × 1 coverage (0 %), 20 flights per run (the paper's run length), backend ``enum``,
on seeded synthetic flows (:mod:`taopdp.monitoring.synthetic`, 150 intervals), so no SUMO dataset
is needed; ``TAOPDP_BENCH_DATASET=path.npz`` uses a real one. Each round runs the whole grid into
a fresh (empty) cache; the cluster is started once per worker count, outside the timing, with
process workers of one thread each (the ``taopdp experiment`` default). ``extra_info`` holds the
runs per minute of each round. Protocol and figures: docs/experiments.md.
"""

from __future__ import annotations

import logging
import tempfile

import pytest

from taopdp.experiments.grid import run_grid
from taopdp.experiments.spec import GridSpec, scenario_starts


@pytest.fixture(scope="module")
def setting(sioux_gv_truth):
    inst, gt = sioux_gv_truth
    spec = GridSpec(name="bench", instance="instances/sioux-gv.json", dataset="-",
                    scenarios=scenario_starts(2, 200 * 60.0), flights=20,
                    policies=("ours", "linear", "noinfo", "otop-rv"), coverages=(0.0,))
    return inst, gt, spec.runs()


@pytest.fixture(scope="module", params=[1, 2], ids=lambda n: f"{n}worker")
def cluster_client(request):
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=request.param, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    client = Client(cluster)
    client.wait_for_workers(request.param)
    yield request.param, client
    client.close()
    cluster.close()


def _bench(benchmark, setting, **kw):
    inst, gt, runs = setting
    rates = []

    def once():
        with tempfile.TemporaryDirectory() as tmp:
            res = run_grid(runs, inst, gt, cache_dir=tmp, **kw)
        assert res.executed == len(runs)
        rates.append(res.runs_per_minute)
        return res

    benchmark.pedantic(once, rounds=2, iterations=1, warmup_rounds=1)
    timed = rates[1:]  # the warm-up round (workers import taopdp, enum caches fill) is not timed
    benchmark.extra_info.update({
        "runs": len(runs),
        "flights_per_run": runs[0].flights,
        "runs_per_minute": [round(r, 2) for r in timed],
        "runs_per_minute_mean": round(sum(timed) / len(timed), 2),
    })


def test_grid_serial(benchmark, setting):
    _bench(benchmark, setting, serial=True)


def test_grid_dask(benchmark, setting, cluster_client):
    n, client = cluster_client
    benchmark.extra_info["workers"] = n
    _bench(benchmark, setting, client=client)
