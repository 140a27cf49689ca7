"""Range checks of numeric command-line options (issue 9: every numeric option is range checked
with its unit in the message).

Use as a typer callback::

    flights: Annotated[int, typer.Option(callback=at_least(1, "GV legs"))] = 20

A value out of range raises :class:`OptionError` (a :class:`~taopdp.errors.TaopdpError`), which
``taopdp`` prints as one line ``error: --flights must be >= 1 (GV legs), got 0`` with exit code 2
before the command does any work. ``None`` (option not given) passes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from taopdp.errors import TaopdpError


class OptionError(TaopdpError):
    """A numeric option outside its allowed range."""


def _name(param: Any) -> str:
    opts = [o for o in getattr(param, "opts", []) if o.startswith("--")]
    return opts[0] if opts else f"--{getattr(param, 'name', 'value').replace('_', '-')}"


def bounded(lo: float | None = None, hi: float | None = None, unit: str = "", *, lo_open: bool = False,
            hi_open: bool = False) -> Callable[..., Any]:
    """Callback accepting finite values in the range ``lo .. hi`` (ends excluded when ``*_open``).

    ``unit`` goes into the message (``"s"``, ``"m/s"``, ``"%"``, ``"GV legs"``...).
    """
    if lo is not None and hi is not None:
        rng = f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    elif lo is not None:
        rng = f"{'>' if lo_open else '>='} {lo:g}"
    elif hi is not None:
        rng = f"{'<' if hi_open else '<='} {hi:g}"
    else:
        rng = "a finite number"
    # a unit symbol follows the number ("> 0 s"); a description goes in parentheses ("(GV legs)")
    suffix = "" if not unit else f" {unit}" if " " not in unit and len(unit) <= 8 else f" ({unit})"

    def check(ctx: Any, param: Any, value: Any) -> Any:
        if value is None or getattr(ctx, "resilient_parsing", False):
            return value
        v = float(value)
        ok = math.isfinite(v)
        if ok and lo is not None:
            ok = v > lo if lo_open else v >= lo
        if ok and hi is not None:
            ok = v < hi if hi_open else v <= hi
        if not ok:
            finite = "" if math.isfinite(v) else "finite and "
            raise OptionError(f"{_name(param)} must be {finite}{rng}{suffix}, got {value!r}")
        return value

    return check


def positive(unit: str = "") -> Callable[..., Any]:
    """Callback: finite and > 0."""
    return bounded(0, None, unit, lo_open=True)


def at_least(lo: float, unit: str = "") -> Callable[..., Any]:
    """Callback: finite and >= ``lo``."""
    return bounded(lo, None, unit)


def percentages(*, many: bool = False) -> Callable[..., Any]:
    """Callback for a percentage option given as text (``"50"``, ``"50%"``; with ``many`` a comma
    list such as ``"0,25,50"``): each value must be a number in [0, 100] %. The text is returned
    unchanged (the command parses it)."""

    def check(ctx: Any, param: Any, value: Any) -> Any:
        if value is None or getattr(ctx, "resilient_parsing", False):
            return value
        items = [x.strip() for x in str(value).split(",")] if many else [str(value).strip()]
        for item in items:
            if many and not item:
                continue
            try:
                v = float(item.rstrip("%"))
            except ValueError:
                raise OptionError(f"{_name(param)} must be {'percentages' if many else 'a percentage'} in "
                                  f"[0, 100] %, got {value!r}") from None
            if not (math.isfinite(v) and 0 <= v <= 100):
                raise OptionError(f"{_name(param)} must be in [0, 100] %, got {item!r}")
        return value

    return check
