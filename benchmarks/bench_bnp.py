"""Benchmark of the branch-and-price backend ``bnp`` against the targets of issue 10.

Two tables, one JSON line per run (and a summary on stderr)::

    .venv/bin/python benchmarks/bench_bnp.py cities --limit 60          # Sioux, Anaheim, Berlin, Chicago
    .venv/bin/python benchmarks/bench_bnp.py chao --limit 60 [--only p1 p2] [--budgets abc] > chao.jsonl

``cities``: taop-dp (and taop on Sioux Falls) with the shipped 2-UAV instances: objective,
bound, gap, root bound, columns, nodes, wall time. ``chao``: the Chao, Golden & Wasil (1996) TOP
instances: proven optimal within the limit (or proven infeasible: no route fits the budget, which
the published tables list as 0), equal to the best-known value, time. Every plan is
checked by the verifier.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHAO = ROOT / "data" / "benchmarks" / "top_chao1996"
CITIES = [("sioux", "taop-dp"), ("sioux", "taop"), ("anaheim", "taop-dp"), ("berlin-friedrichshain", "taop-dp"),
          ("chicago-sketch", "taop-dp")]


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


def cities(limit: float) -> None:
    from taopdp.instance import load_instance

    for name, formulation in CITIES:
        row = run(load_instance(ROOT / "instances" / f"{name}.json"), formulation, limit)
        print(json.dumps(row), flush=True)


def chao(limit: float, only: list[str], budgets: str) -> None:
    from taopdp.importers import instance_from_chao

    with open(CHAO / "known_values.csv") as fh:
        known = {r["instance"]: (float(r["best_known"]), r["is_optimal"]) for r in csv.DictReader(fh)}
    names = sorted(n for n in known if (not only or any(n.startswith(p + ".") for p in only))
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
    args = ap.parse_args()
    if args.table == "cities":
        cities(args.limit)
    else:
        chao(args.limit, args.only, args.budgets)


if __name__ == "__main__":
    main()
