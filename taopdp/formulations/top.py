"""Classic node-based Team Orienteering (Chao, Golden & Wasil 1996), for published benchmarks.

Maximise the sum of prizes of the vertices visited (each collected once); every route goes from
its start to its end vertex within the budget; a vertex other than a start/end is visited by at
most one UAV.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from taopdp.formulations.base import Formulation

if TYPE_CHECKING:
    from taopdp.instance import Instance
    from taopdp.plan import Plan


class Top(Formulation):
    """Team Orienteering Problem with prizes on vertices."""

    name = "top"
    summary = "classic node-based team orienteering: sum of vertex prizes, each vertex once"
    arc_based = False
    pair_once = False
    vertex_once = True

    def route_profits(self, instance: Instance, plan: Plan) -> dict[str, float]:
        seen: set[int] = set()
        out = {}
        for r in plan.routes:
            total = 0.0
            for v in r.vertices:
                if v not in seen:
                    seen.add(v)
                    total += instance.prizes.get(v, 0.0)
            out[r.uav] = total
        return out
