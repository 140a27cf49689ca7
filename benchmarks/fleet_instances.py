"""Fleet-scale instances (issue 10): up to 10 UAVs on several ground-vehicle (GV) lines.

Each GV line is a bus-like loop over four far-apart stops ``a -> b -> c -> d -> a``; its two UAVs
ride it in opposite directions from opposite stops (``a b c d`` and ``c b a d``, as the pair of
``instances/sioux-gv.json``), so flight ``h`` of a UAV flies from its line's stop ``h`` to stop
``h + 1`` (:meth:`taopdp.instance.Instance.for_flight`). Stops are drawn with a seeded generator
among the vertices of the base instance's network: every leg between consecutive stops is between
40 % and 70 % of the UAV range (budget × speed) by shortest path, both ways, so each flight can
reach its rendezvous with room to monitor; a line is kept only if, for each of the four flights,
the heuristics' start plan (:func:`taopdp.backends.heuristic.start.start_routes`) finds routes for
all UAVs so far that fly no edge pair twice (taop-dp's sharing rule, eq. 5). The UAVs (speed,
budget), weights and c are those of the base instance; the instance's UAV endpoints are those of
flight 0.

Run ``python benchmarks/fleet_instances.py`` to (re)write ``taopdp/data/instances/NAME-fleet10.json``
for Anaheim and Chicago-Sketch (seed 0) and their ``instances/`` symlinks; the output is the same
on every run.
"""

from __future__ import annotations

import argparse
import random
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from taopdp.backends.heuristic.start import start_routes
from taopdp.backends.heuristic.state import Problem
from taopdp.backends.problem import ProblemData
from taopdp.formulations import get_formulation
from taopdp.instance import UAV, GVSchedule, Instance, load_instance, save_instance

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "taopdp" / "data" / "instances"
#: leg length between consecutive stops, as fractions of the UAV range
LEG = (0.4, 0.7)


def _lengths(inst: Instance) -> tuple[list[int], np.ndarray]:
    """Node ids and the all-pairs shortest lengths (metres) of ``inst``'s network."""
    net = inst.network
    ids = list(net.node_ids)
    idx = {v: i for i, v in enumerate(ids)}
    best: dict[tuple[int, int], float] = {}
    for e in net.edges:
        key = (idx[e.tail], idx[e.head])
        best[key] = min(e.length, best.get(key, e.length))
    rows, cols = zip(*best, strict=True)
    graph = csr_matrix((list(best.values()), (rows, cols)), shape=(len(ids), len(ids)))
    return ids, dijkstra(graph, directed=True)


def _line(dist: np.ndarray, lo: float, hi: float, rng: random.Random, tries: int = 2000) -> list[int]:
    """Four stops whose consecutive legs (and the closing leg) lie in ``[lo, hi]`` both ways."""
    n = len(dist)

    def ok(a: int, b: int) -> bool:
        return lo <= dist[a, b] <= hi and lo <= dist[b, a] <= hi

    for _ in range(tries):
        a = rng.randrange(n)
        stops = [a]
        for _ in range(3):
            cands = [v for v in range(n) if v not in stops and ok(stops[-1], v)]
            if not cands:
                break
            stops.append(rng.choice(cands))
        if len(stops) == 4 and ok(stops[-1], a):
            return stops
    raise ValueError("no GV line found; widen LEG")


def fleet_instance(base: Instance, n_lines: int = 5, seed: int = 0) -> Instance:
    """``base`` with ``2 · n_lines`` UAVs on ``n_lines`` GV lines (see the module docstring)."""
    u0 = base.uavs[0]
    reach = u0.budget * u0.speed
    ids, dist = _lengths(base)
    rng = random.Random(seed)
    uavs, schedules, lines = [], [], []
    declaration = get_formulation("taop-dp").declare()
    for i in range(n_lines):
        for _ in range(200):
            a, b, c, d = (ids[s] for s in _line(dist, LEG[0] * reach, LEG[1] * reach, rng))
            new_u, new_s = [], []
            for j, cycle in enumerate(((a, b, c, d), (c, b, a, d))):
                uid = f"uav{2 * i + j + 1}"
                new_u.append(UAV(uid, cycle[0], cycle[1], u0.speed, u0.budget))
                new_s.append(GVSchedule(uid, cycle, period=u0.budget))
            trial = replace(base, uavs=tuple(uavs + new_u), gv_schedules=tuple(schedules + new_s))
            if all(start_routes(Problem(ProblemData.build(trial.for_flight(h), declaration))) is not None
                   for h in range(4)):
                break
        else:
            raise ValueError(f"no GV line {i + 1} that leaves a start plan for every flight")
        uavs += new_u
        schedules += new_s
        lines.append(f"{a}-{b}-{c}-{d}")
    desc = (f"{base.name} with {2 * n_lines} UAVs on {n_lines} GV loop lines {', '.join(lines)} "
            f"(two UAVs per line, opposite directions; legs {LEG[0]:.0%}-{LEG[1]:.0%} of the "
            f"{reach:.0f} m range by shortest path; benchmarks/fleet_instances.py, seed {seed}); "
            f"UAVs at {u0.speed * 60:.0f} m/min, budget {u0.budget:.0f} s, c = {base.decay:.0f} s")
    return replace(base, name=f"{base.name}-fleet{2 * n_lines}", description=desc, uavs=tuple(uavs),
                   gv_schedules=tuple(schedules))


def ship(inst: Instance) -> None:
    """Write ``inst`` to the package data as ``<name>.json``, link it from ``instances/``, print it."""
    out = SHIPPED / f"{inst.name}.json"
    save_instance(inst, out)
    link = ROOT / "instances" / out.name
    if not link.is_symlink():
        link.symlink_to(Path("..") / "taopdp" / "data" / "instances" / out.name)
    print(out.relative_to(ROOT), "|", inst.description)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    for name in ("anaheim", "chicago-sketch"):
        ship(fleet_instance(load_instance(SHIPPED / f"{name}.json"), seed=args.seed))


if __name__ == "__main__":
    main()
