"""Closed loop with SUMO (issue 12): rendezvous predictors, ``run_live`` against the recorded run,
a forced bus delay, interrupt and resume.

The SUMO runs (libsumo: one simulation per process) run in subprocesses: 1 simulated hour at 2 %
of the OD matrix, no warm-up, free-flow routes, two 30-minute legs on ``sioux-gv``.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from taopdp.instance import load_instance
from taopdp.monitoring.driver import run_policy
from taopdp.monitoring.rendezvous import LivePredictor, PredictorError, Target, TimetablePredictor, get_predictor
from taopdp.monitoring.rerouting import RendezvousChange
from taopdp.monitoring.scenario import ExternalObservation
from taopdp.simulation.buses import bus_lines
from taopdp.simulation.dataset import load_ground_truth
from taopdp.simulation.live import PARKING, BusSnapshot, LiveSession
from taopdp.simulation.sumo_env import sumo_environ

ROOT = Path(__file__).resolve().parents[2]
SIOUX_GV = ROOT / "instances" / "sioux-gv.json"
SIM = dict(sim_seed=5, scale=0.02, warmup_hours=0.0, dua_iterations=0)


# -- predictors (no SUMO) ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def line():
    return bus_lines(load_instance(SIOUX_GV), t0=0.0, legs=2, dwell=30.0)[0]   # uav1: 4 -> 22 -> 6


def _snap(line, now, idx, remaining, edge_time):
    return BusSnapshot(now, idx, remaining, False, {i: edge_time for i in range(len(line.edges))})


def test_timetable_predictor_is_the_schedule(line):
    p = get_predictor("timetable")
    assert isinstance(p, TimetablePredictor)
    for h in range(2):
        s = line.stop_of_leg(h)
        assert p.predict(line, h, 100.0, None, None) == Target(s.vertex, s.route_index)


def test_live_predictor_on_time_late_and_hysteresis(line):
    p = get_predictor("live", tolerance=60.0)
    stop = line.stop_of_leg(0)                       # vertex 22 at t = 1800
    assert stop.vertex == 22
    # on time: 100 s per edge from edge 0 at t = 600
    on_time = p.predict(line, 0, 600.0, None, lambda upto: _snap(line, 600.0, 0, 50.0, 100.0))
    assert on_time == Target(22, stop.route_index)
    # late: 400 s per edge from t = 1000 -> only the first two vertices by 1800
    late = p.predict(line, 0, 1000.0, None, lambda upto: _snap(line, 1000.0, 0, 100.0, 400.0))
    arr = p.arrivals(line, 0, _snap(line, 1000.0, 0, 100.0, 400.0))
    assert late.route_index == max(i for i, a in arr.items() if a <= 1800.0) < stop.route_index
    assert late.vertex == line.heads[late.route_index]
    # hysteresis: a target predicted within t_end + tolerance is kept
    cur = Target(line.heads[stop.route_index], stop.route_index)
    slightly = p.predict(line, 0, 1000.0, cur, lambda upto: _snap(line, 1000.0, 0, 100.0,
                                                                   (1800.0 + 30.0 - 1100.0) / stop.route_index))
    assert slightly == cur
    # no vertex reachable in time: the next vertex ahead
    hopeless = p.predict(line, 0, 1790.0, None, lambda upto: _snap(line, 1790.0, 1, 500.0, 500.0))
    assert hopeless == Target(line.heads[1], 1)
    with pytest.raises(PredictorError, match="needs buses"):
        p.predict(line, 0, 0.0, None, None)


def test_predictor_registry():
    assert isinstance(get_predictor("live"), LivePredictor)
    with pytest.raises(PredictorError, match="unknown rendezvous predictor"):
        get_predictor("crystal-ball")
    with pytest.raises(PredictorError, match="tolerance"):
        get_predictor("live", tolerance=-1)


def test_gv_stops_are_off_the_lane(line):
    """A GV waits up to a whole leg at its rendezvous: its stops are parking stops, so it does not
    block a one-lane road (before: the other line's bus, predicted behind it, was rerouted in every
    other leg of the 24-h daily run). Checked on the calls LiveSession makes to libsumo."""
    calls = []

    class Vehicle:
        def setBusStop(self, veh, stop, **kw):
            calls.append(("setBusStop", veh, stop, kw))

        def insertStop(self, veh, k, edge, **kw):
            calls.append(("insertStop", veh, edge, kw))

    class Lane:
        def getLength(self, lane):
            return 100.0

    class Sumo:
        vehicle, lane = Vehicle(), Lane()

    s = LiveSession.__new__(LiveSession)   # no SUMO: only the stop bookkeeping
    s._ls, s._line, s._added = Sumo(), {line.uav: line}, {line.uav: 0}
    s._add_after = {line.uav: [-1] * len(line.stops)}
    s.passages, s.meetings, s._track = {line.uav: {}}, {}, {}
    s._give_stops(line.uav, 0)
    s.set_meeting(line.uav, 1, 1800.0)
    assert [c[0] for c in calls] == ["setBusStop", "setBusStop", "insertStop"]
    assert all(c[3]["flags"] == PARKING == 1 for c in calls)


# -- SUMO runs -------------------------------------------------------------------------------------

LIVE_SCRIPT = textwrap.dedent("""
    import json, sys
    from taopdp.monitoring.live_driver import run_live
    from taopdp.monitoring.rerouting import RendezvousChange
    from taopdp.simulation.live import BusDelay
    mode, inst, work, out = sys.argv[1:5]
    sim = dict(sim_seed=5, scale=0.02, warmup_hours=0.0, dua_iterations=0)
    res = {}
    if mode == "ghost":
        r = run_live(inst, "ours", flights=2, buses=False, predictor="timetable", workdir=work, **sim)
        res["truth"] = r.truth.tolist()
    elif mode == "ghost-coverage":      # history: the recording run's dataset (argv[5])
        from taopdp.simulation.dataset import load_ground_truth
        r = run_live(inst, "ours", flights=2, buses=False, predictor="timetable", workdir=work, coverage=0.5,
                     history=load_ground_truth(sys.argv[5]), **sim)
    elif mode == "ghost-events":
        r = run_live(inst, "ours", flights=2, buses=False, predictor="timetable", workdir=work,
                     events=[RendezvousChange(1200.0, "uav1", 21)], **sim)
    elif mode == "ghost-sensors":       # fixed sensors, another sensor's observations, c replaced
        from taopdp.monitoring.scenario import ExternalObservation
        r = run_live(inst, "ours", flights=2, buses=False, predictor="timetable", workdir=work,
                     fixed_sensors=["10-15", "15-10"], observations=[ExternalObservation("4-5", 700.0),
                     ExternalObservation("12-13", 2500.0)], decay=1800.0, **sim)
    else:
        kw = dict(flights=2, buses=True, workdir=work, delays=[BusDelay("uav1", 300.0, 1300.0)], **sim)
        ck = work + "/run.checkpoint.jsonl"
        if mode == "interrupt":
            class Stop(Exception):
                pass
            def boom(rec, legs):
                if rec.leg == 1:
                    raise Stop
            try:
                run_live(inst, "ours", predictor="live", checkpoint=ck, on_flight=boom, **kw)
            except Stop:
                res["checkpoint_lines"] = sum(1 for _ in open(ck))
            open(out, "w").write(json.dumps(res))
            sys.exit(0)
        r = run_live(inst, "ours", predictor="timetable" if mode == "timetable" else "live",
                     checkpoint=ck if mode == "resume" else None, **kw)
    res["run"] = r.comparable()
    res["mae"] = r.mae
    open(out, "w").write(json.dumps(res))
