"""Append-only checkpoints in JSON Lines: a header with the run's fingerprint, one line per record.

Used by the multi-flight driver (one record per flight), the experiment cache (one result row per
finished run) and the SUMO recording run (one record per simulated segment). The file is

.. code-block:: text

    {"format": "taopdp-run-checkpoint", "version": 2, "key": {...fingerprint...}}
    {...record 0...}
    {...record 1...}

Each record is appended as one line and flushed and fsynced before :meth:`Checkpoint.append`
returns, so writing costs one line per record, not a rewrite of the whole file. A crash in the
middle of a write leaves at most one torn last line (no newline, or not valid JSON): replay drops
it and truncates the file to the last complete record, so later appends continue cleanly. Any
other damage (a bad header, a bad line before the last) is a :class:`CheckpointError`.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from typing import Any

from taopdp.errors import TaopdpError

log = logging.getLogger("taopdp")

#: Layout version of the header line (1 was the earlier rewrite-per-flight JSON document).
VERSION = 2


class CheckpointError(TaopdpError):
    """A checkpoint file belongs to a different run or cannot be read."""


def _canonical(obj: Any) -> Any:
    """``obj`` as it reads back from JSON (tuples become lists, keys strings)."""
    return json.loads(json.dumps(obj))


class Checkpoint:
    """An append-only JSON Lines file of records that belong to one fingerprint.

    Parameters
    ----------
    path
        The file (created with its parent directory on the first :meth:`append`).
    format
        Name written to the header (``taopdp-run-checkpoint`` ...); a file with another name is
        refused.
    key
        The fingerprint (JSON-serialisable): everything the records depend on. A file whose header
        holds another key is refused, naming the top-level entries that differ.
    remedy
        What the user should do about a refused file (ends the error message).
    """

    def __init__(
        self,
        path: str | Path,
        format: str,
        key: dict[str, Any],
        *,
        remedy: str = "delete it or pass --fresh",
    ) -> None:
        self.path = Path(path)
        self.format = format
        self.key = _canonical(key)
        self.remedy = remedy
        self._checked = False  # the file on disk is known to hold our header (or not to exist)

    def header(self) -> dict[str, Any]:
        """The first line of the file."""
        return {"format": self.format, "version": VERSION, "key": self.key}

    def replay(self) -> list[dict[str, Any]]:
        """The records in the file, in order (``[]`` when it does not exist).

        A torn last line is dropped (and cut off the file). Raises :class:`CheckpointError` when
        the file is unreadable, not this format, or belongs to a different fingerprint.
        """
        try:
            data = self.path.read_bytes()
        except FileNotFoundError:
            self._checked = True
            return []
        except OSError as exc:
            raise CheckpointError(f"{self.path}: cannot read checkpoint ({exc}); delete it to start afresh") from None
        lines = data.split(b"\n")
        # Every complete line ends with "\n": the piece after the last one is torn (or empty).
        complete, tail = lines[:-1], lines[-1]
        parsed = []
        for n, raw in enumerate(complete):
            try:
                parsed.append(json.loads(raw))
            except (UnicodeDecodeError, json.JSONDecodeError) as exc:
                if n < len(complete) - 1:
                    raise CheckpointError(
                        f"{self.path}: line {n + 1} is not valid JSON ({exc}); delete it to start afresh"
                    ) from None
                tail = raw  # a torn line that happens to end in a newline byte
                complete = complete[:-1]
        if not complete:  # nothing but (part of) a header: start the file afresh
            self._truncate(0, bool(data))
            return []
        self._check_header(parsed[0])
        good = sum(len(raw) + 1 for raw in complete)
        if tail or good < len(data):
            self._truncate(good, True)
        self._checked = True
        records = parsed[1:]
        if not all(isinstance(r, dict) for r in records):
            raise CheckpointError(f"{self.path}: malformed record (expected JSON objects)")
        return records

    def append(self, record: dict[str, Any]) -> None:
        """Append one record (the header first if the file is new); flushed and fsynced."""
        if not self._checked:
            self.replay()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "ab") as fh:
            if fh.tell() == 0:
                fh.write(self._line(self.header()))
            fh.write(self._line(record))
            fh.flush()
            os.fsync(fh.fileno())

    def discard(self) -> None:
        """Delete the file (a fresh run)."""
        self.path.unlink(missing_ok=True)
        self._checked = True

    @staticmethod
    def _line(obj: dict[str, Any]) -> bytes:
        return json.dumps(obj, separators=(",", ":")).encode() + b"\n"

    def _check_header(self, head: Any) -> None:
        if not isinstance(head, dict) or head.get("format") != self.format:
            raise CheckpointError(f"{self.path}: not a {self.format} file")
        if head.get("version") != VERSION:
            raise CheckpointError(
                f"{self.path}: checkpoint layout version {head.get('version')!r} is not {VERSION}; "
                f"{self.remedy}"
            )
        saved = head.get("key")
        if saved != self.key:
            theirs = saved if isinstance(saved, dict) else {}
            diff = sorted(k for k in set(theirs) | set(self.key) if theirs.get(k) != self.key.get(k))
            raise CheckpointError(
                f"{self.path}: checkpoint belongs to a different run (differs in: {', '.join(diff)}); "
                f"{self.remedy}"
            )

    def _truncate(self, size: int, changed: bool) -> None:
        if changed:
            log.warning("%s: dropping a torn last line (interrupted write)", self.path)
            with open(self.path, "r+b") as fh:
                fh.truncate(size)
                fh.flush()
                os.fsync(fh.fileno())
        self._checked = True
