"""Ground-truth datasets are validated on load (issue 9, "bad data is refused, not propagated").

Before: one NaN in ``flow`` gave ``MAE=nan`` and invalid JSON with exit 0, negative flows a
plausible MAE, and a ``.npy`` renamed ``.npz`` a ``TypeError`` traceback.
"""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from taopdp.instance import load_instance
from taopdp.simulation.dataset import DatasetError, GroundTruth, load_ground_truth, network_hash, save_ground_truth

ROOT = Path(__file__).resolve().parent.parent
SIOUX_GV = ROOT / "instances" / "sioux-gv.json"


@pytest.fixture(scope="module")
def inst():
    return load_instance(SIOUX_GV)


def arrays(inst, T=6, seed=0) -> dict[str, np.ndarray]:
    """The arrays of a valid dataset file on ``inst``'s edges, as ``save_ground_truth`` writes them."""
    rng = np.random.default_rng(seed)
    E = inst.network.n_edges
    flow = rng.integers(0, 50, size=(E, T)).astype(float)
    speed = rng.uniform(1, 14, size=(E, T))
    speed[0, 0] = np.nan                                  # no vehicle: allowed
    meta = {"format": "taopdp-groundtruth", "version": 1, "network_hash": network_hash(inst.network)}
    return {"edge_ids": np.array([e.id for e in inst.network.edges]), "flow": flow,
            "density": rng.uniform(0, 30, size=(E, T)), "speed": speed, "interval": np.array(600.0),
            "start": np.array(0.0), "metadata": np.array(json.dumps(meta)), "extra_entered": flow.copy()}


def write_npz(path: Path, arrs: dict[str, np.ndarray]) -> Path:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrs)
    path.write_bytes(buf.getvalue())
    return path


def test_valid_file_loads(tmp_path, inst):
    gt = load_ground_truth(write_npz(tmp_path / "ok.npz", arrays(inst)), inst)
    assert gt.flow.shape == (inst.network.n_edges, 6) and np.isnan(gt.speed[0, 0])


@pytest.mark.parametrize("array, value, rule", [
    ("flow", np.nan, "finite and >= 0"), ("flow", -1.0, "finite and >= 0"), ("flow", np.inf, "finite"),
    ("density", np.nan, "finite and >= 0"), ("density", -0.5, ">= 0"), ("density", -np.inf, ">= 0"),
    ("speed", -3.0, "or NaN"), ("speed", np.inf, "or NaN"), ("extra_entered", -2.0, ">= 0"),
])
def test_bad_value_names_array_edge_and_interval(tmp_path, inst, array, value, rule):
    arrs = arrays(inst)
    arrs[array][5, 3] = value
    eid = inst.network.edges[5].id
    with pytest.raises(DatasetError) as err:
        load_ground_truth(write_npz(tmp_path / "bad.npz", arrs), inst)
    msg = str(err.value)
    name = array.removeprefix("extra_")
    assert str(tmp_path / "bad.npz") in msg and name in msg and rule in msg
    assert f"edge {eid!r}, interval 3" in msg and "1 bad value(s)" in msg
    assert "\n" not in msg


@pytest.mark.parametrize("array, shape", [("flow", (76, 5)), ("density", (75, 6)), ("speed", (76,)),
                                          ("extra_entered", (76, 7)), ("flow", (76, 6, 1))])
def test_wrong_shape(tmp_path, inst, array, shape):
    arrs = arrays(inst)
    arrs[array] = np.zeros(shape)
    with pytest.raises(DatasetError, match=rf"{array.removeprefix('extra_')}.* has shape"):
        load_ground_truth(write_npz(tmp_path / "bad.npz", arrs), inst)


@pytest.mark.parametrize("array, arr", [
    ("flow", np.full((76, 6), "1.0")), ("density", np.zeros((76, 6), dtype=bool)),
    ("edge_ids", np.arange(76)), ("interval", np.array("600")), ("interval", np.array([600.0, 600.0])),
    ("metadata", np.array([1, 2])), ("metadata", np.array("[1, 2]")), ("metadata", np.array("{nope")),
    ("start", np.array(np.nan)), ("interval", np.array(0.0)), ("interval", np.array(-600.0)),
])
def test_wrong_dtype_or_scalar(tmp_path, inst, array, arr):
    arrs = arrays(inst)
    arrs[array] = arr
    with pytest.raises(DatasetError, match=rf"bad.npz: .*{array if array != 'flow' else 'flow'}"):
        load_ground_truth(write_npz(tmp_path / "bad.npz", arrs), inst)


@pytest.mark.parametrize("missing", ["flow", "density", "speed", "edge_ids", "interval", "start", "metadata"])
def test_missing_array(tmp_path, inst, missing):
    arrs = arrays(inst)
    del arrs[missing]
    with pytest.raises(DatasetError, match=rf"missing arrays {missing}"):
        load_ground_truth(write_npz(tmp_path / "bad.npz", arrs), inst)


