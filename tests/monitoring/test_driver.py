"""Algorithm 2 driver on Sioux Falls (instances/sioux-gv.json) with the exact ``enum`` backend."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

from taopdp.formulations.base import walk
from taopdp.monitoring.driver import run_policy
from taopdp.monitoring.errors import CheckpointError, DatasetError, PolicyError, RunError, ScenarioError
from taopdp.monitoring.outputs import write_outputs
from taopdp.monitoring.rerouting import RendezvousChange, cut_route
from taopdp.monitoring.scenario import ExternalObservation, load_scenario
from taopdp.monitoring.setup import coverage_mask
from taopdp.plan import Route

SCENARIOS = Path(__file__).resolve().parents[2] / "instances" / "scenarios"
SIOUX_GV = SCENARIOS.parent / "sioux-gv.json"


def _pairs(net, vertices):
    return {net.pair_id[net.edge_index(a, b)] for a, b in pairwise(vertices)}


def _recorded(ck):
    """Flight records in a checkpoint file (the first line is the header)."""
    return len(ck.read_text().splitlines()) - 1


def _uniform_gt(instance, make_gt, flow=10.0, n=12):
    # flow ≤ 15 everywhere: every demand level is 3, observed or not — "all edges equal weights"
    return make_gt([e.id for e in instance.network.edges], np.full((instance.network.n_edges, n), flow))


def test_paper_two_flight_example(sioux_gv, make_gt):
    net = sioux_gv.network
    res = run_policy(sioux_gv, _uniform_gt(sioux_gv, make_gt), "ours", flights=2, backend="enum")
    f1, f2 = res.flights
    # GV rendezvous: UAV 1 4 → 22 → 6, UAV 2 22 → 4 → 24
    assert [(u["start"], u["end"]) for u in f1.uavs] == [(4, 22), (22, 4)]
    assert [(u["start"], u["end"]) for u in f2.uavs] == [(22, 6), (4, 24)]
    assert f1.weights == [3.0] * net.n_edges  # Step 0: equal weights
    seen = set().union(*(_pairs(net, v) for v in f1.plan.values()))
    w2 = np.array(f2.weights)
    visited = np.array([net.pair_id[k] in seen for k in range(net.n_edges)])
    # every pair flown in flight 1 is worth less in flight 2 than every pair not flown
    assert w2[visited].max() < w2[~visited].min()
    # on the plans: no UAV flies back over the pair by which it reached its rendezvous, and the
    # flight-2 plan revisits no more flight-1 pairs than the plan for unchanged (equal) weights
    for uid, vs in f1.plan.items():
        last = net.pair_id[net.edge_index(vs[-2], vs[-1])]
        assert last not in _pairs(net, f2.plan[uid])
    flat = run_policy(sioux_gv, _uniform_gt(sioux_gv, make_gt), "noinfo", flights=2, backend="enum")
    revisits = lambda r: len(set().union(*(_pairs(net, v) for v in r.flights[1].plan.values())) & seen)  # noqa: E731
    assert revisits(res) <= revisits(flat)


def test_revisit_information_spreads_the_routes(sioux_gv, sioux_gt):
    """Over 20 flights, ours and linear revisit the previous flight's pairs less often than No Info."""
    net = sioux_gv.network

    def revisit_share(policy):
        r = run_policy(sioux_gv, sioux_gt, policy, flights=20, backend="enum")
        ps = [set().union(*(_pairs(net, v) for v in f.plan.values())) for f in r.flights]
        return np.mean([len(ps[i] & ps[i - 1]) / len(ps[i]) for i in range(1, len(ps))])

    noinfo = revisit_share("noinfo")
    assert revisit_share("ours") < noinfo
    assert revisit_share("linear") < noinfo


