"""User errors of the monitoring layer (the CLI turns them into one-line messages, exit code 2)."""

from __future__ import annotations

from taopdp.checkpoint import CheckpointError  # re-exported: defined beside the checkpoint file type
from taopdp.errors import TaopdpError

# One class for every dataset problem: the simulation layer's (a TaopdpError), re-exported here.
from taopdp.simulation.dataset import DatasetError


class CurveError(TaopdpError):
    """An information-loss curve file or specification is malformed."""


class PolicyError(TaopdpError):
    """Unknown policy name or bad policy parameters."""


class ScenarioError(TaopdpError):
    """A scenario file (rerouting events, fixed sensors, external observations) is malformed."""


class RunError(TaopdpError):
    """A flight could not be planned (e.g. a new rendezvous is out of reach of the remaining budget)."""


class FlightError(RunError):
    """A flight failed: its backend raised, returned no plan, or stopped with an error.

    ``taopdp run`` exits with ``EXIT_VIOLATION`` (1) on it, ``taopdp experiment`` counts the run as
    failed (docs/multi-flight.md, docs/experiments.md). The failed flight is not recorded: the
    checkpoint holds the flights before it.
    """

    #: ``taopdp.cli.EXIT_VIOLATION``: a run failed, the input was fine.
    exit_code = 1


__all__ = ["CheckpointError", "CurveError", "DatasetError", "FlightError", "PolicyError", "RunError", "ScenarioError"]
