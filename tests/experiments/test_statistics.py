"""Confidence intervals and paired differences of taopdp.analysis.statistics against hand computation."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from taopdp.analysis.statistics import (
    ci_markdown,
    ci_table,
    main,
    paired_differences,
    paired_markdown,
    t_interval,
)

T_2 = 4.302652729911275  # t_{2, 0.975}
T_3 = 3.182446305284263  # t_{3, 0.975}


def _table() -> pd.DataFrame:
    rows = [
        # A at 0 %: 1, 2, 3 on s0..s2;  B at 0 %: 2, 2, 5 on s0..s2 and 9 on s3 (no partner in A)
        ("s2", "A", 0, 3.0), ("s0", "A", 0, 1.0), ("s1", "A", 0, 2.0),
        ("s1", "B", 0, 2.0), ("s3", "B", 0, 9.0), ("s0", "B", 0, 2.0), ("s2", "B", 0, 5.0),
        # 50 %: two seeds per scenario
        ("s0", "A", 50, 4.0), ("s0", "B", 50, 4.5),
        ("s1", "A", 50, 6.0), ("s1", "B", 50, 6.5),
    ]
    df = pd.DataFrame(rows, columns=["scenario", "policy", "coverage_pct", "mae"])
    df["seed"] = [0] * 7 + [0, 0, 1, 1]
    df["backend"] = "enum"
    return df


def test_t_interval_by_hand():
    mean, half, n = t_interval([1.0, 2.0, 3.0])
    assert (mean, n) == (2.0, 3) and half == pytest.approx(T_2 * 1.0 / math.sqrt(3))
    assert math.isnan(t_interval([4.0])[1]) and t_interval([])[2] == 0


def test_ci_table_by_hand():
    ci = ci_table(_table()).set_index(["policy", "coverage_pct"])
    a0 = ci.loc[("A", 0.0)]
    assert a0["n"] == 3 and a0["mean"] == 2.0 and a0["sd"] == pytest.approx(1.0)
    assert a0["lo"] == pytest.approx(2.0 - T_2 / math.sqrt(3))
    b0 = ci.loc[("B", 0.0)]  # 2, 9, 2, 5: mean 4.5, s^2 = (6.25 + 20.25 + 6.25 + 0.25) / 3 = 11
    assert b0["n"] == 4 and b0["mean"] == 4.5
    assert b0["half"] == pytest.approx(T_3 * math.sqrt(11.0) / 2.0)
    md = ci_markdown(ci_table(_table()))
    assert "| 0% Coverage | **2.000 ± 2.484 (3)** |" in md


def test_paired_differences_by_hand():
    p = paired_differences(_table()).set_index("coverage_pct")
    r = p.loc[0.0]
    # matched on scenario: A - B = 1-2, 2-2, 3-5 = -1, 0, -2 (s3 has no A run)
    assert (r["a"], r["b"], r["n"]) == ("A", "B", 3)
    assert r["mean_diff"] == pytest.approx(-1.0)
    assert r["half"] == pytest.approx(T_2 / math.sqrt(3))  # s of (-1, 0, -2) is 1
    assert r["mean_b"] == pytest.approx(3.0) and r["rel_pct"] == pytest.approx(-100.0 / 3)
    assert not r["significant"]  # -1 ± 2.48 contains 0
    s = p.loc[50.0]  # pairs by (scenario, seed): -0.5 twice, sd 0 -> a zero-width interval
    assert s["n"] == 2 and s["mean_diff"] == pytest.approx(-0.5) and s["half"] == pytest.approx(0.0)
    assert s["significant"]
    assert "| 0% Coverage | A | B | 3 | -1.000 | [-3.484, 1.484] | -33.3 % | no |" in paired_markdown(
        paired_differences(_table()))


def test_command(tmp_path, capsys):
    _table().to_csv(tmp_path / "results.csv", index=False)
    assert main([str(tmp_path)]) == 0
    assert (tmp_path / "paired.csv").read_text().startswith("coverage_pct,a,b,n,mean_diff")
    assert "± " in (tmp_path / "table-ci.md").read_text()
    assert main([str(tmp_path / "nowhere")]) == 2
    assert capsys.readouterr().err.startswith("error: ")
