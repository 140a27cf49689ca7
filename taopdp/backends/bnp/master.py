"""The restricted master problem over route columns (HiGHS through highspy).

    max  Σ_r c_r λ_r                                    (eq. 1: the route profits)
    s.t. Σ_{r ∈ class g} λ_r             = m_g          one route per UAV of class g
         Σ_r a_pr λ_r                    ≤ 1            each undirected pair at most once (eq. 5)
         Σ_r b_vr λ_r                    ≤ 1            each non-depot vertex at most once (VERTEX_ONCE)
         lo ≤ Σ_{r ∈ g} u_r λ_r ≤ hi                    branching rows of the node
         Σ_r ⌊|S ∩ items(r)| / 2⌋ λ_r   ≤ 1            subset-row cuts over three items S
         λ ≥ 0   (integer in the restricted MIP)

Every route already satisfies the budget (eq. 8) and is elementary (eq. 7). An artificial column
per class (profit −M) keeps the LP feasible while the columns are few; a relaxation of the true
master, so its value remains an upper bound. The reduced profit of a column is
``c_r − Σ rows a_r·y`` with HiGHS' row duals ``y`` (set-packing model of Boussier, Feillet &
Gendreau 2007). The subset-row cuts (Jepsen, Spoorendonk, Pisinger & Sørensen 2008; used for
TOP by Keshtkaran et al. 2016) are valid for every plan: the routes of a plan collect each pair
(vertex) at most once, so at most one of them collects two of the three items of S.
"""

from __future__ import annotations

from dataclasses import dataclass

import highspy
import numpy as np

INF = highspy.kHighsInf


@dataclass(frozen=True)
class Column:
    """One route of UAV class ``cls``: its arcs (in the class network), edges, profit and rows."""

    cls: int
    arcs: tuple[int, ...]
    edges: tuple[int, ...]
    vertices: tuple[int, ...]
    cost: float
    pairs: frozenset[int]
    visits: frozenset[int]          # non-depot vertices


@dataclass(frozen=True)
class BranchRow:
    """``lo ≤`` (uses of ``kind``/``key`` by the routes of class ``cls``) ``≤ hi``.

    ``kind``: ``"pair"`` (undirected pair id), ``"vertex"`` (non-depot vertex) or ``"edge"``.
    """

    cls: int
    kind: str
    key: int
    lo: float
    hi: float

    def uses(self, col: Column) -> int:
        if col.cls != self.cls:
            return 0
        if self.kind == "pair":
            return int(self.key in col.pairs)
        if self.kind == "vertex":
            return int(self.key in col.visits)
        return col.edges.count(self.key)


@dataclass(frozen=True)
class Cut:
    """Subset-row cut over three undirected pairs (``kind = "pair"``) or non-depot vertices."""

    kind: str
    items: frozenset[int]

    def coef(self, col: Column) -> int:
        """⌊|S ∩ items of the column| / 2⌋."""
        return len(self.items & (col.pairs if self.kind == "pair" else col.visits)) // 2


