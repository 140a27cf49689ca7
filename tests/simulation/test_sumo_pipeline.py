"""SUMO pipeline end to end on short runs (libsumo in subprocesses: one simulation per process).

Runs: 30 recorded minutes after a 10-minute warm-up at 1 % of the OD matrix, free-flow routes
(``--dua-iterations 0``); a few seconds each.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from taopdp.instance import load_instance
from taopdp.simulation.dataset import load_ground_truth, network_hash
from taopdp.simulation.runner import RunConfig, SimulationError
from taopdp.simulation.sumo_env import SumoNotFoundError, sumo_environ

ROOT = Path(__file__).resolve().parents[2]
SIOUX = ROOT / "instances" / "sioux.json"
GT_DIR = ROOT / "instances" / "groundtruth"
SHORT = ["--hours", "0.5", "--warmup-hours", "0.166667", "--scale", "0.01", "--dua-iterations", "0",
         "--quiet"]


def cli(*args, env=None, timeout=120):
    return subprocess.run([sys.executable, "-m", "taopdp.simulation.cli", *map(str, args)],
                          capture_output=True, text=True, env=env or sumo_environ(), timeout=timeout,
                          cwd=ROOT)


@pytest.fixture(scope="module")
def inst():
    return load_instance(SIOUX)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The same short run three times: seed 7 (checkpoint every 20 min, so it resumes from a saved
    state twice), seed 7 again in one segment, and seed 8."""
    d = tmp_path_factory.mktemp("sim")
    out = {}
    for name, seed, extra in (("a", 7, ["--checkpoint-hours", "0.333333"]), ("b", 7, []), ("c", 8, [])):
        p = cli("run", SIOUX, *SHORT, "--seed", seed, "--output", d / f"{name}.npz", *extra)
        assert p.returncode == 0, p.stderr
        out[name] = d / f"{name}.npz"
    out["dir"] = d
    return out


def test_shape_units_mapping(runs, inst):
    gt = load_ground_truth(runs["a"], inst)
    assert gt.flow.shape == (76, 3) and gt.density.shape == gt.speed.shape == (76, 3)
    assert gt.edge_ids == tuple(e.id for e in inst.network.edges)
    assert gt.interval == 600.0 and gt.start == 600.0 and gt.n_intervals == 3
    assert gt.metadata["units"] == {"flow": "vehicles per interval", "density": "vehicles/km", "speed": "m/s"}
    # speeds in m/s: below the 50 km/h limit (speedFactor <= 1), positive
    s = gt.speed[~np.isnan(gt.speed)]
    assert s.size and (s > 0).all() and (s <= 50 / 3.6 + 1e-6).all()
    # NaN speed exactly where no vehicle was on the edge
    assert np.array_equal(np.isnan(gt.speed), gt.extra["sampled_seconds"] == 0)
    # density veh/km = sampled vehicle-seconds / (interval * length km)
    km = np.array([e.length for e in inst.network.edges])[:, None] / 1000
    np.testing.assert_allclose(gt.density, gt.extra["sampled_seconds"] / 600 / km, rtol=0.02, atol=0.01)


def test_no_negative_or_nan_flows(runs):
    for name in ("a", "b", "c"):
        gt = load_ground_truth(runs[name])
        assert np.isfinite(gt.flow).all() and (gt.flow >= 0).all()
        assert np.array_equal(gt.flow, gt.extra["entered"] + gt.extra["departed"])
        assert (gt.flow > 0).mean() > 0.9   # a loaded network: nearly every edge carries traffic


def test_flow_sum_plausible(runs, inst):
    gt = load_ground_truth(runs["b"], inst)
    st = gt.metadata["stats"]
    # every vehicle inserted while recording departs on exactly one edge
    assert gt.extra["departed"].sum() == st["vehicles_inserted_recorded"] > 1000
    # each traversal counts once per edge: between 1 and the longest route's edges per vehicle
    vehicles = st["vehicles_inserted_recorded"] + st["running_min_max"][1]
    assert st["vehicles_inserted_recorded"] <= gt.flow.sum() <= 12 * vehicles
    assert gt.metadata["stats"]["teleports"] == 0 and not gt.metadata["jammed"]


def test_same_seed_identical_and_resume_exact(runs):
    a, b, c = (load_ground_truth(runs[k]) for k in "abc")
    # a ran in two segments resumed from saved SUMO states, b in one: identical arrays
    for x in ("flow", "density"):
        np.testing.assert_array_equal(getattr(a, x), getattr(b, x))
    np.testing.assert_array_equal(a.speed, b.speed)
    assert len(a.metadata["segments"]) == 2 and len(b.metadata["segments"]) == 1
    # the work directory's checkpoint: a header, then one appended line per segment
    lines = runs["a"].with_name("a.work").joinpath("run.jsonl").read_text().splitlines()
    assert len(lines) == 1 + 2 and json.loads(lines[1])["segment"] == a.metadata["segments"][0]
    assert not np.array_equal(a.flow, c.flow)


