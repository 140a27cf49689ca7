"""Files shipped inside the package (``taopdp/data``), found through :mod:`importlib.resources`.

The same lookup works in a checkout, an editable install and a wheel install; nothing here
depends on where the git repository is.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from taopdp.errors import TaopdpError


def data_path(*parts: str) -> Path:
    """Path of ``taopdp/data/<parts>``, e.g. ``data_path("tntp", "SiouxFalls")``.

    Raises
    ------
    TaopdpError
        When the package is imported from a zip archive, where its data files have no path
        (pip installs wheels unpacked, so this only happens with hand-made zip imports).
    """
    res = files("taopdp").joinpath("data", *parts)
    if not isinstance(res, Path):
        raise TaopdpError(f"taopdp/data/{'/'.join(parts)}: package data is not on the file system "
                          f"(taopdp imported from {res!s}); install taopdp unpacked, e.g. with pip")
    return res
