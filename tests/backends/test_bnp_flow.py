"""bnp's arc-flow feasibility MILP (:mod:`taopdp.backends.bnp.flow`): a plan exactly when one exists.

On seeded random networks with two to four UAVs competing for few pairs, ``flow_plan`` must say
"no plan" exactly when brute force finds none, and otherwise return routes that pass the
verifier together; the loop cutting of a flow is checked on a hand-made flow with a loop.
"""

from __future__ import annotations

import random
from dataclasses import replace
from pathlib import Path

import pytest
from brute_force import brute_force_optimum
from tiny_instances import kite, random_instance, u

from taopdp.backends import get_backend
from taopdp.backends.bnp.flow import _path, flow_plan
from taopdp.backends.bnp.network import PricingNetwork
from taopdp.backends.problem import ProblemData
from taopdp.formulations import get_formulation
from taopdp.instance import UAV, load_instance
from taopdp.plan import Plan, Route, TerminationCondition
from taopdp.verify import verify_plan

ROOT = Path(__file__).resolve().parents[2]


def _nets(inst, form):
    data = ProblemData.build(inst, form.declare())
    return data, [PricingNetwork.build(data, b) for b in data.uavs]


@pytest.mark.parametrize("formulation", ["taop-dp", "top"])
@pytest.mark.parametrize("seed", range(16))
def test_plan_exactly_when_one_exists(formulation, seed):
    rng = random.Random(500 + seed)
    form = get_formulation(formulation)
    inst = random_instance(rng, 5 if formulation == "top" else 6, 2 + seed % 2, node_based=formulation == "top")
    data, nets = _nets(inst, form)
    if not all(b.feasible for b in data.uavs):
        return
    sharing = form.declare().sharing
    got = flow_plan(nets, sharing.pair_once, sharing.vertex_once, data.depots, 30.0)
    best = brute_force_optimum(inst, form)
    assert (got is False) == (best is None)
    if best is not None:
        assert isinstance(got, list)
        routes = tuple(Route(b.uav.id, (net.start, *(net.head[a] for a in arcs)))
                       for b, net, arcs in zip(data.uavs, nets, got, strict=True))
        assert verify_plan(inst, form, Plan(routes)).ok


def test_loops_are_cut():
    inst, form = kite([u("a", 1, 4, 1000)]), get_formulation("taop")
    _, (net,) = _nets(inst, form)
    arc = {(net.tail[a], net.head[a]): a for a in range(net.n_arcs)}
    # 1 -> 2 -> 3 -> 2 -> 4: the walk leaves 2 by 2 -> 3 first (the last arc listed), then cuts 2 -> 3 -> 2
    flow = [arc[1, 2], arc[2, 4], arc[2, 3], arc[3, 2]]
    assert _path(net, flow) == (arc[1, 2], arc[2, 4])
    assert _path(net, [arc[1, 3], arc[3, 4]]) == (arc[1, 3], arc[3, 4])


def test_berlin_four_uavs_is_infeasible():
    """Two UAVs 112 <-> 181 and two 169 <-> 107 on Berlin-Friedrichshain (the farthest pair of
    stops, which ``bench_bnp.py``'s ``berlin-4`` skips for this reason) share too few pairs: bnp
    proves at once that no plan exists (the strengthened MILP agrees, ``highs`` backend, 1.8 s)."""
    inst = load_instance(ROOT / "instances" / "berlin-friedrichshain.json")
    a = inst.uavs[0]
    uavs = (*inst.uavs, UAV("uav3", 169, 107, a.speed, a.budget), UAV("uav4", 107, 169, a.speed, a.budget))
    res = get_backend("bnp").solve(replace(inst, uavs=uavs), get_formulation("taop-dp"))
    assert res.termination is TerminationCondition.INFEASIBLE and res.plan is None


def test_three_uavs_through_a_vertex_of_two_pairs():
    """Vertex 1 of the kite has the pairs {1,2} and {1,3} only: two UAVs 1 -> 4 fit, three do not."""
    form = get_formulation("taop-dp")
    for m, feasible in ((2, True), (3, False)):
        data, nets = _nets(kite([u(f"u{k}", 1, 4, 1000) for k in range(m)]), form)
        got = flow_plan(nets, True, False, data.depots, 30.0)
        assert isinstance(got, list) if feasible else got is False
