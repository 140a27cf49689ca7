"""Branch-and-price: column generation at every node, best-bound search, restricted-MIP incumbents.

At a node the restricted master (:mod:`.master`) and the pricing (:mod:`.pricing`) alternate
until no elementary route of positive reduced profit is left; the LP value is then the node's
bound. Before that, every round gives the Lagrangian (Farley-type) bound
``z_RMP + Σ_g m_g · max(0, bound on the reduced profit of g)`` (the exact labelling's maximum, or
the completion bound of a whole route after a heuristic pricing), so a valid upper bound is known
at every moment (Boussier, Feillet & Gendreau 2007). When every route profit is an integer (no
decay), column generation at a node stops as soon as this bound, rounded down, equals the
rounded RMP value: further columns cannot lower the node's bound, so it branches at once (the
tailing-off of the last iterations is skipped). Branching follows the same
paper: first on the use of a pair (eq. 5) or vertex by a class, then on the flow of one arc by a
class; the down branch closes the pair / vertex / arc in that class's pricing network, the up
branch is a row of the master whose dual enters the pricing. Incumbents come from integral node
solutions and from the restricted master solved as a MIP over all generated columns.

When column generation has converged at a node of depth at most :data:`CUT_DEPTH`, violated
subset-row cuts over three pairs (eq. 5) or vertices (VERTEX_ONCE) are separated from the
fractional routes (Jepsen, Spoorendonk, Pisinger & Sørensen 2008; Keshtkaran et al. 2016 for
TOP): at most :data:`CUTS_PER_ROUND` per round, for at most :data:`CUT_ROUNDS` rounds per node
while the bound falls by :data:`CUT_TAIL` or more, and column generation resumes with their
duals in the pricing. The cuts are valid for every plan and stay in the master of every later
node.
"""

from __future__ import annotations

import heapq
import math
import random
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from taopdp.backends.bnp.completion import CompletionBound
from taopdp.backends.bnp.flow import flow_plan
from taopdp.backends.bnp.master import INF, BranchRow, Column, Cut, Master
from taopdp.backends.bnp.network import PricingNetwork
from taopdp.backends.bnp.pricing import HEURISTIC_WIDTHS, RC_EPS, CutDuals, OutOfTime, Pricer

if TYPE_CHECKING:
    from taopdp.backends.problem import ProblemData

#: integrality tolerance on λ and on branching quantities
INT_TOL = 1e-6
#: absolute tolerance when comparing a bound with the incumbent
OBJ_TOL = 1e-6
#: share of the time limit kept for the final restricted MIP
RESERVE = 0.1
#: seconds the final restricted MIP gets even when the search overran its share
MIN_FINAL_MIP = 1.0
#: UAV orders tried for a first plan of quickest routes
START_ORDERS = 24
#: seconds, and share of the time limit, for the arc-flow MILP when the quickest routes form no plan
FLOW_CAP, FLOW_SHARE = 10.0, 0.2
#: subset-row cuts: separation rounds per node, the relative bound decrease per round below which
#: a node stops separating, the most cuts in all, and the deepest node (branching rows) that separates
CUT_ROUNDS, CUT_TAIL, MAX_CUTS, CUT_DEPTH = 30, 1e-3, 400, 0
#: per item kind, the most cuts added per round and the least violation of a cut added. Vertex cuts
#: (Chao's TOP set) weaken the labels' dominance more than they save nodes unless few and deep
#: (0.02 / 30 on p3.2.h: 17.6 s instead of 4.4 s; 0.2 / 10: 10.5 s, p7.4.k 18 s instead of 22 s);
#: pair cuts need small violations (Sioux Falls taop: no cut is violated by 0.1, and 42 of 0.02
#: or more close its root gap, 61 -> 56)
CUTS_PER_ROUND = {"pair": 30, "vertex": 10}
CUT_VIOLATION = {"pair": 0.02, "vertex": 0.2}


@dataclass
class UavClass:
    """UAVs flying the same start, end, speed and budget, priced once (``uavs``: positions)."""

    uavs: list[int]
    net: PricingNetwork
    pricer: Pricer
    pair_pos: np.ndarray
    vertex_pos: np.ndarray


