"""Spec files: the shipped paper grids, validation, CLI overrides."""

from __future__ import annotations

from pathlib import Path

import pytest

from taopdp.experiments.spec import (
    SpecError,
    load_spec,
    parse_percentages,
    scenario_starts,
    spec_from_dict,
)
from taopdp.instance import load_instance

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def test_static_spec_is_the_paper_grid():
    s = load_spec(EXPERIMENTS / "static.toml")
    paper4 = ("ours", "linear", "noinfo", "otop-rv")
    assert s.policies[:4] == paper4 and set(s.policies[4:]) == {"linear-d2", "expected-error", "info-gain"}
    assert s.coverages == (0.0, 0.25, 0.5, 0.75, 1.0) and s.backends == ("enum",)
    assert s.seeds == (0, 1, 2, 3, 4)  # five coverage subsets (issue 11)
    # one run per scenario at 0 and 100 % (the subset does not depend on the seed), five otherwise;
    # linear-d2 and info-gain at 0 and 100 % only
    assert s.n_runs == 6 * (5 * (1 + 5 + 5 + 5 + 1) + 2 * 2) == len(s.runs())
    assert {(r.coverage, r.seed) for r in s.runs() if r.coverage in (0.0, 1.0)} == {(0.0, 0), (1.0, 0)}
    assert {r.coverage for r in s.runs() if r.policy == "info-gain"} == {0.0, 1.0}
    starts = [sc.start for sc in s.scenarios]
    assert starts[:2] == [0.0, 54000.0]  # 900 min apart: the 10-h windows do not overlap
    assert starts[-1] + 20 * 1800 <= 100 * 3600  # the last scenario ends inside the 100-h dataset
    # the paper-reproduction default decay c = T_h = 1800 s (docs/ambiguities.md)
    assert Path(s.instance).resolve() == (EXPERIMENTS.parent / "instances" / "sioux-gv-c1800.json").resolve()
    assert load_instance(s.instance).decay == 1800.0
    assert Path(s.policy_params["expected-error"]["model"]).is_file()
    assert s.paper["ours"] == (4.908, 4.718, 4.490, 4.381, 4.123)
    assert s.paper["otop-rv"][-1] == 3.275


def test_c900_specs_are_the_printed_decay():
    for name, runs in (("static-c900", 27 * 4 * 5), ("daily-c900", 15 * 4 * 5)):
        s = load_spec(EXPERIMENTS / f"{name}.toml")
        assert s.name == name and s.n_runs == runs
        assert load_instance(s.instance).decay == 900.0


def test_daily_spec_is_the_paper_grid():
    s = load_spec(EXPERIMENTS / "daily.toml")
    assert s.n_runs == 6 * (5 * 17 + 2 * 2)
    starts = [sc.start for sc in s.scenarios]
    assert starts[1] == 8400.0 and starts[-1] + 20 * 1800 <= 24 * 3600
    assert s.dataset.endswith("sioux-daily-24h.npz")
    assert load_instance(s.instance).decay == 1800.0
    assert s.paper["ours"][0] == 5.014


def test_spec_validation(tmp_path):
    base = {"name": "x", "instance": "i.json", "dataset": "synthetic",
            "scenarios": {"count": 2, "spacing_min": 10}}
    assert spec_from_dict(base).n_runs == 8
    with pytest.raises(SpecError, match="unknown field 'polices'"):
        spec_from_dict(base | {"polices": ["ours"]})
    with pytest.raises(SpecError, match="percentages"):
        spec_from_dict(base | {"coverages": [0, 150]})
    with pytest.raises(SpecError, match="scenarios"):
        spec_from_dict({k: v for k, v in base.items() if k != "scenarios"})
    with pytest.raises(SpecError, match="one value per coverage"):
        spec_from_dict(base | {"coverages": [0, 50], "paper": {"ours": [1.0]}})
    with pytest.raises(SpecError, match="duplicates"):
        spec_from_dict(base | {"policies": ["ours", "ours"]})
    with pytest.raises(SpecError, match="policy_coverages.linear"):
        spec_from_dict(base | {"coverages": [0, 50], "policy_coverages": {"linear": [25]}})
    with pytest.raises(SpecError, match="policy_coverages.nope"):
        spec_from_dict(base | {"policy_coverages": {"nope": [0]}})
    two = spec_from_dict(base | {"coverages": [0, 50], "seeds": [0, 1], "policy_coverages": {"linear": [0]}})
    assert two.n_runs == len(two.runs()) == 2 * (3 * (1 + 2) + 1)
    s = spec_from_dict(base | {"scenarios": {"starts_min": [0, 30]}})
    assert [sc.start for sc in s.scenarios] == [0.0, 1800.0]
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [")
    with pytest.raises(SpecError, match="not valid TOML"):
        load_spec(bad)
    with pytest.raises(SpecError, match="not found"):
        load_spec(tmp_path / "missing.toml")


def test_parsers_and_overrides():
    assert parse_percentages("0,25%, 100") == (0.0, 0.25, 1.0)
    with pytest.raises(SpecError):
        parse_percentages("abc")
    sc = scenario_starts(3, 600.0, 60.0)
    assert [s.name for s in sc] == ["s00", "s01", "s02"] and sc[2].start == 1260.0
    s = load_spec(EXPERIMENTS / "static.toml").with_overrides(flights=2, policies=("ours",), seeds=None)
    assert s.flights == 2 and s.policies == ("ours",) and s.seeds == (0, 1, 2, 3, 4)


def test_smoke_spec_runs_on_synthetic_flows():
    s = load_spec(EXPERIMENTS / "smoke.toml")
    assert s.dataset.startswith("synthetic") and s.n_runs == 16


def test_curve_files_are_relative_to_the_spec_and_presets_stay(tmp_path):
    from taopdp.experiments.spec import load_spec

    base = """name = "c"\ninstance = "i.json"\ndataset = "synthetic"\n[scenarios]\nstarts_min = [0]\n"""
    (tmp_path / "a.toml").write_text(base + '[policy_params.ours]\ncurve = "cal/curve.json:exp"\n')
    (tmp_path / "b.toml").write_text(base + '[policy_params.ours]\ncurve = "linear"\n')
    assert load_spec(tmp_path / "a.toml").policy_params["ours"]["curve"] == f"{tmp_path}/cal/curve.json:exp"
    assert load_spec(tmp_path / "b.toml").policy_params["ours"]["curve"] == "linear"
