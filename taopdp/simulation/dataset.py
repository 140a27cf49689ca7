"""Ground-truth traffic dataset: per directed edge and 10-minute interval, flow, density, speed.

Stored as one ``.npz`` file (NumPy zip, no pickles): ``edge_ids`` (strings), ``flow``, ``density``,
``speed`` (float64, shape ``(E, T)``), optional extra count arrays (``entered``, ``departed``,
``arrived``, ``sampled_seconds``), the scalars ``interval`` and ``start``, and ``metadata`` — a JSON
string with ``format``/``version``, network hash, demand, scale, seed, SUMO version, command line,
wall time and run statistics. See ``docs/simulation.md``.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from taopdp.errors import TaopdpError

FORMAT = "taopdp-groundtruth"
VERSION = 1
EXTRA_KEYS = ("entered", "departed", "arrived", "sampled_seconds")


class DatasetError(TaopdpError):
    """A ground-truth file is missing, corrupt, or does not match the instance."""


def network_hash(network) -> str:
    """SHA-256 of the network's canonical JSON (crs, nodes, edges with lengths/lanes/capacity)."""
    payload = {
        "crs": network.crs,
        "nodes": [[n.id, round(n.x, 9), round(n.y, 9)] for n in network.nodes],
        "edges": [[e.id, e.tail, e.head, round(e.length, 6), e.lanes,
                   None if e.capacity is None else round(e.capacity, 6)] for e in network.edges],
    }
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class GroundTruth:
    """Per-edge, per-interval traffic states of one simulation run.

    Attributes
    ----------
    edge_ids
        Instance edge ids, the row order of the arrays.
    interval
        Seconds per interval (600).
    start
        Simulation time (s) at which the first recorded interval begins (end of the warm-up).
    flow
        ``(E, T)`` vehicles traversing the edge in the interval: ``entered + departed`` (vehicles that
        entered it from another edge plus those inserted on it).
    density
        ``(E, T)`` mean density, vehicles per km (all lanes of the edge together).
    speed
        ``(E, T)`` mean speed, m/s (NaN where no vehicle was on the edge).
    metadata
        Provenance: network hash, demand, scale, seed, SUMO version, command, wall time, statistics.
    extra
        Optional further ``(E, T)`` arrays (``entered``, ``departed``, ``arrived``, ``sampled_seconds``).
    """

    edge_ids: tuple[str, ...]
    interval: float
    start: float
    flow: np.ndarray
    density: np.ndarray
    speed: np.ndarray
    metadata: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def n_intervals(self) -> int:
        return int(self.flow.shape[1])

    @property
    def n_edges(self) -> int:
        return len(self.edge_ids)

    @property
    def duration(self) -> float:
        """Recorded horizon in seconds."""
        return self.n_intervals * self.interval

    def interval_of(self, t_seconds_since_start: float) -> int:
        """Index of the interval containing time ``t`` (seconds since :attr:`start`)."""
        k = int(math.floor(t_seconds_since_start / self.interval))
        if not 0 <= k < self.n_intervals:
            raise IndexError(f"time {t_seconds_since_start} s is outside the recorded horizon "
                             f"[0, {self.duration:g}) s")
        return k

    def edge_row(self, edge_id: str) -> int:
        try:
            return self._rows[edge_id]
        except KeyError:
            raise KeyError(f"edge {edge_id!r} is not in the dataset") from None

    @property
    def _rows(self) -> dict[str, int]:
        rows = self.__dict__.get("_rows_cache")
        if rows is None:
            rows = {e: k for k, e in enumerate(self.edge_ids)}
            object.__setattr__(self, "_rows_cache", rows)
        return rows

    def mean_flow(self) -> np.ndarray:
        """Time-averaged flow per edge (vehicles per interval), the input to eq. 13."""
        return self.flow.mean(axis=1)

    def aligned_to(self, instance_or_network) -> GroundTruth:
        """This dataset with rows reordered to the network's edge order (error if edges differ)."""
        network = getattr(instance_or_network, "network", instance_or_network)
        ids = tuple(e.id for e in network.edges)
        _check_edges(self.edge_ids, ids, "<dataset>")
        if ids == self.edge_ids:
            return self
        idx = [self._rows[i] for i in ids]
        return GroundTruth(ids, self.interval, self.start, self.flow[idx], self.density[idx],
                           self.speed[idx], self.metadata, {k: v[idx] for k, v in self.extra.items()})


