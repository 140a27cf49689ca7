"""Zones of a TNTP network whose zones are pure centroids (Anaheim): OD per zone → OD per vertex.

In such a network (``<FIRST THRU NODE>`` above 1) the OD matrix is given between zones
``1..<NUMBER OF ZONES>`` that are not road vertices; each zone is joined to the roads by
*connectors* (links with a zone at one end). The instance keeps only the roads, so the simulation
maps each zone to the vertices its connectors attach to: a zone's origins are split over the heads
of its outgoing connectors, its destinations over the tails of its incoming connectors, in
proportion to the connectors' capacity (for Anaheim all connectors of a zone have the same
capacity, so the split is even). A zone-pair's demand is spread over the vertex pairs
``(a, b)`` with weight ``share_o(a) · share_d(b)``; pairs with ``a == b`` (two zones sharing a vertex)
are left out and the pair's weights renormalised, so the OD total is preserved exactly.

The net file also gives the road links' physical attributes (:func:`road_attributes`): free-flow
speed (length / free-flow time in the file's units) and capacity, from which the SUMO network takes
speed limits and lanes (:mod:`taopdp.simulation.network`).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from taopdp.errors import InstanceError
from taopdp.network import RoadNetwork
from taopdp.readers.tntp import TntpLink

#: Length units TNTP READMEs name (keys of :data:`taopdp.importers.tntp_network.LENGTH_UNITS`).
LENGTH_WORDS = {"feet": "ft", "foot": "ft", "ft": "ft", "miles": "mi", "mile": "mi", "mi": "mi",
                "meters": "m", "metres": "m", "m": "m", "kilometers": "km", "kilometres": "km", "km": "km"}
#: Seconds per unit of the time units TNTP READMEs name.
TIME_UNITS = {"minutes": 60.0, "minute": 60.0, "min": 60.0, "hours": 3600.0, "hour": 3600.0, "h": 3600.0,
              "seconds": 1.0, "second": 1.0, "s": 1.0}


class ZoneError(InstanceError):
    """A zone (connector) file does not fit the network or the OD matrix."""


@dataclass(frozen=True)
class ZoneMap:
    """Vertices of each zone with their shares: ``origins[z] = ((vertex, share), ...)``, shares
    summing to 1 (likewise ``destinations``)."""

    source: str
    origins: Mapping[int, tuple[tuple[int, float], ...]]
    destinations: Mapping[int, tuple[tuple[int, float], ...]]


def net_file_for(od_file: str | Path) -> Path | None:
    """The TNTP net file beside an OD file: ``X_net.tntp`` for ``X_trips.tntp``, else the folder's
    single ``*_net.tntp``; ``None`` if there is none."""
    od_file = Path(od_file)
    name = od_file.name
    if name.lower().endswith("_trips.tntp"):
        sibling = od_file.with_name(name[: -len("_trips.tntp")] + "_net.tntp")
        if sibling.is_file():
            return sibling
    nets = sorted(p for p in od_file.parent.glob("*_net.tntp") if p.is_file())
    return nets[0] if len(nets) == 1 else None


def centroid_net_file(od_file: str | Path, od: Mapping[tuple[int, int], float],
                      network: RoadNetwork) -> Path | None:
    """The zone (net) file of ``od`` when its zones are not all vertices of ``network`` (a network
    whose zones are centroids) and a TNTP net file lies beside ``od_file``; else ``None``."""
    vertices = set(network.node_ids)
    if all(o in vertices and d in vertices for o, d in od):
        return None
    return net_file_for(od_file)


def zone_map_from_links(links: Sequence[TntpLink], n_zones: int, network: RoadNetwork,
                        src: str = "<links>") -> ZoneMap:
    """Zone → vertex shares from the connectors among ``links`` (links touching a zone ``1..n_zones``).

    Raises
    ------
    ZoneError
        A connector joins two zones or a zone to a node that is not a vertex of ``network``.
    """
    if n_zones < 1:
        raise ZoneError(src, "<NUMBER OF ZONES>", f"must be >= 1 for a zone file, got {n_zones}")
    vertices = set(network.node_ids)
    out: dict[int, dict[int, float]] = defaultdict(lambda: defaultdict(float))
    inn: dict[int, dict[int, float]] = defaultdict(lambda: defaultdict(float))
    for link in links:
        zt, zh = link.tail <= n_zones, link.head <= n_zones
        if not (zt or zh):
            continue
        if zt and zh:
            raise ZoneError(src, f"link {link.tail}-{link.head}", "joins two zones (a connector must join a "
                                                                  "zone to a road vertex)")
        zone, vertex = (link.tail, link.head) if zt else (link.head, link.tail)
        if vertex not in vertices:
            raise ZoneError(src, f"link {link.tail}-{link.head}", f"connector of zone {zone} attaches to node "
                                                                  f"{vertex}, which is not a vertex of the network")
        weight = link.capacity if link.capacity > 0 else 1.0
        (out if zt else inn)[zone][vertex] += weight

    def shares(acc: dict[int, dict[int, float]]) -> dict[int, tuple[tuple[int, float], ...]]:
        return {z: tuple((v, w / sum(vs.values())) for v, w in sorted(vs.items())) for z, vs in sorted(acc.items())}

    return ZoneMap(src, shares(out), shares(inn))


def read_zone_map(net_file: str | Path, network: RoadNetwork) -> ZoneMap:
    """Zone → vertex shares from a TNTP net file (its header's ``<NUMBER OF ZONES>`` and connectors)."""
    from taopdp.readers.tntp import parse_links, parse_metadata

    net_file = Path(net_file)
    try:
        text = net_file.read_text(errors="replace")
    except OSError as exc:
        raise ZoneError(str(net_file), "", f"cannot read zone (net) file ({exc.strerror})") from None
    links = parse_links(text, str(net_file))
    raw = parse_metadata(text).get("NUMBER OF ZONES")
    try:
        n_zones = int(float(raw)) if raw is not None else 0
    except ValueError:
        raise ZoneError(str(net_file), "<NUMBER OF ZONES>", f"not a number: {raw!r}") from None
    if raw is None:
        raise ZoneError(str(net_file), "<NUMBER OF ZONES>", "missing from the header (needed to tell zones "
                                                            "from road vertices)")
    return zone_map_from_links(links, n_zones, network, str(net_file))


def split_od(od: Mapping[tuple[int, int], float], zones: ZoneMap,
             src: str = "<od>") -> dict[tuple[int, int], float]:
    """Zone OD → vertex OD (module docstring); the total is preserved.

    Raises
    ------
    ZoneError
        A zone with demand has no connector in the needed direction, or all of a zone pair's vertex
        pairs coincide (``a == b``).
    """
    result: dict[tuple[int, int], float] = defaultdict(float)
    for (zo, zd), v in sorted(od.items()):
        if v <= 0:
            continue
        if zo not in zones.origins:
            raise ZoneError(zones.source, f"zone {zo}", f"has {v:g} trips to zone {zd} in {src} but no "
                                                        "connector leaving it")
        if zd not in zones.destinations:
            raise ZoneError(zones.source, f"zone {zd}", f"has {v:g} trips from zone {zo} in {src} but no "
                                                        "connector entering it")
        combos = [(a, b, sa * sb) for a, sa in zones.origins[zo] for b, sb in zones.destinations[zd] if a != b]
        total = sum(w for _, _, w in combos)
        if total <= 0:
            raise ZoneError(zones.source, f"zones {zo}->{zd}", "origin and destination attach to the same single "
                                                                "vertex; their demand cannot be simulated")
        for a, b, w in combos:
            result[a, b] += v * w / total
    return dict(result)


@dataclass(frozen=True)
class RoadAttributes:
    """Free-flow speed (m/s) and capacity (veh/h) per directed road link ``(tail, head)``."""

    source: str
    speed: Mapping[tuple[int, int], float]
    capacity: Mapping[tuple[int, int], float]


def road_attributes(net_file: str | Path, network: RoadNetwork) -> RoadAttributes:
    """Speed and capacity of the network's edges from the TNTP net file (length and time units from the
    folder's README ``## Units``, e.g. Anaheim: feet and minutes).

    Raises
    ------
    ZoneError
        Units not stated, or an edge of the network missing from the file or with zero free-flow time.
    """
    from taopdp.importers.tntp_network import LENGTH_UNITS
    from taopdp.readers.tntp import parse_units_section, read_links

    net_file = Path(net_file)
    readme = net_file.parent / "README.md"
    units = parse_units_section(readme.read_text(errors="replace")) if readme.is_file() else {}
    dist = LENGTH_WORDS.get(units.get("Distance", "").strip().lower())
    time_s = TIME_UNITS.get(units.get("Time", "").strip().lower())
    if dist is None or time_s is None:
        raise ZoneError(str(readme), "## Units", f"need 'Distance:' and 'Time:' units for link speeds, got "
                                                 f"{units or 'none'}")
    metres = LENGTH_UNITS[dist]
    links = {(lk.tail, lk.head): lk for lk in read_links(net_file)}
    speed, capacity = {}, {}
    for e in network.edges:
        lk = links.get((e.tail, e.head))
        if lk is None:
            raise ZoneError(str(net_file), f"link {e.tail}-{e.head}", f"edge {e.id!r} of the network is not in "
                                                                      "the net file")
        if lk.free_flow_time <= 0:
            raise ZoneError(str(net_file), f"link {e.tail}-{e.head}", "free-flow time 0: no speed")
        speed[e.tail, e.head] = lk.length * metres / (lk.free_flow_time * time_s)
        capacity[e.tail, e.head] = lk.capacity
    return RoadAttributes(str(net_file), speed, capacity)
