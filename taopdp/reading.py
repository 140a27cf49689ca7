"""Any instance file a user has: taopdp instance JSON, or an orienteering benchmark file.

The format is detected from the content, not from the file name: a file whose first non-blank
character is ``{`` is instance JSON (:func:`taopdp.instance.load_instance`); anything else is read
as a Chao et al. (1996) TOP or Tsiligirides (1984) OP benchmark file
(:func:`taopdp.importers.chao.instance_from_chao`). Errors name the file (and line) either way.
"""

from __future__ import annotations

import os
from pathlib import Path

from taopdp.errors import InstanceError
from taopdp.instance import Instance, load_instance


def instance_kind(path: str | os.PathLike[str]) -> str:
    """``"json"`` or ``"orienteering"``, from the file's first non-blank character."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            head = fh.read(4096).lstrip()
    except FileNotFoundError:
        raise InstanceError(str(p), "", "file not found") from None
    except IsADirectoryError:
        raise InstanceError(str(p), "", "is a folder, not an instance file") from None
    except OSError as exc:
        raise InstanceError(str(p), "", f"cannot read ({exc.strerror})") from None
    return "json" if head[:1] == b"{" or not head else "orienteering"


def read_instance(path: str | os.PathLike[str], *, decay: float | None = None) -> Instance:
    """The instance in ``path``: instance JSON, or a TOP / OP benchmark file (format detected).

    ``decay`` sets c of a benchmark file (default there: its time budget, see
    :func:`~taopdp.importers.chao.instance_from_chao`); instance JSON carries its own c, so
    ``decay`` must then be ``None``.
    """
    if instance_kind(path) == "json":
        if decay is not None:
            raise InstanceError(str(path), "decay", "is part of the instance JSON; edit the file instead")
        return load_instance(path)
    from taopdp.importers.chao import instance_from_chao

    return instance_from_chao(path, decay=decay)


def is_benchmark(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` holds an orienteering benchmark (its natural formulation is ``top``)."""
    return instance_kind(path) == "orienteering"
