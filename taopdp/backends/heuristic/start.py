"""Start plan: per UAV a shortest path that respects the sharing rules, else negotiated routes."""

from __future__ import annotations

import itertools
from itertools import pairwise
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from taopdp.backends.heuristic.state import Problem


def start_routes(pb: Problem) -> list[list[int]] | None:
    """Shortest path ``s -> e`` per UAV (``(s,)`` when s = e), avoiding the pairs / vertices the
    UAVs before it took where the sharing rule forbids sharing them (eq. 5, vertex-once); up to
    24 UAV orders, then :func:`negotiate`. ``None`` if no start plan is found (not a proof)."""
    pair_once, vertex_once = pb.sharing.pair_once, pb.sharing.vertex_once
    ks = list(range(len(pb.uavs)))
    for order in itertools.islice(itertools.permutations(ks), 24):
        routes: dict[int, list[int]] = {}
        pairs: set[int] = set()
        verts: set[int] = set()
        for k in order:
            u = pb.uavs[k]
            if u.start == u.end:
                routes[k] = [u.start]
                continue
            path = pb.shortest(u.start, u.end, pairs if pair_once else set(), verts if vertex_once else set())
            if path is None or pb.length(path) > u.length_budget:
                break
            routes[k] = path
            if pair_once:
                pairs.update(pb.arc[a][b][1] for a, b in pairwise(path))
            if vertex_once:
                verts.update(v for v in path if not pb.depot[v])
        else:
            return [routes[k] for k in ks]
    return negotiate(pb) if len(pb.uavs) > 1 else None


def negotiate(pb: Problem, rounds: int = 60) -> list[list[int]] | None:
    """Routes that share nothing they may not share, by negotiated congestion (PathFinder,
    McMurchie & Ebeling 1995): shortest paths with costs growing on contested pairs/vertices."""
    hist, hist_v = [1.0] * pb.n_pairs, [1.0] * pb.n
    use, use_v = [0] * pb.n_pairs, [0] * pb.n
    paths: list[list[int]] = [[u.start] for u in pb.uavs]
    pf = 0.5

    def count(path: list[int], sign: int) -> None:
        if pb.sharing.pair_once:
            for a, b in pairwise(path):
                use[pb.arc[a][b][1]] += sign
        if pb.sharing.vertex_once:
            for v in set(path):
                if not pb.depot[v]:
                    use_v[v] += sign

    for _ in range(rounds):
        for k, u in enumerate(pb.uavs):
            if u.start == u.end:
                continue
            count(paths[k], -1)
            mult = [h * (1 + pf * c) for h, c in zip(hist, use, strict=True)]
            vmult = [h * (1 + pf * c) for h, c in zip(hist_v, use_v, strict=True)]
            paths[k] = pb.shortest(u.start, u.end, set(), set(), mult, vmult) or [u.start]
            count(paths[k], +1)
        over = [pr for pr in range(pb.n_pairs) if use[pr] > 1]
        over_v = [v for v in range(pb.n) if use_v[v] > 1]
        fits = all(len(p) > 1 or u.start == u.end for p, u in zip(paths, pb.uavs, strict=True)) \
            and all(pb.length(p) <= u.length_budget for p, u in zip(paths, pb.uavs, strict=True))
        if not over and not over_v and fits:
            return paths
        for pr in over:
            hist[pr] += 1.0
        for v in over_v:
            hist_v[v] += 1.0
        pf *= 1.5
    return None
