"""Recording run through libsumo: warm-up, then per-edge 10-minute edgeData, in resumable segments.

The run is split into segments of ``checkpoint_hours`` simulated hours. Each segment starts SUMO
(fresh, or from the saved state of the previous segment) with the segment's trips (routes drawn
from the route mix) in a route file (``--route-files``; inserting them one by one through
``libsumo.vehicle.add`` cost 10-30 % of the run), steps to the segment's end in 10-minute chunks
(cheap: no per-edge getters; the measurements come from SUMO's edgeData output), saves the state,
and closes SUMO. A resumed run therefore executes exactly the code path of an uninterrupted one. After
every segment one line (the segment and its 10-minute records) is appended to the work directory's
``run.jsonl`` (a :class:`~taopdp.checkpoint.Checkpoint` keyed by :meth:`RunConfig.run_key`) and the
dataset recorded so far is written (``metadata.complete = false`` until the end). Only one libsumo
simulation can run per process: start runs in a separate process
(:func:`run_cli_subprocess`) where other code runs in the same interpreter.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import logging
import math
import shlex
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from taopdp.checkpoint import Checkpoint, CheckpointError
from taopdp.errors import TaopdpError
from taopdp.instance import Instance, load_instance
from taopdp.simulation.assignment import TELEPORT, VTYPE_XML, DuaProgress, dua_route_mix
from taopdp.simulation.dataset import GroundTruth, network_hash, save_ground_truth
from taopdp.simulation.demand import (
    DEFAULT_SCALE,
    DEFAULT_SPEED,
    DemandSpec,
    RouteMix,
    load_daily_profile,
    load_od,
    shortest_path_mix,
    trips_for_hour,
)
from taopdp.simulation.network import SIGNAL_CONTROLS, SumoNetwork, build_network
from taopdp.simulation.sumo_env import (
    PYTHON,
    SimulationError,
    binary,
    import_libsumo,
    sumo_environ,
    sumo_version,
)

log = logging.getLogger("taopdp.simulation")

INTERVAL = 600.0
CHECKPOINT_FORMAT = "taopdp-simulation-checkpoint"
#: How the trips enter SUMO (recorded in the metadata). SUMO draws a vehicle's speed factor from
#: its route-parsing random-number generator for vehicles of a route file and from its default one
#: for ``libsumo.vehicle.add``; both start from ``--seed`` and nothing else draws from either, so the
#: same vehicles in the same order give the same simulation as the earlier per-vehicle insertion.
VEHICLE_INSERTION = "route file per segment (--route-files), vehicles in departure order"
FLOW_DEFINITION = ("entered + departed (vehicles entering the edge from another edge plus vehicles "
                   "inserted on it)")


@dataclass(frozen=True)
class RunConfig:
    """All inputs of a recording run (``taopdp simulate run``)."""

    instance: str
    hours: float
    demand: str = "static"
    seed: int = 1
    output: str = "groundtruth.npz"
    scale: float = DEFAULT_SCALE
    warmup_hours: float = 2.0
    dua_iterations: int = 8
    dua_window_hours: float = 2.0
    checkpoint_hours: float = 10.0
    rerouting_period: float = 300.0
    speed: float = DEFAULT_SPEED
    od_file: str | None = None
    profile_file: str | None = None
    workdir: str | None = None
    signal_control: str = "static"

    def __post_init__(self) -> None:
        for name in ("hours", "checkpoint_hours"):
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                raise SimulationError(f"--{name.replace('_', '-')} must be > 0, got {v}")
        if not (self.warmup_hours >= 0 and math.isfinite(self.warmup_hours)):
            raise SimulationError(f"--warmup-hours must be >= 0, got {self.warmup_hours}")
        for name in ("hours", "warmup_hours", "checkpoint_hours"):
            s = getattr(self, name) * 3600
            if abs(s / INTERVAL - round(s / INTERVAL)) * INTERVAL > 0.5 or (name != "warmup_hours" and s < 1):
                raise SimulationError(f"--{name.replace('_', '-')} must be a multiple of 10 minutes "
                                      f"(1/6 h), got {getattr(self, name)}")
        if self.demand not in ("static", "daily"):
            raise SimulationError(f"--demand must be 'static' or 'daily', got {self.demand!r}")
        if not (self.scale > 0 and math.isfinite(self.scale)):
            raise SimulationError(f"--scale must be > 0, got {self.scale}")
        if self.dua_iterations < 0:
            raise SimulationError("--dua-iterations must be >= 0 (0 = free-flow shortest paths)")
        if self.signal_control not in SIGNAL_CONTROLS:
            raise SimulationError(f"--signal-control must be one of {', '.join(SIGNAL_CONTROLS)}, "
                                  f"got {self.signal_control!r}")

    @property
    def warmup(self) -> float:
        return float(round(self.warmup_hours * 3600.0 / INTERVAL) * INTERVAL)

    @property
    def end(self) -> float:
        return self.warmup + float(round(self.hours * 3600.0 / INTERVAL) * INTERVAL)

    @property
    def work_dir(self) -> Path:
        if self.workdir:
            return Path(self.workdir)
        out = Path(self.output)
        return out.with_name(out.name.removesuffix(".npz") + ".work")

    def run_key(self) -> str:
        """Identity of the run for resuming: everything except the horizon and paths."""
        d = asdict(self)
        for k in ("hours", "output", "workdir", "instance"):
            d.pop(k)
        if d["signal_control"] == "static":       # runs from before the option keep their key
            d.pop("signal_control")
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]

    def command(self) -> str:
        """The CLI command that reproduces this run."""
        parts = ["taopdp", "simulate", "run", self.instance, "--hours", _num(self.hours), "--demand",
                 self.demand, "--seed", str(self.seed), "--scale", _num(self.scale), "--warmup-hours",
                 _num(self.warmup_hours), "--output", self.output]
        defaults = RunConfig(instance="", hours=1)
        for name in ("dua_iterations", "dua_window_hours", "checkpoint_hours", "rerouting_period", "speed",
                     "od_file", "profile_file", "workdir", "signal_control"):
            v = getattr(self, name)
            if v != getattr(defaults, name):
                parts += [f"--{name.replace('_', '-')}", _num(v) if isinstance(v, float) else str(v)]
        return shlex.join(parts)


def _num(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else repr(float(v))


@dataclass
class Prepared:
    config: RunConfig
    instance: Instance
    sumo_net: SumoNetwork
    od: dict
    spec: DemandSpec
    mix: RouteMix
    assignment: dict
    route_ids: dict = field(default_factory=dict)     # (o, d, k) -> SUMO route id


def prepare(config: RunConfig, *, report: Callable[[str], None] = log.info,
            assignment_progress: DuaProgress | None = None) -> Prepared:
    """Build the network, the demand and the route mix (cached in the work directory;
    ``assignment_progress`` reports duaIterate's iterations, see :func:`~taopdp.simulation.assignment.run_dua`)."""
    from taopdp.library import resolve

    instance = load_instance(resolve(config.instance))
    work = config.work_dir
    work.mkdir(parents=True, exist_ok=True)
    sumo_net = build_network(instance, work / "net", od_file=config.od_file, speed=config.speed,
                             signal_control=config.signal_control)
    od = load_od(config.od_file, instance.network)
    profile = load_daily_profile(config.profile_file) if config.demand == "daily" else ()
    spec = DemandSpec(config.demand, config.scale, config.warmup, profile)
    if config.dua_iterations == 0:
        mix = shortest_path_mix(instance.network, od, speed=config.speed)
        info = {"method": "free-flow shortest paths (no DUA)", "wall_time_s": 0.0}
    else:
        report(f"route assignment: duaIterate, {config.dua_iterations} iterations on "
               f"{config.dua_window_hours:g} h of static demand (cached in {work / 'route_mix.json'})")
        mix, info = dua_route_mix(sumo_net, instance.network, od, scale=config.scale, seed=config.seed,
                                  workdir=work, iterations=config.dua_iterations,
                                  window=config.dua_window_hours * 3600.0, progress=assignment_progress)
    # SUMO edge ids are the instance's (edge_map records it); translate anyway.
    emap = sumo_net.edge_map
    mix = RouteMix({p: tuple((tuple(emap[e] for e in r), pr) for r, pr in alts)
                    for p, alts in mix.routes.items()}, mix.method)
    prep = Prepared(config, instance, sumo_net, od, spec, mix, info)
    for (o, d), alts in sorted(mix.routes.items()):
        for k in range(len(alts)):
            prep.route_ids[o, d, k] = f"r{o}_{d}_{k}"
    return prep


def segment_trips(prep: Prepared, begin: float, end: float):
    """Trips departing in ``[begin, end)`` (hour chunks generated with per-hour seeds)."""
    for h in range(int(begin // 3600), int(math.ceil(end / 3600))):
        for t in trips_for_hour(prep.od, prep.spec, h, prep.config.seed, prep.mix):
            if begin <= t.depart < end:
                yield t


def sumo_options(prep: Prepared, *, begin: float, end: float, additional: list[str], log_file: Path,
                 state: Path | None = None) -> list[str]:
    c = prep.config
    opts = ["--net-file", str(prep.sumo_net.net_file.resolve()), "--additional-files", ",".join(additional),
            "--begin", f"{begin:g}", "--end", f"{end:g}", "--step-length", "1", "--seed", str(c.seed),
            "--time-to-teleport", str(TELEPORT), "--device.rerouting.probability", "1",
            "--device.rerouting.period", f"{c.rerouting_period:g}", "--save-state.rng", "true",
            "--save-state.precision", "17",
            "--no-step-log", "true", "--log", str(log_file),
            "--no-warnings", "true"]
    if state is not None:
        opts += ["--load-state", str(state)]
    return opts


def write_additional(work: Path, begin: float, end: float, warmup: float,
                     tag: str) -> tuple[list[str], Path | None]:
    vtype = work / "vtype.add.xml"
    vtype.write_text(f"<additional>\n    {VTYPE_XML}\n</additional>\n")
    files = [str(vtype.resolve())]
    if end <= warmup:
        return files, None
    edgedata = work / f"edgedata_{tag}.xml"
    add = work / f"edgedata_{tag}.add.xml"
    add.write_text(f'<additional>\n    <edgeData id="gt" period="{INTERVAL:g}" '
                   f'begin="{max(begin, warmup):g}" end="{end:g}" file="{edgedata.resolve()}" '
                   'excludeEmpty="false"/>\n</additional>\n')
    files.append(str(add.resolve()))
    return files, edgedata


def write_route_file(prep: Prepared, begin: float, end: float, path: Path) -> int:
    """All trips of ``[begin, end)`` (in departure order) and every route of the mix as a SUMO route
    file: the recording run's vehicles of a segment, and the plain ``sumo`` comparison's. Returns
    the number of vehicles."""
    lines = ["<routes>"]
    for (o, d), alts in sorted(prep.mix.routes.items()):
        for k, (edges, _) in enumerate(alts):
            lines.append(f'    <route id="{prep.route_ids[o, d, k]}" edges="{" ".join(edges)}"/>')
    n = 0
    for t in segment_trips(prep, begin, end):
        rid = prep.route_ids[t.origin, t.dest, t.route]
        lines.append(f'    <vehicle id="{t.id}" type="car" route="{rid}" depart="{t.depart:.2f}" '
                     'departLane="best" departSpeed="max"/>')
        n += 1
    lines.append("</routes>")
    path.write_text("\n".join(lines) + "\n")
    return n


# ---------------------------------------------------------------------------------------------
# edgeData parsing
# ---------------------------------------------------------------------------------------------

_FIELDS = ("entered", "departed", "arrived", "sampledSeconds", "density", "speed")


def parse_edgedata(path: Path, edge_rows: dict[str, int], *, begin: float,
                   end: float) -> dict[float, np.ndarray]:
    """``{interval begin: array (len(_FIELDS), E)}`` for intervals within ``[begin, end)``."""
    out: dict[float, np.ndarray] = {}
    if not path.is_file():
        raise SimulationError(f"edgeData output {path} missing (SUMO did not write it)")
    try:
        for _, el in ET.iterparse(path, events=("end",)):
            if el.tag != "interval":
                continue
            b, e = float(el.get("begin")), float(el.get("end"))
            if b < begin - 1e-6 or b >= end - 1e-6:
                el.clear()
                continue
            if abs(e - b - INTERVAL) > 1e-6:
                el.clear()
                continue              # a partial last interval
            arr = np.zeros((len(_FIELDS), len(edge_rows)))
            arr[5, :] = np.nan
            for ed in el.iter("edge"):
                row = edge_rows.get(ed.get("id"))
                if row is None:
                    continue
                for i, f in enumerate(_FIELDS):
                    v = ed.get(f)
                    if v is not None:
                        arr[i, row] = float(v)
                if float(ed.get("sampledSeconds", 0)) <= 0:
                    arr[5, row] = np.nan
            out[b] = arr
            el.clear()
    except ET.ParseError as exc:
        raise SimulationError(f"edgeData output {path} is corrupt ({exc})") from None
    return out


# ---------------------------------------------------------------------------------------------
# The run
# ---------------------------------------------------------------------------------------------


def _segments(config: RunConfig) -> list[tuple[float, float]]:
    step = float(round(config.checkpoint_hours * 3600.0 / INTERVAL) * INTERVAL)
    bounds = []
    t = 0.0
    while t < config.end - 1e-6:
        bounds.append((t, min(t + step, config.end)))
        t += step
    return bounds


def diagnose(records: list[dict], hourly_trips: float, *, static: bool = True) -> list[str]:
    """Warnings about jams from the 10-minute run records (the growth check only under static
    demand, where the number of running vehicles should be stationary)."""
    warnings: list[str] = []
    if not records:
        return warnings
    teleports = records[-1]["teleports"]
    inserted = max(records[-1]["inserted"], 1)
    if teleports > max(5, 0.001 * inserted):
        warnings.append(f"network jams: {teleports} teleports ({1000 * teleports / inserted:.1f} per 1000 "
                        f"inserted vehicles; SUMO teleports vehicles blocked for {TELEPORT} s)")
    peak = max(records, key=lambda r: r["waiting"])
    limit = max(50.0, 0.05 * hourly_trips)
    if peak["waiting"] > limit:
        warnings.append(f"network jams: {peak['waiting']} vehicles waiting for insertion "
                        f"at t={peak['time']:g} s "
                        f"(more than {limit:.0f}); demand exceeds what the network absorbs — lower --scale")
    tail = records[-min(len(records), 36):]
    grew = tail[-1]["running"] > 1.5 * max(tail[0]["running"], 1) and tail[-1]["running"] > 200
    if static and len(tail) >= 12 and grew:
        warnings.append(f"network may be gridlocking: running vehicles grew from {tail[0]['running']} to "
                        f"{tail[-1]['running']} over the last {len(tail) * INTERVAL / 3600:g} h")
    return warnings


def _saved_state(store: Checkpoint, work: Path, resume: bool, report: Callable[[str], None]) -> dict:
    """Segments, 10-minute records and wall time of the saved run (``--resume``), else a fresh start
    (the work directory's old states, edgeData files and checkpoint are removed)."""
    lines: list[dict] = []
    if resume:
        try:
            lines = store.replay()
        except CheckpointError as exc:
            raise SimulationError(f"cannot resume: {exc}") from None
        if not lines:
            report(f"no saved run in {work}; starting from the beginning")
    if not lines:
        store.discard()
        for f in (list(work.glob("edgedata_*.xml")) + list(work.glob("state_*.xml.gz"))
                  + list(work.glob("vehicles_*.rou.xml"))):
            f.unlink()
    segments: list[dict] = []
    records: list[dict] = []
    wall_time_s = 0.0
    for line in lines:
        segments.append(line["segment"])
        records.extend(line["records"])
        wall_time_s = round(wall_time_s + line["segment"]["wall_time_s"], 2)
    return {"segments": segments, "records": records, "wall_time_s": wall_time_s}


def run_simulation(config: RunConfig, *, resume: bool = False,
                   progress: Callable[[float, float, dict], None] | None = None,
                   report: Callable[[str], None] = log.info,
                   assignment_progress: DuaProgress | None = None) -> GroundTruth:
    """Run (or resume) the recording simulation and write the dataset to ``config.output``.

    ``progress(sim_time, end_time, record)`` is called every 10 simulated minutes,
    ``assignment_progress(iteration, iterations, phase)`` at each phase of the route assignment
    (when it is not cached); ``report`` gets one-line messages (assignment, checkpoints, warnings).
    Returns the dataset.
    """
    wall0 = time.perf_counter()
    prep = prepare(config, report=report, assignment_progress=assignment_progress)
    libsumo = import_libsumo()
    work = config.work_dir
    inst_edges = tuple(e.id for e in prep.instance.network.edges)
    rows = {prep.sumo_net.edge_map[e]: k for k, e in enumerate(inst_edges)}
    store = Checkpoint(work / "run.jsonl", CHECKPOINT_FORMAT, {"run_key": config.run_key()},
                       remedy="rerun without --resume or use another --workdir")
    state = _saved_state(store, work, resume, report)
    done_until = state["segments"][-1]["end"] if state["segments"] else 0.0
    if done_until > config.end + 1e-6:
        raise SimulationError(f"the saved run in {work} already covers {done_until / 3600:g} h, "
                              "more than the "
                              f"requested {config.end / 3600:g} h; rerun without --resume")
    hourly = sum(prep.od.values()) * config.scale
    todo = [(b, e) for b, e in _segments(config) if e > done_until + 1e-6]
    if todo and todo[0][0] < done_until:
        todo[0] = (done_until, todo[0][1])
    if done_until > 0 and todo:
        report(f"resuming at simulated hour {done_until / 3600:g} from {state['segments'][-1]['state']}")
    version = sumo_version()
    gt = None
    for begin, end in todo:
        seg_wall, seg_cpu = time.perf_counter(), time.process_time()
        first_record = len(state["records"])
        tag = f"{int(begin):07d}"
        additional, edgedata = write_additional(work, begin, end, config.warmup, tag)
        prev_state = work / state["segments"][-1]["state"] if state["segments"] else None
        if prev_state is not None and not prev_state.is_file():
            raise SimulationError(f"cannot resume: saved state {prev_state} is missing")
        vehicles = work / f"vehicles_{tag}.rou.xml"
        write_route_file(prep, begin, end, vehicles)
        opts = sumo_options(prep, begin=begin, end=end, additional=additional,
                            log_file=work / f"sumo_{tag}.log", state=prev_state)
        opts += ["--route-files", str(vehicles.resolve())]
        try:
            libsumo.start([binary("sumo")] + opts)
        except libsumo.TraCIException as exc:
            raise SimulationError(f"SUMO failed to start: {exc} (see {work / f'sumo_{tag}.log'})") from None
        try:
            # meandata counts vehicles restored from a state as having entered their edge at the
            # load time; remember them to subtract from the segment's first interval.
            loaded_on_edge = {}
            if prev_state is not None and begin >= config.warmup:
                for sid in rows:
                    n = libsumo.edge.getLastStepVehicleNumber(sid)
                    if n:
                        loaded_on_edge[sid] = n
            base = {k: float(libsumo.simulation.getParameter("", f"stats.{k}"))
                    for k in ("vehicles.inserted", "teleports.total")}
            prior = state["records"][-1] if state["records"] else {"inserted": 0, "teleports": 0}
            t = begin
            while t < end - 1e-6:
                t = min(end, (math.floor(t / INTERVAL + 1e-9) + 1) * INTERVAL)
                libsumo.simulationStep(t)

                def stat(name):
                    return float(libsumo.simulation.getParameter("", f"stats.{name}"))
                rec = {"time": t, "running": int(stat("vehicles.running")),
                       "waiting": int(stat("vehicles.waiting")),
                       "inserted": int(prior["inserted"] + stat("vehicles.inserted")
                                       - base["vehicles.inserted"]),
                       "teleports": int(prior["teleports"] + stat("teleports.total")
                                        - base["teleports.total"])}
                state["records"].append(rec)
                if progress is not None:
                    progress(t, config.end, rec)
            state_file = work / f"state_{int(end):07d}.xml.gz"
            libsumo.simulation.saveState(str(state_file))
        except libsumo.TraCIException as exc:
            raise SimulationError(f"SUMO error at t={libsumo.simulation.getTime():g} s: {exc}") from None
        finally:
            libsumo.close()
            vehicles.unlink(missing_ok=True)
        seg = {"begin": begin, "end": end, "state": state_file.name, "entered_correction": loaded_on_edge,
               "edgedata": edgedata.name if edgedata else None,
               "wall_time_s": round(time.perf_counter() - seg_wall, 2),
               "cpu_time_s": round(time.process_time() - seg_cpu, 2)}
        state["segments"].append(seg)
        state["wall_time_s"] = round(state["wall_time_s"] + seg["wall_time_s"], 2)
        store.append({"segment": seg, "records": state["records"][first_record:]})
        # keep the two newest states (the newest resumes; one spare)
        for old in sorted(work.glob("state_*.xml.gz"))[:-2]:
            old.unlink()
        recorded = 0
        if end > config.warmup + 1e-6:   # a dataset needs at least one interval: none during the warm-up
            gt = _assemble(prep, state, rows, inst_edges, version, complete=(end >= config.end - 1e-6),
                           hourly=hourly, wall_total=time.perf_counter() - wall0)
            save_ground_truth(gt, config.output)
            recorded = gt.n_intervals
        report(f"checkpoint at simulated hour {end / 3600:g}: {recorded} intervals recorded, "
               f"{state['records'][-1]['running']} running, {state['records'][-1]['teleports']} teleports, "
               f"{seg['wall_time_s']:.0f} s wall")
    if gt is None:       # nothing left to do: rebuild the dataset from what is there
        gt = _assemble(prep, state, rows, inst_edges, version, complete=True, hourly=hourly,
                       wall_total=time.perf_counter() - wall0)
        save_ground_truth(gt, config.output)
    for w in gt.metadata["warnings"]:
        log.warning(w)
    return gt


def _assemble(prep: Prepared, state: dict, rows: dict, edge_ids: tuple[str, ...], version: str, *,
              complete: bool, hourly: float, wall_total: float) -> GroundTruth:
    c = prep.config
    work = c.work_dir
    data: dict[float, np.ndarray] = {}
    for seg in state["segments"]:
        if seg["edgedata"]:
            part = parse_edgedata(work / seg["edgedata"], rows, begin=max(seg["begin"], c.warmup),
                                  end=seg["end"])
            first = part.get(seg["begin"])
            for sid, n in seg.get("entered_correction", {}).items():
                if first is not None:
                    first[0, rows[sid]] -= n
            data.update(part)
    starts = sorted(data)
    last = state["segments"][-1]["end"] if state["segments"] else c.warmup
    expected = list(np.arange(c.warmup, last - 1e-6, INTERVAL))
    if [round(s, 3) for s in starts] != [round(float(s), 3) for s in expected]:
        raise SimulationError(f"edgeData intervals in {work} are incomplete "
                              f"({len(starts)} of {len(expected)}); "
                              "rerun without --resume")
    E = len(edge_ids)
    stack = np.stack([data[s] for s in starts], axis=2) if starts else np.zeros((len(_FIELDS), E, 0))
    entered, departed, arrived, sampled, density, speed = stack
    flow = entered + departed
    recs = state["records"]
    rec_recorded = [r for r in recs if r["time"] > c.warmup]
    ins_at_warmup = max([r["inserted"] for r in recs if r["time"] <= c.warmup + 1e-6], default=0)
    warnings = diagnose(recs, hourly, static=c.demand == "static")
    meta = {
        "instance": prep.instance.name,
        "network_hash": network_hash(prep.instance.network),
        "sumo_network": {"build_key": prep.sumo_net.key, "speed_limit_m_s": c.speed, "cycle_s": 100,
                         "signal_split": prep.sumo_net.manifest["signal_split"]},
        "demand": c.demand,
        "demand_profile": list(prep.spec.profile) if c.demand == "daily" else None,
        "demand_profile_file": ((c.profile_file or "taopdp/data/demand_profile_daily.csv")
                                if c.demand == "daily" else None),
        "scale": c.scale,
        "od_trips_per_hour_scale1": round(sum(prep.od.values()), 3),
        "seed": c.seed,
        "hours": c.hours,
        "recorded_hours": len(starts) * INTERVAL / 3600.0,
        "warmup_hours": c.warmup_hours,
        "complete": complete,
        "interval_s": INTERVAL,
        "flow_definition": FLOW_DEFINITION,
        "vehicle_insertion": VEHICLE_INSERTION,
        "units": {"flow": "vehicles per interval", "density": "vehicles/km", "speed": "m/s"},
        "route_assignment": prep.assignment,
        "rerouting_period_s": c.rerouting_period,
        "step_length_s": 1.0,
        "sumo_version": version,
        "command": c.command(),
        "config": asdict(c),
        "wall_time_s": round(state["wall_time_s"], 1),
        "wall_time_this_process_s": round(wall_total, 1),
        "segments": state["segments"],
        "stats": {
            "vehicles_inserted": recs[-1]["inserted"] if recs else 0,
            "vehicles_inserted_recorded": (recs[-1]["inserted"] - ins_at_warmup) if recs else 0,
            "teleports": recs[-1]["teleports"] if recs else 0,
            "running_min_max": [min((r["running"] for r in rec_recorded), default=0),
                                max((r["running"] for r in rec_recorded), default=0)],
            "waiting_max": max((r["waiting"] for r in recs), default=0),
            "running_final": recs[-1]["running"] if recs else 0,
        },
        "warnings": warnings,
        "jammed": bool(warnings),
        "created_utc": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
    }
    return GroundTruth(edge_ids, INTERVAL, c.warmup, flow, density, speed, meta,
                       {"entered": entered, "departed": departed, "arrived": arrived,
                        "sampled_seconds": sampled})


# ---------------------------------------------------------------------------------------------
# Helpers for callers that must not start libsumo in their own process
# ---------------------------------------------------------------------------------------------


def run_cli_subprocess(args: list[str], *, timeout: float | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m taopdp.simulation.cli ARGS`` in a fresh process (libsumo: one simulation per
    process) with the SUMO environment set. Returns the completed process (not checked)."""
    return subprocess.run([PYTHON, "-m", "taopdp.simulation.cli", *args], capture_output=True, text=True,
                          env=sumo_environ(), timeout=timeout)


class JamWarning(TaopdpError):
    """Raised by ``--fail-on-jam`` when the run's diagnostics report a jam."""
