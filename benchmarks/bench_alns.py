"""The ``alns`` backend at city scale and on the Chao TOP benchmarks (issue 10), as tables.

Run from the checkout::

    .venv/bin/python benchmarks/bench_alns.py cities            # Sioux 2-4 UAVs, Anaheim, Berlin, Chicago, fleets
    .venv/bin/python benchmarks/bench_alns.py chao              # Chao TOP sample (24 instances), 1 s each
    .venv/bin/python benchmarks/bench_alns.py chao --all        # all 354 Chao TOP instances
    .venv/bin/python benchmarks/bench_alns.py cities --backends alns greedy

``cities``: taop-dp, seed 0; per instance the objective, the time limit, the time at which the best
plan was found, the reference value (proven optima: Sioux by ``enum``, Anaheim by the
strengthened MILP; best known otherwise, see :data:`REFERENCE`) and the gap to it. ``chao``: the
``top`` formulation, count at the best-known value (``known_values.csv``), mean gap and mean time.
Timings on a shared machine are noisy; compare backends within one run.
"""

from __future__ import annotations

import argparse
import csv
import time
from dataclasses import replace
from pathlib import Path

from taopdp.backends import get_backend
from taopdp.formulations import get_formulation
from taopdp.importers import instance_from_chao
from taopdp.instance import UAV, Instance, load_instance
from taopdp.plan import SolveOptions
from taopdp.verify import verify_plan

ROOT = Path(__file__).resolve().parent.parent
CHAO = ROOT / "data" / "benchmarks" / "top_chao1996"
#: the default sample: every 15th instance of the sorted set
CHAO_SAMPLE_STEP = 15

#: taop-dp reference values: proven optima (Sioux with 2-4 UAVs by enum; Anaheim by the
#: strengthened MILP, Chicago-Sketch by enum, chicago-sketch-fleet10 by bnp) or the best known
#: (Berlin: strengthened MILP incumbent at 120 s); None: no reference yet
REFERENCE: dict[str, tuple[float | None, str]] = {
    "sioux": (19.822474, "optimum (enum)"),
    "sioux-3": (25.172387, "optimum (enum)"),
    "sioux-4": (27.825891, "optimum (enum, bnp)"),
    "anaheim": (29.423624, "optimum (strengthened MILP)"),
    "berlin-friedrichshain": (110.33, "best known (MILP incumbent)"),
    "chicago-sketch": (4.8726, "optimum (enum)"),
    "anaheim-fleet10": (None, "none"),
    "chicago-sketch-fleet10": (32.298091, "optimum (bnp)"),
}


def sioux_fleet(m: int) -> Instance:
    """Sioux Falls with ``m`` <= 4 UAVs: the two shipped ones (4 -> 22, 22 -> 4), then
    ``uav3`` 6 -> 24 and ``uav4`` 24 -> 6 (the other stops of ``instances/sioux-gv.json``)."""
    inst = load_instance(ROOT / "instances" / "sioux.json")
    u1 = inst.uavs[0]
    extra = (UAV("uav3", 6, 24, u1.speed, u1.budget), UAV("uav4", 24, 6, u1.speed, u1.budget))
    return replace(inst, name=f"sioux-{m}", uavs=inst.uavs + extra[:m - 2])


def city_instances() -> list[Instance]:
    out = [load_instance(ROOT / "instances" / "sioux.json"), sioux_fleet(3), sioux_fleet(4)]
    for name in ("anaheim", "berlin-friedrichshain", "chicago-sketch", "anaheim-fleet10",
                 "chicago-sketch-fleet10"):
        out.append(load_instance(ROOT / "instances" / f"{name}.json"))
    return out


def time_limit(inst: Instance) -> float:
    """The budget per flight of the targets: 0.2 s on Sioux, 2 s for 2 UAVs, 5 s for 10."""
    if inst.name.startswith("sioux"):
        return 0.2
    return 2.0 if len(inst.uavs) <= 2 else 5.0


