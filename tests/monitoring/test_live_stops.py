"""A GV bus at its stops in the live session (issue 12): a new rendezvous where the bus stands, a
bus that SUMO does not let back onto a queued lane, old checkpoints.

The defect these tests pin down: with uav1's bus held 1300 s on the one-lane edge 20-19 (the brief's
``--bus-delay uav1:2100:1300`` on the docs/live.md settings), a queue formed behind it; the bus then
parked for its meeting at the end of 20-19, and SUMO never let it back onto the lane (a parked
vehicle re-enters only into a gap no follower must brake for, and the queue at the stop line left
none), so the next leg's rendezvous on the same edge could not be inserted before the stop it stood
at: ``error: ... cannot insert stop before the currently reached stop`` (exit 2) at t = 7080 s.
The fast tests check the calls LiveSession makes to a stand-in for libsumo; the slow one runs that
command.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from taopdp.instance import load_instance
from taopdp.monitoring.errors import RunError
from taopdp.monitoring.live_driver import _restore
from taopdp.simulation.buses import bus_lines
from taopdp.simulation.live import EGRESS_WAIT, SESSION_FORMAT, LiveSession
from taopdp.simulation.sumo_env import sumo_environ

ROOT = Path(__file__).resolve().parents[2]
SIOUX_GV = ROOT / "instances" / "sioux-gv.json"


@pytest.fixture(scope="module")
def line():
    return bus_lines(load_instance(SIOUX_GV), t0=0.0, legs=2, dwell=30.0)[0]   # uav1: 4 -> 22 -> 6


class FakeSumo:
    """The libsumo calls of LiveSession's stop handling, recorded; one reached stop of the bus."""

    def __init__(self, now, stop, links=(), ahead=(), lanes=1):
        calls = self.calls = []
        self.now = now
        fake = self

        class Vehicle:
            def getStops(self, veh, n):
                return [stop]

            def setStop(self, veh, edge, **kw):
                calls.append(("setStop", edge, kw))

            def setBusStop(self, veh, stop_id, **kw):
                calls.append(("setBusStop", stop_id, kw))

            def insertStop(self, veh, k, edge, **kw):
                calls.append(("insertStop", k, edge, kw))

            def replaceStop(self, veh, k, edge):
                calls.append(("replaceStop", k, edge))

            def moveTo(self, veh, lane, pos):
                calls.append(("moveTo", lane, pos))

            def getLength(self, veh):
                return 12.0 if veh.startswith("gv.") else 5.0

            def getMinGap(self, veh):
                return 2.5

            def getLanePosition(self, veh):
                return dict(ahead)[veh]

        class Lane:
            def getLength(self, lane):
                return 100.0

            def getLinks(self, lane):
                return list(links) if lane.endswith(f"_{lanes - 1}") else []

            def getEdgeID(self, lane):
                return lane.rsplit("_", 1)[0]

            def getLastStepVehicleNumber(self, lane):
                return 0

            def getLastStepVehicleIDs(self, lane):
                return [v for v, _ in ahead]

        class Simulation:
            def getTime(self):
                return fake.now

        class Edge:
            def getLaneNumber(self, edge):
                return lanes

        self.vehicle, self.lane, self.simulation, self.edge = Vehicle(), Lane(), Simulation(), Edge()


def _session(line, sumo, *, at, stopped, meetings=()):
    s = LiveSession.__new__(LiveSession)   # no SUMO: only the stop bookkeeping
    s._ls, s._line = sumo, {line.uav: line}
    s._added = {line.uav: len(line.stops)}
    s.passages = {line.uav: {at: [100.0, None]}}
    s.meetings = {line.uav: [list(m) for m in meetings]}
    s._track = {line.uav: (at, stopped)}
    s.let_in, s._held = [], set()
    return s


def _stop(line, i, **kw):
    edge = line.edges[i]
    base = dict(lane=f"{edge}_0", startPos=98.9, endPos=99.0, stoppingPlaceID="", stopFlags=1, duration=-5.0,
                until=1800.0, arrival=1500.0)
    return SimpleNamespace(**{**base, **kw})


def test_new_rendezvous_where_the_bus_stands_holds_that_stop(line):
    """The bus stands at a meeting stop of leg 0 it cannot leave; leg 1's rendezvous moves to that
    vertex: the stop the bus stands at is held until the end of leg 1 (before: a stop inserted
    before it, which SUMO refuses: exit 2)."""
    i = 1
    assert i not in {s.route_index for s in line.stops}
    sumo = FakeSumo(3420.0, _stop(line, i))
    s = _session(line, sumo, at=i, stopped=True, meetings=[[i, 1800.0]])
    s.set_meeting(line.uav, i, 3600.0)
    assert [c[0] for c in sumo.calls] == ["setStop"]
    _, edge, kw = sumo.calls[0]
    assert edge == line.edges[i] and kw["pos"] == 99.0 and kw["startPos"] == 98.9 and kw["laneIndex"] == 0
    assert kw["duration"] == 180.0 and kw["until"] == 3600.0 and kw["flags"] == 1
    assert s.meetings[line.uav] == [[i, 3600.0]]
    # at a scheduled busStop: setBusStop on that busStop
    sched = line.stops[0]
    sumo = FakeSumo(3420.0, _stop(line, sched.route_index, stoppingPlaceID=sched.stop_id, stopFlags=9))
    s = _session(line, sumo, at=sched.route_index, stopped=True)
    s.set_meeting(line.uav, sched.route_index, 3600.0)
    assert sumo.calls == [("setBusStop", sched.stop_id, {"duration": 180.0, "until": 3600.0, "flags": 9})]
    # a bus that drives (not at that stop): the meeting is inserted ahead, as before
    sumo = FakeSumo(3420.0, _stop(line, i))
    s = _session(line, sumo, at=0, stopped=False)
    s.set_meeting(line.uav, i, 3600.0)
    assert [c[0] for c in sumo.calls] == ["insertStop"]


