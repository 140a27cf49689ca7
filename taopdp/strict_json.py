"""Strict JSON: every file taopdp writes parses with any JSON reader (no ``NaN``/``Infinity``).

A value that is not a finite number is written as ``null``; where the reason matters, the writer
records it beside the value (e.g. ``"mae_reason"``).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any


def finite_or_none(x: float | None) -> float | None:
    """``x`` if it is a finite number, else ``None``."""
    return x if x is not None and math.isfinite(x) else None


def strict(obj: Any) -> Any:
    """``obj`` with every non-finite float (nested in dicts, lists, tuples) replaced by ``None``."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: strict(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [strict(v) for v in obj]
    return obj


def dumps(obj: Any, **kwargs: Any) -> str:
    """:func:`json.dumps` of :func:`strict` ``(obj)``; refuses anything still not strict JSON."""
    return json.dumps(strict(obj), allow_nan=False, **kwargs)


def read_json(path: str | os.PathLike[str], what: str, error: type[Exception]) -> Any:
    """The JSON document in ``path``; a missing or unreadable file raises ``error`` with one line
    naming the file and ``what`` it should have been (e.g. ``"curve file"``)."""
    src = str(path)
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise error(f"{src}: file not found") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise error(f"{src}: cannot read {what} ({exc})") from None
