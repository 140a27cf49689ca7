"""Rendezvous predictors: where will a UAV's GV be at the end of the current flight?

The paper's discussion ("Incorporating GV Operation Uncertainties") asks the framework to predict
where each GV will be at the end of a flight and to reroute when that prediction changes. A
predictor answers, at any moment of leg ``h``, with a :class:`Target`: a vertex on the bus's route
(and the position on the route, so that the bus's actual arrival there can be measured).

``timetable``
    Today's behaviour: the scheduled rendezvous ``cycle[h + 1]``, whatever the bus does.
``live``
    From the bus's live position and predicted travel times (length / mean speed of the vehicles
    on each edge over the last 3 minutes, :meth:`LiveSession.travel_time`; on the bus's current edge
    its own mean speed if lower, once it has driven 3 minutes since its last stop: a held bus;
    scheduled stops ahead add ``max(dwell, until − arrival)``): the furthest vertex of the route, up
    to the leg's scheduled stop, that the bus is predicted to reach by the end of the flight; if it
    reaches none, the next vertex ahead of it. Hysteresis (``tolerance`` s) keeps the current target while the bus is
    predicted there by ``t_end + tolerance`` and no further vertex by ``t_end − tolerance``.

Add a predictor: a class with ``name`` and ``predict`` (the :class:`RendezvousPredictor` protocol)
and one line in :data:`PREDICTORS`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from taopdp.errors import TaopdpError
from taopdp.simulation.buses import BusLine
from taopdp.simulation.live import BusSnapshot


class PredictorError(TaopdpError):
    """Unknown predictor, bad parameters, or a predictor that needs live buses."""


@dataclass(frozen=True)
class Target:
    """A rendezvous: ``vertex``, at the end of route edge ``route_index`` of the bus."""

    vertex: int
    route_index: int

    def to_dict(self) -> dict:
        return {"vertex": self.vertex, "route_index": self.route_index}


@runtime_checkable
class RendezvousPredictor(Protocol):
    """Where the GV of ``line`` will be at the end of leg ``leg``.

    ``now`` is simulation time, ``current`` the target in force (``None`` at the leg start) and
    ``snapshot(upto)`` the bus's live state with travel times up to route index ``upto`` (``None``
    for ghost buses).
    """

    name: str
    needs_bus: bool

    def predict(self, line: BusLine, leg: int, now: float, current: Target | None,
                snapshot: Callable[[int], BusSnapshot] | None) -> Target: ...


class TimetablePredictor:
    """The scheduled rendezvous (the GV keeps its timetable)."""

    name = "timetable"
    needs_bus = False

    def predict(self, line, leg, now, current, snapshot) -> Target:
        stop = line.stop_of_leg(leg)
        return Target(stop.vertex, stop.route_index)

    def params(self) -> dict:
        return {}


class LivePredictor:
    """The vertex the bus is predicted to reach by the end of the flight (module docstring)."""

    name = "live"
    needs_bus = True

    def __init__(self, tolerance: float = 120.0) -> None:
        if not (tolerance >= 0):
            raise PredictorError(f"live predictor: tolerance must be >= 0 s, got {tolerance!r}")
        self.tolerance = float(tolerance)

    def params(self) -> dict:
        return {"tolerance": self.tolerance}

    def arrivals(self, line: BusLine, leg: int, snap: BusSnapshot) -> dict[int, float]:
        """Predicted arrival (simulation s) at the head vertex of each route edge ahead of the bus,
        up to the leg's scheduled stop."""
        stop = line.stop_of_leg(leg)
        until = {s.route_index: s.until for s in line.stops}
        idx = snap.route_index
        if idx >= len(line.edges):
            return {}
        if idx < 0:  # not departed yet
            t, first = max(snap.time, line.depart), 0
            t += snap.edge_times.get(0, 0.0)
        else:
            t, first = snap.time + snap.remaining, idx
        out: dict[int, float] = {}
        for i in range(first, stop.route_index + 1):
            if i > first:
                t += snap.edge_times.get(i, 0.0)
            out[i] = t
            if i in until and i < stop.route_index:  # an earlier leg's stop still ahead: dwell
                t = max(t + line.dwell, until[i])
        return out

    def predict(self, line, leg, now, current, snapshot) -> Target:
        stop = line.stop_of_leg(leg)
        if snapshot is None:
            raise PredictorError("the live predictor needs buses in the simulation (not ghost buses)")
        snap = snapshot(stop.route_index)
        arr = self.arrivals(line, leg, snap)
        if not arr:
            return Target(stop.vertex, stop.route_index)
        t_end, tol = stop.until, self.tolerance
        if current is not None and current.route_index in arr:
            further = [i for i in arr if i > current.route_index and arr[i] <= t_end - tol]
            if arr[current.route_index] <= t_end + tol and not further:
                return current
        reachable = [i for i in arr if arr[i] <= t_end]
        i = max(reachable) if reachable else min(arr)
        return Target(line.heads[i], i)


#: Registered predictors: name -> class.
PREDICTORS: dict[str, type] = {"timetable": TimetablePredictor, "live": LivePredictor}


def get_predictor(spec: str | RendezvousPredictor, **params) -> RendezvousPredictor:
    """A predictor object from its name (``timetable``, ``live``) and parameters, or the object."""
    if not isinstance(spec, str):
        return spec
    cls = PREDICTORS.get(spec)
    if cls is None:
        raise PredictorError(f"unknown rendezvous predictor {spec!r}; choose from {', '.join(PREDICTORS)}")
    try:
        return cls(**params)
    except TypeError as exc:
        raise PredictorError(f"predictor {spec!r}: bad parameters ({exc})") from None
