"""Zone → vertex OD mapping for networks whose zones are centroids (Anaheim); no SUMO needed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from taopdp.errors import TaopdpError
from taopdp.instance import load_instance
from taopdp.network import Edge, Node, RoadNetwork
from taopdp.readers.tntp import TntpLink
from taopdp.simulation.demand import load_od
from taopdp.simulation.network import road_plan
from taopdp.simulation.zones import (
    ZoneError,
    net_file_for,
    read_zone_map,
    road_attributes,
    split_od,
    zone_map_from_links,
)

ROOT = Path(__file__).resolve().parents[2]
ANAHEIM = ROOT / "taopdp" / "data" / "tntp" / "Anaheim"

# Roads 3 <-> 4 <-> 5; zone 1 leaves to 3 (cap 2) and 4 (cap 1), is entered from 3;
# zone 2 leaves to 5 and is entered from 4 and 5 (equal capacity).
ROADS = RoadNetwork(tuple(Node(i, float(i), 0.0) for i in (3, 4, 5)),
                    tuple(Edge(f"{a}-{b}", a, b, 100.0) for a, b in ((3, 4), (4, 3), (4, 5), (5, 4))), crs="xy")
LINKS = [TntpLink(1, 3, 2000.0, 1.0, 1.0), TntpLink(1, 4, 1000.0, 1.0, 1.0), TntpLink(3, 1, 500.0, 1.0, 1.0),
         TntpLink(2, 5, 900.0, 1.0, 1.0), TntpLink(4, 2, 900.0, 1.0, 1.0), TntpLink(5, 2, 900.0, 1.0, 1.0),
         TntpLink(3, 4, 1800.0, 1.0, 1.0)]

NET_TEXT = """<NUMBER OF ZONES> 2
<NUMBER OF NODES> 5
<FIRST THRU NODE> 3
<NUMBER OF LINKS> {n}
<END OF METADATA>
~ tail head capacity length fft b power speed toll type ;
{rows}"""


def write_net(folder: Path, links, zones: str = "2") -> Path:
    rows = "\n".join(f"\t{lk.tail}\t{lk.head}\t{lk.capacity}\t{lk.length}\t{lk.free_flow_time}\t0.15\t4\t1\t0\t1\t;"
                     for lk in links)
    text = NET_TEXT.format(n=len(links), rows=rows).replace("<NUMBER OF ZONES> 2", f"<NUMBER OF ZONES> {zones}")
    p = folder / "Tiny_net.tntp"
    p.write_text(text)
    return p


def test_zone_shares_by_connector_capacity():
    z = zone_map_from_links(LINKS, 2, ROADS)
    assert z.origins == {1: ((3, 2 / 3), (4, 1 / 3)), 2: ((5, 1.0),)}
    assert z.destinations == {1: ((3, 1.0),), 2: ((4, 0.5), (5, 0.5))}


def test_split_od_preserves_total_and_skips_same_vertex():
    z = zone_map_from_links(LINKS, 2, ROADS)
    od = split_od({(1, 2): 90.0, (2, 1): 30.0}, z)
    # 1->2: combos (3,4) 1/3, (3,5) 1/3, (4,5) 1/6; (4,4) 1/6 is dropped and the rest renormalised
    assert od[3, 4] == pytest.approx(36.0) and od[3, 5] == pytest.approx(36.0) and od[4, 5] == pytest.approx(18.0)
    assert od[5, 3] == pytest.approx(30.0)
    assert sum(od.values()) == pytest.approx(120.0) and all(a != b for a, b in od)


def test_load_od_through_net_file_beside_trips(tmp_path):
    write_net(tmp_path, LINKS)
    trips = tmp_path / "Tiny_trips.tntp"
    trips.write_text("<NUMBER OF ZONES> 2\n<TOTAL OD FLOW> 120\n<END OF METADATA>\n"
                     "Origin 1\n 2 : 90.0;\nOrigin 2\n 1 : 30.0;\n")
    assert net_file_for(trips) == tmp_path / "Tiny_net.tntp"
    od = load_od(trips, ROADS)
    assert sum(od.values()) == pytest.approx(120.0) and set(od) == {(3, 4), (3, 5), (4, 5), (5, 3)}


def test_anaheim_od_total_preserved():
    inst = load_instance(ROOT / "instances" / "anaheim.json")
    od = load_od(ANAHEIM / "Anaheim_trips.tntp", inst.network)
    assert sum(od.values()) == pytest.approx(104694.4, abs=1e-6)
    vertices = set(inst.network.node_ids)
    assert all(o in vertices and d in vertices and o != d for o, d in od)
    assert len(od) == 3158 and len({o for o, _ in od}) == 57


def test_anaheim_road_plan():
    inst = load_instance(ROOT / "instances" / "anaheim.json")
    roads = road_attributes(ANAHEIM / "Anaheim_net.tntp", inst.network)
    plan = road_plan(inst, 50 / 3.6, roads)
    e = inst.network.edge_by_id
    # arterial 5400 veh/h at 30 mph -> 3 lanes, 13.41 m/s; ramps 1800 -> 1 lane; freeways 7200 at 55 mph -> 4
    assert set(plan.lanes) == {1, 3, 4, 5}
    assert max(plan.speed) == pytest.approx(55 * 0.44704, rel=1e-3)
    k = e["39-266"]
    assert plan.lanes[k] == 3 and plan.speed[k] == pytest.approx(30 * 0.44704, rel=1e-3) and plan.priority[k] == 1
    assert len(plan.signalised) == 119 and all(len(inst.network.in_edges[n]) >= 3 for n in plan.signalised)
    # Sioux-style (no road attributes): every vertex signalised, the instance's lanes
    flat = road_plan(inst, 50 / 3.6, None)
    assert flat.signalised == frozenset(inst.network.node_ids) and flat.rule is None


@pytest.mark.parametrize("links,zones,match", [
    ([TntpLink(1, 2, 1.0, 1.0, 1.0)], "2", "joins two zones"),
    ([TntpLink(1, 9, 1.0, 1.0, 1.0)], "2", "node 9, which is not a vertex"),
    (LINKS, "x", "<NUMBER OF ZONES>: not a number"),
])
def test_bad_zone_file(tmp_path, links, zones, match):
    f = write_net(tmp_path, links, zones)
    with pytest.raises(ZoneError, match=match) as exc:
        read_zone_map(f, ROADS)
    assert str(f) in str(exc.value) and "\n" not in str(exc.value)


def test_zone_without_connector(tmp_path):
    z = zone_map_from_links(LINKS[3:6], 2, ROADS)     # zone 1 has no connector
    with pytest.raises(ZoneError, match="zone 1: has 5 trips to zone 2 .* no connector leaving it"):
        split_od({(1, 2): 5.0}, z, "t.tntp")


def test_bad_zone_file_cli_one_line(tmp_path):
    """Through the CLI: a zone file whose connector attaches to a foreign node is one line, exit 2."""
    folder = tmp_path / "city"
    folder.mkdir()
    write_net(folder, [TntpLink(1, 999, 1.0, 1.0, 1.0), TntpLink(999, 2, 1.0, 1.0, 1.0)])
    (folder / "Tiny_trips.tntp").write_text("<NUMBER OF ZONES> 2\n<END OF METADATA>\nOrigin 1\n 2 : 5.0;\n")
    p = subprocess.run([sys.executable, "-m", "taopdp.simulation.cli", "build-network",
                        str(ROOT / "instances" / "anaheim.json"), "--trips", str(folder / "Tiny_trips.tntp"),
                        "--output", str(tmp_path / "net")], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "node 999" in lines[0], p.stderr
    assert isinstance(ZoneError("f", "x", "y"), TaopdpError)


# -- shipped Anaheim datasets ----------------------------------------------------------------------

GT_DIR = ROOT / "instances" / "groundtruth"
SHIPPED = {"anaheim-static-24h.npz": ("static", 24, 144), "anaheim-daily-24h.npz": ("daily", 24, 144)}


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_anaheim_dataset(name):
    import json
    import shlex

    import numpy as np

    from taopdp.simulation.dataset import load_ground_truth, network_hash
    from taopdp.simulation.runner import RunConfig

    path = GT_DIR / name
    if not path.is_file():
        pytest.skip(f"{path} not generated yet (instances/groundtruth/generate.sh)")
    inst = load_instance(ROOT / "instances" / "anaheim.json")
    demand, hours, T = SHIPPED[name]
    gt = load_ground_truth(path, inst)
    m = gt.metadata
    assert m["complete"] and gt.n_intervals == T and gt.start == 3600.0 and m["demand"] == demand
    assert m["network_hash"] == network_hash(inst.network) and m["hours"] == hours
    assert np.isfinite(gt.flow).all() and (gt.flow >= 0).all() and not m["jammed"]
    assert m["od_trips_per_hour_scale1"] == pytest.approx(104694.4)
    assert "round(capacity / 1800)" in m["sumo_network"]["signal_split"]
    argv = shlex.split(m["command"])
    opts = dict(zip(argv[4::2], argv[5::2], strict=False))
    assert Path(ROOT / argv[3]).resolve() == (ROOT / "instances" / "anaheim.json").resolve()
    assert opts["--od-file"] == "taopdp/data/tntp/Anaheim/Anaheim_trips.tntp"
    assert Path(ROOT / opts["--output"]).resolve() == path.resolve()
    assert RunConfig(**m["config"]).command() == m["command"]
    prov = json.loads((GT_DIR / "PROVENANCE.json").read_text())
    assert prov[name]["command"] == m["command"]
