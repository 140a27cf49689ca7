"""The recording run's trips come from a route file per segment (issue 12): the same simulation
as the per-vehicle ``libsumo.vehicle.add`` insertion the shipped datasets were made with, and as
the plain ``sumo`` binary (and bare libsumo) on the same vehicles. Runs
``benchmarks/bench_recording.py``'s variants once on 70 simulated minutes (free-flow routes, 2 %)
and compares their edgeData cell for cell; a change in SUMO's random-number use for either
insertion path shows up here."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _bench():
    spec = importlib.util.spec_from_file_location("bench_recording", ROOT / "benchmarks" / "bench_recording.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_route_file_equals_vehicle_add_and_plain_sumo(tmp_path):
    result = _bench().compare(hours=7 / 6, repeats=1, mix=None, tmp=tmp_path)
    assert result["vehicles"] > 5000
    assert result["edgedata_identical_to_plain"] == {"route-file": True, "vehicle-add": True, "libsumo": True}
