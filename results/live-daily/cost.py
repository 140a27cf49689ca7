"""Cost of the 24-h daily simulation three ways, one after the other (never two SUMO processes at once):
plain ``sumo`` on the same network, options and vehicles (a route file, as benchmarks/bench_simulation.py),
and the recording run (``taopdp simulate run``) in the live run's segments (0.5 h). Both reuse the live
runs' DUA route mix (route_mix.json copied into the work directory). Wall and CPU (user + system of the
child process) per run; the live runs' own figures are in summary.json (from /usr/bin/time -v).

Usage: .venv/bin/python results/live-daily/cost.py WORKDIR ROUTE_MIX.json OUT.json
"""

import json
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

from taopdp.simulation.runner import RunConfig, prepare, sumo_options, write_additional, write_route_file
from taopdp.simulation.sumo_env import binary, sumo_environ

INSTANCE = "instances/sioux-gv-c1800.json"
SIM = ["--hours", "24", "--demand", "daily", "--seed", "1", "--scale", "0.02", "--warmup-hours", "2",
       "--dua-iterations", "6", "--dua-window-hours", "1"]


def timed(cmd: list[str]) -> dict:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    p = subprocess.run(["nice", "-n", "5", *cmd], capture_output=True, text=True, env=sumo_environ())
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        sys.exit(p.stderr[-3000:])
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": round(wall, 1), "cpu_s": round(cpu, 1), "load_average_1min": round(os.getloadavg()[0], 2)}


def main(work: Path, mix: Path, out: Path) -> None:
    rec, plain = work / "recording", work / "plain"
    for d in (rec, plain):
        d.mkdir(parents=True, exist_ok=True)
        shutil.copy(mix, d / "route_mix.json")
    cfg = RunConfig(instance=INSTANCE, hours=24.0, demand="daily", seed=1, scale=0.02, warmup_hours=2.0,
                    dua_iterations=6, dua_window_hours=1.0, checkpoint_hours=0.5, workdir=str(plain),
                    output=str(plain / "unused.npz"))
    prep = prepare(cfg, report=lambda m: None)
    n = write_route_file(prep, 0.0, cfg.end, plain / "vehicles.rou.xml")
    additional, _ = write_additional(plain, 0.0, cfg.end, cfg.warmup, "plain")
    opts = sumo_options(prep, begin=0.0, end=cfg.end, additional=additional, log_file=plain / "sumo.log")
    opts += ["--route-files", str(plain / "vehicles.rou.xml")]
    res = {"simulated_hours": cfg.end / 3600, "vehicles": n,
           "plain_sumo": timed([binary("sumo"), *opts]),
           "recording_run": timed([sys.executable, "-m", "taopdp.simulation.cli", "run", INSTANCE, *SIM,
                                   "--checkpoint-hours", "0.5", "--workdir", str(rec),
                                   "--output", str(rec / "rec.npz"), "--quiet"])}
    out.write_text(json.dumps(res, indent=1) + "\n")
    print(json.dumps(res))


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3]))
