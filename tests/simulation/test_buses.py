"""GV lines as SUMO buses: routes, stops, and a short simulation in which the buses run and stop."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from taopdp.instance import load_instance
from taopdp.simulation.buses import BusError, bus_additional_xml, bus_lines
from taopdp.simulation.sumo_env import sumo_environ

ROOT = Path(__file__).resolve().parents[2]
SIOUX_GV = ROOT / "instances" / "sioux-gv.json"


@pytest.fixture(scope="module")
def inst():
    return load_instance(SIOUX_GV)


def test_lines_follow_the_gv_cycles(inst):
    lines = bus_lines(inst, t0=1800.0, legs=5, dwell=30.0)
    net = inst.network
    assert [ln.uav for ln in lines] == ["uav1", "uav2"]
    for ln, cycle in zip(lines, ([4, 22, 6, 24], [22, 4, 24, 6]), strict=True):
        assert ln.start_vertex == cycle[0] and ln.depart == 1800.0 and ln.vehicle == f"gv.{ln.uav}"
        edges = [net.edges[net.edge_by_id[e]] for e in ln.edges]
        assert edges[0].tail == cycle[0]
        for a, b in zip(edges, edges[1:], strict=False):
            assert a.head == b.tail               # a connected route
            assert a.tail != b.head               # no U-turn (the network has no turnarounds)
        assert tuple(e.head for e in edges) == ln.heads
        assert len(ln.stops) == 5                 # one per leg; the route has one spare leg after them
        for h, s in enumerate(ln.stops):
            assert s.leg == h and s.vertex == cycle[(h + 1) % 4] == ln.heads[s.route_index]
            assert s.until == 1800.0 + (h + 1) * 1800.0
            assert ln.edges[s.route_index] in s.stop_id
        assert ln.heads[-1] == cycle[6 % 4]       # spare leg ends at the 6th rendezvous
        assert [s.route_index for s in ln.stops] == sorted({s.route_index for s in ln.stops})


def test_additional_file(inst):
    lines = bus_lines(inst, t0=0.0, legs=4)
    root = ET.fromstring(bus_additional_xml(lines, inst))
    vtype = root.find("vType")
    assert vtype.get("vClass") == "bus"
    assert vtype.find("param").get("key") == "device.rerouting.probability"
    stops = {s.get("id"): s for s in root.findall("busStop")}
    need = {s.stop_id for ln in lines for s in ln.stops}
    assert set(stops) == need
    for sid, el in stops.items():
        edge = sid.removeprefix("gvstop_")
        assert el.get("lane") == f"{edge}_0"
        length = inst.network.edges[inst.network.edge_by_id[edge]].length
        assert 0 <= float(el.get("startPos")) < float(el.get("endPos")) <= length


def test_bad_lines(inst):
    with pytest.raises(BusError, match="dwell"):
        bus_lines(inst, t0=0.0, legs=2, dwell=-1)
    with pytest.raises(BusError, match="legs"):
        bus_lines(inst, t0=0.0, legs=0)


SCRIPT = textwrap.dedent("""
    import json, sys
    from taopdp.instance import load_instance
    from taopdp.simulation.buses import bus_lines
    from taopdp.simulation.live import LiveSession
    from taopdp.simulation.runner import RunConfig
    inst_path, work = sys.argv[1], sys.argv[2]
    inst = load_instance(inst_path)
    cfg = RunConfig(instance=inst_path, hours=2.5, warmup_hours=0, dua_iterations=0, scale=0.005, seed=4,
                    workdir=work, output=work + "/x.npz")
    lines = bus_lines(inst, t0=0.0, legs=5, dwell=30.0)
    s = LiveSession(cfg, lines, t0=0.0, n_intervals=15)
    state = None
    for h in range(5):
        s.open(h * 1800.0, (h + 1) * 1800.0, state)
        s.step_to((h + 1) * 1800.0)
        state = s.config.work_dir / f"st{h}.xml.gz"
        s.close(state)
    print(json.dumps({"passages": s.passages, "lines": [ln.to_dict() for ln in lines],
                      "counts": s.counts.sum(axis=0).tolist()}))
""")


def test_buses_run_and_stop_at_each_rendezvous(tmp_path):
    """Five legs (the loops pass their stop edges again in the second loop) in light traffic: every
    bus is early at every stop, waits for its timetable and dwells."""
    p = subprocess.run([sys.executable, "-c", SCRIPT, str(SIOUX_GV), str(tmp_path)], capture_output=True,
                       text=True, env=sumo_environ(), timeout=300, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert all(c > 0 for c in out["counts"])         # traffic is counted in every interval
    for ln in out["lines"]:
        passages = out["passages"][ln["uav"]]
        # the bus passed every route edge up to its last stop, in order of time
        last_stop = ln["stops"][-1]["route_index"]
        times = [passages[str(i)][0] for i in range(last_stop + 1)]
        assert times == sorted(times)
        for s in ln["stops"]:
            arr, dep = passages[str(s["route_index"])]
            # light traffic: early at the stop, waits for its timetable, dwells at least 30 s
            assert arr < s["until"]
            if dep is not None:
                assert dep >= s["until"] - 1 and dep - arr >= 30 - 1
        for s in ln["stops"][:-1]:
            assert passages[str(s["route_index"])][1] is not None   # left every stop but the last
