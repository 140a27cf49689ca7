"""Which backend for the Anaheim static study (issue 12): objective against the optimum, time per flight.

``record``: the flights' problems of a real multi-flight run — Algorithm 2 on
``instances/anaheim-gv-c1800.json`` with the ground truth ``--dataset`` (default: seeded synthetic
flows), ``--flights`` flights of one policy (``ours``: taop-dp with the weights D · I(v) of the
monitoring state; ``otop-rv``: its static weights) flown with ``--driver-backend``. Each flight's
instance (start, end and weights of that flight) is written to ``DIR/flight-KK.json`` and the
policy to ``DIR/policy.txt``.

``compare``: every recorded flight solved by each backend of ``--backends`` with seed 0 and its
default options (what the experiment grid uses; ``bnp`` and ``cpsat`` with ``--exact-limit``
seconds). Printed per flight and backend: objective, termination, bound and wall time; then one
Markdown row per backend with the gap to the best known value of the flight (the best objective
of all backends, or the proven optimum), how many flights are within 1 % of it, the gap to the
best proven bound (an upper bound on the distance to the optimum) and the wall time per flight.
Run from the checkout::

    .venv/bin/python benchmarks/anaheim_backends.py record /tmp/an/ours --flights 10
    .venv/bin/python benchmarks/anaheim_backends.py compare /tmp/an/ours --backends bnp greedy alns

Timings on a shared machine are noisy; compare backends within one run.
"""

from __future__ import annotations

import argparse
import math
import statistics
from pathlib import Path
from typing import Any

from taopdp.backends import get_backend
from taopdp.formulations import get_formulation
from taopdp.instance import Instance, load_instance, save_instance
from taopdp.monitoring.driver import run_policy
from taopdp.monitoring.estimation import dataset_from_spec
from taopdp.monitoring.policies import get_policy
from taopdp.plan import Result, SolveOptions

ROOT = Path(__file__).resolve().parent.parent
INSTANCE = ROOT / "instances" / "anaheim-gv-c1800.json"
#: backends given ``--exact-limit`` (the others run with their defaults, as in the grid)
EXACT = ("bnp", "cpsat", "highs")


class Recording:
    """A backend that records every instance it is asked to solve, then solves it."""

    def __init__(self, inner: Any) -> None:
        self.inner, self.name = inner, inner.name
        self.calls: list[Instance] = []

    def supports(self, formulation: Any) -> bool:
        return self.inner.supports(formulation)

    def solve(self, instance: Instance, formulation: Any, options: SolveOptions | None = None) -> Result:
        self.calls.append(instance)
        return self.inner.solve(instance, formulation, options)


def record(out: Path, dataset: str, policy: str, flights: int, backend: str) -> None:
    """Write the instance of each flight of one run of ``policy`` to ``out``."""
    inst = load_instance(INSTANCE)
    gt = dataset_from_spec(dataset, inst)
    rec = Recording(get_backend(backend))
    run_policy(inst, gt, policy, flights=flights, backend=rec)  # type: ignore[arg-type]
    out.mkdir(parents=True, exist_ok=True)
    (out / "policy.txt").write_text(f"{policy}\n")
    for k, inst_h in enumerate(rec.calls):
        save_instance(inst_h, out / f"flight-{k:02d}.json")
    print(f"{len(rec.calls)} flights of {policy} ({dataset}, flown by {backend}) in {out}")


def compare(folder: Path, backends: list[str], exact_limit: float) -> list[str]:
    """Solve every recorded flight with every backend; Markdown rows of the comparison."""
    pol = get_policy(folder.joinpath("policy.txt").read_text().strip())
    form = get_formulation(pol.formulation, **pol.formulation_params())
    files = sorted(folder.glob("flight-*.json"))
    res: dict[str, list[Result]] = {b: [] for b in backends}
    for f in files:
        inst = load_instance(f)
        for name in backends:
            limit = exact_limit if name in EXACT else None
            r = get_backend(name).solve(inst, form, SolveOptions(seed=0, threads=1, time_limit=limit))
            res[name].append(r)
            print(f"{f.stem}: {name:6s} {r.objective if r.objective is not None else float('nan'):.6f} "
                  f"({r.termination.value}, bound {r.bound}) in {r.wall_time:.2f} s", flush=True)
    best = [max((res[b][k].objective or -math.inf) for b in backends) for k in range(len(files))]
    bound = [min((r.bound for b in backends if (r := res[b][k]).bound is not None and math.isfinite(r.bound)),
                 default=math.inf) for k in range(len(files))]
    proven = sum(any(res[b][k].termination.value == "optimal" for b in backends) for k in range(len(files)))
    rows = [f"{form.name}, {len(files)} flights of {pol.name} ({folder}); optimum proven on {proven}", "",
            "| backend | mean gap to best known | worst | flights within 1 % of best known "
            "| mean gap to best bound | mean time / flight (s) | worst time (s) |",
            "|---|---|---|---|---|---|---|"]
    for name in backends:
        obj = [r.objective if r.objective is not None else 0.0 for r in res[name]]
        gaps = [100.0 * (b - o) / b for b, o in zip(best, obj, strict=True)]
        to_bound = [100.0 * (u - o) / u for u, o in zip(bound, obj, strict=True) if math.isfinite(u)]
        times = [r.wall_time for r in res[name]]
        rows.append(f"| {name} | {statistics.mean(gaps):.2f} % | {max(gaps):.2f} % "
                    f"| {sum(g <= 1.0 for g in gaps)} / {len(gaps)} "
                    f"| {f'{statistics.mean(to_bound):.2f} %' if to_bound else '—'} "
                    f"| {statistics.mean(times):.2f} | {max(times):.2f} |")
    return rows


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    rec = sub.add_parser("record", help="write the flights' instances of one run")
    rec.add_argument("folder", type=Path)
    rec.add_argument("--dataset", default="synthetic:0:200", help="ground truth (.npz) or synthetic[:SEED[:N]]")
    rec.add_argument("--policy", default="ours")
    rec.add_argument("--flights", type=int, default=10)
    rec.add_argument("--driver-backend", default="greedy", help="backend that flies the recorded run")
    cmp_ = sub.add_parser("compare", help="solve the recorded flights with each backend")
    cmp_.add_argument("folder", type=Path)
    cmp_.add_argument("--backends", nargs="+", default=["bnp", "greedy", "alns"])
    cmp_.add_argument("--exact-limit", type=float, default=60.0, help="time limit of bnp/cpsat/highs (s)")
    args = ap.parse_args(argv)
    if args.cmd == "record":
        record(args.folder, args.dataset, args.policy, args.flights, args.driver_backend)
    else:
        print("\n".join(compare(args.folder, args.backends, args.exact_limit)))


if __name__ == "__main__":
    main()