def test_rerun_same_seed_identical(runs, tmp_path):
    p = cli("run", SIOUX, *SHORT, "--seed", 7, "--output", tmp_path / "again.npz")
    assert p.returncode == 0, p.stderr
    a, again = load_ground_truth(runs["b"]), load_ground_truth(tmp_path / "again.npz")
    np.testing.assert_array_equal(a.flow, again.flow)
    np.testing.assert_array_equal(a.speed, again.speed)


def test_metadata(runs, inst):
    m = load_ground_truth(runs["a"]).metadata
    assert m["network_hash"] == network_hash(inst.network)
    assert m["sumo_version"] == "1.28.0" and m["seed"] == 7 and m["scale"] == 0.01 and m["demand"] == "static"
    assert m["complete"] and m["recorded_hours"] == 0.5
    assert "--seed 7" in m["command"] and m["flow_definition"].startswith("entered + departed")


def test_resume_extends_run(runs, tmp_path):
    """A finished run continues to a longer horizon with --resume (only the new part is simulated)."""
    out = tmp_path / "ext.npz"
    assert cli("run", SIOUX, *SHORT, "--seed", 7, "--output", out).returncode == 0
    longer = [x if x != "0.5" else "0.666667" for x in SHORT]
    p = cli("run", SIOUX, *longer, "--seed", 7, "--output", out, "--resume")
    assert p.returncode == 0, p.stderr
    gt = load_ground_truth(out)
    assert gt.n_intervals == 4 and len(gt.metadata["segments"]) == 2
    np.testing.assert_array_equal(gt.flow[:, :3], load_ground_truth(runs["b"]).flow)
    # different settings cannot resume
    p = cli("run", SIOUX, *longer, "--seed", 8, "--output", out, "--resume")
    assert p.returncode == 2 and "cannot resume" in p.stderr and "Traceback" not in p.stderr


def test_network_build(runs, inst):
    net_dir = runs["a"].with_name("a.work") / "net"
    root = ET.parse(net_dir / "net.net.xml").getroot()
    edges = {e.get("id"): e for e in root.iter("edge") if e.get("function") != "internal"}
    assert set(edges) == {e.id for e in inst.network.edges}
    assert json.loads((net_dir / "edge_map.json").read_text()) == {e.id: e.id for e in inst.network.edges}
    for e in inst.network.edges:
        lanes = edges[e.id].findall("lane")
        assert len(lanes) == e.lanes
        assert float(lanes[0].get("length")) == pytest.approx(e.length, abs=0.01)
        assert float(lanes[0].get("speed")) == pytest.approx(50 / 3.6, abs=0.01)
    tls = {t.get("id"): t for t in root.iter("tlLogic")}
    assert set(tls) == {str(n.id) for n in inst.network.nodes}
    link_from = {}
    for c in root.iter("connection"):
        if c.get("tl"):
            link_from[c.get("tl"), int(c.get("linkIndex"))] = c.get("from")
    for tid, t in tls.items():
        phases = t.findall("phase")
        assert sum(float(p.get("duration")) for p in phases) == 100
        greens = [p for p in phases if "G" in p.get("state")]
        # split phasing: one green phase per approach, each serving only that approach
        approaches = [{link_from[tid, k] for k, ch in enumerate(p.get("state")) if ch == "G"} for p in greens]
        assert all(len(a) == 1 for a in approaches)
        assert len(approaches) == len(inst.network.in_edges[int(tid)])


def test_missing_sumo_is_clear(tmp_path):
    env = sumo_environ()
    env["TAOPDP_SUMO_HOME"] = str(tmp_path / "nowhere")
    p = cli("run", SIOUX, *SHORT, "--output", tmp_path / "x.npz", env=env)
    assert p.returncode == 2 and "SUMO not found" in p.stderr and "Traceback" not in p.stderr
    p = cli("build-network", SIOUX, "--output", tmp_path / "n", env=env)
    assert p.returncode == 2 and "SUMO not found" in p.stderr


def test_missing_sumo_library(monkeypatch, tmp_path):
    from taopdp.simulation import sumo_env

    monkeypatch.setenv("TAOPDP_SUMO_HOME", str(tmp_path))
    sumo_env.sumo_home.cache_clear()
    try:
        with pytest.raises(SumoNotFoundError, match="SUMO not found"):
            sumo_env.binary("sumo")
    finally:
        monkeypatch.delenv("TAOPDP_SUMO_HOME")
        sumo_env.sumo_home.cache_clear()


