"""Algorithm 2 in closed loop with SUMO: ``run_live`` (``taopdp run --live``).

The flights of :func:`~taopdp.monitoring.driver.run_policy` are flown against a running libsumo
simulation (:class:`~taopdp.simulation.live.LiveSession`) instead of a recorded dataset:

* **Observations** are read from the simulation: the flow of an edge in a 10-minute interval is the
  recording run's ``entered + departed`` (:mod:`taopdp.simulation.runner`), counted live. An
  interval's count is final once the simulation has passed its end; an observation whose interval
  is not finished when the flight is cut gets the current interval's count so far scaled to 10
  minutes (the final estimate and the MAE use the final counts).
* **GVs are buses** in the traffic (:mod:`taopdp.simulation.buses`), or *ghosts* (no bus in SUMO:
  the traffic is exactly the recording run's and the GVs keep their timetable).
* A **rendezvous predictor** (:mod:`taopdp.monitoring.rendezvous`) says, every ``check_period``
  seconds, where each GV will be at the end of the flight. A change triggers the paper's
  rerouting step: the flight is cut at that moment (the flown part counts as a flight), every UAV
  re-plans from the vertex it reaches next with the remaining budget
  (:func:`~taopdp.monitoring.tasks.tasks_after_change`), and the bus is told to stop at the new
  rendezvous until the end of the flight. A new rendezvous out of the UAV's reach is recorded and
  not applied.
* Per leg and UAV the output has the **meeting**: the UAV's arrival, the bus's arrival and
  departure there, how long the UAV waited, how late the bus was, and whether the rendezvous was
  **missed** (the bus came more than ``reserve`` seconds after the end of the flight, never came,
  or had left before the UAV arrived); every miss is also an event.

Time: run time 0 is simulation time ``t0 = warm-up + start``; the leg boundaries are SUMO segment
boundaries (each leg is open → steps → save state → close, also without interruption), so ``t0``
and the period must be multiples of 10 minutes and ``t0`` a multiple of the period. Resumable: one
checkpoint line per leg (flight records, monitoring state, counts, bus bookkeeping, state file).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from taopdp.backends import get_backend
from taopdp.checkpoint import Checkpoint
from taopdp.errors import TaopdpError
from taopdp.formulations.base import walk
from taopdp.graph import shortest_lengths
from taopdp.instance import Instance, load_instance
from taopdp.monitoring import driver as _driver
from taopdp.monitoring.errors import RunError
from taopdp.monitoring.estimation import fingerprint, instance_flow, load_dataset
from taopdp.monitoring.flight import fly
from taopdp.monitoring.policies import get_policy
from taopdp.monitoring.records import FlightRecord, RunResult
from taopdp.monitoring.rendezvous import PredictorError, RendezvousPredictor, Target, get_predictor
from taopdp.monitoring.rerouting import RendezvousChange
from taopdp.monitoring.scenario import ExternalObservation
from taopdp.monitoring.setup import RunSetup
from taopdp.monitoring.state import MonitoringState
from taopdp.monitoring.tasks import UavTask, flight_instance, tasks_after_change
from taopdp.plan import SolveOptions
from taopdp.simulation.buses import DEFAULT_DWELL, bus_lines
from taopdp.simulation.dataset import GroundTruth
from taopdp.simulation.live import SESSION_FORMAT, BusDelay, LiveSession
from taopdp.simulation.runner import INTERVAL, RunConfig

CHECKPOINT_FORMAT = "taopdp-live-checkpoint"


@dataclass(frozen=True, eq=False)
class LiveSetup(RunSetup):
    """A :class:`RunSetup` whose ground truth is filled while the simulation runs; the historical
    averages (Step 0, coverage > 0) come from a recorded dataset ``history`` instead."""

    history_source: GroundTruth | None = None

    @cached_property
    def history(self) -> np.ndarray:
        if self.history_source is None:
            return np.zeros(self.instance.network.n_edges)
        return instance_flow(self.history_source, self.instance).mean(axis=1)


@dataclass
class LiveRunResult(RunResult):
    """A :class:`RunResult` with the closed loop's events and meetings (``live`` in the JSON)."""

    live: dict[str, Any] = field(default_factory=dict)
    sim_wall_time: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        d["live"] = self.live
        d["summary"]["sim_wall_time"] = self.sim_wall_time
        return d

    def summary_line(self) -> str:
        lv = self.live
        return (super().summary_line() + f" predictor={lv['predictor']['name']} changes={len(lv['changes'])} "
                f"missed={len(lv['missed'])}")


