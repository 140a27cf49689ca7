"""20 flights of the multi-flight driver (Algorithm 2) on Chicago-Sketch with 10 UAVs, ``alns``.

Run from the checkout::

    .venv/bin/python benchmarks/bench_fleet_driver.py                     # 20 flights, 5 s per flight
    .venv/bin/python benchmarks/bench_fleet_driver.py --flights 4 --time-limit 2
    .venv/bin/python benchmarks/bench_fleet_driver.py --instance anaheim-fleet10

Instance ``chicago-sketch-fleet10`` (10 UAVs on 5 GV lines, :mod:`fleet_instances`); ground truth:
seeded synthetic flows (:mod:`taopdp.monitoring.synthetic`, ``synthetic:7:150``), as the Sioux
driver benchmark, since there is no SUMO dataset for Chicago yet. Prints per flight the solver
time (the backend's ``Result.wall_time``), the objective and the MAE, then the mean time per
flight split into solver and driver overhead.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from taopdp.instance import load_instance
from taopdp.monitoring.driver import run_policy
from taopdp.monitoring.estimation import dataset_from_spec
from taopdp.plan import SolveOptions

ROOT = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instance", default="chicago-sketch-fleet10")
    ap.add_argument("--flights", type=int, default=20)
    ap.add_argument("--time-limit", type=float, default=5.0, help="alns seconds per flight")
    ap.add_argument("--policy", default="ours")
    ap.add_argument("--dataset", default="synthetic:7:150")
    args = ap.parse_args(argv)
    inst = load_instance(ROOT / "instances" / f"{args.instance}.json")
    gt = dataset_from_spec(args.dataset, inst)
    t = time.perf_counter()

    def show(rec, _n) -> None:
        wall = rec.solver.get("wall_time")
        obj = f"{rec.objective:.4f}" if rec.objective is not None else "-"
        mae = f"{rec.mae:.4f}" if rec.mae is not None else "-"
        print(f"| {rec.index} | {rec.leg} | {obj} | {wall:.2f} | {mae} |" if wall is not None
              else f"| {rec.index} | {rec.leg} | {obj} | - | {mae} |", flush=True)

    print(f"{args.instance}, {len(inst.uavs)} UAVs, policy {args.policy}, alns {args.time_limit:g} s, "
          f"{args.dataset}\n")
    print("| flight | leg | objective | solver (s) | MAE |")
    print("|---|---|---|---|---|")
    res = run_policy(inst, gt, args.policy, flights=args.flights, seed=0, backend="alns",
                     options=SolveOptions(time_limit=args.time_limit, seed=0), on_flight=show)
    wall = time.perf_counter() - t
    n = len(res.flights)
    print(f"\n{n} flights in {wall:.1f} s: {res.wall_time / n:.2f} s per flight "
          f"(solver {res.solver_time / n:.2f} s, driver {res.driver_time / n:.2f} s); final MAE {res.mae:.4f}")


if __name__ == "__main__":
    main()
