"""Recording run vs plain ``sumo`` (issue 12, "Simulation cost"): the recording run loading each
segment's trips from a route file, the earlier per-vehicle ``libsumo.vehicle.add`` insertion, and
the plain ``sumo`` binary, on the same configuration, interleaved, in one run.

Configuration: Sioux Falls, static demand at 2 % (the shipped scale), seed 1, ``--hours`` simulated
hours in one segment (1 h of it warm-up), the shipped DUA route mix (``--route-mix``, default the
shipped static run's work directory; free-flow shortest paths if absent). Variants, each in its own
process (libsumo: one simulation per process), ``--repeats`` rounds in rotating order:

* ``plain``: the ``sumo`` binary with the vehicles as a route file
  (:func:`~taopdp.simulation.runner.write_route_file`), the recording run's additional files
  (vType, edgeData) and options, saving the state at the end;
* ``route-file``: :func:`~taopdp.simulation.runner.run_simulation` (the recording run: route file
  per segment, 10-minute steps with run statistics, state saved, dataset written);
* ``vehicle-add``: the recording run's segment as it was before (routes through
  ``libsumo.route.add``, each hour's trips through ``libsumo.vehicle.add``), below;
* ``libsumo``: libsumo on exactly ``plain``'s options and files, one ``simulationStep(end)``: the
  cost of the library itself against the binary, without any of the recording run's code.

Per variant: wall time of the simulation (plain: the process; recording runs: libsumo start to
close: the segment's ``wall_time_s``, which includes writing its route file) and CPU time (plain:
the child's user + system time; recording runs: ``time.process_time`` over the same span, the
segment's ``cpu_time_s``; libsumo runs in-process). Medians over the repeats; ratios to
``plain``, of the medians and of the minima (the least disturbed run of each variant: on a shared
machine contention only ever adds CPU time). It also checks that the three variants record the
same edgeData (flow, density, speed) cell for cell (``tests/simulation/test_recording_insertion.py``
runs that check on a short run).

Run by hand (about 3 × 3 × the cost of ``--hours`` simulated hours; 6 h is ~40 s per run on a quiet
core)::

    nice -n 5 .venv/bin/python benchmarks/bench_recording.py --hours 6 --repeats 3 [--output r.json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from taopdp.simulation.demand import trips_for_hour
from taopdp.simulation.runner import (
    INTERVAL,
    Prepared,
    RunConfig,
    parse_edgedata,
    prepare,
    run_simulation,
    sumo_options,
    write_additional,
    write_route_file,
)
from taopdp.simulation.sumo_env import binary, import_libsumo, sumo_environ

ROOT = Path(__file__).resolve().parents[1]
SIOUX = ROOT / "instances" / "sioux.json"
SHIPPED_MIX = ROOT / "instances" / "groundtruth" / "sioux-static-100h.work" / "route_mix.json"
VARIANTS = ("plain", "route-file", "vehicle-add", "libsumo")


def _config(tmp: Path, hours: float, mix: Path | None) -> RunConfig:
    dua, window = 0, 2.0
    if mix is not None:
        key = json.loads(mix.read_text())["key"]
        dua, window = key["iterations"], key["window"] / 3600
    return RunConfig(instance=str(SIOUX), hours=hours - 1, warmup_hours=1, demand="static", seed=1,
                     scale=0.02, output=str(tmp / "route-file.npz"), workdir=str(tmp / "run"),
                     dua_iterations=dua, dua_window_hours=window, checkpoint_hours=hours)


def _vehicle_add_segment(prep: Prepared, out: Path) -> Path:
    """The recording run's segment ``[0, end)`` with the insertion used before issue 12 (kept here
    only for this comparison): routes via ``libsumo.route.add``, every hour's trips via
    ``libsumo.vehicle.add`` at the hour's start, 10-minute steps reading the same run statistics.
    Returns the edgeData file."""
    libsumo = import_libsumo()
    cfg = prep.config
    additional, edgedata = write_additional(out, 0.0, cfg.end, cfg.warmup, "vehicle-add")
    opts = sumo_options(prep, begin=0.0, end=cfg.end, additional=additional, log_file=out / "sumo.log")
    libsumo.start([binary("sumo")] + opts)
    try:
        for (o, d, k), rid in prep.route_ids.items():
            libsumo.route.add(rid, list(prep.mix.routes[o, d][k][0]))
        t, hour_added = 0.0, -1
        while t < cfg.end - 1e-6:
            h = int(t // 3600)
            if h != hour_added:
                for trip in trips_for_hour(prep.od, prep.spec, h, cfg.seed, prep.mix):
                    if trip.depart < cfg.end:
                        libsumo.vehicle.add(trip.id, prep.route_ids[trip.origin, trip.dest, trip.route],
                                            typeID="car", depart=f"{trip.depart:.2f}", departLane="best",
                                            departSpeed="max")
                hour_added = h
            t = min(cfg.end, (math.floor(t / INTERVAL + 1e-9) + 1) * INTERVAL)
            libsumo.simulationStep(t)
            for name in ("vehicles.running", "vehicles.waiting", "vehicles.inserted", "teleports.total"):
                libsumo.simulation.getParameter("", f"stats.{name}")
        libsumo.simulation.saveState(str(out / "state.xml.gz"))
    finally:
        libsumo.close()
    assert edgedata is not None
    return edgedata


def _plain_options(prep: Prepared, tmp: Path, variant: str) -> tuple[list[str], Path]:
    """``plain``'s options (route file, additional files, state saved at the end) and the edgeData
    file, with outputs in ``tmp/variant``."""
    cfg = prep.config
    routes = tmp / "vehicles.rou.xml"
    if not routes.is_file():
        write_route_file(prep, 0.0, cfg.end, routes)
    out = tmp / variant
    out.mkdir(exist_ok=True)
    additional, edgedata = write_additional(out, 0.0, cfg.end, cfg.warmup, variant)
    opts = sumo_options(prep, begin=0.0, end=cfg.end, additional=additional, log_file=out / "sumo.log")
    opts += ["--route-files", str(routes), "--save-state.times", f"{cfg.end:g}",
             "--save-state.files", str(out / "state.xml.gz")]
    assert edgedata is not None
    return opts, edgedata


def _bare_libsumo(prep: Prepared, tmp: Path) -> dict:
    opts, edgedata = _plain_options(prep, tmp, "libsumo")
    libsumo = import_libsumo()
    c0, t0 = time.process_time(), time.perf_counter()
    libsumo.start([binary("sumo")] + opts)
    try:
        libsumo.simulationStep(prep.config.end)
    finally:
        libsumo.close()
    return {"wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0, "edgedata": str(edgedata)}


def worker(variant: str, tmp: Path, hours: float, mix: Path | None) -> dict:
    """One recording run in this process; its wall and CPU time."""
    cfg = _config(tmp, hours, mix)
    if variant == "route-file":
        gt = run_simulation(cfg, report=lambda m: None)
        segs = gt.metadata["segments"]
        return {"wall_s": sum(s["wall_time_s"] for s in segs), "cpu_s": sum(s["cpu_time_s"] for s in segs),
                "edgedata": str(Path(cfg.workdir) / gt.metadata["segments"][0]["edgedata"])}
    prep = prepare(cfg, report=lambda m: None)
    if variant == "libsumo":
        return _bare_libsumo(prep, tmp)
    out = tmp / variant
    out.mkdir(exist_ok=True)
    c0, t0 = time.process_time(), time.perf_counter()
    edgedata = _vehicle_add_segment(prep, out)
    return {"wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0, "edgedata": str(edgedata)}


def _plain(prep: Prepared, tmp: Path) -> dict:
    opts, edgedata = _plain_options(prep, tmp, "plain")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run([binary("sumo"), *opts], capture_output=True, text=True, env=sumo_environ())
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise RuntimeError(f"sumo failed: {p.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu, "edgedata": str(edgedata)}


def _run_worker(variant: str, tmp: Path, hours: float, mix: Path | None) -> dict:
    cmd = [sys.executable, __file__, "--worker", variant, "--dir", str(tmp), "--hours", str(hours)]
    if mix is not None:
        cmd += ["--route-mix", str(mix)]
    p = subprocess.run(cmd, capture_output=True, text=True, env=sumo_environ())
    if p.returncode != 0:
        raise RuntimeError(f"{variant} failed: {p.stderr[-2000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def compare(hours: float, repeats: int, mix: Path | None, tmp: Path) -> dict:
    cfg = _config(tmp, hours, mix)
    Path(cfg.workdir).mkdir(parents=True, exist_ok=True)
    if mix is not None:
        shutil.copy(mix, Path(cfg.workdir) / "route_mix.json")
    prep = prepare(cfg, report=lambda m: None)   # network and route mix, cached for the workers
    runs: dict[str, list[dict]] = {v: [] for v in VARIANTS}
    for r in range(repeats):
        order = VARIANTS[r % len(VARIANTS):] + VARIANTS[:r % len(VARIANTS)]
        for v in order:
            runs[v].append(_plain(prep, tmp) if v == "plain" else _run_worker(v, tmp, hours, mix))
            print(f"round {r + 1}/{repeats} {v}: wall {runs[v][-1]['wall_s']:.1f} s, "
                  f"cpu {runs[v][-1]['cpu_s']:.1f} s", file=sys.stderr)
    rows = {prep.sumo_net.edge_map[e.id]: k for k, e in enumerate(prep.instance.network.edges)}
    arrays = {v: parse_edgedata(Path(runs[v][-1]["edgedata"]), rows, begin=cfg.warmup, end=cfg.end)
              for v in VARIANTS}
    same = {v: sorted(arrays[v]) == sorted(arrays["plain"])
            and all(np.array_equal(arrays[v][b], arrays["plain"][b], equal_nan=True) for b in arrays["plain"])
            for v in VARIANTS[1:]}
    med = {v: {k: statistics.median(x[k] for x in runs[v]) for k in ("wall_s", "cpu_s")} for v in VARIANTS}
    return {
        "simulated_hours": cfg.end / 3600, "recorded_hours": cfg.hours, "scale": cfg.scale,
        "routes": prep.assignment.get("method"), "vehicles": sum(1 for _ in _trips(prep)), "repeats": repeats,
        "wall_s": {v: [round(x["wall_s"], 2) for x in runs[v]] for v in VARIANTS},
        "cpu_s": {v: [round(x["cpu_s"], 2) for x in runs[v]] for v in VARIANTS},
        "median_wall_s": {v: round(med[v]["wall_s"], 2) for v in VARIANTS},
        "median_cpu_s": {v: round(med[v]["cpu_s"], 2) for v in VARIANTS},
        "ratio_wall_to_plain": {v: round(med[v]["wall_s"] / med["plain"]["wall_s"], 3) for v in VARIANTS[1:]},
        "ratio_cpu_to_plain": {v: round(med[v]["cpu_s"] / med["plain"]["cpu_s"], 3) for v in VARIANTS[1:]},
        "ratio_min_cpu_to_plain": {v: round(min(x["cpu_s"] for x in runs[v])
                                            / min(x["cpu_s"] for x in runs["plain"]), 3) for v in VARIANTS[1:]},
        "edgedata_identical_to_plain": same,
        "load_average_1min_at_end": round(os.getloadavg()[0], 2),
    }


def _trips(prep: Prepared):
    for h in range(int(math.ceil(prep.config.end / 3600))):
        yield from (t for t in trips_for_hour(prep.od, prep.spec, h, prep.config.seed, prep.mix)
                    if t.depart < prep.config.end)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--hours", type=float, default=6.0, help="simulated hours (1 of them warm-up)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--route-mix", type=Path, default=SHIPPED_MIX if SHIPPED_MIX.is_file() else None,
                    help="route_mix.json of a DUA run (default: the shipped static run's)")
    ap.add_argument("--output", type=Path, help="also write the result JSON here")
    ap.add_argument("--worker", choices=VARIANTS[1:], help=argparse.SUPPRESS)
    ap.add_argument("--dir", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        print(json.dumps(worker(a.worker, a.dir, a.hours, a.route_mix)))
        return
    with tempfile.TemporaryDirectory(prefix="bench_recording_") as tmp:
        result = compare(a.hours, a.repeats, a.route_mix, Path(tmp))
    text = json.dumps(result, indent=1)
    print(text)
    if a.output:
        a.output.write_text(text + "\n")


if __name__ == "__main__":
    main()
