"""Fly one plan: Algorithm 2, Step 1's execution in time, as a pure function.

Traversing ``(i, j)``, finished at time ``z`` (walked along the route: DESIGN §4, times come from
the route), observes ``(i, j)`` and ``(j, i)`` at ``z``. A rendezvous change at ``τ`` cuts every
route at the vertex the UAV reaches next (:func:`~taopdp.monitoring.rerouting.cut_route`). Other
sensors' observations due in the flight are appended after the UAVs'. Nothing is mutated: the
caller applies :attr:`FlownFlight.observations` to the monitoring state.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from taopdp.formulations.base import walk
from taopdp.instance import Instance
from taopdp.monitoring.rerouting import RendezvousChange, cut_route
from taopdp.monitoring.scenario import ExternalObservation
from taopdp.monitoring.state import Observation
from taopdp.monitoring.tasks import UavTask
from taopdp.plan import Plan


@dataclass(frozen=True)
class FlownFlight:
    """What one flight flew and observed.

    Attributes
    ----------
    flown
        Vertices each UAV actually flew (the whole route, or the prefix up to its restart vertex).
    observations
        In order: each UAV's traversed edges and their reverses, then the other sensors'.
    restarts
        After a rendezvous change: each UAV's restart vertex and the time it is there.
    """

    flown: dict[str, list[int]]
    observations: tuple[Observation, ...]
    restarts: dict[str, tuple[int, float]]

    def observed_edges(self) -> list[int]:
        """Positions of the edges observed, sorted, each once."""
        return sorted({ob.edge for ob in self.observations})


def fly(
    instance: Instance,
    tasks: Sequence[UavTask],
    plan: Plan,
    change: RendezvousChange | None = None,
    external: Sequence[ExternalObservation] = (),
) -> FlownFlight:
    """Execute ``plan`` of the flight ``instance`` (from :func:`~taopdp.monitoring.tasks.flight_instance`).

    Parameters
    ----------
    tasks
        The UAVs' tasks (their departure times place the walk in run time).
    change
        A rendezvous change inside the flight: the routes are flown up to it.
    external
        Observations of other sensors during the flight.
    """
    net = instance.network
    reverse = net.reverse
    uavs = {u.id: u for u in instance.uavs}
    flown: dict[str, list[int]] = {}
    restarts: dict[str, tuple[int, float]] = {}
    obs: list[Observation] = []
    for task in tasks:
        route = plan.route(task.id)
        wk = walk(instance, uavs[task.id], route)
        if change:
            cut = cut_route(route.vertices, wk.arrival, task.depart, change.time)
            vs = cut.flown
            restarts[task.id] = (cut.restart, cut.restart_time)
        else:
            vs = route.vertices
        flown[task.id] = list(vs)
        for j in range(len(vs) - 1):
            k = wk.edges[j]
            t_obs = task.depart + wk.arrival[j + 1]
            for e in (k, reverse[k]):
                if e is not None:
                    obs.append(Observation(e, t_obs))
    obs.extend(Observation(net.edge_by_id[o.edge], o.time) for o in external)
    return FlownFlight(flown, tuple(obs), restarts)
