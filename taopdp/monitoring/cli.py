"""``taopdp calibrate`` and ``taopdp run``: thin wrappers over the library.

The lead registers them on the main app with :func:`register`. Imports are lazy so that the main
CLI starts fast. User errors are :class:`~taopdp.errors.TaopdpError` (one-line message, exit 2).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from taopdp.cli_options import at_least, percentages, positive
from taopdp.errors import TaopdpError
from taopdp.monitoring.estimation import dataset_from_spec

if TYPE_CHECKING:  # annotations only: the commands import lazily
    from taopdp.monitoring.rerouting import RendezvousChange
    from taopdp.monitoring.scenario import ExternalObservation


class MonitoringCliError(TaopdpError):
    """A bad command-line value of ``calibrate`` / ``run``."""


def _parse_sizes(text: str) -> list[int] | None:
    if text in ("all", ""):
        return None
    out: list[int] = []
    try:
        for part in text.split(","):
            if "-" in part:
                a, b = part.split("-")
                out.extend(range(int(a), int(b) + 1))
            else:
                out.append(int(part))
    except ValueError:
        raise MonitoringCliError(f"--sizes: expected 'all' or a list like '1,2,4-8', got {text!r}") from None
    return out


def _parse_coverage(text: str) -> float:
    t = text.strip().rstrip("%")
    try:
        x = float(t)
    except ValueError:
        raise MonitoringCliError(f"--coverage: expected a percentage 0..100, got {text!r}") from None
    if not 0 <= x <= 100:
        raise MonitoringCliError(f"--coverage: expected a percentage 0..100, got {text!r}")
    return x / 100.0


def calibrate_cmd(
    dataset: Annotated[
        str, typer.Argument(help="ground-truth dataset (.npz), or synthetic[:SEED[:INTERVALS]]")
    ],
    output: Annotated[
        Path, typer.Option("--output", "-o", help="curve JSON ('-': standard output, no PNG unless --plot)")
    ] = Path("curve.json"),
    plot: Annotated[
        Path | None,
        typer.Option(help="PNG of error vs revisit interval with the fits (default: OUTPUT with .png)"),
    ] = None,
    instance: Annotated[
        str | None,
        typer.Option(help="instance whose edges (and order) to use: file or shipped name (`taopdp instances`)"),
    ] = None,
    reps: Annotated[int, typer.Option(help="repetitions per S (Algorithm 1: 10)",
                                      callback=at_least(1, "repetitions per S"))] = 10,
    seed: Annotated[int, typer.Option(help="seed of the random edge selection", callback=at_least(0, "seed"))] = 0,
    sizes: Annotated[
        str, typer.Option(help="observed-edge counts S: 'all' (1..|E|) or e.g. '1-10,20,40'")
    ] = "all",
    quantity: Annotated[str, typer.Option(help="flow, density or speed")] = "flow",
    normalise: Annotated[
        str, typer.Option(help="paper (fit / 2, as eq. 14), horizon (f(T_h) = 1) or none")
    ] = "paper",
    horizon: Annotated[
        float, typer.Option(help="flight duration T_h in s (for --normalise horizon)", callback=positive("s"))
    ] = 1800.0,
    use: Annotated[str, typer.Option(help="fit used by `run --curve FILE`: log (paper) or exp")] = "log",
) -> None:
    """Algorithm 1: information-loss curve from DATASET; fit a·ln(t − b) + k and A − B·exp(−t/τ)."""
    from taopdp.monitoring.calibrate import NORMALISATIONS, calibrate
    from taopdp.output_paths import STDOUT, check_file, write_text

    # everything is checked before Algorithm 1 runs; nothing is written unless all of it succeeds
    to_stdout = str(output) == STDOUT
    check_file(output, "--output", stdout=True)
    png_path = plot if plot is not None else (None if to_stdout else output.with_suffix(".png"))
    check_file(png_path, "--plot")
    if not (math.isfinite(horizon) and horizon > 0):
        raise MonitoringCliError(f"--horizon: flight duration T_h must be a finite number > 0 s, got {horizon!r}")
    if reps < 1:
        raise MonitoringCliError(f"--reps: must be >= 1, got {reps}")
    if normalise not in NORMALISATIONS:
        raise MonitoringCliError(f"--normalise: expected one of {', '.join(NORMALISATIONS)}, got {normalise!r}")
    if use not in ("log", "exp"):
        raise MonitoringCliError(f"--use: expected log or exp, got {use!r}")
    inst = None
    if instance is not None:
        from taopdp.instance import load_instance
        from taopdp.library import resolve

        inst = load_instance(resolve(instance))
    gt = dataset_from_spec(dataset, inst)
    cal = calibrate(
        gt,
        instance=inst,
        reps=reps,
        seed=seed,
        sizes=_parse_sizes(sizes),
        quantity=quantity,
        normalise=normalise,
        horizon=horizon,
        use=use,
        source=dataset,
    )
    c = cal.curve()  # the curve `run --curve` will use: fails here (CurveError) before anything is written
    text = cal.to_json()
    write_text(output, text)
    png = None
    if png_path is not None:
        from taopdp.monitoring.plots import plot_calibration

        png = plot_calibration(cal, png_path)
    for kind, f in cal.fits.items():
        params = ", ".join(f"{k} = {v:.6g}" for k, v in f.params.items())
        typer.echo(f"{kind:>3}: {params}   R² = {f.r2:.4f}   RMSE = {f.rmse:.4g}", err=to_stdout)
    typer.echo(
        f"normalise: {normalise} (divisor {cal.divisor():.6g}); f(600) = {float(c(600.0)):.4f}, "
        f"f(1800) = {float(c(1800.0)):.4f}, f(3600) = {float(c(3600.0)):.4f}",
        err=to_stdout,
    )
    typer.echo(f"curve written to {output}" + (f", plot to {png}" if png else ""), err=to_stdout)


def run_cmd(
    instance: Annotated[
        str,
        typer.Argument(
            help="instance JSON with GV schedules, a scenario JSON (instances/scenarios/), "
            "or a shipped instance name (`taopdp instances`)"
        ),
    ],
    dataset: Annotated[
        str | None, typer.Option(help="ground-truth dataset (.npz), or synthetic[:SEED[:INTERVALS]]")
    ] = None,
    policy: Annotated[str, typer.Option(help="ours, linear, noinfo, otop-rv")] = "ours",
    flights: Annotated[int | None, typer.Option(help="GV legs to fly (default: scenario's, else 20)",
                                                callback=at_least(1, "GV legs"))] = None,
    start: Annotated[
        float | None, typer.Option(help="run start, s since the dataset's first interval", callback=at_least(0, "s"))
    ] = None,
    coverage: Annotated[str, typer.Option(help="historical coverage in percent: 0, 25, 50, 75, 100",
                                          callback=percentages())] = "0",
    seed: Annotated[int, typer.Option(help="seed of the coverage subset and the backend",
                                      callback=at_least(0, "seed"))] = 0,
    backend: Annotated[
        str, typer.Option("--backend", "-b", help="enum, cpsat, highs, greedy, pyomo:NAME")
    ] = "enum",
    output: Annotated[
        Path, typer.Option("--output", "-o", help="run JSON (CSVs, PNGs and the checkpoint beside it)")
    ] = Path("run.json"),
    curve: Annotated[
        str,
        typer.Option(
            help="policy ours: paper (eq. 14), linear, none, or a curve "
            "JSON from `taopdp calibrate` (FILE or FILE:exp)"
        ),
    ] = "paper",
    time_limit: Annotated[float | None, typer.Option(help="per-flight solver time limit, s",
                                                     callback=positive("s"))] = None,
    threads: Annotated[int, typer.Option(help="solver threads", callback=at_least(1, "solver threads"))] = 1,
    model_variant: Annotated[str, typer.Option(help="MILP backends: as-written or strengthened")] = "as-written",
    decay: Annotated[float | None, typer.Option(help="override the instance's decay constant c, s",
                                                callback=positive("s"))] = None,
    fixed_sensors: Annotated[str, typer.Option(help="comma-separated edge ids with fixed sensors")] = "",
    plots: Annotated[bool, typer.Option(help="write the routes, MAE and per-edge MAE map PNGs")] = True,
    plot_flights: Annotated[
        str,
        typer.Option(
            help="flights drawn in the routes PNG: 'auto' (all up to 8, else the first 4 and last 4), "
            "'all', or numbers from 1 like '1,2,20' or '1-4,20'"
        ),
    ] = "auto",
    fresh: Annotated[bool, typer.Option(help="ignore (overwrite) an existing checkpoint")] = False,
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
    live: Annotated[bool, typer.Option(help="closed loop with SUMO instead of --dataset (docs/live.md)")] = False,
    predictor: Annotated[str, typer.Option(help="--live: rendezvous predictor, timetable or live")] = "timetable",
    sim: Annotated[
        str, typer.Option(help="--live: simulation, e.g. 'scale=0.02,seed=1,warmup-hours=0.5,dua-iterations=0,ghost'")
    ] = "",
    bus_delay: Annotated[str, typer.Option(help="--live: forced bus delays UAV:START_S:DURATION_S,...")] = "",
    history: Annotated[str | None, typer.Option(
        help="--live: recorded dataset (.npz) whose mean flows are the historical averages (--coverage > 0)")] = None,
) -> None:
    """Algorithm 2: fly FLIGHTS flights with POLICY against DATASET; resumable (OUTPUT.checkpoint.jsonl)."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from taopdp.instance import load_instance
    from taopdp.library import resolve
    from taopdp.monitoring.driver import run_policy
    from taopdp.monitoring.outputs import check_output_paths, output_paths, write_outputs
    from taopdp.monitoring.plots import parse_flight_selection
    from taopdp.monitoring.scenario import is_scenario_file, load_scenario
    from taopdp.plan import SolveOptions

    paths = output_paths(output)
    check_output_paths(output, plots=plots)  # before any work: a wrong path fails in one line
    parse_flight_selection(plot_flights, None)  # syntax checked now, the range once flights is known
    events: tuple[RendezvousChange, ...] = ()
    observations: tuple[ExternalObservation, ...] = ()
    fixed = [s for s in fixed_sensors.split(",") if s.strip()]
    source = resolve(instance)
    instance_file = str(source)
    if is_scenario_file(source):
        sc = load_scenario(source)
        inst, instance_file = sc.instance, sc.instance_path
        events, observations = sc.events, sc.observations
        fixed = list(sc.fixed_sensors) + [f for f in fixed if f not in sc.fixed_sensors]
        flights = flights if flights is not None else sc.flights
        start = start if start is not None else sc.start
    else:
        inst = load_instance(source)
    flights = 20 if flights is None else flights
    start = 0.0 if start is None else start
    if decay is not None:
        if not (decay > 0 and math.isfinite(decay)):
            raise MonitoringCliError(f"--decay must be > 0 seconds, got {decay!r}")
        inst = dataclasses.replace(inst, decay=decay)
    if live:
        from taopdp.monitoring.live_driver import live_command

        if dataset is not None:
            raise MonitoringCliError("--live reads the traffic from SUMO: no --dataset (the historical averages "
                                     "for --coverage come from --history FILE.npz)")
        if fresh:
            paths["checkpoint"].unlink(missing_ok=True)
        live_command(instance_file, paths["json"], policy=policy, flights=flights, start=start,
                     coverage=_parse_coverage(coverage), seed=seed, backend=backend,
                     policy_params={"curve": curve} if policy == "ours" else {},
                     options=SolveOptions(seed=seed, threads=threads, time_limit=time_limit),
                     predictor=predictor, sim=sim, bus_delay=bus_delay, history=history,
                     checkpoint=paths["checkpoint"],
                     plots=plots, echo=typer.echo, events=events, fixed_sensors=fixed, observations=observations,
                     decay=decay)
        return
    if dataset is None:
        raise MonitoringCliError("--dataset is required (a ground-truth .npz or synthetic), unless --live")
    if history is not None:
        raise MonitoringCliError("--history is for --live runs (a recorded run's historical averages are its "
                                 "--dataset's)")
    gt = dataset_from_spec(dataset, inst)
    typer.echo(f"decay c = {inst.decay:g} s (instance {inst.name})", err=True)
    selected = parse_flight_selection(plot_flights, flights)
    ckpt = paths["checkpoint"]
    if fresh:
        ckpt.unlink(missing_ok=True)
    try:
        opts = SolveOptions(seed=seed, threads=threads, time_limit=time_limit, model_variant=model_variant)
    except ValueError as exc:
        raise MonitoringCliError(str(exc)) from None
    if curve != "paper" and policy != "ours":
        raise MonitoringCliError(f"--curve applies to policy 'ours' only (policy is {policy!r})")
    params = {"curve": curve} if policy == "ours" else {}
    console = Console(stderr=True)
    with Progress(
        TextColumn("[bold]flights"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.description}"),
        TimeElapsedColumn(),
        console=console,
        disable=quiet or not console.is_terminal,
    ) as bar:
        task = bar.add_task("", total=flights)

        def on_flight(rec, legs_done):
            bar.update(
                task,
                completed=legs_done,
                description=f"flight {rec.index + 1}: objective {rec.objective:.3f}",
            )

        result = run_policy(
            inst,
            gt,
            policy,
            flights=flights,
            start=start,
            coverage=_parse_coverage(coverage),
            seed=seed,
            backend=backend,
            policy_params=params,
            options=opts,
            events=events,
            fixed_sensors=fixed,
            observations=observations,
            checkpoint=ckpt,
            on_flight=on_flight,
        )
    written = write_outputs(result, output)
    if plots:
        from taopdp.monitoring.plots import plot_edge_mae, plot_mae, plot_routes

        plot_routes(inst, result, paths["routes_png"], select=selected)
        plot_mae(result, paths["mae_png"])
        plot_edge_mae(inst, result, paths["mae_map_png"])
    ckpt.unlink(missing_ok=True)
    if result.replayed:
        typer.echo(f"resumed: {result.replayed} flights replayed from the checkpoint")
    typer.echo(result.summary_line())
    extra = f", {paths['routes_png'].name}, {paths['mae_png'].name}, {paths['mae_map_png'].name}" if plots else ""
    typer.echo(
        f"written: {written['json']}, {written['mae_interval'].name}, {written['mae_edge'].name}{extra}"
    )


def register(app: typer.Typer) -> None:
    """Add ``calibrate`` and ``run`` to the main ``taopdp`` app."""
    app.command("calibrate")(calibrate_cmd)
    app.command("run")(run_cmd)
