"""Algorithm 2: the multi-flight driver.

:func:`run_policy` runs one policy for ``flights`` GV legs against a ground truth:

Step 0
    ``D_0``: eq. 13 levels of the historical averages of the covered edges (a seeded random
    subset of ``round(coverage · |E|)`` edges; nested across coverage levels for one seed), the
    lowest level elsewhere; ``v = 0``; ``w = D_0`` (the policy's ``initial_weights``).
Each flight
    Step 1: solve the policy's formulation for the current starts, ends and budgets with the
    chosen backend. Execute the plan in time: traversing ``(i, j)``, finished at time ``z``,
    observes ``(i, j)`` and ``(j, i)`` for the 10-minute interval containing ``z`` (an instant on
    an interval boundary belongs to the interval that ends there).
    Step 2: ``v_e = t_end − (time of the latest observation of e)`` (equal to the paper's
    ``T_h − Σ_k z`` if visited, ``v + T_h`` otherwise, with ``v = 0`` at the run start);
    ``D = eq. 13`` level of the latest estimate (latest observation, else historical average,
    else 0); ``w`` from the policy (``D · f(v)`` for ``ours``); ``d = w / c``.
    Step 3: next start = where each UAV is, next end = next GV rendezvous, next budget = full.
Rerouting
    a :class:`~taopdp.monitoring.rerouting.RendezvousChange` inside a flight splits it: the
    flown part counts as a flight for Step 2, then all UAVs are re-planned from the vertex each
    reaches next with the remaining budget (see :mod:`taopdp.monitoring.rerouting`).
Integration hooks
    ``fixed_sensors`` (edge ids): weight 0 in every flight and observed in every interval;
    ``observations`` (other mobile sensors): each observes its edge at its time and resets its
    revisit interval like a UAV visit.

Every flight (a leg, or a segment of a rerouted leg) is one :class:`FlightRecord`. With a
``checkpoint`` path the records are written atomically after each flight; a later call with the
same arguments replays the recorded plans (no solve is repeated) and continues, so a run
interrupted after flight ``k`` and resumed equals an uninterrupted one.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from taopdp.backends import get_backend
from taopdp.errors import TaopdpError, UnsupportedError
from taopdp.formulations import get_formulation
from taopdp.formulations.base import walk
from taopdp.instance import Instance, atomic_write_text, instance_to_dict
from taopdp.monitoring.errors import CheckpointError, DatasetError, RunError, ScenarioError
from taopdp.monitoring.estimation import LOWEST_LEVEL, demand_levels, fingerprint, forward_fill, instance_flow
from taopdp.monitoring.metrics import mae_tables, window_mae
from taopdp.monitoring.policies import Policy, WeightInputs, get_policy
from taopdp.monitoring.rerouting import RendezvousChange, cut_route
from taopdp.monitoring.scenario import ExternalObservation
from taopdp.plan import Plan, Route, SolutionStatus, SolveOptions

log = logging.getLogger("taopdp.monitoring")

RUN_FORMAT = "taopdp-run"
CHECKPOINT_FORMAT = "taopdp-run-checkpoint"
#: Budget given to a UAV whose remaining budget is (numerically) zero after a cut: it must stay.
MIN_BUDGET = 1e-6


@dataclass
class FlightRecord:
    """One executed flight: inputs, plan, solver figures, what was flown and observed."""

    index: int  # 0-based over all flights (segments included)
    leg: int  # GV leg (nominal flight) it belongs to
    segment: int  # 0 unless the leg was split by rerouting
    start_time: float  # s since run start
    end_time: float
    uavs: list[dict[str, Any]]  # id, start, end, budget, depart (absolute s)
    weights: list[float]
    plan: dict[str, list[int]]
    flown: dict[str, list[int]]
    objective: float | None
    solver: dict[str, Any]
    event: dict[str, Any] | None = None
    observed_edges: list[str] = field(default_factory=list)
    mae: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FlightRecord:
        return cls(**d)


@dataclass
class RunResult:
    """Everything one run produced (JSON via :meth:`to_dict`, CSVs via :func:`write_outputs`)."""

    config: dict[str, Any]
    flights: list[FlightRecord]
    edge_ids: tuple[str, ...]
    interval: float
    interval_start: np.ndarray  # (N,) run time (s) at which each horizon interval starts
    truth: np.ndarray  # (E, N)
    estimate: np.ndarray  # (E, N)
    observed: np.ndarray  # (E, N) bool
    mae_interval: np.ndarray  # (N,)
    mae_edge: np.ndarray  # (E,)
    mae: float
    wall_time: float
    solver_time: float
    replayed: int = 0  # flights taken from a checkpoint

    @property
    def driver_time(self) -> float:
        return max(0.0, self.wall_time - self.solver_time)

    @property
    def mae_flight(self) -> list[float]:
        return [f.mae for f in self.flights]

    def summary_line(self) -> str:
        c = self.config
        return (
            f"policy={c['policy']['name']} backend={c['backend']} flights={len(self.flights)} "
            f"coverage={100 * c['coverage']:g}% seed={c['seed']} MAE={self.mae:.4f} veh/10min "
            f"solver={self.solver_time:.2f}s driver={self.driver_time:.2f}s"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": RUN_FORMAT,
            "version": 1,
            "config": self.config,
            "summary": {
                "mae": self.mae,
                "flights": len(self.flights),
                "wall_time": self.wall_time,
                "solver_time": self.solver_time,
                "driver_time": self.driver_time,
                "replayed_flights": self.replayed,
                "observed_fraction": float(self.observed.mean()) if self.observed.size else 0.0,
            },
            "mae_flight": self.mae_flight,
            "mae_interval": self.mae_interval.tolist(),
            "interval_start": self.interval_start.tolist(),
            "edge_ids": list(self.edge_ids),
            "flights": [f.to_dict() for f in self.flights],
        }

    def comparable(self) -> dict[str, Any]:
        """The deterministic part of the output (no timings): equal for equal inputs."""
        d = self.to_dict()
        d.pop("summary")
        for f in d["flights"]:
            f["solver"] = {k: v for k, v in f["solver"].items() if k != "wall_time"}
        return d


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------


def coverage_mask(n_edges: int, coverage: float, seed: int) -> np.ndarray:
    """Seeded random subset of ``round(coverage · n)`` edges with history (nested in coverage)."""
    if not 0.0 <= coverage <= 1.0:
        raise DatasetError(f"historical coverage must be in [0, 1] (a fraction), got {coverage!r}")
    perm = np.random.default_rng(np.random.SeedSequence([int(seed), 0xC0FE])).permutation(n_edges)
    mask = np.zeros(n_edges, dtype=bool)
    mask[perm[: int(math.floor(coverage * n_edges + 0.5))]] = True
    return mask


def _hash_json(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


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


# ---------------------------------------------------------------------------------------------
# the driver
# ---------------------------------------------------------------------------------------------


def run_policy(
    instance: Instance,
    gt,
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

    Parameters
    ----------
    instance
        Instance with one GV schedule per UAV (all with the same period = flight duration).
    gt
        Ground truth (:class:`taopdp.simulation.dataset.GroundTruth`) with every instance edge.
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
        Rerouting events and the integration hooks (see the module docstring).
    checkpoint
        File written atomically after each flight and replayed on the next call.
    on_flight
        Called as ``on_flight(record, legs_done)`` after each flight, once its checkpoint is
        written (progress bars; an exception raised here interrupts the run resumably).
    """
    t_wall = time.perf_counter()
    pol = get_policy(policy, **(policy_params or {}))
    formulation = get_formulation(pol.formulation, **pol.formulation_params())
    be = get_backend(backend) if isinstance(backend, str) else backend
    if not be.supports(formulation):
        raise UnsupportedError(
            f"backend {be.name!r} does not support formulation {formulation.name!r} "
            f"needed by policy {pol.name!r}"
        )
    if isinstance(flights, bool) or not isinstance(flights, int) or flights < 1:
        raise RunError(f"flights must be a positive integer, got {flights!r}")
    if not (math.isfinite(start) and start >= 0):
        raise RunError(f"start must be >= 0 seconds since the dataset start, got {start!r}")
    opts = options or SolveOptions(seed=seed, threads=1)

    # -- GV schedules ------------------------------------------------------------------------
    sched = {g.uav: g for g in instance.gv_schedules}
    missing = [u.id for u in instance.uavs if u.id not in sched]
    if missing:
        raise RunError(
            f"instance {instance.name!r}: UAV {missing[0]!r} has no GV schedule; the driver needs "
            "one per UAV (gv_schedules in the instance file)"
        )
    periods = {g.period for g in sched.values()}
    if len(periods) != 1:
        raise RunError(f"GV schedules must share one period (the flight duration), got {sorted(periods)}")
    period = periods.pop()
    if len({g.offset for g in sched.values()}) != 1:
        raise RunError(
            "GV schedules must share one offset: the driver starts every UAV's first flight at the run start"
        )
    horizon = flights * period

    # -- ground truth on the horizon ---------------------------------------------------------
    net = instance.network
    n_edges = net.n_edges
    values = instance_flow(gt, instance)
    dt = float(gt.interval)
    n0 = int(math.floor(start / dt + 1e-9))
    n1 = int(math.ceil((start + horizon) / dt - 1e-9))
    if n1 > values.shape[1]:
        raise DatasetError(
            f"dataset covers {values.shape[1] * dt:g} s ({values.shape[1]} intervals of {dt:g} s) "
            f"but the run needs up to {start + horizon:g} s ({flights} flights of {period:g} s "
            f"from start {start:g} s); lower --flights or --start"
        )
    truth = values[:, n0:n1]
    n_int = truth.shape[1]
    interval_start = np.arange(n0, n1) * dt - start

    def obs_interval(t: float) -> int:
        x = (start + t) / dt
        n = math.ceil(x - 1e-9) - 1 if x > 1e-9 else 0
        return min(max(n - n0, 0), n_int - 1)

    # -- history, Step 0 ---------------------------------------------------------------------
    covered = coverage_mask(n_edges, coverage, seed)
    hist = values.mean(axis=1)
    prior = np.where(covered, hist, 0.0)
    demand0 = np.where(covered, demand_levels(hist), float(LOWEST_LEVEL))

    fixed = np.zeros(n_edges, dtype=bool)
    for eid in fixed_sensors:
        if eid not in net.edge_by_id:
            raise ScenarioError(f"fixed sensor on unknown edge {eid!r}")
        fixed[net.edge_by_id[eid]] = True
    ext = sorted(observations, key=lambda o: (o.time, o.edge))
    for ob in ext:
        if ob.edge not in net.edge_by_id:
            raise ScenarioError(f"observation of unknown edge {ob.edge!r}")
        if not 0 <= ob.time <= horizon:
            raise ScenarioError(
                f"observation of {ob.edge!r} at {ob.time:g} s is outside the run (0..{horizon:g} s)"
            )
    uav_ids = {u.id for u in instance.uavs}
    evs = sorted(events, key=lambda e: e.time)
    for ev in evs:
        if ev.uav not in uav_ids:
            raise ScenarioError(f"rendezvous change for unknown UAV {ev.uav!r}")
        if ev.vertex not in net.node_by_id:
            raise ScenarioError(f"rendezvous change to vertex {ev.vertex}, which is not in the network")
        leg, off = divmod(ev.time, period)
        if not (0 < ev.time < horizon) or off < 1e-9 or period - off < 1e-9:
            raise ScenarioError(
                f"rendezvous change at {ev.time:g} s must fall strictly inside a flight "
                f"(flights are {period:g} s long, the run lasts {horizon:g} s)"
            )

    # -- configuration fingerprint (checkpoints) ---------------------------------------------
    config = {
        "instance": instance.name,
        "instance_hash": _hash_json(instance_to_dict(instance)),
        "dataset": json.loads(json.dumps(dict(getattr(gt, "metadata", {}) or {}), default=str)),
        "dataset_hash": fingerprint(gt),
        "policy": pol.to_dict(),
        "formulation": formulation.name,
        "backend": be.name,
        "flights": flights,
        "start": start,
        "coverage": coverage,
        "seed": seed,
        "flight_duration": period,
        "data_interval": dt,
        "options": {k: v for k, v in asdict(opts).items() if k != "verbose"},
        "events": [e.to_dict() for e in evs],
        "fixed_sensors": list(fixed_sensors),
        "observations": [o.to_dict() for o in ext],
        "covered_edges": [net.edges[k].id for k in np.flatnonzero(covered)],
    }
    key = {k: v for k, v in config.items() if k != "dataset"}
    replay: list[FlightRecord] = []
    if checkpoint is not None and Path(checkpoint).exists():
        replay = _read_checkpoint(checkpoint, key)
        log.info("resuming from %s: %d flights recorded", checkpoint, len(replay))

    # -- state -------------------------------------------------------------------------------
    observed = np.zeros((n_edges, n_int), dtype=bool)
    observed[fixed, :] = True
    ever = fixed.copy()
    last_value = np.zeros(n_edges)
    last_time = np.full(n_edges, -np.inf)
    last_visit = np.zeros(n_edges)  # v = t − last_visit; v = 0 at the run start
    position = {g.uav: g.vertex_at(0) for g in sched.values()}
    reverse = net.reverse
    records: list[FlightRecord] = []
    solver_time = 0.0
    n_replayed = 0

    def observe(e: int, t: float) -> None:
        n = obs_interval(t)
        observed[e, n] = True
        ever[e] = True
        if t >= last_time[e]:
            last_time[e] = t
            last_value[e] = truth[e, n]
        last_visit[e] = max(last_visit[e], t)

    def inputs(t_now: float, idx: int) -> WeightInputs:
        est_now = np.where(ever, last_value, prior)
        rev = np.maximum(0.0, t_now - last_visit)
        rev[fixed] = 0.0
        return WeightInputs(
            demand=demand_levels(est_now),
            initial_demand=demand0,
            revisit=rev,
            flight_duration=period,
            data_interval=dt,
            flight=idx,
        )

    def checkpoint_write() -> None:
        if checkpoint is None:
            return
        atomic_write_text(
            checkpoint,
            json.dumps(
                {
                    "format": CHECKPOINT_FORMAT,
                    "version": 1,
                    "key": key,
                    "flights": [r.to_dict() for r in records],
                }
            )
            + "\n",
        )

    ext_pos = 0
    uav_by_id = {u.id: u for u in instance.uavs}
    for h in range(flights):
        leg_start, leg_end = h * period, (h + 1) * period
        ends = {u: sched[u].vertex_at(h + 1) for u in sched}
        depart = {u: leg_start for u in sched}
        budget = {u: uav_by_id[u].budget for u in sched}
        pending = [e for e in evs if leg_start < e.time < leg_end]
        seg_start, segment = leg_start, 0
        while True:
            idx = len(records)
            winp = inputs(seg_start, idx)
            w = pol.initial_weights(winp) if idx == 0 else pol.next_weights(winp)
            w = np.asarray(w, dtype=float).copy()
            if w.shape != (n_edges,) or not np.all(np.isfinite(w)) or np.any(w < 0):
                raise RunError(f"policy {pol.name!r} returned invalid weights for flight {idx}")
            w[fixed] = 0.0
            uavs = [
                replace(u, start=position[u.id], end=ends[u.id], budget=budget[u.id]) for u in instance.uavs
            ]
            inst_h = replace(instance.with_weights(w).with_uavs(uavs), name=f"{instance.name}#flight{idx}")
            uav_rows = [
                {"id": u.id, "start": u.start, "end": u.end, "budget": u.budget, "depart": depart[u.id]}
                for u in uavs
            ]
            if idx < len(replay):
                rec0 = replay[idx]
                if (
                    rec0.uavs != uav_rows
                    or len(rec0.weights) != n_edges
                    or not np.allclose(rec0.weights, w, rtol=1e-12, atol=1e-12)
                ):
                    raise CheckpointError(
                        f"{checkpoint}: flight {idx} does not match this run "
                        "(start a fresh run: delete the checkpoint or use --fresh)"
                    )
                plan = Plan.from_dict(rec0.plan)
                stats, objective = rec0.solver, rec0.objective
                n_replayed += 1
            else:
                try:
                    res = be.solve(inst_h, formulation, opts)
                except TaopdpError:
                    raise
                except (ValueError, RuntimeError) as exc:
                    raise RunError(f"flight {idx}: backend {be.name!r} failed: {exc}") from exc
                if res.plan is None or res.status is SolutionStatus.NO_SOLUTION:
                    detail = "; ".join(f"{u.id}: {u.start}->{u.end} within {u.budget:.1f} s" for u in uavs)
                    raise RunError(
                        f"flight {idx} (leg {h}, segment {segment}): backend {be.name!r} found no plan "
                        f"({res.termination.value}; {detail}). A new rendezvous may be out of reach."
                    )
                plan, stats, objective = res.plan, _solver_stats(res), res.objective
            solver_time += float(stats.get("wall_time") or 0.0)

            ev = pending.pop(0) if pending else None
            seg_end = float(ev.time) if ev else leg_end
            flown: dict[str, list[int]] = {}
            restart: dict[str, tuple[int, float]] = {}
            obs_edges: set[int] = set()
            for u in uavs:
                route = plan.route(u.id)
                wk = walk(inst_h, u, route)
                if ev:
                    cut = cut_route(route.vertices, wk.arrival, depart[u.id], ev.time)
                    vs = cut.flown
                    restart[u.id] = (cut.restart, cut.restart_time)
                else:
                    vs = route.vertices
                flown[u.id] = list(vs)
                for j in range(len(vs) - 1):
                    k = wk.edges[j]
                    t_obs = depart[u.id] + wk.arrival[j + 1]
                    for e in (k, reverse[k]):
                        if e is not None:
                            observe(e, t_obs)
                            obs_edges.add(e)
            last_seg = ev is None and h == flights - 1
            while ext_pos < len(ext) and (ext[ext_pos].time <= seg_end or last_seg):
                e = net.edge_by_id[ext[ext_pos].edge]
                observe(e, ext[ext_pos].time)
                obs_edges.add(e)
                ext_pos += 1
            rec = FlightRecord(
                index=idx,
                leg=h,
                segment=segment,
                start_time=seg_start,
                end_time=seg_end,
                uavs=uav_rows,
                weights=w.tolist(),
                plan=plan.to_dict(),
                flown=flown,
                objective=objective,
                solver=stats,
                event=ev.to_dict() if ev else None,
                observed_edges=[net.edges[e].id for e in sorted(obs_edges)],
            )
            records.append(rec)
            checkpoint_write()
            log.info(
                "flight %d (leg %d.%d): objective %s, %d edges observed",
                idx,
                h,
                segment,
                objective,
                len(obs_edges),
            )
            if on_flight:
                on_flight(rec, h + (ev is None))
            if ev is None:
                for u in sched:
                    position[u] = ends[u]
                break
            for u in sched:
                v_k, t_k = restart[u]
                position[u], depart[u] = v_k, t_k
                budget[u] = max(uav_by_id[u].budget - (t_k - leg_start), MIN_BUDGET)
            ends[ev.uav] = ev.vertex
            seg_start, segment = float(ev.time), segment + 1

    if len(replay) > len(records):
        raise CheckpointError(
            f"{checkpoint}: holds {len(replay)} flights but this run has only {len(records)}"
        )

    # -- estimation and metrics --------------------------------------------------------------
    estimate = forward_fill(truth, observed, prior)
    mae_int, mae_edge, mae = mae_tables(estimate, truth)
    for r in records:
        r.mae = window_mae(mae_int, interval_start, dt, r.start_time, r.end_time)
    wall = time.perf_counter() - t_wall
    return RunResult(
        config=config,
        flights=records,
        edge_ids=tuple(e.id for e in net.edges),
        interval=dt,
        interval_start=interval_start,
        truth=truth,
        estimate=estimate,
        observed=observed,
        mae_interval=mae_int,
        mae_edge=mae_edge,
        mae=mae,
        wall_time=wall,
        solver_time=solver_time,
        replayed=n_replayed,
    )


