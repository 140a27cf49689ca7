"""Shared benchmark inputs."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from taopdp.instance import load_instance
from taopdp.monitoring.estimation import dataset_from_spec

SIOUX_GV = Path(__file__).resolve().parent.parent / "instances" / "sioux-gv.json"


@pytest.fixture(scope="module")
def sioux_gv_truth():
    """``instances/sioux-gv.json`` and a ground truth: ``TAOPDP_BENCH_DATASET`` (a dataset file or
    ``synthetic[:SEED[:N]]``), by default seeded synthetic flows of 150 intervals."""
    inst = load_instance(SIOUX_GV)
    return inst, dataset_from_spec(os.environ.get("TAOPDP_BENCH_DATASET", "synthetic:7:150"), inst)
