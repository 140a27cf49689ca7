"""Ground vehicles (GVs) as SUMO buses: one bus per GV line, stopping at the rendezvous vertices.

The paper's GVs carry the UAVs' battery swaps on fixed loops (for Sioux Falls ``4 → 22 → 6 → 24``
and ``22 → 4 → 24 → 6``, one rendezvous every ``period`` seconds). Here each GV schedule of an
instance becomes one bus that drives in the simulated traffic (so it is late in congestion):

* its **route** is the concatenation, for every leg ``h``, of the shortest path (by length) from
  ``cycle[h]`` to ``cycle[h + 1]`` (the cycle repeats), plus one spare leg so that the bus is still
  driving when the run ends;
* a **busStop** at the end of the last edge of each leg (the edge that enters the rendezvous
  vertex), on its rightmost lane;
* per leg one **stop** there with ``duration = dwell`` (the minimum stop, the battery swap) and
  ``until = t0 + (h + 1) · period`` (the timetable: an early bus waits for its departure time), off
  the lane (a parking stop, given by :mod:`taopdp.simulation.live`);
* the bus departs ``cycle[0]`` at ``t0`` (the run start, simulation seconds) from position 0 of the
  first edge. Its vType ``gvbus`` turns SUMO's rerouting device off (the route is the line).

Pure functions: :func:`bus_lines` builds the lines, :func:`bus_additional_xml` the additional file
(vType and busStops). :mod:`taopdp.simulation.live` inserts the buses and records their arrivals.
"""

from __future__ import annotations

from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

from taopdp.errors import TaopdpError
from taopdp.instance import Instance

#: vType of the GV buses: a 12-m bus, no speed deviation, not rerouted by SUMO's device, never teleported
#: (a held or jammed GV is late; teleported after 300 s it jumped past its stop and missed the UAV).
BUS_VTYPE = "gvbus"
BUS_VTYPE_XML = (f'<vType id="{BUS_VTYPE}" vClass="bus" length="12" minGap="2.5" accel="1.2" decel="4.0" '
                 'speedFactor="1" speedDev="0" timeToTeleport="-1">'
                 '<param key="device.rerouting.probability" value="0"/></vType>')
#: Default dwell time (minimum stop at a rendezvous: the battery swap), s.
DEFAULT_DWELL = 30.0
#: Length of a busStop at the end of its edge, m.
STOP_LENGTH = 20.0


class BusError(TaopdpError):
    """A GV line cannot become a bus route (e.g. no path between two rendezvous vertices)."""


@dataclass(frozen=True)
class BusStop:
    """One scheduled stop of a bus: at the end of route edge ``route_index`` (entering ``vertex``).

    ``leg`` is the leg that ends there (the rendezvous at the end of leg ``leg``) and ``until`` the
    scheduled departure (simulation seconds) = the end of that leg.
    """

    leg: int
    vertex: int
    route_index: int
    stop_id: str
    until: float


@dataclass(frozen=True)
class BusLine:
    """The bus of one GV schedule.

    Attributes
    ----------
    uav
        The UAV the GV serves.
    vehicle
        SUMO vehicle id (``gv.<uav>``).
    edges
        SUMO edge ids of the route, in order.
    heads
        The vertex at the end of each route edge (``heads[i]`` is reached when edge ``i`` is done).
    start_vertex
        ``cycle[0]``, where the bus is at ``depart``.
    depart
        Departure from ``start_vertex`` (simulation s; the run start).
    stops
        Scheduled stops, one per leg, in route order.
    dwell
        Minimum stop duration (s).
    """

    uav: str
    vehicle: str
    edges: tuple[str, ...]
    heads: tuple[int, ...]
    start_vertex: int
    depart: float
    stops: tuple[BusStop, ...]
    dwell: float

    def stop_of_leg(self, leg: int) -> BusStop:
        """The scheduled stop that ends leg ``leg``."""
        return self.stops[leg]

    def to_dict(self) -> dict:
        return {"uav": self.uav, "vehicle": self.vehicle, "edges": list(self.edges), "heads": list(self.heads),
                "start_vertex": self.start_vertex, "depart": self.depart, "dwell": self.dwell,
                "stops": [{"leg": s.leg, "vertex": s.vertex, "route_index": s.route_index, "stop_id": s.stop_id,
                           "until": s.until} for s in self.stops]}


