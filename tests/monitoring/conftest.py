"""Shared fixtures: the Sioux Falls GV instance and seeded synthetic ground truth on its edges."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from taopdp.instance import load_instance
from taopdp.monitoring.synthetic import synthetic_ground_truth
from taopdp.simulation.dataset import GroundTruth

ROOT = Path(__file__).resolve().parents[2]
SIOUX_GV = ROOT / "instances" / "sioux-gv.json"
SCENARIOS = ROOT / "instances" / "scenarios"


def _make_gt(edge_ids, flow, interval=600.0, start=0.0) -> GroundTruth:
    flow = np.asarray(flow, dtype=float)
    return GroundTruth(
        edge_ids=tuple(edge_ids),
        interval=interval,
        start=start,
        flow=flow,
        density=np.zeros_like(flow),
        speed=np.full_like(flow, 10.0),
        metadata={},
    )


@pytest.fixture(scope="session")
def make_gt():
    """``make_gt(edge_ids, flow, interval=600, start=0)``: a GroundTruth from a flow table."""
    return _make_gt


@pytest.fixture(scope="session")
def sioux_gv():
    return load_instance(SIOUX_GV)


@pytest.fixture(scope="session")
def sioux_gt(sioux_gv):
    return synthetic_ground_truth(sioux_gv, n_intervals=150, seed=7)
