"""The frozen, validated inputs of one multi-flight run and the data derived from them.

:class:`RunSetup` is what :func:`taopdp.monitoring.driver.run_policy` builds from its arguments
before the first flight: the instance, the ground truth, the resolved policy, formulation and
backend, and the run's inputs. Everything is checked in ``__post_init__`` (every error says what
to change); derived data (the ground truth on the run's horizon, the historical prior of Step 0,
the fingerprint that identifies the run in checkpoints) is computed once, on first use.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from taopdp.errors import UnsupportedError
from taopdp.formulations import get_formulation
from taopdp.instance import GVSchedule, Instance, instance_to_dict
from taopdp.monitoring.errors import DatasetError, RunError, ScenarioError
from taopdp.monitoring.estimation import LOWEST_LEVEL, demand_levels, fingerprint, instance_flow
from taopdp.monitoring.rerouting import RendezvousChange
from taopdp.monitoring.scenario import ExternalObservation
from taopdp.plan import SolveOptions
from taopdp.simulation.dataset import GroundTruth

if TYPE_CHECKING:
    from taopdp.backends.base import Backend
    from taopdp.formulations.base import Formulation
    from taopdp.monitoring.policies import Policy


def _check_fraction(coverage: float) -> None:
    if not 0.0 <= coverage <= 1.0:
        raise DatasetError(f"historical coverage must be in [0, 1] (a fraction), got {coverage!r}")


def coverage_mask(n_edges: int, coverage: float, seed: int) -> np.ndarray:
    """Seeded random subset of ``round(coverage · n)`` edges with history (nested in coverage)."""
    _check_fraction(coverage)
    perm = np.random.default_rng(np.random.SeedSequence([int(seed), 0xC0FE])).permutation(n_edges)
    mask = np.zeros(n_edges, dtype=bool)
    mask[perm[: int(math.floor(coverage * n_edges + 0.5))]] = True
    return mask


def _hash_json(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


@dataclass(frozen=True, eq=False)
class RunSetup:
    """One run of Algorithm 2, validated.

    Parameters
    ----------
    instance
        Instance with one GV schedule per UAV (one common period = the flight duration ``T_h``,
        one common offset).
    ground_truth
        The dataset, with every instance edge; it must cover ``[start, start + flights · T_h]``.
    policy
        The weight-update policy (its formulation is resolved into :attr:`formulation`).
    backend
        A backend that supports the policy's formulation.
    flights
        Number of GV legs (nominal flights); rerouting adds segments.
    start
        Run start in seconds since the dataset's first interval.
    coverage
        Fraction of edges with historical averages (0, 0.25, …, 1).
    seed
        Seeds the coverage subset (and the backend through the default ``options``).
    options
        Solve options; ``None`` means ``SolveOptions(seed=seed, threads=1)``.
    events
        Rendezvous changes, each strictly inside a flight (stored sorted by time).
    fixed_sensors
        Edge ids with fixed sensors: weight 0 in every flight, observed in every interval.
    observations
        Observations of other mobile sensors within the run (stored sorted by time, edge).
    """

    instance: Instance
    ground_truth: GroundTruth
    policy: Policy
    backend: Backend
    flights: int = 20
    start: float = 0.0
    coverage: float = 0.0
    seed: int = 0
    options: SolveOptions | None = None
    events: tuple[RendezvousChange, ...] = ()
    fixed_sensors: tuple[str, ...] = ()
    observations: tuple[ExternalObservation, ...] = ()
    formulation: Formulation = field(init=False)

    def __post_init__(self) -> None:
        # frozen: normalise the inputs once, through object.__setattr__
        object.__setattr__(self, "options", self.options or SolveOptions(seed=self.seed, threads=1))
        object.__setattr__(self, "events", tuple(sorted(self.events, key=lambda e: e.time)))
        object.__setattr__(self, "fixed_sensors", tuple(self.fixed_sensors))
        object.__setattr__(self, "observations", tuple(sorted(self.observations, key=lambda o: (o.time, o.edge))))
        object.__setattr__(
            self, "formulation", get_formulation(self.policy.formulation, **self.policy.formulation_params())
        )
        if not self.backend.supports(self.formulation):
            raise UnsupportedError(
                f"backend {self.backend.name!r} does not support formulation {self.formulation.name!r} "
                f"needed by policy {self.policy.name!r}"
            )
        flights = self.flights
        if isinstance(flights, bool) or not isinstance(flights, int) or flights < 1:
            raise RunError(f"flights must be a positive integer, got {flights!r}")
        if not (math.isfinite(self.start) and self.start >= 0):
            raise RunError(f"start must be >= 0 seconds since the dataset start, got {self.start!r}")
        self._check_schedules()
        self._check_horizon()
        _check_fraction(self.coverage)
        self._check_sensors()
        self._check_events()

    # -- validation ------------------------------------------------------------------------------

    def _check_schedules(self) -> None:
        inst = self.instance
        sched = self.schedules
        missing = [u.id for u in inst.uavs if u.id not in sched]
        if missing:
            raise RunError(
                f"instance {inst.name!r}: UAV {missing[0]!r} has no GV schedule; the driver needs "
                "one per UAV (gv_schedules in the instance file)"
            )
        periods = {g.period for g in sched.values()}
        if len(periods) != 1:
            raise RunError(f"GV schedules must share one period (the flight duration), got {sorted(periods)}")
        if len({g.offset for g in sched.values()}) != 1:
            raise RunError(
                "GV schedules must share one offset: the driver starts every UAV's first flight at the run start"
            )

    def _check_horizon(self) -> None:
        n_data, dt = self.flow.shape[1], self.interval
        if self.window[1] > n_data:
            raise DatasetError(
                f"dataset covers {n_data * dt:g} s ({n_data} intervals of {dt:g} s) "
                f"but the run needs up to {self.start + self.horizon:g} s ({self.flights} flights of "
                f"{self.period:g} s from start {self.start:g} s); lower --flights or --start"
            )

    def _check_sensors(self) -> None:
        edges = self.instance.network.edge_by_id
        for eid in self.fixed_sensors:
            if eid not in edges:
                raise ScenarioError(f"fixed sensor on unknown edge {eid!r}")
        for ob in self.observations:
            if ob.edge not in edges:
                raise ScenarioError(f"observation of unknown edge {ob.edge!r}")
            if not 0 <= ob.time <= self.horizon:
                raise ScenarioError(
                    f"observation of {ob.edge!r} at {ob.time:g} s is outside the run (0..{self.horizon:g} s)"
                )

    def _check_events(self) -> None:
        uav_ids = {u.id for u in self.instance.uavs}
        period, horizon = self.period, self.horizon
        for ev in self.events:
            if ev.uav not in uav_ids:
                raise ScenarioError(f"rendezvous change for unknown UAV {ev.uav!r}")
            if ev.vertex not in self.instance.network.node_by_id:
                raise ScenarioError(f"rendezvous change to vertex {ev.vertex}, which is not in the network")
            off = ev.time % period
            if not (0 < ev.time < horizon) or off < 1e-9 or period - off < 1e-9:
                raise ScenarioError(
                    f"rendezvous change at {ev.time:g} s must fall strictly inside a flight "
                    f"(flights are {period:g} s long, the run lasts {horizon:g} s)"
                )

    # -- timing ----------------------------------------------------------------------------------

    @cached_property
    def schedules(self) -> dict[str, GVSchedule]:
        """GV schedule of each UAV (by UAV id)."""
        return {g.uav: g for g in self.instance.gv_schedules}

    @property
    def period(self) -> float:
        """``T_h``: the flight duration, the GV schedules' common period (s)."""
        return next(iter(self.schedules.values())).period

    @property
    def horizon(self) -> float:
        """Run length ``flights · T_h`` (s)."""
        return self.flights * self.period

    @property
    def interval(self) -> float:
        """Δt of the ground truth (s)."""
        return float(self.ground_truth.interval)

    def rendezvous(self, h: int) -> dict[str, int]:
        """Vertex of each UAV's GV at the start of leg ``h`` (the end of leg ``h − 1``)."""
        return {u: g.vertex_at(h) for u, g in self.schedules.items()}

    def events_in_leg(self, h: int) -> list[RendezvousChange]:
        """The rendezvous changes announced during leg ``h``, in time order."""
        lo, hi = h * self.period, (h + 1) * self.period
        return [e for e in self.events if lo < e.time < hi]

    def external_between(self, after: float, until: float) -> list[ExternalObservation]:
        """The other sensors' observations at times in ``(after, until]``, in time order."""
        return [o for o in self.observations if after < o.time <= until]

    def external_of_flight(self, index: int, start: float, end: float, last: bool) -> list[ExternalObservation]:
        """The other sensors' observations flown with flight ``index`` (run time ``start`` to
        ``end``): the first flight also takes those before it, the last one those after it."""
        return self.external_between(-math.inf if index == 0 else start, math.inf if last else end)

    # -- the ground truth on the run's horizon ---------------------------------------------------

    @cached_property
    def flow(self) -> np.ndarray:
        """``(E, T)`` flow of the whole dataset, rows in the instance's edge order."""
        return instance_flow(self.ground_truth, self.instance)

    @cached_property
    def window(self) -> tuple[int, int]:
        """Dataset intervals ``[n0, n1)`` covering the run."""
        dt = self.interval
        n0 = int(math.floor(self.start / dt + 1e-9))
        n1 = int(math.ceil((self.start + self.horizon) / dt - 1e-9))
        return n0, n1

    @cached_property
    def truth(self) -> np.ndarray:
        """``(E, N)`` flow on the run's intervals."""
        n0, n1 = self.window
        return self.flow[:, n0:n1]

    @cached_property
    def interval_start(self) -> np.ndarray:
        """``(N,)`` run time (s) at which each of the run's intervals starts."""
        n0, n1 = self.window
        return np.arange(n0, n1) * self.interval - self.start

    def interval_index(self, t: float) -> int:
        """Column of :attr:`truth` observed at run time ``t``: the interval containing ``t``; an
        instant on an interval boundary belongs to the interval that ends there."""
        x = (self.start + t) / self.interval
        n = math.ceil(x - 1e-9) - 1 if x > 1e-9 else 0
        return min(max(n - self.window[0], 0), self.truth.shape[1] - 1)

    # -- Step 0: history -------------------------------------------------------------------------

    @cached_property
    def covered(self) -> np.ndarray:
        """``(E,)`` bool: edges with a historical average (:func:`coverage_mask`)."""
        return coverage_mask(self.instance.network.n_edges, self.coverage, self.seed)

    @cached_property
    def history(self) -> np.ndarray:
        """``(E,)`` historical average flow of every edge (the mean over the whole dataset)."""
        return self.flow.mean(axis=1)

    @cached_property
    def prior(self) -> np.ndarray:
        """``(E,)`` estimate before an edge's first observation: its historical average, else 0."""
        return np.where(self.covered, self.history, 0.0)

    @cached_property
    def initial_demand(self) -> np.ndarray:
        """``D_0``: eq. 13 level of the historical average, the lowest level without history."""
        return np.where(self.covered, demand_levels(self.history), float(LOWEST_LEVEL))

    @cached_property
    def fixed(self) -> np.ndarray:
        """``(E,)`` bool: edges with a fixed sensor."""
        mask = np.zeros(self.instance.network.n_edges, dtype=bool)
        for eid in self.fixed_sensors:
            mask[self.instance.network.edge_by_id[eid]] = True
        return mask

    # -- identity ----------------------------------------------------------------------------------

    @cached_property
    def config(self) -> dict[str, Any]:
        """Every input of the run (recorded in the run JSON)."""
        inst, net = self.instance, self.instance.network
        assert self.options is not None  # set by __post_init__
        return {
            "instance": inst.name,
            "instance_hash": _hash_json(instance_to_dict(inst)),
            "dataset": json.loads(json.dumps(dict(self.ground_truth.metadata), default=str)),
            "dataset_hash": fingerprint(self.ground_truth),
            "policy": self.policy.to_dict(),
            "formulation": self.formulation.name,
            "backend": self.backend.name,
            "flights": self.flights,
            "start": self.start,
            "coverage": self.coverage,
            "seed": self.seed,
            "flight_duration": self.period,
            "data_interval": self.interval,
            "options": {k: v for k, v in asdict(self.options).items() if k != "verbose"},
            "events": [e.to_dict() for e in self.events],
            "fixed_sensors": list(self.fixed_sensors),
            "observations": [o.to_dict() for o in self.observations],
            "covered_edges": [net.edges[k].id for k in np.flatnonzero(self.covered)],
        }

    @property
    def fingerprint(self) -> dict[str, Any]:
        """The checkpoint key: :attr:`config` without the dataset's provenance (its content hash
        stays)."""
        return {k: v for k, v in self.config.items() if k != "dataset"}
