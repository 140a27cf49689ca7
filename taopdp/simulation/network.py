"""SUMO network from an instance's road network (netconvert, plain XML).

One SUMO edge per directed instance edge, with the same id (recorded in ``edge_map.json``), the
instance's length (metres) and lane count (from TNTP capacity, :func:`taopdp.builders.lanes_from_capacity`),
and a uniform speed limit. Node coordinates are projected to metres (local equirectangular
projection about the network's centroid; the edge lengths are set explicitly, so the projection only
shapes the drawing). Every vertex is a fixed-time signalised intersection with *split phasing*
(``--tls.layout incoming``: each approach gets its own green phase followed by a yellow), cycle 100 s,
green time split in proportion to each approach's average demand. The approach demand is the link
flow of a static user equilibrium of the OD matrix on this network (:func:`static_assignment`).

Networks whose OD zones are centroids (Anaheim: the instance has the roads only, the TNTP net file
beside the OD file has the connectors) are *physical*: their TNTP speeds and capacities are real.
For them the build takes, per edge, the TNTP free-flow speed as the speed limit and
``round(capacity / 1800)`` lanes (at least 1; 1,800 veh/h per lane), and signalises only real
junctions: a vertex gets a signal if it has at least 3 incoming edges and no freeway-class edge
(speed >= 60 km/h); the others (2-leg vertices, merges and diverges, freeway junctions) are
priority junctions, freeway-class edges having priority over the rest (:func:`road_plan`).
"""

from __future__ import annotations

import hashlib
import json
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

from taopdp.instance import Instance, atomic_write_text
from taopdp.simulation.dataset import network_hash
from taopdp.simulation.demand import DEFAULT_SPEED, load_od, static_assignment
from taopdp.simulation.sumo_env import SimulationError, binary, run_checked
from taopdp.simulation.zones import RoadAttributes, centroid_net_file, road_attributes

CYCLE = 100.0
YELLOW = 3.0
MIN_GREEN = 5.0
#: Signal control of the plans: fixed-time (default) or actuated (SUMO's gap-based actuation; each
#: green may run from ``MIN_GREEN`` to twice its fixed-time duration).
SIGNAL_CONTROLS = ("static", "actuated")
BUILD_VERSION = 2
#: Capacity per lane (veh/h) of physical (zone-centroid) networks: lanes = round(capacity / this).
LANE_CAPACITY = 1800.0
#: Edges at least this fast (m/s, 60 km/h) are freeway class: their vertices get no signal.
FREEWAY_SPEED = 60 / 3.6


@dataclass(frozen=True)
class SumoNetwork:
    """Files of a built SUMO network (all in ``directory``)."""

    directory: Path
    net_file: Path
    taz_file: Path
    edge_map: dict[str, str]        # instance edge id -> SUMO edge id
    manifest: dict

    @property
    def key(self) -> str:
        return self.manifest["build_key"]


def _project(instance: Instance) -> dict[int, tuple[float, float]]:
    net = instance.network
    if net.crs == "xy":
        return {n.id: (n.x, n.y) for n in net.nodes}
    r = 6_371_000.0
    lon0 = sum(n.x for n in net.nodes) / len(net.nodes)
    lat0 = sum(n.y for n in net.nodes) / len(net.nodes)
    c = math.cos(math.radians(lat0))
    return {n.id: (r * math.radians(n.x - lon0) * c, r * math.radians(n.y - lat0)) for n in net.nodes}


def _split_durations(demands: list[float], cycle: float, yellow: float, min_green: float,
                     fixed: float | None = None) -> list[int]:
    """Integer green times (s) proportional to ``demands`` with ``sum + fixed == cycle``, where
    ``fixed`` (default ``n·yellow``) is the time of the yellow and all-red phases."""
    n = len(demands)
    total = cycle - (n * yellow if fixed is None else fixed)
    if total < n * min_green:
        raise SimulationError(f"cycle {cycle} s too short for {n} phases with {yellow} s yellow and "
                              f"{min_green} s minimum green")
    s = sum(demands)
    shares = [d / s for d in demands] if s > 0 else [1.0 / n] * n
    spare = total - n * min_green
    raw = [min_green + spare * sh for sh in shares]
    greens = [math.floor(x) for x in raw]
    # largest remainder so the cycle is exactly `cycle` seconds
    order = sorted(range(n), key=lambda i: raw[i] - greens[i], reverse=True)
    for i in order[: int(round(total)) - sum(greens)]:
        greens[i] += 1
    return greens


