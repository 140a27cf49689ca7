"""GroundTruth dataset I/O: round trip, atomic write, clear errors (no SUMO needed)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from taopdp.errors import TaopdpError
from taopdp.instance import load_instance
from taopdp.simulation.dataset import (
    DatasetError,
    GroundTruth,
    load_ground_truth,
    network_hash,
    save_ground_truth,
)

ROOT = Path(__file__).resolve().parents[2]
SIOUX = ROOT / "instances" / "sioux.json"


@pytest.fixture(scope="module")
def inst():
    return load_instance(SIOUX)


def _gt(inst, T=4, seed=0):
    rng = np.random.default_rng(seed)
    E = inst.network.n_edges
    flow = rng.integers(0, 50, size=(E, T)).astype(float)
    speed = rng.uniform(1, 14, size=(E, T))
    speed[0, 0] = np.nan
    return GroundTruth(tuple(e.id for e in inst.network.edges), 600.0, 7200.0, flow,
                       rng.uniform(0, 30, size=(E, T)), speed,
                       {"network_hash": network_hash(inst.network), "seed": seed},
                       {"entered": np.maximum(flow - 1, 0)})


def test_round_trip(tmp_path, inst):
    gt = _gt(inst)
    save_ground_truth(gt, tmp_path / "a.npz")
    back = load_ground_truth(tmp_path / "a.npz", inst)
    assert back.edge_ids == gt.edge_ids and back.n_intervals == 4 and back.interval == 600.0
    assert back.start == 7200.0
    np.testing.assert_array_equal(back.flow, gt.flow)
    np.testing.assert_array_equal(back.speed, gt.speed)
    np.testing.assert_array_equal(back.extra["entered"], gt.extra["entered"])
    assert back.metadata["seed"] == 0 and back.metadata["format"] == "taopdp-groundtruth"
    assert back.edge_row("1-2") == 0
    assert back.interval_of(0) == 0 and back.interval_of(599.9) == 0 and back.interval_of(600) == 1
    with pytest.raises(IndexError):
        back.interval_of(2400)
    with pytest.raises(KeyError):
        back.edge_row("nope")
    assert not list(tmp_path.glob(".*.tmp")), "temporary file left behind"


def test_rows_follow_instance_order(tmp_path, inst):
    gt = _gt(inst)
    perm = np.arange(gt.n_edges)[::-1]
    shuffled = GroundTruth(tuple(gt.edge_ids[i] for i in perm), 600.0, 7200.0, gt.flow[perm],
                           gt.density[perm], gt.speed[perm], gt.metadata)
    save_ground_truth(shuffled, tmp_path / "s.npz")
    back = load_ground_truth(tmp_path / "s.npz", inst)
    assert back.edge_ids == gt.edge_ids
    np.testing.assert_array_equal(back.flow, gt.flow)


def test_missing_file(tmp_path):
    with pytest.raises(DatasetError, match="not found"):
        load_ground_truth(tmp_path / "nope.npz")


def test_corrupt_file(tmp_path):
    p = tmp_path / "bad.npz"
    p.write_bytes(b"PK\x03\x04 definitely not a zip")
    with pytest.raises(TaopdpError, match="corrupt"):
        load_ground_truth(p)
    p.write_text("hello")
    with pytest.raises(TaopdpError):
        load_ground_truth(p)


def test_not_a_dataset(tmp_path):
    p = tmp_path / "other.npz"
    np.savez(p, x=np.zeros(3))
    with pytest.raises(DatasetError, match="not a taopdp ground-truth file"):
        load_ground_truth(p)


def test_edges_mismatch(tmp_path, inst):
    gt = _gt(inst)
    keep = list(range(1, gt.n_edges))
    short = GroundTruth(gt.edge_ids[1:], 600.0, 0.0, gt.flow[keep], gt.density[keep], gt.speed[keep],
                        {"network_hash": gt.metadata["network_hash"]})
    save_ground_truth(short, tmp_path / "m.npz")
    with pytest.raises(DatasetError, match="do not match the instance"):
        load_ground_truth(tmp_path / "m.npz", inst)


def test_network_hash_mismatch(tmp_path, inst):
    gt = replace(_gt(inst), metadata={"network_hash": "sha256:0"})
    save_ground_truth(gt, tmp_path / "h.npz")
    with pytest.raises(DatasetError, match="different network"):
        load_ground_truth(tmp_path / "h.npz", inst)
    load_ground_truth(tmp_path / "h.npz")  # without an instance there is nothing to compare


def test_network_hash_changes_with_length(inst):
    net = inst.network
    e0 = replace(net.edges[0], length=net.edges[0].length + 1)
    other = replace(net, edges=(e0,) + net.edges[1:])
    assert network_hash(net) != network_hash(other)
    assert network_hash(net) == network_hash(load_instance(SIOUX).network)


def test_bad_shapes(inst):
    gt = _gt(inst)
    with pytest.raises(DatasetError, match="shape"):
        GroundTruth(gt.edge_ids, 600.0, 0.0, gt.flow, gt.density[:, :2], gt.speed, {})


def test_unsupported_version(tmp_path, inst):
    gt = _gt(inst)
    save_ground_truth(replace(gt, metadata={"version": 99}), tmp_path / "v.npz")
    with pytest.raises(DatasetError, match="version"):
        load_ground_truth(tmp_path / "v.npz")


def test_metadata_is_json(tmp_path, inst):
    save_ground_truth(_gt(inst), tmp_path / "j.npz")
    with np.load(tmp_path / "j.npz", allow_pickle=False) as z:
        assert json.loads(str(z["metadata"]))["network_hash"].startswith("sha256:")
