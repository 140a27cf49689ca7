"""The paper's Table II / Table III layout from a tidy results table: mean MAE per policy × coverage.

Rows are the coverage conditions (``0% Coverage`` …), columns the policies in the paper's order
(Our Model, Linear Info, No Info, OTOP-RV); the best value of a row is bold in the Markdown. The
mean runs over every scenario, seed and backend of the cell.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import pandas as pd

POLICY_LABELS = {"ours": "Our Model", "linear": "Linear Info", "noinfo": "No Info", "otop-rv": "OTOP-RV",
                 "linear-d2": "Linear Info (D²)", "expected-error": "Expected Error",
                 "info-gain": "Info Gain"}
POLICY_ORDER = ("ours", "linear", "noinfo", "otop-rv", "linear-d2", "expected-error", "info-gain")


def order_policies(policies) -> list[str]:
    """Distinct policies in the paper's order (ours, linear, noinfo, otop-rv), then the variants
    (linear-d2, expected-error, info-gain), others after."""
    ps = list(dict.fromkeys(policies))
    return [p for p in POLICY_ORDER if p in ps] + [p for p in ps if p not in POLICY_ORDER]


def label(policy: str) -> str:
    return POLICY_LABELS.get(policy, policy)


def coverage_label(pct: float) -> str:
    return f"{pct:g}% Coverage"


def mae_table(table: pd.DataFrame, value: str = "mae") -> pd.DataFrame:
    """Mean of ``value`` per coverage (rows, percent) × policy (columns, paper order)."""
    if table.empty:
        return pd.DataFrame()
    piv = table.pivot_table(index="coverage_pct", columns="policy", values=value, aggfunc="mean")
    return piv[order_policies(piv.columns)].sort_index()


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per policy × coverage: runs, mean/std/min/max MAE, mean solver and wall time."""
    g = table.groupby(["policy", "coverage_pct"], sort=False)
    out = g.agg(runs=("mae", "size"), mae_mean=("mae", "mean"), mae_std=("mae", "std"),
                mae_min=("mae", "min"), mae_max=("mae", "max"), solver_time_mean=("solver_time", "mean"),
                wall_time_mean=("wall_time", "mean")).reset_index()
    out["policy"] = pd.Categorical(out["policy"], order_policies(out["policy"]), ordered=True)
    return out.sort_values(["policy", "coverage_pct"]).reset_index(drop=True)


def table_csv(piv: pd.DataFrame) -> str:
    """CSV of :func:`mae_table`: ``condition,Our Model,…`` with 4 decimals."""
    lines = ["condition," + ",".join(label(p) for p in piv.columns)]
    for pct, row in piv.iterrows():
        lines.append(coverage_label(pct) + "," + ",".join("" if math.isnan(v) else f"{v:.4f}" for v in row))
    return "\n".join(lines) + "\n"


def table_markdown(piv: pd.DataFrame, title: str = "", digits: int = 3) -> str:
    """Markdown of :func:`mae_table`, the best (lowest) value of each row in bold."""
    cols = list(piv.columns)
    out = [f"**{title}**", ""] if title else []
    out.append("| Conditions | " + " | ".join(label(p) for p in cols) + " |")
    out.append("|---|" + "---|" * len(cols))
    for pct, row in piv.iterrows():
        best = row.min(skipna=True)
        cells = []
        for v in row:
            s = "—" if math.isnan(v) else f"{v:.{digits}f}"
            cells.append(f"**{s}**" if not math.isnan(v) and v == best else s)
        out.append(f"| {coverage_label(pct)} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def paper_frame(paper: Mapping[str, Sequence[float]], coverages_pct: Sequence[float]) -> pd.DataFrame:
    """The paper's values (``{policy: [MAE per coverage]}``) laid out like :func:`mae_table`."""
    df = pd.DataFrame({p: list(v) for p, v in paper.items()}, index=pd.Index(list(coverages_pct),
                                                                            name="coverage_pct"))
    return df[order_policies(df.columns)]


def comparison_markdown(piv: pd.DataFrame, paper: pd.DataFrame, title: str = "") -> str:
    """Each cell ``here (paper)``; then the rank of each policy per row, here and in the paper."""
    cols = [p for p in piv.columns if p in paper.columns]
    out = [f"**{title}**", ""] if title else []
    out.append("| Conditions | " + " | ".join(f"{label(p)} here (paper)" for p in cols)
               + " | best here | best in paper |")
    out.append("|---|" + "---|" * (len(cols) + 2))
    for pct in piv.index:
        here = piv.loc[pct, cols]
        ref = paper.loc[pct, cols] if pct in paper.index else pd.Series(float("nan"), index=cols)
        # a cell the paper does not give (a coverage outside its table) is compared with nothing
        cells = [f"{h:.3f} ({r:.3f})" if pd.notna(r) else f"{h:.3f} (—)" for h, r in zip(here, ref, strict=True)]
        bh = label(here.idxmin()) if here.notna().any() else "—"
        bp = label(ref.idxmin()) if ref.notna().any() else "—"
        out.append(f"| {coverage_label(pct)} | " + " | ".join(cells) + f" | {bh} | {bp} |")
    return "\n".join(out) + "\n"


def comparison_csv(piv: pd.DataFrame, paper: pd.DataFrame) -> str:
    lines = ["condition,policy,mae_here,mae_paper,difference"]
    for pct in piv.index:
        for p in piv.columns:
            h = piv.loc[pct, p]
            r = paper.loc[pct, p] if (p in paper.columns and pct in paper.index) else float("nan")
            if pd.isna(r):  # not in the paper's table: empty cells, not "nan"
                lines.append(f"{coverage_label(pct)},{label(p)},{h:.4f},,")
            else:
                lines.append(f"{coverage_label(pct)},{label(p)},{h:.4f},{r:.4f},{h - r:.4f}")
    return "\n".join(lines) + "\n"
