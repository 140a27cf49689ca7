"""``--signal-control actuated``: the same split-phase plans as SUMO actuated programs; the default
(fixed-time) build, its key and the run key of existing runs do not change."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from taopdp.instance import load_instance
from taopdp.simulation.dataset import load_ground_truth
from taopdp.simulation.network import build_key, build_network
from taopdp.simulation.runner import RunConfig, SimulationError
from taopdp.simulation.sumo_env import sumo_environ

ROOT = Path(__file__).resolve().parents[2]
SIOUX = ROOT / "instances" / "sioux.json"


def _plans(net_file: Path) -> dict[str, tuple[str, list[dict[str, str]]]]:
    return {t.get("id"): (t.get("type"), [dict(p.attrib) for p in t.iter("phase")])
            for t in ET.parse(net_file).getroot().iter("tlLogic")}


def test_actuated_plans_are_the_fixed_time_plans_with_min_and_max_green(tmp_path):
    inst = load_instance(SIOUX)
    static = build_network(inst, tmp_path / "static")
    actuated = build_network(inst, tmp_path / "actuated", signal_control="actuated")
    # the default build key is the one of builds from before the option
    assert static.key == build_key(inst, None, 50 / 3.6, 100.0) != actuated.key
    assert "actuated" not in static.manifest["signal_split"] and "actuated" in actuated.manifest["signal_split"]
    s, a = _plans(static.net_file), _plans(actuated.net_file)
    assert s.keys() == a.keys() and len(s) == 24
    greens = 0
    for tid, (kind, phases) in s.items():
        akind, aphases = a[tid]
        assert (kind, akind) == ("static", "actuated") and len(phases) == len(aphases)
        for p, q in zip(phases, aphases, strict=True):
            assert (q["duration"], q["state"]) == (p["duration"], p["state"])
            if "G" in p["state"] or "g" in p["state"]:
                greens += 1
                assert (q["minDur"], q["maxDur"]) == ("5", str(2 * int(p["duration"])))
            else:
                assert "minDur" not in q and "maxDur" not in q
    assert greens > 48


def test_default_run_key_is_that_of_the_shipped_runs():
    meta = load_ground_truth(ROOT / "instances" / "groundtruth" / "sioux-daily-24h.npz").metadata
    old = dict(meta["config"])
    assert "signal_control" not in old
    cfg = RunConfig(**old)
    for k in ("hours", "output", "workdir", "instance"):
        old.pop(k)
    assert cfg.run_key() == hashlib.sha256(json.dumps(old, sort_keys=True).encode()).hexdigest()[:16]
    assert RunConfig(**meta["config"], signal_control="actuated").run_key() != cfg.run_key()
    assert "--signal-control actuated" in RunConfig(instance="i", hours=1, signal_control="actuated").command()
    assert "--signal-control" not in cfg.command()
    assert asdict(cfg)["signal_control"] == "static"


def test_bad_signal_control_is_one_line_exit_2(tmp_path):
    with pytest.raises(SimulationError, match="--signal-control must be one of static, actuated"):
        RunConfig(instance="i", hours=1, signal_control="smart")
    out = tmp_path / "gt.npz"
    p = subprocess.run([sys.executable, "-m", "taopdp.simulation.cli", "run", str(SIOUX), "--hours", "1",
                        "--output", str(out), "--signal-control", "smart", "--quiet"],
                       capture_output=True, text=True, env=sumo_environ(), timeout=120, cwd=ROOT)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == ["error: --signal-control must be one of static, actuated, got 'smart'"]
    assert not out.exists() and not (tmp_path / "gt.work").exists()


def test_shipped_congested_dataset_is_what_the_docs_say():
    from taopdp.analysis.hysteresis import speed_drop
    from taopdp.analysis.mfd import series_from_arrays

    gt_dir = ROOT / "instances" / "groundtruth"
    name = "sioux-daily-congested-24h.npz"
    gt = load_ground_truth(gt_dir / name, load_instance(SIOUX))
    m = gt.metadata
    assert m["complete"] and gt.n_intervals == 144 and gt.start == 7200.0
    assert RunConfig(**m["config"]).command() == m["command"]
    assert "--signal-control actuated" in m["command"]
    assert "--profile-file taopdp/data/demand_profile_daily_congested.csv" in m["command"]
    assert json.loads((gt_dir / "PROVENANCE.json").read_text())[name]["command"] == m["command"]
    assert m["stats"]["teleports"] == 60 and m["stats"]["vehicles_inserted"] == 180774
    s = series_from_arrays("truth", {"flow": gt.flow, "density": gt.density, "speed": gt.speed},
                           600.0 * np.arange(gt.n_intervals))
    d = speed_drop(s)
    assert round(d["free_flow_speed"], 2) == 12.05
    assert round(d["morning_drop"], 2) == 0.27 and round(d["afternoon_drop"], 2) == 0.30
