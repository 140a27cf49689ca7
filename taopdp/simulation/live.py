"""A live libsumo session for the closed loop: step to a time, read edge flows and bus positions.

:class:`LiveSession` runs the recording run's simulation (:mod:`taopdp.simulation.runner`: the same
network, trips, route mix, SUMO options and insertion schedule) in segments that the caller opens,
steps and closes, so that a monitoring run can act between steps:

* :meth:`LiveSession.open` starts SUMO for ``[begin, end)`` (fresh, or from a saved state) with the
  trips departing in it in a route file, exactly as :func:`~taopdp.simulation.runner.run_simulation`
  does (:func:`~taopdp.simulation.runner.write_route_file`, ``--route-files``; the trips of earlier
  segments that are still waiting come with the state, so none is inserted twice), and inserts the
  GV buses (:mod:`taopdp.simulation.buses`) when their departure falls in the segment;
* :meth:`LiveSession.step_to` advances one 1-s step at a time and counts, per edge, the vehicles
  that appear on it (entered from another edge or inserted on it): the recording run's **flow**
  ``entered + departed`` of each 10-minute interval (a step ending at ``t`` belongs to the interval
  containing ``t − 1``; the count of an interval is final once the simulation has passed its end);
* it records every bus's arrival at and departure from the head vertex of each route edge
  (:attr:`LiveSession.passages`), and applies forced delays (a bus held at speed 0);
* a GV bus whose stop is over but that SUMO does not let back onto the lane is let into the traffic
  (:data:`EGRESS_WAIT`);
* :meth:`LiveSession.close` saves the state (``--save-state.rng``, 17 digits, as the recording
  run) and closes SUMO. The session's own bookkeeping (:meth:`LiveSession.to_dict`) goes into the
  caller's checkpoint beside the state file.

A segment is always run as open → steps → save → close, also without interruption, so a resumed
run executes exactly the code path of an uninterrupted one. Only one libsumo simulation can run per
process, and only one may start from scratch: libsumo keeps counting its random-number draws across
a close and a fresh start in the same process (measured: the saved ``rngState`` of an identical
first segment differs when another run preceded it), so a later resume from such a state would not
be exact. :meth:`LiveSession.open` refuses a second fresh start.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from taopdp.simulation.assignment import VTYPE_XML
from taopdp.simulation.buses import BUS_VTYPE, BusLine, bus_additional_xml
from taopdp.simulation.runner import INTERVAL, Prepared, RunConfig, prepare, sumo_options, write_route_file
from taopdp.simulation.sumo_env import SimulationError, binary, import_libsumo

#: Simulations started from scratch in this process (one is allowed: see LiveSession.open).
_FRESH_STARTS = 0

#: Edge speeds for the travel-time prediction: sampled every SPEED_SAMPLE s, averaged over
#: SPEED_WINDOW s, floored at MIN_SPEED m/s.
SPEED_SAMPLE = 10
SPEED_WINDOW = 180
MIN_SPEED = 1.0
#: Stop flag of the GV stops: the bus waits off the lane (44 of Sioux Falls' 76 edges have one lane; a
#: GV waiting up to a whole leg at its rendezvous would block the road behind it).
PARKING = 1  # libsumo.constants.STOP_PARKING
#: A parked vehicle returns to its lane only into a gap that no follower must brake for
#: (``MSVehicleTransfer::checkInsertions`` → ``MSLane::isInsertionSuccess`` at speed 0). A GV stops at the
#: end of the edge, at the stop line, where every red phase leaves a car standing and a queue discharges
#: bumper to bumper: behind a queue the bus never gets back (SUMO issues #6208, #10631: no courtesy for
#: parking egress). A GV bus whose stop has been over for EGRESS_WAIT s (its ``until`` and dwell passed)
#: is let in: moved onto the start of its next route edge, as the bus a driver lets out of the stop to cross
#: at the head of the queue, once its link is green and the junction and that edge's start are free.
#: 120 s is longer than a signal cycle of the Sioux Falls network (about 100 s): SUMO's own egress had a
#: whole cycle to find a gap (in the 24-h daily runs without forced delays every bus had left its stop
#: edge within 79 s of the stop's end, so those runs are unchanged).
EGRESS_WAIT = 120.0
#: Link states in which a let-in bus crosses: green, green without priority, major road, signal off.
GO_STATES = frozenset("GgMO")
#: Format of :meth:`LiveSession.to_dict` (a checkpoint of another format is not resumed: its run would not
#: continue as it began). 2: GV stops off the lane, buses let back into the traffic (2026-12-15).
SESSION_FORMAT = 2


@dataclass(frozen=True)
class BusDelay:
    """A forced delay: the bus of ``uav`` is held at speed 0 from simulation time ``begin`` for
    ``duration`` seconds (a stopped bus, an incident)."""

    uav: str
    begin: float
    duration: float

    def to_dict(self) -> dict:
        return {"uav": self.uav, "begin": self.begin, "duration": self.duration}


@dataclass(frozen=True)
class BusSnapshot:
    """Where a bus is now, with SUMO's current travel-time estimates ahead of it.

    Attributes
    ----------
    time
        Simulation time (s).
    route_index
        Index of the route edge the bus is on (or about to enter from a junction); ``-1`` before it
        departed, ``len(route)`` after it arrived.
    remaining
        Predicted time to the end of the current edge (s): remaining length / the edge's speed, or
        the bus's own mean speed if lower and it has driven a whole speed window without a stop (a
        bus held on a multi-lane edge while the traffic passes it).
    stopped
        The bus is at a stop at the end of edge ``route_index`` (its head vertex is reached).
    edge_times
        ``{route index: predicted traversal time}`` for the edges after the current one up to the
        requested index (``edge.getTraveltime``: length / mean speed of the vehicles on it now).
    """

    time: float
    route_index: int
    remaining: float
    stopped: bool
    edge_times: dict[int, float]


class LiveSession:
    """One closed-loop simulation (see the module docstring).

    Parameters
    ----------
    config
        The recording run's inputs (network, demand, scale, seed, warm-up, route assignment; the
        work directory holds the network, the route-mix cache and the states).
    lines
        GV buses to drive, or ``None`` for *ghost* buses (no bus in SUMO: the traffic is exactly the
        recording run's).
    t0
        Simulation time of the monitoring run's start (counts are indexed from it).
    n_intervals
        Number of 10-minute intervals counted from ``t0``.
    delays
        Forced bus delays.
    """

    def __init__(self, config: RunConfig, lines: tuple[BusLine, ...] | None, *, t0: float, n_intervals: int,
                 delays: Sequence[BusDelay] = ()) -> None:
        self.config = config
        self.prep: Prepared = prepare(config)
        self.lines = lines
        self.t0 = float(t0)
        self.edges = tuple(e.id for e in self.prep.instance.network.edges)
        self.counts = np.zeros((len(self.edges), n_intervals))
        self.complete_until = 0  # intervals [0, complete_until) are final
        self.delays = tuple(delays)
        self.passages: dict[str, dict[int, list[float | None]]] = {ln.uav: {} for ln in (lines or ())}
        self.meetings: dict[str, list[list[float]]] = {}  # uav -> [[route_index, until]] of inserted stops
        self.let_in: list[list] = []  # [uav, time, route_index] of every bus let back into the traffic
        self._track: dict[str, tuple[int, bool]] = {}
        self._held: set[str] = set()
        self._ls: ModuleType | None = None  # libsumo while a segment is open
        self._routes = config.work_dir / "live_vehicles.rou.xml"  # the open segment's route file
        self._end = 0.0
        self._prev: list[set[str]] = []
        self._counting = False
        work = config.work_dir
        work.mkdir(parents=True, exist_ok=True)
        self._vtype = work / "live-vtype.add.xml"
        self._vtype.write_text(f"<additional>\n    {VTYPE_XML}\n</additional>\n")
        self._bus_add = None
        if lines:
            self._bus_add = work / "live-buses.add.xml"
            self._bus_add.write_text(bus_additional_xml(lines, self.prep.instance))
        self._line = {ln.uav: ln for ln in (lines or ())}
        # the flows are the road traffic without the GVs (a bus leaving its parking stop re-enters the lane)
        self._bus_ids = frozenset(ln.vehicle for ln in (lines or ()))
        net = self.prep.instance.network
        self._row = {e: i for i, e in enumerate(self.edges)}
        self._length = [e.length for e in net.edges]
        self._speeds: list[list[float]] = [[] for _ in self.edges]
        self._bus_speeds: dict[str, list[float]] = {ln.uav: [] for ln in (lines or ())}  # since its last stop
        self._added: dict[str, int] = {}  # scheduled stops given to SUMO so far, per bus
        # per stop: the last earlier route index with the same edge (-1: none); see _give_stops
        self._add_after = {ln.uav: [max((j for j in range(s.route_index) if ln.edges[j] == ln.edges[s.route_index]),
                                        default=-1) for s in ln.stops] for ln in (lines or ())}

    # -- segments --------------------------------------------------------------------------------

    @property
    def running(self) -> bool:
        return self._ls is not None

    @property
    def _sumo(self) -> ModuleType:
        """libsumo of the open segment (:class:`SimulationError` if none is open)."""
        if self._ls is None:
            raise SimulationError("live session: no segment is open")
        return self._ls

    def open(self, begin: float, end: float, state: Path | None) -> None:
        """Start SUMO for ``[begin, end)`` (from ``state`` if given) and insert its trips and buses."""
        global _FRESH_STARTS
        if state is None:
            _FRESH_STARTS += 1
            if _FRESH_STARTS > 1:
                raise SimulationError("a second simulation started from scratch in this process: SUMO does not "
                                      "reset its random-number state on a second start, so saved states would "
                                      "not resume exactly; run one live run per process")
        ls = import_libsumo()
        add = [str(self._vtype.resolve())] + ([str(self._bus_add.resolve())] if self._bus_add else [])
        tag = f"{int(begin):07d}"
        # the segment's trips (and the route mix) as the recording run loads them: a route file, whose
        # vehicles draw their speed factor from SUMO's route-parsing generator (the buses, added
        # through libsumo, have no speed deviation and draw none)
        self._routes = self.config.work_dir / f"live_vehicles_{tag}.rou.xml"
        write_route_file(self.prep, begin, end, self._routes)
        opts = sumo_options(self.prep, begin=begin, end=end, additional=add,
                            log_file=self.config.work_dir / f"live_{tag}.log", state=state)
        opts += ["--route-files", str(self._routes.resolve())]
        try:
            ls.start([binary("sumo")] + opts)
        except ls.TraCIException as exc:
            self._routes.unlink(missing_ok=True)
            raise SimulationError(f"SUMO failed to start: {exc}") from None
        self._ls, self._end = ls, float(end)
        self._counting = end > self.t0 + 1e-6
        if self._counting:
            for e in self.edges:
                ls.edge.subscribe(e, [ls.constants.LAST_STEP_VEHICLE_ID_LIST])
            # vehicles restored from the state are on their edge already: not "entered"
            self._prev = [set(ls.edge.getLastStepVehicleIDs(e)) for e in self.edges]
        for line in self.lines or ():
            if begin - 1e-6 <= line.depart < end - 1e-6 and line.vehicle not in known_vehicles(ls):
                self._add_bus(line)
        for d in self.delays:  # a delay in force when the segment starts (a speed set is not in the state)
            if d.begin <= begin < d.begin + d.duration and d.uav in self._line:
                self._hold(d.uav, True)

    def _add_bus(self, line: BusLine) -> None:
        ls = self._sumo
        rid = f"route.{line.vehicle}"
        if rid not in set(ls.route.getIDList()):
            ls.route.add(rid, list(line.edges))
        ls.vehicle.add(line.vehicle, rid, typeID=BUS_VTYPE, depart=f"{line.depart:.2f}", departPos="0",
                       departSpeed="0", departLane="0")
        self._added[line.uav] = 0
        self._give_stops(line.uav, 0)

    def _give_stops(self, uav: str, idx: int) -> None:
        """Give the bus (in order) every scheduled stop whose edge has no occurrence left between the
        bus (route index ``idx``) and the stop: SUMO resolves a stop to the first occurrence of its
        edge ahead of the vehicle, and the looping lines pass their stop edges more than once."""
        line = self._line[uav]
        k = self._added.get(uav, len(line.stops))
        after = self._add_after[uav]
        while k < len(line.stops) and after[k] < idx:
            s = line.stops[k]
            self._sumo.vehicle.setBusStop(line.vehicle, s.stop_id, duration=line.dwell, until=s.until,
                                          flags=PARKING)
            k += 1
        self._added[uav] = k

    def step_to(self, t: float) -> None:
        """Advance the simulation to time ``t`` (≤ the segment end) in 1-s steps."""
        ls = self._ls
        if ls is None:
            raise SimulationError("live session: no segment is open")
        if t > self._end + 1e-6:
            raise SimulationError(f"live session: cannot step to {t:g} s past the segment end {self._end:g} s")
        const = ls.constants.LAST_STEP_VEHICLE_ID_LIST
        now = ls.simulation.getTime()
        while now < t - 1e-6:
            for d in self.delays:
                if d.uav in self._line:
                    if abs(now - d.begin) < 0.5:
                        self._hold(d.uav, True)
                    elif abs(now - (d.begin + d.duration)) < 0.5:
                        self._hold(d.uav, False)
            ls.simulationStep()
            now = ls.simulation.getTime()
            if self._counting and now > self.t0 + 1e-6:
                n = int(math.floor((now - 1.0 - self.t0) / INTERVAL + 1e-9))
                res = ls.edge.getAllSubscriptionResults()
                col = self.counts[:, n] if n < self.counts.shape[1] else None
                prev = self._prev
                for i, e in enumerate(self.edges):
                    cur = set(res[e][const])
                    if col is not None:
                        col[i] += len(cur - prev[i] - self._bus_ids)
                    prev[i] = cur
                self.complete_until = max(self.complete_until, int(math.floor((now - self.t0) / INTERVAL + 1e-9)))
            if self.lines:
                self._track_buses(now)
                if int(now) % SPEED_SAMPLE == 0:
                    self._sample_speeds()

    def close(self, save: Path | None) -> None:
        """Save the state to ``save`` (if given) and close SUMO."""
        ls = self._ls
        if ls is None:
            return
        try:
            if save is not None:
                ls.simulation.saveState(str(save))
        finally:
            ls.close()
            self._ls = None
            self._routes.unlink(missing_ok=True)

    # -- buses -----------------------------------------------------------------------------------

    def _sample_speeds(self) -> None:
        """One speed sample per edge (SUMO's mean speed of the vehicles on it; a GV parked at its stop
        is off the lane and not among them)."""
        ls = self._sumo
        n = SPEED_WINDOW // SPEED_SAMPLE
        for i, e in enumerate(self.edges):
            self._speeds[i].append(ls.edge.getLastStepMeanSpeed(e))
            if len(self._speeds[i]) > n:
                self._speeds[i].pop(0)
        running = known_vehicles(ls)
        for line in self.lines or ():
            own = self._bus_speeds[line.uav]
            tr = self._track.get(line.uav)
            if tr is None or tr[1] or line.vehicle not in running:  # at a stop (or not driving): restart
                own.clear()
                continue
            own.append(ls.vehicle.getSpeed(line.vehicle))
            if len(own) > n:
                own.pop(0)

    def travel_time(self, edge: str) -> float:
        """Predicted traversal time of ``edge`` (s): length / its mean speed over the last
        ``SPEED_WINDOW`` seconds (sampled every ``SPEED_SAMPLE`` s; SUMO's rerouting device smooths
        over 180 s the same way), at least ``MIN_SPEED``; the current travel time before any sample."""
        i = self._row[edge]
        length = self._length[i]
        v = self._speeds[i]
        if not v:
            return float(self._sumo.edge.getTraveltime(edge))
        return length / max(sum(v) / len(v), MIN_SPEED)

    def _hold(self, uav: str, on: bool) -> None:
        ls, veh = self._sumo, self._line[uav].vehicle
        if veh in known_vehicles(ls):
            ls.vehicle.setSpeed(veh, 0.0 if on else -1.0)
        (self._held.add if on else self._held.discard)(uav)

    def _track_buses(self, now: float) -> None:
        ls = self._sumo
        running = set(ls.vehicle.getIDList())
        for line in self.lines or ():
            if line.vehicle not in running:
                prev = self._track.get(line.uav)
                if prev is not None and prev[0] < len(line.edges):  # arrived at the route end
                    self._pass(line.uav, prev[0], now, now, prev[1])
                    self._track[line.uav] = (len(line.edges), False)
                continue
            idx = ls.vehicle.getRouteIndex(line.vehicle)
            stopped = bool(ls.vehicle.getStopState(line.vehicle) & 1)
            if stopped and idx + 1 < len(line.edges):
                self._let_in(line, idx, now)
            if self._added.get(line.uav, 0) < len(line.stops):
                self._give_stops(line.uav, idx)
            prev = self._track.get(line.uav, (idx, False))
            if idx != prev[0]:
                for i in range(prev[0], idx):  # edges done since the last step
                    self._pass(line.uav, i, now, now, prev[1] and i == prev[0])
            if stopped and not (prev[1] and idx == prev[0]):
                self.passages[line.uav].setdefault(idx, [now, None])
            self._track[line.uav] = (idx, stopped)

    def _let_in(self, line: BusLine, idx: int, now: float) -> None:
        """Let the bus stopped at the end of route edge ``idx`` back into the traffic if its stop has
        been over for :data:`EGRESS_WAIT` s: onto the start of edge ``idx + 1`` once its link there is
        green (:data:`GO_STATES`), the junction lane empty and the bus fits before the first vehicle.
        A bus held by a forced delay stays."""
        if line.uav in self._held:
            return
        # a lower bound of the stop's end from the session's bookkeeping (cheap: asked every step; the
        # arrival is recorded the step after SUMO's, and a held stop's until only grows)
        arrived = self.passages[line.uav].get(idx, [None])[0]
        untils = [s.until for s in line.stops if s.route_index == idx]
        untils += [m[1] for m in self.meetings.get(line.uav, []) if int(m[0]) == idx]
        if arrived is None or now < max(arrived - 1.0 + line.dwell, min(untils, default=0.0)) + EGRESS_WAIT - 1e-6:
            return
        ls, veh = self._sumo, line.vehicle
        stops = ls.vehicle.getStops(veh, 1)
        if not stops:
            return
        s = stops[0]
        if s.duration > 0 or now < max(s.until, s.arrival + line.dwell) + EGRESS_WAIT - 1e-6:
            return
        nxt, edge = line.edges[idx + 1], line.edges[idx]
        # the links into the next edge from any lane of this one (the stop is on the rightmost lane, a
        # left turn may leave from another)
        lanes = [s.lane] + [f"{edge}_{k}" for k in range(ls.edge.getLaneNumber(edge)) if f"{edge}_{k}" != s.lane]
        link = next((k for lane in lanes for k in ls.lane.getLinks(lane) if ls.lane.getEdgeID(k[0]) == nxt), None)
        if link is None or link[5] not in GO_STATES or (link[4] and ls.lane.getLastStepVehicleNumber(link[4])):
            return
        to = link[0]
        length = ls.vehicle.getLength(veh)
        room = length + ls.vehicle.getMinGap(veh)
        ahead = ls.lane.getLastStepVehicleIDs(to)
        if any(ls.vehicle.getLanePosition(x) - ls.vehicle.getLength(x) < room for x in ahead):
            return
        ls.vehicle.moveTo(veh, to, min(length, ls.lane.getLength(to)))  # ends the stop; the bus drives on
        self.let_in.append([line.uav, now, idx])

    def _pass(self, uav: str, i: int, arrive: float, depart: float, was_stopped: bool) -> None:
        rec = self.passages[uav].setdefault(i, [arrive, None])
        if rec[1] is None:
            rec[1] = depart

        if uav in self.meetings:
            self.meetings[uav] = [m for m in self.meetings[uav] if int(m[0]) != i]

    def snapshot(self, uav: str, upto: int) -> BusSnapshot:
        """Where the bus of ``uav`` is, and the current travel times of its route edges up to ``upto``."""
        ls, line = self._sumo, self._line[uav]
        now = ls.simulation.getTime()
        tr = self._track.get(uav)
        n = len(line.edges)
        if tr is None:
            idx, remaining, stopped = -1, 0.0, False
        else:
            idx, stopped = tr
            remaining = 0.0
            if idx < n and not stopped and line.vehicle in known_vehicles(ls):
                road = ls.vehicle.getRoadID(line.vehicle)
                edge = line.edges[idx]
                length = ls.lane.getLength(f"{edge}_0")
                if road == edge:
                    left = max(0.0, length - ls.vehicle.getLanePosition(line.vehicle))
                    speed = length / max(self.travel_time(edge), 1e-6)
                    own = self._bus_speeds[uav]
                    if len(own) == SPEED_WINDOW // SPEED_SAMPLE:
                        speed = min(speed, max(sum(own) / len(own), MIN_SPEED))
                    remaining = left / speed
                elif not road.startswith(":"):  # not yet on its first edge
                    remaining = self.travel_time(edge)
                # on a junction after edge idx: its head vertex is reached (remaining 0)
        times = {i: self.travel_time(line.edges[i]) for i in range(max(idx + 1, 0), min(upto + 1, n))}
        return BusSnapshot(now, idx, remaining, stopped, times)

    def set_meeting(self, uav: str, route_index: int, until: float) -> None:
        """Make the bus of ``uav`` stop at the end of route edge ``route_index`` until ``until`` (the
        end of the flight whose rendezvous moved off the timetable). An inserted meeting stop of the
        same flight (same ``until``) is removed first; a target that is a scheduled stop needs no
        inserted stop. Meetings of earlier flights the bus has not reached yet stay. If the bus stands
        at that stop already (one it reached and has not left), that stop is held until ``until``: a
        stop cannot be inserted before the one a vehicle has reached."""
        ls, line = self._sumo, self._line[uav]
        veh = line.vehicle
        scheduled = {s.route_index for s in line.stops}
        mine = self.meetings.setdefault(uav, [])
        at, stopped = self._track.get(uav, (-1, False))
        here = stopped and at == route_index
        for m in [m for m in mine if abs(m[1] - until) < 1e-6 and not (here and int(m[0]) == route_index)]:
            ls.vehicle.replaceStop(veh, sorted(self._pending_stops(uav)).index(int(m[0])), "")
            mine.remove(m)
        if here:
            self._hold_stop(uav, route_index, until)
            return
        if route_index in scheduled:
            return
        k = sum(1 for r in self._pending_stops(uav) if r < route_index)
        edge = line.edges[route_index]
        length = ls.lane.getLength(f"{edge}_0")
        try:
            ls.vehicle.insertStop(veh, k, edge, pos=max(0.1, length - 1.0), laneIndex=0, duration=line.dwell,
                                  until=until, flags=PARKING)
        except ls.TraCIException as exc:
            raise SimulationError(f"t={ls.simulation.getTime():g} s: the bus of {uav} cannot take the new "
                                  f"rendezvous on edge {edge}: {exc}") from None
        mine.append([route_index, until])

    def _hold_stop(self, uav: str, route_index: int, until: float) -> None:
        """Keep the bus at the stop it stands at (end of route edge ``route_index``) until ``until``:
        SUMO applies ``until`` when a stop is reached, so a reached stop gets the time left as its
        remaining duration (``setStop`` / ``setBusStop`` on the same place modify that stop)."""
        ls, line = self._sumo, self._line[uav]
        veh = line.vehicle
        s = ls.vehicle.getStops(veh, 1)[0]
        left = max(until - ls.simulation.getTime(), s.duration, 0.0)
        if s.stoppingPlaceID:
            ls.vehicle.setBusStop(veh, s.stoppingPlaceID, duration=left, until=until, flags=s.stopFlags)
        else:
            ls.vehicle.setStop(veh, line.edges[route_index], pos=s.endPos, laneIndex=int(s.lane.rsplit("_", 1)[1]),
                               duration=left, flags=s.stopFlags, startPos=s.startPos, until=until)
        for m in self.meetings.get(uav, []):
            if int(m[0]) == route_index:
                m[1] = until

    def _pending_stops(self, uav: str) -> list[int]:
        """Route indices of the scheduled stops the bus has not left yet."""
        line = self._line[uav]
        done = self.passages[uav]
        given = line.stops[: self._added.get(uav, 0)]
        left = [s.route_index for s in given if not (s.route_index in done and done[s.route_index][1] is not None)]
        return sorted(left + [int(m[0]) for m in self.meetings.get(uav, [])])

    # -- flows -----------------------------------------------------------------------------------

    def provisional(self, n_from: int) -> np.ndarray:
        """``(E,)`` flow estimate for an interval ``>= n_from`` that is not complete: the current
        interval's count so far scaled to 10 minutes (the last complete interval's if it has just
        begun)."""
        now = self._ls.simulation.getTime() if self._ls is not None else self.t0
        n = int(math.floor((now - self.t0) / INTERVAL + 1e-9))
        elapsed = now - self.t0 - n * INTERVAL
        if elapsed >= 1.0 and n < self.counts.shape[1]:
            return self.counts[:, n] * (INTERVAL / elapsed)
        return self.counts[:, n - 1].copy() if n >= 1 else np.zeros(len(self.edges))

    # -- checkpoint ------------------------------------------------------------------------------

    def to_dict(self) -> dict:
        """The session's bookkeeping besides the SUMO state (for the run checkpoint)."""
        return {"format": SESSION_FORMAT,
                "passages": {u: {str(i): v for i, v in p.items()} for u, p in self.passages.items()},
                "meetings": self.meetings, "let_in": self.let_in, "track": {u: list(v) for u, v in self._track.items()},
                "held": sorted(self._held), "complete_until": self.complete_until, "speeds": self._speeds,
                "bus_speeds": self._bus_speeds, "added": self._added}

    def restore(self, d: dict, counts: np.ndarray) -> None:
        """Undo :meth:`to_dict` (and the counts so far) after loading a state."""
        self.passages = {u: {int(i): list(v) for i, v in p.items()} for u, p in d["passages"].items()}
        self.meetings = {u: [list(m) for m in v] for u, v in d["meetings"].items()}
        self.let_in = [list(x) for x in d["let_in"]]
        self._track = {u: (int(v[0]), bool(v[1])) for u, v in d["track"].items()}
        self._held = set(d["held"])
        self.complete_until = int(d["complete_until"])
        self._speeds = [list(v) for v in d["speeds"]]
        self._bus_speeds = {u: list(v) for u, v in d["bus_speeds"].items()}
        self._added = {u: int(k) for u, k in d["added"].items()}
        self.counts[:, : counts.shape[1]] = counts


def known_vehicles(ls) -> set[str]:
    """Vehicles SUMO knows now (running)."""
    return set(ls.vehicle.getIDList())
