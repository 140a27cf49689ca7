"""Time limits per solve in an experiment spec: parsed, carried by each run, in its key, passed to
the backend."""

from __future__ import annotations

from pathlib import Path

import pytest

from taopdp.experiments.grid import execute_run, plan_runs
from taopdp.experiments.spec import RunSpec, SpecError, load_spec, spec_from_dict
from taopdp.instance import load_instance
from taopdp.monitoring.estimation import dataset_from_spec
from taopdp.plan import SolveOptions

ROOT = Path(__file__).resolve().parents[2]
BASE = {"name": "x", "instance": "i.json", "dataset": "synthetic", "policies": ["ours", "otop-rv"],
        "scenarios": {"count": 1, "spacing_min": 10}}


def test_spec_time_limits_reach_every_run():
    s = spec_from_dict(BASE | {"time_limit": 10, "policy_time_limits": {"otop-rv": 30}})
    assert s.time_limit_for("ours") == 10.0 and s.time_limit_for("otop-rv") == 30.0
    assert {(r.policy, r.time_limit) for r in s.runs()} == {("ours", 10.0), ("otop-rv", 30.0)}
    only = spec_from_dict(BASE | {"policy_time_limits": {"otop-rv": 2.5}})
    assert {(r.policy, r.time_limit) for r in only.runs()} == {("ours", None), ("otop-rv", 2.5)}
    assert all(r.time_limit is None for r in spec_from_dict(BASE).runs())


@pytest.mark.parametrize("extra, match", [
    ({"time_limit": 0}, "time_limit: expected seconds > 0, got 0"),
    ({"time_limit": -1.5}, "time_limit: expected seconds > 0"),
    ({"time_limit": "10"}, "time_limit: expected seconds > 0, got '10'"),
    ({"time_limit": True}, "time_limit: expected seconds > 0"),
    ({"policy_time_limits": {"otop-rv": float("inf")}}, "policy_time_limits.otop-rv: expected seconds > 0"),
    ({"policy_time_limits": {"linear": 5}}, "policy_time_limits.linear: not one of the grid's policies"),
    ({"policy_time_limits": 5}, "policy_time_limits: expected a table"),
])
def test_bad_time_limits_are_named(extra, match):
    with pytest.raises(SpecError, match=match):
        spec_from_dict(BASE | extra)


def test_toml_file_and_overrides(tmp_path):
    f = tmp_path / "g.toml"
    f.write_text('name = "g"\ninstance = "i.json"\ndataset = "synthetic"\npolicies = ["ours", "otop-rv"]\n'
                 'time_limit = 10\n[scenarios]\nstarts_min = [0]\n[policy_time_limits]\n"otop-rv" = 30\n')
    s = load_spec(f)
    assert (s.time_limit, s.policy_time_limits) == (10, {"otop-rv": 30})
    # a policy dropped by a flag drops its own limit; a new time limit replaces all of them
    assert s.with_overrides(policies=("ours",)).policy_time_limits == {}
    assert s.with_overrides(flights=2).policy_time_limits == {"otop-rv": 30}
    flag = s.with_overrides(time_limit=3.0)
    assert {r.time_limit for r in flag.runs()} == {3.0}
    bad = tmp_path / "bad.toml"
    bad.write_text(f.read_text().replace("time_limit = 10", "time_limit = -2"))
    with pytest.raises(SpecError, match=rf"{bad}: time_limit: expected seconds > 0, got -2"):
        load_spec(bad)


def test_run_key_holds_the_limit_only_when_set(grid_instance, grid_gt):
    run = RunSpec("s00", 0.0, "ours", 0.0, 0, "alns", 2)
    limited = [RunSpec("s00", 0.0, "ours", 0.0, 0, "alns", 2, time_limit=t) for t in (10.0, 30.0)]
    keys = plan_runs([run, *limited], grid_instance, grid_gt)
    assert len(set(keys)) == 3


def test_shipped_results_keep_their_run_keys():
    """A spec without time limits has the run keys of the grids run before the field existed:
    the 330 runs of the shipped Anaheim study (alns at its default limit) have the keys of its
    results table."""
    import pandas as pd

    spec = load_spec(ROOT / "experiments" / "anaheim-static.toml")
    shipped = set(pd.read_csv(ROOT / "results" / "anaheim-static" / "results.csv")["run_key"])
    inst = load_instance(spec.instance)
    keys = plan_runs(spec.runs(), inst, dataset_from_spec(spec.dataset, inst))
    assert len(keys) == 330 and set(keys) == shipped


def test_execute_run_passes_the_limit(monkeypatch, grid_instance, grid_gt):
    seen: list[SolveOptions | None] = []

    def fake_run_policy(instance, gt, policy, **kw):
        seen.append(kw["options"])
        raise _Stop

    import taopdp.monitoring.driver as driver

    monkeypatch.setattr(driver, "run_policy", fake_run_policy)
    for run, options in [(RunSpec("s", 0.0, "ours", 0.0, 3, "alns", 1, time_limit=7.5), None),
                         (RunSpec("s", 0.0, "ours", 0.0, 3, "alns", 1), None),
                         (RunSpec("s", 0.0, "ours", 0.0, 3, "alns", 1, time_limit=2.0),
                          SolveOptions(seed=9, gap=0.01))]:
        with pytest.raises(_Stop):
            execute_run(grid_instance, grid_gt, run, "k", options)
    assert seen == [SolveOptions(seed=3, threads=1, time_limit=7.5), None,
                    SolveOptions(seed=9, gap=0.01, time_limit=2.0)]


class _Stop(Exception):
    pass


def test_the_anaheim_10s_spec_is_the_study_at_10_s():
    full = load_spec(ROOT / "experiments" / "anaheim-static.toml")
    limited = load_spec(ROOT / "experiments" / "anaheim-static-10s.toml")
    assert {r.time_limit for r in limited.runs()} == {10.0}
    strip = [(r.scenario, r.start, r.policy, r.coverage, r.seed, r.backend, r.flights) for r in full.runs()]
    assert [(r.scenario, r.start, r.policy, r.coverage, r.seed, r.backend, r.flights) for r in limited.runs()] == strip
