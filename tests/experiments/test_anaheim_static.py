"""The second city's static study (issue 12): instance anaheim-gv-c1800 and experiments/anaheim-static.toml."""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import numpy as np

from taopdp import library
from taopdp.experiments.spec import load_spec
from taopdp.instance import load_instance
from taopdp.monitoring.driver import run_policy
from taopdp.monitoring.synthetic import synthetic_ground_truth

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "experiments" / "anaheim-static.toml"


def test_instance_is_the_first_two_lines_of_the_fleet_with_c_t_h():
    inst = library.load("anaheim-gv-c1800")
    fleet, base = library.load("anaheim-fleet10"), library.load("anaheim")
    sioux = library.load("sioux-gv-c1800")
    assert inst.network == base.network and inst.weights == base.weights
    assert len(inst.uavs) == 4 and inst.uavs == fleet.uavs[:4] and inst.gv_schedules == fleet.gv_schedules[:4]
    # T_h = budget = GV period = c = 1800 s, UAV speed as Sioux Falls (1000 m/min)
    assert inst.decay == 1800.0 and {u.budget for u in inst.uavs} == {1800.0}
    assert {g.period for g in inst.gv_schedules} == {1800.0}
    assert {u.speed for u in inst.uavs} == {u.speed for u in sioux.uavs}
    # two lines, each ridden by two UAVs in opposite directions from opposite stops (a b c d / c b a d)
    cycles = [g.cycle for g in inst.gv_schedules]
    for a, b in (cycles[0:2], cycles[2:4]):
        assert b == (a[2], a[1], a[0], a[3])
    assert set(cycles[0]) != set(cycles[2])
    # flight 0 flies each UAV from its first stop to its second
    assert [(u.start, u.end) for u in inst.uavs] == [(c[0], c[1]) for c in cycles]


def test_spec_is_the_static_study_on_anaheim():
    s = load_spec(SPEC)
    assert Path(s.instance).resolve() == (ROOT / "instances" / "anaheim-gv-c1800.json").resolve()
    assert load_instance(s.instance).decay == 1800.0
    assert s.policies[:4] == ("ours", "linear", "noinfo", "otop-rv")
    assert set(s.policies[4:]) == {"expected-error", "info-gain"}
    assert s.coverages == (0.0, 0.25, 0.5, 0.75, 1.0) and s.seeds == (0, 1, 2, 3, 4)
    assert s.backends == ("alns",)
    assert len(s.scenarios) >= 3
    # alns is seeded: every seed is its own run, also at 0 and 100 %; the new policies at 0 % only
    assert s.n_runs == len(s.runs()) == 3 * (4 * 5 * 5 + 2 * 5)
    assert {r.coverage for r in s.runs() if r.policy in ("expected-error", "info-gain")} == {0.0}
    # the windows do not overlap and the last one ends within the 12-h dataset
    starts = [sc.start for sc in s.scenarios]
    window = s.flights * 1800.0
    assert all(b - a >= window for a, b in pairwise(starts))
    assert starts[-1] + window <= 12 * 3600.0
    assert s.dataset.endswith("anaheim-static-12h.npz")
    assert Path(s.policy_params["expected-error"]["model"]).name == "error-model-anaheim-static.json"
    assert Path(s.policy_params["info-gain"]["curve"]).name == "info-curve-anaheim-static.json"


def test_one_flight_on_anaheim_with_the_study_backend():
    """The study's instance and backend fly: each UAV ends at its GV's next stop and observes edges."""
    inst = library.load("anaheim-gv-c1800")
    gt = synthetic_ground_truth(inst, n_intervals=6, seed=2)
    res = run_policy(inst, gt, "ours", flights=1, backend="alns")
    (rec,) = res.flights
    assert {u: route[-1] for u, route in rec.flown.items()} == {u.id: u.end for u in inst.uavs}
    assert len(rec.observed_edges) > 20 and res.observed.any()


def test_study_dataset_is_the_first_12_h_of_the_shipped_24_h_one():
    """The grid's input, anaheim-static-12h.npz, is the first 72 intervals of anaheim-static-24h.npz
    (the 24-h run resumed the 12-h one from the same state): the study's provenance is that file's."""
    folder = ROOT / "instances" / "groundtruth"
    part, full = np.load(folder / "anaheim-static-12h.npz"), np.load(folder / "anaheim-static-24h.npz")
    assert part["flow"].shape == (796, 72) and full["flow"].shape == (796, 144)
    assert np.array_equal(part["edge_ids"], full["edge_ids"])
    for name in ("flow", "density", "speed"):
        assert np.array_equal(part[name], full[name][:, :72], equal_nan=True), name
    assert part["start"] == full["start"] and part["interval"] == full["interval"]