class Master:
    """One node's LP (or the restricted MIP) over a set of columns.

    Parameters
    ----------
    counts
        UAVs per class (right-hand side of the convexity rows).
    pair_rows, vertex_rows
        Pairs (eq. 5) and non-depot vertices (VERTEX_ONCE) with an at-most-once row.
    branch
        The node's branching rows.
    big_m
        Penalty of the artificial columns.
    artificial
        Add one artificial column per class (LP); the restricted MIP has none.
    cuts
        Subset-row cuts (rows after the branching rows; :meth:`add_cuts` adds more).
    """

    def __init__(self, counts: list[int], pair_rows: list[int], vertex_rows: list[int],
                 branch: list[BranchRow], big_m: float, artificial: bool = True,
                 cuts: tuple[Cut, ...] | list[Cut] = ()) -> None:
        self.h = h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("threads", 1)
        self.n_cls = len(counts)
        self.pair_row = {p: self.n_cls + i for i, p in enumerate(pair_rows)}
        off = self.n_cls + len(pair_rows)
        self.vertex_row = {v: off + i for i, v in enumerate(vertex_rows)}
        off += len(vertex_rows)
        self.branch = branch
        self.branch_row = [off + i for i in range(len(branch))]
        lo = [float(m) for m in counts] + [-INF] * (len(pair_rows) + len(vertex_rows)) + [b.lo for b in branch]
        hi = [float(m) for m in counts] + [1.0] * (len(pair_rows) + len(vertex_rows)) + [b.hi for b in branch]
        n = len(lo)
        h.addRows(n, np.array(lo), np.array(hi), 0, np.zeros(0, dtype=np.int32), np.zeros(0, dtype=np.int32),
                  np.zeros(0))
        h.changeObjectiveSense(highspy.ObjSense.kMaximize)
        self.columns: list[Column | None] = []
        if artificial:
            for g in range(self.n_cls):
                h.addCol(-big_m, 0.0, INF, 1, np.array([g], dtype=np.int32), np.array([1.0]))
                self.columns.append(None)
        self.cuts: list[Cut] = []
        self.cut_row: list[int] = []
        self.add_cuts(list(cuts))

    def add_cuts(self, cuts: list[Cut]) -> None:
        """Add subset-row rows (``≤ 1``) with the coefficients of the columns present."""
        for cut in cuts:
            idx = [k for k, c in enumerate(self.columns) if c is not None and cut.coef(c)]
            vals = [float(cut.coef(c)) for c in self.columns if c is not None and cut.coef(c)]
            self.cut_row.append(self.h.getNumRow())
            self.h.addRow(-INF, 1.0, len(idx), np.array(idx, dtype=np.int32), np.array(vals))
            self.cuts.append(cut)

    def add(self, cols: list[Column]) -> None:
        """Add the columns in one call to HiGHS."""
        if not cols:
            return
        starts: list[int] = []
        idx: list[int] = []
        vals: list[float] = []
        for c in cols:
            starts.append(len(idx))
            ones = [c.cls, *(r for r in map(self.pair_row.get, c.pairs) if r is not None),
                    *(r for r in map(self.vertex_row.get, c.visits) if r is not None)]
            idx.extend(ones)
            vals.extend([1.0] * len(ones))
            for b, r in zip(self.branch, self.branch_row, strict=True):
                u = b.uses(c)
                if u:
                    idx.append(r)
                    vals.append(float(u))
            for cut, r in zip(self.cuts, self.cut_row, strict=True):
                u = cut.coef(c)
                if u:
                    idx.append(r)
                    vals.append(float(u))
        n = len(cols)
        self.h.addCols(n, np.array([c.cost for c in cols]), np.zeros(n), np.full(n, INF), len(idx),
                       np.array(starts, dtype=np.int32), np.array(idx, dtype=np.int32), np.array(vals))
        self.columns.extend(cols)

    def solve_lp(self) -> tuple[bool, float, list[float], list[float]]:
        """(optimal?, objective, column values, row duals)."""
        h = self.h
        h.run()
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return False, -np.inf, [], []
        sol = h.getSolution()
        return True, h.getInfo().objective_function_value, list(sol.col_value), list(sol.row_dual)

    def solve_mip(self, time_limit: float) -> tuple[float, list[float]] | None:
        """Integer λ over the current columns (no artificial columns); best plan found or None."""
        h = self.h
        n = len(self.columns)
        h.changeColsIntegrality(n, np.arange(n, dtype=np.int32),
                                np.array([highspy.HighsVarType.kInteger] * n))
        h.setOptionValue("time_limit", max(time_limit, 0.05))
        h.setOptionValue("mip_rel_gap", 0.0)
        h.run()
        if h.getInfo().primal_solution_status != 2:        # kSolutionStatusFeasible
            return None
        return h.getInfo().objective_function_value, list(h.getSolution().col_value)

    def duals(self, y: list[float]) -> tuple[list[float], dict[int, float], dict[int, float], list[float]]:
        """Convexity duals per class, pair duals, vertex duals and branching-row duals."""
        return (y[:self.n_cls], {p: y[r] for p, r in self.pair_row.items()},
                {v: y[r] for v, r in self.vertex_row.items()}, [y[r] for r in self.branch_row])

    def cut_duals(self, y: list[float]) -> list[float]:
        """Duals of the subset-row cuts (``≥ 0`` up to HiGHS' tolerance), in :attr:`cuts` order."""
        return [max(0.0, y[r]) for r in self.cut_row]
