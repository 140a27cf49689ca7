"""``taopdp simulate ...``: build the SUMO network, run the recording simulation (thin wrappers)."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from taopdp.cli_options import at_least, positive

#: Help of the instance arguments (a path, or a name that :func:`taopdp.library.resolve` finds).
INSTANCE_HELP = "Instance JSON file, or the name of a shipped instance (`taopdp instances`)."

app = typer.Typer(help="SUMO ground truth: network build and recording runs.", no_args_is_help=True)


def _echo(msg: str) -> None:
    typer.echo(msg, err=True)


@app.command("build-network")
def build_network_cmd(
    instance: str = typer.Argument(..., help=INSTANCE_HELP),
    output: Path = typer.Option(Path("sumo-net"), "--output", "-o", help="Output directory."),
    trips: Path | None = typer.Option(None, "--trips", help="TNTP OD matrix for the signal splits "
                                      "(default: Sioux Falls)."),
    speed: float = typer.Option(50 / 3.6, "--speed", help="Speed limit on every edge, m/s.", callback=positive("m/s")),
) -> None:
    """Build the SUMO network (netconvert) with split-phase fixed-time signals."""
    from taopdp.instance import load_instance
    from taopdp.library import resolve
    from taopdp.output_paths import check_folder
    from taopdp.simulation.network import build_network

    check_folder(output, "--output")
    inst = load_instance(resolve(instance))
    net = build_network(inst, output, od_file=trips, speed=speed, reuse=False)
    typer.echo(f"{net.net_file}  ({len(net.edge_map)} edges, {len(net.manifest['signals'])} signals; "
               f"mapping {net.directory / 'edge_map.json'})")


@app.command("run")
def run_cmd(
    instance: str = typer.Argument(..., help=INSTANCE_HELP),
    hours: float = typer.Option(..., "--hours", help="Recorded hours (after the warm-up).", callback=positive("h")),
    demand: str = typer.Option("static", "--demand", help="static | daily"),
    seed: int = typer.Option(1, "--seed", callback=at_least(0, "seed")),
    output: Path = typer.Option(..., "--output", "-o", help="Dataset file (.npz)."),
    scale: float = typer.Option(0.02, "--scale", help="Share of the TNTP OD matrix per hour.",
                                callback=positive("share of the OD matrix per hour")),
    warmup_hours: float = typer.Option(2.0, "--warmup-hours", help="Warm-up simulated before recording, hours.",
                                       callback=at_least(0, "h")),
    resume: bool = typer.Option(False, "--resume", help="Continue from the last checkpoint in the work dir."),
    dua_iterations: int = typer.Option(8, "--dua-iterations", help="duaIterate iterations (0 = free-flow "
                                       "shortest paths).", callback=at_least(0, "iterations")),
    dua_window_hours: float = typer.Option(2.0, "--dua-window-hours", help="Time window of the route "
                                           "assignment, hours.", callback=positive("h")),
    checkpoint_hours: float = typer.Option(10.0, "--checkpoint-hours", help="Save SUMO state every N "
                                           "simulated hours.", callback=positive("h")),
    rerouting_period: float = typer.Option(300.0, "--rerouting-period", help="Vehicle rerouting period, s.",
                                           callback=positive("s")),
    speed: float = typer.Option(50 / 3.6, "--speed", callback=positive("m/s")),
    trips: str | None = typer.Option(None, "--od-file", help="TNTP OD matrix (default: Sioux Falls)."),
    profile: str | None = typer.Option(None, "--profile-file", help="Daily profile CSV (hour,factor)."),
    workdir: str | None = typer.Option(None, "--workdir", help="Work directory (default OUTPUT.work)."),
    signal_control: str = typer.Option("static", "--signal-control", help="static (fixed-time plans) | "
                                       "actuated (the same plans, each green 5 s to twice its duration)."),
    fail_on_jam: bool = typer.Option(False, "--fail-on-jam", help="Exit with an error if the network jams."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress bar."),
) -> None:
    """Simulate through libsumo and record per-edge 10-minute flow, density and speed."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TaskID, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from taopdp.library import resolve
    from taopdp.output_paths import check_file, check_folder
    from taopdp.simulation.runner import JamWarning, RunConfig, run_simulation

    check_file(output, "--output")
    default_work = output.with_name(output.name.removesuffix(".npz") + ".work")
    check_folder(workdir if workdir is not None else default_work, "--workdir")
    instance = str(resolve(instance))
    cfg = RunConfig(instance=str(instance), hours=hours, demand=demand, seed=seed, output=str(output),
                    scale=scale, warmup_hours=warmup_hours, dua_iterations=dua_iterations,
                    dua_window_hours=dua_window_hours, checkpoint_hours=checkpoint_hours,
                    rerouting_period=rerouting_period, speed=speed, od_file=trips, profile_file=profile,
                    workdir=workdir, signal_control=signal_control)
    console = Console(stderr=True)
    show = not quiet and console.is_terminal
    with Progress(TextColumn("[bold]{task.fields[stage]}"), BarColumn(), TextColumn("{task.description}"),
                  TimeElapsedColumn(), TimeRemainingColumn(), console=console, disable=not show) as bar:
        tasks: dict[str, TaskID] = {}

        def assignment(k, n, phase):   # duaIterate iteration k (0-based) of n, routing or simulating
            if "dua" not in tasks:
                tasks["dua"] = bar.add_task("", total=n, stage="route assignment")
            bar.update(tasks["dua"], completed=k + (0.5 if phase == "simulating" else 0.0),
                       description=f"iteration {k + 1}/{n}: {phase}")

        def progress(t, end, rec):
            if "sim" not in tasks:
                if "dua" in tasks:
                    bar.update(tasks["dua"], completed=cfg.dua_iterations, description="done")
                tasks["sim"] = bar.add_task("", total=cfg.end, stage="simulating")
            bar.update(tasks["sim"], completed=t,
                       description=f"{t / 3600:6.2f}/{end / 3600:g} h  run {rec['running']} "
                       f"wait {rec['waiting']} tp {rec['teleports']}")

        def report(msg):
            (bar.console.print if show else _echo)(msg)

        gt = run_simulation(cfg, resume=resume, progress=progress, report=report,
                            assignment_progress=assignment)
    s = gt.metadata["stats"]
    typer.echo(f"{output}: {gt.n_edges} edges x {gt.n_intervals} intervals; "
               f"inserted {s['vehicles_inserted']}, "
               f"teleports {s['teleports']}, running {s['running_min_max'][0]}-{s['running_min_max'][1]}, "
               f"max waiting {s['waiting_max']}; wall {gt.metadata['wall_time_s']:.0f} s")
    for w in gt.metadata["warnings"]:
        _echo(f"warning: {w}")
    if fail_on_jam and gt.metadata["jammed"]:
        raise JamWarning("; ".join(gt.metadata["warnings"]))