def run_live(
    instance: str | Path,
    policy: str = "ours",
    flights: int = 4,
    start: float = 0.0,
    coverage: float = 0.0,
    seed: int = 0,
    backend: str = "enum",
    *,
    predictor: str | RendezvousPredictor = "timetable",
    predictor_params: dict[str, Any] | None = None,
    sim_seed: int = 1,
    scale: float = 0.02,
    demand: str = "static",
    warmup_hours: float = 0.5,
    dua_iterations: int = 0,
    dua_window_hours: float = 1.0,
    buses: bool = True,
    dwell: float = DEFAULT_DWELL,
    check_period: float = 60.0,
    reserve: float = 120.0,
    delays: Sequence[BusDelay] = (),
    history: GroundTruth | None = None,
    events: Sequence[RendezvousChange] = (),
    fixed_sensors: Sequence[str] = (),
    observations: Sequence[ExternalObservation] = (),
    decay: float | None = None,
    workdir: str | Path = "live.work",
    policy_params: dict[str, Any] | None = None,
    options: SolveOptions | None = None,
    checkpoint: str | Path | None = None,
    on_flight: Callable[[FlightRecord, int], None] | None = None,
) -> LiveRunResult:
    """Run Algorithm 2 in lockstep with a SUMO simulation (module docstring).

    Parameters
    ----------
    instance
        Instance file with GV schedules (the simulated network is built from it).
    policy, flights, start, coverage, seed, backend, policy_params, options, checkpoint, on_flight
        As :func:`~taopdp.monitoring.driver.run_policy`; ``start`` is seconds after the warm-up.
    predictor, predictor_params
        Rendezvous predictor (``timetable``, ``live``) and its parameters.
    sim_seed, scale, demand, warmup_hours, dua_iterations, dua_window_hours
        The simulation (as ``taopdp simulate run``; a recording run with the same values and
        ``--checkpoint-hours`` = period / 3600 has the same traffic as a run with ghost buses).
    buses
        ``True``: GV buses in SUMO; ``False``: ghost buses on their timetable.
    dwell
        Minimum stop of a bus at a rendezvous, s.
    check_period
        How often the predictor is asked during a flight, s (the timetable predictor never is).
    reserve
        How long after the end of its flight a UAV can wait for its bus, s (later: missed).
    delays
        Forced bus delays (``BusDelay.begin`` in run time, s).
    history
        Recorded dataset whose mean flows are Step 0's historical averages (needed for coverage > 0).
    events
        Scripted rendezvous changes (a scenario's events), as in
        :func:`~taopdp.monitoring.driver.run_policy`; only with ghost buses (``buses=False``): they
        move a GV that keeps a script, while a bus in SUMO is where the traffic takes it.
    fixed_sensors, observations
        Edges with fixed sensors and other mobile sensors' observations, as in
        :func:`~taopdp.monitoring.driver.run_policy`; their flows are read from the simulation
        like the UAVs' observations.
    decay
        The instance's decay constant ``c`` replaced (s; ``None``: the instance's).
    workdir
        SUMO work directory (network, route-mix cache, states).
    """
    t_wall = time.perf_counter()
    inst = load_instance(instance)
    if decay is not None:
        inst = replace(inst, decay=decay)
    pol = get_policy(policy, **(policy_params or {}))
    pred = get_predictor(predictor, **(predictor_params or {}))
    if pred.needs_bus and not buses:
        raise PredictorError(f"predictor {pred.name!r} needs buses in the simulation; drop ghost buses")
    if events and buses:
        raise RunError("scripted rendezvous events move a timetable GV; with buses in SUMO the rendezvous follows "
                       "the bus (predictor live, forced delays for a late bus); replay the script with ghost buses")
    if coverage > 0 and history is None:
        raise RunError("a live run with coverage > 0 needs a recorded dataset for the historical averages "
                       "(history=; CLI --history FILE.npz, e.g. instances/groundtruth/sioux-daily-24h.npz)")
    if not (check_period > 0 and math.isfinite(check_period)):
        raise RunError(f"check period must be > 0 s, got {check_period!r}")
    if not (reserve >= 0):
        raise RunError(f"reserve must be >= 0 s, got {reserve!r}")
    periods = {g.period for g in inst.gv_schedules}
    period = next(iter(periods)) if len(periods) == 1 else None
    warmup = round(warmup_hours * 3600.0 / INTERVAL) * INTERVAL
    t0 = warmup + float(start)
    if period is None or period % INTERVAL or t0 % period:
        raise RunError(f"live run: the GV period ({sorted(periods)}) must be a multiple of {INTERVAL:g} s and "
                       f"warm-up + start ({t0:g} s) a multiple of the period")
    n_int = int(round(flights * period / INTERVAL))
    edge_ids = tuple(e.id for e in inst.network.edges)
    zeros = np.zeros((len(edge_ids), n_int))
    sim = {"sim_seed": sim_seed, "scale": scale, "demand": demand, "warmup_hours": warmup_hours,
           "dua_iterations": dua_iterations, "dua_window_hours": dua_window_hours, "buses": bool(buses),
           "dwell": dwell, "check_period": check_period, "reserve": reserve,
           "delays": [d.to_dict() for d in delays],
           "history": None if history is None else {"hash": fingerprint(history), "start": float(history.start),
                                                    "intervals": int(history.flow.shape[1])}}
    gt = GroundTruth(edge_ids, INTERVAL, t0, zeros.copy(), zeros.copy(), np.full_like(zeros, np.nan),
                     {"live": sim, "instance": inst.name})
    setup = LiveSetup(inst, gt, pol, get_backend(backend) if isinstance(backend, str) else backend, flights=flights,
                      start=0.0, coverage=coverage, seed=seed, options=options, events=tuple(events),
                      fixed_sensors=tuple(fixed_sensors), observations=tuple(observations), history_source=history)
    truth = setup.truth
    cfg = RunConfig(instance=str(instance), hours=(warmup + start + flights * period - warmup) / 3600.0,
                    demand=demand, seed=sim_seed, scale=scale, warmup_hours=warmup_hours,
                    dua_iterations=dua_iterations, dua_window_hours=dua_window_hours,
                    checkpoint_hours=period / 3600.0, workdir=str(workdir), output=str(Path(workdir) / "unused.npz"))
    lines = bus_lines(inst, t0=t0, legs=flights, dwell=dwell) if buses else None
    line_of = {ln.uav: ln for ln in bus_lines(inst, t0=t0, legs=flights, dwell=dwell)}
    sim_delays = [replace(d, begin=d.begin + t0) for d in delays]
    session = LiveSession(cfg, lines, t0=t0, n_intervals=n_int, delays=sim_delays)
    work = cfg.work_dir
    key = dict(setup.fingerprint, live=sim, predictor={"name": pred.name, **_params(pred)})
    store = Checkpoint(checkpoint, CHECKPOINT_FORMAT, key) if checkpoint is not None else None
    saved = store.replay() if store is not None else []

    state = MonitoringState.initial(setup)
    records: list[FlightRecord] = []
    log: dict[str, list] = {"changes": [], "legs": []}
    solver_time = 0.0
    positions = setup.rendezvous(0)
    h0, prev_state = 0, None
    try:
        if saved:
            h0, prev_state, solver_time, positions = _restore(saved, state, records, log, session, work)
        elif t0 > 0:  # warm-up, in segments of one period (the recording run's segments)
            b = 0.0
            while b < t0 - 1e-6:
                session.open(b, b + period, prev_state)
                session.step_to(b + period)
                prev_state = work / f"live_state_{int(b + period):07d}.xml.gz"
                session.close(prev_state)
                b += period
        sim_wall = 0.0
        for h in range(h0, flights):
            ts = time.perf_counter()
            leg_end = (h + 1) * period
            first_record, first_change = len(records), len(log["changes"])
            observed_before = state.observed.copy()
            session.open(t0 + h * period, t0 + leg_end, prev_state)
            snap = _snapshots(session, buses)
            targets = {u: pred.predict(line_of[u], h, t0 + h * period, None, snap(u)) for u in positions}
            for u, tg in targets.items():
                if buses:
                    session.set_meeting(u, tg.route_index, t0 + leg_end)
            tasks = tuple(UavTask(u.id, positions[u.id], targets[u.id].vertex, u.budget, h * period) for u in inst.uavs)
            seg_start, segment = h * period, 0
            pending, pinned = setup.events_in_leg(h), set()
            while True:
                idx = len(records)
                weights = _driver._weights(setup, state, seg_start, idx)
                inst_h = flight_instance(setup, tasks, weights, idx)
                plan, stats, objective = _driver._solve(setup, inst_h, idx, h, segment)
                solver_time += float(stats.get("wall_time") or 0.0)
                # step the simulation in lockstep, asking the predictor every check_period seconds
                t, changed, new = seg_start, [], {}
                until = pending[0].time if pending else leg_end  # a scripted event ends the flight there
                while t < until - 1e-9:
                    nxt = (math.floor(t / check_period + 1e-9) + 1) * check_period
                    t = until if pred.name == "timetable" else min(until, nxt)
                    session.step_to(t0 + t)
                    if t >= until - 1e-9:
                        break
                    new = {u: pred.predict(line_of[u], h, t0 + t, targets[u], snap(u)) for u in targets}
                    changed = [u for u in targets if new[u] != targets[u] and u not in pinned]
                    if changed:
                        break
                scripted = pending.pop(0) if not changed and pending else None
                if scripted is not None:
                    changed, new = [scripted.uav], {scripted.uav: Target(scripted.vertex, -1)}
                change = RendezvousChange(float(t), changed[0], new[changed[0]].vertex) if changed else None
                external = setup.external_of_flight(idx, seg_start, float(t) if change else leg_end,
                                                    change is None and h == flights - 1)
                flown = fly(inst_h, tasks, plan, change, external)
                _fill(truth, session)
                state.observe(flown.observations)
                event = None
                if scripted is not None:  # as the recorded run: the GV keeps the script, no reach check
                    assert change is not None  # the scripted event is the change
                    event = change.to_dict()
                    log["changes"].append({"time": float(t), "leg": h, "flight": idx, "uav": scripted.uav,
                                           "previous": targets[scripted.uav].vertex, "predicted": scripted.vertex,
                                           "timetable": line_of[scripted.uav].stop_of_leg(h).vertex, "scripted": True,
                                           "applied": True})
                    targets[scripted.uav] = new[scripted.uav]
                    pinned.add(scripted.uav)
                elif change is not None:
                    event = change.to_dict()
                    event["changes"] = []
                    for u in changed:
                        line, sn = line_of[u], session.snapshot(u, new[u].route_index)
                        event["changes"].append({
                            "uav": u, "previous": targets[u].vertex, "predicted": new[u].vertex,
                            "timetable": line.stop_of_leg(h).vertex,
                            "bus_route_index": sn.route_index,
                            "bus_next_vertex": line.heads[sn.route_index] if 0 <= sn.route_index < len(line.heads)
                            else None,
                            "bus_edge": line.edges[sn.route_index] if 0 <= sn.route_index < len(line.edges) else None})
                rec = FlightRecord(index=idx, leg=h, segment=segment, start_time=seg_start,
                                   end_time=float(t) if change else leg_end, uavs=[x.to_dict() for x in tasks],
                                   weights=weights.tolist(), plan=plan.to_dict(), flown=flown.flown,
                                   objective=objective, solver=stats, event=event,
                                   observed_edges=[inst.network.edges[e].id for e in flown.observed_edges()])
                records.append(rec)
                if on_flight:
                    on_flight(rec, h + (change is None))
                if change is None:
                    arrivals = {}
                    for x in tasks:
                        wk = walk(inst_h, next(u for u in inst_h.uavs if u.id == x.id), plan.route(x.id))
                        arrivals[x.id] = x.depart + wk.arrival[-1]
                    positions = {x.id: x.end for x in tasks}
                    break
                assert event is not None  # set above whenever change is not None
                # rerouting (paper: the flown part is a flight; every UAV re-plans with the remaining budget)
                new_tasks = list(tasks_after_change(setup, tasks, flown.restarts, change, h))
                if scripted is not None:
                    tasks = tuple(new_tasks)
                    seg_start, segment = float(t), segment + 1
                    continue
                for k, x in enumerate(new_tasks):
                    if x.id in changed and x.id != change.uav:
                        new_tasks[k] = replace(x, end=new[x.id].vertex)
                for k, x in enumerate(new_tasks):
                    ev = next(c for c in event["changes"] if c["uav"] == x.id) if x.id in changed else None
                    if ev is None:
                        continue
                    reach = _reachable(inst, x.id, x.start, x.end, x.budget)
                    ev["applied"] = reach
                    if not reach:  # out of reach: the UAV keeps its rendezvous
                        new_tasks[k] = replace(x, end=tasks[k].end)
                        targets[x.id] = new[x.id]
                    else:
                        targets[x.id] = new[x.id]
                        if buses:
                            session.set_meeting(x.id, new[x.id].route_index, t0 + leg_end)
                    log["changes"].append({"time": float(t), "leg": h, "flight": idx, **ev})
                tasks = tuple(new_tasks)
                seg_start, segment = float(t), segment + 1
            _fill(truth, session)
            prev_state = work / f"live_state_{int(t0 + leg_end):07d}.xml.gz"
            session.close(prev_state)
            leg = {"leg": h, "end": leg_end, "targets": {u: tg.to_dict() for u, tg in targets.items()},
                   "uav_ends": {x.id: x.end for x in tasks}, "uav_arrival": arrivals}
            log["legs"].append(leg)
            sim_wall += time.perf_counter() - ts
            if store is not None:
                new_obs = np.flatnonzero(state.observed & ~observed_before).tolist()
                store.append({
                    "leg": h, "records": [r.to_dict() for r in records[first_record:]],
                    "changes": log["changes"][first_change:], "leg_info": leg,
                    "counts": session.counts[:, : session.complete_until].tolist(),
                    "observed": new_obs, "ever": state.ever.tolist(), "last_value": state.last_value.tolist(),
                    "last_time": state.last_time.tolist(), "last_visit": state.last_visit.tolist(),
                    "session": session.to_dict(), "state": prev_state.name, "solver_time": solver_time,
                    "positions": positions})
    finally:  # also when a leg raises: SUMO closed, the segment's route file removed
        session.close(None)
    truth[:, :] = session.counts[:, : truth.shape[1]]
    res = _driver._result(setup, state, records, solver_time, 0, t_wall)
    live: dict[str, Any] = {"predictor": {"name": pred.name, **_params(pred)}, "simulation": sim, "t0": t0,
            "buses": [ln.to_dict() for ln in line_of.values()], "changes": log["changes"],
            "meetings": _meetings(log["legs"], line_of, session, t0, reserve, buses, period),
            "let_in": [{"uav": u, "time": t - t0, "route_index": i, "vertex": line_of[u].heads[i]}
                       for u, t, i in session.let_in]}
    live["missed"] = [m for m in live["meetings"] if m["missed"] is True]
    config = dict(res.config)
    config["dataset"] = {"live": sim}
    return LiveRunResult(**{**res.__dict__, "config": config}, live=live, sim_wall_time=sim_wall)