#: Unit of each array, for messages.
UNITS = {"flow": "vehicles per interval", "density": "vehicles/km", "speed": "m/s",
         "entered": "vehicles per interval", "departed": "vehicles per interval",
         "arrived": "vehicles per interval", "sampled_seconds": "vehicle-seconds"}


def _validate(gt: GroundTruth) -> None:
    """Refuse a dataset whose arrays cannot be traffic states (issue 9: bad data is refused).

    Every array must be a 2-D numeric (integer or floating, not boolean) NumPy array of shape
    ``(edges, intervals)``; flow, density and the extra counts finite and >= 0; speed >= 0 and
    finite, or NaN (no vehicle on the edge in that interval). ``interval`` finite and > 0,
    ``start`` finite and >= 0, edge ids distinct non-empty strings. The message names the array,
    the first offending edge (id) and interval, the value and how many values are bad.
    """
    if not isinstance(gt.edge_ids, tuple) or not all(isinstance(e, str) and e for e in gt.edge_ids):
        raise DatasetError("edge_ids: expected non-empty strings (the instance's edge ids)")
    if len(set(gt.edge_ids)) != len(gt.edge_ids):
        seen: set[str] = set()
        dup = next(e for e in gt.edge_ids if e in seen or seen.add(e))  # type: ignore[func-returns-value]
        raise DatasetError(f"edge_ids: duplicate edge id {dup!r}")
    arrays = [("flow", gt.flow), ("density", gt.density), ("speed", gt.speed)]
    if not isinstance(gt.extra, dict):
        raise DatasetError("extra: expected a dict of arrays")
    arrays += [(str(k), v) for k, v in gt.extra.items()]
    n_t = None
    for name, arr in arrays:
        label = name if name in ("flow", "density", "speed") else f"extra array {name!r}"
        if not isinstance(arr, np.ndarray):
            raise DatasetError(f"{label}: expected a NumPy array, got {type(arr).__name__}")
        if arr.dtype.kind not in "iuf":
            raise DatasetError(f"{label}: dtype {arr.dtype} is not numeric (expected float64)")
        if arr.ndim != 2:
            raise DatasetError(f"{label} has shape {arr.shape}, expected (edges, intervals) = "
                               f"({len(gt.edge_ids)}, T)")
        if n_t is None:
            n_t = arr.shape[1]
            if n_t == 0 or not gt.edge_ids:
                raise DatasetError(f"flow has shape {arr.shape}: a dataset needs at least one edge and one "
                                   "interval")
        if arr.shape != (len(gt.edge_ids), n_t):
            raise DatasetError(f"{label} has shape {arr.shape}, expected {(len(gt.edge_ids), n_t)} "
                               f"(edges x intervals: {len(gt.edge_ids)} edge ids, {n_t} intervals in flow)")
        if arr.dtype.kind == "f":
            nan_ok = name == "speed"
            with np.errstate(invalid="ignore"):
                bad = ~(np.isfinite(arr) & (arr >= 0))
            if nan_ok:
                bad &= ~np.isnan(arr)
        else:
            bad = arr < 0
        if bad.any():
            i, k = (int(x) for x in np.argwhere(bad)[0])
            rule = "finite and >= 0, or NaN (no vehicle)" if name == "speed" else "finite and >= 0"
            raise DatasetError(f"{label}[edge {gt.edge_ids[i]!r}, interval {k}] = {arr[i, k].item()!r}: must be "
                               f"{rule} ({UNITS.get(name, 'count')}); {int(bad.sum())} bad value(s) "
                               f"in {name}")
    for name, v, lo in (("interval", gt.interval, "> 0"), ("start", gt.start, ">= 0")):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) \
                or not math.isfinite(v) or not (v > 0 if lo == "> 0" else v >= 0):
            raise DatasetError(f"{name} = {v!r}: must be a finite number {lo} (s)")
    if not isinstance(gt.metadata, dict):
        raise DatasetError(f"metadata: expected a JSON object, got {type(gt.metadata).__name__}")


