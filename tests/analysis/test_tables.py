"""The paper's Table II/III layout from a hand-made results table."""

from __future__ import annotations

import pandas as pd

from taopdp.analysis import tables


def _table():
    rows = []
    for pol, maes in {"otop-rv": (8.0, 4.0, 6.0, 2.0), "ours": (5.0, 3.0, 5.0, 4.0)}.items():
        for k, (cov, sc) in enumerate([(0, "a"), (0, "b"), (100, "a"), (100, "b")]):
            rows.append({"policy": pol, "coverage_pct": float(cov), "scenario": sc, "mae": maes[k],
                         "solver_time": 1.0, "wall_time": 2.0})
    return pd.DataFrame(rows)


def test_mae_table_is_the_mean_per_policy_and_coverage_in_paper_order():
    piv = tables.mae_table(_table())
    assert list(piv.columns) == ["ours", "otop-rv"]  # the paper's column order
    assert piv.loc[0.0, "ours"] == 4.0 and piv.loc[0.0, "otop-rv"] == 6.0
    assert piv.loc[100.0, "ours"] == 4.5 and piv.loc[100.0, "otop-rv"] == 4.0
    md = tables.table_markdown(piv, "T")
    assert "| Conditions | Our Model | OTOP-RV |" in md
    assert "| 0% Coverage | **4.000** | 6.000 |" in md
    assert "| 100% Coverage | 4.500 | **4.000** |" in md
    csv = tables.table_csv(piv).splitlines()
    assert csv[0] == "condition,Our Model,OTOP-RV" and csv[1] == "0% Coverage,4.0000,6.0000"


def test_comparison_with_the_paper():
    piv = tables.mae_table(_table())
    paper = tables.paper_frame({"ours": [4.908, 4.123], "otop-rv": [7.729, 3.275]}, [0.0, 100.0])
    md = tables.comparison_markdown(piv, paper)
    assert "| 0% Coverage | 4.000 (4.908) | 6.000 (7.729) | Our Model | Our Model |" in md
    assert "| 100% Coverage | 4.500 (4.123) | 4.000 (3.275) | OTOP-RV | OTOP-RV |" in md
    assert "100% Coverage,OTOP-RV,4.0000,3.2750,0.7250" in tables.comparison_csv(piv, paper)


def test_summary_counts_runs():
    s = tables.summary(_table())
    row = s[(s["policy"] == "ours") & (s["coverage_pct"] == 0.0)].iloc[0]
    assert row["runs"] == 2 and row["mae_min"] == 3.0 and row["mae_max"] == 5.0
    assert list(s["policy"].astype(str))[:2] == ["ours", "ours"]