def _params(pred) -> dict:
    return pred.params() if hasattr(pred, "params") else {}


def _snapshots(session: LiveSession, buses: bool):
    def snap(uav):
        return (lambda upto: session.snapshot(uav, upto)) if buses else None
    return snap


def _fill(truth: np.ndarray, session: LiveSession) -> None:
    """Final counts for the finished intervals, the provisional estimate for the others."""
    n = min(session.complete_until, truth.shape[1])
    truth[:, :n] = session.counts[:, :n]
    if n < truth.shape[1]:
        truth[:, n:] = session.provisional(n)[:, None]


def _reachable(inst: Instance, uav: str, a: int, b: int, budget: float) -> bool:
    u = next(x for x in inst.uavs if x.id == uav)
    ids = inst.network.node_ids
    _, d = shortest_lengths(inst.network, [ids.index(a)])
    dist = float(np.atleast_2d(d)[0, ids.index(b)])
    return dist / u.speed <= budget + 1e-6


def _meetings(legs: list[dict], line_of, session: LiveSession, t0: float, reserve: float, buses: bool,
              period: float) -> list[dict]:
    out = []
    last_leg = max((leg["leg"] for leg in legs), default=0)
    for leg in legs:
        h, t_end = leg["leg"], leg["end"]
        for u, tg in leg["targets"].items():
            line = line_of[u]
            ri = tg["route_index"]
            if buses:
                p = session.passages.get(u, {}).get(ri)
                arr = None if p is None or p[0] is None else p[0] - t0
                dep = None if p is None or p[1] is None else p[1] - t0
                # where the bus actually was at the end of the flight: last vertex reached
                reached = [i for i, q in session.passages.get(u, {}).items() if q[0] is not None and q[0] - t0 <= t_end]
                actual = line.heads[max(reached)] if reached else line.start_vertex
            else:
                arr = dep = t_end
                actual = tg["vertex"]
            uav_arr = leg["uav_arrival"][u]
            uav_end = leg["uav_ends"][u]
            wait = None if arr is None else max(0.0, arr - uav_arr)
            late = None if arr is None else max(0.0, arr - t_end)
            reason = None
            if uav_end != tg["vertex"]:
                reason = "the UAV flew to another vertex (new rendezvous out of reach)"
            elif arr is None and h < last_leg:
                reason = "the bus never reached the rendezvous in the simulated horizon"
            elif arr is None:
                reason = "undetermined: the run ended before the bus reached the rendezvous"
            elif arr - t_end > reserve:
                reason = f"the bus came {arr - t_end:.0f} s after the end of the flight (reserve {reserve:g} s)"
            elif dep is not None and dep < uav_arr - 1e-6:
                reason = "the bus had left before the UAV arrived"
            out.append({"leg": h, "uav": u, "vertex": tg["vertex"], "timetable_vertex": line.stop_of_leg(h).vertex,
                        "actual_bus_vertex_at_end": actual, "end_time": t_end, "uav_arrival": uav_arr,
                        "bus_arrival": arr, "bus_departure": dep, "wait_s": wait, "late_s": late,
                        "missed": None if reason and reason.startswith("undetermined") else reason is not None,
                        "reason": reason})
    return out


