"""Every backend on every city case of issue 10, in one run: objective, bound, gap, time.

Run from the checkout::

    .venv/bin/python benchmarks/bench_cities.py --out runs/cities.jsonl [--limit 60]
    .venv/bin/python benchmarks/bench_cities.py --out runs/cities.jsonl --cases sioux-3 --backends bnp alns
    .venv/bin/python benchmarks/bench_cities.py --table runs/cities.jsonl      # the markdown table again

The cases are :data:`bench_bnp.CASES` (taop-dp, plus taop on Sioux Falls; Sioux Falls with 2, 3
and 4 UAVs, Anaheim with 2 and 4, Berlin-Friedrichshain with 2 and 4, Chicago-Sketch with 2 and
the 10 of ``chicago-sketch-fleet10``). The exact backends get ``--limit`` seconds; ``alns`` gets
its default limit (2 s up to 2 UAVs, 5 s with 10: the issue's per-flight budget), ``greedy``
none. The exact backends are as issue 10 compares them: ``enum`` and ``cpsat`` on the model as
written, ``highs`` on the strengthened MILP, ``bnp``. One JSON line per (case, backend) is appended
to ``--out`` as soon as it is done, so an interrupted run goes on where it stopped when started
again with the same ``--out``. Every plan is checked by the verifier. ``gap to best`` is against
the best plan of the run for that case; it is a gap to the optimum where some backend proved it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from bench_bnp import CASES, fleet

from taopdp.backends import get_backend
from taopdp.formulations import get_formulation
from taopdp.plan import SolveOptions
from taopdp.verify import verify_plan

#: backend -> model variant
BACKENDS = {"enum": "as-written", "cpsat": "as-written", "highs": "strengthened", "greedy": "as-written",
            "alns": "as-written", "bnp": "as-written"}
PROVEN = ("optimal", "infeasible")


def run(case: str, backend: str, limit: float) -> dict:
    """Solve one case with one backend; the row of the table (before ``gap to best``)."""
    name, formulation, m = CASES[case]
    inst, form = fleet(name, m), get_formulation(formulation)
    lim = None if backend in ("alns", "greedy") else limit
    opts = SolveOptions(seed=0, time_limit=lim, threads=1, model_variant=BACKENDS[backend])
    t0 = time.perf_counter()
    res = get_backend(backend).solve(inst, form, opts)
    wall = time.perf_counter() - t0
    ok = res.plan is None or verify_plan(inst, form, res.plan, res.objective).ok
    return {"case": case, "backend": backend, "uavs": len(inst.uavs), "formulation": formulation,
            "termination": res.termination.value, "objective": res.objective, "bound": res.bound,
            "gap": res.gap, "time": round(wall, 3), "verified": ok, "message": res.message[:160]}


def table(rows: list[dict]) -> str:
    """Markdown table, one line per (case, backend) in :data:`CASES` and :data:`BACKENDS` order,
    with the gap to the best plan of the case."""
    best: dict[str, float] = {}
    proven: dict[str, bool] = {}
    for r in rows:
        if r["objective"] is not None and r["verified"]:
            best[r["case"]] = max(best.get(r["case"], r["objective"]), r["objective"])
        proven[r["case"]] = proven.get(r["case"], False) or r["termination"] == "optimal"
    out = ["| case | UAVs | backend | result | objective | bound | gap | gap to best | time s |",
           "|---|---|---|---|---|---|---|---|---|"]

    def num(x, fmt="{:.6g}"):
        return "–" if x is None else fmt.format(x)

    order = {c: i for i, c in enumerate(CASES)}
    for r in sorted(rows, key=lambda r: (order.get(r["case"], len(order)), list(BACKENDS).index(r["backend"]))):
        b = best.get(r["case"])
        to_best = None if r["objective"] is None or not b else (b - r["objective"]) / b
        ref = " (optimum)" if proven.get(r["case"]) and to_best is not None else ""
        out.append(f"| {r['case']} | {r['uavs']} | {r['backend']} | {r['termination']} | {num(r['objective'])} "
                   f"| {num(r['bound'])} | {num(r['gap'], '{:.2%}')} | {num(to_best, '{:.2%}')}{ref} "
                   f"| {r['time']:.2f} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, help="JSON lines, appended; rows already there are not run again")
    ap.add_argument("--limit", type=float, default=60.0, help="seconds for the exact backends")
    ap.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    ap.add_argument("--backends", nargs="*", default=list(BACKENDS), choices=list(BACKENDS))
    ap.add_argument("--table", type=Path, help="print the table of this JSON-lines file and stop")
    args = ap.parse_args(argv)
    if args.table:
        print(table([json.loads(s) for s in args.table.read_text().splitlines() if s.strip()]))
        return
    if args.out is None:
        ap.error("--out is required unless --table is given")
    done = ([json.loads(s) for s in args.out.read_text().splitlines() if s.strip()]
            if args.out.exists() else [])
    have = {(r["case"], r["backend"]) for r in done}
    todo = [(c, b) for c in args.cases for b in args.backends if (c, b) not in have]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    for i, (case, backend) in enumerate(todo, 1):
        print(f"[{i}/{len(todo)}] {case} {backend} ...", file=sys.stderr, flush=True)
        row = run(case, backend, args.limit)
        with args.out.open("a") as fh:
            fh.write(json.dumps(row) + "\n")
        done.append(row)
    keep = [r for r in done if r["case"] in args.cases and r["backend"] in args.backends]
    print(table(keep))


if __name__ == "__main__":
    main()
