"""Each UAV's task for the next flight: Algorithm 2, Step 3, and the re-plan after a rerouting cut.

A task is where the UAV starts, where it must end (its GV rendezvous), its budget and when it
departs. A leg starts where each UAV is, ends at the next GV rendezvous and has the full budget;
after a rendezvous change at ``τ`` each UAV re-plans from the vertex it reaches next (at
``τ_k ≥ τ``) with the remaining budget ``budget − (τ_k − leg start)`` (DESIGN §4).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from taopdp.instance import Instance
from taopdp.monitoring.rerouting import RendezvousChange
from taopdp.monitoring.setup import RunSetup

#: Budget given to a UAV whose remaining budget is (numerically) zero after a cut: it must stay.
MIN_BUDGET = 1e-6


@dataclass(frozen=True)
class UavTask:
    """One UAV's task for one flight (vertices are node ids, times seconds since the run start)."""

    id: str
    start: int
    end: int
    budget: float
    depart: float

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "start": self.start, "end": self.end, "budget": self.budget, "depart": self.depart}


def leg_tasks(setup: RunSetup, h: int, positions: dict[str, int]) -> tuple[UavTask, ...]:
    """Step 3 for leg ``h``: start where each UAV is, end at the next GV rendezvous, full budget."""
    ends = setup.rendezvous(h + 1)
    return tuple(
        UavTask(u.id, positions[u.id], ends[u.id], u.budget, h * setup.period) for u in setup.instance.uavs
    )


def tasks_after_change(
    setup: RunSetup,
    tasks: tuple[UavTask, ...],
    restarts: dict[str, tuple[int, float]],
    change: RendezvousChange,
    leg: int,
) -> tuple[UavTask, ...]:
    """The re-plan after ``change`` cut leg ``leg``: from each UAV's restart ``(vertex, τ_k)`` with
    the remaining budget; the changed UAV's end becomes the new rendezvous."""
    leg_start = leg * setup.period
    budgets = {u.id: u.budget for u in setup.instance.uavs}
    out = []
    for task in tasks:
        vertex, t_k = restarts[task.id]
        out.append(
            UavTask(
                task.id,
                vertex,
                change.vertex if task.id == change.uav else task.end,
                max(budgets[task.id] - (t_k - leg_start), MIN_BUDGET),
                t_k,
            )
        )
    return tuple(out)


def flight_instance(setup: RunSetup, tasks: tuple[UavTask, ...], weights, index: int) -> Instance:
    """The single-flight instance solved in Step 1: the run's instance with these weights and
    each UAV's start, end and budget from its task."""
    inst = setup.instance
    by_id = {t.id: t for t in tasks}
    uavs = [replace(u, start=by_id[u.id].start, end=by_id[u.id].end, budget=by_id[u.id].budget) for u in inst.uavs]
    return replace(inst.with_weights(weights).with_uavs(uavs), name=f"{inst.name}#flight{index}")
