"""Results of other settings are never overwritten (issue 9): a quick look with fewer flights,
scenarios or policies writes to ``results/NAME/SETTINGS-HASH``; the spec's own settings update
``results/NAME`` only when the results are identical (or with ``--force``); a subset of the
coverages compares only the paper's cells that exist; ``grid.json`` is strict JSON."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
from cli_helpers import strict_loads, taopdp

from taopdp.cli import EXIT_BAD_INPUT
from taopdp.experiments.outputs import settings_hash
from taopdp.experiments.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
SIOUX_GV = ROOT / "instances" / "sioux-gv.json"


@pytest.fixture
def spec(tmp_path, monkeypatch):
    """A tiny spec with a paper table, run from ``tmp_path`` (so its default output is
    ``tmp_path/results/g``)."""
    monkeypatch.chdir(tmp_path)
    f = tmp_path / "g.toml"
    f.write_text(f'name = "g"\ninstance = "{SIOUX_GV}"\ndataset = "synthetic:3:40"\nflights = 1\n'
                 'policies = ["ours", "noinfo"]\ncoverages = [0, 100]\n'
                 '[scenarios]\ncount = 2\nspacing_min = 60\n'
                 '[paper]\nours = [4.9, 4.1]\nnoinfo = [5.9, 3.9]\n')
    return f


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def test_other_settings_go_to_their_own_folder(spec, tmp_path, capsys):
    code, out, err = taopdp(["experiment", str(spec), "--serial", "--quiet", "--no-figures"], capsys)
    assert code == 0, err
    shipped = tmp_path / "results" / "g"
    before = _snapshot(shipped)
    # a quick look: fewer scenarios and policies -> a separate folder named by the settings
    code, out, err = taopdp(["experiment", str(spec), "--serial", "--quiet", "--no-figures", "--scenarios", "1",
                             "--policies", "ours"], capsys)
    assert code == 0, err
    variant = load_spec(spec).with_overrides(
        scenarios=load_spec(spec).scenarios[:1], policies=("ours",))
    h = settings_hash(variant)
    assert f"written to results/g/{h}" in out
    assert (shipped / h / "results.csv").is_file()
    assert _snapshot(shipped) == before                               # the reference is untouched
    # the same settings written explicitly over the reference: refused, nothing written
    code, out, err = taopdp(["experiment", str(spec), "--serial", "--quiet", "--no-figures", "--scenarios", "1",
                             "-o", str(shipped)], capsys)
    assert code == EXIT_BAD_INPUT and "other settings" in err and "--force" in err, err
    assert len(err.strip().splitlines()) == 1
    assert _snapshot(shipped) == before


def test_own_settings_update_only_identical_results(spec, tmp_path, capsys):
    args = ["experiment", str(spec), "--serial", "--quiet", "--no-figures"]
    assert taopdp(args, capsys)[0] == 0
    shipped = tmp_path / "results" / "g"
    assert taopdp(args, capsys)[0] == 0                               # identical results: updated
    # pretend the reference was computed differently (one MAE changed)
    t = pd.read_csv(shipped / "results.csv")
    t.loc[0, "mae"] += 1.0
    t.to_csv(shipped / "results.csv", index=False)
    before = _snapshot(shipped)
    code, _, err = taopdp(args, capsys)
    assert code == EXIT_BAD_INPUT and "differ" in err and "nothing was written" in err, err
    assert _snapshot(shipped) == before
    code, _, err = taopdp(args + ["--force"], capsys)
    assert code == 0, err
    assert pd.read_csv(shipped / "results.csv")["mae"][0] == pytest.approx(t["mae"][0] - 1.0)


def test_coverage_subset_compares_only_existing_cells(spec, tmp_path, capsys):
    out = tmp_path / "sub"
    code, _, err = taopdp(["experiment", str(spec), "--serial", "--quiet", "--no-figures", "--coverages", "0,50",
                           "-o", str(out)], capsys)
    assert code == 0, err
    md = (out / "table-vs-paper.md").read_text()
    assert "(4.900)" in md and "(—)" in md and "nan" not in md.lower()
    csv = (out / "table-vs-paper.csv").read_text()
    assert "nan" not in csv.lower()
    doc = strict_loads((out / "grid.json").read_text())
    assert doc["spec"]["paper"]["ours"] == [4.9, None]
    assert doc["settings_hash"] == settings_hash(load_spec(spec).with_overrides(
        coverages=(0.0, 0.5), paper={"ours": (4.9, float("nan")), "noinfo": (5.9, float("nan"))}))


def test_shipped_results_match_their_specs():
    """The hash of every shipped grid (from its grid.json) equals that of its spec file: a run with
    the spec's own settings is recognised as such."""
    for grid in sorted((ROOT / "results").glob("*/grid.json")):
        spec = ROOT / "experiments" / f"{grid.parent.name}.toml"
        if not spec.is_file():
            continue
        doc = json.loads(grid.read_text())
        assert settings_hash(doc["spec"]) == settings_hash(load_spec(spec)), grid


def _shipped_grid() -> tuple[Path, Path]:
    """A shipped grid with its spec whose runs take milliseconds (``enum`` backend, not e.g. the
    Anaheim study's ``alns`` at 2.75 s a flight)."""
    for grid in sorted((ROOT / "results").glob("*/grid.json")):
        spec = ROOT / "experiments" / f"{grid.parent.name}.toml"
        if spec.is_file() and load_spec(spec).backends == ("enum",):
            return grid.parent, spec
    pytest.skip("no shipped grid with its spec")


def test_shipped_results_not_touched_by_a_quick_look(tmp_path, capsys, monkeypatch):
    """``experiment experiments/static.toml --flights 2 --policies ours --scenarios 2`` (issue 9)
    writes to ``results/NAME/HASH``, never over the shipped ``results/NAME/*``."""
    folder, spec = _shipped_grid()
    monkeypatch.chdir(tmp_path)
    name = load_spec(spec).name
    shutil.copytree(folder, tmp_path / "results" / name)
    before = _snapshot(tmp_path / "results" / name)
    code, out, err = taopdp(["experiment", str(spec), "--flights", "2", "--policies", "ours", "--scenarios", "2",
                             "--coverages", "0", "--serial", "--quiet", "--no-figures"], capsys)
    assert code == 0, err
    assert _snapshot(tmp_path / "results" / name) == before
    assert f"written to results/{name}/" in out


def test_settings_hash_counts_what_decides_results(spec):
    g = load_spec(spec)
    h = settings_hash(g)
    assert settings_hash(g.with_overrides(name="other", description="x", paper={})) == h
    assert settings_hash(g.with_overrides(flights=2)) != h
    assert settings_hash(g.with_overrides(seeds=(0, 1))) != h
    if "policy_coverages" in g.__dataclass_fields__:                     # a field added later counts too
        assert settings_hash(g.with_overrides(policy_coverages={"noinfo": (0.0,)})) != h
