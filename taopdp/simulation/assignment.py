"""Route assignment: SUMO's dynamic user equilibrium (``duaIterate.py``) on a representative window.

Running duaIterate over a 102-hour demand is far too slow (every iteration simulates the whole
horizon), so the equilibrium is computed once for a window of ``window`` seconds (default 2 h) of
demand at the static level (factor 1, the daily profile's peak); its final route distribution is
aggregated per OD pair into a :class:`~taopdp.simulation.demand.RouteMix`. Every trip of a long run
draws its route from that mix, and SUMO's rerouting device (``--device.rerouting.*``) then keeps
routes near equilibrium as conditions change (``docs/simulation.md``).
"""

from __future__ import annotations

import gzip
import json
import shutil
import time
import xml.etree.ElementTree as ET
from collections import defaultdict
from collections.abc import Mapping
from pathlib import Path

from taopdp.instance import atomic_write_text
from taopdp.simulation.demand import DemandSpec, RouteMix, shortest_path_mix, trips_for_hour
from taopdp.simulation.network import SumoNetwork
from taopdp.simulation.sumo_env import PYTHON, SimulationError, run_checked, tool

VTYPE_XML = ('<vType id="car" vClass="passenger" speedFactor="normc(1,0.05,0.8,1.0)" '
             'length="5" minGap="2.5"/>')
#: SUMO options shared by duaIterate's simulations and the recording run.
TELEPORT = 300
MIN_SHARE = 0.005


def _open(path: Path):
    return gzip.open(path, "rt") if path.suffix == ".gz" else path.open()


def write_taz_trips(path: Path, trips, vtype: str = VTYPE_XML) -> None:
    lines = ["<routes>", "    " + vtype]
    for t in trips:
        lines.append(f'    <trip id="{t.id}" type="car" depart="{t.depart:.2f}" fromTaz="{t.origin}" '
                     f'toTaz="{t.dest}" departLane="best" departSpeed="max"/>')
    lines.append("</routes>")
    path.write_text("\n".join(lines) + "\n")


def dua_route_mix(sumo_net: SumoNetwork, network, od: Mapping[tuple[int, int], float], *, scale: float,
                  seed: int, workdir: str | Path, iterations: int = 8, window: float = 7200.0,
                  keep_files: bool = False) -> tuple[RouteMix, dict]:
    """Route mix per OD pair from duaIterate on ``window`` seconds of static demand.

    Returns the mix and an info dict (iterations, window, trips, wall time). Cached in
    ``workdir/route_mix.json`` keyed by network, scale, seed, iterations and window.
    """
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    key = {"network": sumo_net.key, "scale": scale, "seed": seed, "iterations": iterations,
           "window": window, "method": "duaIterate"}
    cache = workdir / "route_mix.json"
    if cache.is_file():
        try:
            data = json.loads(cache.read_text())
            if data.get("key") == key:
                return RouteMix.from_json(data["mix"]), data["info"]
        except (json.JSONDecodeError, KeyError):
            pass
    spec = DemandSpec("static", scale, 0.0)
    hours = int(-(-window // 3600))
    trips = [t for h in range(hours) for t in trips_for_hour(od, spec, h, seed + 1_000_003)
             if t.depart < window]
    if not trips:
        raise SimulationError("route assignment window has no trips (scale too small?)")
    run_dir = workdir / "dua"
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir()
    trips_file = run_dir / "trips.xml"
    write_taz_trips(trips_file, trips)
    taz = str(sumo_net.taz_file.resolve())
    cmd = [PYTHON, tool("assign/duaIterate.py"), "-n", str(sumo_net.net_file.resolve()),
           "-t", trips_file.name,
           "-D", taz, "-+", taz, "-l", str(iterations), "-b", "0", "-e", str(int(window)),
           "--time-to-teleport", str(TELEPORT), "--disable-summary", "--disable-tripinfos",
           "--no-gzip", "--clean-alt", "-w",
           "sumo--seed", str(seed), "duarouter--seed", str(seed)]
    t0 = time.perf_counter()
    run_checked(cmd, cwd=run_dir, what="duaIterate", log=run_dir / "duaIterate.out")
    wall = time.perf_counter() - t0
    last = iterations - 1
    cands = sorted(run_dir.glob(f"{last:03d}/*_{last:03d}.rou.alt.xml*"))
    if not cands:
        raise SimulationError(f"duaIterate wrote no route alternatives for iteration {last} "
                              f"(see {run_dir / 'duaIterate.out'})")
    mix = _mix_from_alternatives(cands[0], od)
    # OD pairs too small to get a trip in the window: free-flow shortest path (tiny demand).
    missing = {p: v for p, v in od.items() if p not in mix.routes}
    if missing:
        fallback = shortest_path_mix(network, missing)
        mix = RouteMix({**mix.routes, **fallback.routes}, mix.method)
    info = {"method": "duaIterate", "iterations": iterations, "window_s": window, "trips": len(trips),
            "od_pairs_without_dua_trip": len(missing),
            "wall_time_s": round(wall, 1), "command": "duaIterate.py " + " ".join(cmd[2:])}
    atomic_write_text(cache, json.dumps({"key": key, "info": info, "mix": mix.to_json()}) + "\n")
    if not keep_files:
        shutil.rmtree(run_dir, ignore_errors=True)
    return mix, info


def _mix_from_alternatives(path: Path, od) -> RouteMix:
    """Sum route probabilities of all vehicles of an OD pair; drop routes below 0.5 %."""
    acc: dict[tuple[int, int], dict[tuple[str, ...], float]] = defaultdict(lambda: defaultdict(float))
    with _open(path) as fh:
        for _, el in ET.iterparse(fh, events=("end",)):
            if el.tag != "vehicle":
                continue
            o, d = el.get("fromTaz"), el.get("toTaz")
            if o is None or d is None:
                el.clear()
                continue
            dist = el.find("routeDistribution")
            routes = dist.findall("route") if dist is not None else el.findall("route")
            for r in routes:
                p = float(r.get("probability", 1.0))
                acc[int(o), int(d)][tuple(r.get("edges").split())] += p
            el.clear()
    routes = {}
    for pair, alts in acc.items():
        total = sum(alts.values())
        kept = [(r, p / total) for r, p in alts.items() if p / total >= MIN_SHARE]
        s = sum(p for _, p in kept)
        routes[pair] = tuple(sorted(((r, round(p / s, 6)) for r, p in kept), key=lambda x: -x[1]))
    return RouteMix(routes, "duaIterate")
