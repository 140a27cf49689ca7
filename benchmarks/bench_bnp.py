"""Benchmark of the branch-and-price backend ``bnp`` against the targets of issue 10.

Two tables, one JSON line per run (and a summary on stderr)::

    .venv/bin/python benchmarks/bench_bnp.py cities --limit 60 [--cases berlin-2 ...]
    .venv/bin/python benchmarks/bench_bnp.py chao --limit 60 [--only p1 p2] [--budgets abc] > chao.jsonl
    .venv/bin/python benchmarks/bench_bnp.py chao --limit 60 --names p4.2.k p7.4.t > chao.jsonl

``cities``: taop-dp (and taop on Sioux Falls) on the city networks with 2 UAVs and with fleets
(:data:`CASES`): objective, bound, gap, root bound, columns, nodes, wall time. ``chao``: the Chao,
Golden & Wasil (1996) TOP instances: proven optimal within the limit (or proven infeasible: no
route fits the budget, which the published tables list as 0), equal to the best-known value,
time. Every plan is checked by the verifier.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHAO = ROOT / "data" / "benchmarks" / "top_chao1996"
#: case -> (shipped instance, formulation, UAVs kept; None: all)
CASES = {
    "sioux-2": ("sioux", "taop-dp", 2), "sioux-taop": ("sioux", "taop", 2), "sioux-3": ("sioux", "taop-dp", 3),
    "sioux-4": ("sioux", "taop-dp", 4), "anaheim-2": ("anaheim", "taop-dp", 2),
    "anaheim-4": ("anaheim-fleet10", "taop-dp", 4), "berlin-2": ("berlin-friedrichshain", "taop-dp", 2),
    "berlin-4": ("berlin-friedrichshain", "taop-dp", 4), "chicago-2": ("chicago-sketch", "taop-dp", 2),
    "chicago-10": ("chicago-sketch-fleet10", "taop-dp", None),
}


def fleet(name: str, m: int | None):
    """The shipped instance with its first ``m`` UAVs; Sioux Falls and Berlin-Friedrichshain get
    ``uav3`` a -> b and ``uav4`` b -> a beyond their two: on Sioux Falls a, b = 6, 24 (the other
    stops of ``instances/sioux-gv.json``), on Berlin the two vertices farthest apart by flight time
    among those with three or more neighbours other than the shipped UAVs' stops (a vertex of two
    neighbours that two UAVs start from and end at has one pair left for the others, eq. 5) for
    which a plan of the four UAVs exists (:func:`has_plan`; the farthest pair, 169 and 107, has
    none: Berlin's UAVs compete for the same bridges)."""
    from taopdp.backends.problem import shortest_times
    from taopdp.instance import load_instance

    inst = load_instance(ROOT / "instances" / f"{name}.json")
    if m is None or m <= len(inst.uavs):
        return inst if m is None else replace(inst, uavs=inst.uavs[:m], name=f"{inst.name}-{m}")
    u1 = inst.uavs[0]
    if name == "sioux":
        a, b = 6, 24
    else:
        near: dict[int, set[int]] = {}
        for e in inst.network.edges:
            near.setdefault(e.tail, set()).add(e.head)
            near.setdefault(e.head, set()).add(e.tail)
        stops = {v for u in inst.uavs for v in (u.start, u.end)}
        ok = {v for v, n in near.items() if len(n) >= 3 and v not in stops}
        far = sorted(((t, v, w) for v in sorted(ok) for w, t in shortest_times(inst.network, u1.speed, v).items()
                      if w in ok), key=lambda x: (-x[0], x[1], x[2]))
        for _, a, b in far:
            if has_plan(_with_pair(inst, a, b, m)):
                break
        else:
            raise SystemExit(f"{name}: no pair of stops gives {m} UAVs a plan")
    return _with_pair(inst, a, b, m)


def _with_pair(inst, a: int, b: int, m: int):
    """``inst`` with ``uav3`` a -> b and ``uav4`` b -> a beyond its UAVs, ``m`` in all."""
    from taopdp.instance import UAV

    u1 = inst.uavs[0]
    extra = (UAV("uav3", a, b, u1.speed, u1.budget), UAV("uav4", b, a, u1.speed, u1.budget))
    return replace(inst, name=f"{inst.name}-{m}", uavs=inst.uavs + extra[:m - len(inst.uavs)])


def has_plan(inst) -> bool:
    """Whether a taop-dp plan of all UAVs exists: every UAV's end within its budget, and bnp's
    start (the quickest routes, else the arc-flow MILP of :mod:`taopdp.backends.bnp.flow`) does
    not prove that the routes cannot share the graph (eq. 5)."""
    from taopdp.backends.bnp.search import BranchAndPrice
    from taopdp.backends.problem import ProblemData
    from taopdp.formulations import get_formulation

    data = ProblemData.build(inst, get_formulation("taop-dp").declare())
    return all(b.feasible for b in data.uavs) and not BranchAndPrice(data, time.perf_counter() + 30.0, 0.0).infeasible


def run(inst, formulation: str, limit: float) -> dict:
    from taopdp.backends import get_backend
    from taopdp.formulations import get_formulation
    from taopdp.plan import SolveOptions
    from taopdp.verify import verify_plan

    form = get_formulation(formulation)
    t0 = time.perf_counter()
    res = get_backend("bnp").solve(inst, form, SolveOptions(time_limit=limit, threads=1))
    wall = time.perf_counter() - t0
    ok = res.plan is None or verify_plan(inst, form, res.plan, res.objective).ok
    return {"instance": inst.name, "formulation": formulation, "termination": res.termination.value,
            "objective": res.objective, "bound": res.bound, "gap": res.gap, "time": round(wall, 3),
            "verified": ok, **res.info}


def cities(limit: float, cases: list[str]) -> None:
    for case in cases or CASES:
        name, formulation, m = CASES[case]
        row = run(fleet(name, m), formulation, limit)
        print(json.dumps({"case": case, "uavs": m, **row}), flush=True)


def chao(limit: float, only: list[str], budgets: str, explicit: list[str]) -> None:
    from taopdp.importers import instance_from_chao

    with open(CHAO / "known_values.csv") as fh:
        known = {r["instance"]: (float(r["best_known"]), r["is_optimal"]) for r in csv.DictReader(fh)}
    names = explicit or sorted(n for n in known if (not only or any(n.startswith(p + ".") for p in only))
                               and (not budgets or n.rsplit(".", 1)[1] in budgets))
    proven = at_best = 0
    times = []
    for name in names:
        row = run(instance_from_chao(CHAO / f"{name}.txt"), "top", limit)
        best, optimal = known[name]
        empty = row["termination"] == "infeasible" and best == 0     # no route fits: published as 0
        row.update(best_known=best, known_optimal=optimal,
                   at_best=empty or (row["objective"] is not None and abs(row["objective"] - best) < 1e-6))
        proven += row["termination"] in ("optimal", "infeasible")
        at_best += row["at_best"]
        times.append(row["time"])
        print(json.dumps(row), flush=True)
    n = len(names)
    print(f"chao: {n} instances, limit {limit:g} s: proven optimal {proven} ({100 * proven / max(n, 1):.1f} %), "
          f"at best known {at_best}, mean time {sum(times) / max(n, 1):.2f} s", file=sys.stderr)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("table", choices=("cities", "chao"))
    ap.add_argument("--limit", type=float, default=60.0, help="time limit per instance (s)")
    ap.add_argument("--only", nargs="*", default=[], help="Chao families, e.g. p1 p2 (or p4.2)")
    ap.add_argument("--budgets", default="", help="Chao budget letters to keep, e.g. abcde (default: all)")
    ap.add_argument("--names", nargs="*", default=[], help="Chao instances by name (overrides --only/--budgets)")
    ap.add_argument("--cases", nargs="*", default=[], choices=list(CASES), help="city cases (default: all)")
    args = ap.parse_args()
    if args.table == "cities":
        cities(args.limit, args.cases)
    else:
        chao(args.limit, args.only, args.budgets, args.names)


if __name__ == "__main__":
    main()