def _restore(saved: list[dict], state: MonitoringState, records: list[FlightRecord], log: dict,
             session: LiveSession, work: Path):
    """Rebuild the run after the last checkpointed leg (nothing is re-simulated)."""
    fmt = saved[-1]["session"].get("format")
    if fmt != SESSION_FORMAT:
        raise RunError(f"cannot resume the live run: its checkpoint has live-session format {fmt}, this version "
                       f"writes {SESSION_FORMAT} (GV stops off the lane, buses let back into the traffic, "
                       "2026-12-15); start afresh (--fresh)")
    for line in saved:
        records.extend(FlightRecord.from_dict(r) for r in line["records"])
        log["changes"].extend(line["changes"])
        log["legs"].append(line["leg_info"])
        flat = state.observed.reshape(-1)
        flat[np.asarray(line["observed"], dtype=int)] = True
    last = saved[-1]
    state.ever[:] = last["ever"]
    state.last_value[:] = last["last_value"]
    state.last_time[:] = last["last_time"]
    state.last_visit[:] = last["last_visit"]
    counts = np.asarray(last["counts"], dtype=float).reshape(session.counts.shape[0], -1)
    session.restore(last["session"], counts)
    _fill(state.setup.truth, session)
    st = work / last["state"]
    if not st.is_file():
        raise RunError(f"cannot resume the live run: saved SUMO state {st} is missing (start afresh)")
    return int(last["leg"]) + 1, st, float(last["solver_time"]), {k: int(v) for k, v in last["positions"].items()}


