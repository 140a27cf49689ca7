"""What every formulation provides: routing rules, ``evaluate`` and a reference MILP.

``evaluate(instance, plan)`` is the single source of truth for objective values: it walks each
route and recomputes arrival times from the edge lengths and the UAV speed, never trusting a
solver's ``a``/``z`` values (see DESIGN §4).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING

from taopdp.plan import Plan, Route, RouteReport

if TYPE_CHECKING:
    import pyomo.environ as pyo

    from taopdp.instance import UAV, Instance

#: Relative tolerance on the flight budget (eq. 8) when a plan is checked.
BUDGET_TOL = 1e-6


@dataclass(frozen=True)
class Walk:
    """A route walked along the network: edge positions and arrival time at each vertex."""

    edges: tuple[int, ...]
    arrival: tuple[float, ...]   # arrival[0] = 0 at the start vertex
    length: float

    @property
    def flight_time(self) -> float:
        return self.arrival[-1]


def walk(instance: Instance, uav: UAV, route: Route) -> Walk:
    """Walk ``route``; raise ``ValueError`` if two consecutive vertices are not an edge."""
    net = instance.network
    t, length = 0.0, 0.0
    edges, arrival = [], [0.0]
    for a, b in route.arcs:
        k = net.edge_index(a, b)
        if k is None:
            raise ValueError(f"no edge {a}->{b}")
        edges.append(k)
        length += net.edges[k].length
        t += net.edges[k].length / uav.speed
        arrival.append(t)
    return Walk(tuple(edges), tuple(arrival), length)


class Formulation(ABC):
    """A backend-independent model of one flight.

    Class attributes say what the routing rules are, so that generic backends (CP-SAT,
    enumeration, heuristics) and the verifier can implement them without knowing the class:

    ``arc_based``
        profits sit on edges (``True``) or on vertices (``False``, classic TOP).
    ``pair_once``
        an undirected edge {i, j} may be traversed at most once per flight over all UAVs and both
        directions (eq. 5).
    ``vertex_once``
        a vertex other than a start/end vertex may be visited by at most one UAV (node-based TOP).
    """

    name: str = ""
    summary: str = ""
    arc_based: bool = True
    pair_once: bool = True
    vertex_once: bool = False

    # -- objective ---------------------------------------------------------------------------
    @abstractmethod
    def route_profits(self, instance: Instance, plan: Plan) -> dict[str, float]:
        """Objective contribution of each UAV's route; they sum to :meth:`evaluate`."""

    def evaluate(self, instance: Instance, plan: Plan) -> float:
        """Objective value of ``plan`` computed from the routes alone."""
        return float(sum(self.route_profits(instance, plan).values()))

    def walks(self, instance: Instance, plan: Plan) -> dict[str, Walk]:
        uavs = {u.id: u for u in instance.uavs}
        return {r.uav: walk(instance, uavs[r.uav], r) for r in plan.routes}

    def report(self, instance: Instance, plan: Plan) -> list[RouteReport]:
        profits = self.route_profits(instance, plan)
        walks = self.walks(instance, plan)
        return [RouteReport(r.uav, list(r.vertices), list(walks[r.uav].arrival), walks[r.uav].length,
                            walks[r.uav].flight_time, profits[r.uav]) for r in plan.routes]

    # -- feasibility -------------------------------------------------------------------------
    def violations(self, instance: Instance, plan: Plan) -> list[str]:
        """Every rule of this formulation that ``plan`` breaks (empty list = feasible)."""
        out: list[str] = []
        uavs = {u.id: u for u in instance.uavs}
        given = [r.uav for r in plan.routes]
        for uid in uavs:
            if uid not in given:
                out.append(f"UAV {uid!r} has no route")
        for uid, n in Counter(given).items():
            if n > 1:
                out.append(f"UAV {uid!r} has {n} routes")
        pair_use: Counter = Counter()
        vertex_use: dict[int, list[str]] = {}
        depots = {u.start for u in instance.uavs} | {u.end for u in instance.uavs}
        net = instance.network
        for r in plan.routes:
            u = uavs.get(r.uav)
            if u is None:
                out.append(f"route for unknown UAV {r.uav!r}")
                continue
            vs = r.vertices
            if not vs:
                out.append(f"UAV {u.id!r}: empty route")
                continue
            unknown = [v for v in vs if v not in net.node_by_id]
            if unknown:
                out.append(f"UAV {u.id!r}: unknown vertex {unknown[0]}")
                continue
            if vs[0] != u.start:
                out.append(f"UAV {u.id!r}: route starts at {vs[0]}, not at its start vertex {u.start}")
            if vs[-1] != u.end:
                out.append(f"UAV {u.id!r}: route ends at {vs[-1]}, not at its end vertex {u.end}")
            if len(vs) == 1 and u.start != u.end:
                out.append(f"UAV {u.id!r}: must leave its start vertex {u.start} (eq. 2)")
            inner = vs[:-1] if (len(vs) > 1 and vs[0] == vs[-1] == u.start == u.end) else vs
            dup = [v for v, n in Counter(inner).items() if n > 1]
            if dup:
                out.append(f"UAV {u.id!r}: vertex {dup[0]} visited twice in one flight (eq. 7)")
            missing = [(a, b) for a, b in r.arcs if net.edge_index(a, b) is None]
            if missing:
                out.append(f"UAV {u.id!r}: no edge {missing[0][0]}->{missing[0][1]} in the network")
                continue
            w = walk(instance, u, r)
            if w.flight_time > u.budget * (1 + BUDGET_TOL):
                out.append(f"UAV {u.id!r}: flight time {w.flight_time:.3f} s exceeds budget "
                           f"{u.budget:.3f} s (eq. 8)")
            for k in w.edges:
                pair_use[net.pair_id[k]] += 1
            for v in set(vs):
                if v not in depots:
                    vertex_use.setdefault(v, []).append(u.id)
        if self.pair_once:
            for p, n in sorted(pair_use.items()):
                if n > 1:
                    e = net.edges[p]
                    out.append(f"edge {{{e.tail},{e.head}}} traversed {n} times (eq. 5 allows once)")
        if self.vertex_once:
            for v, who in sorted(vertex_use.items()):
                if len(who) > 1:
                    out.append(f"vertex {v} visited by {len(who)} UAVs {who} (each vertex at most once)")
        return out

    # -- reference MILP ----------------------------------------------------------------------
    def build_pyomo(self, instance: Instance, variant: str = "as-written") -> pyo.ConcreteModel:
        """The reference MILP in Pyomo, one named constraint block per paper equation."""
        raise NotImplementedError(f"formulation {self.name!r} has no Pyomo model")

    def plan_from_pyomo(self, instance: Instance, model: pyo.ConcreteModel) -> Plan:
        """Read the routes out of a solved reference model."""
        raise NotImplementedError(f"formulation {self.name!r} has no Pyomo model")
