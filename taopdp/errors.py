"""Errors that the CLI turns into one-line messages with exit code 2."""

from __future__ import annotations


class TaopdpError(Exception):
    """Base class of all errors a user can cause and fix."""


class InstanceError(TaopdpError):
    """An instance file is malformed. The message names the file, the field and the value."""

    def __init__(self, source: str, field: str, problem: str) -> None:
        self.source, self.field, self.problem = source, field, problem
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{field}: {problem}" if field else f"{where}{problem}")


class UnsupportedError(TaopdpError):
    """A backend was asked for a formulation it does not support, or is not installed."""
