"""Before/after table of the ``greedy`` heuristic: instance × formulation, objective, time, plan.

Runs with the tree on ``PYTHONPATH`` (the refactored one, or ``/work/baseline`` for the numbers
before the split) and prints one JSON line per run::

    .venv/bin/python benchmarks/heuristic_table.py > after.jsonl
    cd /work/baseline && PYTHONPATH=/work/baseline /work/main/.venv/bin/python \
        /work/main/benchmarks/heuristic_table.py > before.jsonl
    .venv/bin/python benchmarks/heuristic_table.py --compare before.jsonl after.jsonl

Shipped instances (``instances/*.json``; city-scale ones with a time limit) for the arc
formulations, the Chao TOP sample of ``tests/backends/test_top_benchmarks.py`` for ``top`` (and
``top-dp`` with ``c = 2·tmax`` where the tree has it). Seed 0 throughout.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CITY_LIMIT = 20.0
ARC = ("taop-dp", "taop", "otop-rv")
CHAO = ROOT / "data" / "benchmarks" / "top_chao1996"
TOP_SAMPLE = ["p1.2.c", "p1.2.d", "p1.2.f", "p1.3.f", "p1.4.d", "p2.2.c", "p2.2.e", "p2.3.d", "p2.4.e",
              "p4.2.a", "p5.2.e", "p6.2.d", "p7.2.b"]


def cases():
    """(label, instance loader, formulation name, time limit) of every run."""
    try:
        from taopdp.importers import instance_from_chao
    except ImportError:                      # the tree before taopdp.importers
        from taopdp.builders import instance_from_chao
    from taopdp.instance import load_instance

    for path in sorted((ROOT / "instances").glob("*.json")):
        limit = None if path.stem.startswith("sioux") else CITY_LIMIT
        for name in ARC:
            yield path.stem, (lambda p=path: load_instance(p)), name, limit
    for stem in TOP_SAMPLE:
        path = CHAO / f"{stem}.txt"
        yield stem, (lambda p=path: instance_from_chao(p)), "top", None
        yield stem, (lambda p=path: _with_decay(instance_from_chao(p))), "top-dp", None


def _with_decay(inst):
    return dataclasses.replace(inst, decay=2.0 * max(u.budget for u in inst.uavs))


def run(only: str | None) -> None:
    from taopdp.backends import get_backend
    from taopdp.formulations import FORMULATIONS, get_formulation
    from taopdp.plan import SolveOptions

    backend = get_backend("greedy")
    for label, load, name, limit in cases():
        if only and only not in label:
            continue
        row = {"instance": label, "formulation": name, "time_limit": limit}
        if name not in FORMULATIONS:
            row["skipped"] = "formulation not in this tree"
            print(json.dumps(row), flush=True)
            continue
        inst, form = load(), get_formulation(name)
        t0 = time.perf_counter()
        res = backend.solve(inst, form, SolveOptions(seed=0, time_limit=limit))
        row["wall"] = round(time.perf_counter() - t0, 3)
        row["objective"] = res.objective
        row["termination"] = str(res.termination.value)
        row["plan"] = (hashlib.sha1(repr([r.vertices for r in res.plan.routes]).encode()).hexdigest()[:10]
                       if res.plan is not None else None)
        print(json.dumps(row), flush=True)


def compare(before: Path, after: Path) -> None:
    def rows(p):
        return {(r["instance"], r["formulation"]): r for r in map(json.loads, p.read_text().splitlines())}

    a, b = rows(before), rows(after)
    print("| instance | formulation | before obj | before s | after obj | after s | same plan |")
    print("|---|---|---:|---:|---:|---:|---|")
    for key, new in b.items():
        old = a.get(key, {})
        def fmt(r, k):
            v = r.get(k)
            return "—" if v is None else (f"{v:.6f}" if k == "objective" else f"{v:.2f}")
        same = ("—" if "plan" not in old or "plan" not in new
                else "yes" if old["plan"] == new["plan"] else "no")
        print(f"| {key[0]} | {key[1]} | {fmt(old, 'objective')} | {fmt(old, 'wall')} | "
              f"{fmt(new, 'objective')} | {fmt(new, 'wall')} | {same} |")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="run instances whose label contains this text")
    ap.add_argument("--compare", nargs=2, type=Path, metavar=("BEFORE", "AFTER"))
    args = ap.parse_args()
    if args.compare:
        compare(*args.compare)
    else:
        sys.exit(run(args.only))