def test_same_seed_same_run_and_seeded_coverage(sioux_gv, sioux_gt):
    a = run_policy(sioux_gv, sioux_gt, "ours", flights=4, coverage=0.5, seed=3, backend="enum")
    b = run_policy(sioux_gv, sioux_gt, "ours", flights=4, coverage=0.5, seed=3, backend="enum")
    assert a.comparable() == b.comparable()
    c = run_policy(sioux_gv, sioux_gt, "ours", flights=4, coverage=0.5, seed=4, backend="enum")
    assert c.config["covered_edges"] != a.config["covered_edges"]
    assert len(a.config["covered_edges"]) == 38
    m25, m50, m75 = (coverage_mask(76, c, 3) for c in (0.25, 0.5, 0.75))
    assert m25.sum() == 19 and m75.sum() == 57 and np.all(m50[m25]) and np.all(m75[m50])


@pytest.mark.parametrize("policy", ["ours", "otop-rv"])
def test_resume_after_interruption_equals_uninterrupted(sioux_gv, sioux_gt, tmp_path, policy):
    ev = [RendezvousChange(4 * 1800.0 + 300.0, "uav2", 20)]  # a split flight inside the run
    kw = dict(flights=6, coverage=0.25, seed=1, backend="enum", events=ev)
    full = run_policy(sioux_gv, sioux_gt, policy, **kw)
    ck = tmp_path / "run.checkpoint.jsonl"

    def interrupt(rec, legs_done):
        if rec.index == 2:
            raise KeyboardInterrupt  # Ctrl-C after flight 3

    with pytest.raises(KeyboardInterrupt):
        run_policy(sioux_gv, sioux_gt, policy, **kw, checkpoint=ck, on_flight=interrupt)
    assert _recorded(ck) == 3
    resumed = run_policy(sioux_gv, sioux_gt, policy, **kw, checkpoint=ck)
    assert resumed.replayed == 3 and _recorded(ck) == 7  # the replayed records are not written again
    assert resumed.comparable() == full.comparable()
    assert len(resumed.flights) == 7
    with pytest.raises(CheckpointError, match="different run"):
        run_policy(sioux_gv, sioux_gt, policy, **{**kw, "coverage": 0.5}, checkpoint=ck)