def run_cities(backends: list[str], seed: int) -> None:
    form = get_formulation("taop-dp")
    print("| instance | UAVs | backend | objective | limit (s) | wall (s) | best found at (s) | reference | gap |")
    print("|---|---|---|---|---|---|---|---|---|")
    for inst in city_instances():
        ref, what = REFERENCE.get(inst.name, (None, "none"))
        for b in backends:
            limit = time_limit(inst)
            t = time.perf_counter()
            res = get_backend(b).solve(inst, form, SolveOptions(seed=seed, time_limit=limit))
            wall = time.perf_counter() - t
            ok = res.plan is not None and verify_plan(inst, form, res.plan, res.objective).ok
            obj = f"{res.objective:.4f}" if res.objective is not None else "no plan"
            found = res.info.get("time_to_best")
            gap = f"{100 * (ref - res.objective) / ref:.2f} %" if ref and res.objective is not None else "-"
            print(f"| {inst.name} | {len(inst.uavs)} | {b} | {obj}{'' if ok else ' (NOT VERIFIED)'} | "
                  f"{limit:g} | {wall:.2f} | {f'{found:.2f}' if found is not None else '-'} | "
                  f"{f'{ref:.4f}' if ref is not None else '-'} {what} | {gap} |", flush=True)


def chao_known() -> dict[str, float]:
    with open(CHAO / "known_values.csv") as fh:
        return {r["instance"]: float(r["best_known"]) for r in csv.DictReader(fh)}


def chao_names(full: bool) -> list[str]:
    """All Chao TOP instance names, or the default sample."""
    names = sorted(chao_known())
    if full:
        return names
    return names[::CHAO_SAMPLE_STEP]


def chao_table(rows: list[tuple[str, float, float, float]], label: str) -> str:
    """Summary line: ``rows`` = (name, value, best known, seconds)."""
    n = len(rows)
    hit = sum(1 for _, v, k, _ in rows if v >= k - 1e-6)
    gap = sum((k - v) / k for _, v, k, _ in rows if k > 0) / max(1, n) * 100
    mean_t = sum(t for *_, t in rows) / max(1, n)
    return f"| {label} | {n} | {hit} ({100 * hit / max(1, n):.1f} %) | {gap:.3f} % | {mean_t:.3f} |"


def run_alns_chao(names: list[str], limit: float, seed: int, backend: str = "alns",
                  verbose: bool = True) -> list[tuple[str, float, float, float]]:
    """Solve each Chao instance with ``backend``; rows (name, value, best known, seconds)."""
    known, form, rows = chao_known(), get_formulation("top"), []
    for name in names:
        inst = instance_from_chao(CHAO / f"{name}.txt")
        t = time.perf_counter()
        res = get_backend(backend).solve(inst, form, SolveOptions(seed=seed, time_limit=limit))
        wall = time.perf_counter() - t
        value = res.objective if res.objective is not None else 0.0
        assert res.plan is None or verify_plan(inst, form, res.plan, res.objective).ok, name
        assert value <= known[name] + 1e-6, (name, value, known[name])
        rows.append((name, value, known[name], wall))
        if verbose and value < known[name] - 1e-6:
            print(f"  {backend} {name}: {value:g} < best known {known[name]:g}", flush=True)
    return rows


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description="alns benchmark tables (issue 10)")
    ap.add_argument("what", choices=["cities", "chao"])
    ap.add_argument("--all", action="store_true", help="chao: all 354 instances (default: a sample)")
    ap.add_argument("--time-limit", type=float, default=1.0, help="chao: seconds per instance")
    ap.add_argument("--backends", nargs="+", default=["alns"])
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    if args.what == "cities":
        run_cities(args.backends, args.seed)
        return
    names = chao_names(args.all)
    print("| backend | instances | at best known | mean gap | mean time (s) |")
    print("|---|---|---|---|---|")
    for b in args.backends:
        rows = run_alns_chao(names, args.time_limit, args.seed, b)
        print(chao_table(rows, b), flush=True)


if __name__ == "__main__":
    main()
