"""TNTP road networks -> single-flight :class:`~taopdp.instance.Instance` (``taopdp import-tntp``)."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from taopdp.errors import InstanceError
from taopdp.importers.endpoints import far_apart_pair, parse_uavs
from taopdp.importers.tntp_folder import check_units, find_tntp_files
from taopdp.importers.tntp_network import drop_zone_connectors, network_from_tntp
from taopdp.instance import UAV, Instance
from taopdp.paper import PAPER_BUDGET, PAPER_DECAY, PAPER_SPEED
from taopdp.readers.tntp import read_metadata


def instance_from_tntp(net_file: str | os.PathLike[str], node_file: str | os.PathLike[str], *, crs: str = "lonlat",
                       coord_unit: str = "m", lengths: str = "coords", length_unit: str = "mi",
                       drop_zero_length: bool = True, drop_connectors: bool = False,
                       uavs: str | Sequence[tuple[int, int]] = "auto", n_uavs: int = 2,
                       reach: float = 0.75, speed: float = PAPER_SPEED, budget: float = PAPER_BUDGET,
                       decay: float = PAPER_DECAY, weight: float = 1.0, name: str | None = None,
                       description: str | None = None) -> Instance:
    """Single-flight instance on a TNTP road network (what ``taopdp import-tntp`` calls).

    Parameters
    ----------
    net_file, node_file
        ``*_net.tntp`` and the node coordinates (``*_node.tntp`` or GeoJSON); see
        :func:`~taopdp.importers.find_tntp_files` for finding them and their units.
    crs, coord_unit, lengths, length_unit, drop_zero_length
        Passed to :func:`~taopdp.importers.network_from_tntp`: ``crs`` ``"lonlat"`` or ``"xy"``
        (planar, in ``coord_unit``: m, km, ft, mi); ``lengths`` ``"coords"`` (great-circle /
        Euclidean distance of the end nodes) or ``"tntp"`` (the length column, in
        ``length_unit``).
    drop_connectors
        Remove every link touching a zone node ``1..<NUMBER OF ZONES>`` (from the net file
        header), then nodes left without links. Right for networks whose zones are pure centroids
        (Berlin, Anaheim, Chicago-Sketch); wrong for Sioux Falls, where every node is a zone.
    uavs
        ``"auto"``: ``n_uavs`` UAVs between two vertices ``s``, ``e`` picked by
        :func:`~taopdp.importers.far_apart_pair` within ``reach · speed · budget`` metres — odd
        UAVs fly ``s -> e``, even ones ``e -> s`` (the paper's Sioux Falls pattern); the pair must
        admit ``n_uavs`` routes that share no road (eq. 5) and fit the budget (eq. 8), else the
        next pair in that order is taken, else :class:`InstanceError`; or
        ``"4:22,22:4"``; or a sequence of ``(start, end)`` pairs. UAVs are named ``uav1``,
        ``uav2``, ...
    reach
        Fraction of the flight range ``speed · budget`` that the auto-picked pair may be apart.
    speed, budget, decay, weight
        UAV speed (m/s), flight budget T (s), decay constant c (s), weight of every edge.
    name, description
        Instance name (default: the net file name without ``_net.tntp``) and free text.

    Raises
    ------
    InstanceError
        Bad files, units or parameters, a UAV vertex that is not in the network.
    """
    for what, v in (("speed", speed), ("budget", budget), ("decay", decay)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InstanceError("", what, f"must be a finite number > 0, got {v!r}")
    if not (isinstance(weight, (int, float)) and math.isfinite(weight) and weight >= 0):
        raise InstanceError("", "weight", f"must be a finite number >= 0, got {weight!r}")
    if not 0 < reach <= 1:
        raise InstanceError("", "reach", f"must be in (0, 1], got {reach!r}")
    net = network_from_tntp(net_file, node_file, crs=crs, coord_unit=coord_unit, lengths=lengths,
                            length_unit=length_unit, drop_zero_length=drop_zero_length)
    if drop_connectors:
        meta = read_metadata(net_file)
        try:
            zones = int(meta.get("NUMBER OF ZONES", "0"))
        except ValueError:
            raise InstanceError(str(net_file), "<NUMBER OF ZONES>",
                                f"not an integer: {meta['NUMBER OF ZONES']!r}") from None
        net = drop_zone_connectors(net, zones)
        if not net.edges:
            raise InstanceError(str(net_file), "drop_connectors",
                                f"every link touches a zone node 1..{zones}")
    if isinstance(uavs, str) and uavs.strip().lower() == "auto":
        if n_uavs < 1:
            raise InstanceError("", "n_uavs", f"must be >= 1, got {n_uavs!r}")
        s, e = far_apart_pair(net, reach * speed * budget, n_uavs=n_uavs, flight_range=speed * budget)
        pairs = [(s, e) if k % 2 == 0 else (e, s) for k in range(n_uavs)]
    else:
        pairs = parse_uavs(uavs) if isinstance(uavs, str) else [(int(a), int(b)) for a, b in uavs]
    for k, (a, b) in enumerate(pairs, 1):
        for key, v in (("start", a), ("end", b)):
            if v not in net.node_by_id:
                raise InstanceError("", f"uav{k}.{key}", f"vertex {v} is not in the network")
    fleet = tuple(UAV(f"uav{k}", a, b, float(speed), float(budget)) for k, (a, b) in enumerate(pairs, 1))
    stem = Path(net_file).name
    stem = stem[: -len("_net.tntp")] if stem.lower().endswith("_net.tntp") else Path(net_file).stem
    if description is None:
        lens = [e.length for e in net.edges]
        coords = "lon/lat" if crs == "lonlat" else f"planar {coord_unit}"
        source = f"{coords} coordinates" if lengths == "coords" else f"the length column in {length_unit}"
        description = (f"TNTP {Path(net_file).name}: {len(net.nodes)} nodes, {net.n_edges} directed edges "
                       f"({min(lens):.0f}-{max(lens):.0f} m, lengths from {source}"
                       f"{', zone connectors dropped' if drop_connectors else ''}); {len(fleet)} UAVs "
                       + ", ".join(f"{u.start}->{u.end}" for u in fleet)
                       + f" at {speed * 60:g} m/min, budget {budget:g} s, c = {decay:g} s")
    return Instance(name or stem, net, fleet, (float(weight),) * net.n_edges, float(decay),
                    description=description)


def instance_from_tntp_dir(folder: str | os.PathLike[str], **options: Any) -> Instance:
    """:func:`instance_from_tntp` on the files :func:`~taopdp.importers.find_tntp_files` finds in
    ``folder``.

    ``options`` override the per-network defaults (``crs``, ``coord_unit``, ``length_unit``,
    ``drop_connectors``) and pass the rest through (``uavs``, ``n_uavs``, ``speed``, ``budget``,
    ``decay``, ``weight``, ``name``, ...). Units of a folder that :data:`KNOWN_TNTP` does not
    list are cross-checked by :func:`~taopdp.importers.tntp_folder.check_units` (coordinate
    distances against the length column); pass ``notes=[]`` to receive what was inferred.
    Example, as used for ``instances/anaheim.json``::

        save_instance(instance_from_tntp_dir("data/tntp/Anaheim", name="anaheim"), "instances/anaheim.json")
    """
    notes = options.pop("notes", None)
    found = find_tntp_files(folder)
    found, note = check_units(found, crs=options.get("crs"), coord_unit=options.get("coord_unit"),
                              length_unit=options.get("length_unit"), lengths=options.get("lengths", "coords"))
    if note and notes is not None:
        notes.append(note)
    kw: dict[str, Any] = {"crs": found.crs, "coord_unit": found.coord_unit, "length_unit": found.length_unit,
                          "drop_connectors": found.drop_connectors}
    kw.update(options)
    return instance_from_tntp(found.net_file, found.node_file, **kw)
