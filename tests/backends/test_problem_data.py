"""ProblemData: per-UAV bounds share their Dijkstra runs, and equal a fresh build per UAV."""

from __future__ import annotations

from dataclasses import replace

from taopdp.backends.problem import ProblemData, UavBounds
from taopdp.formulations import get_formulation
from taopdp.instance import load_instance


def test_uavs_with_the_same_start_end_and_speed_share_shortest_times_and_match_a_fresh_build():
    inst = load_instance("instances/sioux.json")
    a = inst.uavs[0]
    twin = replace(a, id="twin")
    slower = replace(a, id="slower", speed=a.speed / 2)
    inst = replace(inst, uavs=(a, twin, slower))
    data = ProblemData.build(inst, get_formulation("taop-dp").declare())
    first, second, third = data.uavs
    assert second.from_start is first.from_start and second.to_end is first.to_end
    assert third.from_start is not first.from_start
    for bounds in data.uavs:
        fresh = UavBounds.build(inst.network, bounds.uav)
        assert fresh == bounds
    assert third.from_start != first.from_start        # half the speed: twice the times
