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

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def test_static_spec_is_the_paper_grid():
    s = load_spec(EXPERIMENTS / "static.toml")
    assert s.n_runs == 27 * 4 * 5 == len(s.runs())
    assert s.flights == 20 and s.policies == ("ours", "linear", "noinfo", "otop-rv")
    assert s.coverages == (0.0, 0.25, 0.5, 0.75, 1.0) and s.backends == ("enum",)
    starts = [sc.start for sc in s.scenarios]
    assert starts[:3] == [0.0, 12000.0, 24000.0]  # 200 min apart
    assert starts[-1] + 20 * 1800 <= 100 * 3600  # the last scenario ends inside the 100-h dataset
    assert Path(s.instance).resolve() == (EXPERIMENTS.parent / "instances" / "sioux-gv.json").resolve()
    assert s.paper["ours"] == (4.908, 4.718, 4.490, 4.381, 4.123)
    assert s.paper["otop-rv"][-1] == 3.275


def test_daily_spec_is_the_paper_grid():
    s = load_spec(EXPERIMENTS / "daily.toml")
    assert s.n_runs == 15 * 4 * 5
    starts = [sc.start for sc in s.scenarios]
    assert starts[1] == 3000.0 and starts[-1] + 20 * 1800 <= 24 * 3600
    assert s.dataset.endswith("sioux-daily-24h.npz")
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
    assert s.flights == 2 and s.policies == ("ours",) and s.seeds == (0,)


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