def test_torn_last_checkpoint_line_is_dropped(sioux_gv, sioux_gt, tmp_path):
    """A crash while appending flight 3 leaves half a line: resuming replays 2 flights, redoes the third."""
    kw = dict(flights=4, coverage=0.25, seed=1, backend="enum")
    full = run_policy(sioux_gv, sioux_gt, "ours", **kw)
    ck = tmp_path / "run.checkpoint.jsonl"

    def interrupt(rec, legs_done):
        if rec.index == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_policy(sioux_gv, sioux_gt, "ours", **kw, checkpoint=ck, on_flight=interrupt)
    data = ck.read_bytes()
    last = data[:-1].rfind(b"\n") + 1
    ck.write_bytes(data[: last + (len(data) - last) // 2])  # the third record, torn
    resumed = run_policy(sioux_gv, sioux_gt, "ours", **kw, checkpoint=ck)
    assert resumed.replayed == 2 and resumed.comparable() == full.comparable()
    assert _recorded(ck) == 4 and all(json.loads(x) for x in ck.read_text().splitlines())


def test_checkpoint_grows_by_appending(sioux_gv, sioux_gt, tmp_path):
    """Each flight appends one line; what was written before is never rewritten."""
    ck = tmp_path / "run.checkpoint.jsonl"
    seen: list[bytes] = []
    run_policy(sioux_gv, sioux_gt, "ours", flights=4, backend="enum", checkpoint=ck,
               on_flight=lambda rec, legs: seen.append(ck.read_bytes()))
    assert [s.count(b"\n") for s in seen] == [2, 3, 4, 5]
    assert all(b.startswith(a) for a, b in pairwise(seen))
    assert json.loads(seen[0].splitlines()[0])["format"] == "taopdp-run-checkpoint"


KILL_SCRIPT = """
import os, signal, sys
from taopdp.instance import load_instance
from taopdp.monitoring.driver import run_policy
from taopdp.monitoring.synthetic import synthetic_ground_truth
inst = load_instance(sys.argv[1])
gt = synthetic_ground_truth(inst, n_intervals=150, seed=7)
def kill(rec, legs_done):
    if rec.index == int(sys.argv[3]):
        os.kill(os.getpid(), signal.SIGKILL)
run_policy(inst, gt, "ours", flights=5, seed=2, backend="enum", checkpoint=sys.argv[2], on_flight=kill)
"""


def test_killed_process_resumes(sioux_gv, sioux_gt, tmp_path):
    """SIGKILL after flight 2 (no cleanup at all), then resume in this process."""
    ck = tmp_path / "kill.checkpoint.jsonl"
    proc = subprocess.run([sys.executable, "-c", KILL_SCRIPT, str(SIOUX_GV), str(ck), "1"], timeout=120)
    assert proc.returncode == -signal.SIGKILL
    assert _recorded(ck) == 2
    resumed = run_policy(sioux_gv, sioux_gt, "ours", flights=5, seed=2, backend="enum", checkpoint=ck)
    full = run_policy(sioux_gv, sioux_gt, "ours", flights=5, seed=2, backend="enum")
    assert resumed.replayed == 2 and resumed.comparable() == full.comparable()


def _check_replan(inst, res, ev):
    a, b = res.flights[0], res.flights[1]
    assert a.end_time == ev.time and b.start_time == ev.time and a.event == ev.to_dict()
    uavs = {u.id: u for u in inst.uavs}
    for u in b.uavs:
        vs, flown = a.plan[u["id"]], a.flown[u["id"]]
        wk = walk(inst, uavs[u["id"]], Route(u["id"], tuple(vs)))
        cut = cut_route(tuple(vs), wk.arrival, 0.0, ev.time)
        # re-planned from the vertex each UAV reaches next, at that time, with the remaining budget
        assert u["start"] == cut.restart == flown[-1] and tuple(flown) == cut.flown
        assert u["depart"] == pytest.approx(cut.restart_time) and cut.restart_time >= ev.time
        assert u["budget"] == pytest.approx(1800.0 - cut.restart_time)
        route = b.plan[u["id"]]
        assert route[0] == u["start"]
        t = walk(inst, uavs[u["id"]], Route(u["id"], tuple(route))).flight_time
        assert t <= u["budget"] * (1 + 1e-6)
        assert u["depart"] + t <= 1800.0 + 1e-6
    ends = {u["id"]: u["end"] for u in b.uavs}
    assert ends[ev.uav] == ev.vertex and b.plan[ev.uav][-1] == ev.vertex
    return ends


def test_paper_rerouting_scenario(sioux_gt):
    sc = load_scenario(SCENARIOS / "paper-rerouting.json")
    assert sc.events == (RendezvousChange(1200.0, "uav1", 21),)
    res = run_policy(sc.instance, sioux_gt, "ours", flights=2, backend="enum", events=sc.events)
    assert len(res.flights) == 3 and [(f.leg, f.segment) for f in res.flights] == [(0, 0), (0, 1), (1, 0)]
    ends = _check_replan(sc.instance, res, sc.events[0])
    assert ends == {"uav1": 21, "uav2": 4}  # UAV 2 keeps its rendezvous
    nxt = {u["id"]: (u["start"], u["end"]) for u in res.flights[2].uavs}
    assert nxt == {"uav1": (21, 6), "uav2": (4, 24)}  # then the GV schedule again


def test_rerouting_mid_edge(sioux_gv, sioux_gt):
    ev = RendezvousChange(333.0, "uav1", 21)  # both UAVs are in the middle of an edge
    res = run_policy(sioux_gv, sioux_gt, "ours", flights=1, backend="enum", events=[ev])
    _check_replan(sioux_gv, res, ev)
    assert all(u["depart"] > ev.time for u in res.flights[1].uavs)
    # the flown part counts as a flight: its edges are observed and their revisit interval restarts
    a = res.flights[0]
    assert set(a.observed_edges) >= {f"{x}-{y}" for vs in a.flown.values() for x, y in pairwise(vs)}


def test_unreachable_rendezvous_is_a_run_error(sioux_gv, sioux_gt):
    with pytest.raises(RunError, match="no plan"):
        run_policy(
            sioux_gv,
            sioux_gt,
            "ours",
            flights=1,
            backend="enum",
            events=[RendezvousChange(1790.0, "uav1", 1)],
        )


def test_fixed_sensors_and_external_observations(sioux_gv, sioux_gt):
    net = sioux_gv.network
    fixed = ["10-15", "15-10"]
    obs = [ExternalObservation("3-12", 900.0)]
    res = run_policy(
        sioux_gv, sioux_gt, "ours", flights=3, backend="enum", fixed_sensors=fixed, observations=obs
    )
    rows = [net.edge_by_id[e] for e in fixed]
    k = net.edge_by_id["3-12"]
    for f in res.flights:
        assert all(f.weights[r] == 0.0 for r in rows)
    assert np.all(res.observed[rows]) and np.all(res.estimate[rows] == res.truth[rows])
    assert res.mae_edge[rows].tolist() == [0.0, 0.0]
    assert res.observed[k, 1]  # 900 s lies in interval 1
    assert "3-12" in res.flights[0].observed_edges
    flown = set().union(*(_pairs(net, v) for v in res.flights[0].plan.values()))
    assert net.pair_id[k] not in flown  # only the other sensor saw it
    # marked visited at 900 s: v = 1800 − 900 = 900 s → eq. 14 factor (1.1531 ln 326.15 − 4.6229)/2
    d = res.flights[1].weights[k] / ((1.1531 * np.log(900 - 573.8506) - 4.6229) / 2)
    assert d in (3.0, 4.0, 5.0, 6.0)
    with pytest.raises(ScenarioError):
        run_policy(sioux_gv, sioux_gt, "ours", flights=1, backend="enum", fixed_sensors=["99-98"])


def test_otop_rv_static_weights(sioux_gv, sioux_gt):
    res = run_policy(sioux_gv, sioux_gt, "otop-rv", flights=3, coverage=0.5, seed=2, backend="enum")
    assert res.config["formulation"] == "otop-rv"
    assert res.flights[0].weights == res.flights[1].weights == res.flights[2].weights
    assert set(res.flights[0].weights) <= {3.0, 4.0, 5.0, 6.0}


def test_user_errors(sioux_gv, sioux_gt):
    with pytest.raises(PolicyError, match="unknown policy"):
        run_policy(sioux_gv, sioux_gt, "best", flights=1)
    with pytest.raises(DatasetError, match="lower --flights"):
        run_policy(sioux_gv, sioux_gt, "ours", flights=60, backend="enum")
    with pytest.raises(DatasetError, match="coverage"):
        run_policy(sioux_gv, sioux_gt, "ours", flights=1, coverage=50, backend="enum")
    with pytest.raises(ScenarioError, match="strictly inside"):
        run_policy(
            sioux_gv,
            sioux_gt,
            "ours",
            flights=2,
            backend="enum",
            events=[RendezvousChange(1800.0, "uav1", 21)],
        )


def test_outputs(sioux_gv, sioux_gt, tmp_path):
    res = run_policy(sioux_gv, sioux_gt, "linear", flights=3, backend="enum")
    paths = write_outputs(res, tmp_path / "run.json")
    data = json.loads(paths["json"].read_text())
    assert data["format"] == "taopdp-run" and len(data["flights"]) == 3
    f0 = data["flights"][0]
    assert {"plan", "objective", "solver", "weights", "uavs", "flown"} <= set(f0)
    assert f0["solver"]["termination"] == "optimal" and len(f0["weights"]) == 76
    assert data["summary"]["mae"] == pytest.approx(res.mae)
    assert len(paths["mae_interval"].read_text().splitlines()) == 1 + 9
    assert len(paths["mae_edge"].read_text().splitlines()) == 1 + 76
    assert "MAE=" in res.summary_line()