# ---------------------------------------------------------------------------------------------
# ``taopdp run --live``: option parsing (called from taopdp.monitoring.cli.run_cmd)
# ---------------------------------------------------------------------------------------------

#: ``--sim`` keys: name -> (run_live keyword, type).
SIM_KEYS = {"seed": ("sim_seed", int), "scale": ("scale", float), "demand": ("demand", str),
            "warmup-hours": ("warmup_hours", float), "dua-iterations": ("dua_iterations", int),
            "dua-window-hours": ("dua_window_hours", float), "dwell": ("dwell", float),
            "check-period": ("check_period", float), "reserve": ("reserve", float), "ghost": ("buses", None),
            "workdir": ("workdir", str)}


class LiveCliError(RunError):
    """A bad ``--sim`` or ``--bus-delay`` value."""


def parse_sim(text: str) -> dict[str, Any]:
    """``--sim 'scale=0.02,seed=1,warmup-hours=0.5,dua-iterations=0,ghost'`` -> run_live keywords."""
    out: dict[str, Any] = {}
    for part in (p.strip() for p in text.split(",") if p.strip()):
        name, _, value = part.partition("=")
        if name not in SIM_KEYS:
            raise LiveCliError(f"--sim: unknown setting {name!r}; choose from {', '.join(SIM_KEYS)}")
        key, typ = SIM_KEYS[name]
        if typ is None:
            out[key] = False
            continue
        try:
            v = typ(value)
        except ValueError:
            raise LiveCliError(f"--sim: {name}={value!r} is not a {typ.__name__}") from None
        if typ is float and not math.isfinite(v):
            raise LiveCliError(f"--sim: {name}={value!r} must be finite")
        out[key] = v
    return out


