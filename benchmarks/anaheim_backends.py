"""Which backend for the Anaheim static study (issue 12): objective against the optimum, time per flight.

``record``: the flights' problems of a real multi-flight run — Algorithm 2 on
``instances/anaheim-gv-c1800.json`` with the ground truth ``--dataset`` (default: seeded synthetic
flows), ``--flights`` flights of one policy (``ours``: taop-dp with the weights D · I(v) of the
monitoring state; ``otop-rv``: its static weights) flown with ``--driver-backend``. Each flight's
instance (start, end and weights of that flight) is written to ``DIR/flight-KK.json`` and the
policy to ``DIR/policy.txt``.

``compare``: every recorded flight solved by each backend of ``--backends`` with seed 0 and its
default options (what the experiment grid uses; ``bnp`` and ``cpsat`` with ``--exact-limit``
seconds; ``NAME:SECONDS``, e.g. ``alns:5``, gives that entry its own time limit, so one run compares
several limits of a backend). Printed per flight and backend: objective, termination, bound and wall time; then one
Markdown row per backend with the gap to the best known value of the flight (the best objective
of all backends and of the earlier ``compare`` outputs given with ``--known``, or the proven
optimum), how many flights are within 1 % of it, the gap to the
best proven bound (an upper bound on the distance to the optimum) and the wall time per flight.
Run from the checkout::

    .venv/bin/python benchmarks/anaheim_backends.py record /tmp/an/ours --flights 10
    .venv/bin/python benchmarks/anaheim_backends.py compare /tmp/an/ours --backends bnp greedy alns
    .venv/bin/python benchmarks/anaheim_backends.py compare /tmp/an/ours --backends alns alns:5 alns:10

``study``: an experiment grid (``taopdp experiment``'s spec, with ``--seeds`` to reduce it) whose
solves all get ``--time-limit`` seconds. The grid itself passes no time limit (``execute_run``
calls ``run_policy`` with the backend's default options), so this runs the same grid, cache and
outputs with a ``run_fn`` that does; the cache (``OUTPUT/cache``) is resumable like the grid's.
Its run keys do not hold the time limit: keep it apart from the caches of default-limit grids::

    nice -n 5 .venv/bin/python benchmarks/anaheim_backends.py study experiments/anaheim-static.toml \
        --time-limit 10 --policy-limit otop-rv=30 --seeds 0 --extra-seeds 0:1 -o results/anaheim-static-alns10s

Timings on a shared machine are noisy; compare backends within one run.
"""

from __future__ import annotations

import argparse
import math
import re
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


def backend_limit(entry: str, exact_limit: float) -> tuple[str, float | None]:
    """Backend name and time limit of a ``--backends`` entry ``NAME`` or ``NAME:SECONDS``.

    Without ``:SECONDS`` the exact backends get ``exact_limit`` and the others their default
    (``None``), as in the grid.
    """
    name, sep, secs = entry.partition(":")
    if sep and not name.startswith("pyomo"):
        try:
            limit = float(secs)
        except ValueError:
            raise SystemExit(f"error: --backends: time limit of {entry!r} is not a number") from None
        if not limit > 0:
            raise SystemExit(f"error: --backends: time limit of {entry!r} must be positive")
        return name, limit
    return entry, exact_limit if entry in EXACT else None


def known_values(outputs: list[Path]) -> dict[str, float]:
    """Best objective per flight in earlier ``compare`` outputs (lines ``flight-KK: NAME VALUE (...``)."""
    best: dict[str, float] = {}
    for path in outputs:
        for line in path.read_text().splitlines():
            m = re.match(r"(flight-\d+): \S+\s+(\S+) \(", line)
            if m and math.isfinite(value := float(m.group(2))):
                best[m.group(1)] = max(best.get(m.group(1), -math.inf), value)
    return best