@dataclass(order=True)
class Node:
    key: float
    seq: int
    bound: float = field(compare=False)
    rows: tuple[BranchRow, ...] = field(compare=False, default=())


class BranchAndPrice:
    """The search for one solve (see the module docstring).

    Parameters
    ----------
    data
        The problem data of the solve (declaration, per-UAV bounds).
    deadline
        ``time.perf_counter()`` value of the time limit (``inf``: none).
    gap
        Relative gap at which a node is pruned (0: prove optimality).
    """

    def __init__(self, data: ProblemData, deadline: float, gap: float) -> None:
        self.data = data
        self.final_deadline = deadline
        # the search stops early enough to leave a restricted MIP a share of the time limit
        self.deadline = deadline - min(RESERVE * (deadline - time.perf_counter()), 10.0)
        self.gap = gap
        sharing = data.declaration.sharing
        self.pair_once, self.vertex_once = sharing.pair_once, sharing.vertex_once
        self.depots = data.depots
        self.classes = self._classes()
        self.counts = [len(c.uavs) for c in self.classes]
        self.pair_rows = sorted({p for c in self.classes for p in c.net.pair}) if self.pair_once else []
        self.vertex_rows = (sorted({h for c in self.classes for h in c.net.head if h not in self.depots})
                            if self.vertex_once else [])
        self._index_rows()
        scale = sum(abs(v) + s * c.net.bounds.limit for c in self.classes for v, s in zip(c.net.value, c.net.slope,
                                                                                        strict=True))
        self.big_m = 10.0 * (1.0 + scale)
        #: every route profit is an integer (no decay, integral weights / prizes): round bounds down
        self.integral = all(s == 0.0 and v == round(v) for c in self.classes
                            for v, s in zip(c.net.value, c.net.slope, strict=True))
        #: subset-row cuts found so far (valid at every node), and the item kinds they range over
        self.cuts: list[Cut] = []
        self.cut_kinds = [k for k, on in (("pair", self.pair_once), ("vertex", self.vertex_once)) if on]
        self.pool: list[Column] = []
        self._by_key: dict[tuple[int, tuple[int, ...]], Column] = {}
        self.best = -math.inf
        self.best_cols: list[tuple[Column, int]] | None = None
        self.nodes = 0
        self.root_bound: float | None = None
        self.root_solved = False                         # column generation finished at the root
        self.mip_runs = 0
        self.labels = 0                                  # labels created by all pricing runs
        self.pruned = -math.inf                     # largest bound of a node pruned by the gap
        #: the arc-flow MILP proved that no plan exists
        self.infeasible = False
        routes, disjoint = self._initial_routes()
        for g, arcs in routes:
            self._add_column(g, arcs)
        if not disjoint:                              # ask the arc-flow MILP for a plan
            slots = [g for g, c in enumerate(self.classes) for _ in c.uavs]
            got = flow_plan([self.classes[g].net for g in slots], self.pair_once, self.vertex_once, self.depots,
                            min(FLOW_CAP, FLOW_SHARE * (deadline - time.perf_counter())))
            self.infeasible = got is False
            if isinstance(got, list):
                routes = list(zip(slots, got, strict=True))
                for g, arcs in routes:
                    self._add_column(g, arcs)
                # HiGHS keeps the budget row to its feasibility tolerance: a route over T is refused
                disjoint = all(key in self._by_key for key in routes)
        if disjoint:                                  # a first incumbent: the quickest routes
            chosen: dict[Column, int] = {}
            for g, arcs in routes:
                col = self._by_key[g, arcs]
                chosen[col] = chosen.get(col, 0) + 1
            self._record_choice(list(chosen.items()))

    # -- setup ---------------------------------------------------------------------------------
    def _classes(self) -> list[UavClass]:
        """Identical UAVs share a class only under VERTEX_ONCE when no other depot lies on their
        routes (then integral arc flows imply integral routes); otherwise one class per UAV."""
        groups: dict[tuple, list[int]] = {}
        for k, b in enumerate(self.data.uavs):
            u = b.uav
            groups.setdefault((u.start, u.end, u.speed, u.budget), []).append(k)
        out = []
        for ks in groups.values():
            b = self.data.uavs[ks[0]]
            others = self.depots - {b.uav.start, b.uav.end}
            share = self.vertex_once and not (others & set(b.live))
            net = PricingNetwork.build(self.data, b)
            parts = [ks] if share else [[k] for k in ks]
            for part in parts:
                pricer = Pricer(net, self.pair_once, group_by_pair=self.pair_once)
                out.append(UavClass(part, net, pricer, np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)))
        return out

    def _index_rows(self) -> None:
        n_cls = len(self.classes)
        pair_at = {p: n_cls + i for i, p in enumerate(self.pair_rows)}
        off = n_cls + len(self.pair_rows)
        vertex_at = {v: off + i for i, v in enumerate(self.vertex_rows)}
        self.n_fixed_rows = off + len(self.vertex_rows)
        sentinel = -1                                     # y is extended by one trailing 0
        for c in self.classes:
            c.pair_pos = np.array([pair_at.get(p, sentinel) for p in c.net.pair], dtype=np.int64)
            c.vertex_pos = np.array([vertex_at.get(h, sentinel) for h in c.net.head], dtype=np.int64)

    def _initial_routes(self) -> tuple[list[tuple[int, tuple[int, ...]]], bool]:
        """One quickest route per UAV, each avoiding the pairs / vertices of the routes before it
        (eq. 5 / VERTEX_ONCE), for up to :data:`START_ORDERS` UAV orders (identity, reversed,
        then seeded shuffles); the stay route of a closed tour. Also whether they form a plan."""
        slots = [g for g, c in enumerate(self.classes) for _ in c.uavs]
        orders = [list(range(len(slots))), list(reversed(range(len(slots))))]
        rng = random.Random(0)
        for _ in range(START_ORDERS - 2):
            orders.append(rng.sample(range(len(slots)), len(slots)))
        for order in orders[:START_ORDERS]:
            routes: dict[int, tuple[int, ...]] = {}
            pairs: set[int] = set()
            vertices: set[int] = set()
            for k in order:
                net = self.classes[slots[k]].net
                arcs = () if net.start == net.end else self._quickest(net, pairs, vertices)
                if arcs is None:
                    break
                routes[k] = arcs
                if self.pair_once:
                    pairs.update(net.pair[a] for a in arcs)
                if self.vertex_once:
                    vertices.update(net.head[a] for a in arcs[:-1])
            else:
                return [(slots[k], routes[k]) for k in sorted(routes)], True
        alone = [(g, () if c.net.start == c.net.end else self._quickest(c.net, set(), set()))
                 for g, c in enumerate(self.classes)]
        return [(g, arcs) for g, arcs in alone if arcs is not None], False

    @staticmethod
    def _quickest(net: PricingNetwork, pairs: set[int], vertices: set[int]) -> tuple[int, ...] | None:
        """Quickest s -> e path avoiding ``pairs`` and ``vertices`` within the budget (Dijkstra)."""
        dist, pred, heap = {net.start: 0.0}, {}, [(0.0, net.start)]
        while heap:
            d, v = heapq.heappop(heap)
            if d > dist[v]:
                continue
            if v == net.end:
                break
            for a in net.out[v]:
                j = net.head[a]
                if net.pair[a] in pairs or (j in vertices and j != net.end):
                    continue
                nd = d + net.dt[a]
                if nd < dist.get(j, math.inf):
                    dist[j], pred[j] = nd, a
                    heapq.heappush(heap, (nd, j))
        if net.end not in pred:
            return None
        arcs, v = [], net.end
        while v != net.start:
            arcs.append(pred[v])
            v = net.tail[pred[v]]
        arcs.reverse()
        return tuple(arcs) if net.route_cost(arcs)[1] <= net.bounds.limit else None

    def _add_column(self, g: int, arcs: tuple[int, ...]) -> Column | None:
        if (g, arcs) in self._by_key:
            return None
        net = self.classes[g].net
        cost, t = net.route_cost(arcs)
        if t > net.bounds.limit:
            return None
        heads = [net.head[a] for a in arcs]
        col = Column(g, arcs, tuple(net.edge[a] for a in arcs), (net.start, *heads), cost,
                     frozenset(net.pair[a] for a in arcs), frozenset(h for h in heads if h not in self.depots))
        self.pool.append(col)
        self._by_key[g, arcs] = col
        return col

    def trivial_bound(self) -> float:
        """Σ_g m_g · (completion bound of the whole route with zero duals)."""
        total = 0.0
        for c, m in zip(self.classes, self.counts, strict=True):
            p = c.pricer
            cb = CompletionBound(p.groups, np.asarray(c.net.value), p.beta, p.dt, p.weight, c.net.bounds.limit)
            total += m * cb.at(0.0)
        return total

    # -- the search ----------------------------------------------------------------------------
    def run(self) -> tuple[bool, float]:
        """Search until proven or out of time.

        Returns
        -------
        tuple of (bool, float)
            Whether the tree was exhausted, and an upper bound on the objective without the
            plan constant (valid also on a time limit: the best of the incumbent, the open
            nodes' bounds and the current node's Lagrangian bound).
        """
        if self.infeasible:
            return True, -math.inf
        open_: list[Node] = []
        seq = 0
        root = Node(-math.inf, seq, math.inf)
        heapq.heappush(open_, root)
        current_bound = self._round(self.trivial_bound())
        last_mip = 0
        try:
            while open_:
                node = heapq.heappop(open_)
                if node.bound <= self._threshold():
                    self.pruned = max(self.pruned, node.bound)
                    continue
                self._current = node.bound if node.rows else current_bound
                bound, x, master = self._process(node)
                self.nodes += 1
                if not node.rows:
                    self.root_bound, self.root_solved = bound, True
                    self._incumbent_mip(0.5 * self._left(), 10.0)
                    last_mip = self.nodes
                if x is None or bound <= self._threshold():
                    self.pruned = max(self.pruned, bound)
                    continue
                split = self._branch(master, x)
                if split is None:
                    self._record(master, x)
                    continue
                for rows in split:
                    seq += 1
                    heapq.heappush(open_, Node(-bound, seq, bound, node.rows + rows))
                if self.nodes - last_mip >= 20:
                    self._incumbent_mip(0.25 * self._left(), 5.0)
                    last_mip = self.nodes
        except OutOfTime:
            if self.root_bound is None:                  # the root's Lagrangian bound so far
                self.root_bound = self._current
            self.deadline = self.final_deadline
            self._incumbent_mip(max(self._left(), MIN_FINAL_MIP), math.inf)
            pending = max((n.bound for n in open_), default=-math.inf)
            rest = max(pending, self._current, self.pruned)
            if rest <= self._threshold():                # the last plan closed the gap
                return True, max(self.best, rest)
            return False, max(self.best, rest)
        return True, max(self.best, self.pruned)

    def _left(self) -> float:
        return self.deadline - time.perf_counter()

    def _threshold(self) -> float:
        b = self.best
        return b + max(OBJ_TOL, self.gap * abs(b)) if math.isfinite(b) else -math.inf

    def _process(self, node: Node) -> tuple[float, list[float] | None, Master]:
        """Column generation at one node, with subset-row rounds once it has converged: (bound,
        λ or None when infeasible / pruned, master)."""
        banned = self._banned(node.rows)
        rows = [r for r in node.rows if r.hi > 0]
        master = Master(self.counts, self.pair_rows, self.vertex_rows, rows, self.big_m, cuts=self.cuts)
        master.add([c for c in self.pool if not (banned[c.cls] and banned[c.cls].intersection(c.arcs))])
        bound = node.bound
        m_total = sum(self.counts)
        rounds, separated_at = 0, math.inf
        while True:
            ok, obj, x, y = master.solve_lp()
            if not ok:
                return -math.inf, None, master
            new, lagrange = self._price(master, obj, y, rows, banned)
            bound = min(bound, self._round(obj + lagrange + RC_EPS * m_total))
            self._current = min(self._current, bound)
            if not new:
                bound = min(bound, self._round(obj + RC_EPS * m_total))
                self._current = min(self._current, bound)
            elif bound <= self._threshold():
                return bound, None, master
            # converged, or the rounded Lagrangian bound meets the RMP's: more columns cannot lower it
            if not new or (self.integral and bound <= self._round(obj) and not self._artificial(x)):
                if (self._artificial(x) or rounds >= CUT_ROUNDS or bound <= self._threshold()
                        or len(node.rows) > CUT_DEPTH or separated_at - bound < CUT_TAIL * abs(separated_at)):
                    break
                if not node.rows and not rounds:     # the root LP before its cuts: a first restricted MIP
                    self._incumbent_mip(0.5 * self._left(), 10.0)
                cuts = self._separate(master, x)
                if not cuts:
                    break
                rounds, separated_at = rounds + 1, bound
                self.cuts.extend(cuts)
                master.add_cuts(cuts)
            master.add(new)
        if self._artificial(x):
            return -math.inf, None, master
        return bound, x, master

    def _separate(self, master: Master, x: list[float]) -> list[Cut]:
        """Violated subset-row cuts over three items of the fractional routes, most violated
        first (per item kind at most :data:`CUTS_PER_ROUND`, each item in at most three of them).

        ``Σ_r λ_r [|r ∩ S| ≥ 2] = W2_pq + W2_ps + W2_qs − 2·W3_pqs`` for ``S = {p, q, s}``, with
        ``W2 = Aᵀ diag(λ) A`` and ``W3_p = Aᵀ diag(λ ∘ A_p) A`` over the routes' item incidence
        ``A`` (a route with all three items counts three times in W2).
        """
        room = MAX_CUTS - len(self.cuts)
        frac = [(c, v) for c, v in zip(master.columns, x, strict=True)
                if c is not None and abs(v - round(v)) > INT_TOL]
        if room <= 0 or len(frac) < 2:
            return []
        have = set(self.cuts)
        found: list[tuple[float, Cut]] = []
        lam = np.array([v for _, v in frac])
        for kind in self.cut_kinds:
            sets = [c.pairs if kind == "pair" else c.visits for c, _ in frac]
            seen: dict[int, int] = {}
            for items in sets:
                for i in items:
                    seen[i] = seen.get(i, 0) + 1
            keys = sorted(i for i, n in seen.items() if n >= 2)   # an item of one route is in no violated cut
            if len(keys) < 3:
                continue
            pos = {i: k for k, i in enumerate(keys)}
            A = np.zeros((len(frac), len(keys)))
            for r, items in enumerate(sets):
                A[r, [pos[i] for i in items if i in pos]] = 1.0
            w2 = A.T @ (lam[:, None] * A)
            for p in range(len(keys) - 2):
                sub = A[:, p + 1:]
                w3 = sub.T @ ((lam * A[:, p])[:, None] * sub)
                row = w2[p, p + 1:]
                lhs = row[:, None] + row[None, :] + w2[p + 1:, p + 1:] - 2.0 * w3
                for q, r in np.argwhere(np.triu(lhs, 1) > 1.0 + CUT_VIOLATION[kind]):
                    cut = Cut(kind, frozenset((keys[p], keys[p + 1 + q], keys[p + 1 + r])))
                    if cut not in have:
                        found.append((float(lhs[q, r]), cut))
        found.sort(key=lambda fc: -fc[0])
        out: list[Cut] = []
        uses: dict[tuple[str, int], int] = {}
        per_kind: dict[str, int] = {}
        for _, cut in found:
            if (per_kind.get(cut.kind, 0) >= CUTS_PER_ROUND[cut.kind]
                    or any(uses.get((cut.kind, i), 0) >= 3 for i in cut.items)):
                continue
            out.append(cut)
            per_kind[cut.kind] = per_kind.get(cut.kind, 0) + 1
            for i in cut.items:
                uses[cut.kind, i] = uses.get((cut.kind, i), 0) + 1
            if len(out) >= room:
                break
        return out

    def _artificial(self, x: list[float]) -> bool:
        """Whether the artificial columns carry flow (the node's routes cannot form a plan yet)."""
        return sum(x[g] for g in range(len(self.classes))) > INT_TOL

    def _round(self, bound: float) -> float:
        """An upper bound on the objective; integral objectives take its floor."""
        return math.floor(bound + OBJ_TOL) if self.integral else bound

    def _banned(self, rows: tuple[BranchRow, ...]) -> list[frozenset[int]]:
        out: list[set[int]] = [set() for _ in self.classes]
        for r in rows:
            if r.hi > 0:
                continue
            net = self.classes[r.cls].net
            if r.kind == "pair":
                out[r.cls].update(a for a, p in enumerate(net.pair) if p == r.key)
            elif r.kind == "vertex":
                out[r.cls].update(a for a in range(net.n_arcs) if r.key in (net.head[a], net.tail[a]))
            else:
                out[r.cls].update(a for a, k in enumerate(net.edge) if k == r.key)
        return [frozenset(s) for s in out]

    def _price(self, master: Master, obj: float, y: list[float], rows: list[BranchRow],
               banned: list[frozenset[int]]) -> tuple[list[Column], float]:
        """New columns, and Σ_g m_g max(0, bound on the reduced profit of g's routes).

        When the time runs out during the pricing, the Lagrangian bound at these duals still
        follows from what each class's pricing has proven so far (its completion bound at
        least), and becomes the current bound before :class:`OutOfTime` goes on.
        """
        yext = np.append(np.asarray(y), 0.0)
        sigma, _, _, rho = master.duals(y)
        new: list[Column] = []
        alphas = [self._alpha(g, yext, rows, rho) for g in range(len(self.classes))]
        active = [(cut, mu) for cut, mu in zip(master.cuts, master.cut_duals(y), strict=True) if mu > RC_EPS]
        cut_duals = [self._cut_duals(g, active) for g in range(len(self.classes))]
        for c in self.classes:
            c.pricer.proven = math.inf
        try:
            for g, c in enumerate(self.classes):
                widths = () if c.pricer.exact_cheap else HEURISTIC_WIDTHS
                for width in (*widths, None):                   # heuristic pricing first, exact last
                    found = c.pricer.price(alphas[g], sigma[g], banned[g], self.deadline, width,
                                           cuts=cut_duals[g])
                    self.labels += found.labels
                    if found.columns:
                        break
                for arcs, _ in found.columns:
                    col = self._add_column(g, arcs)
                    if col is not None:
                        new.append(col)
        except OutOfTime:
            rest = 0.0
            for g, c in enumerate(self.classes):
                b = c.pricer.proven
                if b == math.inf:
                    b = c.pricer.completion(alphas[g], banned[g]).at(0.0) - sigma[g]
                rest += self.counts[g] * max(0.0, b)
            self._current = min(self._current, self._round(obj + rest + RC_EPS * sum(self.counts)))
            raise
        lagrange = sum(m * max(0.0, c.pricer.proven) for c, m in zip(self.classes, self.counts, strict=True))
        return new, lagrange

    def _cut_duals(self, g: int, active: list[tuple[Cut, float]]) -> CutDuals | None:
        """The cuts of positive dual as class ``g``'s pricing sees them (None: no such cut)."""
        if not active:
            return None
        net = self.classes[g].net
        item_of = {"pair": np.asarray(net.pair), "vertex": np.asarray(net.head)}
        per_arc: list[list[int]] = [[] for _ in range(net.n_arcs)]
        for k, (cut, _) in enumerate(active):
            for a in np.flatnonzero(np.isin(item_of[cut.kind], list(cut.items))).tolist():
                per_arc[a].append(k)
        ptr = np.zeros(net.n_arcs + 1, dtype=np.int64)
        ptr[1:] = np.cumsum([len(ks) for ks in per_arc])
        return CutDuals(ptr, np.array([k for ks in per_arc for k in ks], dtype=np.int64),
                        np.array([mu for _, mu in active]))

    def _alpha(self, g: int, yext: np.ndarray, rows: list[BranchRow], rho: list[float]) -> list[float]:
        """Reduced arc values of class ``g``: the terms' value minus the duals of its rows."""
        c = self.classes[g]
        alpha = np.asarray(c.net.value) - yext[c.pair_pos] - yext[c.vertex_pos]
        for r, d in zip(rows, rho, strict=True):
            if r.cls == g and d != 0.0:
                alpha -= d * self._row_arcs(c.net, r)
        return alpha.tolist()

    @staticmethod
    def _row_arcs(net: PricingNetwork, r: BranchRow) -> np.ndarray:
        if r.kind == "pair":
            return np.array([p == r.key for p in net.pair], dtype=float)
        if r.kind == "vertex":
            return np.array([h == r.key for h in net.head], dtype=float)
        return np.array([k == r.key for k in net.edge], dtype=float)

    # -- branching and incumbents --------------------------------------------------------------
    def _branch(self, master: Master, x: list[float]) -> list[tuple[BranchRow, ...]] | None:
        """Two children on the most fractional class usage (pair / vertex, then edge); None: integral."""
        usage: dict[tuple[int, str, int], float] = {}
        lam_frac = False
        for col, v in zip(master.columns, x, strict=True):
            if col is None or v <= INT_TOL:
                continue
            lam_frac |= abs(v - round(v)) > INT_TOL
            keys = [("edge", k) for k in col.edges]
            if self.pair_once:
                keys += [("pair", p) for p in col.pairs]
            if self.vertex_once:
                keys += [("vertex", h) for h in col.visits]
            for kind, key in keys:
                usage[col.cls, kind, key] = usage.get((col.cls, kind, key), 0.0) + v
        if not lam_frac:
            return None
        best, pick = None, None
        for rank in (("pair", "vertex"), ("edge",)):
            for (g, kind, key), f in usage.items():
                if kind not in rank:
                    continue
                frac = f - math.floor(f)
                if INT_TOL < frac < 1 - INT_TOL:
                    score = abs(frac - 0.5)
                    if best is None or score < best:
                        best, pick = score, (g, kind, key, f)
            if pick is not None:
                break
        if pick is None:
            raise RuntimeError("bnp: fractional routes with integral arc flows (branching rule broken)")
        g, kind, key, f = pick
        return [(BranchRow(g, kind, key, 0.0, float(math.floor(f))),),
                (BranchRow(g, kind, key, float(math.ceil(f)), INF),)]

    def _record(self, master: Master, x: list[float]) -> None:
        self._record_choice([(c, round(v)) for c, v in zip(master.columns, x, strict=True)
                             if c is not None and v > 0.5])

    def _record_choice(self, chosen: list[tuple[Column, int]]) -> None:
        value = sum(c.cost * n for c, n in chosen)
        if value > self.best:
            self.best, self.best_cols = value, chosen

    def _greedy(self) -> None:
        """Incumbent by packing: UAV after UAV, the best pooled route that keeps the rules with
        the routes taken so far (eq. 5 / VERTEX_ONCE), else the quickest such route."""
        by_cls: dict[int, list[Column]] = {}
        for col in sorted(self.pool, key=lambda c: -c.cost):
            by_cls.setdefault(col.cls, []).append(col)
        pairs: set[int] = set()
        visits: set[int] = set()
        chosen: dict[Column, int] = {}
        for g, c in enumerate(self.classes):
            for _ in c.uavs:
                pick = next((col for col in by_cls.get(g, ()) if not (col.pairs & pairs or col.visits & visits)),
                            None)
                if pick is None:
                    arcs = self._quickest(c.net, pairs if self.pair_once else set(), visits)
                    pick = None if arcs is None else (self._add_column(g, arcs) or self._by_key.get((g, arcs)))
                if pick is None:
                    return
                chosen[pick] = chosen.get(pick, 0) + 1
                if self.pair_once:
                    pairs |= pick.pairs
                if self.vertex_once:
                    visits |= pick.visits
        self._record_choice(list(chosen.items()))

    def _incumbent_mip(self, budget: float, cap: float) -> None:
        self._greedy()
        limit = min(budget, cap)
        if limit <= 0.05:
            return
        self.mip_runs += 1
        mip = Master(self.counts, self.pair_rows, self.vertex_rows, [], self.big_m, artificial=False)
        mip.add(self.pool)
        got = mip.solve_mip(limit)
        if got is not None:
            self._record(mip, got[1])

    def plan_routes(self) -> list[tuple[int, tuple[int, ...]]] | None:
        """(UAV position, vertices) of the incumbent, or None."""
        if self.best_cols is None:
            return None
        free = {g: list(c.uavs) for g, c in enumerate(self.classes)}
        out = []
        for col, n in self.best_cols:
            for _ in range(n):
                out.append((free[col.cls].pop(0), col.vertices))
        return out
