"""Travel demand: the OD matrix, the daily profile, trip generation, and route choice.

Trips are generated per simulated hour from the TNTP OD matrix (trips per hour at scale 1)
times ``scale`` times the hour's profile factor, departures uniform within the hour. The number
of trips of an OD pair in an hour is ``floor(x) + Bernoulli(frac(x))`` with ``x`` its expected
value (randomised rounding, as SUMO's od2trips does). Each hour uses its own random generator
seeded with ``(seed, hour)``, so a resumed run generates exactly the trips a single run would.

Route choice: each trip gets a route drawn from the route mix of its OD pair (routes with
probabilities). The mix comes from SUMO's dynamic user equilibrium (``duaIterate.py``) on a
representative window (see :mod:`taopdp.simulation.assignment`), or, for quick runs, from
free-flow shortest paths; during the simulation SUMO's rerouting device adapts routes to
current travel times.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from taopdp.errors import TaopdpError
from taopdp.network import RoadNetwork
from taopdp.resources import data_path

DAILY_PROFILE_FILE = data_path("demand_profile_daily.csv")
SIOUX_TRIPS = data_path("tntp", "SiouxFalls", "SiouxFalls_trips.tntp")

#: Uniform speed limit (m/s), 50 km/h: TNTP free-flow times do not match the coordinates.
DEFAULT_SPEED = 50 / 3.6
#: Share of the TNTP OD matrix simulated per hour (2 %: loaded but not gridlocked with split phasing, see docs).
DEFAULT_SCALE = 0.02


class DemandError(TaopdpError):
    """Demand inputs (OD matrix, profile) are missing or inconsistent with the network."""


def load_daily_profile(path: str | Path | None = None) -> tuple[float, ...]:
    """The 24 hourly demand factors (hour 0 = 00:00–01:00) from a ``hour,factor`` CSV file."""
    path = Path(path) if path is not None else DAILY_PROFILE_FILE
    if not path.is_file():
        raise DemandError(f"{path}: demand profile file not found")
    factors: dict[int, float] = {}
    with path.open(newline="") as fh:
        rows = (row for row in fh if row.strip() and not row.lstrip().startswith("#"))
        for row in csv.DictReader(rows):
            try:
                h, f = int(row["hour"]), float(row["factor"])
            except (KeyError, TypeError, ValueError):
                raise DemandError(f"{path}: expected columns 'hour,factor' with numbers, got {row}") from None
            if not (0 <= h < 24) or not (f >= 0 and math.isfinite(f)):
                raise DemandError(f"{path}: bad row hour={h} factor={f}")
            factors[h] = f
    if sorted(factors) != list(range(24)):
        raise DemandError(f"{path}: need one factor for each hour 0..23, got hours {sorted(factors)}")
    return tuple(factors[h] for h in range(24))


def load_od(path: str | Path | None, network: RoadNetwork) -> dict[tuple[int, int], float]:
    """OD demand per vertex pair (TNTP ``*_trips.tntp``; default Sioux Falls) checked against the
    network's nodes.

    When the OD zones are not vertices of the network (a TNTP network whose zones are pure
    centroids, e.g. Anaheim, imported with its connectors dropped), the TNTP net file beside the
    OD file (``X_net.tntp``) maps each zone to the vertices its connectors attach to and the demand is
    split over them (:mod:`taopdp.simulation.zones`); the total is preserved.
    """
    from taopdp.readers.tntp import read_od
    from taopdp.simulation.zones import centroid_net_file, read_zone_map, split_od

    path = Path(path) if path is not None else SIOUX_TRIPS
    od = read_od(path)
    if not od:
        raise DemandError(f"{path}: OD matrix is empty")
    nodes = set(network.node_ids)
    zone_file = centroid_net_file(path, od, network)
    if zone_file is not None:
        od = split_od(od, read_zone_map(zone_file, network), str(path))
    bad = sorted({n for pair in od for n in pair if n not in nodes})
    if bad:
        raise DemandError(f"{path}: OD zones {bad[:5]} are not vertices of the network "
                          "(use --trips with the OD matrix of this network, or put its TNTP net file "
                          "with the zone connectors beside it)")
    for o, d in od:
        if not network.out_edges[o] or not network.in_edges[d]:
            raise DemandError(f"{path}: OD pair {o}->{d} has no outgoing edge at {o} or incoming edge at {d}")
    return od


@dataclass(frozen=True)
class DemandSpec:
    """What demand a run simulates.

    Parameters
    ----------
    kind
        ``"static"`` (factor 1 every hour) or ``"daily"`` (the 24-h profile).
    scale
        Share of the OD matrix (trips per hour at scale 1) simulated per hour.
    warmup
        Warm-up length in seconds; recorded time 0 (clock 00:00 of the daily profile) is ``warmup``.
    profile
        The 24 hourly factors for ``"daily"``.
    """

    kind: str
    scale: float
    warmup: float
    profile: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in ("static", "daily"):
            raise DemandError(f"demand must be 'static' or 'daily', got {self.kind!r}")
        if not (self.scale > 0 and math.isfinite(self.scale)):
            raise DemandError(f"scale must be > 0, got {self.scale!r}")
        if self.kind == "daily" and len(self.profile) != 24:
            raise DemandError("daily demand needs a 24-value profile")

    def factor(self, sim_hour: int) -> float:
        """Demand factor of simulated hour ``sim_hour`` (``[3600 h, 3600 (h+1))``)."""
        if self.kind == "static":
            return 1.0
        clock = math.floor((sim_hour * 3600.0 - self.warmup) / 3600.0) % 24
        return self.profile[clock]


@dataclass(frozen=True)
class RouteMix:
    """Route alternatives per OD pair: ``routes[(o, d)] = ((edge ids, probability), ...)``."""

    routes: Mapping[tuple[int, int], tuple[tuple[tuple[str, ...], float], ...]]
    method: str

    def to_json(self) -> dict:
        return {"method": self.method,
                "routes": [{"o": o, "d": d, "alternatives": [{"edges": list(r), "p": p} for r, p in alts]}
                           for (o, d), alts in sorted(self.routes.items())]}

    @classmethod
    def from_json(cls, data: dict) -> RouteMix:
        try:
            routes = {(int(r["o"]), int(r["d"])): tuple((tuple(a["edges"]), float(a["p"]))
                                                        for a in r["alternatives"])
                      for r in data["routes"]}
            return cls(routes, str(data["method"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise DemandError(f"route mix file is malformed ({exc})") from None


@dataclass(frozen=True)
class Trip:
    id: str
    depart: float
    origin: int
    dest: int
    route: int      # index into the OD pair's alternatives


def hour_rng(seed: int, hour: int) -> np.random.Generator:
    return np.random.default_rng([int(seed), int(hour), 7919])


def trips_for_hour(od: Mapping[tuple[int, int], float], spec: DemandSpec, hour: int, seed: int,
                   mix: RouteMix | None = None) -> list[Trip]:
    """Trips departing in simulated hour ``hour``, sorted by departure time."""
    rng = hour_rng(seed, hour)
    pairs = sorted(od)
    expected = np.array([od[p] for p in pairs]) * spec.scale * spec.factor(hour)
    base = np.floor(expected)
    counts = (base + (rng.random(len(pairs)) < expected - base)).astype(int)
    trips: list[Trip] = []
    t0 = hour * 3600.0
    for (o, d), n in zip(pairs, counts, strict=False):
        if n == 0:
            continue
        departs = t0 + rng.random(n) * 3600.0
        if mix is not None:
            alts = mix.routes.get((o, d))
            if not alts:
                raise DemandError(f"route mix has no route for OD pair {o}->{d}")
            p = np.array([a[1] for a in alts])
            choice = rng.choice(len(alts), size=n, p=p / p.sum()) if len(alts) > 1 else np.zeros(n, int)
        else:
            choice = np.zeros(n, int)
        for k in range(n):
            trips.append(Trip(f"{hour}.{o}.{d}.{k}", round(float(departs[k]), 2), o, d, int(choice[k])))
    trips.sort(key=lambda t: (t.depart, t.id))
    return trips


# ---------------------------------------------------------------------------------------------
# Shortest paths and a static assignment (signal splits, quick route mixes)
# ---------------------------------------------------------------------------------------------


def _shortest_tree(network: RoadNetwork, cost: Sequence[float] | np.ndarray,
                   origin: int) -> dict[int, list[int]]:
    """Edge positions of a shortest path from ``origin`` to every reachable vertex (Dijkstra; ``cost``
    per edge position)."""
    import heapq

    dist = {origin: 0.0}
    pred: dict[int, int] = {}
    heap = [(0.0, origin)]
    done: set[int] = set()
    while heap:
        du, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        for k in network.out_edges[u]:
            v = network.edges[k].head
            nd = du + cost[k]
            if nd < dist.get(v, math.inf) - 1e-12 or (v not in dist):
                dist[v] = nd
                pred[v] = k
                heapq.heappush(heap, (nd, v))
    paths: dict[int, list[int]] = {}
    for v in dist:
        path, x = [], v
        while x != origin:
            k = pred[x]
            path.append(k)
            x = network.edges[k].tail
        paths[v] = path[::-1]
    return paths


def free_flow_times(network: RoadNetwork, speed: float | Sequence[float] = DEFAULT_SPEED) -> list[float]:
    """Free-flow time (s) per edge position: length / ``speed`` (one speed, or one per edge)."""
    speeds = [float(speed)] * network.n_edges if isinstance(speed, (int, float)) else list(speed)
    return [max(e.length, 1.0) / v for e, v in zip(network.edges, speeds, strict=True)]


def static_assignment(network: RoadNetwork, od: Mapping[tuple[int, int], float], *,
                      speed: float | Sequence[float] = DEFAULT_SPEED, iterations: int = 50) -> np.ndarray:
    """Link flows of a static user equilibrium (method of successive averages, BPR costs).

    Free-flow time = length / ``speed`` (one speed, or one per edge position); capacity = the edge's
    TNTP capacity (veh/h; edges without one get 1,800 veh/h per lane). Used only to split signal
    green time between approaches.
    """
    t0 = np.array(free_flow_times(network, speed))
    cap = np.array([e.capacity if e.capacity else 1800.0 * e.lanes for e in network.edges], float)
    cap = np.maximum(cap, 1.0)
    by_origin: dict[int, list[tuple[int, float]]] = {}
    for (o, d), v in od.items():
        by_origin.setdefault(o, []).append((d, v))

    def aon(cost: np.ndarray) -> np.ndarray:
        flow = np.zeros(network.n_edges)
        for o, dests in by_origin.items():
            paths = _shortest_tree(network, cost, o)
            for d, v in dests:
                if d in paths:
                    flow[paths[d]] += v
        return flow

    flow = aon(t0)
    for it in range(1, iterations):
        cost = t0 * (1 + 0.15 * (flow / cap) ** 4)
        flow += (aon(cost) - flow) / (it + 1)
    return flow


def shortest_path_mix(network: RoadNetwork, od: Mapping[tuple[int, int], float], *,
                      speed: float = DEFAULT_SPEED) -> RouteMix:
    """One free-flow shortest route per OD pair (a quick stand-in for the DUE mix)."""
    cost = free_flow_times(network, speed)
    routes = {}
    for o in sorted({o for o, _ in od}):
        paths = _shortest_tree(network, cost, o)
        for (oo, d) in od:
            if oo == o:
                if d not in paths:
                    raise DemandError(f"no path from {o} to {d} in the network")
                routes[o, d] = ((tuple(network.edges[k].id for k in paths[d]), 1.0),)
    return RouteMix(routes, "free-flow shortest paths")