def stop_id(edge: str) -> str:
    """busStop id at the end of ``edge``."""
    return f"gvstop_{edge}"


def bus_lines(instance: Instance, *, t0: float, legs: int, dwell: float = DEFAULT_DWELL) -> tuple[BusLine, ...]:
    """The bus of every GV schedule of ``instance`` for ``legs`` legs from simulation time ``t0``.

    Parameters
    ----------
    instance
        Instance with ``gv_schedules`` (one per UAV; the SUMO edge ids are the instance's).
    t0
        Simulation time of the run start (the bus leaves ``cycle[0]`` then).
    legs
        Number of legs (flights); the route has one spare leg after them.
    dwell
        Minimum stop at each rendezvous, s.
    """
    if not (dwell >= 0):
        raise BusError(f"dwell time must be >= 0 s, got {dwell!r}")
    if legs < 1:
        raise BusError(f"legs must be >= 1, got {legs!r}")
    net = instance.network
    cost = [e.length for e in net.edges]
    out = []
    for g in instance.gv_schedules:
        edges: list[str] = []
        heads: list[int] = []
        stops: list[BusStop] = []
        for h in range(legs + 1):
            a, b = g.vertex_at(h), g.vertex_at(h + 1)
            if a == b:
                raise BusError(f"GV schedule of {g.uav!r}: consecutive rendezvous at the same vertex {a} "
                               "(a bus line needs a move between stops)")
            last = net.edge_by_id[edges[-1]] if edges else None
            path = _path_no_uturn(net, cost, a, b, None if last is None else net.reverse[last])
            if path is None:
                raise BusError(f"GV schedule of {g.uav!r}: no road path from vertex {a} to vertex {b}")
            for k in path:
                edges.append(net.edges[k].id)
                heads.append(net.edges[k].head)
            if h < legs:
                stops.append(BusStop(h, b, len(edges) - 1, stop_id(edges[-1]), t0 + (h + 1) * g.period))
        out.append(BusLine(g.uav, f"gv.{g.uav}", tuple(edges), tuple(heads), g.vertex_at(0), float(t0),
                           tuple(stops), float(dwell)))
    return tuple(out)


def _path_no_uturn(net, cost, a: int, b: int, forbidden_first: int | None) -> list[int] | None:
    """Shortest path (edge positions) from ``a`` to ``b`` without U-turns (the SUMO network is built
    with ``--no-turnarounds``), whose first edge is not ``forbidden_first`` (the reverse of the edge
    the bus arrived on). Dijkstra over edges."""
    import heapq

    rev = net.reverse
    heap = [(cost[k], k) for k in net.out_edges[a] if k != forbidden_first]
    heapq.heapify(heap)
    dist = {k: c for c, k in heap}
    pred: dict[int, int | None] = {k: None for _, k in heap}
    done = set()
    while heap:
        c, k = heapq.heappop(heap)
        if k in done:
            continue
        done.add(k)
        if net.edges[k].head == b:
            path = [k]
            while pred[path[-1]] is not None:
                path.append(pred[path[-1]])
            return path[::-1]
        for k2 in net.out_edges[net.edges[k].head]:
            if k2 == rev[k]:
                continue
            nc = c + cost[k2]
            if nc < dist.get(k2, float("inf")):
                dist[k2], pred[k2] = nc, k
                heapq.heappush(heap, (nc, k2))
    return None


def bus_additional_xml(lines: tuple[BusLine, ...], instance: Instance) -> str:
    """SUMO additional file: the bus vType and one busStop per stop edge (lane 0, last 20 m)."""
    net = instance.network
    rows = [f"    {BUS_VTYPE_XML}"]
    seen = set()
    for line in lines:
        for s in line.stops:
            if s.stop_id in seen:
                continue
            seen.add(s.stop_id)
            edge = line.edges[s.route_index]
            length = net.edges[net.edge_by_id[edge]].length
            lo, hi = max(0.0, length - STOP_LENGTH - 1.0), max(0.1, length - 1.0)
            rows.append(f"    <busStop id={quoteattr(s.stop_id)} lane={quoteattr(edge + '_0')} "
                        f'startPos="{lo:.2f}" endPos="{hi:.2f}"/>')
    return "<additional>\n" + "\n".join(rows) + "\n</additional>\n"
