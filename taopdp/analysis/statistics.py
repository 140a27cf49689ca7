"""Tables II/III with statistics: mean ± 95 % t-interval per policy × coverage, and paired differences.

A grid's tidy table (``results.csv``: one row per run) holds one MAE per scenario × policy ×
coverage × seed × backend. Here:

* :func:`ci_table`: per policy × coverage, the mean MAE over the cell's runs (scenarios × seeds ×
  backends) with the Student-t confidence interval ``mean ± t_{n−1, (1+level)/2} · s / √n``
  (``s`` the sample standard deviation, ``ddof = 1``);
* :func:`paired_differences`: per coverage and pair of policies ``(a, b)``, the differences
  ``MAE_a − MAE_b`` of the runs that share scenario, seed and backend (the same ground truth
  window and the same coverage subset), their mean, t-interval and the relative difference
  ``mean(a − b) / mean(b)``. A pair is significant at ``level`` when the interval excludes 0.

The runs of one cell are treated as independent draws; scenarios 200 min apart on the static
dataset (50 min on the daily one, whose 10-h windows overlap) are not strictly independent, so
the intervals of the changing-demand study are optimistic.

``python -m taopdp.analysis.statistics RESULTS_DIR`` reads ``RESULTS_DIR/results.csv`` and writes
``table-ci.md``, ``table-ci.csv``, ``paired.md`` and ``paired.csv`` beside it.
"""

from __future__ import annotations

import argparse
import io
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from taopdp.analysis.tables import coverage_label, label, order_policies

#: Columns that identify the pairing of two runs of different policies.
PAIR_KEYS = ("scenario", "seed", "backend")


def t_interval(values: Sequence[float], level: float = 0.95) -> tuple[float, float, int]:
    """``(mean, half_width, n)`` of the two-sided Student-t interval of the mean.

    ``half_width = t_{n−1, (1 + level)/2} · s / √n`` with the sample standard deviation ``s``
    (``ddof = 1``); ``nan`` for ``n < 2`` (and ``mean`` ``nan`` for ``n = 0``).
    """
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return math.nan, math.nan, 0
    mean = float(x.mean())
    if n < 2:
        return mean, math.nan, n
    s = float(x.std(ddof=1))
    half = float(stats.t.ppf(0.5 + level / 2.0, n - 1)) * s / math.sqrt(n)
    return mean, half, n


def ci_table(table: pd.DataFrame, value: str = "mae", level: float = 0.95) -> pd.DataFrame:
    """Per policy × coverage: ``n, mean, sd, half, lo, hi`` of ``value`` (t-interval at ``level``)."""
    rows = []
    for (pol, cov), g in table.groupby(["policy", "coverage_pct"], sort=False):
        mean, half, n = t_interval(g[value], level)
        sd = float(np.std(g[value], ddof=1)) if n > 1 else math.nan
        rows.append({"policy": pol, "coverage_pct": float(cov), "n": n, "mean": mean, "sd": sd,
                     "half": half, "lo": mean - half, "hi": mean + half})
    out = pd.DataFrame(rows, columns=["policy", "coverage_pct", "n", "mean", "sd", "half", "lo", "hi"])
    if out.empty:
        return out
    order = {p: i for i, p in enumerate(order_policies(out["policy"]))}
    return out.sort_values(["coverage_pct", "policy"], key=lambda c: c.map(order) if c.name == "policy" else c,
                           kind="stable").reset_index(drop=True)


def paired_differences(table: pd.DataFrame, pairs: Sequence[tuple[str, str]] | None = None,
                       value: str = "mae", level: float = 0.95) -> pd.DataFrame:
    """Paired differences ``a − b`` per coverage, matched on scenario, seed and backend.

    ``pairs`` defaults to every ordered pair ``(a, b)`` with ``a`` before ``b`` in
    :func:`~taopdp.analysis.tables.order_policies`. Columns: ``coverage_pct, a, b, n,
    mean_diff, half, lo, hi, mean_b, rel_pct`` (``100 · mean_diff / mean_b``, over the matched
    runs) and ``significant`` (the interval excludes 0).
    """
    cols = ["coverage_pct", "a", "b", "n", "mean_diff", "half", "lo", "hi", "mean_b", "rel_pct",
            "significant"]
    if table.empty:
        return pd.DataFrame(columns=cols)
    policies = order_policies(table["policy"])
    if pairs is None:
        pairs = [(a, b) for i, a in enumerate(policies) for b in policies[i + 1:]]
    keys = [k for k in PAIR_KEYS if k in table.columns]
    rows = []
    for cov in sorted(table["coverage_pct"].unique()):
        t = table[table["coverage_pct"] == cov]
        wide = t.pivot_table(index=keys, columns="policy", values=value, aggfunc="mean")
        for a, b in pairs:
            if a not in wide.columns or b not in wide.columns:
                continue
            both = wide[[a, b]].dropna()
            d = (both[a] - both[b]).to_numpy()
            mean, half, n = t_interval(d, level)
            mean_b = float(both[b].mean()) if n else math.nan
            rows.append({"coverage_pct": float(cov), "a": a, "b": b, "n": n, "mean_diff": mean,
                         "half": half, "lo": mean - half, "hi": mean + half, "mean_b": mean_b,
                         "rel_pct": 100.0 * mean / mean_b if mean_b else math.nan,
                         "significant": bool(n > 1 and (mean - half > 0 or mean + half < 0))})
    return pd.DataFrame(rows, columns=cols)


