"""Adaptive operator selection and the acceptance criterion of the ALNS.

:class:`RouletteWheel`: operator ``i`` is drawn with probability ``w_i / Σ w``; every
``segment`` iterations the weights move towards the mean score per use of the segment,
``w_i ← (1 − r)·w_i + r·s_i / n_i`` (Ropke & Pisinger 2006, §3.4; scores :data:`SCORES`).

:class:`Annealing`: simulated-annealing acceptance (Kirkpatrick et al. 1983) of a candidate worse
by ``δ`` with probability ``exp(−δ / T)``; ``T`` starts at ``start·|best|``, cools geometrically
per iteration and is reheated by the search when it returns to the best plan. Temperatures follow
the iteration count, not the clock, so that the same seed gives the same plan.

:func:`loop_result`: what either ALNS loop (road graphs, dense TOP) returns when it stops.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from taopdp.backends.base import RawSolution
from taopdp.plan import TerminationCondition

if TYPE_CHECKING:
    import random

    from taopdp.backends.alns.pool import RoutePool
    from taopdp.plan import Plan

#: segment scores: new best plan, better than the current plan, accepted though not better
SCORES = {"best": 33.0, "better": 9.0, "accepted": 13.0, "rejected": 0.0}


@dataclass
class RouletteWheel:
    """Roulette-wheel selection among ``n`` operators with adaptive weights.

    Parameters
    ----------
    n
        Number of operators.
    segment
        Iterations per weight update.
    reaction
        Reaction factor ``r`` of the weight update.
    floor
        Smallest weight (an operator is never switched off).
    """

    n: int
    segment: int = 50
    reaction: float = 0.2
    floor: float = 0.05
    weights: list[float] = field(init=False)
    scores: list[float] = field(init=False)
    uses: list[int] = field(init=False)
    ticks: int = field(init=False, default=0)

    def __post_init__(self) -> None:
        self.weights = [1.0] * self.n
        self.scores = [0.0] * self.n
        self.uses = [0] * self.n

    def pick(self, rng: random.Random) -> int:
        x = rng.random() * sum(self.weights)
        for i, w in enumerate(self.weights):
            x -= w
            if x < 0:
                return i
        return self.n - 1

    def reward(self, i: int, outcome: str) -> None:
        """Credit operator ``i`` with the score of ``outcome`` (a key of :data:`SCORES`)."""
        self.scores[i] += SCORES[outcome]
        self.uses[i] += 1
        self.ticks += 1
        if self.ticks % self.segment == 0:
            r = self.reaction
            for j in range(self.n):
                if self.uses[j]:
                    self.weights[j] = max(self.floor, (1 - r) * self.weights[j] + r * self.scores[j] / self.uses[j])
                self.scores[j], self.uses[j] = 0.0, 0


@dataclass
class Annealing:
    """Simulated-annealing acceptance for maximisation.

    Parameters
    ----------
    start
        Start temperature as a fraction of ``|best|``.
    cooling
        Factor per iteration.
    """

    start: float = 0.02
    cooling: float = 0.99
    temperature: float = field(init=False, default=0.0)

    def reheat(self, best: float) -> None:
        self.temperature = self.start * max(abs(best), 1e-9)

    def __call__(self, candidate: float, current: float, rng: random.Random) -> bool:
        t = self.temperature
        self.temperature *= self.cooling
        if candidate >= current:
            return True
        return t > 0 and rng.random() < math.exp((candidate - current) / t)


def iteration_outcome(new_best: bool, accepted: bool, improved: bool) -> str:
    """The reward class of one ALNS iteration for :meth:`RouletteWheel.reward`: ``"best"`` (a new
    best plan, accepted or not), else ``"better"`` (accepted and better than the current plan),
    ``"accepted"`` or ``"rejected"``."""
    if new_best:
        return "best"
    if not accepted:
        return "rejected"
    return "better" if improved else "accepted"


def loop_result(ok: bool, plan: Plan, value: float, log: list[str], iterations: int, found_at: float,
                mips: int, pool: RoutePool | None) -> RawSolution:
    """The solution of a finished ALNS loop: ``TIME_LIMIT`` unless it stopped at its patience
    (``ok``), with the iteration count, the time to the best plan and the pool MIPs in ``info``."""
    term = TerminationCondition.TIME_LIMIT if not ok else TerminationCondition.COMPLETED
    return RawSolution(term, plan=plan, solver_objective=value, log="\n".join(log),
                       info={"iterations": iterations, "time_to_best": found_at, "pool_mips": mips,
                             "pool_routes": len(pool) if pool is not None else 0})