def test_bad_instance_is_clear(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    for path in (bad, tmp_path / "missing.json"):
        p = cli("run", path, *SHORT, "--output", tmp_path / "x.npz")
        assert p.returncode == 2 and p.stderr.startswith("error: ") and "Traceback" not in p.stderr
        assert str(path) in p.stderr


def test_bad_options():
    with pytest.raises(SimulationError, match="multiple of 10 minutes"):
        RunConfig(instance=str(SIOUX), hours=0.25)
    with pytest.raises(SimulationError, match="static"):
        RunConfig(instance=str(SIOUX), hours=1, demand="weekly")
    p = cli("run", SIOUX, "--hours", "0.25", "--output", "/tmp/never.npz")
    assert p.returncode == 2 and "multiple of 10 minutes" in p.stderr


def _bottleneck(tmp_path: Path) -> tuple[Path, Path]:
    """A 3-vertex corridor (single lanes) with far more OD demand than it can carry."""
    data = json.loads(SIOUX.read_text())
    keep = {1, 2, 3}
    net = data["network"]
    net["nodes"] = [n for n in net["nodes"] if n["id"] in keep]
    net["edges"] = [dict(e, lanes=1) for e in net["edges"] if e["id"] in ("1-2", "2-1", "1-3", "3-1")]
    data["weights"] = {"default": 1.0}
    data["uavs"] = [dict(data["uavs"][0], start=1, end=3)]
    data.pop("gv_schedules", None)
    data.pop("prizes", None)
    inst = tmp_path / "corridor.json"
    inst.write_text(json.dumps(data))
    od = tmp_path / "corridor_trips.tntp"
    od.write_text("<NUMBER OF ZONES> 3\n<END OF METADATA>\nOrigin 2\n 3 : 20000.0;\nOrigin 3\n 2 : 20000.0;\n")
    return inst, od


def test_jammed_network_warns(tmp_path):
    inst, od = _bottleneck(tmp_path)
    out = tmp_path / "jam.npz"
    p = cli("run", inst, "--od-file", od, "--hours", "0.166667", "--warmup-hours", "0", "--scale", "1",
            "--dua-iterations", "0", "--quiet", "--output", out, "--fail-on-jam")
    assert p.returncode == 2 and "jams" in p.stderr and "Traceback" not in p.stderr, p.stderr
    gt = load_ground_truth(out, load_instance(inst))     # the dataset is still written, flagged
    assert gt.metadata["jammed"] and any("waiting for insertion" in w for w in gt.metadata["warnings"])
    assert gt.flow.shape == (4, 1)


# -- shipped datasets ----------------------------------------------------------------------------

SHIPPED = {"sioux-static-100h.npz": ("static", 100, 600), "sioux-daily-24h.npz": ("daily", 24, 144)}


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_dataset(name, inst):
    path = GT_DIR / name
    if not path.is_file():
        pytest.skip(f"{path} not generated yet (instances/groundtruth/generate.sh)")
    demand, hours, T = SHIPPED[name]
    gt = load_ground_truth(path, inst)
    m = gt.metadata
    assert gt.edge_ids == tuple(e.id for e in inst.network.edges)
    assert m["complete"], f"{name} is a partial run ({m['recorded_hours']} h); finish it with --resume"
    assert gt.n_intervals == T and gt.start == 7200.0
    assert np.isfinite(gt.flow).all() and (gt.flow >= 0).all()
    assert m["network_hash"] == network_hash(inst.network) and m["sumo_version"] == "1.28.0"
    # the recorded command reproduces the run: its options are the recorded settings
    argv = shlex.split(m["command"])
    assert argv[:3] == ["taopdp", "simulate", "run"] and Path(ROOT / argv[3]).resolve() == SIOUX.resolve()
    opts = dict(zip(argv[4::2], argv[5::2], strict=False))
    assert opts["--demand"] == demand == m["demand"]
    assert float(opts["--hours"]) == hours == m["hours"]
    assert int(opts["--seed"]) == m["seed"] and float(opts["--scale"]) == m["scale"]
    assert float(opts["--warmup-hours"]) == m["warmup_hours"] == 2
    assert Path(ROOT / opts["--output"]).resolve() == path.resolve()
    cfg = RunConfig(**{**m["config"]})
    assert cfg.command() == m["command"]
    prov = json.loads((GT_DIR / "PROVENANCE.json").read_text())
    assert prov[name]["command"] == m["command"]


@pytest.mark.slow
def test_dua_assignment_short(tmp_path, inst):
    """duaIterate route assignment (1 iteration on a 10-minute window) feeds a short run."""
    out = tmp_path / "dua.npz"
    p = cli("run", SIOUX, "--hours", "0.166667", "--warmup-hours", "0.166667", "--scale", "0.01",
            "--dua-iterations", "1", "--dua-window-hours", "0.166667", "--quiet", "--output", out,
            timeout=600)
    assert p.returncode == 0, p.stderr
    m = load_ground_truth(out, inst).metadata
    assert m["route_assignment"]["method"] == "duaIterate" and m["route_assignment"]["iterations"] == 1


def test_environment_for_sumo_processes():
    env = sumo_environ({})
    assert Path(env["SUMO_HOME"], "bin").is_dir()
    assert env["PROJ_DATA"] == env["PROJ_LIB"] and Path(env["PROJ_DATA"], "proj.db").is_file()
    assert os.environ.get("TAOPDP_SUMO_HOME") is None
