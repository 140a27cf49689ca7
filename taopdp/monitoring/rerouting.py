"""Dynamic rerouting: a rendezvous change at time τ splits the current flight (DESIGN §4).

At τ every UAV is on an edge or at a vertex. It completes its current edge and restarts from the
vertex it reaches next (at ``τ_k ≥ τ``; a UAV that already reached its end vertex restarts there
at ``τ``). The flown part ``[flight start, τ]`` is executed and counts as a flight for the weight
update; then every UAV is re-planned from its restart vertex with the remaining budget
``budget − (τ_k − leg start)`` to its (possibly new) rendezvous.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RendezvousChange:
    """ "The rendezvous of ``uav`` becomes ``vertex``", announced at ``time`` (s since run start).

    The new rendezvous replaces the end vertex of the flight that is in progress at ``time``;
    later flights follow the GV schedule again.
    """

    time: float
    uav: str
    vertex: int

    def to_dict(self) -> dict:
        return {"time": self.time, "uav": self.uav, "vertex": self.vertex}


@dataclass(frozen=True)
class Cut:
    """Where one UAV's route is cut at the event time."""

    flown: tuple[int, ...]  # vertices actually flown (prefix up to the restart vertex)
    restart: int  # vertex the UAV re-plans from
    restart_time: float  # τ_k, absolute run time at which it is there


def cut_route(vertices: tuple[int, ...], arrival: tuple[float, ...], depart: float, tau: float) -> Cut:
    """Cut a route flown from absolute time ``depart`` with relative ``arrival`` times at ``tau``.

    The UAV keeps flying until the first vertex it reaches at or after ``tau``.
    """
    if tau <= depart:  # not yet departed (waits at its start vertex)
        return Cut((vertices[0],), vertices[0], depart)
    for i, a in enumerate(arrival):
        if depart + a >= tau:
            return Cut(tuple(vertices[: i + 1]), vertices[i], depart + a)
    return Cut(tuple(vertices), vertices[-1], tau)  # already at its end vertex, waiting
