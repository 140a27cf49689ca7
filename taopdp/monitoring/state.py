"""What the fleet knows about the traffic between flights: the monitoring state of Algorithm 2.

Per edge: which of the run's intervals were observed, the latest observation (value and time) and
the time of the latest visit. From it come the weight inputs of Step 2 (demand levels ``D`` of the
latest estimates and revisit intervals ``v``) and, after the last flight, the estimate of every
``(edge, interval)`` (latest observation, else historical average, else 0; DESIGN §4).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from taopdp.monitoring.estimation import demand_levels, forward_fill
from taopdp.monitoring.policies import WeightInputs
from taopdp.monitoring.setup import RunSetup


@dataclass(frozen=True)
class Observation:
    """A sensor traversed edge ``edge`` (instance position) at run time ``time`` (s)."""

    edge: int
    time: float


@dataclass(eq=False)
class MonitoringState:
    """Observations so far, per edge (arrays over the instance's edges).

    Attributes
    ----------
    setup
        The run.
    observed
        ``(E, N)`` bool: the edge was observed during that interval of the run.
    ever
        ``(E,)`` bool: the edge has been observed at least once.
    last_value
        ``(E,)`` flow seen by the latest observation.
    last_time
        ``(E,)`` time of the latest observation (``-inf`` before the first).
    last_visit
        ``(E,)`` time of the latest visit, 0 at the run start (``v = t − last_visit``).
    """

    setup: RunSetup
    observed: np.ndarray
    ever: np.ndarray
    last_value: np.ndarray
    last_time: np.ndarray
    last_visit: np.ndarray

    @classmethod
    def initial(cls, setup: RunSetup) -> MonitoringState:
        """Step 0: nothing observed but the fixed sensors' edges, ``v = 0`` everywhere."""
        n_edges, n_int = setup.truth.shape
        observed = np.zeros((n_edges, n_int), dtype=bool)
        observed[setup.fixed, :] = True
        return cls(
            setup=setup,
            observed=observed,
            ever=setup.fixed.copy(),
            last_value=np.zeros(n_edges),
            last_time=np.full(n_edges, -np.inf),
            last_visit=np.zeros(n_edges),
        )

    def observe(self, observations: Iterable[Observation]) -> None:
        """Record observations in order: each sees the ground truth of its edge for the interval
        containing its time and resets the edge's revisit interval."""
        setup = self.setup
        for ob in observations:
            e, t = ob.edge, ob.time
            n = setup.interval_index(t)
            self.observed[e, n] = True
            self.ever[e] = True
            if t >= self.last_time[e]:
                self.last_time[e] = t
                self.last_value[e] = setup.truth[e, n]
            self.last_visit[e] = max(self.last_visit[e], t)

    def weight_inputs(self, t_now: float, flight: int) -> WeightInputs:
        """Algorithm 2, Step 2 at time ``t_now`` for flight (segment) ``flight``.

        ``D`` = eq. 13 level of the latest estimate (latest observation, else historical average,
        else 0); ``v_e = t_now − (latest visit of e)``, which is the paper's
        ``T_h − Σ_k (z_ijk + z_jik)`` for an edge visited in the last flight and ``v + T_h``
        otherwise; ``v = 0`` on fixed-sensor edges.
        """
        setup = self.setup
        estimate_now = np.where(self.ever, self.last_value, setup.prior)
        revisit = np.maximum(0.0, t_now - self.last_visit)
        revisit[setup.fixed] = 0.0
        return WeightInputs(
            demand=demand_levels(estimate_now),
            initial_demand=setup.initial_demand,
            revisit=revisit,
            flight_duration=setup.period,
            data_interval=setup.interval,
            flight=flight,
            estimate=estimate_now,
            observed=self.ever.copy(),
            covered=setup.covered,
        )

    def estimate(self) -> np.ndarray:
        """``(E, N)`` estimate of every edge and interval of the run from the observations."""
        return forward_fill(self.setup.truth, self.observed, self.setup.prior)