def test_npy_renamed_npz(tmp_path, inst):
    p = tmp_path / "flow.npz"
    with open(p, "wb") as fh:
        np.save(fh, arrays(inst)["flow"])
    with pytest.raises(DatasetError, match=r"flow.npz: not a .npz ground-truth file \(a single .npy array"):
        load_ground_truth(p)


@pytest.mark.parametrize("content", [b"", b"hello, world\n", b"PK\x03\x04garbage", b"\x93NUMPY\x01\x00junk"])
def test_not_npz_content(tmp_path, content):
    p = tmp_path / "x.npz"
    p.write_bytes(content)
    with pytest.raises(DatasetError, match=r"x.npz: (not a|not a NumPy|corrupt)"):
        load_ground_truth(p)


@pytest.mark.parametrize("keep", [0.2, 0.5, 0.9, 0.99])
def test_truncated_file(tmp_path, inst, keep):
    good = write_npz(tmp_path / "good.npz", arrays(inst)).read_bytes()
    p = tmp_path / "cut.npz"
    p.write_bytes(good[: int(keep * len(good))])
    with pytest.raises(DatasetError, match=r"cut.npz: (not a NumPy|corrupt)"):
        load_ground_truth(p)


def test_zero_intervals(tmp_path, inst):
    arrs = arrays(inst)
    for k in ("flow", "density", "speed", "extra_entered"):
        arrs[k] = arrs[k][:, :0]
    with pytest.raises(DatasetError, match="at least one edge and one interval"):
        load_ground_truth(write_npz(tmp_path / "bad.npz", arrs), inst)


def test_constructor_validates_too(inst):
    """Every GroundTruth is checked, not only loaded ones (synthetic data, SUMO runs)."""
    ids = tuple(e.id for e in inst.network.edges)
    ok = np.ones((len(ids), 2))
    bad = ok.copy()
    bad[2, 1] = np.nan
    GroundTruth(ids, 600.0, 0.0, ok, ok, ok)
    with pytest.raises(DatasetError, match=rf"flow\[edge '{ids[2]}', interval 1\] = .*nan"):
        GroundTruth(ids, 600.0, 0.0, bad, ok, ok)
    with pytest.raises(DatasetError, match="duplicate edge id"):
        GroundTruth((ids[0],) * 2, 600.0, 0.0, ok[:2], ok[:2], ok[:2])


def test_save_then_load_round_trip_keeps_validity(tmp_path, inst):
    a = arrays(inst)
    gt = GroundTruth(tuple(str(s) for s in a["edge_ids"]), 600.0, 0.0, a["flow"], a["density"], a["speed"],
                     {"network_hash": network_hash(inst.network)})
    save_ground_truth(gt, tmp_path / "rt.npz")
    assert load_ground_truth(tmp_path / "rt.npz", inst).n_intervals == 6


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    code = "import sys; from taopdp.cli import main; sys.argv = ['taopdp', *sys.argv[1:]]; main()"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


def test_run_with_a_nan_in_flow_exits_2_and_writes_nothing(tmp_path, inst):
    """The reported defect end to end: `taopdp run` used to print MAE=nan and exit 0."""
    arrs = arrays(inst, T=20)
    arrs["flow"][7, 2] = np.nan
    write_npz(tmp_path / "nan.npz", arrs)
    res = _cli("run", str(SIOUX_GV), "--dataset", "nan.npz", "--flights", "1", "-o", "out/run.json",
               "--no-plots", cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    line = res.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    assert line.startswith("error: nan.npz: flow[edge ") and "interval 2" in line
    assert not (tmp_path / "out" / "run.json").exists()
    res = _cli("calibrate", "nan.npz", "-o", "curve.json", cwd=tmp_path)
    assert res.returncode == 2 and res.stderr.startswith("error: nan.npz: flow[edge "), res.stderr
    assert not (tmp_path / "curve.json").exists()


@pytest.mark.parametrize("spec", ["synthetic:-1", "synthetic:0:0", "synthetic:0:-5", "synthetic:1:2:3", "synthetic:x"])
def test_bad_synthetic_specs(inst, spec):
    from taopdp.monitoring.estimation import dataset_from_spec

    with pytest.raises(DatasetError, match=r"expected synthetic\[:SEED\[:INTERVALS\]\]"):
        dataset_from_spec(spec, inst)


def test_a_file_whose_name_starts_with_synthetic_is_read_as_a_file(tmp_path, inst, monkeypatch):
    from taopdp.monitoring.estimation import dataset_from_spec

    monkeypatch.chdir(tmp_path)
    write_npz(tmp_path / "synthetic-run.npz", arrays(inst, T=3))
    assert dataset_from_spec("synthetic-run.npz", inst).n_intervals == 3
    assert dataset_from_spec("synthetic:4:5", inst).n_intervals == 5