def _check_edges(have: tuple[str, ...], want: tuple[str, ...], src: str) -> None:
    if set(have) != set(want):
        missing = sorted(set(want) - set(have))
        unknown = sorted(set(have) - set(want))
        parts = []
        if missing:
            parts.append(f"{len(missing)} instance edges missing (e.g. {missing[:3]})")
        if unknown:
            parts.append(f"{len(unknown)} edges not in the instance (e.g. {unknown[:3]})")
        raise DatasetError(f"{src}: dataset edges do not match the instance: " + "; ".join(parts))


def save_ground_truth(gt: GroundTruth, path: str | os.PathLike) -> None:
    """Write ``gt`` to ``path`` (``.npz``) atomically: temporary file in the same directory + rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = dict(gt.metadata)
    meta.setdefault("format", FORMAT)
    meta.setdefault("version", VERSION)
    arrays = {
        "edge_ids": np.array(gt.edge_ids, dtype=str),
        "flow": np.asarray(gt.flow, dtype=np.float64),
        "density": np.asarray(gt.density, dtype=np.float64),
        "speed": np.asarray(gt.speed, dtype=np.float64),
        "interval": np.array(float(gt.interval)),
        "start": np.array(float(gt.start)),
        "metadata": np.array(json.dumps(meta, sort_keys=True, default=_json_default)),
    }
    for k, v in gt.extra.items():
        arrays[f"extra_{k}"] = np.asarray(v, dtype=np.float64)
    buf = io.BytesIO()
    np.savez_compressed(buf, allow_pickle=True, **arrays)  # the default, named: **arrays fills array names only
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(buf.getvalue())
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def load_ground_truth(path: str | os.PathLike, instance=None) -> GroundTruth:
    """Read a dataset written by :func:`save_ground_truth`.

    With ``instance`` (an :class:`~taopdp.instance.Instance` or a road network) the edge ids must be
    exactly the instance's; rows are returned in the instance's edge order, and a differing network
    hash is an error. Raises :class:`DatasetError` (a :class:`TaopdpError`) for a missing, corrupt or
    mismatched file.
    """
    src = str(path)
    p = Path(path)
    if not p.is_file():
        raise DatasetError(f"{src}: ground-truth file not found"
                           + (" (it is a directory)" if p.is_dir() else ""))
    try:
        loaded = np.load(p, allow_pickle=False)
    except Exception as exc:  # noqa: BLE001 - any unreadable content is a user error here
        raise DatasetError(f"{src}: not a NumPy .npz ground-truth file ({_why(exc)})") from None
    if not isinstance(loaded, np.lib.npyio.NpzFile):
        kind = f"a single .npy array of shape {loaded.shape}" if isinstance(loaded, np.ndarray) else "not .npz"
        raise DatasetError(f"{src}: not a .npz ground-truth file ({kind}); write datasets with "
                           "`taopdp simulate run` or taopdp.simulation.save_ground_truth")
    try:
        with loaded as z:
            files = set(z.files)
            need = {"edge_ids", "flow", "density", "speed", "interval", "start", "metadata"}
            if not need <= files:
                raise DatasetError(f"{src}: not a taopdp ground-truth file (missing arrays "
                                   f"{', '.join(sorted(need - files))})")
            ids = z["edge_ids"]
            if ids.ndim != 1 or ids.dtype.kind not in "US":
                raise DatasetError(f"{src}: edge_ids: expected a 1-D array of strings, got dtype {ids.dtype} "
                                   f"shape {ids.shape}")
            edge_ids = tuple(str(s) for s in ids)
            flow, density, speed = z["flow"], z["density"], z["speed"]
            interval, start = _scalar(z["interval"], "interval", src), _scalar(z["start"], "start", src)
            meta_arr = z["metadata"]
            if meta_arr.shape != () or meta_arr.dtype.kind not in "US":
                raise DatasetError(f"{src}: metadata: expected one JSON string, got dtype {meta_arr.dtype} "
                                   f"shape {meta_arr.shape}")
            meta_text = str(meta_arr)
            extra = {k[len("extra_"):]: z[k] for k in sorted(files) if k.startswith("extra_")}
    except DatasetError:
        raise
    except Exception as exc:  # noqa: BLE001 - truncated members raise zlib.error, BadZipFile, EOFError...
        raise DatasetError(f"{src}: corrupt or unreadable ground-truth file ({_why(exc)})") from None
    try:
        metadata = json.loads(meta_text)
    except json.JSONDecodeError:
        raise DatasetError(f"{src}: metadata is not valid JSON") from None
    if not isinstance(metadata, dict):
        raise DatasetError(f"{src}: metadata: expected a JSON object, got {type(metadata).__name__}")
    if metadata.get("format") != FORMAT:
        raise DatasetError(f"{src}: metadata format is {metadata.get('format')!r}, expected {FORMAT!r}")
    if metadata.get("version") != VERSION:
        raise DatasetError(f"{src}: unsupported dataset version {metadata.get('version')!r} "
                           f"(this taopdp reads version {VERSION})")
    try:
        gt = GroundTruth(edge_ids, interval, start, flow, density, speed, metadata, extra)
    except DatasetError as exc:
        raise DatasetError(f"{src}: {exc}") from None
    if instance is not None:
        network = getattr(instance, "network", instance)
        _check_edges(edge_ids, tuple(e.id for e in network.edges), src)
        h = network_hash(network)
        if metadata.get("network_hash") not in (None, h):
            raise DatasetError(f"{src}: dataset was simulated on a different network "
                               f"(hash {metadata.get('network_hash')}, instance has {h}); regenerate it "
                               "with `taopdp simulate run`")
        gt = gt.aligned_to(network)
    return gt


def _why(exc: BaseException) -> str:
    """``"Kind: message"`` of an exception, on one line and short."""
    text = " ".join(str(exc).split())
    return f"{exc.__class__.__name__}: {text[:160]}" if text else exc.__class__.__name__


def _scalar(arr: np.ndarray, name: str, src: str) -> float:
    """The one number stored as array ``name`` (``interval``, ``start``)."""
    if arr.size != 1 or arr.dtype.kind not in "iuf":
        raise DatasetError(f"{src}: {name}: expected one number (s), got dtype {arr.dtype} shape {arr.shape}")
    return float(arr.reshape(()))


def summary(gt: GroundTruth) -> dict:
    """Provenance and headline numbers of a dataset (for ``PROVENANCE.json`` and ``simulate info``)."""
    m = gt.metadata
    mean = gt.mean_flow()
    return {
        "command": m.get("command"),
        "seed": m.get("seed"),
        "demand": m.get("demand"),
        "scale": m.get("scale"),
        "hours": m.get("hours"),
        "recorded_hours": m.get("recorded_hours"),
        "warmup_hours": m.get("warmup_hours"),
        "complete": m.get("complete"),
        "edges": gt.n_edges,
        "intervals": gt.n_intervals,
        "interval_s": gt.interval,
        "start_s": gt.start,
        "network_hash": m.get("network_hash"),
        "sumo_version": m.get("sumo_version"),
        "python": m.get("python"),
        "numpy": m.get("numpy"),
        "route_assignment": m.get("route_assignment"),
        "vehicle_insertion": m.get("vehicle_insertion"),
        "wall_time_s": m.get("wall_time_s"),
        "created_utc": m.get("created_utc"),
        "stats": m.get("stats"),
        "warnings": m.get("warnings"),
        "mean_flow_per_interval_min_median_max": [round(float(x), 1) for x in
                                                  (mean.min(), np.median(mean), mean.max())]
        if gt.n_intervals else None,
    }
