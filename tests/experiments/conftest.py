"""Fixtures of the grid tests: Sioux Falls with GV schedules, synthetic flows, a small Dask cluster."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

from taopdp.experiments.spec import GridSpec, scenario_starts
from taopdp.instance import load_instance
from taopdp.monitoring.synthetic import synthetic_ground_truth

ROOT = Path(__file__).resolve().parents[2]
SIOUX_GV = ROOT / "instances" / "sioux-gv.json"


@pytest.fixture(scope="session")
def grid_instance():
    return load_instance(SIOUX_GV)


@pytest.fixture(scope="session")
def grid_gt(grid_instance):
    return synthetic_ground_truth(grid_instance, n_intervals=40, seed=11)


@pytest.fixture(scope="session")
def small_spec():
    """2 scenarios × 2 policies × 2 coverages, 2 flights each, on ``synthetic:11:40``."""
    return GridSpec(name="small", instance=str(SIOUX_GV), dataset="synthetic:11:40",
                    scenarios=scenario_starts(2, 3600.0), flights=2, policies=("ours", "otop-rv"),
                    coverages=(0.0, 0.5))


@pytest.fixture(scope="session")
def dask_client():
    """A 2-worker LocalCluster with thread workers (starts in about a second)."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None,
                           silence_logs=logging.ERROR)
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()
