"""Figures of an experiment grid (matplotlib, Agg): the paper's bar chart, MAE per scenario, MAE per
edge and network MAE per flight (iteration)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from taopdp.analysis.tables import coverage_label, label, order_policies

COLORS = {"ours": "#d62728", "linear": "#1f77b4", "noinfo": "#2ca02c", "otop-rv": "#9467bd",
          "otop-rv-100": "#8c564b"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _color(p: str, k: int) -> str:
    return COLORS.get(p, f"C{k % 10}")


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=130, bbox_inches="tight")
    tmp.replace(path)
    _plt().close(fig)
    return path


def ci95(table: pd.DataFrame, value: str = "mae") -> pd.DataFrame:
    """Half-width of the 95 % confidence interval of the mean of ``value`` (normal approximation,
    1.96 · sd / √n over the runs of a cell), laid out like :func:`taopdp.analysis.tables.mae_table`;
    0 for a cell of one run."""
    g = table.groupby(["coverage_pct", "policy"])[value]
    half = (1.96 * g.std(ddof=1) / np.sqrt(g.count())).fillna(0.0)
    return half.unstack("policy").sort_index()


def plot_bar(piv: pd.DataFrame, path: Path, paper: pd.DataFrame | None = None, title: str = "",
             err: pd.DataFrame | None = None) -> Path:
    """Grouped bars: mean MAE per coverage condition and policy; paper values as black ticks;
    ``err`` (same layout, e.g. :func:`ci95`) as error bars."""
    plt = _plt()
    pols = list(piv.columns)
    x = np.arange(len(piv.index))
    width = 0.8 / max(1, len(pols))
    fig, ax = plt.subplots(figsize=(1.6 + 1.6 * len(x), 4.2))
    for k, p in enumerate(pols):
        xs = x - 0.4 + width * (k + 0.5)
        yerr = err[p].reindex(piv.index).to_numpy() if err is not None and p in err.columns else None
        bars = ax.bar(xs, piv[p].to_numpy(), width, label=label(p), color=_color(p, k), yerr=yerr,
                      error_kw={"elinewidth": 0.8, "capsize": 2, "ecolor": "0.2"})
        ax.bar_label(bars, fmt="%.2f", fontsize=7, padding=1)
        if paper is not None and p in paper.columns:
            ref = paper[p].reindex(piv.index).to_numpy()
            ax.scatter(xs, ref, marker="_", s=250, color="black", zorder=3,
                       label="paper" if k == 0 else None)
    ax.set_xticks(x, [coverage_label(c) for c in piv.index])
    ax.set_ylabel("average MAE (vehicles / 10 min)")
    ax.set_title((title or "Average MAE per model and historical coverage")
                 + ("\n(error bars: 95 % confidence interval of the mean over the runs)" if err is not None else ""),
                 fontsize=10)
    top = np.nanmax((piv + (err.reindex_like(piv).fillna(0) if err is not None else 0)).to_numpy()) if piv.size \
        else 1.0
    if paper is not None and paper.size:
        top = max(top, float(np.nanmax(paper.to_numpy())))
    ax.set_ylim(0, 1.12 * top)
    ax.legend(fontsize=8, ncol=min(5, len(pols) + 1), loc="upper center", bbox_to_anchor=(0.5, -0.09))
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, path)


def plot_scenarios(table: pd.DataFrame, path: Path, title: str = "") -> Path:
    """Network MAE per scenario (x: scenario start in hours), one panel per coverage."""
    plt = _plt()
    covs = sorted(table["coverage_pct"].unique())
    fig, axes = plt.subplots(len(covs), 1, figsize=(9, 2.4 * len(covs) + 0.6), squeeze=False, sharex=True,
                             layout="constrained")
    pols = order_policies(table["policy"])
    for ax, c in zip(axes[:, 0], covs, strict=True):
        sub = table[table["coverage_pct"] == c]
        for k, p in enumerate(pols):
            s = sub[sub["policy"] == p].groupby("start_h")["mae"].mean()
            ax.plot(s.index, s.to_numpy(), "o-", ms=3, lw=1.2, label=label(p), color=_color(p, k))
        ax.set_ylabel("MAE")
        ax.set_title(coverage_label(c), fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, ncol=len(pols))
    axes[-1, 0].set_xlabel("scenario start (h into the dataset)")
    fig.suptitle(title or "Network MAE per scenario (vehicles / 10 min)")
    return _save(fig, path)


def plot_edges(edge_df: pd.DataFrame, path: Path, title: str = "") -> Path:
    """Average MAE of each edge (mean over scenarios and seeds), one panel per coverage.

    ``edge_df`` is long: ``policy, coverage_pct, edge, mae``.
    """
    plt = _plt()
    covs = sorted(edge_df["coverage_pct"].unique())
    edges = list(dict.fromkeys(edge_df["edge"]))
    pos = {e: i for i, e in enumerate(edges)}
    fig, axes = plt.subplots(len(covs), 1, figsize=(max(9, 0.14 * len(edges)), 2.4 * len(covs) + 0.6),
                             squeeze=False, sharex=True, layout="constrained")
    pols = order_policies(edge_df["policy"])
    for ax, c in zip(axes[:, 0], covs, strict=True):
        sub = edge_df[edge_df["coverage_pct"] == c]
        for k, p in enumerate(pols):
            s = sub[sub["policy"] == p]
            ax.plot([pos[e] for e in s["edge"]], s["mae"].to_numpy(), "o-", ms=2, lw=0.9, label=label(p),
                    color=_color(p, k))
        ax.set_ylabel("MAE")
        ax.set_title(coverage_label(c), fontsize=9)
        ax.grid(alpha=0.3)
    step = max(1, len(edges) // 40)
    axes[-1, 0].set_xticks(range(0, len(edges), step), edges[::step], rotation=90, fontsize=6)
    axes[-1, 0].set_xlabel("edge")
    axes[0, 0].legend(fontsize=8, ncol=len(pols))
    fig.suptitle(title or "Average MAE per edge (vehicles / 10 min)")
    return _save(fig, path)


def plot_iterations(flight_df: pd.DataFrame, path: Path, coverage_pct: float = 0.0, title: str = "") -> Path:
    """Network MAE per flight (iteration), mean over scenarios; ``flight_df``: policy, coverage_pct,
    flight, mae, and optionally ``mae_sd`` (standard deviation over the runs, drawn as a band)."""
    plt = _plt()
    sub = flight_df[flight_df["coverage_pct"] == coverage_pct]
    fig, ax = plt.subplots(figsize=(7, 3.8))
    band = "mae_sd" in sub.columns and bool(sub["mae_sd"].fillna(0).gt(0).any())
    for k, p in enumerate(order_policies(sub["policy"])):
        s = sub[sub["policy"] == p]
        ax.plot(s["flight"] + 1, s["mae"], "o-", ms=3, label=label(p), color=_color(p, k))
        if band:
            sd = s["mae_sd"].fillna(0).to_numpy()
            ax.fill_between(s["flight"] + 1, s["mae"] - sd, s["mae"] + sd, color=_color(p, k), alpha=0.12, lw=0)
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("flight (iteration)")
    ax.set_ylabel("network MAE (vehicles / 10 min)")
    ax.set_title((title or f"Network MAE per flight, {coverage_label(coverage_pct)}")
                 + (" (band: ± 1 sd over the runs)" if band else ""), fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)