""")


def _live(mode, tmp_path, work="work", *extra):
    """One run_live in its own process (libsumo: one simulation from scratch per process)."""
    out = tmp_path / f"{mode}.json"
    p = subprocess.run([sys.executable, "-c", LIVE_SCRIPT, mode, str(SIOUX_GV), str(tmp_path / work), str(out),
                        *extra],
                       capture_output=True, text=True, env=sumo_environ(), timeout=1200, cwd=ROOT)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(out.read_text())


@pytest.mark.slow
def test_ghost_buses_give_the_recorded_run(tmp_path):
    """Ghost buses + timetable predictor: the live run observes exactly what the recording run of
    the same configuration recorded (flows, observations, plans, MAE)."""
    npz = tmp_path / "rec.npz"
    p = subprocess.run([sys.executable, "-m", "taopdp.simulation.cli", "run", str(SIOUX_GV), "--hours", "1",
                        "--warmup-hours", "0", "--scale", "0.02", "--seed", "5", "--dua-iterations", "0",
                        "--checkpoint-hours", "0.5", "--output", str(npz), "--quiet"],
                       capture_output=True, text=True, env=sumo_environ(), timeout=600, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    inst = load_instance(SIOUX_GV)
    gt = load_ground_truth(npz, inst)
    live = _live("ghost", tmp_path)
    np.testing.assert_array_equal(np.asarray(live["truth"]), gt.flow[:, :6])
    rec = run_policy(inst, gt, "ours", flights=2, start=0.0, coverage=0.0, seed=0, backend="enum")
    assert live["mae"] == rec.mae
    ref = rec.comparable()
    assert len(live["run"]["flights"]) == len(ref["flights"]) == 2
    for a, b in zip(live["run"]["flights"], ref["flights"], strict=True):
        for k in ("uavs", "weights", "plan", "flown", "observed_edges", "objective", "mae", "event"):
            assert a[k] == b[k], k
    assert live["run"]["mae_interval"] == ref["mae_interval"]
    assert live["run"]["live"]["changes"] == [] and live["run"]["live"]["missed"] == []
    # a scripted rendezvous change (the paper's rerouting scenario) with ghost buses: as the recorded run
    ev = _live("ghost-events", tmp_path, work="work-events")
    rec = run_policy(inst, gt, "ours", flights=2, start=0.0, coverage=0.0, seed=0, backend="enum",
                     events=[RendezvousChange(1200.0, "uav1", 21)])
    ref = rec.comparable()
    assert ev["mae"] == rec.mae and len(ev["run"]["flights"]) == len(ref["flights"]) == 3
    for a, b in zip(ev["run"]["flights"], ref["flights"], strict=True):
        for k in ("uavs", "weights", "plan", "flown", "observed_edges", "objective", "mae", "event", "end_time"):
            assert a[k] == b[k], k
    (ch,) = ev["run"]["live"]["changes"]
    assert ch["scripted"] and ch["predicted"] == 21 and ch["time"] == 1200.0
    meet = next(m for m in ev["run"]["live"]["meetings"] if m["leg"] == 0 and m["uav"] == "uav1")
    assert meet["vertex"] == meet["actual_bus_vertex_at_end"] == 21 and not meet["missed"]
    # fixed sensors, other sensors' observations and another decay constant: as the recorded run
    sens = _live("ghost-sensors", tmp_path, "work-sensors")
    rec = run_policy(dataclasses.replace(inst, decay=1800.0), gt, "ours", flights=2, start=0.0, coverage=0.0,
                     seed=0, backend="enum", fixed_sensors=["10-15", "15-10"],
                     observations=[ExternalObservation("4-5", 700.0), ExternalObservation("12-13", 2500.0)])
    ref = rec.comparable()
    assert sens["mae"] == rec.mae != live["mae"]
    for a, b in zip(sens["run"]["flights"], ref["flights"], strict=True):
        for k in ("uavs", "weights", "plan", "flown", "observed_edges", "objective", "mae"):
            assert a[k] == b[k], k
    assert "4-5" in sens["run"]["flights"][0]["observed_edges"]
    assert "12-13" in sens["run"]["flights"][1]["observed_edges"]
    # coverage 50 % with the recording as history (--history): Step 0 as the recorded run's
    cov = _live("ghost-coverage", tmp_path, "work-coverage", str(npz))
    rec = run_policy(inst, gt, "ours", flights=2, start=0.0, coverage=0.5, seed=0, backend="enum")
    ref = rec.comparable()
    assert cov["mae"] == rec.mae and cov["run"]["flights"][0]["weights"] != live["run"]["flights"][0]["weights"]
    for a, b in zip(cov["run"]["flights"], ref["flights"], strict=True):
        for k in ("weights", "plan", "observed_edges", "objective", "mae"):
            assert a[k] == b[k], k


@pytest.mark.slow
def test_forced_delay_reroutes_and_meets_and_resume_is_exact(tmp_path):
    """uav1's bus is held 1300 s in leg 0: the live predictor moves the rendezvous (a reroute), the
    UAV meets the bus; with the timetable predictor the bus is late at the scheduled vertex.
    Interrupted in leg 1 and resumed, the live run equals the uninterrupted one."""
    live = _live("live", tmp_path)["run"]
    tt = _live("timetable", tmp_path)["run"]
    changes = live["live"]["changes"]
    assert changes and changes[0]["uav"] == "uav1" and changes[0]["leg"] == 0
    assert changes[0]["previous"] == 22 and changes[0]["predicted"] != 22 and changes[0]["applied"]
    # the change split leg 0: a flight whose event is that change, then a re-plan to the new vertex
    cut = [f for f in live["flights"] if f["event"] is not None]
    assert cut and cut[0]["leg"] == 0 and cut[0]["end_time"] == changes[0]["time"]
    nxt = live["flights"][cut[0]["index"] + 1]
    assert nxt["segment"] == cut[0]["segment"] + 1 and nxt["start_time"] == cut[0]["end_time"]
    meet = next(m for m in live["live"]["meetings"] if m["leg"] == 0 and m["uav"] == "uav1")
    assert meet["vertex"] != 22 and not meet["missed"] and meet["bus_arrival"] is not None
    assert meet["bus_departure"] is None or meet["bus_departure"] >= meet["uav_arrival"]
    late = next(m for m in tt["live"]["meetings"] if m["leg"] == 0 and m["uav"] == "uav1")
    assert late["vertex"] == 22 and late["late_s"] > 0
    assert tt["live"]["changes"] == []
    # interrupt (in leg 1) and resume, each in a new process
    assert _live("interrupt", tmp_path)["checkpoint_lines"] == 2     # header + leg 0
    assert not list((tmp_path / "work").glob("live_vehicles_*.rou.xml"))  # the raising leg's SUMO was closed
    assert _live("resume", tmp_path)["run"] == live


# -- CLI: bad input is one line, exit 2, before any simulation ------------------------------------


@pytest.mark.parametrize(("args", "message"), [
    (["--live", "--sim", "bogus=1"], "--sim: unknown setting 'bogus'"),
    (["--live", "--sim", "scale=abc"], "--sim: scale='abc' is not a float"),
    (["--live", "--bus-delay", "uav1:10"], "--bus-delay: expected UAV:START_S:DURATION_S"),
    (["--live", "--bus-delay", "uav9:10:20"], "--bus-delay: unknown UAV 'uav9'"),
    (["--live", "--dataset", "synthetic"], "--live reads the traffic from SUMO"),
    (["--live", "--coverage", "50"], "--coverage > 0 needs --history FILE.npz"),
    (["--live", "--coverage", "50", "--history", "no-such.npz"], "--history: no-such.npz"),
    (["--live", "--coverage", "50", "--history", "instances/sioux.json"], "--history: instances/sioux.json"),
    (["--dataset", "synthetic", "--history", "x.npz"], "--history is for --live runs"),
    (["--live", "--predictor", "oracle"], "unknown rendezvous predictor 'oracle'"),
    ([], "--dataset is required"),
])
def test_live_cli_bad_input(tmp_path, args, message, source=SIOUX_GV):
    p = subprocess.run([sys.executable, "-m", "taopdp", "run", str(source), *args, "-o", str(tmp_path / "r.json"),
                        "--no-plots", "--quiet"], capture_output=True, text=True, env=sumo_environ(), timeout=300,
                       cwd=ROOT)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], p.stderr
    assert not (tmp_path / "r.json").exists()


def test_live_cli_refuses_scripted_rendezvous_events(tmp_path):
    """A scenario's events move a timetable GV; with buses in SUMO the rendezvous follows the bus:
    refused (ghost buses replay the script), and the message says what to use instead."""
    test_live_cli_bad_input(tmp_path, ["--live"], "or add 'ghost' to --sim to replay the script",
                            source=ROOT / "instances" / "scenarios" / "paper-rerouting.json")
