"""Experiment grids (scenarios × policies × coverages × seeds × backends), local or on Dask.

See ``docs/experiments.md``. Library first: :func:`load_spec` → :func:`run_experiment` (or
:func:`run_grid` on a list of :class:`RunSpec`); ``taopdp experiment`` is a thin wrapper.
"""

from taopdp.experiments.grid import GridError, GridResult, ResultCache, execute_run, run_grid
from taopdp.experiments.spec import GridSpec, RunSpec, Scenario, SpecError, load_spec, scenario_starts


def __getattr__(name: str):
    """:func:`run_experiment` on first use: it writes tables with pandas, which every other
    command (``taopdp solve`` ...) should not pay for at start-up."""
    if name == "run_experiment":
        from taopdp.experiments.runner import run_experiment

        return run_experiment
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["GridError", "GridResult", "GridSpec", "ResultCache", "RunSpec", "Scenario", "SpecError",
           "execute_run", "load_spec", "run_experiment", "run_grid", "scenario_starts"]
