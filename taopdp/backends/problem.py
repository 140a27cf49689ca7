"""Problem data every backend receives: the instance, the declaration and per-UAV bounds.

Built once per solve by :meth:`taopdp.backends.base.Backend.solve` and handed to the backend
(as PyVRP's ``ProblemData``), so that shortest times (:func:`taopdp.graph.shortest_times`),
reachability within the budget and the pair values are computed in one place. Everything here is
frozen.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

from taopdp.formulations.base import BUDGET_TOL
from taopdp.graph import shortest_times

if TYPE_CHECKING:
    from taopdp.formulations.model import Declaration
    from taopdp.instance import UAV, Instance
    from taopdp.network import RoadNetwork

#: Relative slack on *pruning* tests only: shortest-path sums add times in another order than a
#: route does, so a bound may exceed the route's own sum by float noise.
PRUNE_SLACK = 1e-9


@dataclass(frozen=True)
class UavBounds:
    """What the budget leaves open to one UAV.

    Attributes
    ----------
    uav
        The UAV (start s, end e, speed, budget T).
    limit
        The verifier's flight-time limit ``T (1 + BUDGET_TOL)`` (eq. 8).
    prune
        ``limit`` widened by :data:`PRUNE_SLACK`, for tests on shortest-path sums.
    from_start, to_end
        Shortest flight time from s to each vertex / from each vertex to e (reachable ones only).
    live
        Vertices on some budget-feasible route (``from_start + to_end <= prune``), network order.
    usable
        Edge positions that can lie on a budget-feasible route: both ends live, none into s and
        none out of e unless s = e (closed tour), ``from_start[tail] + t + to_end[head] <= prune``.
    """

    uav: UAV
    limit: float
    prune: float
    from_start: Mapping[int, float]
    to_end: Mapping[int, float]
    live: tuple[int, ...]
    usable: tuple[int, ...]

    @property
    def closed(self) -> bool:
        """Start equals end: the route is a closed tour (or the stay route ``(s,)``)."""
        return self.uav.start == self.uav.end

    @property
    def feasible(self) -> bool:
        """Some route exists: a closed tour may stay; an open one needs s -> e within the budget."""
        return self.closed or self.to_end.get(self.uav.start, math.inf) <= self.limit

    @classmethod
    def build(cls, net: RoadNetwork, uav: UAV,
              times: dict[tuple[int, float, bool], Mapping[int, float]] | None = None) -> UavBounds:
        """Bounds of ``uav``; ``times`` caches shortest times by (vertex, speed, reverse), so
        UAVs that share a start, an end or a speed share one Dijkstra run (never mutated)."""
        s, e = uav.start, uav.end
        limit = uav.budget * (1 + BUDGET_TOL)
        prune = limit * (1 + PRUNE_SLACK)
        cache = {} if times is None else times

        def timed(v: int, reverse: bool) -> Mapping[int, float]:
            key = (v, uav.speed, reverse)
            if key not in cache:
                cache[key] = shortest_times(net, uav.speed, v, reverse=reverse)
            return cache[key]

        to_end = timed(e, True)
        from_start = timed(s, False)
        inf = math.inf
        live = tuple(v for v in net.node_ids if from_start.get(v, inf) + to_end.get(v, inf) <= prune)
        alive = set(live)
        closed = s == e
        usable = []
        for k, ed in enumerate(net.edges):
            if ed.tail not in alive or ed.head not in alive:
                continue
            if not closed and (ed.head == s or ed.tail == e):
                continue
            if from_start[ed.tail] + ed.length / uav.speed + to_end[ed.head] > prune:
                continue
            usable.append(k)
        return cls(uav, limit, prune, from_start, to_end, live, tuple(usable))


@dataclass(frozen=True)
class ProblemData:
    """Instance + declaration + per-UAV bounds, shared by all backends for one solve.

    ``pair_index[k]`` numbers the undirected pair of edge ``k`` compactly (0 .. n_pairs − 1, in
    order of first appearance); ``pair_rep[p]`` is the first edge of pair ``p``.
    """

    instance: Instance
    declaration: Declaration
    uavs: tuple[UavBounds, ...]

    @classmethod
    def build(cls, instance: Instance, declaration: Declaration) -> ProblemData:
        net = instance.network
        times: dict[tuple[int, float, bool], Mapping[int, float]] = {}
        return cls(instance, declaration, tuple(UavBounds.build(net, u, times) for u in instance.uavs))

    @cached_property
    def _pairs(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        first: dict[int, int] = {}
        for pid in self.instance.network.pair_id:
            first.setdefault(pid, len(first))
        index = tuple(first[pid] for pid in self.instance.network.pair_id)
        return index, tuple(first)

    @property
    def pair_index(self) -> tuple[int, ...]:
        return self._pairs[0]

    @property
    def pair_rep(self) -> tuple[int, ...]:
        return self._pairs[1]

    @property
    def n_pairs(self) -> int:
        return len(self.pair_rep)

    @property
    def pair_weights(self) -> tuple[float, ...]:
        """``w_ij + w_ji`` per edge (see :attr:`taopdp.instance.Instance.pair_weights`)."""
        return self.instance.pair_weights

    @property
    def pair_decays(self) -> tuple[float, ...]:
        """``d_ij + d_ji`` per edge."""
        return self.instance.pair_decays

    @property
    def depots(self) -> frozenset[int]:
        return self.instance.depots

    def bounds(self, uav_id: str) -> UavBounds:
        for b in self.uavs:
            if b.uav.id == uav_id:
                return b
        raise KeyError(uav_id)
