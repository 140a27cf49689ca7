"""``taopdp mfd``: the MFD study (thin wrapper over :func:`taopdp.analysis.mfd.run_mfd_study`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from taopdp.cli_options import at_least

DEFAULT_DATASET = "instances/groundtruth/sioux-daily-24h.npz"
DEFAULT_INSTANCE = "sioux-gv-c1800"   # the studies use c = T_h (docs/ambiguities.md)
PAPER_POLICIES = "ours,linear,noinfo,otop-rv,otop-rv@100"


def mfd_cmd(
    dataset: Annotated[str, typer.Option(help="ground truth (.npz; paper: the 24-h changing-demand "
                                              "dataset) or synthetic[:SEED[:N]]")] = DEFAULT_DATASET,
    instance: Annotated[str, typer.Option(help="instance JSON with GV schedules, or a shipped instance "
                                               "name (`taopdp instances`)")] = DEFAULT_INSTANCE,
    policies: Annotated[str, typer.Option(help="comma list, NAME or NAME@COVERAGE% "
                                               "(default: the paper's five)")] = PAPER_POLICIES,
    flights: Annotated[int, typer.Option(help="GV legs (paper: 48 = 24 h)", callback=at_least(1, "GV legs"))] = 48,
    start_min: Annotated[float, typer.Option("--start-min", help="run start, minutes since the dataset's "
                                                                 "first interval",
                                                                 callback=at_least(0, "minutes"))] = 0.0,
    skip_hours: Annotated[float, typer.Option(help="hours left out at the start (paper: 2)",
                                              callback=at_least(0, "h"))] = 2.0,
    seed: Annotated[int, typer.Option(help="seed (coverage subset, backend)", callback=at_least(0, "seed"))] = 0,
    backend: Annotated[str, typer.Option("--backend", "-b", help="enum, cpsat, highs, greedy")] = "enum",
    error_model: Annotated[str | None, typer.Option(help="error model of the expected-error policy (`python -m "
                                                         "taopdp.monitoring.policies.expected_error DATASET -o "
                                                         "FILE`)")] = None,
    output: Annotated[Path, typer.Option("--output", "-o", help="output directory (written only when every "
                                                                "run finished)")] = Path("results/mfd"),
    figures: Annotated[bool, typer.Option(help="write the PNG figures")] = True,
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
) -> None:
    """MFD analysis: ground truth vs. each policy's reconstruction (plots, hysteresis, RMSEs).

    Network-average flow, density and speed per interval; unobserved edges: latest observation, else 0.
    """
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from taopdp.analysis.mfd import MFDError, parse_runs, run_mfd_study
    from taopdp.analysis.mfd_report import write_mfd_outputs
    from taopdp.instance import load_instance
    from taopdp.library import resolve
    from taopdp.monitoring.estimation import dataset_from_spec
    from taopdp.output_paths import check_folder

    check_folder(output, "--output")  # before the five policies run, not after
    if flights < 1:
        raise MFDError(f"--flights must be >= 1, got {flights}")
    if not (math.isfinite(start_min) and start_min >= 0):
        raise MFDError(f"--start-min: expected minutes >= 0, got {start_min!r}")
    runs = parse_runs(policies)
    policy_params = {}
    if error_model is not None:
        from taopdp.monitoring.policies.expected_error import load_error_model

        load_error_model(error_model)                # a bad file fails before any run
        policy_params["expected-error"] = {"model": error_model}
    if any(r.policy == "expected-error" for r in runs) and error_model is None:
        raise MFDError("--policies: expected-error needs --error-model FILE")
    inst = load_instance(resolve(instance))
    gt = dataset_from_spec(dataset, inst)
    console = Console(stderr=True)
    with Progress(TextColumn("[bold]runs"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("{task.description}"), TimeElapsedColumn(), console=console,
                  disable=quiet or not console.is_terminal) as bar:
        task = bar.add_task("", total=len(runs))
        study, _ = run_mfd_study(inst, gt, runs, flights=flights, start=60.0 * start_min, seed=seed,
                                 backend=backend, skip_hours=skip_hours, policy_params=policy_params,
                                 on_run=lambda lab, k, n: bar.update(task, completed=k, description=lab))
    paths = write_mfd_outputs(study, output, figures=figures)
    typer.echo(paths["errors_md"].read_text())
    typer.echo(paths["loops_md"].read_text())
    typer.echo(f"written to {output}: " + ", ".join(sorted(p.name for p in paths.values())))


def register(app: typer.Typer) -> None:
    """Add ``mfd`` to the main ``taopdp`` app."""
    app.command("mfd")(mfd_cmd)
