"""The ``taopdp`` command line. Thin: every command calls a library function.

User errors (bad files, unknown names, unsupported combinations) are :class:`TaopdpError`; they
are printed as one line ``error: ...`` on stderr with exit code 2 and no traceback.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.table import Table

from taopdp.backends import BACKENDS
from taopdp.cli_options import at_least, bounded, positive
from taopdp.errors import TaopdpError

if TYPE_CHECKING:  # annotations only: recent typer raises from its own Click copy, older typer from click
    from typer import _click

#: Exit codes of every command (documented in the help and in docs/cli.md).
EXIT_OK, EXIT_VIOLATION, EXIT_BAD_INPUT, EXIT_NO_PLAN, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

app = typer.Typer(
    add_completion=True, no_args_is_help=True, pretty_exceptions_enable=False,
    help="UAV routing for urban traffic monitoring (TAOP-DP, OTOP-RV and variants).\n\n"
         "Exit codes: 0 done (a plan was found: optimal or feasible); 1 a plan or result breaks the "
         "rules (verifier) or a flight/run of `run`/`experiment` failed; 2 bad input (file, field or "
         "option named in one line); 3 no plan (proven infeasible, refused, or a limit reached before "
         "any plan); 130 interrupted (Ctrl-C; nothing half-written, checkpoints stay valid).\n\n"
         "Times are in seconds unless the option's name gives the unit (--start-min, --hours). Output "
         "paths are checked before any work; '-' is standard output where one file is written.")
#: Human output; not wrapped at 80 columns when piped (tables keep their rows on one line).
console = Console(soft_wrap=True, width=None if sys.stdout.isatty() else 10_000)


def _version(value: bool) -> None:
    if value:
        import taopdp

        typer.echo(f"taopdp {taopdp.__version__}")
        raise typer.Exit()


@app.callback()
def _options(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="print the version and exit")] = False,
) -> None:
    """UAV routing for urban traffic monitoring (TAOP-DP, OTOP-RV and variants)."""


class CliError(TaopdpError):
    """A bad command-line value."""


#: Help of the --backend option: the registered backends (`taopdp backends`).
BACKEND_HELP = ", ".join([*BACKENDS, "pyomo:NAME"]) + " (`taopdp backends`)"

#: Help of every instance argument: a path, or a name that :func:`taopdp.library.resolve` finds.
INSTANCE_HELP = ("instance JSON file, a Chao TOP / Tsiligirides OP benchmark file (detected from its content), "
                 "or the name of a shipped instance (`taopdp instances`)")


def _fail_on(exc: Exception) -> None:
    raise CliError(str(exc)) from None


@app.command()
def solve(
    instance: Annotated[Path, typer.Argument(help=INSTANCE_HELP)],
    formulation: Annotated[str | None, typer.Option(
        "--formulation", "-f", help="taop-dp, taop, otop-rv, top, top-dp (`taopdp formulations`); default "
                                    "taop-dp, or top for a TOP/OP benchmark file")] = None,
    backend: Annotated[str, typer.Option("--backend", "-b", help=BACKEND_HELP)] = "enum",
    time_limit: Annotated[float | None, typer.Option(help="seconds", callback=positive("s"))] = None,
    gap: Annotated[float | None, typer.Option(help="relative MIP gap, e.g. 0.01",
                                              callback=at_least(0, "relative MIP gap, e.g. 0.01"))] = None,
    threads: Annotated[int | None, typer.Option(help="solver threads", callback=at_least(1, "solver threads"))] = None,
    seed: Annotated[int, typer.Option(help="random seed", callback=at_least(0, "random seed"))] = 0,
    beta: Annotated[float, typer.Option(help="OTOP-RV exponent beta (eq. 16), in (0, 1]",
                                        callback=bounded(0, 1, "OTOP-RV exponent, eq. 16", lo_open=True))] = 0.8,
    decay: Annotated[float | None, typer.Option(help="TOP/OP benchmark file: decay constant c in seconds "
                                                     "(top-dp; default its time budget)",
                                                     callback=positive("s"))] = None,
    model_variant: Annotated[str, typer.Option(help="MILP backends: as-written or strengthened")] = "as-written",
    export_model: Annotated[Path | None, typer.Option(help="write the MILP as .lp or .mps")] = None,
    output: Annotated[Path | None, typer.Option("--output", "-o",
                                                help="write the result JSON here ('-': standard output)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the result JSON on standard output "
                                                          "(the human summary goes to standard error)")] = False,
    plot: Annotated[Path | None, typer.Option(help="draw the plan on the road map into this PNG")] = None,
    verbose: Annotated[bool, typer.Option(help="stream the solver log")] = False,
) -> None:
    """Solve one flight of INSTANCE and print the plan (objective re-evaluated, plan verified)."""
    from taopdp.library import resolve
    from taopdp.output_paths import STDOUT, check_file, write_text
    from taopdp.solving import solve_instance

    if export_model is not None and export_model.suffix not in (".lp", ".mps"):
        raise CliError(f"--export-model: file must end in .lp or .mps, got {str(export_model)!r}")
    check_file(output, "--output", stdout=True)
    check_file(export_model, "--export-model")
    check_file(plot, "--plot")
    if plot is not None and plot.suffix.lower() != ".png":
        raise CliError(f"--plot: file must end in .png, got {str(plot)!r}")
    machine = as_json or str(output) == STDOUT
    show = Console(stderr=True, soft_wrap=True) if machine else console
    _note_ignored(show, backend, time_limit=time_limit, gap=gap, threads=threads, seed=seed,
                  model_variant=model_variant, verbose=verbose)
    with _solving(show, backend, verbose):
        result, verdict = solve_instance(resolve(instance), formulation=formulation, backend=backend,
                                         time_limit=time_limit, gap=gap, threads=threads, seed=seed,
                                         beta=beta, decay=decay, model_variant=model_variant,
                                         export_model=str(export_model) if export_model else None,
                                         verbose=verbose)
    _print_result(result, verdict, show)
    if plot is not None and result.plan is not None:
        from taopdp.analysis.plan_figure import plot_plan
        from taopdp.reading import read_instance

        show.print(f"plan drawn in {plot_plan(read_instance(resolve(instance), decay=decay), result, plot)}")
    if as_json and str(output) != STDOUT:
        write_text(STDOUT, result.to_json() + "\n")
    if output is not None:
        write_text(output, result.to_json() + "\n")
        if str(output) != STDOUT:
            show.print(f"result written to {output}")
    if result.plan is None:
        raise typer.Exit(EXIT_NO_PLAN)
    if not verdict.ok:
        raise typer.Exit(EXIT_VIOLATION)


def _solving(show: Console, backend: str, verbose: bool):
    """A spinner with the elapsed time while a solve runs (terminals only; none with --verbose,
    whose log is the progress)."""
    from contextlib import nullcontext

    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    if verbose or not show.is_terminal:
        return nullcontext()
    progress = Progress(SpinnerColumn(), TextColumn(f"solving with {backend} (Ctrl-C stops)"),
                        TimeElapsedColumn(), console=show, transient=True)
    progress.add_task("solve", total=None)
    return progress


def _note_ignored(show: Console, backend: str, **options) -> None:
    """Say which of the given options the backend does not act on (instead of ignoring them)."""
    from taopdp.backends import get_backend
    from taopdp.backends.base import ignored_options
    from taopdp.plan import SolveOptions

    try:
        ignored = ignored_options(get_backend(backend), SolveOptions(**options))
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if ignored:
        show.print(f"note: backend {backend!r} does not use {', '.join(ignored)}")


def _print_result(result, verdict, console: Console) -> None:
    table = Table(title=f"{result.instance}: {result.formulation} with {result.backend}")
    for col in ("UAV", "route", "length (m)", "flight time (s)", "profit"):
        table.add_column(col, overflow="fold")
    for r in result.routes:
        table.add_row(r.uav, " → ".join(map(str, r.vertices)), f"{r.length:,.0f}", f"{r.flight_time:,.1f}",
                      f"{r.profit:.4f}")
    console.print(table)

    def fmt(x: float | None) -> str:
        return "—" if x is None else f"{x:.6g}"

    gap = "—" if result.gap is None else f"{100 * result.gap:.3f} %"
    console.print(f"termination: {result.termination.value}   status: {result.status.value}   "
                  f"objective: {fmt(result.objective)}   bound: {fmt(result.bound)}   gap: {gap}   "
                  f"time: {result.wall_time:.3f} s   solver: {result.solver_name} {result.solver_version}")
    if result.message:
        console.print(result.message)
    if result.plan is not None:
        console.print("verifier: plan OK" if verdict.ok else
                      "verifier: [red]VIOLATIONS[/red]\n  " + "\n  ".join(verdict.violations))


@app.command()
def compare(
    instance: Annotated[Path, typer.Argument(help=INSTANCE_HELP)],
    formulations: Annotated[str, typer.Option(help="comma-separated formulation names (default: the natural "
                                                   "one of the file)")] = "",
    backends: Annotated[str, typer.Option(help="comma-separated backend names")] = "enum,cpsat,highs,greedy",
    time_limit: Annotated[float | None, typer.Option(help="seconds per solve", callback=positive("s"))] = None,
    threads: Annotated[int | None, typer.Option(help="solver threads", callback=at_least(1, "solver threads"))] = None,
    seed: Annotated[int, typer.Option(help="random seed", callback=at_least(0, "random seed"))] = 0,
    model_variant: Annotated[str, typer.Option(help="MILP backends: as-written or strengthened")] = "strengthened",
    beta: Annotated[float, typer.Option(help="OTOP-RV exponent beta (eq. 16), in (0, 1]",
                                        callback=bounded(0, 1, "OTOP-RV exponent, eq. 16", lo_open=True))] = 0.8,
    decay: Annotated[float | None, typer.Option(help="TOP/OP benchmark file: decay constant c, s",
                                                callback=positive("s"))] = None,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="also write the table: .csv or .json "
                                                                       "('-': JSON on standard output)")] = None,
) -> None:
    """Compare formulations × backends on INSTANCE: objective, bound, gap, time, status, verifier."""
    from rich.progress import Progress

    from taopdp.compare import COLUMNS, compare, to_csv, to_json
    from taopdp.library import resolve
    from taopdp.output_paths import STDOUT, check_file, write_text
    from taopdp.plan import SolveOptions
    from taopdp.reading import read_instance
    from taopdp.solving import _formulation, default_formulation

    check_file(output, "--output", stdout=True)
    if output is not None and str(output) != STDOUT and output.suffix not in (".csv", ".json"):
        raise CliError(f"--output: file must end in .csv or .json, got {str(output)!r}")
    path = resolve(instance)
    names = [f.strip() for f in formulations.split(",") if f.strip()] or [default_formulation(path)]
    forms = [_formulation(n, beta) for n in names]
    bnames = [b.strip() for b in backends.split(",") if b.strip()]
    if not bnames:
        raise CliError("--backends: give at least one backend name")
    from taopdp.backends import get_backend

    for b in bnames:
        get_backend(b)                           # unknown names fail now, in one line
    try:
        opts = SolveOptions(time_limit=time_limit, threads=threads, seed=seed, model_variant=model_variant)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    inst = read_instance(path, decay=decay)
    show = Console(stderr=True, soft_wrap=True) if str(output) == STDOUT else console
    with Progress(console=show, transient=True) as progress:
        task = progress.add_task("solving", total=len(forms) * len(bnames))
        rows = compare(inst, forms, bnames, opts,
                       on_row=lambda r: progress.update(task, advance=1, description=f"{r.formulation} × {r.backend}"))
    table = Table(*COLUMNS[:-1], title=f"{inst.name}: formulations × backends")

    def fmt(x):
        return "—" if x is None else (f"{x:.6g}" if isinstance(x, float) else str(x))

    for r in rows:
        table.add_row(r.formulation, r.backend, r.status, r.termination, fmt(r.objective), fmt(r.bound),
                      "—" if r.gap is None else f"{100 * r.gap:.3f} %", fmt(r.wall_time), r.verifier)
    show.print(table)
    for r in rows:
        if r.status == "unsupported":
            show.print(f"{r.formulation} × {r.backend}: {r.message}")
    if output is not None:
        text = to_csv(rows) if output.suffix == ".csv" else to_json(rows, inst, opts)
        write_text(output, text)
    if any(r.verifier not in ("ok", "—") for r in rows):
        raise typer.Exit(EXIT_VIOLATION)


@app.command()
def convert(
    source: Annotated[Path, typer.Argument(help="a Chao TOP / Tsiligirides OP benchmark file, or instance JSON")],
    output: Annotated[Path, typer.Option("--output", "-o", help="instance JSON to write ('-': standard output)")],
    decay: Annotated[float | None, typer.Option(help="decay constant c in seconds (default: the time budget)",
                                                callback=positive("s"))]
    = None,
) -> None:
    """Write a benchmark file as taopdp instance JSON (format detected from the content)."""
    from taopdp.instance import instance_to_dict
    from taopdp.output_paths import STDOUT, check_file, write_text
    from taopdp.reading import read_instance
    from taopdp.strict_json import dumps

    check_file(output, "--output", stdout=True)
    inst = read_instance(source, decay=decay)
    write_text(output, dumps(instance_to_dict(inst), indent=1) + "\n")
    if str(output) != STDOUT:
        console.print(f"{output}: {inst.name}, {len(inst.network.nodes)} nodes, {inst.network.n_edges} edges, "
                      f"{len(inst.uavs)} UAV(s), c = {inst.decay:g} s")


@app.command()
def verify(
    instance: Annotated[Path, typer.Argument(help=INSTANCE_HELP)],
    result: Annotated[Path, typer.Argument(help="result JSON written by `taopdp solve --output`")],
    formulation: Annotated[str | None, typer.Option(help="override the result's formulation")] = None,
    beta: Annotated[float, typer.Option(help="OTOP-RV exponent beta",
                                        callback=bounded(0, 1, "OTOP-RV exponent, eq. 16", lo_open=True))] = 0.8,
) -> None:
    """Check a plan independently of any backend; exit 1 and list every violation if infeasible."""
    from taopdp.library import resolve
    from taopdp.solving import verify_result_file

    verdict, name = verify_result_file(resolve(instance), result, formulation=formulation, beta=beta)
    for note in verdict.notes:
        console.print(f"note: {note}")
    if verdict.ok:
        console.print(f"OK: plan is feasible for {name}; objective {verdict.objective:.6f}")
        return
    console.print(f"{len(verdict.violations)} violation(s) for {name}:")
    for v in verdict.violations:
        console.print(f"  - {v}")
    raise typer.Exit(1)


@app.command("import-tntp")
def import_tntp(
    folder: Annotated[Path, typer.Argument(help="TNTP network folder (*_net.tntp + node coordinates)")],
    output: Annotated[Path, typer.Option("--output", "-o", help="instance JSON to write ('-': standard output)")],
    uavs: Annotated[str, typer.Option(help="'auto' or START:END pairs, e.g. '4:22,22:4'")] = "auto",
    n_uavs: Annotated[int, typer.Option(help="number of UAVs when --uavs auto", callback=at_least(1, "UAVs"))] = 2,
    reach: Annotated[float, typer.Option(help="--uavs auto: start and end at most this fraction of the range "
                                               "speed × budget apart",
        callback=bounded(0, 1, "fraction of speed × budget", lo_open=True))] = 0.75,
    speed: Annotated[float, typer.Option(help="UAV speed, m/s", callback=positive("m/s"))] = 1000.0 / 60.0,
    budget: Annotated[float, typer.Option(help="flight budget T, s", callback=positive("s"))] = 1800.0,
    decay: Annotated[float, typer.Option(help="decay constant c, s", callback=positive("s"))] = 900.0,
    weight: Annotated[float, typer.Option(help="weight of every edge",
                                          callback=at_least(0, "weight of an edge"))] = 1.0,
    crs: Annotated[str | None, typer.Option(help="override: lonlat or xy")] = None,
    coord_unit: Annotated[str | None, typer.Option(help="override: unit of xy coordinates (m, km, ft, mi)")] = None,
    lengths: Annotated[str, typer.Option(help="coords (distance of end nodes) or tntp (length column)")] = "coords",
    length_unit: Annotated[str | None, typer.Option(help="override: unit of the length column")] = None,
    name: Annotated[str | None, typer.Option(help="instance name")] = None,
    gv_lines: Annotated[int, typer.Option("--gv-lines", help="GV loop lines of four far-apart stops, two UAVs "
                                                              "each, for `taopdp run` (0: none, the UAVs of "
                                                              "--uavs)", callback=at_least(0, "GV lines"))] = 0,
    gv_seed: Annotated[int, typer.Option("--gv-seed", help="seed of the GV lines' stops",
                                         callback=at_least(0, "seed"))] = 0,
) -> None:
    """Build an instance from any TNTP network (units of the known networks are applied)."""
    from taopdp.errors import InstanceError
    from taopdp.importers import instance_from_tntp_dir
    from taopdp.importers.gv_lines import with_gv_lines
    from taopdp.instance import instance_to_dict
    from taopdp.output_paths import STDOUT, check_file, write_text
    from taopdp.strict_json import dumps

    check_file(output, "--output", stdout=True)
    overrides = {k: v for k, v in (("crs", crs), ("coord_unit", coord_unit), ("length_unit", length_unit))
                 if v is not None}
    if gv_lines and (uavs.strip().lower() != "auto" or n_uavs != 2):
        raise InstanceError("", "--gv-lines", "places two UAVs on each line itself: drop --uavs / --n-uavs")
    notes: list[str] = []
    # a city of 10,000+ vertices takes 10-30 s (units check, choice of the UAV stops): a spinner
    with Console(stderr=True).status(f"importing {folder} (network, units, UAV stops)"):
        inst = instance_from_tntp_dir(folder, uavs=uavs, n_uavs=1 if gv_lines else n_uavs, reach=reach,
                                      speed=speed, budget=budget, decay=decay, weight=weight, lengths=lengths,
                                      name=name, notes=notes, **overrides)
        if gv_lines:
            inst = with_gv_lines(inst, gv_lines, gv_seed, name=name,
                                 source=f"taopdp import-tntp --gv-lines {gv_lines} --gv-seed {gv_seed}")
    for note in notes:
        Console(stderr=True, soft_wrap=True).print(f"note: {note}", markup=False, highlight=False)
    write_text(output, dumps(instance_to_dict(inst), indent=1) + "\n")
    lens = [e.length for e in inst.network.edges]
    show = Console(stderr=True, soft_wrap=True) if str(output) == STDOUT else console
    show.print(f"{output}: {len(inst.network.nodes)} nodes, {inst.network.n_edges} edges "
                  f"({min(lens):,.1f}–{max(lens):,.1f} m), UAVs "
                  + ", ".join(f"{u.id} {u.start}→{u.end}" for u in inst.uavs)
                  + ("; GV lines " + ", ".join("→".join(map(str, g.cycle)) for g in inst.gv_schedules[::2])
                     if gv_lines else ""))


@app.command()
def instances() -> None:
    """List the shipped instances; solve, verify and compare take their names in place of a file."""
    from taopdp.library import entries

    table = Table("name", "nodes", "edges", "UAVs", "description")
    for e in entries():
        table.add_row(e.name, str(e.nodes), str(e.edges), str(e.uavs), e.description)
    console.print(table)


@app.command()
def schema() -> None:
    """Print the JSON Schema of the instance format."""
    from importlib.resources import files

    sys.stdout.write(files("taopdp").joinpath("schemas/instance-v1.schema.json").read_text())


@app.command()
def formulations() -> None:
    """List the formulations: what each declares (objective terms, sharing rule) and its parameters."""
    from taopdp.formulations import FORMULATIONS, parameters

    table = Table("name", "model", "objective terms", "sharing", "parameters")
    for name, cls in FORMULATIONS.items():
        decl = cls().declare()
        table.add_row(name, cls.summary, " + ".join(t.describe() for t in decl.objective),
                      decl.sharing.describe(), ", ".join(parameters(name)) or "—")
    console.print(table)


@app.command()
def backends() -> None:
    """List the backends, the formulations each supports and whether it is available here."""
    from taopdp.backends import BACKENDS, get_backend

    table = Table("name", "exact", "formulations", "available", "version", "about")
    for name in BACKENDS:
        try:
            b = get_backend(name)
        except ImportError as exc:
            table.add_row(name, "?", "?", f"no ({exc})", "", "")
            continue
        ok = b.available()
        table.add_row(name, "yes" if b.exact else "no", ", ".join(sorted(b.formulations)),
                      "yes" if ok else "no", b.version() if ok else "", b.summary)
    console.print(table)
    console.print("pyomo:NAME runs the reference MILP with any Pyomo MIP solver installed (e.g. pyomo:cbc).")


def _register_subcommands() -> None:
    """Commands that live with their subsystem (simulation, monitoring, experiments)."""
    import importlib

    for module, how in (("taopdp.simulation.cli", "simulate"), ("taopdp.monitoring.cli", "register"),
                        ("taopdp.experiments.cli", "register"), ("taopdp.analysis.cli", "register")):
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name == module:
                continue
            raise
        if how == "simulate":
            app.add_typer(mod.app, name="simulate", help="SUMO ground truth: build the network, run, record.")
        else:
            mod.register(app)


#: Set by :func:`taopdp.entry.main` (the console script and ``python -m taopdp``): this process is
#: the ``taopdp`` program, not a test or notebook calling :func:`main`, whose SIGINT handling and
#: exit handlers must stay untouched.
AS_PROGRAM = False


def _is_program() -> bool:
    """Whether this process is the ``taopdp`` program (see :data:`AS_PROGRAM`)."""
    return AS_PROGRAM


def _decided() -> bool:
    """The exit code is chosen: ignore SIGINT from now on (in the program); True in the program."""
    import signal

    program = _is_program()
    if program:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return program


def _interrupted() -> None:
    """One line ``interrupted``, exit 130."""
    program = _decided()
    Console(stderr=True).print("interrupted", markup=False)
    if program:
        # CPython marks a KeyboardInterrupt raised inside eval() of a string (Typer evaluates the
        # commands' annotations so) as unhandled and then kills itself by SIGINT at exit whatever
        # the exit code: run the exit handlers and end here with 130.
        import atexit
        import os

        atexit._run_exitfuncs()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(EXIT_INTERRUPTED)
    sys.exit(EXIT_INTERRUPTED)


def _caused_by_interrupt(exc: BaseException) -> bool:
    """Whether a :class:`KeyboardInterrupt` is in the cause/context chain of ``exc``."""
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False


try:
    _register_subcommands()
except KeyboardInterrupt:  # Ctrl-C while the subcommands import (pandas, ...): as in main()
    _interrupted()


def _one_line_usage_errors() -> None:
    """Show Click's own usage errors (unknown option, ``--threads x``, missing argument) as one line
    ``error: ...`` with exit 2, like every other bad input, instead of a multi-line panel."""
    from typer import rich_utils

    def one_line(self: _click.ClickException) -> None:
        ctx = getattr(self, "ctx", None)  # a UsageError's context (None on other ClickExceptions)
        where = f" (see `{ctx.command_path} --help`)" if ctx is not None else ""
        Console(stderr=True).print(f"error: {self.format_message()}{where}", markup=False, highlight=False,
                                   soft_wrap=True)

    rich_utils.rich_format_error = one_line


def main() -> None:
    """Console entry point: exit codes :data:`EXIT_OK` … :data:`EXIT_INTERRUPTED` (see the app's help).

    A :class:`TaopdpError` is one line ``error: ...`` with exit 2 (or its ``exit_code``: 1 for a
    failed flight of ``run``, :class:`~taopdp.monitoring.errors.FlightError`). Ctrl-C (:class:`KeyboardInterrupt`,
    which Typer turns into a silent exit 130) is one line ``interrupted`` with exit 130. Once the exit
    code is decided a late Ctrl-C (while the interpreter shuts down) is ignored: it would end the
    process by SIGINT, with a traceback, instead of the code already chosen.
    """
    try:
        _one_line_usage_errors()
        app()
    except TaopdpError as exc:
        _decided()
        Console(stderr=True).print(f"error: {exc}", markup=False, highlight=False, soft_wrap=True)
        # bad input unless the error says otherwise (a failed flight of `run`: EXIT_VIOLATION)
        sys.exit(getattr(exc, "exit_code", EXIT_BAD_INPUT))
    except KeyboardInterrupt:
        _interrupted()
    except SystemExit as exc:
        if exc.code == EXIT_INTERRUPTED and _caused_by_interrupt(exc):
            _interrupted()
        _decided()
        raise


if __name__ == "__main__":
    main()