def parse_delays(text: str) -> list[BusDelay]:
    """``--bus-delay uav1:300:1300,uav2:...`` (UAV, start s of run time, duration s)."""
    out = []
    for part in (p.strip() for p in text.split(",") if p.strip()):
        bits = part.split(":")
        try:
            uav, b, d = bits[0], float(bits[1]), float(bits[2])
            if len(bits) != 3 or not (b >= 0 and d > 0 and math.isfinite(b + d)):
                raise ValueError
        except (ValueError, IndexError):
            raise LiveCliError(f"--bus-delay: expected UAV:START_S:DURATION_S (start >= 0, duration > 0), "
                               f"got {part!r}") from None
        out.append(BusDelay(uav, b, d))
    return out


def live_command(instance: str, output: Path, *, policy: str, flights: int, start: float, coverage: float,
                 seed: int, backend: str, policy_params: dict, options: SolveOptions, predictor: str, sim: str,
                 bus_delay: str, history: str | None, checkpoint: Path, plots: bool,
                 echo: Callable[[str], None], events: Sequence[RendezvousChange] = (),
                 fixed_sensors: Sequence[str] = (), observations: Sequence[ExternalObservation] = (),
                 decay: float | None = None) -> LiveRunResult:
    """``taopdp run --live``: run :func:`run_live` and write the run outputs (the run JSON has ``live``:
    the rendezvous changes, meetings and misses). ``history`` is a recorded dataset whose mean flows
    are the historical averages (needed for ``coverage`` > 0); ``events`` a scenario's scripted
    rendezvous changes (ghost buses only); ``fixed_sensors``, ``observations`` and ``decay`` as
    :func:`run_live`'s."""
    from taopdp.monitoring.outputs import write_outputs

    inst = load_instance(instance)
    if coverage > 0 and history is None:
        raise LiveCliError("--live --coverage > 0 needs --history FILE.npz: a recorded dataset of the same network "
                           "(e.g. instances/groundtruth/sioux-daily-24h.npz) whose mean flows are the historical "
                           "averages")
    try:
        hist = load_dataset(history, inst) if history is not None else None
    except TaopdpError as exc:
        raise LiveCliError(f"--history: {exc}") from None
    kw = parse_sim(sim)
    if events and kw.get("buses", True):
        raise LiveCliError("--live: the scenario's events script the rendezvous of a timetable GV; with buses in "
                           "SUMO the rendezvous follows the bus: use --predictor live (and --bus-delay for a late "
                           "bus), or add 'ghost' to --sim to replay the script on GVs that keep it")
    delays = parse_delays(bus_delay)
    ids = {u.id for u in inst.uavs}
    for d in delays:
        if d.uav not in ids:
            raise LiveCliError(f"--bus-delay: unknown UAV {d.uav!r} (instance has {', '.join(sorted(ids))})")
    kw.setdefault("workdir", str(output.with_suffix("")) + ".live.work")
    res = run_live(instance, policy, flights=flights, start=start, coverage=coverage, seed=seed, backend=backend,
                   predictor=predictor, delays=delays, policy_params=policy_params, options=options,
                   history=hist, events=events, fixed_sensors=fixed_sensors, observations=observations,
                   decay=decay, checkpoint=checkpoint, **kw)
    written = write_outputs(res, output)
    if plots:
        from taopdp.monitoring.plots import plot_mae, plot_routes

        plot_routes(inst, res, written["json"].with_name(written["json"].stem + "-routes.png"))
        plot_mae(res, written["json"].with_name(written["json"].stem + "-mae.png"))
    checkpoint.unlink(missing_ok=True)
    for m in res.live["missed"]:
        echo(f"missed rendezvous: leg {m['leg']} {m['uav']} at vertex {m['vertex']}: {m['reason']}")
    echo(res.summary_line())
    echo(f"written: {written['json']}")
    return res