def _read_checkpoint(path: str | Path, key: dict[str, Any]) -> list[FlightRecord]:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: cannot read checkpoint ({exc}); delete it to start afresh") from None
    if not isinstance(data, dict) or data.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: not a taopdp run checkpoint")
    saved = json.loads(json.dumps(data.get("key")))
    if saved != json.loads(json.dumps(key)):
        diff = sorted(
            k
            for k in set(saved or {}) | set(key)
            if (saved or {}).get(k) != json.loads(json.dumps(key)).get(k)
        )
        raise CheckpointError(
            f"{path}: checkpoint belongs to a different run (differs in: {', '.join(diff)}); "
            "delete it or pass --fresh"
        )
    try:
        return [FlightRecord.from_dict(r) for r in data.get("flights", [])]
    except TypeError as exc:
        raise CheckpointError(f"{path}: malformed flight record ({exc})") from None


# ---------------------------------------------------------------------------------------------
# outputs
# ---------------------------------------------------------------------------------------------


def output_paths(output: str | Path) -> dict[str, Path]:
    """``run.json`` → ``run.json``, ``run-mae-interval.csv``, ``run-mae-edge.csv``,
    ``run.checkpoint.json``."""
    p = Path(output)
    stem = p.with_suffix("") if p.suffix == ".json" else p
    return {
        "json": p if p.suffix == ".json" else p.with_suffix(".json"),
        "mae_interval": stem.parent / f"{stem.name}-mae-interval.csv",
        "mae_edge": stem.parent / f"{stem.name}-mae-edge.csv",
        "checkpoint": stem.parent / f"{stem.name}.checkpoint.json",
        "routes_png": stem.parent / f"{stem.name}-routes.png",
        "mae_png": stem.parent / f"{stem.name}-mae.png",
    }


