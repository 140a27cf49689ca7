"""What every formulation provides: a :class:`Declaration`, ``evaluate`` and the rules check.

A formulation *declares* its route structure, sharing rule and objective terms
(:mod:`taopdp.formulations.model`, :mod:`taopdp.formulations.terms`); backends compile the
declaration and never look at the formulation's name or class. ``evaluate(instance, plan)`` is
derived from the same terms and is the single source of truth for objective values: it walks
each route and recomputes arrival times from the edge lengths and the UAV speed, never trusting a
solver's ``a``/``z`` values (see DESIGN §4).
"""

from __future__ import annotations

from collections import Counter
from typing import TYPE_CHECKING

from taopdp.formulations.model import Declaration, RouteStructure, Sharing
from taopdp.formulations.terms import Term
from taopdp.formulations.walks import Walk, walk, walk_plan
from taopdp.plan import Plan, RouteReport

if TYPE_CHECKING:
    from taopdp.instance import Instance

#: Relative tolerance on the flight budget (eq. 8) when a plan is checked.
BUDGET_TOL = 1e-6

__all__ = ["BUDGET_TOL", "Formulation", "Walk", "compose", "walk"]


class Formulation:
    """A backend-independent model of one flight, given by its :meth:`declare`.

    Subclasses set ``name`` and ``summary`` and implement :meth:`declare`; a subclass that only
    renames (``class MyDP(TaopDP): name = "my-dp"``) solves exactly as its parent on every
    backend. A formulation made of existing terms needs no class at all: :func:`compose`.
    """

    name: str = ""
    summary: str = ""

    def declare(self) -> Declaration:
        """Route structure, sharing rule and objective terms of this formulation."""
        raise NotImplementedError(f"formulation {self.name!r} declares nothing")

    @property
    def declaration(self) -> Declaration:
        return self.declare()

    @property
    def sharing(self) -> Sharing:
        return self.declare().sharing

    @property
    def objective(self) -> tuple[Term, ...]:
        return self.declare().objective

    def __repr__(self) -> str:
        return f"<formulation {self.name!r}: {self.declare().describe()}>"

    # -- objective ---------------------------------------------------------------------------
    def route_profits(self, instance: Instance, plan: Plan) -> dict[str, float]:
        """Objective contribution of each UAV's route: the sum of every term's (they sum to
        :meth:`evaluate`)."""
        walks = walk_plan(instance, plan)
        out = dict.fromkeys(walks, 0.0)
        for term in self.declare().objective:
            for uid, value in term.route_values(instance, walks).items():
                out[uid] += value
        return out

    def evaluate(self, instance: Instance, plan: Plan) -> float:
        """Objective value of ``plan`` computed from the routes alone."""
        return float(sum(self.route_profits(instance, plan).values()))

    def walks(self, instance: Instance, plan: Plan) -> dict[str, Walk]:
        return walk_plan(instance, plan)

    def report(self, instance: Instance, plan: Plan) -> list[RouteReport]:
        profits = self.route_profits(instance, plan)
        walks = self.walks(instance, plan)
        return [RouteReport(r.uav, list(r.vertices), list(walks[r.uav].arrival), walks[r.uav].length,
                            walks[r.uav].flight_time, profits[r.uav]) for r in plan.routes]

    # -- feasibility -------------------------------------------------------------------------
    def violations(self, instance: Instance, plan: Plan) -> list[str]:
        """Every rule of this formulation that ``plan`` breaks (empty list = feasible)."""
        out: list[str] = []
        uavs = {u.id: u for u in instance.uavs}
        given = [r.uav for r in plan.routes]
        for uid in uavs:
            if uid not in given:
                out.append(f"UAV {uid!r} has no route")
        for uid, n in Counter(given).items():
            if n > 1:
                out.append(f"UAV {uid!r} has {n} routes")
        pair_use: Counter = Counter()
        vertex_use: dict[int, list[str]] = {}
        depots = {u.start for u in instance.uavs} | {u.end for u in instance.uavs}
        net = instance.network
        for r in plan.routes:
            u = uavs.get(r.uav)
            if u is None:
                out.append(f"route for unknown UAV {r.uav!r}")
                continue
            vs = r.vertices
            if not vs:
                out.append(f"UAV {u.id!r}: empty route")
                continue
            unknown = [v for v in vs if v not in net.node_by_id]
            if unknown:
                out.append(f"UAV {u.id!r}: unknown vertex {unknown[0]}")
                continue
            if vs[0] != u.start:
                out.append(f"UAV {u.id!r}: route starts at {vs[0]}, not at its start vertex {u.start}")
            if vs[-1] != u.end:
                out.append(f"UAV {u.id!r}: route ends at {vs[-1]}, not at its end vertex {u.end}")
            if len(vs) == 1 and u.start != u.end:
                out.append(f"UAV {u.id!r}: must leave its start vertex {u.start} (eq. 2)")
            inner = vs[:-1] if (len(vs) > 1 and vs[0] == vs[-1] == u.start == u.end) else vs
            dup = [v for v, n in Counter(inner).items() if n > 1]
            if dup:
                out.append(f"UAV {u.id!r}: vertex {dup[0]} visited twice in one flight (eq. 7)")
            missing = [(a, b) for a, b in r.arcs if net.edge_index(a, b) is None]
            if missing:
                out.append(f"UAV {u.id!r}: no edge {missing[0][0]}->{missing[0][1]} in the network")
                continue
            w = walk(instance, u, r)
            if w.flight_time > u.budget * (1 + BUDGET_TOL):
                out.append(f"UAV {u.id!r}: flight time {w.flight_time:.3f} s exceeds budget "
                           f"{u.budget:.3f} s (eq. 8)")
            for k in w.edges:
                pair_use[net.pair_id[k]] += 1
            for v in set(vs):
                if v not in depots:
                    vertex_use.setdefault(v, []).append(u.id)
        sharing = self.declare().sharing
        if sharing.pair_once:
            for p, n in sorted(pair_use.items()):
                if n > 1:
                    e = net.edges[p]
                    out.append(f"edge {{{e.tail},{e.head}}} traversed {n} times (eq. 5 allows once)")
        if sharing.vertex_once:
            for v, who in sorted(vertex_use.items()):
                if len(who) > 1:
                    out.append(f"vertex {v} visited by {len(who)} UAVs {who} (each vertex at most once)")
        return out


class _Composed(Formulation):
    """A formulation given by its declaration alone (see :func:`compose`)."""

    def __init__(self, name: str, declaration: Declaration, summary: str = "") -> None:
        self.name = name
        self.summary = summary or declaration.describe()
        self._declaration = declaration

    def declare(self) -> Declaration:
        return self._declaration


def compose(name: str, *objective: Term, sharing: Sharing, routes: RouteStructure | None = None,
            summary: str = "") -> Formulation:
    """A formulation assembled from existing terms, solvable by every backend that supports them.

    Example: ``compose("taop-dp-rv", PairProfit(decay=True), sharing=REPEATABLE)`` is P1 with
    repeatable visits.
    """
    decl = Declaration(tuple(objective), sharing, routes if routes is not None else RouteStructure())
    return _Composed(name, decl, summary)
