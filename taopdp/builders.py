"""Build instances from public data: TNTP road networks, the paper's Sioux Falls setting, and the
orienteering benchmarks (Chao et al. TOP, Tsiligirides OP)."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from taopdp.errors import InstanceError
from taopdp.instance import UAV, GVSchedule, Instance
from taopdp.network import Edge, Node, RoadNetwork, great_circle_m
from taopdp.readers.chao import read_orienteering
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
        A link counts as zero-length when its length column is 0, whatever ``lengths`` says
        (Berlin-Friedrichshain's 184 connectors have length 0 but distinct end coordinates).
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
        # the file's zero length marks a centroid connector even when the coordinates give it one
        if drop_zero_length and (length <= 0 or link.length <= 0):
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


# ---------------------------------------------------------------------------------------------
# Orienteering benchmarks (Chao et al. 1996 TOP, Tsiligirides 1984 OP)
# ---------------------------------------------------------------------------------------------


def instance_from_chao(path: str | Path, *, fmt: str | None = None, name: str | None = None) -> Instance:
    """Instance for the node-based ``top`` formulation from a TOP or OP benchmark file.

    Complete directed graph on the points (crs ``"xy"``; node ids 1..N in file order, so the
    start is node 1 and the end is node N for TOP files, node 2 for OP files); edge lengths are
    unrounded Euclidean distances (coincident points give zero-length edges, e.g. start = end in
    set p7); ``m`` UAVs ``uav1..uavm`` at speed 1.0 with budget ``tmax``, so flight time equals
    route length; prizes = scores; all edge weights 0.

    Parameters
    ----------
    path
        A ``pS.M.L.txt`` file of ``data/benchmarks/top_chao1996`` or a
        ``tsiligirides_problem_S_budget_B.txt`` file of ``data/benchmarks/op_tsiligirides1984``.
    fmt
        ``"top"``, ``"op"`` or ``None`` to detect it from the header.
    name
        Instance name (default: the file name without ``.txt``).
    """
    data = read_orienteering(path, fmt)
    ids = list(range(1, len(data.points) + 1))
    nodes = tuple(Node(i, p[0], p[1]) for i, p in zip(ids, data.points, strict=True))
    edges = tuple(Edge(f"{a}-{b}", a, b, data.distance(a - 1, b - 1)) for a in ids for b in ids if a != b)
    net = RoadNetwork(nodes, edges, crs="xy")
    s, e = ids[data.start], ids[data.end]
    uavs = tuple(UAV(f"uav{k}", s, e, 1.0, data.tmax) for k in range(1, data.vehicles + 1))
    prizes = {i: p[2] for i, p in zip(ids, data.points, strict=True) if p[2] != 0}
    what = ("Chao, Golden & Wasil (1996) TOP" if data.fmt == "top" else "Tsiligirides (1984) OP")
    desc = (f"{what} benchmark {data.name}: {len(ids)} points, {data.vehicles} path(s), tmax {data.tmax:g}; "
            f"start {s}, end {e}; unrounded Euclidean distances, speed 1 (flight time = length)")
    return Instance(name or data.name, net, uavs, (0.0,) * len(edges), prizes=prizes, description=desc)


# ---------------------------------------------------------------------------------------------
# TNTP networks -> instances
# ---------------------------------------------------------------------------------------------


class TntpFiles(NamedTuple):
    """What :func:`find_tntp_files` found in a TNTP folder and how to read it.

    The first four fields are the arguments :func:`instance_from_tntp` needs most; the others are
    its defaults for this network. ``source`` says where the units come from: ``"known"`` (the
    table :data:`KNOWN_TNTP`, checked by hand), ``"readme"`` (the folder's README ``## Units``) or
    ``"guess"`` (coordinate ranges only — check it).
    """

    net_file: Path
    node_file: Path
    crs: str
    coord_unit: str
    length_unit: str = "mi"
    drop_connectors: bool = False
    source: str = "guess"
    note: str = ""


#: Per-network knowledge, keyed by the net file's name without ``_net.tntp``:
#: ``(crs, coord_unit, length_unit, drop_connectors, note)``.
KNOWN_TNTP: dict[str, tuple[str, str, str, bool, str]] = {
    "SiouxFalls": ("lonlat", "m", "mi", False,
                   "node file in longitude/latitude; every node is a zone, so no link is a connector; "
                   "the length column equals the free-flow time (README), so use lengths='coords'"),
    "friedrichshain-center": ("xy", "mi", "m", True,
                              "README gives no units; coordinates are planar with an arbitrary origin and "
                              "1 unit ~ 1 mile: length column (m) / coordinate distance has median 1601 "
                              "(IQR 1595-1606) over the 339 road links; 184 zero-length centroid "
                              "connectors (zones 1-23)"),
    "Anaheim": ("lonlat", "m", "ft", True,
                "anaheim_nodes.geojson in longitude/latitude; length column in feet; zones 1-38 are "
                "pure centroids whose 118 connectors have placeholder lengths (1320/2640/5280 ft)"),
    "ChicagoSketch": ("xy", "ft", "mi", True,
                      "node file in Illinois State Plane (NAD27 East, EPSG:26771) feet; length column in "
                      "miles (= 0.967 x coordinate distance on every link); zones 1-387 are pure "
                      "centroids with 774 connectors (0 free-flow time)"),
}

_UNIT_WORDS = {"feet": "ft", "foot": "ft", "ft": "ft", "miles": "mi", "mile": "mi", "mi": "mi",
               "meters": "m", "metres": "m", "meter": "m", "metre": "m", "m": "m",
               "kilometers": "km", "kilometres": "km", "km": "km"}


def _readme_units(folder: Path) -> dict[str, str]:
    """``{"Distance": unit, "Coordinates": text}`` from the README's ``## Units`` section."""
    readme = next((p for p in sorted(folder.iterdir()) if p.name.lower().startswith("readme")), None)
    out: dict[str, str] = {}
    if readme is None:
        return out
    in_units = False
    for line in readme.read_text(errors="replace").splitlines():
        if line.startswith("#"):
            in_units = line.strip("# ").lower() == "units"
            continue
        if in_units and ":" in line:
            key, _, value = line.partition(":")
            if value.strip():
                out[key.strip()] = value.strip()
    return out


def _unit_in(text: str) -> str | None:
    for word in re.findall(r"[a-z]+", text.lower()):
        if word in _UNIT_WORDS:
            return _UNIT_WORDS[word]
    return None


def find_tntp_files(folder: str | Path) -> TntpFiles:
    """Find the net and node-coordinate files in a TNTP folder and guess how to read them.

    The net file is the one ``*_net.tntp``; the node file is ``*_node.tntp`` or, failing that, a
    ``*.geojson`` point collection. Units come from :data:`KNOWN_TNTP` for the networks shipped in
    ``data/tntp``, else from the README's ``## Units`` section (``Coordinates: ..., feet``,
    ``Distance: miles``), else from the coordinate ranges (``lonlat`` when every x is in
    [-180, 180] and every y in [-90, 90] — planar coordinates near the origin pass this test
    too, so check ``source``).

    Raises
    ------
    InstanceError
        When the folder, its net file or its node file is missing or ambiguous.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise InstanceError(str(folder), "", "not a directory (expected a TNTP network folder)")
    files = sorted(p for p in folder.iterdir() if p.is_file())
    nets = [p for p in files if p.name.lower().endswith("_net.tntp")]
    if len(nets) != 1:
        found = ", ".join(p.name for p in nets) or "none"
        raise InstanceError(str(folder), "net file", f"expected exactly one *_net.tntp, found {found}")
    net = nets[0]
    stem = net.name[: -len("_net.tntp")]
    nodes = [p for p in files if p.name.lower().endswith("_node.tntp")]
    if not nodes:
        nodes = [p for p in files if p.suffix.lower() == ".geojson" and "node" in p.name.lower()] or \
                [p for p in files if p.suffix.lower() == ".geojson"]
    if len(nodes) != 1:
        found = ", ".join(p.name for p in nodes) or "none"
        raise InstanceError(str(folder), "node file",
                            f"expected one *_node.tntp or node *.geojson with coordinates, found {found}")
    node = nodes[0]
    if stem in KNOWN_TNTP:
        crs, cu, lu, drop, note = KNOWN_TNTP[stem]
        return TntpFiles(net, node, crs, cu, lu, drop, "known", note)
    units = _readme_units(folder)
    lu = _unit_in(units.get("Distance", "")) or "mi"
    coord_text = units.get("Coordinates", "")
    if coord_text:
        cu = _unit_in(coord_text)
        if cu is not None:
            return TntpFiles(net, node, "xy", cu, lu, False, "readme", f"README: Coordinates: {coord_text}")
        if any(w in coord_text.lower() for w in ("wgs", "lat", "lon", "degree")):
            return TntpFiles(net, node, "lonlat", "m", lu, False, "readme",
                             f"README: Coordinates: {coord_text}")
    xy = read_nodes(node).values()
    lonlat = all(-180 <= x <= 180 and -90 <= y <= 90 for x, y in xy)
    return TntpFiles(net, node, "lonlat" if lonlat else "xy", "m", lu, False, "guess",
                     "units guessed from coordinate ranges only; check them")


def _tntp_metadata(net_file: str | Path) -> dict[str, str]:
    """``<KEY> value`` header lines of a TNTP file, up to ``<END OF METADATA>``."""
    out: dict[str, str] = {}
    for line in Path(net_file).read_text(errors="replace").splitlines():
        m = re.match(r"\s*<([^>]+)>\s*(.*)", line)
        if not m:
            continue
        if m.group(1).strip().upper() == "END OF METADATA":
            break
        out[m.group(1).strip().upper()] = m.group(2).strip()
    return out


def drop_zone_connectors(net: RoadNetwork, n_zones: int) -> RoadNetwork:
    """``net`` without the links that touch a zone (centroid) node ``1..n_zones``, and without
    nodes left with no link. Only for networks whose zones are pure centroids."""
    edges = tuple(e for e in net.edges if e.tail > n_zones and e.head > n_zones)
    keep = {v for e in edges for v in (e.tail, e.head)}
    return RoadNetwork(tuple(n for n in net.nodes if n.id in keep), edges, net.crs)


def _csgraph(net: RoadNetwork):
    from scipy.sparse import csr_matrix

    ids = net.node_ids
    pos = {v: k for k, v in enumerate(ids)}
    # zero-length edges would vanish from a sparse matrix: give them a tiny positive length
    data = [max(e.length, 1e-9) for e in net.edges]
    g = csr_matrix((data, ([pos[e.tail] for e in net.edges], [pos[e.head] for e in net.edges])),
                   shape=(len(ids), len(ids)))
    return ids, g


def shortest_lengths(net: RoadNetwork, sources=None) -> tuple[tuple[int, ...], np.ndarray]:
    """Shortest path lengths (m) along directed edges: ``(node ids, matrix)`` with
    ``matrix[a, b]`` the length from ``ids[a]`` to ``ids[b]`` (``inf`` if unreachable).

    ``sources``: positions (into ``ids``) of the rows to compute; all rows by default.
    """
    from scipy.sparse.csgraph import dijkstra

    ids, g = _csgraph(net)
    return ids, dijkstra(g, directed=True, indices=sources)


def far_apart_pair(net: RoadNetwork, reach: float, max_nodes: int = 3000) -> tuple[int, int]:
    """Two vertices ``(s, e)`` as far apart as a flight of ``reach`` metres allows.

    Maximises ``min(d(s, e), d(e, s))`` (shortest path lengths along edges, both directions,
    since UAV 1 flies s -> e and UAV 2 e -> s) subject to ``max(d(s, e), d(e, s)) <= reach``;
    ties go to the first pair in node order. Deterministic. Networks of more than ``max_nodes``
    vertices are searched with every k-th vertex as ``s`` only (k = n // max_nodes + 1), to keep
    memory at ``max_nodes · n`` distances.
    """
    from scipy.sparse.csgraph import dijkstra

    ids, g = _csgraph(net)
    n = len(ids)
    rows = np.arange(0, n, n // max_nodes + 1) if n > max_nodes else np.arange(n)
    fwd = dijkstra(g, directed=True, indices=rows)                 # d(s, .)
    back = dijkstra(g.T.tocsr(), directed=True, indices=rows)      # d(., s)
    both = np.minimum(fwd, back)
    worst = np.maximum(fwd, back)
    score = np.where(worst <= reach, both, -1.0)
    score[np.arange(len(rows)), rows] = -1.0
    best = score.max()
    if best <= 0:
        raise InstanceError("", "uavs", f"no two vertices are connected both ways within {reach:.0f} m")
    a, b = np.argwhere(score == best)[0]
    return ids[int(rows[a])], ids[int(b)]


def parse_uavs(spec: str) -> list[tuple[int, int]]:
    """``"4:22,22:4"`` -> ``[(4, 22), (22, 4)]`` (one ``start:end`` per UAV)."""
    out = []
    for item in spec.replace(" ", "").split(","):
        if not item:
            continue
        try:
            s, e = item.split(":")
            out.append((int(s), int(e)))
        except ValueError:
            raise InstanceError("", "uavs",
                                f"expected 'start:end[,...]' with vertex ids, got {spec!r}") from None
    if not out:
        raise InstanceError("", "uavs", f"no UAV in {spec!r}")
    return out


def instance_from_tntp(net_file: str | Path, node_file: str | Path, *, crs: str = "lonlat",
                       coord_unit: str = "m", lengths: str = "coords", length_unit: str = "mi",
                       drop_zero_length: bool = True, drop_connectors: bool = False,
                       uavs: str | Sequence[tuple[int, int]] = "auto", n_uavs: int = 2,
                       reach: float = 0.75, speed: float = PAPER_SPEED, budget: float = PAPER_BUDGET,
                       decay: float = PAPER_DECAY, weight: float = 1.0, name: str | None = None,
                       description: str | None = None) -> Instance:
    """Single-flight instance on a TNTP road network (what ``taopdp import-tntp`` calls).

    Parameters
    ----------
    net_file, node_file
        ``*_net.tntp`` and the node coordinates (``*_node.tntp`` or GeoJSON); see
        :func:`find_tntp_files` for finding them and their units.
    crs, coord_unit, lengths, length_unit, drop_zero_length
        Passed to :func:`network_from_tntp`: ``crs`` ``"lonlat"`` or ``"xy"`` (planar, in
        ``coord_unit``: m, km, ft, mi); ``lengths`` ``"coords"`` (great-circle / Euclidean
        distance of the end nodes) or ``"tntp"`` (the length column, in ``length_unit``).
    drop_connectors
        Remove every link touching a zone node ``1..<NUMBER OF ZONES>`` (from the net file
        header), then nodes left without links. Right for networks whose zones are pure centroids
        (Berlin, Anaheim, Chicago-Sketch); wrong for Sioux Falls, where every node is a zone.
    uavs
        ``"auto"``: ``n_uavs`` UAVs between two vertices ``s``, ``e`` picked by
        :func:`far_apart_pair` within ``reach · speed · budget`` metres — odd UAVs fly ``s -> e``,
        even ones ``e -> s`` (the paper's Sioux Falls pattern); or ``"4:22,22:4"``; or a sequence
        of ``(start, end)`` pairs. UAVs are named ``uav1``, ``uav2``, ...
    reach
        Fraction of the flight range ``speed · budget`` that the auto-picked pair may be apart.
    speed, budget, decay, weight
        UAV speed (m/s), flight budget T (s), decay constant c (s), weight of every edge.
    name, description
        Instance name (default: the net file name without ``_net.tntp``) and free text.

    Raises
    ------
    InstanceError
        Bad files, units or parameters, a UAV vertex that is not in the network.
    """
    for what, v in (("speed", speed), ("budget", budget), ("decay", decay)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InstanceError("", what, f"must be a finite number > 0, got {v!r}")
    if not (isinstance(weight, (int, float)) and math.isfinite(weight) and weight >= 0):
        raise InstanceError("", "weight", f"must be a finite number >= 0, got {weight!r}")
    if not 0 < reach <= 1:
        raise InstanceError("", "reach", f"must be in (0, 1], got {reach!r}")
    net = network_from_tntp(net_file, node_file, crs=crs, coord_unit=coord_unit, lengths=lengths,
                            length_unit=length_unit, drop_zero_length=drop_zero_length)
    if drop_connectors:
        meta = _tntp_metadata(net_file)
        try:
            zones = int(meta.get("NUMBER OF ZONES", "0"))
        except ValueError:
            raise InstanceError(str(net_file), "<NUMBER OF ZONES>",
                                f"not an integer: {meta['NUMBER OF ZONES']!r}") from None
        net = drop_zone_connectors(net, zones)
        if not net.edges:
            raise InstanceError(str(net_file), "drop_connectors",
                                f"every link touches a zone node 1..{zones}")
    if isinstance(uavs, str) and uavs.strip().lower() == "auto":
        if n_uavs < 1:
            raise InstanceError("", "n_uavs", f"must be >= 1, got {n_uavs!r}")
        s, e = far_apart_pair(net, reach * speed * budget)
        pairs = [(s, e) if k % 2 == 0 else (e, s) for k in range(n_uavs)]
    else:
        pairs = parse_uavs(uavs) if isinstance(uavs, str) else [(int(a), int(b)) for a, b in uavs]
    for k, (a, b) in enumerate(pairs, 1):
        for key, v in (("start", a), ("end", b)):
            if v not in net.node_by_id:
                raise InstanceError("", f"uav{k}.{key}", f"vertex {v} is not in the network")
    fleet = tuple(UAV(f"uav{k}", a, b, float(speed), float(budget)) for k, (a, b) in enumerate(pairs, 1))
    stem = Path(net_file).name
    stem = stem[: -len("_net.tntp")] if stem.lower().endswith("_net.tntp") else Path(net_file).stem
    if description is None:
        lens = [e.length for e in net.edges]
        coords = "lon/lat" if crs == "lonlat" else f"planar {coord_unit}"
        source = f"{coords} coordinates" if lengths == "coords" else f"the length column in {length_unit}"
        description = (f"TNTP {Path(net_file).name}: {len(net.nodes)} nodes, {net.n_edges} directed edges "
                       f"({min(lens):.0f}-{max(lens):.0f} m, lengths from {source}"
                       f"{', zone connectors dropped' if drop_connectors else ''}); {len(fleet)} UAVs "
                       + ", ".join(f"{u.start}->{u.end}" for u in fleet)
                       + f" at {speed * 60:g} m/min, budget {budget:g} s, c = {decay:g} s")
    return Instance(name or stem, net, fleet, (float(weight),) * net.n_edges, float(decay),
                    description=description)


def instance_from_tntp_dir(folder: str | Path, **options) -> Instance:
    """:func:`instance_from_tntp` on the files :func:`find_tntp_files` finds in ``folder``.

    ``options`` override the per-network defaults (``crs``, ``coord_unit``, ``length_unit``,
    ``drop_connectors``) and pass the rest through (``uavs``, ``n_uavs``, ``speed``, ``budget``,
    ``decay``, ``weight``, ``name``, ...). Example, as used for ``instances/anaheim.json``::

        save_instance(instance_from_tntp_dir("data/tntp/Anaheim", name="anaheim"), "instances/anaheim.json")
    """
    found = find_tntp_files(folder)
    kw = {"crs": found.crs, "coord_unit": found.coord_unit, "length_unit": found.length_unit,
          "drop_connectors": found.drop_connectors}
    kw.update(options)
    return instance_from_tntp(found.net_file, found.node_file, **kw)
