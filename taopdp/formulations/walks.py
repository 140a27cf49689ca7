"""Routes walked along the network: the times every objective term and rule is computed from.

Times come from the route, never from a solver's ``a``/``z`` values (DESIGN §4): the arrival time
at each vertex is the sum of ``length / speed`` of the edges flown so far, in route order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from taopdp.instance import UAV, Instance
    from taopdp.plan import Plan, Route


@dataclass(frozen=True)
class Walk:
    """A route walked along the network: its vertices, edge positions and arrival times."""

    vertices: tuple[int, ...]
    edges: tuple[int, ...]
    arrival: tuple[float, ...]   # arrival[0] = 0 at the start vertex, one per vertex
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
    return Walk(tuple(route.vertices), tuple(edges), tuple(arrival), length)


def walk_plan(instance: Instance, plan: Plan) -> dict[str, Walk]:
    """Walk every route of ``plan`` (UAV id -> walk), in the plan's order."""
    uavs = {u.id: u for u in instance.uavs}
    return {r.uav: walk(instance, uavs[r.uav], r) for r in plan.routes}
