"""SUMO ground-truth pipeline: recording-run overhead vs the plain ``sumo`` binary, and the cost of
route assignment.

Protocol (docs/simulation.md, "Measured costs"): one run of each, on the shipped Sioux Falls setting
(2 % of the OD matrix, seed 1), sequentially (never two SUMO processes at once).

* ``test_recording_vs_plain_sumo``: ``SIM_HOURS`` simulated hours (default 2: 1 h warm-up + 1 h
  recorded). (a) ``taopdp simulate run`` — libsumo, the vehicles from a route file, edgeData
  output, state saved at the end — in a subprocess; its segment wall time. (b) the plain ``sumo`` binary on
  the same network, additional files, options and vehicles (written as a route file); process wall
  time. Alternated ``REPEAT`` (default 3) times; the minimum of each is used, which filters
  interference from other processes on the machine. Reports simulated hours per wall hour of both
  and the overhead ratio (target < 10 %).
  Routes: the DUA route mix of the shipped run when its work directory is present, else free-flow
  shortest paths.
* ``test_route_assignment``: wall time of ``duaIterate`` with ``DUA_ITERATIONS`` (default 2) on a
  ``DUA_WINDOW`` (default 0.5 h) window; the shipped setting (6 iterations, 1 h) is recorded in the
  shipped datasets' metadata (``route_assignment.wall_time_s``).

Run: ``.venv/bin/python -m pytest benchmarks/bench_simulation.py -o python_files='bench_*.py'
--benchmark-only -s``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from taopdp.simulation.dataset import load_ground_truth
from taopdp.simulation.runner import RunConfig, prepare, sumo_options, write_additional, write_route_file
from taopdp.simulation.sumo_env import binary, sumo_environ

ROOT = Path(__file__).resolve().parents[1]
SIOUX = ROOT / "instances" / "sioux.json"
SHIPPED_WORK = ROOT / "instances" / "groundtruth" / "sioux-static-100h.work"
SIM_HOURS = float(os.environ.get("SIM_HOURS", "2"))
REPEAT = int(os.environ.get("REPEAT", "3"))


SCALE = 0.02       # the shipped datasets' scale


def _config(work: Path, dua: int, window: float = 2.0) -> RunConfig:
    warm = SIM_HOURS / 2
    return RunConfig(instance=str(SIOUX), hours=SIM_HOURS - warm, warmup_hours=warm, demand="static", seed=1,
                     scale=SCALE, output=str(work / "bench.npz"), workdir=str(work / "run"),
                     dua_iterations=dua, dua_window_hours=window, checkpoint_hours=SIM_HOURS)


def _compare(tmp: Path) -> dict:
    dua, window = 0, 2.0
    cached = SHIPPED_WORK / "route_mix.json"
    if cached.is_file():
        key = json.loads(cached.read_text())["key"]
        if key["scale"] == SCALE and key["seed"] == 1:
            (tmp / "run").mkdir(parents=True, exist_ok=True)
            shutil.copy(cached, tmp / "run" / "route_mix.json")
            dua, window = key["iterations"], key["window"] / 3600   # reuse the shipped DUA mix
    cfg = _config(tmp, dua, window)
    args = ["run", cfg.instance, "--hours", str(cfg.hours), "--warmup-hours", str(cfg.warmup_hours),
            "--scale", str(SCALE), "--seed", "1", "--dua-iterations", str(dua), "--dua-window-hours",
            str(window), "--checkpoint-hours", str(SIM_HOURS), "--output", cfg.output, "--workdir",
            cfg.workdir, "--quiet"]
    lib_walls, plain_walls = [], []
    prep = None
    for _ in range(REPEAT):        # alternate the two; the minimum filters interference from other load
        p = subprocess.run([sys.executable, "-m", "taopdp.simulation.cli", *args], capture_output=True,
                           text=True, env=sumo_environ())
        assert p.returncode == 0, p.stderr
        lib_walls.append(sum(s["wall_time_s"] for s in load_ground_truth(cfg.output).metadata["segments"]))

        # the same simulation with the plain sumo binary
        if prep is None:
            prep = prepare(cfg, report=lambda m: None)
            plain = tmp / "plain"
            plain.mkdir()
            n = write_route_file(prep, 0.0, cfg.end, plain / "vehicles.rou.xml")
            additional, _ = write_additional(plain, 0.0, cfg.end, cfg.warmup, "plain")
            opts = sumo_options(prep, begin=0.0, end=cfg.end, additional=additional,
                                log_file=plain / "sumo.log")
            opts += ["--route-files", str(plain / "vehicles.rou.xml"), "--save-state.times", str(cfg.end),
                     "--save-state.files", str(plain / "state.xml.gz")]
        t0 = time.perf_counter()
        q = subprocess.run([binary("sumo"), *opts], capture_output=True, text=True, env=sumo_environ())
        plain_walls.append(time.perf_counter() - t0)
        assert q.returncode == 0, q.stderr[-2000:]
    sim_h = cfg.end / 3600
    lib, plain_w = min(lib_walls), min(plain_walls)
    return {"simulated_hours": sim_h, "vehicles": n, "routes": prep.assignment["method"], "repeats": REPEAT,
            "libsumo_wall_s": [round(x, 2) for x in lib_walls],
            "plain_sumo_wall_s": [round(x, 2) for x in plain_walls],
            "libsumo_sim_h_per_wall_h": round(sim_h * 3600 / lib, 1),
            "plain_sim_h_per_wall_h": round(sim_h * 3600 / plain_w, 1),
            "overhead_ratio": round(lib / plain_w, 3),
            "load_average_1min": round(os.getloadavg()[0], 2)}


def test_recording_vs_plain_sumo(benchmark, tmp_path):
    result = benchmark.pedantic(_compare, args=(tmp_path,), rounds=1, iterations=1)
    benchmark.extra_info.update(result)
    print("\nrecording run vs plain sumo:", json.dumps(result))


def _dua(tmp: Path) -> dict:
    from taopdp.simulation.assignment import dua_route_mix

    its = int(os.environ.get("DUA_ITERATIONS", "2"))
    window = float(os.environ.get("DUA_WINDOW", "0.5")) * 3600
    cfg = _config(tmp, 0)
    prep = prepare(cfg, report=lambda m: None)
    t0 = time.perf_counter()
    mix, info = dua_route_mix(prep.sumo_net, prep.instance.network, prep.od, scale=SCALE, seed=1,
                              workdir=tmp / "dua", iterations=its, window=window)
    return {"iterations": its, "window_h": window / 3600, "trips": info["trips"],
            "wall_s": round(time.perf_counter() - t0, 1),
            "routes_per_od": round(sum(len(a) for a in mix.routes.values()) / len(mix.routes), 2)}


def test_route_assignment(benchmark, tmp_path):
    result = benchmark.pedantic(_dua, args=(tmp_path,), rounds=1, iterations=1)
    benchmark.extra_info.update(result)
    shipped = ROOT / "instances" / "groundtruth" / "PROVENANCE.json"
    if shipped.is_file():
        result["shipped_dua"] = json.loads(shipped.read_text()).get("sioux-static-100h.npz", {}).get(
            "route_assignment")
    print("\nroute assignment:", json.dumps(result))


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-o", "python_files=bench_*.py", "--benchmark-only", "-s"]))
