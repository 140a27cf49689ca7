"""``alns`` side by side with PyVRP (prize-collecting hybrid genetic search) on the Chao TOP set.

PyVRP is a bench-only extra (``pip install -e .[bench]`` or ``.venv/bin/pip install pyvrp``). Run::

    .venv/bin/python benchmarks/bench_peers.py              # the sample of bench_alns.py (24 instances)
    .venv/bin/python benchmarks/bench_peers.py --all        # all 354 instances
    .venv/bin/python benchmarks/bench_peers.py --time-limit 2
    .venv/bin/python benchmarks/bench_peers.py --names p4.2.o p7.2.t   # these instances only

TOP as a PyVRP model: two depots (the start, point 1, and the end, point N), one optional client
per other point with its score as prize (``required=False``), ``m`` vehicles of one type from the
start depot to the end depot with ``shift_duration = tmax``; distances and durations are the
Euclidean lengths. PyVRP minimises distance plus the prizes left out, so prizes are scaled by
``m · tmax + 1`` (scaled units): one point of score outweighs the length of any plan, and length
is a tie-break. (A much larger factor makes PyVRP's penalties for overtime too weak: on p2.3.d it
then returns no feasible plan.) PyVRP needs integers: lengths are scaled by :data:`SCALE` and rounded *up*,
``tmax`` rounded *down*, so every route PyVRP returns fits the real budget (it may miss a route
that fits only by less than 1/SCALE). Its plan is re-evaluated and verified by taopdp like
``alns``'s. Both get the same time per instance; the tables give the count at the best-known value
(``known_values.csv``), the mean gap and the mean wall time.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings

from bench_alns import CHAO, chao_known, chao_names, chao_table, run_alns_chao

from taopdp.formulations import get_formulation
from taopdp.importers import instance_from_chao
from taopdp.instance import Instance
from taopdp.plan import Plan, Route
from taopdp.verify import verify_plan

#: integer units per unit of length for PyVRP
SCALE = 10_000


def pyvrp_plan(inst: Instance, limit: float, seed: int) -> Plan | None:
    """Solve the TOP instance ``inst`` with PyVRP for ``limit`` seconds; the plan in taopdp terms
    (``None``: PyVRP found no feasible plan, e.g. the end is out of reach)."""
    from pyvrp import Model
    from pyvrp.stop import MaxRuntime

    net, uavs = inst.network, inst.uavs
    s, e = uavs[0].start, uavs[0].end
    shift = math.floor(uavs[0].budget * uavs[0].speed * SCALE)
    prize_scale = len(uavs) * shift + 1
    model = Model()
    loc = {v.id: model.add_location(v.x, v.y) for v in net.nodes}
    d_start, d_end = model.add_depot(loc[s]), model.add_depot(loc[e])
    clients = {}
    for v in net.nodes:
        if v.id not in (s, e):
            clients[v.id] = model.add_client(loc[v.id], prize=round(inst.prizes.get(v.id, 0.0) * prize_scale),
                                              required=False)
    model.add_vehicle_type(num_available=len(uavs), start_depot=d_start, end_depot=d_end,
                           shift_duration=shift)
    for ed in net.edges:
        d = math.ceil(ed.length * SCALE)
        model.add_edge(loc[ed.tail], loc[ed.head], distance=d, duration=d)
    for v in net.nodes:                                   # PyVRP wants every location pair
        model.add_edge(loc[v.id], loc[v.id], distance=0, duration=0)
    with warnings.catch_warnings():            # PenaltyBoundWarning on instances without a plan
        warnings.simplefilter("ignore")
        res = model.solve(stop=MaxRuntime(limit), seed=seed, display=False, collect_stats=False)
    direct = min((ed.length for ed in net.edges if ed.tail == s and ed.head == e), default=math.inf)
    if not res.best.is_feasible() or (s != e and direct > uavs[0].budget * uavs[0].speed):
        return None                       # (PyVRP leaves vehicles unused; a UAV must fly s -> e)
    client_ids = list(clients)
    routes = [tuple(client_ids[a.idx] for a in r.schedule() if a.is_client()) for r in res.best.routes()]
    out = []
    for k, u in enumerate(uavs):
        visits = routes[k] if k < len(routes) else ()
        out.append(Route(u.id, (s, *visits, e) if s != e or visits else (s,)))
    return Plan(tuple(out))


def run_pyvrp_chao(names: list[str], limit: float, seed: int) -> list[tuple[str, float, float, float]]:
    known, form, rows = chao_known(), get_formulation("top"), []
    for name in names:
        inst = instance_from_chao(CHAO / f"{name}.txt")
        t = time.perf_counter()
        plan = pyvrp_plan(inst, limit, seed)
        wall = time.perf_counter() - t
        value = 0.0
        if plan is not None:
            value = form.evaluate(inst, plan)
            check = verify_plan(inst, form, plan, value)
            assert check.ok, (name, check)
        assert value <= known[name] + 1e-6, (name, value, known[name])
        rows.append((name, value, known[name], wall))
    return rows


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description="alns vs PyVRP on the Chao TOP benchmarks (issue 10)")
    ap.add_argument("--all", action="store_true", help="all 354 instances (default: a sample)")
    ap.add_argument("--time-limit", type=float, default=1.0, help="seconds per instance, both solvers")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--names", nargs="+", metavar="NAME", help="these instances only (e.g. p4.2.o)")
    args = ap.parse_args(argv)
    names = args.names or chao_names(args.all)
    unknown = sorted(set(names) - set(chao_known()))
    if unknown:
        ap.error(f"--names: no Chao instance {unknown[0]!r} in {CHAO / 'known_values.csv'}")
    alns = run_alns_chao(names, args.time_limit, args.seed, verbose=False)
    peer = run_pyvrp_chao(names, args.time_limit, args.seed)
    print(f"Chao TOP, {len(names)} instances, {args.time_limit:g} s each, seed {args.seed}\n")
    print("| solver | instances | at best known | mean gap | mean time (s) |")
    print("|---|---|---|---|---|")
    print(chao_table(alns, "alns"))
    print(chao_table(peer, "PyVRP (HGS, prize-collecting)"))
    print("\n| instance | best known | alns | PyVRP |")
    print("|---|---|---|---|")
    for (name, va, k, _), (_, vp, _, _) in zip(alns, peer, strict=True):
        if va < k - 1e-6 or vp < k - 1e-6:
            print(f"| {name} | {k:g} | {va:g} | {vp:g} |")


if __name__ == "__main__":
    main()
