"""``taopdp experiment``: a thin wrapper over :func:`taopdp.experiments.run_experiment`.

The lead's main CLI calls :func:`register`. Imports are lazy so that ``taopdp --help`` stays fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from taopdp.cli_options import at_least, percentages, positive


def experiment_cmd(
    spec: Annotated[Path | None, typer.Argument(help="grid spec (TOML), e.g. experiments/static.toml")] = (
        None),
    instance: Annotated[str | None, typer.Option(help="instance JSON with GV schedules, or a shipped "
                                                      "instance name (`taopdp instances`)")] = None,
    dataset: Annotated[str | None, typer.Option(help="ground truth (.npz) or synthetic[:SEED[:N]]")] = None,
    name: Annotated[str | None, typer.Option(help="grid name (default output: results/NAME, or "
                                                  "results/NAME/SETTINGS-HASH when flags change the "
                                                  "spec's settings)")] = None,
    flights: Annotated[int | None, typer.Option(help="GV legs per run (paper: 20)",
                                                callback=at_least(1, "GV legs"))] = None,
    scenarios: Annotated[int | None, typer.Option(help="number of scenarios",
                                                  callback=at_least(1, "scenarios"))] = None,
    spacing_min: Annotated[float | None, typer.Option("--spacing-min", help="minutes between scenario "
                                                                            "starts",
                                                                            callback=positive("minutes"))] = None,
    first_min: Annotated[float | None, typer.Option("--first-min", help="start of the first scenario, "
                                                                        "minutes",
                                                                        callback=at_least(0, "minutes"))] = None,
    policies: Annotated[str | None, typer.Option(help="comma list: ours,linear,noinfo,otop-rv")] = None,
    coverages: Annotated[str | None, typer.Option(help="comma list of percentages: 0,25,50,75,100",
                                                  callback=percentages(many=True))] = None,
    seeds: Annotated[str | None, typer.Option(help="comma list of seeds")] = None,
    backends: Annotated[str | None, typer.Option(help="comma list of backends (enum, cpsat, …)")] = None,
    time_limit: Annotated[float | None, typer.Option("--time-limit", help="seconds per solve in every run, "
                                                                          "over the spec's time limits "
                                                                          "(default: the spec's, else each "
                                                                          "backend's own)",
                                                     callback=positive("seconds"))] = None,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="output directory (refused if it "
                                                                       "holds results of other settings, "
                                                                       "see --force)")] = None,
    cache: Annotated[Path | None, typer.Option(help="run cache directory (default OUTPUT/cache; for "
                                                    "changed settings the spec's own cache)")] = None,
    force: Annotated[bool, typer.Option(help="replace results of other settings, or different results, "
                                             "in OUTPUT (e.g. the shipped results/NAME)")] = False,
    fresh: Annotated[bool, typer.Option(help="delete the cache first (repeat every run)")] = False,
    scheduler: Annotated[str | None, typer.Option(help="address of a running Dask scheduler")] = None,
    workers: Annotated[int | None, typer.Option(help="LocalCluster workers (default: cores)",
                                                callback=at_least(1, "workers"))] = None,
    serial: Annotated[bool, typer.Option(help="no Dask: run here one after the other")] = False,
    figures: Annotated[bool, typer.Option(help="write the PNG figures")] = True,
    dry_run: Annotated[bool, typer.Option(help="print the grid and how many runs are cached")] = False,
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
) -> None:
    """Run an experiment grid (scenarios × policies × coverages × seeds × backends) on Dask.

    Finished runs are cached under their input hash: re-running resumes an interrupted grid.

    Flags override the spec file; without SPEC give --instance, --dataset, --scenarios, --spacing-min.
    Results of other settings are never replaced: flags that change the spec's settings write to
    results/NAME/SETTINGS-HASH; the spec's own settings update results/NAME only when the results
    are identical (or with --force).
    """
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from taopdp.experiments.outputs import guard_results, guard_settings, settings_hash
    from taopdp.experiments.runner import default_output, run_experiment
    from taopdp.experiments.spec import (
        GridSpec,
        SpecError,
        load_spec,
        parse_ints,
        parse_list,
        parse_percentages,
        scenario_starts,
    )
    from taopdp.library import resolve
    from taopdp.output_paths import check_folder

    if workers is not None and workers < 1:
        raise SpecError(f"--workers must be >= 1, got {workers}")
    if serial and (scheduler or workers):
        raise SpecError("--serial runs without Dask: drop --scheduler / --workers")
    if spec is not None:
        grid = load_spec(spec)
        sc = None
        own = grid
        if scenarios is not None or spacing_min is not None or first_min is not None:
            old = grid.scenarios
            step = (old[1].start - old[0].start) if len(old) > 1 else 0.0
            sc = scenario_starts(scenarios if scenarios is not None else len(old),
                                 60.0 * spacing_min if spacing_min is not None else step,
                                 60.0 * first_min if first_min is not None else old[0].start)
    else:
        if instance is None or dataset is None or scenarios is None:
            raise SpecError("without a SPEC file give --instance, --dataset and --scenarios (and --spacing)")
        sc = scenario_starts(scenarios, 60.0 * (spacing_min or 0.0), 60.0 * (first_min or 0.0))
        grid = GridSpec(name=name or "grid", instance=str(resolve(instance)), dataset=dataset, scenarios=sc)
        own = None
    new_coverages = parse_percentages(coverages) if coverages else None
    grid = grid.with_overrides(
        paper=_paper_on(grid.paper, grid.coverages, new_coverages) if new_coverages else None,
        name=name,
        instance=str(resolve(instance)) if instance is not None else None,
        dataset=dataset,
        scenarios=sc,
        flights=flights,
        policies=parse_list(policies, "policies") if policies else None,
        coverages=new_coverages,
        seeds=parse_ints(seeds, "seeds") if seeds else None,
        backends=parse_list(backends, "backends") if backends else None,
        time_limit=time_limit,
    )
    variant = own is not None and settings_hash(grid) != settings_hash(own)
    out = output or (default_output(grid) / settings_hash(grid) if variant else default_output(grid))
    if cache is None and output is None and variant:
        cache = default_output(grid) / "cache"  # runs are cached by their inputs: shared with the spec's
    check_folder(out, "--output")  # before any run: a wrong path fails in one line
    check_folder(cache, "--cache")
    guard_settings(out, grid, force=force)
    console = Console(stderr=True)
    per_policy = ", ".join(f"{p} {t:g} s" for p, t in grid.policy_time_limits.items())
    if grid.time_limit is not None:
        limits = f"; {grid.time_limit:g} s per solve" + (f" ({per_policy})" if per_policy else "")
    else:
        limits = f"; {per_policy} per solve, the others at the backend's default limit" if per_policy else ""
    typer.echo(f"grid {grid.name!r}: {len(grid.scenarios)} scenarios × {len(grid.policies)} policies × "
               f"{len(grid.coverages)} coverages × {len(grid.seeds)} seeds × {len(grid.backends)} backends "
               f"= {grid.n_runs} runs of {grid.flights} flights{limits}")
    from taopdp.instance import load_instance as _load_instance

    typer.echo(f"decay c = {_load_instance(resolve(grid.instance)).decay:g} s "
               f"(instance {grid.instance}; the paper-reproduction default is c = T_h = 1800 s)", err=True)
    if dry_run:
        from taopdp.experiments.grid import ResultCache, plan_runs
        from taopdp.instance import load_instance
        from taopdp.monitoring.estimation import dataset_from_spec

        inst = load_instance(resolve(grid.instance))
        keys = plan_runs(grid.runs(), inst, dataset_from_spec(grid.dataset, inst))
        c = ResultCache(cache or Path(out) / "cache")
        typer.echo(f"{sum(k in c for k in keys)} of {len(keys)} runs cached in {c.directory}")
        return
    with Progress(TextColumn("[bold]runs"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("{task.description}"), TimeElapsedColumn(), console=console,
                  disable=quiet or not console.is_terminal) as bar:
        task = bar.add_task("", total=grid.n_runs)

        def on_start(total, cached):
            bar.update(task, total=total, completed=cached, description=f"{cached} cached")

        def on_result(row, done, total):
            r = row["run"]
            bar.update(task, completed=done, description=f"{r['scenario']} {r['policy']} "
                       f"{100 * r['coverage']:g}%: MAE {row['mae']:.3f}")

        result, paths = run_experiment(grid, out, cache_dir=cache, fresh=fresh, scheduler=scheduler,
                                       workers=workers, serial=serial, figures=figures, on_start=on_start,
                                       on_result=on_result,
                                       before_write=lambda res: guard_results(out, res, force=force,
                                                                              cache=cache or Path(out) / "cache"))
    rate = f", {result.runs_per_minute:.1f} runs/min" if result.executed else ""
    typer.echo(f"{len(result.rows)} of {len(result.runs)} runs finished ({result.executed} executed, "
               f"{result.cached} from the cache) in {result.wall_time:.1f} s on {result.workers} "
               f"worker(s){rate}")
    if result.stale:
        typer.echo(f"warning: {len(result.stale)} of the cached runs were made by another version or settings "
                   f"of their backend ({_stamps(result)}); --fresh repeats every run", err=True)
    if "table_md" in paths:
        typer.echo(paths["table_md"].read_text())
    typer.echo(f"written to {out}: " + ", ".join(sorted(p.name for p in paths.values())))
    if result.failures:
        for run, msg in result.failures[:10]:
            typer.echo(f"FAILED {run.scenario} {run.policy} {100 * run.coverage:g}% seed {run.seed} "
                       f"{run.backend}: {msg}", err=True)
        typer.echo(f"{len(result.failures)} run(s) failed", err=True)
        raise typer.Exit(1)


def _stamps(result) -> str:
    """``alns 3 → 4``: the backend versions of the stale cached rows against the current ones."""
    from taopdp.experiments.grid import backend_stamp

    rows = {r["key"]: r for r in result.rows}
    now: dict[str, dict] = {}
    pairs = set()
    for key in result.stale:
        old = rows[key]["backend_stamp"]
        if old["name"] not in now:
            now[old["name"]] = backend_stamp(old["name"])
        new = now[old["name"]]
        what = (f"version {old['version'] or '?'} → {new['version'] or '?'}" if old["version"] != new["version"]
                else "other settings")
        pairs.add(f"{old['name']} {what}")
    return ", ".join(sorted(pairs))


def _paper_on(paper: dict[str, tuple[float, ...]], old: tuple[float, ...],
              new: tuple[float, ...]) -> dict[str, tuple[float, ...]]:
    """The paper's reference table (one value per coverage of ``old``) laid out on the coverages
    ``new``: a coverage the paper does not give is ``nan`` (compared nowhere, written as null)."""
    pos = {round(c, 9): k for k, c in enumerate(old)}
    return {p: tuple(vals[pos[round(c, 9)]] if round(c, 9) in pos else float("nan") for c in new)
            for p, vals in paper.items()}


def register(app: typer.Typer) -> None:
    """Add ``experiment`` to the main ``taopdp`` app."""
    app.command("experiment")(experiment_cmd)