def write_outputs(result: RunResult, output: str | Path) -> dict[str, Path]:
    """Write the run JSON and the two MAE CSVs (atomically); return their paths."""
    paths = output_paths(output)
    atomic_write_text(paths["json"], json.dumps(result.to_dict(), indent=1) + "\n")
    buf = io.StringIO()
    wr = csv.writer(buf)
    wr.writerow(["interval", "t_start_s", "mae", "observed_fraction"])
    for n, (t, m) in enumerate(zip(result.interval_start, result.mae_interval, strict=True)):
        wr.writerow([n, f"{t:g}", f"{m:.6f}", f"{result.observed[:, n].mean():.6f}"])
    atomic_write_text(paths["mae_interval"], buf.getvalue())
    buf = io.StringIO()
    wr = csv.writer(buf)
    wr.writerow(["edge", "mae", "observed_intervals"])
    for e, m, o in zip(result.edge_ids, result.mae_edge, result.observed.sum(axis=1), strict=True):
        wr.writerow([e, f"{m:.6f}", int(o)])
    atomic_write_text(paths["mae_edge"], buf.getvalue())
    return paths


def flight_plans(result: RunResult) -> list[Plan]:
    """The flown routes of every flight as plans (for plotting)."""
    return [Plan(tuple(Route(u, tuple(vs)) for u, vs in f.flown.items())) for f in result.flights]
