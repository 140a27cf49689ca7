"""Algorithm 2: the multi-flight driver.

:func:`run_policy` runs one policy for ``flights`` GV legs against a ground truth. The pieces, one
module each:

:class:`~taopdp.monitoring.setup.RunSetup`
    The validated run: instance, ground truth on the horizon, policy, backend, history (Step 0).
:class:`~taopdp.monitoring.state.MonitoringState`
    Observations so far; gives the weight inputs of Step 2 and the final estimate.
:func:`~taopdp.monitoring.tasks.leg_tasks`, :func:`~taopdp.monitoring.tasks.tasks_after_change`
    Step 3 (each UAV's start, end, budget and departure) and the re-plan after a rerouting cut.
:func:`~taopdp.monitoring.flight.fly`
    Step 1's execution in time (pure: returns what was flown and observed).
:class:`~taopdp.checkpoint.Checkpoint`
    One JSON line per flight record, appended; replayed on the next call.

Every flight (a leg, or a segment of a rerouted leg) is one
:class:`~taopdp.monitoring.records.FlightRecord`. With a ``checkpoint`` path each record is
appended (flushed and fsynced) right after its flight; a later call with the same arguments
replays the recorded plans (no solve is repeated) through the same execution and update code and
continues, so a run interrupted after flight ``k`` and resumed equals an uninterrupted one.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from taopdp.backends import get_backend
from taopdp.checkpoint import Checkpoint
from taopdp.errors import TaopdpError
from taopdp.instance import Instance
from taopdp.monitoring.errors import CheckpointError, FlightError, RunError
from taopdp.monitoring.flight import fly
from taopdp.monitoring.metrics import mae_tables, window_mae
from taopdp.monitoring.policies import Policy, get_policy
from taopdp.monitoring.records import FlightRecord, RunResult
from taopdp.monitoring.rerouting import RendezvousChange
from taopdp.monitoring.scenario import ExternalObservation
from taopdp.monitoring.setup import RunSetup
from taopdp.monitoring.state import MonitoringState
from taopdp.monitoring.tasks import UavTask, flight_instance, leg_tasks, tasks_after_change
from taopdp.plan import Plan, SolutionStatus, SolveOptions, TerminationCondition
from taopdp.simulation.dataset import GroundTruth

log = logging.getLogger("taopdp.monitoring")

CHECKPOINT_FORMAT = "taopdp-run-checkpoint"


def run_policy(
    instance: Instance,
    gt: GroundTruth,
    policy: str | Policy = "ours",
    flights: int = 20,
    start: float = 0.0,
    coverage: float = 0.0,
    seed: int = 0,
    backend: str = "enum",
    *,
    policy_params: dict[str, Any] | None = None,
    options: SolveOptions | None = None,
    events: Sequence[RendezvousChange] = (),
    fixed_sensors: Sequence[str] = (),
    observations: Sequence[ExternalObservation] = (),
    checkpoint: str | Path | None = None,
    on_flight: Callable[[FlightRecord, int], None] | None = None,
) -> RunResult:
    """Run Algorithm 2 for one policy; deterministic for equal arguments.

    Step 0 sets ``w = D_0`` (eq. 13 levels of the historical averages, the lowest level without
    history) and ``v = 0``. Each flight then: Step 2 turns the monitoring state into weights (the
    policy: ``w = D · f(v)`` with eq. 14 for ``ours``, eq. 15 for ``linear``); Step 1 solves the
    policy's formulation (TAOP-DP, eqs. 1–12, or OTOP-RV, eqs. 16–24) for the UAVs' tasks and
    flies the plan, observing ``(i, j)`` and ``(j, i)`` when an edge is finished; Step 3 sets the
    next tasks. A rendezvous change inside a flight splits it: the flown part counts as a flight,
    then every UAV is re-planned (:mod:`taopdp.monitoring.rerouting`).

    Parameters
    ----------
    instance
        Instance with one GV schedule per UAV (all with the same period = flight duration).
    gt
        Ground truth with every instance edge.
    policy
        Policy object or name (``ours``, ``linear``, ``noinfo``, ``otop-rv``); ``policy_params``
        are passed to its constructor (e.g. ``{"curve": "curve.json"}`` for ``ours``).
    flights
        Number of GV legs (nominal flights); rerouting adds segments.
    start
        Run start in seconds since the dataset's first interval.
    coverage
        Fraction of edges with historical averages (0, 0.25, …, 1).
    seed
        Seeds the coverage subset and the backend (``SolveOptions.seed``).
    backend
        Backend name (``enum``, ``cpsat``, ``highs``, ``greedy``) or a backend object.
    options
        Solve options (default ``SolveOptions(seed=seed, threads=1)``).
    events, fixed_sensors, observations
        Rendezvous changes; edges with fixed sensors (weight 0, observed in every interval);
        other mobile sensors' observations (observed and visited like a UAV visit).
    checkpoint
        JSON Lines file appended after each flight and replayed on the next call.
    on_flight
        Called as ``on_flight(record, legs_done)`` after each flight, once its checkpoint line is
        written (progress bars; an exception raised here interrupts the run resumably).
    """
    t_wall = time.perf_counter()
    pol = get_policy(policy, **(policy_params or {}))
    setup = RunSetup(
        instance,
        gt,
        pol,
        get_backend(backend) if isinstance(backend, str) else backend,
        flights=flights,
        start=start,
        coverage=coverage,
        seed=seed,
        options=options,
        events=tuple(events),
        fixed_sensors=tuple(fixed_sensors),
        observations=tuple(observations),
    )
    log_file = Checkpoint(checkpoint, CHECKPOINT_FORMAT, setup.fingerprint) if checkpoint is not None else None
    replay = _replayed_records(log_file)
    state = MonitoringState.initial(setup)  # Step 0: nothing observed, v = 0
    records: list[FlightRecord] = []
    solver_time = 0.0
    positions = setup.rendezvous(0)
    period = setup.period
    for h in range(flights):
        # Step 3: start where each UAV is, end at the next GV rendezvous, full budget
        tasks = leg_tasks(setup, h, positions)
        pending = setup.events_in_leg(h)
        seg_start, segment = h * period, 0
        while True:  # one pass per flight: the leg, or each segment of a leg split by rerouting
            idx = len(records)
            # Step 2: w from the policy (ours: w = D · f(v), eq. 14; linear: eq. 15); Step 0: w = D_0.
            # The flight instance charges d = w / c (eq. 1).
            weights = _weights(setup, state, seg_start, idx)
            inst_h = flight_instance(setup, tasks, weights, idx)
            # Step 1: solve TAOP-DP (eqs. 1-12) or OTOP-RV (eqs. 16-24), or replay the recorded plan
            if idx < len(replay):
                assert log_file is not None  # replay is empty without a checkpoint
                plan, stats, objective = _replayed_plan(replay[idx], tasks, weights, log_file.path, idx)
            else:
                plan, stats, objective = _solve(setup, inst_h, idx, h, segment)
            solver_time += float(stats.get("wall_time") or 0.0)
            # Step 1, executed: fly the plan (up to a rendezvous change), observing (i, j) and (j, i)
            # when z_ijk is reached (eqs. 11-12); other sensors' observations of the flight with it
            change = pending.pop(0) if pending else None
            seg_end = float(change.time) if change else (h + 1) * period
            last = change is None and h == flights - 1
            external = setup.external_of_flight(idx, seg_start, seg_end, last)
            flown = fly(inst_h, tasks, plan, change, external)
            state.observe(flown.observations)
            rec = FlightRecord(
                index=idx,
                leg=h,
                segment=segment,
                start_time=seg_start,
                end_time=seg_end,
                uavs=[t.to_dict() for t in tasks],
                weights=weights.tolist(),
                plan=plan.to_dict(),
                flown=flown.flown,
                objective=objective,
                solver=stats,
                event=change.to_dict() if change else None,
                observed_edges=[instance.network.edges[e].id for e in flown.observed_edges()],
            )
            records.append(rec)
            if log_file is not None and idx >= len(replay):
                log_file.append(rec.to_dict())
            log.info("flight %d (leg %d.%d): objective %s, %d edges observed", idx, h, segment, objective,
                     len(rec.observed_edges))
            if on_flight:
                on_flight(rec, h + (change is None))
            if change is None:
                positions = {t.id: t.end for t in tasks}  # each UAV is at its rendezvous
                break
            # rerouting: every UAV re-plans from its restart vertex with the remaining budget
            tasks = tasks_after_change(setup, tasks, flown.restarts, change, h)
            seg_start, segment = float(change.time), segment + 1

    if len(replay) > len(records):
        raise CheckpointError(f"{checkpoint}: holds {len(replay)} flights but this run has only {len(records)}")
    return _result(setup, state, records, solver_time, len(replay), t_wall)


def _replayed_records(log_file: Checkpoint | None) -> list[FlightRecord]:
    """The flight records of an existing checkpoint (none without one)."""
    if log_file is None:
        return []
    rows = log_file.replay()
    try:
        records = [FlightRecord.from_dict(r) for r in rows]
    except TypeError as exc:
        raise CheckpointError(f"{log_file.path}: malformed flight record ({exc})") from None
    if records:
        log.info("resuming from %s: %d flights recorded", log_file.path, len(records))
    return records


def _weights(setup: RunSetup, state: MonitoringState, t_now: float, idx: int) -> np.ndarray:
    """Step 2: the policy's weights from the state at ``t_now`` (Step 0's ``D_0`` for flight 0),
    checked, and 0 on edges with fixed sensors."""
    pol = setup.policy
    inputs = state.weight_inputs(t_now, idx)
    w = pol.initial_weights(inputs) if idx == 0 else pol.next_weights(inputs)
    w = np.asarray(w, dtype=float).copy()
    if w.shape != (setup.instance.network.n_edges,) or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise RunError(f"policy {pol.name!r} returned invalid weights for flight {idx}")
    w[setup.fixed] = 0.0
    return w


def _replayed_plan(
    recorded: FlightRecord, tasks: tuple[UavTask, ...], weights: np.ndarray, path: Path, idx: int
) -> tuple[Plan, dict[str, Any], float | None]:
    """Step 1 on replay: the recorded plan, after checking it was planned for these tasks and weights."""
    if (
        recorded.uavs != [t.to_dict() for t in tasks]
        or len(recorded.weights) != len(weights)
        or not np.allclose(recorded.weights, weights, rtol=1e-12, atol=1e-12)
    ):
        raise CheckpointError(
            f"{path}: flight {idx} does not match this run (start a fresh run: delete the checkpoint or use --fresh)"
        )
    return Plan.from_dict(recorded.plan), recorded.solver, recorded.objective


def _solve(
    setup: RunSetup, inst_h: Instance, idx: int, leg: int, segment: int
) -> tuple[Plan, dict[str, Any], float | None]:
    """Step 1: solve the policy's formulation for flight ``idx`` with the run's backend.

    A :class:`KeyboardInterrupt` of the solve propagates (nothing is recorded). The flight fails
    (:class:`FlightError`, not recorded) when the backend raises, returns no plan, or stops with
    ``ERROR`` (an interrupted or broken solve is never flown); ``TIME_LIMIT`` with a plan is a
    flight (the limit was the user's).
    """
    be = setup.backend
    try:
        res = be.solve(inst_h, setup.formulation, setup.options)
    except TaopdpError:
        raise
    except (ValueError, RuntimeError) as exc:
        raise FlightError(f"flight {idx}: backend {be.name!r} failed: {exc}") from exc
    if res.plan is None or res.status is SolutionStatus.NO_SOLUTION:
        detail = "; ".join(f"{u.id}: {u.start}->{u.end} within {u.budget:.1f} s" for u in inst_h.uavs)
        raise FlightError(
            f"flight {idx} (leg {leg}, segment {segment}): backend {be.name!r} found no plan "
            f"({res.termination.value}; {detail}). A new rendezvous may be out of reach, or the time limit too short."
        )
    if res.termination is TerminationCondition.ERROR:
        raise FlightError(
            f"flight {idx} (leg {leg}, segment {segment}): backend {be.name!r} stopped with an error"
            + (f" ({res.message})" if res.message else "")
        )
    return res.plan, _solver_stats(res), res.objective


def _solver_stats(res) -> dict[str, Any]:
    return {
        "backend": res.backend,
        "solver_name": res.solver_name,
        "solver_version": res.solver_version,
        "termination": res.termination.value,
        "status": res.status.value,
        "objective": res.objective,
        "bound": res.bound if res.bound is None or math.isfinite(res.bound) else None,
        "gap": res.gap,
        "wall_time": res.wall_time,
        "message": res.message,
    }


def _result(
    setup: RunSetup,
    state: MonitoringState,
    records: list[FlightRecord],
    solver_time: float,
    replayed: int,
    t_wall: float,
) -> RunResult:
    """Estimation and metrics after the last flight: network MAE per interval, edge and flight."""
    estimate = state.estimate()
    truth = setup.truth
    mae_int, mae_edge, mae = mae_tables(estimate, truth)
    for r in records:
        r.mae = window_mae(mae_int, setup.interval_start, setup.interval, r.start_time, r.end_time)
    return RunResult(
        config=setup.config,
        flights=records,
        edge_ids=tuple(e.id for e in setup.instance.network.edges),
        interval=setup.interval,
        interval_start=setup.interval_start,
        truth=truth,
        estimate=estimate,
        observed=state.observed,
        mae_interval=mae_int,
        mae_edge=mae_edge,
        mae=mae,
        wall_time=time.perf_counter() - t_wall,
        solver_time=solver_time,
        replayed=replayed,
    )