def compare(folder: Path, backends: list[str], exact_limit: float,
            known: dict[str, float] | None = None) -> list[str]:
    """Solve every recorded flight with every backend entry; Markdown rows of the comparison.

    ``known``: best objectives of earlier runs per flight name, candidates for the best known value.
    """
    pol = get_policy(folder.joinpath("policy.txt").read_text().strip())
    form = get_formulation(pol.formulation, **pol.formulation_params())
    files = sorted(folder.glob("flight-*.json"))
    res: dict[str, list[Result]] = {b: [] for b in backends}
    for f in files:
        inst = load_instance(f)
        for name in backends:
            backend, limit = backend_limit(name, exact_limit)
            r = get_backend(backend).solve(inst, form, SolveOptions(seed=0, threads=1, time_limit=limit))
            res[name].append(r)
            print(f"{f.stem}: {name:6s} {r.objective if r.objective is not None else float('nan'):.6f} "
                  f"({r.termination.value}, bound {r.bound}) in {r.wall_time:.2f} s", flush=True)
    known = known or {}
    best = [max(max((res[b][k].objective or -math.inf) for b in backends), known.get(f.stem, -math.inf))
            for k, f in enumerate(files)]
    from_known = sum(known.get(f.stem, -math.inf) > max((res[b][k].objective or -math.inf) for b in backends)
                     for k, f in enumerate(files))
    bound = [min((r.bound for b in backends if (r := res[b][k]).bound is not None and math.isfinite(r.bound)),
                 default=math.inf) for k in range(len(files))]
    proven = sum(any(res[b][k].termination.value == "optimal" for b in backends) for k in range(len(files)))
    rows = [f"{form.name}, {len(files)} flights of {pol.name} ({folder}); optimum proven on {proven}; "
            f"best known from an earlier run (--known) on {from_known}", "",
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


def execute_limited(instance: Instance, gt: Any, run: Any, key: str = "", *, time_limit: float,
                    policy_limits: dict[str, float] | None = None) -> dict[str, Any]:
    """``taopdp.experiments.grid.execute_run`` with ``time_limit`` seconds for every solve of the run
    (``policy_limits[run.policy]`` if given)."""
    from taopdp.experiments.grid import execute_run

    time_limit = (policy_limits or {}).get(run.policy, time_limit)
    row = execute_run(instance, gt, run, key, SolveOptions(seed=run.seed, threads=1, time_limit=time_limit))
    return row | {"time_limit": time_limit}


def study(spec_path: Path, time_limit: float, out: Path, seeds: str | None, workers: int,
          policy_limits: dict[str, float], extra: tuple[float, tuple[int, ...]] | None = None) -> None:
    """Run the grid of ``spec_path`` (optionally with other seeds) at ``time_limit`` s per solve into ``out``.

    ``policy_limits``: other limits for some policies; ``extra = (coverage, seeds)``: the runs of
    these further seeds at that coverage (a fraction) are added to the grid.
    """
    import functools
    import time

    from taopdp.experiments.grid import run_grid
    from taopdp.experiments.outputs import write_grid_outputs
    from taopdp.experiments.spec import load_spec
    from taopdp.library import resolve

    spec = load_spec(spec_path)
    limits = f"every solve {time_limit:g} s" + "".join(f", {p} {t:g} s" for p, t in policy_limits.items())
    added = f"; seeds {list(extra[1])} added at {100 * extra[0]:g} %" if extra else ""
    spec = spec.with_overrides(name=out.name, seeds=tuple(int(s) for s in seeds.split(",")) if seeds else None,
                               description=f"{spec.description}; {limits}{added} "
                                           "(benchmarks/anaheim_backends.py study)")
    runs = spec.runs()
    if extra:
        runs += [r for r in spec.with_overrides(seeds=extra[1]).runs() if r.coverage == extra[0]]
    instance = load_instance(resolve(spec.instance))
    gt = dataset_from_spec(spec.dataset, instance)
    t0 = time.perf_counter()

    def progress(row: dict[str, Any], done: int, total: int) -> None:
        r = row["run"]
        print(f"[{done}/{total}] {time.perf_counter() - t0:.0f} s: {r['scenario']} {r['policy']} "
              f"{100 * r['coverage']:g} % seed {r['seed']}: MAE {row['mae']:.3f} ({row['wall_time']:.1f} s)",
              flush=True)

    result = run_grid(runs, instance, gt, cache_dir=out / "cache", workers=workers, on_result=progress,
                      run_fn=functools.partial(execute_limited, time_limit=time_limit,
                                               policy_limits=policy_limits))
    if result.failures:
        raise SystemExit(f"error: {len(result.failures)} runs failed, first: {result.failures[0][1]}")
    paths = write_grid_outputs(result, out, spec)
    print(f"{len(result.runs)} runs ({result.executed} executed, {result.cached} cached) in "
          f"{time.perf_counter() - t0:.0f} s on {result.workers} workers; outputs in {out} "
          f"({len(paths)} files)")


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
    cmp_.add_argument("--backends", nargs="+", default=["bnp", "greedy", "alns"],
                      help="backends, NAME or NAME:SECONDS (that time limit)")
    cmp_.add_argument("--known", nargs="*", type=Path, default=[],
                      help="earlier compare outputs whose objectives count as best known values")
    cmp_.add_argument("--exact-limit", type=float, default=60.0, help="time limit of bnp/cpsat/highs (s)")
    st = sub.add_parser("study", help="an experiment grid with a time limit for every solve")
    st.add_argument("spec", type=Path, help="grid spec (TOML), e.g. experiments/anaheim-static.toml")
    st.add_argument("--time-limit", type=float, required=True, help="seconds per solve")
    st.add_argument("-o", "--output", type=Path, required=True, help="output directory (cache in OUTPUT/cache)")
    st.add_argument("--seeds", help="comma list of coverage seeds instead of the spec's")
    st.add_argument("--workers", type=int, default=2)
    st.add_argument("--policy-limit", action="append", default=[], metavar="POLICY=SECONDS",
                    help="another time limit for one policy (repeatable)")
    st.add_argument("--extra-seeds", metavar="COVERAGE:SEEDS",
                    help="add the runs of these seeds at one coverage (percent), e.g. 0:1,2")
    args = ap.parse_args(argv)
    if args.cmd == "study":
        try:
            policy_limits = {p: float(t) for p, _, t in (e.partition("=") for e in args.policy_limit)}
            cov, _, more = args.extra_seeds.partition(":") if args.extra_seeds else ("", "", "")
            extra = (float(cov) / 100, tuple(int(x) for x in more.split(","))) if args.extra_seeds else None
        except ValueError as exc:
            raise SystemExit(f"error: --policy-limit / --extra-seeds: {exc}") from None
        study(args.spec, args.time_limit, args.output, args.seeds, args.workers, policy_limits, extra)
    elif args.cmd == "record":
        record(args.folder, args.dataset, args.policy, args.flights, args.driver_backend)
    else:
        print("\n".join(compare(args.folder, args.backends, args.exact_limit, known_values(args.known))))


if __name__ == "__main__":
    main()
