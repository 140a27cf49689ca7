"""Acceptance criteria of the iterated local search: ``accept(candidate, current, best, it, n)``.

Called after each ruin-and-rebuild round ``it`` of ``n`` with the objective of the rebuilt plan,
of the current plan and of the best plan so far; ``True`` keeps the rebuilt plan as the current
one, ``False`` returns to the current plan. Any callable of that signature can be passed to
:class:`~taopdp.backends.heuristic.backend.GreedyBackend`.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ThresholdAcceptance:
    """Keep a rebuilt plan at most ``ratio·|best|`` worse than the current one; the threshold
    falls linearly to 0 over the rounds (Dueck & Scheuer 1990). The default acceptance."""

    ratio: float = 0.02

    def __call__(self, candidate: float, current: float, best: float, it: int, n: int) -> bool:
        threshold = self.ratio * max(abs(best), 1e-9) * (1 - it / max(n, 1))
        return candidate >= current - threshold


def improving_only(candidate: float, current: float, best: float, it: int, n: int) -> bool:
    """Keep a rebuilt plan only if it is strictly better than the current one (pure descent)."""
    return candidate > current