@app.command("info")
def info_cmd(dataset: Path = typer.Argument(..., help="Ground-truth dataset (.npz)."),
             instance: str | None = typer.Option(None, "--instance",
                                                  help="Check edges against this instance (file or "
                                                  "shipped name).")) -> None:
    """Print a dataset's provenance and headline numbers (JSON)."""
    from taopdp.instance import load_instance
    from taopdp.library import resolve
    from taopdp.simulation.dataset import load_ground_truth, summary
    from taopdp.strict_json import dumps

    gt = load_ground_truth(dataset, load_instance(resolve(instance)) if instance else None)
    typer.echo(dumps(summary(gt), indent=1))


@app.command("provenance")
def provenance_cmd(datasets: list[Path] = typer.Argument(..., help="Datasets (.npz)."),
                   output: Path = typer.Option(..., "--output", "-o", help="JSON file to write "
                                               "('-': standard output).")) -> None:
    """Write the provenance file of shipped datasets (command, seed, versions, wall time, stats)."""
    from taopdp.output_paths import STDOUT, check_file, write_text
    from taopdp.simulation.dataset import load_ground_truth, summary
    from taopdp.strict_json import dumps

    check_file(output, "--output", stdout=True)
    entries = {p.name: summary(load_ground_truth(p)) for p in sorted(datasets)}
    write_text(output, dumps(entries, indent=1) + "\n")
    typer.echo(f"{output}: {len(entries)} datasets", err=str(output) == STDOUT)


def main() -> None:
    """Entry point for ``python -m taopdp.simulation.cli ARGS``: the same as ``taopdp simulate ARGS``
    (one-line errors with exit 2, usage errors, exit 130 on Ctrl-C)."""
    from taopdp.cli import main as cli_main

    sys.argv = [sys.argv[0], "simulate", *sys.argv[1:]]
    cli_main()


if __name__ == "__main__":
    main()