def test_bus_whose_stop_is_over_is_let_into_the_traffic(line):
    """A bus whose stop has been over EGRESS_WAIT s (SUMO found no gap to let it back) is moved onto
    the start of its next route edge when its link is green and the bus fits there; not before."""
    i = line.stops[0].route_index
    nxt = f"{line.edges[i + 1]}_0"
    end = 1800.0  # until (the stop's arrival + dwell is earlier)

    def link(state):
        return [("other_0", False, False, False, ":x_1_0", "G", "l", 10.0),
                (nxt, True, True, False, ":x_0_0", state, "s", 20.0)]

    def attempt(now, *, state="G", ahead=(), held=(), lanes=1, **stop):
        sumo = FakeSumo(now, _stop(line, i, until=end, **stop), links=link(state), ahead=ahead, lanes=lanes)
        s = _session(line, sumo, at=i, stopped=True)
        s._held = set(held)
        s._let_in(line, i, now)
        return sumo.calls, s.let_in

    calls, let_in = attempt(end + EGRESS_WAIT)
    assert calls == [("moveTo", nxt, 12.0)] and let_in == [[line.uav, end + EGRESS_WAIT, i]]
    assert attempt(end + EGRESS_WAIT - 1.0) == ([], [])                 # not waited long enough
    assert attempt(end + EGRESS_WAIT, state="r") == ([], [])            # red: waits for green
    assert attempt(end + EGRESS_WAIT, ahead=[("car", 19.0)]) == ([], [])  # a car's back at 14 m < 14.5 m
    assert attempt(end + EGRESS_WAIT, ahead=[("car", 20.0)])[0] == [("moveTo", nxt, 12.0)]
    assert attempt(end + EGRESS_WAIT, duration=3.0) == ([], [])         # SUMO still holds the stop
    assert attempt(end + EGRESS_WAIT, held=[line.uav]) == ([], [])      # a forced delay holds the bus
    # the next edge is reached from another lane than the stop's (a left turn): its link counts
    assert attempt(end + EGRESS_WAIT, lanes=2)[0] == [("moveTo", nxt, 12.0)]


def test_checkpoint_of_an_older_session_format_is_refused():
    """A checkpoint written before the GV stop fixes (no format, or another) is not resumed: its run
    would not continue as it began. One line (RunError), before anything is restored."""
    for session in ({"passages": {}}, {"format": SESSION_FORMAT - 1, "passages": {}}):
        with pytest.raises(RunError, match=r"cannot resume the live run: .*format .*start afresh \(--fresh\)"):
            _restore([{"session": session}], None, [], {}, None, Path("."))  # type: ignore[arg-type]


def test_session_checkpoint_has_the_format(line):
    s = _session(line, FakeSumo(0.0, None), at=0, stopped=False)
    s.complete_until, s._speeds, s._bus_speeds = 0, [], {}
    assert s.to_dict()["format"] == SESSION_FORMAT and s.to_dict()["let_in"] == []


@pytest.mark.slow
def test_held_bus_behind_its_queue_meets_and_the_run_ends(tmp_path):
    """The brief's command (``--bus-delay uav1:2100:1300`` on the docs/live.md settings): it ended with
    exit 2 at t = 7080 s; now the bus is let out of its meeting stop on 20-19 (its stop over, the queue
    at the stop line never leaving a gap) and the run ends; no route file is left in the work directory."""
    out, work = tmp_path / "run.json", tmp_path / "work"
    p = subprocess.run([sys.executable, "-m", "taopdp", "run", "instances/sioux-gv-c1800.json", "--live",
                        "--flights", "4", "--predictor", "live", "--bus-delay", "uav1:2100:1300",
                        "--sim", f"scale=0.02,seed=1,warmup-hours=0.5,dua-iterations=0,workdir={work}",
                        "-o", str(out), "--no-plots", "--quiet"],
                       capture_output=True, text=True, env=sumo_environ(), timeout=1200, cwd=ROOT)
    assert p.returncode == 0, p.stderr[-3000:]
    live = json.loads(out.read_text())["live"]
    assert [(x["uav"], x["vertex"]) for x in live["let_in"]] == [("uav1", 19)]
    leg1 = next(m for m in live["meetings"] if m["leg"] == 1 and m["uav"] == "uav1")
    assert leg1["vertex"] == 19 and not leg1["missed"]
    assert live["let_in"][0]["time"] >= leg1["end_time"] + EGRESS_WAIT
    assert all(m["missed"] is False for m in live["meetings"]) and len(live["meetings"]) == 8
    assert not list(work.glob("live_vehicles_*.rou.xml"))