@dataclass(frozen=True)
class RoadPlan:
    """Per edge position: speed limit (m/s), lanes, priority; the signalised vertices; the rule."""

    speed: tuple[float, ...]
    lanes: tuple[int, ...]
    priority: tuple[int, ...]
    signalised: frozenset[int]
    rule: str | None


def road_plan(instance: Instance, speed: float, roads: RoadAttributes | None) -> RoadPlan:
    """Speeds, lanes, priorities and signals of the SUMO network (module docstring).

    Without ``roads`` (Sioux Falls): ``speed`` and the instance's lanes on every edge, every vertex
    signalised. With ``roads`` (a physical network's TNTP speeds and capacities): TNTP speed,
    ``round(capacity / LANE_CAPACITY)`` lanes, signals only at junctions with >= 3 incoming edges and
    no freeway-class edge, priority 2 for freeway-class edges (else 1).
    """
    net = instance.network
    if roads is None:
        return RoadPlan(tuple(speed for _ in net.edges), tuple(e.lanes for e in net.edges),
                        tuple(1 for _ in net.edges), frozenset(net.node_ids), None)
    speeds = tuple(roads.speed[e.tail, e.head] for e in net.edges)
    lanes = tuple(max(1, round(roads.capacity[e.tail, e.head] / LANE_CAPACITY)) for e in net.edges)
    fast = [v >= FREEWAY_SPEED for v in speeds]
    freeway_vertex = {v for e, f in zip(net.edges, fast, strict=True) if f for v in (e.tail, e.head)}
    signalised = frozenset(n for n in net.node_ids if len(net.in_edges[n]) >= 3 and n not in freeway_vertex)
    rule = (f"TNTP speeds and lanes = round(capacity / {LANE_CAPACITY:g}) from {Path(roads.source).name}; "
            f"signals at the {len(signalised)} vertices with >= 3 incoming edges and no edge >= "
            f"{FREEWAY_SPEED * 3.6:g} km/h, priority junctions elsewhere (freeway class first)")
    return RoadPlan(speeds, lanes, tuple(2 if f else 1 for f in fast), signalised, rule)


def _road_attributes(od_file: str | Path | None, instance: Instance) -> RoadAttributes | None:
    """The TNTP road attributes when ``od_file``'s zones are centroids with a net file beside it."""
    if od_file is None:
        return None
    from taopdp.readers.tntp import read_od

    zone_file = centroid_net_file(od_file, read_od(od_file), instance.network)
    return None if zone_file is None else road_attributes(zone_file, instance.network)


