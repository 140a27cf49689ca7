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
import os
import re
import shutil
import signal
import subprocess
import time
import xml.etree.ElementTree as ET
from collections import defaultdict, deque
from collections.abc import Callable, Mapping
from pathlib import Path

from taopdp.instance import atomic_write_text
from taopdp.simulation.demand import DemandSpec, RouteMix, shortest_path_mix, trips_for_hour
from taopdp.simulation.network import SumoNetwork
from taopdp.simulation.sumo_env import PYTHON, SimulationError, SumoNotFoundError, sumo_environ, tool

VTYPE_XML = ('<vType id="car" vClass="passenger" speedFactor="normc(1,0.05,0.8,1.0)" '
             'length="5" minGap="2.5"/>')
#: SUMO options shared by duaIterate's simulations and the recording run.
TELEPORT = 300
MIN_SHARE = 0.005

#: ``progress(iteration, iterations, phase)`` of a route assignment: iteration 0-based, phase
#: ``"routing"`` (duarouter) or ``"simulating"`` (the iteration's SUMO run).
DuaProgress = Callable[[int, int, str], None]

#: duaIterate prints (and flushes) ``> Executing step K`` when iteration K starts with its router,
#: and ``>> Running simulation`` when that iteration's SUMO run starts.
_STEP_LINE = re.compile(r"^> Executing step (\d+)\s*$")
_SIMULATION_LINE = ">> Running simulation"


def _open(path: Path):
    return gzip.open(path, "rt") if path.suffix == ".gz" else path.open()


def parse_dua_line(line: str, iteration: int) -> tuple[int, str] | None:
    """``(iteration, phase)`` if ``line`` of duaIterate's output starts a phase, else ``None``
    (``iteration`` is the one in progress, kept for a ``>> Running simulation`` line)."""
    m = _STEP_LINE.match(line.rstrip("\n"))
    if m:
        return int(m.group(1)), "routing"
    if line.startswith(_SIMULATION_LINE):
        return iteration, "simulating"
    return None


def _stop_group(proc: subprocess.Popen) -> None:
    """End duaIterate and the duarouter/sumo processes it started (its own process group)."""
    for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def run_dua(cmd: list[str], *, cwd: Path, log: Path, iterations: int,
            progress: DuaProgress | None = None) -> None:
    """Run duaIterate (``cmd``) in ``cwd``, its output streamed to ``log``, calling ``progress`` at
    the start of every iteration's routing and simulation.

    It runs in its own process group: on any exception in the caller (Ctrl-C, an error raised by
    ``progress``) the group is ended before the exception propagates, so no router or SUMO process
    outlives the run. A failure raises :class:`SimulationError` with the tail of the output.
    """
    env = sumo_environ()
    env["PYTHONUNBUFFERED"] = "1"
    try:
        proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, start_new_session=True)
    except FileNotFoundError:
        raise SumoNotFoundError(f"cannot execute {cmd[0]!r}") from None
    tail: deque[str] = deque(maxlen=4)
    iteration = 0
    try:
        assert proc.stdout is not None
        with log.open("w") as out:
            for line in proc.stdout:
                out.write(line)
                if line.strip():
                    tail.append(line.strip())
                event = parse_dua_line(line, iteration)
                if event is not None:
                    iteration = event[0]
                    if progress is not None:
                        progress(event[0], iterations, event[1])
        code = proc.wait()
    except BaseException:
        _stop_group(proc)
        raise
    if code != 0:
        raise SimulationError(f"duaIterate failed (exit {code}): {' | '.join(tail)}")


def write_taz_trips(path: Path, trips, vtype: str = VTYPE_XML) -> None:
    lines = ["<routes>", "    " + vtype]
    for t in trips:
        lines.append(f'    <trip id="{t.id}" type="car" depart="{t.depart:.2f}" fromTaz="{t.origin}" '
                     f'toTaz="{t.dest}" departLane="best" departSpeed="max"/>')
    lines.append("</routes>")
    path.write_text("\n".join(lines) + "\n")


def dua_route_mix(sumo_net: SumoNetwork, network, od: Mapping[tuple[int, int], float], *, scale: float,
                  seed: int, workdir: str | Path, iterations: int = 8, window: float = 7200.0,
                  keep_files: bool = False, progress: DuaProgress | None = None) -> tuple[RouteMix, dict]:
    """Route mix per OD pair from duaIterate on ``window`` seconds of static demand.

    Returns the mix and an info dict (iterations, window, trips, wall time). Cached in
    ``workdir/route_mix.json`` keyed by network, scale, seed, iterations and window; the cache is
    written (atomically) only when duaIterate has finished, so an interrupted assignment leaves no
    cache and is recomputed by the next run. ``progress`` reports the iterations (:func:`run_dua`).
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
    run_dua(cmd, cwd=run_dir, log=run_dir / "duaIterate.out", iterations=iterations, progress=progress)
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
