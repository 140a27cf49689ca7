"""Build instances from public data: TNTP road networks and the paper's Sioux Falls setting."""

from __future__ import annotations

from pathlib import Path

from taopdp.errors import InstanceError
from taopdp.instance import UAV, GVSchedule, Instance
from taopdp.network import Edge, Node, RoadNetwork, great_circle_m
from taopdp.readers.tntp import read_links, read_nodes

#: The paper's UAV speed (1000 m/min) in m/s, flight budget T_h (30 min) and decay c (15 min).
PAPER_SPEED = 1000.0 / 60.0
PAPER_BUDGET = 1800.0
PAPER_DECAY = 900.0
#: Sioux Falls GV rendezvous cycles (paper, "Experimental Design"), one rendezvous every 30 min.
SIOUX_GV_CYCLES = {"uav1": (4, 22, 6, 24), "uav2": (22, 4, 24, 6)}

REPO_DATA = Path(__file__).resolve().parent.parent / "data"
LENGTH_UNITS = {"m": 1.0, "km": 1000.0, "ft": 0.3048, "mi": 1609.344}


def lanes_from_capacity(capacity: float) -> int:
    """Lane count from TNTP capacity (veh/h): < 7,500 → 1, < 15,000 → 2, else 3."""
    return 1 if capacity < 7500 else 2 if capacity < 15000 else 3


def network_from_tntp(net_file: str | Path, node_file: str | Path, *, crs: str = "lonlat",
                      coord_unit: str = "m", lengths: str = "coords", length_unit: str = "mi",
                      drop_zero_length: bool = True) -> RoadNetwork:
    """Road network from TNTP files.

    Parameters
    ----------
    crs
        ``"lonlat"`` when the node file holds longitude/latitude, ``"xy"`` for planar coordinates
        in ``coord_unit`` (converted to metres).
    lengths
        ``"coords"``: edge length = great-circle (lonlat) or Euclidean (xy) distance of its end
        nodes; ``"tntp"``: the file's length column in ``length_unit``.
    drop_zero_length
        Skip links of zero length (centroid connectors in some TNTP files) — a UAV cannot fly them.
    """
    if crs not in ("lonlat", "xy"):
        raise InstanceError("", "crs", f"expected 'lonlat' or 'xy', got {crs!r}")
    for name, unit in (("coord_unit", coord_unit), ("length_unit", length_unit)):
        if unit not in LENGTH_UNITS:
            raise InstanceError("", name, f"unknown unit {unit!r}; choose one of {', '.join(LENGTH_UNITS)}")
    if lengths not in ("coords", "tntp"):
        raise InstanceError("", "lengths", f"expected 'coords' or 'tntp', got {lengths!r}")
    links = read_links(net_file)
    coords = read_nodes(node_file)
    scale = LENGTH_UNITS[coord_unit] if crs == "xy" else 1.0
    used = sorted({v for link in links for v in (link.tail, link.head)})
    missing = [v for v in used if v not in coords]
    if missing:
        raise InstanceError(str(node_file), "", f"no coordinates for node {missing[0]} used in {net_file}")
    nodes = tuple(Node(v, coords[v][0] * scale, coords[v][1] * scale) for v in used)
    by_id = {n.id: n for n in nodes}
    edges: list[Edge] = []
    seen: dict[tuple[int, int], int] = {}
    for link in links:
        if link.tail == link.head:
            continue
        a, b = by_id[link.tail], by_id[link.head]
        if lengths == "coords":
            length = (great_circle_m(a.x, a.y, b.x, b.y) if crs == "lonlat"
                      else ((a.x - b.x) ** 2 + (a.y - b.y) ** 2) ** 0.5)
        else:
            length = link.length * LENGTH_UNITS[length_unit]
        if drop_zero_length and length <= 0:
            continue
        key = (link.tail, link.head)
        edge = Edge(f"{link.tail}-{link.head}", link.tail, link.head, length,
                    lanes_from_capacity(link.capacity), link.capacity)
        if key in seen:      # parallel links: keep the shorter one
            if length < edges[seen[key]].length:
                edges[seen[key]] = edge
            continue
        seen[key] = len(edges)
        edges.append(edge)
    keep = {v for e in edges for v in (e.tail, e.head)}
    return RoadNetwork(tuple(n for n in nodes if n.id in keep), tuple(edges), crs)


def sioux_falls(data_dir: str | Path | None = None) -> Instance:
    """``instances/sioux.json``: the paper's single-flight Sioux Falls instance.

    24 nodes, 76 directed edges with great-circle lengths (R = 6,371,000 m); 2 UAVs at 1000 m/min
    with a 1800 s budget, UAV 1 from 4 to 22 and UAV 2 from 22 to 4; all weights 1; c = 900 s.
    """
    d = Path(data_dir) if data_dir else REPO_DATA / "tntp" / "SiouxFalls"
    net = network_from_tntp(d / "SiouxFalls_net.tntp", d / "SiouxFalls_node.tntp")
    uavs = (UAV("uav1", 4, 22, PAPER_SPEED, PAPER_BUDGET), UAV("uav2", 22, 4, PAPER_SPEED, PAPER_BUDGET))
    return Instance("sioux", net, uavs, (1.0,) * net.n_edges, PAPER_DECAY,
                    description="Sioux Falls (TNTP), paper setting: 2 UAVs, 30-min flight, c = 15 min")


def sioux_falls_gv(data_dir: str | Path | None = None) -> Instance:
    """``instances/sioux-gv.json``: Sioux Falls with the paper's GV rendezvous schedules."""
    base = sioux_falls(data_dir)
    gv = tuple(GVSchedule(u, cyc, PAPER_BUDGET, 0.0) for u, cyc in SIOUX_GV_CYCLES.items())
    inst = Instance("sioux-gv", base.network, base.uavs, base.weights, base.decay, gv_schedules=gv,
                    description="Sioux Falls with GV rendezvous cycles 4-22-6-24 (UAV 1), 22-4-24-6 (UAV 2)")
    return inst.for_flight(0)