def _fmt(v: float, digits: int) -> str:
    return "—" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def ci_markdown(ci: pd.DataFrame, title: str = "", digits: int = 3, level: float = 0.95) -> str:
    """Table II/III layout: rows coverage, columns policies, cells ``mean ± half (n)``; the
    lowest mean of each row in bold."""
    if ci.empty:
        return ""
    pols = order_policies(ci["policy"])
    out = [f"**{title}**", ""] if title else []
    out.append(f"Mean MAE ± half-width of the {100 * level:g} % t-interval (runs).")
    out.append("")
    out.append("| Conditions | " + " | ".join(label(p) for p in pols) + " |")
    out.append("|---|" + "---|" * len(pols))
    for cov, g in ci.groupby("coverage_pct", sort=True):
        by = g.set_index("policy")
        best = by["mean"].min()
        cells = []
        for p in pols:
            if p not in by.index:
                cells.append("—")
                continue
            r = by.loc[p]
            s = f"{_fmt(r['mean'], digits)} ± {_fmt(r['half'], digits)} ({int(r['n'])})"
            cells.append(f"**{s}**" if r["mean"] == best else s)
        out.append(f"| {coverage_label(cov)} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def paired_markdown(pairs: pd.DataFrame, title: str = "", digits: int = 3, level: float = 0.95) -> str:
    """One row per coverage and pair: ``a − b``, interval, relative difference, significance."""
    if pairs.empty:
        return ""
    out = [f"**{title}**", ""] if title else []
    out.append(f"Paired difference a − b of the MAE (same scenario, seed, backend); "
               f"{100 * level:g} % t-interval; rel = mean(a − b) / mean(b).")
    out.append("")
    out.append("| Conditions | a | b | n | a − b | interval | rel | interval excludes 0 |")
    out.append("|---|---|---|---|---|---|---|---|")
    for _, r in pairs.iterrows():
        out.append(f"| {coverage_label(r['coverage_pct'])} | {label(r['a'])} | {label(r['b'])} | {int(r['n'])} "
                   f"| {_fmt(r['mean_diff'], digits)} | [{_fmt(r['lo'], digits)}, {_fmt(r['hi'], digits)}] "
                   f"| {_fmt(r['rel_pct'], 1)} % | {'yes' if r['significant'] else 'no'} |")
    return "\n".join(out) + "\n"


def _csv(df: pd.DataFrame) -> str:
    buf = io.StringIO()
    df.to_csv(buf, index=False, float_format="%.6g")
    return buf.getvalue()


def write_statistics(table: pd.DataFrame, outdir: str | Path, title: str = "",
                     level: float = 0.95) -> dict[str, Path]:
    """Write ``table-ci.md/.csv`` and ``paired.md/.csv`` for a tidy results table into ``outdir``."""
    from taopdp.instance import atomic_write_text

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    ci = ci_table(table, level=level)
    pairs = paired_differences(table, level=level)
    files = {
        "table-ci.md": ci_markdown(ci, title, level=level),
        "table-ci.csv": _csv(ci),
        "paired.md": paired_markdown(pairs, title + ": paired differences" if title else "", level=level),
        "paired.csv": _csv(pairs),
    }
    paths = {}
    for name, text in files.items():
        atomic_write_text(out / name, text)
        paths[name] = out / name
    return paths


def main(argv: list[str] | None = None) -> int:
    """``python -m taopdp.analysis.statistics RESULTS_DIR [--title T]``."""
    ap = argparse.ArgumentParser(prog="python -m taopdp.analysis.statistics",
                                 description="mean ± 95 % CI tables and paired differences of a grid")
    ap.add_argument("results", help="a grid's output folder (reads results.csv)")
    ap.add_argument("--title", default=None)
    ap.add_argument("--level", type=float, default=0.95)
    a = ap.parse_args(argv)
    src = Path(a.results) / "results.csv"
    try:
        table = pd.read_csv(src)
    except FileNotFoundError:
        print(f"error: {src}: file not found", file=sys.stderr)
        return 2
    missing = [c for c in ("policy", "coverage_pct", "mae", "scenario") if c not in table.columns]
    if missing:
        print(f"error: {src}: column {missing[0]!r} is missing", file=sys.stderr)
        return 2
    if not 0 < a.level < 1:
        print(f"error: --level: expected a number in (0, 1), got {a.level!r}", file=sys.stderr)
        return 2
    paths = write_statistics(table, a.results, a.title if a.title is not None else Path(a.results).name,
                             a.level)
    for p in paths.values():
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