def build_key(instance: Instance, od_file: str | None, speed: float, cycle: float,
              roads: str | None = None, signal_control: str = "static") -> str:
    d: dict[str, object] = {"network": network_hash(instance.network), "od": str(od_file), "speed": speed,
                            "cycle": cycle, "version": BUILD_VERSION}
    if roads is not None:
        d["roads"] = roads
    if signal_control != "static":      # the default build keeps its key
        d["signal_control"] = signal_control
    payload = json.dumps(d, sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def build_network(instance: Instance, directory: str | Path, *, od_file: str | Path | None = None,
                  speed: float = DEFAULT_SPEED, cycle: float = CYCLE, yellow: float = YELLOW,
                  min_green: float = MIN_GREEN, reuse: bool = True,
                  signal_control: str = "static") -> SumoNetwork:
    """Build (or reuse, if already built with the same inputs) the SUMO network in ``directory``.

    Parameters
    ----------
    instance
        The instance whose road network is converted.
    directory
        Output directory: ``net.net.xml``, ``taz.xml``, ``edge_map.json``, ``network.json``, plain
        XML inputs and the netconvert logs.
    od_file
        TNTP OD matrix used to weight the signal splits (default: Sioux Falls). If its zones are
        centroids with a TNTP net file beside it (Anaheim), the network is built with that file's
        speeds, lanes from its capacities and signals at junctions only (:func:`road_plan`).
    speed
        Speed limit on every edge (m/s), unless ``od_file`` gives TNTP speeds.
    signal_control
        ``static`` (fixed-time plans, default) or ``actuated``: the same plans as SUMO ``actuated``
        programs, every green phase with ``minDur = min_green`` and ``maxDur`` = twice its
        fixed-time green (SUMO extends a green while its detectors see vehicles, gap 3 s).
    """
    if signal_control not in SIGNAL_CONTROLS:
        raise SimulationError(f"signal control must be one of {', '.join(SIGNAL_CONTROLS)}, got {signal_control!r}")
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    net = instance.network
    od = load_od(od_file, net)
    roads = _road_attributes(od_file, instance)
    layout = road_plan(instance, speed, roads)
    key = build_key(instance, None if od_file is None else str(od_file), speed, cycle, layout.rule, signal_control)
    manifest_path = directory / "network.json"
    if reuse and manifest_path.is_file():
        try:
            manifest = json.loads(manifest_path.read_text())
            if manifest.get("build_key") == key and (directory / manifest["net_file"]).is_file():
                return _from_manifest(directory, manifest)
        except (json.JSONDecodeError, KeyError, OSError):
            pass

    xy = _project(instance)
    nodes = ["<nodes>"]
    for n in net.nodes:
        x, y = xy[n.id]
        kind = "traffic_light" if n.id in layout.signalised else "priority"
        nodes.append(f'    <node id="{n.id}" x="{x:.2f}" y="{y:.2f}" type="{kind}"/>')
    nodes.append("</nodes>")
    edges = ["<edges>"]
    edge_map = {}
    for k, e in enumerate(net.edges):
        sid = e.id if not e.id.startswith(":") else f"e{e.id}"
        edge_map[e.id] = sid
        edges.append(f'    <edge id={quoteattr(sid)} from="{e.tail}" to="{e.head}" numLanes="{layout.lanes[k]}" '
                     f'speed="{layout.speed[k]:.4f}" length="{max(e.length, 0.1):.2f}" '
                     f'priority="{layout.priority[k]}"/>')
    edges.append("</edges>")
    (directory / "plain.nod.xml").write_text("\n".join(nodes) + "\n")
    (directory / "plain.edg.xml").write_text("\n".join(edges) + "\n")
    raw_net = directory / "raw.net.xml"
    run_checked([binary("netconvert"), "--node-files", "plain.nod.xml", "--edge-files", "plain.edg.xml",
                 "--output-file", raw_net.name, "--no-turnarounds", "--offset.disable-normalization",
                 "--tls.default-type", "static", "--tls.layout", "incoming",
                 "--tls.cycle.time", str(int(cycle)), "--tls.yellow.time", str(int(yellow)),
                 "--no-warnings"],
                cwd=directory, what="netconvert", log=directory / "netconvert.log")

    # Split phasing with green proportional to the approach demand.
    flows = static_assignment(net, od, speed=speed if roads is None else layout.speed)
    flow_by_sumo = {edge_map[e.id]: float(f) for e, f in zip(net.edges, flows, strict=False)}
    tree = ET.parse(raw_net)
    root = tree.getroot()
    link_from: dict[str, dict[int, str]] = {}
    for c in root.iter("connection"):
        tl_id = c.get("tl")
        if tl_id is not None:       # netconvert writes linkIndex and from on every signalled connection
            link_from.setdefault(tl_id, {})[int(c.attrib["linkIndex"])] = c.attrib["from"]
    signals: dict[str, list[dict]] = {}
    tll = ["<additional>"]
    for tl in root.iter("tlLogic"):      # netconvert writes id, and state and duration on every phase
        tid = tl.attrib["id"]
        phases = list(tl.iter("phase"))
        greens = [(i, p) for i, p in enumerate(phases) if "G" in p.attrib["state"] or "g" in p.attrib["state"]]
        approaches = []
        for _, p in greens:
            src = {link_from[tid][k] for k, ch in enumerate(p.attrib["state"]) if ch in "Gg"}
            approaches.append(sorted(src))
        demand = [sum(flow_by_sumo.get(s, 0.0) for s in a) for a in approaches]
        # yellow after each green, plus the short all-red clearance phases netconvert adds at some
        # (large) junctions: the greens get the rest of the 100-s cycle
        fixed = sum(yellow if "y" in p.attrib["state"] else float(p.attrib["duration"]) for p in phases
                    if not ("G" in p.attrib["state"] or "g" in p.attrib["state"]))
        durations = _split_durations(demand, cycle, yellow, min_green, fixed)
        tll.append(f'    <tlLogic id="{tid}" type="{signal_control}" programID="0" offset="0">')
        plan = []
        gi = 0
        for p in phases:
            st = p.attrib["state"]
            dur: float
            if "G" in st or "g" in st:
                dur = durations[gi]
                plan.append({"approach": approaches[gi], "green": dur, "demand": round(demand[gi], 1)})
                gi += 1
            elif "y" in st:
                dur = yellow
            else:
                dur = float(p.attrib["duration"])
            span = (f' minDur="{min_green:g}" maxDur="{2 * dur:g}"'
                    if signal_control == "actuated" and ("G" in st or "g" in st) else "")
            tll.append(f'        <phase duration="{dur:g}"{span} state="{st}"/>')
        tll.append("    </tlLogic>")
        signals[tid] = plan
    tll.append("</additional>")
    (directory / "signals.tll.xml").write_text("\n".join(tll) + "\n")
    run_checked([binary("netconvert"), "--sumo-net-file", raw_net.name, "--tllogic-files", "signals.tll.xml",
                 "--output-file", "net.net.xml", "--offset.disable-normalization", "--no-warnings"],
                cwd=directory, what="netconvert (signal plans)", log=directory / "netconvert-tls.log")
    raw_net.unlink(missing_ok=True)

    # One TAZ per vertex: its outgoing edges are sources, its incoming edges sinks.
    taz = ["<additional>"]
    for n in net.nodes:
        outs = " ".join(edge_map[net.edges[k].id] for k in net.out_edges[n.id])
        ins = " ".join(edge_map[net.edges[k].id] for k in net.in_edges[n.id])
        taz.append(f'    <taz id="{n.id}">')
        for s in outs.split():
            taz.append(f'        <tazSource id="{s}" weight="1"/>')
        for s in ins.split():
            taz.append(f'        <tazSink id="{s}" weight="1"/>')
        taz.append("    </taz>")
    taz.append("</additional>")
    (directory / "taz.xml").write_text("\n".join(taz) + "\n")
    atomic_write_text(directory / "edge_map.json", json.dumps(edge_map, indent=1) + "\n")

    manifest = {"build_key": key, "network_hash": network_hash(net), "instance": instance.name,
                "net_file": "net.net.xml", "taz_file": "taz.xml", "edge_map": "edge_map.json",
                "speed": speed, "cycle": cycle, "yellow": yellow, "min_green": min_green,
                "od_file": str(od_file) if od_file else "SiouxFalls_trips.tntp (default)",
                "signal_split": "green ∝ static-UE approach flow (MSA, BPR), yellow 3 s, min green 5 s, "
                                "netconvert's all-red clearance kept; cycle exactly 100 s"
                                + ("" if layout.rule is None else f"; {layout.rule}")
                                + ("" if signal_control == "static" else
                                   f"; {signal_control}: each green {min_green:g} s to twice its fixed-time "
                                   "duration (SUMO actuated, gap-based)"),
                "signals": signals}
    atomic_write_text(manifest_path, json.dumps(manifest, indent=1) + "\n")
    return _from_manifest(directory, manifest)


def _from_manifest(directory: Path, manifest: dict) -> SumoNetwork:
    edge_map = json.loads((directory / manifest["edge_map"]).read_text())
    return SumoNetwork(directory, directory / manifest["net_file"], directory / manifest["taz_file"],
                       edge_map, manifest)
